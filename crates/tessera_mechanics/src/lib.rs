//! # tessera_mechanics
//!
//! The physics of one step, on packed slices: pair laws ([`PairLaw`], the paper's
//! [`PaperLaw`] of eqs 1-7 with its [`AttractionUnits`] readings), the interaction
//! table of Table 1 with per-pair overrides and a same-cell / other-cell distinction
//! ([`InteractionTable`]), the force kernel that gathers pair forces and the drag
//! of eqs 8 and 11 per particle ([`kernel`]), walls and plates as spheres of
//! infinite radius ([`Wall`]), and the critical time step ([`timestep`]).

pub mod anchoring;
pub mod kernel;
pub mod law;
pub mod table;
pub mod timestep;
pub mod wall;

pub use kernel::{ForceModel, PackedParticles, PairForce, PairSum, PairSums};
pub use law::{
    AttractionRange, AttractionScope, AttractionUnits, PairLaw, Pairing, PaperCoefficients, PaperLaw, PaperOverride,
};
pub use table::{InteractionSpec, InteractionTable, PairSpec, Relation, RelationSelector};
pub use timestep::{CriticalSource, CriticalStep, Dynamics};
pub use wall::{Wall, WallReaction};
