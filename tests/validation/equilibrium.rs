//! Case 7: two same-kind particles released from contact come to rest at
//! `alpha_eq = (F^a / (k^r sqrt(R*)))^(2/3)`, where attraction balances Hertz.
//! Mass is chosen for critical damping of the pair at equilibrium,
//! `m = beta^2 / (2 k_eq)` with `k_eq = 1.5 F^a / alpha_eq`, so it settles fast.
//! Tolerance: 1e-6 relative once the residual force is below 1e-9 F^a (the
//! residual maps to an overlap error of 1e-9 / 1.5 relative); the notes' golden
//! values, printed to 4 digits, to 5e-4.

use tessera::prelude::*;

use crate::common::{along_x, kind, registry, relative};

fn settle<const D: usize>(edit: impl FnOnce(&mut KindParams), golden: f64) {
    let mut k = kind("X", edit);
    let e_star = 1.0 / (2.0 * k.compliance());
    let r_star = k.radius / 2.0;
    let alpha_eq = (k.attraction_force / (4.0 / 3.0 * e_star * r_star.sqrt())).powf(2.0 / 3.0);
    assert!(relative(alpha_eq, golden) < 5e-4, "alpha_eq {alpha_eq:e} vs {golden:e}");
    let k_eq = 1.5 * k.attraction_force / alpha_eq;
    k.mass = k.drag * k.drag / (2.0 * k_eq);
    let fa = k.attraction_force;
    let diameter = 2.0 * k.radius;
    let mut b =
        SimBuilder::<D>::new().kinds(registry(vec![k])).interactions(InteractionSpec::all_pairs(&["X"])).threads(1);
    b.add_particle(ParticleSpec::new(KindId(0), Vector::zeros()));
    b.add_particle(ParticleSpec::new(KindId(0), along_x(diameter)));
    let mut sim = b.build().unwrap();
    for _ in 0..200_000 {
        sim.step().unwrap();
        let residual = sim.last_forces()[0].total.norm();
        if residual < 1e-9 * fa && sim.clock().step > 10 {
            let x = sim.positions();
            let alpha = diameter - (x[1] - x[0]).norm();
            assert!(relative(alpha, alpha_eq) < 1e-6, "{D}D alpha {alpha:e} vs {alpha_eq:e}");
            return;
        }
    }
    panic!("{D}D pair did not settle");
}

fn table2(name: &'static str) -> impl FnOnce(&mut KindParams) {
    move |k: &mut KindParams| {
        let paper = KindRegistry::paper();
        let mut p = paper.get(paper.id(name).unwrap()).clone();
        p.name = "X".into();
        *k = p;
    }
}

#[test]
fn pair_equilibrium_overlaps() {
    settle::<2>(table2("M"), 1.191e-9);
    settle::<3>(table2("M"), 1.191e-9);
    settle::<2>(table2("N"), 1.004e-7);
    settle::<3>(table2("N"), 1.004e-7);
    let table4 = |k: &mut KindParams| {
        k.youngs_modulus = 1e3;
        k.attraction_force = 2.5e-12;
    };
    settle::<2>(table4, 3.985e-8);
    settle::<3>(table4, 3.985e-8);
}
