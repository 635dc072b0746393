//! Case 8: the Verlet list with skin finds, at every step of a moving system, the
//! same interacting pairs as an O(N^2) search, and the same forces (1e-12
//! relative: the sums differ only in the order of terms), for skins 0, 0.05 and
//! 0.25 um, mixed radii, blank kind pairs, in 2D and 3D.

use rand::{RngExt, SeedableRng};
use tessera::mechanics::{InteractionTable, table::Relation};
use tessera::prelude::*;

use crate::common::{kind, registry};

fn kinds() -> KindRegistry {
    let base = |name: &str| {
        kind(name, move |k| {
            k.attraction_force = 1e-12;
            k.attraction_stiffness = 1e-9;
            k.influence_radius = 0.5e-6;
            k.drag = 1e-9; // tiny drag, so that n_I is counted
            k.mass = 1e-7;
        })
    };
    registry(vec![base("A"), base("B")])
}

fn spec() -> InteractionSpec<PaperOverride> {
    // B-B is blank
    InteractionSpec { pairs: Vec::new() }.with_pair("A", "A").with_pair("A", "B")
}

fn moving_system<const D: usize>(skin: f64, seed: u64) {
    let n = 800;
    let side = if D == 2 { 14e-6 } else { 5e-6 };
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut b = SimBuilder::<D>::new()
        .kinds(kinds())
        .interactions(spec())
        .skin(skin)
        .threads(2)
        .guard(Guard { max_step_fraction: 10.0 })
        .time_step(TimeStepPolicy::auto(0.2));
    for i in 0..n {
        let x = Vector::<D>::from_fn(|_, _| rng.random::<f64>() * side);
        let r = 0.25e-6 * (0.7 + 0.6 * rng.random::<f64>());
        b.add_particle(ParticleSpec::new(KindId((i % 2) as u16), x).with_radius(r));
    }
    let mut sim = b.build().unwrap();
    // random velocities of ~0.01 um per step
    let dt = sim.dt();
    let velocities: Vec<Vector<D>> =
        (0..n).map(|_| Vector::from_fn(|_, _| (rng.random::<f64>() - 0.5) * 2e-8 / dt)).collect();
    {
        let world = sim.world_mut();
        let mut q = world.query::<(&Particle, &mut Velocity<D>)>();
        for (p, mut v) in q.iter_mut(world) {
            v.0 = velocities[p.0.0 as usize];
        }
    }
    let law = PaperLaw::default();
    let table = InteractionTable::build(&law, &kinds(), &spec()).unwrap();
    for _ in 0..15 {
        let before = sim.particles();
        sim.step().unwrap();
        let forces = sim.last_forces();
        for (i, p) in before.iter().enumerate() {
            let (mut count, mut force, mut scale) = (0u32, Vector::<D>::zeros(), 0.0f64);
            for (j, q) in before.iter().enumerate() {
                let Some(c) = table.get(p.kind, q.kind, Relation::OtherCell) else { continue };
                let d = q.position - p.position;
                let r = d.norm();
                let alpha = p.radius + q.radius - r;
                if i == j || alpha < -law.range(c) {
                    continue;
                }
                let f = law.force(c, alpha, p.radius * q.radius / (p.radius + q.radius));
                force += d / r * f;
                scale += f.abs();
                count += 1;
            }
            assert_eq!(forces[i].neighbours, count, "{D}D skin {skin}: particle {i}");
            assert!((forces[i].pair - force).norm() <= 1e-12 * scale.max(1e-30), "{D}D skin {skin}: particle {i}");
        }
    }
    assert!(sim.neighbour_rebuilds() > 1, "the motion must trigger rebuilds");
}

#[test]
fn verlet_list_matches_brute_force_while_moving_2d() {
    for (skin, seed) in [(0.0, 1), (0.05e-6, 2), (0.25e-6, 3)] {
        moving_system::<2>(skin, seed);
    }
}

#[test]
fn verlet_list_matches_brute_force_while_moving_3d() {
    for (skin, seed) in [(0.0, 4), (0.05e-6, 5), (0.25e-6, 6)] {
        moving_system::<3>(skin, seed);
    }
}

/// Two B particles in range (B-B is blank) feel nothing; once one becomes A, the
/// list is rebuilt for the new pair range and the A-B pair is found. A scene at
/// rest keeps the list it was built with.
#[test]
fn kind_change_rebuilds_and_rest_does_not() {
    let mut b = SimBuilder::<2>::new().kinds(kinds()).interactions(spec()).time_step(TimeStepPolicy::fixed(1e-6));
    b.add_particle(ParticleSpec::new(KindId(1), Vector::<2>::new(0.0, 0.0)));
    b.add_particle(ParticleSpec::new(KindId(1), Vector::<2>::new(0.7e-6, 0.0)));
    let mut sim = b.build().unwrap();
    sim.run_steps(3).unwrap();
    assert_eq!(sim.neighbour_rebuilds(), 1, "particles at rest keep the list built at set-up");
    assert_eq!(sim.last_forces()[0].pair, Vector::<2>::zeros(), "B-B is blank");
    {
        let world = sim.world_mut();
        let mut q = world.query::<(&Particle, &mut Kind)>();
        for (p, mut k) in q.iter_mut(world) {
            if p.0 == ParticleId(0) {
                k.0 = KindId(0);
            }
        }
    }
    sim.step().unwrap();
    assert_eq!(sim.neighbour_rebuilds(), 2, "a kind change rebuilds the list");
    // inside delta (gap 0.2 um of 0.5 um): attraction towards the partner
    assert!(sim.last_forces()[0].pair.x > 0.0, "the A-B pair attracts after the change");
}
