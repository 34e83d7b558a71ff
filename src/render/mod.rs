//! Drives the integrator over the image in bands of rows spread across rayon's threads,
//! and hands the rows on as [`Strip`]s as soon as they are finished.
//!
//! Each pixel's samples depend only on its own coordinates ([`crate::sampler`]), each
//! band sums them into its own [`film::Splats`] (its rows plus a halo as deep as the filter
//! reaches), and the bands are added up in band order; band sizes depend only on the
//! settings. So the film is the same bit for bit for any thread count or scheduling
//! order. With the defaults (one sample at the pixel centre, a box of radius ½) every
//! pixel is exactly its centre sample, written straight into its strip.
//!
//! Bands are rendered in waves of a few per thread, top to bottom. While one wave
//! renders, the previous one is summed into a [`film::window::SplatWindow`], and the rows no later
//! band can reach leave it as a strip for the writers. So a render holds two waves and
//! the window, whose size is set by the band height, the filter and the image width,
//! never by its height; [`render`] and [`render_rows`] collect the strips into a film.

mod direct;
mod packet;
mod shared;
mod splat;

pub use direct::{CAMERA_TILE, band_tiles};
pub use shared::{can_share_bounces, render_shared_bounces, shared_trace_bytes};

use crate::adaptive::{self, AdaptiveStats};
use crate::aov::Aov;
use crate::film::{self, Film, FilmSpec, Splats, Strip};
use crate::filter::Filter;
use crate::integrator::Integrator;
use crate::sampler::SamplerKind;
use crate::settings::RenderSettings;
use crate::world::World;
use packet::BandTally;
use std::convert::Infallible;
use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

/// Rows per work item: small enough to balance two cores on a 200-row image.
const BAND_ROWS: u32 = 4;

/// Bytes of band buffers a wave aims to hold: a few per thread, so that a 4K image
/// with every pass and a tent filter keeps its waves to tens of megabytes.
const WAVE_BYTES: u64 = 32 << 20;

/// Most rows in a wave: taller images still reach their writers in several strips,
/// which then compress while the rest renders.
const WAVE_ROWS: u32 = 64;

/// Images of at most this many rows are one wave (as far as [`WAVE_BYTES`] allows).
/// Each wave ends by waiting for its slowest band: the four waves of a course image
/// (200 rows) cost the seed lines 3–5 % of their wall, and in a batch the writer
/// completes the last strip while the next job renders, so no overlap is lost. Taller
/// images keep [`WAVE_ROWS`], so what a render holds stops growing with the height.
const ONE_WAVE_ROWS: u32 = 256;

/// What a render did, for the summary line.
#[derive(Debug, Clone, Copy, Default)]
pub struct RenderStats {
    /// Rays traced (camera, shadow and secondary).
    pub rays: u64,
    /// Samples that held NaN or ±∞ in some pass (stored as 0); 0 for a sound scene.
    pub non_finite: u64,
    /// What adaptive sampling did (samples per pixel, rounds), when it was on.
    pub adaptive: Option<AdaptiveStats>,
}

/// Renders `world` into a new film of `spec`: a [`FilmSpec`], or just the passes
/// (with the background opaque). `progress` is called with the number of rows just
/// finished (from any thread).
pub fn render(
    world: &World,
    settings: &RenderSettings,
    width: u32,
    height: u32,
    spec: impl Into<FilmSpec>,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, RenderStats) {
    render_rows(world, settings, (width, height), 0..height, spec, progress)
}

/// Renders rows `rows` (0 at the top) of the `width × height` image: a film of
/// `rows.len()` rows holding exactly the bits those rows have in a whole render, for
/// any range. The splatting path traces the [`halo_rows`] above and below the range
/// too (their samples reach into it) and sums each band as the whole render does, so
/// a pixel gets the same contributions in the same order. `progress` counts the rows
/// traced, halo included.
pub fn render_rows(
    world: &World,
    settings: &RenderSettings,
    (width, height): (u32, u32),
    rows: Range<u32>,
    spec: impl Into<FilmSpec>,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, RenderStats) {
    let spec = spec.into();
    if let Some(adaptive) = adaptive_rows(world, settings, (width, height), &rows, spec, progress) {
        return adaptive;
    }
    let frame = Frame::new(world, settings, (width, height), spec, progress);
    let rows = frame.clip(rows);
    let path = if one_sample_per_pixel(settings) { Path::Direct } else { Path::Splatted };
    collected(&frame, rows, path)
}

