//! Render jobs: what to render and where to put it, and the code that runs one.
//!
//! Every setting takes one road. A job file's tables ([`load`]), `--set` overrides,
//! `raytracer tradeoff --vary` and the course command line all fill the raw layer
//! ([`raw::RawJob`]: each value with the place that set it); layers merge, sweeps
//! expand ([`sweep`]), and [`resolve`] checks everything once into a [`Job`].
//! Paths and output safety (the output folder, inputs, collisions) live in [`paths`].
//!
//! ```text
//! job file / --set / --vary / course flags → RawJob layers → sweep → resolve → Job → run
//! ```

pub mod load;
pub mod metadata;
pub mod paths;
pub mod quantities;
pub mod raw;
pub mod resolve;
pub mod run;
pub mod shared;
pub mod sweep;
pub mod tables;
pub mod value;

use crate::adaptive;
use crate::aov::{Aov, PassSet};
use crate::error::{Error, Origin, Problem, nearest};
use crate::film::FilmSpec;
use crate::output::{ExrSettings, PreviewMapping};
use crate::render;
use crate::settings::RenderSettings;
use imgtool::tonemap::Tonemap;
use std::path::PathBuf;

/// Most pixels one image may have (a 16 384 × 16 384 image).
pub const MAX_PIXELS: u64 = 1 << 28;
/// Most film memory one render may allocate.
pub const MAX_FILM_BYTES: u64 = 16 << 30;

/// An 8-bit preview of one pass.
#[derive(Debug, Clone, PartialEq)]
pub struct Preview {
    /// The pass.
    pub aov: Aov,
    /// Where to write it (`.tga` or `.png`).
    pub path: PathBuf,
    /// How values become bytes.
    pub mapping: PreviewMapping,
}

/// One render, resolved and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The job's name (used in `{name}` and messages).
    pub name: String,
    /// The course scene file.
    pub scene: PathBuf,
    /// The scene path as the job file or command line gave it (the EXR header's
    /// `raytracer/scene`).
    pub scene_as_given: String,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// How to shade.
    pub settings: RenderSettings,
    /// Camera-ray misses are RGBA 0 and the beauty premultiplied
    /// ([`FilmSpec::transparent_background`]); `false` keeps the background in the picture.
    pub transparent_background: bool,
    /// Passes to write into the EXR.
    pub exr_passes: PassSet,
    /// The multilayer EXR, if any.
    pub exr: Option<PathBuf>,
    /// How the EXR is stored.
    pub exr_settings: ExrSettings,
    /// Tonemapped beauty images (`.tga`, `.png`).
    pub ldr: Vec<PathBuf>,
    /// How the beauty becomes 8 bits.
    pub tonemap: Tonemap,
    /// 8-bit previews of other passes.
    pub previews: Vec<Preview>,
    /// What the EXR header records beyond the settings.
    pub metadata: metadata::Metadata,
}

impl Job {
    /// Every pass the job's outputs need.
    pub fn passes(&self) -> PassSet {
        let mut passes = if self.exr.is_some() { self.exr_passes } else { PassSet::default() };
        if !self.ldr.is_empty() || self.exr.is_some() {
            passes.insert(Aov::Beauty);
        }
        for preview in &self.previews {
            passes.insert(preview.aov);
        }
        passes
    }

    /// The film the job renders into: its passes and its alpha mode.
    pub fn film_spec(&self) -> FilmSpec {
        FilmSpec { passes: self.passes(), transparent_background: self.transparent_background }
    }

    /// Every file the job writes.
    pub fn outputs(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = self.exr.iter().cloned().collect();
        out.extend(self.ldr.iter().cloned());
        out.extend(self.previews.iter().map(|p| p.path.clone()));
        out
    }

    /// Refuses sizes that are empty or would need absurd memory, before allocating.
    pub fn check_size(&self) -> Result<(), Problem> {
        let (w, h) = (self.width as u64, self.height as u64);
        if w == 0 || h == 0 {
            return Err(Problem::OutOfRange {
                key: "size".into(),
                value: format!("{w}×{h}"),
                rule: "has no pixels".into(),
            });
        }
        let pixels = w * h;
        // The film (held whole by tiles and merges; a job's render streams it) and
        // what a streamed render holds besides: a few waves of strips, or of filter
        // sums and their window when samples are splatted.
        let buffers = render::buffer_bytes(&self.settings, self.width, self.height, self.film_spec())
            .saturating_add(adaptive::extra_bytes(&self.settings, self.width, self.height));
        if pixels > MAX_PIXELS || buffers > MAX_FILM_BYTES {
            return Err(Problem::TooLarge {
                width: w,
                height: h,
                pixels,
                gib: buffers as f64 / (1u64 << 30) as f64,
                what: if render::band_rows_and_halo(&self.settings).1 > 0 { "film and filter sums" } else { "film" },
                max_pixels: MAX_PIXELS,
                max_gib: MAX_FILM_BYTES >> 30,
            });
        }
        Ok(())
    }
}

/// Refuses a `--job NAME` that names none of `jobs`, suggesting the nearest name.
pub fn check_names(jobs: &[Job], only: &[String]) -> Result<(), Error> {
    let Some(missing) = only.iter().find(|name| !jobs.iter().any(|j| &j.name == *name)) else { return Ok(()) };
    let names = jobs.iter().map(|j| j.name.as_str());
    let problem = Problem::NoSuchJob {
        name: missing.clone(),
        suggestion: nearest(missing, names.clone()),
        known: names.take(200).map(str::to_string).collect(),
    };
    Err(Error::setting(Origin::Flag(format!("--job {missing}")), problem))
}

/// The jobs `--job` names (all when none is named), in file order.
pub fn select(jobs: Vec<Job>, only: &[String]) -> Result<Vec<Job>, Error> {
    check_names(&jobs, only)?;
    Ok(jobs.into_iter().filter(|j| only.is_empty() || only.contains(&j.name)).collect())
}
