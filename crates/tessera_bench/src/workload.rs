//! The two peer workloads of the side-by-side benchmarks against LAMMPS
//! (`peers/README.md` of the benchmark kit), built for Tessera's engine.
//!
//! - The configuration: a jittered hexagonal lattice of `N` disks (spacing
//!   0.40, `nx * ny = N`, `ny` even, the box as square as possible) in a
//!   periodic box, with radii from 7 classes `R_k = 0.14 + 0.02 k` drawn with
//!   equal probability, masses `pi R^2` and zero velocities; every draw comes
//!   from splitmix64 seeded 20240601, in the kit's order, so the positions are
//!   the kit's to the last bit.
//! - The dynamics: velocity Verlet at dt = 0.005 with a medium drag gamma = 1
//!   (LAMMPS `fix viscous`), no relative drag; skin 0.1 (W1) or 0.3 (W2).
//! - The pair law ([`WorkloadLaw`]): Hertz `F = K_H sqrt(R_eff) delta^1.5` in
//!   overlap (K_H = 1000), and for W2 a linear attraction `K_A (r - s)` out to
//!   `s + 2` (K_A = 0.001).
//!
//! Units are the kit's dimensionless LAMMPS `lj` units, taken as SI numbers.

use serde::{Deserialize, Serialize};
use tessera::core::{KindParams, KindRegistry, ParameterError, Real, Vector};
use tessera::mechanics::{InteractionSpec, PairLaw, Pairing, law::Lanes};
use tessera::prelude::{Boundary, Integrator, ParticleSpec, SimBuilder, TimeStepPolicy};

/// Radius classes.
pub const CLASSES: usize = 7;
/// Lattice spacing.
const SPACING: Real = 0.40;
/// Largest jitter of each coordinate.
const JITTER: Real = 0.05;
/// The kit's seed.
const SEED: u64 = 20240601;
/// Hertz constant K_H.
const K_HERTZ: Real = 1000.0;
/// W2's attraction constant K_A.
const K_ATTRACTION: Real = 0.001;
/// W2's attraction range beyond contact.
const ATTRACTION_RANGE: Real = 2.0;
/// Time step.
pub const DT: Real = 0.005;
/// Medium drag gamma.
const GAMMA: Real = 1.0;

/// Radius of class `k`.
pub fn class_radius(k: usize) -> Real {
    0.14 + 0.02 * k as Real
}

/// A workload of the kit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workload {
    /// W1: Hertz contacts only (the kit's `hertz-short` and `hertz-short-table`,
    /// one law in two LAMMPS styles).
    HertzShort,
    /// W2: Hertz plus a linear attraction to 2 beyond contact (`long-attraction`).
    LongAttraction,
}

impl Workload {
    /// The workload the kit calls `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "hertz-short" | "hertz-short-table" => Some(Self::HertzShort),
            "long-attraction" => Some(Self::LongAttraction),
            _ => None,
        }
    }

    /// The names the kit uses.
    pub const NAMES: [&'static str; 3] = ["hertz-short", "hertz-short-table", "long-attraction"];

    /// The Verlet skin the kit's decks use.
    pub fn skin(self) -> Real {
        match self {
            Self::HertzShort => 0.1,
            Self::LongAttraction => 0.3,
        }
    }

    /// The gap beyond contact over which the law acts (the kit's pair cutoff is
    /// `R_i + R_j` plus this).
    pub fn range(self) -> Real {
        match self {
            Self::HertzShort => 0.0,
            Self::LongAttraction => ATTRACTION_RANGE,
        }
    }

    /// The pair law.
    pub fn law(self) -> WorkloadLaw {
        WorkloadLaw { attraction: self == Self::LongAttraction }
    }
}

/// The workloads' pair law: Hertz, and optionally the linear attraction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkloadLaw {
    /// W2's linear attraction beyond contact.
    pub attraction: bool,
}

/// Coefficients of [`WorkloadLaw`] (the same for every pair of classes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkloadCoefficients {
    /// K_H.
    pub hertz: Real,
    /// K_A (0 for W1).
    pub attraction: Real,
    /// Range beyond contact.
    pub range: Real,
}

impl PairLaw for WorkloadLaw {
    type Coefficients = WorkloadCoefficients;
    type Override = ();

