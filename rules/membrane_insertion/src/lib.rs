//! # membrane_insertion
//!
//! The paper's membrane relaxation for spreading cells ("Cell initialisation"):
//! "a new membrane particle is added between any two neighbouring membrane
//! particles separated by a gap of greater than half of a membrane particle
//! size". The neighbours are the edges of each cell's membrane (see
//! [`outline`]): consecutive particles of the ring in 2D (ordered by angle
//! the first time, then kept, so that a folded membrane stays one ring), the
//! sides of the triangulated shell in 3D. Wherever the gap across an edge,
//! `|x_i - x_j| - R_i - R_j`, exceeds `gap_fraction` x the membrane diameter
//! (0.5 by default), a membrane particle of the kind's radius is inserted at the
//! edge's midpoint (in 3D: the edge is split), in the same cell, moving with the
//! pair's mean velocity. A gap whose midpoint another membrane particle of the
//! cell already fills (the new particle would overlap it) is left alone: ring
//! neighbours pulled apart across a heap or a fold of membrane are not
//! "neighbouring membrane particles separated by a gap", and filling such
//! gaps grew heaps of membrane without end where a strong adhesion pulled
//! the membrane onto the basement membrane
//! (`docs/decisions/0008-insert-only-into-open-gaps.md`). Requests go out in
//! edge order under the smaller id of the pair, so the result does not depend
//! on visiting order.
//!
//! A particle inserted at full size overlaps each neighbour by half its
//! radius or more. Where the dynamics are overdamped (the scene's masses)
//! that overlap relaxes within a few steps; at the heavy masses of a slow
//! relaxation (`protocol[i].mass_scale`) it springs apart and can tear the
//! membrane. With `grow_rate` set, a new particle is inserted instead at the
//! radius that fills the gap (half the gap, at most the kind's radius) and
//! grows to the kind's radius at that rate (m/s), each time the rule runs by
//! `grow_rate x every x dt`. The paper inserts at full size: `grow_rate` is
//! unset by default.
//!
//! ```json
//! {"rule": "membrane_insertion", "params": {}, "every": 100, "phases": ["spread"]}
//! {"rule": "membrane_insertion", "params": {"grow_rate": 1e-8}, "every": 100, "phases": ["spread"]}
//! ```

pub mod outline;

use std::collections::BTreeMap;

use bevy_ecs::{
    resource::Resource,
    system::{Query, Res, ResMut},
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tessera::prelude::*;
use tessera::scene::{Rule, RuleSite, SceneError};
use tessera::sim::{Edits, Settings};

/// The name scenes use.
pub const NAME: &str = "membrane_insertion";

/// Parameters, as a scene writes them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The membrane kind (default M).
    #[serde(default = "membrane")]
    pub kind: String,
    /// Insert where the gap exceeds this fraction of the membrane diameter.
    #[serde(default = "half")]
    pub gap_fraction: Real,
    /// Insert at the size that fills the gap and grow to the kind's radius
    /// at this rate, m/s; unset: insert at the kind's radius (the paper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grow_rate: Option<Real>,
}

fn membrane() -> String {
    "M".into()
}

fn half() -> Real {
    0.5
}

/// Each cell's 2D membrane ring as the rule last saw it: particle ids in
/// order round the ring, by cell id ([`outline::ring_order`]). Saved in
/// checkpoints as `membrane_insertion.rings`.
#[derive(Resource, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MembraneRings(pub BTreeMap<u64, Vec<u64>>);

/// The rule's state.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct MembraneInsertion {
    /// The membrane kind.
    pub kind: KindId,
    /// Its radius, m.
    pub radius: Real,
    /// The gap above which a particle is inserted, m.
    pub max_gap: Real,
    /// The rate at which an inserted particle grows to `radius`, m/s
    /// ([`Params::grow_rate`]); `None`: inserted at full size.
    pub grow_rate: Option<Real>,
    /// Steps between two runs of the rule.
    pub every: u64,
}

impl MembraneInsertion {
    /// Checks `params` against `kinds`; errors name fields below `path`.
    pub fn new(params: &Params, path: &str, kinds: &KindRegistry, every: u64) -> Result<Self, SceneError> {
        let kind = tessera::scene::kind_named(kinds, &format!("{path}.kind"), &params.kind)?;
        if !(params.gap_fraction.is_finite() && params.gap_fraction > 0.0) {
            return Err(SceneError::new(format!("{path}.gap_fraction"), params.gap_fraction, "must be finite and > 0"));
        }
        if let Some(rate) = params.grow_rate
            && !(rate.is_finite() && rate > 0.0)
        {
            return Err(SceneError::new(format!("{path}.grow_rate"), rate, "must be finite and > 0"));
        }
        let radius = kinds.get(kind).radius;
        let max_gap = params.gap_fraction * 2.0 * radius;
        Ok(Self { kind, radius, max_gap, grow_rate: params.grow_rate, every: every.max(1) })
    }

