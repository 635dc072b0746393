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
//! box only the rows near a face take periodic images.

use std::ops::Range;

use tessera_core::{Boundary, Real, Vector, boundary::near_image};
use tessera_spatial::{Absorb, VerletList, Window, for_each_pair};

use crate::{
    InteractionTable, PairLaw, Relation,
    law::equivalent_radius,
    timestep::{BoundTerms, Contacts, CriticalStep, Dynamics, NoBound, PairShares, SceneExtent},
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

/// A particle's sums `S` of a force pass that also gathers its contacts for
/// the configuration bound of the critical step (the pass after a rebuild,
/// [`pair_forces_and_bound`]).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Bounded<S> {
    sums: S,
    contacts: Contacts,
}

impl<S: Absorb> Absorb for Bounded<S> {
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
pub(crate) trait Stored<const D: usize>: Gather<D> {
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

    /// The contacts of the configuration bound, where they are gathered.
    #[inline]
    fn contacts_mut(&mut self) -> Option<&mut Contacts> {
        None
    }
}

impl<const D: usize, S: Gather<D>> Gather<D> for Bounded<S> {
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
    fn contacts_mut(&mut self) -> Option<&mut Contacts> {
        Some(&mut self.contacts)
    }
}

impl<const D: usize> Gather<D> for PairForce<D> {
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
    pass(model, p, list, out, &NoBound);
}

/// [`pair_forces`], and from the same pass the configuration bound of the
/// critical step ([`crate::timestep::configuration_bound`], to the bit):
/// each pair's tangent stiffness is taken where its separation already is,
/// so the re-check after a rebuild costs no pass of its own.
#[allow(clippy::too_many_arguments)]
pub fn pair_forces_and_bound<L: PairLaw, const D: usize>(
    model: &ForceModel<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    out: &mut PairSums<D>,
    dynamics: Dynamics,
    scene: &SceneExtent<D>,
    t: Real,
) -> CriticalStep {
    pass(model, p, list, out, &BoundTerms::new(dynamics, scene, t)).unwrap_or_else(CriticalStep::unconstrained)
}

/// The force pass with the bound's shares `bound` gathers: one monomorphised
/// loop per combination, so a scene pays only for what it uses.
fn pass<L: PairLaw, const D: usize, B: PairShares<L, D>>(
    model: &ForceModel<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    out: &mut PairSums<D>,
    bound: &B,
) -> Option<CriticalStep> {
    let (law, table) = (model.law, model.table);
    if !(model.drag || model.contact) {
        gather_into::<L, D, PairForce<D>, false, false, B>(law, table, p, list, out, bound)
    } else if !model.drag {
        // contact magnitudes alone
        gather_into::<L, D, PairSum<D>, false, true, B>(law, table, p, list, out, bound)
    } else if model.contact {
        gather_into::<L, D, PairSum<D>, true, true, B>(law, table, p, list, out, bound)
    } else {
        gather_into::<L, D, PairSum<D>, true, false, B>(law, table, p, list, out, bound)
    }
}

/// One pass into sums of kind `S`, kept in `out`, and around each the
/// contacts of the bound where `bound` gathers them (then the bound).
fn gather_into<L: PairLaw, const D: usize, S: Stored<D>, const DRAG: bool, const CONTACT: bool, B: PairShares<L, D>>(
    law: &L,
    table: &InteractionTable<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    out: &mut PairSums<D>,
    bound: &B,
) -> Option<CriticalStep> {
    if B::GATHERS {
        // the last pass's sums go first: this pass holds its own, with the contacts
        *out = PairSums::default();
        let mut values = Vec::new();
        gather::<L, D, Bounded<S>, DRAG, CONTACT, B>(law, table, p, list, sized(&mut values, p.len()), bound);
        let step = bound.bound(law, table, p, &values, |v| &v.contacts);
        // the sums are collected in place, and the contacts' share of the buffer is given back
        let mut sums: Vec<S> = values.into_iter().map(|v| v.sums).collect();
        sums.shrink_to_fit();
        *out = S::put(sums);
        step
    } else {
        let mut values = S::take(std::mem::take(out));
        gather::<L, D, S, DRAG, CONTACT, B>(law, table, p, list, sized(&mut values, p.len()), bound);
        *out = S::put(values);
        None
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
            forward_passes::<L, D, S, DRAG, CONTACT>(law, &Uniform(c), bound, p, list, rows, window)
        }),
        None => for_each_pair(list, out, |rows, window| {
            forward_passes::<L, D, S, DRAG, CONTACT>(law, &Lookup(table), bound, p, list, rows, window)
        }),
    }
}

/// The forward passes of the particles `rows`, each taking periodic images
/// only where its row crossed a face of a periodic box ([`VerletList::crosses_face`]).
#[inline]
fn forward_passes<L: PairLaw, const D: usize, S: Gather<D>, const DRAG: bool, const CONTACT: bool>(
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
            forward_pass::<L, D, S, DRAG, CONTACT, true>(law, coefficients, bound, p, list, i, window)
        } else {
            forward_pass::<L, D, S, DRAG, CONTACT, false>(law, coefficients, bound, p, list, i, window)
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
}