    fn name(&self) -> &'static str {
        if self.attraction { "peer_long_attraction" } else { "peer_hertz_short" }
    }

    fn parameters(&self) -> serde_json::Value {
        serde_json::json!({"k_hertz": K_HERTZ, "k_attraction": if self.attraction { K_ATTRACTION } else { 0.0 }})
    }

    fn mix(&self, _: &KindParams, _: &KindParams, _: Pairing) -> Result<WorkloadCoefficients, ParameterError> {
        Ok(if self.attraction {
            WorkloadCoefficients { hertz: K_HERTZ, attraction: K_ATTRACTION, range: ATTRACTION_RANGE }
        } else {
            WorkloadCoefficients { hertz: K_HERTZ, attraction: 0.0, range: 0.0 }
        })
    }

    fn apply_override(&self, _: &mut WorkloadCoefficients, _: &(), _: &str) -> Result<(), ParameterError> {
        Ok(())
    }

    #[inline]
    fn range(&self, c: &WorkloadCoefficients) -> Real {
        c.range
    }

    #[inline]
    fn radius_beyond_contact(&self, _: &WorkloadCoefficients) -> bool {
        false
    }

    /// Positive is attraction: `-K_H sqrt(R_eff) alpha^1.5` in overlap,
    /// `-K_A alpha` (that is `K_A (r - s)`) within the range beyond contact.
    #[inline]
    fn force(&self, c: &WorkloadCoefficients, alpha: Real, r_star: Real) -> Real {
        if alpha >= 0.0 {
            -c.hertz * (r_star * alpha).sqrt() * alpha
        } else if alpha >= -c.range {
            -c.attraction * alpha
        } else {
            0.0
        }
    }

    /// Both regimes for every lane, then the one each lane is in: no branch.
    #[inline]
    fn forces(&self, c: &WorkloadCoefficients, alpha: Lanes, r_star: Lanes) -> Lanes {
        let hertz = Lanes::splat(-c.hertz) * (r_star * alpha).sqrt() * alpha;
        let attraction = Lanes::splat(-c.attraction) * alpha;
        let beyond = Lanes::splat(-c.range);
        alpha.simd_ge(Lanes::ZERO).select(hertz, alpha.simd_ge(beyond).select(attraction, Lanes::ZERO))
    }

    #[inline]
    fn stiffness(&self, c: &WorkloadCoefficients, alpha: Real, r_star: Real) -> Real {
        if alpha >= 0.0 {
            1.5 * c.hertz * (r_star * alpha).sqrt()
        } else if alpha >= -c.range {
            c.attraction
        } else {
            0.0
        }
    }

    fn max_stiffness(&self, c: &WorkloadCoefficients, alpha_max: Real, r_star: Real) -> Real {
        self.stiffness(c, alpha_max.max(0.0), r_star).max(c.attraction)
    }

    /// The Hertz stiffness at the overlap (or at contact), at least the
    /// attraction's, for every lane: no branch.
    #[inline]
    fn max_stiffnesses(&self, c: &WorkloadCoefficients, alpha_max: Lanes, r_star: Lanes) -> Lanes {
        let hertz = Lanes::splat(1.5 * c.hertz) * (r_star * alpha_max.max(Lanes::ZERO)).sqrt();
        hertz.max(Lanes::splat(c.attraction))
    }

    /// In overlap, one root `sqrt(R_eff alpha)` serves the force and the stiffness.
    #[inline]
    fn force_and_max_stiffness(&self, c: &WorkloadCoefficients, alpha: Real, r_star: Real) -> (Real, Real) {
        if alpha >= 0.0 {
            let root = (r_star * alpha).sqrt();
            (-c.hertz * root * alpha, (1.5 * c.hertz * root).max(c.attraction))
        } else {
            (self.force(c, alpha, r_star), self.max_stiffness(c, alpha, r_star))
        }
    }

    fn potential(&self, c: &WorkloadCoefficients, alpha: Real, r_star: Real) -> Real {
        if alpha >= 0.0 {
            0.4 * c.hertz * r_star.sqrt() * alpha.powf(2.5)
        } else {
            let a = alpha.max(-c.range);
            0.5 * c.attraction * a * a
        }
    }
}

/// The kit's splitmix64.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A double in [0, 1) from the top 53 bits.
    fn uniform(&mut self) -> Real {
        (self.next_u64() >> 11) as Real * (1.0 / 9_007_199_254_740_992.0)
    }
}

