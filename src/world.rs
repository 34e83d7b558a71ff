//! The render-ready scene: f32 primitives in camera-relative world space, transforms
//! baked where they can be, and a BVH only when the scene is big enough to pay for it.
//!
//! Rebuilding around the camera (subtracting its centre in f64 before rounding to f32)
//! is what lets a scene a million units from the origin render like one at it.

use crate::accel::Bvh;
use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::geometry::{Aabb, InstancedSphere, Plane, Ray, RayPre, Sphere, Triangle};
use crate::light::Light;
use crate::scene::{Material, SceneDesc, Shape};
use glam::{Affine3A, DAffine3, DMat3, DMat4, DVec3, Mat3A, Vec3A};

/// Scenes with at most this many bounded primitives are tested one by one: a BVH
/// costs more than it saves there.
const BRUTE_FORCE_MAX: usize = 6;

/// A bounded primitive.
#[derive(Debug, Clone, Copy)]
enum Primitive {
    Triangle(Triangle),
    Sphere(Sphere),
    /// Index into [`World::instanced`].
    Instanced(u32),
}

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
    primitives: Vec<Primitive>,
    primitive_materials: Vec<u32>,
    instanced: Vec<InstancedSphere>,
    planes: Vec<(Plane, u32)>,
    bvh: Option<Bvh>,
    /// Where the world origin of the render sits in scene coordinates.
    pub origin: DVec3,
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
        let origin = desc.camera.center;
        let relative = DMat4::from_translation(-origin);
        let mut primitives = Vec::new();
        let mut primitive_materials = Vec::new();
        let mut instanced = Vec::new();
        let mut planes = Vec::new();
        for object in &desc.objects {
            let material = object.material as u32;
            let m = relative * object.world_from_object;
            let affine = DAffine3::from_mat4(m);
            match &object.shape {
                Shape::Sphere { center, radius } => {
                    if let Some(scale) = similarity_scale(&affine.matrix3) {
                        let sphere = Sphere {
                            center: to_f32(affine.transform_point3(*center)),
                            radius: (radius * scale) as f32,
                        };
                        primitives.push(Primitive::Sphere(sphere));
                    } else {
                        let world_from_object = Affine3A::from_mat4(m.as_mat4());
                        let inverse = affine.inverse();
                        instanced.push(InstancedSphere {
                            sphere: Sphere { center: to_f32(*center), radius: *radius as f32 },
                            object_from_world: Affine3A::from_mat4(DMat4::from(inverse).as_mat4()),
                            world_from_object,
                            normal_to_world: Mat3A::from(inverse.matrix3.transpose().as_mat3()),
                        });
                        primitives.push(Primitive::Instanced(instanced.len() as u32 - 1));
                    }
                    primitive_materials.push(material);
                }
                Shape::Plane { normal, offset } => {
                    // n·q = d with q = A⁻¹(p − t)  ⇔  (A⁻ᵀn)·p = d + (A⁻ᵀn)·t.
                    let n = affine.matrix3.inverse().transpose() * *normal;
                    let length = n.length();
                    let d = (offset + n.dot(affine.translation)) / length;
                    planes.push((Plane { normal: to_f32(n / length), offset: d as f32 }, material));
                }
                Shape::Triangle { vertices } => {
                    push_triangle(&mut primitives, &mut primitive_materials, material, &affine, vertices);
                }
                Shape::Mesh(mesh) => {
                    for tri in &mesh.triangles {
                        let vertices = tri.map(|i| mesh.vertices[i as usize]);
                        push_triangle(&mut primitives, &mut primitive_materials, material, &affine, &vertices);
                    }
                }
            }
        }
        if desc.materials.len() > u32::MAX as usize {
            return Err(Error::Settings("too many materials".into()));
        }
        let bvh = (primitives.len() > BRUTE_FORCE_MAX).then(|| {
            let bounds: Vec<Aabb> = primitives.iter().map(|p| bounds_of(p, &instanced)).collect();
            let (bvh, order) = Bvh::build(&bounds);
            primitives = order.iter().map(|&i| primitives[i as usize]).collect();
            primitive_materials = order.iter().map(|&i| primitive_materials[i as usize]).collect();
            bvh
        });
        Ok(World {
            camera: Camera::new(&desc.camera, width, height),
            background: desc.background.into(),
            ambient: desc.ambient.into(),
            lights: desc.lights.iter().map(|l| Light::new(l, origin)).collect(),
            materials: desc.materials.clone(),
            primitives,
            primitive_materials,
            instanced,
            planes,
            bvh,
            origin,
        })
    }

    /// Number of bounded primitives (triangles and spheres).
    pub fn primitive_count(&self) -> usize {
        self.primitives.len()
    }

    /// Number of planes.
    pub fn plane_count(&self) -> usize {
        self.planes.len()
    }

    /// True if the world uses a BVH.
    pub fn has_bvh(&self) -> bool {
        self.bvh.is_some()
    }

    /// The box around every bounded primitive (camera-relative).
    pub fn bounds(&self) -> Aabb {
        self.primitives.iter().fold(Aabb::EMPTY, |acc, p| acc.union(bounds_of(p, &self.instanced)))
    }

    #[inline(always)]
    fn hit_primitive(&self, index: u32, ray: &Ray, pre: &RayPre, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
        match &self.primitives[index as usize] {
            Primitive::Triangle(tri) => tri.intersect(ray, pre, t_min, t_max).map(|h| (h.t, h.b1, h.b2)),
            Primitive::Sphere(s) => s.intersect(ray, t_min, t_max).map(|t| (t, 0.0, 0.0)),
            Primitive::Instanced(i) => self.instanced[*i as usize].intersect(ray, t_min, t_max).map(|t| (t, 0.0, 0.0)),
        }
    }

    /// The nearest hit in `(t_min, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        let pre = RayPre::new(ray);
        let mut best: Option<(f32, u32, f32, f32)> = None;
        let mut t_far = t_max;
        let mut consider = |index: u32, t_far: f32| {
            let (t, b1, b2) = self.hit_primitive(index, ray, &pre, t_min, t_far)?;
            best = Some((t, index, b1, b2));
            Some(t)
        };
        match &self.bvh {
            Some(bvh) => {
                if let Some(t) = bvh.closest(ray, t_min, t_far, &mut consider) {
                    t_far = t;
                }
            }
            None => {
                for index in 0..self.primitives.len() as u32 {
                    if let Some(t) = consider(index, t_far) {
                        t_far = t;
                    }
                }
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
            let (plane, material) = &self.planes[i];
            let p = ray.at(t_far);
            let point = p - plane.normal * (plane.normal.dot(p) - plane.offset);
            return Some(SurfaceHit { t: t_far, point, normal: plane.normal, material: *material });
        }
        let (t, index, b1, b2) = best?;
        let material = self.primitive_materials[index as usize];
        let (point, normal) = match &self.primitives[index as usize] {
            Primitive::Triangle(tri) => (tri.point(b1, b2), tri.normal().normalize_or(Vec3A::Z)),
            Primitive::Sphere(s) => {
                let p = s.project(ray.at(t));
                (p, s.normal_at(p))
            }
            Primitive::Instanced(i) => self.instanced[*i as usize].surface(ray, t),
        };
        Some(SurfaceHit { t, point, normal, material })
    }

    /// True if anything lies on the ray in `(t_min, t_max)` (shadow rays).
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if self.planes.iter().any(|(plane, _)| plane.intersect(ray, t_min, t_max).is_some()) {
            return true;
        }
        let pre = RayPre::new(ray);
        let test = |index: u32| self.hit_primitive(index, ray, &pre, t_min, t_max).is_some();
        match &self.bvh {
            Some(bvh) => bvh.any(ray, t_min, t_max, test),
            None => (0..self.primitives.len() as u32).any(test),
        }
    }
}

fn push_triangle(
    primitives: &mut Vec<Primitive>,
    materials: &mut Vec<u32>,
    material: u32,
    m: &DAffine3,
    v: &[DVec3; 3],
) {
    let mut world = v.map(|p| to_f32(m.transform_point3(p)));
    // A mirroring transform flips the cross product but not the course's normal
    // ((M⁻¹)ᵀ times the object normal): swap two corners to keep the course's side.
    if m.matrix3.determinant() < 0.0 {
        world.swap(1, 2);
    }
    let tri = Triangle { v: world };
    // Zero-area triangles can never be hit by the watertight test; drop them here.
    if tri.normal().length_squared() > 0.0 {
        primitives.push(Primitive::Triangle(tri));
        materials.push(material);
    }
}

fn bounds_of(p: &Primitive, instanced: &[InstancedSphere]) -> Aabb {
    match p {
        Primitive::Triangle(t) => t.bounds(),
        Primitive::Sphere(s) => s.bounds(),
        Primitive::Instanced(i) => instanced[*i as usize].bounds(),
    }
}
