//! Choosing the time step from the critical-step estimates: once at set-up,
//! and again whenever the masses, the safety factor or the integrator change
//! during a run ([`crate::Sim::set_mass_scale`],
//! [`crate::Sim::set_time_step_safety`], [`crate::Sim::set_integrator`]).

use bevy_ecs::world::World;
use tessera_core::{ParameterError, Real};
use tessera_integrate::Integrator;
use tessera_mechanics::{
    CriticalStep, PairLaw,
    timestep::{SceneExtent, pair_type_critical_step},
};

use crate::{
    BuildError, Sim, TimeStep,
    builder::check_integrator_drag,
    resources::{Clock, Model, Neighbourhood, Packed, Settings, WallSet},
    systems,
};

/// The critical step of a scene and the step taken from it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct StepChoice {
    /// The critical step, and what sets it.
    pub critical: CriticalStep,
    /// The step the policy takes, s.
    pub dt: Real,
}

/// The critical step of the scene as it stands, and the step its policy
/// (`Settings::time_step`) takes from it. An automatic or fixed step is held
/// to the smaller of two estimates: the pair-type estimate at the overlap cap
/// over every kind present (`Model::present_radius`), and the configuration
/// estimate over the current neighbour list. An adaptive step takes the
/// configuration estimate alone. The neighbour list must be current.
pub(crate) fn choose_step<L: PairLaw, const D: usize>(world: &World) -> Result<StepChoice, BuildError> {
    let (model, settings) = (world.resource::<Model<L>>(), world.resource::<Settings>());
    let walls = world.resource::<WallSet<D>>();
    let scene = SceneExtent {
        max_radius: &model.present_radius,
        inertia: &model.inertia,
        walls: &walls.walls,
        overlap_cap: settings.overlap_cap,
        overlap_margin: 0.0,
    };
    let configuration = systems::configuration_step(
        world.resource::<Packed<D>>(),
        &world.resource::<Neighbourhood<D>>().list,
        model,
        settings,
        walls,
        world.resource::<Clock>().time,
    );
    let critical = match settings.time_step {
        TimeStep::Adaptive { .. } => configuration,
        _ => pair_type_critical_step(&model.law, &model.table, settings.dynamics(), &scene).min(configuration),
    };
    let dt = match settings.time_step {
        TimeStep::Auto { safety } | TimeStep::Adaptive { safety } => {
            if !critical.dt.is_finite() {
                return Err(BuildError::Unconstrained);
            }
            safety * critical.dt
        }
        TimeStep::Fixed { dt } => {
            if dt > critical.dt && !settings.allow_above_critical {
                let source_text = Sim::<D, L>::describe_source(world, &critical);
                return Err(BuildError::AboveCritical { dt, critical: critical.dt, source_text });
            }
            dt
        }
    };
    Ok(StepChoice { critical, dt })
}

/// [`choose_step`] during a run: an adaptive step with nothing in range
/// keeps the step it has, as at a rebuild.
pub(crate) fn choose_step_or_keep<L: PairLaw, const D: usize>(world: &World) -> Result<StepChoice, BuildError> {
    match choose_step::<L, D>(world) {
        Err(BuildError::Unconstrained) => {
            Ok(StepChoice { critical: CriticalStep::unconstrained(), dt: world.resource::<Settings>().dt })
        }
        other => other,
    }
}

impl<const D: usize, L: PairLaw> Sim<D, L> {
    /// The safety factor of an automatic or adaptive step (`dt = safety x`
    /// the critical step); `None` for a fixed step.
    pub fn time_step_safety(&self) -> Option<Real> {
        self.resources().resource::<Settings>().time_step.safety()
    }

