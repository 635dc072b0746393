//! Changing every particle's mass during a run.
//!
//! The paper gives no mass: it is a dynamic-relaxation device that sets how
//! quasi-static a run is and what the run costs (`docs/accuracy.md`). A slow
//! process, such as a cell spreading on a basement membrane under its weak
//! adhesion, stays quasi-static at masses thousands of times those a plate
//! compression allows, and the critical step grows with the square root of the
//! mass. A run may therefore change the masses between its protocol phases
//! (`protocol[i].mass_scale` in a scene): growth at the scene's masses, then a
//! long relaxation of shape at heavier ones, then the compression at the
//! scene's masses again.

use bevy_ecs::change_detection::DetectChangesMut;
use tessera_core::{KindRegistry, PackSlot, ParameterError, Real, Velocity};
use tessera_mechanics::PairLaw;

use tessera_integrate::Integrator;

use crate::{
    BuildError, Sim,
    resources::{Model, Packed, Settings, motion_tables},
    step_choice::{StepChoice, choose_step_or_keep},
};

impl<L: PairLaw> Model<L> {
    /// Sets every kind's mass to `scale` times its mass as built, and the
    /// per-kind tables derived from the masses.
    pub(crate) fn scale_masses(&mut self, scale: Real) -> Result<(), ParameterError> {
        let mut kinds: KindRegistry = self.kinds.clone();
        for ((id, _), built) in self.kinds.iter().zip(&self.built_mass) {
            let mut k = kinds.get(id).clone();
            k.mass = built * scale;
            kinds.update(id, k).map_err(|e| ParameterError::new("mass_scale", scale, e.rule))?;
        }
        (self.motion, self.inertia) = motion_tables(&kinds);
        self.kinds = kinds;
        self.mass_scale = scale;
        Ok(())
    }
}

impl<const D: usize, L: PairLaw> Sim<D, L> {
    /// The factor on every kind's mass as built: 1 unless
    /// [`Self::set_mass_scale`] changed it.
    pub fn mass_scale(&self) -> Real {
        self.resources().resource::<Model<L>>().mass_scale
    }

