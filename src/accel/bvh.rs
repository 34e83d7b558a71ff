//! The BVH itself: built over boxes, traversed with a caller-supplied primitive test.

use crate::geometry::{Aabb, Ray};
use glam::Vec3A;

/// Primitives per leaf below which a split is not even tried.
const MIN_LEAF: usize = 2;
/// Largest leaf the build accepts when the SAH would rather not split.
const MAX_LEAF: usize = 8;
/// Centroid bins per axis.
const BINS: usize = 16;
/// Cost of one box test relative to one primitive test, for the SAH.
const TRAVERSAL_COST: f32 = 1.0;
/// Deepest tree the fixed traversal stack allows.
const STACK: usize = 64;
/// Subtrees at least this large are built on another thread.
const PARALLEL_MIN: usize = 8192;
/// Below this depth the SAH chooses; deeper, object-median splits bound the depth
/// (log₂ of the primitive count more at most), so the traversal stack cannot overflow.
const SAH_DEPTH: usize = 32;

/// A node: its box and either two adjacent children or a run of primitives.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
struct Node {
    min: [f32; 3],
    /// Interior: index of the first child (the second follows it). Leaf: first primitive.
    first: u32,
    max: [f32; 3],
    /// 0 for interior nodes, else the number of primitives.
    count: u32,
}

/// Figures about a built tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BvhStats {
    /// Nodes in the tree.
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Longest root-to-leaf path.
    pub depth: usize,
}

/// A bounding volume hierarchy over primitives given by their boxes.
#[derive(Debug, Clone)]
pub struct Bvh {
    nodes: Vec<Node>,
}

/// The per-ray constants of the box test.
#[derive(Debug, Clone, Copy)]
pub struct TraversalRay {
    origin: Vec3A,
    inv_dir: Vec3A,
}

impl TraversalRay {
    /// Precomputes the reciprocal direction. Zero components become ±10⁻²⁰ so that the
    /// slab test never multiplies 0 by ∞ (a NaN would silently skip a box).
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let tiny = Vec3A::splat(1e-20);
        let safe = Vec3A::select(ray.dir.abs().cmplt(tiny), tiny.copysign(ray.dir), ray.dir);
        TraversalRay { origin: ray.origin, inv_dir: safe.recip() }
    }

    /// Entry distance into the node's box, if the box overlaps `(t_min, t_max)`.
    #[inline(always)]
    fn enter(&self, node: &Node, t_min: f32, t_max: f32) -> Option<f32> {
        let t0 = (Vec3A::from_array(node.min) - self.origin) * self.inv_dir;
        let t1 = (Vec3A::from_array(node.max) - self.origin) * self.inv_dir;
        let near = t0.min(t1).max_element().max(t_min);
        // Widen the far side by a few ulps (Ize 2013) so rounding cannot reject a box
        // the ray really crosses, which would break the triangles' watertightness.
        let far = t0.max(t1).min_element().min(t_max) * 1.000_000_4;
        (near <= far).then_some(near)
    }
}

struct BuildItem {
    bounds: Aabb,
    centroid: Vec3A,
    index: u32,
}

impl Bvh {
    /// Builds a tree over `bounds`; returns it with the order in which the caller must
    /// store its primitives (leaves refer to runs of that order).
    pub fn build(bounds: &[Aabb]) -> (Bvh, Vec<u32>) {
        let mut items: Vec<BuildItem> = bounds
            .iter()
            .enumerate()
            .map(|(i, b)| BuildItem { bounds: *b, centroid: b.center(), index: i as u32 })
            .collect();
        let mut nodes = build_subtree(&mut items, 0, 0);
        if nodes.is_empty() {
            nodes.push(Node { min: [0.0; 3], first: 0, max: [0.0; 3], count: 0 });
        }
        let order = items.iter().map(|item| item.index).collect();
        (Bvh { nodes }, order)
    }

    /// True if the tree holds no primitive.
    pub fn is_empty(&self) -> bool {
        self.nodes.len() == 1 && self.nodes[0].count == 0
    }

    /// The box around everything.
    pub fn bounds(&self) -> Aabb {
        let root = &self.nodes[0];
        Aabb { min: Vec3A::from_array(root.min), max: Vec3A::from_array(root.max) }
    }

    /// Node, leaf and depth counts.
    pub fn stats(&self) -> BvhStats {
        let mut stats = BvhStats { nodes: self.nodes.len(), leaves: 0, depth: 0 };
        let mut stack = vec![(0usize, 1usize)];
        while let Some((i, depth)) = stack.pop() {
            stats.depth = stats.depth.max(depth);
            let node = &self.nodes[i];
            if node.count > 0 {
                stats.leaves += 1;
            } else if !self.is_empty() {
                stack.push((node.first as usize, depth + 1));
                stack.push((node.first as usize + 1, depth + 1));
            }
        }
        stats
    }

