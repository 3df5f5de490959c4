//! The `strahl` binary: arguments to the library, errors to stderr, a non-zero exit status.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = strahl_host::cli::Cli::parse();
    strahl_host::output::remove_temporaries_on_signal();
    match strahl_host::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