    /// Sets the safety factor of an automatic or adaptive step, from the next
    /// step on, and chooses the step again for the scene as it stands (as
    /// [`Self::set_mass_scale`] does for a change of mass). A phase of a run
    /// may so take a shorter step than the others: a convergence study of one
    /// phase in the step, with the phases before it unchanged.
    ///
    /// A fixed step has no safety factor, and a factor outside (0, 1] is
    /// refused; either error names it, and leaves the simulation as it was.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{ParticleSpec, SimBuilder, TimeStepPolicy};
    /// let kinds = KindRegistry::paper();
    /// let c = kinds.id("C").unwrap();
    /// let mut b = SimBuilder::<2>::new().kinds(kinds).threads(1).time_step(TimeStepPolicy::auto(0.5));
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.45e-6, 0.0)));
    /// let mut sim = b.build().unwrap();
    /// let dt = sim.dt();
    /// sim.set_time_step_safety(0.25).unwrap();
    /// assert_eq!((sim.dt(), sim.time_step_safety()), (0.5 * dt, Some(0.25)));
    /// assert!(sim.set_time_step_safety(1.5).is_err());
    /// ```
    pub fn set_time_step_safety(&mut self, safety: Real) -> Result<(), BuildError> {
        if !(safety > 0.0 && safety <= 1.0) {
            return Err(ParameterError::new("safety", safety, "must lie in (0, 1]").into());
        }
        let world = self.world_mut();
        let old = world.resource::<Settings>().time_step;
        let Some(new) = old.with_safety(safety) else {
            return Err(ParameterError::new("safety", safety, "needs an automatic step (no time_step.dt)").into());
        };
        world.resource_mut::<Settings>().time_step = new;
        let choice = choose_step_or_keep::<L, D>(world).inspect_err(|_| {
            world.resource_mut::<Settings>().time_step = old;
        })?;
        world.resource_mut::<Settings>().dt = choice.dt;
        self.set_critical(choice.critical);
        Ok(())
    }

    /// The time-integration scheme.
    pub fn integrator(&self) -> Integrator {
        self.resources().resource::<Settings>().integrator
    }

    /// Sets the time-integration scheme from the next step on, and chooses
    /// the step again for it (each scheme has its own critical step: the
    /// drag bounds [`Integrator::PaperVerlet`]'s, not
    /// [`Integrator::ImplicitDrag`]'s). The velocities are kept; entering
    /// velocity Verlet starts it with its half kick, as a run does.
    ///
    /// The overdamped scheme without a medium drag on a mobile kind present
    /// is refused with the kind's field named, and the simulation is left as
    /// it was.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_integrate::Integrator;
    /// use tessera_sim::{ParticleSpec, SimBuilder};
    /// let kinds = KindRegistry::paper();
    /// let c = kinds.id("C").unwrap();
    /// let mut b = SimBuilder::<2>::new().kinds(kinds).threads(1);
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.45e-6, 0.0)));
    /// let mut sim = b.build().unwrap();
    /// let lagged = sim.dt();
    /// sim.set_integrator(Integrator::ImplicitDrag).unwrap();
    /// assert!(sim.dt() > lagged, "the drag no longer bounds the step");
    /// assert!(sim.set_integrator(Integrator::Overdamped).unwrap_err().to_string().contains("medium_drag"));
    /// assert_eq!(sim.integrator(), Integrator::ImplicitDrag);
    /// ```
    pub fn set_integrator(&mut self, integrator: Integrator) -> Result<(), BuildError> {
        let old = self.integrator();
        if integrator == old {
            return Ok(());
        }
        self.check_drag_for(integrator)?;
        let world = self.world_mut();
        world.resource_mut::<Settings>().integrator = integrator;
        let choice = choose_step_or_keep::<L, D>(world).inspect_err(|_| {
            world.resource_mut::<Settings>().integrator = old;
        })?;
        world.resource_mut::<Settings>().dt = choice.dt;
        let mut packed = world.resource_mut::<Packed<D>>();
        packed.first_step |= integrator == Integrator::VelocityVerlet;
        // the last step's drag was taken as the old scheme takes it
        packed.last_step = crate::resources::LastStep::None;
        self.set_critical(choice.critical);
        Ok(())
    }

    /// Refuses `integrator` where a kind present lacks the drag it needs
    /// (the rule is [`check_integrator_drag`]).
    pub(crate) fn check_drag_for(&self, integrator: Integrator) -> Result<(), ParameterError> {
        let world = self.resources();
        let kinds = &world.resource::<Model<L>>().kinds;
        let mut present = vec![false; kinds.len()];
        for &k in &world.resource::<Packed<D>>().kind {
            present[k as usize] = true;
        }
        check_integrator_drag(integrator, kinds, |id| present[id.index()])
    }
}

#[cfg(test)]
mod tests {
    use tessera_core::{KindRegistry, Vector};
    use tessera_mechanics::PaperLaw;

    use crate::{ParticleSpec, Sim, SimBuilder, TimeStep, TimeStepPolicy};

    /// Two overlapping C particles, one moving.
    fn pair(policy: TimeStepPolicy) -> Sim<2, PaperLaw> {
        let kinds = KindRegistry::paper();
        let c = kinds.id("C").unwrap();
        let mut b = SimBuilder::<2>::new().kinds(kinds).threads(1).time_step(policy);
        b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()).with_velocity(Vector::<2>::new(1e-6, 0.0)));
        b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.45e-6, 0.0)));
        b.build().unwrap()
    }

    /// A run whose safety changes takes the step a run built with that safety
    /// takes, to the bit, for the automatic and the adaptive step.
    #[test]
    fn a_safety_change_chooses_the_step_of_a_scene_built_with_it() {
        let auto = |safety| TimeStep::Auto { safety };
        let adaptive = |safety| TimeStep::Adaptive { safety };
        for step in [auto, adaptive] {
            let policy = |safety| TimeStepPolicy { step: step(safety), ..TimeStepPolicy::auto(safety) };
            let mut changed = pair(policy(0.9));
            changed.set_time_step_safety(0.3).unwrap();
            let built = pair(policy(0.3));
            assert_eq!((changed.dt(), changed.critical_step()), (built.dt(), built.critical_step()), "{:?}", step(0.3));
            assert_eq!(changed.time_step_safety(), Some(0.3));
        }
    }

    /// A fixed step, or a factor outside (0, 1], is refused with the field
    /// named, and the step stays as it was.
    #[test]
    fn a_safety_for_a_fixed_step_or_out_of_range_is_refused() {
        let probe = pair(TimeStepPolicy::auto(1.0));
        let mut fixed = pair(TimeStepPolicy::fixed(0.5 * probe.dt()));
        let err = fixed.set_time_step_safety(0.5).unwrap_err();
        assert!(err.to_string().contains("safety") && err.to_string().contains("automatic step"), "{err}");
        assert_eq!((fixed.dt(), fixed.time_step_safety()), (0.5 * probe.dt(), None));
        let mut auto = pair(TimeStepPolicy::auto(0.5));
        for bad in [0.0, -0.1, 1.01, f64::NAN] {
            assert!(auto.set_time_step_safety(bad).unwrap_err().to_string().contains("safety"), "{bad}");
        }
        assert_eq!((auto.dt(), auto.time_step_safety()), (0.5 * probe.dt(), Some(0.5)));
    }
}
