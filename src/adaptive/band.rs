//! One band of rows of an adaptive render: its filtered sums (every pass, and the
//! error estimate's moments), what each of its pixels has taken so far, and the
//! tracing of one round.

use super::estimate::Moments;
use super::sequence::PixelSequence;
use crate::film::sample::{self, Sample};
use crate::film::{FilmSpec, Splats};
use crate::filter::Filter;
use crate::integrator::{Integrator, OccluderHints};
use glam::Vec3A;
use std::collections::BTreeMap;
use std::ops::Range;

/// What the round's tracing needs to know about the image.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Image width and height.
    pub size: (u32, u32),
    /// The reconstruction filter.
    pub filter: Filter,
    /// The rows traced (the output rows and the rows their values depend on).
    pub traced: Range<u32>,
}

/// One pixel's sampling so far.
#[derive(Debug, Clone, Copy)]
pub struct PixelState {
    /// Samples taken.
    pub taken: u32,
    /// What every sample it has taken showed, while they all showed one flat surface
    /// ([`Flat::admits`]); `None` once one did not.
    pub flat: Option<Flat>,
    /// The filter weight its own samples gave it.
    own_weight: f32,
    /// Squared distance of its sample nearest the centre.
    nearest_d2: f32,
}

/// A band's sums and its own pixels' states.
pub struct Band {
    /// Own rows that are traced.
    rows: Range<u32>,
    splats: Splats,
    /// The error estimate's sums.
    pub moments: Moments,
    /// Per own traced pixel, row-major.
    pub pixels: Vec<PixelState>,
    /// Nearest samples of the pixels whose own samples have given them no weight yet
    /// (only under filters too small to reach the pixel's centre from everywhere).
    unweighted: BTreeMap<usize, Sample>,
    /// Rays traced and samples sanitised.
    pub rays: u64,
    /// Samples that held NaN or ±∞ (stored as 0).
    pub non_finite: u64,
}

/// Spread of the first samples' colours, per channel relative to max(1, |value|), up
/// to which a pixel is still flat: a quarter of an 8-bit step.
const FLAT_SPREAD: f32 = 1.0 / 1024.0;

impl Band {
    /// A band owning rows `first..first + own` (of which those in `frame.traced` are
    /// traced), with sums reaching `halo` rows beyond.
    pub fn new(frame: &Frame, spec: &FilmSpec, (first, own): (u32, u32), halo: u32) -> Self {
        let (width, height) = frame.size;
        let rows = first.max(frame.traced.start)..(first + own).min(frame.traced.end);
        let state = PixelState { taken: 0, flat: None, own_weight: 0.0, nearest_d2: f32::INFINITY };
        Band {
            splats: Splats::new(width, height, spec, first, own, halo),
            moments: Moments::new(width, height, first, own, halo),
            pixels: vec![state; rows.len() * width as usize],
            rows,
            unweighted: BTreeMap::new(),
            rays: 0,
            non_finite: 0,
        }
    }

    /// Brings every pixel `active` marks (indexed over `frame.traced`, row-major) up to
    /// `total` samples.
    pub fn trace_round(&mut self, integrator: &Integrator<'_>, frame: &Frame, total: u32, active: &[bool]) {
        let width = frame.size.0;
        let mut hints = integrator.hints();
        for row in self.rows.clone() {
            for x in 0..width {
                let global = ((row - frame.traced.start) * width + x) as usize;
                if active.get(global).copied().unwrap_or(false) {
                    self.trace_pixel(integrator, frame, (x, row), total, &mut hints);
                }
            }
        }
    }

