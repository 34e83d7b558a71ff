//! The 4-wide BVH: each node holds its four children's boxes as structure-of-arrays
//! `Vec4`s, so one slab test (SSE2 through glam) tests all four.
//!
//! A child reference is a node index, or (top bit set) a leaf: a run of up to 16 leaf
//! items (blocks of four triangles, or single shapes) that the caller tests. Closest-hit
//! traversal visits hit children nearest first and skips stacked ones that the
//! shortened interval no longer reaches; any-hit traversal stops at the first hit.

mod box_ray;
mod collapse;
mod stack;

use crate::geometry::Aabb;
pub use box_ray::BoxRay;
pub(super) use box_ray::overlap;
pub(super) use collapse::LeafSlots;
use glam::{Vec3A, Vec4};
pub(super) use stack::Stack;
use stack::{SHALLOW_STACK, SMALL_STACK, ShallowStack, TraversalStack};

/// Top bit of a child reference: a leaf.
const LEAF: u32 = 1 << 31;
/// Low bits of a leaf reference: item count − 1.
const COUNT_BITS: u32 = 4;
/// Most items one leaf can refer to.
const MAX_LEAF_ITEMS: u32 = 1 << COUNT_BITS;
/// Most leaf items a tree can address.
const MAX_ITEMS: u32 = (LEAF >> COUNT_BITS) - MAX_LEAF_ITEMS;
/// Traversal stack entries. Collapsing opens two binary levels per 4-wide node, so
/// the depth is at most half the binary tree's (≤ 64) plus one, and each level
/// pushes at most three entries; `Plan::finish` checks the bound.
pub(super) const STACK: usize = 128;

/// Far-side widening of the slab test (Ize 2013): rounding can never reject a box the
/// ray really crosses, which would break the triangles' watertightness.
pub(super) const FAR_SCALE: f32 = 1.000_000_4;

/// Trees whose nodes and leaf items take at most this many bytes are traversed without
/// prefetching: they stay in a core's first-level data cache (32 KiB on every x86-64
/// core of the last decade), where a prefetch only costs its instructions. The course's
/// meshes but the 1k bunny are this small; the 800 × 800 gem took 4.4 % fewer
/// instructions and 2 % less CPU time without (README, *Big meshes*). Bigger trees keep
/// it: at 4 000 triangles (237 KB) random rays took 1.5–9 % longer without.
pub const UNPREFETCHED_MAX_BYTES: usize = 32 << 10;

/// Four child boxes (`bounds[0]` lower x, y, z; `bounds[1]` upper) and their
/// references. Empty slots have inverted boxes, which no ray enters.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct Node4 {
    pub(super) bounds: [[Vec4; 3]; 2],
    pub(super) child: [u32; 4],
}

impl Node4 {
    const EMPTY: Node4 = Node4 { bounds: [[Vec4::INFINITY; 3], [Vec4::NEG_INFINITY; 3]], child: [0; 4] };

    /// Starts loading both of the node's cache lines. A hint only; nothing on other
    /// targets.
    #[inline(always)]
    fn prefetch(&self) {
        #[cfg(target_arch = "x86_64")]
        {
            safe_arch::prefetch_t0(self);
            safe_arch::prefetch_t0(&self.bounds[1][1]);
        }
    }

    fn set(&mut self, slot: usize, bounds: &Aabb, child: u32) {
        for axis in 0..3 {
            self.bounds[0][axis][slot] = bounds.min[axis];
            self.bounds[1][axis][slot] = bounds.max[axis];
        }
        self.child[slot] = child;
    }

    /// The box of child `slot` (what [`Node4::set`] stored).
    fn child_bounds(&self, slot: usize) -> Aabb {
        let corner = |side: usize| {
            Vec3A::new(self.bounds[side][0][slot], self.bounds[side][1][slot], self.bounds[side][2][slot])
        };
        Aabb { min: corner(0), max: corner(1) }
    }

    /// True if `slot` holds a child.
    fn used(&self, slot: usize) -> bool {
        self.bounds[0][0][slot] <= self.bounds[1][0][slot]
    }
}

/// The leaf test of a closest-hit traversal.
pub trait ClosestLeaves {
    /// Tests leaf items `first..first + count`; returns the distance of a hit it
    /// accepted (at most `t_max`), which becomes the traversal's new `t_max`.
    fn test(&mut self, first: u32, count: u32, t_max: f32) -> Option<f32>;

    /// Starts loading the leaf whose items begin at `first` (a hint: no result may
    /// depend on it).
    #[inline(always)]
    fn prefetch(&self, _first: u32) {}
}

/// The leaf test of an any-hit traversal.
pub trait AnyLeaves {
    /// True if any of leaf items `first..first + count` blocks the ray.
    fn test(&mut self, first: u32, count: u32) -> bool;

    /// As [`ClosestLeaves::prefetch`].
    #[inline(always)]
    fn prefetch(&self, _first: u32) {}
}

impl<F: FnMut(u32, u32, f32) -> Option<f32>> ClosestLeaves for F {
    #[inline(always)]
    fn test(&mut self, first: u32, count: u32, t_max: f32) -> Option<f32> {
        self(first, count, t_max)
    }
}

