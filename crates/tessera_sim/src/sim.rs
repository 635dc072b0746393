//! A built simulation: stepping, and read access to its state.

use bevy_ecs::{change_detection::DetectChangesMut, schedule::Schedule, world::World};
use tessera_core::{
    InstabilityError, Kind, KindId, KindRegistry, Particle, ParticleId, Position, Radius, Real, Vector, Velocity,
};
use tessera_mechanics::{
    CriticalStep, PairLaw, Wall, WallReaction,
    anchoring::{KindDrag, Tie, drag_ties},
};

use crate::{
    builder::critical_source_text,
    resources::{Clock, Halt, Model, Neighbourhood, Packed, Settings, WallSet},
    stages::StepForceModel,
    systems::{WritebackData, copy_to_components},
};

/// Why a step failed.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The simulation went unstable.
    #[error(transparent)]
    Unstable(#[from] InstabilityError),
}

/// One particle's state, as stored in its components.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleSnapshot<const D: usize> {
    /// Stable id.
    pub id: ParticleId,
    /// Kind.
    pub kind: KindId,
    /// Position, m.
    pub position: Vector<D>,
    /// Velocity, m/s.
    pub velocity: Vector<D>,
    /// Radius, m.
    pub radius: Real,
}

/// The forces on one particle at the start of the last step.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceBreakdown<const D: usize> {
    /// Stable id.
    pub id: ParticleId,
    /// Pair-law and wall forces, N.
    pub pair: Vector<D>,
    /// Drag (relative and medium), N.
    pub drag: Vector<D>,
    /// Everything, including external forces, N.
    pub total: Vector<D>,
    /// n_I: neighbours inside the influence range (counted when drag is on).
    pub neighbours: u32,
}

/// One particle within reach of a wall, and the wall's pair-law force on it.
#[derive(Clone, Debug, PartialEq)]
pub struct WallContact<const D: usize> {
    /// Stable id.
    pub id: ParticleId,
    /// Position, m.
    pub position: Vector<D>,
    /// Radius, m.
    pub radius: Real,
    /// Overlap with the wall, m (negative: apart, inside the influence range).
    pub overlap: Real,
    /// The wall's force on the particle along the wall normal, N (positive:
    /// pushed away from the wall).
    pub normal_force: Real,
}

/// A running simulation.
pub struct Sim<const D: usize, L: PairLaw> {
    world: World,
    schedule: Schedule,
    pool: std::sync::Arc<rayon::ThreadPool>,
    critical: CriticalStep,
    threads: usize,
    law: std::marker::PhantomData<L>,
}

impl<const D: usize, L: PairLaw> Sim<D, L> {
    pub(crate) fn assemble(
        world: World,
        schedule: Schedule,
        pool: rayon::ThreadPool,
        critical: CriticalStep,
        threads: usize,
    ) -> Self {
        Self { world, schedule, pool: std::sync::Arc::new(pool), critical, threads, law: std::marker::PhantomData }
    }

    pub(crate) fn describe_source(world: &World, critical: &CriticalStep) -> String {
        critical_source_text(&world.resource::<Model<L>>().kinds, &world.resource::<Packed<D>>().id, critical)
    }

    /// Takes one step.
    pub fn step(&mut self) -> Result<(), SimError> {
        self.steps_while(|_, taken| taken < 1)
    }

    /// Takes `n` steps, stopping at the first error.
    pub fn run_steps(&mut self, n: u64) -> Result<(), SimError> {
        self.steps_while(|_, taken| taken < n)
    }

    /// Steps until the simulated time reaches `t` (s).
    pub fn run_until(&mut self, t: Real) -> Result<(), SimError> {
        self.steps_while(|clock, _| clock.time < t)
    }

