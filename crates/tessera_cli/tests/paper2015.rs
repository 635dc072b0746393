//! The paper's round cell under the `paper2015` reading (`docs/units.md`),
//! over the paper's own time scale: the 18 s that its compression at
//! 0.25 um/s to 30% strain lasts. The cell is built whole
//! (`examples/round_cell_compression_fig8.json`) or grown
//! (`examples/round_cell.json`).
//!
//! Every run uses masses x10 after its first 0.2 s at the scene's masses.
//! The reduction is sound here because it changes the plate force by far
//! less than these tests allow: the same compression at the scene's masses
//! gives eq 13 forces within 1.1% of x10's at 10, 20 and 30%, the same
//! seepage and the same aspect ratio (`docs/experiments/round_cell_fig8.md`),
//! and the inertial time m/beta at x10 (5e-4 s) is four orders below the
//! 18 s of the run.

mod common;

use common::{cell_columns, run_example};

/// `cells.csv`'s rows of the one cell, one per frame: (time s, area m^2, seepage).
fn cell_rows(out: &std::path::Path) -> Vec<(f64, f64, f64)> {
    cell_columns(out, ["time_s", "area_m2", "seepage"]).into_iter().map(|[t, a, s]| (t, a, s)).collect()
}

/// Runs the bundled scene `name` with `sets`, which hold its cell from 0.2 s
/// for 18 s with frames every second, and asserts that the cell keeps its
/// area within 3% of its value at 0.2 s and every particle inside its
/// membranes at every frame.
fn holds_for_eighteen_seconds(name: &str, sets: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let mut all = sets.to_vec();
    all.push(r#"outputs.frames={"time":1.0}"#);
    let summary = run_example(name, tmp.path(), &all);
    assert_eq!(summary["status"], "done");
    let rows = cell_rows(tmp.path());
    let (_, start, _) = rows.iter().copied().find(|r| r.0 >= 0.2 - 1e-6).unwrap();
    assert!(rows.last().unwrap().0 >= 18.2 - 1e-6, "ran to {} s", rows.last().unwrap().0);
    for (t, area, seepage) in rows {
        assert!((area - start).abs() <= 0.03 * start, "t = {t} s: area {area:e} m^2 against {start:e}");
        assert_eq!(seepage, 0.0, "t = {t} s: a particle outside its membrane");
    }
}

#[test]
fn the_papers_round_cell_keeps_its_area_for_eighteen_seconds() {
    // 3%: the bound asked of a reading; the built cell keeps 0.5%
    // (176.7 -> 175.9 um^2), where the default reading loses 97% of it
    holds_for_eighteen_seconds(
        "round_cell_compression_fig8.json",
        &[r#"protocol=[{"name":"relax","stop":{"time":0.2}},{"name":"hold","mass_scale":10,"stop":{"time":18.0}}]"#],
    );
}

#[test]
fn the_grown_round_cell_keeps_its_area_for_eighteen_seconds() {
    // grown to the paper's counts, its particles back at their kind's
    // radius: +2.0% in 18 s (176.7 -> 180.3 um^2); without returning to it
    // the same cell swells by 12% (docs/units.md)
    holds_for_eighteen_seconds(
        "round_cell.json",
        &[r#"protocol[1]={"name":"relax","mass_scale":10,"stop":{"time":18.0}}"#],
    );
}

#[test]
fn the_papers_round_cell_compressed_at_the_papers_rate_stays_between_the_plates() {
    let tmp = tempfile::tempdir().unwrap();
    let masses = ["protocol[1].mass_scale=10", "protocol[2].mass_scale=10", "protocol[3].mass_scale=10"];
    let summary = run_example("round_cell_compression_fig8.json", tmp.path(), &masses);
    assert_eq!(summary["status"], "done");
    let phase = |name: &str| {
        summary["phases"].as_array().unwrap().iter().find(|p| p["name"] == name).unwrap()["metrics"].clone()
    };
    let at = |strain: u32| phase(&format!("strain_{strain}"));
    let mut last = 0.0;
    for strain in [10, 20, 30] {
        let m = at(strain);
        let metric = |key: &str| m[key].as_f64().unwrap();
        let (eq13, geometric) = (metric("wall.plate.force_eq13_N"), metric("wall.plate.force_geometric_N"));
        // between both plates: each presses on the cell
        assert!(metric("wall.plate.normal_force_N") > 0.0 && metric("wall.floor.normal_force_N") > 0.0, "{strain}%");
        // rising with strain
        assert!(eq13 > last, "{strain}%: eq 13 {eq13:e} N after {last:e} N");
        last = eq13;
        // of the order of the Hertz window (1-100 nN, notes section 2): the
        // geometric count inside it, eq 13 (2-4 times that) below 1 uN;
        // measured 21, 41, 67 nN geometric and 85, 164, 268 nN by eq 13
        assert!((1e-9..=1e-7).contains(&geometric), "{strain}%: geometric {geometric:e} N");
        assert!(eq13 < 1e-6, "{strain}%: eq 13 {eq13:e} N");
        // 2 of the 763 C and N particles measured outside at 30%, none before 20%
        assert!(metric("seepage") <= 5.0, "{strain}%: seepage {}", metric("seepage"));
    }
}
