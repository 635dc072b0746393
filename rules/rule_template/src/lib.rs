//! # rule_template: a complete rule to copy
//!
//! The rule `contact_switch` is a signalling decision: a particle of kind
//! `from` whose net contact force exceeds `threshold` switches to kind `to`.
//! With `probability` below 1 the switch is stochastic: each particle over the
//! threshold switches with that probability at each run of the rule, drawing
//! from its own stream (scene seed, particle id, step, this rule's purpose), so
//! the outcome does not depend on thread count.
//!
//! To write your own rule, copy this crate and change four things:
//! 1. [`Params`]: what a scene writes (serde, `deny_unknown_fields`, SI
//!    units; `JsonSchema` puts them in the scene schema).
//! 2. [`ContactSwitch::new`]: check the parameters, naming the field at fault.
//! 3. [`switch`]: the system. It reads components through queries and asks for
//!    changes through `Edits` (spawn, despawn, set_kind, set_radius), never by
//!    mutating the world itself.
//! 4. [`NAME`] and the [`Rule`] implementation: the name scenes use and the
//!    installer, `install(builder, params, site)`. Register the rule in the
//!    program that runs your scenes: `tessera_cli::Tessera::new().rule::<ContactSwitch>()`
//!    (see `examples/custom_cli`).
//!
//! ```json
//! {"rule": "contact_switch", "params": {"from": "C", "to": "N", "threshold": 1e-10}, "every": 10}
//! ```

use bevy_ecs::{
    resource::Resource,
    system::{Query, Res, ResMut},
};
use rand::RngExt;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tessera::core::rng;
use tessera::prelude::*;
use tessera::scene::{Rule, RuleSite, SceneError};
use tessera::sim::{Clock, Edits, Seed};

/// The name scenes use.
pub const NAME: &str = "contact_switch";

/// Random-stream purpose of the stochastic switch (any constant unique to the rule).
const SWITCH: u64 = 0x636f_6e74_6163_7401;

/// Parameters, as a scene writes them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The kind that switches.
    pub from: String,
    /// The kind it becomes.
    pub to: String,
    /// Net contact force above which it switches, N.
    pub threshold: Real,
    /// Probability of switching at each run of the rule, once over the threshold.
    #[serde(default = "certain")]
    pub probability: Real,
}

fn certain() -> Real {
    1.0
}

/// The rule's state: the parameters resolved against the scene's kinds.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct ContactSwitch {
    /// The kind that switches.
    pub from: KindId,
    /// The kind it becomes.
    pub to: KindId,
    /// Threshold, N.
    pub threshold: Real,
    /// Switching probability per run.
    pub probability: Real,
}

impl ContactSwitch {
    /// Checks `params` against `kinds`; errors name fields below `path`.
    pub fn new(params: &Params, path: &str, kinds: &KindRegistry) -> Result<Self, SceneError> {
        let kind = |field: &str, name: &str| tessera::scene::kind_named(kinds, &format!("{path}.{field}"), name);
        if !(params.threshold.is_finite() && params.threshold >= 0.0) {
            return Err(SceneError::new(format!("{path}.threshold"), params.threshold, "must be finite and >= 0"));
        }
        if !(params.probability > 0.0 && params.probability <= 1.0) {
            return Err(SceneError::new(format!("{path}.probability"), params.probability, "must lie in (0, 1]"));
        }
        Ok(Self {
            from: kind("from", &params.from)?,
            to: kind("to", &params.to)?,
            threshold: params.threshold,
            probability: params.probability,
        })
    }
}

/// The rule's system.
pub fn switch<const D: usize>(
    rule: Res<ContactSwitch>,
    clock: Res<Clock>,
    seed: Res<Seed>,
    mut edits: ResMut<Edits<D>>,
    particles: Query<(&Particle, &Kind, &ContactForce)>,
) {
    for (p, k, contact) in &particles {
        if k.0 != rule.from || contact.0 <= rule.threshold {
            continue;
        }
        let draw = || rng::stream(seed.0, p.0.0, clock.step, SWITCH).random::<f64>();
        if rule.probability >= 1.0 || draw() < rule.probability {
            edits.set_kind(p.0, rule.to);
        }
    }
}

impl Rule for ContactSwitch {
    const NAME: &'static str = NAME;
    type Params = Params;

