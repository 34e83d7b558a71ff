//! The binned surface-area-heuristic build of a binary tree, which [`super::bvh4`]
//! collapses into 4-wide nodes.
//!
//! Centroids are binned on all three axes in one pass (in parallel for large nodes),
//! the cheapest of the `BINS − 1` planes per axis wins, and the items are partitioned
//! by bin index, so the partition agrees exactly with the costs that chose it. Large
//! subtrees are built on other threads; the result does not depend on which.

use crate::geometry::Aabb;
use glam::Vec3A;
use rayon::prelude::*;

/// Centroid bins per axis.
const BINS: usize = 32;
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

/// A binary tree over item ranges of the build order.
#[derive(Debug)]
pub(super) enum Tree {
    /// Items `first..first + count` of the order.
    Leaf { bounds: Aabb, first: u32, count: u32 },
    /// Two subtrees.
    Inner { bounds: Aabb, children: Box<[Tree; 2]> },
}

impl Tree {
    /// The subtree's box.
    pub fn bounds(&self) -> &Aabb {
        match self {
            Tree::Leaf { bounds, .. } | Tree::Inner { bounds, .. } => bounds,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Item {
    bounds: Aabb,
    centroid: Vec3A,
    index: u32,
}

/// Builds a tree over `bounds`; returns it (`None` when there is nothing to build)
/// and the order in which the caller must store its items.
pub(super) fn build(bounds: &[Aabb], costs: &Costs) -> (Option<Tree>, Vec<u32>) {
    let mut items: Vec<Item> =
        bounds.iter().enumerate().map(|(i, b)| Item { bounds: *b, centroid: b.center(), index: i as u32 }).collect();
    let tree = (!items.is_empty()).then(|| subtree(&mut items, 0, 0, costs));
    (tree, items.iter().map(|item| item.index).collect())
}

fn subtree(items: &mut [Item], offset: u32, depth: usize, costs: &Costs) -> Tree {
    let (bounds, centroids) = extent(items);
    let split = if depth < SAH_DEPTH { sah_split(items, &bounds, &centroids, costs) } else { None };
    let mid = match split {
        Some(mid) => mid,
        // The SAH preferred a leaf, or no plane separated the centroids.
        None if items.len() <= costs.max_leaf => {
            return Tree::Leaf { bounds, first: offset, count: items.len() as u32 };
        }
        None => median_split(items, &centroids),
    };
    let (left, right) = items.split_at_mut(mid);
    let right_offset = offset + mid as u32;
    let children = if left.len() + right.len() >= PARALLEL_SUBTREE {
        rayon::join(|| subtree(left, offset, depth + 1, costs), || subtree(right, right_offset, depth + 1, costs))
    } else {
        (subtree(left, offset, depth + 1, costs), subtree(right, right_offset, depth + 1, costs))
    };
    Tree::Inner { bounds, children: Box::new([children.0, children.1]) }
}

/// The box of the items and the box of their centroids.
fn extent(items: &[Item]) -> (Aabb, Aabb) {
    let fold = |acc: (Aabb, Aabb), item: &Item| (acc.0.union(item.bounds), acc.1.grow(item.centroid));
    if items.len() >= PARALLEL_BINNING {
        items
            .par_chunks(PARALLEL_BINNING / 4)
            .map(|chunk| chunk.iter().fold((Aabb::EMPTY, Aabb::EMPTY), fold))
            .reduce(|| (Aabb::EMPTY, Aabb::EMPTY), |a, b| (a.0.union(b.0), a.1.union(b.1)))
    } else {
        items.iter().fold((Aabb::EMPTY, Aabb::EMPTY), fold)
    }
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

/// Maps centroids to bins: `⌊(c − min)·scale⌋`, clamped.
#[derive(Clone, Copy)]
struct Binner {
    min: Vec3A,
    scale: Vec3A,
}

impl Binner {
    #[inline]
    fn bin(&self, c: Vec3A, axis: usize) -> usize {
        (((c[axis] - self.min[axis]) * self.scale[axis]) as usize).min(BINS - 1)
    }

    fn fill(&self, items: &[Item]) -> Bins {
        let mut bins = Bins::EMPTY;
        for item in items {
            for axis in 0..3 {
                let b = self.bin(item.centroid, axis);
                bins.bounds[axis][b] = bins.bounds[axis][b].union(item.bounds);
                bins.counts[axis][b] += 1;
            }
        }
        bins
    }
}

/// Partitions `items` by the cheapest binned-SAH split and returns the split point, or
/// `None` when a leaf is cheaper or no plane separates the centroids.
fn sah_split(items: &mut [Item], bounds: &Aabb, centroids: &Aabb, costs: &Costs) -> Option<usize> {
    let n = items.len();
    if n <= 1 {
        return None;
    }
    let extent = centroids.max - centroids.min;
    let scale = Vec3A::select(extent.cmpgt(Vec3A::ZERO), Vec3A::splat(BINS as f32 * 0.999_99) / extent, Vec3A::ZERO);
    let binner = Binner { min: centroids.min, scale };
    let bins = if n >= PARALLEL_BINNING {
        items
            .par_chunks(PARALLEL_BINNING / 4)
            .map(|chunk| binner.fill(chunk))
            .reduce(|| Bins::EMPTY, |a, b| a.merge(&b))
    } else {
        binner.fill(items)
    };
    let (cost, axis, split_bin) = cheapest_plane(&bins, &extent, costs)?;
    let split_cost = costs.traversal + cost / bounds.half_area().max(f32::MIN_POSITIVE);
    if split_cost >= costs.leaf(n) && n <= costs.max_leaf {
        return None;
    }
    let mid = partition(items, |item| binner.bin(item.centroid, axis) < split_bin);
    (mid > 0 && mid < n).then_some(mid)
}

/// The plane (axis, first bin of the right side) with the lowest unnormalised SAH cost.
fn cheapest_plane(bins: &Bins, extent: &Vec3A, costs: &Costs) -> Option<(f32, usize, usize)> {
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in (0..3).filter(|&axis| extent[axis] > 0.0) {
        let (bounds, counts) = (&bins.bounds[axis], &bins.counts[axis]);
        // Sweep from the right for every suffix's area and count.
        let mut right_cost = [0.0f32; BINS];
        let mut right_count = [0u32; BINS];
        let (mut acc, mut count) = (Aabb::EMPTY, 0);
        for b in (1..BINS).rev() {
            acc = acc.union(bounds[b]);
            count += counts[b];
            right_cost[b] = acc.half_area() * costs.leaf(count as usize);
            right_count[b] = count;
        }
        let (mut acc, mut count) = (Aabb::EMPTY, 0);
        for b in 0..BINS - 1 {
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

/// Splits in half at the median centroid of the widest centroid axis.
fn median_split(items: &mut [Item], centroids: &Aabb) -> usize {
    let n = items.len();
    let extent = centroids.max - centroids.min;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    items.select_nth_unstable_by(n / 2, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
    n / 2
}

fn partition(items: &mut [Item], left: impl Fn(&Item) -> bool) -> usize {
    let mut mid = 0;
    for i in 0..items.len() {
        if left(&items[i]) {
            items.swap(i, mid);
            mid += 1;
        }
    }
    mid
}

#[cfg(test)]
mod tests {
    use super::*;

    const COSTS: Costs = Costs { width: 4, traversal: 1.0, max_leaf: 8 };

    fn unit_box(c: Vec3A) -> Aabb {
        Aabb { min: c - Vec3A::splat(0.1), max: c + Vec3A::splat(0.1) }
    }

    /// (leaf ranges, depth) of a tree.
    fn walk(tree: &Tree, depth: usize, leaves: &mut Vec<(u32, u32)>) -> usize {
        match tree {
            Tree::Leaf { first, count, .. } => {
                leaves.push((*first, *count));
                depth
            }
            Tree::Inner { children, .. } => {
                walk(&children[0], depth + 1, leaves).max(walk(&children[1], depth + 1, leaves))
            }
        }
    }

    #[test]
    fn every_primitive_lands_in_exactly_one_leaf() {
        let bounds: Vec<Aabb> = (0..10_000)
            .map(|i| unit_box(Vec3A::new((i % 10) as f32, (i / 10 % 10) as f32, (i / 100) as f32)))
            .collect();
        let (tree, order) = build(&bounds, &COSTS);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..10_000).collect::<Vec<u32>>());
        let mut leaves = Vec::new();
        walk(&tree.unwrap(), 1, &mut leaves);
        leaves.sort_unstable();
        let mut next = 0;
        for (first, count) in leaves {
            assert_eq!(first, next, "leaves must tile the order");
            assert!((1..=COSTS.max_leaf as u32).contains(&count));
            next += count;
        }
        assert_eq!(next, 10_000);
    }

    #[test]
    fn identical_boxes_still_build_a_shallow_tree() {
        let bounds = vec![unit_box(Vec3A::ZERO); 5000];
        let mut leaves = Vec::new();
        let depth = walk(&build(&bounds, &COSTS).0.unwrap(), 1, &mut leaves);
        assert!(depth < 16, "depth {depth}");
    }

    #[test]
    fn nested_boxes_keep_the_depth_bounded() {
        // Each box holds the next: the SAH peels one off per level until SAH_DEPTH.
        let bounds: Vec<Aabb> = (0..3000)
            .map(|i| {
                let s = 1.01f32.powi(i);
                Aabb { min: Vec3A::splat(-s), max: Vec3A::new(s, s, s * (1.0 + i as f32)) }
            })
            .collect();
        let mut leaves = Vec::new();
        let depth = walk(&build(&bounds, &COSTS).0.unwrap(), 1, &mut leaves);
        assert!(depth <= SAH_DEPTH + 13, "depth {depth}");
        assert!(build(&[], &COSTS).0.is_none());
    }
}
