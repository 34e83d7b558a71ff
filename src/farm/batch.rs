//! A batch of jobs rendered one after the other, as `raytracer render` runs them: a
//! failed job is reported and the rest still render (unless fail-fast), and one job's
//! files are completed on their writer thread while the next job renders.
//!
//! Each job goes through the same three steps, alone ([`run_one`]) or in a batch
//! ([`run`]): its prologue (stale temporaries removed, output folders probed), its
//! tracing ([`task::start`]) and its completion (files waited for, warnings and its
//! summary printed).

use super::exit::{EXIT_RENDER, exit_code};
use super::report::{Reporter, Status, Summary};
use super::shared::{self, Slot};
use super::task::{self, Started, TaskOptions, TaskReport};
use super::tile::Tile;
use crate::error::Error;
use crate::job::Job;
use crate::job::run::{JobReport, Trace};
use crate::job::shared::shared_group;
use crate::output::cleanup;
use std::collections::{BTreeSet, VecDeque};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Most jobs of a batch whose files may be completing while the next job renders:
/// each holds a writer thread and what it has yet to write.
const MAX_PENDING: usize = 4;

/// How a batch runs its jobs.
#[derive(Debug, Clone, Copy, Default)]
pub struct BatchOptions {
    /// How each job is rendered (a tile, skipped when finished).
    pub task: TaskOptions,
    /// Stop at the first failed job instead of rendering the rest.
    pub fail_fast: bool,
    /// Consecutive whole renders that differ only in bounces take one trace
    /// ([`crate::job::shared`]); off, every job traces on its own (same files).
    pub share_traces: bool,
}

/// A job of a batch that failed.
#[derive(Debug, Clone)]
pub struct Failure {
    /// The job's name.
    pub name: String,
    /// Its exit code under the farm contract ([`super::exit`]).
    pub exit_code: u8,
    /// What went wrong.
    pub message: String,
}

/// What a batch did.
#[derive(Debug, Clone, Default)]
pub struct BatchOutcome {
    /// Jobs that ended well (rendered, or found finished by `--skip-existing`).
    pub rendered: usize,
    /// Jobs that failed, in job order.
    pub failed: Vec<Failure>,
}

impl BatchOutcome {
    /// The batch's exit code: 0 when no job failed, else that of the worst failure.
    pub fn exit_code(&self) -> u8 {
        self.failed.iter().map(|f| f.exit_code).max().unwrap_or(0)
    }
}