    /// Sets every kind's mass to `scale` times its mass as built, from the
    /// next step on, and chooses the time step again by the builder's policy,
    /// as at set-up, for the scene as it stands.
    ///
    /// Each particle keeps its momentum: its velocity is divided by the change
    /// of mass. The change therefore adds no impulse, and a particle moving
    /// at the change coasts as far against its drag as it would have at its
    /// old mass (the distance is momentum over drag).
    ///
    /// A fixed step above the new critical step, or a scale that is not
    /// finite and positive, is an error that names it; the simulation is
    /// then left as it was.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{ParticleSpec, SimBuilder};
    /// let mut kinds = KindRegistry::paper();
    /// let c = kinds.id("C").unwrap();
    /// let mut params = kinds.get(c).clone();
    /// params.drag = 0.0; // undamped: the critical step goes as the root of the mass
    /// kinds.update(c, params).unwrap();
    /// let mut b = SimBuilder::<2>::new().kinds(kinds).threads(1);
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()).with_velocity(Vector::<2>::new(1e-6, 0.0)));
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.45e-6, 0.0)));
    /// let mut sim = b.build().unwrap();
    /// let dt = sim.dt();
    /// sim.set_mass_scale(100.0).unwrap();
    /// assert!((sim.dt() / dt - 10.0).abs() < 1e-12);
    /// assert!((sim.particles()[0].velocity.x - 1e-8).abs() < 1e-20);
    /// assert!(sim.set_mass_scale(-1.0).is_err());
    /// assert_eq!(sim.mass_scale(), 100.0);
    /// ```
    pub fn set_mass_scale(&mut self, scale: Real) -> Result<(), BuildError> {
        let old = self.mass_scale();
        let choice = self.choose_step_at_mass_scale(scale)?;
        let world = self.world_mut();
        world.resource_mut::<Settings>().dt = choice.dt;
        let keep_momentum = old / scale;
        let mut packed = world.resource_mut::<Packed<D>>();
        for v in &mut packed.velocity {
            *v *= keep_momentum;
        }
        // the last step's drag was made from the velocities before
        packed.last_step = crate::resources::LastStep::None;
        let velocities = world.resource::<Packed<D>>().velocity.clone();
        let mut query = world.query::<(&PackSlot, &mut Velocity<D>)>();
        for (slot, mut v) in query.iter_mut(world) {
            if let Some(packed) = velocities.get(slot.0 as usize) {
                v.bypass_change_detection().0 = *packed;
            }
        }
        self.set_critical(choice.critical);
        Ok(())
    }

    /// The time step [`Self::set_integrator`] and [`Self::set_mass_scale`]
    /// would choose together for `integrator` and `scale`, s; the simulation
    /// is left as it was. For estimates of a run's cost.
    pub fn time_step_at(&mut self, integrator: Integrator, scale: Real) -> Result<Real, BuildError> {
        let (old_scale, old_integrator) = (self.mass_scale(), self.integrator());
        if integrator != old_integrator {
            self.check_drag_for(integrator)?;
        }
        self.world_mut().resource_mut::<Settings>().integrator = integrator;
        let choice = self.choose_step_at_mass_scale(scale);
        self.world_mut().resource_mut::<Settings>().integrator = old_integrator;
        self.world_mut().resource_mut::<Model<L>>().scale_masses(old_scale)?;
        Ok(choice?.dt)
    }

    /// Sets the masses' tables for `scale` and chooses the step for them; on
    /// an error the tables are put back.
    fn choose_step_at_mass_scale(&mut self, scale: Real) -> Result<StepChoice, BuildError> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(ParameterError::new("mass_scale", scale, "must be finite and > 0").into());
        }
        let old = self.mass_scale();
        self.cover_present_radii();
        let world = self.world_mut();
        world.resource_mut::<Model<L>>().scale_masses(scale)?;
        match choose_step_or_keep::<L, D>(world) {
            // a step that underflows stops the clock: the phase would never end
            Ok(choice) if choice.dt.is_normal() => Ok(choice),
            Ok(choice) => {
                world.resource_mut::<Model<L>>().scale_masses(old)?;
                Err(ParameterError::new("mass_scale", scale, format!("gives a time step of {:e} s", choice.dt)).into())
            }
            Err(e) => {
                world.resource_mut::<Model<L>>().scale_masses(old)?;
                Err(e)
            }
        }
    }

    /// Widens the kinds' largest radii, which the pair-type estimate covers,
    /// to the particles now present (a rule may have grown them).
    fn cover_present_radii(&mut self) {
        let world = self.world_mut();
        let grown: Vec<(usize, Real)> = {
            let packed = world.resource::<Packed<D>>();
            packed.kind.iter().zip(&packed.radius).map(|(&k, &r)| (k as usize, r)).collect()
        };
        let mut model = world.resource_mut::<Model<L>>();
        for (kind, r) in grown {
            if let Some(slot) = model.present_radius.get_mut(kind) {
                *slot = Some(slot.map_or(r, |old| old.max(r)));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use tessera_core::{KindRegistry, Vector};
    use tessera_mechanics::PaperLaw;

    use crate::{BuildError, ParticleSpec, Sim, SimBuilder, TimeStepPolicy};

    /// Nine C particles on a lattice 0.45 um apart (overlapping by 0.05 um),
    /// moving, with Table 2's drag; every mass times `factor`.
    fn cluster(factor: f64, policy: TimeStepPolicy) -> Sim<2, PaperLaw> {
        let mut kinds = KindRegistry::paper();
        for (id, k) in KindRegistry::paper().iter() {
            let mut k = k.clone();
            k.mass *= factor;
            kinds.update(id, k).unwrap();
        }
        let c = kinds.id("C").unwrap();
        let mut b = SimBuilder::<2>::new().kinds(kinds).threads(1).time_step(policy);
        for i in 0..9 {
            let x = Vector::<2>::new((i % 3) as f64, (i / 3) as f64) * 0.45e-6;
            let v = Vector::<2>::new(1e-6 * (i as f64 - 4.0), 0.5e-6);
            b.add_particle(ParticleSpec::new(c, x).with_velocity(v));
        }
        b.build().unwrap()
    }

    #[test]
    fn a_mass_change_chooses_the_step_of_a_scene_built_with_those_masses() {
        // below, near and far above the crossover from the drag-limited step
        // (linear in the mass) to the stiffness-limited one (its square root)
        for factor in [1e-2, 30.0, 1e4] {
            let mut changed = cluster(1.0, TimeStepPolicy::auto(0.5));
            changed.set_mass_scale(factor).unwrap();
            let built = cluster(factor, TimeStepPolicy::auto(0.5));
            assert_eq!(changed.dt(), built.dt(), "x{factor}");
            assert_eq!(changed.critical_step(), built.critical_step(), "x{factor}");
            assert_eq!(changed.mass_scale(), factor);
        }
    }

    #[test]
    fn a_mass_change_keeps_every_momentum() {
        let mut sim = cluster(1.0, TimeStepPolicy::auto(0.5));
        sim.run_steps(20).unwrap();
        let momentum = |sim: &mut Sim<2, PaperLaw>| {
            let kinds = sim.kinds().clone();
            sim.particles().iter().map(|p| p.velocity * kinds.get(p.kind).mass).collect::<Vec<_>>()
        };
        let before = momentum(&mut sim);
        sim.set_mass_scale(250.0).unwrap();
        for (a, b) in before.iter().zip(momentum(&mut sim)) {
            // one multiplication and one division apart
            assert!((a - b).norm() <= 4.0 * f64::EPSILON * a.norm(), "{a:?} against {b:?}");
        }
        sim.run_steps(20).unwrap();
    }

    #[test]
    fn a_fixed_step_above_the_new_critical_step_is_refused_and_changes_nothing() {
        let probe = cluster(1.0, TimeStepPolicy::auto(1.0));
        let dt = 0.9 * probe.critical_step().dt;
        let mut sim = cluster(1.0, TimeStepPolicy::fixed(dt));
        sim.run_steps(5).unwrap();
        let before = sim.particles();
        // a quarter of the mass halves the step at best
        let err = sim.set_mass_scale(0.25).unwrap_err();
        assert!(matches!(err, BuildError::AboveCritical { .. }), "{err}");
        assert!(err.to_string().starts_with("time_step.dt"), "{err}");
        assert_eq!((sim.mass_scale(), sim.dt()), (1.0, dt));
        assert_eq!(sim.particles(), before);
        assert!(matches!(sim.set_mass_scale(f64::NAN).unwrap_err(), BuildError::Parameter(_)));
        // heavier is always allowed
        sim.set_mass_scale(4.0).unwrap();
        assert_eq!(sim.dt(), dt);
    }

    #[test]
    fn the_step_at_a_mass_scale_is_told_without_changing_the_simulation() {
        let mut sim = cluster(1.0, TimeStepPolicy::auto(0.5));
        let (dt, before) = (sim.dt(), sim.particles());
        let heavy = sim.time_step_at(sim.integrator(), 1e4).unwrap();
        assert_eq!(heavy, cluster(1e4, TimeStepPolicy::auto(0.5)).dt());
        assert_eq!((sim.dt(), sim.mass_scale()), (dt, 1.0));
        assert_eq!(sim.particles(), before);
        assert_eq!(sim.kinds(), &KindRegistry::paper());
    }
}
