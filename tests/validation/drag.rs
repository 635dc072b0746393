//! Case 5: invariants of the relative drag of eq 11,
//! `D_I = -beta_I (v_I - mean of v_J over the n_I neighbours in range)`,
//! checked against the formula (not against momentum conservation, which eq 11
//! breaks near surfaces). Tolerances 1e-12 relative: a few flops per neighbour.

use rand::{RngExt, SeedableRng};
use tessera::prelude::*;

use crate::common::{kind, registry, relative};

const BETA: f64 = 0.05;
const R: f64 = 0.25e-6;
const DELTA: f64 = 2e-6;

/// Particles that feel only drag: no attraction, no linear spring, no overlap.
fn drag_kind(name: &str, mass: f64, beta: f64) -> KindParams {
    kind(name, |k| {
        k.radius = R;
        k.attraction_force = 0.0;
        k.attraction_stiffness = 0.0;
        k.influence_radius = DELTA;
        k.drag = beta;
        k.mass = mass;
        k.youngs_modulus = 1e-30; // no contact stiffness: only the drag sets the step
    })
}

fn drag_sim<const D: usize>(
    kinds: Vec<KindParams>,
    spec: InteractionSpec<PaperOverride>,
    particles: Vec<ParticleSpec<D>>,
    policy: TimeStepPolicy,
) -> Sim<D, PaperLaw> {
    let mut b = SimBuilder::<D>::new().kinds(registry(kinds)).interactions(spec).time_step(policy).threads(1);
    for p in particles {
        b.add_particle(p);
    }
    b.build().unwrap()
}

/// Random non-overlapping positions in a box.
fn scattered<const D: usize>(n: usize, side: f64, seed: u64) -> Vec<Vector<D>> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut out: Vec<Vector<D>> = Vec::new();
    while out.len() < n {
        let x = Vector::<D>::from_fn(|_, _| rng.random::<f64>() * side);
        if out.iter().all(|y| (x - y).norm() > 2.2 * R) {
            out.push(x);
        }
    }
    out
}

fn translation<const D: usize>() {
    let v0 = Vector::<D>::from_fn(|d, _| 1e-7 * (d as f64 + 1.0));
    let particles =
        scattered::<D>(30, 4e-6, 1).into_iter().map(|x| ParticleSpec::new(KindId(0), x).with_velocity(v0)).collect();
    let mut sim = drag_sim(
        vec![drag_kind("D", 1e-7, BETA)],
        InteractionSpec::all_pairs(&["D"]),
        particles,
        TimeStepPolicy::auto(0.5),
    );
    sim.run_steps(10).unwrap();
    for f in sim.last_forces() {
        assert!(f.neighbours > 0);
        assert!(f.drag.norm() <= 1e-12 * BETA * v0.norm(), "drag {:e}", f.drag.norm());
    }
    for p in sim.particles() {
        assert!((p.velocity - v0).norm() <= 1e-12 * v0.norm());
    }
}

#[test]
fn translating_cluster_feels_no_drag() {
    translation::<2>();
    translation::<3>();
}

fn chain<const D: usize>(dt_factor: f64) -> Option<f64> {
    // spacing 1.5 um: nearest neighbours in range (< 2R + delta = 2.5 um), second ones not
    let u = 1e-9;
    let particles = (0..20)
        .map(|i| {
            let mut x = Vector::<D>::zeros();
            x[0] = 1.5e-6 * i as f64;
            let mut v = Vector::<D>::zeros();
            v[1] = if i % 2 == 0 { u } else { -u };
            ParticleSpec::new(KindId(0), x).with_velocity(v)
        })
        .collect();
    let policy = TimeStepPolicy { allow_above_critical: true, ..TimeStepPolicy::fixed(dt_factor * 1.0) };
    let mut sim = drag_sim(vec![drag_kind("D", 1.0, 1.0)], InteractionSpec::all_pairs(&["D"]), particles, policy);
    assert!(relative(sim.critical_step().dt, 1.0) < 1e-12, "critical {}", sim.critical_step().dt);
    sim.run_steps(2000).ok()?;
    Some(sim.particles().iter().map(|p| p.velocity.norm()).fold(0.0, f64::max) / u)
}

