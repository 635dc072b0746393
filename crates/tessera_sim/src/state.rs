//! The dynamic state of a simulation, saved and restored exactly.
//!
//! A checkpoint must let a run continue with the same bits as if it had never
//! stopped. Besides positions and velocities, that takes the packed slot order
//! (it fixes the order in which each particle sums its neighbours) and the state
//! the neighbour list was last built from (it fixes when the list is rebuilt
//! next). Both are saved; the list itself is rebuilt on restore from the recorded
//! positions, which reproduces it exactly. The forces of the last step (each
//! particle's total and contact force, each wall's reaction) are saved too, so
//! that what a run measures right after a restore, before it steps, is what it
//! measured before the save.
//!
//! A saved state is checked before it replaces anything ([`SimState::check`]):
//! every value finite and in range, ids unique, and the walls, kinds and rules
//! those of the simulation it is restored into.

use std::collections::BTreeMap;

use bevy_ecs::{entity::Entity, resource::Resource, world::World};
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use tessera_core::{CellId, ContactForce, Force, KindId, PackSlot, Particle, ParticleId, Real, Vector};
use tessera_mechanics::{PairLaw, Wall, WallReaction};

use tessera_integrate::Integrator;

use crate::{
    builder::{ParticleSpec, check_integrator_drag},
    resources::{Clock, Model, Neighbourhood, Packed, Settings, WallSet},
    sim::Sim,
    stages::StepForceModel,
    structure::{NextParticleId, spawn_particle},
    systems::build_list,
};

/// One particle in a saved state, in packed slot order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedParticle<const D: usize> {
    /// Stable id.
    pub id: u64,
    /// Kind index.
    pub kind: u16,
    /// Cell id, if the particle belongs to a cell.
    pub cell: Option<u64>,
    /// Radius, m.
    pub radius: Real,
    /// Position, m.
    pub position: Vector<D>,
    /// Integrator velocity, m/s (for velocity Verlet, the half-step velocity).
    pub velocity: Vector<D>,
    /// Position at the last neighbour-list build, m.
    pub listed_position: Vector<D>,
    /// Radius at the last neighbour-list build, m.
    pub listed_radius: Real,
    /// Total force of the last step, N (the `Force` component).
    pub force: Vector<D>,
    /// Contact-force magnitude of the last step, N (the `ContactForce`
    /// component; 0 where it is not tracked).
    pub contact_force: Real,
}

/// Everything that evolves during a run (the model and settings come from the
/// scene and are rebuilt from it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimState<const D: usize> {
    /// Steps taken and simulated time.
    pub step: u64,
    /// Simulated time, s.
    pub time: Real,
    /// The time step, s.
    pub dt: Real,
    /// The factor on the kinds' masses as built ([`Sim::set_mass_scale`]).
    #[serde(default = "unit_mass_scale")]
    pub mass_scale: Real,
    /// The safety factor of an automatic or adaptive step
    /// ([`Sim::set_time_step_safety`]); `None` for a fixed step, or a state
    /// saved before the factor could change during a run (the scene's then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<Real>,
    /// The time-integration scheme ([`Sim::set_integrator`]); `None` for a
    /// state saved before the scheme could change during a run (the
    /// scene's then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<Integrator>,
    /// Whether the next step is the run's first (velocity Verlet's half kick).
    pub first_step: bool,
    /// Neighbour-list rebuilds so far.
    pub rebuilds: u64,
    /// The id the next spawned particle gets.
    pub next_id: u64,
    /// The walls, with their current motion.
    pub walls: Vec<Wall<D>>,
    /// Each wall's reaction at the last force evaluation.
    pub wall_reactions: Vec<WallReaction<D>>,
    /// The particles, in packed slot order.
    pub particles: Vec<SavedParticle<D>>,
    /// The rules' state (agent state kept in resources), by the name each rule
    /// gave it ([`crate::SimBuilder::checkpoint_resource`]).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub rule_state: BTreeMap<String, serde_json::Value>,
}

fn unit_mass_scale() -> Real {
    1.0
}

/// Saves and restores one resource of a rule's state.
struct KeptResource {
    name: String,
    save: fn(&World) -> Option<serde_json::Value>,
    restore: fn(&mut World, &serde_json::Value) -> Result<(), serde_json::Error>,
}

/// The resources saved in checkpoints besides the particles.
#[derive(Resource, Default)]
pub(crate) struct KeptResources(Vec<KeptResource>);

