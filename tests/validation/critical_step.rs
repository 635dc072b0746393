//! Case 9: the critical-step estimator.
//! (a) A Hertz pair of kinds with different masses, at the overlap cap: the
//!     estimator equals `(2/w)(sqrt(1 + xi^2) - xi)` with `k = 1.5 k^r sqrt(R*)
//!     sqrt(alpha_max)`, the reduced mass and the pair's damping (1e-12).
//! (b) Packed clusters of springs with random masses: the estimate lies below
//!     the stability limit found by bisection, and above 0.3 x it (not uselessly small).

use rand::{RngExt, SeedableRng};
use tessera::prelude::*;

use crate::common::{LinearSpring, kind, registry, relative, spring_builder};

fn hertz_pair<const D: usize>() {
    let a = kind("A", |k| {
        k.attraction_stiffness = 0.0;
        k.youngs_modulus = 2e3;
        k.mass = 2e-7;
        k.drag = 0.01;
    });
    let b = kind("B", |k| {
        k.attraction_stiffness = 0.0;
        k.radius = 0.15e-6;
        k.youngs_modulus = 1e4;
        k.mass = 5e-8;
        k.drag = 0.002;
    });
    let (ka, kb) = (a.clone(), b.clone());
    let mut builder = SimBuilder::<D>::new()
        .kinds(registry(vec![a, b]))
        .interactions(InteractionSpec { pairs: Vec::new() }.with_pair("A", "B"))
        .threads(1);
    builder.add_particle(ParticleSpec::new(KindId(0), Vector::zeros()));
    builder.add_particle(ParticleSpec::new(KindId(1), Vector::from_fn(|d, _| if d == 0 { 20e-6 } else { 0.0 })));
    let sim = builder.build().unwrap();

    let kr = 4.0 / 3.0 / (ka.compliance() + kb.compliance());
    let r_star = ka.radius * kb.radius / (ka.radius + kb.radius);
    let alpha_max = TimeStepPolicy::default().overlap_cap * ka.radius.min(kb.radius);
    let k = 1.5 * kr * r_star.sqrt() * alpha_max.sqrt();
    let m_star = ka.mass * kb.mass / (ka.mass + kb.mass);
    let omega = (k / m_star).sqrt();
    let xi = (ka.drag / ka.mass + kb.drag / kb.mass) / (2.0 * omega);
    // (2/w)(sqrt(1 + xi^2) - xi), written as 2 / (w (sqrt(1 + xi^2) + xi)) to avoid cancellation at large xi
    let theory = 2.0 / (omega * ((1.0 + xi * xi).sqrt() + xi));
    assert!(relative(sim.critical_step().dt, theory) < 1e-12, "{} vs {theory}", sim.critical_step().dt);
}

#[test]
fn hertz_pair_estimate_is_exact() {
    hertz_pair::<2>();
    hertz_pair::<3>();
}

/// A lattice patch of springs at rest (triangular in 2D, fcc in 3D, nearest
/// neighbours only), random masses 1 or 3 and a small random perturbation: a
/// linear system whose stability limit bisection finds sharply.
fn packed<const D: usize>(seed: u64, dt: Option<f64>) -> Sim<D, LinearSpring> {
    packed_builder::<D>(seed, dt).build().unwrap()
}

fn packed_builder<const D: usize>(seed: u64, dt: Option<f64>) -> SimBuilder<D, LinearSpring> {
    let spring = |name: &str, mass: f64| {
        kind(name, move |k| {
            k.radius = 0.5;
            k.mass = mass;
            k.drag = 0.0;
            k.attraction_stiffness = 1.0;
            k.influence_radius = 0.3;
        })
    };
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let policy = match dt {
        Some(dt) => TimeStepPolicy { allow_above_critical: true, ..TimeStepPolicy::fixed(dt) },
        None => TimeStepPolicy::auto(1.0),
    };
    let mut b =
        spring_builder::<D>(registry(vec![spring("L", 1.0), spring("H", 3.0)]), &[("L", "L"), ("L", "H"), ("H", "H")])
            .time_step(policy);
    let n = 4i32;
    for i in -n..=n {
        for j in -n..=n {
            for k in if D == 2 { 0..=0 } else { -n..=n } {
                let site = if D == 2 {
                    [i as f64 + 0.5 * j as f64, j as f64 * 3f64.sqrt() / 2.0, 0.0]
                } else if (i + j + k) % 2 == 0 {
                    [i as f64 / 2f64.sqrt(), j as f64 / 2f64.sqrt(), k as f64 / 2f64.sqrt()]
                } else {
                    continue;
                };
                if site.iter().map(|c| c * c).sum::<f64>() > (n as f64 * 0.8).powi(2) {
                    continue;
                }
                let x = Vector::<D>::from_fn(|d, _| site[d] + (rng.random::<f64>() - 0.5) * 1e-3);
                let heavy = rng.random::<f64>() < 0.5;
                b.add_particle(ParticleSpec::new(KindId(heavy as u16), x));
            }
        }
    }
    b
}

