//! The paper's experiments, at a cost CI affords (the doc pages hold the full
//! runs and name their commands).
//!
//! Validation case 12, the nucleus calibration trends (Fig 5, Table 3): the
//! bundled nucleus compressed to 30% at each of Table 3's three columns. The
//! plates move at 2.5 um/s, ten times the paper's rate: the forces grow with
//! the rate (docs/experiments/nucleus_fig5.md measures 0.25, 1 and 2.5 um/s),
//! but the inequalities asserted here hold at the paper's rate too, and the
//! run costs a tenth. The magnitude window is checked on the page, at the
//! paper's rate.
//!
//! Validation case 11, mass independence, on the same nucleus at the same
//! rate: the plate force converges at first order in the mass, and the
//! lightest run lies within case 11's 1% of the massless limit. The round
//! cell at the paper's rate is `docs/accuracy.md`'s (4 minutes a reference).
//!
//! Validation case 14, the spreading sensitivity of Fig 4, over the first
//! tenth of the spreading at three corners of the grid.

#[allow(dead_code)] // the small scene serves the other command tests
mod common;

use std::{path::Path, sync::atomic::AtomicBool};

use common::sweep_rows;

use tessera_cli::{SweepMode, SweepOptions, sweep};

fn example(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)
}

/// A row of `sweep.csv`, by column.
type Row = std::collections::BTreeMap<String, String>;

/// Sweeps the bundled scene `name` over `grid`, with `sets` applied to every
/// run; returns the rows of `sweep.csv`, in the grid's order.
fn example_sweep(name: &str, sets: &[&str], grid: serde_json::Value) -> Vec<Row> {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("example.sweep.json");
    let text = serde_json::json!({"version": 1, "scene": example(name), "sets": sets, "grid": grid});
    std::fs::write(&file, text.to_string()).unwrap();
    let out = tmp.path().join("sweep");
    let options = SweepOptions {
        sweep: Some(file),
        mode: SweepMode::Run(out.clone()),
        jobs: 0,
        threads: 1,
        progress: tessera_cli::Progress::Quiet,
    };
    sweep(&options, &AtomicBool::new(false)).unwrap();
    sweep_rows(&out)
}

/// Runs the bundled nucleus (`examples/nucleus_compression_fig5.json`) with
/// the plates at 2.5 um/s and no frames, over `grid` with the further `sets`;
/// returns each run's `sweep.csv` row and eq 13's plate force at 10, 20 and
/// 30% strain, in the grid's order, each run checked for seepage.
fn nucleus_sweep(sets: &[&str], grid: serde_json::Value) -> Vec<(Row, [f64; 3])> {
    let mut all_sets = vec!["protocol[2].walls.plate=[0,-2.5]", "outputs.frames=null"];
    all_sets.extend_from_slice(sets);
    example_sweep("nucleus_compression_fig5.json", &all_sets, grid)
        .into_iter()
        .map(|r| {
            assert_eq!(r["seepage"].parse::<f64>().unwrap(), 0.0, "{r:?}: the nucleoplasm left its membrane");
            let force = [10, 20, 30].map(|s| r[&format!("strain_{s}.wall.plate.force_eq13_N")].parse().unwrap());
            (r, force)
        })
        .collect()
}

#[test]
fn nucleus_force_rises_convexly_and_orders_by_stiffness() {
    let grid = serde_json::json!([{"path": "kinds.materials", "label": "E_N",
                                   "values": [["table3_E1kPa"], ["table3_E5kPa"], ["table3_E30kPa"]]}]);
    let (runs, force): (Vec<Row>, Vec<[f64; 3]>) = nucleus_sweep(&[], grid).into_iter().unzip();
    for (r, f) in runs.iter().zip(&force) {
        // rises with strain, and stiffens: each 10% adds more than the last
        assert!(f[0] < f[1] && f[1] < f[2], "{}: {f:?}", r["E_N"]);
        assert!(f[1] - f[0] < f[2] - f[1], "{}: not convex {f:?}", r["E_N"]);
    }
    // ordered by stiffness once the plates load the ring: at 10% the 5 and
    // 30 kPa forces are both about 0.02 nN at this rate, a thousandth of
    // their 30% values, where the ring has only begun to touch; at the
    // paper's rate the order holds at 10% too (docs/experiments/nucleus_fig5.md)
    for s in 1..3 {
        assert!(force[0][s] < force[1][s] && force[1][s] < force[2][s], "at {}0%: {force:?}", s + 1);
    }
}

