//! Resources: the model, the settings, the clock, the walls and the packed buffers.
//!
//! The components are the source of truth between steps; [`Packed`] is the
//! per-step cache the heavy passes run on, kept in spatial order (re-sorted at
//! every neighbour-list rebuild).

use bevy_ecs::{entity::Entity, resource::Resource};
use rayon::prelude::*;
use tessera_core::{Boundary, InstabilityError, KindRegistry, Real, Vector};
use tessera_integrate::{Guard, Integrator, KindMotion};
use tessera_mechanics::{
    InteractionTable, PackedParticles, PairLaw, PairSums, Wall, WallReaction,
    kernel::BoundScratch,
    timestep::{Dynamics, KindInertia},
};
use tessera_spatial::{SkinTracker, VerletList};

use crate::TimeStep;

/// The physics of the simulation: law, interaction table, kinds and per-kind
/// tables derived from them at set-up.
#[derive(Resource, Debug)]
pub struct Model<L: PairLaw> {
    /// The pair law.
    pub law: L,
    /// Coefficients per kind pair and relation.
    pub table: InteractionTable<L>,
    /// The kinds.
    pub kinds: KindRegistry,
    /// beta per kind, kg/s.
    pub beta: Vec<Real>,
    /// Mass and drag per kind, for the integrator.
    pub motion: Vec<KindMotion>,
    /// Mass and drag per kind, for the critical step.
    pub inertia: Vec<KindInertia>,
    /// Whether any kind present has a relative drag (otherwise no drag pass runs).
    pub drag: bool,
    /// Each kind's mass as built, kg (before [`crate::Sim::set_mass_scale`]).
    pub built_mass: Vec<Real>,
    /// The factor on the built masses now in force (1 as built).
    pub mass_scale: Real,
    /// The largest radius of each kind present at set-up or expected from a
    /// rule, m; `None` for a kind never present. The pair-type critical-step
    /// estimate covers these kinds.
    pub present_radius: Vec<Option<Real>>,
}

/// The integrator's and the critical step's per-kind tables, from the kinds
/// (their masses, drags and whether they are fixed).
pub(crate) fn motion_tables(kinds: &KindRegistry) -> (Vec<KindMotion>, Vec<KindInertia>) {
    kinds
        .iter()
        .map(|(_, k)| {
            let motion =
                KindMotion { inverse_mass: 1.0 / k.mass, drag: k.drag, medium_drag: k.medium_drag, mobile: !k.fixed };
            let mass = if k.fixed { Real::INFINITY } else { k.mass };
            (motion, KindInertia { mass, drag: k.drag, medium_drag: k.medium_drag })
        })
        .unzip()
}

/// Numerical settings.
#[derive(Resource, Clone, Debug)]
pub struct Settings {
    /// The scheme.
    pub integrator: Integrator,
    /// The time step, s.
    pub dt: Real,
    /// The guard's limits.
    pub guard: Guard,
    /// Verlet-list skin, m.
    pub skin: Real,
    /// Overlap cap of the pair-type critical-step estimate (fraction of the smaller radius).
    pub overlap_cap: Real,
    /// Whether contact-force magnitudes are computed.
    pub track_contact: bool,
    /// Whether the critical step is re-checked at every neighbour-list rebuild.
    pub recheck_critical: bool,
    /// Whether a step above the critical step is allowed (stability studies only).
    pub allow_above_critical: bool,
    /// How dt is chosen (and chosen again when the masses change).
    pub time_step: TimeStep,
}

impl Settings {
    /// The safety factor of an adaptive step ([`TimeStep::Adaptive`]): dt is
    /// chosen again at every neighbour-list rebuild. `None`: dt stays as built.
    pub fn adaptive_safety(&self) -> Option<Real> {
        match self.time_step {
            TimeStep::Adaptive { safety } => Some(safety),
            _ => None,
        }
    }

    /// The dynamics class of the scheme.
    pub fn dynamics(&self) -> Dynamics {
        match self.integrator {
            Integrator::PaperVerlet | Integrator::VelocityVerlet => Dynamics::Inertial,
            Integrator::ImplicitDrag => Dynamics::InertialImplicitDrag,
            Integrator::Overdamped => Dynamics::Overdamped,
        }
    }
}

/// Step count and simulated time.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Clock {
    /// Steps taken.
    pub step: u64,
    /// Simulated time, s.
    pub time: Real,
}

/// Set when the simulation went unstable; every later stage then does nothing.
#[derive(Resource, Clone, Debug, Default)]
pub struct Halt(pub Option<InstabilityError>);

/// The walls and their reactions at the last step.
#[derive(Resource, Clone, Debug)]
pub struct WallSet<const D: usize> {
    /// The walls.
    pub walls: Vec<Wall<D>>,
    /// Each wall's reaction at the last force evaluation, N.
    pub reactions: Vec<WallReaction<D>>,
}

