//! One job as a farm task does it: a whole render, or one tile (`--tile I/N`), each
//! skipped when `--skip-existing` finds it finished, and recorded when it is done so
//! that the next `--skip-existing` can.

use super::fingerprint::Fingerprint;
use super::record;
use super::report::JobProgress;
use super::tile::{self, Tile, TileHeader};
use crate::error::FarmError;
use crate::error::Result;
use crate::job::Job;
use crate::job::run::Rendered;
use crate::render::{RenderStats, render_rows};
use crate::scene::SceneDesc;
use crate::world::World;
use std::path::PathBuf;
use std::time::Instant;

/// How a farm task treats each job.
#[derive(Debug, Clone, Copy, Default)]
pub struct TaskOptions {
    /// Render this strip of each job instead of the whole image.
    pub tile: Option<Tile>,
    /// Skip what an earlier run finished, and record what this one finishes.
    pub skip_existing: bool,
}

/// What one job's task did.
#[derive(Debug, Clone)]
pub struct TaskReport {
    /// False when `--skip-existing` found it finished.
    pub rendered: bool,
    /// The files written (or found).
    pub outputs: Vec<PathBuf>,
    /// Rays traced.
    pub stats: RenderStats,
    /// Scene warnings.
    pub warnings: Vec<String>,
    /// The summary line of a whole render (for people).
    pub summary: Option<crate::job::run::JobReport>,
}

/// Runs `job` as `options` say; `progress` counts its rows.
pub fn run(job: &Job, options: TaskOptions, progress: &JobProgress<'_>) -> Result<TaskReport> {
    start(job, options, progress)?.finish(job).map(|(report, _)| report)
}

/// A task whose tracing is done: its report, or a whole render whose files may still
/// be taking their last rows on their writer thread while the caller starts the next
/// job ([`Started::finish`] waits for them).
pub enum Started {
    /// Nothing left to wait for: a tile, or a job `--skip-existing` found finished.
    Done(TaskReport),
    /// A whole render whose files are being completed.
    Writing {
        /// The render and its writer.
        rendered: Rendered,
        /// The fingerprint to record once the files are complete (`--skip-existing`).
        record: Option<Fingerprint>,
    },
}

impl Started {
    /// True when [`finish`](Self::finish) would not wait: nothing was being written,
    /// or the files are complete (or one failed).
    pub fn is_finished(&self) -> bool {
        match self {
            Started::Done(_) => true,
            Started::Writing { rendered, .. } => rendered.is_finished(),
        }
    }

    /// Waits for the files of `job` (this task's) and records the job as finished
    /// when `--skip-existing` asked; the report and when the files were complete.
    pub fn finish(self, job: &Job) -> Result<(TaskReport, Instant)> {
        match self {
            Started::Done(report) => Ok((report, Instant::now())),
            Started::Writing { rendered, record } => {
                let (report, done) = rendered.finish_timed()?;
                if let Some(fingerprint) = record {
                    record::write(job, &fingerprint)?;
                }
                Ok((whole(report), done))
            }
        }
    }
}

/// Starts `job` as `options` say and returns once its tracing is done; `progress`
/// counts its rows.
pub fn start(job: &Job, options: TaskOptions, progress: &JobProgress<'_>) -> Result<Started> {
    if let Some(tile) = options.tile {
        return run_tile(job, tile, options.skip_existing, progress).map(Started::Done);
    }
    if !options.skip_existing {
        let rendered = job.start(&|rows| progress.inc(rows))?;
        return Ok(Started::Writing { rendered, record: None });
    }
    let Unfinished { desc, world, fingerprint, start } = match existing(job)? {
        Existing::Unfinished(unfinished) => unfinished,
        Existing::Finished(skipped) => return Ok(Started::Done(skipped)),
    };
    let rendered = job.start_loaded((desc, world), start.elapsed(), &|rows| progress.inc(rows))?;
    Ok(Started::Writing { rendered, record: Some(fingerprint) })
}

