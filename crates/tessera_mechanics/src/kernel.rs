//! The force kernel: pair forces (eqs 1 and 9) and, when drag is on, the
//! neighbour count and velocity sum of eqs 8 and 11, each pair visited once.
//!
//! Every pair is visited once, from the particle it is forward for (see
//! [`VerletList::forward`]), and adds to both particles, with one law
//! evaluation where the two directions share their coefficients. The pass
//! runs through [`for_each_pair`], so each sum receives its terms in an order
//! fixed by the list alone: results are bit-identical on any thread count.
//!
//! One loop is compiled per law and per combination of the `DRAG` and `CONTACT`
//! switches, so a scene without drag or without contact-force output pays nothing
//! for them; a scene with neither gathers the pair force alone, 16 bytes a
//! particle in 2D instead of 48 ([`PairSums`]). A scene whose pairs all share
//! one set of coefficients reads no partner's kind or cell, and in a periodic
//! box only the rows near a face take periodic images. Where such a scene
//! gathers the force alone, a row's pairs are evaluated four at a time in
//! SIMD lanes, to the same bits (`docs/decisions/0009-pairs-in-lanes.md`).

use std::{any::Any, fmt, ops::Range};

use rayon::prelude::*;

use tessera_core::{Boundary, Real, Vector, boundary::near_image};
use tessera_spatial::{Absorb, VerletList, Window, for_each_pair};

use crate::{
    InteractionTable, PairLaw, Relation,
    law::{Lanes, equivalent_radius},
    timestep::{
        BoundTerms, ContactSums, Contacts, CriticalStep, Dynamics, NoBound, PairShares, SceneExtent, Share, Stiffnesses,
    },
};

/// Read-only view of the packed particle buffers (all of one length).
#[derive(Clone, Copy, Debug)]
pub struct PackedParticles<'a, const D: usize> {
    /// Positions, m.
    pub position: &'a [Vector<D>],
    /// Velocities used by the drag, m/s.
    pub velocity: &'a [Vector<D>],
    /// Radii, m.
    pub radius: &'a [Real],
    /// Kind indices.
    pub kind: &'a [u16],
    /// Cell ids (`CellId::NONE_PACKED` for none).
    pub cell: &'a [u64],
    /// Stable particle ids (break the tie of coincident particles).
    pub id: &'a [u64],
    /// Open space or a periodic box: how separations are taken.
    pub boundary: Boundary<D>,
}

impl<const D: usize> PackedParticles<'_, D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there is no particle.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// What the kernel gathers for one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairSum<const D: usize> {
    /// Sum of the pair (and wall) forces F_IJ, N.
    pub force: Vector<D>,
    /// Sum of the velocities of the n_I drag neighbours (eq 11), m/s.
    pub velocity_sum: Vector<D>,
    /// n_I: neighbours inside the influence range (eq 8).
    pub neighbours: u32,
    /// Sum of the magnitudes of contact (overlap >= 0) forces, N.
    pub contact: Real,
}

impl<const D: usize> Default for PairSum<D> {
    fn default() -> Self {
        Self { force: Vector::zeros(), velocity_sum: Vector::zeros(), neighbours: 0, contact: 0.0 }
    }
}

impl<const D: usize> Absorb for PairSum<D> {
    fn absorb(&mut self, other: &Self) {
        self.force += other.force;
        self.velocity_sum += other.velocity_sum;
        self.neighbours += other.neighbours;
        self.contact += other.contact;
    }
}

/// The pair (and wall) force on one particle, N: what a pass gathers when the
/// scene needs nothing else.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce<const D: usize>(pub Vector<D>);

impl<const D: usize> Default for PairForce<D> {
    fn default() -> Self {
        Self(Vector::zeros())
    }
}

impl<const D: usize> Absorb for PairForce<D> {
    fn absorb(&mut self, other: &Self) {
        self.0 += other.0;
    }
}

/// A particle's sums `S` of a force pass that also gathers its contacts `C`
/// for the configuration bound of the critical step (the pass after a
/// rebuild, [`pair_forces_and_bound`]).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Bounded<S, C> {
    sums: S,
    contacts: C,
}

impl<S: Absorb, C: ContactSums> Absorb for Bounded<S, C> {
    fn absorb(&mut self, other: &Self) {
        self.sums.absorb(&other.sums);
        self.contacts.absorb(&other.contacts);
    }
}

/// The sums of the last force pass, one per particle: the pair force alone
/// when the scene needs neither the drag neighbourhood nor contact-force
/// magnitudes, the whole [`PairSum`] otherwise. The pass and the integrator
/// then move a third of the bytes through memory.
///
/// ```
/// use tessera_core::Vector;
/// use tessera_mechanics::kernel::PairSums;
/// use tessera_mechanics::kernel::PairForce;
/// let sums = PairSums::Force(vec![PairForce(Vector::<2>::new(1.0, 0.0))]);
/// assert_eq!(sums.get(0).map(|s| (s.force.x, s.neighbours)), Some((1.0, 0)));
/// assert_eq!(sums.contact(0), 0.0);
/// assert!(sums.get(1).is_none());
/// ```
#[derive(Clone, Debug)]
pub enum PairSums<const D: usize> {
    /// The pair (and wall) force of each particle.
    Force(Vec<PairForce<D>>),
    /// Every sum of [`PairSum`].
    Full(Vec<PairSum<D>>),
}

impl<const D: usize> Default for PairSums<D> {
    fn default() -> Self {
        Self::Force(Vec::new())
    }
}

impl<const D: usize> PairSums<D> {
    /// Number of particles summed.
    pub fn len(&self) -> usize {
        match self {
            Self::Force(f) => f.len(),
            Self::Full(s) => s.len(),
        }
    }

    /// Whether no particle is summed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The sums of particle `i` (the drag and contact sums zero when they were
    /// not gathered); `None` past the end.
    pub fn get(&self, i: usize) -> Option<PairSum<D>> {
        match self {
            Self::Force(f) => f.get(i).map(|&PairForce(force)| PairSum { force, ..PairSum::default() }),
            Self::Full(s) => s.get(i).copied(),
        }
    }

    /// The contact-force magnitude of particle `i` (zero when not gathered or
    /// past the end), N.
    pub fn contact(&self, i: usize) -> Real {
        match self {
            Self::Force(_) => 0.0,
            Self::Full(s) => s.get(i).map_or(0.0, |s| s.contact),
        }
    }
}