fn stable<const D: usize>(seed: u64, dt: f64) -> bool {
    let mut sim = packed::<D>(seed, Some(dt));
    sim.run_steps(4000).is_ok()
}

fn bisection<const D: usize>() {
    for seed in 1..=3 {
        let estimate = packed::<D>(seed, None).critical_step().dt;
        let (mut lo, mut hi) = (0.1 * estimate, 20.0 * estimate);
        assert!(stable::<D>(seed, lo) && !stable::<D>(seed, hi));
        for _ in 0..12 {
            let mid = 0.5 * (lo + hi);
            if stable::<D>(seed, mid) { lo = mid } else { hi = mid }
        }
        assert!(estimate <= hi, "{D}D seed {seed}: estimate {estimate} above the limit in [{lo}, {hi}]");
        assert!(estimate >= 0.3 * lo, "{D}D seed {seed}: estimate {estimate} below 0.3 x the limit {lo}");
    }
}

/// A step the guard stops leaves the state of the step before it, whether the
/// components are copied back every step (a user's system runs in the step)
/// or only when read (nothing does): the same bits as a run stopped just
/// before the failing step, and nothing non-finite.
#[test]
fn a_failed_step_leaves_the_last_good_state() {
    fn looks() {}
    for watched in [false, true] {
        let build = || {
            let estimate = packed::<2>(1, None).critical_step().dt;
            let mut b = packed_builder::<2>(1, Some(20.0 * estimate));
            if watched {
                b.add_systems(TesseraSet::Observe, looks);
            }
            b.build().unwrap()
        };
        let mut failed = build();
        let Err(SimError::Unstable(e)) = failed.run_steps(4000) else { panic!("20x the critical step must fail") };
        let mut before = build();
        before.run_steps(e.step).unwrap();
        let state = failed.particles();
        assert_eq!(state, before.particles(), "watched = {watched}, failed at step {}", e.step);
        assert!(state.iter().all(|p| p.position.iter().chain(p.velocity.iter()).all(|c| c.is_finite())));
        assert_eq!(failed.clock(), before.clock());
    }
}

#[test]
fn estimate_brackets_the_bisected_limit() {
    bisection::<2>();
    bisection::<3>();
}

/// A kind "A" of contacts alone: no attraction, no drag.
fn undamped_hertz() -> KindParams {
    kind("A", |k| {
        k.attraction_stiffness = 0.0;
        k.attraction_force = 0.0;
        k.drag = 0.0;
        k.medium_drag = 0.0;
    })
}

/// The adaptive step: dt = safety x the configuration estimate with every
/// listed overlap deepened by the skin. Two equal undamped Hertz particles
/// overlapping by `alpha0`: each particle's Gershgorin bound is `2k/m`, so the
/// step is the pair's exact limit `sqrt(2m/k)` with `k = 1.5 k^r sqrt(R*)
/// sqrt(alpha0 + skin)` (1e-12). Below the overlap cap the automatic step
/// assumes, the adaptive step is longer by `((cap R) / (alpha0 + skin))^(1/4)`.
#[test]
fn adaptive_step_follows_the_contacts_with_the_skin_as_margin() {
    let a = undamped_hertz();
    let (r, m, skin) = (a.radius, a.mass, 0.01e-6);
    let pair = |alpha0: f64, step: TimeStep| {
        let mut builder = SimBuilder::<2>::new()
            .kinds(registry(vec![a.clone()]))
            .interactions(InteractionSpec { pairs: Vec::new() }.with_pair("A", "A"))
            .skin(skin)
            .time_step(TimeStepPolicy { step, ..TimeStepPolicy::default() })
            .threads(1);
        builder.add_particle(ParticleSpec::new(KindId(0), Vector::zeros()));
        builder.add_particle(ParticleSpec::new(KindId(0), Vector::<2>::new(2.0 * r - alpha0, 0.0)));
        builder.build().unwrap().dt()
    };
    let kr = 4.0 / 3.0 / (2.0 * a.compliance());
    let limit = |alpha: f64| (2.0 * m / (1.5 * kr * (0.5 * r).sqrt() * alpha.sqrt())).sqrt();
    for alpha0 in [0.005e-6, 0.02e-6] {
        let adaptive = pair(alpha0, TimeStep::Adaptive { safety: 1.0 });
        assert!(relative(adaptive, limit(alpha0 + skin)) < 1e-12, "{adaptive} vs {}", limit(alpha0 + skin));
        let auto = pair(alpha0, TimeStep::Auto { safety: 1.0 });
        let cap = TimeStepPolicy::default().overlap_cap * r;
        let longer = (cap / (alpha0 + skin)).powf(0.25);
        assert!(relative(adaptive / auto, longer) < 1e-12, "{} vs {longer}", adaptive / auto);
    }
}

