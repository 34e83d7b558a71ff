//! Watertight ray–triangle intersection (Woop, Benthin and Wald, JCGT 2013): a ray
//! through a shared edge or vertex hits at least one of the triangles, so meshes
//! show no dots along their edges. Edge-function ties are redone in f64, as the
//! paper prescribes.

use super::{Aabb, Ray};
use glam::Vec3A;

/// A triangle by its corners; the geometric normal is `(v1−v0)×(v2−v0)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// The corners in order.
    pub v: [Vec3A; 3],
}

/// What the watertight test precomputes once per ray: the axis permutation that makes
/// the ray's largest direction component z, and the shear that maps the ray onto +z.
#[derive(Debug, Clone, Copy)]
pub struct RayPre {
    pub(super) kx: usize,
    pub(super) ky: usize,
    pub(super) kz: usize,
    pub(super) shear: Vec3A,
}

impl RayPre {
    /// The per-ray constants for `ray`.
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        // Arrays rather than `Vec3A` indexing: a runtime index into a glam vector is a
        // `match`, which made this setup a fifth of a short ray's cost.
        let a = ray.dir.abs().to_array();
        // Branch-free: random directions made these comparisons a mispredicted branch
        // per ray. kz is the largest component (x, then y, on ties, as before).
        let x_largest = (a[0] >= a[1]) & (a[0] >= a[2]);
        let kz = (!x_largest as usize) * (1 + (a[1] < a[2]) as usize);
        let d = ray.dir.to_array();
        // (kz + 1, kz + 2) mod 3, swapped for a negative dz to keep the winding.
        const NEXT: [[usize; 2]; 6] = [[1, 2], [2, 1], [2, 0], [0, 2], [0, 1], [1, 0]];
        let [kx, ky] = NEXT[(2 * kz + (d[kz] < 0.0) as usize) % 6];
        // One 4-wide division gives the same three quotients as three scalar ones.
        let shear = Vec3A::new(d[kx], d[ky], 1.0) / Vec3A::splat(d[kz]);
        RayPre { kx, ky, kz, shear }
    }
}

/// A triangle hit: the distance and the barycentric weights of `v1` and `v2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// Weight of `v1`.
    pub b1: f32,
    /// Weight of `v2`.
    pub b2: f32,
}

impl Triangle {
    /// Bounds of the three corners.
    pub fn bounds(&self) -> Aabb {
        Aabb::EMPTY.grow(self.v[0]).grow(self.v[1]).grow(self.v[2])
    }

    /// The unnormalised geometric normal.
    #[inline]
    pub fn normal(&self) -> Vec3A {
        (self.v[1] - self.v[0]).cross(self.v[2] - self.v[0])
    }

    /// The point at barycentric weights (more precise than `origin + t·dir`).
    #[inline]
    pub fn point(&self, b1: f32, b2: f32) -> Vec3A {
        self.v[0] * (1.0 - b1 - b2) + self.v[1] * b1 + self.v[2] * b2
    }

    /// The hit in `(t_min, t_max)`, if any.
    #[inline]
    pub fn intersect(&self, ray: &Ray, pre: &RayPre, t_min: f32, t_max: f32) -> Option<TriangleHit> {
        let (kx, ky, kz, s) = (pre.kx, pre.ky, pre.kz, pre.shear);
        let a = self.v[0] - ray.origin;
        let b = self.v[1] - ray.origin;
        let c = self.v[2] - ray.origin;
        let (ax, ay) = (a[kx] - s.x * a[kz], a[ky] - s.y * a[kz]);
        let (bx, by) = (b[kx] - s.x * b[kz], b[ky] - s.y * b[kz]);
        let (cx, cy) = (c[kx] - s.x * c[kz], c[ky] - s.y * c[kz]);
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        let straddles = |u: f32, v: f32, w: f32| (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0);
        // Both signs: a miss, also after the f64 redo (a nonzero f32 edge function has
        // the exact one's sign, rounding being monotonic), so ties are redone only when
        // the signs leave the hit open. The 4-wide test does the same.
        if straddles(u, v, w) {
            return None;
        }
        if u == 0.0 || v == 0.0 || w == 0.0 {
            u = (cx as f64 * by as f64 - cy as f64 * bx as f64) as f32;
            v = (ax as f64 * cy as f64 - ay as f64 * cx as f64) as f32;
            w = (bx as f64 * ay as f64 - by as f64 * ax as f64) as f32;
            if straddles(u, v, w) {
                return None;
            }
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t_scaled = s.z * (u * a[kz] + v * b[kz] + w * c[kz]);
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if !(t > t_min && t < t_max) {
            return None;
        }
        Some(TriangleHit { t, b1: v * inv_det, b2: w * inv_det })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Triangle {
        Triangle { v: [Vec3A::ZERO, Vec3A::X, Vec3A::Y] }
    }

    fn shoot(t: &Triangle, origin: Vec3A, dir: Vec3A) -> Option<TriangleHit> {
        let ray = Ray::new(origin, dir);
        t.intersect(&ray, &RayPre::new(&ray), 0.0, f32::INFINITY)
    }

    #[test]
    fn hit_has_distance_and_barycentrics() {
        let hit = shoot(&tri(), Vec3A::new(0.25, 0.5, 2.0), -Vec3A::Z).unwrap();
        assert!((hit.t - 2.0).abs() < 1e-6);
        assert!((hit.b1 - 0.25).abs() < 1e-6 && (hit.b2 - 0.5).abs() < 1e-6);
        // From behind too: the test is two-sided.
        assert!(shoot(&tri(), Vec3A::new(0.25, 0.5, -2.0), Vec3A::Z).is_some());
    }

    #[test]
    fn misses_outside_and_behind() {
        assert!(shoot(&tri(), Vec3A::new(0.75, 0.75, 1.0), -Vec3A::Z).is_none());
        assert!(shoot(&tri(), Vec3A::new(0.25, 0.25, 1.0), Vec3A::Z).is_none());
    }

    #[test]
    fn shared_edge_is_watertight() {
        // Two triangles sharing the diagonal of the unit square: rays along the
        // diagonal must hit at least one of them, at any offset along it.
        let a = Triangle { v: [Vec3A::ZERO, Vec3A::X, Vec3A::new(1.0, 1.0, 0.0)] };
        let b = Triangle { v: [Vec3A::ZERO, Vec3A::new(1.0, 1.0, 0.0), Vec3A::Y] };
        for i in 0..1000 {
            let s = i as f32 / 1000.0;
            // The ray meets z = 0 at (s, s): on the diagonal, never past its (1, 1) end
            // (the first version started at (s, s) and left the square for s > 0.77).
            let origin = Vec3A::new(0.7 * s, 0.7 * s, 3.0);
            let dir = Vec3A::new(0.1 * s, 0.1 * s, -1.0).normalize();
            let hits = shoot(&a, origin, dir).is_some() as u32 + shoot(&b, origin, dir).is_some() as u32;
            assert!(hits >= 1, "ray {i} slipped through the shared edge");
        }
    }

    #[test]
    fn degenerate_triangle_is_never_hit() {
        let flat = Triangle { v: [Vec3A::ZERO, Vec3A::X, Vec3A::X * 2.0] };
        assert!(shoot(&flat, Vec3A::new(0.5, 0.0, 1.0), -Vec3A::Z).is_none());
        let point = Triangle { v: [Vec3A::ONE; 3] };
        assert!(shoot(&point, Vec3A::new(1.0, 1.0, 2.0), -Vec3A::Z).is_none());
    }
}
