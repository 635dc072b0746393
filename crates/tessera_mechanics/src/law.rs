//! Pair laws: the scalar force between two particles along their line of centres.
//!
//! A law maps the overlap `alpha = R_I + R_J - |x_I - x_J|` (eq 2) and the
//! equivalent radius `R_IJ` (eq 5) to the force on I along `n_IJ` (eq 3), positive
//! for attraction. The paper's law is [`PaperLaw`]; a user adds a law by
//! implementing [`PairLaw`], and the force kernel compiles one loop per law.

use std::fmt;

/// Four `f64` lanes side by side (`wide::f64x4`): what
/// [`PairLaw::forces`] takes and gives.
///
/// ```
/// use tessera_mechanics::law::Lanes;
/// let alpha = Lanes::new([0.5, -1.0, 2.0, 0.0]);
/// assert_eq!((alpha * Lanes::splat(2.0)).to_array(), [1.0, -2.0, 4.0, 0.0]);
/// ```
pub use wide::f64x4 as Lanes;

use serde::{Deserialize, Serialize, de::DeserializeOwned};
use tessera_core::{KindParams, ParameterError, Real};

/// A central pair law, evaluated per ordered pair (I, J) with coefficients
/// precomputed per pair of kinds.
pub trait PairLaw: Clone + fmt::Debug + Send + Sync + 'static {
    /// Precomputed coefficients for the force on a particle of one kind from another.
    type Coefficients: Copy + fmt::Debug + PartialEq + Send + Sync + 'static;
    /// Per-pair replacements of coefficients, as a scene writes them.
    type Override: Clone + fmt::Debug + Default + Serialize + DeserializeOwned + Send + Sync + 'static;

    /// The law's name, for provenance.
    fn name(&self) -> &'static str;

    /// The law's own parameters, for provenance.
    fn parameters(&self) -> serde_json::Value;

    /// Coefficients for the force on a particle of kind `i` from one of kind `j`
    /// (the mixing rules). `same_kind` is true when `i` and `j` are one kind.
    fn mix(&self, i: &KindParams, j: &KindParams, same_kind: bool) -> Result<Self::Coefficients, ParameterError>;

    /// Applies `o` on top of `c`; `field` is the path to report on a bad value.
    fn apply_override(&self, c: &mut Self::Coefficients, o: &Self::Override, field: &str)
    -> Result<(), ParameterError>;

    /// The gap beyond contact over which the force acts: zero for `alpha < -range`.
    fn range(&self, c: &Self::Coefficients) -> Real;

    /// Force on I along `n_IJ` (positive: attraction) at overlap `alpha`.
    fn force(&self, c: &Self::Coefficients, alpha: Real, r_star: Real) -> Real;

    /// Whether [`Self::force`] reads `r_star` for separated particles
    /// (`alpha < 0`). When it does not, the kernel skips computing the
    /// equivalent radius (a division) for every pair that is not in contact.
    fn radius_beyond_contact(&self, _c: &Self::Coefficients) -> bool {
        true
    }

    /// Tangent stiffness `|dF/dalpha|` at overlap `alpha`, N/m.
    fn stiffness(&self, c: &Self::Coefficients, alpha: Real, r_star: Real) -> Real;

    /// Largest tangent stiffness over `[-range, alpha_max]`, N/m (for the critical step).
    fn max_stiffness(&self, c: &Self::Coefficients, alpha_max: Real, r_star: Real) -> Real;

    /// [`Self::force`] and [`Self::max_stiffness`] at one `alpha` and
    /// `r_star`, each to the bit: what the force pass after a rebuild takes
    /// of a pair for the re-check of the critical step. A law whose two
    /// share a term (a square root of the overlap) overrides it to evaluate
    /// that term once.
    #[inline]
    fn force_and_max_stiffness(&self, c: &Self::Coefficients, alpha: Real, r_star: Real) -> (Real, Real) {
        (self.force(c, alpha, r_star), self.max_stiffness(c, alpha, r_star))
    }

    /// [`Self::force`] of four pairs at once, one in each of the [`Lanes`],
    /// each lane to the bit of the scalar call: what the force pass takes
    /// of a row's pairs side by side. A lane may hold an `alpha` beyond the
    /// range, or a `r_star` of zero where the law does not read it; its
    /// value is then discarded, so it may be anything, NaN included. The
    /// default calls [`Self::force`] lane by lane; a law whose regimes
    /// branch overrides it to evaluate each regime for every lane and
    /// select, so that the lanes' square roots and divisions run together.
    ///
    /// ```
    /// use tessera_mechanics::{PairLaw, PaperLaw, law::Lanes};
    /// use tessera_core::KindRegistry;
    /// let kinds = KindRegistry::paper();
    /// let c_kind = kinds.get(kinds.id("C").unwrap());
    /// let law = PaperLaw::default();
    /// let c = law.mix(c_kind, c_kind, true).unwrap();
    /// let alpha = [1e-7, -1e-7, 0.0, -1.0];
    /// let r_star = 0.5 * c_kind.radius;
    /// let four = law.forces(&c, Lanes::new(alpha), Lanes::splat(r_star)).to_array();
    /// for (lane, a) in alpha.into_iter().enumerate() {
    ///     assert_eq!(four[lane].to_bits(), law.force(&c, a, r_star).to_bits());
    /// }
    /// ```
    #[inline]
    fn forces(&self, c: &Self::Coefficients, alpha: Lanes, r_star: Lanes) -> Lanes {
        let (alpha, r_star) = (alpha.to_array(), r_star.to_array());
        Lanes::new(std::array::from_fn(|l| self.force(c, alpha[l], r_star[l])))
    }

    /// [`Self::max_stiffness`] of four pairs at once, one in each of the
    /// [`Lanes`], each lane to the bit of the scalar call: what the force
    /// pass after a rebuild takes of a row's pairs side by side for the
    /// re-check of the critical step. As in [`Self::forces`], a lane beyond
    /// the range is discarded. The default calls [`Self::max_stiffness`]
    /// lane by lane.
    ///
    /// ```
    /// use tessera_mechanics::{PairLaw, PaperLaw, law::Lanes};
    /// use tessera_core::KindRegistry;
    /// let kinds = KindRegistry::paper();
    /// let c_kind = kinds.get(kinds.id("C").unwrap());
    /// let law = PaperLaw::default();
    /// let c = law.mix(c_kind, c_kind, true).unwrap();
    /// let alpha = [1e-7, -1e-7, 0.0, 0.1 * c_kind.radius];
    /// let r_star = 0.5 * c_kind.radius;
    /// let four = law.max_stiffnesses(&c, Lanes::new(alpha), Lanes::splat(r_star)).to_array();
    /// for (lane, a) in alpha.into_iter().enumerate() {
    ///     assert_eq!(four[lane].to_bits(), law.max_stiffness(&c, a, r_star).to_bits());
    /// }
    /// ```
    #[inline]
    fn max_stiffnesses(&self, c: &Self::Coefficients, alpha: Lanes, r_star: Lanes) -> Lanes {
        let (alpha, r_star) = (alpha.to_array(), r_star.to_array());
        Lanes::new(std::array::from_fn(|l| self.max_stiffness(c, alpha[l], r_star[l])))
    }

    /// Pair potential U with `F = -dU/dalpha`, U(0) = 0 and U constant beyond the range, J.
    fn potential(&self, c: &Self::Coefficients, alpha: Real, r_star: Real) -> Real;
}