    fn install<const D: usize, L: PairLaw>(
        builder: &mut SimBuilder<D, L>,
        params: &Params,
        site: &RuleSite<'_>,
    ) -> Result<(), SceneError> {
        let rule = ContactSwitch::new(params, site.path, site.kinds)?;
        // a scene may narrow a rule to some kinds (`rules[i].kinds`): check yours
        tessera::scene::acts_on(&site.when, rule.from, &site.field("from"), &params.from)?;
        // particles may become `to`: the time step must allow for it
        builder.expect_particles(rule.to, None);
        builder.insert_resource(rule);
        builder.add_rule(NAME, serde_json::to_value(params).unwrap_or_default(), site.when.clone(), switch::<D>);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera::sim::RuleWhen;

    /// `pairs` pairs of C particles pressed 20% into each other (far from the
    /// other pairs), under the rule.
    fn pressed_pairs(pairs: usize, threshold: Real, probability: Real, seed: u64) -> Sim<2, PaperLaw> {
        let kinds = KindRegistry::paper();
        let c = kinds.id("C").unwrap();
        let mut b = SimBuilder::<2>::new().threads(1).seed(seed).track_contact_force(true);
        for i in 0..pairs {
            let x = 10e-6 * i as f64;
            b.add_particle(ParticleSpec::new(c, Vector::<2>::new(x, 0.0)));
            b.add_particle(ParticleSpec::new(c, Vector::<2>::new(x + 0.4e-6, 0.0)));
        }
        let params = Params { from: "C".into(), to: "N".into(), threshold, probability };
        ContactSwitch::install(
            &mut b,
            &params,
            &RuleSite { path: "rules[0].params", when: RuleWhen::default(), kinds: &kinds },
        )
        .unwrap();
        b.build().unwrap()
    }

    fn switched(sim: &mut Sim<2, PaperLaw>) -> usize {
        sim.particles().iter().filter(|p| p.kind == KindId(3)).count()
    }

    #[test]
    fn switches_above_the_threshold_only() {
        // a 20% Hertz overlap of two C gives a contact force far above 1e-13 N and far below 1e-6 N
        let mut low = pressed_pairs(1, 1e-13, 1.0, 0);
        low.run_steps(3).unwrap();
        assert_eq!(switched(&mut low), 2);
        let mut high = pressed_pairs(1, 1e-6, 1.0, 0);
        high.run_steps(3).unwrap();
        assert_eq!(switched(&mut high), 0);
    }

    #[test]
    fn stochastic_switching_follows_its_probability_and_its_seed() {
        // one run of the rule with contact forces (step 1: forces exist from step 0):
        // 400 particles, p = 0.5: the count is binomial, sd 10; 4 sd is 40
        let mut sim = pressed_pairs(200, 1e-13, 0.5, 7);
        sim.run_steps(2).unwrap();
        let n = switched(&mut sim);
        assert!((n as i64 - 200).abs() <= 40, "{n} of 400 switched");
        let mut again = pressed_pairs(200, 1e-13, 0.5, 7);
        again.run_steps(2).unwrap();
        assert_eq!(switched(&mut again), n, "the same seed switches the same particles");
    }

    #[test]
    fn scenes_reach_it_by_name() {
        let mut registry = tessera::scene::RuleRegistry::<PaperLaw>::new();
        registry.register::<ContactSwitch>();
        let kinds = KindRegistry::paper();
        let site = RuleSite { path: "rules[0].params", when: RuleWhen::default(), kinds: &kinds };
        let mut b = SimBuilder::<2>::new();
        let bad = serde_json::json!({"from": "C", "to": "N", "threshold": "high"});
        let e = registry.install(NAME, &mut b, &bad, &site).expect("registered").unwrap_err();
        assert!(e.to_string().starts_with("rules[0].params.threshold: invalid type"), "{e}");
        let good = serde_json::json!({"from": "C", "to": "N", "threshold": 1e-10});
        registry.install(NAME, &mut b, &good, &site).expect("registered").unwrap();
        // its parameters' schema joins the scene schema
        let schema = &registry.schemas()[0];
        assert_eq!(schema.0, NAME);
        assert!(schema.1["properties"]["threshold"].is_object(), "{}", schema.1);
    }

    #[test]
    fn bad_parameters_name_their_field() {
        let kinds = KindRegistry::paper();
        let params = Params { from: "C".into(), to: "Q".into(), threshold: 1.0, probability: 1.0 };
        assert_eq!(ContactSwitch::new(&params, "rules[2].params", &kinds).unwrap_err().path, "rules[2].params.to");
        let params = Params {
            probability: 0.0,
            ..Params { from: "C".into(), to: "N".into(), threshold: 1.0, probability: 1.0 }
        };
        assert_eq!(ContactSwitch::new(&params, "p", &kinds).unwrap_err().path, "p.probability");
    }
}
