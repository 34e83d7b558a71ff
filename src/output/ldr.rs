//! 8-bit outputs: the tonemapped beauty and previews of other passes.
//!
//! The beauty is tonemapped as composited over the background, whatever the EXR's
//! alpha mode, so the course TGA is the same bytes either way. `P` and the
//! Cryptomatte passes have one preview each: positions scaled into the box of the
//! visible points, ids in false colour. Tonemapping and the byte-exact course TGA
//! writer live in the `imgtool` crate, once, and are reused here.

use super::positions::{Failed, Positions};
use crate::aov::{Aov, DEPTH_BACKGROUND, PassSet};
use crate::error::{Error, Result};
use crate::film::Film;
use imgtool::PngSpec;
use imgtool::tonemap::{Tonemap, Transfer};
use std::path::Path;

/// An 8-bit file format, chosen by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LdrFormat {
    /// Uncompressed 24-bit TGA in the course's byte layout.
    Tga,
    /// PNG.
    Png,
}

impl LdrFormat {
    /// The format for `path`'s extension (`.tga` or `.png`, any case).
    pub fn from_path(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("tga") => Ok(LdrFormat::Tga),
            Some("png") => Ok(LdrFormat::Png),
            _ => Err(Error::Output {
                path: path.to_path_buf(),
                message: "an 8-bit image must end in .tga or .png".into(),
            }),
        }
    }
}

/// How a non-colour pass becomes grey levels or colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PreviewMapping {
    /// Colour passes: the job's tonemap.
    Tonemap(Tonemap),
    /// Normals as `(n + 1) / 2`.
    NormalSigned,
    /// Normals as `|n|` per channel (the course's `-normals`).
    NormalAbs,
    /// Depth as `1 − clamp((t − near)/(far − near))`, background black (the course's `-depth`).
    Depth {
        /// Distance drawn white.
        near: f32,
        /// Distance drawn black.
        far: f32,
    },
    /// A value as grey, black at 0 and white at `white` and above (the shadow mask
    /// with `white` 1, an adaptive render's samples and noise with the job's limits).
    Grey {
        /// The value drawn white.
        white: f32,
    },
    /// Positions mapped from the box of the visible points to [0, 1] per axis; pixels
    /// whose `P` is exactly 0 (nothing hit) black.
    Position,
    /// Cryptomatte: each id's colour (from its bits) weighted by its coverage.
    FalseColour,
}

impl PreviewMapping {
    /// The mapping `aov` always uses, if it has only one (`P` and the Cryptomatte
    /// passes: a tonemap means nothing for them).
    pub fn of_pass(aov: Aov) -> Option<Self> {
        match aov {
            Aov::Position => Some(PreviewMapping::Position),
            Aov::CryptoObject | Aov::CryptoMaterial => Some(PreviewMapping::FalseColour),
            _ => None,
        }
    }
}

/// Writes the beauty, tonemapped, as TGA or PNG.
pub fn write_ldr(film: &Film, path: &Path, tonemap: &Tonemap) -> Result<()> {
    write_preview(film, Aov::Beauty, path, PreviewMapping::Tonemap(*tonemap))
}

/// Writes one pass as an 8-bit image (`P` and the Cryptomatte passes with
/// [`PreviewMapping::of_pass`], whatever `mapping` says).
pub fn write_preview(film: &Film, aov: Aov, path: &Path, mapping: PreviewMapping) -> Result<()> {
    let passes = film.planes.iter().map(|p| p.aov).collect();
    let mut image = LdrWriter::create(path, (film.width, film.height), aov, mapping, passes)?;
    image.push(film)?;
    image.finish()
}

/// An 8-bit image of one pass, written as the render's strips come (top first) and
/// completed by [`finish`](Self::finish); the bytes are those of the whole film's.
pub struct LdrWriter {
    path: std::path::PathBuf,
    size: (u32, u32),
    aov: Aov,
    mapping: PreviewMapping,
    sink: Sink,
}

/// Where an [`LdrWriter`]'s rows go.
enum Sink {
    /// Straight into the file.
    Tga(imgtool::TgaStream),
    /// Filtered and compressed as they come, written at the end
    /// ([`imgtool::PngStream`]: the bytes of the whole-image writer, holding only the
    /// compressed stream).
    Png(imgtool::PngStream),
    /// A `P` preview's values: its colours scale to the box of all the visible
    /// points, which is known only once the last row is in (kept in memory up to a
    /// point, in a temporary file beyond: [`Positions`]).
    Positions(Positions),
}