#[test]
fn alternating_chain_is_stable_below_m_over_beta() {
    // velocity update v <- (1 - 2 beta dt / m) v: stable iff dt < m / beta = 1 s
    assert!(chain::<2>(0.99).is_some_and(|g| g < 1e-3));
    assert!(chain::<2>(1.01).is_none_or(|g| g > 1e3));
    assert!(chain::<3>(0.99).is_some_and(|g| g < 1e-3));
    assert!(chain::<3>(1.01).is_none_or(|g| g > 1e3));
}

fn rotation<const D: usize>() {
    let omega = 0.3;
    let positions = scattered::<D>(40, 5e-6, 2);
    let centre = positions.iter().fold(Vector::<D>::zeros(), |a, b| a + b) / positions.len() as f64;
    let spin = |x: &Vector<D>| {
        let r = x - centre;
        let mut v = Vector::<D>::zeros();
        v[0] = -omega * r[1];
        v[1] = omega * r[0];
        v
    };
    let particles = positions.iter().map(|x| ParticleSpec::new(KindId(0), *x).with_velocity(spin(x))).collect();
    let mut sim = drag_sim(
        vec![drag_kind("D", 1e-7, BETA)],
        InteractionSpec::all_pairs(&["D"]),
        particles,
        TimeStepPolicy::auto(0.5),
    );
    sim.step().unwrap();
    for f in sim.last_forces() {
        let i = f.id.0 as usize;
        let within: Vec<&Vector<D>> = positions
            .iter()
            .enumerate()
            .filter(|&(j, y)| j != i && (y - positions[i]).norm() <= 2.0 * R + DELTA)
            .map(|(_, y)| y)
            .collect();
        assert_eq!(f.neighbours as usize, within.len());
        let mean = within.iter().fold(Vector::<D>::zeros(), |a, b| a + *b) / within.len() as f64;
        // D_I = -beta omega x (r_I - mean r_J)
        let expected = -spin(&(positions[i] - mean + centre)) * BETA;
        let scale = BETA * omega * 5e-6;
        assert!((f.drag - expected).norm() <= 1e-12 * scale, "particle {i}: {:e}", (f.drag - expected).norm());
    }
}

#[test]
fn rigid_rotation_drag_is_beta_omega_cross_offset() {
    rotation::<2>();
    rotation::<3>();
}

fn star<const D: usize>() {
    // hub H with k = 10 leaves L; L-L is blank, so each leaf's only neighbour is the hub
    let k = 10;
    let v_hub = Vector::<D>::from_fn(|d, _| if d == 0 { 1e-6 } else { 0.0 });
    let v_leaf = v_hub * 0.55;
    let mut particles = vec![ParticleSpec::new(KindId(0), Vector::zeros()).with_velocity(v_hub)];
    for n in 0..k {
        let a = 2.0 * std::f64::consts::PI * n as f64 / k as f64;
        let mut x = Vector::<D>::zeros();
        x[0] = 1e-6 * a.cos();
        x[1] = 1e-6 * a.sin();
        particles.push(ParticleSpec::new(KindId(1), x).with_velocity(v_leaf));
    }
    let kinds = vec![drag_kind("H", 1e-7, BETA), drag_kind("L", 1e-7, BETA)];
    let mut sim = drag_sim(
        kinds,
        InteractionSpec { pairs: Vec::new() }.with_pair("H", "L"),
        particles,
        TimeStepPolicy::auto(0.5),
    );
    sim.step().unwrap();
    let forces = sim.last_forces();
    let momentum_rate = forces.iter().fold(Vector::<D>::zeros(), |a, f| a + f.drag);
    let expected = (v_hub - v_leaf) * ((k - 1) as f64 * BETA);
    assert!((momentum_rate - expected).norm() <= 1e-12 * expected.norm());
    let power: f64 = forces.iter().map(|f| f.drag.dot(&if f.id.0 == 0 { v_hub } else { v_leaf })).sum();
    let expected_power = 2.025 * BETA * v_hub.norm_squared();
    assert!(relative(power, expected_power) < 1e-12, "dKE/dt {power:e} vs {expected_power:e}");
}

#[test]
fn star_drag_raises_kinetic_energy_as_derived() {
    star::<2>();
    star::<3>();
}
