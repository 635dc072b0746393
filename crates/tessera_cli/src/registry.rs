//! The rules the `tessera` command knows by name: the four bundled with
//! Tessera. A program built on the command adds its own to these
//! ([`crate::Tessera::rule`]).

use tessera_scene::{Extensions, SceneLaw};

/// Every rule a scene run by the standard command may name, for the law `L`.
pub fn standard<L: SceneLaw>() -> Extensions<L> {
    let mut extensions = Extensions::default();
    extensions
        .rule::<growth_division::GrowthDivision>()
        .rule::<rule_template::ContactSwitch>()
        .rule::<membrane_insertion::MembraneInsertion>()
        .rule::<cell_signal::CellSignal>();
    extensions
}