/// Adaptive sampling ([`crate::adaptive`]) decides every round over the whole image,
/// so it renders by itself and its film comes whole; `None` for fixed-count sampling.
fn adaptive_rows(
    world: &World,
    settings: &RenderSettings,
    size: (u32, u32),
    rows: &Range<u32>,
    spec: FilmSpec,
    progress: &(dyn Fn(u64) + Sync),
) -> Option<(Film, RenderStats)> {
    let adaptive = settings.adaptive.as_ref()?;
    let (film, stats) = adaptive::render_rows(world, settings, adaptive, size, rows.clone(), spec, progress);
    Some((film, RenderStats { rays: stats.rays, non_finite: stats.non_finite, adaptive: Some(stats) }))
}

/// The general path, which [`render`] takes unless each pixel is one centre sample:
/// samples splatted through the filter into per-band sums. Public so that tests can
/// check that both paths give the same bits where both apply.
pub fn render_splatted(
    world: &World,
    settings: &RenderSettings,
    width: u32,
    height: u32,
    spec: impl Into<FilmSpec>,
    progress: &(dyn Fn(u64) + Sync),
) -> (Film, RenderStats) {
    let frame = Frame::new(world, settings, (width, height), spec.into(), progress);
    collected(&frame, 0..height, Path::Splatted)
}

/// The whole-film path, for tests to hold the streamed one against: every band of
/// `rows` is rendered before any is summed, as one wave into one window (the
/// splatting path) or one strip (the one-sample path), so nothing is handed on
/// before the last sample is in. The bits are [`render_rows`]'s.
pub fn render_unstreamed(
    world: &World,
    settings: &RenderSettings,
    (width, height): (u32, u32),
    rows: Range<u32>,
    spec: impl Into<FilmSpec>,
) -> (Film, RenderStats) {
    let spec = spec.into();
    if let Some(adaptive) = adaptive_rows(world, settings, (width, height), &rows, spec, &|_| {}) {
        return adaptive;
    }
    let mut frame = Frame::new(world, settings, (width, height), spec, &|_| {});
    frame.whole = true;
    let rows = frame.clip(rows);
    let path = if one_sample_per_pixel(settings) { Path::Direct } else { Path::Splatted };
    collected(&frame, rows, path)
}

/// Renders rows `rows` of the `width × height` image as [`render_rows`] does, handing
/// each run of finished rows to `consume` in order, top to bottom, as soon as no
/// sample still to come can reach it; the strips put together are the film
/// [`render_rows`] returns, bit for bit. The first error `consume` returns stops the
/// render and is returned.
pub fn render_strips<E>(
    world: &World,
    settings: &RenderSettings,
    (width, height): (u32, u32),
    rows: Range<u32>,
    spec: impl Into<FilmSpec>,
    progress: &(dyn Fn(u64) + Sync),
    consume: &mut dyn FnMut(Strip) -> Result<(), E>,
) -> Result<RenderStats, E> {
    let spec = spec.into();
    if let Some((film, stats)) = adaptive_rows(world, settings, (width, height), &rows, spec, progress) {
        consume(Strip { first_row: rows.start.min(height), film })?;
        return Ok(stats);
    }
    let frame = Frame::new(world, settings, (width, height), spec, progress);
    let rows = frame.clip(rows);
    let path = if one_sample_per_pixel(settings) { Path::Direct } else { Path::Splatted };
    frame.stream(rows, path, consume)?;
    Ok(frame.stats())
}

/// Which way pixels are made.
#[derive(Clone, Copy)]
enum Path {
    /// Each pixel is its centre sample.
    Direct,
    /// Samples splatted through the filter.
    Splatted,
}