    /// Runs `f` inside the simulation's thread pool. A driver that steps one
    /// step at a time (to write outputs between steps) enters the pool once
    /// this way instead of once per step, which on a small scene is a large
    /// part of the step's cost (a thread hand-over each time). The pool's
    /// other threads are kept awake until `f` returns, taking work as soon
    /// as a step offers it; they stay busy meanwhile, also while `f` writes.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{ParticleSpec, SimBuilder};
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// let mut b = SimBuilder::<2>::new().threads(2);
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// let mut sim = b.build().unwrap();
    /// let steps = sim.in_pool(|sim| {
    ///     for _ in 0..3 {
    ///         sim.step().unwrap();
    ///     }
    ///     sim.clock().step
    /// });
    /// assert_eq!(steps, 3);
    /// ```
    pub fn in_pool<R: Send>(&mut self, f: impl FnOnce(&mut Self) -> R + Send) -> R {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| crate::awake::awake(|| f(self)))
    }

    /// Steps while `go(clock, steps taken so far)` holds, inside the
    /// simulation's thread pool (entered once, not once per step), with the
    /// pool's other threads kept awake meanwhile ([`crate::awake`]).
    fn steps_while(&mut self, go: impl Fn(&Clock, u64) -> bool + Sync) -> Result<(), SimError> {
        let (world, schedule) = (&mut self.world, &mut self.schedule);
        // the pool's other threads kept awake between the step's regions
        self.pool.install(|| {
            crate::awake::awake(|| {
                let mut taken = 0;
                loop {
                    if let Some(e) = &world.resource::<Halt>().0 {
                        return Err(e.clone().into());
                    }
                    if !go(world.resource::<Clock>(), taken) {
                        return Ok(());
                    }
                    schedule.run(world);
                    world.clear_trackers();
                    taken += 1;
                }
            })
        })
    }

    /// Steps taken and simulated time.
    pub fn clock(&self) -> Clock {
        *self.world.resource::<Clock>()
    }

    /// The time step, s.
    pub fn dt(&self) -> Real {
        self.world.resource::<Settings>().dt
    }

    /// The critical step found at set-up (or at the last
    /// [`Self::set_mass_scale`]), and what sets it.
    pub fn critical_step(&self) -> &CriticalStep {
        &self.critical
    }

    /// Replaces the critical step, once it has been found again.
    pub(crate) fn set_critical(&mut self, critical: CriticalStep) {
        self.critical = critical;
    }

    /// The critical step at set-up, in words.
    pub fn critical_step_source(&self) -> String {
        Self::describe_source(&self.world, &self.critical)
    }

    /// The number of worker threads (0: one per core).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The kinds.
    pub fn kinds(&self) -> &KindRegistry {
        &self.world.resource::<Model<L>>().kinds
    }

    /// Brings the components up to the buffers when the steps since the last
    /// copy left them behind ([`Packed::components_stale`]).
    fn sync_components(&mut self) {
        if !self.world.resource::<Packed<D>>().components_stale {
            return;
        }
        let model = self.world.resource::<Model<L>>();
        let (motion, drag) = (model.motion.clone(), model.drag);
        let settings = self.world.resource::<Settings>().clone();
        self.world.resource_scope(|world, mut packed: bevy_ecs::world::Mut<Packed<D>>| {
            let mut query = world.query::<WritebackData<D>>();
            let forces = StepForceModel { motion: &motion, drag, settings: &settings };
            copy_to_components(&packed, &forces, query.iter_mut(world));
            packed.bypass_change_detection().components_stale = false;
        });
    }

    /// Every particle's state, by ascending id.
    pub fn particles(&mut self) -> Vec<ParticleSnapshot<D>> {
        self.sync_components();
        let mut query = self.world.query::<(&Particle, &Kind, &Position<D>, &Velocity<D>, &Radius)>();
        let mut out: Vec<_> = query
            .iter(&self.world)
            .map(|(p, k, x, v, r)| ParticleSnapshot { id: p.0, kind: k.0, position: x.0, velocity: v.0, radius: r.0 })
            .collect();
        out.sort_by_key(|p| p.id);
        out
    }

    /// Positions by ascending particle id.
    pub fn positions(&mut self) -> Vec<Vector<D>> {
        self.particles().into_iter().map(|p| p.position).collect()
    }

    /// The forces of the last step, by ascending id: empty before the first
    /// step, and until the next one after [`Self::set_mass_scale`] (which
    /// changes the velocities the drag is made from).
    pub fn last_forces(&self) -> Vec<ForceBreakdown<D>> {
        let packed = self.world.resource::<Packed<D>>();
        let model = self.world.resource::<Model<L>>();
        let forces = StepForceModel::of(model, self.world.resource());
        let mut out: Vec<_> = (0..packed.len())
            .filter_map(|s| {
                let (total, drag) = forces.last_step(packed, s)?;
                let sum = packed.sums.get(s)?;
                Some(ForceBreakdown {
                    id: ParticleId(packed.id[s]),
                    pair: sum.force,
                    drag,
                    total,
                    neighbours: sum.neighbours,
                })
            })
            .collect();
        out.sort_by_key(|f| f.id);
        out
    }

    /// The walls.
    pub fn walls(&self) -> &[Wall<D>] {
        &self.world.resource::<WallSet<D>>().walls
    }

    /// Changes a wall's velocity from now on (m/s), keeping its current position:
    /// the plane's reference point is moved so that the path stays continuous.
    /// Returns `false` when there is no wall `index`.
    pub fn set_wall_velocity(&mut self, index: usize, velocity: Vector<D>) -> bool {
        let time = self.clock().time;
        let mut walls = self.world.resource_mut::<WallSet<D>>();
        let Some(wall) = walls.walls.get_mut(index) else { return false };
        wall.origin += (wall.velocity - velocity) * time;
        wall.velocity = velocity;
        true
    }

    /// The particles within reach of wall `index` now, and the wall's pair-law
    /// force on each (eqs 4-7 against a plane), by ascending id; empty when
    /// there is no such wall. Computed on request, from the current positions.
    pub fn wall_contacts(&mut self, index: usize) -> Vec<WallContact<D>> {
        let time = self.clock().time;
        let Some(wall) = self.walls().get(index).cloned() else { return Vec::new() };
        self.sync_components();
        let mut query = self.world.query::<(&Particle, &Kind, &Position<D>, &Radius)>();
        let model = self.world.resource::<Model<L>>();
        let mut out: Vec<_> = query
            .iter(&self.world)
            .filter_map(|(p, k, x, r)| {
                let (normal_force, overlap) = wall.pair_force(&model.law, &model.table, k.0.0, &x.0, r.0, time)?;
                Some(WallContact { id: p.0, position: x.0, radius: r.0, overlap, normal_force })
            })
            .collect();
        out.sort_by_key(|c| c.id);
        out
    }

    /// Each wall's reaction at the last step, N.
    pub fn wall_reactions(&self) -> &[WallReaction<D>] {
        &self.world.resource::<WallSet<D>>().reactions
    }

    /// Names the protocol phase now running (rules may be limited to phases).
    pub fn set_phase(&mut self, name: &str) {
        self.world.resource_mut::<crate::rules::CurrentPhase>().0 = name.to_string();
    }

    /// The particles as of the last step (those a rule spawned since count
    /// from the next).
    pub fn particle_count(&self) -> usize {
        self.world.resource::<Packed<D>>().len()
    }

    /// Neighbour-list rebuilds so far.
    pub fn neighbour_rebuilds(&self) -> u64 {
        self.world.resource::<Neighbourhood<D>>().rebuilds
    }

    /// Wall time per stage so far, when the builder asked for it
    /// ([`crate::SimBuilder::time_stages`]).
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{ParticleSpec, SimBuilder, TesseraSet};
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// let mut b = SimBuilder::<2>::new().threads(1).time_stages(true);
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// let mut sim = b.build().unwrap();
    /// sim.run_steps(5).unwrap();
    /// let times = sim.stage_times().unwrap();
    /// assert_eq!(times.stages().count(), TesseraSet::ALL.len());
    /// ```
    pub fn stage_times(&self) -> Option<&crate::StageTimes> {
        self.world.get_resource::<crate::StageTimes>()
    }

    /// Mutable stage times (to reset them after a warm-up).
    pub fn stage_times_mut(&mut self) -> Option<bevy_ecs::world::Mut<'_, crate::StageTimes>> {
        self.world.get_resource_mut::<crate::StageTimes>()
    }

    /// What the drag ties each particle to, sorted by id
    /// ([`tessera_mechanics::anchoring`]). A [`Tie::Free`] particle is
    /// mobile, has no medium drag, counts a neighbour in its drag, and no
    /// chain of drag neighbours (eq 8) leads from it to a wall, a fixed
    /// particle or a particle with a medium drag: eq 11's drag keeps its
    /// group's weighted momentum, so the group flies at its impulse over its
    /// mass. The state is that of the last step; the answer costs a pass over
    /// the neighbour list, so ask at output times, not every step.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, ParticleId, Vector};
    /// use tessera_mechanics::anchoring::Tie;
    /// use tessera_sim::{ParticleSpec, SimBuilder};
    /// let kinds = KindRegistry::paper();
    /// let c = kinds.id("C").unwrap();
    /// let mut b = SimBuilder::<2>::new().threads(1);
    /// // two particles in range of each other, and one alone far from them
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.0, 20e-6)));
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.6e-6, 20e-6)));
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.0, 90e-6)));
    /// let ties = b.build().unwrap().drag_ties();
    /// assert_eq!(ties, [(ParticleId(0), Tie::Free), (ParticleId(1), Tie::Free), (ParticleId(2), Tie::Alone)]);
    /// ```
    pub fn drag_ties(&self) -> Vec<(ParticleId, Tie)> {
        let model = self.world.resource::<Model<L>>();
        let packed = self.world.resource::<Packed<D>>();
        let list = &self.world.resource::<Neighbourhood<D>>().list;
        let walls = &self.world.resource::<WallSet<D>>().walls;
        let medium: Vec<Real> = model.kinds.iter().map(|(_, k)| k.medium_drag).collect();
        let fixed: Vec<bool> = model.kinds.iter().map(|(_, k)| k.fixed).collect();
        let drag = KindDrag { beta: &model.beta, medium: &medium, fixed: &fixed };
        let ties = drag_ties(&model.law, &model.table, &drag, &packed.view(), list, walls, self.clock().time);
        let mut out: Vec<(ParticleId, Tie)> = packed.id.iter().map(|&id| ParticleId(id)).zip(ties).collect();
        out.sort_unstable_by_key(|&(id, _)| id);
        out
    }

    /// Directed neighbour-list entries (pairs within range plus skin).
    pub fn neighbour_entries(&self) -> usize {
        2 * self.world.resource::<Neighbourhood<D>>().list.pairs()
    }

    /// The world for its resources (the buffers, settings, clock), which
    /// never lag; components may ([`Self::world`] brings them up to date).
    pub(crate) fn resources(&self) -> &World {
        &self.world
    }

    /// A resource of the world (a rule's state, the cell aggregates), read
    /// without bringing the components up to date; `None` if there is none.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, Vector};
    /// use tessera_sim::{Clock, ParticleSpec, SimBuilder};
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// let mut b = SimBuilder::<2>::new();
    /// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// let mut sim = b.build().unwrap();
    /// sim.run_steps(2).unwrap();
    /// assert_eq!(sim.resource::<Clock>().map(|c| c.step), Some(2));
    /// ```
    pub fn resource<R: bevy_ecs::resource::Resource>(&self) -> Option<&R> {
        self.world.get_resource::<R>()
    }

    /// The ECS world, for queries and rules, with its components up to date.
    pub fn world(&mut self) -> &World {
        self.sync_components();
        &self.world
    }

    /// The ECS world, mutable (change components between steps; the next
    /// step packs what changed).
    pub fn world_mut(&mut self) -> &mut World {
        self.sync_components();
        self.world.resource_mut::<Packed<D>>().touched = true;
        &mut self.world
    }

    /// Everything that determines the numbers, for provenance files.
    pub fn describe(&self) -> serde_json::Value {
        let model = self.world.resource::<Model<L>>();
        let settings = self.world.resource::<Settings>();
        serde_json::json!({
            "dimension": D,
            "law": { "name": model.law.name(), "parameters": model.law.parameters() },
            "integrator": settings.integrator,
            "dt_s": settings.dt,
            "critical_dt_s": self.critical.dt,
            "critical_dt_source": self.critical_step_source(),
            "skin_m": settings.skin,
            "overlap_cap": settings.overlap_cap,
            "guard": settings.guard,
            "drag": model.drag,
            "threads": self.threads,
            "kinds": model.kinds,
            "seed": self.world.resource::<crate::rules::Seed>().0,
            "rules": self.world.resource::<crate::rules::RuleBook>().0,
        })
    }
}
