//! The render-ready scene: f32 primitives in camera-relative world space, transforms
//! baked where they can be, and a BVH only when the scene is big enough to pay for it.
//!
//! Rebuilding around the camera (subtracting its centre in f64 before rounding to f32)
//! is what lets a scene a million units from the origin render like one at it.

pub mod camera;
pub mod enclosure;
pub mod light;

use crate::accel::{PACKET, Shape, Shapes, TriangleSlotHit, Triangles};
use crate::error::{Error, Result};
use crate::geometry::{Aabb, InstancedSphere, Plane, Ray, Sphere, Triangle};
use crate::scene::{Material, SceneDesc, Shape as SceneShape};
use camera::Camera;
use glam::{Affine3A, DAffine3, DMat3, DMat4, DVec3, Mat3A, Vec3A};
use light::Light;
use std::collections::HashMap;
use std::sync::Arc;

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
}

impl SurfaceHit {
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

/// The world-space primitives of a scene before they are put in BVH order.
#[derive(Default)]
struct Gathered {
    triangles: Vec<Triangle>,
    triangle_info: Vec<SlotInfo>,
    shapes: Vec<Shape>,
    shape_info: Vec<SlotInfo>,
    planes: Vec<(Plane, SlotInfo)>,
}

/// True if `m` is a rotation times a uniform scale (so a sphere stays a sphere).
fn similarity_scale(m: &DMat3) -> Option<f64> {
    let (x, y, z) = (m.x_axis, m.y_axis, m.z_axis);
    let s = x.length();
    let tol = 1e-9 * s * s;
    let orthogonal = x.dot(y).abs() < tol && y.dot(z).abs() < tol && z.dot(x).abs() < tol;
    let equal = (y.length() - s).abs() < 1e-9 * s && (z.length() - s).abs() < 1e-9 * s;
    (orthogonal && equal).then_some(s)
}

fn to_f32(v: DVec3) -> Vec3A {
    v.as_vec3a()
}

impl World {
    /// Builds the render form of `desc` for an image of `width × height`.
    pub fn build(desc: &SceneDesc, width: u32, height: u32) -> Result<World> {
        if desc.materials.len() > u32::MAX as usize {
            return Err(Error::Capacity { scene: desc.source.clone(), what: "too many materials".into() });
        }
        let origin = desc.camera.center;
        let g = gather(desc, DMat4::from_translation(-origin));
        let too_large =
            |_| Error::Capacity { scene: desc.source.clone(), what: "too many primitives for one BVH".into() };
        let triangles = Triangles::new(&g.triangles).map_err(too_large)?;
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
            return Some(SurfaceHit { t: t_far, point, normal: plane.normal, material, object, enclosure: 0.0 });
        }
        if let Some((t, slot)) = shape {
            let (point, normal) = match self.shapes.shape(slot) {
                Shape::Sphere(s) => {
                    let p = s.project(ray.at(t));
                    (p, s.normal_at(p))
                }
                Shape::Instanced(s) => s.surface(ray, t),
            };
            let SlotInfo { material, object, enclosure } = self.shape_info[slot as usize];
            return Some(SurfaceHit { t, point, normal, material, object, enclosure });
        }
        let h = triangle?;
        let tri = self.triangles.triangle(h.slot);
        let SlotInfo { material, object, enclosure } = self.triangle_info[h.slot as usize];
        Some(SurfaceHit {
            t: h.hit.t,
            point: tri.point(h.hit.b1, h.hit.b2),
            normal: tri.normal().normalize_or(Vec3A::Z),
            material,
            object,
            enclosure,
        })
    }

    /// True if anything lies on the ray in `(t_min, t_max)` (shadow rays).
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.planes.iter().any(|(plane, _)| plane.intersect(ray, t_min, t_max).is_some())
            || (!self.shapes.is_empty() && self.shapes.occluded(ray, t_min, t_max))
            || (!self.triangles.is_empty() && self.triangles.occluded(ray, t_min, t_max))
    }

    /// The same world with no surface marked as enclosing a volume, so that every
    /// shadow ray is traced (what tests compare the shortcut against).
    pub fn without_enclosures(mut self) -> World {
        for info in self.triangle_info.iter_mut().chain(self.shape_info.iter_mut()) {
            info.enclosure = 0.0;
        }
        self
    }

    /// Number of primitives marked as bounding a closed volume that holds no light.
    pub fn enclosing_primitive_count(&self) -> usize {
        // A cut triangle has several slots: counted once.
        let mut closed = vec![false; self.triangles.triangle_count()];
        for (slot, info) in self.triangle_info.iter().enumerate() {
            if let Some(closed) = closed.get_mut(self.triangles.source(slot as u32) as usize) {
                *closed |= info.enclosure != 0.0;
            }
        }
        closed.iter().filter(|&&c| c).count() + self.shape_info.iter().filter(|i| i.enclosure != 0.0).count()
    }

    /// [`World::occluded`] with a per-light hint of the triangle block that blocked the
    /// previous shadow ray (see [`Triangles::occluded_hinted`]); same answer, fewer tests
    /// for coherent rays. Inlined into the shading of every bounce-limit count: left to
    /// the compiler, it stayed a call once there were two.
    #[inline(always)]
    pub fn occluded_hinted(&self, ray: &Ray, t_min: f32, t_max: f32, hint: &mut u32) -> bool {
        (!self.triangles.is_empty() && self.triangles.occluded_hinted(ray, t_min, t_max, hint))
            || self.planes.iter().any(|(plane, _)| plane.intersect(ray, t_min, t_max).is_some())
            || (!self.shapes.is_empty() && self.shapes.occluded(ray, t_min, t_max))
    }
}

