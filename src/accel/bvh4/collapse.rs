//! The binary build tree folded into 4-wide nodes, in the layout a depth-first walk
//! gives (a node's subtrees contiguous, leaves packed in the order met), written in
//! parallel: every subtree knows its node and item counts ([`Tree::nodes4`],
//! [`Tree::items`]), so each one fills its own part of the arrays on any thread and
//! the layout does not depend on the thread count.

use super::{COUNT_BITS, LEAF, MAX_ITEMS, MAX_LEAF_ITEMS, Node4, STACK, TooLarge, is_leaf, leaf_count};
use crate::accel::build::{Costs, Tree, build};
use crate::accel::bvh4::Bvh4;
use crate::geometry::Aabb;
use rayon::prelude::*;

/// Subtrees with at least this many leaf items are laid out on other threads.
const PARALLEL_ITEMS: u32 = 1024;

/// Where the caller stores leaf items: split into disjoint parts, one per subtree, so
/// that subtrees fill theirs in parallel.
pub(in crate::accel) trait LeafSlots: Send + Sized {
    /// The first `items` items and the rest.
    fn split_at(self, items: usize) -> (Self, Self);
}

impl LeafSlots for &mut [u32] {
    fn split_at(self, items: usize) -> (Self, Self) {
        self.split_at_mut(items)
    }
}

/// A built binary tree waiting for its leaf storage: [`Plan::items`] says how many
/// leaf items the caller must make room for, [`Plan::finish`] lays the tree out.
pub(in crate::accel) struct Plan {
    tree: Option<Tree>,
    order: Vec<u32>,
}

impl Bvh4 {
    /// Builds the binary tree over `bounds` priced by `costs`; a leaf of `n`
    /// primitives takes `⌈n / costs.width⌉` items.
    pub(in crate::accel) fn plan(bounds: Vec<Aabb>, costs: &Costs) -> Result<Plan, TooLarge> {
        Self::plan_references(bounds, None, costs)
    }

    /// [`Bvh4::plan`] over references: box `i` covers part of primitive `owners[i]`
    /// (all of it with `None`), and a leaf takes `⌈distinct primitives / costs.width⌉`
    /// items, whose primitives its `leaf` callback stores once each.
    pub(in crate::accel) fn plan_references(
        bounds: Vec<Aabb>,
        owners: Option<&[u32]>,
        costs: &Costs,
    ) -> Result<Plan, TooLarge> {
        // A leaf of `max_leaf` primitives must fit in one leaf reference.
        assert!(costs.max_leaf.div_ceil(costs.width) <= MAX_LEAF_ITEMS as usize, "leaf too large for its reference");
        let (tree, order) = build(bounds, owners, costs);
        if tree.as_ref().is_some_and(|tree| tree.items() > MAX_ITEMS) {
            return Err(TooLarge);
        }
        Ok(Plan { tree, order })
    }
}

impl Plan {
    /// Leaf items the tree needs.
    pub fn items(&self) -> usize {
        self.tree.as_ref().map_or(0, |tree| tree.items() as usize)
    }

    /// Lays the tree out: `leaf(primitives, slots)` stores a leaf's primitives
    /// (indices into the bounds) in `slots`, exactly its items long, which `slots`
    /// (exactly [`Plan::items`] long) is cut into.
    pub fn finish<S: LeafSlots>(self, slots: S, leaf: impl Fn(&[u32], S) + Sync) -> Result<Bvh4, TooLarge> {
        let Plan { tree, order } = self;
        let layout = Layout { order: &order, leaf };
        let mut nodes = vec![Node4::EMPTY; tree.as_ref().map_or(1, |tree| tree.nodes4().max(1)) as usize];
        let depth = match &tree {
            None => 1,
            Some(Tree::Leaf { bounds, first, count, items }) => {
                layout.store(*first, *count, slots);
                nodes[0].set(0, bounds, leaf_ref(0, *items));
                1
            }
            Some(inner) => layout.collapse(inner, &mut nodes, 0, slots, 0),
        };
        if let Some(tree) = tree {
            tree.drop_in_parallel();
        }
        let bvh = Bvh4 { nodes, stack_need: 3 * depth + 1, prefetch: true };
        debug_assert_eq!(bvh.stats().depth, depth);
        if bvh.stack_need > STACK {
            return Err(TooLarge);
        }
        Ok(bvh)
    }
}