/// Renders `jobs` (each with its index in the job file) in order, printing through
/// `reporter` each job's messages and, with `--json`, its summary line; a failed job
/// (a panic included) is reported and the rest still render unless
/// `options.fail_fast`.
pub fn run(jobs: &[(usize, Job)], options: BatchOptions, reporter: &Reporter) -> BatchOutcome {
    let total = reporter.bar(jobs.len() as u64, "jobs");
    let mut outcome = BatchOutcome::default();
    // Jobs whose render is done and whose files are being completed on their writer
    // threads (the last EXR blocks compressed, a TGA's `fsync` and rename) while later
    // jobs render, oldest first. They are settled (files waited for, messages and
    // summary printed) in job order: each as soon as its files are complete, and the
    // oldest at once when more than `MAX_PENDING` wait. So a bounce sweep's jobs,
    // which start from one trace in well under a millisecond each, complete their
    // files side by side instead of one after the other. With fail-fast none is kept,
    // so that no job renders after one that failed.
    let mut pending: VecDeque<Pending<'_>> = VecDeque::new();
    // Bounce sweeps, not for tiles (a strip each). A job whose part no earlier trace
    // made starts a group of the jobs after it that have none either, so a group whose
    // first job fails (or is found finished) before tracing is taken on by the next.
    let sharing = options.share_traces && options.task.tile.is_none();
    let all: Vec<&Job> = jobs.iter().map(|(_, job)| job).collect();
    let mut slots: Vec<Option<Slot>> = jobs.iter().map(|_| None).collect();
    let mut folders_ready = BTreeSet::new();
    let settle = |done: Settled<'_>, outcome: &mut BatchOutcome| {
        let summary = summary_line(done.index, done.job, options.task.tile, done.start, done.end, &done.outcome);
        match done.outcome {
            Ok(_) => outcome.rendered += 1,
            Err((message, exit_code)) => {
                reporter.warn(&format!("error: job '{}': {message}", done.job.name));
                outcome.failed.push(Failure { name: done.job.name.clone(), exit_code, message });
            }
        }
        reporter.summary(&summary);
        total.inc(1);
    };
    for (position, (index, job)) in jobs.iter().enumerate() {
        let start = Instant::now();
        let (mut notes, ready) = prologue_once(job, &mut folders_ready);
        // The notes are printed before this job's progress, unless earlier jobs' messages
        // are still to come: then with this job's own, which come after theirs.
        if pending.is_empty() {
            std::mem::take(&mut notes).iter().for_each(|n| reporter.note(n));
        }
        let slot = slots.get_mut(position).and_then(Option::take);
        let rest = all.get(position..).unwrap_or_default();
        let later = slots.get_mut(position + 1..).unwrap_or_default();
        let free = later.iter().take_while(|s| s.is_none()).count();
        let group = if sharing && slot.is_none() { shared_group(rest).min(free + 1) } else { 1 };
        let others = rest.get(1..group).unwrap_or_default();
        let begun = guarded(|| ready.and_then(|()| begin_in_batch(job, slot, others, later, options.task, reporter)));
        let traced = Instant::now();
        pending.push_back(Pending { index: *index, job, start, traced, begun, notes });
        // A job that failed or wrote nothing is finished: it is settled as soon as every
        // earlier one is.
        let keep = if options.fail_fast { 0 } else { MAX_PENDING };
        while let Some(oldest) = pending.front()
            && (pending.len() > keep || oldest.is_finished())
        {
            if let Some(p) = pending.pop_front() {
                settle(p.complete(reporter), &mut outcome);
            }
        }
        if options.fail_fast && !outcome.failed.is_empty() {
            break;
        }
    }
    while let Some(p) = pending.pop_front() {
        settle(p.complete(reporter), &mut outcome);
    }
    total.finish_and_clear();
    outcome
}

/// Renders one job (or its tile) with its progress and prints its summary line.
pub fn run_one(job: &Job, task: TaskOptions, reporter: &Reporter) -> Result<TaskReport, Error> {
    let (notes, ready) = prologue(job);
    notes.iter().for_each(|n| reporter.note(n));
    ready?;
    let started = begin(job, task, reporter)?;
    complete(job, started, reporter).map(|(report, _)| report)
}

/// A job of a batch begun: its tracing done (or failed), its files maybe still being
/// completed.
struct Pending<'j> {
    index: usize,
    job: &'j Job,
    start: Instant,
    /// When its tracing ended (or it failed before tracing).
    traced: Instant,
    begun: Result<Started, (String, u8)>,
    /// Its prologue's notes, when earlier jobs' messages were still to come.
    notes: Vec<String>,
}

/// A job of a batch settled: what it did, and when it ended.
struct Settled<'j> {
    index: usize,
    job: &'j Job,
    start: Instant,
    end: Instant,
    outcome: Result<TaskReport, (String, u8)>,
}

impl<'j> Pending<'j> {
    /// True when [`complete`](Self::complete) would not wait.
    fn is_finished(&self) -> bool {
        self.begun.as_ref().map_or(true, Started::is_finished)
    }

    /// Waits for the job's files and prints its messages.
    fn complete(self, reporter: &Reporter) -> Settled<'j> {
        let Pending { index, job, start, traced, begun, notes } = self;
        notes.iter().for_each(|n| reporter.note(n));
        let (end, outcome) = match begun.map(|started| guarded(|| complete(job, started, reporter))) {
            Ok(Ok((report, end))) => (end, Ok(report)),
            Ok(Err(e)) => (Instant::now(), Err(e)),
            Err(e) => (traced, Err(e)),
        };
        Settled { index, job, start, end, outcome }
    }
}

