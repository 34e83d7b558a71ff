//! How a node's items are split once its plane is chosen: by the plane (measuring both
//! sides' centroid boxes), or at the median when no plane separates them.

use super::Items;
use crate::geometry::Aabb;
use glam::{BVec3A, Vec3A};

/// Splits in half at the median centroid of the widest centroid axis.
pub(super) fn median_split(items: &mut Items<'_>, centroids: &Aabb) -> usize {
    let n = items.len();
    let extent = centroids.max - centroids.min;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    // Select on (box, id) pairs, then write both back: the same order as selecting the
    // items themselves.
    let mut pairs: Vec<(Aabb, u32)> = items.boxes.iter().copied().zip(items.ids.iter().copied()).collect();
    pairs.select_nth_unstable_by(n / 2, |a, b| a.0.center()[axis].total_cmp(&b.0.center()[axis]));
    for (i, (b, id)) in pairs.into_iter().enumerate() {
        items.boxes[i] = b;
        items.ids[i] = id;
    }
    n / 2
}

/// Moves the items for which `left` holds to the front (in their order; the others'
/// order is the swaps'), measuring both sides' centroid boxes on the way (their boxes
/// come from the bins: see [`super::bins::Bins::side_bounds`]). Which side an item
/// falls on is predictable when the input is ordered in space (a grid, a scan) and a
/// coin toss when it is not (a soup), where the branch's misses were a quarter of the
/// build; so the first items decide between a loop that branches on the side and one
/// that does not. Both give the same order and boxes.
pub(super) fn partition(items: &mut Items<'_>, left: impl Fn(&Aabb) -> bool) -> (usize, Aabb, Aabb) {
    let sample = &items.boxes[..items.len().min(PARTITION_SAMPLE)];
    let mut sides = sample.iter().map(&left);
    let mut previous = sides.next();
    let flips = sides.filter(|&side| previous.replace(side) != Some(side)).count();
    if flips * 8 > sample.len() { partition_branch_free(items, left) } else { partition_branching(items, left) }
}

/// Items whose sides [`partition`] looks at to choose its loop.
const PARTITION_SAMPLE: usize = 256;

fn partition_branching(items: &mut Items<'_>, left: impl Fn(&Aabb) -> bool) -> (usize, Aabb, Aabb) {
    let (mut mid, mut l, mut r) = (0, Aabb::EMPTY, Aabb::EMPTY);
    for i in 0..items.len() {
        let item = items.boxes[i];
        if left(&item) {
            l = l.grow(item.center());
            items.swap(i, mid);
            mid += 1;
        } else {
            r = r.grow(item.center());
        }
    }
    (mid, l, r)
}

/// [`partition_branching`] without branching on the side: a left item trades places
/// with the first right one, a right item writes itself back, through indices chosen
/// by the side (two conditional moves, where selecting both boxes' four vectors took
/// twelve operations; 3–6 % of the 1M soup's build), and both centroid boxes are grown
/// and one of each kept.
fn partition_branch_free(items: &mut Items<'_>, left: impl Fn(&Aabb) -> bool) -> (usize, Aabb, Aabb) {
    let (mut mid, mut l, mut r) = (0, Aabb::EMPTY, Aabb::EMPTY);
    for i in 0..items.len() {
        let (item, first_right) = (items.boxes[i], items.boxes[mid]);
        let (id, first_right_id) = (items.ids[i], items.ids[mid]);
        let is_left = left(&item);
        let mask = BVec3A::splat(is_left);
        let pick = |a: &Aabb, b: &Aabb| Aabb {
            min: Vec3A::select(mask, a.min, b.min),
            max: Vec3A::select(mask, a.max, b.max),
        };
        // Both sides grown and one kept: a box picked by index lived in memory, and
        // each item's union waited for the previous one's store.
        let (grown_l, grown_r) = (l.grow(item.center()), r.grow(item.center()));
        l = pick(&grown_l, &l);
        r = pick(&r, &grown_r);
        let (item_to, first_right_to) = if is_left { (mid, i) } else { (i, mid) };
        items.boxes[first_right_to] = first_right;
        items.ids[first_right_to] = first_right_id;
        items.boxes[item_to] = item;
        items.ids[item_to] = id;
        mid += usize::from(is_left);
    }
    (mid, l, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_partition_loops_give_the_same_order_and_centroid_boxes() {
        let mut next = super::super::tests::uniform(7);
        for n in [0, 1, 2, 7, 300, 2000] {
            let boxes: Vec<Aabb> = (0..n)
                .map(|_| {
                    let c = Vec3A::new(next(), next(), next());
                    Aabb { min: c - next() * 0.01, max: c + next() * 0.01 }
                })
                .collect();
            let bits = |b: Aabb| [b.min, b.max].map(|v| v.to_array().map(f32::to_bits));
            for split in [0.0, 0.3, 0.5, 1.0] {
                let left = |item: &Aabb| item.center().x < split;
                let run = |branch_free: bool| {
                    let (mut b, mut ids) = (boxes.clone(), (0..n as u32).collect::<Vec<_>>());
                    let mut items = Items { boxes: &mut b, ids: &mut ids };
                    let (mid, l, r) = if branch_free {
                        partition_branch_free(&mut items, left)
                    } else {
                        partition_branching(&mut items, left)
                    };
                    // Each box moved with its index.
                    for (moved, &id) in b.iter().zip(&ids) {
                        assert_eq!(bits(*moved), bits(boxes[id as usize]), "{n} items split at {split}");
                    }
                    (mid, ids, bits(l), bits(r))
                };
                let (mid, ids, l, r) = run(false);
                assert_eq!(run(true), (mid, ids.clone(), l, r), "{n} items split at {split}");
                let centres = |side: bool| {
                    boxes.iter().filter(|b| left(b) == side).fold(Aabb::EMPTY, |acc, b| acc.grow(b.center()))
                };
                assert_eq!((l, r), (bits(centres(true)), bits(centres(false))), "{n} items split at {split}");
                assert!(ids[..mid].iter().all(|&i| left(&boxes[i as usize])), "{n} items split at {split}");
                assert!(ids[mid..].iter().all(|&i| !left(&boxes[i as usize])), "{n} items split at {split}");
            }
        }
    }
}
