//! The splatting path: every sample goes through the filter into its band's sums, and
//! the bands are added up in band order in a sliding window that hands out the rows
//! no later band can reach.
//!
//! [`Frame::sample_band`] is the per-band sample driver: which samples a band's pixels
//! take and where they land. Everything around it (bands, waves, the window, the
//! order sums are added in) is what keeps the bits independent of threads and
//! tiling, and does not depend on how a band chose its samples.

use super::packet::{BandTally, traced_packet};
use super::{Frame, band_layout};
use crate::accel::PACKET;
use crate::film::sample::Sample;
use crate::film::window::SplatWindow;
use crate::film::{Splats, Strip};
use crate::sampler::PixelSamples;
use rayon::prelude::*;
use std::ops::Range;

/// One band of the image: its own rows, and the rows of it to trace.
#[derive(Debug, Clone)]
pub(super) struct BandRows {
    /// First own row (image rows, 0 at the top).
    pub first: u32,
    /// Own rows.
    pub rows: u32,
    /// The own rows whose samples are needed (all of them, except at a tile's halo).
    pub traced: Range<u32>,
}

impl Frame<'_> {
    /// Renders `rows` (and the halo whose samples reach them) wave by wave; each wave
    /// is summed into the window while the next one renders, and the rows it finishes
    /// go to `consume`.
    pub(super) fn stream_splatted<E>(
        &self,
        rows: Range<u32>,
        consume: &mut dyn FnMut(Strip) -> Result<(), E>,
    ) -> Result<(), E> {
        let (halo, band_rows) = band_layout(self.settings);
        let bands = self.bands(&rows, halo, band_rows);
        let band_bytes = Splats::bytes(self.width, &self.spec, band_rows + 2 * halo, band_rows);
        let wave = self.wave_bands(band_bytes, band_rows);
        let mut window = SplatWindow::new(self.width, rows.clone(), &self.spec);
        // Rendered bands not yet summed, and the rows they finish.
        let mut carried: (Vec<Splats>, u32) = (Vec::new(), rows.start);
        for chunk in bands.chunks(wave) {
            let (fresh, strip) = rayon::join(|| self.render_bands(chunk), || sum(&mut window, &carried));
            if let Some(strip) = strip {
                consume(strip)?;
            }
            // The next band's sums start `halo` rows above its first row: the rows
            // above that are finished once this chunk is summed.
            let next_top = (chunk[chunk.len() - 1].first + band_rows).saturating_sub(halo);
            carried = (fresh, next_top);
        }
        carried.1 = rows.end;
        match sum(&mut window, &carried) {
            Some(strip) => consume(strip),
            None => Ok(()),
        }
    }

    /// The bands, laid out as in a whole render, whose samples reach `rows`.
    pub(super) fn bands(&self, rows: &Range<u32>, halo: u32, band_rows: u32) -> Vec<BandRows> {
        // The rows whose samples can reach `rows`; only those are traced.
        let traced = rows.start.saturating_sub(halo)..(rows.end + halo).min(self.height);
        (0..self.height)
            .step_by(band_rows as usize)
            .filter(|&f| f < traced.end && f + band_rows > traced.start)
            .map(|first| {
                let own = band_rows.min(self.height - first);
                BandRows { first, rows: own, traced: first.max(traced.start)..(first + own).min(traced.end) }
            })
            .collect()
    }

    /// The sums of each band of `chunk`, traced in parallel.
    fn render_bands(&self, chunk: &[BandRows]) -> Vec<Splats> {
        let (halo, _) = band_layout(self.settings);
        chunk
            .par_iter()
            .map(|band| {
                let splats = Splats::new(self.width, self.height, &self.spec, band.first, band.rows, halo);
                let tally = BandTally::new(&self.integrator);
                let mut sums =
                    OwnSums { splats, tally, pixel: PixelSums::default(), samples: [Sample::default(); PACKET] };
                self.sample_band(band, &mut sums);
                self.tally(sums.tally, band.traced.len());
                sums.splats
            })
            .collect()
    }

    /// The per-band sample driver: traces and splats every sample of the band's
    /// traced rows into `sums`, pixel by pixel in row order.
    pub(super) fn sample_band(&self, band: &BandRows, sums: &mut impl RowSums) {
        for row in band.traced.clone() {
            self.sample_row(row, sums);
        }
    }

    /// Traces and splats every sample of row `row` (0 at the top) into `sums`. The
    /// row's camera rays go through the scene [`PACKET`] at
    /// a time (the samples of a few neighbouring pixels, or a part of one pixel's), and
    /// the samples are then splatted one by one in the order one ray at a time would
    /// take them: pixel after pixel, each pixel's samples in sampler order, so the
    /// sums are the same bits.
    fn sample_row(&self, row: u32, sums: &mut impl RowSums) {
        let (settings, (width, height)) = (self.settings, (self.width, self.height));
        // The camera's y runs bottom to top.
        let y = height - 1 - row;
        if settings.samples == 0 {
            // Not a setting a job can have (`sampler::check`); a library caller's film
            // still gets every pixel finished, empty.
            (0..width).for_each(|x| sums.finish_empty(x, row));
            return;
        }
        let mut pixels =
            (0..width).map(|x| (x, PixelSamples::new(settings.sampler, settings.samples, x, y).peekable()));
        let mut current = pixels.next();
        let mut queued: [Queued; PACKET] = [(0, 0.0, 0.0, false); PACKET];
        loop {
            let mut n = 0;
            while n < PACKET {
                let Some((x, offsets)) = current.as_mut() else { break };
                match offsets.next() {
                    Some((sx, sy)) => {
                        queued[n] = (*x, sx, sy, offsets.peek().is_none());
                        n += 1;
                    }
                    None => current = pixels.next(),
                }
            }
            if n == 0 {
                break;
            }
            let points = queued[..n]
                .iter()
                .map(|&(x, sx, sy, _)| ((x as f32 + sx) / width as f32, (y as f32 + sy) / height as f32));
            sums.splat(self, points, &queued[..n], row);
        }
    }
}

