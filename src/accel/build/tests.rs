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
    let bounds: Vec<Aabb> =
        (0..10_000).map(|i| unit_box(Vec3A::new((i % 10) as f32, (i / 10 % 10) as f32, (i / 100) as f32))).collect();
    let (tree, order) = build(bounds.clone(), None, &COSTS);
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
    let depth = walk(&build(bounds.clone(), None, &COSTS).0.unwrap(), 1, &mut leaves);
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
    let depth = walk(&build(bounds.clone(), None, &COSTS).0.unwrap(), 1, &mut leaves);
    assert!(depth <= SAH_DEPTH + 13, "depth {depth}");
    assert!(build(Vec::new(), None, &COSTS).0.is_none());
}

#[test]
fn a_leaf_costs_its_tests_at_every_width() {
    for width in 1..=8 {
        let costs = Costs { width, traversal: 1.0, max_leaf: 8 };
        for n in 0..200 {
            assert_eq!(costs.leaf(n), n.div_ceil(width) as f32, "{n} primitives, {width} at a time");
        }
    }
}

/// The range of the build order under `tree`; asserts on the way that every node's box
/// is, bit for bit, the union of its items' boxes (inner nodes take theirs from the
/// bins, not from their items).
fn check_boxes(tree: &Tree, boxes: &[Aabb], order: &[u32]) -> (u32, u32) {
    let (first, end) = match tree {
        Tree::Leaf { first, count, .. } => (*first, first + count),
        Tree::Inner { children, .. } => {
            let (first, mid) = check_boxes(&children[0], boxes, order);
            let (right_first, end) = check_boxes(&children[1], boxes, order);
            assert_eq!(mid, right_first, "children must be adjacent ranges");
            (first, end)
        }
    };
    let union = order[first as usize..end as usize].iter().fold(Aabb::EMPTY, |acc, &i| acc.union(boxes[i as usize]));
    let bits = |b: &Aabb| [b.min, b.max].map(|v| v.to_array().map(f32::to_bits));
    assert_eq!(bits(tree.bounds()), bits(&union), "items {first}..{end}");
    (first, end)
}

/// Numbers in `0..=1` from a xorshift generator seeded with `seed` (no dependency, the
/// same sequence everywhere).
pub(super) fn uniform(seed: u32) -> impl FnMut() -> f32 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state as f32 / u32::MAX as f32
    }
}

#[test]
fn every_node_box_is_the_union_of_its_items_boxes() {
    let mut next = uniform(99);
    // A grid in order (its nodes take both partition loops: a third of its items go
    // through the branching one) and a soup (nearly all through the branch-free one),
    // large enough for parallel binning at the root; the boxes' sizes and offsets vary,
    // so a node's box is not its centres'.
    let grid: Vec<Aabb> = (0..70_000)
        .map(|i| {
            let c = Vec3A::new((i % 41) as f32, (i / 41 % 41) as f32, (i / 1681) as f32 * 0.7);
            Aabb { min: c - Vec3A::new(next(), next() * 2.0, next() * 0.1), max: c + Vec3A::splat(next()) }
        })
        .collect();
    let soup: Vec<Aabb> = (0..70_000)
        .map(|_| {
            let c = Vec3A::new(next(), next(), next()) * 100.0;
            Aabb { min: c - Vec3A::new(next(), next(), next()) * 3.0, max: c + Vec3A::new(next(), next(), next()) }
        })
        .collect();
    for (name, boxes) in [("grid", grid), ("soup", soup)] {
        let (tree, order) = build(boxes.clone(), None, &COSTS);
        let tree = tree.unwrap();
        assert_eq!(check_boxes(&tree, &boxes, &order), (0, boxes.len() as u32), "{name}");
    }
}
