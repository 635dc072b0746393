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
/// let alpha = Lanes::from_array([0.5, -1.0, 2.0, 0.0]);
/// assert_eq!((alpha * Lanes::splat(2.0)).to_array(), [1.0, -2.0, 4.0, 0.0]);
/// ```
pub use wide::f64x4 as Lanes;

/// A sentence for the user when this build leaves the processor's 256-bit
/// lanes unused: built without AVX2 (a crate that does not read Tessera's
/// `.cargo/config.toml`) on a processor that has it, the [`Lanes`] run as two
/// SSE2 halves. The results are the same bits either way; only speed differs.
pub fn unused_lanes_note() -> Option<&'static str> {
    unused_lanes()
}

/// The force pass's lanes as this build compiled them, as `tessera
/// --version` says it.
///
/// ```
/// assert!(tessera_mechanics::law::lanes_path().contains("lanes"));
/// ```
pub fn lanes_path() -> &'static str {
    if cfg!(target_feature = "avx2") {
        "AVX2 lanes, four pairs at a time"
    } else {
        "SSE2 lanes, four pairs as two halves"
    }
}

fn unused_lanes() -> Option<&'static str> {
    #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
    if std::arch::is_x86_feature_detected!("avx2") {
        return Some(
            "this build does not use the processor's AVX2 lanes (the force pass runs at about half its speed); \
             build with RUSTFLAGS=\"-C target-cpu=x86-64-v3\" or copy Tessera's .cargo/config.toml into your crate",
        );
    }
    None
}

use schemars::JsonSchema;
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use tessera_core::{KindParams, ParameterError, Real};

use crate::Relation;

/// What a law's mixing rules know of a pair besides the two kinds: whether
/// they are one kind, and how the two particles relate through their cells.
///
/// ```
/// use tessera_mechanics::{Relation, law::Pairing};
/// let junction = Pairing::new(true, Relation::OtherCell);
/// assert!(junction.same_kind && junction.relation == Relation::OtherCell);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pairing {
    /// The two particles are of one kind.
    pub same_kind: bool,
    /// Both belong to one cell, or not.
    pub relation: Relation,
}

impl Pairing {
    /// A pairing of two kinds in a relation.
    pub fn new(same_kind: bool, relation: Relation) -> Self {
        Self { same_kind, relation }
    }
}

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
    /// (the mixing rules), for the [`Pairing`] of the two: one kind or two,
    /// in one cell or in two.
    fn mix(&self, i: &KindParams, j: &KindParams, pairing: Pairing) -> Result<Self::Coefficients, ParameterError>;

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
    /// use tessera_mechanics::{PairLaw, PaperLaw, Relation, law::{Lanes, Pairing}};
    /// use tessera_core::KindRegistry;
    /// let kinds = KindRegistry::paper();
    /// let c_kind = kinds.get(kinds.id("C").unwrap());
    /// let law = PaperLaw::default();
    /// let c = law.mix(c_kind, c_kind, Pairing::new(true, Relation::SameCell)).unwrap();
    /// let alpha = [1e-7, -1e-7, 0.0, -1.0];
    /// let r_star = 0.5 * c_kind.radius;
    /// let four = law.forces(&c, Lanes::from_array(alpha), Lanes::splat(r_star)).to_array();
    /// for (lane, a) in alpha.into_iter().enumerate() {
    ///     assert_eq!(four[lane].to_bits(), law.force(&c, a, r_star).to_bits());
    /// }
    /// ```
    #[inline]
    fn forces(&self, c: &Self::Coefficients, alpha: Lanes, r_star: Lanes) -> Lanes {
        let (alpha, r_star) = (alpha.to_array(), r_star.to_array());
        Lanes::from_array(std::array::from_fn(|l| self.force(c, alpha[l], r_star[l])))
    }

    /// [`Self::max_stiffness`] of four pairs at once, one in each of the
    /// [`Lanes`], each lane to the bit of the scalar call: what the force
    /// pass after a rebuild takes of a row's pairs side by side for the
    /// re-check of the critical step. As in [`Self::forces`], a lane beyond
    /// the range is discarded. The default calls [`Self::max_stiffness`]
    /// lane by lane.
    ///
    /// ```
    /// use tessera_mechanics::{PairLaw, PaperLaw, Relation, law::{Lanes, Pairing}};
    /// use tessera_core::KindRegistry;
    /// let kinds = KindRegistry::paper();
    /// let c_kind = kinds.get(kinds.id("C").unwrap());
    /// let law = PaperLaw::default();
    /// let c = law.mix(c_kind, c_kind, Pairing::new(true, Relation::SameCell)).unwrap();
    /// let alpha = [1e-7, -1e-7, 0.0, 0.1 * c_kind.radius];
    /// let r_star = 0.5 * c_kind.radius;
    /// let four = law.max_stiffnesses(&c, Lanes::from_array(alpha), Lanes::splat(r_star)).to_array();
    /// for (lane, a) in alpha.into_iter().enumerate() {
    ///     assert_eq!(four[lane].to_bits(), law.max_stiffness(&c, a, r_star).to_bits());
    /// }
    /// ```
    #[inline]
    fn max_stiffnesses(&self, c: &Self::Coefficients, alpha: Lanes, r_star: Lanes) -> Lanes {
        let (alpha, r_star) = (alpha.to_array(), r_star.to_array());
        Lanes::from_array(std::array::from_fn(|l| self.max_stiffness(c, alpha[l], r_star[l])))
    }

    /// Pair potential U with `F = -dU/dalpha`, U(0) = 0 and U constant beyond the range, J.
    fn potential(&self, c: &Self::Coefficients, alpha: Real, r_star: Real) -> Real;
}