/// How the linear attraction branch `k^a_IJ R_IJ alpha` of eq 4 is read.
///
/// In SI, `k^a R alpha` is N*m, not N; the paper does not say which reading it
/// used (see `docs/units.md`). Each reading is a named option.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttractionUnits {
    /// `P = k R_IJ alpha` in SI as printed (the result, in N*m, taken as newtons).
    SiLiteral,
    /// `P = k alpha`: the equivalent radius dropped, dimensionally a spring.
    SiWithoutRadius,
    /// `P = k[N/m] * R_IJ[um] * alpha[um]`: lengths in micrometres, the result in
    /// newtons, i.e. `k R_IJ alpha / (1e-12 m)`.
    #[default]
    MicrometreLengths,
}

impl AttractionUnits {
    /// `(a, b)` such that the linear branch is `P = k alpha (a + b R_IJ)`.
    fn factors(self) -> (Real, Real) {
        match self {
            Self::SiLiteral => (0.0, 1.0),
            Self::SiWithoutRadius => (1.0, 0.0),
            Self::MicrometreLengths => (0.0, 1.0e12),
        }
    }
}

/// The paper's pair law, eqs 1-7.
///
/// ```
/// use tessera_core::{KindRegistry, MICROMETRE};
/// use tessera_mechanics::{PairLaw, PaperLaw};
/// let kinds = KindRegistry::paper();
/// let c = kinds.get(kinds.id("C").unwrap());
/// let law = PaperLaw::default();
/// let coeff = law.mix(c, c, true).unwrap();
/// // touching particles feel only F^a
/// assert_eq!(law.force(&coeff, 0.0, 0.125 * MICROMETRE), c.attraction_force);
/// // beyond the influence radius, nothing
/// assert_eq!(law.force(&coeff, -2.1 * MICROMETRE, 0.125 * MICROMETRE), 0.0);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperLaw {
    /// The reading of the linear attraction branch.
    pub attraction_units: AttractionUnits,
}

