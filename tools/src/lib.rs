//! Image loading, metrics and tonemapping for TGA, PNG and multilayer OpenEXR.
//!
//! This crate depends on `exr` and `image`, never on the renderer, so a
//! renderer bug cannot hide in the comparison that gates it. The renderer's
//! image tests use it as a dev-dependency:
//!
//! ```no_run
//! use imgtool::diff::{DiffOptions, Verdict, compare};
//! # fn main() -> Result<(), imgtool::Error> {
//! let reference = imgtool::load("tests/references/sphere.exr".as_ref())?;
//! let test = imgtool::load("out/sphere.exr".as_ref())?.layer("direct")?;
//! let report = compare(&reference.layer("direct")?, &test, &DiffOptions::default())?;
//! assert_eq!(report.verdict, Verdict::Pass, "{}", report.summary());
//! # Ok(())
//! # }
//! ```
#![forbid(unsafe_code)]

mod atomic;
pub mod convert;
pub mod diff;
mod error;
mod exr_attr;
mod exr_claims;
mod exr_header;
mod exr_io;
mod exr_stream;
#[cfg(test)]
mod exr_tests;
mod exr_write;
mod exr_zip;
#[cfg(feature = "flip")]
pub mod flip;
mod image;
mod ldr;
mod numfmt;
mod png_stream;
/// Scratch files for the unit tests: each in a fresh folder under the system's
/// temporary folder, removed when the returned guard drops (one folder per test and
/// run used to stay behind). Test-only, so written here under `cfg(test)`.
#[cfg(test)]
mod scratch {
    use std::path::PathBuf;

    /// `name` in a folder of its own (parallel tests do not see each other's files);
    /// the folder lives as long as the returned guard.
    pub fn scratch(name: &str) -> (tempfile::TempDir, PathBuf) {
        let dir = tempfile::Builder::new().prefix("imgtool-test-").tempdir().expect("a scratch folder");
        let path = dir.path().join(name);
        (dir, path)
    }
}
pub mod stats;
pub mod tonemap;

use std::path::Path;

pub use crate::atomic::{AtomicFile, InFlight, NAME_MAX, abandon, atomic_write, temporary_path};
pub use crate::error::Error;
pub use crate::exr_claims::limits as exr_limits;
pub use crate::exr_header::ExrValue;
pub use crate::exr_stream::write_exr;
pub use crate::exr_stream::{ExrStream, StreamChannel};
pub use crate::exr_write::{ExrCompression, ExrOptions, ExrSample};
pub use crate::exr_zip::ZipLevel;
pub use crate::image::{Channel, Format, Image, SampleType, byte_to_f32, split_name};
pub use crate::ldr::{PngSpec, TgaStream, png_srgb_intent, write_png, write_png_as, write_png_rgba, write_tga};
pub use crate::numfmt::format_g;
pub use crate::png_stream::PngStream;

/// Loads a TGA, PNG or OpenEXR file (chosen by extension) into linear `f32`
/// channels.
pub fn load(path: &Path) -> Result<Image, Error> {
    match Format::from_path(path)? {
        Format::Exr => exr_io::load_exr(path),
        format => ldr::load_ldr(path, format),
    }
}