/// How the linear attraction branch `k^a_IJ R_IJ alpha` of eq 4 is read.
///
/// In SI, `k^a R alpha` is N*m, not N; the paper does not say which reading it
/// used (see `docs/units.md`). Each reading is a named option.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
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

/// Where the constant attraction F^a of eq 1 acts.
///
/// Eq 4's text switches "the elastic force and the attractive force" off
/// beyond the influence radius, so F^a acts for every `alpha >= -delta`. Over
/// the plane, that constant pull inside delta = 2 um outweighs the Hertz
/// repulsion (`docs/units.md`, "The reading `paper2015`"), and a cell built from
/// Tables 2-4 contracts. Each reading is a named option.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum AttractionRange {
    /// F^a for every pair inside the influence radius, `alpha >= -delta` (eq 4's text).
    #[default]
    Influence,
    /// F^a only for pairs in contact, `alpha >= 0`; separated pairs feel the
    /// linear branch alone.
    Contact,
}

impl AttractionRange {
    /// The factor on F^a for separated pairs (`-delta <= alpha < 0`).
    fn gap_factor(self) -> Real {
        match self {
            Self::Influence => 1.0,
            Self::Contact => 0.0,
        }
    }
}

/// Between which particles of one kind the constant attraction F^a of eq 1 acts.
///
/// Eq 1 gives F^a "between particles of the same type"; the paper also says
/// that adhesion between cells "can be easily controlled by modifying the
/// spring constant k_M^a and an influence radius delta_M", which it cannot be
/// while F_M^a holds every junction. Each reading is a named option.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum AttractionScope {
    /// F^a between particles of one kind, in one cell or in two.
    #[default]
    AnyCell,
    /// F^a between particles of one kind in one cell only; pairs across two
    /// cells (or with a particle in no cell) adhere through the linear
    /// branch alone (k^a and delta).
    SameCell,
}

/// The paper's pair law, eqs 1-7.
///
/// ```
/// use tessera_core::{KindRegistry, MICROMETRE};
/// use tessera_mechanics::{PairLaw, PaperLaw, Relation, law::Pairing};
/// let kinds = KindRegistry::paper();
/// let c = kinds.get(kinds.id("C").unwrap());
/// let law = PaperLaw::default();
/// let coeff = law.mix(c, c, Pairing::new(true, Relation::SameCell)).unwrap();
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
    /// Where F^a acts: the whole influence radius, or contact only.
    #[serde(default)]
    pub attraction_range: AttractionRange,
    /// Between which particles of one kind F^a acts.
    #[serde(default)]
    pub attraction_scope: AttractionScope,
}

