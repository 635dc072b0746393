//! The engine's systems: pack, neighbours, forces, integrate, write back.
//!
//! Each runs single-threaded as a system and parallelises inside with rayon on
//! the simulation's own pool. None looks up another entity inside a pair loop:
//! the pair passes run on the packed buffers.

use bevy_ecs::{
    change_detection::DetectChangesMut,
    entity::Entity,
    query::{Changed, Or, QueryItem},
    schedule::SystemSet,
    system::{ParamSet, Query, Res, ResMut},
};
use rayon::prelude::*;
use tessera_core::{
    CellId, CellMember, ContactForce, ExternalForce, Force, InstabilityError, InstabilityQuantity, Kind, PackSlot,
    Particle, ParticleId, Position, Radius, Real, Vector, Velocity,
};
use tessera_integrate::{GatheredForces, KindMotion, StepInputs, StepState, advance, step_forces};
use tessera_mechanics::{
    CriticalSource, CriticalStep, ForceModel, PairForce, PairLaw, PairSum, PairSums, kernel,
    timestep::{SceneExtent, configuration_critical_step, name_stiffest_partner},
    wall::wall_forces,
};
use tessera_spatial::{CellGrid, VerletList};

use crate::{
    resources::{Clock, Halt, LastStep, Model, Neighbourhood, Packed, Settings, WallSet},
    rules::{CurrentPhase, RuleBook},
};

/// The pack stage's queries: every particle (for a re-layout), and the
/// components changed since the last pack.
type PackQueries<'w, 's, const D: usize> = ParamSet<
    'w,
    's,
    (
        PackQuery<'static, 'static, D>,
        ChangedQuery<(&'static Kind, Option<&'static CellMember>), Or<(Changed<Kind>, Changed<CellMember>)>>,
        ChangedQuery<&'static Radius, Changed<Radius>>,
        ChangedQuery<&'static Position<D>, Changed<Position<D>>>,
        ChangedQuery<&'static Velocity<D>, Changed<Velocity<D>>>,
    ),
>;

