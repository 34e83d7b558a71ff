//! Centroid bins: which bin a box's centre falls in on each axis, the bins' boxes and
//! counts for a node, and the cheapest plane between them.

use super::Costs;
use crate::geometry::Aabb;
use glam::Vec3A;

/// Most centroid bins per axis.
pub(super) const BINS: usize = 32;

/// Per-axis bin boxes and counts.
#[derive(Clone, Copy)]
pub(super) struct Bins {
    bounds: [[Aabb; BINS]; 3],
    counts: [[u32; BINS]; 3],
}

impl Bins {
    pub(super) const EMPTY: Bins = Bins { bounds: [[Aabb::EMPTY; BINS]; 3], counts: [[0; BINS]; 3] };

    #[inline]
    pub(super) fn merge(mut self, other: &Bins) -> Bins {
        self.absorb(other, BINS);
        self
    }

    /// Adds `other`'s first `count` bins of each axis to this one's.
    #[inline]
    fn absorb(&mut self, other: &Bins, count: usize) {
        for axis in 0..3 {
            for b in 0..count.min(BINS) {
                self.bounds[axis][b] = self.bounds[axis][b].union(other.bounds[axis][b]);
                self.counts[axis][b] += other.counts[axis][b];
            }
        }
    }

    /// The boxes of the items in bins `..split` and `split..count` of `axis`: the
    /// unions of the bins' boxes, which are the unions of their items' boxes, so the
    /// same bits as measuring the items (min and max are exact), without a union per
    /// item in the partition.
    pub(super) fn side_bounds(&self, axis: usize, split: usize, count: usize) -> (Aabb, Aabb) {
        let bounds = &self.bounds[axis % 3];
        let (below, above) = bounds[..count.min(BINS)].split_at(split.min(count).min(BINS));
        let union = |side: &[Aabb]| side.iter().fold(Aabb::EMPTY, |acc, b| acc.union(*b));
        (union(below), union(above))
    }

    /// Empties the first `count` bins of each axis, all a node of that many bins uses:
    /// a whole `Bins::EMPTY` (3.4 kB) copied per node cost 2 % of a build.
    #[inline]
    fn reset(&mut self, count: usize) {
        for axis in 0..3 {
            self.bounds[axis].iter_mut().take(count).for_each(|b| *b = Aabb::EMPTY);
            self.counts[axis].iter_mut().take(count).for_each(|c| *c = 0);
        }
    }
}

/// Maps centroids to bins: `⌊(c − min)·scale⌋`, clamped to `count − 1`.
#[derive(Clone, Copy)]
pub(super) struct Binner {
    min: Vec3A,
    scale: Vec3A,
    /// Bins in use.
    count: usize,
    /// `count − 1` in every lane, the clamp of [`Binner::bins`] (kept here: the
    /// compiler recomputed the conversion per item).
    last: Vec3A,
}

impl Binner {
    #[inline]
    pub(super) fn new(min: Vec3A, scale: Vec3A, count: usize) -> Binner {
        Binner { min, scale, count, last: Vec3A::splat((count - 1) as f32) }
    }

    /// The bins of a box's centre on the three axes (one 4-wide multiply: the same
    /// bits per axis as three scalar ones).
    #[inline]
    pub(super) fn bins(&self, item: &Aabb) -> [usize; 3] {
        truncate(self.position(item)).map(|bin| bin as usize % BINS)
    }

    /// `item`'s centre in bin units, clamped to `0..=count − 1` in f32 (maxps/minps;
    /// NaN and −∞ → 0, +∞ → the last bin, as the saturating cast and `min` gave), so
    /// that truncating it is one cheap conversion: the plain casts were the hottest
    /// line of the build on 10M triangles. The same bins for every input, so the same
    /// tree.
    #[inline(always)]
    fn position(&self, item: &Aabb) -> Vec3A {
        ((item.center() - self.min) * self.scale).max(Vec3A::ZERO).min(self.last)
    }