/// Bakes every object's transform (camera-relative) into world-space primitives.
fn gather(desc: &SceneDesc, relative: DMat4) -> Gathered {
    let mut g = Gathered::default();
    let lights = enclosure::point_lights(&desc.lights, desc.camera.center);
    let mut budget = enclosure::Budget::default();
    // Closedness is topology, the same for every instance of a mesh: sort its edges once.
    let mut closed: HashMap<usize, bool> = HashMap::new();
    for (index, object) in desc.objects.iter().enumerate() {
        let slot = SlotInfo { material: object.material as u32, object: index as u32, enclosure: 0.0 };
        let m = relative * object.world_from_object;
        let affine = DAffine3::from_mat4(m);
        match &object.shape {
            SceneShape::Sphere { center, radius } => {
                let (shape, enclosure) = sphere(&m, &affine, *center, *radius, &lights, &mut budget);
                g.shapes.push(shape);
                g.shape_info.push(SlotInfo { enclosure, ..slot });
            }
            SceneShape::Plane { normal, offset } => {
                // n·q = d with q = A⁻¹(p − t)  ⇔  (A⁻ᵀn)·p = d + (A⁻ᵀn)·t.
                let n = affine.matrix3.inverse().transpose() * *normal;
                let length = n.length();
                let d = (offset + n.dot(affine.translation)) / length;
                g.planes.push((Plane { normal: to_f32(n / length), offset: d as f32 }, slot));
            }
            SceneShape::Triangle { vertices } => {
                push_triangle(&mut g, slot, &affine, vertices);
            }
            SceneShape::Mesh(mesh) => {
                let first = g.triangles.len();
                let mut kept = 0;
                for tri in &mesh.triangles {
                    let vertices = tri.map(|i| mesh.vertices[i as usize]);
                    kept += usize::from(push_triangle(&mut g, slot, &affine, &vertices));
                }
                // A dropped sliver leaves a crack the watertight test does not cover.
                if kept == mesh.triangles.len()
                    && *closed
                        .entry(Arc::as_ptr(mesh) as usize)
                        .or_insert_with(|| enclosure::is_closed(&mesh.triangles))
                {
                    let sign = enclosure::mesh_sign(&g.triangles[first..], &lights, &mut budget) as f32;
                    g.triangle_info[first..].iter_mut().for_each(|info| info.enclosure = sign);
                }
            }
        }
    }
    g
}

/// A sphere under `m`: baked when `m` keeps it round, instanced otherwise; with its
/// [`SurfaceHit::enclosure`] (normals point outward, so +1 unless a light is inside or
/// `budget` cannot pay for the test).
fn sphere(
    m: &DMat4,
    affine: &DAffine3,
    center: DVec3,
    radius: f64,
    lights: &[DVec3],
    budget: &mut enclosure::Budget,
) -> (Shape, f32) {
    let inverse = affine.inverse();
    // In object space, where the sphere is round; a light on the surface counts as in.
    let may_hold_light = !budget.take(lights.len())
        || lights.iter().any(|&p| inverse.transform_point3(p).distance(center) <= radius * (1.0 + 1e-6));
    let enclosure = if may_hold_light { 0.0 } else { 1.0 };
    if let Some(scale) = similarity_scale(&affine.matrix3) {
        let baked = Sphere { center: to_f32(affine.transform_point3(center)), radius: (radius * scale) as f32 };
        return (Shape::Sphere(baked), enclosure);
    }
    let instanced = Shape::Instanced(InstancedSphere {
        sphere: Sphere { center: to_f32(center), radius: radius as f32 },
        object_from_world: Affine3A::from_mat4(DMat4::from(inverse).as_mat4()),
        world_from_object: Affine3A::from_mat4(m.as_mat4()),
        normal_to_world: Mat3A::from(inverse.matrix3.transpose().as_mat3()),
    });
    (instanced, enclosure)
}

/// Adds the triangle `v` under `m` unless it has no area; true if it was added.
fn push_triangle(g: &mut Gathered, slot: SlotInfo, m: &DAffine3, v: &[DVec3; 3]) -> bool {
    let mut world = v.map(|p| to_f32(m.transform_point3(p)));
    // A mirroring transform flips the cross product but not the course's normal
    // ((M⁻¹)ᵀ times the object normal): swap two corners to keep the course's side.
    if m.matrix3.determinant() < 0.0 {
        world.swap(1, 2);
    }
    let tri = Triangle { v: world };
    // Zero-area triangles can never be hit by the watertight test; drop them here.
    let kept = tri.normal().length_squared() > 0.0;
    if kept {
        g.triangles.push(tri);
        g.triangle_info.push(slot);
    }
    kept
}