/// Coefficients of [`PaperLaw`] for the force on I from J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperCoefficients {
    /// F_I^a, N: I's constant attraction, only towards its own kind by default (eq 1).
    pub attraction_force: Real,
    /// delta_I, m: I's influence radius (eq 4).
    pub influence_radius: Real,
    /// k^a_IJ, N/m: the series spring of eq 6.
    pub attraction_stiffness: Real,
    /// k^r_IJ, Pa: (4/3) E* of eq 7.
    pub repulsion_stiffness: Real,
    /// The unit reading, as the factors `(a, b)` of `P = k alpha (a + b R_IJ)`.
    linear_factors: (Real, Real),
}

impl PaperCoefficients {
    /// Linear-branch stiffness `k (a + b R_IJ)`, N/m.
    #[inline]
    fn linear_stiffness(&self, r_star: Real) -> Real {
        self.attraction_stiffness * (self.linear_factors.0 + self.linear_factors.1 * r_star)
    }
}

/// Per-pair replacements for [`PaperLaw`] coefficients (Figs 3-4 and 9-11 set
/// cell-cell and cell-BM adhesion this way). Absent fields keep the mixed value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperOverride {
    /// Replaces F^a for both directions of the pair, N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction_force: Option<Real>,
    /// Replaces delta for both directions of the pair, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub influence_radius: Option<Real>,
    /// Replaces the pair spring k^a_IJ (after mixing), N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction_stiffness: Option<Real>,
    /// Replaces k^r_IJ (after mixing), Pa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repulsion_stiffness: Option<Real>,
    /// Reads this pair's linear attraction branch in other units than the
    /// law's (see `docs/units.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction_units: Option<AttractionUnits>,
}

/// Eq 6 (index typo fixed): the series spring `k_I k_J / (k_I + k_J)`; zero if either is zero.
#[inline]
pub fn series_spring(k_i: Real, k_j: Real) -> Real {
    if k_i == 0.0 || k_j == 0.0 { 0.0 } else { k_i * k_j / (k_i + k_j) }
}

/// Eq 7 (index typo fixed): `k^r_IJ = (4/3) [(1 - nu_I^2)/E_I + (1 - nu_J^2)/E_J]^-1`.
#[inline]
pub fn hertz_stiffness(i: &KindParams, j: &KindParams) -> Real {
    4.0 / 3.0 / (i.compliance() + j.compliance())
}

/// Eq 5: the equivalent radius `R_I R_J / (R_I + R_J)`; `R_I` against a wall (infinite `R_J`).
#[inline]
pub fn equivalent_radius(r_i: Real, r_j: Real) -> Real {
    if r_j.is_infinite() { r_i } else { r_i * r_j / (r_i + r_j) }
}

fn check_override(field: &str, name: &str, value: Real) -> Result<Real, ParameterError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::new(format!("{field}.{name}"), value, "must be finite and >= 0"))
    }
}

impl PairLaw for PaperLaw {
    type Coefficients = PaperCoefficients;
    type Override = PaperOverride;