/// A queued sample: its pixel's column, its offset in the pixel, and whether it is
/// that pixel's last.
pub(super) type Queued = (u32, f32, f32, bool);

/// Where a row's samples go: one band's sums (a render of its own, [`OwnSums`]), or
/// one per bounce limit of a shared trace ([`super::shared`]).
pub(super) trait RowSums {
    /// Traces the camera rays through `points` (those of `queued`, at most [`PACKET`])
    /// and splats their samples into row `row` ([`splat_sample`]), in order.
    fn splat(&mut self, frame: &Frame<'_>, points: impl Iterator<Item = (f32, f32)>, queued: &[Queued], row: u32);

    /// Finishes pixel `x` of row `row` without a sample.
    fn finish_empty(&mut self, x: u32, row: u32);
}

/// One band's sums, the sample counts, the pixel being gathered, and the packet's
/// samples (kept, not made again for every packet).
struct OwnSums {
    splats: Splats,
    tally: BandTally,
    pixel: PixelSums,
    samples: [Sample; PACKET],
}

impl RowSums for OwnSums {
    fn splat(&mut self, frame: &Frame<'_>, points: impl Iterator<Item = (f32, f32)>, queued: &[Queued], row: u32) {
        traced_packet(&frame.integrator, points, &mut self.tally, &mut self.samples);
        for (&queued, sample) in queued.iter().zip(&self.samples) {
            splat_sample(&mut self.splats, &mut self.pixel, frame, queued, row, sample);
        }
    }

    fn finish_empty(&mut self, x: u32, row: u32) {
        self.splats.finish_pixel(x, row, &Sample::default(), 0.0);
    }
}

/// Splats `sample`, taken at `queued` in row `row`, into `splats`, and finishes its
/// pixel (from what `pixel` gathered) when it is the pixel's last.
pub(super) fn splat_sample(
    splats: &mut Splats,
    pixel: &mut PixelSums,
    frame: &Frame<'_>,
    (x, sx, sy, last): Queued,
    row: u32,
    sample: &Sample,
) {
    // Film coordinates: x to the right, y down from the top of the image.
    let (fx, fy) = (x as f32 + sx, row as f32 + (1.0 - sy));
    pixel.own_weight += splats.add(&frame.settings.filter, fx, fy, sample, (x, row));
    let d2 = (sx - 0.5).powi(2) + (sy - 0.5).powi(2);
    if d2 < pixel.nearest_d2 {
        (pixel.nearest, pixel.nearest_d2) = (*sample, d2);
    }
    if last {
        splats.finish_pixel(x, row, &pixel.nearest, pixel.own_weight);
        *pixel = PixelSums::default();
    }
}

/// What a pixel gathers from its samples: the sample nearest its centre (for the
/// passes that are not filtered) and the weight its own samples put on it.
pub(super) struct PixelSums {
    nearest: Sample,
    nearest_d2: f32,
    own_weight: f32,
}

impl Default for PixelSums {
    fn default() -> Self {
        PixelSums { nearest: Sample::default(), nearest_d2: f32::INFINITY, own_weight: 0.0 }
    }
}

/// Adds the `carried` bands to the window in band order and takes the rows they
/// finish (those above `carried.1`).
fn sum(window: &mut SplatWindow, carried: &(Vec<Splats>, u32)) -> Option<Strip> {
    carried.0.iter().for_each(|band| window.add(band));
    window.take(carried.1)
}