    /// Bits 0–2: the axes on which `item`'s centre falls in a bin below `split`, i.e.
    /// `bins(item)[axis] < split` for each axis, from the same lanes; the partition
    /// needs one axis, and taking it from the three bins cost a store and a reload per
    /// item (the partition's hottest lines in a one-thread build).
    #[inline(always)]
    pub(super) fn below(&self, item: &Aabb, split: usize) -> u32 {
        below(self.position(item), split)
    }

    /// Bins `items` into the first `count` bins of `bins` (what was there is dropped).
    #[inline]
    pub(super) fn fill(&self, items: &[Aabb], bins: &mut Bins) {
        bins.reset(self.count);
        // Two sets of bins, alternate items in each: neighbouring items of an ordered
        // mesh fall in the same bin, and one set makes each item's union wait for the
        // previous one's store. Unions and counts do not depend on the order, so the
        // bins are the same.
        if items.len() < TWO_BIN_SETS {
            items.iter().for_each(|item| self.add(bins, item));
            return;
        }
        let mut odd = Bins::EMPTY;
        let pairs = items.chunks_exact(2);
        if let [last] = pairs.remainder() {
            self.add(bins, last);
        }
        for pair in pairs {
            self.add(bins, &pair[0]);
            self.add(&mut odd, &pair[1]);
        }
        bins.absorb(&odd, self.count);
    }

    #[inline(always)]
    fn add(&self, bins: &mut Bins, item: &Aabb) {
        for (axis, b) in self.bins(item).into_iter().enumerate() {
            bins.bounds[axis][b] = bins.bounds[axis][b].union(*item);
            bins.counts[axis][b] += 1;
        }
    }
}

/// Nodes from this many items on bin into two sets (see [`Binner::fill`]); smaller
/// ones are not worth the merge.
const TWO_BIN_SETS: usize = 256;

/// The lanes of `position` (each in `0..BINS`, not NaN) whose truncation is below
/// `split`, as bits: [`truncate`]'s conversion and one compare, without leaving the
/// register.
#[inline(always)]
fn below(position: Vec3A, split: usize) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        use safe_arch::{cast_to_m128_from_m128i, cmp_lt_mask_i32_m128i, m128, move_mask_m128, set_splat_i32_m128i};
        let bins = safe_arch::truncate_m128_to_m128i(m128(position.into()));
        let lower = cmp_lt_mask_i32_m128i(bins, set_splat_i32_m128i(split as i32));
        move_mask_m128(cast_to_m128_from_m128i(lower)) as u32 & 0b111
    }
    #[cfg(not(target_arch = "x86_64"))]
    truncate(position)
        .iter()
        .enumerate()
        .fold(0, |bits, (axis, &bin)| bits | (u32::from((bin as usize) < split) << axis))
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

