//! Packets: up to [`PACKET`] coherent rays (camera rays of neighbouring pixels, shadow
//! rays towards one light) traced through a [`Bvh4`] together.
//!
//! A node is tested once for the whole packet with interval arithmetic: the rays'
//! origins and reciprocal directions are bounded per axis, and the slab distances of
//! every corner of those bounds give a lower bound of every ray's entry distance and
//! an upper bound of every ray's exit distance. Rounding is monotone, so for each ray
//! `fl((b − o)·inv)` lies between the corners' values: a box any ray of the packet
//! enters (by its own single-ray test, [`BoxRay`]) is never culled. The leaves under a
//! node are then tested ray by ray, each after that ray's own box test, with the very
//! leaf tests of single rays; the closest hit is decided by distance and input order
//! (see `triangles`), not by the order leaves are met in, so every ray finds the same
//! hit, bit for bit, as when traced alone.
//!
//! Packets whose rays do not agree on the sign of each direction component (so that
//! they would enter boxes through different sides) are traced ray by ray by the caller.

use super::bvh4::{BoxRay, Bvh4, FAR_SCALE, Node4, Stack, is_leaf, leaf_count, leaf_first, overlap};
use crate::geometry::Ray;
use glam::{Vec3A, Vec4};

/// Most rays in a packet.
pub const PACKET: usize = 16;

/// The per-axis bounds of a packet's origins and reciprocal directions.
pub(super) struct PacketBox {
    origin_lo: [Vec4; 3],
    origin_hi: [Vec4; 3],
    inv_lo: [Vec4; 3],
    inv_hi: [Vec4; 3],
    near: [usize; 3],
    t_min: Vec4,
}

impl PacketBox {
    /// The bounds of `rays` (each ray's values those of [`BoxRay::new`]), or `None` if
    /// they enter boxes through different sides (or there are none).
    pub(super) fn new(rays: &[Ray], t_min: f32) -> Option<PacketBox> {
        let first = rays.first()?;
        let (inv, negative) = BoxRay::reciprocal(first.dir);
        let (mut origin_lo, mut origin_hi, mut inv_lo, mut inv_hi) = (first.origin, first.origin, inv, inv);
        for ray in &rays[1..] {
            let (inv, other) = BoxRay::reciprocal(ray.dir);
            if other != negative {
                return None;
            }
            (origin_lo, origin_hi) = (origin_lo.min(ray.origin), origin_hi.max(ray.origin));
            (inv_lo, inv_hi) = (inv_lo.min(inv), inv_hi.max(inv));
        }
        let splat = |v: Vec3A| [Vec4::splat(v.x), Vec4::splat(v.y), Vec4::splat(v.z)];
        Some(PacketBox {
            origin_lo: splat(origin_lo),
            origin_hi: splat(origin_hi),
            inv_lo: splat(inv_lo),
            inv_hi: splat(inv_hi),
            near: [negative & 1, (negative >> 1) & 1, (negative >> 2) & 1],
            t_min: Vec4::splat(t_min),
        })
    }

    /// Lower bounds of the rays' entry distances into the four child boxes, and the
    /// mask of the boxes that some ray may enter within `(t_min, t_max)`.
    #[inline(always)]
    fn enter(&self, node: &Node4, t_max: f32) -> ([f32; 4], u32) {
        let b = &node.bounds;
        let slab = |axis: usize| {
            let (near, far) = (b[self.near[axis] & 1][axis], b[(self.near[axis] ^ 1) & 1][axis]);
            let (lo, hi) = (self.inv_lo[axis], self.inv_hi[axis]);
            let (n0, n1) = (near - self.origin_hi[axis], near - self.origin_lo[axis]);
            let (f0, f1) = (far - self.origin_hi[axis], far - self.origin_lo[axis]);
            let entry = (n0 * lo).min(n0 * hi).min(n1 * lo).min(n1 * hi);
            let exit = (f0 * lo).max(f0 * hi).max(f1 * lo).max(f1 * hi);
            (entry, exit)
        };
        let (x, y, z) = (slab(0), slab(1), slab(2));
        overlap(x, y, z, self.t_min, t_max)
    }
}

/// The packet's rays as the single-ray slab test takes them, made when the packet first
/// reaches a leaf: packets that pass beside the mesh never need them.
pub(super) struct BoxRays<'r> {
    rays: &'r [Ray],
    t_min: f32,
    boxes: Option<[BoxRay; PACKET]>,
}

impl<'r> BoxRays<'r> {
    /// For up to [`PACKET`] of `rays` (the rest are ignored), intervals from `t_min`.
    pub(super) fn new(rays: &'r [Ray], t_min: f32) -> Self {
        BoxRays { rays: &rays[..rays.len().min(PACKET)], t_min, boxes: None }
    }

    #[inline(always)]
    fn get(&mut self) -> &[BoxRay] {
        let (rays, t_min) = (self.rays, self.t_min);
        let Some(last) = rays.len().checked_sub(1) else { return &[] };
        let boxes = self.boxes.get_or_insert_with(|| std::array::from_fn(|i| BoxRay::new(&rays[i.min(last)], t_min)));
        &boxes[..rays.len()]
    }
}

