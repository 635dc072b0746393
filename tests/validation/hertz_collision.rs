//! Case 2: head-on Hertz collision of two C particles (E = 1 kPa, nu = 0.5,
//! R = 0.25 um, m = 6.545e-17 kg), no attraction, no drag, v_rel = 1e-3 m/s,
//! dt = t_c / 1000, velocity Verlet.
//!
//! Theory (Johnson): delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) = 1.761e-9 m,
//! t_c = 2.9433 delta_max / v = 5.18e-6 s, restitution 1.
//! Tolerances: delta_max 1e-4 (the scheme is second order: (dt/t_c)^2 = 1e-6,
//! amplified by the contact kink); t_c 2e-3 (crossings interpolated linearly
//! between steps, a bound of one step is 1e-3); restitution 1e-4.

use tessera::prelude::*;

use crate::common::{along_x, kind, registry, relative};

fn collide<const D: usize>() {
    let mass = 6.545e-17;
    let c = kind("C", |k| {
        k.attraction_force = 0.0;
        k.attraction_stiffness = 0.0;
        k.drag = 0.0;
        k.mass = mass;
    });
    let v = 1e-3;
    let (e_star, r_star, m_star): (f64, f64, f64) = (1.0 / (2.0 * 0.75 / 1e3), 0.125e-6, mass / 2.0);
    let delta_max: f64 = (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4);
    assert!(relative(delta_max, 1.761e-9) < 3e-4);
    let t_c = 2.943_28 * delta_max / v;
    assert!(relative(t_c, 5.18e-6) < 1e-3);
    let dt = t_c / 1000.0;

    let kinds = registry(vec![c]);
    let id = kinds.id("C").unwrap();
    let gap = 0.2e-9;
    let mut b = SimBuilder::<D>::new()
        .kinds(kinds)
        .interactions(InteractionSpec::all_pairs(&["C"]))
        .integrator(Integrator::VelocityVerlet)
        .time_step(TimeStepPolicy::fixed(dt))
        .threads(1);
    b.add_particle(ParticleSpec::new(id, Vector::zeros()).with_velocity(along_x(0.5 * v)));
    b.add_particle(ParticleSpec::new(id, along_x(0.5e-6 + gap)).with_velocity(along_x(-0.5 * v)));
    let mut sim = b.build().unwrap();

    let overlap = |x: &[Vector<D>]| 0.5e-6 - (x[1] - x[0]).norm();
    let mut previous = sim.positions();
    let (mut max_overlap, mut entry, mut exit) = (0.0f64, None, None);
    let mut rel_speed_after = 0.0;
    for step in 0..4000u32 {
        sim.step().unwrap();
        let x = sim.positions();
        let (a0, a1) = (overlap(&previous), overlap(&x));
        max_overlap = max_overlap.max(a1);
        let crossing = |t0: f64| t0 + dt * a0.abs() / (a0.abs() + a1.abs());
        if a0 < 0.0 && a1 >= 0.0 {
            entry = Some(crossing(step as f64 * dt));
        }
        if a0 >= 0.0 && a1 < 0.0 {
            exit = Some(crossing(step as f64 * dt));
        }
        if exit.is_some() && step % 100 == 0 {
            rel_speed_after = ((x[1] - x[0]) - (previous[1] - previous[0])).norm() / dt;
            break;
        }
        previous = x;
    }
    let contact_time = exit.unwrap() - entry.unwrap();
    assert!(relative(max_overlap, delta_max) < 1e-4, "{D}D delta_max {max_overlap:e} vs {delta_max:e}");
    assert!(relative(contact_time, t_c) < 2e-3, "{D}D t_c {contact_time:e} vs {t_c:e}");
    assert!(relative(rel_speed_after, v) < 1e-4, "{D}D restitution {}", rel_speed_after / v);
}

#[test]
fn hertz_collision_2d() {
    collide::<2>();
}

#[test]
fn hertz_collision_3d() {
    collide::<3>();
}
