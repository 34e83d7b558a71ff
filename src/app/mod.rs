//! Runs what the command line asked for and turns the outcome into an exit code (the
//! farm contract, [`crate::farm::exit`]): 0 success, 1 a render failed (e.g. an output
//! could not be written: retry may help), 2 usage or input errors (permanent); 130 and
//! 143 when SIGINT or SIGTERM stopped it ([`crate::farm::signals`]).

mod check;
mod farm;
mod info;

use crate::cli::{Command, Invocation, JobArgs, LogArgs, SelectionArgs};
use crate::error::Error;
use crate::farm::batch::{self, BatchOptions};
use crate::farm::report::Reporter;
use crate::farm::task::TaskOptions;
use crate::job::Job;
use crate::job::load::{self, LoadOptions};
use std::process::ExitCode;

// The exit codes are the farm layer's; they stay reachable here, where a command's
// outcome becomes the process's exit code.
pub use crate::farm::exit::{EXIT_INPUT, EXIT_RENDER, exit_code};

/// Appends a formatted line to a report buffer.
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($out, $($arg)*);
    }};
}
pub(crate) use outln;

/// Prints a report to stdout; a closed pipe (`raytracer info … | head`) is not an error.
fn emit(text: &str) {
    use std::io::Write as _;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}

/// Runs an invocation.
pub fn run(invocation: Invocation) -> ExitCode {
    let result = match invocation {
        Invocation::Course(job) => {
            let reporter = Reporter::new(false, false, 5.0);
            batch::run_one(&job, TaskOptions::default(), &reporter).map(|_| ())
        }
        Invocation::Modern(cli) => match cli.command {
            Command::Info { scene } => info::info(&scene),
            Command::Check { jobs } => check::check(&jobs),
            Command::Bench(command) => crate::commands::bench::run(command),
            Command::Tradeoff(args) => crate::commands::tradeoff::run(args),
            Command::Render { jobs, threads, fail_fast, selection, tile, skip_existing, trace_each, log } => {
                let task = TaskOptions { tile, skip_existing };
                return render_file(
                    &jobs,
                    Batch { threads, fail_fast, share_traces: !trace_each, selection, task, log },
                );
            }
            Command::Plan { jobs, selection, json } => farm::plan(&jobs, selection, json),
            Command::Merge { jobs, tiles, remove_tiles, log } => return farm::merge(&jobs, tiles, remove_tiles, log),
            Command::Completions { shell } => farm::completions(shell),
            Command::Man { subcommand } => farm::man(subcommand.as_deref()),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(exit_code(&e))
        }
    }
}

/// The jobs named by `--job` (all when none is named), in file order.
pub fn select(jobs: Vec<Job>, only: &[String]) -> Result<Vec<Job>, Error> {
    Ok(select_indexed(jobs, only, SelectionArgs::default())?.into_iter().map(|(_, job)| job).collect())
}

/// The jobs named by `--job` and chosen by `--shard`/`--items`, each with its index
/// in the job file, in file order.
pub fn select_indexed(jobs: Vec<Job>, only: &[String], farm: SelectionArgs) -> Result<Vec<(usize, Job)>, Error> {
    crate::job::check_names(&jobs, only)?;
    let selection = farm.selection();
    selection.check(jobs.len()).map_err(|e| Error::usage("--items", e))?;
    let chosen = jobs.into_iter().enumerate();
    Ok(chosen.filter(|(i, j)| (only.is_empty() || only.contains(&j.name)) && selection.contains(*i)).collect())
}

/// How `raytracer render` runs its jobs.
struct Batch {
    threads: Option<usize>,
    fail_fast: bool,
    share_traces: bool,
    selection: SelectionArgs,
    task: TaskOptions,
    log: LogArgs,
}

/// Loads the job file, makes its output folder, and picks the jobs.
fn prepare(args: &JobArgs, selection: SelectionArgs) -> Result<Vec<(usize, Job)>, Error> {
    let options = LoadOptions { out_dir: args.out_dir.clone(), overrides: args.overrides.clone() };
    let file = load::load(&args.jobs, &options)?;
    if let Some(dir) = &file.out_dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    select_indexed(file.jobs, &args.only, selection)
}

/// `raytracer render`: every selected job; a failed job is reported and the rest still
/// render (unless `fail_fast`); the exit code is that of the worst failure. The
/// scheduling is [`batch::run`]'s; this prints the batch's last lines.
fn render_file(args: &JobArgs, batch: Batch) -> ExitCode {
    crate::farm::signals::install();
    if let Some(n) = batch.threads
        && let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build_global()
    {
        eprintln!("warning: --threads {n}: {e}");
    }
    let reporter = Reporter::new(batch.log.quiet, batch.log.json, batch.log.progress_every);
    let jobs = match prepare(args, batch.selection) {
        Ok(jobs) => jobs,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(exit_code(&e));
        }
    };
    let outcome = batch::run(
        &jobs,
        BatchOptions { task: batch.task, fail_fast: batch.fail_fast, share_traces: batch.share_traces },
        &reporter,
    );
    if outcome.failed.is_empty() {
        reporter.note(&format!("{} jobs rendered", outcome.rendered));
        return ExitCode::SUCCESS;
    }
    let names: Vec<&str> = outcome.failed.iter().map(|f| f.name.as_str()).collect();
    eprintln!("{} of {} jobs failed: {}", outcome.failed.len(), jobs.len(), names.join(", "));
    for failure in &outcome.failed {
        eprintln!("  {}: {}", failure.name, failure.message);
    }
    ExitCode::from(outcome.exit_code())
}