/// A component (or components) and the slot, of the particles that pass `F`.
type ChangedQuery<C, F> = Query<'static, 'static, (C, &'static PackSlot), F>;

type PackQuery<'w, 's, const D: usize> = Query<
    'w,
    's,
    (
        Entity,
        &'static Particle,
        &'static Kind,
        &'static Position<D>,
        &'static Velocity<D>,
        &'static Radius,
        Option<&'static CellMember>,
        &'static mut PackSlot,
    ),
>;

/// Copies components into the packed buffers; a changed layout is gathered anew.
pub(crate) fn pack<const D: usize>(
    mut packed: ResMut<Packed<D>>,
    mut queries: PackQueries<D>,
    external: Query<&ExternalForce<D>>,
    halt: Res<Halt>,
) {
    if halt.0.is_some() {
        return;
    }
    // the buffers change from here on: the last step's forces are no longer at hand
    packed.last_step = LastStep::None;
    let count = queries.p0().iter().len();
    // a particle without a slot is one spawned since the last pack, which
    // only a rule that ran in this step (`rules_run`, decided before the
    // rules ran, so a rule that changes the phase still counts), a user's
    // systems or `Sim::world_mut` can have done
    let outside = packed.watch_changes || packed.touched || packed.rules_run;
    let relayout = packed.layout_dirty
        || count != packed.len()
        || (outside && queries.p0().iter().any(|(.., slot)| *slot == PackSlot::UNASSIGNED));
    let packed = &mut *packed;
    if relayout {
        let mut particles = queries.p0();
        packed.entity.clear();
        packed.id.clear();
        packed.kind.clear();
        packed.cell.clear();
        packed.radius.clear();
        packed.position.clear();
        packed.velocity.clear();
        for (n, (entity, particle, kind, x, v, r, cell, mut slot)) in particles.iter_mut().enumerate() {
            packed.entity.push(entity);
            packed.id.push(particle.0.0);
            packed.kind.push(kind.0.0);
            packed.cell.push(cell.map_or(CellId::NONE_PACKED, |c| c.0.0));
            packed.radius.push(r.0);
            packed.position.push(x.0);
            packed.velocity.push(v.0);
            slot.0 = n as u32;
        }
        packed.layout_dirty = true;
    } else if packed.watch_changes || std::mem::take(&mut packed.touched) || packed.rules_run {
        // only what changed since the last pack: writeback bypasses change
        // detection, so these are the changes of rules, edits and users (a
        // scene with neither has nothing to look for: the scans of change
        // ticks are skipped)
        for ((kind, cell), slot) in queries.p1().iter() {
            let s = slot.0 as usize;
            // a kind change alters pair ranges: the neighbour list must be rebuilt
            packed.layout_dirty |= packed.kind[s] != kind.0.0;
            packed.kind[s] = kind.0.0;
            packed.cell[s] = cell.map_or(CellId::NONE_PACKED, |c| c.0.0);
        }
        for (r, slot) in queries.p2().iter() {
            packed.radius[slot.0 as usize] = r.0;
        }
        for (x, slot) in queries.p3().iter() {
            packed.position[slot.0 as usize] = x.0;
        }
        for (v, slot) in queries.p4().iter() {
            packed.velocity[slot.0 as usize] = v.0;
        }
    }
    packed.external.clear();
    if !external.is_empty() {
        packed.external.resize(count, Vector::zeros());
        for (entity, .., slot) in queries.p0().iter() {
            if let Ok(f) = external.get(entity) {
                packed.external[slot.0 as usize] = f.0;
            }
        }
    }
}

/// Rebuilds the neighbour list (re-sorting the buffers spatially) when the skin
/// criterion or a layout change asks for it, and asks the force pass to
/// re-check the critical step on it (or, with an adaptive step, to choose dt
/// again).
pub(crate) fn neighbours<L: PairLaw, const D: usize>(
    mut packed: ResMut<Packed<D>>,
    mut hood: ResMut<Neighbourhood<D>>,
    model: Res<Model<L>>,
    settings: Res<Settings>,
    halt: Res<Halt>,
    mut slots: Query<&mut PackSlot>,
) {
    if halt.0.is_some() {
        return;
    }
    if !packed.layout_dirty && !hood.tracker.needs_rebuild(&packed.position, &packed.radius) {
        return;
    }
    rebuild(&mut packed, &mut hood, &model, &settings, &mut slots);
    let recheck = settings.recheck_critical && !settings.allow_above_critical;
    hood.bound_due = settings.adaptive_safety().is_some() || recheck;
}

fn rebuild<L: PairLaw, const D: usize>(
    packed: &mut Packed<D>,
    hood: &mut Neighbourhood<D>,
    model: &Model<L>,
    settings: &Settings,
    slots: &mut Query<&mut PackSlot>,
) {
    if packed.boundary.is_periodic() {
        // into the box, so that separations stay within one box length of their
        // image until the next rebuild (the kernel's near image relies on it)
        let boundary = packed.boundary;
        packed.position.par_iter_mut().for_each(|x| *x = boundary.wrap(*x));
    }
    let mut grid = CellGrid::build_in(&packed.position, list_cell_size(packed, model, settings), &packed.boundary);
    let order = grid.reorder_spatially(&packed.id);
    packed.permute(&order);
    let mut new_slot = vec![0u32; order.len()];
    for (k, &old) in order.iter().enumerate() {
        new_slot[old as usize] = k as u32;
    }
    for mut slot in slots.iter_mut() {
        if let Some(&s) = new_slot.get(slot.0 as usize) {
            slot.0 = s;
        }
    }
    list_on_grid(&grid, packed, hood, model, settings);
    hood.rebuilds += 1;
    packed.layout_dirty = false;
}

/// Builds the Verlet list over the packed slots as they are (no re-sort) and
/// records the state it was built from. A checkpoint restores a list by calling
/// this on the recorded positions, which gives the same list bit for bit.
pub(crate) fn build_list<L: PairLaw, const D: usize>(
    packed: &Packed<D>,
    hood: &mut Neighbourhood<D>,
    model: &Model<L>,
    settings: &Settings,
) {
    let grid = CellGrid::build_in(&packed.position, list_cell_size(packed, model, settings), &packed.boundary);
    list_on_grid(&grid, packed, hood, model, settings);
}

/// Builds the Verlet list on a grid of the packed slots as they are.
fn list_on_grid<L: PairLaw, const D: usize>(
    grid: &CellGrid<D>,
    packed: &Packed<D>,
    hood: &mut Neighbourhood<D>,
    model: &Model<L>,
    settings: &Settings,
) {
    let (kind, radius, table) = (&packed.kind, &packed.radius, &model.table);
    // the old list goes first: the peak memory of a rebuild is one list, not two
    hood.list = VerletList::default();
    hood.list = if table.uniform().is_some() {
        // one set of coefficients: every pair interacts, to one gap
        let gap = table.max_range();
        VerletList::build_with_grid(grid, &packed.position, settings.skin, |i, j| Some(radius[i] + radius[j] + gap))
    } else {
        VerletList::build_with_grid(grid, &packed.position, settings.skin, |i, j| {
            table.pair_range(kind[i], kind[j]).map(|gap| radius[i] + radius[j] + gap)
        })
    };
    hood.tracker.record(&packed.position, &packed.radius);
}

/// The grid cell size: the longest listed distance, so that neighbours are in
/// adjacent cells.
fn list_cell_size<L: PairLaw, const D: usize>(packed: &Packed<D>, model: &Model<L>, settings: &Settings) -> Real {
    let max_radius = packed.radius.par_iter().copied().reduce(|| 0.0, Real::max);
    2.0 * max_radius + model.table.max_range() + settings.skin
}

/// The configuration estimate of the critical step for the packed state,
/// with the stiffest partner of the particle that sets it.
pub(crate) fn configuration_step<L: PairLaw, const D: usize>(
    packed: &Packed<D>,
    list: &VerletList,
    model: &Model<L>,
    settings: &Settings,
    walls: &WallSet<D>,
    time: Real,
) -> CriticalStep {
    let scene = scene_extent(model, settings, walls);
    configuration_critical_step(&model.law, &model.table, settings.dynamics(), &packed.view(), list, &scene, time)
}

/// What the configuration estimate needs of the scene.
fn scene_extent<'a, L: PairLaw, const D: usize>(
    model: &'a Model<L>,
    settings: &Settings,
    walls: &'a WallSet<D>,
) -> SceneExtent<'a, D> {
    SceneExtent {
        max_radius: &[],
        inertia: &model.inertia,
        walls: &walls.walls,
        overlap_cap: settings.overlap_cap,
        // an adaptive step must hold until the next rebuild
        overlap_margin: if settings.adaptive_safety().is_some() { settings.skin } else { 0.0 },
    }
}

