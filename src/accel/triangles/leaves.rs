//! The leaf tests that traversal runs on a `Triangles` set's blocks: closest hit and
//! any hit, for single rays and, one per ray, for packets.

use super::TriangleSlotHit;
use crate::accel::bvh4::{AnyLeaves, ClosestLeaves};
use crate::accel::packet::{PACKET, PacketAny, PacketClosest};
use crate::geometry::{Ray, RayPre4, Triangle4};

/// The closest-hit leaf test: a named type rather than a closure so that it is
/// inlined into the traversal loop (the per-ray constants then stay put).
pub(super) struct Closest<'a> {
    pub(super) blocks: &'a [Triangle4],
    pub(super) sources: &'a [u32],
    pub(super) pre: RayPre4,
    pub(super) t_min: f32,
    /// The nearest hit so far.
    pub(super) best: Option<TriangleSlotHit>,
}

impl ClosestLeaves for Closest<'_> {
    #[inline(always)]
    fn test(&mut self, first: u32, count: u32, t_max: f32) -> Option<f32> {
        let mut accepted = None;
        for block in first..first + count {
            let Some(tri4) = self.blocks.get(block as usize) else { break };
            let hits = tri4.intersect(&self.pre, self.t_min);
            // Equal distances compete on the input order, so ties are only possible
            // once there is a best hit.
            let mut lanes = if self.best.is_some() { hits.at_most(t_max) } else { hits.below(t_max) };
            while lanes != 0 {
                let lane = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                let hit = hits.lane(lane);
                let slot = block * 4 + lane as u32;
                if self.best.is_none_or(|b| hit.t < b.hit.t || (hit.t == b.hit.t && self.first(slot, b.slot))) {
                    self.best = Some(TriangleSlotHit { hit, slot });
                    accepted = Some(hit.t);
                }
            }
        }
        accepted
    }

    #[inline(always)]
    fn prefetch(&self, first: u32) {
        prefetch_block(self.blocks, first);
    }
}

/// Starts loading block `first`.
#[inline(always)]
fn prefetch_block(blocks: &[Triangle4], first: u32) {
    if let Some(block) = blocks.get(first as usize) {
        block.prefetch();
    }
}

impl Closest<'_> {
    /// True if the triangle in `slot` came before the one in `other` in the input.
    #[inline]
    fn first(&self, slot: u32, other: u32) -> bool {
        let source = |s: u32| self.sources.get(s as usize).copied().unwrap_or(u32::MAX);
        source(slot) < source(other)
    }
}

/// A packet's leaf tests, one per ray (`L` is [`Closest`] or [`Any`]). A ray's triangle
/// constants are made when it first reaches a leaf: many rays of a packet never do (they
/// pass beside the mesh, or only their neighbours' boxes took the packet there).
/// Measured: README, "Lazy per-ray constants".
pub(super) struct PerRay<'r, L> {
    rays: &'r [Ray],
    /// Ray i's test.
    pub(super) leaves: [L; PACKET],
    /// Bit i: `leaves[i]` holds ray i's constants.
    ready: u32,
}

/// A leaf test that holds its ray's triangle constants.
pub(super) trait WithPre {
    fn set_pre(&mut self, pre: RayPre4);
}

impl WithPre for Closest<'_> {
    fn set_pre(&mut self, pre: RayPre4) {
        self.pre = pre;
    }
}

impl WithPre for Any<'_> {
    fn set_pre(&mut self, pre: RayPre4) {
        self.pre = Some(pre);
    }
}

impl<'r, L: WithPre> PerRay<'r, L> {
    /// The tests for `rays` (at least one, at most [`PACKET`]), each made by `leaf` from
    /// some ray's constants; only the first ray's are its own yet.
    pub(super) fn new(rays: &'r [Ray], leaf: impl Fn(RayPre4) -> L) -> Self {
        let first = RayPre4::new(&rays[0]);
        PerRay { rays, leaves: std::array::from_fn(|_| leaf(first)), ready: 1 }
    }

    /// Ray `ray`'s test, its constants made if they were not yet.
    #[inline(always)]
    fn leaf(&mut self, ray: usize) -> Option<&mut L> {
        let i = ray % PACKET;
        if self.ready & (1 << i) == 0 {
            self.leaves[i].set_pre(RayPre4::new(self.rays.get(i)?));
            self.ready |= 1 << i;
        }
        Some(&mut self.leaves[i])
    }
}

impl PacketClosest for PerRay<'_, Closest<'_>> {
    #[inline(always)]
    fn test(&mut self, ray: usize, first: u32, count: u32, t_max: f32) -> Option<f32> {
        self.leaf(ray)?.test(first, count, t_max)
    }

    #[inline(always)]
    fn prefetch(&self, first: u32) {
        prefetch_block(self.leaves[0].blocks, first);
    }
}

impl PacketAny for PerRay<'_, Any<'_>> {
    #[inline(always)]
    fn test(&mut self, ray: usize, first: u32, count: u32) -> bool {
        self.leaf(ray).is_some_and(|leaf| leaf.test(first, count))
    }

    #[inline(always)]
    fn prefetch(&self, first: u32) {
        prefetch_block(self.leaves[0].blocks, first);
    }
}

/// The any-hit leaf test.
pub(super) struct Any<'a> {
    pub(super) blocks: &'a [Triangle4],
    /// The ray, for its triangle constants.
    pub(super) ray: &'a Ray,
    /// The ray's triangle constants, made at its first leaf: most shadow rays that
    /// reach a mesh's tree pass beside its boxes (the gem's: 1.0M of 1.8M, the bars':
    /// 2.2M of 2.7M), and making them is about 40 instructions. For closest hits the
    /// same laziness cost more than it saved (the gem +6 %: README, "Shadow rays make
    /// their triangle constants at their first leaf").
    pub(super) pre: Option<RayPre4>,
    pub(super) t_min: f32,
    pub(super) t_max: f32,
    /// The block that blocked the ray, once one has.
    pub(super) found: Option<u32>,
}

impl AnyLeaves for Any<'_> {
    #[inline(always)]
    fn test(&mut self, first: u32, count: u32) -> bool {
        // A loop rather than `Iterator::position`, which the compiler kept as a call per
        // leaf (the gem's shadow rays: 1.4M calls, 148 instructions each).
        let Any { blocks, ray, pre, t_min, t_max, found } = self;
        let pre = pre.get_or_insert_with(|| RayPre4::new(ray));
        let blocks = blocks.get(first as usize..(first + count) as usize).unwrap_or_default();
        *found = None;
        for (block, index) in blocks.iter().zip(first..) {
            if block.intersect(pre, *t_min).below(*t_max) != 0 {
                *found = Some(index);
                return true;
            }
        }
        false
    }

    #[inline(always)]
    fn prefetch(&self, first: u32) {
        prefetch_block(self.blocks, first);
    }
}
