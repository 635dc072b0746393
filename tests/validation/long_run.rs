//! A long run at the extremes of duration: a million velocity-Verlet steps of
//! a linear oscillator (a particle on a spring to a fixed anchor, w dt = 0.1),
//! through the whole engine (ECS world, schedule, neighbour list, integrator).
//!
//! Theory: velocity Verlet conserves `E~ = v^2/2 + w^2 x^2 (1 - (w dt)^2 / 4) / 2`
//! exactly for a harmonic oscillator (v the synchronous velocity, x the
//! displacement), so the energy `E = v^2/2 + w^2 x^2 / 2` never drifts: it stays
//! in the band `[E~, E~ / (1 - (w dt)^2 / 4)]`, a relative width of 2.5e-3 at
//! w dt = 0.1, however long the run.
//!
//! Tolerance: E~ constant to 1e-9 relative after 1e6 steps. Each step rounds
//! at about 1e-16 relative; 1e6 steps of independent errors accumulate to
//! about 1e-13, and even errors all of one sign to 1e-10. A secular drift of
//! the size a first-order scheme makes (dt^2 per step, 1e-2 over the run)
//! would fail by seven orders.

use tessera::prelude::*;

use crate::common::{LinearSpring, along_x, body_and_anchor, spring_builder};

const STEPS: u64 = 1_000_000;
const OMEGA_DT: f64 = 0.1;
/// Amplitude, m (the spring acts within 0.5 m of contact).
const A: f64 = 1e-3;

fn oscillator() -> Sim<2, LinearSpring> {
    // k = m = 1 (body_and_anchor): w = 1 rad/s
    let kinds = body_and_anchor(0.0);
    let (body, anchor) = (kinds.id("B").unwrap(), kinds.id("A").unwrap());
    let mut b = spring_builder::<2>(kinds, &[("A", "B")])
        .time_step(TimeStepPolicy::fixed(OMEGA_DT))
        .integrator(Integrator::VelocityVerlet);
    b.add_particle(ParticleSpec::new(anchor, Vector::zeros()));
    b.add_particle(ParticleSpec::new(body, along_x(1.0 + A)));
    b.build().unwrap()
}

#[test]
fn a_million_steps_keep_the_energy_in_its_band() {
    let mut sim = oscillator();
    let h = OMEGA_DT;
    // the stored velocity is the half-step one, v_{n+1/2}; the synchronous
    // velocity adds the half kick of the new force, -x h / 2
    let state = |sim: &mut Sim<2, LinearSpring>| {
        let p = &sim.particles()[1];
        let x = p.position[0] - 1.0;
        (x, p.velocity[0] - x * h / 2.0)
    };
    let modified = |(x, v): (f64, f64)| 0.5 * v * v + 0.5 * x * x * (1.0 - h * h / 4.0);
    let energy = |(x, v): (f64, f64)| 0.5 * v * v + 0.5 * x * x;
    sim.step().unwrap();
    let reference = modified(state(&mut sim));
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut worst_drift: f64 = 0.0;
    for n in 2..=STEPS {
        sim.step().unwrap();
        // reading the state every step costs more than the step: sample
        if n % 97 == 0 || n == STEPS {
            let s = state(&mut sim);
            worst_drift = worst_drift.max((modified(s) - reference).abs() / reference);
            let e = energy(s) / reference;
            (low, high) = (low.min(e), high.max(e));
        }
    }
    assert!(worst_drift < 1e-9, "the modified energy drifted by {worst_drift:e}");
    let band = 1.0 / (1.0 - h * h / 4.0);
    assert!(low >= 1.0 - 1e-9 && high <= band + 1e-9, "energy in [{low}, {high}], theory [1, {band}]");
    // and the band is reached: the samples cover the whole phase
    assert!(high > 1.0 + 0.99 * (band - 1.0), "{high}");
    assert_eq!(sim.clock().step, STEPS);
}
