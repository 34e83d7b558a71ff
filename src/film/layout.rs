//! Which values a sample gives each pass, and how the filtered ones are interleaved
//! in the sums of [`super::Splats`].

use super::FilmSpec;
use super::ids;
use super::sample::Sample;
use crate::aov::{Aov, Reconstruction};
use glam::Vec3A;

/// Most filtered channels one pixel can hold: every filtered pass and the composite.
pub(super) const MAX_FILTERED: usize = 40;

/// The channel layout of a film's sums.
#[derive(Debug, Clone)]
pub(super) struct Layout {
    /// Whether the beauty is premultiplied over a transparent background.
    pub transparent: bool,
    /// Filtered passes, interleaved in this order, then the composite if kept.
    pub filtered: Vec<Aov>,
    /// Channels per pixel of the sums.
    pub stride: usize,
    /// True if the sums end with the composite (3 channels).
    pub composite: bool,
    /// Passes taken from the nearest sample, interleaved in this order.
    pub nearest: Vec<Aov>,
    /// Channels per pixel of the nearest values.
    pub nearest_stride: usize,
    /// Cryptomatte passes.
    pub ranked: Vec<Aov>,
}

impl Layout {
    pub fn new(spec: &FilmSpec) -> Self {
        let of = |r: Reconstruction| spec.passes.iter().filter(|a| a.reconstruction() == r).collect::<Vec<_>>();
        let (filtered, nearest, ranked) =
            (of(Reconstruction::Filtered), of(Reconstruction::Nearest), of(Reconstruction::Ranked));
        let composite = Layout::keeps_composite(spec);
        let stride = filtered.iter().map(|a| a.channels().len()).sum::<usize>() + if composite { 3 } else { 0 };
        debug_assert!(stride <= MAX_FILTERED);
        let nearest_stride = nearest.iter().map(|a| a.channels().len()).sum();
        Layout {
            transparent: spec.transparent_background,
            filtered,
            stride,
            composite,
            nearest,
            nearest_stride,
            ranked,
        }
    }

    /// True if a film of `spec` keeps the beauty over the background beside its
    /// premultiplied beauty.
    pub fn keeps_composite(spec: &FilmSpec) -> bool {
        spec.transparent_background && spec.passes.contains(Aov::Beauty)
    }

    /// A sample's filtered values, interleaved.
    #[inline]
    pub fn filtered_values(&self, s: &Sample, out: &mut [f32]) {
        let mut at = 0;
        for &aov in &self.filtered {
            let n = aov.channels().len();
            pass_values(aov, self.transparent, s, &mut out[at..at + n]);
            at += n;
        }
        if self.composite {
            out[at..at + 3].copy_from_slice(&s.beauty.to_array());
        }
    }

    /// A sample's nearest-sample values, interleaved.
    #[inline]
    pub fn nearest_values(&self, s: &Sample, out: &mut [f32]) {
        let mut at = 0;
        for &aov in &self.nearest {
            let n = aov.channels().len();
            pass_values(aov, self.transparent, s, &mut out[at..at + n]);
            at += n;
        }
    }
}

/// The id a Cryptomatte pass takes from a sample.
#[inline]
pub(super) fn sample_id(aov: Aov, s: &Sample) -> u32 {
    if aov == Aov::CryptoMaterial { s.material_id } else { s.object_id }
}

/// The values one pass takes from one sample (as many as the pass has channels); a
/// Cryptomatte pass gets the sample's id at full coverage in its first level.
#[inline(always)]
pub(super) fn pass_values(aov: Aov, transparent: bool, s: &Sample, slot: &mut [f32]) {
    let rgb = |slot: &mut [f32], v: Vec3A| slot[..3].copy_from_slice(&v.to_array());
    match aov {
        // `beauty − background` is exact: one of the two is 0.
        Aov::Beauty if transparent => {
            rgb(slot, s.beauty - s.background);
            slot[3] = s.coverage;
        }
        Aov::Beauty => {
            rgb(slot, s.beauty);
            slot[3] = 1.0;
        }
        Aov::Direct => rgb(slot, s.direct),
        Aov::Reflection => rgb(slot, s.reflection),
        Aov::Transmission => rgb(slot, s.transmission),
        Aov::Background => rgb(slot, s.background),
        Aov::Shadow => slot[0] = s.shadow,
        Aov::Normal => rgb(slot, s.normal),
        Aov::Depth => slot[0] = s.depth,
        Aov::Position => rgb(slot, s.position),
        Aov::Albedo => rgb(slot, s.albedo),
        Aov::DiffuseDirect => rgb(slot, s.diffuse_direct),
        Aov::SpecularDirect => rgb(slot, s.specular_direct),
        // Filled by the adaptive sampler once the film is made.
        Aov::Samples | Aov::Noise => slot.fill(0.0),
        Aov::CryptoObject | Aov::CryptoMaterial => ids::single(s.coverage, || sample_id(aov, s), slot),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sample_ranks_its_id_as_a_list_of_one_would() {
        let channels = Aov::CryptoObject.channels().len();
        for coverage in [0.0f32, -0.0, 0.25, 1.0, 3.0, -1.0, f32::NAN, f32::INFINITY, f32::MIN_POSITIVE] {
            for aov in [Aov::CryptoObject, Aov::CryptoMaterial] {
                let s = Sample { coverage, object_id: 0x3f80_0001, material_id: 7, ..Sample::default() };
                let mut ours = vec![f32::NAN; channels];
                pass_values(aov, false, &s, &mut ours);
                let mut entry = [ids::IdWeight::default()];
                if coverage > 0.0 {
                    entry[0] = ids::IdWeight { id: sample_id(aov, &s), weight: coverage };
                }
                let mut listed = vec![f32::NAN; channels];
                ids::ranked(&mut entry, 1.0, &mut listed);
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&ours), bits(&listed), "{aov:?}, coverage {coverage}");
            }
        }
    }
}
