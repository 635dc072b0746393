//! # tessera_sim
//!
//! The simulation: particles as `bevy_ecs` entities, one time step as a chain of
//! public system sets ([`TesseraSet`]), the packed buffers the heavy passes run
//! on, and the [`SimBuilder`] that assembles a [`Sim`] through plugins.
//!
//! ```
//! use tessera_core::{KindRegistry, MICROMETRE, Vector};
//! use tessera_sim::{ParticleSpec, SimBuilder};
//! let kinds = KindRegistry::paper();
//! let c = kinds.id("C").unwrap();
//! let mut builder = SimBuilder::<2>::new().threads(1);
//! for i in 0..4 {
//!     let x = Vector::<2>::new(0.45 * MICROMETRE * i as f64, 0.0);
//!     builder.add_particle(ParticleSpec::new(c, x));
//! }
//! let mut sim = builder.build().unwrap();
//! sim.run_steps(10).unwrap();
//! assert_eq!(sim.clock().step, 10);
//! ```

mod awake;
mod builder;
mod cell_sensing;
mod mass;
mod resources;
mod rules;
mod schedule;
mod sensing;
mod sim;
mod stage_clock;
mod stages;
mod state;
mod step_choice;
mod structure;
mod systems;

pub use builder::{BuildError, ParticleSpec, Plugin, SimBuilder, TimeStep, TimeStepPolicy};
pub use cell_sensing::CellAggregates;
pub use resources::{Clock, Halt, Model, Packed, Settings, WallSet};
pub use rules::{CurrentPhase, RuleBook, RuleRecord, RuleWhen, Seed};
pub use schedule::TesseraSet;
pub use sensing::{Neighbour, Sensing};
pub use sim::{ForceBreakdown, ParticleSnapshot, Sim, SimError, WallContact};
pub use stage_clock::StageTimes;
pub use stages::scene_extent;
pub use state::{RestoreError, SavedParticle, SimState};
pub use structure::{Edit, Edits, NextParticleId};
