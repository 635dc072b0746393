//! What the step's stages compute on the packed buffers, as functions that
//! run apart from the ECS systems that schedule them: the systems call
//! these, and the kernel benchmarks (`tessera_bench`'s `kernels`) time them
//! one by one on the state a run has reached.
//!
//! Each is the whole of its stage's arithmetic: the systems add only what
//! belongs to the schedule (the halt, the clock, the swap of the state
//! buffers, the slots of the components).

use rayon::prelude::*;
use tessera_core::{Real, Vector};
use tessera_integrate::{GatheredForces, GuardViolation, KindMotion, StepInputs, StepState, advance, step_forces};
use tessera_mechanics::{ForceModel, PairForce, PairLaw, PairSum, PairSums, timestep::SceneExtent};
use tessera_spatial::{CellGrid, VerletList};

use crate::resources::{Model, Packed, Settings, WallSet};

impl<L: PairLaw> Model<L> {
    /// What a force pass reads of the model, with contact-force magnitudes
    /// gathered where the settings ask for them (an output reads them).
    ///
    /// ```
    /// use tessera_core::{KindRegistry, MICROMETRE, Vector};
    /// use tessera_mechanics::PaperLaw;
    /// use tessera_sim::{Model, ParticleSpec, Settings, SimBuilder};
    /// let mut builder = SimBuilder::<2>::new().threads(1);
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// builder.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// let mut sim = builder.build().unwrap();
    /// let world = sim.world();
    /// let (model, settings) = (world.resource::<Model<PaperLaw>>(), world.resource::<Settings>());
    /// assert_eq!(model.force_model(settings).contact, settings.track_contact);
    /// ```
    pub fn force_model(&self, settings: &Settings) -> ForceModel<'_, L> {
        ForceModel {
            law: &self.law,
            table: &self.table,
            beta: &self.beta,
            drag: self.drag,
            contact: settings.track_contact,
        }
    }
}

/// What the configuration estimate of the critical step reads of the scene:
/// the kinds' inertia, the walls, the overlap cap and, for an adaptive step
/// (which must hold until the next rebuild), the skin as the margin by which
/// overlaps may deepen.
///
/// ```
/// use tessera_core::{KindRegistry, MICROMETRE, Vector};
/// use tessera_mechanics::PaperLaw;
/// use tessera_sim::{Model, ParticleSpec, Settings, SimBuilder, WallSet, scene_extent};
/// let mut builder = SimBuilder::<2>::new().threads(1);
/// let c = KindRegistry::paper().id("C").unwrap();
/// builder.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
/// let mut sim = builder.build().unwrap();
/// let world = sim.world();
/// let model = world.resource::<Model<PaperLaw>>();
/// let scene = scene_extent(model, world.resource::<Settings>(), world.resource::<WallSet<2>>());
/// assert_eq!(scene.inertia.len(), model.inertia.len());
/// assert!(scene.walls.is_empty());
/// ```
pub fn scene_extent<'a, L: PairLaw, const D: usize>(
    model: &'a Model<L>,
    settings: &Settings,
    walls: &'a WallSet<D>,
) -> SceneExtent<'a, D> {
    SceneExtent {
        max_radius: &[],
        inertia: &model.inertia,
        walls: &walls.walls,
        overlap_cap: settings.overlap_cap,
        overlap_margin: if settings.adaptive_safety().is_some() { settings.skin } else { 0.0 },
    }
}

impl<const D: usize> Packed<D> {
    /// The grid cell size of a list build: the longest centre distance
    /// listed (twice the largest radius, the longest range beyond contact
    /// and the `skin`), so that every listed pair lies in adjacent cells, m.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, MICROMETRE, Vector};
    /// use tessera_mechanics::PaperLaw;
    /// use tessera_sim::{Model, Packed, ParticleSpec, Settings, SimBuilder};
    /// let kinds = KindRegistry::paper();
    /// let c = kinds.id("C").unwrap();
    /// let mut builder = SimBuilder::<2>::new().threads(1);
    /// builder.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// let mut sim = builder.build().unwrap();
    /// sim.run_steps(1).unwrap();
    /// let world = sim.world();
    /// let (packed, model) = (world.resource::<Packed<2>>(), world.resource::<Model<PaperLaw>>());
    /// let skin = world.resource::<Settings>().skin;
    /// let size = packed.list_cell_size(model, skin);
    /// assert!(size >= 2.0 * kinds.get(c).radius + skin);
    /// ```
    pub fn list_cell_size<L: PairLaw>(&self, model: &Model<L>, skin: Real) -> Real {
        let max_radius = self.radius.par_iter().copied().reduce(|| 0.0, Real::max);
        2.0 * max_radius + model.table.max_range() + skin
    }

