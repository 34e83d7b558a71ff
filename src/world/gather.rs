//! Every object of a scene baked into camera-relative world-space primitives, with
//! what each slot needs for shading ([`SlotInfo`]).

use super::{SlotInfo, enclosure};
use crate::accel::Shape;
use crate::geometry::{InstancedSphere, Plane, Sphere, Triangle};
use crate::scene::{SceneDesc, Shape as SceneShape};
use glam::{Affine3A, DAffine3, DMat3, DMat4, DVec3, Mat3A, Vec3A};
use std::collections::HashMap;
use std::sync::Arc;

/// The world-space primitives of a scene before they are put in BVH order.
#[derive(Default)]
pub(super) struct Gathered {
    pub(super) triangles: Vec<Triangle>,
    pub(super) triangle_info: Vec<SlotInfo>,
    pub(super) shapes: Vec<Shape>,
    pub(super) shape_info: Vec<SlotInfo>,
    pub(super) planes: Vec<(Plane, SlotInfo)>,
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

/// Bakes every object's transform (camera-relative) into world-space primitives.
pub(super) fn gather(desc: &SceneDesc, relative: DMat4) -> Gathered {
    let mut g = Gathered::default();
    let lights = enclosure::point_lights(&desc.lights, desc.camera.center);
    let mut budget = enclosure::Budget::default();
    // Closedness is topology, the same for every instance of a mesh: sort its edges once.
    let mut closed: HashMap<usize, bool> = HashMap::new();
    for (index, object) in desc.objects.iter().enumerate() {
        let slot = SlotInfo { material: object.material as u32, object: index as u32, enclosure: 0.0, clear: 0.0 };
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
