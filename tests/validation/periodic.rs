//! A periodic box: a pair that overlaps across a face of the box moves exactly as
//! the same pair in the middle of it (the minimum image is exact), and a box too
//! small for the interaction range is refused with the field that says so.

use tessera::prelude::*;

/// Two overlapping C particles 0.45 um apart along x, the first at `x0`, in a
/// periodic box of side 20 um; returns their positions after 2000 steps, made
/// relative to the first particle's start and brought back into the box.
fn pair_at(x0: f64) -> Vec<Vector<2>> {
    let kinds = KindRegistry::paper();
    let c = kinds.id("C").unwrap();
    let side = 20e-6;
    let boundary = Boundary::Periodic { origin: Vector::<2>::zeros(), lengths: Vector::<2>::new(side, side) };
    let mut b = SimBuilder::<2>::new().threads(1).boundary(boundary).time_step(TimeStepPolicy::fixed(1e-7));
    b.add_particle(ParticleSpec::new(c, Vector::<2>::new(x0, 10e-6)));
    b.add_particle(ParticleSpec::new(c, Vector::<2>::new(x0 + 0.45e-6, 10e-6)));
    let mut sim = b.build().unwrap();
    sim.run_steps(2000).unwrap();
    let start = Vector::<2>::new(x0, 10e-6);
    sim.positions().into_iter().map(|x| boundary.separation(x - start)).collect()
}

#[test]
fn a_pair_across_the_boundary_moves_as_a_pair_inside() {
    let inside = pair_at(5e-6);
    // the second particle starts at 19.9 + 0.45 = 20.35 um: past the face, at 0.35 um by its image
    let across = pair_at(19.9e-6);
    for (a, b) in inside.iter().zip(&across) {
        // the same arithmetic on shifted coordinates: equal to the rounding of
        // positions near 20 um (an ulp is 3.4e-21 m) accumulated over 2000 steps
        assert!((a - b).norm() < 1e-17, "{a:?} vs {b:?}");
    }
    // and they did interact: their distance changed (Table 2's F^a pulls them closer)
    let moved = (inside[1][0] - inside[0][0] - 0.45e-6).abs();
    assert!(moved > 1e-13, "moved by {moved} m");
}

#[test]
fn a_box_shorter_than_twice_the_reach_is_refused() {
    let kinds = KindRegistry::paper();
    let c = kinds.id("C").unwrap();
    // C reaches 2 radii + delta (2 um) + skin: a 4 um box is too small
    let boundary = Boundary::Periodic { origin: Vector::<2>::zeros(), lengths: Vector::<2>::new(4e-6, 40e-6) };
    let mut b = SimBuilder::<2>::new().threads(1).boundary(boundary);
    b.add_particle(ParticleSpec::new(c, Vector::<2>::new(1e-6, 1e-6)));
    let Err(e) = b.build() else { panic!("a 4 um box is too small") };
    let e = e.to_string();
    assert!(e.starts_with("boundary.lengths[0]"), "{e}");
}
