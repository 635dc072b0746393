//! ECS components carried by every particle entity.
//!
//! A particle is an entity with a [`Particle`] id, a [`Kind`], mechanics
//! ([`Position`], [`Velocity`], [`Radius`], [`Force`]) and optional agent state
//! ([`CellMember`], [`ExternalForce`], or any component a rule adds). The
//! components are the source of truth between steps; the engine packs them into
//! dense buffers for the heavy passes and writes the results back.

use bevy_ecs::component::Component;

use crate::{CellId, KindId, ParticleId, Real, Vector};

/// The stable identity of a particle. Spawning it also gives the entity the
/// engine's [`PackSlot`].
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
#[require(PackSlot)]
pub struct Particle(pub ParticleId);

/// The particle's kind (membrane, cytoplasm, ...), an index into the kind registry.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Kind(pub KindId);

/// Position of the particle centre, m.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Position<const D: usize>(pub Vector<D>);

/// Velocity, m/s. For the Verlet integrators this is the velocity over the last
/// step, `(x_n - x_{n-1}) / dt`: the "one step behind" velocity of the paper.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Velocity<const D: usize>(pub Vector<D>);

/// Particle radius R_I, m. Per particle, since cells seed radii with a variance
/// and growth rules change them.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Radius(pub Real);

/// Total force on the particle at the last step (pairs, walls, drag, external), N.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Force<const D: usize>(pub Vector<D>);

/// Sum of the magnitudes of the contact (overlapping, Hertz-branch) pair forces on the
/// particle at the last step, N: the "net contact force" the paper colours its cells by.
/// Computed only when the simulation is asked to track it.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct ContactForce(pub Real);

/// The cell a particle belongs to; pair parameters distinguish same-cell pairs
/// from pairs across two cells.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellMember(pub CellId);

/// A force applied to the particle from outside the pair interactions (F_I^E of eq 10), N.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct ExternalForce<const D: usize>(pub Vector<D>);

/// The particle's slot in the engine's packed buffers. Managed by the engine:
/// users never set it.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct PackSlot(pub u32);

impl PackSlot {
    /// The slot of a particle not yet packed.
    pub const UNASSIGNED: Self = Self(u32::MAX);
}

impl Default for PackSlot {
    fn default() -> Self {
        Self::UNASSIGNED
    }
}