impl KeptResources {
    /// Keeps resource `R` under `name` (a later call for the same name replaces it).
    pub(crate) fn keep<R: Resource + Serialize + DeserializeOwned>(&mut self, name: &str) {
        fn save<R: Resource + Serialize>(world: &World) -> Option<serde_json::Value> {
            world.get_resource::<R>().and_then(|r| serde_json::to_value(r).ok())
        }
        fn restore<R: Resource + DeserializeOwned>(
            world: &mut World,
            value: &serde_json::Value,
        ) -> Result<(), serde_json::Error> {
            world.insert_resource(serde_json::from_value::<R>(value.clone())?);
            Ok(())
        }
        self.0.retain(|k| k.name != name);
        self.0.push(KeptResource { name: name.to_string(), save: save::<R>, restore: restore::<R> });
    }
}

/// Why a saved state cannot be restored into a simulation.
#[derive(Debug, thiserror::Error)]
pub enum RestoreError {
    /// The state names a kind the simulation does not have.
    #[error("particles[{index}].kind: kind index {kind} is not registered ({kinds} kinds)")]
    UnknownKind {
        /// Slot of the particle.
        index: usize,
        /// The kind index.
        kind: u16,
        /// Kinds registered.
        kinds: usize,
    },
    /// A rule's saved state does not fit the rule's resource.
    #[error("rule_state.{name}: {message}")]
    RuleState {
        /// The name the state was kept under.
        name: String,
        /// Why it does not fit.
        message: String,
    },
    /// The saved mass scale cannot be applied to the scene's kinds.
    #[error("mass_scale: {0}")]
    MassScale(String),
    /// The state and the simulation disagree on the number of walls.
    #[error("walls: the state has {saved} walls, the scene {scene}")]
    Walls {
        /// Walls in the state.
        saved: usize,
        /// Walls in the simulation.
        scene: usize,
    },
    /// A value of the state is out of range, or disagrees with the simulation.
    #[error("{field}: {message}")]
    Invalid {
        /// Where in the state, e.g. `particles[3].radius`.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> RestoreError {
    RestoreError::Invalid { field: field.into(), message: message.into() }
}

fn finite_vector<const D: usize>(field: &str, v: &Vector<D>) -> Result<(), RestoreError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(invalid(field, format!("must be finite, got {:?}", v.as_slice())))
    }
}

fn positive(field: &str, v: Real) -> Result<(), RestoreError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, format!("must be positive and finite, got {v:e}")))
    }
}

impl<const D: usize> SimState<D> {
    /// Checks the state on its own and against the simulation it is to be
    /// restored into: `kinds` kinds and `walls` the scene's walls (the name,
    /// kind, normal and drag of each must be the scene's; only the motion
    /// evolves). Every value must be finite and in range, and the ids unique
    /// and below `next_id`.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{ParticleSpec, SimBuilder};
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// let mut b = SimBuilder::<2>::new().threads(1);
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// let sim = b.build().unwrap();
    /// let mut state = sim.save_state();
    /// assert!(state.check(sim.kinds().len(), sim.walls()).is_ok());
    /// state.particles[0].radius = -1.0;
    /// let e = state.check(sim.kinds().len(), sim.walls()).unwrap_err();
    /// assert!(e.to_string().starts_with("particles[0].radius"));
    /// ```
    pub fn check(&self, kinds: usize, walls: &[Wall<D>]) -> Result<(), RestoreError> {
        positive("dt", self.dt)?;
        positive("mass_scale", self.mass_scale)?;
        if let Some(safety) = self.safety {
            positive("safety", safety)?;
        }
        if !(self.time >= 0.0 && self.time.is_finite()) {
            return Err(invalid("time", format!("must be finite and not negative, got {:e}", self.time)));
        }
        if self.particles.is_empty() {
            return Err(invalid("particles", "the state has no particles"));
        }
        if self.walls.len() != walls.len() {
            return Err(RestoreError::Walls { saved: self.walls.len(), scene: walls.len() });
        }
        for (i, (saved, scene)) in self.walls.iter().zip(walls).enumerate() {
            let same = saved.name == scene.name
                && saved.kind == scene.kind
                && saved.normal == scene.normal
                && saved.drag == scene.drag;
            if !same {
                return Err(invalid(
                    format!("walls[{i}]"),
                    format!(
                        "is not the scene's wall `{}` (name, kind, normal and drag must be the scene's)",
                        scene.name
                    ),
                ));
            }
            finite_vector(&format!("walls[{i}].origin"), &saved.origin)?;
            finite_vector(&format!("walls[{i}].velocity"), &saved.velocity)?;
        }
        if !self.wall_reactions.is_empty() && self.wall_reactions.len() != walls.len() {
            return Err(invalid(
                "wall_reactions",
                format!("{} reactions for {} walls", self.wall_reactions.len(), walls.len()),
            ));
        }
        for (i, r) in self.wall_reactions.iter().enumerate() {
            finite_vector(&format!("wall_reactions[{i}].contact"), &r.contact)?;
            finite_vector(&format!("wall_reactions[{i}].drag"), &r.drag)?;
        }
        let mut ids = std::collections::BTreeSet::new();
        for (index, p) in self.particles.iter().enumerate() {
            let field = |name: &str| format!("particles[{index}].{name}");
            if p.kind as usize >= kinds {
                return Err(RestoreError::UnknownKind { index, kind: p.kind, kinds });
            }
            if !ids.insert(p.id) {
                return Err(invalid(field("id"), format!("id {} appears twice", p.id)));
            }
            if p.id >= self.next_id {
                return Err(invalid(field("id"), format!("id {} is not below next_id {}", p.id, self.next_id)));
            }
            positive(&field("radius"), p.radius)?;
            positive(&field("listed_radius"), p.listed_radius)?;
            finite_vector(&field("position"), &p.position)?;
            finite_vector(&field("velocity"), &p.velocity)?;
            finite_vector(&field("listed_position"), &p.listed_position)?;
            finite_vector(&field("force"), &p.force)?;
            if !(p.contact_force >= 0.0 && p.contact_force.is_finite()) {
                return Err(invalid(
                    field("contact_force"),
                    format!("must be finite and not negative, got {:e}", p.contact_force),
                ));
            }
        }
        Ok(())
    }
}

