//! Assembling a simulation: kinds, law, interactions, integrator, time step,
//! particles, walls and plugins.

use bevy_ecs::{
    schedule::{IntoScheduleConfigs, Schedule},
    system::ScheduleSystem,
    world::World,
};
use serde::{Deserialize, Serialize};
use tessera_core::{
    Boundary, CellId, KindId, KindRegistry, ParameterError, ParticleId, Real, Vector, math::assert_supported_dimension,
};
use tessera_integrate::{Guard, Integrator};
use tessera_mechanics::{CriticalStep, InteractionSpec, InteractionTable, PairLaw, PaperLaw, Wall};
use tessera_spatial::{SkinTracker, VerletList};

use crate::{
    Sim, TesseraSet,
    cell_sensing::{CellAggregates, CellSensingWhen},
    resources::{Clock, Halt, Model, Neighbourhood, Packed, Settings, WallSet, motion_tables},
    rules::{CurrentPhase, RuleBook, RuleRecord, RuleWhen, Seed},
    schedule::step_schedule,
    state::KeptResources,
    step_choice::{StepChoice, choose_step},
    structure::{self, Edits, NextParticleId},
    systems::{self, SyncForRules},
};

/// How the time step is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TimeStep {
    /// `dt = safety * critical step`.
    Auto {
        /// The safety factor, in (0, 1].
        safety: Real,
    },
    /// `dt = safety * configuration estimate`, made again at every
    /// neighbour-list rebuild, with every listed overlap deepened by the skin:
    /// the most it can deepen before the next rebuild, so the step holds until
    /// then. It follows the contacts instead of assuming the overlap cap.
    /// When no listed pair can come into range before the next rebuild,
    /// nothing constrains the step, and dt stays as it was.
    Adaptive {
        /// The safety factor, in (0, 1].
        safety: Real,
    },
    /// A fixed step, checked against the critical step.
    Fixed {
        /// The step, s.
        dt: Real,
    },
}

impl TimeStep {
    /// The safety factor of an automatic or adaptive step; `None` for a
    /// fixed one.
    ///
    /// ```
    /// use tessera_sim::TimeStep;
    /// assert_eq!(TimeStep::Adaptive { safety: 0.5 }.safety(), Some(0.5));
    /// assert_eq!(TimeStep::Fixed { dt: 1e-6 }.safety(), None);
    /// ```
    pub fn safety(&self) -> Option<Real> {
        match *self {
            Self::Auto { safety } | Self::Adaptive { safety } => Some(safety),
            Self::Fixed { .. } => None,
        }
    }

    /// The same policy with another safety factor; `None` for a fixed step,
    /// which has none.
    ///
    /// ```
    /// use tessera_sim::TimeStep;
    /// assert_eq!(TimeStep::Auto { safety: 0.5 }.with_safety(0.25), Some(TimeStep::Auto { safety: 0.25 }));
    /// assert_eq!(TimeStep::Fixed { dt: 1e-6 }.with_safety(0.25), None);
    /// ```
    pub fn with_safety(self, safety: Real) -> Option<Self> {
        match self {
            Self::Auto { .. } => Some(Self::Auto { safety }),
            Self::Adaptive { .. } => Some(Self::Adaptive { safety }),
            Self::Fixed { .. } => None,
        }
    }
}

/// The time-step policy.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeStepPolicy {
    /// How dt is chosen.
    pub step: TimeStep,
    /// Largest overlap the pair-type estimate assumes, as a fraction of the smaller radius.
    pub overlap_cap: Real,
    /// Re-check the critical step of the current configuration at every
    /// neighbour-list rebuild and halt when dt exceeds it.
    pub recheck: bool,
    /// Allow dt above the critical step (for stability studies; the run may blow up,
    /// and the guard then halts it).
    pub allow_above_critical: bool,
}

impl Default for TimeStepPolicy {
    fn default() -> Self {
        Self { step: TimeStep::Auto { safety: 0.5 }, overlap_cap: 0.2, recheck: true, allow_above_critical: false }
    }
}

