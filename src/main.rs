//! The `raytracer` binary: parse arguments, run, map the outcome to an exit code.

use std::process::ExitCode;

/// mimalloc rather than the system allocator: see its entry in `Cargo.toml`.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    match raytracer::cli::parse(std::env::args_os().collect()) {
        Ok(invocation) => raytracer::app::run(invocation),
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            ExitCode::from(code)
        }
    }
}