impl PaperLaw {
    /// The reading `paper2015`, chosen by the measurements of `docs/units.md`:
    /// F^a acts only between particles in contact ([`AttractionRange::Contact`])
    /// and only inside one cell ([`AttractionScope::SameCell`]), and the
    /// linear branch reads `k alpha` ([`AttractionUnits::SiWithoutRadius`]).
    /// Under it the paper's round cell keeps its area over the 18 s of a
    /// compression; under the default reading it collapses within seconds.
    ///
    /// ```
    /// use tessera_mechanics::{AttractionRange, PaperLaw};
    /// assert_eq!(PaperLaw::paper2015().attraction_range, AttractionRange::Contact);
    /// ```
    pub fn paper2015() -> Self {
        Self {
            attraction_units: AttractionUnits::SiWithoutRadius,
            attraction_range: AttractionRange::Contact,
            attraction_scope: AttractionScope::SameCell,
        }
    }
}

/// Coefficients of [`PaperLaw`] for the force on I from J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperCoefficients {
    /// F_I^a, N: I's constant attraction, only towards its own kind by default (eq 1).
    pub attraction_force: Real,
    /// The factor on F^a for separated pairs: 1 where F^a acts in the whole
    /// influence radius, 0 where it acts in contact only ([`AttractionRange`]).
    gap_attraction: Real,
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

    /// F^a as separated pairs feel it (zero where it acts in contact only), N.
    #[inline]
    fn gap_attraction_force(&self) -> Real {
        self.attraction_force * self.gap_attraction
    }

    /// Where this pair's F^a acts.
    pub fn attraction_range(&self) -> AttractionRange {
        if self.gap_attraction == 0.0 { AttractionRange::Contact } else { AttractionRange::Influence }
    }
}

