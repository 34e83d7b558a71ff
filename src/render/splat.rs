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
    fn bands(&self, rows: &Range<u32>, halo: u32, band_rows: u32) -> Vec<BandRows> {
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
                let mut splats = Splats::new(self.width, self.height, &self.spec, band.first, band.rows, halo);
                let mut tally = BandTally::new(&self.integrator);
                self.sample_band(band, &mut splats, &mut tally);
                self.tally(tally, band.traced.len());
                splats
            })
            .collect()
    }

    /// The per-band sample driver: traces and splats every sample of the band's
    /// traced rows into `splats`, pixel by pixel in row order.
    fn sample_band(&self, band: &BandRows, splats: &mut Splats, tally: &mut BandTally) {
        for row in band.traced.clone() {
            self.sample_row(row, splats, tally);
        }
    }

    /// Traces and splats every sample of row `row` (0 at the top); `tally` gathers rays
    /// and non-finite samples. The row's camera rays go through the scene [`PACKET`] at
    /// a time (the samples of a few neighbouring pixels, or a part of one pixel's), and
    /// the samples are then splatted one by one in the order one ray at a time would
    /// take them: pixel after pixel, each pixel's samples in sampler order, so the
    /// sums are the same bits.
    fn sample_row(&self, row: u32, splats: &mut Splats, tally: &mut BandTally) {
        let (settings, (width, height)) = (self.settings, (self.width, self.height));
        // The camera's y runs bottom to top.
        let y = height - 1 - row;
        if settings.samples == 0 {
            // Not a setting a job can have (`sampler::check`); a library caller's film
            // still gets every pixel finished, empty.
            (0..width).for_each(|x| splats.finish_pixel(x, row, &Sample::default(), 0.0));
            return;
        }
        let mut pixels =
            (0..width).map(|x| (x, PixelSamples::new(settings.sampler, settings.samples, x, y).peekable()));
        let mut current = pixels.next();
        let mut pixel = PixelSums::default();
        // Each queued sample: its pixel's column, its offset in the pixel, and whether
        // it is that pixel's last.
        let mut queued = [(0u32, 0.0f32, 0.0f32, false); PACKET];
        let mut samples = [Sample::default(); PACKET];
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
            traced_packet(&self.integrator, points, tally, &mut samples);
            for (&(x, sx, sy, last), sample) in queued[..n].iter().zip(&samples) {
                // Film coordinates: x to the right, y down from the top of the image.
                let (fx, fy) = (x as f32 + sx, row as f32 + (1.0 - sy));
                pixel.own_weight += splats.add(&settings.filter, fx, fy, sample, (x, row));
                let d2 = (sx - 0.5).powi(2) + (sy - 0.5).powi(2);
                if d2 < pixel.nearest_d2 {
                    (pixel.nearest, pixel.nearest_d2) = (*sample, d2);
                }
                if last {
                    splats.finish_pixel(x, row, &pixel.nearest, pixel.own_weight);
                    pixel = PixelSums::default();
                }
            }
        }
    }
}

/// What a pixel gathers from its samples: the sample nearest its centre (for the
/// passes that are not filtered) and the weight its own samples put on it.
struct PixelSums {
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
