//! Our W1 physics is LAMMPS's: the benchmark kit's W1 (hertz-short) at
//! N = 10000, 200 steps of velocity Verlet at dt = 0.005, against the
//! positions serial LAMMPS wrote for the same run (`tests/golden/`, made by
//! `tests/golden/make_lammps_w1.sh`).

use std::path::Path;

use tessera::core::{Boundary, Vector};
use tessera_bench::workload::{self, Workload};

const STEPS: u64 = 200;

/// `x` as the kit's data file writes it (`digits` decimals), read back.
fn as_written(x: f64, digits: usize) -> f64 {
    format!("{x:.digits$}").parse().unwrap()
}

/// The run LAMMPS makes from the kit's data file: positions with 12 decimals,
/// the box with 10, diameters with 4 and the deck's masses with 10 digits.
fn run(perturb: f64) -> Vec<Vector<2>> {
    let mut lattice = workload::lattice(10_000).unwrap();
    for p in &mut lattice.particles {
        p.1 = [as_written(p.1[0], 12), as_written(p.1[1], 12)];
    }
    lattice.lengths = [as_written(lattice.lengths[0], 10), as_written(lattice.lengths[1], 10)];
    lattice.particles[0].1[0] += perturb;
    let mut kinds = workload::kinds();
    for k in 0..workload::CLASSES {
        let id = tessera::core::KindId(k as u16);
        let mut params = kinds.get(id).clone();
        params.radius = as_written(2.0 * workload::class_radius(k), 4) / 2.0;
        params.mass = as_written(std::f64::consts::PI * params.radius * params.radius, 10);
        kinds.update(id, params).unwrap();
    }
    let b = workload::builder(Workload::HertzShort, &lattice, 1).kinds(kinds);
    let mut sim = b.build().unwrap();
    sim.run_steps(STEPS).unwrap();
    let mut particles = sim.particles();
    particles.sort_by_key(|p| p.id);
    particles.into_iter().map(|p| p.position).collect()
}

fn boundary() -> Boundary<2> {
    let l = workload::lattice(10_000).unwrap().lengths;
    Boundary::Periodic { origin: Vector::<2>::zeros(), lengths: Vector::<2>::new(l[0], l[1]) }
}

/// Largest and root-mean-square distance between two states (minimum image).
fn distance(a: &[Vector<2>], b: &[Vector<2>]) -> (f64, f64) {
    let b_box = boundary();
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| b_box.separation(x - y).norm()).collect();
    let max = d.iter().copied().fold(0.0, f64::max);
    let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
    (max, rms)
}

#[test]
fn w1_positions_match_lammps() {
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden/w1_n10000_steps200.txt");
    let text = std::fs::read_to_string(&golden).unwrap();
    let lammps: Vec<Vector<2>> = text
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            Vector::<2>::new(v[1], v[2])
        })
        .collect();
    assert_eq!(lammps.len(), 10_000);
    let ours = run(0.0);
    let (max, rms) = distance(&ours, &lammps);
    assert!(rms <= max);
    // the packing's sensitivity: a 1e-13 displacement of one particle at the start
    let perturbed = run(1e-13);
    let (spread, _) = distance(&ours, &perturbed);
    eprintln!("vs LAMMPS: max {max:e}, rms {rms:e}; a 1e-13 start perturbation grows to {spread:e}");
    // The tolerance: the two codes round differently (summation order, the
    // Hertz expression's evaluation order), by at most a few ulps of a
    // coordinate per step; at |x| <= 40 an ulp is 7.1e-15, so about 1e-14 per
    // step. The run does not amplify differences (the perturbation check below
    // shows a 1e-13 start offset ending smaller), so they add up at most
    // linearly: 200 steps x 1e-14 = 2e-12. (We measure 1.3e-13.)
    assert!(spread <= 1e-13, "the run amplifies a perturbation: {spread:e}");
    assert!(max < 2e-12, "max {max:e} against LAMMPS");
}
