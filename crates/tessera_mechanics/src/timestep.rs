//! The critical time step of the explicit schemes.
//!
//! For the paper's Verlet with lagged velocities, one degree of freedom with
//! stiffness k, mass m and damping c is stable iff `omega^2 dt^2 + 2 (c/m) dt < 4`,
//! i.e. `dt < (2/omega)(sqrt(1 + xi^2) - xi)` with `xi = c / (2 sqrt(k m))`
//! ([`lagged_damping_limit`]). Two estimates apply it:
//!
//! * per interacting *pair type* ([`pair_type_critical_step`]): every pair of kinds
//!   present in the scene (and every wall), with the reduced mass, the largest
//!   tangent stiffness up to an overlap cap, and the pair's damping;
//! * per *particle* of the current configuration ([`configuration_critical_step`]):
//!   Gershgorin bounds on the mass-normalised stiffness and drag matrices, which
//!   account for many contacts at once.
//!
//! The critical step of a simulation is the smaller of the two. With the drag
//! taken at the new velocity ([`Dynamics::InertialImplicitDrag`]) the drag
//! drops out of both: `omega^2 dt^2 < 4`.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tessera_core::{KindId, Real};
use tessera_spatial::{Absorb, CHUNK, VerletList, Window, for_each_pair};

use crate::{
    InteractionTable, PackedParticles, PairLaw, Relation, Wall,
    kernel::{Lookup, PairCoefficients, Uniform},
    law::equivalent_radius,
};

/// Whether the dynamics are second order (inertial) or first order (overdamped).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    /// `m a = F`: the Verlet schemes, drag at the velocity a step behind.
    Inertial,
    /// `m a = F` with the drag at the new velocity (the implicit-drag
    /// scheme): the drag bounds no step, so the limit is the undamped one,
    /// `omega dt < 2`.
    InertialImplicitDrag,
    /// `(gamma + beta) v = F + beta * mean neighbour velocity`: the overdamped scheme.
    Overdamped,
}

/// Mass and drag of one kind, as the estimates need them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KindInertia {
    /// Mass, kg; infinite for fixed kinds.
    pub mass: Real,
    /// Relative drag beta, kg/s.
    pub drag: Real,
    /// Absolute medium drag gamma, kg/s.
    pub medium_drag: Real,
}

impl KindInertia {
    fn mobile(&self) -> bool {
        self.mass.is_finite()
    }
}

/// Where the critical step comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum CriticalSource {
    /// Nothing constrains the step (no interaction, no drag).
    Unconstrained,
    /// A pair of kinds (or a kind against a wall) at the overlap cap.
    PairType {
        /// The particle kind.
        kind: KindId,
        /// The other kind; for a wall, the wall's kind.
        other: KindId,
        /// Whether `other` is a wall.
        wall: bool,
    },
    /// A particle of the current configuration (packed index) and its stiffest neighbour.
    Particle {
        /// Packed index of the particle.
        index: usize,
        /// Packed index of its stiffest neighbour, if any.
        partner: Option<usize>,
    },
}

/// A critical step and where it comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct CriticalStep {
    /// The critical step, s (infinite when unconstrained).
    pub dt: Real,
    /// What sets it.
    pub source: CriticalSource,
}

impl CriticalStep {
    /// No constraint.
    pub fn unconstrained() -> Self {
        Self { dt: Real::INFINITY, source: CriticalSource::Unconstrained }
    }

    /// The smaller of two steps (the first on a tie).
    pub fn min(self, other: Self) -> Self {
        if other.dt < self.dt { other } else { self }
    }
}

