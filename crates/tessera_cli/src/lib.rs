//! # tessera_cli
//!
//! The `tessera` command as a library. [`Tessera`] is the command with what
//! a program adds to it (its own rules, kinds and pairs) and every verb:
//! [`Tessera::run`] (a scene through its protocol into a run directory),
//! [`Tessera::sweep`] (a parameter grid of runs, here or as a Slurm job
//! array), [`Tessera::check`] (validate and estimate), [`Tessera::schema`],
//! and [`Tessera::main`], the whole command line. [`run`], [`check`] and
//! [`sweep`] are the standard command's; [`render`] draws a frame as PNG,
//! [`bench()`] times a peer workload, and [`CliError`] gives every failure
//! its exit code.

mod bench;
mod check;
mod command;
mod error;
mod memory;
mod observe;
mod registry;
mod render;
mod run;
mod scene_io;
mod shell;
mod sweep;
mod traps;

pub use bench::{BenchOptions, BenchReport, bench};
pub use command::Tessera;
pub use error::CliError;
pub use render::render;
pub use run::{Progress, RunOptions, RunReport};
pub use sweep::{SweepMode, SweepOptions, SweepReport};
pub use tessera_scene::{Extensions, Rule, RuleSite};

/// Runs a scene with the standard command, as `tessera run` does
/// (`Tessera::new().run`).
pub fn run(options: &RunOptions, interrupt: &std::sync::atomic::AtomicBool) -> Result<RunReport, CliError> {
    Tessera::new().run(options, interrupt)
}

/// Checks a scene with the standard command, as `tessera check` does.
pub fn check(scene: &std::path::Path, sets: &[String], seed: Option<u64>) -> Result<String, CliError> {
    Tessera::new().check(scene, sets, seed)
}

/// Runs, plans or collects a sweep with the standard command, as `tessera sweep` does.
pub fn sweep(options: &SweepOptions, interrupt: &std::sync::atomic::AtomicBool) -> Result<SweepReport, CliError> {
    Tessera::new().sweep(options, interrupt)
}
