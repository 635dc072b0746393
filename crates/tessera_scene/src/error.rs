//! The one error type of scene handling: a field path, the offending value and
//! the rule it breaks, printed as `path: rule, got value`.

use std::fmt;

/// A scene that cannot be run, with the field at fault.
///
/// ```
/// use tessera_scene::SceneError;
/// let e = SceneError::new("walls[1].velocity", "[1,2,3]", "expected 2 components in a 2D scene");
/// assert_eq!(e.to_string(), "walls[1].velocity: expected 2 components in a 2D scene, got [1,2,3]");
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    /// Path of the field, e.g. `walls[1].velocity` (empty for the whole file).
    pub path: String,
    /// The value found, as written (empty when the message already says it).
    pub value: String,
    /// The rule the value breaks.
    pub rule: String,
}

impl SceneError {
    /// An error at `path`.
    pub fn new(path: impl Into<String>, value: impl fmt::Display, rule: impl Into<String>) -> Self {
        Self { path: path.into(), value: value.to_string(), rule: rule.into() }
    }

    /// An error whose message already names the value (e.g. a parser's).
    pub fn message(path: impl Into<String>, rule: impl Into<String>) -> Self {
        Self { path: path.into(), value: String::new(), rule: rule.into() }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = if self.path.is_empty() { "scene" } else { &self.path };
        if self.value.is_empty() {
            write!(f, "{path}: {}", self.rule)
        } else {
            write!(f, "{path}: {}, got {}", self.rule, self.value)
        }
    }
}

impl std::error::Error for SceneError {}

impl From<tessera_core::ParameterError> for SceneError {
    fn from(e: tessera_core::ParameterError) -> Self {
        Self { path: e.field, value: e.value, rule: e.rule }
    }
}
