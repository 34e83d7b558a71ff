//! The binned surface-area-heuristic build of a binary tree, which [`super::bvh4`]
//! collapses into 4-wide nodes.
//!
//! Centroids are binned on all three axes in one pass (in parallel for large nodes),
//! the cheapest of the `BINS − 1` planes per axis wins, and the items are partitioned
//! by bin index, so the partition agrees exactly with the costs that chose it. Large
//! subtrees are built on other threads; the result does not depend on which.

use crate::geometry::Aabb;
use glam::Vec3A;
use partition::{median_split, partition};
use rayon::prelude::*;

/// Most centroid bins per axis.
const BINS: usize = 32;

/// Bins for a node of `n` items: 4 + n/20, at most [`BINS`] (Embree's rule: a node of
/// 100 items gains little from 32 planes, and most nodes are small, so the planes'
/// sweep, not the binning, would dominate the build).
fn bin_count(n: usize) -> usize {
    (4 + n / 20).min(BINS)
}
/// Below this depth the SAH chooses; deeper, object-median splits bound the depth
/// (log₂ of the primitive count more at most), so traversal stacks cannot overflow.
const SAH_DEPTH: usize = 32;
/// Subtrees at least this large are built on another thread.
const PARALLEL_SUBTREE: usize = 4096;
/// Nodes at least this large bin their items in parallel.
const PARALLEL_BINNING: usize = 1 << 16;

/// How the SAH prices a leaf: primitives are tested `width` at a time, so a leaf of
/// `n` costs `⌈n / width⌉` tests, and a split costs `traversal` more than its children.
#[derive(Debug, Clone, Copy)]
pub(super) struct Costs {
    /// Primitives tested together (4 for packed triangles, 1 otherwise).
    pub width: usize,
    /// Cost of one node visit relative to one leaf test.
    pub traversal: f32,
    /// Largest leaf the build makes; larger runs are always split.
    pub max_leaf: usize,
}

impl Costs {
    fn leaf(&self, n: usize) -> f32 {
        n.div_ceil(self.width) as f32
    }
}

/// A binary tree over item ranges of the build order. Each subtree knows what it
/// takes once laid out (its 4-wide nodes and its leaf items), so that
/// [`super::bvh4`] can lay subtrees out in parallel, each into its own part of the
/// arrays, and get the layout a depth-first walk would.
#[derive(Debug)]
pub(super) enum Tree {
    /// Primitives `first..first + count` of the order, stored as `items` leaf items
    /// (`⌈count / width⌉`).
    Leaf { bounds: Aabb, first: u32, count: u32, items: u32 },
    /// Two subtrees; `nodes4` 4-wide nodes when this node roots a 4-wide node (see
    /// [`Tree::four_children`]), `items` leaf items below it.
    Inner { bounds: Aabb, children: Box<[Tree; 2]>, nodes4: u32, items: u32 },
}

impl Tree {
    /// The subtree's box.
    pub fn bounds(&self) -> &Aabb {
        match self {
            Tree::Leaf { bounds, .. } | Tree::Inner { bounds, .. } => bounds,
        }
    }

    /// Leaf items of the subtree.
    pub fn items(&self) -> u32 {
        match self {
            Tree::Leaf { items, .. } | Tree::Inner { items, .. } => *items,
        }
    }

    /// 4-wide nodes of the subtree laid out with its root as a 4-wide node (0 for a leaf).
    pub fn nodes4(&self) -> u32 {
        match self {
            Tree::Leaf { .. } => 0,
            Tree::Inner { nodes4, .. } => *nodes4,
        }
    }

    /// An inner node with its two children, its 4-wide count and its items.
    fn inner(bounds: Aabb, children: [Tree; 2]) -> Tree {
        let items = children[0].items() + children[1].items();
        let (kids, len) = Tree::four_children(&children);
        let nodes4 = 1 + kids[..len].iter().map(|kid| kid.nodes4()).sum::<u32>();
        Tree::Inner { bounds, children: Box::new(children), nodes4, items }
    }

    /// The children of the 4-wide node that binary children `children` open into: the
    /// inner child with the largest box (the last of equals) is replaced by its two
    /// children, its place taken by the last one, until four remain or only leaves.
    /// Returns them and how many there are.
    pub fn four_children(children: &[Tree; 2]) -> ([&Tree; 4], usize) {
        let mut kids = [&children[0], &children[1], &children[0], &children[0]];
        let mut len = 2;
        while len < 4 {
            let mut widest: Option<usize> = None;
            for i in 0..len {
                if matches!(kids[i], Tree::Inner { .. })
                    && widest
                        .is_none_or(|w| kids[i].bounds().half_area().total_cmp(&kids[w].bounds().half_area()).is_ge())
                {
                    widest = Some(i);
                }
            }
            let Some(i) = widest else { break };
            let Tree::Inner { children: grand, .. } = kids[i] else { break };
            kids[i] = kids[len - 1];
            kids[len - 1] = &grand[0];
            kids[len] = &grand[1];
            len += 1;
        }
        (kids, len)
    }