    /// The re-sort of a rebuild: the positions wrapped into a periodic box,
    /// the cell grid of `cell_size` on them, and every buffer reordered by
    /// cell (by id within a cell). Returns the grid, ordered on the new
    /// slots (a list built on it searches runs of consecutive cells), and
    /// the order: new slot `k` holds old slot `order[k]`.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, MICROMETRE, Vector};
    /// use tessera_mechanics::PaperLaw;
    /// use tessera_sim::{Packed, ParticleSpec, SimBuilder};
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// let mut builder = SimBuilder::<2>::new().threads(1);
    /// builder.add_particle(ParticleSpec::new(c, Vector::<2>::new(5.0 * MICROMETRE, 0.0)));
    /// builder.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// let mut sim = builder.build().unwrap();
    /// sim.run_steps(1).unwrap();
    /// let mut packed = std::mem::take(&mut *sim.world_mut().resource_mut::<Packed<2>>());
    /// // the first step's rebuild put the particle at x = 0 first
    /// assert!(packed.position[0].x < packed.position[1].x);
    /// let (grid, order) = packed.sort_spatially(1.0 * MICROMETRE);
    /// assert_eq!(order, vec![0, 1]);
    /// assert_eq!(grid.members(grid.linear(grid.cell_of(&packed.position[0]))), &[0]);
    /// ```
    pub fn sort_spatially(&mut self, cell_size: Real) -> (CellGrid<D>, Vec<u32>) {
        if self.boundary.is_periodic() {
            // into the box, so that separations stay within one box length of
            // their image until the next rebuild (the kernel's near image relies on it)
            let boundary = self.boundary;
            self.position.par_iter_mut().for_each(|x| *x = boundary.wrap(*x));
        }
        let mut grid = CellGrid::build_in(&self.position, cell_size, &self.boundary);
        let order = grid.reorder_spatially(&self.id);
        self.permute(&order);
        (grid, order)
    }

    /// The Verlet list of the slots as they are, searched on `grid` (built
    /// on these positions at [`Self::list_cell_size`]): every pair within its
    /// interaction range plus `skin`, blank pairs of the interaction table
    /// left out.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, MICROMETRE, Vector};
    /// use tessera_mechanics::PaperLaw;
    /// use tessera_sim::{Model, Packed, ParticleSpec, Settings, SimBuilder};
    /// use tessera_spatial::CellGrid;
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// let mut builder = SimBuilder::<2>::new().threads(1);
    /// builder.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// builder.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.45 * MICROMETRE, 0.0)));
    /// let mut sim = builder.build().unwrap();
    /// sim.run_steps(1).unwrap();
    /// let world = sim.world();
    /// let (packed, model) = (world.resource::<Packed<2>>(), world.resource::<Model<PaperLaw>>());
    /// let skin = world.resource::<Settings>().skin;
    /// let grid = CellGrid::build_in(&packed.position, packed.list_cell_size(model, skin), &packed.boundary);
    /// assert_eq!(packed.list_on_grid(&grid, model, skin).pairs(), 1);
    /// ```
    pub fn list_on_grid<L: PairLaw>(&self, grid: &CellGrid<D>, model: &Model<L>, skin: Real) -> VerletList {
        let (kind, radius, table) = (&self.kind, &self.radius, &model.table);
        if table.uniform().is_some() {
            // one set of coefficients: every pair interacts, to one gap
            let gap = table.max_range();
            VerletList::build_with_grid(grid, &self.position, skin, |i, j| Some(radius[i] + radius[j] + gap))
        } else {
            VerletList::build_with_grid(grid, &self.position, skin, |i, j| {
                table.pair_range(kind[i], kind[j]).map(|gap| radius[i] + radius[j] + gap)
            })
        }
    }

    /// The integrator's step from the sums of the last force pass: the
    /// positions and velocities at its end into `next_position` and
    /// `next_velocity` (each of this state's length), the state it starts
    /// from left as it is. A step that breaks the guard is the error.
    ///
    /// ```
    /// use tessera_core::{KindRegistry, MICROMETRE, Vector};
    /// use tessera_mechanics::PaperLaw;
    /// use tessera_sim::{Model, Packed, ParticleSpec, Settings, SimBuilder};
    /// let c = KindRegistry::paper().id("C").unwrap();
    /// let mut builder = SimBuilder::<2>::new().threads(1);
    /// builder.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
    /// builder.add_particle(ParticleSpec::new(c, Vector::<2>::new(0.45 * MICROMETRE, 0.0)));
    /// let mut sim = builder.build().unwrap();
    /// sim.run_steps(1).unwrap();
    /// let world = sim.world();
    /// let (packed, model) = (world.resource::<Packed<2>>(), world.resource::<Model<PaperLaw>>());
    /// let (mut x, mut v) = (vec![Vector::<2>::zeros(); 2], vec![Vector::<2>::zeros(); 2]);
    /// packed.advance_into(model, world.resource::<Settings>(), &mut x, &mut v).unwrap();
    /// // the attraction pulls the two together
    /// assert!((x[1] - x[0]).norm() < (packed.position[1] - packed.position[0]).norm());
    /// ```
    pub fn advance_into<L: PairLaw>(
        &self,
        model: &Model<L>,
        settings: &Settings,
        next_position: &mut [Vector<D>],
        next_velocity: &mut [Vector<D>],
    ) -> Result<(), GuardViolation> {
        let inputs = step_inputs(self, &model.motion, settings);
        let state = StepState { position: &self.position, velocity: &self.velocity, next_position, next_velocity };
        // the integrator's loop is compiled for what the force pass gathered
        match &self.sums {
            PairSums::Force(forces) => advance(&inputs, &ForcesOnly(forces), state),
            PairSums::Full(sums) => advance(&inputs, &WholeSums { sums, drag: model.drag }, state),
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