/// Per-pair replacements for [`PaperLaw`] coefficients (Figs 3-4 and 9-11 set
/// cell-cell and cell-BM adhesion this way). Absent fields keep the mixed value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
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
    /// Where this pair's F^a acts, in place of the law's [`AttractionRange`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction_range: Option<AttractionRange>,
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

    /// Eqs 5-7, with F^a for pairs of one kind (eq 1), in one cell only under
    /// [`AttractionScope::SameCell`].
    fn mix(&self, i: &KindParams, j: &KindParams, pairing: Pairing) -> Result<PaperCoefficients, ParameterError> {
        let kr = hertz_stiffness(i, j);
        if !kr.is_finite() {
            return Err(ParameterError::new(
                format!("interactions.{}-{}", i.name, j.name),
                "two rigid kinds",
                "a pair of two rigid kinds (infinite E) has no finite contact law",
            ));
        }
        let attracts = pairing.same_kind
            && (self.attraction_scope == AttractionScope::AnyCell || pairing.relation == Relation::SameCell);
        Ok(PaperCoefficients {
            attraction_force: if attracts { i.attraction_force } else { 0.0 },
            gap_attraction: self.attraction_range.gap_factor(),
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
        if let Some(range) = o.attraction_range {
            c.gap_attraction = range.gap_factor();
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

    /// Eqs 1 and 4: `F^a - P(alpha)`, zero (both terms) beyond the influence
    /// radius; F^a only in contact under [`AttractionRange::Contact`].
    #[inline]
    fn force(&self, c: &PaperCoefficients, alpha: Real, r_star: Real) -> Real {
        if alpha < -c.influence_radius {
            0.0
        } else if alpha < 0.0 {
            c.gap_attraction_force() - c.linear_stiffness(r_star) * alpha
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
            -c.gap_attraction_force() * a + 0.5 * c.linear_stiffness(r_star) * a * a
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
        for attraction_range in [AttractionRange::Influence, AttractionRange::Contact] {
            potential_is_minus_integral_of_force_under(PaperLaw { attraction_range, ..Default::default() });
        }
    }

    fn potential_is_minus_integral_of_force_under(law: PaperLaw) {
        let c = kind("C");
        let coeff = law.mix(&c, &c, Pairing::new(true, Relation::SameCell)).unwrap();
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
        let err = PaperLaw::default().mix(&p, &p, Pairing::new(true, Relation::SameCell)).unwrap_err();
        assert_eq!(err.field, "interactions.P-P");
    }

    #[test]
    fn a_pair_may_read_its_attraction_in_other_units() {
        // M-BM of Fig 3c under the micrometre reading while the law reads SI
        // without the radius: k R* alpha / 1e-12 m = 1e-11 * 0.15e-6 * 3e-6 / 1e-12 = 4.5e-12 N
        let law = PaperLaw { attraction_units: AttractionUnits::SiWithoutRadius, ..Default::default() };
        let (m, bm) = (kind("M"), kind("BM"));
        let mut coeff = law.mix(&m, &bm, Pairing::new(false, Relation::OtherCell)).unwrap();
        coeff.influence_radius = 3e-6;
        coeff.attraction_stiffness = 1e-11;
        let r = 0.15e-6;
        assert!((law.force(&coeff, -3e-6, r) - 3.0e-17).abs() < 1e-30, "the law's own reading: k alpha");
        let o = PaperOverride { attraction_units: Some(AttractionUnits::MicrometreLengths), ..Default::default() };
        law.apply_override(&mut coeff, &o, "interactions.pairs[0].overrides").unwrap();
        assert!((law.force(&coeff, -3e-6, r) - 4.5e-12).abs() < 1e-24, "{}", law.force(&coeff, -3e-6, r));
    }

    #[test]
    fn under_contact_range_separated_pairs_feel_the_spring_alone() {
        // C-C of Table 2 read k alpha: F^a = 5e-11 N, k_IJ = 5e-9 N/m
        let law = PaperLaw {
            attraction_units: AttractionUnits::SiWithoutRadius,
            attraction_range: AttractionRange::Contact,
            ..Default::default()
        };
        let c = kind("C");
        let coeff = law.mix(&c, &c, Pairing::new(true, Relation::SameCell)).unwrap();
        let rs = 0.125 * MICROMETRE;
        let alpha = -MICROMETRE;
        assert_eq!(law.force(&coeff, alpha, rs), 5e-9 * 1e-6, "k alpha alone, no F^a");
        assert_eq!(law.force(&coeff, 0.0, rs), 5e-11, "F^a from contact on");
        assert_eq!(law.force(&coeff, -2.1 * MICROMETRE, rs), 0.0);
        assert_eq!(coeff.attraction_range(), AttractionRange::Contact);
        // the potential is continuous at contact and at the cutoff
        assert_eq!(law.potential(&coeff, 0.0, rs), 0.0);
        let at_cut = 0.5 * 5e-9 * (2e-6f64).powi(2);
        assert!((law.potential(&coeff, -3e-6, rs) - at_cut).abs() < 1e-12 * at_cut);
        // the influence reading keeps F^a in the gap
        let influence = PaperLaw { attraction_range: AttractionRange::Influence, ..law };
        let coeff = influence.mix(&c, &c, Pairing::new(true, Relation::SameCell)).unwrap();
        assert_eq!(influence.force(&coeff, alpha, rs), 5e-11 + 5e-9 * 1e-6);
    }

    #[test]
    fn a_pair_may_take_its_own_attraction_range() {
        let law = PaperLaw { attraction_range: AttractionRange::Contact, ..Default::default() };
        let m = kind("M");
        let mut coeff = law.mix(&m, &m, Pairing::new(true, Relation::SameCell)).unwrap();
        let o = PaperOverride { attraction_range: Some(AttractionRange::Influence), ..Default::default() };
        law.apply_override(&mut coeff, &o, "interactions.pairs[0].overrides").unwrap();
        assert_eq!(coeff.attraction_range(), AttractionRange::Influence);
        let expected = 1e-10 + 5e-9 * 0.075 * 0.1; // F^a + k R*[um] |alpha|[um]
        assert!((law.force(&coeff, -1e-7, 0.075 * MICROMETRE) - expected).abs() < 1e-12 * expected);
    }

    #[test]
    fn under_same_cell_scope_one_kind_in_two_cells_feels_no_constant_attraction() {
        let law = PaperLaw { attraction_scope: AttractionScope::SameCell, ..Default::default() };
        let m = kind("M");
        let own = law.mix(&m, &m, Pairing::new(true, Relation::SameCell)).unwrap();
        let junction = law.mix(&m, &m, Pairing::new(true, Relation::OtherCell)).unwrap();
        assert_eq!((own.attraction_force, junction.attraction_force), (1e-10, 0.0));
        assert_eq!(junction.attraction_stiffness, own.attraction_stiffness, "the spring still acts");
        let any = PaperLaw::default().mix(&m, &m, Pairing::new(true, Relation::OtherCell)).unwrap();
        assert_eq!(any.attraction_force, 1e-10, "today's reading: F^a across the junction");
    }
}