/// How the sums of one kind are kept in [`PairSums`]: taken out for a pass
/// (an empty buffer when the last pass kept the other kind, whose buffer is
/// dropped first) and put back.
pub(crate) trait Stored<const D: usize>: Gather<D> + 'static {
    fn take(sums: PairSums<D>) -> Vec<Self>;
    fn put(values: Vec<Self>) -> PairSums<D>;
}

impl<const D: usize> Stored<D> for PairForce<D> {
    fn take(sums: PairSums<D>) -> Vec<Self> {
        if let PairSums::Force(v) = sums { v } else { Vec::new() }
    }
    fn put(values: Vec<Self>) -> PairSums<D> {
        PairSums::Force(values)
    }
}

impl<const D: usize> Stored<D> for PairSum<D> {
    fn take(sums: PairSums<D>) -> Vec<Self> {
        if let PairSums::Full(v) = sums { v } else { Vec::new() }
    }
    fn put(values: Vec<Self>) -> PairSums<D> {
        PairSums::Full(values)
    }
}

/// What a pass gathers into for one particle: [`PairSum`], or the force
/// alone ([`PairForce`]).
pub(crate) trait Gather<const D: usize>: Absorb + Clone + Default + Send + Sync {
    /// Whether the sums are the force alone ([`PairForce`]).
    const FORCE_ONLY: bool = false;

    /// Adds one pair's force `push` (of magnitude `f` along the line of
    /// centres, overlap `alpha`), with the partner's velocity for the drag.
    fn add_side<const DRAG: bool, const CONTACT: bool>(
        &mut self,
        push: Vector<D>,
        f: Real,
        alpha: Real,
        partner_velocity: &Vector<D>,
    );

    /// The force summed so far.
    fn force_mut(&mut self) -> &mut Vector<D>;

    /// The whole sum, where the drag and contact sums are gathered.
    fn full_mut(&mut self) -> Option<&mut PairSum<D>>;

    /// Adds one contact's share of the configuration bound, where the
    /// contacts are gathered.
    #[inline]
    fn add_share(&mut self, _share: Share) {}
}

impl<const D: usize, S: Gather<D>, C: ContactSums> Gather<D> for Bounded<S, C> {
    const FORCE_ONLY: bool = S::FORCE_ONLY;

    #[inline]
    fn add_side<const DRAG: bool, const CONTACT: bool>(
        &mut self,
        push: Vector<D>,
        f: Real,
        alpha: Real,
        partner_velocity: &Vector<D>,
    ) {
        self.sums.add_side::<DRAG, CONTACT>(push, f, alpha, partner_velocity);
    }

    #[inline]
    fn force_mut(&mut self) -> &mut Vector<D> {
        self.sums.force_mut()
    }

    #[inline]
    fn full_mut(&mut self) -> Option<&mut PairSum<D>> {
        self.sums.full_mut()
    }

    #[inline]
    fn add_share(&mut self, share: Share) {
        self.contacts.add(share);
    }
}

impl<const D: usize> Gather<D> for PairForce<D> {
    const FORCE_ONLY: bool = true;

    #[inline]
    fn add_side<const DRAG: bool, const CONTACT: bool>(&mut self, push: Vector<D>, _: Real, _: Real, _: &Vector<D>) {
        self.0 += push;
    }

    #[inline]
    fn force_mut(&mut self) -> &mut Vector<D> {
        &mut self.0
    }

    #[inline]
    fn full_mut(&mut self) -> Option<&mut PairSum<D>> {
        None
    }
}

impl<const D: usize> Gather<D> for PairSum<D> {
    #[inline]
    fn add_side<const DRAG: bool, const CONTACT: bool>(
        &mut self,
        push: Vector<D>,
        f: Real,
        alpha: Real,
        partner_velocity: &Vector<D>,
    ) {
        self.force += push;
        if CONTACT && alpha >= 0.0 {
            self.contact += f.abs();
        }
        if DRAG {
            self.velocity_sum += partner_velocity;
            self.neighbours += 1;
        }
    }

    #[inline]
    fn force_mut(&mut self) -> &mut Vector<D> {
        &mut self.force
    }

    #[inline]
    fn full_mut(&mut self) -> Option<&mut PairSum<D>> {
        Some(self)
    }
}

/// Unit vector from `i` towards `j` (eq 3), and the distance. Coincident
/// particles (distance zero, as right after a division) get a deterministic
/// axis chosen by id, so they separate instead of producing NaN.
#[inline]
pub fn direction<const D: usize>(d: Vector<D>, id_i: u64, id_j: u64) -> (Vector<D>, Real) {
    let r2 = d.norm_squared();
    if r2 > 0.0 {
        let r = r2.sqrt();
        (d / r, r)
    } else {
        let mut axis = Vector::<D>::zeros();
        axis[0] = if id_i < id_j { 1.0 } else { -1.0 };
        (axis, 0.0)
    }
}

/// The force model of one simulation: a law, its table, and what to compute.
#[derive(Clone, Copy, Debug)]
pub struct ForceModel<'a, L: PairLaw> {
    /// The pair law.
    pub law: &'a L,
    /// Its coefficients per kind pair.
    pub table: &'a InteractionTable<L>,
    /// Relative drag factor beta per kind, kg/s.
    pub beta: &'a [Real],
    /// Whether the relative drag of eqs 8 and 11 is needed (any beta > 0).
    pub drag: bool,
    /// Whether contact-force magnitudes are tracked (an output asked for them).
    pub contact: bool,
}

/// Sums the pair forces on every particle into `out` (reset first): the
/// force alone when the model needs neither drag nor contact magnitudes.
pub fn pair_forces<L: PairLaw, const D: usize>(
    model: &ForceModel<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    out: &mut PairSums<D>,
) {
    pass(model, p, list, out, None, &NoBound);
}

/// The buffer a force pass that also bounds the critical step gathers
/// into ([`pair_forces_and_bound`]: each particle's sums with its contacts),
/// kept from one such pass to the next. A rebuild every few steps then
/// takes no fresh memory: on two threads, the first touch of a fresh
/// buffer's pages cost more than the pass's own arithmetic. In 2D it holds
/// 32 bytes a particle beside the sums where the pass gathers the force
/// alone and no mobile kind has relative drag.
///
/// ```
/// use tessera_mechanics::kernel::BoundScratch;
/// let scratch = BoundScratch::default();
/// assert_eq!(format!("{scratch:?}"), "BoundScratch { held: false }");
/// ```
#[derive(Default)]
pub struct BoundScratch(Option<Box<dyn Any + Send + Sync>>);

