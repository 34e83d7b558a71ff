//! Running one resolved job: load the scene, refuse outputs that would replace a
//! mesh it loads, render, and write every file as the render finishes its rows.

use super::Job;
use super::metadata::RENDER_TIME;
use super::paths::Inputs;
use crate::aov::{Aov, PassSet};
use crate::error::{Error, Origin, Result};
use crate::film::{Film, Strip};
use crate::output::stream::{ExrTarget, LdrTarget, Outputs, Stopped, Writer};
use crate::output::{ExrValue, PreviewMapping};
use crate::render::{RenderStats, render_strips};
use crate::scene::{self, SceneDesc};
use crate::world::World;
use std::path::PathBuf;
use std::time::{Duration, Instant};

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
    /// Whether its trace was its own or shared with jobs of other bounce limits.
    pub trace: Trace,
}

/// Where a job's film came from: its own trace, or one shared by consecutive jobs that
/// differ only in their bounce limit ([`Job::start_shared`]).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Trace {
    /// Its own render.
    #[default]
    Own,
    /// Its trace also made the films of the `others` jobs after it; `rays` were traced
    /// for all of them (those of the deepest limit), with bounce limits `bounces`.
    Shared {
        /// The jobs after it whose films the trace made.
        others: usize,
        /// Rays the trace took (the deepest limit's).
        rays: u64,
        /// The smallest and largest bounce limit served.
        bounces: (u32, u32),
    },
    /// Its film came from this job's trace (its time is that job's).
    From(String),
}

/// A job whose render is done and whose files may still be taking their last rows.
pub struct Rendered {
    report: JobReport,
    writer: Writer,
}

impl Rendered {
    /// Waits until every file is complete; the job's report, or why a file failed.
    pub fn finish(self) -> Result<JobReport> {
        self.finish_timed().map(|(report, _)| report)
    }

    /// True once the files are complete (or one failed): [`finish`](Self::finish)
    /// returns at once.
    pub fn is_finished(&self) -> bool {
        self.writer.is_finished()
    }

    /// [`finish`](Self::finish), and when the files were complete (the writer may
    /// have completed them while the caller rendered the next job).
    pub fn finish_timed(self) -> Result<(JobReport, Instant)> {
        let done = self.writer.wait()?;
        Ok((self.report, done))
    }
}

/// A render's times and where its trace came from, for its report.
pub(super) struct Done {
    pub(super) load_time: Duration,
    pub(super) render_time: Duration,
    pub(super) trace: Trace,
}

impl Job {
    /// Parses the scene and builds the world (what `check` also does).
    pub fn load(&self) -> Result<(SceneDesc, World)> {
        self.checked_size()?;
        let desc = scene::load(&self.scene)?;
        self.check_outputs_spare_meshes(&desc)?;
        let world = World::build(&desc, self.width, self.height)?;
        Ok((desc, world))
    }

    /// The size check as an error naming the job.
    pub(super) fn checked_size(&self) -> Result<()> {
        self.check_size().map_err(|p| Error::setting(Origin::Flag(format!("job '{}'", self.name)), p))
    }

    /// Refuses an output that would overwrite a mesh the scene loads (the job file
    /// refuses the scene and itself before any scene is read). Paths are compared after
    /// resolving `.`/`..` and links, as far as they exist.
    pub fn check_outputs_spare_meshes(&self, desc: &SceneDesc) -> Result<()> {
        let mut meshes = Inputs::default();
        for object in &desc.objects {
            if let scene::Shape::Mesh(mesh) = &object.shape {
                meshes.add(&mesh.path, format!("a mesh that {} loads", self.scene.display()));
            }
        }
        for out in self.outputs() {
            meshes.check(&out, &Origin::Flag(format!("job '{}'", self.name)))?;
        }
        Ok(())
    }

    /// Renders the job and writes its files. `progress` receives rows as they finish.
    pub fn run(&self, progress: &(dyn Fn(u64) + Sync)) -> Result<JobReport> {
        self.start(progress)?.finish()
    }

    /// Renders the job, its files taking the rows as they are finished; returns once
    /// the render is done, while the last rows may still be going into the files
    /// ([`Rendered::finish`] waits for them). A job runner starts the next job's
    /// render meanwhile.
    pub fn start(&self, progress: &(dyn Fn(u64) + Sync)) -> Result<Rendered> {
        let start = Instant::now();
        let loaded = self.load()?;
        self.start_loaded(loaded, start.elapsed(), progress)
    }

