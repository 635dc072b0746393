//! # tessera_spatial
//!
//! Neighbour search on plain slices, with no ECS inside: a binned cell list built
//! by counting sort ([`CellGrid`]), a Verlet list with a skin ([`VerletList`]), the
//! exact rebuild criterion ([`SkinTracker`]) and an O(N^2) reference
//! ([`brute_force_neighbours`]) the tests compare against.
//!
//! Lists are *full* (each particle stores all its neighbours) so that forces can be
//! gathered per particle in parallel with a fixed summation order: results are
//! bit-identical on any thread count.

mod grid;
mod skin;
mod verlet;

pub use grid::CellGrid;
pub use skin::SkinTracker;
pub use verlet::{VerletList, brute_force_neighbours};

/// Particles per parallel work chunk (see [`tessera_core::PARALLEL_CHUNK`]).
pub const CHUNK: usize = tessera_core::PARALLEL_CHUNK;
