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
use tessera_core::{
    CellId, CellMember, ContactForce, ExternalForce, Force, InstabilityError, InstabilityQuantity, Kind, PackSlot,
    Particle, ParticleId, Position, Radius, Real, Vector, Velocity,
};
use tessera_mechanics::{
    CriticalSource, CriticalStep, PairLaw, kernel,
    timestep::{configuration_critical_step, name_stiffest_partner},
    wall::wall_forces,
};
use tessera_spatial::{CellGrid, VerletList};

use crate::{
    resources::{Clock, Halt, LastStep, Model, Neighbourhood, Packed, Settings, WallSet},
    rules::{CurrentPhase, RuleBook},
    stages::{StepForceModel, scene_extent},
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
    let (grid, order) = packed.sort_spatially(packed.list_cell_size(model, settings.skin));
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
    let grid = CellGrid::build_in(&packed.position, packed.list_cell_size(model, settings.skin), &packed.boundary);
    list_on_grid(&grid, packed, hood, model, settings);
}

/// Builds the Verlet list on a grid of the packed slots as they are, and
/// records the state it was built from.
fn list_on_grid<L: PairLaw, const D: usize>(
    grid: &CellGrid<D>,
    packed: &Packed<D>,
    hood: &mut Neighbourhood<D>,
    model: &Model<L>,
    settings: &Settings,
) {
    // the old list goes first: the peak memory of a rebuild is one list, not two
    hood.list = VerletList::default();
    hood.list = packed.list_on_grid(grid, model, settings.skin);
    hood.tracker.record(&packed.position, &packed.radius);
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
    let fm = model.force_model(&settings);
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
    let result = packed.advance_into(&model, &settings, &mut next_position, &mut next_velocity);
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
