//! The rules the `tessera` command knows by name.

use tessera_scene::RuleRegistry;

/// Every rule a scene run by the command may name.
pub fn rules<const D: usize>() -> RuleRegistry<D> {
    let mut registry = RuleRegistry::default();
    growth_division::register(&mut registry);
    rule_template::register(&mut registry);
    membrane_insertion::register(&mut registry);
    cell_signal::register(&mut registry);
    registry
}
