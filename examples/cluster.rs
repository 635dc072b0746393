//! A small cluster of cytoplasm particles inside a membrane ring (2D) or shell
//! (3D), built through the public API and relaxed under the paper's law.
//!
//! Run: `cargo run --release --example cluster`

use rand::{RngExt, SeedableRng};
use tessera::prelude::*;

/// Builds and relaxes one cluster in `D` dimensions; prints what happened.
fn run<const D: usize>(seed: u64) -> Result<(), Box<dyn std::error::Error>> {
    let mut kinds = KindRegistry::paper();
    // Table 4's round-cell set: softer, less cohesive cytoplasm, lighter drag.
    let c = kinds.id("C").ok_or("no kind C")?;
    let mut cytoplasm = kinds.get(c).clone();
    cytoplasm.youngs_modulus = 1.0e3;
    cytoplasm.attraction_force = 2.5e-12;
    cytoplasm.drag = 0.002;
    kinds.update(c, cytoplasm)?;
    let m = kinds.id("M").ok_or("no kind M")?;

    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut builder = SimBuilder::<D>::new().kinds(kinds).track_contact_force(true);
    let cell = CellId(0);
    let radius = 2.0 * MICROMETRE;
    // membrane: a ring (2D) or a Fibonacci sphere (3D) at 0.3 um spacing
    let shell: Vec<Vector<D>> = if D == 2 {
        let n = (2.0 * std::f64::consts::PI * radius / (0.3 * MICROMETRE)).round() as usize;
        (0..n)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                Vector::<D>::from_fn(|d, _| radius * if d == 0 { a.cos() } else { a.sin() })
            })
            .collect()
    } else {
        let n = (4.0 * std::f64::consts::PI * radius * radius / (0.3 * MICROMETRE).powi(2)).round() as usize;
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|k| {
                let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
                let (s, a) = ((1.0 - z * z).sqrt(), golden * k as f64);
                let unit = [s * a.cos(), s * a.sin(), z];
                Vector::<D>::from_fn(|d, _| radius * unit[d])
            })
            .collect()
    };
    for x in &shell {
        builder.add_particle(ParticleSpec::new(m, *x).in_cell(cell));
    }
    // cytoplasm: random points inside, radius 0.25 um +- 30 %
    let inner = radius - 0.4 * MICROMETRE;
    let fill = if D == 2 { 40 } else { 150 };
    let mut placed = 0;
    while placed < fill {
        let x = Vector::<D>::from_fn(|_, _| (2.0 * rng.random::<f64>() - 1.0) * inner);
        if x.norm() < inner {
            let r = 0.25 * MICROMETRE * (1.0 + 0.3 * (2.0 * rng.random::<f64>() - 1.0));
            builder.add_particle(ParticleSpec::new(c, x).with_radius(r).in_cell(cell));
            placed += 1;
        }
    }
    let mut sim = builder.build()?;
    println!(
        "{D}D cluster: {} particles, dt = {:.3e} s (critical {:.3e} s, set by {})",
        shell.len() + fill,
        sim.dt(),
        sim.critical_step().dt,
        sim.critical_step_source()
    );
    let steps = 2000;
    sim.run_steps(steps)?;
    let x = sim.positions();
    let centre = x.iter().fold(Vector::<D>::zeros(), |a, b| a + b) / x.len() as f64;
    let gyration = (x.iter().map(|p| (p - centre).norm_squared()).sum::<f64>() / x.len() as f64).sqrt();
    let speed = sim.particles().iter().map(|p| p.velocity.norm()).fold(0.0, f64::max);
    println!(
        "  after {steps} steps ({:.3e} s): radius of gyration {:.3} um, fastest particle {:.3e} m/s, {} neighbour-list rebuilds",
        sim.clock().time,
        gyration / MICROMETRE,
        speed,
        sim.neighbour_rebuilds()
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run::<2>(1)?;
    run::<3>(1)?;
    Ok(())
}
