//! Consecutive jobs that differ only in their bounce limit (a bounce sweep: the seed
//! renders the bars and the gem at 0 to 5 bounces) take one trace: the first job
//! traces as deep as the deepest, and each job's film is summed from that trace
//! ([`render_shared_bounces`]) with the bits of its own render. The later jobs' films
//! wait for their turn in memory, so a group holds at most [`SHARED_FILM_BYTES`] of
//! films (and antialiased, sums); a render that would need more traces on its own and
//! streams its rows.

use super::Job;
use super::run::{Done, Rendered, Trace};
use crate::error::Result;
use crate::film::Film;
use crate::integrator::SHARED_LIMITS;
use crate::render::{RenderStats, can_share_bounces, render_shared_bounces, shared_trace_bytes};
use crate::scene::SceneDesc;
use crate::settings::RenderSettings;
use crate::world::World;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Most bytes of pixel buffers one shared trace holds (every job's film of its group,
/// and antialiased renders' sums: [`shared_trace_bytes`]).
pub const SHARED_FILM_BYTES: u64 = 256 << 20;

/// A job's film made by an earlier job's trace, waiting for the job's turn
/// ([`Job::start_held`]).
pub struct Held {
    film: Film,
    stats: RenderStats,
    desc: Arc<SceneDesc>,
    traced_by: String,
    /// How long the trace that made it took.
    render_time: Duration,
}

/// How many of `jobs` from the first on take its trace: a run of consecutive jobs
/// that [share a trace](Job::shares_trace_with) with the first, at most
/// [`SHARED_LIMITS`] jobs and [`SHARED_FILM_BYTES`] of films (1: the first alone, 0:
/// no jobs).
pub fn shared_group(jobs: &[&Job]) -> usize {
    let Some(first) = jobs.first() else { return 0 };
    let film_bytes = shared_trace_bytes(&first.settings, first.width, first.height, first.film_spec());
    let fits = |n: usize| (n as u64).saturating_mul(film_bytes) <= SHARED_FILM_BYTES;
    let mut n = 1;
    while n < SHARED_LIMITS && fits(n + 1) && jobs.get(n).is_some_and(|next| first.shares_trace_with(next)) {
        n += 1;
    }
    n
}

/// The sizes of the groups `jobs` fall into when they run in one batch in which every
/// job traces (none fails or is skipped): [`shared_group`] from each group's first job.
pub fn shared_groups(jobs: &[&Job]) -> Vec<usize> {
    let mut groups = Vec::new();
    let mut first = 0;
    while first < jobs.len() {
        let group = shared_group(&jobs[first..]).max(1);
        groups.push(group);
        first += group;
    }
    groups
}

impl Job {
    /// True when `other` renders what `self` renders but for the bounce limit: the same
    /// scene, size, film and settings, a fixed number of samples per pixel.
    pub fn shares_trace_with(&self, other: &Job) -> bool {
        let unbounded = |s: &RenderSettings| RenderSettings { bounces: 0, ..*s };
        self.scene == other.scene
            && (self.width, self.height) == (other.width, other.height)
            && self.film_spec() == other.film_spec()
            && unbounded(&self.settings) == unbounded(&other.settings)
            && can_share_bounces(&self.settings)
    }

    /// Renders `self` and `others` (jobs that [share its trace](Job::shares_trace_with),
    /// at most [`SHARED_LIMITS`] in all) from one trace: `self`'s files take its film as
    /// [`Job::start`]'s would, and the others' films come back in order, for
    /// [`Job::start_held`] (also when `self`'s own files fail). Jobs that cannot share
    /// make `self` render alone and return no films.
    pub fn start_shared(&self, others: &[&Job], progress: &(dyn Fn(u64) + Sync)) -> (Result<Rendered>, Vec<Held>) {
        let start = Instant::now();
        match self.load() {
            Ok(loaded) => self.start_shared_loaded(others, loaded, start.elapsed(), progress),
            Err(e) => (Err(e), Vec::new()),
        }
    }

    /// [`Job::start_shared`] on `self`'s scene already loaded (which took `load_time`).
    pub fn start_shared_loaded(
        &self,
        others: &[&Job],
        (desc, world): (SceneDesc, World),
        load_time: Duration,
        progress: &(dyn Fn(u64) + Sync),
    ) -> (Result<Rendered>, Vec<Held>) {
        if others.is_empty() {
            return (self.start_loaded((desc, world), load_time, progress), Vec::new());
        }
        let limits: Vec<u32> =
            std::iter::once(self).chain(others.iter().copied()).map(|j| j.settings.bounces).collect();
        let start = Instant::now();
        let size = (self.width, self.height);
        let shareable = others.iter().all(|other| self.shares_trace_with(other));
        let films = shareable
            .then(|| render_shared_bounces(&world, &self.settings, size, self.film_spec(), &limits, progress))
            .flatten();
        let render_time = start.elapsed();
        // The deepest limit's rays are the trace's: every shallower tree is part of it.
        let deepest = films.as_ref().and_then(|f| f.iter().zip(&limits).max_by_key(|(_, limit)| **limit));
        let rays = deepest.map_or(0, |((_, stats), _)| stats.rays);
        let mut films = films.into_iter().flatten();
        let Some((film, stats)) = films.next() else {
            return (self.start_loaded((desc, world), load_time, progress), Vec::new());
        };
        drop(world);
        let bounces = (limits.iter().min().copied().unwrap_or(0), limits.iter().max().copied().unwrap_or(0));
        let desc = Arc::new(desc);
        let traced_by = self.name.clone();
        let held =
            |(film, stats)| Held { film, stats, desc: Arc::clone(&desc), traced_by: traced_by.clone(), render_time };
        let others_films: Vec<Held> = films.map(held).collect();
        let trace = Trace::Shared { others: others_films.len(), rays, bounces };
        (self.start_film(film, stats, Done { load_time, render_time, trace }, &desc), others_films)
    }

    /// Starts the files of a job whose film an earlier job's trace made
    /// ([`Job::start_shared`]), after the checks [`Job::load`] makes.
    pub fn start_held(&self, held: Held) -> Result<Rendered> {
        self.checked_size()?;
        self.check_outputs_spare_meshes(&held.desc)?;
        // The trace's time: what its EXR records when asked for (the time to make it).
        let done =
            Done { load_time: Duration::ZERO, render_time: held.render_time, trace: Trace::From(held.traced_by) };
        self.start_film(held.film, held.stats, done, &held.desc)
    }
}