impl<F: FnMut(u32, u32) -> bool> AnyLeaves for F {
    #[inline(always)]
    fn test(&mut self, first: u32, count: u32) -> bool {
        self(first, count)
    }
}

/// Figures about a built tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BvhStats {
    /// 4-wide nodes.
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Longest root-to-leaf path in nodes.
    pub depth: usize,
    /// Bytes of node storage.
    pub bytes: usize,
}

/// A 4-wide bounding volume hierarchy over leaf items that the caller stores.
#[derive(Debug, Clone)]
pub struct Bvh4 {
    pub(super) nodes: Vec<Node4>,
    /// Most entries a traversal can stack: three per level (at most [`STACK`]).
    stack_need: usize,
    /// Whether traversal prefetches the children it enters ([`Bvh4::fit_prefetch`]).
    prefetch: bool,
}

/// Why a tree could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooLarge;

impl Bvh4 {
    /// Node, leaf and depth counts.
    pub fn stats(&self) -> BvhStats {
        let mut stats =
            BvhStats { nodes: self.nodes.len(), leaves: 0, depth: 0, bytes: std::mem::size_of_val(&self.nodes[..]) };
        let mut stack = vec![(0usize, 1usize)];
        while let Some((i, depth)) = stack.pop() {
            stats.depth = stats.depth.max(depth);
            let node = &self.nodes[i];
            for slot in (0..4).filter(|&s| node.used(s)) {
                match node.child[slot] {
                    r if r & LEAF != 0 => stats.leaves += 1,
                    r => stack.push((r as usize, depth + 1)),
                }
            }
        }
        stats
    }

    /// Decides whether traversal prefetches, for a tree whose leaf items take
    /// `item_bytes`: not when the tree and its items fit in [`UNPREFETCHED_MAX_BYTES`],
    /// unless the tree needs more than [`SMALL_STACK`] entries (deeper than five
    /// levels). So the traversal without prefetches always has the small stack, whose
    /// fewer entries to zero per ray saved 0.6–1.0 % of the gem's, the bars' and the
    /// seed lines' instructions; a tree that small and that deep is practically never
    /// built, and the rule saves a fourth copy of each loop.
    pub(super) fn fit_prefetch(&mut self, item_bytes: usize) {
        let bytes = std::mem::size_of_val(&self.nodes[..]) + item_bytes;
        self.prefetch = bytes > UNPREFETCHED_MAX_BYTES || self.stack_need > SMALL_STACK;
    }

    /// True if traversal prefetches the children it enters.
    pub fn prefetches(&self) -> bool {
        self.prefetch
    }

    /// Finds the nearest hit: `leaf` tests the leaves the ray reaches, nearest first.
    /// Returns the last distance it accepted.
    #[inline]
    pub fn closest(&self, ray: &BoxRay, t_max: f32, leaf: &mut impl ClosestLeaves) -> Option<f32> {
        // The prefetch decided per tree, not per node visit: a branch on the flag in the
        // loop cost the 1M meshes' closest-hit rays 3–5 % more instructions. A tree
        // deeper than the small stack holds always prefetches (`fit_prefetch`).
        match (self.prefetch, self.stack_need <= SHALLOW_STACK) {
            (false, _) => self.closest_with::<ShallowStack<(u32, f32), SMALL_STACK>, false>(ray, t_max, leaf),
            (true, true) => self.closest_with::<ShallowStack<(u32, f32), SHALLOW_STACK>, true>(ray, t_max, leaf),
            (true, false) => self.closest_with::<Stack<(u32, f32)>, true>(ray, t_max, leaf),
        }
    }

    #[inline(always)]
    fn closest_with<S: TraversalStack<(u32, f32)>, const PREFETCH: bool>(
        &self,
        ray: &BoxRay,
        mut t_max: f32,
        leaf: &mut impl ClosestLeaves,
    ) -> Option<f32> {
        let mut found = None;
        let mut stack = S::empty();
        let mut current = 0u32;
        loop {
            if current & LEAF == 0 {
                let node = &self.nodes[current as usize];
                let (dist, mut mask) = ray.enter(node, t_max);
                self.prefetch_children::<PREFETCH>(node, mask, |first| leaf.prefetch(first));
                if mask != 0 {
                    let a = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if mask == 0 {
                        current = node.child[a];
                        continue;
                    }
                    let b = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let (ea, eb) = ((node.child[a], dist[a]), (node.child[b], dist[b]));
                    if mask == 0 {
                        let (near, far) = if ea.1 <= eb.1 { (ea, eb) } else { (eb, ea) };
                        stack.push_entry(far);
                        current = near.0;
                        continue;
                    }
                    current = push_sorted(&mut stack, [ea, eb], mask, node, &dist);
                    continue;
                }
            } else if let Some(t) = leaf.test(leaf_first(current), leaf_count(current), t_max) {
                t_max = t;
                found = Some(t);
            }
            // Pop until an entry still starts within the (possibly shortened) interval.
            loop {
                let Some((child, near)) = stack.pop_entry() else { return found };
                if near <= t_max * FAR_SCALE {
                    current = child;
                    break;
                }
            }
        }
    }

