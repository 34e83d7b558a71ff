//! The render-ready scene: f32 primitives in camera-relative world space, transforms
//! baked where they can be, and a BVH only when the scene is big enough to pay for it.
//!
//! Rebuilding around the camera (subtracting its centre in f64 before rounding to f32)
//! is what lets a scene a million units from the origin render like one at it.

pub mod camera;
pub mod clear;
pub mod enclosure;
mod gather;
pub mod light;

use crate::accel::{PACKET, Shape, Shapes, TriangleSlotHit, Triangles};
use crate::error::{Error, Result};
use crate::geometry::{Aabb, Plane, Ray};
use crate::scene::{Material, SceneDesc};
use camera::Camera;
use gather::gather;
use glam::{DMat4, DVec3, Vec3A};
use light::Light;

/// What the nearest hit needs for shading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceHit {
    /// Ray parameter (a distance for unit directions).
    pub t: f32,
    /// The point, moved onto the surface where the primitive allows.
    pub point: Vec3A,
    /// Unit geometric normal as authored (not flipped towards the ray).
    pub normal: Vec3A,
    /// Index into [`World::materials`].
    pub material: u32,
    /// Index of the scene object hit (into [`crate::scene::SceneDesc::objects`] and
    /// [`World::object_ids`]).
    pub object: u32,
    /// +1 if the primitive bounds a closed volume that holds no light and `normal`
    /// points out of it, −1 if `normal` points into it, 0 otherwise (open surfaces,
    /// planes, volumes with a light inside): see [`crate::world::enclosure`].
    pub enclosure: f32,
    /// +1 if no triangle of the world lies in front of the hit's triangle on the side
    /// `normal` points to, −1 if none lies on the other side, 0 otherwise (and for
    /// spheres and planes): see [`crate::world::clear`].
    pub clear: f32,
}

impl SurfaceHit {
    /// True if a ray leaving the hit along `dir` cannot meet a triangle: it leaves
    /// into the clear side of a triangle with nothing on that side.
    #[inline]
    pub fn leaves_every_triangle(&self, dir: Vec3A) -> bool {
        self.clear != 0.0 && self.clear * dir.dot(self.normal) > 0.0
    }

    /// True if a ray leaving the hit along `dir` enters the volume the surface encloses,
    /// so that it meets the surface again before any light (none is inside).
    #[inline]
    pub fn enters_enclosure(&self, dir: Vec3A) -> bool {
        self.enclosure * dir.dot(self.normal) < 0.0
    }
}

/// What a primitive slot needs beyond its geometry.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct SlotInfo {
    /// Index into [`World::materials`].
    material: u32,
    /// [`SurfaceHit::object`].
    object: u32,
    /// [`SurfaceHit::enclosure`].
    enclosure: f32,
    /// [`SurfaceHit::clear`].
    clear: f32,
}

/// The render-ready scene.
#[derive(Debug, Clone)]
pub struct World {
    /// Camera at the origin.
    pub camera: Camera,
    /// Colour of rays that hit nothing.
    pub background: Vec3A,
    /// Ambient light.
    pub ambient: Vec3A,
    /// Lights.
    pub lights: Vec<Light>,
    /// Materials.
    pub materials: Vec<Material>,
    /// The Cryptomatte id of each scene object ([`crate::cryptomatte::object_names`]).
    pub object_ids: Vec<u32>,
    /// The Cryptomatte id of each material.
    pub material_ids: Vec<u32>,
    triangles: Triangles,
    /// Material and enclosure of each triangle slot.
    triangle_info: Vec<SlotInfo>,
    shapes: Shapes,
    /// Material and enclosure of each shape slot.
    shape_info: Vec<SlotInfo>,
    planes: Vec<(Plane, SlotInfo)>,
    /// Where the world origin of the render sits in scene coordinates.
    pub origin: DVec3,
}

