//! Case 5: invariants of the relative drag of eq 11,
//! `D_I = -beta_I (v_I - mean of v_J over the n_I neighbours in range)`,
//! checked against the formula (not against momentum conservation, which eq 11
//! breaks near surfaces). Tolerances 1e-12 relative: a few flops per neighbour.
//!
//! What eq 11 conserves instead: where the neighbour relation is symmetric,
//! `sum_I (n_I / beta_I) D_I = sum_I (S_I - n_I v_I)`, with `S_I` the sum of
//! the neighbours' velocities, and every particle pair inside the group
//! enters it twice with opposite signs. Only the walls in a particle's range
//! (and fixed particles) are left: `sum_I (n_I / beta_I) D_I = sum over
//! (I, wall in range) of (u_wall - v_I)`. A group that no wall reaches keeps
//! its neighbour-weighted momentum `sum_I (n_I / beta_I) m_I v_I` against the
//! drag, and only the pair forces, weighted alike, change it; that sum of
//! internal forces need not vanish, so such a group can set itself moving,
//! at a speed that grows as 1/m when the mass falls.

use rand::{RngExt, SeedableRng};
use tessera::prelude::*;

use crate::common::{along_x, kind, registry, relative, spring_builder};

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

/// The drag's sum `sum_I (n_I / beta_I) D_I` over a group, from one step's forces.
fn weighted_drag<const D: usize>(forces: &[tessera::sim::ForceBreakdown<D>], beta: impl Fn(usize) -> f64) -> Vector<D> {
    forces.iter().fold(Vector::<D>::zeros(), |a, f| a + f.drag * (f.neighbours as f64 / beta(f.id.0 as usize)))
}

fn weighted_momentum<const D: usize>() {
    // two drag factors, so the weight 1/beta_I matters; the first 20 particles take the second
    let beta = |i: usize| if i < 20 { 0.4 * BETA } else { BETA };
    let kinds = vec![
        drag_kind("D", 1e-7, BETA),
        drag_kind("E", 1e-7, 0.4 * BETA),
        kind("P", |k| {
            k.fixed = true;
            k.attraction_force = 0.0;
            k.attraction_stiffness = 0.0;
            k.youngs_modulus = 1e-30;
            k.influence_radius = 0.0;
        }),
    ];
    let positions = scattered::<D>(40, 4e-6, 4);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
    let velocities: Vec<Vector<D>> =
        positions.iter().map(|_| Vector::<D>::from_fn(|_, _| (rng.random::<f64>() - 0.5) * 1e-6)).collect();
    let specs = || {
        positions
            .iter()
            .zip(&velocities)
            .enumerate()
            .map(|(i, (x, v))| ParticleSpec::new(KindId(if i < 20 { 1 } else { 0 }), *x).with_velocity(*v))
    };
    let spec = InteractionSpec::all_pairs(&["D", "E"]).with_pair("D", "P").with_pair("E", "P");
    let up = Vector::<D>::from_fn(|d, _| if d == 1 { 1.0 } else { 0.0 });
    let step = |floor: bool| {
        let mut b = SimBuilder::<D>::new()
            .kinds(registry(kinds.clone()))
            .interactions(spec.clone())
            .time_step(TimeStepPolicy::auto(0.5))
            .threads(1);
        for p in specs() {
            b.add_particle(p);
        }
        if floor {
            b.add_wall(Wall::fixed("floor", KindId(2), up, Vector::zeros()));
        }
        let mut sim = b.build().unwrap();
        sim.step().unwrap();
        sim.last_forces()
    };
    let scale: f64 = velocities.iter().map(|v| v.norm()).sum::<f64>() * positions.len() as f64;

    // a free group: the weighted sum vanishes, the plain momentum rate does not
    let free = step(false);
    let residual = weighted_drag(&free, beta).norm();
    assert!(residual <= 1e-12 * scale, "{D}D free group: {residual:e} against {scale:e}");
    let momentum_rate = free.iter().fold(Vector::<D>::zeros(), |a, f| a + f.drag).norm();
    let drag_scale: f64 = free.iter().map(|f| f.drag.norm()).sum();
    assert!(momentum_rate > 1e-2 * drag_scale, "{D}D: eq 11 should change the plain momentum here");

    // on a fixed floor: what is left is the floor's own drag on the particles it reaches
    let floored = step(true);
    let mut on_floor = 0;
    let mut expected = Vector::<D>::zeros();
    for f in &floored {
        let i = f.id.0 as usize;
        let peers = positions
            .iter()
            .enumerate()
            .filter(|&(j, y)| j != i && (y - positions[i]).norm() <= 2.0 * R + DELTA)
            .count();
        let walls = f.neighbours as usize - peers;
        assert!(walls <= 1, "particle {i}: {walls} walls");
        on_floor += walls;
        expected -= velocities[i] * walls as f64;
    }
    assert!(on_floor > 0 && on_floor < positions.len(), "{D}D: {on_floor} of the particles reach the floor");
    let residual = (weighted_drag(&floored, beta) - expected).norm();
    assert!(residual <= 1e-12 * scale, "{D}D on the floor: {residual:e} against {scale:e}");
}