fn time_step_error(id: &[u64], clock: &Clock, settings: &Settings, critical: &CriticalStep) -> InstabilityError {
    let (particle, partner) = match critical.source {
        CriticalSource::Particle { index, partner } => (ParticleId(id[index]), partner.map(|j| ParticleId(id[j]))),
        _ => (ParticleId(u64::MAX), None),
    };
    InstabilityError {
        step: clock.step,
        time: clock.time,
        particle,
        partner,
        quantity: InstabilityQuantity::TimeStep,
        value: settings.dt,
        limit: critical.dt,
        hint: "the contacts stiffened; lower the time step or the safety factor".into(),
    }
}

/// Pair laws, walls and the drag neighbourhood, gathered per particle; after
/// a rebuild, in the same pass, the configuration bound of the critical
/// step: an adaptive step is chosen from it, a fixed one that exceeds it halts.
pub(crate) fn forces<L: PairLaw, const D: usize>(
    mut packed: ResMut<Packed<D>>,
    mut hood: ResMut<Neighbourhood<D>>,
    model: Res<Model<L>>,
    mut settings: ResMut<Settings>,
    mut walls: ResMut<WallSet<D>>,
    clock: Res<Clock>,
    mut halt: ResMut<Halt>,
) {
    if halt.0.is_some() {
        return;
    }
    let fm = ForceModel {
        law: &model.law,
        table: &model.table,
        beta: &model.beta,
        drag: model.drag,
        contact: settings.track_contact,
    };
    let packed = &mut *packed;
    let mut sums = std::mem::take(&mut packed.sums);
    let mut scratch = std::mem::take(&mut packed.bound_scratch);
    let view = packed.view();
    if std::mem::take(&mut hood.bound_due) {
        let scene = scene_extent(&model, &settings, &walls);
        let mut critical = kernel::pair_forces_and_bound(
            &fm,
            &view,
            &hood.list,
            &mut sums,
            &mut scratch,
            settings.dynamics(),
            &scene,
            clock.time,
        );
        if let Some(safety) = settings.adaptive_safety() {
            if critical.dt.is_finite() {
                settings.dt = safety * critical.dt;
            }
        } else if settings.dt > critical.dt {
            // the partner is named only for a step that fails
            name_stiffest_partner(&mut critical, &model.law, &model.table, &view, &hood.list, &scene);
            halt.0 = Some(time_step_error(&packed.id, &clock, &settings, &critical));
        }
    } else {
        kernel::pair_forces(&fm, &view, &hood.list, &mut sums);
    }
    walls.reactions = wall_forces(&fm, &walls.walls, clock.time, &view, &mut sums);
    packed.sums = sums;
    packed.bound_scratch = scratch;
}

/// The pair forces alone, as the integrator reads them (no relative drag).
struct ForcesOnly<'a, const D: usize>(&'a [PairForce<D>]);