/// The initial configuration: the periodic box's lengths and each particle's
/// radius class and position, in the kit's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice {
    /// Box lengths.
    pub lengths: [Real; 2],
    /// (radius class, position) per particle.
    pub particles: Vec<(usize, [Real; 2])>,
}

/// `nx * ny = n` with `ny` even and the box as square as possible (ties: the
/// smallest `ny`); None for odd `n`.
pub fn lattice_dims(n: usize) -> Option<(usize, usize)> {
    let row = SPACING * 3f64.sqrt() / 2.0;
    let mut best: Option<(Real, usize, usize)> = None;
    for ny in (2..=n).step_by(2) {
        if !n.is_multiple_of(ny) {
            continue;
        }
        let nx = n / ny;
        let score = ((nx as Real * SPACING) / (ny as Real * row)).ln().abs();
        if best.is_none_or(|(b, ..)| score < b) {
            best = Some((score, nx, ny));
        }
    }
    best.map(|(_, nx, ny)| (nx, ny))
}

/// The kit's configuration of `n` particles (None for odd `n`).
///
/// ```
/// let l = tessera_bench::workload::lattice(10_000).unwrap();
/// assert_eq!(l.particles.len(), 10_000);
/// assert!((l.lengths[0] - 40.0).abs() < 1e-12 && (l.lengths[1] - 34.641016).abs() < 1e-6);
/// ```
pub fn lattice(n: usize) -> Option<Lattice> {
    let (nx, ny) = lattice_dims(n)?;
    let row = SPACING * 3f64.sqrt() / 2.0;
    let mut rng = SplitMix64(SEED);
    let mut particles = Vec::with_capacity(n);
    for j in 0..ny {
        for i in 0..nx {
            let k = ((rng.uniform() * CLASSES as Real) as usize).min(CLASSES - 1);
            let jx = (2.0 * rng.uniform() - 1.0) * JITTER;
            let jy = (2.0 * rng.uniform() - 1.0) * JITTER;
            let x = (i as Real + 0.5 * (j % 2) as Real + 0.25) * SPACING + jx;
            let y = (j as Real + 0.5) * row + jy;
            particles.push((k, [x, y]));
        }
    }
    Some(Lattice { lengths: [nx as Real * SPACING, ny as Real * row], particles })
}

/// The radius classes as kinds `R0`..`R6`: mass `pi R^2`, medium drag 1, no
/// relative drag and no attraction of the paper's law.
pub fn kinds() -> KindRegistry {
    let mut kinds = KindRegistry::empty();
    let base = KindRegistry::paper();
    let template = base.get(base.id("C").expect("the paper's kinds have C")).clone();
    for k in 0..CLASSES {
        let r = class_radius(k);
        let params = KindParams {
            name: format!("R{k}"),
            radius: r,
            mass: std::f64::consts::PI * r * r,
            medium_drag: GAMMA,
            drag: 0.0,
            attraction_force: 0.0,
            attraction_stiffness: 0.0,
            influence_radius: 0.0,
            ..template.clone()
        };
        kinds.register(params).expect("seven distinct, valid kinds");
    }
    kinds
}

