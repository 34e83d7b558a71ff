//! One trace for renders that differ only in their bounce limit (a bounce sweep, such
//! as the seed's `-bounces 0` … `-bounces 5` of one scene): each camera ray's tree is
//! traced once, as deep as the largest limit, and every limit's pixel is summed from
//! it ([`Integrator::sample_hit_shared`]), so the sweep costs about what its deepest
//! render costs, and each film has the bits of a render of its own.
//!
//! Both fixed-count paths: one centre sample per pixel (the course's renders) straight
//! into the films, and antialiased ones splatted through the filter, each limit's
//! samples into its own sums in the order a render of its own adds them. Whole films:
//! the caller holds one per limit, which a job runner bounds ([`shared_trace_bytes`]).
//! Adaptive sampling decides its samples from the image, which differs per limit.

use super::direct::pixel_centre;
use super::packet::CameraPacket;
use super::splat::{PixelSums, Queued, RowSums, splat_sample};
use super::{BAND_ROWS, Frame, RenderStats, band_layout, band_tiles, one_sample_per_pixel};
use crate::film::sample::{self, Sample};
use crate::film::window::SplatWindow;
use crate::film::{self, Band, Film, FilmSpec, Splats};
use crate::integrator::{Integrator, OccluderHints, SHARED_LIMITS};
use crate::settings::RenderSettings;
use crate::world::World;
use rayon::prelude::*;

/// True when renders with these settings can share one trace across bounce limits
/// ([`render_shared_bounces`]): a fixed number of samples per pixel (not adaptive).
pub fn can_share_bounces(settings: &RenderSettings) -> bool {
    settings.adaptive.is_none()
}

/// The most bytes of pixel buffers [`render_shared_bounces`] holds per limit: its film,
/// and on the splatting path every band's sums (each its rows and two halos) with the
/// window they are added up in.
pub fn shared_trace_bytes(settings: &RenderSettings, width: u32, height: u32, spec: impl Into<FilmSpec>) -> u64 {
    let spec = spec.into();
    let film = film::strip_bytes(width, height, &spec);
    if one_sample_per_pixel(settings) {
        return film;
    }
    let (halo, band_rows) = band_layout(settings);
    let bands = u64::from(height.div_ceil(band_rows.max(1)));
    let band = Splats::bytes(width, &spec, band_rows + 2 * halo, band_rows);
    film.saturating_add(band.saturating_mul(bands)).saturating_add(Splats::bytes(width, &spec, height, height))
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
    if !one_sample_per_pixel(settings) {
        return Some(splatted(world, settings, (width, height), spec, limits.len(), all, progress));
    }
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
                let mut raw = shared.limit(i);
                tally.rays[i] += u64::from(raw.rays);
                tally.non_finite[i] += u64::from(sample::sanitise(&mut raw));
                band.store((r * width + x) as usize, &raw);
            }
        }
    }
    tally
}

/// The splatting path of [`render_shared_bounces`] for the first `n` of `limits`: every
/// band traced once into `n` sums, and each limit's sums added up in band order, as a
/// render of its own adds its bands.
fn splatted(
    world: &World,
    settings: &RenderSettings,
    (width, height): (u32, u32),
    spec: FilmSpec,
    n: usize,
    limits: [u32; SHARED_LIMITS],
    progress: &(dyn Fn(u64) + Sync),
) -> Vec<(Film, RenderStats)> {
    let frame = Frame::new(world, settings, (width, height), spec, progress);
    let (halo, band_rows) = band_layout(settings);
    let bands = frame.bands(&(0..height), halo, band_rows);
    let done: Vec<SharedSums> = bands
        .par_iter()
        .map(|band| {
            let splats = (0..n).map(|_| Splats::new(width, height, &spec, band.first, band.rows, halo)).collect();
            let mut sums = SharedSums {
                splats,
                pixels: (0..n).map(|_| PixelSums::default()).collect(),
                limits,
                tally: Tally { rays: [0; SHARED_LIMITS], non_finite: [0; SHARED_LIMITS] },
                hints: frame.integrator.hints(),
                packet: CameraPacket::new(),
            };
            frame.sample_band(band, &mut sums);
            progress(band.traced.len() as u64);
            sums
        })
        .collect();
    (0..n)
        .map(|i| {
            let mut window = SplatWindow::new(width, 0..height, &spec);
            done.iter().filter_map(|sums| sums.splats.get(i)).for_each(|band| window.add(band));
            let film = window.take(height).map_or_else(|| Film::with_spec(width, 0, spec), |strip| strip.film);
            let stats = RenderStats {
                rays: done.iter().map(|sums| sums.tally.rays[i]).sum(),
                non_finite: done.iter().map(|sums| sums.tally.non_finite[i]).sum(),
                adaptive: None,
            };
            (film, stats)
        })
        .collect()
}

/// One band's sums for each limit of a shared trace, and what it traces with.
struct SharedSums {
    splats: Vec<Splats>,
    pixels: Vec<PixelSums>,
    limits: [u32; SHARED_LIMITS],
    tally: Tally,
    hints: OccluderHints,
    packet: CameraPacket,
}

impl RowSums for SharedSums {
    fn splat(&mut self, frame: &Frame<'_>, points: impl Iterator<Item = (f32, f32)>, queued: &[Queued], row: u32) {
        let n = self.packet.trace(&frame.integrator, points);
        let CameraPacket { rays, hits } = &self.packet;
        for ((ray, &hit), &queued) in rays.iter().zip(hits).zip(queued).take(n) {
            let shared = frame.integrator.sample_hit_shared(ray, hit, &mut self.hints, self.limits);
            for (i, (splats, pixel)) in self.splats.iter_mut().zip(&mut self.pixels).enumerate() {
                let mut raw = shared.limit(i);
                self.tally.rays[i] += u64::from(raw.rays);
                self.tally.non_finite[i] += u64::from(sample::sanitise(&mut raw));
                splat_sample(splats, pixel, frame, queued, row, &raw);
            }
        }
    }

    fn finish_empty(&mut self, x: u32, row: u32) {
        self.splats.iter_mut().for_each(|splats| splats.finish_pixel(x, row, &Sample::default(), 0.0));
    }
}
