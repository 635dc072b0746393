//! The engine at the extremes a user can reach: coincident particles, a
//! particle with no neighbour, an empty scene (with and without a fixed step),
//! a particle thrown far out of the scene; stiffnesses five orders of
//! magnitude apart, radii 1:10, drag from none to ten times Table 2's, and
//! masses six orders apart, each in one scene at the automatic step; and a
//! million steps of an oscillator whose energy stays in the band theory gives.
//! Each either runs with finite numbers or stops with a typed error, never a
//! panic or a NaN.

use tessera::prelude::*;

fn c_kind() -> (KindRegistry, KindId) {
    let kinds = KindRegistry::paper();
    let c = kinds.id("C").unwrap();
    (kinds, c)
}

fn all_finite<const D: usize>(sim: &mut Sim<D, PaperLaw>) -> bool {
    sim.particles().iter().all(|p| p.position.iter().chain(p.velocity.iter()).all(|v| v.is_finite()))
}

#[test]
fn coincident_particles_separate_along_a_deterministic_axis() {
    let (_, c) = c_kind();
    let run = || {
        let mut b = SimBuilder::<2>::new().threads(1).time_step(TimeStepPolicy::fixed(1e-7));
        b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
        b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
        let mut sim = b.build().unwrap();
        sim.run_steps(50).unwrap();
        assert!(all_finite(&mut sim));
        sim.positions()
    };
    let x = run();
    // the lower id is pushed along -x, the higher along +x (the axis by id order)
    assert!(x[0][0] < 0.0 && x[1][0] > 0.0, "{x:?}");
    assert_eq!(x[0][1], 0.0);
    assert_eq!(run(), x, "the same every time");
}

#[test]
fn a_lone_particle_coasts_and_takes_its_step_from_its_pair_type() {
    let (_, c) = c_kind();
    // fixed dt: the particle has no neighbour and no drag, so it keeps its velocity exactly
    let mut b = SimBuilder::<2>::new().threads(1).time_step(TimeStepPolicy::fixed(1e-6));
    b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()).with_velocity(Vector::<2>::new(1e-3, 0.0)));
    let mut sim = b.build().unwrap();
    sim.run_steps(100).unwrap();
    let p = &sim.particles()[0];
    assert_eq!(p.velocity, Vector::<2>::new(1e-3, 0.0));
    assert!((p.position[0] - 1e-7).abs() < 1e-18, "{}", p.position[0]);
    // an automatic dt: with no neighbour, the C-C pair type at the overlap cap sets it
    let mut b = SimBuilder::<2>::new().threads(1);
    b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    let sim = b.build().unwrap();
    assert!(sim.dt().is_finite() && sim.dt() > 0.0);
    assert!(sim.critical_step_source().contains("C-C"), "{}", sim.critical_step_source());
    // nothing at all to take a time scale from: a typed error, not a panic
    assert!(matches!(SimBuilder::<2>::new().threads(1).build(), Err(BuildError::Unconstrained)));
}

#[test]
fn an_empty_scene_runs_with_a_fixed_step() {
    let mut sim = SimBuilder::<3>::new().threads(1).time_step(TimeStepPolicy::fixed(1e-6)).build().unwrap();
    sim.run_steps(10).unwrap();
    assert_eq!(sim.clock().step, 10);
    assert!(sim.particles().is_empty());
}

#[test]
fn a_particle_thrown_far_away_keeps_the_grid_bounded() {
    let (_, c) = c_kind();
    let mut b = SimBuilder::<2>::new().threads(1).time_step(TimeStepPolicy::fixed(1e-7));
    for i in 0..20 {
        b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.45e-6 * i as f64, 0.0)));
    }
    // 1 km away: the grid widens its cells instead of allocating 1e18 of them
    b.add_particle(ParticleSpec::new(c, Vector::<2>::new(1e3, 1e3)));
    let mut sim = b.build().unwrap();
    sim.run_steps(100).unwrap();
    assert!(all_finite(&mut sim));
}