/// The plane (axis, first bin of the right side) with the lowest unnormalised SAH cost
/// among the first `count` bins.
#[inline]
pub(super) fn cheapest_plane(bins: &Bins, count: usize, extent: &Vec3A, costs: &Costs) -> Option<(f32, usize, usize)> {
    let bins_used = count.min(BINS);
    let mut best: Option<(f32, usize, usize)> = None;
    // Every suffix's cost, written by each axis' right sweep before its left sweep reads
    // it (so one array serves the three axes).
    let mut right_cost = [0.0f32; BINS];
    for axis in (0..3).filter(|&axis| extent[axis] > 0.0) {
        let (bounds, counts) = (&bins.bounds[axis], &bins.counts[axis]);
        let (mut acc, mut count) = (Aabb::EMPTY, 0u32);
        for b in (1..bins_used).rev() {
            acc = acc.union(bounds[b]);
            count += counts[b];
            right_cost[b] = acc.half_area() * costs.leaf(count as usize);
        }
        // The suffix from b + 1 holds all items but the prefix through b.
        let total = count + counts[0];
        let (mut acc, mut count) = (Aabb::EMPTY, 0);
        for b in 0..bins_used - 1 {
            acc = acc.union(bounds[b]);
            count += counts[b];
            if count == 0 || count == total {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Positions that probe every bin edge and every special value.
    fn probe_values() -> Vec<f32> {
        let mut values = vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.0, 0.0, f32::MIN_POSITIVE, -1e30, 1e30];
        values.extend((0..=33 * 8).map(|i| i as f32 / 8.0));
        values.extend((1..=32).flat_map(|b| [b as f32 - f32::EPSILON * b as f32, b as f32 + f32::EPSILON * b as f32]));
        values
    }

    /// Point boxes at the probe values, the axes mixed.
    fn probe_items() -> Vec<Aabb> {
        let values = probe_values();
        (0..values.len())
            .map(|i| {
                let p = Vec3A::new(values[i], values[(i * 7 + 3) % values.len()], values[(i * 13 + 5) % values.len()]);
                Aabb { min: p, max: p }
            })
            .collect()
    }

    #[test]
    fn bins_are_those_of_the_saturating_cast_for_every_position() {
        // The bins before the f32 clamp: a saturating cast, then the last bin.
        let reference = |binner: &Binner, count: usize, item: &Aabb| {
            ((item.center() - binner.min) * binner.scale).to_array().map(|x| (x as usize).min(count - 1))
        };
        for count in [4, 5, 17, 32] {
            let binner = Binner::new(Vec3A::ZERO, Vec3A::ONE, count);
            for item in probe_items() {
                assert_eq!(binner.bins(&item), reference(&binner, count, &item), "count {count}, {item:?}");
            }
        }
    }

    #[test]
    fn the_partition_side_is_the_bin_compare_on_every_axis() {
        for count in [4, 5, 17, 32] {
            let binner = Binner::new(Vec3A::ZERO, Vec3A::ONE, count);
            for item in probe_items() {
                let bins = binner.bins(&item);
                for split in 0..=count {
                    let expected = (0..3).fold(0, |bits, axis| bits | (u32::from(bins[axis] < split) << axis));
                    assert_eq!(binner.below(&item, split), expected, "count {count}, split {split}, {item:?}");
                }
            }
        }
    }

    #[test]
    fn two_bin_sets_and_reused_bins_give_the_bins_of_one_fresh_set() {
        // Every bit of the first `count` bins of each axis.
        let bits = |bins: &Bins, count: usize| {
            let boxes = bins.bounds.iter().flat_map(|axis| &axis[..count]);
            let corners = boxes.flat_map(|b| [b.min.to_array(), b.max.to_array()]).flatten().map(f32::to_bits);
            (
                corners.collect::<Vec<_>>(),
                bins.counts.iter().flat_map(|axis| &axis[..count]).copied().collect::<Vec<_>>(),
            )
        };
        let mut items = probe_items();
        items.retain(|b| b.min.is_finite());
        // Boxes with extent, in a few thousand, so that both the one-set and the two-set
        // loops run, with odd and even lengths.
        let items: Vec<Aabb> = (0..3001)
            .map(|i| {
                let b = items[i % items.len()];
                Aabb {
                    min: b.min - Vec3A::splat((i % 5) as f32 * 0.25),
                    max: b.max + Vec3A::splat((i % 3) as f32 * 0.5),
                }
            })
            .collect();
        for count in [4, 9, 32] {
            let binner = Binner::new(Vec3A::splat(-2.0), Vec3A::splat(count as f32 / 40.0), count);
            for n in [0, 1, 255, 256, 257, 3000, 3001] {
                let mut one_set = Bins::EMPTY;
                items[..n].iter().for_each(|item| binner.add(&mut one_set, item));
                // Scratch left dirty by another node's binning.
                let mut reused = Bins::EMPTY;
                binner.fill(&items, &mut reused);
                binner.fill(&items[..n], &mut reused);
                assert_eq!(bits(&reused, count), bits(&one_set, count), "{count} bins, {n} items");
            }
        }
    }
}