/// Validation case 11 at a tenth of its cost: the nucleus seeded whole (no
/// growth, so every mass starts from the same nucleus), at masses 1e-6, 1e-7
/// (Table 2's) and 1e-8 kg, and 0.9 of the critical step (the step changes
/// the force by under 0.01%, `docs/accuracy.md`).
///
/// Quasi-statically the force is F(m) = F_0 + c m + O(m^2): the inertia the
/// plates' motion gives each particle is first order in its mass. Then
/// (F(1e-6) - F(1e-8)) / (F(1e-7) - F(1e-8)) = 0.99 / 0.09 = 11. The O(m^2)
/// term moves that ratio by a fraction of the order of the expansion's
/// parameter, which the heaviest run's relative error (F(1e-6) - F(1e-8)) /
/// F(1e-8) measures (8-30% here): that is the tolerance. From the same
/// expansion, the massless limit is F(1e-8) - (F(1e-7) - F(1e-8)) / 9, and
/// case 11 asks the lightest run to lie within 1% of it.
#[test]
fn the_plate_force_converges_at_first_order_in_the_mass() {
    let grid = serde_json::json!([{"path": ["kinds.set.N.mass", "kinds.set.NM.mass"], "label": "mass_kg",
                                   "values": [[1e-6, 1e-6], [1e-7, 1e-7], [1e-8, 1e-8]]}]);
    let sets = ["builders[0].cell.seed_fraction=1", "numerics.time_step.safety=0.9"];
    let force: Vec<[f64; 3]> = nucleus_sweep(&sets, grid).into_iter().map(|(_, f)| f).collect();
    for (s, strain) in [10, 20, 30].into_iter().enumerate() {
        let [heavy, default, light] = [force[0][s], force[1][s], force[2][s]];
        let ratio = (heavy - light) / (default - light);
        let first_order_error = ((heavy - light) / light).abs();
        assert!((ratio / 11.0 - 1.0).abs() <= first_order_error, "at {strain}%: ratio {ratio}, forces {force:?}");
        let massless = light - (default - light) / 9.0;
        assert!(((light - massless) / massless).abs() < 0.01, "at {strain}%: {light} N against the limit {massless} N");
    }
}

/// The implicit drag (`numerics.integrator = "implicit_drag"`) on the same
/// nucleus: the drag no longer bounds the step, so the mass stops being the
/// cost knob and the step becomes the accuracy knob. At 1e-10 kg the force
/// converges at first order in the step (safety 0.1 and 0.02: the error
/// shrinks 5 times), and its limit, F(0.02) - (F(0.1) - F(0.02)) / 4,
/// lies within case 11's 1% of the paper's Verlet's massless limit (the
/// lagged runs at 1e-7 and 1e-8 kg, as above). The finer run is within 1%
/// of that limit itself (0.2-0.4% measured), in under half the steps the
/// lagged 1e-8 kg run takes for its 0.1-0.2% (docs/accuracy.md measures both
/// schemes over mass and step).
#[test]
fn under_implicit_drag_the_plate_force_converges_in_the_step_to_the_same_limit() {
    let seeded = "builders[0].cell.seed_fraction=1";
    let lagged_grid = serde_json::json!([{"path": ["kinds.set.N.mass", "kinds.set.NM.mass"], "label": "mass_kg",
                                          "values": [[1e-7, 1e-7], [1e-8, 1e-8]]}]);
    let lagged = nucleus_sweep(&[seeded, "numerics.time_step.safety=0.9"], lagged_grid);
    let implicit_grid =
        serde_json::json!([{"path": "numerics.time_step.safety", "label": "safety", "values": [0.1, 0.02]}]);
    let implicit_sets =
        [seeded, "numerics.integrator=\"implicit_drag\"", "kinds.set.N.mass=1e-10", "kinds.set.NM.mass=1e-10"];
    let implicit = nucleus_sweep(&implicit_sets, implicit_grid);
    let steps = |r: &Row| r["steps"].parse::<f64>().unwrap();
    assert!(
        steps(&implicit[1].0) < 0.5 * steps(&lagged[1].0),
        "{} against {}",
        implicit[1].0["steps"],
        lagged[1].0["steps"]
    );
    for (s, strain) in [10, 20, 30].into_iter().enumerate() {
        let (default, light) = (lagged[0].1[s], lagged[1].1[s]);
        let massless = light - (default - light) / 9.0;
        let (coarse, fine) = (implicit[0].1[s], implicit[1].1[s]);
        let shrink = (coarse - massless) / (fine - massless);
        assert!(
            (3.0..8.0).contains(&shrink),
            "at {strain}%: the error shrinks {shrink} times for a step 5 times smaller"
        );
        let limit = fine - (coarse - fine) / 4.0;
        assert!(((limit - massless) / massless).abs() < 0.01, "at {strain}%: {limit} N against {massless} N");
        assert!(((fine - massless) / massless).abs() < 0.01, "at {strain}%: {fine} N against {massless} N");
    }
}

