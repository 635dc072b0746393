//! The rule `stiffen`: a fibre particle loaded for long enough stiffens.
//!
//! At each run of the rule, a particle of kind `from` whose net contact force
//! exceeds `threshold` counts one more loaded run, and any other counts none;
//! after `persist` loaded runs in a row it asks to become kind `to`. The
//! counts are the rule's agent state, kept in a resource that checkpoints
//! save, so that a resumed run continues them.

use std::collections::BTreeMap;

use bevy_ecs::{
    resource::Resource,
    system::{Query, Res, ResMut},
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tessera::prelude::*;
use tessera::scene::{Rule, RuleSite, SceneError};
use tessera::sim::Edits;

/// Parameters, as a scene writes them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// The kind that stiffens.
    pub from: String,
    /// The kind it becomes.
    pub to: String,
    /// Net contact force above which a run counts as loaded, N.
    pub threshold: f64,
    /// Loaded runs in a row before the particle stiffens.
    pub persist: u32,
}

/// The rule, resolved against the scene's kinds.
#[derive(Resource, Clone, Debug)]
pub struct Stiffen {
    from: KindId,
    to: KindId,
    threshold: f64,
    persist: u32,
}

/// Consecutive loaded runs, by particle id.
#[derive(Resource, Clone, Debug, Default, Serialize, Deserialize)]
pub struct LoadedRuns(BTreeMap<u64, u32>);

impl Rule for Stiffen {
    const NAME: &'static str = "stiffen";
    type Params = Params;

    fn install<const D: usize, L: PairLaw>(
        builder: &mut SimBuilder<D, L>,
        params: &Params,
        site: &RuleSite<'_>,
    ) -> Result<(), SceneError> {
        if !(params.threshold.is_finite() && params.threshold >= 0.0) {
            return Err(SceneError::new(site.field("threshold"), params.threshold, "must be finite and >= 0"));
        }
        if params.persist == 0 {
            return Err(SceneError::new(site.field("persist"), 0, "must be >= 1"));
        }
        let rule = Stiffen {
            from: site.kind("from", &params.from)?,
            to: site.kind("to", &params.to)?,
            threshold: params.threshold,
            persist: params.persist,
        };
        tessera::scene::acts_on(&site.when, rule.from, &site.field("from"), &params.from)?;
        // particles become `to` during the run: the time step allows for them
        builder.expect_particles(rule.to, None);
        builder.insert_resource(rule);
        builder.insert_resource(LoadedRuns::default());
        builder.checkpoint_resource::<LoadedRuns>("stiffen.loaded_runs");
        let record = serde_json::to_value(params).unwrap_or_default();
        builder.add_rule(Self::NAME, record, site.when.clone(), stiffen::<D>);
        Ok(())
    }
}

/// The rule's system: count loaded runs, and ask for the kind change.
fn stiffen<const D: usize>(
    rule: Res<Stiffen>,
    mut loaded: ResMut<LoadedRuns>,
    mut edits: ResMut<Edits<D>>,
    particles: Query<(&Particle, &Kind, &ContactForce)>,
) {
    for (p, kind, force) in &particles {
        if kind.0 != rule.from {
            continue;
        }
        let runs = loaded.0.entry(p.0.0).or_default();
        *runs = if force.0 > rule.threshold { *runs + 1 } else { 0 };
        if *runs >= rule.persist {
            edits.set_kind(p.0, rule.to);
            loaded.0.remove(&p.0.0);
        }
    }
}