/// A job's JSON summary line; `end` is when its files were complete (or it failed).
fn summary_line(
    index: usize,
    job: &Job,
    tile: Option<Tile>,
    start: Instant,
    end: Instant,
    outcome: &Result<TaskReport, (String, u8)>,
) -> Summary {
    let ending = match outcome {
        Ok(r) => Ok((if r.rendered { Status::Done } else { Status::Skipped }, r.outputs.clone(), r.stats.rays)),
        Err((message, code)) => Err((message.clone(), *code)),
    };
    let seconds = end.saturating_duration_since(start).as_secs_f64();
    Summary::of_job(index, &job.name, tile.map(|t| t.to_string()), seconds, ending)
}

/// Runs one step of a job of a batch; a panic (a bug: no input should reach one)
/// fails this job with a message instead of ending the batch.
fn guarded<T>(step: impl FnOnce() -> Result<T, Error>) -> Result<T, (String, u8)> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(step)) {
        Ok(Ok(report)) => Ok(report),
        Ok(Err(e)) => Err((e.to_string(), exit_code(&e))),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("unknown cause");
            Err((format!("internal error (a bug, please report it): {what}"), EXIT_RENDER))
        }
    }
}

/// What comes before a job's render: temporaries a killed render left are removed
/// (the notes saying so, for the caller to print), and a missing or read-only output
/// folder fails now, not after minutes of rendering.
fn prologue(job: &Job) -> (Vec<String>, Result<(), Error>) {
    prologue_once(job, &mut BTreeSet::new())
}

/// [`prologue`] for the folders not in `ready` (cleaned and probed for an earlier job
/// of the batch), which it adds those that pass to. Each folder is done once a batch:
/// 27 jobs into one folder had cost 27 scans and probes, 2 % of the seed lines' wall.
/// A folder that stops taking files later in the batch still fails its job before
/// tracing, when the job opens its files.
fn prologue_once(job: &Job, ready: &mut BTreeSet<PathBuf>) -> (Vec<String>, Result<(), Error>) {
    // The first of the job's outputs in each folder not yet done: the folder's probe
    // fails for all of them alike, so it names the first, as probing each would.
    let mut fresh: BTreeSet<PathBuf> = BTreeSet::new();
    let outputs: Vec<PathBuf> = job
        .outputs()
        .into_iter()
        .filter(|out| {
            let folder = out.parent().unwrap_or(Path::new("")).to_path_buf();
            !ready.contains(&folder) && fresh.insert(folder)
        })
        .collect();
    let notes = cleanup::remove_stale_temporaries(&outputs, cleanup::MIN_AGE)
        .into_iter()
        .map(|removed| format!("note: removed {}, left by a render that was killed", removed.display()))
        .collect();
    let probed = outputs.iter().try_for_each(|out| check_writable(out, None));
    if probed.is_ok() {
        ready.append(&mut fresh);
    }
    (notes, probed)
}

/// Probes that `out`'s folder exists and accepts a new file, leaving nothing behind. A
/// folder under `created` (the job file's `out_dir`, made at render time) is probed at
/// its nearest existing ancestor.
pub fn check_writable(out: &Path, created: Option<&Path>) -> Result<(), Error> {
    let mut dir = out.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if let Some(root) = created.filter(|root| dir.starts_with(root)) {
        dir = root.ancestors().find(|a| a.as_os_str().is_empty() || a.exists()).unwrap_or(Path::new("."));
        if dir.as_os_str().is_empty() {
            dir = Path::new(".");
        }
    }
    let fail = |e: std::io::Error| Error::Output {
        path: out.to_path_buf(),
        message: format!("cannot write into {}: {e}", dir.display()),
    };
    // Named like an output's temporary (`.raytracer-check.PID.N.tmp`), so that a
    // render killed between these two calls leaves a file the next one removes.
    let probe = imgtool::temporary_path(&dir.join("raytracer-check")).map_err(|e| Error::output(out, e))?;
    std::fs::File::create(&probe).map_err(fail)?;
    std::fs::remove_file(&probe).map_err(fail)
}

