//! Reading a scene: JSON text, `--set` overrides on the parsed tree, then the
//! typed [`Scene`] with the failing field's path in every error.

use serde_json::Value;

use crate::{SCENE_VERSION, Scene, SceneError};

/// Parses scene text (a key given twice in one object is an error), applies
/// `PATH=VALUE` overrides in order, and reads the typed scene.
///
/// ```
/// let text = r#"{"version": 1, "dimension": 2, "protocol": [{"name": "relax", "stop": {"steps": 10}}]}"#;
/// let scene = tessera_scene::load_scene(text, &["seed=7".to_string()]).unwrap();
/// assert_eq!(scene.seed, 7);
/// let bad = tessera_scene::load_scene(text, &["dimension=\"two\"".to_string()]).unwrap_err();
/// assert!(bad.to_string().starts_with("dimension: invalid type"));
/// ```
pub fn load_scene(text: &str, sets: &[String]) -> Result<Scene, SceneError> {
    let mut value: Value = crate::parse_strict_json(text).map_err(|e| {
        SceneError::message("", format!("not valid JSON (line {}, column {}): {e}", e.line(), e.column()))
    })?;
    for assignment in sets {
        apply_set(&mut value, assignment)?;
    }
    scene_from_value(value)
}

/// Reads the typed scene from a parsed tree.
pub fn scene_from_value(value: Value) -> Result<Scene, SceneError> {
    let Value::Object(map) = &value else {
        return Err(SceneError::new("", kind_of(&value), "a scene is a JSON object"));
    };
    match map.get("version") {
        None => {
            return Err(SceneError::message("version", format!("missing; this build reads version {SCENE_VERSION}")));
        }
        Some(v) if v.as_u64() != Some(u64::from(SCENE_VERSION)) => {
            return Err(SceneError::new("version", v, format!("this build reads version {SCENE_VERSION}")));
        }
        Some(_) => {}
    }
    let scene = serde_path_to_error::deserialize::<_, Scene>(value).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        SceneError::message(path, e.into_inner().to_string())
    })?;
    check_si_lengths(&scene)?;
    Ok(scene)
}

/// The largest length a kind or pair parameter may take in a scene whose
/// geometry is in micrometres, m: above it the value was almost surely meant in
/// micrometres too.
const LARGEST_SI_LENGTH_IN_UM_SCENE: f64 = 1e-3;

/// In a `length_unit: "um"` scene, kind and pair lengths are still SI; a
/// value of a millimetre or more there is refused as a unit mistake. The
/// pairs' lengths are checked by name before the law reads them (the
/// scene is in metres by then): `influence_radius`, the paper law's.
fn check_si_lengths(scene: &Scene) -> Result<(), SceneError> {
    for (name, k) in &scene.kinds.set {
        si_length(&format!("kinds.set.{name}.radius"), k.radius, scene.length_unit)?;
        si_length(&format!("kinds.set.{name}.influence_radius"), k.influence_radius, scene.length_unit)?;
    }
    for (i, p) in scene.interactions.pairs.iter().enumerate() {
        let radius = p.overrides.get("influence_radius").and_then(Value::as_f64);
        si_length(&format!("interactions.pairs[{i}].influence_radius"), radius, scene.length_unit)?;
    }
    Ok(())
}

/// Refuses an SI length `v` at `path` of a millimetre or more in a scene
/// whose geometry is in micrometres: kind and pair parameters are SI even
/// there, and such a value is a micrometre written where metres belong.
fn si_length(path: &str, v: Option<f64>, unit: crate::LengthUnit) -> Result<(), SceneError> {
    match v {
        Some(v) if unit == crate::LengthUnit::Micrometre && v.abs() >= LARGEST_SI_LENGTH_IN_UM_SCENE => {
            Err(SceneError::new(
                path,
                v,
                format!(
                    "is {v} m: kind and pair parameters are SI (metres) even where length_unit is \"um\" (did you mean {:e}?)",
                    v * 1e-6
                ),
            ))
        }
        _ => Ok(()),
    }
}

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// One step of a `--set` path.
#[derive(Debug, PartialEq)]
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

