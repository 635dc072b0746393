//! # tessera_spatial
//!
//! Neighbour search on plain slices, with no ECS inside: a binned cell list built
//! by counting sort ([`CellGrid`]), a Verlet list with a skin ([`VerletList`]), the
//! exact rebuild criterion ([`SkinTracker`]) and an O(N^2) reference
//! ([`brute_force_neighbours`]) the tests compare against.
//!
//! Lists are *half* (each pair stored once), and [`for_each_pair`] runs a pass
//! over every pair that adds to both of its particles in parallel, with a
//! summation order fixed by the list alone: results are bit-identical on any
//! thread count.

mod grid;
mod pair_pass;
mod skin;
mod verlet;

pub use grid::CellGrid;
pub use pair_pass::{Absorb, LANES, Window, for_each_pair};
pub use skin::SkinTracker;
pub use verlet::{FullNeighbours, VerletList, brute_force_neighbours};

/// Particles per parallel work chunk (see [`tessera_core::PARALLEL_CHUNK`]).
pub const CHUNK: usize = tessera_core::PARALLEL_CHUNK;
