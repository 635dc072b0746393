//! A cell spreading on the basement membrane under the `paper2015` reading
//! (`docs/units.md`), against the paper's Fig 4: "Changing the adhesion force
//! spring constant and influence radius modifies the degree of spreading of a
//! cell", and "The influence radius delta_BM has a greater influence on the
//! geometry of the cell as compared to the spring constant k_BM^a".
//!
//! The cell is `examples/spread_cell.json`'s, grown slowly (1e-8 m/s for
//! 30 s, as `examples/epithelium_fig9.json` grows its cells, so that growth
//! leaves no compressed cytoplasm to relax during the spreading) and spread
//! for 200 s without `membrane_insertion`, both phases at masses x100 under
//! the implicit drag. The reduction is sound for a spreading that takes
//! minutes: the inertial time m / beta at x100 (5e-3 s) is four orders below
//! the run, and three grown cells settling on the BM reach areas within 5%
//! of each other at masses x1, x10 and x100
//! (`docs/experiments/epithelium_fig9.md`).

use std::path::Path;

mod common;

use common::{cell_columns, run_example};

/// The cell's base on the BM, its areas and its seepage at each frame:
/// (time s, BM contact m, area m^2, seepage).
fn spread(influence_radius: f64, stiffness: f64, out: &Path) -> Vec<[f64; 4]> {
    let reach = format!("interactions.pairs[0].influence_radius={influence_radius}");
    let strength = format!("interactions.pairs[0].attraction_stiffness={stiffness}");
    let sets = [
        r#"law={"reading":"paper2015"}"#,
        r#"rules=[{"rule":"growth_division","params":{"rate":1e-8,"max_membrane_strain":0.02,"targets":{"C":726,"N":37},"end_at_kind_radius":true},"every":10,"phases":["grow"]}]"#,
        r#"protocol=[{"name":"grow","mass_scale":100,"integrator":"implicit_drag","stop":{"time":30}},{"name":"spread","mass_scale":100,"integrator":"implicit_drag","stop":{"time":200}}]"#,
        r#"outputs.frames={"time":100}"#,
        &reach,
        &strength,
    ];
    run_example("spread_cell.json", out, &sets);
    cell_columns(out, ["time_s", "bm_contact_length_m", "area_m2", "seepage"])
}

/// The grid's corners of Fig 4 (`examples/spread_fig4.sweep.json`): delta_BM
/// 2 and 6 um, k_BM^a 1e-11 and 1e-10 N/m. Measured at 200 s of spreading:
/// a base of 11.5 um at (2 um, 1e-11), 17.6 um with k_BM^a ten times larger
/// and 24.4 um with delta_BM three times larger (the cells grow to 683, 643
/// and 685 C: the BM's pull, acting during growth, stops it 6% earlier at
/// the larger k_BM^a, against rises of 53% and 112% in the base). Each rise
/// must exceed 2 um (seven membrane spacings, a third of the smaller
/// measured rise), and the influence radius's must exceed the spring
/// constant's, as the caption says. The cell must hold while it spreads:
/// no particle outside its membranes, and its area within 3% from 100 s to
/// 200 s (it is 201-206 um^2, a tenth above the built ring's 177 um^2, once
/// grown).
#[test]
fn a_cell_spreads_further_with_more_bm_adhesion_and_most_with_a_longer_reach() {
    let tmp = tempfile::tempdir().unwrap();
    let mut base = Vec::new();
    for (delta, k) in [(2e-6, 1e-11), (2e-6, 1e-10), (6e-6, 1e-11)] {
        let rows = spread(delta, k, &tmp.path().join(format!("d{delta}_k{k}")));
        let (middle, last) = (rows.iter().find(|r| r[0] > 99.0).unwrap(), rows.last().unwrap());
        assert!(last[0] > 229.0, "the run ends at {} s", last[0]);
        assert!(rows.iter().all(|r| r[3] == 0.0), "delta {delta}, k {k}: seepage {rows:?}");
        let change = last[2] / middle[2] - 1.0;
        assert!(change.abs() < 0.03, "delta {delta}, k {k}: area {:.4e} -> {:.4e} m^2", middle[2], last[2]);
        base.push(last[1]);
    }
    let (stiffer, longer) = (base[1] - base[0], base[2] - base[0]);
    assert!(stiffer > 2e-6, "k_BM^a x10 spreads the base by {stiffer:e} m ({base:?})");
    assert!(longer > 2e-6, "delta_BM x3 spreads the base by {longer:e} m ({base:?})");
    assert!(longer > stiffer, "delta_BM's rise {longer:e} m is not above k_BM^a's {stiffer:e} m");
}
