//! What a program adds to the scenes it reads: rules by name ([`Rule`],
//! [`RuleRegistry`]), and kinds and pairs that join the `paper` base and
//! Table 1 ([`Extensions`]).

use std::{any::Any, marker::PhantomData};

use schemars::JsonSchema;
use serde::{Serialize, de::DeserializeOwned};
use tessera_core::{KindId, KindParams, KindRegistry};
use tessera_mechanics::{PairLaw, PairSpec, PaperLaw};
use tessera_sim::{RuleWhen, SimBuilder};

use crate::SceneError;

/// Where a scene installs a rule: the field of its parameters, when it runs
/// and the scene's kinds.
#[derive(Clone, Debug)]
pub struct RuleSite<'a> {
    /// The path of the rule's parameters (`rules[i].params`): an error names
    /// a field below it.
    pub path: &'a str,
    /// When the rule runs: `every`, `phases`, `kinds`.
    pub when: RuleWhen,
    /// The scene's kinds.
    pub kinds: &'a KindRegistry,
}

impl RuleSite<'_> {
    /// The path of the parameter `field`, for an error.
    pub fn field(&self, field: &str) -> String {
        format!("{}.{field}", self.path)
    }

    /// The kind the parameter `field` names.
    pub fn kind(&self, field: &str, name: &str) -> Result<KindId, SceneError> {
        kind_named(self.kinds, &self.field(field), name)
    }
}

/// An agent rule a scene names in `rules`: its name, its parameters and how
/// it installs into a simulation. One implementation serves 2D and 3D and
/// every pair law.
///
/// ```
/// use schemars::JsonSchema;
/// use serde::{Deserialize, Serialize};
/// use tessera_mechanics::PairLaw;
/// use tessera_scene::{Rule, RuleRegistry, RuleSite, SceneError};
/// use tessera_sim::SimBuilder;
///
/// /// Does nothing, every `every` steps.
/// struct Idle;
///
/// #[derive(Serialize, Deserialize, JsonSchema)]
/// #[serde(deny_unknown_fields)]
/// struct IdleParams {}
///
/// impl Rule for Idle {
///     const NAME: &'static str = "idle";
///     type Params = IdleParams;
///     fn install<const D: usize, L: PairLaw>(
///         builder: &mut SimBuilder<D, L>,
///         params: &IdleParams,
///         site: &RuleSite<'_>,
///     ) -> Result<(), SceneError> {
///         fn idle() {}
///         builder.add_rule(Self::NAME, serde_json::to_value(params).unwrap_or_default(), site.when.clone(), idle);
///         Ok(())
///     }
/// }
///
/// let mut rules = RuleRegistry::<tessera_mechanics::PaperLaw>::new();
/// rules.register::<Idle>();
/// assert_eq!(rules.names(), vec!["idle"]);
/// ```
pub trait Rule: 'static {
    /// The name scenes use.
    const NAME: &'static str;
    /// The parameters, as a scene writes them (SI units; reject unknown
    /// fields). Their JSON Schema joins the scene schema.
    type Params: Serialize + DeserializeOwned + JsonSchema;

    /// Checks `params` (errors name fields below `site.path`) and adds the
    /// rule's systems and resources to `builder`.
    fn install<const D: usize, L: PairLaw>(
        builder: &mut SimBuilder<D, L>,
        params: &Self::Params,
        site: &RuleSite<'_>,
    ) -> Result<(), SceneError>;
}

