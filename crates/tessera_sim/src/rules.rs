//! Rules: how a user teaches particles to behave.
//!
//! A rule is a set of systems in the [`TesseraSet::Rules`] stage that sense the
//! world read-only and ask for changes through [`crate::Edits`]. [`RuleWhen`]
//! limits a rule to some protocol phases, to every n-th step and to some
//! kinds (a rule checks [`RuleWhen::acts_on`] for the kinds it acts on); [`Seed`] is the
//! scene's seed, from which a rule derives its random streams
//! (`tessera_core::rng::stream(seed, particle or cell id, step, purpose)`).
//! Every rule added through [`crate::SimBuilder::add_rule`] is recorded with its
//! parameters for the run's provenance.

use bevy_ecs::{
    resource::Resource,
    schedule::{IntoScheduleConfigs, SystemSet},
    system::{Res, ScheduleSystem},
};
use serde::{Deserialize, Serialize};

use crate::{TesseraSet, builder::SimBuilder, resources::Clock};
use tessera_core::KindId;
use tessera_mechanics::PairLaw;

/// The scene's seed.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Seed(pub u64);

/// The protocol phase now running ("" before any).
#[derive(Resource, Clone, Debug, Default, PartialEq, Eq)]
pub struct CurrentPhase(pub String);

/// When and on what a rule runs: every `every` steps, in the phases listed
/// (all when empty), on the kinds listed (all when empty).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RuleWhen {
    /// Run at steps that are multiples of this (>= 1).
    pub every: u64,
    /// The phases in which the rule runs; empty for all.
    pub phases: Vec<String>,
    /// The kinds the rule acts on; empty for all.
    #[serde(default)]
    pub kinds: Vec<KindId>,
}

impl Default for RuleWhen {
    fn default() -> Self {
        Self { every: 1, phases: Vec::new(), kinds: Vec::new() }
    }
}

impl RuleWhen {
    /// Whether the rule runs at `step` in `phase`.
    pub fn runs(&self, step: u64, phase: &str) -> bool {
        step.is_multiple_of(self.every.max(1)) && (self.phases.is_empty() || self.phases.iter().any(|p| p == phase))
    }

    /// Whether the rule may act on particles of `kind`.
    pub fn acts_on(&self, kind: KindId) -> bool {
        self.kinds.is_empty() || self.kinds.contains(&kind)
    }

    /// Every `every` steps, in all phases, on all kinds.
    pub fn every(every: u64) -> Self {
        Self { every, ..Self::default() }
    }
}

/// Every rule of the simulation, for provenance.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct RuleBook(pub Vec<RuleRecord>);

impl RuleBook {
    /// Whether any rule runs at `step` in `phase`: only then may a step's
    /// Rules stage read or change components.
    pub fn any_runs(&self, step: u64, phase: &str) -> bool {
        self.0.iter().any(|r| r.when.runs(step, phase))
    }
}

/// A rule as recorded for provenance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RuleRecord {
    /// The rule's name.
    pub name: String,
    /// Its parameters.
    pub parameters: serde_json::Value,
    /// When it runs.
    pub when: RuleWhen,
}

impl<const D: usize, L: PairLaw> SimBuilder<D, L> {
    /// Adds a rule: `systems` in the Rules stage, run when `when` says so, and
    /// recorded (name and parameters) for provenance.
    ///
    /// ```
    /// use tessera_sim::{RuleWhen, SimBuilder};
    /// fn sense() {}
    /// let mut b = SimBuilder::<2>::new();
    /// b.add_rule("sense", serde_json::json!({}), RuleWhen::every(10), sense);
    /// ```
    pub fn add_rule<M>(
        &mut self,
        name: &str,
        parameters: serde_json::Value,
        when: RuleWhen,
        systems: impl IntoScheduleConfigs<ScheduleSystem, M> + 'static,
    ) -> &mut Self {
        // rules run in the order they were added, each in its own slot: two rules
        // that both ask for edits are then ordered, not ambiguous
        let slot = self.record_rule(RuleRecord { name: name.to_string(), parameters, when: when.clone() });
        let condition = move |clock: Res<Clock>, phase: Res<CurrentPhase>| when.runs(clock.step, &phase.0);
        let systems = systems.run_if(condition).in_set(RuleSlot(slot));
        self.configure_schedule(move |schedule| {
            schedule.configure_sets(RuleSlot(slot).in_set(TesseraSet::Rules));
            if slot > 0 {
                schedule.configure_sets(RuleSlot(slot).after(RuleSlot(slot - 1)));
            }
            schedule.add_systems(systems);
        });
        self
    }
}