impl TimeStepPolicy {
    /// `dt = safety * critical`.
    pub fn auto(safety: Real) -> Self {
        Self { step: TimeStep::Auto { safety }, ..Self::default() }
    }

    /// A fixed `dt`, checked against the critical step.
    pub fn fixed(dt: Real) -> Self {
        Self { step: TimeStep::Fixed { dt }, ..Self::default() }
    }
}

/// A particle to create.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleSpec<const D: usize> {
    /// Its kind.
    pub kind: KindId,
    /// Position, m.
    pub position: Vector<D>,
    /// Initial velocity, m/s.
    pub velocity: Vector<D>,
    /// Radius, m; the kind's default when `None`.
    pub radius: Option<Real>,
    /// The cell it belongs to.
    pub cell: Option<CellId>,
}

impl<const D: usize> ParticleSpec<D> {
    /// A particle of `kind` at rest at `position`, with the kind's radius.
    pub fn new(kind: KindId, position: Vector<D>) -> Self {
        Self { kind, position, velocity: Vector::zeros(), radius: None, cell: None }
    }

    /// With an initial velocity, m/s.
    pub fn with_velocity(mut self, velocity: Vector<D>) -> Self {
        self.velocity = velocity;
        self
    }

    /// With its own radius, m.
    pub fn with_radius(mut self, radius: Real) -> Self {
        self.radius = Some(radius);
        self
    }

    /// As a member of `cell`.
    pub fn in_cell(mut self, cell: CellId) -> Self {
        self.cell = Some(cell);
        self
    }
}

/// Why a simulation could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// A parameter is out of range.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// The fixed step exceeds the critical step.
    #[error("time_step.dt: {dt:.6e} s exceeds the critical step {critical:.6e} s set by {source_text}")]
    AboveCritical {
        /// The requested step, s.
        dt: Real,
        /// The critical step, s.
        critical: Real,
        /// What sets the critical step, in words.
        source_text: String,
    },
    /// Nothing constrains an automatic step.
    #[error("time_step: nothing constrains an automatic step (no interacting particles); give a fixed dt")]
    Unconstrained,
    /// The systems added by plugins or rules cannot be ordered.
    #[error("systems: {0}")]
    Schedule(String),
}

/// Extends a simulation under construction: adds systems, resources, kinds.
///
/// Closures are plugins:
/// ```
/// use tessera_sim::{SimBuilder, TesseraSet};
/// fn count_steps() {}
/// let builder = SimBuilder::<2>::new().add_plugin(|b: &mut SimBuilder<2>| {
///     b.add_systems(TesseraSet::Observe, count_steps);
/// });
/// ```
pub trait Plugin<const D: usize, L: PairLaw> {
    /// Adds what the plugin provides to `builder`.
    fn build(&self, builder: &mut SimBuilder<D, L>);
}

impl<const D: usize, L: PairLaw, F: Fn(&mut SimBuilder<D, L>)> Plugin<D, L> for F {
    fn build(&self, builder: &mut SimBuilder<D, L>) {
        self(builder)
    }
}

type Deferred = Box<dyn FnOnce(&mut World, &mut Schedule)>;

/// Builds a [`Sim`]. Every setting has a default: the paper's kinds (Table 2),
/// Table 1 interactions, the paper's law and Verlet, an automatic step at safety 0.5.
pub struct SimBuilder<const D: usize, L: PairLaw = PaperLaw> {
    kinds: KindRegistry,
    law: L,
    interactions: InteractionSpec<L::Override>,
    integrator: Integrator,
    time_step: TimeStepPolicy,
    guard: Guard,
    skin: Option<Real>,
    threads: usize,
    track_contact: bool,
    particles: Vec<ParticleSpec<D>>,
    walls: Vec<Wall<D>>,
    deferred: Vec<Deferred>,
    /// Whether a user's systems were added outside the rules (pack then looks
    /// for changed components every step, and writeback copies every step).
    user_systems: bool,
    rules: Vec<RuleRecord>,
    pub(crate) cell_sensing: Vec<RuleWhen>,
    /// Kinds and radii rules may create beyond the initial particles.
    expected: Vec<(KindId, Real)>,
    boundary: Boundary<D>,
    time_stages: bool,
    seed: u64,
}