/// Stability limit of Verlet with lagged damping: `omega^2 dt^2 + 2 zeta dt < 4`,
/// solved as `dt = 4 / (zeta + sqrt(zeta^2 + 4 omega^2))`, which equals
/// `(2/omega)(sqrt(1 + xi^2) - xi)` with `xi = zeta / (2 omega)` and stays finite
/// for `omega = 0` (`2 / zeta`). `zeta = c/m` is the damping rate, 1/s.
///
/// ```
/// use tessera_mechanics::timestep::lagged_damping_limit;
/// assert!((lagged_damping_limit(1.0, 0.0) - 2.0).abs() < 1e-15);
/// assert!((lagged_damping_limit(1.0, 2.0) - 0.828_427_124_746_19).abs() < 1e-12); // xi = 1
/// ```
pub fn lagged_damping_limit(omega_squared: Real, zeta: Real) -> Real {
    let denominator = zeta + (zeta * zeta + 4.0 * omega_squared).sqrt();
    if denominator > 0.0 { 4.0 / denominator } else { Real::INFINITY }
}

/// The critical step of one pair of bodies with stiffness `k` and the given
/// inertia (an infinite mass is a fixed body or a wall).
pub fn pair_critical_step(dynamics: Dynamics, k: Real, i: &KindInertia, j: &KindInertia) -> Real {
    let inv = |m: Real| if m.is_finite() { 1.0 / m } else { 0.0 };
    match dynamics {
        Dynamics::Inertial => {
            let omega2 = k * (inv(i.mass) + inv(j.mass));
            let zeta = (i.drag + i.medium_drag) * inv(i.mass) + (j.drag + j.medium_drag) * inv(j.mass);
            lagged_damping_limit(omega2, zeta)
        }
        Dynamics::InertialImplicitDrag => lagged_damping_limit(k * (inv(i.mass) + inv(j.mass)), 0.0),
        Dynamics::Overdamped => {
            let inv_g = |b: &KindInertia| if b.mobile() { 1.0 / (b.drag + b.medium_drag) } else { 0.0 };
            let rate = k * (inv_g(i) + inv_g(j));
            if rate > 0.0 { 2.0 / rate } else { Real::INFINITY }
        }
    }
}

/// What the pair-type estimate needs to know about the scene.
#[derive(Clone, Copy, Debug)]
pub struct SceneExtent<'a, const D: usize> {
    /// Largest radius of the particles of each kind present; `None` for an absent kind.
    pub max_radius: &'a [Option<Real>],
    /// Mass and drag per kind.
    pub inertia: &'a [KindInertia],
    /// The scene's walls.
    pub walls: &'a [Wall<D>],
    /// The overlap cap: the largest overlap assumed, as a fraction of the smaller radius.
    pub overlap_cap: Real,
    /// For the configuration estimate: how much deeper every overlap may get
    /// before the estimate is made again, m. Zero checks the configuration
    /// as it is; the adaptive step passes the neighbour skin, the most two
    /// particles (or a particle and a wall it is listed against) can close in
    /// before the list is rebuilt.
    pub overlap_margin: Real,
}

/// The pair-type estimate: the smallest critical step over every interacting pair
/// of kinds present in the scene and every (kind, wall) pair, with the tangent
/// stiffness at the overlap cap `alpha_max = cap * min(R_I, R_J)`.
pub fn pair_type_critical_step<L: PairLaw, const D: usize>(
    law: &L,
    table: &InteractionTable<L>,
    dynamics: Dynamics,
    scene: &SceneExtent<D>,
) -> CriticalStep {
    let mut best = CriticalStep::unconstrained();
    let present: Vec<(usize, Real)> =
        scene.max_radius.iter().enumerate().filter_map(|(k, r)| r.map(|r| (k, r))).collect();
    let stiffest = |i: usize, j: usize, r_star: Real, alpha_max: Real| {
        let mut k: Real = 0.0;
        for relation in [Relation::SameCell, Relation::OtherCell] {
            for (p, q) in [(i, j), (j, i)] {
                if let Some(c) = table.get_packed(p as u16, q as u16, relation) {
                    k = k.max(law.max_stiffness(c, alpha_max, r_star));
                }
            }
        }
        k
    };
    for (n, &(i, ri)) in present.iter().enumerate() {
        for &(j, rj) in &present[n..] {
            if table.pair_range(i as u16, j as u16).is_none() {
                continue;
            }
            let (mi, mj) = (&scene.inertia[i], &scene.inertia[j]);
            if !mi.mobile() && !mj.mobile() {
                continue;
            }
            let k = stiffest(i, j, equivalent_radius(ri, rj), scene.overlap_cap * ri.min(rj));
            let dt = pair_critical_step(dynamics, k, mi, mj);
            best = best.min(CriticalStep {
                dt,
                source: CriticalSource::PairType { kind: KindId(i as u16), other: KindId(j as u16), wall: false },
            });
        }
        for wall in scene.walls {
            let Some(c) = table.get_packed(i as u16, wall.kind.0, Relation::OtherCell) else {
                continue;
            };
            let fixed = KindInertia { mass: Real::INFINITY, drag: 0.0, medium_drag: 0.0 };
            let k = law.max_stiffness(c, scene.overlap_cap * ri, ri);
            let dt = pair_critical_step(dynamics, k, &scene.inertia[i], &fixed);
            best = best.min(CriticalStep {
                dt,
                source: CriticalSource::PairType { kind: KindId(i as u16), other: wall.kind, wall: true },
            });
        }
    }
    best
}

