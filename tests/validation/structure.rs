//! Structural edits asked for by a rule: a division (spawn), a removal and a
//! kind change are applied at the Structure stage in requester order, new ids
//! continue the sequence, and the result is the same on 1 and 2 threads and
//! across a checkpoint.

use tessera::ecs::system::{Query, Res, ResMut};
use tessera::prelude::*;
use tessera::sim::{Clock, Edits, SimState};

/// At step 3 particle 2 becomes N; at step 5 every particle with an even id
/// divides (a daughter 0.1 um to its right); at step 8 particle 1 is removed.
fn rule(clock: Res<Clock>, mut edits: ResMut<Edits<2>>, particles: Query<(&Particle, &Position<2>, &Kind)>) {
    // visit in reverse id order: the result must not depend on it
    let mut visit: Vec<_> = particles.iter().collect();
    visit.sort_by_key(|(p, ..)| std::cmp::Reverse(p.0));
    for (p, x, k) in visit {
        match clock.step {
            3 if p.0 == ParticleId(2) => edits.set_kind(p.0, KindId(3)),
            5 if p.0.0.is_multiple_of(2) => {
                edits.spawn(p.0, ParticleSpec::new(k.0, x.0 + Vector::<2>::new(0.1e-6, 0.0)))
            }
            8 if p.0 == ParticleId(1) => edits.despawn(p.0),
            _ => {}
        }
    }
}

fn scene(threads: usize) -> Sim<2, PaperLaw> {
    let kinds = KindRegistry::paper();
    let c = kinds.id("C").unwrap();
    let mut b = SimBuilder::<2>::new().threads(threads);
    for i in 0..6 {
        b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.45e-6 * i as f64, 0.05e-6 * (i % 2) as f64)));
    }
    b.add_systems(TesseraSet::Rules, rule);
    b.build().unwrap()
}

fn bits(sim: &mut Sim<2, PaperLaw>) -> Vec<(u64, u16, [u64; 2])> {
    sim.particles().iter().map(|p| (p.id.0, p.kind.0, [p.position.x.to_bits(), p.position.y.to_bits()])).collect()
}

#[test]
fn edits_apply_in_requester_order_with_new_ids() {
    let mut sim = scene(1);
    sim.run_steps(4).unwrap();
    assert_eq!(sim.particles()[2].kind, KindId(3), "particle 2 changed kind at step 3");
    sim.run_steps(2).unwrap();
    let ids: Vec<u64> = sim.particles().iter().map(|p| p.id.0).collect();
    // parents 0, 2, 4 divide; daughters get 6, 7, 8 in parent order
    assert_eq!(ids, vec![0, 1, 2, 3, 4, 5, 6, 7, 8]);
    let p = sim.particles();
    for (parent, daughter) in [(0, 6), (2, 7), (4, 8)] {
        assert_eq!(p[daughter].kind, p[parent].kind, "a daughter has its parent's kind");
    }
    sim.run_steps(4).unwrap();
    let ids: Vec<u64> = sim.particles().iter().map(|p| p.id.0).collect();
    assert_eq!(ids, vec![0, 2, 3, 4, 5, 6, 7, 8], "particle 1 was removed at step 8");
    assert!(sim.neighbour_rebuilds() >= 3, "every structural change rebuilds the list");
}

#[test]
fn edits_are_thread_independent_and_survive_a_checkpoint() {
    let (mut one, mut two) = (scene(1), scene(2));
    one.run_steps(50).unwrap();
    two.run_steps(50).unwrap();
    assert_eq!(bits(&mut one), bits(&mut two));

    let mut whole = scene(2);
    whole.run_steps(6).unwrap();
    let saved: SimState<2> = serde_json::from_str(&serde_json::to_string(&whole.save_state()).unwrap()).unwrap();
    whole.run_steps(44).unwrap();
    let mut resumed = scene(1);
    resumed.restore_state(&saved).unwrap();
    resumed.run_steps(44).unwrap();
    assert_eq!(bits(&mut resumed), bits(&mut whole));
    assert_eq!(bits(&mut resumed), bits(&mut one));
}

/// A particle spawned almost on top of another stiffens the contacts beyond
/// the step: the re-check at the step's rebuild halts the run before any
/// force is taken. The error names the new particle, and the state (the new
/// particle included) can still be read, on the path that writes components
/// every step (a rule is present) and on the one that copies them on demand.
#[test]
fn a_step_halted_by_a_spawned_particle_leaves_a_readable_state() {
    for with_rule in [true, false] {
        // undamped and repulsive only, so that the step is the stiffness's: ten times the capped
        // overlap gives sqrt(10) times the Hertz stiffness, a critical step
        // 0.56 times as long, against a step at 0.9
        let mut kinds = KindRegistry::paper();
        let c = kinds.id("C").unwrap();
        let mut params = kinds.get(c).clone();
        (params.drag, params.attraction_force, params.attraction_stiffness) = (0.0, 0.0, 0.0);
        kinds.update(c, params).unwrap();
        let mut b = SimBuilder::<2>::new().kinds(kinds).threads(1).time_step(TimeStepPolicy::auto(0.9));
        for i in 0..6 {
            b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.45e-6 * i as f64, 0.0)));
        }
        if with_rule {
            b.add_systems(TesseraSet::Rules, || {});
        }
        let mut sim = b.build().unwrap();
        sim.run_steps(3).unwrap();
        let near = ParticleSpec::new(c, Vector::<2>::new(0.45e-6 + 1e-9, 0.0));
        sim.world_mut().resource_mut::<Edits<2>>().spawn(ParticleId(1), near);
        let err = sim.step().unwrap_err().to_string();
        assert!(err.contains("above the critical step") && err.contains("particle 6 paired with particle 1"), "{err}");
        let ids: Vec<u64> = sim.particles().iter().map(|p| p.id.0).collect();
        assert_eq!(ids, vec![0, 1, 2, 3, 4, 5, 6]);
        assert!(sim.last_forces().len() <= 7);
    }
}
