//! # growth_division
//!
//! The paper's cell initialisation rule ("Cell initialisation"): particles of
//! the growing kinds (cytoplasm and nucleoplasm) grow linearly in radius and,
//! on reaching `division_ratio` x their kind's radius (sqrt 2 by default: in 2D
//! the area of two particles of radius R), divide. The mother returns to the
//! kind's radius and a daughter of that radius appears beside it, offset in a
//! random direction by `offset` x R, so the two never coincide. Growth stops in a
//! cell once its membrane is stretched: when the mean spacing of its membrane
//! particles exceeds (1 + `max_membrane_strain`) x their diameter (the cell's
//! `membrane_strain` aggregate, sensed through `Sensing::cell`).
//!
//! With `end_at_kind_radius`, a particle that has stopped growing (its cell's
//! target count reached, or its membrane stretched) returns to its kind's
//! radius at the growth rate, so that a grown cell ends with Table 2's
//! "average radius" instead of the radii its particles had grown to when
//! division stopped: up to sqrt 2 R, a disc area 1.3 times the room of the
//! paper's 726 cytoplasm particles, under which a cell swells
//! (`docs/units.md`, "The reading paper2015").
//!
//! Scene use:
//!
//! ```json
//! {"rule": "growth_division", "params": {"rate": 2e-6, "max_membrane_strain": 0.05}, "every": 10, "phases": ["grow"]}
//! ```
//!
//! Randomness: the offset direction of a division comes from the stream keyed
//! by (scene seed, mother's id, step, this rule's purpose), so it does not
//! depend on thread count or visiting order.

use std::collections::{BTreeMap, BTreeSet};

use rand::RngExt;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tessera::core::rng;
use tessera::ecs::{
    resource::Resource,
    system::{Query, Res, ResMut},
};
use tessera::prelude::*;
use tessera::scene::{Rule, RuleSite, SceneError};
use tessera::sim::{Clock, Edits, Seed, Sensing, Settings};

/// The name scenes use.
pub const NAME: &str = "growth_division";

/// Random-stream purpose of division offsets.
const DIVISION: u64 = 0x6772_6f77_7468_0001;

/// Parameters, as a scene writes them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The kinds that grow (default C and N, those of them the scene has).
    #[serde(default = "default_kinds")]
    pub kinds: Vec<String>,
    /// Radius growth rate, m/s.
    pub rate: Real,
    /// Division at this multiple of the kind's radius.
    #[serde(default = "default_ratio")]
    pub division_ratio: Real,
    /// The daughter's offset from the mother, as a fraction of the kind's radius.
    #[serde(default = "default_offset")]
    pub offset: Real,
    /// Growth stops in a cell whose membrane spacing exceeds the membrane
    /// diameter by this fraction; none: never.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_membrane_strain: Option<Real>,
    /// Per kind name, the number of particles of that kind a cell stops
    /// dividing at (its growth stops too); kinds not listed have no cap.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub targets: BTreeMap<String, usize>,
    /// Whether a particle that has stopped growing returns to its kind's
    /// radius, at the growth rate (default false: it keeps the radius it grew to).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub end_at_kind_radius: bool,
}

fn default_kinds() -> Vec<String> {
    vec!["C".into(), "N".into()]
}

fn default_ratio() -> Real {
    std::f64::consts::SQRT_2
}

fn default_offset() -> Real {
    0.1
}

/// The rule's state: its parameters resolved against the kinds.
#[derive(Resource, Clone, Debug)]
pub struct GrowthDivision {
    /// Growing kinds with their base radius, m.
    pub growing: BTreeMap<KindId, Real>,
    /// Radius growth rate, m/s.
    pub rate: Real,
    /// Division threshold, as a multiple of the base radius.
    pub division_ratio: Real,
    /// Daughter offset, as a fraction of the base radius.
    pub offset: Real,
    /// Membrane strain at which a cell stops growing.
    pub max_membrane_strain: Option<Real>,
    /// Steps between runs of the rule.
    pub every: u64,
    /// Per kind, the count per cell at which growth and division stop.
    pub targets: BTreeMap<KindId, usize>,
    /// Whether stopped particles return to their kind's radius.
    pub end_at_kind_radius: bool,
}

