//! What a render's files were made from, as digests a later process can compare:
//! the program version, the settings that shape the film (size, passes, shading,
//! sampler, filter), the content of the scene file and of every mesh it loads, and
//! the settings that only shape the files written from the film (names, EXR storage,
//! tonemapping, previews). Tiles carry the first three and their tiling; the record
//! `--skip-existing` keeps beside the outputs carries all four.
//!
//! Paths are left out on purpose: the same job file rendered into another folder, or
//! a scene copied to another machine's mount point, is the same render.

use crate::error::{Error, Result};
use crate::job::Job;
use crate::output::{ExrSettings, ZipLevel};
use crate::scene::{SceneDesc, Shape};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::Path;

/// The digests of a render (hex SHA-256, cut to 128 bits).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// `raytracer`'s version.
    pub version: String,
    /// Size, passes and the shading, sampling and filter settings.
    pub film: String,
    /// The scene file's bytes and those of every mesh it loads, in the order it loads
    /// them.
    pub scene: String,
    /// Output names (relative to their folder), EXR storage, tonemap and previews.
    pub outputs: String,
}

/// The program version that fingerprints name.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

impl Fingerprint {
    /// The fingerprint of `job` over the scene `desc` it loaded (for its meshes).
    pub fn of(job: &Job, desc: &SceneDesc) -> Result<Fingerprint> {
        Ok(Fingerprint {
            version: VERSION.to_string(),
            film: digest_text(&film_text(job)),
            scene: scene_digest(job, desc)?,
            outputs: digest_text(&outputs_text(job)),
        })
    }

    /// The first way `self` (what a file says it was made from) differs from
    /// `expected` (what the job file and scene say now), in words; `None` if it
    /// matches. Output settings are compared only when `with_outputs`.
    pub fn mismatch(&self, expected: &Fingerprint, with_outputs: bool) -> Option<String> {
        let differ = |what: &str, found: &str, wanted: &str| Some(format!("{what} differ ({found} ≠ {wanted} now)"));
        if self.version != expected.version {
            return Some(format!("made by raytracer {}, this is {}", self.version, expected.version));
        }
        if self.film != expected.film {
            return differ("the settings (size, passes, shading, sampling, filter)", &self.film, &expected.film);
        }
        if self.scene != expected.scene {
            return differ("the scene or mesh files", &self.scene, &expected.scene);
        }
        if with_outputs && self.outputs != expected.outputs {
            return differ("the output settings (names, EXR, tonemap, previews)", &self.outputs, &expected.outputs);
        }
        None
    }
}

/// Hex SHA-256 of `text`, cut to 128 bits (ample to tell renders apart).
pub fn digest_text(text: &str) -> String {
    hex(&Sha256::digest(text.as_bytes()))
}

fn hex(digest: &[u8]) -> String {
    digest.iter().take(16).map(|b| format!("{b:02x}")).collect()
}

/// Everything that shapes the film. `Debug` of the settings is exact (floats print
/// their shortest round-trip form) and stable within a version, which the
/// fingerprint also names.
fn film_text(job: &Job) -> String {
    let text = format!("{}x{}\n{:?}\n{:?}\n", job.width, job.height, job.passes(), job.settings);
    // Only a transparent film says so: opaque jobs keep the fingerprints they had.
    if job.transparent_background { text + "transparent background\n" } else { text }
}

/// Everything that shapes the files written from the film, with file names only.
fn outputs_text(job: &Job) -> String {
    let name = |p: &Path| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut text = format!("{}\n", job.name);
    if let Some(exr) = &job.exr {
        // Written out rather than `{:?}`: the level joined the settings later, and a job
        // at the default level keeps the record it had (`--skip-existing` still skips it).
        let ExrSettings { float, multipart, compression, zip_level } = &job.exr_settings;
        let level =
            if *zip_level == ZipLevel::DEFAULT { String::new() } else { format!(" zip_level {}", zip_level.get()) };
        text += &format!(
            "exr {} {:?} ExrSettings {{ float: {float:?}, multipart: {multipart:?}, compression: {compression:?} }}{level}\n",
            name(exr),
            job.exr_passes
        );
    }
    for ldr in &job.ldr {
        text += &format!("ldr {} {:?}\n", name(ldr), job.tonemap);
    }
    for preview in &job.previews {
        text += &format!("preview {} {:?} {:?}\n", name(&preview.path), preview.aov, preview.mapping);
    }
    text
}

/// The scene file's bytes, then each mesh's (once, in the order the scene loads them),
/// each preceded by its length so that no two sets of files hash alike.
fn scene_digest(job: &Job, desc: &SceneDesc) -> Result<String> {
    let mut hasher = Sha256::new();
    let mut seen: Vec<&Path> = Vec::new();
    let meshes = desc.objects.iter().filter_map(|o| match &o.shape {
        Shape::Mesh(mesh) => Some(mesh.path.as_path()),
        _ => None,
    });
    for path in std::iter::once(job.scene.as_path()).chain(meshes) {
        if seen.contains(&path) {
            continue;
        }
        seen.push(path);
        hash_file(&mut hasher, path)?;
    }
    Ok(hex(&hasher.finalize()))
}

fn hash_file(hasher: &mut Sha256, path: &Path) -> Result<()> {
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let length = file.metadata().map_err(|e| Error::io(path, e))?.len();
    hasher.update(length.to_le_bytes());
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buffer).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            return Ok(());
        }
        hasher.update(&buffer[..n]);
    }
}

/// Hex SHA-256 (128 bits) of a file's bytes, for the outputs `--skip-existing` checks.
pub fn file_digest(path: &Path) -> Result<String> {
    let mut hasher = Sha256::new();
    hash_file(&mut hasher, path)?;
    Ok(hex(&hasher.finalize()))
}