impl<const D: usize> GatheredForces<D> for ForcesOnly<'_, D> {
    #[inline]
    fn pair_force(&self, i: usize) -> Vector<D> {
        self.0[i].0
    }

    #[inline]
    fn neighbour_mean_velocity(&self, _: usize) -> Option<Vector<D>> {
        None
    }
}

/// The whole gathered sums, with the drag neighbourhood where drag is on.
struct WholeSums<'a, const D: usize> {
    sums: &'a [PairSum<D>],
    drag: bool,
}

impl<const D: usize> GatheredForces<D> for WholeSums<'_, D> {
    #[inline]
    fn pair_force(&self, i: usize) -> Vector<D> {
        self.sums[i].force
    }

    #[inline]
    fn neighbour_mean_velocity(&self, i: usize) -> Option<Vector<D>> {
        let sum = &self.sums[i];
        (self.drag && sum.neighbours > 0).then(|| sum.velocity_sum / sum.neighbours as Real)
    }
}

/// Advances the packed state; on a guard violation, halts with a typed error.
pub(crate) fn integrate<L: PairLaw, const D: usize>(
    mut packed: ResMut<Packed<D>>,
    hood: Res<Neighbourhood<D>>,
    model: Res<Model<L>>,
    settings: Res<Settings>,
    mut clock: ResMut<Clock>,
    mut halt: ResMut<Halt>,
) {
    if halt.0.is_some() {
        return;
    }
    let packed = &mut *packed;
    let n = packed.len();
    // the buffers the step writes, out of the packed state it reads
    let (mut next_position, mut next_velocity) = std::mem::take(&mut packed.spare_state);
    next_position.resize(n, Vector::zeros());
    next_velocity.resize(n, Vector::zeros());
    let inputs = step_inputs(packed, &model.motion, &settings);
    let state = StepState {
        position: &packed.position,
        velocity: &packed.velocity,
        next_position: &mut next_position,
        next_velocity: &mut next_velocity,
    };
    // the integrator's loop is compiled for what the force pass gathered
    let result = match &packed.sums {
        PairSums::Force(forces) => advance(&inputs, &ForcesOnly(forces), state),
        PairSums::Full(sums) => advance(&inputs, &WholeSums { sums, drag: model.drag }, state),
    };
    packed.spare_state = (next_position, next_velocity);
    match result {
        Ok(()) => {
            // the new state in, the state at the start of the step kept beside it
            std::mem::swap(&mut packed.position, &mut packed.spare_state.0);
            std::mem::swap(&mut packed.velocity, &mut packed.spare_state.1);
            packed.last_step = LastStep::Advanced;
            packed.first_step = false;
            clock.step += 1;
            clock.time += settings.dt;
        }
        Err(v) => {
            // the buffers keep the state at the start of the failed step; the
            // culprit's pair is read there
            packed.last_step = LastStep::Failed;
            let partner = deepest_neighbour(packed, &hood.list, v.index).map(|j| ParticleId(packed.id[j]));
            let hint = match v.quantity {
                InstabilityQuantity::NonFinite => "a force or position became NaN or infinite; lower the time step",
                _ => "the particle moved too far in one step; lower the time step or raise guard.max_step_fraction",
            };
            halt.0 = Some(InstabilityError {
                step: clock.step,
                time: clock.time,
                particle: ParticleId(packed.id[v.index]),
                partner,
                quantity: v.quantity,
                value: v.value,
                limit: v.limit,
                hint: hint.into(),
            });
        }
    }
}

/// What the integrator reads besides the forces and the state it advances.
fn step_inputs<'a, const D: usize>(
    packed: &'a Packed<D>,
    motion: &'a [KindMotion],
    settings: &'a Settings,
) -> StepInputs<'a, D> {
    StepInputs {
        integrator: settings.integrator,
        dt: settings.dt,
        first_step: packed.first_step,
        motion,
        kind: &packed.kind,
        radius: &packed.radius,
        external: &packed.external,
        guard: &settings.guard,
    }
}

/// What the total and drag forces of the last step are made from besides
/// the buffers: the kinds' motion, whether relative drag acts, and the
/// settings. The step stores neither force; a reader that asks (the
/// components' copy, [`crate::Sim::last_forces`]) makes them.
pub(crate) struct StepForceModel<'a> {
    /// Mass and drag per kind.
    pub motion: &'a [KindMotion],
    /// Whether relative drag acts ([`Model::drag`]).
    pub drag: bool,
    /// The integrator and its settings.
    pub settings: &'a Settings,
}

impl<'a> StepForceModel<'a> {
    /// The model's motion and drag switch, with the settings.
    pub(crate) fn of<L: PairLaw>(model: &'a Model<L>, settings: &'a Settings) -> Self {
        Self { motion: &model.motion, drag: model.drag, settings }
    }