impl Bvh4 {
    /// The tree's surface-area-heuristic price: the node visits and leaf items a ray
    /// entering the root box from a uniformly random direction and place expects,
    /// a node visit counted as `traversal` items. What [`crate::accel::Triangles`]
    /// compares to choose between trees built over the same primitives.
    pub(in crate::accel) fn sah_cost(&self, traversal: f32) -> f32 {
        let root = self.nodes.first().map_or(Aabb::EMPTY, |root| {
            used_slots(root).fold(Aabb::EMPTY, |bounds, slot| bounds.union(root.child_bounds(slot)))
        });
        let children: f32 = self
            .nodes
            .iter()
            .flat_map(|node| used_slots(node).map(move |slot| (node, slot)))
            .map(|(node, slot)| {
                let reference = node.child[slot];
                let price = if is_leaf(reference) { leaf_count(reference) as f32 } else { traversal };
                node.child_bounds(slot).half_area() * price
            })
            .sum();
        let area = root.half_area();
        if area > 0.0 { traversal + children / area } else { traversal }
    }
}

/// The slots of `node` that hold a child.
fn used_slots(node: &Node4) -> impl Iterator<Item = usize> + '_ {
    (0..4).filter(|&slot| node.used(slot))
}

/// The reference to a leaf of `items` items starting at item `first`.
fn leaf_ref(first: u32, items: u32) -> u32 {
    debug_assert!((1..=MAX_LEAF_ITEMS).contains(&items));
    LEAF | (first << COUNT_BITS) | (items - 1)
}

/// What every subtree's layout shares: the build order and the caller's leaf store.
struct Layout<'o, F> {
    order: &'o [u32],
    leaf: F,
}

/// An inner subtree waiting for its layout: its tree, nodes, first node's index,
/// item slots and first item's index.
type Pending<'t, 'n, S> = (&'t Tree, &'n mut [Node4], u32, S, u32);

impl<F> Layout<'_, F> {
    fn store<S: LeafSlots>(&self, first: u32, count: u32, slots: S)
    where
        F: Fn(&[u32], S),
    {
        (self.leaf)(&self.order[first as usize..(first + count) as usize], slots);
    }

    /// Writes the 4-wide node for the binary inner node `tree` into `nodes[0]`
    /// (index `base`) and its subtrees after it; `nodes` is exactly `tree.nodes4()`
    /// long and `slots` exactly `tree.items()`, the first at index `first_item`.
    /// Returns the subtree's depth in 4-wide nodes (the traversal stack's bound).
    fn collapse<S: LeafSlots>(&self, tree: &Tree, nodes: &mut [Node4], base: u32, slots: S, first_item: u32) -> usize
    where
        F: Fn(&[u32], S) + Sync,
    {
        let Tree::Inner { children, items, .. } = tree else { return 0 };
        let Some((node, mut rest)) = nodes.split_first_mut() else { return 0 };
        let (kids, len) = Tree::four_children(children);
        let (mut next_node, mut next_item, mut slots) = (base + 1, first_item, slots);
        let mut pending: [Option<Pending<'_, '_, S>>; 4] = [None, None, None, None];
        for (slot, kid) in kids[..len].iter().enumerate() {
            let (mine, others) = slots.split_at(kid.items() as usize);
            slots = others;
            match kid {
                Tree::Leaf { bounds, first, count, items } => {
                    self.store(*first, *count, mine);
                    node.set(slot, bounds, leaf_ref(next_item, *items));
                }
                Tree::Inner { bounds, nodes4, .. } => {
                    let (kid_nodes, others) = std::mem::take(&mut rest).split_at_mut(*nodes4 as usize);
                    rest = others;
                    node.set(slot, bounds, next_node);
                    pending[slot] = Some((kid, kid_nodes, next_node, mine, next_item));
                    next_node += nodes4;
                }
            }
            next_item += kid.items();
        }
        let lay_out = |(kid, kid_nodes, kid_base, kid_slots, kid_first): Pending<'_, '_, S>| {
            self.collapse(kid, kid_nodes, kid_base, kid_slots, kid_first)
        };
        let deepest = if *items >= PARALLEL_ITEMS {
            pending.into_par_iter().flatten().map(lay_out).max()
        } else {
            pending.into_iter().flatten().map(lay_out).max()
        };
        1 + deepest.unwrap_or(0)
    }
}

#[cfg(test)]
mod tests;