/// Validation case 14 at a tenth of its cost: the paper's cell spreading on
/// the BM (`examples/spread_cell.json` as `examples/spread_fig4_long.sweep.json`
/// runs it: masses x100 while it spreads, delta_C = delta_N = 0.5 um) for
/// 200 s instead of 2000, at three corners of Fig 4's grid. The contact length
/// grows with delta_BM (2 to 6 um at k_BM = 1e-11 N/m) and with k_BM (1e-11 to
/// 1e-10 N/m at delta_BM = 2 um), each by more than case 14's 5% dead band,
/// and no cytoplasm leaves its membrane. The dominance of delta_BM is not
/// asserted: the full runs do not find it (`docs/experiments/spread_fig4.md`).
#[test]
fn the_spreading_contact_grows_with_the_adhesions_reach_and_strength() {
    let sets = [
        "outputs.frames=null",
        "outputs.checkpoint=null",
        "outputs.images={\"phase_ends\":false}",
        "protocol[1].mass_scale=100",
        "protocol[1].stop.time=200",
        "kinds.set.C.influence_radius=0.5e-6",
        "kinds.set.N.influence_radius=0.5e-6",
    ];
    let grid = serde_json::json!([{
        "path": ["interactions.pairs[0].influence_radius", "interactions.pairs[0].attraction_stiffness"],
        "label": "delta_BM_m_k_BM_N_per_m",
        "values": [[2e-6, 1e-11], [6e-6, 1e-11], [2e-6, 1e-10]]
    }]);
    let contact: Vec<f64> = example_sweep("spread_cell.json", &sets, grid)
        .iter()
        .map(|r| {
            assert_eq!(r["seepage"].parse::<f64>().unwrap(), 0.0, "{r:?}: the cell leaked");
            r["bm_contact_length_mean_m"].parse().unwrap()
        })
        .collect();
    let [base, farther, stronger] = [contact[0], contact[1], contact[2]];
    assert!(farther > 1.05 * base, "delta_BM 2 to 6 um: {base} to {farther} m");
    assert!(stronger > 1.05 * base, "k_BM 1e-11 to 1e-10 N/m: {base} to {stronger} m");
}

/// Runs the bundled scene `name` with `sets`: 200 steps of growth (its first
/// phase), one step of each of its other `phases` (indices 1 and on), no
/// frames; returns `summary.json`'s metrics.
fn first_steps_of(name: &str, phases: usize, extra: &[&str]) -> serde_json::Value {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let mut sets: Vec<String> = vec!["protocol[0].stop={\"steps\":200}".into(), "outputs.frames=null".into()];
    sets.extend((1..phases).map(|i| format!("protocol[{i}].stop={{\"steps\":1}}")));
    sets.extend(extra.iter().map(|s| s.to_string()));
    let options = tessera_cli::RunOptions {
        scene: Some(example(name)),
        out: out.clone(),
        threads: 0,
        seed: None,
        sets,
        resume: None,
        progress: tessera_cli::Progress::Quiet,
        label: None,
    };
    tessera_cli::run(&options, &AtomicBool::new(false)).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    summary["metrics"].clone()
}

