//! Case 3: the paper's Verlet on a linear oscillator (a particle on a spring to a
//! fixed anchor). The discrete solution is exactly `A cos(w~ n dt)` with
//! `w~ = (2/dt) asin(w dt / 2)`, stable iff `w dt < 2`.
//!
//! Tolerances: the trajectory follows the discrete cosine within 2 pi x 1e4 x 1e-10
//! = 6.3e-6 A over 1e4 periods (a frequency error of 1e-10 would accumulate that
//! phase; round-off adds ~1e-13); the energy oscillation shrinks 4 +- 0.3 times
//! when dt halves (second order).

use tessera::prelude::*;

use crate::common::{along_x, body_and_anchor, spring_builder};

/// Spring constant and mass of `body_and_anchor`.
const K: f64 = 1.0;
const M: f64 = 1.0;
const A: f64 = 1e-3;

fn oscillator<const D: usize>(dt: f64, allow: bool) -> Result<Sim<D, crate::common::LinearSpring>, BuildError> {
    let kinds = body_and_anchor(0.0);
    let (b_id, a_id) = (kinds.id("B").unwrap(), kinds.id("A").unwrap());
    let mut policy = TimeStepPolicy::fixed(dt);
    policy.allow_above_critical = allow;
    let mut b = spring_builder::<D>(kinds, &[("A", "B")]).time_step(policy);
    b.add_particle(ParticleSpec::new(a_id, Vector::zeros()));
    // start at the turning point of the discrete cosine: v_0 = -a_0 dt / 2
    let omega2 = K / M;
    b.add_particle(ParticleSpec::new(b_id, along_x(1.0 + A)).with_velocity(along_x(omega2 * A * dt / 2.0)));
    b.build()
}

fn displacement<const D: usize>(sim: &mut Sim<D, crate::common::LinearSpring>) -> f64 {
    sim.positions()[1][0] - 1.0
}

fn follows_discrete_cosine<const D: usize>(omega_dt: f64, periods: f64) {
    let dt = omega_dt / (K / M).sqrt();
    let mut sim = oscillator::<D>(dt, false).unwrap();
    let omega_tilde = 2.0 / dt * (omega_dt / 2.0).asin();
    let steps = (periods * 2.0 * std::f64::consts::PI / (omega_tilde * dt)).ceil() as u64;
    let mut worst: f64 = 0.0;
    for n in 1..=steps {
        sim.step().unwrap();
        let expected = A * (omega_tilde * n as f64 * dt).cos();
        worst = worst.max((displacement(&mut sim) - expected).abs() / A);
    }
    let tolerance = 2.0 * std::f64::consts::PI * periods * 1e-10;
    assert!(worst < tolerance, "{D}D w dt = {omega_dt}: deviation {worst:e} A over {periods} periods");
}

#[test]
fn discrete_frequency_is_exact_2d() {
    for omega_dt in [0.1, 0.5, 1.0, 1.99] {
        follows_discrete_cosine::<2>(omega_dt, 1e4);
    }
}

#[test]
fn discrete_frequency_is_exact_3d() {
    for omega_dt in [0.5, 1.99] {
        follows_discrete_cosine::<3>(omega_dt, 1e3);
    }
}

#[test]
fn above_the_limit_the_step_is_refused_or_the_guard_halts() {
    let dt = 2.01 / (K / M).sqrt();
    assert!(matches!(oscillator::<2>(dt, false), Err(BuildError::AboveCritical { .. })));
    let mut sim = oscillator::<2>(dt, true).unwrap();
    let err = sim.run_steps(10_000).unwrap_err();
    let SimError::Unstable(e) = err;
    assert_eq!(e.quantity, InstabilityQuantity::StepDisplacement);
    assert_eq!(e.particle, ParticleId(1));
    assert_eq!(e.partner, Some(ParticleId(0)));
}

fn energy_oscillation(dt: f64) -> f64 {
    let mut sim = oscillator::<2>(dt, false).unwrap();
    let steps = (20.0 / dt) as usize; // ~3 periods
    let mut u = vec![displacement(&mut sim)];
    for _ in 0..steps {
        sim.step().unwrap();
        u.push(displacement(&mut sim));
    }
    let energy = |n: usize| {
        let v = (u[n + 1] - u[n - 1]) / (2.0 * dt);
        0.5 * M * v * v + 0.5 * K * u[n] * u[n]
    };
    let e0 = energy(1);
    (2..steps).map(|n| (energy(n) - e0).abs()).fold(0.0, f64::max)
}

#[test]
fn energy_error_is_second_order() {
    let ratio = energy_oscillation(0.1) / energy_oscillation(0.05);
    assert!((ratio - 4.0).abs() < 0.3, "ratio {ratio}");
}