    /// Drops the tree, large subtrees on other threads: freeing a million boxed nodes
    /// one by one is a tenth of the layout's time.
    pub fn drop_in_parallel(self) {
        match self {
            Tree::Inner { children, items, .. } if items as usize >= PARALLEL_SUBTREE => {
                let [left, right] = *children;
                rayon::join(|| left.drop_in_parallel(), || right.drop_in_parallel());
            }
            tree => drop(tree),
        }
    }
}

/// The items being built over: their boxes and (moved in step) their input indices.
/// Boxes alone are what binning reads, 32 bytes an item rather than 64 with a stored
/// centroid and index; the centroid is recomputed (`Aabb::center`, the same bits).
struct Items<'a> {
    boxes: &'a mut [Aabb],
    ids: &'a mut [u32],
}

impl<'a> Items<'a> {
    fn len(&self) -> usize {
        self.boxes.len()
    }

    fn split_at(self, mid: usize) -> (Items<'a>, Items<'a>) {
        let (lb, rb) = self.boxes.split_at_mut(mid);
        let (li, ri) = self.ids.split_at_mut(mid);
        (Items { boxes: lb, ids: li }, Items { boxes: rb, ids: ri })
    }

    fn swap(&mut self, i: usize, j: usize) {
        self.boxes.swap(i, j);
        self.ids.swap(i, j);
    }
}

/// The box of some items and the box of their centroids.
#[derive(Clone, Copy)]
struct Extent {
    bounds: Aabb,
    centroids: Aabb,
}

impl Extent {
    const EMPTY: Extent = Extent { bounds: Aabb::EMPTY, centroids: Aabb::EMPTY };

    #[inline]
    fn add(self, item: &Aabb) -> Extent {
        Extent { bounds: self.bounds.union(*item), centroids: self.centroids.grow(item.center()) }
    }

    fn union(self, other: Extent) -> Extent {
        Extent { bounds: self.bounds.union(other.bounds), centroids: self.centroids.union(other.centroids) }
    }

    /// The extent of `boxes` (in parallel for many).
    fn of(boxes: &[Aabb]) -> Extent {
        if boxes.len() >= PARALLEL_BINNING {
            boxes
                .par_chunks(PARALLEL_BINNING / 4)
                .map(|chunk| chunk.iter().fold(Extent::EMPTY, Extent::add))
                .reduce(|| Extent::EMPTY, Extent::union)
        } else {
            boxes.iter().fold(Extent::EMPTY, Extent::add)
        }
    }
}

/// Builds a tree over `boxes`; returns it (`None` when there is nothing to build)
/// and the order in which the caller must store its items. The boxes are reordered in
/// place, which is why they are taken: a copy of 10M would be 320 MB of fresh pages.
pub(super) fn build(mut boxes: Vec<Aabb>, costs: &Costs) -> (Option<Tree>, Vec<u32>) {
    let mut ids: Vec<u32> = (0..boxes.len() as u32).collect();
    let extent = Extent::of(&boxes);
    let items = Items { boxes: &mut boxes, ids: &mut ids };
    let tree = (items.len() > 0).then(|| subtree(items, 0, 0, costs, extent));
    (tree, ids)
}

/// The tree over `items` (whose extent is `extent`), stored from `offset` on. Each
/// split's partition measures both sides' extents, so no node scans its items twice.
fn subtree(mut items: Items<'_>, offset: u32, depth: usize, costs: &Costs, extent: Extent) -> Tree {
    let Extent { bounds, centroids } = extent;
    let split = if depth < SAH_DEPTH { sah_split(&mut items, &bounds, &centroids, costs) } else { None };
    let (mid, left_extent, right_extent) = match split {
        Some(split) => split,
        // The SAH preferred a leaf, or no plane separated the centroids.
        None if items.len() <= costs.max_leaf => {
            let count = items.len() as u32;
            return Tree::Leaf { bounds, first: offset, count, items: count.div_ceil(costs.width as u32) };
        }
        None => {
            let mid = median_split(&mut items, &centroids);
            (mid, Extent::of(&items.boxes[..mid]), Extent::of(&items.boxes[mid..]))
        }
    };
    let (left, right) = items.split_at(mid);
    let right_offset = offset + mid as u32;
    let children = if left.len() + right.len() >= PARALLEL_SUBTREE {
        rayon::join(
            || subtree(left, offset, depth + 1, costs, left_extent),
            || subtree(right, right_offset, depth + 1, costs, right_extent),
        )
    } else {
        (
            subtree(left, offset, depth + 1, costs, left_extent),
            subtree(right, right_offset, depth + 1, costs, right_extent),
        )
    };
    Tree::inner(bounds, [children.0, children.1])
}

/// Per-axis bin boxes and counts.
#[derive(Clone, Copy)]
struct Bins {
    bounds: [[Aabb; BINS]; 3],
    counts: [[u32; BINS]; 3],
}

impl Bins {
    const EMPTY: Bins = Bins { bounds: [[Aabb::EMPTY; BINS]; 3], counts: [[0; BINS]; 3] };

