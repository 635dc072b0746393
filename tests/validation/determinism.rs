//! The same scene on 1 and 2 threads gives bit-identical positions after 1000
//! steps: every particle sums its neighbours in a fixed order and every
//! reduction runs over fixed chunks in a fixed order.

use rand::{RngExt, SeedableRng};
use tessera::prelude::*;

/// A moving, colliding mixture of M and C in three cells between a floor and a
/// descending plate.
pub fn scene<const D: usize>(threads: usize, integrator: Integrator) -> Sim<D, PaperLaw> {
    let mut kinds = KindRegistry::paper();
    let c = kinds.id("C").unwrap();
    let mut soft = kinds.get(c).clone();
    soft.attraction_force = 2.5e-12;
    soft.drag = 0.002;
    kinds.update(c, soft).unwrap();
    let (m, p) = (kinds.id("M").unwrap(), kinds.id("P").unwrap());
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
    let mut b = SimBuilder::<D>::new().kinds(kinds).threads(threads).integrator(integrator).track_contact_force(true);
    let n = if D == 2 { 2500 } else { 2200 };
    let side = if D == 2 { 20e-6 } else { 6e-6 };
    for i in 0..n {
        let x = Vector::<D>::from_fn(|_, _| rng.random::<f64>() * side);
        let kind = if i % 5 == 0 { m } else { c };
        let r = 0.2e-6 * (0.7 + 0.6 * rng.random::<f64>());
        b.add_particle(ParticleSpec::new(kind, x).with_radius(r).in_cell(CellId((i % 3) as u64)));
    }
    let up = Vector::<D>::from_fn(|d, _| if d == 1 { 1.0 } else { 0.0 });
    b.add_wall(Wall::fixed("floor", p, up, Vector::zeros()));
    b.add_wall(Wall::fixed("plate", p, -up, up * side).moving(-up * 1e-3));
    b.build().unwrap()
}

fn identical<const D: usize>() {
    let (mut one, mut two) = (scene::<D>(1, Integrator::PaperVerlet), scene::<D>(2, Integrator::PaperVerlet));
    assert_eq!(one.dt(), two.dt());
    one.run_steps(1000).unwrap();
    two.run_steps(1000).unwrap();
    let (a, b) = (one.positions(), two.positions());
    assert!(a.iter().zip(&b).all(|(x, y)| x.iter().zip(y.iter()).all(|(p, q)| p.to_bits() == q.to_bits())));
    let (ra, rb) = (one.wall_reactions(), two.wall_reactions());
    assert!(
        ra.iter().zip(rb).all(|(x, y)| x.total().iter().zip(y.total().iter()).all(|(p, q)| p.to_bits() == q.to_bits()))
    );
    assert!(one.neighbour_rebuilds() > 1);
}

#[test]
fn bit_identical_on_one_and_two_threads_2d() {
    identical::<2>();
}

#[test]
fn bit_identical_on_one_and_two_threads_3d() {
    identical::<3>();
}
