//! `raytracer bench`: ray-throughput benchmarks over OBJ meshes (see issue 7).

use crate::error::{Error, Result};
use clap::Subcommand;

/// The benchmark subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Placeholder until the ray benchmarks land.
    Rays,
}

/// Runs a benchmark subcommand.
pub fn run(_command: BenchCommand) -> Result<()> {
    Err(Error::Settings("bench is not implemented yet".into()))
}
