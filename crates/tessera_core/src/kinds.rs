//! Particle kinds as data.
//!
//! A kind is a named parameter set (Table 2 of the paper, plus the numerical
//! parameters the paper leaves unstated: mass and medium drag). Kinds live in a
//! [`KindRegistry`] and are addressed by [`KindId`]; a user adds a kind with one
//! [`KindRegistry::register`] call, never by editing an enum.

use serde::{Deserialize, Serialize};

use crate::{KindId, MICROMETRE, ParameterError, Real};

/// The per-kind parameters of a particle (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KindParams {
    /// Unique name, e.g. `"M"` for membrane.
    pub name: String,
    /// Default radius R_I of new particles of this kind, m (Table 2).
    pub radius: Real,
    /// Constant same-kind attractive force F_I^a, N (eq 1, Table 2).
    pub attraction_force: Real,
    /// Influence radius delta_I: the gap beyond contact over which I feels J, m (eq 4).
    pub influence_radius: Real,
    /// Linear attraction spring constant k_I^a, N/m (eqs 4 and 6).
    pub attraction_stiffness: Real,
    /// Young's modulus E_I, Pa (eq 7). `f64::INFINITY` marks a rigid body (plates).
    pub youngs_modulus: Real,
    /// Poisson's ratio nu_I (eq 7).
    pub poisson_ratio: Real,
    /// Relative drag factor beta_I, kg/s (eqs 8 and 11).
    pub drag: Real,
    /// Absolute (medium) drag gamma_I, kg/s: a force -gamma_I v_I. Not in the paper;
    /// required by the overdamped integrator.
    pub medium_drag: Real,
    /// Particle mass m_I, kg (eq 10). The paper states none; it is a numerical parameter.
    pub mass: Real,
    /// Whether particles of this kind are held fixed in space (a basement-membrane layer).
    pub fixed: bool,
    /// Display colour (sRGB) for pictures.
    pub colour: [u8; 3],
}

impl KindParams {
    /// Checks every field against its admissible range; `prefix` starts the field path.
    pub fn validate(&self, prefix: &str) -> Result<(), ParameterError> {
        let field = |name: &str| format!("{prefix}.{name}");
        if self.name.trim().is_empty() {
            return Err(ParameterError::new(field("name"), format!("{:?}", self.name), "must not be empty"));
        }
        let finite_positive = [("radius", self.radius), ("mass", self.mass)];
        for (name, value) in finite_positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParameterError::new(field(name), value, "must be finite and > 0"));
            }
        }
        let finite_non_negative = [
            ("attraction_force", self.attraction_force),
            ("influence_radius", self.influence_radius),
            ("attraction_stiffness", self.attraction_stiffness),
            ("drag", self.drag),
            ("medium_drag", self.medium_drag),
        ];
        for (name, value) in finite_non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParameterError::new(field(name), value, "must be finite and >= 0"));
            }
        }
        if !(self.youngs_modulus > 0.0) {
            return Err(ParameterError::new(
                field("youngs_modulus"),
                self.youngs_modulus,
                "must be > 0 (infinity marks a rigid body)",
            ));
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio <= 0.5) {
            return Err(ParameterError::new(field("poisson_ratio"), self.poisson_ratio, "must lie in (-1, 0.5]"));
        }
        Ok(())
    }

    /// The compliance (1 - nu^2) / E that enters eq 7 (zero for a rigid body).
    #[inline]
    pub fn compliance(&self) -> Real {
        if self.youngs_modulus.is_infinite() {
            0.0
        } else {
            (1.0 - self.poisson_ratio * self.poisson_ratio) / self.youngs_modulus
        }
    }
}

/// Default particle mass for the paper's kinds, kg. The paper gives no mass; this
/// value (a fictitious, dynamic-relaxation mass) keeps Table 2 runs at a usable step.
pub const PAPER_DEFAULT_MASS: Real = 1.0e-7;

/// The registry of particle kinds of one simulation.
///
/// ```
/// use tessera_core::{KindRegistry, MICROMETRE};
/// let mut kinds = KindRegistry::paper();
/// let c = kinds.id("C").unwrap();
/// assert_eq!(kinds.get(c).radius, 0.25 * MICROMETRE);
/// let mut fibre = kinds.get(c).clone();
/// fibre.name = "collagen".into();
/// fibre.youngs_modulus = 1.0e6;
/// let id = kinds.register(fibre).unwrap();
/// assert_eq!(kinds.name(id), "collagen");
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KindRegistry {
    kinds: Vec<KindParams>,
}

impl KindRegistry {
    /// A registry with no kinds.
    pub fn empty() -> Self {
        Self::default()
    }