    /// The radius a particle inserted into `gap` starts with.
    fn inserted_radius(&self, gap: Real) -> Real {
        match self.grow_rate {
            Some(_) => (0.5 * gap).min(self.radius),
            None => self.radius,
        }
    }
}

type Membrane<'w, 's, const D: usize> = Query<
    'w,
    's,
    (
        &'static Particle,
        &'static Kind,
        &'static Position<D>,
        &'static Velocity<D>,
        &'static Radius,
        &'static CellMember,
    ),
>;

/// The rule's system: grow the particles still growing in, then find the
/// wide gaps of every cell's membrane and fill them.
pub fn insert<const D: usize>(
    rule: ResMut<MembraneInsertion>,
    mut rings: ResMut<MembraneRings>,
    settings: Res<Settings>,
    mut edits: ResMut<Edits<D>>,
    particles: Membrane<D>,
) {
    let mut cells: BTreeMap<CellId, Vec<(ParticleId, Vector<D>, Vector<D>, Real)>> = BTreeMap::new();
    let growth = rule.grow_rate.map(|rate| rate * rule.every as Real * settings.dt);
    for (p, k, x, v, r, c) in &particles {
        if k.0 == rule.kind {
            cells.entry(c.0).or_default().push((p.0, x.0, v.0, r.0));
            if let Some(growth) = growth
                && r.0 < rule.radius
            {
                edits.set_radius(p.0, (r.0 + growth).min(rule.radius));
            }
        }
    }
    for (cell, mut membrane) in cells {
        membrane.sort_by_key(|m| m.0);
        let points: Vec<Vector<D>> = membrane.iter().map(|m| m.1).collect();
        let edges = if D == 2 {
            let ids: Vec<u64> = membrane.iter().map(|m| m.0.0).collect();
            let known = rings.0.get(&cell.0).map_or(&[][..], |r| r.as_slice());
            let (ring, edges) = outline::ring_order(&ids, &points, known);
            rings.0.insert(cell.0, ring);
            edges
        } else {
            outline::membrane_edges(&points).into_iter().collect()
        };
        for (i, j) in edges {
            let (a, b) = (&membrane[i], &membrane[j]);
            let gap = (b.1 - a.1).norm() - a.3 - b.3;
            if gap <= rule.max_gap {
                continue;
            }
            let (midpoint, radius) = (0.5 * (a.1 + b.1), rule.inserted_radius(gap));
            if bridged(&points, i, j, &midpoint, radius, |k| membrane[k].3) {
                continue;
            }
            let spec = ParticleSpec::new(rule.kind, midpoint)
                .with_velocity(0.5 * (a.2 + b.2))
                .with_radius(radius)
                .in_cell(cell);
            edits.spawn(a.0.min(b.0), spec);
        }
    }
}

/// Whether another membrane particle of the cell (not `i` or `j`) already
/// fills the midpoint of the edge `(i, j)`: a particle of `radius` placed
/// there would overlap it. Ring neighbours pulled apart across a fold or a
/// heap of membrane are then not "neighbouring membrane particles separated
/// by a gap" in the paper's sense: the membrane is closed between them.
fn bridged<const D: usize>(
    points: &[Vector<D>],
    i: usize,
    j: usize,
    midpoint: &Vector<D>,
    radius: Real,
    radius_of: impl Fn(usize) -> Real,
) -> bool {
    points.iter().enumerate().any(|(k, x)| {
        let reach = radius + radius_of(k);
        k != i && k != j && (x - midpoint).norm_squared() < reach * reach
    })
}

impl Rule for MembraneInsertion {
    const NAME: &'static str = NAME;
    type Params = Params;