/// A builder for `workload` over `lattice`, on `threads` threads (0: all cores).
pub fn builder(workload: Workload, lattice: &Lattice, threads: usize) -> SimBuilder<2, WorkloadLaw> {
    let names: Vec<String> = (0..CLASSES).map(|k| format!("R{k}")).collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut builder = SimBuilder::with_law(workload.law(), InteractionSpec::<()>::all_pairs(&refs))
        .kinds(kinds())
        .integrator(Integrator::VelocityVerlet)
        .time_step(TimeStepPolicy::fixed(DT))
        .skin(workload.skin())
        .threads(threads)
        .boundary(Boundary::Periodic {
            origin: Vector::<2>::zeros(),
            lengths: Vector::<2>::new(lattice.lengths[0], lattice.lengths[1]),
        });
    for &(k, [x, y]) in &lattice.particles {
        builder.add_particle(ParticleSpec::new(tessera::core::KindId(k as u16), Vector::<2>::new(x, y)));
    }
    builder
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_dims_are_the_kits() {
        assert_eq!(lattice_dims(10_000), Some((100, 100)));
        assert_eq!(lattice_dims(100_000), Some((250, 400)));
        assert_eq!(lattice_dims(1_000_000), Some((1000, 1000)));
        assert_eq!(lattice_dims(7), None);
    }

    #[test]
    fn splitmix_is_the_reference_sequence() {
        // splitmix64 seeded 0: the published first output
        assert_eq!(SplitMix64(0).next_u64(), 0xe220_a839_7b1d_cdaf);
    }

    #[test]
    fn the_force_is_hertz_in_overlap_and_linear_beyond() {
        let law = Workload::LongAttraction.law();
        let c = law
            .mix(
                &kinds().get(tessera::core::KindId(0)).clone(),
                &kinds().get(tessera::core::KindId(0)).clone(),
                Pairing::new(true, tessera::mechanics::Relation::SameCell),
            )
            .unwrap();
        // delta = 0.01, R_eff = 0.07: 1000 sqrt(0.07) 0.01^1.5 repulsive
        assert!((law.force(&c, 0.01, 0.07) + 1000.0 * 0.07f64.sqrt() * 0.001).abs() < 1e-12);
        // gap 1: attraction K_A * 1
        assert!((law.force(&c, -1.0, 0.07) - 0.001).abs() < 1e-15);
        assert_eq!(law.force(&c, -2.01, 0.07), 0.0);
    }

    #[test]
    fn the_forces_and_stiffnesses_in_lanes_are_the_scalar_ones_to_the_bit() {
        // the force pass in lanes relies on it (kernel::forward_pass_in_lanes),
        // and the pass after a rebuild on the stiffnesses;
        // the edges of each regime, both sides, and a lane beyond the range
        // whose radius is zero, as the pass leaves it out of contact
        for workload in [Workload::HertzShort, Workload::LongAttraction] {
            let law = workload.law();
            let r0 = kinds().get(tessera::core::KindId(0)).clone();
            let c = law.mix(&r0, &r0, Pairing::new(true, tessera::mechanics::Relation::SameCell)).unwrap();
            let edge = -c.range;
            let alphas = [-2.5, edge.next_down(), edge, edge.next_up(), -1.0, -1e-9, -0.0, 0.0, 1e-12, 0.013, 0.3];
            for chunk in alphas.chunks(2) {
                for r_star in [0.0, 0.07, 0.13] {
                    let alpha: [Real; 4] =
                        std::array::from_fn(|l| chunk[l % chunk.len()] * if l < 2 { 1.0 } else { 0.5 });
                    let forces = law.forces(&c, Lanes::from_array(alpha), Lanes::splat(r_star)).to_array();
                    let stiffnesses =
                        law.max_stiffnesses(&c, Lanes::from_array(alpha), Lanes::splat(r_star)).to_array();
                    for (l, a) in alpha.into_iter().enumerate() {
                        let scalar = law.force(&c, a, r_star);
                        assert_eq!(forces[l].to_bits(), scalar.to_bits(), "{workload:?} at alpha {a}, r_star {r_star}");
                        let scalar = law.max_stiffness(&c, a, r_star);
                        assert_eq!(
                            stiffnesses[l].to_bits(),
                            scalar.to_bits(),
                            "{workload:?} stiffness at {a}, {r_star}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_fused_force_and_stiffness_are_each_to_the_bit() {
        // the re-check's bound relies on it (kernel::pair_forces_and_bound)
        for workload in [Workload::HertzShort, Workload::LongAttraction] {
            let law = workload.law();
            let r0 = kinds().get(tessera::core::KindId(0)).clone();
            let c = law.mix(&r0, &r0, Pairing::new(true, tessera::mechanics::Relation::SameCell)).unwrap();
            for alpha in [-2.5, -1.0, -1e-9, 0.0, 1e-12, 1e-3, 0.013, 0.05, 0.3] {
                for r_star in [0.07, 0.1, 0.13] {
                    let (f, k) = law.force_and_max_stiffness(&c, alpha, r_star);
                    assert_eq!(f.to_bits(), law.force(&c, alpha, r_star).to_bits(), "{workload:?} force at {alpha}");
                    let k_alone = law.max_stiffness(&c, alpha, r_star);
                    assert_eq!(k.to_bits(), k_alone.to_bits(), "{workload:?} stiffness at {alpha}");
                }
            }
        }
    }
}
