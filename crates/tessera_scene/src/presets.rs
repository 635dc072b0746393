//! Named parameter sets from the paper's Tables 2-4 and figure captions, so that
//! a scene names the set it uses instead of copying numbers by hand.
//!
//! Each set is a list of per-kind edits, applied in order on top of the scene's
//! base kinds. Where a table is ambiguous the reading is recorded with the set
//! (and in `docs/scene-format.md`).

use crate::KindEntry;

/// One named set.
#[derive(Clone, Debug)]
pub struct Material {
    /// The name a scene uses.
    pub name: &'static str,
    /// Where the numbers come from, and the reading taken.
    pub source: &'static str,
    /// Per-kind edits.
    pub edits: Vec<(&'static str, KindEntry)>,
}

fn edit(e: f64, force: Option<f64>, stiffness: Option<f64>, drag: Option<f64>) -> KindEntry {
    KindEntry {
        youngs_modulus: Some(e),
        attraction_force: force,
        attraction_stiffness: stiffness,
        drag,
        ..KindEntry::default()
    }
}

/// Table 2 for M, C, NM and N.
fn table2() -> Material {
    let kind = |radius: f64, force: f64, e: f64| KindEntry {
        radius: Some(radius),
        attraction_force: Some(force),
        influence_radius: Some(2e-6),
        attraction_stiffness: Some(1e-8),
        youngs_modulus: Some(e),
        poisson_ratio: Some(0.5),
        drag: Some(0.05),
        ..KindEntry::default()
    };
    Material {
        name: "table2",
        source: "Table 2 (basic model parameters) for M, C, NM and N",
        edits: vec![
            ("M", kind(0.15e-6, 1e-10, 1e7)),
            ("C", kind(0.25e-6, 5e-11, 1e3)),
            ("NM", kind(0.15e-6, 1e-10, 1e7)),
            ("N", kind(0.25e-6, 5e-11, 5e3)),
        ],
    }
}

/// Table 3: E_N = E_NM, F_N^a, k_NM^a, and beta for the nucleus particles (N
/// and NM). F_N^a and beta_N are applied to NM as well as N, as the header
/// pairs E_N with E_NM: with E_NM at 1 kPa, Table 2's F_NM^a = 1e-10 N would
/// let neighbouring NM particles overlap by more than their diameter, and the
/// nuclear membrane bunches and tears (docs/experiments/nucleus_fig5.md).
fn table3(name: &'static str, e_kpa: f64, force: f64, stiffness: f64, drag: f64) -> Material {
    let e = e_kpa * 1e3;
    Material {
        name,
        source: "Table 3 (nucleus calibration); F_N^a and beta_N applied to N and NM",
        edits: vec![
            ("N", edit(e, Some(force), None, Some(drag))),
            ("NM", edit(e, Some(force), Some(stiffness), Some(drag))),
        ],
    }
}

/// Table 4, one column: E_C = E_M (the header's reading), F_C^a, F_M^a,
/// k_M^a = k_NM^a, E_N = E_NM (as Table 3 pairs them), and beta for all four kinds.
fn table4(name: &'static str, e_c_kpa: f64, f_c: f64, f_m: f64, k_m: f64, e_n_kpa: f64, drag: f64) -> Material {
    let (e_c, e_n) = (e_c_kpa * 1e3, e_n_kpa * 1e3);
    Material {
        name,
        source: "Table 4 (cell calibration): E_M = E_C as its header reads, E_NM = E_N as in Table 3, beta for M, C, NM, N",
        edits: vec![
            ("C", edit(e_c, Some(f_c), None, Some(drag))),
            ("M", edit(e_c, Some(f_m), Some(k_m), Some(drag))),
            ("NM", edit(e_n, None, Some(k_m), Some(drag))),
            ("N", edit(e_n, None, None, Some(drag))),
        ],
    }
}

/// Every named set.
pub fn materials() -> Vec<Material> {
    let mut fig7 = table4("fig7", 2.5, 5e-12, 1e-10, 1e-8, 25.0, 0.003);
    fig7.source =
        "Fig 7 (spread cell): E_C = E_M = 2.5 kPa, E_N = 25 kPa; other values from Table 4's spread upper limit";
    let mut fig8 = table4("fig8", 1.0, 2.5e-12, 5e-11, 5e-9, 25.0, 0.002);
    fig8.source =
        "Fig 8 (round cell): E_C = E_M = 1.0 kPa, E_N = 25 kPa; other values from Table 4's round upper limit";
    vec![
        table2(),
        table3("table3_E1kPa", 1.0, 5e-12, 1e-8, 0.003),
        table3("table3_E5kPa", 5.0, 5e-12, 1e-8, 0.003),
        table3("table3_E30kPa", 30.0, 2.5e-11, 5e-8, 0.01),
        table4("table4_spread_E1kPa", 1.0, 2.5e-12, 5e-11, 5e-9, 1.0, 0.002),
        table4("table4_spread_E2.25kPa", 2.25, 5e-12, 1e-10, 1e-8, 25.0, 0.003),
        table4("table4_round_E0.1kPa", 0.1, 5e-13, 1e-11, 1e-9, 1.0, 0.001),
        table4("table4_round_E1.5kPa", 1.5, 2.5e-12, 5e-11, 5e-9, 25.0, 0.002),
        fig7,
        fig8,
    ]
}

/// The set called `name`.
pub fn material(name: &str) -> Option<Material> {
    materials().into_iter().find(|m| m.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        let all = materials();
        for m in &all {
            assert_eq!(all.iter().filter(|o| o.name == m.name).count(), 1, "{}", m.name);
            assert!(material(m.name).is_some());
        }
        assert!(material("table5").is_none());
    }

    #[test]
    fn table4_round_upper_limit_values() {
        let m = material("table4_round_E1.5kPa").unwrap();
        let c = &m.edits.iter().find(|(k, _)| *k == "C").unwrap().1;
        assert_eq!((c.youngs_modulus, c.attraction_force, c.drag), (Some(1500.0), Some(2.5e-12), Some(0.002)));
        let n = &m.edits.iter().find(|(k, _)| *k == "N").unwrap().1;
        assert_eq!(n.youngs_modulus, Some(25e3));
    }
}
