//! The farm's subcommands: `plan`, `merge`, `completions` and `man`.

use super::{EXIT_RENDER, emit, exit_code, outln, prepare};
use crate::cli::{Cli, JobArgs, LogArgs, SelectionArgs};
use crate::error::Error;
use crate::farm::merge::{self, MergeReport};
use crate::farm::plan::plan as plan_jobs;
use crate::farm::report::{Reporter, Status, Summary};
use crate::job::Job;
use std::process::ExitCode;
use std::time::Instant;

/// `raytracer plan`: the selected jobs with their index, outputs and cost, as a table
/// or one JSON object per line.
pub fn plan(args: &JobArgs, selection: SelectionArgs, json: bool) -> Result<(), Error> {
    let jobs = prepare(args, selection)?;
    let refs: Vec<(usize, &Job)> = jobs.iter().map(|(i, j)| (*i, j)).collect();
    let entries = plan_jobs(&refs)?;
    let mut out = String::new();
    for e in &entries {
        if json {
            // Serialising plain data cannot fail.
            outln!(out, "{}", serde_json::to_string(e).unwrap_or_default());
        } else {
            let outputs: Vec<String> = e.outputs.iter().map(|p| p.display().to_string()).collect();
            outln!(
                out,
                "{:>4} {:<20} {}x{} ×{:<3} {:>12} rays {:>6.2} %  {}{}",
                e.index,
                e.name,
                e.size[0],
                e.size[1],
                e.samples,
                e.estimated_rays,
                e.relative_cost * 100.0,
                outputs.join(", "),
                e.traced_by.map_or(String::new(), |i| format!("  (from job {i}'s trace)"))
            );
        }
    }
    emit(&out);
    Ok(())
}

/// `raytracer merge`: every selected job's tiles into its outputs.
pub fn merge(args: &JobArgs, tiles: Option<u32>, remove_tiles: bool, log: LogArgs) -> ExitCode {
    crate::farm::signals::install();
    let reporter = Reporter::new(log.quiet, log.json, log.progress_every);
    let jobs = match prepare(args, SelectionArgs::default()) {
        Ok(jobs) => jobs,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(exit_code(&e));
        }
    };
    let mut worst = 0;
    for (index, job) in &jobs {
        let start = Instant::now();
        let result = merge::merge(job, tiles).and_then(|report| {
            if remove_tiles {
                merge::remove_tiles(&report.tiles)?;
            }
            Ok(report)
        });
        let summary = merge_summary(*index, job, start, &result);
        match &result {
            Ok(report) => reporter.note(&format!("{}: merged {} tiles", job.name, report.tiles.len())),
            Err(e) => {
                reporter.warn(&format!("error: job '{}': {e}", job.name));
                worst = worst.max(exit_code(e));
            }
        }
        reporter.summary(&summary);
    }
    if worst == 0 { ExitCode::SUCCESS } else { ExitCode::from(worst.max(EXIT_RENDER)) }
}

fn merge_summary(index: usize, job: &Job, start: Instant, result: &Result<MergeReport, Error>) -> Summary {
    let ending = match result {
        Ok(r) => Ok((Status::Done, r.outputs.clone(), r.rays)),
        Err(e) => Err((e.to_string(), exit_code(e))),
    };
    Summary::of_job(index, &job.name, None, start.elapsed().as_secs_f64(), ending)
}

/// `raytracer completions SHELL`: the completion script, from the clap definitions.
pub fn completions(shell: clap_complete::Shell) -> Result<(), Error> {
    let mut command = <Cli as clap::CommandFactory>::command();
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut command, "raytracer", &mut script);
    emit(&String::from_utf8_lossy(&script));
    Ok(())
}

/// `raytracer man [SUBCOMMAND]`: the manual page (roff) of the program or of one
/// subcommand (`raytracer-render`), from the clap definitions.
pub fn man(subcommand: Option<&str>) -> Result<(), Error> {
    let command = <Cli as clap::CommandFactory>::command();
    let man = match subcommand {
        None => clap_mangen::Man::new(command),
        Some(name) => {
            let Some(sub) = command.find_subcommand(name) else {
                let names: Vec<&str> = command.get_subcommands().map(|c| c.get_name()).collect();
                return Err(Error::usage("man", format!("no subcommand '{name}'; they are {}", names.join(", "))));
            };
            clap_mangen::Man::new(sub.clone()).title(format!("raytracer-{name}"))
        }
    };
    let mut page = Vec::new();
    man.render(&mut page).map_err(|e| Error::io(std::path::Path::new("<stdout>"), e))?;
    emit(&String::from_utf8_lossy(&page));
    Ok(())
}
