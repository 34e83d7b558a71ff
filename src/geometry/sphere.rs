//! Spheres, in world space or under an instance transform.
//!
//! The quadratic is solved without catastrophic cancellation (Haines et al.,
//! "Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems ch. 7):
//! the discriminant comes from the ray's closest approach to the centre, and the
//! smaller root from `c / q`, so a sphere far from the ray origin or a ray starting on
//! the surface loses no digits.

use super::{Aabb, Ray};
use glam::{Affine3A, Mat3A, Vec3A};

/// A sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3A,
    /// Radius, positive.
    pub radius: f32,
}

impl Sphere {
    /// Bounds.
    pub fn bounds(&self) -> Aabb {
        Aabb { min: self.center - Vec3A::splat(self.radius), max: self.center + Vec3A::splat(self.radius) }
    }

    /// The nearest root in `(t_min, t_max)`; `ray.dir` need not be unit.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let f = ray.origin - self.center;
        let a = ray.dir.length_squared();
        let b = -f.dot(ray.dir);
        let closest = f + ray.dir * (b / a);
        let r2 = self.radius * self.radius;
        let disc = a * (r2 - closest.length_squared());
        if !(disc >= 0.0) {
            return None;
        }
        let q = b + b.signum() * disc.sqrt();
        let c = f.length_squared() - r2;
        let (mut t0, mut t1) = if q == 0.0 { (0.0, 0.0) } else { (c / q, q / a) };
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0 > t_min && t0 < t_max {
            Some(t0)
        } else if t1 > t_min && t1 < t_max {
            Some(t1)
        } else {
            None
        }
    }

    /// Outward unit normal at surface point `p`.
    #[inline]
    pub fn normal_at(&self, p: Vec3A) -> Vec3A {
        (p - self.center).normalize_or(Vec3A::Z)
    }

    /// `p` moved onto the surface along the radius (removes the error of `o + t·d`).
    #[inline]
    pub fn project(&self, p: Vec3A) -> Vec3A {
        self.center + self.normal_at(p) * self.radius
    }
}

/// A sphere under a transform that is not a similarity (e.g. a non-uniform scale):
/// rays go into object space, where the sphere is round.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstancedSphere {
    /// The sphere in object space.
    pub sphere: Sphere,
    /// World → object (inverse of the instance transform).
    pub object_from_world: Affine3A,
    /// Object → world.
    pub world_from_object: Affine3A,
    /// Takes object normals to world normals: the inverse transpose.
    pub normal_to_world: Mat3A,
}

impl InstancedSphere {
    /// World bounds (the transformed object box's corners).
    pub fn bounds(&self) -> Aabb {
        let b = self.sphere.bounds();
        (0..8).fold(Aabb::EMPTY, |acc, i| {
            let corner = Vec3A::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            acc.grow(self.world_from_object.transform_point3a(corner))
        })
    }

    /// The ray in object space; its direction is not renormalised, so t is the world t.
    #[inline]
    pub fn object_ray(&self, ray: &Ray) -> Ray {
        Ray::new(
            self.object_from_world.transform_point3a(ray.origin),
            self.object_from_world.transform_vector3a(ray.dir),
        )
    }

    /// Nearest world-t root in `(t_min, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        self.sphere.intersect(&self.object_ray(ray), t_min, t_max)
    }

    /// World point on the surface and unit world normal for a hit at `t`.
    pub fn surface(&self, ray: &Ray, t: f32) -> (Vec3A, Vec3A) {
        let local = self.object_ray(ray);
        let p_object = self.sphere.project(local.at(t));
        let n = (self.normal_to_world * self.sphere.normal_at(p_object)).normalize_or(Vec3A::Z);
        (self.world_from_object.transform_point3a(p_object), n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_front_then_back_from_inside() {
        let s = Sphere { center: Vec3A::new(0.0, 0.0, -5.0), radius: 1.0 };
        let ray = Ray::new(Vec3A::ZERO, -Vec3A::Z);
        assert!((s.intersect(&ray, 0.0, f32::INFINITY).unwrap() - 4.0).abs() < 1e-6);
        let inside = Ray::new(Vec3A::new(0.0, 0.0, -5.0), Vec3A::Z);
        assert!((s.intersect(&inside, 0.0, f32::INFINITY).unwrap() - 1.0).abs() < 1e-6);
        assert!(s.intersect(&Ray::new(Vec3A::ZERO, Vec3A::Z), 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn far_tiny_sphere_keeps_its_digits() {
        // At 1e4 units a radius of 1e-2 loses everything with the textbook formula in f32.
        let s = Sphere { center: Vec3A::new(0.0, 0.0, -1e4), radius: 1e-2 };
        let t = s.intersect(&Ray::new(Vec3A::ZERO, -Vec3A::Z), 0.0, f32::INFINITY).unwrap();
        assert!((t - (1e4 - 1e-2)).abs() < 2e-3, "t = {t}");
    }

    #[test]
    fn instanced_sphere_keeps_world_t_and_normal() {
        let world_from_object = Affine3A::from_scale(glam::Vec3::new(2.0, 1.0, 1.0));
        let inst = InstancedSphere {
            sphere: Sphere { center: Vec3A::ZERO, radius: 1.0 },
            object_from_world: world_from_object.inverse(),
            world_from_object,
            normal_to_world: world_from_object.matrix3.inverse().transpose(),
        };
        let ray = Ray::new(Vec3A::new(5.0, 0.0, 0.0), -Vec3A::X);
        let t = inst.intersect(&ray, 0.0, f32::INFINITY).unwrap();
        assert!((t - 3.0).abs() < 1e-6);
        let (p, n) = inst.surface(&ray, t);
        assert!((p - Vec3A::new(2.0, 0.0, 0.0)).length() < 1e-6);
        assert!((n - Vec3A::X).length() < 1e-6);
    }
}