/// The strips of `rows` stacked into one film.
fn collected(frame: &Frame<'_>, rows: Range<u32>, path: Path) -> (Film, RenderStats) {
    let mut film = Film::with_spec(frame.width, 0, frame.spec);
    film.reserve_rows(rows.len() as u32);
    let appended: Result<(), Infallible> = frame.stream(rows, path, &mut |strip| {
        film.append(strip.film);
        Ok(())
    });
    match appended {
        Ok(()) => (film, frame.stats()),
        Err(never) => match never {},
    }
}

/// One render's fixed inputs and running counts.
struct Frame<'a> {
    integrator: Integrator<'a>,
    settings: &'a RenderSettings,
    width: u32,
    height: u32,
    spec: FilmSpec,
    progress: &'a (dyn Fn(u64) + Sync),
    rays: AtomicU64,
    non_finite: AtomicU64,
    /// Every band in one wave ([`render_unstreamed`]).
    whole: bool,
}

impl<'a> Frame<'a> {
    fn new(
        world: &'a World,
        settings: &'a RenderSettings,
        (width, height): (u32, u32),
        spec: FilmSpec,
        progress: &'a (dyn Fn(u64) + Sync),
    ) -> Self {
        Frame {
            integrator: Integrator::new(world, *settings, spec.passes),
            settings,
            width,
            height,
            spec,
            progress,
            rays: AtomicU64::new(0),
            non_finite: AtomicU64::new(0),
            whole: false,
        }
    }

    fn clip(&self, rows: Range<u32>) -> Range<u32> {
        rows.start.min(self.height)..rows.end.min(self.height)
    }

    fn stats(&self) -> RenderStats {
        let (rays, non_finite) = (self.rays.load(Ordering::Relaxed), self.non_finite.load(Ordering::Relaxed));
        RenderStats { rays, non_finite, adaptive: None }
    }

    /// Adds a finished band's counts and reports its `rows` traced.
    fn tally(&self, tally: BandTally, rows: usize) {
        self.rays.fetch_add(tally.rays, Ordering::Relaxed);
        self.non_finite.fetch_add(tally.non_finite, Ordering::Relaxed);
        (self.progress)(rows as u64);
    }

    /// Bands per wave for bands of `band_bytes` buffers each and `band_rows` rows:
    /// at least two per thread, so that every thread has work to the end of a wave.
    fn wave_bands(&self, band_bytes: u64, band_rows: u32) -> usize {
        if self.whole {
            return (self.height / band_rows.max(1) + 1) as usize;
        }
        wave_bands(band_bytes, band_rows, rayon::current_num_threads(), self.height)
    }

    fn stream<E>(
        &self,
        rows: Range<u32>,
        path: Path,
        consume: &mut dyn FnMut(Strip) -> Result<(), E>,
    ) -> Result<(), E> {
        match path {
            Path::Direct => self.stream_direct(rows, consume),
            Path::Splatted => self.stream_splatted(rows, consume),
        }
    }
}

/// The bands' layout as `(band rows, halo rows)`: a tile cut on multiples of the band
/// rows splits the work as the renderer does, and the halo is how many rows beyond
/// its own a sample can reach (0 when each pixel is its centre sample).
pub fn band_rows_and_halo(settings: &RenderSettings) -> (u32, u32) {
    if one_sample_per_pixel(settings) {
        return (BAND_ROWS, 0);
    }
    let (halo, band_rows) = band_layout(settings);
    (band_rows, halo)
}

/// How many rows above and below `rows` [`render_rows`] traces beyond the range.
pub fn halo_rows(settings: &RenderSettings, height: u32, rows: &Range<u32>) -> u32 {
    let (_, halo) = band_rows_and_halo(settings);
    rows.start.min(halo) + height.saturating_sub(rows.end).min(halo)
}

/// The splatting path's halo depth and rows per band. A sample reaches at most
/// ⌈reach + ½⌉ rows beyond its own; bands at least twice that deep keep the halo from
/// outweighing the band.
fn band_layout(settings: &RenderSettings) -> (u32, u32) {
    let halo = (settings.filter.reach() + 0.5).ceil() as u32;
    (halo, BAND_ROWS.max(2 * halo))
}