/// The configuration estimate: for each mobile particle, Gershgorin bounds on the
/// mass-normalised stiffness (tangent stiffness at the current overlaps, each
/// deepened by `scene.overlap_margin`) and drag
/// matrices, combined through [`lagged_damping_limit`] (inertial) or `2 / lambda`
/// (overdamped), with the stiffest partner of the particle that sets the step
/// named ([`name_stiffest_partner`]). Deterministic on any thread count.
pub fn configuration_critical_step<L: PairLaw, const D: usize>(
    law: &L,
    table: &InteractionTable<L>,
    dynamics: Dynamics,
    p: &PackedParticles<D>,
    list: &VerletList,
    scene: &SceneExtent<D>,
    t: Real,
) -> CriticalStep {
    let mut critical = configuration_bound(law, table, dynamics, p, list, scene, t);
    name_stiffest_partner(&mut critical, law, table, p, list, scene);
    critical
}

/// Names the stiffest partner of the particle that sets `critical` (a
/// [`configuration_bound`]), for a message about it.
pub fn name_stiffest_partner<L: PairLaw, const D: usize>(
    critical: &mut CriticalStep,
    law: &L,
    table: &InteractionTable<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    scene: &SceneExtent<D>,
) {
    if let CriticalSource::Particle { index, partner } = &mut critical.source {
        *partner = stiffest_partner(law, table, p, list, scene, *index);
    }
}

/// [`configuration_critical_step`] without naming the partner (`partner` is
/// `None`), from a pass of its own over the pairs. The re-check at a rebuild
/// takes the same step, bit for bit, from the force pass
/// ([`crate::kernel::pair_forces_and_bound`]).
pub fn configuration_bound<L: PairLaw, const D: usize>(
    law: &L,
    table: &InteractionTable<L>,
    dynamics: Dynamics,
    p: &PackedParticles<D>,
    list: &VerletList,
    scene: &SceneExtent<D>,
    t: Real,
) -> CriticalStep {
    let terms = BoundTerms::new(dynamics, scene, t);
    let mut rows = vec![Contacts::default(); p.len()];
    match table.uniform() {
        Some(c) => for_each_pair(list, &mut rows, |range, window| {
            range.for_each(|i| pair_contacts(law, &Uniform(c), &terms, p, list, i, window))
        }),
        None => for_each_pair(list, &mut rows, |range, window| {
            range.for_each(|i| pair_contacts(law, &Lookup(table), &terms, p, list, i, window))
        }),
    }
    bound_of_contacts(law, table, dynamics, p, scene, t, &rows, |row| *row)
}

