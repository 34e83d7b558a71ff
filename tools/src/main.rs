//! `imgtool`: parse the command line, run the command, exit with its code.
#![forbid(unsafe_code)]

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let parsed = match cli::Cli::try_parse() {
        Ok(parsed) => parsed,
        Err(e) => {
            // Help and version are successes; usage errors get their own
            // code so they cannot pass for a failed comparison (2).
            let _ = e.print();
            return if e.use_stderr() { cli::Code::Usage.into() } else { ExitCode::SUCCESS };
        }
    };
    match cli::run(parsed) {
        Ok(code) => code.into(),
        Err(e) => {
            cli::report_error(&format!("{e:#}"));
            cli::Code::Usage.into()
        }
    }
}