/// The most bytes of pixel buffers [`render`] holds at once for this image: the film
/// it collects, plus on the splatting path what [`render_strips`] holds besides
/// while streaming ([`stream_bytes`]: band sums and their window; the one-sample
/// path's strips are the film's rows). A streamed render (a job's) holds only
/// [`stream_bytes`]; tiles and merges hold a film.
pub fn buffer_bytes(settings: &RenderSettings, width: u32, height: u32, spec: impl Into<FilmSpec>) -> u64 {
    let spec = spec.into();
    let composite = if spec.transparent_background && spec.passes.contains(Aov::Beauty) { 12 } else { 0 };
    let per_pixel = film::bytes_per_pixel(spec.passes).max(4) as u64 + composite;
    // Saturating: a size of u32::MAX² is to be refused, not to wrap to a small figure.
    let film_bytes = u64::from(width).saturating_mul(u64::from(height)).saturating_mul(per_pixel);
    if one_sample_per_pixel(settings) {
        return film_bytes;
    }
    film_bytes.saturating_add(stream_bytes(settings, width, height, spec))
}

/// The most bytes of pixel buffers [`render_strips`] holds at once (on this many
/// threads): on the one-sample path the strip of the wave being traced; on the
/// splatting path two waves of band sums (one tracing, one being summed), the window
/// of rows they reach (a wave's rows and two halos) and the strip it hands out. It
/// depends on the width, the passes and the filter, not on the height beyond one wave.
pub fn stream_bytes(settings: &RenderSettings, width: u32, height: u32, spec: impl Into<FilmSpec>) -> u64 {
    let spec = spec.into();
    let threads = rayon::current_num_threads();
    if one_sample_per_pixel(settings) {
        let band = film::strip_bytes(width, BAND_ROWS, &spec);
        let rows = (BAND_ROWS as u64 * wave_bands(band, BAND_ROWS, threads, height) as u64).min(u64::from(height));
        return film::strip_bytes(width, 1, &spec).saturating_mul(rows);
    }
    let (halo, band_rows) = band_layout(settings);
    let band = Splats::bytes(width, &spec, band_rows + 2 * halo, band_rows);
    let wave = wave_bands(band, band_rows, threads, height) as u64;
    let window_rows = ((wave + 1) * u64::from(band_rows) + 2 * u64::from(halo)).min(u64::from(height));
    let rows = u32::try_from(window_rows).unwrap_or(u32::MAX);
    let window = Splats::bytes(width, &spec, rows, rows);
    let strip = film::strip_bytes(width, rows, &spec);
    band.saturating_mul(2 * wave).saturating_add(window).saturating_add(strip)
}

/// Bands per wave for bands of `band_bytes` buffers each and `band_rows` rows, of an
/// image `height` rows tall: the fewer that [`WAVE_BYTES`] and [`WAVE_ROWS`] (or the
/// whole height, up to [`ONE_WAVE_ROWS`]) allow, and at least two per thread, so that
/// every thread has work to the end of a wave.
fn wave_bands(band_bytes: u64, band_rows: u32, threads: usize, height: u32) -> usize {
    let by_bytes = (WAVE_BYTES / band_bytes.max(1)) as usize;
    let by_rows = if height <= ONE_WAVE_ROWS {
        height.div_ceil(band_rows.max(1)) as usize
    } else {
        (WAVE_ROWS / band_rows.max(1)) as usize
    };
    by_bytes.min(by_rows).max(2 * threads)
}

/// True when every pixel is exactly its centre sample: one uniform sample and a box
/// filter too small to reach a neighbour's centre (the default, and the course's).
fn one_sample_per_pixel(settings: &RenderSettings) -> bool {
    settings.adaptive.is_none()
        && settings.samples == 1
        && settings.sampler == SamplerKind::Uniform
        && matches!(settings.filter, Filter::Box { radius } if radius <= 1.0)
}
