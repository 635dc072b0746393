//! What a rule senses: a read-only view of each particle's neighbourhood.
//!
//! [`Sensing`] is a system parameter over the engine's packed buffers and its
//! neighbour list, so a rule asks "who is near particle p" without a search of
//! its own. It sees the pairs the neighbour list holds: kinds that interact
//! (Table 1, or the scene's matrix), within their interaction range plus the
//! skin. Its state is that of the end of the previous step, the same state the
//! components hold when rules run. A rule that asked for cell sensing
//! ([`crate::SimBuilder::sense_cells`]) also sees each cell's aggregates
//! (membrane strain, area or volume, centroid, basement contact...) and the
//! cells it touches.

use bevy_ecs::system::{Res, SystemParam};
use tessera_core::{CellId, KindId, PackSlot, ParticleId, Real, Vector};

use tessera_cells::CellMeasure;

use crate::{
    cell_sensing::CellAggregates,
    resources::{Neighbourhood, Packed},
};

/// One neighbour of a particle, as a rule sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour<const D: usize> {
    /// Its id.
    pub id: ParticleId,
    /// Its kind.
    pub kind: KindId,
    /// Its cell, if any.
    pub cell: Option<CellId>,
    /// From the particle to the neighbour, m.
    pub offset: Vector<D>,
    /// Centre distance, m.
    pub distance: Real,
    /// Surface gap, m (negative when they overlap).
    pub gap: Real,
    /// The neighbour's net contact force at the last step, N (0 unless the
    /// simulation tracks contact forces).
    pub contact_force: Real,
}

/// The neighbourhoods of the particles, read-only.
///
/// ```
/// use tessera_core::{KindRegistry, PackSlot, Particle, Vector};
/// use tessera_sim::{ParticleSpec, Sensing, SimBuilder, TesseraSet};
/// use bevy_ecs::system::Query;
/// fn report(sensing: Sensing<2>, particles: Query<(&Particle, &PackSlot)>) {
///     for (p, slot) in &particles {
///         for n in sensing.neighbours(*slot, 0.5e-6) {
///             assert_ne!(n.id, p.0);
///         }
///     }
/// }
/// let c = KindRegistry::paper().id("C").unwrap();
/// let mut b = SimBuilder::<2>::new().threads(1);
/// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
/// b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.6e-6, 0.0)));
/// b.add_systems(TesseraSet::Rules, report);
/// b.build().unwrap().run_steps(3).unwrap();
/// ```
#[derive(SystemParam)]
pub struct Sensing<'w, const D: usize> {
    packed: Res<'w, Packed<D>>,
    hood: Res<'w, Neighbourhood<D>>,
    cells: Option<Res<'w, CellAggregates<D>>>,
}

impl<const D: usize> Sensing<'_, D> {
    /// The listed neighbours of the particle in `slot` whose surface gap is at
    /// most `max_gap` (m), in the list's order. Empty for a slot not packed yet
    /// (a particle spawned this step).
    pub fn neighbours(&self, slot: PackSlot, max_gap: Real) -> Vec<Neighbour<D>> {
        let i = slot.0 as usize;
        let p = &self.packed;
        if slot == PackSlot::UNASSIGNED || i >= p.len() || i >= self.hood.list.len() {
            return Vec::new();
        }
        self.hood
            .list
            .full()
            .neighbours(i)
            .iter()
            .filter_map(|&j| {
                let j = j as usize;
                let offset = p.boundary.separation(p.position[j] - p.position[i]);
                let distance = offset.norm();
                let gap = distance - p.radius[i] - p.radius[j];
                (gap <= max_gap).then(|| Neighbour {
                    id: ParticleId(p.id[j]),
                    kind: KindId(p.kind[j]),
                    cell: (p.cell[j] != CellId::NONE_PACKED).then_some(CellId(p.cell[j])),
                    offset,
                    distance,
                    gap,
                    contact_force: p.sums.get(j).map_or(0.0, |s| s.contact),
                })
            })
            .collect()
    }

    /// The aggregates of `cell` (None when no rule asked for cell sensing, or
    /// the cell has no particles).
    pub fn cell(&self, cell: CellId) -> Option<&CellMeasure<D>> {
        self.cells.as_ref().and_then(|c| c.cell(cell))
    }

    /// The cells whose particles come within `max_gap` (m) of `cell`'s, in id
    /// order (empty without cell sensing).
    pub fn touching(&self, cell: CellId, max_gap: Real) -> Vec<CellId> {
        self.cells.as_ref().map(|c| c.touching(cell, max_gap)).unwrap_or_default()
    }
}