/// The bound of [`configuration_bound`] from each particle's gathered
/// contacts (`rows`, one per particle, each read by `contacts`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn bound_of_contacts<L: PairLaw, const D: usize, R: Sync>(
    law: &L,
    table: &InteractionTable<L>,
    dynamics: Dynamics,
    p: &PackedParticles<D>,
    scene: &SceneExtent<D>,
    t: Real,
    rows: &[R],
    contacts: impl Fn(&R) -> Contacts + Sync,
) -> CriticalStep {
    let per_chunk: Vec<CriticalStep> = rows
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(chunk, rows)| {
            rows.iter().enumerate().fold(CriticalStep::unconstrained(), |best, (k, row)| {
                best.min(particle_critical_step(law, table, dynamics, p, scene, t, chunk * CHUNK + k, &contacts(row)))
            })
        })
        .collect();
    per_chunk.into_iter().fold(CriticalStep::unconstrained(), CriticalStep::min)
}

/// What the Gershgorin bounds need of one particle's contacts. The stiffest
/// partner is not tracked here: which one it is, a branch per pair could not
/// predict, and only the particle that sets the step needs it
/// ([`stiffest_partner`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Contacts {
    /// Contacts with particles and walls.
    count: u32,
    /// Sum of the tangent stiffnesses k_IJ, N/m.
    stiffness: Real,
    /// Over mobile partners, the sum of `k_IJ * coupling`.
    coupled_stiffness: Real,
    /// Over mobile partners, the sum of `coupling`: `1 / sqrt(m_I m_J)`
    /// (inertial) or `1 / sqrt(g_I g_J)` with `g = beta + gamma` (overdamped).
    coupling: Real,
}

impl Contacts {
    /// Adds one contact of tangent stiffness `k`, with the partner's
    /// coupling where it is mobile (a [`Share`]).
    #[inline]
    pub(crate) fn add(&mut self, (k, coupling): Share) {
        self.count += 1;
        self.stiffness += k;
        if let Some(c) = coupling {
            self.coupled_stiffness += k * c;
            self.coupling += c;
        }
    }
}

impl Absorb for Contacts {
    fn absorb(&mut self, other: &Self) {
        self.count += other.count;
        self.stiffness += other.stiffness;
        self.coupled_stiffness += other.coupled_stiffness;
        self.coupling += other.coupling;
    }
}

/// One particle's contacts as a force pass gathers them for the bound: all
/// of [`Contacts`], or only what the bound reads of them ([`Stiffnesses`]).
pub(crate) trait ContactSums: Absorb + Clone + Copy + Default + Send + Sync + 'static {
    /// Adds one contact's [`Share`].
    fn add(&mut self, share: Share);

    /// The sums as [`Contacts`] (those not gathered zero).
    fn contacts(&self) -> Contacts;
}

impl ContactSums for Contacts {
    #[inline]
    fn add(&mut self, share: Share) {
        Contacts::add(self, share);
    }

    #[inline]
    fn contacts(&self) -> Contacts {
        *self
    }
}

/// The two stiffness sums of [`Contacts`] alone, half its bytes: all the
/// bound reads where no mobile kind has relative drag. The contact count
/// and the coupling sum enter only through the relative drag (its damping
/// rate, and whether it acts at all), which is then zero whatever they are;
/// the bound is the same to the bit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Stiffnesses {
    stiffness: Real,
    coupled_stiffness: Real,
}

impl Absorb for Stiffnesses {
    fn absorb(&mut self, other: &Self) {
        self.stiffness += other.stiffness;
        self.coupled_stiffness += other.coupled_stiffness;
    }
}

impl ContactSums for Stiffnesses {
    #[inline]
    fn add(&mut self, (k, coupling): Share) {
        self.stiffness += k;
        if let Some(c) = coupling {
            self.coupled_stiffness += k * c;
        }
    }

    #[inline]
    fn contacts(&self) -> Contacts {
        Contacts { stiffness: self.stiffness, coupled_stiffness: self.coupled_stiffness, ..Contacts::default() }
    }
}

/// What one side of a pair adds to its particle's [`Contacts`]: the tangent
/// stiffness, and the coupling to the partner where the partner is mobile.
pub(crate) type Share = (Real, Option<Real>);

/// What a pass over the pairs adds to the contacts of the configuration
/// bound: nothing ([`NoBound`], for a force pass alone) or each pair's
/// [`Share`]s ([`BoundTerms`]).
pub(crate) trait PairShares<L: PairLaw, const D: usize>: Sync {
    /// Whether a pass gathers contacts for a bound at all.
    const GATHERS: bool;

