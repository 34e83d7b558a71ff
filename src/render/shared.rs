//! One trace for renders that differ only in their bounce limit (a bounce sweep, such
//! as the seed's `-bounces 0` … `-bounces 5` of one scene): each camera ray's tree is
//! traced once, as deep as the largest limit, and every limit's pixel is summed from
//! it ([`Integrator::sample_hit_shared`]), so the sweep costs about what its deepest
//! render costs, and each film has the bits of a render of its own.
//!
//! The one-sample path only (every pixel its centre sample: the course's renders),
//! into whole films: the caller holds one per limit, which a job runner bounds.

use super::direct::pixel_centre;
use super::packet::CameraPacket;
use super::{BAND_ROWS, RenderStats, band_tiles, one_sample_per_pixel};
use crate::film::sample;
use crate::film::{Band, Film, FilmSpec};
use crate::integrator::{Integrator, SHARED_LIMITS};
use crate::settings::RenderSettings;
use crate::world::World;
use rayon::prelude::*;

/// True when renders with these settings can share one trace across bounce limits
/// ([`render_shared_bounces`]): one centre sample per pixel, no adaptive sampling.
pub fn can_share_bounces(settings: &RenderSettings) -> bool {
    one_sample_per_pixel(settings)
}

/// Renders `world` once for each bounce limit of `limits` (1 to [`SHARED_LIMITS`] of
/// them, any order), from one trace: per limit, in `limits`' order, the film and
/// stats that [`super::render`] gives with `settings.bounces` set to it, bit for bit
/// and ray for ray. `progress` counts rows as they finish. `None` when the settings
/// cannot share a trace ([`can_share_bounces`]) or `limits` has no or too many limits.
pub fn render_shared_bounces(
    world: &World,
    settings: &RenderSettings,
    (width, height): (u32, u32),
    spec: impl Into<FilmSpec>,
    limits: &[u32],
    progress: &(dyn Fn(u64) + Sync),
) -> Option<Vec<(Film, RenderStats)>> {
    let (&last, spec) = (limits.last()?, spec.into());
    if !can_share_bounces(settings) || limits.len() > SHARED_LIMITS {
        return None;
    }
    // Unused slots repeat the last limit: the same work as it, results dropped.
    let all: [u32; SHARED_LIMITS] = std::array::from_fn(|i| limits.get(i).copied().unwrap_or(last));
    let integrator = Integrator::new(world, *settings, spec.passes);
    let mut films: Vec<Film> = limits.iter().map(|_| Film::with_spec(width, height, spec)).collect();
    let mut per_film: Vec<std::vec::IntoIter<Band<'_>>> =
        films.iter_mut().map(|film| film.bands_mut(BAND_ROWS).into_iter()).collect();
    // Band i of every film, together: one worker fills them from the same trace.
    let mut bands: Vec<Vec<Band<'_>>> = Vec::new();
    while let Some(band) = per_film.iter_mut().map(Iterator::next).collect::<Option<Vec<Band<'_>>>>() {
        bands.push(band);
    }
    let tallies: Vec<Tally> = bands
        .into_par_iter()
        .map(|mut band| {
            let tally = fill(&integrator, (width, height), all, &mut band);
            progress(u64::from(band.first().map_or(0, |b| b.rows)));
            tally
        })
        .collect();
    drop(per_film);
    let stats = |i: usize| RenderStats {
        rays: tallies.iter().map(|t| t.rays[i]).sum(),
        non_finite: tallies.iter().map(|t| t.non_finite[i]).sum(),
        adaptive: None,
    };
    Some(films.into_iter().enumerate().map(|(i, film)| (film, stats(i))).collect())
}

/// Per limit, the rays traced and the samples sanitised in one band.
struct Tally {
    rays: [u64; SHARED_LIMITS],
    non_finite: [u64; SHARED_LIMITS],
}

/// Traces band `bands[0]`'s camera tiles once and stores each limit's samples into its
/// film's band.
fn fill(
    integrator: &Integrator<'_>,
    (width, height): (u32, u32),
    limits: [u32; SHARED_LIMITS],
    bands: &mut [Band<'_>],
) -> Tally {
    let mut tally = Tally { rays: [0; SHARED_LIMITS], non_finite: [0; SHARED_LIMITS] };
    let Some((first_row, rows)) = bands.first().map(|b| (b.first_row, b.rows)) else { return tally };
    let (mut hints, mut packet) = (integrator.hints(), CameraPacket::new());
    for pixels in band_tiles(width, rows) {
        let n = packet.trace(integrator, pixels.clone().map(pixel_centre((width, height), first_row)));
        for ((ray, &hit), (x, r)) in packet.rays.iter().zip(&packet.hits).zip(pixels).take(n) {
            let shared = integrator.sample_hit_shared(ray, hit, &mut hints, limits);
            for (i, band) in bands.iter_mut().enumerate() {
                let raw = shared.limit(i);
                tally.rays[i] += u64::from(raw.rays);
                // Stored from here: a sample is a few hundred bytes, and copying it out
                // through a sanitising function cost more than the store.
                if sample::is_finite(&raw) {
                    band.store((r * width + x) as usize, &raw);
                } else {
                    tally.non_finite[i] += 1;
                    band.store((r * width + x) as usize, &sample::sanitised(&raw));
                }
            }
        }
    }
    tally
}