impl<const D: usize> SimBuilder<D, PaperLaw> {
    /// The paper's model: its kinds, Table 1 and eqs 1-12.
    pub fn new() -> Self {
        Self::with_law(PaperLaw::default(), InteractionSpec::paper())
    }
}

impl<const D: usize> Default for SimBuilder<D, PaperLaw> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const D: usize, L: PairLaw> SimBuilder<D, L> {
    /// A builder for another pair law, with its interaction matrix.
    pub fn with_law(law: L, interactions: InteractionSpec<L::Override>) -> Self {
        const { assert_supported_dimension::<D>() };
        Self {
            kinds: KindRegistry::paper(),
            law,
            interactions,
            integrator: Integrator::default(),
            time_step: TimeStepPolicy::default(),
            guard: Guard::default(),
            skin: None,
            threads: 0,
            track_contact: false,
            particles: Vec::new(),
            walls: Vec::new(),
            deferred: Vec::new(),
            user_systems: false,
            rules: Vec::new(),
            cell_sensing: Vec::new(),
            expected: Vec::new(),
            boundary: Boundary::Open,
            time_stages: false,
            seed: 0,
        }
    }

    /// Replaces the kind registry.
    pub fn kinds(mut self, kinds: KindRegistry) -> Self {
        self.kinds = kinds;
        self
    }

    /// The kind registry, to register kinds.
    pub fn kinds_mut(&mut self) -> &mut KindRegistry {
        &mut self.kinds
    }

    /// Replaces the pair law.
    pub fn law(mut self, law: L) -> Self {
        self.law = law;
        self
    }

    /// Replaces the interaction matrix.
    pub fn interactions(mut self, interactions: InteractionSpec<L::Override>) -> Self {
        self.interactions = interactions;
        self
    }

    /// The integration scheme.
    pub fn integrator(mut self, integrator: Integrator) -> Self {
        self.integrator = integrator;
        self
    }

    /// The time-step policy.
    pub fn time_step(mut self, policy: TimeStepPolicy) -> Self {
        self.time_step = policy;
        self
    }

    /// The guard's limits.
    pub fn guard(mut self, guard: Guard) -> Self {
        self.guard = guard;
        self
    }

    /// The Verlet-list skin, m (default: 0.3 x the smallest particle radius).
    pub fn skin(mut self, skin: Real) -> Self {
        self.skin = Some(skin);
        self
    }

    /// The seed every random stream of the run derives from (default 0).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Records a rule; returns its slot (the number of rules before it).
    pub(crate) fn record_rule(&mut self, rule: RuleRecord) -> usize {
        self.rules.push(rule);
        self.rules.len() - 1
    }

    /// Changes the step schedule when the simulation is built: adds the
    /// systems of a rule (which run when the [`RuleBook`] says, so that pack
    /// and the copy into components follow it) or of cell sensing (which
    /// reads the packed buffers alone).
    pub(crate) fn configure_schedule(&mut self, f: impl FnOnce(&mut Schedule) + 'static) {
        self.deferred.push(Box::new(move |_, schedule| f(schedule)));
    }

