//! The `spaceframe` command line.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match spaceframe::cli::run(&args, &mut std::io::stdout()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("spaceframe: {e}");
            // A finished run with warnings under --strict is 1; an error is 2.
            ExitCode::from(if matches!(e, spaceframe::cli::CliError::Strict(_)) { 1 } else { 2 })
        }
    }
}