impl GrowthDivision {
    /// Resolves `params` against `kinds`; errors name fields below `path`.
    pub fn new(params: &Params, path: &str, kinds: &KindRegistry, every: u64) -> Result<Self, SceneError> {
        let positive = |field: &str, v: Real| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(SceneError::new(format!("{path}.{field}"), v, "must be finite and > 0"))
            }
        };
        positive("rate", params.rate)?;
        if !(params.division_ratio.is_finite() && params.division_ratio > 1.0) {
            return Err(SceneError::new(
                format!("{path}.division_ratio"),
                params.division_ratio,
                "must be finite and > 1",
            ));
        }
        if !(params.offset.is_finite() && params.offset > 0.0 && params.offset <= 2.0) {
            return Err(SceneError::new(format!("{path}.offset"), params.offset, "must lie in (0, 2]"));
        }
        if let Some(s) = params.max_membrane_strain {
            positive("max_membrane_strain", s)?;
        }
        let mut growing = BTreeMap::new();
        for (i, name) in params.kinds.iter().enumerate() {
            match kinds.id(name) {
                Some(id) => {
                    growing.insert(id, kinds.get(id).radius);
                }
                // the defaults name the paper's kinds; a scene without one of them simply has none to grow
                None if params.kinds == default_kinds() => {}
                None => {
                    return Err(SceneError::new(format!("{path}.kinds[{i}]"), format!("{name:?}"), "names no kind"));
                }
            }
        }
        let mut targets = BTreeMap::new();
        for (name, &n) in &params.targets {
            let id = tessera::scene::kind_named(kinds, &format!("{path}.targets.{name}"), name)?;
            targets.insert(id, n);
        }
        Ok(Self {
            growing,
            rate: params.rate,
            division_ratio: params.division_ratio,
            offset: params.offset,
            max_membrane_strain: params.max_membrane_strain,
            every: every.max(1),
            targets,
            end_at_kind_radius: params.end_at_kind_radius,
        })
    }
}

/// The cells that reached the strain threshold (they never restart): the
/// rule's state, saved in checkpoints.
#[derive(Resource, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StoppedCells(pub BTreeSet<u64>);

/// A direction drawn uniformly on the unit circle (2D) or sphere (3D).
fn random_direction<const D: usize>(rng: &mut impl rand::Rng) -> Vector<D> {
    let angle = std::f64::consts::TAU * rng.random::<f64>();
    if D == 2 {
        Vector::<D>::from_fn(|d, _| if d == 0 { angle.cos() } else { angle.sin() })
    } else {
        let z = 2.0 * rng.random::<f64>() - 1.0;
        let r = (1.0 - z * z).sqrt();
        Vector::<D>::from_fn(|d, _| [r * angle.cos(), r * angle.sin(), z][d])
    }
}

