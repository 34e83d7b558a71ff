//! Per-pass linear f32 planes, and the filtered sums they are made from. Nothing is
//! tonemapped here.
//!
//! Most passes are reconstructed the same way: a pixel is `Σ w·v / Σ w` over the
//! samples its filter reaches (see [`crate::filter`]), so linear relations between
//! passes survive filtering. Where a camera ray misses, the `background` pass holds
//! the background colour and every breakdown pass 0, so a filtered film keeps
//! `beauty + background·[transparent] = direct + reflection + transmission + background`
//! (see [`FilmSpec::transparent_background`]); with one sample per pixel a pixel is
//! all hit or all miss. Filtered normals (`N`) are averages, so shorter than 1 at edges.
//!
//! Two passes are not averaged: `Z` and `P` are the depth and position of the pixel's
//! own sample nearest its centre (ties go to the earlier sample), since a mean of two
//! depths is a surface that is not there. The Cryptomatte passes rank each pixel's ids
//! by the filter weight of the samples that hit them (`ids`). A pixel whose
//! filter weights all vanish (a tiny box or Gaussian missing every sample) takes every
//! pass from that same nearest sample.
//!
//! Samples are summed into [`Splats`], one per band of rows with a halo as deep as the
//! filter reaches, and the bands are added up in band order ([`window::SplatWindow`]),
//! so the film is the same bit for bit whatever thread filled which band. A render
//! hands out its rows as [`Strip`]s as soon as they are finished, so the writers can
//! take them without the whole film ever being held.

use crate::aov::{Aov, PassSet, Reconstruction};
use ids::{IdWeight, SLOTS};
use sample::Sample;
use std::ops::Range;

mod ids;
mod layout;
pub mod sample;
mod splats;
pub mod window;

use layout::Layout;
pub use splats::Splats;

/// One pass's pixels, channel-interleaved, rows top to bottom.
#[derive(Debug, Clone)]
pub struct Plane {
    /// Which pass.
    pub aov: Aov,
    /// `width × height × channels` values.
    pub data: Vec<f32>,
}

/// What a film holds and what its alpha means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FilmSpec {
    /// The passes to hold.
    pub passes: PassSet,
    /// `false` (the default): the background is part of the picture, the beauty is the
    /// colour seen and A = 1 everywhere. `true`: camera-ray misses are RGBA 0, the
    /// beauty is premultiplied by A, the (filtered) coverage, and the background is only
    /// in the `background` pass.
    pub transparent_background: bool,
}

impl FilmSpec {
    /// `passes` with the background part of the picture (A = 1).
    pub fn opaque(passes: PassSet) -> Self {
        FilmSpec { passes, transparent_background: false }
    }

    /// True if a film of this spec keeps the beauty over the background beside its
    /// premultiplied beauty ([`Film::composite`]).
    pub fn keeps_composite(&self) -> bool {
        Layout::keeps_composite(self)
    }
}

impl From<PassSet> for FilmSpec {
    fn from(passes: PassSet) -> Self {
        FilmSpec::opaque(passes)
    }
}

/// The planes of the passes a job asked for, and nothing else.
#[derive(Debug, Clone)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// One plane per requested pass, in [`Aov::ALL`] order.
    pub planes: Vec<Plane>,
    /// True if the beauty is premultiplied over a transparent background.
    pub transparent_background: bool,
    /// With a transparent background, the beauty as it would be over the background
    /// (filtered like every pass, so the same bits as the opaque beauty): what 8-bit
    /// images show. Empty otherwise.
    composite: Vec<f32>,
}

/// Finished rows `first_row .. first_row + film.height` of an image: what a streamed
/// render hands its writers, top to bottom.
#[derive(Debug, Clone)]
pub struct Strip {
    /// The strip's first row, counted from the top of the image.
    pub first_row: u32,
    /// Its rows, every pass.
    pub film: Film,
}

/// Bytes of film per pixel for `passes` (for refusing absurd sizes before allocating).
pub fn bytes_per_pixel(passes: PassSet) -> usize {
    passes.iter().map(|a| a.channels().len() * 4).sum()
}

/// Bytes of a film of `rows` rows, `width` pixels wide, of `spec` (its planes and the
/// composite it keeps over a transparent background).
pub fn strip_bytes(width: u32, rows: u32, spec: &FilmSpec) -> u64 {
    let composite = if Layout::keeps_composite(spec) { 12 } else { 0 };
    u64::from(width) * u64::from(rows) * (bytes_per_pixel(spec.passes) + composite) as u64
}

impl Film {
    /// Zeroed planes for `passes`, background opaque.
    pub fn new(width: u32, height: u32, passes: PassSet) -> Self {
        Film::with_spec(width, height, FilmSpec::opaque(passes))
    }

