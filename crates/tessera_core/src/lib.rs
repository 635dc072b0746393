//! # tessera_core
//!
//! The vocabulary every other Tessera crate speaks: the scalar and vector types
//! ([`Real`], [`Vector`]), stable identifiers, the data-driven registry of particle
//! kinds (with the paper's Table 2 values), the ECS components a particle carries,
//! the typed errors, and counter-based random streams.
//!
//! Nothing here computes physics; it only names things, so that the spatial,
//! mechanics and integration crates can share them without depending on each other.

pub mod boundary;
pub mod components;
pub mod error;
pub mod ids;
pub mod kinds;
pub mod math;
pub mod rng;

pub use boundary::Boundary;
pub use components::*;
pub use error::{InstabilityError, InstabilityQuantity, ParameterError};
pub use ids::{CellId, KindId, ParticleId};
pub use kinds::{KindParams, KindRegistry};
pub use math::{MICROMETRE, PARALLEL_CHUNK, Real, Vector};