    /// The shares of the listed pair (`i`, `j`) at squared distance `r2`:
    /// to `i`'s contacts and to `j`'s (none where nothing is gathered).
    #[inline(always)]
    fn shares(
        &self,
        _law: &L,
        _pair: (&L::Coefficients, &L::Coefficients, bool),
        _p: &PackedParticles<D>,
        _i: usize,
        _j: usize,
        _r2: Real,
    ) -> [Option<Share>; 2] {
        [None, None]
    }

    /// Whether the shares are taken where the force pass evaluates each pair
    /// in range ([`Self::share`]) rather than before its range test
    /// ([`Self::shares`]): where no margin deepens the overlaps, the bound's
    /// pairs, overlaps and equivalent radii are the force's.
    #[inline(always)]
    fn at_force(&self) -> bool {
        false
    }

    /// The share to particle `me` of a pair with `other` in range, of
    /// tangent stiffness `k` (none where `me` is fixed or nothing is gathered).
    #[inline(always)]
    fn share(&self, _p: &PackedParticles<D>, _me: usize, _other: usize, _k: Real) -> Option<Share> {
        None
    }

    /// Whether the bound reads each particle's contact count and coupling
    /// sum (some mobile kind has relative drag); where it does not, a pass
    /// gathers [`Stiffnesses`] alone.
    fn reads_drag_terms(&self) -> bool {
        false
    }

    /// The bound from the gathered `rows` (each read by `contacts`); `None`
    /// where nothing was gathered.
    fn bound<R: Sync>(
        &self,
        _law: &L,
        _table: &InteractionTable<L>,
        _p: &PackedParticles<D>,
        _rows: &[R],
        _contacts: impl Fn(&R) -> Contacts + Sync,
    ) -> Option<CriticalStep> {
        None
    }
}

/// No bound: a force pass alone.
pub(crate) struct NoBound;

impl<L: PairLaw, const D: usize> PairShares<L, D> for NoBound {
    const GATHERS: bool = false;
}

/// The bound of the configuration at time `t`: the dynamics, the scene and
/// the coupling of every ordered pair of kinds (once, not a square root per
/// pair), as each pair's shares and each particle's bound need them.
pub(crate) struct BoundTerms<'a, const D: usize> {
    dynamics: Dynamics,
    scene: &'a SceneExtent<'a, D>,
    t: Real,
    couplings: Vec<Option<Real>>,
}

impl<'a, const D: usize> BoundTerms<'a, D> {
    pub(crate) fn new(dynamics: Dynamics, scene: &'a SceneExtent<'a, D>, t: Real) -> Self {
        let kinds = scene.inertia.len();
        let couplings = (0..kinds * kinds)
            .map(|k| coupling(dynamics, &scene.inertia[k / kinds], &scene.inertia[k % kinds]))
            .collect();
        Self { dynamics, scene, t, couplings }
    }

    /// The coupling of `me` to `other` (see [`Contacts`]).
    #[inline(always)]
    fn coupling(&self, p: &PackedParticles<D>, me: usize, other: usize) -> Option<Real> {
        let kinds = self.scene.inertia.len();
        self.couplings[p.kind[me] as usize * kinds + p.kind[other] as usize]
    }
}

