//! # cell_signal: a signal carried between touching cells
//!
//! Each cell carries a signal level in [0, 1] (its agent state,
//! [`CellSignals`]). The cells listed in `sources` hold level 1 throughout. At
//! each run of the rule, every cell takes the largest level its touching cells
//! offer (cells whose particles come within `contact_gap` of its own, from the
//! per-cell aggregates), times `transmission`; a cell keeps the largest level it
//! has reached. Levels are updated from the previous run's levels, so a signal
//! advances one cell per run, whatever order cells are visited in.
//!
//! - Deterministic variant (`probability` 1): every touching cell passes the
//!   signal, which decays by `transmission` per hop.
//! - Stochastic variant (`probability` below 1): each touching pair passes it
//!   with that probability at each run, the draw coming from the receiving
//!   cell's stream (scene seed, cell id, step, this rule's purpose) for each
//!   offering cell in id order, so the outcome does not depend on thread count.
//!
//! The decision: once a cell's level reaches `threshold`, its particles of kind
//! `from` switch to kind `to` (each once).
//!
//! ```json
//! {"rule": "cell_signal", "params": {"sources": [1], "from": "C", "to": "N", "threshold": 0.2}, "every": 100}
//! ```

use std::collections::{BTreeMap, BTreeSet};

use bevy_ecs::{
    resource::Resource,
    system::{Query, Res, ResMut},
};
use rand::RngExt;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tessera::core::rng;
use tessera::prelude::*;
use tessera::scene::{Rule, RuleSite, SceneError};
use tessera::sim::{Clock, Edits, Seed, Sensing};

/// The name scenes use.
pub const NAME: &str = "cell_signal";

/// Random-stream purpose of the stochastic relay.
const RELAY: u64 = 0x7369_676e_616c_0001;

/// Parameters, as a scene writes them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The cells that emit the signal (level 1 throughout).
    pub sources: Vec<u64>,
    /// The share of the level a cell passes to a touching cell, in (0, 1].
    #[serde(default = "one")]
    pub transmission: Real,
    /// Probability that a touching pair passes the signal at each run, in (0, 1].
    #[serde(default = "one")]
    pub probability: Real,
    /// Cells touch when their particles' surfaces come within this gap, m.
    #[serde(default)]
    pub contact_gap: Real,
    /// The level at which a cell decides, in (0, 1].
    pub threshold: Real,
    /// The kind whose particles switch when the cell decides.
    pub from: String,
    /// The kind they switch to.
    pub to: String,
}

fn one() -> Real {
    1.0
}

/// The rule's parameters, resolved against the scene's kinds.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct CellSignal {
    /// Emitting cells.
    pub sources: BTreeSet<u64>,
    /// Share passed per hop.
    pub transmission: Real,
    /// Probability per pair and run.
    pub probability: Real,
    /// Contact gap, m.
    pub contact_gap: Real,
    /// Decision level.
    pub threshold: Real,
    /// The kind that switches.
    pub from: KindId,
    /// The kind it becomes.
    pub to: KindId,
}

/// Each cell's signal level (cells not listed: 0), the cells' agent state
/// (saved in checkpoints).
#[derive(Resource, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CellSignals(pub BTreeMap<u64, Real>);

impl CellSignal {
    /// Checks `params` against `kinds`; errors name fields below `path`.
    pub fn new(params: &Params, path: &str, kinds: &KindRegistry) -> Result<Self, SceneError> {
        let share = |field: &str, v: Real| {
            if v > 0.0 && v <= 1.0 {
                Ok(v)
            } else {
                Err(SceneError::new(format!("{path}.{field}"), v, "must lie in (0, 1]"))
            }
        };
        let kind = |field: &str, name: &str| tessera::scene::kind_named(kinds, &format!("{path}.{field}"), name);
        if params.sources.is_empty() {
            return Err(SceneError::new(format!("{path}.sources"), "[]", "must name at least one cell"));
        }
        if !(params.contact_gap.is_finite() && params.contact_gap >= 0.0) {
            return Err(SceneError::new(format!("{path}.contact_gap"), params.contact_gap, "must be finite and >= 0"));
        }
        Ok(Self {
            sources: params.sources.iter().copied().collect(),
            transmission: share("transmission", params.transmission)?,
            probability: share("probability", params.probability)?,
            contact_gap: params.contact_gap,
            threshold: share("threshold", params.threshold)?,
            from: kind("from", &params.from)?,
            to: kind("to", &params.to)?,
        })
    }
}

