//! `curvenet`: bake, inspect and author curvenet rigs in USD.
//!
//! The command line as a library, so the Python package's `curvenet` console script runs the
//! very same command in-process (`curvenet._native.cli_main`); `src/main.rs` only calls [`run`].

mod commands;

use clap::Parser;
use std::ffi::OsString;
use std::io::Write;
use std::process::ExitCode;

/// Runs the command line `args` (the program name first, as `std::env::args_os` gives it) and
/// returns the process exit code: 0 success, 1 bad input or a failed operation, 2 a bad command
/// line, 101 an internal error.
pub fn run(args: impl IntoIterator<Item = OsString>) -> i32 {
    // A panic is a bug, but a pipeline still deserves one line and a failing exit code, not a
    // backtrace; RUST_BACKTRACE=1 keeps the full report for whoever debugs it.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!("curvenet: internal error (please report): {msg}{at}");
    }));
    // `try_parse_from`, not `parse`: clap's own exit would end a host process (Python) without
    // its cleanup; `e.exit()` is replaced by printing and returning the same code.
    let cli = match commands::Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            let _ = std::io::stdout().flush();
            return e.exit_code();
        }
    };
    let code = match std::panic::catch_unwind(|| commands::run(cli)) {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => {
            eprintln!("curvenet: error: {e:#}");
            ExitCode::from(1)
        }
        Err(_) => ExitCode::from(101),
    };
    // A host process does not flush Rust's stdout at exit, as a Rust `main` does.
    let _ = std::io::stdout().flush();
    // ExitCode has no accessor; every code the commands return is a u8, and this finds it.
    (0..=u8::MAX)
        .find(|&c| ExitCode::from(c) == code)
        .map_or(1, i32::from)
}
