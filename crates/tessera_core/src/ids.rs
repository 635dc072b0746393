//! Stable identifiers.
//!
//! `bevy_ecs` recycles `Entity` indices after a despawn, so outputs, random streams
//! and deterministic orderings use these ids instead.

use serde::{Deserialize, Serialize};

/// Index of a particle kind in the [`KindRegistry`](crate::KindRegistry).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct KindId(pub u16);

impl KindId {
    /// The index as `usize`, for table lookups.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Stable, never-recycled identity of a particle; orders every deterministic pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ParticleId(pub u64);

/// Identity of a biological cell (a set of particles that knows it is a cell).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct CellId(pub u64);

impl CellId {
    /// The packed encoding of "belongs to no cell".
    pub const NONE_PACKED: u64 = u64::MAX;
}
