//! What a rule senses: the neighbours of a particle within a surface gap, with
//! their kinds, exact distances and gaps, and contact forces, at the state the
//! components hold when rules run.

use tessera::ecs::{
    resource::Resource,
    system::{Query, Res, ResMut},
};
use tessera::prelude::*;
use tessera::sim::{Clock, Sensing};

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