/// Adds the forces of every forward pair of particle `i` to both particles
/// (eqs 1 and 9, equal and opposite where the two directions share their
/// coefficients), and the drag neighbourhood of eqs 8 and 11 to each side
/// whose influence range the pair is within; and where `bound` gathers
/// them, each side's share of the configuration bound.
#[inline]
fn forward_pass<L: PairLaw, const D: usize, S: Gather<D>, const DRAG: bool, const CONTACT: bool, const IMAGE: bool>(
    law: &L,
    coefficients: &impl PairCoefficients<L::Coefficients>,
    bound: &impl PairShares<L, D>,
    p: &PackedParticles<D>,
    list: &VerletList,
    i: usize,
    window: &mut Window<S>,
) {
    let xi = p.position[i];
    let ri = p.radius[i];
    let ki = p.kind[i];
    let ci = p.cell[i];
    let mut mine = S::default();
    let lengths = match p.boundary {
        Boundary::Periodic { lengths, .. } => lengths,
        Boundary::Open => Vector::<D>::zeros(),
    };
    for &j in list.forward(i) {
        let j = j as usize;
        let Some((c_ij, c_ji, mirrored)) = coefficients.pair(p.kind, p.cell, ki, ci, j) else {
            continue;
        };
        let rj = p.radius[j];
        let d = if IMAGE { near_image(p.position[j] - xi, &lengths) } else { p.position[j] - xi };
        let contact = ri + rj;
        let reach_ij = contact + law.range(c_ij);
        let reach_ji = if mirrored { reach_ij } else { contact + law.range(c_ji) };
        let r2 = d.norm_squared();
        // the bound counts a pair its margin brings in range, so before the range test
        let [bound_i, bound_j] = bound.shares(law, (c_ij, c_ji, mirrored), p, i, j, r2);
        if let (Some(share), Some(contacts)) = (bound_i, mine.contacts_mut()) {
            contacts.add(share);
        }
        if let Some(share) = bound_j
            && let Some(contacts) = window.at(j).contacts_mut()
        {
            contacts.add(share);
        }
        let (to_i, to_j) = (r2 <= reach_ij * reach_ij, r2 <= reach_ji * reach_ji);
        if !(to_i || to_j) {
            continue;
        }
        // the unit vector n_IJ of eq 3 as d * scale: one division per pair
        let (alpha, axis, scale) = if r2 > 0.0 {
            let r = r2.sqrt();
            (contact - r, d, 1.0 / r)
        } else {
            (contact, direction(d, p.id[i], p.id[j]).0, 1.0)
        };
        let force = |c: &L::Coefficients| {
            let r_star = if alpha >= 0.0 || law.radius_beyond_contact(c) { equivalent_radius(ri, rj) } else { 0.0 };
            law.force(c, alpha, r_star)
        };
        if mirrored {
            // one evaluation, equal and opposite (to_i == to_j here)
            let f = force(c_ij);
            let push = axis * (f * scale);
            mine.add_side::<DRAG, CONTACT>(push, f, alpha, &p.velocity[j]);
            window.at(j).add_side::<DRAG, CONTACT>(-push, f, alpha, &p.velocity[i]);
            continue;
        }
        if to_i {
            let f = force(c_ij);
            mine.add_side::<DRAG, CONTACT>(axis * (f * scale), f, alpha, &p.velocity[j]);
        }
        if to_j {
            let f = force(c_ji);
            window.at(j).add_side::<DRAG, CONTACT>(-(axis * (f * scale)), f, alpha, &p.velocity[i]);
        }
    }
    window.at(i).absorb(&mine);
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
                forward_pass::<PaperLaw, 2, PairSum<2>, true, true, true>(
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
    /// and for two (coefficients looked up), with and without the margin of
    /// an adaptive step, whatever the pass gathers beside the force.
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
        for (names, kind) in [(vec!["C"], vec![0u16; n]), (vec!["C", "N"], (0..n).map(|i| (i % 2) as u16).collect())] {
            let mut kinds = KindRegistry::empty();
            let mut inertia = Vec::new();
            for name in &names {
                let k = paper.get(paper.id(name).unwrap()).clone();
                inertia.push(KindInertia { mass: k.mass, drag: 0.5 * k.mass, medium_drag: 2.0 * k.mass });
                kinds.register(k).unwrap();
            }
            let table = InteractionTable::build(&law, &kinds, &InteractionSpec::all_pairs(&names)).unwrap();
            assert_eq!(table.uniform().is_some(), names.len() == 1);
            let reach = 2.0 * radius + table.max_range();
            let skin = 0.3 * radius;
            let list = VerletList::build_in(&x, reach, skin, &boundary, |_, _| Some(reach));
            let p =
                PackedParticles { position: &x, velocity: &v, radius: &r, kind: &kind, cell: &cell, id: &id, boundary };
            for (margin, drag, contact) in [(0.0, false, false), (skin, true, true), (skin, false, true)] {
                let scene = SceneExtent {
                    max_radius: &[],
                    inertia: &inertia,
                    walls: &[],
                    overlap_cap: 0.5,
                    overlap_margin: margin,
                };
                let model = ForceModel { law: &law, table: &table, beta: &[0.5, 0.5], drag, contact };
                let own = configuration_bound(&law, &table, Dynamics::Inertial, &p, &list, &scene, 0.0);
                let (mut alone, mut bounded) = (PairSums::default(), PairSums::default());
                pair_forces(&model, &p, &list, &mut alone);
                let fused = pair_forces_and_bound(&model, &p, &list, &mut bounded, Dynamics::Inertial, &scene, 0.0);
                let case = format!("kinds {names:?}, margin {margin}, drag {drag}, contact {contact}");
                assert!(own.dt.is_finite() && own.dt > 0.0, "{case}: a bound");
                assert_eq!(fused.dt.to_bits(), own.dt.to_bits(), "{case}");
                assert_eq!(fused.source, own.source, "{case}");
                assert!((0..n).all(|i| bounded.get(i) == alone.get(i)), "{case}: the same sums");
            }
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