impl LdrWriter {
    /// Starts the `width × height` image of `aov` at `path`; `passes` are those
    /// the strips will hold.
    pub fn create(
        path: &Path,
        (width, height): (u32, u32),
        aov: Aov,
        mapping: PreviewMapping,
        passes: PassSet,
    ) -> Result<Self> {
        if !passes.contains(aov) {
            return Err(Error::Output {
                path: path.to_path_buf(),
                message: format!("the pass '{}' was not rendered", aov.name()),
            });
        }
        let mapping = PreviewMapping::of_pass(aov).unwrap_or(mapping);
        let sink = match (mapping, LdrFormat::from_path(path)?) {
            (PreviewMapping::Position, _) => Sink::Positions(Positions::new()),
            (_, LdrFormat::Png) => {
                let spec = PngSpec { alpha: false, srgb: srgb(mapping) };
                Sink::Png(
                    imgtool::PngStream::create(path, width as usize, height as usize, spec)
                        .map_err(|e| Error::output(path, e))?,
                )
            }
            (_, LdrFormat::Tga) => Sink::Tga(
                imgtool::TgaStream::create(path, width as usize, height as usize)
                    .map_err(|e| Error::output(path, e))?,
            ),
        };
        Ok(LdrWriter { path: path.to_path_buf(), size: (width, height), aov, mapping, sink })
    }

    /// Hands in the next rows (a film of the render's passes).
    pub fn push(&mut self, rows: &Film) -> Result<()> {
        let (aov, mapping) = (self.aov, self.mapping);
        match &mut self.sink {
            Sink::Tga(tga) => {
                tga.push_rows(&rgb_rows(rows, aov, mapping, &[[0.0; 3]; 2])).map_err(|e| Error::output(&self.path, e))
            }
            Sink::Png(png) => {
                png.push_rows(&rgb_rows(rows, aov, mapping, &[[0.0; 3]; 2])).map_err(|e| Error::output(&self.path, e))
            }
            Sink::Positions(values) => {
                let plane = rows.plane(aov).map_or(&[][..], |p| &p.data);
                values.push(plane).map_err(|e| Error::output(&self.path, spill_error(e)))
            }
        }
    }

    /// Completes the file.
    pub fn finish(self) -> Result<()> {
        let srgb = srgb(self.mapping);
        let (w, h) = self.size;
        match self.sink {
            Sink::Tga(tga) => tga.finish().map_err(|e| Error::output(&self.path, e)),
            Sink::Png(png) => png.finish().map_err(|e| Error::output(&self.path, e)),
            Sink::Positions(values) => {
                let bounds = values.bounds();
                let mut image = Rgb8Stream::create(&self.path, w, h, srgb)?;
                let rows = w as usize * 3 * POSITION_ROWS;
                let replayed = values.replay(rows, |p| {
                    let mut rgb = Vec::with_capacity(p.len());
                    Tonemap::course().map_pixels(p.chunks_exact(3).map(|p| scaled_position(p, &bounds)), &mut rgb);
                    image.push(&self.path, &rgb)
                });
                match replayed {
                    Ok(()) => image.finish(&self.path),
                    Err(Failed::Output(e)) => Err(e),
                    Err(Failed::Io(e)) => Err(Error::output(&self.path, spill_error(e))),
                }
            }
        }
    }
}

/// Rows of a `P` preview mapped to colours at a time.
const POSITION_ROWS: usize = 64;

/// The error of a `P` preview's temporary file.
fn spill_error(e: std::io::Error) -> imgtool::Error {
    imgtool::Error::write(std::env::temp_dir(), format!("the P preview's temporary file: {e}"))
}

/// 8-bit RGB rows going into a TGA or a PNG, by extension.
enum Rgb8Stream {
    Tga(imgtool::TgaStream),
    Png(imgtool::PngStream),
}

impl Rgb8Stream {
    fn create(path: &Path, width: u32, height: u32, srgb: bool) -> Result<Self> {
        let (w, h) = (width as usize, height as usize);
        let stream = match LdrFormat::from_path(path)? {
            LdrFormat::Tga => imgtool::TgaStream::create(path, w, h).map(Rgb8Stream::Tga),
            LdrFormat::Png => {
                imgtool::PngStream::create(path, w, h, PngSpec { alpha: false, srgb }).map(Rgb8Stream::Png)
            }
        };
        stream.map_err(|e| Error::output(path, e))
    }

