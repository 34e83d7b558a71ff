//! Rays and the render-time primitives (f32, camera-relative): triangles with a
//! watertight test (also four at a time), spheres with a cancellation-free quadratic,
//! planes, boxes.

mod aabb;
mod sphere;
mod triangle;
mod triangle4;

pub use aabb::Aabb;
pub use sphere::{InstancedSphere, Sphere};
pub use triangle::{RayPre, Triangle, TriangleHit};
pub use triangle4::{Hit4, RayPre4, Triangle4};

use glam::Vec3A;

/// A ray `origin + t·dir`. `dir` is unit for camera and secondary rays, so t is a
/// distance; object-space rays of instanced spheres keep the world t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3A,
    /// Where it goes.
    pub dir: Vec3A,
}

impl Ray {
    /// A ray from `origin` along `dir`.
    pub fn new(origin: Vec3A, dir: Vec3A) -> Self {
        Ray { origin, dir }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3A {
        self.origin + self.dir * t
    }
}

/// An infinite plane `normal·p = offset` (unit normal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vec3A,
    /// Signed distance from the origin along `normal`.
    pub offset: f32,
}

impl Plane {
    /// Ray parameter of the hit in `(t_min, t_max)`, if any.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let denom = self.normal.dot(ray.dir);
        if denom == 0.0 {
            return None;
        }
        let t = (self.offset - self.normal.dot(ray.origin)) / denom;
        (t > t_min && t < t_max).then_some(t)
    }
}

/// How far to move a ray's origin off a surface at `p` so that it cannot hit that
/// surface again: 64 ulps of the point's largest coordinate. It scales with the
/// point's magnitude, so the same scene scaled by 10⁻⁴ or 10⁴ (or moved, given
/// camera-relative coordinates) gets the same relative offset; a fixed ε (the
/// course's 10⁻⁴) is too large at small scales and too small at large ones.
#[inline]
pub fn surface_offset(p: Vec3A) -> f32 {
    const RELATIVE: f32 = 1.0 / (1 << 18) as f32;
    p.abs().max_element() * RELATIVE + 1e-30
}

/// A ray leaving the surface at `p` (geometric normal `n`) along `dir`, its origin
/// pushed to the side of the surface that `dir` points to.
#[inline]
pub fn spawn_ray(p: Vec3A, n: Vec3A, dir: Vec3A) -> Ray {
    let offset = surface_offset(p);
    let side = if dir.dot(n) >= 0.0 { offset } else { -offset };
    Ray::new(p + n * side, dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_hit_distance() {
        let plane = Plane { normal: Vec3A::Y, offset: -2.0 };
        let ray = Ray::new(Vec3A::ZERO, -Vec3A::Y);
        assert_eq!(plane.intersect(&ray, 0.0, f32::INFINITY), Some(2.0));
        assert_eq!(plane.intersect(&ray, 0.0, 1.0), None);
        let parallel = Ray::new(Vec3A::ZERO, Vec3A::X);
        assert_eq!(plane.intersect(&parallel, 0.0, f32::INFINITY), None);
    }

    #[test]
    fn spawned_ray_leaves_the_surface_on_the_side_it_travels() {
        for scale in [1e-4f32, 1.0, 1e4] {
            let p = Vec3A::new(3.0, 0.0, -7.0) * scale;
            let up = spawn_ray(p, Vec3A::Y, Vec3A::new(0.0, 1.0, 1.0).normalize());
            let down = spawn_ray(p, Vec3A::Y, Vec3A::new(0.0, -1.0, 1.0).normalize());
            assert!(up.origin.y > 0.0 && down.origin.y < 0.0);
            assert!(up.origin.y < 1e-5 * scale * 7.0);
        }
    }
}
