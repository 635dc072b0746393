//! The interaction matrix of a scene: the base (Table 1 or none), pairs
//! removed, then the scene's pairs with their overrides.

use tessera_core::KindRegistry;
use tessera_mechanics::{InteractionSpec, PairSpec, PaperOverride, RelationSelector};

use super::law::{range, units};
use crate::validate::{err, kind_id};
use crate::{InteractionBase, RelationName, Scene, SceneError};

/// The interaction matrix of a scene.
pub(super) fn interactions(
    scene: &Scene,
    kinds: &KindRegistry,
) -> Result<(InteractionSpec<PaperOverride>, usize), SceneError> {
    let section = &scene.interactions;
    let mut spec = match section.base {
        InteractionBase::Table1 => InteractionSpec::paper(),
        InteractionBase::None => InteractionSpec { pairs: Vec::new() },
    };
    for (i, [a, b]) in section.remove.iter().enumerate() {
        let path = format!("interactions.remove[{i}]");
        kind_id(kinds, &path, a)?;
        kind_id(kinds, &path, b)?;
        let before = spec.pairs.len();
        spec.pairs.retain(|p| !((p.a == *a && p.b == *b) || (p.a == *b && p.b == *a)));
        if spec.pairs.len() == before {
            return Err(err(path, format!("[{a:?}, {b:?}]"), "is not a pair of the base matrix"));
        }
    }
    let base_len = spec.pairs.len();
    for (i, p) in section.pairs.iter().enumerate() {
        let path = format!("interactions.pairs[{i}]");
        for (w, name) in p.kinds.iter().enumerate() {
            kind_id(kinds, &format!("{path}.kinds[{w}]"), name)?;
        }
        let check = |field: &str, v: Option<f64>| match v {
            Some(v) if !(v.is_finite() && v >= 0.0) => {
                Err(err(format!("{path}.{field}"), v, "must be finite and >= 0"))
            }
            _ => Ok(v),
        };
        spec.pairs.push(PairSpec {
            a: p.kinds[0].clone(),
            b: p.kinds[1].clone(),
            relation: match p.relation {
                RelationName::Any => RelationSelector::Any,
                RelationName::SameCell => RelationSelector::SameCell,
                RelationName::OtherCell => RelationSelector::OtherCell,
            },
            overrides: PaperOverride {
                attraction_force: check("attraction_force", p.attraction_force)?,
                influence_radius: check("influence_radius", p.influence_radius)?,
                attraction_stiffness: check("attraction_stiffness", p.attraction_stiffness)?,
                repulsion_stiffness: check("repulsion_stiffness", p.repulsion_stiffness)?,
                attraction_units: p.attraction_units.map(units),
                attraction_range: p.attraction_range.map(range),
            },
        });
    }
    Ok((spec, base_len))
}