/// A job `--skip-existing` must render: its scene loaded, the fingerprint to record
/// once its files are complete, and when loading began.
pub struct Unfinished {
    /// The scene as parsed.
    pub desc: SceneDesc,
    /// The scene built for tracing.
    pub world: World,
    /// What [`record::write`] records for the job.
    pub fingerprint: Fingerprint,
    /// When the load began (its time is the job's load time).
    pub start: Instant,
}

/// What `--skip-existing` finds of a job's files.
// Made once per job and taken apart at once: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
pub enum Existing {
    /// Missing, or written for a job that has since changed: the job, loaded, is to render.
    Unfinished(Unfinished),
    /// An earlier run's of this very job: the report of the skip.
    Finished(TaskReport),
}

/// Loads `job` and decides for `--skip-existing` whether it is to render. An `Err` is
/// a job that cannot be loaded, which is not the same as one to skip.
pub fn existing(job: &Job) -> Result<Existing> {
    let start = Instant::now();
    let (desc, world) = job.load()?;
    let fingerprint = Fingerprint::of(job, &desc)?;
    if record::stale(job, &fingerprint).is_none() {
        return Ok(Existing::Finished(skipped(job, &desc)));
    }
    Ok(Existing::Unfinished(Unfinished { desc, world, fingerprint, start }))
}

/// The report of `job` (of the scene `desc`) found finished by `--skip-existing`.
pub fn skipped(job: &Job, desc: &SceneDesc) -> TaskReport {
    TaskReport {
        rendered: false,
        outputs: job.outputs(),
        stats: RenderStats::default(),
        warnings: desc.warnings.clone(),
        summary: None,
    }
}

fn whole(report: crate::job::run::JobReport) -> TaskReport {
    TaskReport {
        rendered: true,
        outputs: report.outputs.clone(),
        stats: report.stats,
        warnings: report.warnings.clone(),
        summary: Some(report),
    }
}

/// The tile's file: beside the job's first output.
pub fn tile_path(job: &Job, tile: Tile) -> Result<PathBuf> {
    let first = job.outputs().into_iter().next().ok_or_else(|| FarmError::Tiling {
        job: job.name.clone(),
        why: "the job writes nothing, so its tiles have no folder".into(),
    })?;
    Ok(tile.path(&first, &job.name))
}

fn run_tile(job: &Job, tile: Tile, skip_existing: bool, progress: &JobProgress<'_>) -> Result<TaskReport> {
    let rows = tile.rows(&job.settings, job.height).map_err(|why| FarmError::Tiling { job: job.name.clone(), why })?;
    let path = tile_path(job, tile)?;
    let (desc, world) = job.load()?;
    let fingerprint = Fingerprint::of(job, &desc)?;
    let header = TileHeader { tile, rows: rows.clone(), size: (job.width, job.height), fingerprint, rays: 0 };
    if skip_existing
        && let Ok(found) = tile::read_header(&path)
        && found.fingerprint.mismatch(&header.fingerprint, false).is_none()
        && (found.tile, &found.rows, found.size) == (tile, &rows, header.size)
    {
        let stats = RenderStats { rays: found.rays, non_finite: 0, adaptive: None };
        return Ok(TaskReport { rendered: false, outputs: vec![path], stats, warnings: desc.warnings, summary: None });
    }
    let size = (job.width, job.height);
    let (film, stats) = render_rows(&world, &job.settings, size, rows, job.film_spec(), &|r| progress.inc(r));
    tile::write(&path, &film, &TileHeader { rays: stats.rays, ..header })?;
    Ok(TaskReport { rendered: true, outputs: vec![path], stats, warnings: desc.warnings, summary: None })
}

/// The rows `run` will trace for `job`: the image's, or a tile's with its halo.
pub fn progress_rows(job: &Job, options: TaskOptions) -> u64 {
    let Some(tile) = options.tile else { return u64::from(job.height) };
    match tile.rows(&job.settings, job.height) {
        Ok(rows) => (rows.len() as u32 + crate::render::halo_rows(&job.settings, job.height, &rows)).into(),
        Err(_) => u64::from(job.height),
    }
}