impl World {
    /// Builds the render form of `desc` for an image of `width × height`.
    pub fn build(desc: &SceneDesc, width: u32, height: u32) -> Result<World> {
        if desc.materials.len() > u32::MAX as usize {
            return Err(Error::Capacity { scene: desc.source.clone(), what: "too many materials".into() });
        }
        let origin = desc.camera.center;
        let mut g = gather(desc, DMat4::from_translation(-origin));
        let too_large =
            |_| Error::Capacity { scene: desc.source.clone(), what: "too many primitives for one BVH".into() };
        let triangles = Triangles::new(&g.triangles).map_err(too_large)?;
        // In input order, before the slots copy each triangle's info.
        for (info, clear) in g.triangle_info.iter_mut().zip(clear::clear_sides(&g.triangles)) {
            info.clear = clear;
        }
        let shapes = Shapes::new(&g.shapes).map_err(too_large)?;
        // Padding slots are never hit; any material index does for them.
        let info_of = |source: u32, info: &[SlotInfo]| info.get(source as usize).copied().unwrap_or_default();
        let triangle_info =
            (0..triangles.slots() as u32).map(|s| info_of(triangles.source(s), &g.triangle_info)).collect();
        let shape_info = (0..shapes.len() as u32).map(|s| info_of(shapes.source(s), &g.shape_info)).collect();
        Ok(World {
            camera: Camera::new(&desc.camera, width, height),
            background: desc.background.into(),
            ambient: desc.ambient.into(),
            lights: desc.lights.iter().map(|l| Light::new(l, origin)).collect(),
            materials: desc.materials.clone(),
            object_ids: crate::cryptomatte::object_names(desc).iter().map(|n| crate::cryptomatte::id_of(n)).collect(),
            material_ids: crate::cryptomatte::material_names(desc)
                .iter()
                .map(|n| crate::cryptomatte::id_of(n))
                .collect(),
            triangles,
            triangle_info,
            shapes,
            shape_info,
            planes: g.planes,
            origin,
        })
    }

    /// Number of bounded primitives (triangles and spheres).
    pub fn primitive_count(&self) -> usize {
        self.triangles.triangle_count() + self.shapes.len()
    }

    /// Number of planes.
    pub fn plane_count(&self) -> usize {
        self.planes.len()
    }

    /// True if the world uses a BVH.
    pub fn has_bvh(&self) -> bool {
        self.triangles.has_bvh() || self.shapes.has_bvh()
    }

    /// The triangles as traced (for statistics and benchmarks).
    pub fn triangles(&self) -> &Triangles {
        &self.triangles
    }

    /// The box around every bounded primitive (camera-relative).
    pub fn bounds(&self) -> Aabb {
        self.triangles.bounds().union(self.shapes.bounds())
    }