/// The bundled epithelium (Fig 10a) starts as a flat layer: every one of its
/// 20 cells on the basement membrane, no buckle, and the apical height the
/// geometry gives (ring radius 7.5 um plus the membrane particle's 0.15 um
/// above the centre, the centre 7.7 um above the BM: 15.35 um) within the
/// growth of the first 200 steps (a few nm; the later phases take a step
/// each). The full runs are the page's.
#[test]
fn the_epithelium_starts_flat_and_attached() {
    let m = first_steps_of("epithelium_fig10a.json", 4, &[]);
    assert_eq!(m["cells"], 20.0);
    assert_eq!((m["buckles"].as_f64(), m["detached_cells"].as_f64()), (Some(0.0), Some(0.0)), "{m}");
    let height = m["max_height_um"].as_f64().unwrap();
    assert!((height - 15.35).abs() < 0.05, "{height} um");
}

/// The Fig 9 layer (`examples/epithelium_fig9.json`) starts as three round
/// cells on the basement membrane: `height_over_width_mean` is 1 for a ring
/// (157 membrane particles: the extents along x and y differ by the ring's
/// sagitta between particles, 7.5 um x (1 - cos(pi/157)) = 1.5 nm, a ratio of
/// 1e-4), and the first 200 steps of growth move the membrane by a few nm.
/// The spreading itself is the page's (`docs/experiments/epithelium_fig9.md`).
#[test]
fn the_fig9_layer_starts_as_round_cells_on_the_bm() {
    let m = first_steps_of("epithelium_fig9.json", 2, &["outputs.images={\"phase_ends\":false}"]);
    assert_eq!(m["cells"], 3.0);
    assert_eq!((m["buckles"].as_f64(), m["detached_cells"].as_f64()), (Some(0.0), Some(0.0)), "{m}");
    let shape = m["height_over_width_mean"].as_f64().unwrap();
    assert!((shape - 1.0).abs() < 2e-3, "height over width {shape}");
}

/// The eight epithelium scenes of Figs 10 and 11 carry their captions'
/// adhesions: (k_BM^a N/m, delta_BM m, k_M^a N/m, delta_M m), the M-BM pair
/// and the M-M pair between cells, both read with micrometre lengths, and
/// delta_M also the membrane kind's influence radius. Transcribed from the
/// captions, with the readings `examples/epithelium_scenes.py` records:
/// Fig 10d's repeated k_M^a and its 0.1 um as delta_M, Fig 11a's and 11b's
/// second delta_BM as delta_M, and Fig 11d's missing cell-cell values as
/// 11b's strong ones. Exact: the scenes hold the decimal values.
#[test]
fn the_epithelium_scenes_carry_their_captions_adhesions() {
    let captions = [
        ("epithelium_fig10a.json", [1e-11, 0.3e-6, 5e-10, 0.2e-6]),
        ("epithelium_fig10b.json", [1e-10, 0.4e-6, 5e-10, 0.2e-6]),
        ("epithelium_fig10c.json", [1e-12, 0.2e-6, 5e-12, 0.1e-6]),
        ("epithelium_fig10d.json", [5e-10, 0.2e-6, 5e-10, 0.1e-6]),
        ("epithelium_fig11a.json", [1e-11, 0.1e-6, 1e-11, 0.1e-6]),
        ("epithelium_fig11b.json", [1e-11, 0.1e-6, 1e-9, 0.1e-6]),
        ("epithelium_fig11c.json", [1e-9, 0.3e-6, 1e-11, 0.1e-6]),
        ("epithelium_fig11d.json", [1e-9, 0.3e-6, 1e-9, 0.1e-6]),
    ];
    for (name, [k_bm, d_bm, k_m, d_m]) in captions {
        let scene: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(example(name)).unwrap()).unwrap();
        let pairs = scene["interactions"]["pairs"].as_array().unwrap();
        let pair = |kinds: [&str; 2]| pairs.iter().find(|p| p["kinds"] == serde_json::json!(kinds)).unwrap();
        let (bm, mm) = (pair(["M", "BM"]), pair(["M", "M"]));
        assert_eq!(mm["relation"], "other_cell", "{name}");
        for p in [bm, mm] {
            assert_eq!(p["attraction_units"], "micrometre_lengths", "{name}");
        }
        let read = |v: &serde_json::Value| v.as_f64().unwrap();
        let held = [
            &bm["attraction_stiffness"],
            &bm["influence_radius"],
            &mm["attraction_stiffness"],
            &mm["influence_radius"],
        ]
        .map(read);
        assert_eq!(held, [k_bm, d_bm, k_m, d_m], "{name}");
        assert_eq!(read(&scene["kinds"]["set"]["M"]["influence_radius"]), d_m, "{name}");
    }
}