/// The rule's system: relay the signal one hop, then switch the cells that decided.
pub fn relay<const D: usize>(
    rule: Res<CellSignal>,
    clock: Res<Clock>,
    seed: Res<Seed>,
    sensing: Sensing<D>,
    mut signals: ResMut<CellSignals>,
    mut edits: ResMut<Edits<D>>,
    particles: Query<(&Particle, &Kind, &CellMember)>,
) {
    let cells: BTreeSet<u64> = particles.iter().map(|(.., c)| c.0.0).collect();
    let before = signals.0.clone();
    let level = |c: u64| if rule.sources.contains(&c) { 1.0 } else { before.get(&c).copied().unwrap_or(0.0) };
    for &cell in &cells {
        let mut stream = rng::stream(seed.0, cell, clock.step, RELAY);
        let mut offered = level(cell);
        for other in sensing.touching(CellId(cell), rule.contact_gap) {
            let passes = rule.probability >= 1.0 || stream.random::<f64>() < rule.probability;
            if passes {
                offered = offered.max(level(other.0) * rule.transmission);
            }
        }
        if offered > 0.0 {
            signals.0.insert(cell, offered);
        }
    }
    for (p, k, c) in &particles {
        if k.0 == rule.from && signals.0.get(&c.0.0).is_some_and(|&s| s >= rule.threshold) {
            edits.set_kind(p.0, rule.to);
        }
    }
}

impl Rule for CellSignal {
    const NAME: &'static str = NAME;
    type Params = Params;