/// Packed per-particle buffers, in slot order.
#[derive(Resource, Debug, Default)]
pub struct Packed<const D: usize> {
    /// The entity in each slot.
    pub entity: Vec<Entity>,
    /// Stable ids.
    pub id: Vec<u64>,
    /// Kind indices.
    pub kind: Vec<u16>,
    /// Cell ids (`CellId::NONE_PACKED` for none).
    pub cell: Vec<u64>,
    /// Radii, m.
    pub radius: Vec<Real>,
    /// Positions, m.
    pub position: Vec<Vector<D>>,
    /// Integrator velocities, m/s.
    pub velocity: Vec<Vector<D>>,
    /// External forces (empty when no particle has one), N.
    pub external: Vec<Vector<D>>,
    /// Gathered pair sums of the last force pass.
    pub sums: PairSums<D>,
    /// What the force pass after a rebuild gathers into for the critical
    /// step's bound, kept for the next (no fresh memory at a rebuild).
    pub bound_scratch: BoundScratch,
    /// Where the velocities of the last step are, from which its total and
    /// drag forces are made when something reads them
    /// ([`Self::last_step_velocities`]): the step stores neither.
    pub last_step: LastStep,
    /// The layout changed (spawn, despawn, kind change): rebuild and re-sort.
    pub layout_dirty: bool,
    /// Whether a user's systems run in the step: then any step may read or
    /// change components, so writeback copies and pack looks for changes
    /// every step. (Rules do so only in the steps they run in:
    /// [`Self::rules_run`].)
    pub watch_changes: bool,
    /// Whether a rule runs in the current step, as decided before its Rules
    /// stage (then pack looks for the changes rules made).
    pub rules_run: bool,
    /// Components may have been changed from outside the step (through
    /// `Sim::world_mut`) since the last pack.
    pub touched: bool,
    /// The components lag the buffers: the last steps were not copied back,
    /// since nothing in the step reads components (see [`Self::watch_changes`]).
    /// `Sim` copies them before it hands out anything read from components.
    pub components_stale: bool,
    /// The positions and velocities the next step writes into; after a step,
    /// the state at its start. A failed step is not swapped in, so the
    /// buffers keep the last good state.
    pub spare_state: (Vec<Vector<D>>, Vec<Vector<D>>),
    /// The next step is the first of the run.
    pub first_step: bool,
    /// Open space or a periodic box (fixed when the simulation is built).
    pub boundary: Boundary<D>,
}

/// The last step whose forces can be made from the buffers: they need the
/// pair sums of its force pass and its velocities at start and end.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LastStep {
    /// None since the buffers last changed (no step yet, one under way, a
    /// step halted before its forces, or velocities changed between steps).
    #[default]
    None,
    /// The step advanced: its start in [`Packed::spare_state`], its end in
    /// the buffers.
    Advanced,
    /// The step failed the guard: its start in the buffers, its end (not
    /// kept) in [`Packed::spare_state`].
    Failed,
}

impl<const D: usize> Packed<D> {
    /// Number of packed particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether no particle is packed.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// The integrator velocities of slot `s` at the start and at the end of
    /// the last step (`LastStep`), where they are at hand.
    pub fn last_step_velocities(&self, s: usize) -> Option<(Vector<D>, Vector<D>)> {
        let (kept, other) = (self.velocity.get(s)?, self.spare_state.1.get(s)?);
        match self.last_step {
            LastStep::None => None,
            LastStep::Advanced => Some((*other, *kept)),
            LastStep::Failed => Some((*kept, *other)),
        }
    }

    /// Read-only view for the force kernels.
    pub fn view(&self) -> PackedParticles<'_, D> {
        PackedParticles {
            position: &self.position,
            velocity: &self.velocity,
            radius: &self.radius,
            kind: &self.kind,
            cell: &self.cell,
            id: &self.id,
            boundary: self.boundary,
        }
    }

    /// Reorders every buffer by `order` (new slot k holds old slot `order[k]`).
    pub(crate) fn permute(&mut self, order: &[u32]) {
        fn apply<T: Copy + Send + Sync>(v: &mut Vec<T>, order: &[u32]) {
            if v.len() == order.len() {
                *v = order.par_iter().map(|&o| v[o as usize]).collect();
            }
        }
        apply(&mut self.entity, order);
        apply(&mut self.id, order);
        apply(&mut self.kind, order);
        apply(&mut self.cell, order);
        apply(&mut self.radius, order);
        apply(&mut self.position, order);
        apply(&mut self.velocity, order);
        apply(&mut self.external, order);
    }
}

/// The neighbour list and its rebuild criterion.
#[derive(Resource, Debug)]
pub struct Neighbourhood<const D: usize> {
    /// The Verlet list, over packed slots.
    pub list: VerletList,
    /// When to rebuild it.
    pub tracker: SkinTracker<D>,
    /// Rebuilds so far.
    pub rebuilds: u64,
    /// Whether the next force pass bounds the critical step of the list just
    /// built (a re-check, or the adaptive step's choice).
    pub bound_due: bool,
}
