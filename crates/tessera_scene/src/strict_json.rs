//! JSON read strictly: a key given twice in one object is an error that names
//! it, where `serde_json` lets the last one win silently (a scene with
//! `dimension` twice would run with the second and report errors about a
//! field the user never meant).

use std::fmt;

use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};

/// Parses `text` as JSON, refusing a key that appears twice in one object.
///
/// ```
/// let v = tessera_scene::parse_strict_json(r#"{"a": [1, {"b": 2}]}"#).unwrap();
/// assert_eq!(v["a"][1]["b"], 2);
/// let e = tessera_scene::parse_strict_json(r#"{"a": {"b": 1, "b": 2}}"#).unwrap_err();
/// assert!(e.to_string().starts_with("a.b: appears twice"));
/// ```
pub fn parse_strict_json(text: &str) -> Result<Value, serde_json::Error> {
    let mut reader = serde_json::Deserializer::from_str(text);
    let value = Strict { path: String::new() }.deserialize(&mut reader)?;
    reader.end()?;
    Ok(value)
}

/// A JSON value at `path`, built while it is read.
struct Strict {
    path: String,
}

impl Strict {
    fn child(&self, key: &str) -> Self {
        Self { path: if self.path.is_empty() { key.to_string() } else { format!("{}.{key}", self.path) } }
    }
}

impl<'de> DeserializeSeed<'de> for Strict {
    type Value = Value;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Value, D::Error> {
        deserializer.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Strict {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Value, E> {
        serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| E::custom(format!("{}: {v} is not a finite number", self.path)))
    }

    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }

    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element_seed(Strict { path: format!("{}[{}]", self.path, items.len()) })? {
            items.push(item);
        }
        Ok(Value::Array(items))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            let child = self.child(&key);
            if out.contains_key(&key) {
                return Err(de::Error::custom(format!(
                    "{}: appears twice in one object; give each key once",
                    child.path
                )));
            }
            let value = map.next_value_seed(child)?;
            out.insert(key, value);
        }
        Ok(Value::Object(out))
    }
}

#[cfg(test)]
mod tests {
    use super::parse_strict_json;

    #[test]
    fn reads_what_serde_json_reads_to_the_same_values() {
        let text = r#"{"n": -3, "u": 18446744073709551615, "x": 0.1, "e": 1e-300, "s": "a\"b", "l": [true, null, []], "o": {}}"#;
        let strict = parse_strict_json(text).unwrap();
        let loose: serde_json::Value = serde_json::from_str(text).unwrap();
        assert_eq!(strict, loose);
    }

    #[test]
    fn a_duplicate_key_is_named_by_its_path() {
        let e = parse_strict_json(r#"{"dimension": 2, "dimension": 3}"#).unwrap_err();
        assert!(e.to_string().starts_with("dimension: appears twice"), "{e}");
        let e = parse_strict_json(r#"{"walls": [{"name": "a"}, {"name": "b", "name": "c"}]}"#).unwrap_err();
        assert!(e.to_string().starts_with("walls[1].name: appears twice"), "{e}");
        assert!(parse_strict_json(r#"{"a": 1} x"#).is_err(), "trailing text");
    }
}
