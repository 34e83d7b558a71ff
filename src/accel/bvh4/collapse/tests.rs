use super::*;
use glam::Vec3A;

/// The layout as the serial depth-first collapse wrote it before subtrees were laid
/// out in parallel: the largest inner child opened until four children remain (the
/// last of equal boxes, its place taken by the last child), a node pushed and filled
/// before its next sibling, leaves packed as met.
fn serial(tree: &Tree, index: usize, nodes: &mut Vec<Node4>, items: &mut Vec<Vec<u32>>, order: &[u32], width: usize) {
    let Tree::Inner { children, .. } = tree else { return };
    let mut kids: Vec<&Tree> = children.iter().collect();
    while kids.len() < 4 {
        let widest = kids
            .iter()
            .enumerate()
            .filter(|(_, k)| matches!(k, Tree::Inner { .. }))
            .max_by(|a, b| a.1.bounds().half_area().total_cmp(&b.1.bounds().half_area()))
            .map(|(i, _)| i);
        let Some(i) = widest else { break };
        let Tree::Inner { children, .. } = kids.swap_remove(i) else { break };
        kids.extend(children.iter());
    }
    for (slot, kid) in kids.into_iter().enumerate() {
        let child = match kid {
            Tree::Leaf { first, count, .. } => {
                let ids = &order[*first as usize..(*first + *count) as usize];
                let start = items.len() as u32;
                items.extend(ids.chunks(width).map(<[u32]>::to_vec));
                leaf_ref(start, items.len() as u32 - start)
            }
            Tree::Inner { .. } => {
                nodes.push(Node4::EMPTY);
                let child = nodes.len() - 1;
                serial(kid, child, nodes, items, order, width);
                child as u32
            }
        };
        nodes[index].set(slot, kid.bounds(), child);
    }
}

/// Items of up to four primitives, for a test of the 4-wide leaves.
struct Quads<'a>(&'a mut [Vec<u32>]);

impl LeafSlots for Quads<'_> {
    fn split_at(self, items: usize) -> (Self, Self) {
        let (mine, others) = self.0.split_at_mut(items);
        (Quads(mine), Quads(others))
    }
}

fn node_bits(nodes: &[Node4]) -> Vec<u32> {
    nodes
        .iter()
        .flat_map(|n| n.bounds.iter().flatten().flat_map(|v| v.to_array().map(f32::to_bits)).chain(n.child))
        .collect()
}

/// Clustered boxes of many sizes, so that the tree has leaves of every size and
/// nodes of every width.
fn boxes(n: usize, seed: u64) -> Vec<Aabb> {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|i| {
            let cluster = Vec3A::splat((i % 7) as f32 * 3.0);
            let c = cluster + Vec3A::new(next(), next(), next()) * (1 + i % 5) as f32;
            let r = Vec3A::new(next(), next(), next()) * 0.05;
            Aabb { min: c - r, max: c + r }
        })
        .collect()
}

#[test]
fn the_parallel_layout_is_the_serial_depth_first_one_on_any_thread_count() {
    for (costs, n) in [
        (Costs { width: 4, traversal: 1.0, max_leaf: 8 }, 30_000),
        (Costs { width: 1, traversal: 1.0, max_leaf: 4 }, 9_000),
        (Costs { width: 4, traversal: 1.0, max_leaf: 8 }, 37),
    ] {
        let bounds = boxes(n, n as u64);
        let (tree, order) = build(bounds.clone(), None, &costs);
        let tree = tree.expect("a tree");
        let mut nodes = vec![Node4::EMPTY];
        let mut items = Vec::new();
        serial(&tree, 0, &mut nodes, &mut items, &order, costs.width);
        assert!(nodes.len() > 1, "{n} boxes make more than one node");
        for threads in [1, 2, 5] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
            let (bvh, laid_out) = pool.install(|| {
                let plan = Bvh4::plan(bounds.clone(), &costs).expect("a plan");
                let mut laid_out = vec![Vec::new(); plan.items()];
                let width = costs.width;
                let bvh = plan
                    .finish(Quads(&mut laid_out), |ids, slots| {
                        assert_eq!(slots.0.len(), ids.len().div_ceil(width), "a leaf gets exactly its items");
                        for (item, chunk) in slots.0.iter_mut().zip(ids.chunks(width)) {
                            *item = chunk.to_vec();
                        }
                    })
                    .expect("a tree");
                (bvh, laid_out)
            });
            assert_eq!(node_bits(&bvh.nodes), node_bits(&nodes), "{n} boxes, {threads} threads: nodes");
            assert_eq!(laid_out, items, "{n} boxes, {threads} threads: leaf items");
            assert_eq!(bvh.stack_need, 3 * bvh.stats().depth + 1, "{n} boxes: the depth the layout counted");
        }
    }
}