    /// The paper's six kinds: membrane `M`, cytoplasm `C`, nuclear membrane `NM`,
    /// nucleoplasm `N` (Table 2), a rigid plate `P` and a basement membrane `BM`.
    ///
    /// `P` is rigid (E infinite) with no adhesion; `BM` is rigid, fixed, with
    /// k^a = 1e-11 N/m and delta = 3 um (the spread cell of Fig 3c). Masses are
    /// [`PAPER_DEFAULT_MASS`]; medium drag is zero.
    pub fn paper() -> Self {
        let cell_kind = |name: &str, radius_um: Real, fa: Real, e: Real, colour: [u8; 3]| KindParams {
            name: name.into(),
            radius: radius_um * MICROMETRE,
            attraction_force: fa,
            influence_radius: 2.0 * MICROMETRE,
            attraction_stiffness: 1.0e-8,
            youngs_modulus: e,
            poisson_ratio: 0.5,
            drag: 0.05,
            medium_drag: 0.0,
            mass: PAPER_DEFAULT_MASS,
            fixed: false,
            colour,
        };
        let mut registry = Self::empty();
        let table2 = [
            cell_kind("M", 0.15, 1.0e-10, 1.0e7, [200, 40, 40]),
            cell_kind("C", 0.25, 5.0e-11, 1.0e3, [240, 200, 120]),
            cell_kind("NM", 0.15, 1.0e-10, 1.0e7, [60, 60, 200]),
            cell_kind("N", 0.25, 5.0e-11, 5.0e3, [120, 160, 240]),
        ];
        let rigid = |name: &str, k: Real, delta: Real, fixed: bool, colour: [u8; 3]| KindParams {
            name: name.into(),
            radius: 0.15 * MICROMETRE,
            attraction_force: 0.0,
            influence_radius: delta,
            attraction_stiffness: k,
            youngs_modulus: Real::INFINITY,
            poisson_ratio: 0.5,
            drag: 0.0,
            medium_drag: 0.0,
            mass: PAPER_DEFAULT_MASS,
            fixed,
            colour,
        };
        let boundaries =
            [rigid("P", 0.0, 0.0, true, [90, 90, 90]), rigid("BM", 1.0e-11, 3.0 * MICROMETRE, true, [60, 160, 60])];
        for kind in table2.into_iter().chain(boundaries) {
            registry.register(kind).expect("the paper's kinds are valid");
        }
        registry
    }

    /// Adds a kind; its name must be new and its parameters valid.
    pub fn register(&mut self, params: KindParams) -> Result<KindId, ParameterError> {
        let prefix = format!("kinds.{}", params.name);
        params.validate(&prefix)?;
        if self.id(&params.name).is_some() {
            return Err(ParameterError::new(format!("{prefix}.name"), &params.name, "is already registered"));
        }
        if self.kinds.len() >= u16::MAX as usize {
            return Err(ParameterError::new(format!("{prefix}.name"), &params.name, "too many kinds (65535 at most)"));
        }
        self.kinds.push(params);
        Ok(KindId((self.kinds.len() - 1) as u16))
    }

    /// Replaces the parameters of an existing kind (validated; the name may not change
    /// to one already taken).
    pub fn update(&mut self, id: KindId, params: KindParams) -> Result<(), ParameterError> {
        let prefix = format!("kinds.{}", params.name);
        params.validate(&prefix)?;
        if let Some(other) = self.id(&params.name)
            && other != id
        {
            return Err(ParameterError::new(format!("{prefix}.name"), &params.name, "is already registered"));
        }
        let slot = self.kinds.get_mut(id.index()).ok_or_else(|| ParameterError::new("kind", id.0, "no such kind"))?;
        *slot = params;
        Ok(())
    }

    /// The id of the kind called `name`.
    pub fn id(&self, name: &str) -> Option<KindId> {
        self.kinds.iter().position(|k| k.name == name).map(|i| KindId(i as u16))
    }

    /// The parameters of kind `id`. Panics on an id from another registry.
    pub fn get(&self, id: KindId) -> &KindParams {
        &self.kinds[id.index()]
    }

    /// The parameters of kind `id`, if it exists.
    pub fn try_get(&self, id: KindId) -> Option<&KindParams> {
        self.kinds.get(id.index())
    }

    /// The name of kind `id`.
    pub fn name(&self, id: KindId) -> &str {
        &self.get(id).name
    }

    /// Number of registered kinds.
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    /// Whether no kind is registered.
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// All kinds with their ids, in registration order.
    pub fn iter(&self) -> impl Iterator<Item = (KindId, &KindParams)> {
        self.kinds.iter().enumerate().map(|(i, k)| (KindId(i as u16), k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_registry_holds_table2() {
        let r = KindRegistry::paper();
        let m = r.get(r.id("M").unwrap());
        assert_eq!(m.radius, 0.15e-6);
        assert_eq!(m.attraction_force, 1e-10);
        assert_eq!(m.youngs_modulus, 1e7);
        let n = r.get(r.id("N").unwrap());
        assert_eq!(n.youngs_modulus, 5e3);
        assert_eq!(n.attraction_force, 5e-11);
        assert_eq!(r.len(), 6);
    }

    #[test]
    fn bad_parameters_name_field_and_value() {
        let mut r = KindRegistry::paper();
        let mut k = r.get(r.id("C").unwrap()).clone();
        k.name = "X".into();
        k.poisson_ratio = 0.7;
        let err = r.register(k.clone()).unwrap_err();
        assert_eq!(err.field, "kinds.X.poisson_ratio");
        assert_eq!(err.value, "0.7");
        k.poisson_ratio = 0.3;
        k.mass = Real::NAN;
        assert_eq!(r.register(k.clone()).unwrap_err().field, "kinds.X.mass");
        k.mass = 1.0;
        k.name = "C".into();
        assert_eq!(r.register(k).unwrap_err().rule, "is already registered");
    }

    #[test]
    fn rigid_kind_has_zero_compliance() {
        let r = KindRegistry::paper();
        assert_eq!(r.get(r.id("P").unwrap()).compliance(), 0.0);
        assert_eq!(r.get(r.id("C").unwrap()).compliance(), 0.75e-3);
    }
}
