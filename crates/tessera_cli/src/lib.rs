//! # tessera_cli
//!
//! The `tessera` command as a library: [`run`] (a scene through its protocol
//! into a run directory), [`sweep`] (a parameter grid of runs, here or as a
//! Slurm job array), [`check`] (validate and estimate), [`render`] (a frame
//! to PNG), [`bench()`] (a peer workload, timed) and the exit code of every
//! failure ([`CliError`]).

mod bench;
mod check;
mod error;
mod memory;
mod observe;
mod registry;
mod render;
mod run;
mod scene_io;
mod shell;
mod sweep;

pub use bench::{BenchOptions, BenchReport, bench};
pub use check::check;
pub use error::CliError;
pub use registry::rules;
pub use render::render;
pub use run::{RunOptions, RunReport, run};
pub use sweep::{SweepMode, SweepOptions, SweepReport, sweep};
