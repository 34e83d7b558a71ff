//! 8-bit outputs: the tonemapped beauty and previews of other passes.
//!
//! Tonemapping and the byte-exact course TGA writer live in the `imgtool` crate, once,
//! and are reused here.

use crate::aov::{Aov, DEPTH_BACKGROUND};
use crate::error::{Error, Result};
use crate::film::Film;
use imgtool::tonemap::Tonemap;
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
    /// A [0, 1] value as grey (the shadow mask).
    Grey,
}

fn write_rgb8(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    let (w, h) = (width as usize, height as usize);
    let result = match LdrFormat::from_path(path)? {
        LdrFormat::Tga => imgtool::write_tga(path, w, h, rgb),
        LdrFormat::Png => imgtool::write_png(path, w, h, rgb),
    };
    result.map_err(|e| Error::Output { path: path.to_path_buf(), message: e.to_string() })
}

/// Writes the beauty, tonemapped, as TGA or PNG.
pub fn write_ldr(film: &Film, path: &Path, tonemap: &Tonemap) -> Result<()> {
    write_preview(film, Aov::Beauty, path, PreviewMapping::Tonemap(*tonemap))
}

/// Writes one pass as an 8-bit image.
pub fn write_preview(film: &Film, aov: Aov, path: &Path, mapping: PreviewMapping) -> Result<()> {
    let plane = film.plane(aov).ok_or_else(|| Error::Output {
        path: path.to_path_buf(),
        message: format!("the pass '{}' was not rendered", aov.name()),
    })?;
    let channels = aov.channels().len();
    let mut rgb = Vec::with_capacity(film.width as usize * film.height as usize * 3);
    for px in plane.data.chunks_exact(channels) {
        let bytes = match mapping {
            PreviewMapping::Tonemap(tm) => {
                if channels >= 3 {
                    tm.map([px[0], px[1], px[2]])
                } else {
                    [tm.map_grey(px[0]); 3]
                }
            }
            PreviewMapping::NormalSigned => Tonemap::course().map([px[0], px[1], px[2]].map(|n| (n + 1.0) * 0.5)),
            PreviewMapping::NormalAbs => Tonemap::course().map([px[0], px[1], px[2]].map(f32::abs)),
            PreviewMapping::Depth { near, far } => {
                let t = px[0];
                let grey = if t >= DEPTH_BACKGROUND { 0.0 } else { 1.0 - ((t - near) / (far - near)).clamp(0.0, 1.0) };
                [Tonemap::course().map_grey(grey); 3]
            }
            PreviewMapping::Grey => [Tonemap::course().map_grey(px[0]); 3],
        };
        rgb.extend_from_slice(&bytes);
    }
    write_rgb8(path, film.width, film.height, &rgb)
}