impl<const D: usize, L: PairLaw> Sim<D, L> {
    /// The dynamic state, for a checkpoint. Call between steps.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{ParticleSpec, SimBuilder};
    /// let build = || {
    ///     let c = KindRegistry::paper().id("C").unwrap();
    ///     let mut b = SimBuilder::<2>::new().threads(1);
    ///     b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    ///     b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.6e-6, 0.0)));
    ///     b.build().unwrap()
    /// };
    /// let mut a = build();
    /// a.run_steps(10).unwrap();
    /// let saved = a.save_state();
    /// a.run_steps(10).unwrap();
    /// let mut resumed = build();
    /// resumed.restore_state(&saved).unwrap();
    /// resumed.run_steps(10).unwrap();
    /// assert_eq!(a.positions(), resumed.positions());
    /// ```
    pub fn save_state(&self) -> SimState<D> {
        let world = self.resources();
        let packed = world.resource::<Packed<D>>();
        let hood = world.resource::<Neighbourhood<D>>();
        let clock = world.resource::<Clock>();
        let (listed_x, listed_r) = hood.tracker.recorded();
        let settings = world.resource::<Settings>();
        let forces = StepForceModel::of(world.resource::<Model<L>>(), settings);
        // the components hold the last step's forces unless they lag the
        // buffers, which then still hold that step (`Sim::sync_components`)
        let force = |s: usize| {
            let component = || world.get::<Force<D>>(packed.entity[s]).map(|f| f.0);
            let from_buffers = packed.components_stale.then(|| forces.last_step(packed, s).map(|(t, _)| t)).flatten();
            from_buffers.or_else(component).unwrap_or_else(Vector::zeros)
        };
        let contact = |s: usize| {
            if packed.components_stale {
                packed.sums.contact(s)
            } else {
                world.get::<ContactForce>(packed.entity[s]).map_or(0.0, |c| c.0)
            }
        };
        let particles = (0..packed.len())
            .map(|s| SavedParticle {
                id: packed.id[s],
                kind: packed.kind[s],
                cell: (packed.cell[s] != CellId::NONE_PACKED).then_some(packed.cell[s]),
                radius: packed.radius[s],
                position: packed.position[s],
                velocity: packed.velocity[s],
                listed_position: listed_x.get(s).copied().unwrap_or(packed.position[s]),
                listed_radius: listed_r.get(s).copied().unwrap_or(packed.radius[s]),
                force: force(s),
                contact_force: contact(s),
            })
            .collect();
        SimState {
            step: clock.step,
            time: clock.time,
            dt: settings.dt,
            mass_scale: world.resource::<Model<L>>().mass_scale,
            safety: self.time_step_safety(),
            integrator: Some(settings.integrator),
            first_step: packed.first_step,
            rebuilds: hood.rebuilds,
            next_id: world.resource::<NextParticleId>().0,
            walls: world.resource::<WallSet<D>>().walls.clone(),
            wall_reactions: world.resource::<WallSet<D>>().reactions.clone(),
            particles,
            rule_state: world
                .get_resource::<KeptResources>()
                .map(|kept| kept.0.iter().filter_map(|k| Some((k.name.clone(), (k.save)(world)?))).collect())
                .unwrap_or_default(),
        }
    }

