//! What a render farm needs from `raytracer` (issue 14): we write no scheduler, we
//! make each process the well-behaved task Slurm, Open Job Description and
//! Kubernetes expect.
//!
//! - [`selection`]: which jobs a task renders (`--shard I/N`, `--items A-B`);
//! - [`batch`]: how a task renders them: in order, one job's files completed while the
//!   next renders, a failed job reported without stopping the rest;
//! - [`plan`]: the expanded jobs with their cost, for submitters (`raytracer plan`);
//! - [`fingerprint`]: what a file was made from, so reruns can skip finished work
//!   ([`record`], `--skip-existing`) and merges can refuse mismatched tiles;
//! - [`tile`]: one strip of one image (`--tile I/N`) and its file;
//! - [`signals`]: SIGTERM and SIGINT stop the process cleanly (exit 143 and 130).
//!
//! The farm contract's exit codes ([`exit`]): 0 done, 1 retry may help (an output
//! could not be written), 2 permanent (bad input or usage), 130/143 stopped by a signal.

pub mod batch;
pub mod exit;
pub mod fingerprint;
pub mod merge;
pub mod plan;
pub mod record;
pub mod report;
pub mod selection;
pub mod shared;
pub mod signals;
pub mod task;
pub mod tile;
