//! A camera sample under several bounce limits, as one trace gives it
//! ([`super::Integrator::sample_hit_shared`]).

use crate::film::sample::Sample;
use glam::Vec3A;

/// Most bounce limits one trace serves ([`super::Integrator::sample_hit_shared`]).
pub const SHARED_LIMITS: usize = 8;

/// A camera sample under several bounce limits ([`super::Integrator::sample_hit_shared`]): the
/// passes no limit changes once, those it changes per limit.
#[derive(Debug, Clone, Copy)]
pub struct SharedSample<const N: usize> {
    /// The first limit's sample.
    pub(super) sample: Sample,
    pub(super) beauty: [Vec3A; N],
    pub(super) reflection: [Vec3A; N],
    pub(super) transmission: [Vec3A; N],
    pub(super) rays: [u32; N],
}

impl<const N: usize> SharedSample<N> {
    /// The sample under the `i`-th limit (the first's for an index beyond them).
    #[inline]
    pub fn limit(&self, i: usize) -> Sample {
        let Some(&beauty) = self.beauty.get(i) else { return self.sample };
        let (reflection, transmission, rays) = (self.reflection[i], self.transmission[i], self.rays[i]);
        Sample { beauty, reflection, transmission, rays, ..self.sample }
    }
}
