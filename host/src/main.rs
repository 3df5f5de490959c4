//! The `strahl` binary: the host's own scene loaders and kinds.

fn main() -> std::process::ExitCode {
    strahl_host::cli::main()
}