    fn merge(mut self, other: &Bins) -> Bins {
        for axis in 0..3 {
            for b in 0..BINS {
                self.bounds[axis][b] = self.bounds[axis][b].union(other.bounds[axis][b]);
                self.counts[axis][b] += other.counts[axis][b];
            }
        }
        self
    }
}

/// Maps centroids to bins: `⌊(c − min)·scale⌋`, clamped to `count − 1`.
#[derive(Clone, Copy)]
struct Binner {
    min: Vec3A,
    scale: Vec3A,
    count: usize,
}

impl Binner {
    /// The bins of a box's centre on the three axes (one 4-wide multiply: the same
    /// bits per axis as three scalar ones).
    #[inline]
    fn bins(&self, item: &Aabb) -> [usize; 3] {
        // Clamped in f32 first (maxps/minps; NaN and −∞ → 0, +∞ → the last bin, as the
        // saturating cast and `min` gave), so the three casts are cheap truncations of
        // values in 0..count: the plain casts were the hottest line of the build on
        // 10M triangles. The same bins for every input, so the same tree.
        let last = Vec3A::splat((self.count - 1) as f32);
        let position = ((item.center() - self.min) * self.scale).max(Vec3A::ZERO).min(last);
        truncate(position).map(|bin| bin as usize % BINS)
    }

    fn fill(&self, items: &[Aabb]) -> Bins {
        let mut bins = Bins::EMPTY;
        for item in items {
            for (axis, b) in self.bins(item).into_iter().enumerate() {
                bins.bounds[axis][b] = bins.bounds[axis][b].union(*item);
                bins.counts[axis][b] += 1;
            }
        }
        bins
    }
}

/// `x`'s lanes, each in `0..BINS` (not NaN), truncated to integers: one `cvttps2dq`
/// on x86-64 where three `as` casts each check for NaN and saturation, which the
/// compiler cannot see are impossible here (5–9 % of a one-thread 1M build); the same
/// values either way.
#[inline(always)]
fn truncate(x: Vec3A) -> [u32; 3] {
    #[cfg(target_arch = "x86_64")]
    {
        let [a, b, c, _] = <[i32; 4]>::from(safe_arch::truncate_m128_to_m128i(safe_arch::m128(x.into())));
        [a as u32, b as u32, c as u32]
    }
    #[cfg(not(target_arch = "x86_64"))]
    x.to_array().map(|x| x as u32)
}

/// Partitions `items` by the cheapest binned-SAH split and returns the split point and
/// both sides' extents, or `None` when a leaf is cheaper or no plane separates the
/// centroids.
fn sah_split(items: &mut Items<'_>, bounds: &Aabb, centroids: &Aabb, costs: &Costs) -> Option<(usize, Extent, Extent)> {
    let n = items.len();
    if n <= 1 {
        return None;
    }
    let extent = centroids.max - centroids.min;
    let count = bin_count(n);
    let scale = Vec3A::select(extent.cmpgt(Vec3A::ZERO), Vec3A::splat(count as f32 * 0.999_99) / extent, Vec3A::ZERO);
    let binner = Binner { min: centroids.min, scale, count };
    let bins = if n >= PARALLEL_BINNING {
        items
            .boxes
            .par_chunks(PARALLEL_BINNING / 4)
            .map(|chunk| binner.fill(chunk))
            .reduce(|| Bins::EMPTY, |a, b| a.merge(&b))
    } else {
        binner.fill(items.boxes)
    };
    let (cost, axis, split_bin) = cheapest_plane(&bins, count, &extent, costs)?;
    let split_cost = costs.traversal + cost / bounds.half_area().max(f32::MIN_POSITIVE);
    if split_cost >= costs.leaf(n) && n <= costs.max_leaf {
        return None;
    }
    let (mid, left, right) = partition(items, |item| binner.bins(item)[axis] < split_bin);
    (mid > 0 && mid < n).then_some((mid, left, right))
}

/// The plane (axis, first bin of the right side) with the lowest unnormalised SAH cost
/// among the first `count` bins.
fn cheapest_plane(bins: &Bins, count: usize, extent: &Vec3A, costs: &Costs) -> Option<(f32, usize, usize)> {
    let bins_used = count;
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in (0..3).filter(|&axis| extent[axis] > 0.0) {
        let (bounds, counts) = (&bins.bounds[axis], &bins.counts[axis]);
        // Sweep from the right for every suffix's area and count.
        let mut right_cost = [0.0f32; BINS];
        let mut right_count = [0u32; BINS];
        let (mut acc, mut count) = (Aabb::EMPTY, 0);
        for b in (1..bins_used).rev() {
            acc = acc.union(bounds[b]);
            count += counts[b];
            right_cost[b] = acc.half_area() * costs.leaf(count as usize);
            right_count[b] = count;
        }
        let (mut acc, mut count) = (Aabb::EMPTY, 0);
        for b in 0..bins_used - 1 {
            acc = acc.union(bounds[b]);
            count += counts[b];
            if count == 0 || right_count[b + 1] == 0 {
                continue;
            }
            let cost = acc.half_area() * costs.leaf(count as usize) + right_cost[b + 1];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, b + 1));
            }
        }
    }
    best
}

mod partition;
#[cfg(test)]
mod tests;