    /// The total and drag force of the last step on the particle in slot
    /// `s` (`tessera_integrate::step_forces`, to the bits the step applied),
    /// or `None` where the buffers no longer hold that step
    /// ([`Packed::last_step_velocities`]).
    pub(crate) fn last_step<const D: usize>(&self, packed: &Packed<D>, s: usize) -> Option<(Vector<D>, Vector<D>)> {
        let (start, end) = packed.last_step_velocities(s)?;
        let inputs = step_inputs(packed, self.motion, self.settings);
        Some(match &packed.sums {
            PairSums::Force(forces) => step_forces(&inputs, &ForcesOnly(forces), s, start, end),
            PairSums::Full(sums) => step_forces(&inputs, &WholeSums { sums, drag: self.drag }, s, start, end),
        })
    }
}

/// The listed neighbour of `i` with the largest overlap (the likeliest culprit).
fn deepest_neighbour<const D: usize>(packed: &Packed<D>, list: &VerletList, i: usize) -> Option<usize> {
    if i >= list.len() {
        return None;
    }
    list.full()
        .neighbours(i)
        .iter()
        .map(|&j| {
            let j = j as usize;
            let gap = packed.boundary.separation(packed.position[j] - packed.position[i]).norm()
                - packed.radius[i]
                - packed.radius[j];
            (j, gap)
        })
        .filter(|(_, gap)| gap.is_finite())
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(j, _)| j)
}

/// The components [`copy_to_components`] writes, as a query.
pub(crate) type WritebackData<const D: usize> = (
    &'static PackSlot,
    &'static mut Position<D>,
    &'static mut Velocity<D>,
    Option<&'static mut Force<D>>,
    Option<&'static mut ContactForce>,
);

/// Copies the advanced state back into the components when a user's systems
/// may read them in any step. Otherwise the copy waits until a rule is about
/// to run ([`sync_for_rules`]) or `Sim` hands out component data
/// ([`Packed::components_stale`]): a scene that asked for nothing between
/// steps pays for no copy, and one whose rules run every tenth step, or in
/// one phase, copies only then.
pub(crate) fn writeback<L: PairLaw, const D: usize>(
    mut packed: ResMut<Packed<D>>,
    model: Res<Model<L>>,
    settings: Res<Settings>,
    mut particles: Query<WritebackData<D>>,
) {
    if packed.watch_changes {
        let forces = StepForceModel::of(&model, &settings);
        copy_to_components(&packed, &forces, particles.iter_mut());
    } else {
        packed.bypass_change_detection().components_stale = true;
    }
}

/// The system set of [`sync_for_rules`], before every rule (and before cell
/// sensing, which reads the buffers the copy reads).
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct SyncForRules;

/// Decides whether any rule runs in this step ([`Packed::rules_run`]) and,
/// if one does, brings the components up to date before the rules, so that
/// they read the current state.
pub(crate) fn sync_for_rules<L: PairLaw, const D: usize>(
    mut packed: ResMut<Packed<D>>,
    model: Res<Model<L>>,
    settings: Res<Settings>,
    book: Res<RuleBook>,
    clock: Res<Clock>,
    phase: Res<CurrentPhase>,
    mut particles: Query<WritebackData<D>>,
) {
    let rules_run = book.any_runs(clock.step, &phase.0);
    let packed = packed.bypass_change_detection();
    packed.rules_run = rules_run;
    if rules_run && packed.components_stale {
        let forces = StepForceModel::of(&model, &settings);
        copy_to_components(packed, &forces, particles.iter_mut());
        packed.components_stale = false;
    }
}

/// Copies positions, velocities, forces and contact forces from the buffers
/// into the components, without marking them changed: the next pack copies
/// only what others change. The total forces are made from the last step
/// (`forces`); where the buffers no longer hold it (a step halted before
/// its forces), the components keep the forces they had.
pub(crate) fn copy_to_components<'w, 's, const D: usize>(
    packed: &Packed<D>,
    forces: &StepForceModel,
    particles: impl Iterator<Item = QueryItem<'w, 's, WritebackData<D>>>,
) {
    for (slot, mut x, mut v, force, contact) in particles {
        let s = slot.0 as usize;
        x.bypass_change_detection().0 = packed.position[s];
        v.bypass_change_detection().0 = packed.velocity[s];
        if let (Some(mut f), Some((total, _))) = (force, forces.last_step(packed, s)) {
            f.bypass_change_detection().0 = total;
        }
        if let Some(mut c) = contact {
            c.bypass_change_detection().0 = packed.sums.contact(s);
        }
    }
}