    fn install<const D: usize, L: PairLaw>(
        builder: &mut SimBuilder<D, L>,
        params: &Params,
        site: &RuleSite<'_>,
    ) -> Result<(), SceneError> {
        let rule = CellSignal::new(params, site.path, site.kinds)?;
        tessera::scene::acts_on(&site.when, rule.from, &site.field("from"), &params.from)?;
        builder.sense_cells(&site.when);
        builder.expect_particles(rule.to, None);
        builder.insert_resource(rule);
        builder.insert_resource(CellSignals::default());
        builder.checkpoint_resource::<CellSignals>("cell_signal.levels");
        builder.add_rule(NAME, serde_json::to_value(params).unwrap_or_default(), site.when.clone(), relay::<D>);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera::sim::RuleWhen;

    /// `chains` chains of `length` cells in a row along x, 20 um apart. Each
    /// cell is an M particle overlapping the next cell's by 0.02 um (the
    /// contact), and a C particle 10 um above, 3 um clear of the other cells' C
    /// (the particle that switches to N). Cell ids: chain c, place k ->
    /// c * length + k + 1; the first cell of each chain emits.
    fn chains(chains: usize, length: usize, transmission: Real, probability: Real, seed: u64) -> Sim<2, PaperLaw> {
        let kinds = KindRegistry::paper();
        let m = kinds.id("M").unwrap();
        let spacing = 2.0 * kinds.get(m).radius - 0.02e-6;
        let mut b = SimBuilder::<2>::new().threads(1).seed(seed).time_step(TimeStepPolicy::fixed(1e-9));
        let mut sources = Vec::new();
        for c in 0..chains {
            for k in 0..length {
                let id = (c * length + k + 1) as u64;
                let (x, y) = (spacing * k as f64, 20e-6 * c as f64);
                b.add_particle(ParticleSpec::new(m, Vector::<2>::new(x, y)).in_cell(CellId(id)));
                let above = Vector::<2>::new(3.5e-6 * k as f64, y + 10e-6);
                b.add_particle(ParticleSpec::new(kinds.id("C").unwrap(), above).in_cell(CellId(id)));
                if k == 0 {
                    sources.push(id);
                }
            }
        }
        let params = Params {
            sources,
            transmission,
            probability,
            contact_gap: 0.0,
            threshold: 0.2,
            from: "C".into(),
            to: "N".into(),
        };
        CellSignal::install(
            &mut b,
            &params,
            &RuleSite { path: "rules[0].params", when: RuleWhen::default(), kinds: &kinds },
        )
        .unwrap();
        b.build().unwrap()
    }

    fn level(sim: &Sim<2, PaperLaw>, cell: u64) -> Real {
        sim.resource::<CellSignals>().and_then(|s| s.0.get(&cell).copied()).unwrap_or(0.0)
    }

    fn switched(sim: &mut Sim<2, PaperLaw>) -> Vec<u64> {
        let n = sim.kinds().id("N").unwrap();
        let mut ids: Vec<u64> = sim.particles().iter().filter(|p| p.kind == n).map(|p| p.id.0).collect();
        ids.sort();
        ids
    }

    #[test]
    fn the_signal_advances_one_cell_per_run_and_decays_per_hop() {
        let mut sim = chains(1, 5, 0.5, 1.0, 0);
        sim.run_steps(2).unwrap();
        // two runs: cell 2 holds 0.5, cell 3 0.25, cell 4 nothing yet
        assert_eq!([level(&sim, 2), level(&sim, 3), level(&sim, 4)], [0.5, 0.25, 0.0]);
        sim.run_steps(3).unwrap();
        // settled: 0.5^k at hop k
        assert_eq!([level(&sim, 4), level(&sim, 5)], [0.125, 0.0625]);
        // the threshold 0.2 is reached by cells 1..3: their C (ids 1, 3, 5) switched
        assert_eq!(switched(&mut sim), vec![1, 3, 5]);
    }

    #[test]
    fn a_resumed_run_carries_the_levels_on() {
        let mut whole = chains(1, 5, 0.5, 1.0, 0);
        whole.run_steps(2).unwrap();
        let saved = whole.save_state();
        assert_eq!(saved.rule_state["cell_signal.levels"]["3"], serde_json::json!(0.25));
        whole.run_steps(3).unwrap();
        let mut resumed = chains(1, 5, 0.5, 1.0, 0);
        resumed.restore_state(&saved).unwrap();
        resumed.run_steps(3).unwrap();
        assert_eq!(resumed.world().resource::<CellSignals>(), whole.world().resource::<CellSignals>());
        assert_eq!(switched(&mut resumed), switched(&mut whole));
    }

    #[test]
    fn a_stochastic_relay_follows_its_probability_and_its_seed() {
        // one run over 400 two-cell chains, p = 0.5: the number of second cells
        // reached is binomial(400, 0.5), sd 10; 4 sd is 40
        let mut sim = chains(400, 2, 1.0, 0.5, 11);
        sim.run_steps(1).unwrap();
        let reached = (0..400).filter(|c| level(&sim, 2 * c + 2) == 1.0).count();
        assert!((reached as i64 - 200).abs() <= 40, "{reached} of 400 reached");
        let mut again = chains(400, 2, 1.0, 0.5, 11);
        again.run_steps(1).unwrap();
        let same = (0..400).filter(|c| level(&again, 2 * c + 2) == 1.0).count();
        assert_eq!(same, reached, "the same seed relays to the same cells");
    }

    #[test]
    fn bad_parameters_name_their_field() {
        let kinds = KindRegistry::paper();
        let good = Params {
            sources: vec![1],
            transmission: 1.0,
            probability: 1.0,
            contact_gap: 0.0,
            threshold: 0.5,
            from: "C".into(),
            to: "N".into(),
        };
        let path = |p: Params| CellSignal::new(&p, "rules[1].params", &kinds).unwrap_err().path;
        assert_eq!(path(Params { sources: vec![], ..good.clone() }), "rules[1].params.sources");
        assert_eq!(path(Params { transmission: 1.5, ..good.clone() }), "rules[1].params.transmission");
        assert_eq!(path(Params { threshold: 0.0, ..good.clone() }), "rules[1].params.threshold");
        assert_eq!(path(Params { contact_gap: -1.0, ..good.clone() }), "rules[1].params.contact_gap");
        assert_eq!(path(Params { to: "Q".into(), ..good }), "rules[1].params.to");
    }
}