impl<L: PairLaw, const D: usize> PairShares<L, D> for BoundTerms<'_, D> {
    const GATHERS: bool = true;

    fn bound<R: Sync>(
        &self,
        law: &L,
        table: &InteractionTable<L>,
        p: &PackedParticles<D>,
        rows: &[R],
        contacts: impl Fn(&R) -> Contacts + Sync,
    ) -> Option<CriticalStep> {
        Some(bound_of_contacts(law, table, self.dynamics, p, self.scene, self.t, rows, contacts))
    }

    fn reads_drag_terms(&self) -> bool {
        self.scene.inertia.iter().any(|k| k.mobile() && k.drag != 0.0)
    }

    #[inline(always)]
    fn shares(
        &self,
        law: &L,
        pair: (&L::Coefficients, &L::Coefficients, bool),
        p: &PackedParticles<D>,
        i: usize,
        j: usize,
        r2: Real,
    ) -> [Option<Share>; 2] {
        let (k_ij, k_ji) = pair_stiffness(law, pair, p, self.scene, i, j, r2);
        [k_ij.map(|k| (k, self.coupling(p, i, j))), k_ji.map(|k| (k, self.coupling(p, j, i)))]
    }

    #[inline(always)]
    fn at_force(&self) -> bool {
        self.scene.overlap_margin == 0.0
    }

    #[inline(always)]
    fn share(&self, p: &PackedParticles<D>, me: usize, other: usize, k: Real) -> Option<Share> {
        self.scene.inertia[p.kind[me] as usize].mobile().then(|| (k, self.coupling(p, me, other)))
    }
}

/// The coupling of a mobile body to a mobile partner (see [`Contacts`]).
fn coupling(dynamics: Dynamics, me: &KindInertia, other: &KindInertia) -> Option<Real> {
    other.mobile().then(|| match dynamics {
        Dynamics::Inertial | Dynamics::InertialImplicitDrag => 1.0 / (me.mass * other.mass).sqrt(),
        Dynamics::Overdamped => 1.0 / ((me.drag + me.medium_drag) * (other.drag + other.medium_drag)).sqrt(),
    })
}

/// Adds the tangent stiffness of each forward pair of `i` in range to the
/// contacts of whichever of its two particles is mobile.
fn pair_contacts<L: PairLaw, const D: usize>(
    law: &L,
    coefficients: &impl PairCoefficients<L::Coefficients>,
    terms: &BoundTerms<D>,
    p: &PackedParticles<D>,
    list: &VerletList,
    i: usize,
    window: &mut Window<Contacts>,
) {
    let (ki, ci) = (p.kind[i], p.cell[i]);
    let image = list.crosses_face(i);
    let mut mine = Contacts::default();
    for &j in list.forward(i) {
        let j = j as usize;
        let Some(pair) = coefficients.pair(p.kind, p.cell, ki, ci, j) else {
            continue;
        };
        let d = p.position[j] - p.position[i];
        let r2 = if image { p.boundary.separation(d) } else { d }.norm_squared();
        let [to_i, to_j] = terms.shares(law, pair, p, i, j, r2);
        if let Some(share) = to_i {
            mine.add(share);
        }
        if let Some(share) = to_j {
            window.at(j).add(share);
        }
    }
    window.at(i).absorb(&mine);
}

/// The tangent stiffness a listed pair at squared distance `r2` gives `i`
/// and `j`: for each side that is mobile and within its range, with every
/// overlap deepened by the scene's margin. The range is tested on `r2`, so a
/// pair out of range costs no square root.
#[inline(always)]
fn pair_stiffness<L: PairLaw, const D: usize>(
    law: &L,
    (c_ij, c_ji, mirrored): (&L::Coefficients, &L::Coefficients, bool),
    p: &PackedParticles<D>,
    scene: &SceneExtent<D>,
    i: usize,
    j: usize,
    r2: Real,
) -> (Option<Real>, Option<Real>) {
    let (ri, rj) = (p.radius[i], p.radius[j]);
    // alpha >= -range, as r <= contact + margin + range
    let near = ri + rj + scene.overlap_margin;
    let within = |range: Real| near + range >= 0.0 && r2 <= (near + range) * (near + range);
    let range_ij = law.range(c_ij);
    let to_i = scene.inertia[p.kind[i] as usize].mobile() && within(range_ij);
    let to_j = scene.inertia[p.kind[j] as usize].mobile() && within(if mirrored { range_ij } else { law.range(c_ji) });
    if !(to_i || to_j) {
        return (None, None);
    }
    let alpha = near - r2.sqrt();
    let r_star = equivalent_radius(ri, rj);
    // equal coefficients both ways: one evaluation serves both sides
    let k_ij = (to_i || mirrored).then(|| law.max_stiffness(c_ij, alpha, r_star));
    let k_ji = if mirrored { k_ij } else { to_j.then(|| law.max_stiffness(c_ji, alpha, r_star)) };
    (k_ij.filter(|_| to_i), k_ji.filter(|_| to_j))
}