    /// Zeroed planes for `spec`.
    pub fn with_spec(width: u32, height: u32, spec: FilmSpec) -> Self {
        let pixels = width as usize * height as usize;
        let planes =
            spec.passes.iter().map(|aov| Plane { aov, data: vec![0.0; pixels * aov.channels().len()] }).collect();
        let composite = if Layout::keeps_composite(&spec) { vec![0.0; pixels * 3] } else { Vec::new() };
        Film { width, height, planes, transparent_background: spec.transparent_background, composite }
    }

    /// A film of `spec` from planes read back (a farm tile): `planes` holds one plane
    /// per pass of `spec` in its order, `composite` the beauty over the background
    /// ([`Film::composite`]) where `spec` keeps one. `None` if anything is missing or
    /// of the wrong size.
    pub fn from_parts(
        width: u32,
        height: u32,
        spec: FilmSpec,
        planes: Vec<Plane>,
        composite: Vec<f32>,
    ) -> Option<Film> {
        let pixels = width as usize * height as usize;
        let passes_fit = planes.len() == spec.passes.iter().count()
            && planes
                .iter()
                .zip(spec.passes.iter())
                .all(|(p, aov)| p.aov == aov && p.data.len() == pixels * aov.channels().len());
        let composite_len = if Layout::keeps_composite(&spec) { pixels * 3 } else { 0 };
        (passes_fit && composite.len() == composite_len).then_some(Film {
            width,
            height,
            planes,
            transparent_background: spec.transparent_background,
            composite,
        })
    }

    /// With a transparent background, the beauty's RGB over the background, three
    /// values a pixel (what 8-bit images show); empty otherwise.
    pub fn composite(&self) -> &[f32] {
        &self.composite
    }

    /// Appends the rows of `below` (a film of the same width and passes) under this
    /// film's.
    pub fn append(&mut self, below: Film) {
        debug_assert!(self.width == below.width && self.planes.len() == below.planes.len());
        for (plane, more) in self.planes.iter_mut().zip(below.planes) {
            plane.data.extend_from_slice(&more.data);
        }
        self.composite.extend_from_slice(&below.composite);
        self.height += below.height;
    }

    /// A copy of rows `rows` (0 at the top) of every plane.
    pub fn rows(&self, rows: Range<u32>) -> Film {
        let rows = rows.start.min(self.height)..rows.end.min(self.height).max(rows.start.min(self.height));
        let (w, (a, b)) = (self.width as usize, (rows.start as usize, rows.end as usize));
        let planes = self
            .planes
            .iter()
            .map(|p| {
                let n = p.aov.channels().len();
                Plane { aov: p.aov, data: p.data[a * w * n..b * w * n].to_vec() }
            })
            .collect();
        let composite =
            if self.composite.is_empty() { Vec::new() } else { self.composite[a * w * 3..b * w * 3].to_vec() };
        Film {
            width: self.width,
            height: rows.len() as u32,
            planes,
            transparent_background: self.transparent_background,
            composite,
        }
    }

    /// Room for `rows` more rows in every plane, so that appending strips up to that
    /// height allocates once.
    pub fn reserve_rows(&mut self, rows: u32) {
        let pixels = rows as usize * self.width as usize;
        for plane in &mut self.planes {
            plane.data.reserve_exact(pixels * plane.aov.channels().len());
        }
        if self.transparent_background && self.plane(Aov::Beauty).is_some() {
            self.composite.reserve_exact(pixels * 3);
        }
    }

    /// The plane of `aov`, if the job asked for it.
    pub fn plane(&self, aov: Aov) -> Option<&Plane> {
        self.planes.iter().find(|p| p.aov == aov)
    }

    /// The beauty composited over the background, the colour a camera ray sees whatever
    /// the alpha mode, as values and their stride (RGB first): the composite when the
    /// background is transparent, else the beauty plane. `None` if no beauty was rendered.
    pub fn over_background_values(&self) -> Option<(&[f32], usize)> {
        if !self.composite.is_empty() {
            return Some((&self.composite, 3));
        }
        let beauty = self.plane(Aov::Beauty)?;
        Some((&beauty.data, Aov::Beauty.channels().len()))
    }

    /// [`Film::over_background_values`] at pixel `i`.
    pub fn over_background(&self, i: usize) -> Option<[f32; 3]> {
        let (values, stride) = self.over_background_values()?;
        values.get(i * stride..i * stride + 3).map(|c| [c[0], c[1], c[2]])
    }