/// A rule's installer with its parameters still JSON and its builder behind
/// `Any`, so that one registry serves both dimensions.
type Installer = fn(&mut dyn Any, &serde_json::Value, &RuleSite<'_>) -> Result<(), SceneError>;

fn installer<R: Rule, const D: usize, L: PairLaw>(
    builder: &mut dyn Any,
    params: &serde_json::Value,
    site: &RuleSite<'_>,
) -> Result<(), SceneError> {
    let builder = builder.downcast_mut::<SimBuilder<D, L>>().ok_or_else(|| {
        SceneError::message(site.path, format!("rule {} was handed a builder of another law", R::NAME))
    })?;
    let params: R::Params = rule_params(params, site.path)?;
    R::install(builder, &params, site)
}

struct Registered {
    name: &'static str,
    schema: fn() -> serde_json::Value,
    in_2d: Installer,
    in_3d: Installer,
}

/// Rules by name, for simulations of the pair law `L`.
pub struct RuleRegistry<L: PairLaw = PaperLaw> {
    rules: Vec<Registered>,
    law: PhantomData<fn() -> L>,
}

impl<L: PairLaw> Default for RuleRegistry<L> {
    fn default() -> Self {
        Self { rules: Vec::new(), law: PhantomData }
    }
}

impl<L: PairLaw> RuleRegistry<L> {
    /// No rules.
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers `R` under [`Rule::NAME`]; a later registration of the same
    /// name replaces the earlier.
    pub fn register<R: Rule>(&mut self) -> &mut Self {
        self.rules.retain(|r| r.name != R::NAME);
        self.rules.push(Registered {
            name: R::NAME,
            schema: || serde_json::to_value(schemars::schema_for!(R::Params)).unwrap_or_default(),
            in_2d: installer::<R, 2, L>,
            in_3d: installer::<R, 3, L>,
        });
        self
    }

    /// The registered names, in registration order.
    pub fn names(&self) -> Vec<&'static str> {
        self.rules.iter().map(|r| r.name).collect()
    }

    /// Each rule's name with the JSON Schema of its parameters.
    pub fn schemas(&self) -> Vec<(&'static str, serde_json::Value)> {
        self.rules.iter().map(|r| (r.name, (r.schema)())).collect()
    }

    /// Installs the rule `name` into `builder` (`None` when no rule has that name).
    pub fn install<const D: usize>(
        &self,
        name: &str,
        builder: &mut SimBuilder<D, L>,
        params: &serde_json::Value,
        site: &RuleSite<'_>,
    ) -> Option<Result<(), SceneError>> {
        let rule = self.rules.iter().find(|r| r.name == name)?;
        let install = if D == 2 { rule.in_2d } else { rule.in_3d };
        Some(install(builder, params, site))
    }
}

/// Everything a program adds to the scenes it reads: rules, and kinds with
/// their pairs. An added kind joins the `paper` base (`kinds.base`), and its
/// pairs join Table 1 (`interactions.base`), so that every scene on those
/// bases may name it as it names `M` or `C`.
///
/// ```
/// use tessera_core::KindRegistry;
/// use tessera_mechanics::{PairSpec, PaperOverride, RelationSelector};
/// let paper = KindRegistry::paper();
/// let mut extensions: tessera_scene::Extensions = Default::default();
/// let fibre = tessera_core::KindParams { name: "F".into(), ..paper.get(paper.id("C").unwrap()).clone() };
/// extensions.kind(fibre).pair(PairSpec {
///     a: "F".into(),
///     b: "F".into(),
///     relation: RelationSelector::Any,
///     overrides: PaperOverride::default(),
/// });
/// assert!(extensions.kinds().unwrap().id("F").is_some());
/// ```
pub struct Extensions<L: PairLaw = PaperLaw> {
    /// The rules scenes may name.
    pub rules: RuleRegistry<L>,
    kinds: Vec<KindParams>,
    pairs: Vec<PairSpec<L::Override>>,
}

impl<L: PairLaw> Default for Extensions<L> {
    fn default() -> Self {
        Self { rules: RuleRegistry::default(), kinds: Vec::new(), pairs: Vec::new() }
    }
}

impl<L: PairLaw> Extensions<L> {
    /// Registers the rule `R` (see [`RuleRegistry::register`]).
    pub fn rule<R: Rule>(&mut self) -> &mut Self {
        self.rules.register::<R>();
        self
    }

    /// Adds a kind to the `paper` base.
    pub fn kind(&mut self, kind: KindParams) -> &mut Self {
        self.kinds.push(kind);
        self
    }

    /// Adds a pair to Table 1's base matrix.
    pub fn pair(&mut self, pair: PairSpec<L::Override>) -> &mut Self {
        self.pairs.push(pair);
        self
    }

    /// The `paper` base with the added kinds; an added kind with a bad
    /// parameter or a name already taken is an error naming it.
    pub fn kinds(&self) -> Result<KindRegistry, SceneError> {
        let mut kinds = KindRegistry::paper();
        for k in &self.kinds {
            k.validate(&format!("kinds.base.{}", k.name))?;
            kinds
                .register(k.clone())
                .map_err(|e| SceneError::new(format!("kinds.base.{}", k.name), e.value, e.rule))?;
        }
        Ok(kinds)
    }

    /// The pairs added to Table 1.
    pub fn pairs(&self) -> &[PairSpec<L::Override>] {
        &self.pairs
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
