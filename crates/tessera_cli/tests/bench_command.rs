//! `tessera bench`: the benchmark kit's last-line format, and its errors.

use tessera_cli::{BenchOptions, bench};

fn options(workload: &str, n: usize) -> BenchOptions {
    BenchOptions { workload: workload.to_string(), n, steps: 20, threads: 1 }
}

#[test]
fn a_small_run_prints_the_kits_last_line() {
    let report = bench(&options("long-attraction", 1000)).unwrap();
    let lines = report.lines();
    let last = lines.last().unwrap();
    let fields: Vec<(&str, f64)> = last
        .split(' ')
        .map(|kv| {
            let (k, v) = kv.split_once('=').unwrap();
            (k, v.parse().unwrap())
        })
        .collect();
    assert_eq!(fields.iter().map(|f| f.0).collect::<Vec<_>>(), ["particle_steps_per_s", "pair_evals_per_s"]);
    assert!(fields.iter().all(|f| f.1 > 0.0 && f.1.is_finite()));
    // the kit's lattice at the kit's density: about 128 neighbours within the W2 cutoff
    assert!((report.neighbours.0 - 127.8).abs() < 3.0, "{:?}", report.neighbours);
    assert!(lines[0].starts_with("stage_share ") && lines[0].contains("forces="), "{}", lines[0]);
}

#[test]
fn the_state_digest_is_the_same_on_one_thread_and_two_and_tells_runs_apart() {
    let one = bench(&options("hertz-short", 1000)).unwrap();
    let two = bench(&BenchOptions { threads: 2, ..options("hertz-short", 1000) }).unwrap();
    let longer = bench(&BenchOptions { steps: 21, ..options("hertz-short", 1000) }).unwrap();
    assert_eq!(one.digest, two.digest, "the same numbers on any thread count");
    assert_ne!(one.digest, longer.digest, "one more step moves the particles");
    assert!(one.lines()[1].contains(&format!("state_digest={:016x}", one.digest)), "{}", one.lines()[1]);
}

/// The bundled Fig 10a layer in its compression phase: its 15,180 particles
/// as built, about 10.5 listed neighbours each, the kit's last line, its
/// simulated time, and the same bits on one thread and two.
#[test]
fn the_bundled_tissue_is_a_workload_of_its_own() {
    let tissue = |threads| bench(&BenchOptions { workload: "epithelium".into(), n: 0, steps: 5, threads }).unwrap();
    let (one, two) = (tissue(1), tissue(2));
    assert_eq!(one.n, 15_180);
    assert!((one.listed - 10.5).abs() < 0.5, "{}", one.listed);
    assert_eq!(one.digest, two.digest, "the same numbers on any thread count");
    let lines = one.lines();
    assert!(lines[2].starts_with("particle_steps_per_s=") && lines[2].contains(" pair_evals_per_s="), "{}", lines[2]);
    // five steps at masses x100 of the layer's step, 1.6e-3 s (tessera check)
    let simulated = one.simulated.unwrap();
    assert!((simulated / 5.0 - 1.6e-3).abs() < 0.1e-3, "{simulated}");
    assert!(lines[1].contains(" sim_seconds_per_s="), "{}", lines[1]);
}

#[test]
fn bad_workloads_and_sizes_are_bad_input() {
    for (w, n, names) in [("hertz-long", 1000, "WORKLOAD"), ("hertz-short", 1001, "--n"), ("hertz-short", 0, "--n")] {
        let e = bench(&options(w, n)).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        assert!(e.to_string().starts_with(names), "{e}");
    }
}

/// A size no machine holds is refused before anything is allocated (Linux,
/// where the available memory is known).
#[cfg(target_os = "linux")]
#[test]
fn a_size_past_the_machines_memory_is_bad_input() {
    let e = bench(&options("hertz-short", 1 << 50)).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().starts_with("--n: 1125899906842624 particles need about"), "{e}");
}