/// The closest-hit leaf test of a packet: [`super::bvh4::ClosestLeaves`] per ray.
pub(super) trait PacketClosest {
    /// Tests leaf items `first..first + count` for ray `ray`; returns the distance of
    /// a hit it accepted (at most `t_max`).
    fn test(&mut self, ray: usize, first: u32, count: u32, t_max: f32) -> Option<f32>;

    /// As [`super::bvh4::ClosestLeaves::prefetch`].
    #[inline(always)]
    fn prefetch(&self, _first: u32) {}
}

/// The any-hit leaf test of a packet.
pub(super) trait PacketAny {
    /// True if one of leaf items `first..first + count` blocks ray `ray`.
    fn test(&mut self, ray: usize, first: u32, count: u32) -> bool;

    /// As [`super::bvh4::ClosestLeaves::prefetch`].
    #[inline(always)]
    fn prefetch(&self, _first: u32) {}
}

/// Mask of the slots of `node` that hold leaves.
#[inline(always)]
fn leaf_slots(node: &Node4) -> u32 {
    (0..4).fold(0, |mask, slot| mask | ((is_leaf(node.child[slot]) as u32) << slot))
}

impl Bvh4 {
    /// Closest hits of a packet: `t_max[i]` is ray `i`'s interval end, shortened by
    /// every hit `leaves` accepts for it.
    pub(super) fn closest_packet(
        &self,
        packet: &PacketBox,
        rays: &mut BoxRays<'_>,
        t_max: &mut [f32],
        leaves: &mut impl PacketClosest,
    ) {
        let mut stack = Stack::<(u32, f32)>::new();
        let mut current = 0u32;
        let mut t_far = t_max.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        loop {
            // Leaves are tested from their parent, so `current` is always a node.
            let node = &self.nodes[current as usize];
            let (dist, mask) = packet.enter(node, t_far);
            self.prefetch_children_if_prefetching(node, mask, |first| leaves.prefetch(first));
            let leaf_mask = mask & leaf_slots(node);
            if leaf_mask != 0 {
                for (i, ray) in rays.get().iter().enumerate() {
                    let mut hit = ray.enter(node, t_max[i]).1 & leaf_mask;
                    while hit != 0 {
                        let reference = node.child[hit.trailing_zeros() as usize];
                        hit &= hit - 1;
                        if let Some(t) = leaves.test(i, leaf_first(reference), leaf_count(reference), t_max[i]) {
                            t_max[i] = t;
                        }
                    }
                }
                t_far = t_max.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            }
            // Inner children still reached, farthest first onto the stack.
            let mut inner = [(0u32, 0.0f32); 4];
            let mut n = 0;
            let mut rest = mask & !leaf_mask;
            while rest != 0 {
                let slot = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                if dist[slot] <= t_far * FAR_SCALE {
                    inner[n] = (node.child[slot], dist[slot]);
                    n += 1;
                }
            }
            inner[..n].sort_unstable_by(|a, b| b.1.total_cmp(&a.1));
            if n > 0 {
                for entry in &inner[..n - 1] {
                    stack.push(*entry);
                }
                current = inner[n - 1].0;
                continue;
            }
            loop {
                let Some((child, near)) = stack.pop() else { return };
                if near <= t_far * FAR_SCALE {
                    current = child;
                    break;
                }
            }
        }
    }

    /// Any-hit queries of a packet: sets `blocked[i]` for each ray `leaves` finds
    /// blocked within `t_max[i]`; stops when every ray is.
    pub(super) fn any_packet(
        &self,
        packet: &PacketBox,
        rays: &mut BoxRays<'_>,
        t_max: &[f32],
        blocked: &mut [bool],
        leaves: &mut impl PacketAny,
    ) {
        let t_far = t_max.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let mut open = blocked.iter().filter(|b| !**b).count();
        let mut stack = Stack::<u32>::new();
        let mut current = 0u32;
        loop {
            let node = &self.nodes[current as usize];
            let (_, mask) = packet.enter(node, t_far);
            self.prefetch_children_if_prefetching(node, mask, |first| leaves.prefetch(first));
            let leaf_mask = mask & leaf_slots(node);
            if leaf_mask != 0 {
                for (i, ray) in rays.get().iter().enumerate() {
                    let mut hit = if blocked[i] { 0 } else { ray.enter(node, t_max[i]).1 & leaf_mask };
                    while hit != 0 {
                        let reference = node.child[hit.trailing_zeros() as usize];
                        hit &= hit - 1;
                        if leaves.test(i, leaf_first(reference), leaf_count(reference)) {
                            blocked[i] = true;
                            open -= 1;
                            hit = 0;
                        }
                    }
                }
                if open == 0 {
                    return;
                }
            }
            // Go on with the first inner child, the others stacked (three at most per
            // level, the bound the tree's stack size was checked against).
            let mut rest = mask & !leaf_mask;
            if rest != 0 {
                current = node.child[rest.trailing_zeros() as usize];
                rest &= rest - 1;
                while rest != 0 {
                    stack.push(node.child[rest.trailing_zeros() as usize]);
                    rest &= rest - 1;
                }
                continue;
            }
            let Some(next) = stack.pop() else { return };
            current = next;
        }
    }
}
