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
//! The critical step of a simulation is the smaller of the two.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tessera_core::{KindId, Real};
use tessera_spatial::{Absorb, CHUNK, VerletList, Window, for_each_pair};

use crate::{InteractionTable, PackedParticles, PairLaw, Relation, Wall, kernel::needs_image, law::equivalent_radius};

/// Whether the dynamics are second order (inertial) or first order (overdamped).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    /// `m a = F`: the Verlet schemes.
    Inertial,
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
/// (overdamped). Deterministic on any thread count.
pub fn configuration_critical_step<L: PairLaw, const D: usize>(
    law: &L,
    table: &InteractionTable<L>,
    dynamics: Dynamics,
    p: &PackedParticles<D>,
    list: &VerletList,
    scene: &SceneExtent<D>,
    t: Real,
) -> CriticalStep {
    // the coupling of every ordered pair of kinds, once (not a square root per pair)
    let kinds = scene.inertia.len();
    let couplings: Vec<Option<Real>> =
        (0..kinds * kinds).map(|k| coupling(dynamics, &scene.inertia[k / kinds], &scene.inertia[k % kinds])).collect();
    let mut rows = vec![Contacts::default(); p.len()];
    for_each_pair(list, &mut rows, |i, window| pair_contacts(law, table, &couplings, p, list, scene, i, window));
    let per_chunk: Vec<CriticalStep> = rows
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(chunk, rows)| {
            rows.iter().enumerate().fold(CriticalStep::unconstrained(), |best, (k, row)| {
                best.min(particle_critical_step(law, table, dynamics, p, scene, t, chunk * CHUNK + k, row))
            })
        })
        .collect();
    per_chunk.into_iter().fold(CriticalStep::unconstrained(), CriticalStep::min)
}

/// What the Gershgorin bounds need of one particle's contacts.
#[derive(Clone, Copy, Debug, Default)]
struct Contacts {
    /// Contacts with particles and walls.
    count: u32,
    /// Sum of the tangent stiffnesses k_IJ, N/m.
    stiffness: Real,
    /// Over mobile partners, the sum of `k_IJ * coupling`.
    coupled_stiffness: Real,
    /// Over mobile partners, the sum of `coupling`: `1 / sqrt(m_I m_J)`
    /// (inertial) or `1 / sqrt(g_I g_J)` with `g = beta + gamma` (overdamped).
    coupling: Real,
    /// The stiffest listed partner and its stiffness.
    partner: Option<(Real, u32)>,
}

impl Contacts {
    fn add(&mut self, k: Real, coupling: Option<Real>, partner: usize) {
        self.count += 1;
        self.stiffness += k;
        if let Some(c) = coupling {
            self.coupled_stiffness += k * c;
            self.coupling += c;
        }
        if self.partner.is_none_or(|(best, _)| k > best) {
            self.partner = Some((k, partner as u32));
        }
    }
}

impl Absorb for Contacts {
    fn absorb(&mut self, other: &Self) {
        self.count += other.count;
        self.stiffness += other.stiffness;
        self.coupled_stiffness += other.coupled_stiffness;
        self.coupling += other.coupling;
        if let Some((k, j)) = other.partner
            && self.partner.is_none_or(|(best, _)| k > best)
        {
            self.partner = Some((k, j));
        }
    }
}

/// The coupling of a mobile body to a mobile partner (see [`Contacts`]).
fn coupling(dynamics: Dynamics, me: &KindInertia, other: &KindInertia) -> Option<Real> {
    other.mobile().then(|| match dynamics {
        Dynamics::Inertial => 1.0 / (me.mass * other.mass).sqrt(),
        Dynamics::Overdamped => 1.0 / ((me.drag + me.medium_drag) * (other.drag + other.medium_drag)).sqrt(),
    })
}

/// Adds the tangent stiffness of each forward pair of `i` in range to the
/// contacts of whichever of its two particles is mobile.
#[allow(clippy::too_many_arguments)]
fn pair_contacts<L: PairLaw, const D: usize>(
    law: &L,
    table: &InteractionTable<L>,
    couplings: &[Option<Real>],
    p: &PackedParticles<D>,
    list: &VerletList,
    scene: &SceneExtent<D>,
    i: usize,
    window: &mut Window<Contacts>,
) {
    let ri = p.radius[i];
    let ki = p.kind[i] as usize;
    let me = scene.inertia[ki];
    let kinds = scene.inertia.len();
    let image = needs_image(p, list, i);
    for &j in list.forward(i) {
        let j = j as usize;
        let Some((c_ij, c_ji, mirrored)) = table.pair_packed(p.kind[i], p.kind[j], Relation::of(p.cell[i], p.cell[j]))
        else {
            continue;
        };
        let kj = p.kind[j] as usize;
        let other = scene.inertia[kj];
        let rj = p.radius[j];
        let d = p.position[j] - p.position[i];
        let r = if image { p.boundary.separation(d) } else { d }.norm();
        let alpha = ri + rj - r + scene.overlap_margin;
        let to_i = me.mobile() && alpha >= -law.range(c_ij);
        let to_j = other.mobile() && alpha >= -law.range(c_ji);
        if !(to_i || to_j) {
            continue;
        }
        let r_star = equivalent_radius(ri, rj);
        // equal coefficients both ways: one evaluation serves both sides
        let k_ij = if to_i || mirrored { law.max_stiffness(c_ij, alpha, r_star) } else { 0.0 };
        if to_i {
            window.at(i).add(k_ij, couplings[ki * kinds + kj], j);
        }
        if to_j {
            let k_ji = if mirrored { k_ij } else { law.max_stiffness(c_ji, alpha, r_star) };
            window.at(j).add(k_ji, couplings[kj * kinds + ki], i);
        }
    }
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
        Dynamics::Overdamped => {
            let lambda = contacts.stiffness / (drag + me.medium_drag) + contacts.coupled_stiffness;
            if lambda > 0.0 { 2.0 / lambda } else { Real::INFINITY }
        }
    };
    let partner = contacts.partner.map(|(_, j)| j as usize);
    CriticalStep { dt, source: CriticalSource::Particle { index: i, partner } }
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

    #[test]
    fn overdamped_pair_limit_is_g_over_k() {
        let body = KindInertia { mass: 1.0, drag: 0.0, medium_drag: 3.0 };
        assert_eq!(pair_critical_step(Dynamics::Overdamped, 2.0, &body, &body), 1.5);
    }
}
