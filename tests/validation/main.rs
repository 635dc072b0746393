//! Validation of the engine core against exact theory and the paper's equations:
//! the cases 1-9 of the validation table in `docs/validation.md`, determinism
//! across thread counts, exact checkpoint and restore, and the wall reaction balance.

mod common;

mod checkpoint;
mod conservation;
mod critical_step;
mod damping;
mod determinism;
mod drag;
mod equilibrium;
mod extremes;
mod hertz_collision;
mod long_run;
mod neighbours;
mod oscillator;
mod pair_law;
mod periodic;
mod sensing;
mod structure;
mod walls;