    fn install<const D: usize, L: PairLaw>(
        builder: &mut SimBuilder<D, L>,
        params: &Params,
        site: &RuleSite<'_>,
    ) -> Result<(), SceneError> {
        let rule = MembraneInsertion::new(params, site.path, site.kinds, site.when.every)?;
        tessera::scene::acts_on(&site.when, rule.kind, &site.field("kind"), &params.kind)?;
        builder.insert_resource(rule);
        builder.insert_resource(MembraneRings::default());
        builder.checkpoint_resource::<MembraneRings>("membrane_insertion.rings");
        builder.add_rule(NAME, serde_json::to_value(params).unwrap_or_default(), site.when.clone(), insert::<D>);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera::sim::RuleWhen;

    /// A ring of `n` membrane particles with one neighbour pair pulled `extra`
    /// apart, held fixed so that only the rule acts.
    fn ring(n: usize, extra: Real) -> Sim<2, PaperLaw> {
        ring_with(n, extra, "{}")
    }

    fn ring_with(n: usize, extra: Real, params: &str) -> Sim<2, PaperLaw> {
        ring_builder(n, extra, params, |_| Vec::new()).build().unwrap()
    }

    /// The ring of [`ring`] with the rule installed from `params`, and the
    /// further particles (same kind and cell) that `more` places, given the ring.
    fn ring_builder(
        n: usize,
        extra: Real,
        params: &str,
        more: impl Fn(&[Vector<2>]) -> Vec<Vector<2>>,
    ) -> SimBuilder<2> {
        let mut kinds = KindRegistry::paper();
        let m = kinds.id("M").unwrap();
        let mut k = kinds.get(m).clone();
        k.fixed = true;
        kinds.update(m, k).unwrap();
        let mut b = SimBuilder::<2>::new().kinds(kinds.clone()).threads(1).time_step(TimeStepPolicy::fixed(1e-6));
        let radius = n as Real * 0.3e-6 / std::f64::consts::TAU;
        // the last particle is rotated `extra` along the ring, opening the gap to the first
        let mut placed: Vec<Vector<2>> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as Real / n as Real - if i == n - 1 { extra / radius } else { 0.0 };
                Vector::<2>::new(radius * a.cos(), radius * a.sin())
            })
            .collect();
        placed.extend(more(&placed));
        for x in placed {
            b.add_particle(ParticleSpec::new(m, x).in_cell(CellId(2)));
        }
        let params: Params = serde_json::from_str(params).unwrap();
        MembraneInsertion::install(
            &mut b,
            &params,
            &RuleSite { path: "rules[0].params", when: RuleWhen::default(), kinds: &kinds },
        )
        .unwrap();
        b
    }

    #[test]
    fn a_particle_grown_in_fills_the_gap_and_grows_to_the_kinds_radius() {
        // 1e-2 m/s at the fixed 1e-6 s step, every step: 1e-8 m per run of the rule
        let mut open = ring_with(30, 0.2e-6, r#"{"grow_rate": 1e-2}"#);
        let before = open.particles();
        let gap = (before[0].position - before[29].position).norm() - 0.3e-6;
        open.run_steps(1).unwrap();
        let inserted = |sim: &mut Sim<2, PaperLaw>| sim.particles().into_iter().find(|p| p.id == ParticleId(30));
        let new = inserted(&mut open).expect("inserted at the first run");
        assert_eq!(new.radius, 0.5 * gap, "it touches both neighbours");
        open.run_steps(3).unwrap();
        assert!((inserted(&mut open).unwrap().radius - (0.5 * gap + 3e-8)).abs() < 1e-20);
        open.run_steps(10).unwrap();
        assert_eq!(inserted(&mut open).unwrap().radius, 0.15e-6, "it stops at the kind's radius");
        assert_eq!(open.particles().len(), 31, "a particle growing in opens no new gap");
        let bad: Params = serde_json::from_str(r#"{"grow_rate": -1}"#).unwrap();
        let err = MembraneInsertion::new(&bad, "rules[0].params", &KindRegistry::paper(), 1).unwrap_err();
        assert!(err.to_string().contains("rules[0].params.grow_rate"), "{err}");
    }

    #[test]
    fn a_wide_gap_gets_one_particle_at_its_midpoint() {
        // touching neighbours (gap ~0): nothing to insert
        let mut closed = ring(30, 0.0);
        closed.run_steps(2).unwrap();
        assert_eq!(closed.particles().len(), 30);
        // one gap opened by 0.2 um (> half the 0.3 um diameter): one insertion
        let mut open = ring(30, 0.2e-6);
        let before = open.particles();
        open.run_steps(2).unwrap();
        let after = open.particles();
        assert_eq!(after.len(), 31, "one insertion, and the filled gap is now narrow");
        let new = after.iter().find(|p| p.id == ParticleId(30)).unwrap();
        let mid = 0.5 * (before[0].position + before[29].position);
        assert!((new.position - mid).norm() < 1e-15);
        assert_eq!(new.radius, 0.15e-6);
    }

    #[test]
    fn a_midpoint_another_membrane_particle_fills_is_not_a_gap() {
        let (a, b) = (Vector::<2>::zeros(), Vector::<2>::new(0.45e-6, 0.0));
        let mid = 0.5 * (a + b);
        let beside = |offset: Real| vec![a, b, mid + Vector::<2>::new(0.0, offset)];
        // a particle of radius 0.15 um at the midpoint would overlap one 0.2 um away ...
        assert!(bridged(&beside(0.2e-6), 0, 1, &mid, 0.15e-6, |_| 0.15e-6));
        // ... and not one 0.35 um away, nor the pair itself
        assert!(!bridged(&beside(0.35e-6), 0, 1, &mid, 0.15e-6, |_| 0.15e-6));
        assert!(!bridged(&[a, b], 0, 1, &mid, 0.15e-6, |_| 0.15e-6));
    }

    #[test]
    fn a_gap_across_a_fold_is_not_filled() {
        // a ring of 30 with a 0.2 um gap between particles 29 and 0; particle 30
        // sits 0.2 um inside that gap's midpoint, but the kept ring has it between
        // 14 and 15 on the far side, as a fold of the membrane would
        let midpoint = |ring: &[Vector<2>]| 0.5 * (ring[0] + ring[29]);
        let inside = |ring: &[Vector<2>]| vec![midpoint(ring) - midpoint(ring).normalize() * 0.2e-6];
        let mut b = ring_builder(30, 0.2e-6, "{}", inside);
        let fold: Vec<u64> = (0..15).chain([30]).chain(15..30).collect();
        b.insert_resource(MembraneRings(BTreeMap::from([(2, fold)])));
        let mut sim = b.build().unwrap();
        let before = sim.particles();
        let mid = 0.5 * (before[0].position + before[29].position);
        sim.run_steps(1).unwrap();
        let new: Vec<_> = sim.particles().into_iter().filter(|p| p.id.0 > 30).collect();
        // the fold's two long edges (14-30 and 30-15) are open and get one particle each
        assert_eq!(new.len(), 2, "{new:?}");
        for p in &new {
            assert!((p.position - mid).norm() > 1e-6, "nothing inserted into the bridged gap: {p:?}");
        }
    }

    /// A golden-angle shell of `n` M particles of radius 1.5 um (mean spacing
    /// about 0.28 um, just under the M diameter), without those within `hole`
    /// radians of the north pole.
    fn shell(n: usize, hole: f64) -> (Sim<3, PaperLaw>, Vec<Vector<3>>) {
        let kinds = KindRegistry::paper();
        let m = kinds.id("M").unwrap();
        let mut b = SimBuilder::<3>::new().threads(1).time_step(TimeStepPolicy::fixed(1e-9));
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        let mut placed = Vec::new();
        for k in 0..n {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
            let (s, a) = ((1.0 - z * z).sqrt(), golden * k as f64);
            if z.acos() < hole {
                continue;
            }
            let x = Vector::<3>::new(s * a.cos(), s * a.sin(), z) * 1.5e-6;
            b.add_particle(ParticleSpec::new(m, x).in_cell(CellId(1)));
            placed.push(x);
        }
        let params: Params = serde_json::from_str("{}").unwrap();
        MembraneInsertion::install(
            &mut b,
            &params,
            &RuleSite { path: "rules[0].params", when: RuleWhen::default(), kinds: &kinds },
        )
        .unwrap();
        (b.build().unwrap(), placed)
    }

    #[test]
    fn a_hole_in_a_shell_is_filled_by_splitting_its_long_edges() {
        // a closed shell: every edge of the triangulation is under the 0.15 um gap
        let (mut closed, placed) = shell(416, 0.0);
        closed.run_steps(1).unwrap();
        assert_eq!(closed.particles().len(), placed.len(), "nothing to insert");
        // a hole of 0.4 rad (0.6 um) at the pole: the hull's triangles span it with
        // long edges, and each new particle sits at the midpoint of one of them
        let (mut open, placed) = shell(416, 0.4);
        open.run_steps(1).unwrap();
        let after = open.particles();
        let new: Vec<_> = after.iter().filter(|p| p.id.0 >= placed.len() as u64).collect();
        assert!(!new.is_empty(), "the hole is filled in");
        for p in &new {
            let polar = (p.position[2] / p.position.norm()).acos();
            assert!(polar < 0.4 + 0.2, "inserted at polar angle {polar}, away from the hole");
            let midpoint_of_a_pair =
                placed.iter().any(|a| placed.iter().any(|b| (0.5 * (a + b) - p.position).norm() < 1e-12 * 1.5e-6));
            assert!(midpoint_of_a_pair, "each new particle splits an edge");
        }
    }
}
