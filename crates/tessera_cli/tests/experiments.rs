//! The paper's experiments, at a cost CI affords (the doc pages hold the full
//! runs and name their commands).
//!
//! Validation case 12, the nucleus calibration trends (Fig 5, Table 3): the
//! bundled nucleus compressed to 30% at each of Table 3's three columns. The
//! plates move at 2.5 um/s, ten times the paper's rate: the forces grow with
//! the rate (docs/experiments/nucleus_fig5.md measures 0.25, 1 and 2.5 um/s),
//! but the inequalities asserted here hold at every rate measured there, and
//! the run costs a tenth. The magnitude window is checked on the page, at the
//! paper's rate.

mod common;

use std::{path::Path, sync::atomic::AtomicBool};

use common::sweep_rows;

use tessera_cli::{SweepMode, SweepOptions, sweep};

fn example(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)
}

#[test]
fn nucleus_force_rises_convexly_and_orders_by_stiffness() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("nucleus.sweep.json");
    let scene = example("nucleus_compression_fig5.json");
    let text = serde_json::json!({
        "version": 1,
        "scene": scene,
        "sets": ["protocol[2].walls.plate=[0,-2.5]", "outputs.frames=null"],
        "grid": [{"path": "kinds.materials", "label": "E_N",
                  "values": [["table3_E1kPa"], ["table3_E5kPa"], ["table3_E30kPa"]]}]
    });
    std::fs::write(&file, text.to_string()).unwrap();
    let out = tmp.path().join("sweep");
    let options = SweepOptions { sweep: Some(file), mode: SweepMode::Run(out.clone()), jobs: 0, threads: 1 };
    sweep(&options, &AtomicBool::new(false)).unwrap();
    let runs = sweep_rows(&out);
    // eq 13's plate force at 10, 20 and 30% strain, per E_N (1, 5, 30 kPa)
    let force: Vec<[f64; 3]> = runs
        .iter()
        .map(|r| {
            assert_eq!(r["seepage"].parse::<f64>().unwrap(), 0.0, "{}: the nucleoplasm left its membrane", r["E_N"]);
            [10, 20, 30].map(|s| r[&format!("strain_{s}.wall.plate.force_eq13_N")].parse().unwrap())
        })
        .collect();
    for (r, f) in runs.iter().zip(&force) {
        // rises with strain, and stiffens: each 10% adds more than the last
        assert!(f[0] < f[1] && f[1] < f[2], "{}: {f:?}", r["E_N"]);
        assert!(f[1] - f[0] < f[2] - f[1], "{}: not convex {f:?}", r["E_N"]);
    }
    for s in 0..3 {
        assert!(force[0][s] < force[1][s] && force[1][s] < force[2][s], "at {}0%: {force:?}", s + 1);
    }
}