impl BoundScratch {
    /// The buffer of the last pass, if it was of this type; an empty one otherwise.
    fn take<T: 'static>(&mut self) -> Vec<T> {
        self.0.take().and_then(|held| held.downcast::<Vec<T>>().ok()).map_or_else(Vec::new, |held| *held)
    }

    fn keep<T: Send + Sync + 'static>(&mut self, values: Vec<T>) {
        self.0 = Some(Box::new(values));
    }
}

impl fmt::Debug for BoundScratch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BoundScratch").field("held", &self.0.is_some()).finish()
    }
}

/// [`pair_forces`], and from the same pass the configuration bound of the
/// critical step ([`crate::timestep::configuration_bound`], to the bit):
/// each pair's tangent stiffness is taken where its separation already is,
/// so the re-check after a rebuild costs no pass of its own. The pass
/// gathers into `scratch`, and keeps it for the next.
#[allow(clippy::too_many_arguments)]
pub fn pair_forces_and_bound<L: PairLaw, const D: usize>(
    model: &ForceModel<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    out: &mut PairSums<D>,
    scratch: &mut BoundScratch,
    dynamics: Dynamics,
    scene: &SceneExtent<D>,
    t: Real,
) -> CriticalStep {
    let terms = BoundTerms::new(dynamics, scene, t);
    pass(model, p, list, out, Some(scratch), &terms).unwrap_or_else(CriticalStep::unconstrained)
}

/// The force pass with the bound's shares `bound` gathers: one monomorphised
/// loop per combination, so a scene pays only for what it uses.
fn pass<L: PairLaw, const D: usize, B: PairShares<L, D>>(
    model: &ForceModel<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    out: &mut PairSums<D>,
    scratch: Option<&mut BoundScratch>,
    bound: &B,
) -> Option<CriticalStep> {
    let (law, table) = (model.law, model.table);
    let pass = Pass { law, table, p, list, out, bound };
    if !(model.drag || model.contact) {
        pass.gather_into::<PairForce<D>, false, false>(scratch)
    } else if !model.drag {
        // contact magnitudes alone
        pass.gather_into::<PairSum<D>, false, true>(scratch)
    } else if model.contact {
        pass.gather_into::<PairSum<D>, true, true>(scratch)
    } else {
        pass.gather_into::<PairSum<D>, true, false>(scratch)
    }
}

/// What one force pass reads and where it writes.
struct Pass<'a, 'p, L: PairLaw, const D: usize, B> {
    law: &'a L,
    table: &'a InteractionTable<L>,
    p: &'a PackedParticles<'p, D>,
    list: &'a VerletList,
    out: &'a mut PairSums<D>,
    bound: &'a B,
}

impl<L: PairLaw, const D: usize, B: PairShares<L, D>> Pass<'_, '_, L, D, B> {
    /// One pass into sums of kind `S`, kept in `out`, and beside each the
    /// contacts of the bound where `bound` gathers them (then the bound):
    /// all of them, or the stiffness sums alone where the bound reads no
    /// more ([`Stiffnesses`]).
    fn gather_into<S: Stored<D>, const DRAG: bool, const CONTACT: bool>(
        self,
        scratch: Option<&mut BoundScratch>,
    ) -> Option<CriticalStep> {
        match scratch {
            Some(scratch) if B::GATHERS => {
                if self.bound.reads_drag_terms() {
                    self.bounded::<S, Contacts, DRAG, CONTACT>(scratch)
                } else {
                    self.bounded::<S, Stiffnesses, DRAG, CONTACT>(scratch)
                }
            }
            _ => {
                let mut values = S::take(std::mem::take(self.out));
                gather::<L, D, S, DRAG, CONTACT, B>(
                    self.law,
                    self.table,
                    self.p,
                    self.list,
                    sized(&mut values, self.p.len()),
                    self.bound,
                );
                *self.out = S::put(values);
                None
            }
        }
    }

    /// The pass into `scratch`'s sums and contacts `C`, then the bound from
    /// the contacts and the sums copied out into `out`.
    fn bounded<S: Stored<D>, C: ContactSums, const DRAG: bool, const CONTACT: bool>(
        self,
        scratch: &mut BoundScratch,
    ) -> Option<CriticalStep> {
        let (law, table, p) = (self.law, self.table, self.p);
        let mut values: Vec<Bounded<S, C>> = scratch.take();
        gather::<L, D, Bounded<S, C>, DRAG, CONTACT, B>(
            law,
            table,
            p,
            self.list,
            sized(&mut values, p.len()),
            self.bound,
        );
        let step = self.bound.bound(law, table, p, &values, |v| v.contacts.contacts());
        let mut sums = S::take(std::mem::take(self.out));
        sums.clear();
        sums.par_extend(values.par_iter().map(|v| v.sums.clone()));
        *self.out = S::put(sums);
        scratch.keep(values);
        step
    }
}

/// `values` at length `n` (the pass resets each value as it starts).
fn sized<T: Clone + Default>(values: &mut Vec<T>, n: usize) -> &mut [T] {
    values.resize(n, T::default());
    values
}

fn gather<L: PairLaw, const D: usize, S: Gather<D>, const DRAG: bool, const CONTACT: bool, B: PairShares<L, D>>(
    law: &L,
    table: &InteractionTable<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    out: &mut [S],
    bound: &B,
) {
    match table.uniform() {
        Some(c) => for_each_pair(list, out, |rows, window| {
            forward_passes::<L, D, S, DRAG, CONTACT, B>(law, &Uniform(c), bound, p, list, rows, window)
        }),
        None => for_each_pair(list, out, |rows, window| {
            forward_passes::<L, D, S, DRAG, CONTACT, B>(law, &Lookup(table), bound, p, list, rows, window)
        }),
    }
}

/// The forward passes of the particles `rows`, each taking periodic images
/// only where its row crossed a face of a periodic box ([`VerletList::crosses_face`]):
/// in lanes ([`forward_pass_in_lanes`]) where the pass gathers the force
/// alone, takes the bound (if any) where the force is evaluated, and every
/// pair shares its coefficients; pair by pair otherwise.
#[inline]
fn forward_passes<
    L: PairLaw,
    const D: usize,
    S: Gather<D>,
    const DRAG: bool,
    const CONTACT: bool,
    B: PairShares<L, D>,
