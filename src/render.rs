//! Drives the integrator over the image in bands of rows spread across rayon's threads.
//!
//! Each pixel depends only on its own coordinates, so the film is the same bit for bit
//! for any thread count or scheduling order. Samples go straight into the film's
//! planes: no per-pixel record outlives its pixel.

use crate::aov::PassSet;
use crate::film::Film;
use crate::integrator::Integrator;
use crate::settings::RenderSettings;
use crate::world::World;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Rows per work item: small enough to balance two cores on a 200-row image.
const BAND_ROWS: u32 = 4;

/// What a render did, for the summary line.
#[derive(Debug, Clone, Copy, Default)]
pub struct RenderStats {
    /// Rays traced (camera, shadow and secondary).
    pub rays: u64,
}

/// Renders `world` into a new film holding `passes`. `progress` is called with the
/// number of rows just finished (from any thread).
pub fn render(
    world: &World,
    settings: &RenderSettings,
    width: u32,
    height: u32,
    passes: PassSet,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, RenderStats) {
    let integrator = Integrator::new(world, *settings, passes);
    let rays = AtomicU64::new(0);
    let mut film = Film::new(width, height, passes);
    film.bands_mut(BAND_ROWS).into_par_iter().for_each(|mut band| {
        let rows = BAND_ROWS.min(height - band.first_row);
        let mut band_rays = 0u64;
        for r in 0..rows {
            // Row 0 is the top of the image; the camera's y runs bottom to top.
            let y = (height - 1 - (band.first_row + r)) as f32;
            for x in 0..width {
                let sample = integrator.sample((x as f32 + 0.5) / width as f32, (y + 0.5) / height as f32);
                band_rays += sample.rays as u64;
                band.store((r * width + x) as usize, &sample);
            }
        }
        rays.fetch_add(band_rays, Ordering::Relaxed);
        progress(rows as u64);
    });
    (film, RenderStats { rays: rays.into_inner() })
}
