//! Case 4: stability of Verlet with lagged-velocity damping. One degree of
//! freedom, m = k = 1, c = 2 xi (a particle on a spring to a fixed anchor, whose
//! relative drag with the anchor is `-beta v`). Theory:
//! `dt_crit = (2/w)(sqrt(1 + xi^2) - xi)` = 2, 1.80998, 0.82843, 0.09975.
//! The estimator must give it to 1e-12; runs at 0.99 x stay bounded, runs at
//! 1.01 x diverge within 2e4 steps (the +-1 % bracket: at +-1 % the growth or
//! decay per step is clearly resolved in that many steps).

use tessera::prelude::*;

use crate::common::{LinearSpring, along_x, body_and_anchor, relative, spring_builder};

fn damped<const D: usize>(xi: f64, dt: Option<f64>) -> Sim<D, LinearSpring> {
    let kinds = body_and_anchor(2.0 * xi);
    let (b_id, a_id) = (kinds.id("B").unwrap(), kinds.id("A").unwrap());
    let policy = match dt {
        Some(dt) => TimeStepPolicy { allow_above_critical: true, ..TimeStepPolicy::fixed(dt) },
        None => TimeStepPolicy::auto(1.0),
    };
    let mut b = spring_builder::<D>(kinds, &[("A", "B")]).time_step(policy);
    b.add_particle(ParticleSpec::new(a_id, Vector::zeros()));
    b.add_particle(ParticleSpec::new(b_id, along_x(1.0 + 1e-3)));
    b.build().unwrap()
}

fn largest_excursion<const D: usize>(sim: &mut Sim<D, LinearSpring>, steps: u64) -> Option<f64> {
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        if sim.step().is_err() {
            return None;
        }
        worst = worst.max((sim.positions()[1][0] - 1.0).abs());
    }
    Some(worst)
}

fn bracket<const D: usize>() {
    for (xi, theory) in
        [(0.0, 2.0), (0.1, 1.809_975_124_224_178), (1.0, 0.828_427_124_746_190), (10.0, 0.099_751_242_241_779)]
    {
        let estimate = damped::<D>(xi, None).critical_step().dt;
        assert!(relative(estimate, theory) < 1e-12, "xi {xi}: estimator {estimate} vs {theory}");
        let below = largest_excursion(&mut damped::<D>(xi, Some(0.99 * theory)), 20_000);
        assert!(below.is_some_and(|u| u < 0.1), "xi {xi}: 0.99 x critical must stay bounded, got {below:?}");
        let above = largest_excursion(&mut damped::<D>(xi, Some(1.01 * theory)), 20_000);
        assert!(above.is_none_or(|u| u > 1.0), "xi {xi}: 1.01 x critical must diverge, got {above:?}");
    }
}

#[test]
fn lagged_damping_bracket_2d() {
    bracket::<2>();
}

#[test]
fn lagged_damping_bracket_3d() {
    bracket::<3>();
}