    /// Open space (the default) or a periodic box. Each box length must be at
    /// least twice the longest listed distance (two largest radii, the longest
    /// interaction range and the skin), so that every pair has one image within
    /// reach; the build checks it.
    ///
    /// ```
    /// use tessera_core::{Boundary, KindRegistry, Vector};
    /// use tessera_sim::{ParticleSpec, SimBuilder};
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// let periodic = Boundary::Periodic { origin: Vector::<2>::zeros(), lengths: Vector::<2>::new(20e-6, 20e-6) };
    /// let mut b = SimBuilder::<2>::new().threads(1).boundary(periodic);
    /// // two particles touching across the box's left and right faces
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.1e-6, 10e-6)));
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::new(19.6e-6, 10e-6)));
    /// let mut sim = b.build().unwrap();
    /// assert_eq!(sim.neighbour_entries(), 2);
    /// ```
    pub fn boundary(mut self, boundary: Boundary<D>) -> Self {
        self.boundary = boundary;
        self
    }

    /// Accumulate the wall time of each stage of the step ([`crate::StageTimes`],
    /// read with [`crate::Sim::stage_times`]); off by default.
    pub fn time_stages(mut self, on: bool) -> Self {
        self.time_stages = on;
        self
    }

    /// Worker threads (0: one per core).
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// Compute per-particle contact-force magnitudes ([`ContactForce`](tessera_core::ContactForce)).
    pub fn track_contact_force(mut self, on: bool) -> Self {
        self.track_contact = on;
        self
    }

    /// Adds a particle; ids are given in the order of addition.
    pub fn add_particle(&mut self, particle: ParticleSpec<D>) -> &mut Self {
        self.particles.push(particle);
        self
    }

    /// Adds a wall or plate.
    pub fn add_wall(&mut self, wall: Wall<D>) -> &mut Self {
        self.walls.push(wall);
        self
    }

    /// Applies a plugin.
    pub fn add_plugin(mut self, plugin: impl Plugin<D, L>) -> Self {
        plugin.build(&mut self);
        self
    }

    /// Adds systems to one of the step's sets.
    pub fn add_systems<M>(
        &mut self,
        set: TesseraSet,
        systems: impl IntoScheduleConfigs<ScheduleSystem, M> + 'static,
    ) -> &mut Self {
        self.deferred.push(Box::new(move |_, schedule| {
            schedule.add_systems(systems.in_set(set));
        }));
        self.user_systems = true;
        self
    }

    /// Inserts a resource (a rule's parameters or state).
    pub fn insert_resource<R: bevy_ecs::resource::Resource>(&mut self, resource: R) -> &mut Self {
        self.deferred.push(Box::new(move |world, _| {
            world.insert_resource(resource);
        }));
        self
    }

    /// Declares that a rule may create particles of `kind` up to `radius` (m;
    /// None: the kind's radius), by spawning, growing or changing kinds, so the
    /// time step is chosen for them too and not only for the initial particles.
    /// A kind that is not registered is reported when the simulation is built.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{ParticleSpec, SimBuilder};
    /// let kinds = KindRegistry::paper();
    /// let (c, m) = (kinds.id("C").unwrap(), kinds.id("M").unwrap());
    /// let build = |expect: bool| {
    ///     let mut b = SimBuilder::<2>::new().threads(1);
    ///     b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    ///     b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.5e-6, 0.0)));
    ///     if expect {
    ///         b.expect_particles(m, None); // M is 10^4 times stiffer than C
    ///     }
    ///     b.build().unwrap().dt()
    /// };
    /// assert!(build(true) < build(false));
    /// ```
    pub fn expect_particles(&mut self, kind: KindId, radius: Option<Real>) -> &mut Self {
        let radius = radius.unwrap_or_else(|| self.kinds.try_get(kind).map_or(0.0, |k| k.radius));
        self.expected.push((kind, radius));
        self
    }

    /// Saves resource `R` (a rule's agent state) in checkpoints under `name`,
    /// so a resumed run continues with it; a rule calls this for each resource
    /// whose contents change during a run.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{ParticleSpec, SimBuilder};
    /// #[derive(bevy_ecs::resource::Resource, serde::Serialize, serde::Deserialize)]
    /// struct Divisions(u64);
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// let mut b = SimBuilder::<2>::new().threads(1);
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// b.insert_resource(Divisions(3));
    /// b.checkpoint_resource::<Divisions>("my_rule.divisions");
    /// let saved = b.build().unwrap().save_state();
    /// assert_eq!(saved.rule_state["my_rule.divisions"], serde_json::json!(3));
    /// ```
    pub fn checkpoint_resource<R>(&mut self, name: &str) -> &mut Self
    where
        R: bevy_ecs::resource::Resource + Serialize + serde::de::DeserializeOwned,
    {
        let name = name.to_string();
        self.deferred.push(Box::new(move |world, _| {
            world.get_resource_or_insert_with(KeptResources::default).keep::<R>(&name);
        }));
        self
    }

    fn validate(&self) -> Result<(), ParameterError> {
        let finite = |v: &Vector<D>| v.iter().all(|c| c.is_finite());
        if let Boundary::Periodic { origin, lengths } = &self.boundary {
            if let Some(d) = (0..D).find(|&d| !(lengths[d].is_finite() && lengths[d] > 0.0)) {
                return Err(ParameterError::new(
                    format!("boundary.lengths[{d}]"),
                    lengths[d],
                    "must be finite and > 0",
                ));
            }
            if !finite(origin) {
                return Err(ParameterError::new(
                    "boundary.origin",
                    format!("{:?}", origin.as_slice()),
                    "must be finite",
                ));
            }
        }
        for (kind, radius) in &self.expected {
            if self.kinds.try_get(*kind).is_none() {
                return Err(ParameterError::new("expected_particles.kind", kind.0, "names no registered kind"));
            }
            if !(radius.is_finite() && *radius > 0.0) {
                return Err(ParameterError::new("expected_particles.radius", radius, "must be finite and > 0"));
            }
        }
        for (i, p) in self.particles.iter().enumerate() {
            if self.kinds.try_get(p.kind).is_none() {
                return Err(ParameterError::new(format!("particles[{i}].kind"), p.kind.0, "names no registered kind"));
            }
            if !finite(&p.position) {
                return Err(ParameterError::new(
                    format!("particles[{i}].position"),
                    format!("{:?}", p.position.as_slice()),
                    "must be finite",
                ));
            }
            if !finite(&p.velocity) {
                return Err(ParameterError::new(
                    format!("particles[{i}].velocity"),
                    format!("{:?}", p.velocity.as_slice()),
                    "must be finite",
                ));
            }
            if let Some(r) = p.radius
                && !(r.is_finite() && r > 0.0)
            {
                return Err(ParameterError::new(format!("particles[{i}].radius"), r, "must be finite and > 0"));
            }
        }
        for (w, wall) in self.walls.iter().enumerate() {
            if self.kinds.try_get(wall.kind).is_none() {
                return Err(ParameterError::new(format!("walls[{w}].kind"), wall.kind.0, "names no registered kind"));
            }
            if !((wall.normal.norm() - 1.0).abs() < 1e-9) {
                return Err(ParameterError::new(
                    format!("walls[{w}].normal"),
                    format!("{:?}", wall.normal.as_slice()),
                    "must be a unit vector",
                ));
            }
            if !finite(&wall.origin) || !finite(&wall.velocity) {
                return Err(ParameterError::new(
                    format!("walls[{w}].origin"),
                    format!("{:?}", wall.origin.as_slice()),
                    "origin and velocity must be finite",
                ));
            }
        }
        let t = &self.time_step;
        match t.step {
            TimeStep::Auto { safety } | TimeStep::Adaptive { safety } if !(safety > 0.0 && safety <= 1.0) => {
                return Err(ParameterError::new("time_step.safety", safety, "must lie in (0, 1]"));
            }
            TimeStep::Fixed { dt } if !(dt.is_finite() && dt > 0.0) => {
                return Err(ParameterError::new("time_step.dt", dt, "must be finite and > 0"));
            }
            _ => {}
        }
        if !(t.overlap_cap.is_finite() && t.overlap_cap > 0.0) {
            return Err(ParameterError::new("time_step.overlap_cap", t.overlap_cap, "must be finite and > 0"));
        }
        if let Some(s) = self.skin
            && !(s.is_finite() && s >= 0.0)
        {
            return Err(ParameterError::new("skin", s, "must be finite and >= 0"));
        }
        if !(self.guard.max_step_fraction.is_finite() && self.guard.max_step_fraction > 0.0) {
            return Err(ParameterError::new(
                "guard.max_step_fraction",
                self.guard.max_step_fraction,
                "must be finite and > 0",
            ));
        }
        Ok(())
    }

    /// Validates everything, creates the world, chooses the time step and the schedule.
    pub fn build(self) -> Result<Sim<D, L>, BuildError> {
        self.validate()?;
        let table = InteractionTable::build(&self.law, &self.kinds, &self.interactions)?;
        let mut present = vec![None::<Real>; self.kinds.len()];
        let initial = self.particles.iter().map(|p| (p.kind, p.radius.unwrap_or(self.kinds.get(p.kind).radius)));
        for (kind, r) in initial.chain(self.expected.iter().copied()) {
            let slot = &mut present[kind.index()];
            *slot = Some(slot.map_or(r, |old| old.max(r)));
        }
        check_integrator_drag(self.integrator, &self.kinds, |id| present[id.index()].is_some())?;
        let (motion, inertia) = motion_tables(&self.kinds);
        let built_mass = self.kinds.iter().map(|(_, k)| k.mass).collect();
        let drag = self.kinds.iter().any(|(id, k)| present[id.index()].is_some() && k.drag > 0.0);
        let beta = self.kinds.iter().map(|(_, k)| k.drag).collect();
        let smallest = present.iter().flatten().copied().fold(Real::INFINITY, Real::min);
        let skin = self.skin.unwrap_or(if smallest.is_finite() { 0.3 * smallest } else { 0.0 });

        let mut world = World::new();
        let model = Model {
            law: self.law,
            table,
            kinds: self.kinds,
            beta,
            motion,
            inertia,
            drag,
            built_mass,
            mass_scale: 1.0,
            present_radius: present,
        };
        let settings = Settings {
            integrator: self.integrator,
            dt: 0.0,
            guard: self.guard,
            skin,
            overlap_cap: self.time_step.overlap_cap,
            track_contact: self.track_contact,
            recheck_critical: self.time_step.recheck,
            allow_above_critical: self.time_step.allow_above_critical,
            time_step: self.time_step.step,
        };
        for (n, p) in self.particles.iter().enumerate() {
            let radius = p.radius.unwrap_or(model.kinds.get(p.kind).radius);
            let p = ParticleSpec { position: self.boundary.wrap(p.position), ..p.clone() };
            structure::spawn_particle(&mut world, ParticleId(n as u64), &p, radius, self.track_contact);
        }
        world.insert_resource(WallSet { reactions: Vec::new(), walls: self.walls });
        if let Boundary::Periodic { lengths, .. } = &self.boundary {
            let max_radius = model.present_radius.iter().flatten().copied().fold(0.0, Real::max);
            let reach = 2.0 * max_radius + model.table.max_range() + skin;
            if let Some(d) = (0..D).find(|&d| lengths[d] < 2.0 * reach) {
                return Err(ParameterError::new(
                    format!("boundary.lengths[{d}]"),
                    lengths[d],
                    format!("must be at least twice the longest listed distance, 2 x {reach:.4e} m"),
                )
                .into());
            }
        }
        world.insert_resource(Packed::<D> {
            first_step: true,
            boundary: self.boundary,
            watch_changes: self.user_systems,
            ..Default::default()
        });
        world.insert_resource(Neighbourhood::<D> {
            list: VerletList::default(),
            tracker: SkinTracker::new(skin),
            rebuilds: 0,
            bound_due: false,
        });
        world.insert_resource(Clock::default());
        world.insert_resource(Halt::default());
        world.insert_resource(Edits::<D>::default());
        world.insert_resource(NextParticleId(self.particles.len() as u64));
        world.insert_resource(Seed(self.seed));
        world.insert_resource(CurrentPhase::default());
        world.insert_resource(RuleBook(self.rules));
        if !self.cell_sensing.is_empty() {
            world.insert_resource(CellSensingWhen(self.cell_sensing));
            world.insert_resource(CellAggregates::<D>::default());
        }
        world.insert_resource(settings);
        world.insert_resource(model);

        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads)
            .build()
            .map_err(|e| ParameterError::new("threads", self.threads, format!("cannot start the thread pool: {e}")))?;

        // Pack and build the neighbour list once to estimate the critical step.
        let mut prepare = step_schedule();
        prepare.add_systems((
            systems::pack::<D>.in_set(TesseraSet::Pack),
            systems::neighbours::<L, D>.in_set(TesseraSet::Neighbours),
        ));
        world.resource_mut::<Settings>().recheck_critical = false;
        pool.install(|| prepare.run(&mut world));
        // the step is chosen below, from this list; no force pass bounds it again
        world.resource_mut::<Neighbourhood<D>>().bound_due = false;
        let StepChoice { critical, dt } = choose_step::<L, D>(&world)?;
        {
            let mut settings = world.resource_mut::<Settings>();
            settings.dt = dt;
            settings.recheck_critical = self.time_step.recheck;
        }

        let mut schedule = step_schedule();
        schedule.add_systems((
            structure::apply_edits::<L, D>.in_set(TesseraSet::Structure),
            systems::pack::<D>.in_set(TesseraSet::Pack),
            systems::neighbours::<L, D>.in_set(TesseraSet::Neighbours),
            systems::forces::<L, D>.in_set(TesseraSet::Forces),
            systems::integrate::<L, D>.in_set(TesseraSet::Integrate),
            systems::writeback::<L, D>.in_set(TesseraSet::Writeback),
            systems::sync_for_rules::<L, D>.in_set(SyncForRules),
        ));
        schedule.configure_sets(SyncForRules.before(TesseraSet::Rules));
        if self.time_stages {
            world.insert_resource(crate::StageTimes::default());
            crate::stage_clock::add_markers(&mut schedule);
        }
        for deferred in self.deferred {
            deferred(&mut world, &mut schedule);
        }
        // a user's systems with ambiguous order fail here, not at the first step
        if let Err(e) = schedule.initialize(&mut world) {
            return Err(BuildError::Schedule(e.to_string(schedule.graph(), &world)));
        }
        Ok(Sim::assemble(world, schedule, pool, critical, self.threads))
    }
}