/// The place of the n-th rule in the Rules stage: rules run in the order added.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RuleSlot(pub usize);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::resources::{Clock, Packed};

    #[test]
    fn two_rules_asking_for_edits_are_ordered_not_ambiguous() {
        use crate::Edits;
        use bevy_ecs::system::ResMut;
        fn ask(_: ResMut<Edits<2>>) {}
        let kinds = tessera_core::KindRegistry::paper();
        let c = kinds.id("C").unwrap();
        let mut b = SimBuilder::<2>::new().threads(1);
        b.add_particle(crate::ParticleSpec::new(c, tessera_core::Vector::<2>::zeros()));
        b.add_rule("first", serde_json::Value::Null, RuleWhen::default(), ask);
        b.add_rule("second", serde_json::Value::Null, RuleWhen::default(), ask);
        let mut sim = b.build().expect("the schedule builds");
        sim.step().unwrap();
    }

    /// A rule reads components that are current and its changes reach the
    /// step: one that pushes every particle to the right each step, on a
    /// particle at rest, moves it, and sees it moved.
    #[test]
    fn a_rule_sees_the_current_state_and_its_changes_reach_the_step() {
        use bevy_ecs::{
            resource::Resource,
            system::{Query, ResMut},
        };
        use tessera_core::{Position, Vector, Velocity};
        #[derive(Resource, Default)]
        struct Seen(Vec<f64>);
        fn push(mut q: Query<(&Position<2>, &mut Velocity<2>)>, mut seen: ResMut<Seen>) {
            for (x, mut v) in q.iter_mut() {
                seen.0.push(x.0.x);
                v.0 = Vector::<2>::new(1e-3, 0.0);
            }
        }
        let kinds = tessera_core::KindRegistry::paper();
        let c = kinds.id("C").unwrap();
        let mut b = SimBuilder::<2>::new().threads(1).time_step(crate::TimeStepPolicy::fixed(1e-6));
        b.add_particle(crate::ParticleSpec::new(c, Vector::<2>::zeros()));
        b.insert_resource(Seen::default());
        b.add_rule("push", serde_json::Value::Null, RuleWhen::default(), push);
        let mut sim = b.build().unwrap();
        sim.run_steps(3).unwrap();
        let x = sim.positions()[0].x;
        let seen = &sim.resource::<Seen>().unwrap().0;
        // the rule saw the particle at rest, then moved by each step
        assert_eq!(seen[0], 0.0);
        assert!(seen[1] > 0.0 && seen[2] > seen[1] && x > seen[2], "{seen:?} then {x}");
    }

    /// A rule that runs every fourth step sees the state of its step, as
    /// one that runs every step does, though no step copies the state into
    /// the components at its end.
    #[test]
    fn a_rule_of_every_fourth_step_sees_its_step_and_the_steps_between_copy_nothing() {
        use bevy_ecs::{
            resource::Resource,
            system::{Query, Res, ResMut},
        };
        use tessera_core::{Position, Vector, Velocity};
        #[derive(Resource, Default)]
        struct Seen(Vec<(u64, f64)>);
        // at multiples of four, records the position and sets a new velocity
        fn kick(mut q: Query<(&Position<2>, &mut Velocity<2>)>, clock: Res<Clock>, mut seen: ResMut<Seen>) {
            if clock.step.is_multiple_of(4) {
                for (x, mut v) in q.iter_mut() {
                    seen.0.push((clock.step, x.0.x));
                    v.0 = Vector::<2>::new(1e-3 * (1 + clock.step) as f64, 0.0);
                }
            }
        }
        let run = |when: RuleWhen| {
            let kinds = tessera_core::KindRegistry::paper();
            let c = kinds.id("C").unwrap();
            let mut b = SimBuilder::<2>::new().threads(1).time_step(crate::TimeStepPolicy::fixed(1e-6));
            b.add_particle(crate::ParticleSpec::new(c, Vector::<2>::zeros()));
            b.insert_resource(Seen::default());
            b.add_rule("kick", serde_json::Value::Null, when, kick);
            let mut sim = b.build().unwrap();
            let mut stale = Vec::new();
            for _ in 0..10 {
                sim.step().unwrap();
                stale.push(sim.resource::<Packed<2>>().unwrap().components_stale);
            }
            (sim.resource::<Seen>().unwrap().0.clone(), stale)
        };
        let (every_step, _) = run(RuleWhen::default());
        let (every_fourth, stale_every_fourth) = run(RuleWhen::every(4));
        assert_eq!(every_step.len(), 3, "steps 0, 4 and 8: {every_step:?}");
        assert!(every_step[1].1 > 0.0, "the particle moved: {every_step:?}");
        assert_eq!(every_fourth, every_step, "the same positions, to the bit");
        // no step ends with a copy: the one copy a rule needs is made just
        // before it runs
        assert!(stale_every_fourth.iter().all(|&s| s), "{stale_every_fourth:?}");
    }

    /// A rule that ends its own phase still has its changes packed: whether
    /// rules ran is decided before they run, not from the phase after them.
    #[test]
    fn a_rule_that_changes_the_phase_still_has_its_changes_packed() {
        use bevy_ecs::system::{Query, ResMut};
        use tessera_core::{Vector, Velocity};
        fn push_and_leave(mut q: Query<&mut Velocity<2>>, mut phase: ResMut<CurrentPhase>) {
            for mut v in q.iter_mut() {
                v.0 = Vector::<2>::new(1e-3, 0.0);
            }
            phase.0 = "after".into();
        }
        let kinds = tessera_core::KindRegistry::paper();
        let c = kinds.id("C").unwrap();
        let mut b = SimBuilder::<2>::new().threads(1).time_step(crate::TimeStepPolicy::fixed(1e-6));
        b.add_particle(crate::ParticleSpec::new(c, Vector::<2>::zeros()));
        let when = RuleWhen { phases: vec!["push".into()], ..RuleWhen::default() };
        b.add_rule("push", serde_json::Value::Null, when, push_and_leave);
        let mut sim = b.build().unwrap();
        sim.set_phase("push");
        sim.step().unwrap();
        // the push moved the particle by v dt in the step the rule ran
        assert!((sim.positions()[0].x - 1e-9).abs() < 1e-20, "{}", sim.positions()[0].x);
    }

    #[test]
    fn ambiguous_user_systems_are_a_build_error_not_a_panic() {
        use crate::{BuildError, Edits};
        use bevy_ecs::system::ResMut;
        fn ask(_: ResMut<Edits<2>>) {}
        fn ask_too(_: ResMut<Edits<2>>) {}
        let mut b = SimBuilder::<2>::new().threads(1).time_step(crate::TimeStepPolicy::fixed(1e-6));
        b.add_systems(TesseraSet::Rules, ask);
        b.add_systems(TesseraSet::Rules, ask_too);
        assert!(matches!(b.build(), Err(BuildError::Schedule(_))));
    }

    #[test]
    fn runs_on_multiples_in_listed_phases() {
        let w = RuleWhen { every: 5, phases: vec!["grow".into()], kinds: vec![KindId(2)] };
        assert!(w.runs(10, "grow"));
        assert!(w.acts_on(KindId(2)) && !w.acts_on(KindId(1)));
        assert!(RuleWhen::default().acts_on(KindId(1)));
        assert!(!w.runs(11, "grow"));
        assert!(!w.runs(10, "relax"));
        assert!(RuleWhen::default().runs(7, "anything"));
    }
}