/// Traces one job (or its tile) with its progress; its files may still be completing.
fn begin(job: &Job, task: TaskOptions, reporter: &Reporter) -> Result<Started, Error> {
    let progress = reporter.job(&job.name, task::progress_rows(job, task));
    task::start(job, task, &progress)
}

/// Traces `job` with its progress, or starts it from its `slot` when an earlier job's
/// trace made its part; with `others` (the jobs after it that share its trace,
/// [`shared_group`]) their parts go into `later`, in order.
fn begin_in_batch(
    job: &Job,
    slot: Option<Slot>,
    others: &[&Job],
    later: &mut [Option<Slot>],
    task: TaskOptions,
    reporter: &Reporter,
) -> Result<Started, Error> {
    if let Some(slot) = slot {
        return shared::begin_slot(job, slot, &reporter.job(&job.name, u64::from(job.height)));
    }
    if others.is_empty() {
        return begin(job, task, reporter);
    }
    shared::begin_group(job, others, later, task, &reporter.job(&job.name, task::progress_rows(job, task)))
}

/// Waits for a job's files and prints its warnings and summary; the report and when
/// the files were complete.
fn complete(job: &Job, started: Started, reporter: &Reporter) -> Result<(TaskReport, Instant), Error> {
    let (report, end) = started.finish(job)?;
    for warning in &report.warnings {
        reporter.warn(&format!("warning: {}: {warning}", job.scene.display()));
    }
    match (&report.summary, report.rendered) {
        (Some(whole), _) => reporter.note(&summary(whole)),
        (None, true) => reporter.note(&format!("{}: tile written to {}", job.name, show(&report.outputs))),
        (None, false) => reporter.note(&format!("{}: skipped, {} already there", job.name, show(&report.outputs))),
    }
    if let Some(whole) = &report.summary
        && whole.stats.non_finite > 0
    {
        let n = whole.stats.non_finite;
        reporter.warn(&format!("warning: {}: {n} samples were NaN or infinite and were set to 0", job.name));
    }
    Ok((report, end))
}

fn show(paths: &[PathBuf]) -> String {
    paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
}

/// One line per job: size, passes, time, rays per second.
pub fn summary(report: &JobReport) -> String {
    let seconds = report.render_time.as_secs_f64();
    let passes: Vec<&str> = report.passes.iter().map(|a| a.name()).collect();
    let samples = report.stats.adaptive.map_or(String::new(), |a| {
        format!(", samples mean {:.2} max {} ({} rounds)", a.mean_samples, a.max_samples, a.rounds)
    });
    let image = format!("{}: {}x{} [{}]", report.name, report.size.0, report.size.1, passes.join(","));
    let (rays, load) = (report.stats.rays, report.load_time.as_secs_f64());
    let per_second = |traced: u64| traced as f64 / seconds.max(1e-9) / 1e6;
    match &report.trace {
        Trace::Own => format!(
            "{image} in {seconds:.3} s (+{load:.3} s load), {rays} rays, {:.2} Mrays/s{samples}",
            per_second(rays)
        ),
        Trace::Shared { others, rays: traced, bounces: (low, high) } => format!(
            "{image} in {seconds:.3} s (+{load:.3} s load), {rays} rays; one trace for it and {} \
             (bounces {low} to {high}): {traced} rays, {:.2} Mrays/s",
            if *others == 1 { "the job after it".to_string() } else { format!("the {others} jobs after it") },
            per_second(*traced)
        ),
        Trace::From(first) => format!("{image} from {first}'s trace, {rays} rays"),
    }
}
