//! The rule registry: the names a scene may use in `rules`, each with the
//! function that reads its parameters and installs it into a simulation.

use serde::de::DeserializeOwned;
use tessera_core::{KindId, KindRegistry};
use tessera_sim::{RuleWhen, SimBuilder};

use crate::SceneError;

/// Installs one rule: reads `params` (errors name fields below `path`) and adds
/// the rule's systems to `builder`.
pub type InstallRule<const D: usize> = std::sync::Arc<
    dyn Fn(&serde_json::Value, &str, RuleWhen, &KindRegistry, &mut SimBuilder<D>) -> Result<(), SceneError>
        + Send
        + Sync,
>;

/// Installs a rule from its typed parameters.
pub type InstallTyped<const D: usize, P> = fn(
    builder: &mut SimBuilder<D>,
    params: &P,
    path: &str,
    when: RuleWhen,
    kinds: &KindRegistry,
) -> Result<(), SceneError>;

/// Rules by name.
///
/// ```
/// use tessera_scene::RuleRegistry;
/// let mut rules = RuleRegistry::<2>::default();
/// #[derive(serde::Deserialize)]
/// struct Nothing {}
/// rules.register("nothing", |_: &mut tessera_sim::SimBuilder<2>, _: &Nothing, _: &str, _, _: &_| Ok(()));
/// assert_eq!(rules.names(), vec!["nothing"]);
/// ```
pub struct RuleRegistry<const D: usize> {
    rules: Vec<(&'static str, InstallRule<D>)>,
}

impl<const D: usize> Default for RuleRegistry<D> {
    fn default() -> Self {
        Self { rules: Vec::new() }
    }
}

impl<const D: usize> RuleRegistry<D> {
    /// Registers the rule `name`: its parameters are read as `P` (errors name
    /// the field), then `install` adds it. A later registration of the same
    /// name wins.
    pub fn register<P: DeserializeOwned + 'static>(
        &mut self,
        name: &'static str,
        install: InstallTyped<D, P>,
    ) -> &mut Self {
        let install: InstallRule<D> = std::sync::Arc::new(move |params, path, when, kinds, builder| {
            let params: P = rule_params(params, path)?;
            install(builder, &params, path, when, kinds)
        });
        self.rules.retain(|(n, _)| *n != name);
        self.rules.push((name, install));
        self
    }

    /// The registered names, in registration order.
    pub fn names(&self) -> Vec<&'static str> {
        self.rules.iter().map(|(n, _)| *n).collect()
    }

    /// The installer of `name`.
    pub fn get(&self, name: &str) -> Option<InstallRule<D>> {
        self.rules.iter().find(|(n, _)| *n == name).map(|(_, f)| f.clone())
    }
}

/// Reads a rule's parameters, naming the failing field below `path`.
///
/// ```
/// #[derive(Debug, serde::Deserialize)]
/// #[serde(deny_unknown_fields)]
/// struct P { rate: f64 }
/// let e = tessera_scene::rule_params::<P>(&serde_json::json!({"rate": "fast"}), "rules[0].params").unwrap_err();
/// assert!(e.to_string().starts_with("rules[0].params.rate: invalid type"));
/// ```
pub fn rule_params<P: DeserializeOwned>(params: &serde_json::Value, path: &str) -> Result<P, SceneError> {
    serde_path_to_error::deserialize::<_, P>(params.clone()).map_err(|e| {
        let inner = e.path().to_string();
        let full = if inner == "." { path.to_string() } else { format!("{path}.{inner}") };
        SceneError::message(full, e.into_inner().to_string())
    })
}

/// Checks that a rule narrowed to some kinds (`rules[i].kinds`) still acts on
/// `kind`, which its parameter at `field` named `name`.
///
/// ```
/// use tessera_core::KindId;
/// use tessera_sim::RuleWhen;
/// let when = RuleWhen { kinds: vec![KindId(0)], ..RuleWhen::default() };
/// assert!(tessera_scene::acts_on(&when, KindId(0), "rules[0].params.from", "M").is_ok());
/// let e = tessera_scene::acts_on(&when, KindId(1), "rules[0].params.from", "C").unwrap_err();
/// assert!(e.to_string().starts_with("rules[0].params.from"));
/// ```
pub fn acts_on(when: &RuleWhen, kind: KindId, field: &str, name: &str) -> Result<(), SceneError> {
    if when.acts_on(kind) {
        Ok(())
    } else {
        Err(SceneError::new(field, format!("{name:?}"), "is not among the rule's kinds: the rule would never act"))
    }
}

/// The kind a rule's parameter at `field` names.
///
/// ```
/// let kinds = tessera_core::KindRegistry::paper();
/// assert_eq!(tessera_scene::kind_named(&kinds, "p.from", "M").unwrap(), kinds.id("M").unwrap());
/// let e = tessera_scene::kind_named(&kinds, "rules[0].params.to", "Q").unwrap_err();
/// assert_eq!(e.to_string(), "rules[0].params.to: names no kind, got \"Q\"");
/// ```
pub fn kind_named(kinds: &KindRegistry, field: &str, name: &str) -> Result<KindId, SceneError> {
    kinds.id(name).ok_or_else(|| SceneError::new(field, format!("{name:?}"), "names no kind"))
}
