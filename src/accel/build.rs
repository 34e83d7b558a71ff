//! The binned surface-area-heuristic build of a binary tree, which [`super::bvh4`]
//! collapses into 4-wide nodes.
//!
//! Centroids are binned on all three axes in one pass (in parallel for large nodes),
//! the cheapest of the `BINS − 1` planes per axis wins, and the items are partitioned
//! by bin index, so the partition agrees exactly with the costs that chose it. Large
//! subtrees are built on other threads; the result does not depend on which.

use crate::geometry::Aabb;
use bins::{BINS, Binner, Bins, cheapest_plane};
use glam::Vec3A;
use partition::{median_split, partition};
use rayon::prelude::*;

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
    #[inline]
    fn leaf(&self, n: usize) -> f32 {
        // The widths used (4, 1) are powers of two: a shift, not the integer division
        // `div_ceil` compiles to for a width known only at run time, which was a
        // sixth of the planes' sweep. The same quotient.
        let tests = if self.width.is_power_of_two() {
            (n + self.width - 1) >> self.width.trailing_zeros()
        } else {
            n.div_ceil(self.width)
        };
        tests as f32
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
///
/// With `owners`, box `i` is one of several references to primitive `owners[i]`
/// (`triangles::split`), and a leaf takes items for its distinct primitives only: the
/// caller stores each once.
pub(super) fn build(mut boxes: Vec<Aabb>, owners: Option<&[u32]>, costs: &Costs) -> (Option<Tree>, Vec<u32>) {
    let mut ids: Vec<u32> = (0..boxes.len() as u32).collect();
    let extent = Extent::of(&boxes);
    let items = Items { boxes: &mut boxes, ids: &mut ids };
    let mut bins = Bins::EMPTY;
    let tree = (items.len() > 0).then(|| subtree(items, 0, 0, (costs, owners), extent, &mut bins));
    (tree, ids)
}

/// The tree over `items` (whose extent is `extent`), stored from `offset` on. Each
/// split's partition measures both sides' centroid boxes and its bins give their boxes,
/// so no node scans its items twice.
/// `bins` is scratch for the binning, handed down to the subtrees built on this thread;
/// `owners` as in [`build`].
fn subtree(
    mut items: Items<'_>,
    offset: u32,
    depth: usize,
    (costs, owners): (&Costs, Option<&[u32]>),
    extent: Extent,
    bins: &mut Bins,
) -> Tree {
    let Extent { bounds, centroids } = extent;
    let split = if depth < SAH_DEPTH { sah_split(&mut items, &bounds, &centroids, costs, bins) } else { None };
    let (mid, left_extent, right_extent) = match split {
        Some(split) => split,
        // The SAH preferred a leaf, or no plane separated the centroids.
        None if items.len() <= costs.max_leaf => {
            let count = items.len() as u32;
            let stored = leaf_primitives(items.ids, owners).count() as u32;
            return Tree::Leaf { bounds, first: offset, count, items: stored.div_ceil(costs.width as u32) };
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
            || subtree(left, offset, depth + 1, (costs, owners), left_extent, bins),
            || {
                let mut own_bins = Bins::EMPTY;
                subtree(right, right_offset, depth + 1, (costs, owners), right_extent, &mut own_bins)
            },
        )
    } else {
        (
            subtree(left, offset, depth + 1, (costs, owners), left_extent, bins),
            subtree(right, right_offset, depth + 1, (costs, owners), right_extent, bins),
        )
    };
    Tree::inner(bounds, [children.0, children.1])
}

/// The primitives a leaf of references `ids` stores, in order and each once: `ids`
/// themselves without `owners`, else the distinct `owners[id]` (a leaf holds at most
/// `max_leaf` references, so the quadratic search is the cheapest). What sizes a leaf
/// here and fills it in the caller's `leaf` callback, so the two cannot disagree.
pub(super) fn leaf_primitives<'a>(ids: &'a [u32], owners: Option<&'a [u32]>) -> impl Iterator<Item = u32> + 'a {
    let owner = move |id: u32| owners.map_or(Some(id), |owners| owners.get(id as usize).copied());
    ids.iter()
        .enumerate()
        .filter(move |&(i, &id)| owners.is_none() || !ids[..i].iter().any(|&other| owner(other) == owner(id)))
        .filter_map(move |(_, &id)| owner(id))
}

/// Partitions `items` by the cheapest binned-SAH split and returns the split point and
/// both sides' extents, or `None` when a leaf is cheaper or no plane separates the
/// centroids.
fn sah_split(
    items: &mut Items<'_>,
    bounds: &Aabb,
    centroids: &Aabb,
    costs: &Costs,
    bins: &mut Bins,
) -> Option<(usize, Extent, Extent)> {
    let n = items.len();
    if n <= 1 {
        return None;
    }
    let extent = centroids.max - centroids.min;
    let count = bin_count(n);
    let scale = Vec3A::select(extent.cmpgt(Vec3A::ZERO), Vec3A::splat(count as f32 * 0.999_99) / extent, Vec3A::ZERO);
    let binner = Binner::new(centroids.min, scale, count);
    if n >= PARALLEL_BINNING {
        *bins = items
            .boxes
            .par_chunks(PARALLEL_BINNING / 4)
            .map(|chunk| {
                let mut chunk_bins = Bins::EMPTY;
                binner.fill(chunk, &mut chunk_bins);
                chunk_bins
            })
            .reduce(|| Bins::EMPTY, |a, b| a.merge(&b));
    } else {
        binner.fill(items.boxes, bins);
    }
    let (cost, axis, split_bin) = cheapest_plane(bins, count, &extent, costs)?;
    let split_cost = costs.traversal + cost / bounds.half_area().max(f32::MIN_POSITIVE);
    if split_cost >= costs.leaf(n) && n <= costs.max_leaf {
        return None;
    }
    let (mid, left_centroids, right_centroids) =
        partition(items, |item| binner.below(item, split_bin) & (1 << axis) != 0);
    (mid > 0 && mid < n).then(|| {
        let (left_bounds, right_bounds) = bins.side_bounds(axis, split_bin, count);
        (
            mid,
            Extent { bounds: left_bounds, centroids: left_centroids },
            Extent { bounds: right_bounds, centroids: right_centroids },
        )
    })
}

mod bins;
mod partition;
#[cfg(test)]
mod tests;