>(
    law: &L,
    coefficients: &impl PairCoefficients<L::Coefficients>,
    bound: &B,
    p: &PackedParticles<D>,
    list: &VerletList,
    rows: Range<usize>,
    window: &mut Window<S>,
) {
    let in_lanes = S::FORCE_ONLY && !(DRAG || CONTACT) && (!B::GATHERS || bound.at_force());
    if let Some(c) = coefficients.shared().filter(|_| in_lanes) {
        if B::GATHERS {
            rows_in_lanes::<L, D, S, true>(law, c, bound, p, list, rows, window)
        } else {
            rows_in_lanes::<L, D, S, false>(law, c, bound, p, list, rows, window)
        }
    } else if bound.at_force() {
        rows_pair_by_pair::<L, D, S, DRAG, CONTACT, true>(law, coefficients, bound, p, list, rows, window)
    } else {
        rows_pair_by_pair::<L, D, S, DRAG, CONTACT, false>(law, coefficients, bound, p, list, rows, window)
    }
}

/// [`forward_pass_in_lanes`] for each of the particles `rows`, with images
/// where its row crossed a face.
#[inline(always)]
fn rows_in_lanes<L: PairLaw, const D: usize, S: Gather<D>, const AT_FORCE: bool>(
    law: &L,
    c: &L::Coefficients,
    bound: &impl PairShares<L, D>,
    p: &PackedParticles<D>,
    list: &VerletList,
    rows: Range<usize>,
    window: &mut Window<S>,
) {
    for i in rows {
        if list.crosses_face(i) {
            forward_pass_in_lanes::<L, D, S, true, AT_FORCE>(law, c, bound, p, list, i, window)
        } else {
            forward_pass_in_lanes::<L, D, S, false, AT_FORCE>(law, c, bound, p, list, i, window)
        }
    }
}

/// [`forward_pass`] for each of the particles `rows`, with images where its
/// row crossed a face.
#[inline(always)]
fn rows_pair_by_pair<
    L: PairLaw,
    const D: usize,
    S: Gather<D>,
    const DRAG: bool,
    const CONTACT: bool,
    const AT_FORCE: bool,
>(
    law: &L,
    coefficients: &impl PairCoefficients<L::Coefficients>,
    bound: &impl PairShares<L, D>,
    p: &PackedParticles<D>,
    list: &VerletList,
    rows: Range<usize>,
    window: &mut Window<S>,
) {
    for i in rows {
        if list.crosses_face(i) {
            forward_pass::<L, D, S, DRAG, CONTACT, true, AT_FORCE>(law, coefficients, bound, p, list, i, window)
        } else {
            forward_pass::<L, D, S, DRAG, CONTACT, false, AT_FORCE>(law, coefficients, bound, p, list, i, window)
        }
    }
}

/// Where a pair's coefficients come from: the law's table by kinds and
/// relation, or one set shared by every pair, which reads no partner's kind
/// or cell.
pub(crate) trait PairCoefficients<C> {
    /// The coefficients for the force on `i` (kind `ki`, cell `ci`) from `j`,
    /// for the force on `j` from `i`, and whether the two are equal; `None`
    /// when the pair does not interact.
    fn pair(&self, kind: &[u16], cell: &[u64], ki: u16, ci: u64, j: usize) -> Option<(&C, &C, bool)>;

    /// The one set every pair shares, where there is one.
    #[inline]
    fn shared(&self) -> Option<&C> {
        None
    }
}

/// Coefficients by kinds and relation, from the table.
pub(crate) struct Lookup<'a, L: PairLaw>(pub(crate) &'a InteractionTable<L>);

impl<L: PairLaw> PairCoefficients<L::Coefficients> for Lookup<'_, L> {
    #[inline]
    fn pair(
        &self,
        kind: &[u16],
        cell: &[u64],
        ki: u16,
        ci: u64,
        j: usize,
    ) -> Option<(&L::Coefficients, &L::Coefficients, bool)> {
        self.0.pair_packed(ki, kind[j], Relation::of(ci, cell[j]))
    }
}

/// The one set of coefficients of a scene whose pairs all share it.
pub(crate) struct Uniform<'a, C>(pub(crate) &'a C);

impl<C> PairCoefficients<C> for Uniform<'_, C> {
    #[inline]
    fn pair(&self, _: &[u16], _: &[u64], _: u16, _: u64, _: usize) -> Option<(&C, &C, bool)> {
        Some((self.0, self.0, true))
    }

    #[inline]
    fn shared(&self) -> Option<&C> {
        Some(self.0)
    }
}

/// What every pair of one row reads of its particle `i`.
struct Row<const D: usize> {
    i: usize,
    x: Vector<D>,
    radius: Real,
    kind: u16,
    cell: u64,
    /// The periodic box's side lengths (zero in open space).
    lengths: Vector<D>,
}

impl<const D: usize> Row<D> {
    /// The row of `i`; its kind and cell are read only where the pairs'
    /// `coefficients` depend on them (zero otherwise, and never read).
    #[inline(always)]
    fn of<C>(p: &PackedParticles<D>, i: usize, coefficients: &impl PairCoefficients<C>) -> Self {
        let lengths = match p.boundary {
            Boundary::Periodic { lengths, .. } => lengths,
            Boundary::Open => Vector::<D>::zeros(),
        };
        let (kind, cell) = if coefficients.shared().is_some() { (0, 0) } else { (p.kind[i], p.cell[i]) };
        Self { i, x: p.position[i], radius: p.radius[i], kind, cell, lengths }
    }

    /// The separation from this row's particle to `x`, imaged where `IMAGE`.
    #[inline(always)]
    fn separation<const IMAGE: bool>(&self, x: Vector<D>) -> Vector<D> {
        if IMAGE { near_image(x - self.x, &self.lengths) } else { x - self.x }
    }
}

/// Adds the forces of every forward pair of particle `i` to both particles
/// (eqs 1 and 9, equal and opposite where the two directions share their
/// coefficients), and the drag neighbourhood of eqs 8 and 11 to each side
/// whose influence range the pair is within; and where `bound` gathers
/// them, each side's share of the configuration bound: from the force's own
/// evaluation of the pair where `AT_FORCE` ([`PairShares::at_force`]),
/// before the range test otherwise.
#[inline]
fn forward_pass<
    L: PairLaw,
    const D: usize,
    S: Gather<D>,
    const DRAG: bool,
    const CONTACT: bool,
    const IMAGE: bool,
    const AT_FORCE: bool,
