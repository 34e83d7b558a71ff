//! `raytracer tradeoff`: the speed/accuracy trade measured and plotted (see issue 6).

use crate::error::{Error, Result};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `raytracer tradeoff`.
#[derive(Debug, Args)]
pub struct TradeoffArgs {
    /// The job file.
    pub jobs: PathBuf,
}

/// Runs the trade-off study.
pub fn run(_args: TradeoffArgs) -> Result<()> {
    Err(Error::Settings("tradeoff is not implemented yet".into()))
}
