//! The one-sample path: each camera sample is written straight into its pixel. It
//! gives the splatting path's bits (a lone sample of weight 1 is stored as is) at a
//! fraction of the memory and bookkeeping, which dominate small course scenes.

use super::packet::{BandTally, traced_packet};
use super::{BAND_ROWS, Frame};
use crate::accel::PACKET;
use crate::film::sample::Sample;
use crate::film::{self, Film, Strip};
use rayon::prelude::*;
use std::ops::Range;

/// One-sample renders trace their camera rays in tiles of `[columns, rows]` pixels, a
/// band's height and one packet each: a compact tile keeps the packet's bounds tight,
/// so its rays share more of the tree than a row strip of [`PACKET`] pixels does
/// (README, "Camera tiles": 1.1–1.3× on the 1M meshes' camera rays). Pixels are
/// independent, so the order they are traced in changes no bit.
pub const CAMERA_TILE: [u32; 2] = [PACKET as u32 / BAND_ROWS, BAND_ROWS];
const _: () = assert!(CAMERA_TILE[0] * CAMERA_TILE[1] == PACKET as u32, "a tile is one whole packet");

/// The camera tiles of a band `rows` high across an image `width` wide, left to right,
/// each as its pixels (column, row in the band) row by row: the order one-sample
/// renders trace camera rays in (and `bench rays --tiles`).
pub fn band_tiles(width: u32, rows: u32) -> impl Iterator<Item = impl Iterator<Item = (u32, u32)> + Clone> {
    let [tile_columns, _] = CAMERA_TILE;
    (0..width).step_by(tile_columns as usize).map(move |first| {
        let columns = first..(first + tile_columns).min(width);
        (0..rows).flat_map(move |r| columns.clone().map(move |x| (x, r)))
    })
}

impl Frame<'_> {
    /// Renders `rows` wave by wave, each wave a strip of whole bands (cut from
    /// `rows.start`, as the bands of a whole film of `rows` would be), handed to
    /// `consume` as soon as it is done.
    pub(super) fn stream_direct<E>(
        &self,
        rows: Range<u32>,
        consume: &mut dyn FnMut(Strip) -> Result<(), E>,
    ) -> Result<(), E> {
        let band_bytes = film::strip_bytes(self.width, BAND_ROWS, &self.spec);
        let wave_rows = BAND_ROWS * self.wave_bands(band_bytes, BAND_ROWS) as u32;
        let mut first = rows.start;
        while first < rows.end {
            let end = (first + wave_rows).min(rows.end);
            consume(Strip { first_row: first, film: self.direct_rows(first..end) })?;
            first = end;
        }
        Ok(())
    }

    /// The film of rows `rows`, its bands traced in parallel.
    fn direct_rows(&self, rows: Range<u32>) -> Film {
        let (width, height) = (self.width, self.height);
        let mut film = Film::with_spec(width, rows.len() as u32, self.spec);
        film.bands_mut(BAND_ROWS).into_par_iter().for_each(|mut band| {
            let mut tally = BandTally::new(&self.integrator);
            let mut samples = [Sample::default(); PACKET];
            for pixels in band_tiles(width, band.rows) {
                let point = pixel_centre((width, height), rows.start + band.first_row);
                let n = traced_packet(&self.integrator, pixels.clone().map(point), &mut tally, &mut samples);
                for ((x, r), sample) in pixels.zip(&samples[..n]) {
                    band.store((r * width + x) as usize, sample);
                }
            }
            self.tally(tally, band.rows as usize);
        });
        film
    }
}

/// The image point at the centre of pixel (column, row in a band whose first row is
/// `first_row`, counted from the top) of a `width × height` image.
pub(super) fn pixel_centre((width, height): (u32, u32), first_row: u32) -> impl Fn((u32, u32)) -> (f32, f32) + Copy {
    move |(x, r)| {
        // The camera's y runs bottom to top.
        let y = height - 1 - (first_row + r);
        ((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32)
    }
}
