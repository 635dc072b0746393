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
pub use prepare::{
    CompressionStop, Interval, LawReadingName, LawSection, PhaseStop, Plan, Prepared, PreparedPhase, SceneLaw, kinds,
    prepare, prepare_with,
};
pub use presets::{Material, material, materials};
pub use resolve::resolve;
pub use rules::{Extensions, Rule, RuleRegistry, RuleSite, acts_on, kind_named, rule_params};
pub use strict_json::parse_strict_json;

/// The JSON Schema of the scene format for the paper's law, with no rules'
/// parameters ([`schema_with`] adds a program's rules, or another law).
pub fn schema() -> serde_json::Value {
    schema_with(&Extensions::<tessera_mechanics::PaperLaw>::default())
}

/// The JSON Schema of the scenes a program reads: the scene format with the
/// law's own `law` section and pair overrides, and a rule entry's `params`
/// checked against the parameters of the rule it names, for every rule
/// `extensions` knows.
///
/// ```
/// let schema = tessera_scene::schema();
/// let pair = &schema["$defs"]["PairEntry"]["properties"];
/// assert!(pair["influence_radius"].is_object(), "the paper law's overrides");
/// assert!(schema["properties"]["law"]["properties"]["reading"].is_object());
/// ```
pub fn schema_with<L: SceneLaw>(extensions: &Extensions<L>) -> serde_json::Value {
    use serde_json::{Value, json};
    let mut schema = serde_json::to_value(schemars::schema_for!(Scene)).unwrap_or_default();
    // the definitions a law's or a rule's schema brings move to the root,
    // where its `$ref`s point
    let hoist = |mut part: Value, schema: &mut Value| {
        if let Some(Value::Object(defs)) = part.as_object_mut().and_then(|p| p.remove("$defs"))
            && let Some(root) = schema.get_mut("$defs").and_then(Value::as_object_mut)
        {
            root.extend(defs);
        }
        if let Some(p) = part.as_object_mut() {
            p.remove("$schema");
            p.remove("title");
        }
        part
    };
    let section = hoist(serde_json::to_value(schemars::schema_for!(L::Section)).unwrap_or_default(), &mut schema);
    if let Some(law) = schema.pointer_mut("/properties/law") {
        let description = law.get("description").cloned();
        *law = section;
        if let (Some(d), Some(o)) = (description, law.as_object_mut()) {
            o.insert("description".into(), d);
        }
    }
    let overrides = hoist(serde_json::to_value(schemars::schema_for!(L::Override)).unwrap_or_default(), &mut schema);
    if let Some(entry) = schema.pointer_mut("/$defs/PairEntry").and_then(Value::as_object_mut) {
        if let (Some(Value::Object(props)), Some(Value::Object(own))) =
            (entry.get_mut("properties"), overrides.get("properties"))
        {
            props.extend(own.clone());
        }
        entry.insert("additionalProperties".into(), Value::Bool(false));
    }
    let mut variants = Vec::new();
    for (name, params) in extensions.rules.schemas() {
        let params = hoist(params, &mut schema);
        variants.push(json!({
            "properties": {"rule": {"const": name}, "params": params},
            "required": ["rule"],
        }));
    }
    if !variants.is_empty()
        && let Some(entry) = schema.pointer_mut("/$defs/RuleEntry").and_then(Value::as_object_mut)
    {
        entry.insert("oneOf".into(), Value::Array(variants));
    }
    schema
}
