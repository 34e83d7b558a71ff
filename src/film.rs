//! Per-pass linear f32 planes. Nothing is tonemapped here.

use crate::aov::{Aov, PassSet};
use crate::integrator::Sample;

/// One pass's pixels, channel-interleaved, rows top to bottom.
#[derive(Debug, Clone)]
pub struct Plane {
    /// Which pass.
    pub aov: Aov,
    /// `width × height × channels` values.
    pub data: Vec<f32>,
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
}

/// Bytes of film per pixel for `passes` (for refusing absurd sizes before allocating).
pub fn bytes_per_pixel(passes: PassSet) -> usize {
    passes.iter().map(|a| a.channels().len() * 4).sum()
}

impl Film {
    /// Zeroed planes for `passes`.
    pub fn new(width: u32, height: u32, passes: PassSet) -> Self {
        let pixels = width as usize * height as usize;
        let planes = passes.iter().map(|aov| Plane { aov, data: vec![0.0; pixels * aov.channels().len()] }).collect();
        Film { width, height, planes }
    }

    /// The plane of `aov`, if the job asked for it.
    pub fn plane(&self, aov: Aov) -> Option<&Plane> {
        self.planes.iter().find(|p| p.aov == aov)
    }

    /// Splits every plane into bands of `rows` rows that can be filled in parallel.
    pub fn bands_mut(&mut self, rows: u32) -> Vec<Band<'_>> {
        let band_pixels = rows.max(1) as usize * self.width as usize;
        let count = (self.height as usize).div_ceil(rows.max(1) as usize);
        let mut bands: Vec<Band<'_>> =
            (0..count).map(|i| Band { first_row: i as u32 * rows.max(1), slices: Vec::new() }).collect();
        for plane in &mut self.planes {
            let channels = plane.aov.channels().len();
            for (band, chunk) in bands.iter_mut().zip(plane.data.chunks_mut(band_pixels * channels)) {
                band.slices.push((plane.aov, chunk));
            }
        }
        bands
    }
}

/// A run of whole rows of every plane.
pub struct Band<'a> {
    /// The band's first row, counted from the top.
    pub first_row: u32,
    slices: Vec<(Aov, &'a mut [f32])>,
}

impl Band<'_> {
    /// Writes the sample of pixel `index` (counted from the band's first pixel).
    #[inline]
    pub fn store(&mut self, index: usize, sample: &Sample) {
        for (aov, data) in &mut self.slices {
            let channels = aov.channels().len();
            write_pixel(*aov, &mut data[index * channels..(index + 1) * channels], sample);
        }
    }
}

/// Copies the pass's values out of a sample; non-finite values (which a valid scene
/// should never produce) become 0 so no reader ever sees NaN or Inf.
#[inline]
fn write_pixel(aov: Aov, out: &mut [f32], s: &Sample) {
    let rgb = |out: &mut [f32], v: glam::Vec3A| out[..3].copy_from_slice(&v.to_array());
    match aov {
        Aov::Beauty => {
            rgb(out, s.beauty);
            out[3] = s.alpha;
        }
        Aov::Direct => rgb(out, s.direct),
        Aov::Reflection => rgb(out, s.reflection),
        Aov::Transmission => rgb(out, s.transmission),
        Aov::Shadow => out[0] = s.shadow,
        Aov::Normal => rgb(out, s.normal),
        Aov::Depth => out[0] = s.depth,
        Aov::Albedo => rgb(out, s.albedo),
        Aov::DiffuseDirect => rgb(out, s.diffuse_direct),
        Aov::SpecularDirect => rgb(out, s.specular_direct),
    }
    for v in out.iter_mut() {
        if !v.is_finite() {
            *v = 0.0;
        }
    }
}