type Particles<'w, 's, const D: usize> = Query<
    'w,
    's,
    (&'static Particle, &'static Kind, &'static Position<D>, &'static Radius, Option<&'static CellMember>),
>;

/// The rule's system: grow, divide, stop when stretched.
#[allow(clippy::too_many_arguments)]
pub fn grow_and_divide<const D: usize>(
    rule: Res<GrowthDivision>,
    mut stopped: ResMut<StoppedCells>,
    settings: Res<Settings>,
    clock: Res<Clock>,
    seed: Res<Seed>,
    mut edits: ResMut<Edits<D>>,
    sensing: Sensing<D>,
    particles: Particles<D>,
) {
    if let Some(limit) = rule.max_membrane_strain {
        let cells: BTreeSet<u64> = particles.iter().filter_map(|(.., c)| c.map(|c| c.0.0)).collect();
        for cell in cells {
            if sensing.cell(CellId(cell)).is_some_and(|m| m.membrane_strain > limit) {
                stopped.0.insert(cell);
            }
        }
    }
    let growth = rule.rate * settings.dt * rule.every as Real;
    // particles per (cell, kind) now, counting the divisions asked for this run
    let mut count: BTreeMap<(Option<u64>, KindId), usize> = BTreeMap::new();
    for (_, k, _, _, c) in particles.iter() {
        *count.entry((c.map(|c| c.0.0), k.0)).or_insert(0) += 1;
    }
    let mut visit: Vec<_> = particles.iter().collect();
    visit.sort_by_key(|(p, ..)| p.0);
    for (p, k, x, r, c) in visit {
        let Some(&base) = rule.growing.get(&k.0) else { continue };
        let key = (c.map(|c| c.0.0), k.0);
        let stretched = c.is_some_and(|c| stopped.0.contains(&c.0.0));
        if stretched || rule.targets.get(&k.0).is_some_and(|&t| count.get(&key).copied().unwrap_or(0) >= t) {
            if rule.end_at_kind_radius && r.0 > base {
                edits.set_radius(p.0, (r.0 - growth).max(base));
            }
            continue;
        }
        let grown = r.0 + growth;
        if grown < rule.division_ratio * base {
            edits.set_radius(p.0, grown);
            continue;
        }
        let mut stream = rng::stream(seed.0, p.0.0, clock.step, DIVISION);
        let offset = random_direction::<D>(&mut stream) * (rule.offset * base);
        edits.set_radius(p.0, base);
        let mut daughter = ParticleSpec::new(k.0, x.0 + offset).with_radius(base);
        if let Some(c) = c {
            daughter = daughter.in_cell(c.0);
        }
        edits.spawn(p.0, daughter);
        *count.entry(key).or_insert(0) += 1;
    }
}

impl Rule for GrowthDivision {
    const NAME: &'static str = NAME;
    type Params = Params;

    fn install<const D: usize, L: PairLaw>(
        builder: &mut SimBuilder<D, L>,
        params: &Params,
        site: &RuleSite<'_>,
    ) -> Result<(), SceneError> {
        let mut rule = GrowthDivision::new(params, site.path, site.kinds, site.when.every)?;
        rule.growing.retain(|k, _| site.when.acts_on(*k));
        if rule.growing.is_empty() && !site.when.kinds.is_empty() {
            return Err(SceneError::new(
                site.field("kinds"),
                format!("{:?}", params.kinds),
                "has none of the rule's kinds: the rule would never act",
            ));
        }
        if rule.max_membrane_strain.is_some() {
            builder.sense_cells(&site.when);
        }
        // particles grow to the division radius before they divide
        for (&kind, &base) in &rule.growing {
            builder.expect_particles(kind, Some(rule.division_ratio * base));
        }
        builder.insert_resource(rule);
        builder.insert_resource(StoppedCells::default());
        builder.checkpoint_resource::<StoppedCells>("growth_division.stopped");
        let record = serde_json::to_value(params).unwrap_or_default();
        builder.add_rule(NAME, record, site.when.clone(), grow_and_divide::<D>);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera::scene::rule_params;
    use tessera::sim::RuleWhen;

    fn one_particle(rate: Real, every: u64) -> (Sim<2, PaperLaw>, Real) {
        let kinds = KindRegistry::paper();
        let c = kinds.id("C").unwrap();
        let mut b = SimBuilder::<2>::new().threads(1).seed(9).time_step(TimeStepPolicy::fixed(1e-6));
        b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
        let params = Params { kinds: vec!["C".into()], rate, ..serde_json::from_str(r#"{"rate": 1}"#).unwrap() };
        GrowthDivision::install(
            &mut b,
            &params,
            &RuleSite { path: "rules[0].params", when: RuleWhen::every(every), kinds: &kinds },
        )
        .unwrap();
        (b.build().unwrap(), kinds.get(c).radius)
    }

    #[test]
    fn radius_grows_linearly_then_divides_at_sqrt2() {
        let r0 = 0.25e-6;
        // sqrt(2) R0 - R0 = 1.0355e-7 m at 1e-2 m/s and dt 1e-6 s: 1e-8 m per step, division at step 11
        let (mut sim, base) = one_particle(1e-2, 1);
        assert_eq!(base, r0);
        sim.run_steps(5).unwrap();
        let p = sim.particles();
        assert_eq!(p.len(), 1);
        assert!((p[0].radius - (r0 + 5e-8)).abs() < 1e-20, "{}", p[0].radius);
        sim.run_steps(6).unwrap();
        let p = sim.particles();
        assert_eq!(p.len(), 2, "divided on reaching sqrt(2) R");
        assert_eq!((p[0].radius, p[1].radius), (r0, r0), "both return to the kind's radius");
        assert_eq!(p[1].id, ParticleId(1));
        let gap = (p[1].position - p[0].position).norm();
        assert!(gap > 0.0 && gap < 0.2 * r0, "the daughter sits beside the mother, not on it: {gap}");
    }

    #[test]
    fn every_n_steps_grows_n_times_as_much() {
        let (mut a, _) = one_particle(1e-2, 1);
        let (mut b, _) = one_particle(1e-2, 4);
        a.run_steps(8).unwrap();
        b.run_steps(8).unwrap();
        // b runs at steps 0 and 4: two growths of 4 steps' worth each
        assert!((a.particles()[0].radius - b.particles()[0].radius).abs() < 1e-20);
    }

    /// A C particle inside a ring of 20 M spaced at twice their diameter
    /// (membrane strain 1), growing under a strain limit of `limit`.
    fn stretched_cell(limit: f64) -> Real {
        let kinds = KindRegistry::paper();
        let (m, c) = (kinds.id("M").unwrap(), kinds.id("C").unwrap());
        let mut b = SimBuilder::<2>::new().threads(1).time_step(TimeStepPolicy::fixed(1e-6));
        let ring = 20.0 * 0.6e-6 / std::f64::consts::TAU;
        for k in 0..20 {
            let a = std::f64::consts::TAU * k as f64 / 20.0;
            b.add_particle(ParticleSpec::new(m, Vector::<2>::new(ring * a.cos(), ring * a.sin())).in_cell(CellId(3)));
        }
        b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()).in_cell(CellId(3)));
        let params = Params { max_membrane_strain: Some(limit), ..serde_json::from_str(r#"{"rate": 1e-2}"#).unwrap() };
        GrowthDivision::install(&mut b, &params, &RuleSite { path: "p", when: RuleWhen::default(), kinds: &kinds })
            .unwrap();
        let mut sim = b.build().unwrap();
        sim.run_steps(3).unwrap();
        sim.particles().into_iter().find(|p| p.kind == c).unwrap().radius
    }

    #[test]
    fn a_stretched_membrane_stops_growth() {
        assert_eq!(stretched_cell(0.5), 0.25e-6, "strain 1 is past the limit 0.5: no growth");
        assert!((stretched_cell(2.0) - 0.28e-6).abs() < 1e-18, "below the limit 2 the particle grows 3 x 1e-8 m");
    }

    #[test]
    fn a_target_count_stops_division() {
        let kinds = KindRegistry::paper();
        let c = kinds.id("C").unwrap();
        let mut b = SimBuilder::<2>::new().threads(1).time_step(TimeStepPolicy::fixed(1e-6));
        for i in 0..4 {
            b.add_particle(ParticleSpec::new(c, Vector::<2>::new(5e-6 * i as f64, 0.0)).in_cell(CellId(1)));
        }
        let params: Params = serde_json::from_str(r#"{"rate": 1e-2, "targets": {"C": 6}}"#).unwrap();
        GrowthDivision::install(&mut b, &params, &RuleSite { path: "p", when: RuleWhen::default(), kinds: &kinds })
            .unwrap();
        let mut sim = b.build().unwrap();
        // all four reach sqrt(2) R at step 11; only two may divide (the lowest ids)
        sim.run_steps(40).unwrap();
        let p = sim.particles();
        assert_eq!(p.len(), 6);
        for q in &p {
            // 0 and 1 divided at step 10 (back to R, as their daughters 4 and 5);
            // 2 and 3 stopped at the 10 growths of steps 0-9
            let expected = if matches!(q.id.0, 2 | 3) { 0.25e-6 + 1e-7 } else { 0.25e-6 };
            assert!((q.radius - expected).abs() < 1e-18, "particle {}: {}", q.id.0, q.radius);
        }
    }

    #[test]
    fn bad_parameters_name_their_field() {
        let kinds = KindRegistry::paper();
        let p = |json: &str| rule_params::<Params>(&serde_json::from_str(json).unwrap(), "rules[0].params");
        assert!(p(r#"{"rate": "fast"}"#).unwrap_err().to_string().starts_with("rules[0].params.rate"));
        assert!(p(r#"{"rate": 1, "speed": 2}"#).unwrap_err().to_string().contains("unknown field"));
        let params = p(r#"{"rate": 1, "division_ratio": 0.5}"#).unwrap();
        let e = GrowthDivision::new(&params, "rules[0].params", &kinds, 1).unwrap_err();
        assert_eq!(e.path, "rules[0].params.division_ratio");
        let params = p(r#"{"rate": 1, "kinds": ["Q"]}"#).unwrap();
        assert_eq!(GrowthDivision::new(&params, "r", &kinds, 1).unwrap_err().path, "r.kinds[0]");
    }

    #[test]
    fn stopped_particles_return_to_their_kinds_radius_when_asked() {
        // as a_target_count_stops_division: 2 and 3 stop at R + 1e-7 m (step 10);
        // asked to, they shrink by 1e-8 m a step from step 11 and reach R at step 20
        for (end_at_kind_radius, expected) in [(false, 0.25e-6 + 1e-7), (true, 0.25e-6)] {
            let kinds = KindRegistry::paper();
            let c = kinds.id("C").unwrap();
            let mut b = SimBuilder::<2>::new().threads(1).time_step(TimeStepPolicy::fixed(1e-6));
            for i in 0..4 {
                b.add_particle(ParticleSpec::new(c, Vector::<2>::new(5e-6 * i as f64, 0.0)).in_cell(CellId(1)));
            }
            let mut params: Params = serde_json::from_str(r#"{"rate": 1e-2, "targets": {"C": 6}}"#).unwrap();
            params.end_at_kind_radius = end_at_kind_radius;
            GrowthDivision::install(&mut b, &params, &RuleSite { path: "p", when: RuleWhen::default(), kinds: &kinds })
                .unwrap();
            let mut sim = b.build().unwrap();
            sim.run_steps(40).unwrap();
            for q in sim.particles().iter().filter(|q| matches!(q.id.0, 2 | 3)) {
                assert!((q.radius - expected).abs() < 1e-18, "{end_at_kind_radius}: particle {}: {}", q.id.0, q.radius);
            }
        }
    }
}