    /// [`Job::run`] on a scene already loaded (which took `load_time`).
    pub fn run_loaded(
        &self,
        loaded: (SceneDesc, World),
        load_time: Duration,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<JobReport> {
        self.start_loaded(loaded, load_time, progress)?.finish()
    }

    /// [`Job::start`] on a scene already loaded (which took `load_time`).
    pub fn start_loaded(
        &self,
        (desc, world): (SceneDesc, World),
        load_time: Duration,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Rendered> {
        let spec = self.film_spec();
        let writer = Writer::spawn(self.open_outputs(spec.passes, &desc, true)?);
        let start = Instant::now();
        let size = (self.width, self.height);
        let rendered =
            render_strips(&world, &self.settings, size, 0..self.height, spec, progress, &mut |s| writer.send(s));
        let done = Done { load_time, render_time: start.elapsed(), trace: Trace::Own };
        self.started(writer, rendered, done, desc.warnings)
    }

    /// The job's files taking the rows of `film`, the whole image (rendered by a trace
    /// shared with other jobs).
    pub(super) fn start_film(&self, film: Film, stats: RenderStats, done: Done, desc: &SceneDesc) -> Result<Rendered> {
        let writer = Writer::spawn(self.open_outputs(self.film_spec().passes, desc, true)?);
        let sent = writer.send(Strip { first_row: 0, film }).map(|()| stats);
        self.started(writer, sent, done, desc.warnings.clone())
    }

    /// The render `rendered` into `writer` done: the render time recorded, the report.
    fn started(
        &self,
        mut writer: Writer,
        rendered: std::result::Result<RenderStats, Stopped>,
        done: Done,
        warnings: Vec<String>,
    ) -> Result<Rendered> {
        if self.metadata.timestamp && self.exr.is_some() {
            // A writer that stopped says why in `wait`.
            let _ = writer.set_exr_attribute(RENDER_TIME, ExrValue::Float(done.render_time.as_secs_f32()));
        }
        let stats = match rendered {
            Ok(stats) => stats,
            Err(Stopped) => return Err(writer.wait().err().unwrap_or_else(|| self.writer_stopped())),
        };
        // Completed now, on the writer's thread, while the caller goes on: left to
        // `finish`, a batch completed each job's files (the last rows encoded, the
        // `fsync` and rename) only after rendering the next job, one job at a time
        // (about 1.3 ms a job on 200 × 200 TGAs: with the bounce sweeps' waits, 33–36 ms
        // of the seed lines' 260–300 ms).
        writer.close();
        let report = JobReport {
            name: self.name.clone(),
            size: (self.width, self.height),
            passes: self.film_spec().passes,
            load_time: done.load_time,
            render_time: done.render_time,
            stats,
            outputs: self.outputs(),
            warnings,
            trace: done.trace,
        };
        Ok(Rendered { report, writer })
    }

    /// Writes every output of the job from `film` (a whole render's, or tiles merged)
    /// of the scene `desc`.
    pub fn write(&self, film: &Film, desc: &SceneDesc) -> Result<()> {
        let mut outputs = self.open_outputs(film.planes.iter().map(|p| p.aov).collect(), desc, false)?;
        outputs.push(0, film)?;
        outputs.finish()
    }

    /// Every output file, open for a film of `passes` of the scene `desc`; `timed`:
    /// the render time will be filled in ([`Job::attributes`]).
    fn open_outputs(&self, passes: PassSet, desc: &SceneDesc, timed: bool) -> Result<Outputs> {
        let exr = self.exr.as_ref().map(|path| ExrTarget {
            path: path.clone(),
            settings: self.exr_settings.clone(),
            attributes: self.attributes(desc, self.exr_passes, timed),
        });
        let beauty = PreviewMapping::Tonemap(self.tonemap);
        let images: Vec<LdrTarget> =
            (self.ldr.iter().map(|path| LdrTarget { path: path.clone(), aov: Aov::Beauty, mapping: beauty }))
                .chain(self.previews.iter().map(|p| LdrTarget { path: p.path.clone(), aov: p.aov, mapping: p.mapping }))
                .collect();
        Outputs::open((self.width, self.height), passes, exr.as_ref(), &images)
    }

    /// The error of a writer that stopped taking rows without one of its own (it
    /// always has one; this keeps the job from passing if that ever changes).
    fn writer_stopped(&self) -> Error {
        let path = self.outputs().into_iter().next().unwrap_or_default();
        Error::Output { path, message: "the file writer stopped before the render ended".to_string() }
    }
}
