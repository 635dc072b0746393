//! What a rule senses: the neighbours of a particle within a surface gap, with
//! their kinds, exact distances and gaps, and contact forces, at the state the
//! components hold when rules run.

use tessera::ecs::{
    resource::Resource,
    system::{Query, Res, ResMut},
};
use tessera::prelude::*;
use tessera::sim::{Clock, RuleWhen, Sensing};

/// What particle 0 saw at one step.
struct Look {
    step: u64,
    /// (id, gap, contact force) within 0.5 um.
    near: Vec<(u64, f64, f64)>,
    /// ids within 1 um.
    far: Vec<u64>,
}

#[derive(Resource, Default)]
struct Seen(Vec<Look>);

fn look(clock: Res<Clock>, sensing: Sensing<2>, particles: Query<(&Particle, &PackSlot)>, mut seen: ResMut<Seen>) {
    for (p, slot) in &particles {
        if p.0 == ParticleId(0) {
            let near = sensing.neighbours(*slot, 0.5e-6).iter().map(|n| (n.id.0, n.gap, n.contact_force)).collect();
            let far = sensing.neighbours(*slot, 1e-6).iter().map(|n| n.id.0).collect();
            seen.0.push(Look { step: clock.step, near, far });
        }
    }
}

#[test]
fn a_rule_sees_its_neighbours_within_a_gap() {
    let kinds = KindRegistry::paper();
    let c = kinds.id("C").unwrap();
    let mut b = SimBuilder::<2>::new().threads(1).track_contact_force(true).time_step(TimeStepPolicy::fixed(1e-7));
    // 1 overlaps 0 by 0.05 um; 2 is 0.7 um from 0's surface
    for x in [0.0, 0.45e-6, 1.2e-6] {
        b.add_particle(ParticleSpec::new(c, Vector::<2>::new(x, 0.0)));
    }
    b.insert_resource(Seen::default());
    b.add_systems(TesseraSet::Rules, look);
    let mut sim = b.build().unwrap();
    sim.run_steps(2).unwrap();
    let seen = &sim.world().resource::<Seen>().0;
    let Look { step, near, far } = &seen[0];
    assert_eq!(*step, 0);
    assert_eq!(near.len(), 1, "within 0.5 um only particle 1");
    assert_eq!(near[0].0, 1);
    // the state before any step: the gap is the initial one, to rounding
    assert!((near[0].1 - (-0.05e-6)).abs() < 1e-18, "{}", near[0].1);
    assert_eq!(near[0].2, 0.0, "no force pass has run yet");
    let mut far = far.clone();
    far.sort();
    assert_eq!(far, vec![1, 2], "within 1 um both");
    let near = &seen[1].near;
    assert!(near[0].2 > 0.0, "after one step the overlapping neighbour carries a contact force");
}

/// What a cell-sensing rule saw of cell 1 at one step.
struct CellLook {
    step: u64,
    area: f64,
    count: usize,
    /// Cells touching it (gap <= 0).
    touching: Vec<u64>,
    /// Cells within 0.5 um.
    near: Vec<u64>,
}

#[derive(Resource, Default)]
struct CellLooks(Vec<CellLook>);

fn look_at_cells(clock: Res<Clock>, sensing: Sensing<2>, mut seen: ResMut<CellLooks>) {
    let Some(m) = sensing.cell(CellId(1)) else { return };
    let touching = |gap| sensing.touching(CellId(1), gap).iter().map(|c| c.0).collect();
    seen.0.push(CellLook {
        step: clock.step,
        area: m.size,
        count: m.count.values().sum(),
        touching: touching(0.0),
        near: touching(0.5e-6),
    });
}

/// A 2D ring of `n` M particles of cell `cell` around `centre`, at radius `r`.
fn ring(b: &mut SimBuilder<2>, m: KindId, cell: u64, centre: [f64; 2], r: f64, n: usize) {
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        let x = Vector::<2>::new(centre[0] + r * a.cos(), centre[1] + r * a.sin());
        b.add_particle(ParticleSpec::new(m, x).in_cell(CellId(cell)));
    }
}

/// Per-cell aggregates: cell 1 (a 40-particle ring) is touched by cell 2 (its
/// ring 0.05 um into cell 1's) and not by cell 3 (0.3 um of clear gap); the
/// cells are measured only at the steps the sensing rule runs.
#[test]
fn a_rule_sees_its_cells_aggregates_and_the_cells_it_touches() {
    let kinds = KindRegistry::paper();
    let m = kinds.id("M").unwrap();
    let mut b = SimBuilder::<2>::new().threads(1).time_step(TimeStepPolicy::fixed(1e-8));
    let (r, rm) = (2e-6, kinds.get(m).radius);
    ring(&mut b, m, 1, [0.0, 0.0], r, 40);
    // the nearest particles of rings 1 and 2 lie on the x axis
    ring(&mut b, m, 2, [2.0 * (r + rm) - 0.05e-6, 0.0], r, 40);
    ring(&mut b, m, 3, [-(2.0 * (r + rm) + 0.3e-6), 0.0], r, 40);
    let when = RuleWhen::every(3);
    b.sense_cells(&when);
    b.insert_resource(CellLooks::default());
    b.add_rule("look", serde_json::Value::Null, when, look_at_cells);
    // a user's own system in Rules may sense cells too: the measurement runs before the stage
    b.add_systems(TesseraSet::Rules, |s: Sensing<2>| assert!(s.touching(CellId(3), 0.0).is_empty()));
    let mut sim = b.build().unwrap();
    sim.run_steps(7).unwrap();
    let seen = &sim.world().resource::<CellLooks>().0;
    let steps: Vec<u64> = seen.iter().map(|s| s.step).collect();
    assert_eq!(steps, vec![0, 3, 6], "measured at the rule's steps only");
    let CellLook { area, count, touching, near, .. } = &seen[0];
    // the area of the regular 40-gon of circumradius r, exactly (the state before any step)
    let polygon = 0.5 * 40.0 * r * r * (std::f64::consts::TAU / 40.0).sin();
    assert!((area - polygon).abs() / polygon < 1e-12, "{area} vs {polygon}");
    assert_eq!(*count, 40);
    assert_eq!(touching, &vec![2], "cell 2 overlaps by 0.05 um; cell 3 is 0.3 um clear");
    assert_eq!(near, &vec![2, 3], "within 0.5 um both");
    let aggregates = sim.world().resource::<tessera::sim::CellAggregates<2>>();
    assert_eq!(aggregates.step, Some(6));
    assert_eq!(aggregates.cells.len(), 3);
}
