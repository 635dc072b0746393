//! # tessera_scene
//!
//! Scene files: the JSON format ([`Scene`], version 1), its JSON Schema
//! ([`schema`]), named parameter sets from the paper ([`materials`]), `--set`
//! overrides ([`apply_set`]), and the path from a file to a simulation
//! ([`load_scene`], [`resolve`], [`prepare`]). Every error is a [`SceneError`]
//! naming the field path, the value and the rule.
//!
//! The path, one module each: [`load_scene`] (strict JSON, `--set`), then
//! [`resolve`] (geometry to SI, presets), then [`prepare`] (kinds, the
//! interaction matrix, the law, rules, walls and the protocol, each checked
//! once with the `validate` helpers), with the particles made by the
//! `geometry` builders.
//!
//! ```
//! let text = r#"{
//!   "version": 1, "dimension": 2, "length_unit": "um",
//!   "particles": [
//!     {"kind": "C", "position": [0, 0]},
//!     {"kind": "C", "position": [0.45, 0]}
//!   ],
//!   "protocol": [{"name": "relax", "stop": {"steps": 20}}]
//! }"#;
//! let scene = tessera_scene::resolve(tessera_scene::load_scene(text, &[]).unwrap(), None);
//! let (mut sim, plan) = tessera_scene::prepare::<2>(&scene).unwrap().build().unwrap();
//! assert_eq!(plan.particle_count, 2);
//! sim.run_steps(20).unwrap();
//! ```

mod error;
mod format;
mod geometry;
mod load;
mod prepare;
mod presets;
mod resolve;
mod rules;
mod strict_json;
mod validate;

pub use error::SceneError;
pub use format::*;
pub use geometry::MAX_PARTICLES;
pub use load::{apply_set, load_scene, scene_from_value};
pub use prepare::{CompressionStop, Interval, PhaseStop, Plan, Prepared, PreparedPhase, kinds, prepare, prepare_with};
pub use presets::{Material, material, materials};
pub use resolve::resolve;
pub use rules::{Extensions, Rule, RuleRegistry, RuleSite, acts_on, kind_named, rule_params};
pub use strict_json::parse_strict_json;

/// The JSON Schema of the scene format, for editors and `tessera schema`.
pub fn schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(Scene)).unwrap_or_default()
}

/// [`schema`], with a rule entry's `params` checked against the schema of
/// the parameters of the rule it names, for every rule `extensions` knows.
///
/// ```
/// let schema = tessera_scene::schema_with(&tessera_scene::Extensions::default());
/// assert_eq!(schema, tessera_scene::schema(), "no rules: nothing to add");
/// ```
pub fn schema_with(extensions: &Extensions) -> serde_json::Value {
    let mut schema = schema();
    let rules = extensions.rules.schemas();
    if rules.is_empty() {
        return schema;
    }
    let mut variants = Vec::new();
    for (name, mut params) in rules {
        // a rule's own definitions move to the root, where its `$ref`s point
        if let Some(serde_json::Value::Object(defs)) = params.as_object_mut().and_then(|p| p.remove("$defs"))
            && let Some(root) = schema.get_mut("$defs").and_then(serde_json::Value::as_object_mut)
        {
            root.extend(defs);
        }
        if let Some(p) = params.as_object_mut() {
            p.remove("$schema");
        }
        variants.push(serde_json::json!({
            "properties": {"rule": {"const": name}, "params": params},
            "required": ["rule"],
        }));
    }
    if let Some(entry) = schema.pointer_mut("/$defs/RuleEntry").and_then(serde_json::Value::as_object_mut) {
        entry.insert("oneOf".into(), serde_json::Value::Array(variants));
    }
    schema
}