    /// Replaces the dynamic state with a saved one; the next step continues the
    /// saved run exactly, and the forces read before it are the saved run's.
    /// The simulation must come from the same scene; a state that fails
    /// [`SimState::check`] is refused and nothing is replaced.
    pub fn restore_state(&mut self, state: &SimState<D>) -> Result<(), RestoreError> {
        state.check(self.kinds().len(), self.walls())?;
        if let Some(integrator) = state.integrator {
            let present = |id: KindId| state.particles.iter().any(|p| p.kind == id.0);
            check_integrator_drag(integrator, self.kinds(), present)
                .map_err(|e| invalid("integrator", e.to_string()))?;
        }
        let track_contact = self.resources().resource::<Settings>().track_contact;
        let world = self.world_mut();
        if let Some(kept) = world.remove_resource::<KeptResources>() {
            let restored = kept.0.iter().try_for_each(|k| match state.rule_state.get(&k.name) {
                Some(value) => (k.restore)(world, value)
                    .map_err(|e| RestoreError::RuleState { name: k.name.clone(), message: e.to_string() }),
                None => Err(RestoreError::RuleState { name: k.name.clone(), message: "missing from the state".into() }),
            });
            world.insert_resource(kept);
            restored?;
        }
        world
            .resource_mut::<Model<L>>()
            .scale_masses(state.mass_scale)
            .map_err(|e| RestoreError::MassScale(e.to_string()))?;
        let old: Vec<Entity> = world.query_filtered::<Entity, bevy_ecs::query::With<Particle>>().iter(world).collect();
        for e in old {
            world.despawn(e);
        }
        let boundary = world.resource::<Packed<D>>().boundary;
        let watch_changes = world.resource::<Packed<D>>().watch_changes;
        let mut packed =
            Packed::<D> { first_step: state.first_step, boundary, watch_changes, touched: true, ..Default::default() };
        for (slot, p) in state.particles.iter().enumerate() {
            let spec = ParticleSpec {
                kind: KindId(p.kind),
                position: p.position,
                velocity: p.velocity,
                radius: Some(p.radius),
                cell: p.cell.map(CellId),
            };
            let mut e = spawn_particle(world, ParticleId(p.id), &spec, p.radius, track_contact);
            e.insert((PackSlot(slot as u32), Force(p.force)));
            if track_contact {
                e.insert(ContactForce(p.contact_force));
            }
            packed.entity.push(e.id());
            packed.id.push(p.id);
            packed.kind.push(p.kind);
            packed.cell.push(p.cell.unwrap_or(CellId::NONE_PACKED));
            packed.radius.push(p.listed_radius);
            packed.position.push(p.listed_position);
            packed.velocity.push(p.velocity);
        }
        world.resource_scope(|world, mut hood: bevy_ecs::world::Mut<Neighbourhood<D>>| {
            build_list(&packed, &mut hood, world.resource::<Model<L>>(), world.resource::<Settings>());
            hood.rebuilds = state.rebuilds;
            // a checkpoint is taken between steps, where no bound is due
            hood.bound_due = false;
        });
        for (slot, p) in state.particles.iter().enumerate() {
            packed.radius[slot] = p.radius;
            packed.position[slot] = p.position;
        }
        world.insert_resource(packed);
        world.insert_resource(Clock { step: state.step, time: state.time });
        world.insert_resource(NextParticleId(state.next_id));
        let mut settings = world.resource_mut::<Settings>();
        settings.dt = state.dt;
        if let Some(integrator) = state.integrator {
            settings.integrator = integrator;
        }
        if let Some(step) = state.safety.and_then(|saved| settings.time_step.with_safety(saved)) {
            settings.time_step = step;
        }
        let mut walls = world.resource_mut::<WallSet<D>>();
        walls.walls = state.walls.clone();
        walls.reactions = state.wall_reactions.clone();
        Ok(())
    }
}
