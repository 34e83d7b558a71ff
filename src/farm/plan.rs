//! `raytracer plan`: the expanded jobs of a job file, in the stable order their
//! indices follow, with every output and an estimate of their cost, for submitters
//! (one JSON object per line with `--json`).
//!
//! The estimate is the number of rays the job will trace, from a pre-pass: the job's
//! scene and shading at one centre sample per pixel on a grid of about
//! [`PREPASS_PIXELS`] pixels with the image's aspect ratio. Its rays per camera ray,
//! times the job's `width × height × samples` camera rays, is `estimated_rays`.
//! Whitted tracing costs nearly the same per ray, so rays are the time up to a
//! machine's speed; `relative_cost` is a job's share of the plan's total (the shares
//! add up to 1), for sizing chunks and arrays. Both are a job's cost on its own: when
//! the jobs of a bounce sweep run in one task they take one trace ([`crate::job::shared`]),
//! which `traced_by` shows, so a submitter can keep them in one chunk.

use crate::error::Result;
use crate::job::Job;
use crate::job::shared::shared_groups;
use crate::render::render;
use crate::settings::RenderSettings;
use serde::Serialize;
use std::path::PathBuf;

/// Pixels of the pre-pass grid (about 64 × 64).
pub const PREPASS_PIXELS: u32 = 64 * 64;

/// One job of a plan.
#[derive(Debug, Clone, Serialize)]
pub struct PlanEntry {
    /// The job's position in the job file's expansion (what `--shard` and `--items`
    /// select on).
    pub index: usize,
    /// Its name (`--job NAME`).
    pub name: String,
    /// The scene file.
    pub scene: PathBuf,
    /// Every file it writes.
    pub outputs: Vec<PathBuf>,
    /// Width and height in pixels.
    pub size: [u32; 2],
    /// Camera samples per pixel.
    pub samples: u32,
    /// Rays the pre-pass predicts.
    pub estimated_rays: u64,
    /// `estimated_rays` over the plan's total.
    pub relative_cost: f64,
    /// The index of the job whose trace makes this job's film when the planned jobs run
    /// in one `raytracer render` (a bounce sweep); `None` (`null`) for a job that
    /// traces itself.
    pub traced_by: Option<usize>,
}

/// The pre-pass grid for a `width × height` image: about [`PREPASS_PIXELS`] pixels,
/// at least one in each direction, never more than the image.
pub fn prepass_size(width: u32, height: u32) -> (u32, u32) {
    let scale = (f64::from(PREPASS_PIXELS) / (f64::from(width) * f64::from(height))).sqrt().min(1.0);
    let side = |n: u32| ((f64::from(n) * scale).round() as u32).clamp(1, n);
    (side(width), side(height))
}

/// The rays `job` will trace, estimated by the pre-pass.
pub fn estimate_rays(job: &Job) -> Result<u64> {
    let (_, world) = job.load()?;
    let (w, h) = prepass_size(job.width, job.height);
    let settings =
        RenderSettings { samples: 1, sampler: Default::default(), filter: Default::default(), ..job.settings };
    let (_, stats) = render(&world, &settings, w, h, job.film_spec(), &|_| {});
    let per_camera_ray = stats.rays as f64 / f64::from(w * h);
    let camera_rays = f64::from(job.width) * f64::from(job.height) * f64::from(job.settings.samples);
    Ok((per_camera_ray * camera_rays).round() as u64)
}

/// The plan of `jobs` (each with its index in the job file), costs included.
pub fn plan(jobs: &[(usize, &Job)]) -> Result<Vec<PlanEntry>> {
    let mut entries = Vec::with_capacity(jobs.len());
    for &(index, job) in jobs {
        entries.push(PlanEntry {
            index,
            name: job.name.clone(),
            scene: job.scene.clone(),
            outputs: job.outputs(),
            size: [job.width, job.height],
            samples: job.settings.samples,
            estimated_rays: estimate_rays(job)?,
            relative_cost: 0.0,
            traced_by: None,
        });
    }
    let all: Vec<&Job> = jobs.iter().map(|&(_, job)| job).collect();
    let mut first = 0;
    for group in shared_groups(&all) {
        let Some(&(head, _)) = jobs.get(first) else { break };
        entries.iter_mut().skip(first + 1).take(group - 1).for_each(|e| e.traced_by = Some(head));
        first += group;
    }
    let total: u64 = entries.iter().map(|e| e.estimated_rays).sum();
    for entry in &mut entries {
        entry.relative_cost = if total == 0 { 0.0 } else { entry.estimated_rays as f64 / total as f64 };
    }
    Ok(entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_prepass_keeps_the_aspect_and_never_exceeds_the_image() {
        assert_eq!(prepass_size(200, 200), (64, 64));
        assert_eq!(prepass_size(400, 100), (128, 32));
        assert_eq!(prepass_size(10, 20), (10, 20));
        assert_eq!(prepass_size(1000, 10), (640, 6));
    }
}