#[test]
fn drag_keeps_the_neighbour_weighted_momentum_of_a_group_no_wall_reaches() {
    weighted_momentum::<2>();
    weighted_momentum::<3>();
}

/// A chain of three unit particles on springs (k = 1 N/m, rest length 1 m,
/// each in range of its nearest neighbours only, drag 1 kg/s), its first
/// spring compressed by 0.05 m and all at rest, run for 25 s at mass `m`:
/// the chain's velocity along its axis once it has relaxed, and the steps.
fn chain_flight<const D: usize>(m: f64) -> (f64, u64) {
    let spring = kind("S", |k| {
        k.radius = 0.5;
        k.mass = m;
        k.drag = 1.0;
        k.attraction_stiffness = 1.0;
        k.influence_radius = 0.5;
    });
    let mut b = spring_builder::<D>(registry(vec![spring]), &[("S", "S")]).time_step(TimeStepPolicy::auto(0.5));
    for x in [0.0, 0.95, 1.95] {
        b.add_particle(ParticleSpec::new(KindId(0), along_x(x)));
    }
    let mut sim = b.build().unwrap();
    sim.run_until(25.0).unwrap();
    let v: Vec<Vector<D>> = sim.particles().iter().map(|p| p.velocity).collect();
    let spread = v.iter().map(|u| (u - v[0]).norm()).fold(0.0, f64::max);
    assert!(spread <= 1e-6 * v[0].norm(), "mass {m}: not relaxed, velocities {v:?}");
    (v[0][0], sim.clock().step)
}

fn self_propulsion<const D: usize>() {
    // With equal beta and n = (1, 2, 1), the drag keeps m (v_1 + 2 v_2 + v_3),
    // and the springs change it at the rate k (e_b - e_a) (extensions e_a, e_b);
    // once relaxed, all move at V and that sum is 4 m V. The springs' impulse
    // is k times the integral of e_b - e_a, the static response of a linear
    // system, which the mass does not enter: the massless relaxation
    // d(e_b - e_a)/dt = -(3k / 2 beta)(e_b - e_a) gives it, (2/3) beta (e_b - e_a)(0),
    // at every mass. So m V = beta (e_b - e_a)(0) / 6 = 0.05 / 6 kg m/s, and
    // the speed V grows as 1/m: the chain has no massless limit.
    // The same holds step by step (the sum of m (v_{n+1} - v_n) telescopes),
    // so the tolerance is rounding: a few flops a step over the run's steps,
    // 20 n_steps eps, against exp(-25) = 1.4e-11 of relaxation left.
    for m in [1e-2, 1e-3, 1e-4] {
        let (velocity, steps) = chain_flight::<D>(m);
        let error = relative(velocity * m, 0.05 / 6.0);
        assert!(error < 20.0 * steps as f64 * f64::EPSILON, "{D}D mass {m}: m V off by {error:e} over {steps} steps");
    }
}
#[test]
fn a_free_chain_sets_itself_moving_at_a_speed_inverse_to_its_mass() {
    self_propulsion::<2>();
    self_propulsion::<3>();
}