/// Splits `walls[1].velocity` into `walls`, `1`, `velocity`.
fn parse_path(path: &str) -> Option<Vec<Step<'_>>> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty() && steps.is_empty() {
            return None;
        }
        if !key.is_empty() {
            steps.push(Step::Key(key));
        }
        while !rest.is_empty() {
            let close = rest.find(']')?;
            let index = rest.get(1..close)?.parse().ok()?;
            steps.push(Step::Index(index));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return None;
            }
        }
    }
    (!steps.is_empty()).then_some(steps)
}

/// Applies one `PATH=VALUE` override. VALUE is read as JSON, or taken as a
/// string when it is not JSON (`name=relaxed` sets the string `"relaxed"`).
/// Missing object keys along the path are created; array indices must exist.
pub fn apply_set(root: &mut Value, assignment: &str) -> Result<(), SceneError> {
    let Some((path, text)) = assignment.split_once('=') else {
        return Err(SceneError::new("--set", assignment, "expected PATH=VALUE"));
    };
    let path = path.trim();
    let steps = parse_path(path).ok_or_else(|| {
        SceneError::new("--set", path, "expected a path such as walls[1].velocity or kinds.set.C.drag")
    })?;
    let value: Value = match serde_json::from_str::<Value>(text.trim()) {
        // JSON, read again strictly: a key twice in the value is refused
        Ok(_) => crate::parse_strict_json(text.trim())
            .map_err(|e| SceneError::message(format!("--set {path}"), e.to_string()))?,
        Err(_) => Value::String(text.trim().to_string()),
    };
    let mut node = root;
    let mut walked = String::new();
    for step in &steps {
        node = match *step {
            Step::Key(key) => {
                if node.is_null() {
                    *node = Value::Object(Default::default());
                }
                let Value::Object(map) = node else {
                    return Err(SceneError::new(
                        format!("--set {path}"),
                        kind_of(node),
                        format!("{walked} is not an object"),
                    ));
                };
                walked = if walked.is_empty() { key.to_string() } else { format!("{walked}.{key}") };
                map.entry(key.to_string()).or_insert(Value::Null)
            }
            Step::Index(index) => {
                let Value::Array(items) = node else {
                    return Err(SceneError::new(
                        format!("--set {path}"),
                        kind_of(node),
                        format!("{walked} is not an array"),
                    ));
                };
                let len = items.len();
                walked = format!("{walked}[{index}]");
                items.get_mut(index).ok_or_else(|| {
                    SceneError::new(format!("--set {path}"), index, format!("index out of range ({len} elements)"))
                })?
            }
        };
    }
    *node = value;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn paths_split_into_keys_and_indices() {
        assert_eq!(
            parse_path("walls[1].velocity"),
            Some(vec![Step::Key("walls"), Step::Index(1), Step::Key("velocity")])
        );
        assert_eq!(parse_path("a[0][2]"), Some(vec![Step::Key("a"), Step::Index(0), Step::Index(2)]));
        assert_eq!(parse_path("kinds.set.C.drag").map(|s| s.len()), Some(4));
        for bad in ["", "[0]", "a[", "a[x]", "a[0]b"] {
            assert_eq!(parse_path(bad), None, "{bad}");
        }
    }

    #[test]
    fn set_replaces_creates_and_refuses() {
        let mut v = json!({"walls": [{"velocity": [0, 0]}], "seed": 1});
        apply_set(&mut v, "walls[0].velocity=[0,-0.25]").unwrap();
        apply_set(&mut v, "kinds.set.C.drag=0.002").unwrap();
        apply_set(&mut v, "name=relaxed").unwrap();
        assert_eq!(v["walls"][0]["velocity"], json!([0, -0.25]));
        assert_eq!(v["kinds"]["set"]["C"]["drag"], json!(0.002));
        assert_eq!(v["name"], json!("relaxed"));
        let e = apply_set(&mut v, "walls[3].velocity=[0,0]").unwrap_err();
        assert_eq!(e.path, "--set walls[3].velocity");
        assert!(e.rule.contains("1 elements"));
        assert!(apply_set(&mut v, "seed.x=1").is_err());
        assert!(apply_set(&mut v, "seed").is_err());
    }
}