>(
    law: &L,
    coefficients: &impl PairCoefficients<L::Coefficients>,
    bound: &impl PairShares<L, D>,
    p: &PackedParticles<D>,
    list: &VerletList,
    i: usize,
    window: &mut Window<S>,
) {
    let row = Row::of(p, i, coefficients);
    let mut mine = S::default();
    for &j in list.forward(i) {
        pair::<L, D, S, DRAG, CONTACT, IMAGE, AT_FORCE>(
            law,
            coefficients,
            bound,
            p,
            &row,
            j as usize,
            &mut mine,
            window,
        );
    }
    window.at(i).absorb(&mine);
}

/// One forward pair (`row.i`, `j`) of [`forward_pass`]: its terms added to
/// `mine` (the row's sums, absorbed at the row's end) and to `j`'s.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pair<
    L: PairLaw,
    const D: usize,
    S: Gather<D>,
    const DRAG: bool,
    const CONTACT: bool,
    const IMAGE: bool,
    const AT_FORCE: bool,
>(
    law: &L,
    coefficients: &impl PairCoefficients<L::Coefficients>,
    bound: &impl PairShares<L, D>,
    p: &PackedParticles<D>,
    row: &Row<D>,
    j: usize,
    mine: &mut S,
    window: &mut Window<S>,
) {
    let (i, ri) = (row.i, row.radius);
    let Some((c_ij, c_ji, mirrored)) = coefficients.pair(p.kind, p.cell, row.kind, row.cell, j) else {
        return;
    };
    let rj = p.radius[j];
    let d = row.separation::<IMAGE>(p.position[j]);
    let contact = ri + rj;
    let reach_ij = contact + law.range(c_ij);
    let reach_ji = if mirrored { reach_ij } else { contact + law.range(c_ji) };
    let r2 = d.norm_squared();
    if !AT_FORCE {
        // the bound counts a pair its margin brings in range, so before the range test
        let [bound_i, bound_j] = bound.shares(law, (c_ij, c_ji, mirrored), p, i, j, r2);
        add_share(mine, bound_i);
        if bound_j.is_some() {
            add_share(window.at(j), bound_j);
        }
    }
    let (to_i, to_j) = (r2 <= reach_ij * reach_ij, r2 <= reach_ji * reach_ji);
    if !(to_i || to_j) {
        return;
    }
    // the unit vector n_IJ of eq 3 as d * scale: one division per pair
    let (alpha, axis, scale) = if r2 > 0.0 {
        let r = r2.sqrt();
        (contact - r, d, 1.0 / r)
    } else {
        (contact, direction(d, p.id[i], p.id[j]).0, 1.0)
    };
    // the force of one direction and, where the bound is taken here, its
    // tangent stiffness (with the equivalent radius the bound always reads)
    let evaluate = |c: &L::Coefficients| {
        let reads_radius = alpha >= 0.0 || law.radius_beyond_contact(c);
        if !AT_FORCE {
            let r_star = if reads_radius { equivalent_radius(ri, rj) } else { 0.0 };
            return (law.force(c, alpha, r_star), 0.0);
        }
        let r_star = equivalent_radius(ri, rj);
        if reads_radius {
            law.force_and_max_stiffness(c, alpha, r_star)
        } else {
            (law.force(c, alpha, 0.0), law.max_stiffness(c, alpha, r_star))
        }
    };
    if mirrored {
        // one evaluation, equal and opposite (to_i == to_j here)
        let (f, k) = evaluate(c_ij);
        let push = axis * (f * scale);
        mine.add_side::<DRAG, CONTACT>(push, f, alpha, &p.velocity[j]);
        window.at(j).add_side::<DRAG, CONTACT>(-push, f, alpha, &p.velocity[i]);
        if AT_FORCE {
            add_share(mine, bound.share(p, i, j, k));
            add_share(window.at(j), bound.share(p, j, i, k));
        }
        return;
    }
    if to_i {
        let (f, k) = evaluate(c_ij);
        mine.add_side::<DRAG, CONTACT>(axis * (f * scale), f, alpha, &p.velocity[j]);
        if AT_FORCE {
            add_share(mine, bound.share(p, i, j, k));
        }
    }
    if to_j {
        let (f, k) = evaluate(c_ji);
        window.at(j).add_side::<DRAG, CONTACT>(-(axis * (f * scale)), f, alpha, &p.velocity[i]);
        if AT_FORCE {
            add_share(window.at(j), bound.share(p, j, i, k));
        }
    }
}

/// Pairs evaluated side by side by [`forward_pass_in_lanes`].
const LANES: usize = 4;

/// [`forward_pass`] for the pass that gathers the force alone in a scene
/// whose pairs share the coefficients `c`, with no bound or with the
/// bound's shares taken where the force is evaluated (`AT_FORCE`,
/// [`PairShares::at_force`]): its pairs [`LANES`] at a time
/// ([`lane_batch`]), and a last one to three together in one batch whose
/// other lanes are out of range.
#[inline(always)]
fn forward_pass_in_lanes<L: PairLaw, const D: usize, S: Gather<D>, const IMAGE: bool, const AT_FORCE: bool>(
    law: &L,
    c: &L::Coefficients,
    bound: &impl PairShares<L, D>,
    p: &PackedParticles<D>,
    list: &VerletList,
    i: usize,
    window: &mut Window<S>,
) {
    let row = Row::of(p, i, &Uniform(c));
    let mut mine = S::default();
    let partners = list.forward(i);
    let mut chunks = partners.chunks_exact(LANES);
    for js in &mut chunks {
        let j = std::array::from_fn(|l| js[l] as usize);
        lane_batch::<L, D, S, IMAGE, AT_FORCE>(law, c, bound, p, &row, j, LANES, &mut mine, window);
    }
    let rest = chunks.remainder();
    if let Some(&first) = rest.first() {
        // the lanes past the rest repeat its first partner, out of range
        let j = std::array::from_fn(|l| rest.get(l).copied().unwrap_or(first) as usize);
        lane_batch::<L, D, S, IMAGE, AT_FORCE>(law, c, bound, p, &row, j, rest.len(), &mut mine, window);
    }
    window.at(i).absorb(&mine);
}