    /// The nearest hit in `(t_min, t_max)`. Triangles win ties with shapes, shapes
    /// with planes, so the answer is the same however the primitives are stored.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        let triangle = if self.triangles.is_empty() { None } else { self.triangles.closest(ray, t_min, t_max) };
        self.intersect_beyond(ray, t_min, t_max, triangle)
    }

    /// [`World::intersect`] for each of up to [`PACKET`] rays sharing `t_min` (`out[i]`
    /// for `rays[i]`; camera rays): the triangles are traced as a packet, which finds
    /// the hits single rays find, bit for bit ([`Triangles::closest_packet`]), and the
    /// rest of the scene ray by ray, so every answer is [`World::intersect`]'s.
    pub fn intersect_packet(&self, rays: &[Ray], t_min: f32, t_max: f32, out: &mut [Option<SurfaceHit>]) {
        let n = rays.len().min(out.len()).min(PACKET);
        let mut triangles = [None; PACKET];
        if !self.triangles.is_empty() {
            self.triangles.closest_packet(&rays[..n], t_min, t_max, &mut triangles[..n]);
        }
        for ((ray, hit), triangle) in rays.iter().zip(out.iter_mut()).zip(triangles).take(n) {
            *hit = self.intersect_beyond(ray, t_min, t_max, triangle);
        }
    }

    /// The rest of [`World::intersect`] once the triangles' nearest hit is known.
    #[inline]
    fn intersect_beyond(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        triangle: Option<TriangleSlotHit>,
    ) -> Option<SurfaceHit> {
        let mut t_far = triangle.map_or(t_max, |h| h.hit.t);
        let mut shape = None;
        if !self.shapes.is_empty() {
            shape = self.shapes.closest(ray, t_min, t_far);
            if let Some((t, _)) = shape {
                t_far = t;
            }
        }
        let mut plane_hit = None;
        for (i, (plane, _)) in self.planes.iter().enumerate() {
            if let Some(t) = plane.intersect(ray, t_min, t_far) {
                t_far = t;
                plane_hit = Some(i);
            }
        }
        if let Some(i) = plane_hit {
            let (plane, info) = &self.planes[i];
            let p = ray.at(t_far);
            let point = p - plane.normal * (plane.normal.dot(p) - plane.offset);
            let (material, object) = (info.material, info.object);
            return Some(SurfaceHit {
                t: t_far,
                point,
                normal: plane.normal,
                material,
                object,
                enclosure: 0.0,
                clear: 0.0,
            });
        }
        if let Some((t, slot)) = shape {
            let (point, normal) = match self.shapes.shape(slot) {
                Shape::Sphere(s) => {
                    let p = s.project(ray.at(t));
                    (p, s.normal_at(p))
                }
                Shape::Instanced(s) => s.surface(ray, t),
            };
            let SlotInfo { material, object, enclosure, .. } = self.shape_info[slot as usize];
            return Some(SurfaceHit { t, point, normal, material, object, enclosure, clear: 0.0 });
        }
        let h = triangle?;
        let tri = self.triangles.triangle(h.slot);
        let SlotInfo { material, object, enclosure, clear } = self.triangle_info[h.slot as usize];
        Some(SurfaceHit {
            t: h.hit.t,
            point: tri.point(h.hit.b1, h.hit.b2),
            normal: tri.normal().normalize_or(Vec3A::Z),
            material,
            object,
            enclosure,
            clear,
        })
    }

    /// [`World::intersect`], the triangles left out when `skip_triangles`.
    #[inline]
    pub fn intersect_skipping(&self, ray: &Ray, t_min: f32, t_max: f32, skip_triangles: bool) -> Option<SurfaceHit> {
        if skip_triangles { self.intersect_beyond(ray, t_min, t_max, None) } else { self.intersect(ray, t_min, t_max) }
    }

    /// [`World::occluded_hinted`], the triangles left out when `skip_triangles`.
    #[inline(always)]
    pub fn occluded_skipping(&self, ray: &Ray, t_min: f32, t_max: f32, hint: &mut u32, skip_triangles: bool) -> bool {
        if skip_triangles {
            self.occluded_by_planes_or_shapes(ray, t_min, t_max)
        } else {
            self.occluded_hinted(ray, t_min, t_max, hint)
        }
    }

    /// True if a plane or a shape lies on the ray in `(t_min, t_max)`: the part of every
    /// occlusion query that does not depend on the triangles.
    #[inline(always)]
    fn occluded_by_planes_or_shapes(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.planes.iter().any(|(plane, _)| plane.intersect(ray, t_min, t_max).is_some())
            || (!self.shapes.is_empty() && self.shapes.occluded(ray, t_min, t_max))
    }

    /// True if anything lies on the ray in `(t_min, t_max)` (shadow rays).
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.occluded_by_planes_or_shapes(ray, t_min, t_max)
            || (!self.triangles.is_empty() && self.triangles.occluded(ray, t_min, t_max))
    }

    /// The same world with no surface marked as enclosing a volume or as clear on a
    /// side, so that every ray is traced against every primitive (what tests compare
    /// the shortcuts against).
    pub fn without_shortcuts(mut self) -> World {
        for info in self.triangle_info.iter_mut().chain(self.shape_info.iter_mut()) {
            info.enclosure = 0.0;
            info.clear = 0.0;
        }
        self
    }

    /// Number of triangles with no triangle on one side ([`crate::world::clear`]).
    pub fn clear_triangle_count(&self) -> usize {
        self.triangles_where(|info| info.clear != 0.0)
    }

    /// Number of primitives marked as bounding a closed volume that holds no light.
    pub fn enclosing_primitive_count(&self) -> usize {
        self.triangles_where(|info| info.enclosure != 0.0)
            + self.shape_info.iter().filter(|i| i.enclosure != 0.0).count()
    }

    /// Number of input triangles whose slot information passes `test`, each counted
    /// once (a cut triangle has several slots, padding has none).
    fn triangles_where(&self, test: impl Fn(&SlotInfo) -> bool) -> usize {
        let mut passes = vec![false; self.triangles.triangle_count()];
        for (slot, info) in self.triangle_info.iter().enumerate() {
            if let Some(passes) = passes.get_mut(self.triangles.source(slot as u32) as usize) {
                *passes |= test(info);
            }
        }
        passes.iter().filter(|&&p| p).count()
    }

    /// [`World::occluded`] with a per-light hint of the triangle block that blocked the
    /// previous shadow ray (see [`Triangles::occluded_hinted`]); same answer, fewer tests
    /// for coherent rays. Inlined into the shading of every bounce-limit count: left to
    /// the compiler, it stayed a call once there were two.
    #[inline(always)]
    pub fn occluded_hinted(&self, ray: &Ray, t_min: f32, t_max: f32, hint: &mut u32) -> bool {
        (!self.triangles.is_empty() && self.triangles.occluded_hinted(ray, t_min, t_max, hint))
            || self.occluded_by_planes_or_shapes(ray, t_min, t_max)
    }
}
