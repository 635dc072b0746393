//! A wall's reaction force equals minus the sum of the forces it exerts on the
//! particles, contact and drag parts alike (1e-12 relative: the same terms,
//! summed in another order).

use rand::{RngExt, SeedableRng};
use tessera::prelude::*;

use crate::common::{kind, registry};

fn balance<const D: usize>() {
    // membrane particles that interact only with the plates, so every pair force is a wall force
    let membrane = kind("M", |k| {
        k.radius = 0.15e-6;
        k.youngs_modulus = 1e5;
        k.drag = 0.01;
        k.attraction_stiffness = 1e-8;
        k.influence_radius = 0.5e-6;
    });
    let plate = kind("P", |k| {
        k.youngs_modulus = f64::INFINITY;
        k.attraction_stiffness = 1e-9;
        k.attraction_force = 0.0;
        k.influence_radius = 0.0;
        k.fixed = true;
    });
    let spec = InteractionSpec { pairs: Vec::new() }.with_pair("M", "P");
    let mut b = SimBuilder::<D>::new().kinds(registry(vec![membrane, plate])).interactions(spec).threads(2);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    let height = 1.0e-6;
    for _ in 0..3000 {
        let mut x = Vector::<D>::from_fn(|_, _| rng.random::<f64>() * 20e-6);
        x[1] = 0.1e-6 + rng.random::<f64>() * (height - 0.2e-6);
        let v = Vector::<D>::from_fn(|_, _| (rng.random::<f64>() - 0.5) * 1e-6);
        b.add_particle(ParticleSpec::new(KindId(0), x).with_velocity(v));
    }
    let up = Vector::<D>::from_fn(|d, _| if d == 1 { 1.0 } else { 0.0 });
    b.add_wall(Wall::fixed("floor", KindId(1), up, Vector::zeros()));
    b.add_wall(Wall::fixed("plate", KindId(1), -up, up * height).moving(-up * 1e-4));
    let mut sim = b.build().unwrap();
    for _ in 0..50 {
        sim.step().unwrap();
    }
    let forces = sim.last_forces();
    let (pair, drag) =
        forces.iter().fold((Vector::<D>::zeros(), Vector::<D>::zeros()), |(p, d), f| (p + f.pair, d + f.drag));
    let reactions = sim.wall_reactions();
    let (contact, wall_drag) =
        reactions.iter().fold((Vector::<D>::zeros(), Vector::<D>::zeros()), |(c, d), r| (c + r.contact, d + r.drag));
    let scale: f64 = forces.iter().map(|f| f.pair.norm() + f.drag.norm()).sum();
    assert!(pair.norm() > 0.0 && drag.norm() > 0.0);
    assert!((contact + pair).norm() <= 1e-12 * scale, "{D}D contact {:e}", (contact + pair).norm());
    assert!((wall_drag + drag).norm() <= 1e-12 * scale, "{D}D drag {:e}", (wall_drag + drag).norm());
}

#[test]
fn wall_reaction_balances_the_forces_on_the_particles() {
    balance::<2>();
    balance::<3>();
}