    /// [`Bvh4::prefetch_children`] if this tree prefetches, decided at each node visit:
    /// for packets, where a branch per node is nothing beside the node test of 16 rays.
    #[inline(always)]
    pub(super) fn prefetch_children_if_prefetching(&self, node: &Node4, mask: u32, prefetch_leaf: impl Fn(u32)) {
        if self.prefetch {
            self.prefetch_children::<true>(node, mask, prefetch_leaf);
        }
    }

    /// Starts loading the children in `mask` while the ray goes on: inner children's
    /// two cache lines each, and each leaf child's first item through `prefetch_leaf`
    /// (on the 1M soup and slivers a third of random rays' time was the first load of
    /// a leaf's triangle block, as much as the node loads). On big meshes nearly every
    /// node visit misses the cache. Every child entered, a single one too: its address
    /// is known here, before the branches that lead to its load. (Single children were
    /// once left out because prefetching them cost the 1M height field's primary rays
    /// 8–14 %; measured again with the leaves, 4 %, for 5–13 % on every mesh's random
    /// rays.) A hint only: no result depends on it. Nothing when `PREFETCH` is false,
    /// for a tree that fits in the first-level cache ([`UNPREFETCHED_MAX_BYTES`]).
    #[inline(always)]
    pub(super) fn prefetch_children<const PREFETCH: bool>(&self, node: &Node4, mask: u32, prefetch_leaf: impl Fn(u32)) {
        if !PREFETCH {
            return;
        }
        let mut mask = mask;
        while mask != 0 {
            let child = node.child[mask.trailing_zeros() as usize];
            mask &= mask - 1;
            if child & LEAF != 0 {
                prefetch_leaf(leaf_first(child));
            } else if let Some(next) = self.nodes.get(child as usize) {
                next.prefetch();
            }
        }
    }

    /// True as soon as `leaf` reports a hit in a leaf the ray reaches.
    #[inline]
    pub fn any(&self, ray: &BoxRay, t_max: f32, leaf: &mut impl AnyLeaves) -> bool {
        // As in `closest`: the prefetch decided per tree.
        match (self.prefetch, self.stack_need <= SHALLOW_STACK) {
            (false, _) => self.any_with::<ShallowStack<u32, SMALL_STACK>, false>(ray, t_max, leaf),
            (true, true) => self.any_with::<ShallowStack<u32, SHALLOW_STACK>, true>(ray, t_max, leaf),
            (true, false) => self.any_with::<Stack<u32>, true>(ray, t_max, leaf),
        }
    }

    #[inline(always)]
    fn any_with<S: TraversalStack<u32>, const PREFETCH: bool>(
        &self,
        ray: &BoxRay,
        t_max: f32,
        leaf: &mut impl AnyLeaves,
    ) -> bool {
        let mut stack = S::empty();
        let mut current = 0u32;
        loop {
            if current & LEAF == 0 {
                let node = &self.nodes[current as usize];
                let (_, mut mask) = ray.enter(node, t_max);
                self.prefetch_children::<PREFETCH>(node, mask, |first| leaf.prefetch(first));
                if mask != 0 {
                    current = node.child[mask.trailing_zeros() as usize];
                    mask &= mask - 1;
                    while mask != 0 {
                        stack.push_entry(node.child[mask.trailing_zeros() as usize]);
                        mask &= mask - 1;
                    }
                    continue;
                }
            } else if leaf.test(leaf_first(current), leaf_count(current)) {
                return true;
            }
            let Some(next) = stack.pop_entry() else { return false };
            current = next;
        }
    }
}

/// True if a child reference is a leaf.
#[inline(always)]
pub(super) fn is_leaf(reference: u32) -> bool {
    reference & LEAF != 0
}

/// The first item of a leaf reference.
#[inline(always)]
pub(super) fn leaf_first(reference: u32) -> u32 {
    (reference & !LEAF) >> COUNT_BITS
}

/// The item count of a leaf reference.
#[inline(always)]
pub(super) fn leaf_count(reference: u32) -> u32 {
    (reference & (MAX_LEAF_ITEMS - 1)) + 1
}

/// Three or four children hit: pushes all but the nearest, farthest first, and returns
/// the nearest.
#[inline(always)]
fn push_sorted(
    stack: &mut impl TraversalStack<(u32, f32)>,
    first: [(u32, f32); 2],
    mut mask: u32,
    node: &Node4,
    dist: &[f32; 4],
) -> u32 {
    let mut entries = [first[0], first[1], (0, 0.0), (0, 0.0)];
    let mut n = 2;
    while mask != 0 {
        let slot = mask.trailing_zeros() as usize;
        entries[n] = (node.child[slot], dist[slot]);
        n += 1;
        mask &= mask - 1;
    }
    // Insertion sort, farthest first.
    for i in 1..n {
        let mut j = i;
        while j > 0 && entries[j - 1].1 < entries[j].1 {
            entries.swap(j - 1, j);
            j -= 1;
        }
    }
    for entry in &entries[..n - 1] {
        stack.push_entry(*entry);
    }
    entries[n - 1].0
}