/// The re-check at a rebuild stops a fixed step that the contacts outgrow.
/// Six undamped Hertz particles close in on a seventh, all apart at first:
/// the set-up estimate is then the pair estimate at the overlap cap (0.2 R,
/// one contact). A particle with six contacts at overlap alpha has the
/// Gershgorin bound 2 sqrt(m / (12 k(alpha))) against the pair's
/// 2 sqrt(m / (2 k_cap)), so at 0.9 times the set-up estimate the bound falls
/// below the step once k(alpha) > k_cap / (6 x 0.81), at alpha > cap / 23.6
/// = 0.0085 R, far shallower than the cap. The ring starts with gaps of 0.1 R
/// to the centre and would close in to some 0.05 R; its particles move a few
/// hundredths of a radius a step, so the skin of a hundredth of a radius
/// rebuilds the list every step or two of the approach. The halt names
/// the time step, the centre and one of its partners, while every overlap
/// is shallower than the cap, and leaves nothing non-finite.
#[test]
fn a_fixed_step_the_contacts_outgrow_halts_at_the_re_check() {
    let a = undamped_hertz();
    let (r, m) = (a.radius, a.mass);
    let kr = 4.0 / 3.0 / (2.0 * a.compliance());
    // the speed whose kinetic energy is the Hertz energy 0.4 kr sqrt(R*) alpha^2.5 at 0.05 R
    let v = (2.0 * 0.4 * kr * (0.5 * r).sqrt() * (0.05 * r).powf(2.5) / m).sqrt();
    let flower = |step: TimeStep| {
        let mut builder = SimBuilder::<2>::new()
            .kinds(registry(vec![a.clone()]))
            .interactions(InteractionSpec { pairs: Vec::new() }.with_pair("A", "A"))
            .skin(0.01 * r)
            .time_step(TimeStepPolicy { step, ..TimeStepPolicy::default() })
            .threads(1);
        builder.add_particle(ParticleSpec::new(KindId(0), Vector::zeros()));
        for k in 0..6 {
            let angle = k as f64 * std::f64::consts::PI / 3.0;
            let out = Vector::<2>::new(angle.cos(), angle.sin());
            builder.add_particle(ParticleSpec::new(KindId(0), out * (2.1 * r)).with_velocity(-out * v));
        }
        builder.build().unwrap()
    };
    let estimate = flower(TimeStep::Auto { safety: 1.0 }).dt();
    let dt = 0.9 * estimate;
    let mut sim = flower(TimeStep::Fixed { dt });
    let Err(SimError::Unstable(e)) = sim.run_steps(100_000) else { panic!("the contacts outgrow the step") };
    assert_eq!(e.quantity, InstabilityQuantity::TimeStep, "{e}");
    assert_eq!(e.value, dt, "{e}");
    assert!(e.limit < dt, "{e}");
    assert_eq!(e.particle.0, 0, "the centre, with six contacts, sets the bound: {e}");
    assert!(e.partner.is_some_and(|p| (1..=6).contains(&p.0)), "one of its partners: {e}");
    let state = sim.particles();
    assert!(state.iter().all(|p| p.position.iter().chain(p.velocity.iter()).all(|c| c.is_finite())));
    let centre = state.iter().find(|p| p.id.0 == 0).unwrap().position;
    let deepest =
        state.iter().filter(|p| p.id.0 != 0).map(|p| 2.0 * r - (p.position - centre).norm()).fold(0.0, f64::max);
    assert!(deepest > 0.0085 * r && deepest < 0.2 * r, "deepest overlap {} R", deepest / r);
}
