//! Per-cell aggregates for rules: each cell's measurements and the cells it touches.
//!
//! Measuring the cells is a pass over every particle, so it is done only when
//! a rule asks for it ([`SimBuilder::sense_cells`]) and only at the steps at
//! which such a rule runs. The measurements are those of
//! [`tessera_cells::measure`] (particle counts, centroid, area or volume,
//! aspect ratio, height, basement-membrane contact, seepage, membrane spacing
//! and strain), taken of the state at the end of the previous step, with the
//! paper's anatomy (M around C, NM around N) and the walls and particles of
//! kind `BM` as basement membranes. Two cells touch when particles of both are
//! listed neighbours; [`CellAggregates::touching`] gives each touching cell
//! with the smallest surface gap between them.

use std::collections::BTreeMap;

use bevy_ecs::{
    resource::Resource,
    schedule::{IntoScheduleConfigs, SystemSet},
    system::{Res, ResMut},
};
use tessera_cells::{CellMeasure, ParticleView};
use tessera_core::{CellId, KindId, Real};
use tessera_mechanics::PairLaw;

use crate::{
    RuleWhen, TesseraSet,
    builder::SimBuilder,
    resources::{Clock, Model, Neighbourhood, Packed, WallSet},
    rules::CurrentPhase,
    systems::SyncForRules,
};

/// The measurements of every cell, as of the last step a cell-sensing rule ran.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct CellAggregates<const D: usize> {
    /// The step whose end state was measured (None before the first measurement).
    pub step: Option<u64>,
    /// Each cell's measurements, by cell id.
    pub cells: BTreeMap<u64, CellMeasure<D>>,
    /// For each cell, the cells it touches with the smallest surface gap
    /// between their particles (m; negative when they overlap), by cell id.
    pub contacts: BTreeMap<u64, BTreeMap<u64, Real>>,
}

impl<const D: usize> CellAggregates<D> {
    /// The measurements of `cell`.
    pub fn cell(&self, cell: CellId) -> Option<&CellMeasure<D>> {
        self.cells.get(&cell.0)
    }

    /// The cells whose particles come within `max_gap` (m) of `cell`'s, in id order.
    pub fn touching(&self, cell: CellId, max_gap: Real) -> Vec<CellId> {
        self.contacts
            .get(&cell.0)
            .map(|others| others.iter().filter(|(_, gap)| **gap <= max_gap).map(|(c, _)| CellId(*c)).collect())
            .unwrap_or_default()
    }
}

/// When the cells are measured: at the steps where any cell-sensing rule runs.
#[derive(Resource, Clone, Debug, Default)]
pub(crate) struct CellSensingWhen(pub Vec<RuleWhen>);

/// Where the measurement runs: first in the step, before the Rules stage (so
/// every system in Rules, a rule's or a user's, sees the new measurements).
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct MeasureCells;

impl<const D: usize, L: PairLaw> SimBuilder<D, L> {
    /// Asks for [`CellAggregates`] at the steps `when` says (a rule calls this
    /// with its own [`RuleWhen`]). The first call adds the measuring system;
    /// later calls widen the steps it runs at.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{CellAggregates, ParticleSpec, RuleWhen, SimBuilder};
    /// let kinds = KindRegistry::paper();
    /// let c = kinds.id("C").unwrap();
    /// let mut b = SimBuilder::<2>::new().threads(1);
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()).in_cell(tessera_core::CellId(4)));
    /// b.sense_cells(&RuleWhen::default());
    /// let mut sim = b.build().unwrap();
    /// sim.run_steps(2).unwrap();
    /// let cells = sim.world().resource::<CellAggregates<2>>();
    /// assert_eq!(cells.cells[&4].count.values().sum::<usize>(), 1);
    /// ```
    pub fn sense_cells(&mut self, when: &RuleWhen) -> &mut Self {
        let first = self.cell_sensing.is_empty();
        self.cell_sensing.push(when.clone());
        if first {
            self.configure_schedule(|schedule| {
                schedule.configure_sets(MeasureCells.after(SyncForRules).before(TesseraSet::Rules));
                schedule.add_systems(
                    measure_cells::<L, D>
                        .run_if(|w: Res<CellSensingWhen>, clock: Res<Clock>, phase: Res<CurrentPhase>| {
                            w.0.iter().any(|w| w.runs(clock.step, &phase.0))
                        })
                        .in_set(MeasureCells),
                );
            });
        }
        self
    }
}

/// Measures every cell of the packed state and finds which cells touch.
fn measure_cells<L: PairLaw, const D: usize>(
    model: Res<Model<L>>,
    packed: Res<Packed<D>>,
    hood: Res<Neighbourhood<D>>,
    walls: Res<WallSet<D>>,
    clock: Res<Clock>,
    mut out: ResMut<CellAggregates<D>>,
) {
    let kind: Vec<KindId> = packed.kind.iter().map(|&k| KindId(k)).collect();
    let cell: Vec<Option<u64>> = packed.cell.iter().map(|&c| (c != CellId::NONE_PACKED).then_some(c)).collect();
    let view = ParticleView { position: &packed.position, radius: &packed.radius, kind: &kind, cell: &cell };
    let walls = walls.walls.iter().map(|w| (w.kind, w.position_at(clock.time), w.normal));
    out.cells = tessera_cells::measure_paper(&view, &model.kinds, walls).into_iter().map(|m| (m.cell, m)).collect();
    let mut contacts: BTreeMap<u64, BTreeMap<u64, Real>> = BTreeMap::new();
    for i in 0..hood.list.len().min(cell.len()) {
        let Some(a) = cell[i] else { continue };
        for &j in hood.list.forward(i) {
            let j = j as usize;
            let Some(b) = cell[j] else { continue };
            if a == b {
                continue;
            }
            let d = packed.boundary.separation(packed.position[j] - packed.position[i]);
            let gap = d.norm() - packed.radius[i] - packed.radius[j];
            for (x, y) in [(a, b), (b, a)] {
                let entry = contacts.entry(x).or_default().entry(y).or_insert(Real::INFINITY);
                *entry = entry.min(gap);
            }
        }
    }
    out.contacts = contacts;
    out.step = Some(clock.step);
}
