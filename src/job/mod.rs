//! Render jobs: what to render and where to put it, and the code that runs one.
//!
//! A [`Job`] is the resolved, checked form: the TOML loader ([`mod@file`]) and the course
//! command line ([`crate::cli`]) both produce it, so both render the same way.

pub mod file;

use crate::aov::{Aov, PassSet};
use crate::error::{Error, Result};
use crate::film::{Film, bytes_per_pixel};
use crate::output::{self, ExrSettings, PreviewMapping};
use crate::render::{self, RenderStats, render};
use crate::scene::{self, SceneDesc};
use crate::settings::RenderSettings;
use crate::world::World;
use imgtool::tonemap::Tonemap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// How to shade.
    pub settings: RenderSettings,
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
}

/// What a finished job did.
#[derive(Debug, Clone)]
pub struct JobReport {
    /// The job's name.
    pub name: String,
    /// Image size.
    pub size: (u32, u32),
    /// The passes rendered.
    pub passes: PassSet,
    /// Time spent parsing and building the scene.
    pub load_time: Duration,
    /// Time spent tracing.
    pub render_time: Duration,
    /// Rays traced.
    pub stats: RenderStats,
    /// Files written.
    pub outputs: Vec<PathBuf>,
    /// Scene warnings.
    pub warnings: Vec<String>,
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

    /// Every file the job writes.
    pub fn outputs(&self) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = self.exr.iter().cloned().collect();
        out.extend(self.ldr.iter().cloned());
        out.extend(self.previews.iter().map(|p| p.path.clone()));
        out
    }

    /// Refuses sizes that are empty or would need absurd memory, before allocating.
    pub fn check_size(&self) -> Result<()> {
        let (w, h) = (self.width as u64, self.height as u64);
        if w == 0 || h == 0 {
            return Err(Error::Settings(format!("size {w}×{h} has no pixels")));
        }
        let pixels = w * h;
        let film = pixels.saturating_mul(bytes_per_pixel(self.passes()).max(4) as u64);
        // Antialiasing's filter sums come on top of the film (about 1.5–2× more).
        let buffers = render::buffer_bytes(&self.settings, self.width, self.height, self.passes());
        let what = if buffers > film { "film and filter sums" } else { "film" };
        if pixels > MAX_PIXELS || buffers > MAX_FILM_BYTES {
            return Err(Error::Settings(format!(
                "size {w}×{h} ({pixels} pixels) would need {:.1} GiB of {what}; the limits are {MAX_PIXELS} pixels and {} GiB",
                buffers as f64 / (1u64 << 30) as f64,
                MAX_FILM_BYTES >> 30
            )));
        }
        Ok(())
    }

    /// Parses the scene and builds the world (what `check` also does).
    pub fn load(&self) -> Result<(SceneDesc, World)> {
        self.check_size()?;
        let desc = scene::load(&self.scene)?;
        self.check_outputs_spare_meshes(&desc)?;
        let world = World::build(&desc, self.width, self.height)?;
        Ok((desc, world))
    }

    /// Refuses an output that would overwrite a mesh the scene loads (the job file
    /// refuses the scene and itself before any scene is read). Paths are compared after
    /// resolving `.`/`..` and links, as far as they exist.
    pub fn check_outputs_spare_meshes(&self, desc: &SceneDesc) -> Result<()> {
        let meshes: Vec<PathBuf> = desc
            .objects
            .iter()
            .filter_map(|o| match &o.shape {
                scene::Shape::Mesh(mesh) => Some(resolved(&mesh.path)),
                _ => None,
            })
            .collect();
        for out in self.outputs() {
            if meshes.contains(&resolved(&out)) {
                return Err(Error::Settings(format!(
                    "output {} is an input: a mesh that {} loads",
                    out.display(),
                    self.scene.display()
                )));
            }
        }
        Ok(())
    }

    /// Renders the job and writes its files. `progress` receives rows as they finish.
    pub fn run(&self, progress: &(dyn Fn(u64) + Sync)) -> Result<JobReport> {
        let start = Instant::now();
        let (desc, world) = self.load()?;
        let load_time = start.elapsed();
        let passes = self.passes();
        let start = Instant::now();
        let (film, stats) = render(&world, &self.settings, self.width, self.height, passes, progress);
        let render_time = start.elapsed();
        self.write(&film)?;
        Ok(JobReport {
            name: self.name.clone(),
            size: (self.width, self.height),
            passes,
            load_time,
            render_time,
            stats,
            outputs: self.outputs(),
            warnings: desc.warnings,
        })
    }

    fn write(&self, film: &Film) -> Result<()> {
        if let Some(path) = &self.exr {
            output::write_exr(film, path, &self.exr_settings, self.attributes())?;
        }
        for path in &self.ldr {
            output::write_ldr(film, path, &self.tonemap)?;
        }
        for preview in &self.previews {
            output::write_preview(film, preview.aov, &preview.path, preview.mapping)?;
        }
        Ok(())
    }

    /// The render settings as namespaced EXR header attributes.
    pub fn attributes(&self) -> Vec<(String, String)> {
        let s = &self.settings;
        [
            ("job", self.name.clone()),
            ("scene", self.scene.display().to_string()),
            ("shadows", s.shadows.to_string()),
            ("bounces", s.bounces.to_string()),
            ("weight", s.weight.to_string()),
            ("weight_norm", format!("{:?}", s.weight_norm).to_lowercase()),
            ("shade_back", s.shade_back.to_string()),
            ("specular", format!("{:?}", s.specular).to_lowercase()),
            ("samples", s.samples.to_string()),
            ("sampler", s.sampler.name().to_string()),
            ("filter", format!("{} {}", s.filter.name(), s.filter.size())),
            ("version", env!("CARGO_PKG_VERSION").to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (format!("raytracer/{k}"), v))
        .chain([("software".to_string(), format!("raytracer {}", env!("CARGO_PKG_VERSION")))])
        .collect()
    }
}

/// `path` with its folder resolved (`.`, `..`, links) when the folder exists, so that
/// two spellings of one file compare equal; the file itself need not exist.
fn resolved(path: &Path) -> PathBuf {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else { return path.to_path_buf() };
    let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
    match std::fs::canonicalize(dir) {
        Ok(dir) => dir.join(name),
        Err(_) => path.to_path_buf(),
    }
}