    fn trace_pixel(
        &mut self,
        integrator: &Integrator<'_>,
        frame: &Frame,
        (x, row): (u32, u32),
        total: u32,
        hints: &mut OccluderHints,
    ) {
        let (width, height) = frame.size;
        let local = ((row - self.rows.start) * width + x) as usize;
        // The camera's y runs bottom to top.
        let y = height - 1 - row;
        let sequence = PixelSequence::new(x, y);
        let mut state = self.pixels[local];
        let first_round = state.taken == 0;
        for index in state.taken..total {
            let (sx, sy) = sequence.position(index);
            let sample =
                self.traced(integrator, (x as f32 + sx) / width as f32, (y as f32 + sy) / height as f32, hints);
            // Film coordinates: x to the right, y down from the top of the image.
            let (fx, fy) = (x as f32 + sx, row as f32 + (1.0 - sy));
            state.own_weight += self.splats.add(&frame.filter, fx, fy, &sample, (x, row));
            self.moments.add(&frame.filter, fx, fy, sample.beauty.to_array());
            let d2 = (sx - 0.5).powi(2) + (sy - 0.5).powi(2);
            if d2 < state.nearest_d2 {
                state.nearest_d2 = d2;
                // Weight 1 here only records Z and P; a pixel still without weight
                // keeps the sample for its fallback.
                self.splats.finish_pixel(x, row, &sample, 1.0);
                if state.own_weight == 0.0 {
                    self.unweighted.insert(local, sample);
                }
            }
            if state.own_weight > 0.0 {
                self.unweighted.remove(&local);
            }
            state.flat = if first_round && index == 0 {
                Flat::of(&sample)
            } else {
                state.flat.filter(|flat| flat.admits(&sample))
            };
        }
        state.taken = state.taken.max(total);
        self.pixels[local] = state;
    }

    /// The camera sample at image point `(u, v)`, with non-finite values set to 0.
    #[inline]
    fn traced(&mut self, integrator: &Integrator<'_>, u: f32, v: f32, hints: &mut OccluderHints) -> Sample {
        let mut traced = integrator.sample_with(u, v, hints);
        self.rays += u64::from(traced.rays);
        self.non_finite += u64::from(sample::sanitise(&mut traced));
        traced
    }

    /// The band's sums, with the fallback of every pixel its own samples never weighed.
    pub fn into_splats(mut self, width: u32) -> Splats {
        for (local, sample) in std::mem::take(&mut self.unweighted) {
            let (x, row) = (local as u32 % width, self.rows.start + local as u32 / width);
            self.splats.finish_pixel(x, row, &sample, 0.0);
        }
        self.splats
    }
}

/// What a flat pixel's samples hit, bit for bit: coverage, normal, albedo and shadow.
/// Neighbours with equal surfaces show one surface with no edge between their samples
/// (a miss has coverage, normal, albedo and shadow 0).
pub type Surface = [u32; 8];

/// The first sample of a pixel whose samples have all shown one flat surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flat {
    /// What it hit.
    pub surface: Surface,
    /// Its colour (kept as three floats: 12 bytes, not a `Vec3A`'s 16).
    beauty: [f32; 3],
}

impl Flat {
    /// The first sample `s` of a pixel, if it can start a flat run: no reflected or
    /// transmitted light.
    fn of(s: &Sample) -> Option<Flat> {
        let (n, a) = (s.normal.to_array(), s.albedo.to_array());
        let surface = [s.coverage, n[0], n[1], n[2], a[0], a[1], a[2], s.shadow].map(f32::to_bits);
        let direct_only = s.reflection == Vec3A::ZERO && s.transmission == Vec3A::ZERO;
        direct_only.then_some(Flat { surface, beauty: s.beauty.to_array() })
    }

    /// True if `s` shows the same flat surface: the same coverage, normal, albedo and
    /// shadow, no reflected or transmitted light, and a colour within [`FLAT_SPREAD`]
    /// of the first's.
    fn admits(&self, s: &Sample) -> bool {
        let (p, q) = (Vec3A::from_array(self.beauty), s.beauty);
        let close = ((p - q).abs().cmple(p.abs().max(Vec3A::ONE) * FLAT_SPREAD)).all();
        Flat::of(s).is_some_and(|other| other.surface == self.surface) && close
    }
}