    fn push(&mut self, path: &Path, rgb: &[u8]) -> Result<()> {
        match self {
            Rgb8Stream::Tga(tga) => tga.push_rows(rgb),
            Rgb8Stream::Png(png) => png.push_rows(rgb),
        }
        .map_err(|e| Error::output(path, e))
    }

    fn finish(self, path: &Path) -> Result<()> {
        match self {
            Rgb8Stream::Tga(tga) => tga.finish(),
            Rgb8Stream::Png(png) => png.finish(),
        }
        .map_err(|e| Error::output(path, e))
    }
}

/// True when `mapping`'s bytes went through the sRGB curve (a PNG then says so).
fn srgb(mapping: PreviewMapping) -> bool {
    matches!(mapping, PreviewMapping::Tonemap(tm) if tm.transfer == Transfer::Srgb)
}

/// The 8-bit RGB of `aov` in every row of `film` under `mapping` (`bounds`: the box
/// a `P` preview scales into).
fn rgb_rows(film: &Film, aov: Aov, mapping: PreviewMapping, bounds: &[[f32; 3]; 2]) -> Vec<u8> {
    let Some(plane) = film.plane(aov) else { return Vec::new() };
    let channels = aov.channels().len();
    let mut rgb = Vec::with_capacity(film.width as usize * film.height as usize * 3);
    let pixels = plane.data.chunks_exact(channels);
    let rgb_of = |px: &[f32]| [px[0], px[1], px[2]];
    let course = Tonemap::course();
    match mapping {
        PreviewMapping::Tonemap(tm) => {
            // The beauty is shown over the background, which a transparent one keeps apart.
            let (values, stride) = match film.over_background_values() {
                Some(over) if aov == Aov::Beauty => over,
                _ => (&plane.data[..], channels),
            };
            if stride >= 3 {
                tm.map_pixels(values.chunks_exact(stride).map(rgb_of), &mut rgb);
            } else {
                tm.map_grey_pixels(values.iter().copied(), &mut rgb);
            }
        }
        PreviewMapping::NormalSigned => {
            course.map_pixels(pixels.map(|px| rgb_of(px).map(|n| (n + 1.0) * 0.5)), &mut rgb);
        }
        PreviewMapping::NormalAbs => course.map_pixels(pixels.map(|px| rgb_of(px).map(f32::abs)), &mut rgb),
        PreviewMapping::Depth { near, far } => {
            let grey =
                |t: f32| if t >= DEPTH_BACKGROUND { 0.0 } else { 1.0 - ((t - near) / (far - near)).clamp(0.0, 1.0) };
            course.map_grey_pixels(pixels.map(|px| grey(px[0])), &mut rgb);
        }
        // x / 1 is x exactly, so the shadow mask keeps its bytes.
        PreviewMapping::Grey { white } => course.map_grey_pixels(pixels.map(|px| px[0] / white), &mut rgb),
        PreviewMapping::Position => course.map_pixels(pixels.map(|px| scaled_position(px, bounds)), &mut rgb),
        PreviewMapping::FalseColour => course.map_pixels(pixels.map(false_colour), &mut rgb),
    }
    rgb
}

/// A position scaled into [0, 1] by `bounds`; 0 (nothing hit) stays black.
fn scaled_position(p: &[f32], bounds: &[[f32; 3]; 2]) -> [f32; 3] {
    if p.iter().all(|&v| v == 0.0) {
        return [0.0; 3];
    }
    std::array::from_fn(|axis| {
        let span = bounds[1][axis] - bounds[0][axis];
        if span > 0.0 { (p[axis] - bounds[0][axis]) / span } else { 0.5 }
    })
}

/// Σ coverage · colour(id) over a pixel's Cryptomatte levels; an id's colour is its
/// three high bytes after the sign and exponent bits, so neighbours differ.
fn false_colour(levels: &[f32]) -> [f32; 3] {
    let mut rgb = [0.0f32; 3];
    for pair in levels.chunks_exact(2) {
        let (bits, coverage) = (pair[0].to_bits(), pair[1]);
        for (c, shift) in rgb.iter_mut().zip([15u32, 7, 0]) {
            // 0.2 … 1.0, so that no object is drawn black like the background.
            *c += coverage * (0.2 + 0.8 * ((bits >> shift) & 0xff) as f32 / 255.0);
        }
    }
    rgb
}
