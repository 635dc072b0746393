//! Case 6: conservation without drag. Twenty particles of one kind (reciprocal
//! pairs: equal F^a and delta), a range far larger than the cluster so that no
//! pair crosses the cut-off, beta = 0.
//!
//! Particles start at least 1 um apart and the runs end before any pair touches:
//! the Hertz branch's onset (force ~ alpha^1.5, whose second derivative is
//! singular at contact) would limit the order, as notes/science.md section 3.1 says.
//!
//! Expected: sum F = 0 to round-off (<= 1e-12 sum |F|), total momentum constant
//! (<= 1e-12 of sum |p|), and the energy error of the central-difference energy
//! second order in dt: halving dt divides it by 4 +- 0.5. Velocity Verlet: the
//! paper's Verlet starts with a full kick (`x_{-1} = x_0 - v_0 dt`), which shifts
//! the initial velocity by `a_0 dt / 2` and makes its energy error first order.

use rand::{RngExt, SeedableRng};
use tessera::mechanics::{InteractionTable, table::Relation};
use tessera::prelude::*;

use crate::common::{kind, registry};

fn body() -> KindParams {
    kind("C", |k| {
        k.drag = 0.0;
        k.influence_radius = 50e-6;
        k.attraction_force = 5e-12;
        k.attraction_stiffness = 1e-11;
        k.mass = 1e-9;
    })
}

fn cluster<const D: usize>(dt: Option<f64>) -> Sim<D, PaperLaw> {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(6);
    let kinds = registry(vec![body()]);
    let policy = dt.map_or(TimeStepPolicy::auto(0.1), TimeStepPolicy::fixed);
    let mut b = SimBuilder::<D>::new()
        .kinds(kinds)
        .interactions(InteractionSpec::all_pairs(&["C"]))
        .time_step(policy)
        .integrator(Integrator::VelocityVerlet)
        .threads(1);
    // the cluster swings by several radii per period: a stable motion the default guard would flag
    b = b.guard(Guard { max_step_fraction: 10.0 });
    let mut placed: Vec<Vector<D>> = Vec::new();
    while placed.len() < 20 {
        let x = Vector::<D>::from_fn(|_, _| rng.random::<f64>() * 8e-6);
        if placed.iter().all(|y| (x - y).norm() > 1.5e-6) {
            let v = Vector::<D>::from_fn(|_, _| (rng.random::<f64>() - 0.5) * 1e-7);
            b.add_particle(ParticleSpec::new(KindId(0), x).with_velocity(v));
            placed.push(x);
        }
    }
    b.build().unwrap()
}

fn potential<const D: usize>(x: &[Vector<D>], r: &[f64]) -> f64 {
    let law = PaperLaw::default();
    let kinds = registry(vec![body()]);
    let table = InteractionTable::build(&law, &kinds, &InteractionSpec::all_pairs(&["C"])).unwrap();
    let c = table.get(KindId(0), KindId(0), Relation::OtherCell).unwrap();
    let mut u = 0.0;
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let rs = r[i] * r[j] / (r[i] + r[j]);
            u += law.potential(c, r[i] + r[j] - (x[j] - x[i]).norm(), rs);
        }
    }
    u
}

fn balance<const D: usize>() {
    let mut sim = cluster::<D>(None);
    let p0: Vector<D> = sim.particles().iter().fold(Vector::zeros(), |a, p| a + p.velocity);
    for _ in 0..2000 {
        sim.step().unwrap();
        let f = sim.last_forces();
        let sum = f.iter().fold(Vector::<D>::zeros(), |a, f| a + f.total);
        let scale: f64 = f.iter().map(|f| f.total.norm()).sum();
        assert!(sum.norm() <= 1e-12 * scale, "sum F {:e} of {scale:e}", sum.norm());
    }
    let particles = sim.particles();
    let p1: Vector<D> = particles.iter().fold(Vector::zeros(), |a, p| a + p.velocity);
    let scale: f64 = particles.iter().map(|p| p.velocity.norm()).sum();
    assert!((p1 - p0).norm() <= 1e-12 * scale, "momentum drift {:e} of {scale:e}", (p1 - p0).norm());
}

#[test]
fn forces_balance_and_momentum_is_conserved() {
    balance::<2>();
    balance::<3>();
}

fn energy_error<const D: usize>(dt: f64, duration: f64) -> f64 {
    let mut sim = cluster::<D>(Some(dt));
    let r: Vec<f64> = sim.particles().iter().map(|p| p.radius).collect();
    let mass = body().mass;
    let mut x = vec![sim.positions()];
    let steps = (duration / dt).round() as usize;
    for _ in 0..steps {
        sim.step().unwrap();
        x.push(sim.positions());
    }
    let energy = |n: usize| {
        let kinetic: f64 =
            (0..r.len()).map(|i| 0.5 * mass * ((x[n + 1][i] - x[n - 1][i]) / (2.0 * dt)).norm_squared()).sum();
        kinetic + potential(&x[n], &r)
    };
    for frame in &x {
        for i in 0..r.len() {
            for j in i + 1..r.len() {
                assert!(
                    (frame[j] - frame[i]).norm() > r[i] + r[j],
                    "pair {i}-{j} touched: the run must stay in the smooth branch"
                );
            }
        }
    }
    let e0 = energy(1);
    (2..steps).step_by(4).map(|n| (energy(n) - e0).abs()).fold(0.0, f64::max)
}

fn second_order<const D: usize>() {
    // the attraction accelerates the particles by ~0.1 m/s^2: in 2 ms they move ~0.2 um,
    // so no pair reaches contact, and dt = 20 us resolves the motion (dt / t ~ 1e-2)
    let critical = cluster::<D>(None).critical_step().dt;
    let dt = 2e-5;
    assert!(dt < 0.05 * critical);
    let duration = 2e-3;
    let ratio = energy_error::<D>(dt, duration) / energy_error::<D>(dt / 2.0, duration);
    assert!((ratio - 4.0).abs() < 0.5, "{D}D energy error ratio {ratio}");
}

#[test]
fn energy_error_is_second_order_in_dt() {
    second_order::<2>();
    second_order::<3>();
}
