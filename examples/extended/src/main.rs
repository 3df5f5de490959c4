//! `strahl-extended`: the `strahl` command line that also reads the torus, the marble map
//! and the toon shader of `strahl-extension` from scene files.

fn main() -> std::process::ExitCode {
    strahl_extended::main()
}
