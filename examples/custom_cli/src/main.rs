//! `collagen_tessera`: the `tessera` command with collagen of its own.
//!
//! - Two kinds join the paper's: `COL`, a collagen fibre segment at rest
//!   (E = 1 MPa), and `COL_taut`, the same segment loaded (E = 3 MPa). They
//!   push on each other and on plates, without attraction, and move in a
//!   medium of drag 1e-4 kg/s.
//! - One rule, `stiffen` ([`stiffen`]): a `COL` particle whose contact force
//!   stays above a threshold for `persist` consecutive runs of the rule
//!   becomes `COL_taut`.
//!
//! Everything else is the command's: `run`, `check`, `sweep`, `render`,
//! `schema`, checkpoints and `--resume`.

mod stiffen;

use tessera::mechanics::{PairSpec, PaperOverride, RelationSelector};
use tessera::prelude::*;

/// A collagen kind: a cytoplasm-sized particle of Young's modulus `e` (Pa).
fn collagen(name: &str, e: f64, colour: [u8; 3]) -> KindParams {
    let paper = KindRegistry::paper();
    let cytoplasm = paper.get(paper.id("C").expect("the paper's kinds have C")).clone();
    KindParams {
        name: name.into(),
        radius: 0.25 * MICROMETRE,
        youngs_modulus: e,
        drag: 0.0,
        medium_drag: 1.0e-4,
        attraction_force: 0.0,
        attraction_stiffness: 0.0,
        influence_radius: 0.05 * MICROMETRE,
        colour,
        ..cytoplasm
    }
}

/// A pair that interacts through the mixed parameters of its kinds.
fn pair(a: &str, b: &str) -> PairSpec<PaperOverride> {
    PairSpec { a: a.into(), b: b.into(), relation: RelationSelector::Any, overrides: PaperOverride::default() }
}

fn main() -> std::process::ExitCode {
    let mut command = tessera_cli::Tessera::new();
    command
        .named("collagen_tessera")
        .kind(collagen("COL", 1.0e6, [230, 230, 200]))
        .kind(collagen("COL_taut", 3.0e6, [200, 90, 40]))
        .rule::<stiffen::Stiffen>();
    for (a, b) in [("COL", "COL"), ("COL", "COL_taut"), ("COL_taut", "COL_taut"), ("COL", "P"), ("COL_taut", "P")] {
        command.pair(pair(a, b));
    }
    command.main()
}