/// The pairs of `row` with its partners `j`, the first `count` of them
/// (the lanes after take a radius of NaN, which no pair is in range of, and
/// add nothing), side by side in [`Lanes`]: each lane computed by the same
/// operations as [`pair`] (so the sums are the same bits), without a branch
/// on the range or on the law's regimes, so that the square roots and
/// divisions of the lanes run side by side. The lanes' terms are then
/// added one by one, in the list's order. A pair out of range adds `+0` to
/// the row, which leaves a sum that started at `+0` as it is, and `-0` to
/// its partner, which leaves any sum as it is; it adds no share to the
/// bound.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn lane_batch<L: PairLaw, const D: usize, S: Gather<D>, const IMAGE: bool, const AT_FORCE: bool>(
    law: &L,
    c: &L::Coefficients,
    bound: &impl PairShares<L, D>,
    p: &PackedParticles<D>,
    row: &Row<D>,
    j: [usize; LANES],
    count: usize,
    mine: &mut S,
    window: &mut Window<S>,
) {
    let ri = Lanes::splat(row.radius);
    let x: [Vector<D>; LANES] = j.map(|j| p.position[j]);
    // the separations, axis by axis across the lanes
    let d: [Lanes; D] = std::array::from_fn(|k| {
        let d = Lanes::from_array(x.map(|x| x[k])) - Lanes::splat(row.x[k]);
        if IMAGE { near_image_lanes(d, row.lengths[k]) } else { d }
    });
    let rj = Lanes::from_array(std::array::from_fn(|l| if l < count { p.radius[j[l]] } else { Real::NAN }));
    let r2 = d.iter().fold(Lanes::ZERO, |r2, &d| r2 + d * d);
    let contact = ri + rj;
    let reach = contact + Lanes::splat(law.range(c));
    let inside = r2.simd_le(reach * reach);
    let j = &j[..count];
    if (inside & r2.simd_eq(Lanes::ZERO)).any() {
        // coincident particles take their axis by id: the scalar pair
        for &j in j {
            pair::<L, D, S, false, false, IMAGE, AT_FORCE>(law, &Uniform(c), bound, p, row, j, mine, window);
        }
        return;
    }
    let r = r2.sqrt();
    let alpha = contact - r;
    let scale = Lanes::ONE / r;
    // equivalent_radius, lane by lane; the bound reads it at every overlap
    let r_star_bound = rj.is_infinite().select(ri, ri * rj / (ri + rj));
    let r_star = if law.radius_beyond_contact(c) {
        r_star_bound
    } else {
        alpha.simd_ge(Lanes::ZERO).select(r_star_bound, Lanes::ZERO)
    };
    let magnitude = inside.select(law.forces(c, alpha, r_star) * scale, Lanes::ZERO);
    let push: [[Real; LANES]; D] = d.map(|d| (d * magnitude).to_array());
    let stiffness = if AT_FORCE { law.max_stiffnesses(c, alpha, r_star_bound).to_array() } else { [0.0; LANES] };
    let in_range = inside.to_bitmask();
    for (l, &j) in j.iter().enumerate() {
        let push = Vector::<D>::from_fn(|k, _| push[k][l]);
        *mine.force_mut() += push;
        *window.at(j).force_mut() += -push;
        if AT_FORCE && in_range & (1 << l) != 0 {
            add_share(mine, bound.share(p, row.i, j, stiffness[l]));
            add_share(window.at(j), bound.share(p, j, row.i, stiffness[l]));
        }
    }
}

/// [`near_image`] of the lanes `d` along an axis of side `length`, by the
/// same operations.
#[inline(always)]
fn near_image_lanes(d: Lanes, length: Real) -> Lanes {
    let (half, length) = (Lanes::splat(0.5 * length), Lanes::splat(length));
    d.simd_gt(half).select(d - length, d.simd_lt(-half).select(d + length, d))
}

/// Adds a side's share of the bound to its contacts, where it has one.
#[inline(always)]
fn add_share<const D: usize, S: Gather<D>>(to: &mut S, share: Option<Share>) {
    if let Some(share) = share {
        to.add_share(share);
    }
}

