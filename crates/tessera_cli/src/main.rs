//! The `tessera` command.
//!
//! Exit codes: 0 done, 2 bad input, 3 simulation unstable, 1 anything else
//! (including an interrupted run, which leaves a checkpoint to resume from).

fn main() -> std::process::ExitCode {
    tessera_cli::Tessera::new().main()
}
