//! Cryptomatte accumulation: per pixel, the filter weight of the samples that hit
//! each id, then the ids ranked by weight into id/coverage pairs.
//!
//! A pixel keeps at most [`SLOTS`] ids per pass, more than the
//! [`crate::cryptomatte::LEVELS`] written: an id arriving at a full list replaces the
//! lightest entry if it outweighs it, so only footprints with more than `SLOTS`
//! distinct ids lose coverage, and only from ids that would not be written anyway.
//! Every step runs in sample and band order, so the result is deterministic.

use crate::cryptomatte::LEVELS;

/// Ids kept per pixel and Cryptomatte pass while samples are added.
pub(super) const SLOTS: usize = 8;

/// One id and the filter weight of the samples that hit it; weight 0 is an empty slot.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct IdWeight {
    pub id: u32,
    pub weight: f32,
}

/// Adds weight `w` to `id` in a pixel's `list`.
#[inline]
pub(super) fn add(list: &mut [IdWeight], id: u32, w: f32) {
    if !(w > 0.0) {
        return;
    }
    let mut lightest = 0;
    for (i, entry) in list.iter_mut().enumerate() {
        if entry.weight == 0.0 {
            *entry = IdWeight { id, weight: w };
            return;
        }
        if entry.id == id {
            entry.weight += w;
            return;
        }
        lightest = i;
    }
    // Full: the first of the lightest entries gives way to a heavier newcomer.
    for (i, entry) in list.iter().enumerate() {
        if entry.weight < list[lightest].weight {
            lightest = i;
        }
    }
    if let Some(entry) = list.get_mut(lightest).filter(|e| e.weight < w) {
        *entry = IdWeight { id, weight: w };
    }
}

/// Writes the [`LEVELS`] heaviest ids of `list` (sorted in place) as
/// `(id as float bits, weight / total)` pairs into `out`, heaviest first, ties by
/// smaller id; empty levels are `(0, 0)`.
pub(super) fn ranked(list: &mut [IdWeight], total: f32, out: &mut [f32]) {
    list.sort_by(|a, b| b.weight.total_cmp(&a.weight).then(a.id.cmp(&b.id)));
    for (level, pair) in out.chunks_exact_mut(2).take(LEVELS).enumerate() {
        match list.get(level).filter(|e| e.weight > 0.0 && total > 0.0) {
            Some(e) => {
                pair[0] = f32::from_bits(e.id);
                pair[1] = e.weight / total;
            }
            None => pair.fill(0.0),
        }
    }
}

/// What [`ranked`] writes for a pixel of one sample: its id at full `coverage` in the
/// first level (the one-entry list at total weight 1, where `coverage / 1.0` is
/// `coverage`), every other level `(0, 0)`; without the sort and the division, which as
/// a call per pixel and pass were 3 % of assignment4's CPU. `id` is asked only of a
/// sample that covers the pixel (asking every sample cost the one-sample path 0.14 %
/// more instructions).
#[inline(always)]
pub(super) fn single(coverage: f32, id: impl FnOnce() -> u32, out: &mut [f32]) {
    out.fill(0.0);
    if let [id_bits, weight, ..] = out
        && coverage > 0.0
    {
        *id_bits = f32::from_bits(id());
        *weight = coverage;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_gather_per_id_and_rank_heaviest_first() {
        let mut list = [IdWeight::default(); SLOTS];
        for (id, w) in [(7, 0.25), (9, 0.5), (7, 0.5), (3, 0.25)] {
            add(&mut list, id, w);
        }
        let mut out = [0.0f32; 2 * LEVELS];
        ranked(&mut list, 2.0, &mut out);
        assert_eq!(out[..6], [f32::from_bits(7), 0.375, f32::from_bits(9), 0.25, f32::from_bits(3), 0.125]);
        assert!(out[6..].iter().all(|&v| v == 0.0));
    }

    #[test]
    fn a_full_list_keeps_the_heaviest_ids() {
        let mut list = [IdWeight::default(); SLOTS];
        for id in 0..SLOTS as u32 {
            add(&mut list, id + 1, 1.0 + id as f32);
        }
        add(&mut list, 100, 0.5);
        assert!(!list.iter().any(|e| e.id == 100), "a lighter newcomer is dropped");
        add(&mut list, 200, 5.5);
        assert!(list.iter().any(|e| e.id == 200) && !list.iter().any(|e| e.id == 1), "the lightest gives way");
    }
}