    /// Writes pixel `i` of every filtered plane (and the composite) from an interleaved
    /// run of values in [`Layout`] order.
    fn store_filtered(&mut self, i: usize, values: &[f32]) {
        let mut at = 0;
        for plane in &mut self.planes {
            if plane.aov.reconstruction() != Reconstruction::Filtered {
                continue;
            }
            let n = plane.aov.channels().len();
            plane.data[i * n..(i + 1) * n].copy_from_slice(&values[at..at + n]);
            at += n;
        }
        if !self.composite.is_empty() {
            self.composite[i * 3..i * 3 + 3].copy_from_slice(&values[at..at + 3]);
        }
    }

    /// Writes pixel `i` of each Cryptomatte plane from its id lists (one per pass in
    /// `ranked` order) and the pixel's total filter weight.
    fn store_ranked(&mut self, i: usize, ranked: &[Aov], lists: &mut [IdWeight], total: f32) {
        for (aov, list) in ranked.iter().zip(lists.chunks_exact_mut(SLOTS)) {
            let Some(plane) = self.planes.iter_mut().find(|p| p.aov == *aov) else { continue };
            let n = aov.channels().len();
            ids::ranked(list, total, &mut plane.data[i * n..(i + 1) * n]);
        }
    }

    /// Writes the nearest-sample passes (`nearest`, interleaved in that order in
    /// `values`) of every pixel of the film.
    fn store_nearest_rows(&mut self, nearest: &[Aov], values: &[f32]) {
        let stride: usize = nearest.iter().map(|a| a.channels().len()).sum();
        let mut at = 0;
        for &aov in nearest {
            let channels = aov.channels().len();
            let Some(plane) = self.planes.iter_mut().find(|p| p.aov == aov) else { continue };
            for (dst, src) in plane.data.chunks_exact_mut(channels).zip(values.chunks_exact(stride)) {
                dst.copy_from_slice(&src[at..at + channels]);
            }
            at += channels;
        }
    }

    /// Writes every pass of pixel `i` from one sample (the one-sample path's pixels
    /// and the fallback of pixels no filter weight reaches).
    fn store_sample(&mut self, i: usize, sample: &Sample) {
        let transparent = self.transparent_background;
        for plane in &mut self.planes {
            let n = plane.aov.channels().len();
            layout::pass_values(plane.aov, transparent, sample, &mut plane.data[i * n..(i + 1) * n]);
        }
        if !self.composite.is_empty() {
            self.composite[i * 3..i * 3 + 3].copy_from_slice(&sample.beauty.to_array());
        }
    }
}

/// Whole rows of every plane, for renders whose pixels are exactly one sample each
/// (the default): the sample goes straight into the film, with no sums, weights or
/// second full-size buffer.
pub struct Band<'a> {
    /// The band's first row, counted from the top.
    pub first_row: u32,
    /// Rows in the band.
    pub rows: u32,
    transparent: bool,
    /// Each plane's pass, its channels (looked up once, not per pixel) and its rows.
    slices: Vec<(Aov, usize, &'a mut [f32])>,
    composite: Option<&'a mut [f32]>,
}

impl Film {
    /// Splits every plane into bands of `rows` rows that threads can fill at once.
    pub fn bands_mut(&mut self, rows: u32) -> Vec<Band<'_>> {
        let rows = rows.max(1);
        let band_pixels = rows as usize * self.width as usize;
        let (height, transparent) = (self.height, self.transparent_background);
        let mut bands: Vec<Band<'_>> = (0..height.div_ceil(rows))
            .map(|i| Band {
                first_row: i * rows,
                rows: rows.min(height - i * rows),
                transparent,
                slices: Vec::new(),
                composite: None,
            })
            .collect();
        for plane in &mut self.planes {
            let channels = plane.aov.channels().len();
            for (band, chunk) in bands.iter_mut().zip(plane.data.chunks_mut(band_pixels * channels)) {
                band.slices.push((plane.aov, channels, chunk));
            }
        }
        for (band, chunk) in bands.iter_mut().zip(self.composite.chunks_mut(band_pixels * 3)) {
            band.composite = Some(chunk);
        }
        bands
    }
}

impl Band<'_> {
    /// Writes the sample of pixel `index`, counted from the band's first pixel.
    /// Inlined into both of its callers (the one-sample path and shared traces): left
    /// to the compiler, it became a call per pixel once there were two.
    #[inline(always)]
    pub fn store(&mut self, index: usize, sample: &Sample) {
        for (aov, n, data) in &mut self.slices {
            let n = *n;
            layout::pass_values(*aov, self.transparent, sample, &mut data[index * n..(index + 1) * n]);
        }
        if let Some(composite) = &mut self.composite {
            composite[index * 3..index * 3 + 3].copy_from_slice(&sample.beauty.to_array());
        }
    }
}