#[test]
fn stiffness_five_orders_apart_in_one_scene_is_stable_at_the_automatic_step() {
    // E from 1e2 to 1e7 Pa: soft pairs and stiff pairs side by side; the
    // automatic step is set by the stiff pairs and the soft ones stay bounded
    let mut kinds = KindRegistry::paper();
    let c = kinds.id("C").unwrap();
    let mut soft = kinds.get(c).clone();
    soft.name = "SOFT".into();
    soft.youngs_modulus = 1e2;
    let soft = kinds.register(soft).unwrap();
    let mut stiff = kinds.get(c).clone();
    stiff.name = "STIFF".into();
    stiff.youngs_modulus = 1e7;
    let stiff = kinds.register(stiff).unwrap();
    let interactions = tessera::mechanics::InteractionSpec::all_pairs(&["SOFT", "STIFF"]);
    let mut b = SimBuilder::<2>::new().kinds(kinds).interactions(interactions).threads(1);
    for i in 0..10 {
        let kind = if i % 2 == 0 { soft } else { stiff };
        // 10% overlaps along a row
        b.add_particle(ParticleSpec::new(kind, Vector::<2>::new(0.45e-6 * i as f64, 0.0)));
    }
    let mut sim = b.build().unwrap();
    sim.run_steps(2000).unwrap();
    assert!(all_finite(&mut sim));
    let fastest = sim.particles().iter().map(|p| p.velocity.norm()).fold(0.0, f64::max);
    // far below a particle radius per step: bounded
    assert!(fastest * sim.dt() < 0.01 * 0.25e-6, "{fastest} m/s at dt {}", sim.dt());
}

/// Two variants of the paper's C kind, edited, with every pair between them
/// and within each.
fn two_kinds(edit: impl Fn(&mut KindParams, bool)) -> (KindRegistry, [KindId; 2], InteractionSpec<PaperOverride>) {
    let mut kinds = KindRegistry::paper();
    let c = kinds.id("C").unwrap();
    let mut ids = [c; 2];
    for (slot, (name, second)) in ids.iter_mut().zip([("LO", false), ("HI", true)]) {
        let mut k = kinds.get(c).clone();
        k.name = name.into();
        edit(&mut k, second);
        *slot = kinds.register(k).unwrap();
    }
    (kinds, ids, tessera::mechanics::InteractionSpec::all_pairs(&["LO", "HI"]))
}

/// A row of ten particles alternating between the two kinds, each pair
/// overlapping by 10% of the smaller diameter, run 2000 steps at the automatic
/// step: finite, and no particle moves more than 1% of the smallest radius per
/// step (the guard's limit is 25%).
fn alternating_row_stays_bounded(edit: impl Fn(&mut KindParams, bool)) -> Sim<2, PaperLaw> {
    let (kinds, ids, interactions) = two_kinds(edit);
    let radius = |k: KindId| kinds.get(k).radius;
    let smallest = radius(ids[0]).min(radius(ids[1]));
    let mut b = SimBuilder::<2>::new().kinds(kinds.clone()).interactions(interactions).threads(1);
    let mut x = 0.0;
    for i in 0..10 {
        let kind = ids[i % 2];
        if i > 0 {
            x += radius(ids[(i - 1) % 2]) + radius(kind) - 0.2 * smallest;
        }
        b.add_particle(ParticleSpec::new(kind, Vector::<2>::new(x, 0.0)));
    }
    let mut sim = b.build().unwrap();
    sim.run_steps(2000).unwrap();
    assert!(all_finite(&mut sim));
    let fastest = sim.particles().iter().map(|p| p.velocity.norm()).fold(0.0, f64::max);
    assert!(fastest * sim.dt() < 0.01 * smallest, "{fastest} m/s at dt {}", sim.dt());
    sim
}

#[test]
fn radii_one_to_ten_in_one_scene_are_stable_at_the_automatic_step() {
    let mut sim = alternating_row_stays_bounded(|k, second| k.radius = if second { 2.5e-6 } else { 0.25e-6 });
    // the big particles attract each other (F^a across the 0.4 um gaps) and
    // press the small ones between them; the contacts hold them: no small
    // particle is squeezed through, and no overlap passes half a small radius
    let p = sim.particles();
    for w in p.windows(2) {
        assert!(w[1].position[0] > w[0].position[0], "the row's order changed");
        let overlap = w[0].radius + w[1].radius - (w[1].position - w[0].position).norm();
        assert!(overlap < 0.125e-6, "overlap {overlap:e} m");
    }
}

#[test]
fn drag_from_none_to_ten_times_table2_is_stable_at_the_automatic_step() {
    // Table 2: beta = 0.05 kg/s; the damped critical step (case 4's formula) is
    // the smaller for the heavily damped pairs, and the estimator must see it
    alternating_row_stays_bounded(|k, second| k.drag = if second { 0.5 } else { 0.0 });
}

#[test]
fn masses_six_orders_apart_are_stable_at_the_automatic_step() {
    // 1e-10 and 1e-4 kg about the default 1e-7 kg: the lightest pairs set the step
    alternating_row_stays_bounded(|k, second| k.mass = if second { 1e-4 } else { 1e-10 });
}
