//! Command-line parsing only: the modern subcommands (clap) and the course's
//! single-dash form ([`course`]), which fills the same raw settings a job file does.

pub mod course;

use crate::farm::selection::{Items, Selection, Shard};
use crate::farm::tile::Tile;
use crate::job::Job;
use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::path::PathBuf;

/// A Whitted-style ray tracer for the MIT 6.837 scene format.
///
/// Also accepts the course's command line verbatim:
/// raytracer -input F -size W H -output F.tga [-shadows] [-bounces N] [-weight W]
/// [-shade_back] [-depth DMIN DMAX F.tga] [-normals F.tga] [-specular phong|blinn]
/// [-uniform_samples N | -random_samples N | -jittered_samples N]
/// [-box_filter R | -tent_filter R | -gaussian_filter SIGMA]
#[derive(Debug, Parser)]
#[command(name = "raytracer", version)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Which jobs of which file, with which overrides: shared by the subcommands that
/// read job files.
#[derive(Debug, Clone, clap::Args)]
pub struct JobArgs {
    /// The job file.
    pub jobs: PathBuf,
    /// Only this job (repeatable).
    #[arg(long = "job", value_name = "NAME")]
    pub only: Vec<String>,
    /// Write outputs under this folder instead of the job file's `out_dir`.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Override a setting of every job, e.g. `--set bounces=2` (repeatable; the value
    /// is TOML: `--set 'bounces=[1, 2]'` sweeps).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

/// A farm task's share of the jobs, by their index in the job file (`raytracer plan`).
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct SelectionArgs {
    /// Only the jobs whose index p has p mod N = I (0-based), e.g. an array task's
    /// `--shard $SLURM_ARRAY_TASK_ID/4`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Only the jobs with indices A to B, both included (a chunk of a frame range).
    #[arg(long, value_name = "A-B")]
    pub items: Option<Items>,
}

impl SelectionArgs {
    /// The selection these flags make.
    pub fn selection(self) -> Selection {
        Selection { shard: self.shard, items: self.items }
    }
}

/// What a farm task prints.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct LogArgs {
    /// Print nothing but errors and warnings on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Print one JSON summary line per job on stdout (name, outputs, seconds, rays,
    /// status, exit code).
    #[arg(long)]
    pub json: bool,
    /// Off a terminal, at most one progress line per job every this many seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = 5.0)]
    pub progress_every: f64,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render every job of a TOML job file (or the named ones).
    Render {
        /// The job file and the jobs in it.
        #[command(flatten)]
        jobs: JobArgs,
        /// Worker threads (default: the CPUs this process may use, as affinity and
        /// cgroup quota allow).
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// Stop at the first job that fails.
        #[arg(long)]
        fail_fast: bool,
        /// This task's share of the jobs.
        #[command(flatten)]
        selection: SelectionArgs,
        /// Render strip I of N of each job into NAME.tile-I-of-N.exr, for `raytracer merge`.
        #[arg(long, value_name = "I/N")]
        tile: Option<Tile>,
        /// Skip a job (or tile) whose files exist from an earlier run of the same job.
        #[arg(long)]
        skip_existing: bool,
        /// Trace every job on its own (to time each). Without it, consecutive jobs that
        /// differ only in bounces (a bounce sweep) take one trace, as deep as the deepest,
        /// and each job's files are made from it: the same bytes, in well under the sum
        /// of the jobs' times (README, "Bounce sweeps take one trace").
        #[arg(long)]
        trace_each: bool,
        /// What to print.
        #[command(flatten)]
        log: LogArgs,
    },
    /// List the expanded jobs with their index, outputs, size, samples and cost.
    Plan {
        /// The job file and the jobs in it.
        #[command(flatten)]
        jobs: JobArgs,
        /// Only the jobs a task with these flags would render.
        #[command(flatten)]
        selection: SelectionArgs,
        /// One JSON object per job instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Put the tiles of each job together into its outputs (the bytes of a whole render).
    Merge {
        /// The job file and the jobs in it.
        #[command(flatten)]
        jobs: JobArgs,
        /// Merge the tiling into N tiles (needed only when tiles of several tilings are present).
        #[arg(long, value_name = "N")]
        tiles: Option<u32>,
        /// Remove the tile files once the outputs are written.
        #[arg(long)]
        remove_tiles: bool,
        /// What to print.
        #[command(flatten)]
        log: LogArgs,
    },
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff) of raytracer or of one subcommand.
    Man {
        /// A subcommand, e.g. `render` (its page is raytracer-render).
        subcommand: Option<String>,
    },
    /// Check a job file without rendering: scenes parse, meshes exist, outputs writable.
    Check {
        /// The job file and the jobs in it.
        #[command(flatten)]
        jobs: JobArgs,
    },
    /// Ray-throughput benchmarks.
    #[command(subcommand)]
    Bench(crate::commands::bench::BenchCommand),
    /// Render every combination of settings and measure time against error.
    Tradeoff(crate::commands::tradeoff::TradeoffArgs),
    /// Print what a scene holds.
    Info {
        /// The course scene file.
        scene: PathBuf,
    },
}

/// What the command line asks for.
#[derive(Debug)]
pub enum Invocation {
    /// The course's single-dash form.
    Course(Box<Job>),
    /// A subcommand.
    Modern(Cli),
}

/// Parses the process arguments (including the program name).
pub fn parse(args: Vec<OsString>) -> Result<Invocation, clap::Error> {
    let course =
        args.get(1).and_then(|a| a.to_str()).is_some_and(|a| a.starts_with('-') && !a.starts_with("--") && a.len() > 2);
    if course {
        return course::parse_course(&args[1..]).map(|job| Invocation::Course(Box::new(job))).map_err(|e| {
            clap::Error::raw(clap::error::ErrorKind::ValueValidation, format!("{e}\n\n{}\n", course::COURSE_USAGE))
        });
    }
    Cli::try_parse_from(args).map(Invocation::Modern)
}
