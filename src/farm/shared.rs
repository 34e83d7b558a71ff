//! Bounce sweeps in a batch ([`crate::job::shared`]): the first job of a group traces
//! for the others, whose parts wait in slots for their turn. With `--skip-existing`
//! the group is decided on what an earlier run left: a finished first job is skipped
//! (the next starts a group), finished later jobs are skipped at their turn and the
//! trace serves the rest, each recorded as finished once its files are complete.

use super::fingerprint::Fingerprint;
use super::record;
use super::report::JobProgress;
use super::task::{Existing, Started, TaskOptions, TaskReport, Unfinished, existing, skipped};
use crate::error::Result;
use crate::job::Job;
use crate::job::shared::Held;

/// A later job's part of a shared trace, waiting for its turn.
pub enum Slot {
    /// Its film, and the fingerprint to record once its files are complete
    /// (`--skip-existing`).
    Film(Held, Option<Fingerprint>),
    /// `--skip-existing` found it finished.
    Finished(TaskReport),
}

/// Traces `job` for itself and `others` (the jobs after it that share its trace), with
/// `progress`; the others' parts go into `later`, in order.
pub fn begin_group(
    job: &Job,
    others: &[&Job],
    later: &mut [Option<Slot>],
    task: TaskOptions,
    progress: &JobProgress<'_>,
) -> Result<Started> {
    let progress = |rows| progress.inc(rows);
    if !task.skip_existing {
        let (rendered, films) = job.start_shared(others, &progress);
        for (slot, held) in later.iter_mut().zip(films) {
            *slot = Some(Slot::Film(held, None));
        }
        return rendered.map(|rendered| Started::Writing { rendered, record: None });
    }
    let Unfinished { desc, world, fingerprint, start } = match existing(job)? {
        Existing::Unfinished(unfinished) => unfinished,
        Existing::Finished(skipped) => return Ok(Started::Done(skipped)),
    };
    // The jobs of the scene `desc` have their fingerprints from it too. One that cannot
    // be taken is left out of the trace: at its turn it fails (or renders) on its own.
    let mut unfinished = Vec::new();
    for (position, other) in others.iter().enumerate() {
        let Ok(print) = Fingerprint::of(other, &desc) else { continue };
        match (record::stale(other, &print), later.get_mut(position)) {
            (None, Some(slot)) => *slot = Some(Slot::Finished(skipped(other, &desc))),
            _ => unfinished.push((position, *other, print)),
        }
    }
    let traced: Vec<&Job> = unfinished.iter().map(|(_, other, _)| *other).collect();
    let (rendered, films) = job.start_shared_loaded(&traced, (desc, world), start.elapsed(), &progress);
    for ((position, _, print), held) in unfinished.into_iter().zip(films) {
        if let Some(slot) = later.get_mut(position) {
            *slot = Some(Slot::Film(held, Some(print)));
        }
    }
    rendered.map(|rendered| Started::Writing { rendered, record: Some(fingerprint) })
}

/// Starts a later job of a group from its slot: its files on the shared trace's film,
/// or its skip.
pub fn begin_slot(job: &Job, slot: Slot, progress: &JobProgress<'_>) -> Result<Started> {
    progress.inc(u64::from(job.height));
    match slot {
        Slot::Film(held, record) => job.start_held(held).map(|rendered| Started::Writing { rendered, record }),
        Slot::Finished(report) => Ok(Started::Done(report)),
    }
}
