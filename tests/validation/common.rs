//! Shared helpers: test kinds and a linear test spring written as a user law.

use serde::{Deserialize, Serialize};
use tessera::mechanics::table::InteractionSpec as Spec;
use tessera::prelude::*;

/// A kind with the paper's C values as the base, changed by `edit`.
pub fn kind(name: &str, edit: impl FnOnce(&mut KindParams)) -> KindParams {
    let paper = KindRegistry::paper();
    let mut k = paper.get(paper.id("C").unwrap()).clone();
    k.name = name.into();
    edit(&mut k);
    k
}

/// A registry holding exactly `kinds`.
pub fn registry(kinds: Vec<KindParams>) -> KindRegistry {
    let mut r = KindRegistry::empty();
    for k in kinds {
        r.register(k).unwrap();
    }
    r
}

/// A Hookean spring with rest length R_I + R_J: `F = -k alpha` along the line of
/// centres within `range` of contact. Written against the public `PairLaw` trait,
/// as a user would.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LinearSpring;

/// Coefficients of [`LinearSpring`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringCoefficients {
    pub k: Real,
    pub range: Real,
}

impl PairLaw for LinearSpring {
    type Coefficients = SpringCoefficients;
    type Override = ();

    fn name(&self) -> &'static str {
        "linear_spring"
    }
    fn parameters(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    fn mix(
        &self,
        i: &KindParams,
        j: &KindParams,
        _: tessera::mechanics::Pairing,
    ) -> Result<SpringCoefficients, ParameterError> {
        // the pair stiffness is the kinds' attraction stiffness (equal in these tests)
        Ok(SpringCoefficients { k: i.attraction_stiffness.max(j.attraction_stiffness), range: i.influence_radius })
    }
    fn apply_override(&self, _: &mut SpringCoefficients, _: &(), _: &str) -> Result<(), ParameterError> {
        Ok(())
    }
    fn range(&self, c: &SpringCoefficients) -> Real {
        c.range
    }
    fn force(&self, c: &SpringCoefficients, alpha: Real, _: Real) -> Real {
        if alpha < -c.range { 0.0 } else { -c.k * alpha }
    }
    fn stiffness(&self, c: &SpringCoefficients, alpha: Real, _: Real) -> Real {
        if alpha < -c.range { 0.0 } else { c.k }
    }
    fn max_stiffness(&self, c: &SpringCoefficients, _: Real, _: Real) -> Real {
        c.k
    }
    fn potential(&self, c: &SpringCoefficients, alpha: Real, _: Real) -> Real {
        let a = alpha.max(-c.range);
        0.5 * c.k * a * a
    }
}

/// A spring scene: interactions between the named pairs only.
pub fn spring_builder<const D: usize>(kinds: KindRegistry, pairs: &[(&str, &str)]) -> SimBuilder<D, LinearSpring> {
    let mut spec = Spec::<()> { pairs: Vec::new() };
    for (a, b) in pairs {
        spec = spec.with_pair(a, b);
    }
    SimBuilder::with_law(LinearSpring, spec).kinds(kinds).threads(1)
}

/// `x` along the first axis.
pub fn along_x<const D: usize>(x: Real) -> Vector<D> {
    let mut v = Vector::<D>::zeros();
    v[0] = x;
    v
}

/// Relative difference, guarded against a zero reference.
pub fn relative(a: Real, b: Real) -> Real {
    (a - b).abs() / b.abs().max(Real::MIN_POSITIVE)
}

/// A unit spring system: kind `B` (mass 1 kg, drag `drag`) and a fixed anchor `A`,
/// both of radius 0.5 m with spring constant 1 N/m acting within 0.5 m of contact.
pub fn body_and_anchor(drag: Real) -> KindRegistry {
    let spring = |name: &str, fixed: bool, drag: Real| {
        kind(name, |k| {
            k.radius = 0.5;
            k.mass = 1.0;
            k.fixed = fixed;
            k.drag = drag;
            k.attraction_stiffness = 1.0;
            k.influence_radius = 0.5;
        })
    };
    registry(vec![spring("B", false, drag), spring("A", true, 0.0)])
}