/// The listed neighbour of `i` that gives it the largest tangent stiffness
/// (the first of equals, by ascending index), for the message of the
/// particle that sets the step. Its partners are its own forward ones and
/// the particles within the forward span before it that list it.
fn stiffest_partner<L: PairLaw, const D: usize>(
    law: &L,
    table: &InteractionTable<L>,
    p: &PackedParticles<D>,
    list: &VerletList,
    scene: &SceneExtent<D>,
    i: usize,
) -> Option<usize> {
    let n = list.len();
    let owners = (1..list.forward_span().min(n)).map(|gap| (i + n - gap) % n);
    let backward = owners.filter(|&j| list.forward(j).contains(&(i as u32)));
    let forward = list.forward(i).iter().map(|&j| j as usize);
    let lookup = Lookup(table);
    let mut best: Option<(Real, usize)> = None;
    for j in forward.chain(backward) {
        let Some(pair) = lookup.pair(p.kind, p.cell, p.kind[i], p.cell[i], j) else {
            continue;
        };
        let r2 = p.boundary.separation(p.position[j] - p.position[i]).norm_squared();
        if let (Some(k), _) = pair_stiffness(law, pair, p, scene, i, j, r2)
            && best.is_none_or(|(most, first)| k > most || (k == most && j < first))
        {
            best = Some((k, j));
        }
    }
    best.map(|(_, j)| j)
}