/// The relative drag of eq 11, `D_I = -beta_I (v_I - mean of v_J)`, from a gathered
/// sum; zero for a particle with no neighbour.
#[inline]
pub fn relative_drag<const D: usize>(beta: Real, velocity: &Vector<D>, sum: &PairSum<D>) -> Vector<D> {
    if sum.neighbours == 0 || beta == 0.0 {
        Vector::zeros()
    } else {
        -(velocity - sum.velocity_sum / sum.neighbours as Real) * beta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{InteractionSpec, PaperLaw};
    use tessera_core::{CellId, KindRegistry};

    /// A periodic box of 400 C particles on a jittered lattice, touching and
    /// within each other's influence radius, some near every face.
    fn periodic_box() -> (InteractionTable<PaperLaw>, Vec<Vector<2>>, Real, Boundary<2>) {
        let paper = KindRegistry::paper();
        let mut kinds = KindRegistry::empty();
        let c = paper.get(paper.id("C").unwrap()).clone();
        let radius = c.radius;
        kinds.register(c).unwrap();
        let table = InteractionTable::build(&PaperLaw::default(), &kinds, &InteractionSpec::all_pairs(&["C"])).unwrap();
        let spacing = 1.8 * radius;
        let side = 20;
        let x: Vec<Vector<2>> = (0..side * side)
            .map(|k| {
                let (a, b) = ((k % side) as Real, (k / side) as Real);
                // a fixed, irregular jitter of a tenth of the spacing
                let jitter = 0.1 * spacing * ((k * 7919 % 101) as Real / 101.0 - 0.5);
                Vector::<2>::new((a + 0.5) * spacing + jitter, (b + 0.5) * spacing - jitter)
            })
            .collect();
        let lengths = Vector::<2>::repeat(side as Real * spacing);
        (table, x, radius, Boundary::Periodic { origin: Vector::<2>::zeros(), lengths })
    }

    #[test]
    fn uniform_coefficients_and_rows_without_images_give_the_same_bits() {
        let (table, x, radius, boundary) = periodic_box();
        assert!(table.uniform().is_some(), "one kind: every pair shares its coefficients");
        let reach = 2.0 * radius + table.max_range();
        let skin = 0.3 * radius;
        let list = VerletList::build_in(&x, reach, skin, &boundary, |_, _| Some(reach));
        let n = x.len();
        let v = vec![Vector::<2>::zeros(); n];
        let r = vec![radius; n];
        let kind = vec![0u16; n];
        let cell = vec![CellId::NONE_PACKED; n];
        let id: Vec<u64> = (0..n as u64).collect();
        let p = PackedParticles { position: &x, velocity: &v, radius: &r, kind: &kind, cell: &cell, id: &id, boundary };
        let law = PaperLaw::default();
        let model = ForceModel { law: &law, table: &table, beta: &[0.0], drag: true, contact: true };
        let mut fast = PairSums::default();
        pair_forces(&model, &p, &list, &mut fast);
        let PairSums::Full(fast) = fast else { panic!("drag and contact gather every sum") };
        // the general path: coefficients looked up per pair, every row imaged
        let mut general = vec![PairSum::default(); n];
        for_each_pair(&list, &mut general, |rows, window| {
            for i in rows {
                let general = Lookup(&table);
                forward_pass::<PaperLaw, 2, PairSum<2>, true, true, true, false>(
                    &law, &general, &NoBound, &p, &list, i, window,
                )
            }
        });
        assert_eq!(fast, general);
        // the box is small enough that rows near its faces take images, and
        // large enough that others do not
        let crossing = (0..n).filter(|&i| list.crosses_face(i)).count();
        assert!(crossing > 0 && crossing < n, "{crossing} of {n} rows across a face");
        // and pairs across the faces do act
        assert!(fast.iter().all(|s| s.neighbours >= 4), "every particle has its lattice neighbours");
        // without drag and contact output, the force alone, to the same bits
        let bare = ForceModel { drag: false, contact: false, ..model };
        let mut alone = PairSums::Full(Vec::new());
        pair_forces(&bare, &p, &list, &mut alone);
        let PairSums::Force(alone) = alone else { panic!("nothing but the force to gather") };
        assert!(alone.iter().zip(&fast).all(|(a, s)| a.0 == s.force), "the same forces");
    }

    /// The bound the force pass gathers is the bound of the re-check's own
    /// pass, to the bit, and its forces are the force pass's: for one kind
    /// and for two (coefficients looked up; equal both ways, or not, as
    /// when the second kind's influence radius is halved; the second kind
    /// mobile or fixed), with and without the margin of an adaptive step,
    /// whatever the pass gathers beside the force, with and without
    /// relative drag (all the contact sums, or the stiffness sums alone),
    /// inertial and overdamped, through one kept scratch.
    #[test]
    fn the_bound_of_the_force_pass_is_the_bound_of_its_own_pass() {
        use crate::timestep::{KindInertia, configuration_bound};
        let (_, x, radius, boundary) = periodic_box();
        let paper = KindRegistry::paper();
        let law = PaperLaw::default();
        let n = x.len();
        let (v, r) = (vec![Vector::<2>::zeros(); n], vec![radius; n]);
        let cell = vec![CellId::NONE_PACKED; n];
        let id: Vec<u64> = (0..n as u64).collect();
        let mut scratch = BoundScratch::default();
        let alternate: Vec<u16> = (0..n).map(|i| (i % 2) as u16).collect();
        // the second kind: as the paper has it, with half its influence
        // radius (no longer the first kind's both ways), or that and fixed
        let (paper_n, shorter_n, fixed_n) = (0, 1, 2);
        let kinds_of = [
            (vec!["C"], vec![0u16; n], paper_n),
            (vec!["C", "N"], alternate.clone(), paper_n),
            (vec!["C", "N"], alternate.clone(), shorter_n),
            (vec!["C", "N"], alternate, fixed_n),
        ];
        let motions = [Dynamics::Inertial, Dynamics::InertialImplicitDrag, Dynamics::Overdamped]
            .into_iter()
            .flat_map(|d| [(d, 0.5), (d, 0.0)]);
        for ((names, kind, second), (dynamics, relative)) in
            kinds_of.iter().flat_map(|k| motions.clone().map(move |m| (k, m)))
        {
            let mut kinds = KindRegistry::empty();
            let mut inertia = Vec::new();
            for (index, name) in names.iter().enumerate() {
                let mut k = paper.get(paper.id(name).unwrap()).clone();
                let fixed = index == 1 && *second == fixed_n;
                if index == 1 && *second != paper_n {
                    k.influence_radius *= 0.5;
                }
                let mass = if fixed { Real::INFINITY } else { k.mass };
                let drag = if fixed { 0.0 } else { relative * k.mass };
                inertia.push(KindInertia { mass, drag, medium_drag: 2.0 * k.mass });
                kinds.register(k).unwrap();
            }
            let table = InteractionTable::build(&law, &kinds, &InteractionSpec::all_pairs(names)).unwrap();
            assert_eq!(table.uniform().is_some(), names.len() == 1);
            if names.len() == 2 {
                let (.., mirrored) = Lookup(&table).pair(kind, &cell, 0, CellId::NONE_PACKED, 1).unwrap();
                assert_eq!(
                    mirrored,
                    *second == paper_n,
                    "C-N and N-C share their coefficients only as the paper has N"
                );
            }
            let reach = 2.0 * radius + table.max_range();
            let skin = 0.3 * radius;
            let list = VerletList::build_in(&x, reach, skin, &boundary, |_, _| Some(reach));
            let p = PackedParticles { position: &x, velocity: &v, radius: &r, kind, cell: &cell, id: &id, boundary };
            for (margin, drag, contact) in
                [(0.0, false, false), (0.0, true, true), (skin, true, true), (skin, false, true)]
            {
                let scene = SceneExtent {
                    max_radius: &[],
                    inertia: &inertia,
                    walls: &[],
                    overlap_cap: 0.5,
                    overlap_margin: margin,
                };
                let model = ForceModel { law: &law, table: &table, beta: &[0.5, 0.5], drag, contact };
                let own = configuration_bound(&law, &table, dynamics, &p, &list, &scene, 0.0);
                let (mut alone, mut bounded) = (PairSums::default(), PairSums::default());
                pair_forces(&model, &p, &list, &mut alone);
                let fused = pair_forces_and_bound(&model, &p, &list, &mut bounded, &mut scratch, dynamics, &scene, 0.0);
                let case = format!(
                    "kinds {names:?} ({second}), {dynamics:?}, relative drag {relative}, margin {margin}, drag {drag}, \
                     contact {contact}"
                );
                assert!(own.dt.is_finite() && own.dt > 0.0, "{case}: a bound");
                assert_eq!(fused.dt.to_bits(), own.dt.to_bits(), "{case}");
                assert_eq!(fused.source, own.source, "{case}");
                assert!((0..n).all(|i| bounded.get(i) == alone.get(i)), "{case}: the same sums");
            }
        }
    }

    /// The pass in lanes gives the bits of the pass pair by pair: in open
    /// space and in a periodic box whose rows take images; for rows of every
    /// length modulo the lanes; with pairs in overlap, in the attraction and
    /// out of range in one chunk; and with a coincident pair (right after a
    /// division), which the lanes hand to the scalar pair.
    #[test]
    fn pairs_in_lanes_are_the_bits_of_pairs_one_by_one() {
        use crate::timestep::KindInertia;
        let (table, lattice, radius, periodic) = periodic_box();
        let law = PaperLaw::default();
        let c = table.uniform().expect("one kind");
        let mut x = lattice;
        // a daughter on top of its mother
        x.push(x[210]);
        let n = x.len();
        let reach = 2.0 * radius + table.max_range();
        let (v, r) = (vec![Vector::<2>::zeros(); n], vec![radius; n]);
        let (kind, cell) = (vec![0u16; n], vec![CellId::NONE_PACKED; n]);
        let id: Vec<u64> = (0..n as u64).collect();
        for boundary in [Boundary::Open, periodic] {
            // a skin wide enough to list pairs out of range beside those in it
            let list = VerletList::build_in(&x, reach, 0.5 * radius, &boundary, |_, _| Some(reach));
            let p =
                PackedParticles { position: &x, velocity: &v, radius: &r, kind: &kind, cell: &cell, id: &id, boundary };
            let mut lanes = vec![PairForce::default(); n];
            for_each_pair(&list, &mut lanes, |rows, window| {
                for i in rows {
                    if list.crosses_face(i) {
                        forward_pass_in_lanes::<PaperLaw, 2, PairForce<2>, true, false>(
                            &law, c, &NoBound, &p, &list, i, window,
                        )
                    } else {
                        forward_pass_in_lanes::<PaperLaw, 2, PairForce<2>, false, false>(
                            &law, c, &NoBound, &p, &list, i, window,
                        )
                    }
                }
            });
            let mut one_by_one = vec![PairForce::default(); n];
            for_each_pair(&list, &mut one_by_one, |rows, window| {
                for i in rows {
                    forward_pass::<PaperLaw, 2, PairForce<2>, false, false, true, false>(
                        &law,
                        &Lookup(&table),
                        &NoBound,
                        &p,
                        &list,
                        i,
                        window,
                    )
                }
            });
            let bits = |f: &[PairForce<2>]| f.iter().flat_map(|f| f.0.iter().map(|v| v.to_bits())).collect::<Vec<_>>();
            assert_eq!(bits(&lanes), bits(&one_by_one), "{boundary:?}");
            // the pass after a rebuild, which gathers each pair's share of the
            // critical step's bound beside its force
            let inertia = [KindInertia { mass: 1e-13, drag: 0.0, medium_drag: 2e-13 }];
            let scene =
                SceneExtent { max_radius: &[], inertia: &inertia, walls: &[], overlap_cap: 0.5, overlap_margin: 0.0 };
            let terms = BoundTerms::new(Dynamics::Inertial, &scene, 0.0);
            assert!(PairShares::<PaperLaw, 2>::at_force(&terms));
            let mut bounded_lanes = vec![Bounded::<PairForce<2>, Contacts>::default(); n];
            for_each_pair(&list, &mut bounded_lanes, |rows, window| {
                for i in rows {
                    forward_pass_in_lanes::<PaperLaw, 2, _, true, true>(&law, c, &terms, &p, &list, i, window)
                }
            });
            let mut bounded_one_by_one = vec![Bounded::<PairForce<2>, Contacts>::default(); n];
            for_each_pair(&list, &mut bounded_one_by_one, |rows, window| {
                for i in rows {
                    forward_pass::<PaperLaw, 2, _, false, false, true, true>(
                        &law,
                        &Lookup(&table),
                        &terms,
                        &p,
                        &list,
                        i,
                        window,
                    )
                }
            });
            // Debug prints each value to the bit (the shortest form that reads back)
            assert_eq!(format!("{bounded_lanes:?}"), format!("{bounded_one_by_one:?}"), "{boundary:?}");
            assert_eq!(bits(&bounded_lanes.iter().map(|b| b.sums).collect::<Vec<_>>()), bits(&lanes));
            let in_contact = bounded_lanes.iter().filter(|b| b.contacts != Contacts::default()).count();
            assert!(in_contact > n / 2, "shares gathered: {in_contact} of {n}");
            // what the comparison covers
            let rests: std::collections::BTreeSet<usize> = (0..n).map(|i| list.forward(i).len() % LANES).collect();
            assert_eq!(rests.len(), LANES, "rows of every length modulo the lanes: {rests:?}");
            let gaps: Vec<Real> = (0..n)
                .flat_map(|i| list.forward(i).iter().map(move |&j| (i, j as usize)))
                .map(|(i, j)| boundary.separation(x[j] - x[i]).norm() - 2.0 * radius)
                .collect();
            assert!(gaps.iter().any(|&g| g == -2.0 * radius), "the coincident pair is listed");
            assert!(gaps.iter().any(|&g| g < 0.0 && g > -2.0 * radius), "pairs in overlap");
            assert!(gaps.iter().any(|&g| g > 0.0 && g < table.max_range()), "pairs in the attraction");
            assert!(gaps.iter().any(|&g| g > table.max_range()), "listed pairs out of range");
            assert!(lanes[n - 1].0.norm() > 0.0 && lanes[n - 1].0 != lanes[210].0, "the daughter is pushed off");
        }
    }

    #[test]
    fn coincident_particles_get_opposite_axes() {
        let (a, r) = direction(Vector::<3>::zeros(), 1, 2);
        let (b, _) = direction(Vector::<3>::zeros(), 2, 1);
        assert_eq!(r, 0.0);
        assert_eq!(a, -b);
        assert!(a.iter().all(|v| v.is_finite()));
    }
}