/// Convenience used by [`Sim`] to name a critical step's source in messages.
pub(crate) fn critical_source_text(kinds: &KindRegistry, ids: &[u64], critical: &CriticalStep) -> String {
    use tessera_mechanics::CriticalSource;
    match &critical.source {
        CriticalSource::Unconstrained => "nothing".into(),
        CriticalSource::PairType { kind, other, wall } => format!(
            "the {}-{} {} at the overlap cap",
            kinds.name(*kind),
            kinds.name(*other),
            if *wall { "particle-wall contact" } else { "pair" }
        ),
        CriticalSource::Particle { index, partner } => match partner {
            Some(j) => format!("particle {} and its neighbour {}", ids[*index], ids[*j]),
            None => format!("particle {}", ids[*index]),
        },
    }
}

/// The overdamped integrator needs a medium drag on every mobile kind
/// present: relative drag alone cannot resist a rigid translation. The error
/// names the first kind without one.
pub(crate) fn check_integrator_drag(
    integrator: Integrator,
    kinds: &KindRegistry,
    present: impl Fn(KindId) -> bool,
) -> Result<(), ParameterError> {
    if !integrator.is_overdamped() {
        return Ok(());
    }
    match kinds.iter().find(|(id, kind)| present(*id) && !kind.fixed && kind.medium_drag <= 0.0) {
        Some((_, kind)) => Err(ParameterError::new(
            format!("kinds.{}.medium_drag", kind.name),
            kind.medium_drag,
            "must be > 0 for the overdamped integrator (relative drag alone cannot resist a rigid translation)",
        )),
        None => Ok(()),
    }
}