    /// Finds the nearest hit: `test(prim, t_max)` returns the primitive's hit distance if
    /// it is below `t_max`. Returns the last `t_max` found (or `None`).
    #[inline]
    pub fn closest(
        &self,
        ray: &Ray,
        t_min: f32,
        mut t_max: f32,
        mut test: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<f32> {
        if self.is_empty() {
            return None;
        }
        let tray = TraversalRay::new(ray);
        let mut found = None;
        let mut stack = [0u32; STACK];
        let mut top = 0usize;
        let mut node = &self.nodes[0];
        tray.enter(node, t_min, t_max)?;
        loop {
            if node.count > 0 {
                for prim in node.first..node.first + node.count {
                    if let Some(t) = test(prim, t_max) {
                        t_max = t;
                        found = Some(t);
                    }
                }
            } else {
                let (a, b) = (&self.nodes[node.first as usize], &self.nodes[node.first as usize + 1]);
                match (tray.enter(a, t_min, t_max), tray.enter(b, t_min, t_max)) {
                    (Some(ta), Some(tb)) => {
                        let (near, far) = if ta <= tb { (a, node.first + 1) } else { (b, node.first) };
                        stack[top] = far;
                        top += 1;
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop until a node still overlaps the (possibly shortened) interval.
            loop {
                if top == 0 {
                    return found;
                }
                top -= 1;
                let candidate = &self.nodes[stack[top] as usize];
                if tray.enter(candidate, t_min, t_max).is_some() {
                    node = candidate;
                    break;
                }
            }
        }
    }

    /// True as soon as `test(prim)` reports a hit in any leaf the ray reaches.
    #[inline]
    pub fn any(&self, ray: &Ray, t_min: f32, t_max: f32, mut test: impl FnMut(u32) -> bool) -> bool {
        if self.is_empty() {
            return false;
        }
        let tray = TraversalRay::new(ray);
        let mut stack = [0u32; STACK];
        let mut top = 0usize;
        if tray.enter(&self.nodes[0], t_min, t_max).is_none() {
            return false;
        }
        let mut index = 0u32;
        loop {
            let node = &self.nodes[index as usize];
            if node.count > 0 {
                if (node.first..node.first + node.count).any(&mut test) {
                    return true;
                }
            } else {
                let (ia, ib) = (node.first, node.first + 1);
                let hit_a = tray.enter(&self.nodes[ia as usize], t_min, t_max).is_some();
                let hit_b = tray.enter(&self.nodes[ib as usize], t_min, t_max).is_some();
                match (hit_a, hit_b) {
                    (true, true) => {
                        stack[top] = ib;
                        top += 1;
                        index = ia;
                        continue;
                    }
                    (true, false) => {
                        index = ia;
                        continue;
                    }
                    (false, true) => {
                        index = ib;
                        continue;
                    }
                    (false, false) => {}
                }
            }
            if top == 0 {
                return false;
            }
            top -= 1;
            index = stack[top];
        }
    }
}

fn node_for(bounds: Aabb, first: u32, count: u32) -> Node {
    Node { min: bounds.min.to_array(), first, max: bounds.max.to_array(), count }
}

/// Builds the subtree over `items` (whose first primitive has global index `offset`)
/// as a flat array whose node 0 is the subtree's root.
fn build_subtree(items: &mut [BuildItem], offset: u32, depth: usize) -> Vec<Node> {
    if items.is_empty() {
        return Vec::new();
    }
    let bounds = items.iter().fold(Aabb::EMPTY, |acc, item| acc.union(item.bounds));
    let split = if depth < SAH_DEPTH { choose_split(items, &bounds) } else { median_split(items) };
    let Some(mid) = split else {
        return vec![node_for(bounds, offset, items.len() as u32)];
    };
    let (left_items, right_items) = items.split_at_mut(mid);
    let right_offset = offset + mid as u32;
    let (left, right) = if left_items.len() + right_items.len() >= PARALLEL_MIN {
        rayon::join(
            || build_subtree(left_items, offset, depth + 1),
            || build_subtree(right_items, right_offset, depth + 1),
        )
    } else {
        (build_subtree(left_items, offset, depth + 1), build_subtree(right_items, right_offset, depth + 1))
    };
    // Layout: [root, left child, right child, left's descendants…, right's descendants…].
    let mut nodes = Vec::with_capacity(1 + left.len() + right.len());
    nodes.push(node_for(bounds, 1, 0));
    let left_rest = 3u32; // where left's descendants start
    let right_rest = left_rest + left.len() as u32 - 1;
    nodes.push(relocate(left[0], left_rest - 1));
    nodes.push(relocate(right[0], right_rest - 1));
    nodes.extend(left[1..].iter().map(|n| relocate(*n, left_rest - 1)));
    nodes.extend(right[1..].iter().map(|n| relocate(*n, right_rest - 1)));
    nodes
}

/// Shifts an interior node's child index when its subtree moves in the flat array.
/// A subtree's node k (k ≥ 1) lands at `base + k`, so child links add `base`.
fn relocate(mut node: Node, base: u32) -> Node {
    if node.count == 0 {
        node.first += base;
    }
    node
}

/// Partitions `items` by the cheapest binned-SAH split and returns the split point,
/// or `None` when a leaf is cheaper (or nothing separates the centroids).
fn choose_split(items: &mut [BuildItem], bounds: &Aabb) -> Option<usize> {
    let n = items.len();
    if n <= MIN_LEAF {
        return None;
    }
    let centroids = items.iter().fold(Aabb::EMPTY, |acc, item| acc.grow(item.centroid));
    let extent = centroids.max - centroids.min;
    let mut best: Option<(f32, usize, f32)> = None; // (cost, axis, split position)
    for axis in 0..3 {
        if !(extent[axis] > 0.0) {
            continue;
        }
        let scale = BINS as f32 / extent[axis];
        let bin_of = |c: Vec3A| (((c[axis] - centroids.min[axis]) * scale) as usize).min(BINS - 1);
        let mut bin_bounds = [Aabb::EMPTY; BINS];
        let mut bin_counts = [0usize; BINS];
        for item in items.iter() {
            let b = bin_of(item.centroid);
            bin_bounds[b] = bin_bounds[b].union(item.bounds);
            bin_counts[b] += 1;
        }
        // Sweep from the right to get every suffix's area and count.
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut count) = (Aabb::EMPTY, 0);
        for b in (1..BINS).rev() {
            acc = acc.union(bin_bounds[b]);
            count += bin_counts[b];
            right_area[b] = acc.half_area();
            right_count[b] = count;
        }
        let (mut acc, mut count) = (Aabb::EMPTY, 0);
        for b in 0..BINS - 1 {
            acc = acc.union(bin_bounds[b]);
            count += bin_counts[b];
            if count == 0 || right_count[b + 1] == 0 {
                continue;
            }
            let cost = acc.half_area() * count as f32 + right_area[b + 1] * right_count[b + 1] as f32;
            if best.is_none_or(|(c, _, _)| cost < c) {
                let position = centroids.min[axis] + (b + 1) as f32 / scale;
                best = Some((cost, axis, position));
            }
        }
    }
    let leaf_cost = n as f32;
    let Some((cost, axis, position)) = best else {
        return median_split(items);
    };
    let split_cost = TRAVERSAL_COST + cost / bounds.half_area().max(f32::MIN_POSITIVE);
    if split_cost >= leaf_cost && n <= MAX_LEAF {
        return None;
    }
    let mid = partition(items, |item| item.centroid[axis] < position);
    if mid == 0 || mid == n {
        return median_split(items);
    }
    Some(mid)
}

/// Splits a run whose centroids coincide (or that binning could not separate) in half.
/// Median on the widest centroid axis; a leaf when the run is small enough.
fn median_split(items: &mut [BuildItem]) -> Option<usize> {
    let n = items.len();
    if n <= MAX_LEAF {
        return None;
    }
    let centroids = items.iter().fold(Aabb::EMPTY, |acc, item| acc.grow(item.centroid));
    let extent = centroids.max - centroids.min;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    items.select_nth_unstable_by(n / 2, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
    Some(n / 2)
}

fn partition(items: &mut [BuildItem], left: impl Fn(&BuildItem) -> bool) -> usize {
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

    fn unit_box(c: Vec3A) -> Aabb {
        Aabb { min: c - Vec3A::splat(0.1), max: c + Vec3A::splat(0.1) }
    }

    #[test]
    fn every_primitive_lands_in_exactly_one_leaf() {
        let bounds: Vec<Aabb> =
            (0..1000).map(|i| unit_box(Vec3A::new((i % 10) as f32, (i / 10 % 10) as f32, (i / 100) as f32))).collect();
        let (bvh, order) = Bvh::build(&bounds);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..1000).collect::<Vec<u32>>());
        let stats = bvh.stats();
        assert!(stats.depth < STACK, "depth {}", stats.depth);
        assert!(stats.leaves >= 1000 / MAX_LEAF);
    }

    #[test]
    fn identical_boxes_still_build_a_shallow_tree() {
        let bounds = vec![unit_box(Vec3A::ZERO); 5000];
        let (bvh, order) = Bvh::build(&bounds);
        assert_eq!(order.len(), 5000);
        assert!(bvh.stats().depth < 20);
    }

    #[test]
    fn empty_tree_finds_nothing() {
        let (bvh, _) = Bvh::build(&[]);
        let ray = Ray::new(Vec3A::ZERO, Vec3A::Z);
        assert!(bvh.closest(&ray, 0.0, f32::INFINITY, |_, _| Some(1.0)).is_none());
        assert!(!bvh.any(&ray, 0.0, f32::INFINITY, |_| true));
    }
}
