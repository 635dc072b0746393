//! # Tessera
//!
//! Discrete-particle simulation of biological tissue mechanics after Gardiner et
//! al. (PLoS Comput Biol 2015): cells built from membrane, cytoplasm, nuclear
//! membrane and nucleoplasm particles that push and pull through short-range pair
//! laws, feel drag and move by explicit time stepping, in 2D and 3D from one code.
//!
//! This facade re-exports the engine's crates; most users need only [`prelude`].
//!
//! ```
//! use tessera::prelude::*;
//! let kinds = KindRegistry::paper();
//! let c = kinds.id("C").unwrap();
//! let mut builder = SimBuilder::<3>::new().threads(1);
//! builder.add_particle(ParticleSpec::new(c, Vector::<3>::zeros()));
//! builder.add_particle(ParticleSpec::new(c, Vector::<3>::new(0.45 * MICROMETRE, 0.0, 0.0)));
//! let mut sim = builder.build().unwrap();
//! sim.run_steps(100).unwrap();
//! let x = sim.positions();
//! assert!((x[1] - x[0]).norm() < 0.5 * MICROMETRE); // F^a pulls the pair into contact
//! ```

/// The ECS the engine runs on, for rules written as systems (same version as the engine's).
pub use bevy_ecs as ecs;
pub use tessera_cells as cells;
pub use tessera_core as core;
pub use tessera_integrate as integrate;
pub use tessera_mechanics as mechanics;
pub use tessera_scene as scene;
pub use tessera_sim as sim;
pub use tessera_spatial as spatial;

/// The names most programs need.
pub mod prelude {
    pub use tessera_core::{
        Boundary, CellId, CellMember, ContactForce, ExternalForce, Force, InstabilityError, InstabilityQuantity, Kind,
        KindId, KindParams, KindRegistry, MICROMETRE, PackSlot, ParameterError, Particle, ParticleId, Position, Radius,
        Real, Vector, Velocity,
    };
    pub use tessera_integrate::{Guard, Integrator};
    pub use tessera_mechanics::{
        AttractionUnits, InteractionSpec, PairLaw, PairSpec, PaperLaw, PaperOverride, RelationSelector, Wall,
        WallReaction,
    };
    pub use tessera_sim::{
        BuildError, ParticleSpec, Plugin, Sim, SimBuilder, SimError, TesseraSet, TimeStep, TimeStepPolicy,
    };
}
