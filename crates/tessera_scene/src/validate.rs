//! The checks every part of scene preparation shares: an error naming its
//! field, finite vectors of the scene's dimension, positive numbers, output
//! intervals and kind names.

use tessera_core::{KindId, KindRegistry, Vector};

use crate::{Every, Interval, SceneError};

pub(crate) fn err(path: impl Into<String>, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
    SceneError::new(path, value, rule)
}

pub(crate) fn list(v: &[f64]) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// Reads a vector of exactly `D` finite components.
pub(crate) fn vector<const D: usize>(path: &str, v: &[f64]) -> Result<Vector<D>, SceneError> {
    if v.len() != D {
        return Err(err(path, list(v), format!("expected {D} components in a {D}D scene")));
    }
    if !v.iter().all(|c| c.is_finite()) {
        return Err(err(path, list(v), "must be finite"));
    }
    Ok(Vector::<D>::from_fn(|i, _| v[i]))
}

pub(crate) fn positive(path: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(err(path, v, "must be finite and > 0")) }
}

pub(crate) fn interval(path: &str, every: &Every) -> Result<Interval, SceneError> {
    match (every.steps, every.time) {
        (Some(0), None) => Err(err(format!("{path}.steps"), 0, "must be >= 1")),
        (Some(n), None) => Ok(Interval::Steps(n)),
        (None, Some(t)) => Ok(Interval::Time(positive(&format!("{path}.time"), t)?)),
        _ => Err(SceneError::message(path, "give exactly one of `steps` and `time`")),
    }
}

pub(crate) fn kind_id(kinds: &KindRegistry, path: &str, name: &str) -> Result<KindId, SceneError> {
    kinds.id(name).ok_or_else(|| {
        let known: Vec<_> = kinds.iter().map(|(_, k)| k.name.as_str()).collect();
        err(path, format!("{name:?}"), format!("names no kind (known: {})", known.join(", ")))
    })
}
