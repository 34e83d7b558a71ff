//! The `imgtool` binary's commands: each turns its raw arguments into library
//! settings, runs, prints, and returns an exit code.

/// `println!` that ignores a closed stdout (`imgtool diff … | head`)
/// instead of panicking; the exit code still tells the result.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

pub mod args;
mod batch;
mod convert;
mod diff;
mod info;

use std::process::ExitCode;

use imgtool::Error;
use imgtool::diff::Verdict;

pub use args::Cli;
use args::Command;

/// Exit codes, ordered so that the worst of several is the largest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Code {
    /// Images match within the thresholds; or a command succeeded.
    Pass = 0,
    /// Over the warning thresholds only.
    Warn = 1,
    /// Over the failure thresholds.
    Fail = 2,
    /// Size, channel set, layer or channel names do not match.
    Mismatch = 3,
    /// An input could not be read or decoded.
    Unreadable = 4,
    /// An output could not be written.
    WriteFailed = 5,
    /// The command line was wrong (clap's own usage errors).
    Usage = 64,
}

impl Code {
    /// The code of a verdict.
    pub fn of_verdict(verdict: Verdict) -> Self {
        match verdict {
            Verdict::Pass => Self::Pass,
            Verdict::Warn => Self::Warn,
            Verdict::Fail => Self::Fail,
        }
    }

    /// The code of a library error.
    pub fn of_error(error: &Error) -> Self {
        if error.is_unreadable_input() {
            Self::Unreadable
        } else if error.is_mismatch() {
            Self::Mismatch
        } else if matches!(error, Error::Write { .. }) {
            Self::WriteFailed
        } else {
            Self::Usage
        }
    }

    /// A short word for tables and JSON.
    pub fn word(self) -> &'static str {
        match self {
            Self::Pass => "pass",
            Self::Warn => "warn",
            Self::Fail => "fail",
            Self::Mismatch => "mismatch",
            Self::Unreadable => "unreadable",
            Self::WriteFailed => "write-failed",
            Self::Usage => "usage",
        }
    }
}

impl From<Code> for ExitCode {
    fn from(code: Code) -> Self {
        ExitCode::from(code as u8)
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<Code> {
    match cli.command {
        Command::Diff(a) if a.ref_dir.is_some() => batch::run(&a),
        Command::Diff(a) => diff::run(&a),
        Command::Info(a) => info::run(&a),
        Command::Convert(a) => convert::run(&a),
    }
}

/// Prints an error the way every command does: `imgtool: message`.
pub fn report_error(error: &dyn std::fmt::Display) {
    eprintln!("imgtool: {error}");
}