/// The bound of one particle from its particle contacts and its walls.
#[allow(clippy::too_many_arguments)]
fn particle_critical_step<L: PairLaw, const D: usize>(
    law: &L,
    table: &InteractionTable<L>,
    dynamics: Dynamics,
    p: &PackedParticles<D>,
    scene: &SceneExtent<D>,
    t: Real,
    i: usize,
    row: &Contacts,
) -> CriticalStep {
    let me = scene.inertia[p.kind[i] as usize];
    if !me.mobile() {
        return CriticalStep::unconstrained();
    }
    let mut contacts = *row;
    let ri = p.radius[i];
    for wall in scene.walls {
        let Some(c) = table.get_packed(p.kind[i], wall.kind.0, Relation::OtherCell) else {
            continue;
        };
        let alpha = ri - wall.signed_distance(&p.position[i], t) + scene.overlap_margin;
        if alpha < -law.range(c) {
            continue;
        }
        contacts.count += 1;
        contacts.stiffness += law.max_stiffness(c, alpha, ri);
    }
    let drag = if contacts.count == 0 { 0.0 } else { me.drag };
    let dt = match dynamics {
        Dynamics::Inertial => {
            let lambda = contacts.stiffness / me.mass + contacts.coupled_stiffness;
            let zeta = (drag + me.medium_drag) / me.mass + drag / contacts.count.max(1) as Real * contacts.coupling;
            lagged_damping_limit(lambda, zeta)
        }
        Dynamics::InertialImplicitDrag => {
            lagged_damping_limit(contacts.stiffness / me.mass + contacts.coupled_stiffness, 0.0)
        }
        Dynamics::Overdamped => {
            let lambda = contacts.stiffness / (drag + me.medium_drag) + contacts.coupled_stiffness;
            if lambda > 0.0 { 2.0 / lambda } else { Real::INFINITY }
        }
    };
    CriticalStep { dt, source: CriticalSource::Particle { index: i, partner: None } }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagged_limit_matches_the_bisection_table() {
        // notes/science.md section 3.3: xi = 0, 0.1, 1, 10 with m = k = 1 (zeta = 2 xi)
        for (xi, expected) in
            [(0.0, 2.0), (0.1, 1.809_975_124_224_178), (1.0, 0.828_427_124_746_190), (10.0, 0.099_751_242_241_779)]
        {
            let dt = lagged_damping_limit(1.0, 2.0 * xi);
            assert!((dt - expected).abs() <= 1e-12 * expected, "xi {xi}: {dt}");
        }
    }

    /// Five C particles in a row, without attraction (only contacts are
    /// stiff), the pair (1, 2) pressed deepest: the stiffest partner of 2 is
    /// 1, which lists the pair (a backward pair for 2), and the particle that
    /// sets the step names its own stiffest partner.
    #[test]
    fn the_particle_that_sets_the_step_names_its_stiffest_partner() {
        use crate::{InteractionSpec, PaperLaw};
        use tessera_core::{Boundary, CellId, KindRegistry, Vector};
        let paper = KindRegistry::paper();
        let mut kinds = KindRegistry::empty();
        let mut c = paper.get(paper.id("C").unwrap()).clone();
        (c.attraction_force, c.influence_radius, c.attraction_stiffness) = (0.0, 0.0, 0.0);
        let (radius, mass) = (c.radius, c.mass);
        kinds.register(c).unwrap();
        let law = PaperLaw::default();
        let table = InteractionTable::build(&law, &kinds, &InteractionSpec::all_pairs(&["C"])).unwrap();
        // gaps between centres: 1.9 R, 1.5 R (the deepest), 1.95 R, 1.9 R
        let at = [0.0, 1.9, 3.4, 5.35, 7.25];
        let x: Vec<Vector<2>> = at.iter().map(|&a| Vector::<2>::new(a * radius, 0.0)).collect();
        let reach = 2.0 * radius + table.max_range();
        let list = VerletList::build(&x, reach, 0.0, |_, _| Some(reach));
        let n = x.len();
        let v = vec![Vector::<2>::zeros(); n];
        let (r, kind) = (vec![radius; n], vec![0u16; n]);
        let cell = vec![CellId::NONE_PACKED; n];
        let id: Vec<u64> = (0..n as u64).collect();
        let p = PackedParticles {
            position: &x,
            velocity: &v,
            radius: &r,
            kind: &kind,
            cell: &cell,
            id: &id,
            boundary: Boundary::Open,
        };
        assert!(list.forward(1).contains(&2) && !list.forward(2).contains(&1), "particle 1 owns the deepest pair");
        let scene = SceneExtent {
            max_radius: &[],
            inertia: &[KindInertia { mass, drag: 0.0, medium_drag: 0.0 }],
            walls: &[],
            overlap_cap: 0.5,
            overlap_margin: 0.0,
        };
        let step = configuration_critical_step(&law, &table, Dynamics::Inertial, &p, &list, &scene, 0.0);
        assert_eq!(stiffest_partner(&law, &table, &p, &list, &scene, 2), Some(1), "a backward pair");
        assert_eq!(stiffest_partner(&law, &table, &p, &list, &scene, 1), Some(2), "a forward pair");
        assert_eq!(stiffest_partner(&law, &table, &p, &list, &scene, 4), Some(3));
        // 1 and 2 share the deepest contact; 1's other contact is the deeper
        assert_eq!(step.source, CriticalSource::Particle { index: 1, partner: Some(2) });
    }

    #[test]
    fn overdamped_pair_limit_is_g_over_k() {
        let body = KindInertia { mass: 1.0, drag: 0.0, medium_drag: 3.0 };
        assert_eq!(pair_critical_step(Dynamics::Overdamped, 2.0, &body, &body), 1.5);
    }

    /// With the drag at the new velocity the limit is the undamped `2 / omega`
    /// at any drag; lagged, a drag far above critical bounds it near `2 m / c`.
    #[test]
    fn implicit_drag_pair_limit_ignores_the_drag() {
        let body = KindInertia { mass: 1.0, drag: 100.0, medium_drag: 0.0 };
        // omega^2 = k (1/m + 1/m) = 4
        assert_eq!(pair_critical_step(Dynamics::InertialImplicitDrag, 2.0, &body, &body), 1.0);
        let lagged = pair_critical_step(Dynamics::Inertial, 2.0, &body, &body);
        assert!((lagged - 0.01).abs() < 1e-5, "{lagged}");
    }
}