    fn name(&self) -> &'static str {
        "gardiner2015"
    }

    fn parameters(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    fn mix(&self, i: &KindParams, j: &KindParams, same_kind: bool) -> Result<PaperCoefficients, ParameterError> {
        let kr = hertz_stiffness(i, j);
        if !kr.is_finite() {
            return Err(ParameterError::new(
                format!("interactions.{}-{}", i.name, j.name),
                "two rigid kinds",
                "a pair of two rigid kinds (infinite E) has no finite contact law",
            ));
        }
        Ok(PaperCoefficients {
            attraction_force: if same_kind { i.attraction_force } else { 0.0 },
            influence_radius: i.influence_radius,
            attraction_stiffness: series_spring(i.attraction_stiffness, j.attraction_stiffness),
            repulsion_stiffness: kr,
            linear_factors: self.attraction_units.factors(),
        })
    }

    fn apply_override(&self, c: &mut PaperCoefficients, o: &PaperOverride, field: &str) -> Result<(), ParameterError> {
        if let Some(v) = o.attraction_force {
            c.attraction_force = check_override(field, "attraction_force", v)?;
        }
        if let Some(v) = o.influence_radius {
            c.influence_radius = check_override(field, "influence_radius", v)?;
        }
        if let Some(v) = o.attraction_stiffness {
            c.attraction_stiffness = check_override(field, "attraction_stiffness", v)?;
        }
        if let Some(v) = o.repulsion_stiffness {
            c.repulsion_stiffness = check_override(field, "repulsion_stiffness", v)?;
        }
        if let Some(units) = o.attraction_units {
            c.linear_factors = units.factors();
        }
        Ok(())
    }

    #[inline]
    fn range(&self, c: &PaperCoefficients) -> Real {
        c.influence_radius
    }

    /// Only readings with the radius in the linear branch use it there.
    #[inline]
    fn radius_beyond_contact(&self, c: &PaperCoefficients) -> bool {
        c.linear_factors.1 != 0.0
    }

    /// Eqs 1 and 4: `F^a - P(alpha)`, zero (both terms) beyond the influence radius.
    #[inline]
    fn force(&self, c: &PaperCoefficients, alpha: Real, r_star: Real) -> Real {
        if alpha < -c.influence_radius {
            0.0
        } else if alpha < 0.0 {
            c.attraction_force - c.linear_stiffness(r_star) * alpha
        } else {
            c.attraction_force - c.repulsion_stiffness * r_star.sqrt() * alpha * alpha.sqrt()
        }
    }

    #[inline]
    fn stiffness(&self, c: &PaperCoefficients, alpha: Real, r_star: Real) -> Real {
        if alpha < -c.influence_radius {
            0.0
        } else if alpha < 0.0 {
            c.linear_stiffness(r_star)
        } else {
            1.5 * c.repulsion_stiffness * (r_star * alpha).sqrt()
        }
    }

    fn max_stiffness(&self, c: &PaperCoefficients, alpha_max: Real, r_star: Real) -> Real {
        let linear = if c.influence_radius > 0.0 { c.linear_stiffness(r_star) } else { 0.0 };
        linear.max(self.stiffness(c, alpha_max.max(0.0), r_star))
    }

    fn potential(&self, c: &PaperCoefficients, alpha: Real, r_star: Real) -> Real {
        let a = alpha.max(-c.influence_radius);
        if a < 0.0 {
            -c.attraction_force * a + 0.5 * c.linear_stiffness(r_star) * a * a
        } else {
            -c.attraction_force * a + 0.4 * c.repulsion_stiffness * r_star.sqrt() * a * a * a.sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_core::{KindRegistry, MICROMETRE};

    fn kind(name: &str) -> KindParams {
        let r = KindRegistry::paper();
        r.get(r.id(name).unwrap()).clone()
    }

    #[test]
    fn hertz_stiffness_matches_eq7() {
        // (4/3) / (2 * 0.75 / 1e3) = 888.9 Pa for C-C (notes, section 1.4)
        let c = kind("C");
        assert!((hertz_stiffness(&c, &c) - 4.0 / 3.0 / 1.5e-3).abs() < 1e-12);
        // M on a rigid plate: (4/3) E / (1 - nu^2)
        let (m, p) = (kind("M"), kind("P"));
        assert!((hertz_stiffness(&m, &p) - 4.0 / 3.0 * 1e7 / 0.75).abs() / 1.78e7 < 1e-12);
    }

    #[test]
    fn series_spring_is_half_for_equal_springs() {
        assert_eq!(series_spring(1e-8, 1e-8), 5e-9);
        assert_eq!(series_spring(1e-8, 0.0), 0.0);
    }

    #[test]
    fn potential_is_minus_integral_of_force() {
        let law = PaperLaw::default();
        let c = kind("C");
        let coeff = law.mix(&c, &c, true).unwrap();
        let rs = 0.125 * MICROMETRE;
        for alpha in [-1.5e-6, -1e-7, 2e-8, 1e-7] {
            let h = 1e-12;
            let numeric = -(law.potential(&coeff, alpha + h, rs) - law.potential(&coeff, alpha - h, rs)) / (2.0 * h);
            let exact = law.force(&coeff, alpha, rs);
            assert!((numeric - exact).abs() <= 1e-6 * exact.abs().max(1e-14), "alpha {alpha}: {numeric} vs {exact}");
        }
    }

    #[test]
    fn mixing_two_rigid_kinds_is_an_error() {
        let p = kind("P");
        let err = PaperLaw::default().mix(&p, &p, true).unwrap_err();
        assert_eq!(err.field, "interactions.P-P");
    }

    #[test]
    fn a_pair_may_read_its_attraction_in_other_units() {
        // M-BM of Fig 3c under the micrometre reading while the law reads SI
        // without the radius: k R* alpha / 1e-12 m = 1e-11 * 0.15e-6 * 3e-6 / 1e-12 = 4.5e-12 N
        let law = PaperLaw { attraction_units: AttractionUnits::SiWithoutRadius };
        let (m, bm) = (kind("M"), kind("BM"));
        let mut coeff = law.mix(&m, &bm, false).unwrap();
        coeff.influence_radius = 3e-6;
        coeff.attraction_stiffness = 1e-11;
        let r = 0.15e-6;
        assert!((law.force(&coeff, -3e-6, r) - 3.0e-17).abs() < 1e-30, "the law's own reading: k alpha");
        let o = PaperOverride { attraction_units: Some(AttractionUnits::MicrometreLengths), ..Default::default() };
        law.apply_override(&mut coeff, &o, "interactions.pairs[0].overrides").unwrap();
        assert!((law.force(&coeff, -3e-6, r) - 4.5e-12).abs() < 1e-24, "{}", law.force(&coeff, -3e-6, r));
    }
}
