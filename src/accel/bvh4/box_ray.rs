//! The per-ray constants of the 4-wide slab test and the test itself.

use super::{FAR_SCALE, Node4};
use crate::geometry::Ray;
use glam::{Vec3A, Vec4};

/// The per-ray constants of the 4-wide slab test.
#[derive(Debug, Clone, Copy)]
pub struct BoxRay {
    pub(in crate::accel) origin: [Vec4; 3],
    pub(in crate::accel) inv_dir: [Vec4; 3],
    /// Per axis, the side of the boxes the ray enters through: 0 (lower) for positive
    /// directions, 1 for negative ones. Masked to one bit where used, so indexing the
    /// two sides needs no bounds check.
    pub(in crate::accel) near: [usize; 3],
    pub(in crate::accel) t_min: Vec4,
}

impl BoxRay {
    /// Precomputes the reciprocal direction. Zero components become ±10⁻²⁰ so that the
    /// slab test never multiplies 0 by ∞ (a NaN would silently skip a box).
    #[inline]
    pub fn new(ray: &Ray, t_min: f32) -> Self {
        let (inv, negative) = Self::reciprocal(ray.dir);
        BoxRay {
            origin: [Vec4::splat(ray.origin.x), Vec4::splat(ray.origin.y), Vec4::splat(ray.origin.z)],
            inv_dir: [Vec4::splat(inv.x), Vec4::splat(inv.y), Vec4::splat(inv.z)],
            near: [negative & 1, (negative >> 1) & 1, (negative >> 2) & 1],
            t_min: Vec4::splat(t_min),
        }
    }

    /// The reciprocal of `dir` as the slab test takes it, and the mask of its negative
    /// components (bit i for axis i).
    #[inline(always)]
    pub(in crate::accel) fn reciprocal(dir: Vec3A) -> (Vec3A, usize) {
        let tiny = Vec3A::splat(1e-20);
        let inv = Vec3A::select(dir.abs().cmplt(tiny), tiny.copysign(dir), dir).recip();
        (inv, inv.cmplt(Vec3A::ZERO).bitmask() as usize)
    }

    /// Entry distances into the four child boxes and the mask of those that overlap
    /// `(t_min, t_max)`.
    #[inline(always)]
    pub(in crate::accel) fn enter(&self, node: &Node4, t_max: f32) -> ([f32; 4], u32) {
        let b = &node.bounds;
        let slab = |axis: usize| {
            let (near, far) = (&b[self.near[axis] & 1][axis], &b[(self.near[axis] ^ 1) & 1][axis]);
            ((*near - self.origin[axis]) * self.inv_dir[axis], (*far - self.origin[axis]) * self.inv_dir[axis])
        };
        let (x, y, z) = (slab(0), slab(1), slab(2));
        overlap(x, y, z, self.t_min, t_max)
    }
}

/// The entry distances into four boxes from their slabs' `(entry, exit)` distances on
/// each axis, and the mask of the boxes whose interval overlaps `(t_min, t_max)`; the
/// exit is widened by [`FAR_SCALE`]. Shared by single rays and packets.
#[inline(always)]
pub(in crate::accel) fn overlap(
    (x0, x1): (Vec4, Vec4),
    (y0, y1): (Vec4, Vec4),
    (z0, z1): (Vec4, Vec4),
    t_min: Vec4,
    t_max: f32,
) -> ([f32; 4], u32) {
    let near = x0.max(y0).max(z0).max(t_min);
    let far = x1.min(y1).min(z1).min(Vec4::splat(t_max)) * FAR_SCALE;
    (near.to_array(), near.cmple(far).bitmask())
}
