//! The kinds of a scene: the base set, then the named materials, then the
//! scene's own edits and new kinds (`like`), scaled by the mass scale and the
//! resolution.

use tessera_core::{KindId, KindParams, KindRegistry, Real};

use crate::geometry::resolution;
use crate::validate::err;
use crate::{Extensions, KindBase, KindEntry, Scene, SceneError, material};

/// Applies an entry's fields to `k`.
fn apply_entry(k: &mut KindParams, e: &KindEntry) {
    let set = |field: &mut Real, v: Option<Real>| {
        if let Some(v) = v {
            *field = v;
        }
    };
    set(&mut k.radius, e.radius);
    set(&mut k.attraction_force, e.attraction_force);
    set(&mut k.influence_radius, e.influence_radius);
    set(&mut k.attraction_stiffness, e.attraction_stiffness);
    set(&mut k.youngs_modulus, e.youngs_modulus);
    if e.rigid == Some(true) {
        k.youngs_modulus = Real::INFINITY;
    }
    set(&mut k.poisson_ratio, e.poisson_ratio);
    set(&mut k.drag, e.drag);
    set(&mut k.medium_drag, e.medium_drag);
    set(&mut k.mass, e.mass);
    if let Some(f) = e.fixed {
        k.fixed = f;
    }
    if let Some(c) = e.colour {
        k.colour = c;
    }
}

/// Colours for new kinds, picked in order (Tableau 10, then darker tones).
const NEW_KIND_COLOURS: [[u8; 3]; 14] = [
    [78, 121, 167],
    [242, 142, 43],
    [225, 87, 89],
    [118, 183, 178],
    [89, 161, 79],
    [237, 201, 72],
    [176, 122, 161],
    [255, 157, 167],
    [156, 117, 95],
    [186, 176, 172],
    [31, 72, 110],
    [140, 80, 20],
    [60, 110, 50],
    [110, 60, 100],
];

/// The first colour of [`NEW_KIND_COLOURS`] that no kind has yet (the last
/// when every one is taken), so that a new kind does not look like its parent.
fn unused_colour(kinds: &KindRegistry) -> [u8; 3] {
    let taken = |c: &[u8; 3]| kinds.iter().any(|(_, k)| k.colour == *c);
    NEW_KIND_COLOURS.into_iter().find(|c| !taken(c)).unwrap_or(NEW_KIND_COLOURS[NEW_KIND_COLOURS.len() - 1])
}

/// The kinds of a scene: base, then materials, then `set`.
pub fn kinds(scene: &Scene) -> Result<KindRegistry, SceneError> {
    scene_kinds(scene, &Extensions::<tessera_mechanics::PaperLaw>::default())
}

/// [`kinds`], with the kinds a program adds to the `paper` base.
pub(super) fn scene_kinds<L: tessera_mechanics::PairLaw>(
    scene: &Scene,
    extensions: &Extensions<L>,
) -> Result<KindRegistry, SceneError> {
    let section = &scene.kinds;
    let mut kinds = match section.base {
        KindBase::Paper => extensions.kinds()?,
        KindBase::None => KindRegistry::empty(),
    };
    for (i, name) in section.materials.iter().enumerate() {
        let path = format!("kinds.materials[{i}]");
        let m = material(name)
            .ok_or_else(|| err(&path, format!("{name:?}"), "names no parameter set (see docs/scene-format.md)"))?;
        for (kind, entry) in &m.edits {
            let id = kinds.id(kind).ok_or_else(|| {
                err(&path, format!("{name:?}"), format!("sets kind {kind}, which the scene does not have"))
            })?;
            let mut k = kinds.get(id).clone();
            apply_entry(&mut k, entry);
            kinds.update(id, k).map_err(|e| err(&path, e.value, e.rule))?;
        }
    }
    for (name, entry) in &section.set {
        let path = format!("kinds.set.{name}");
        if entry.rigid == Some(true) && entry.youngs_modulus.is_some() {
            return Err(SceneError::message(path, "give `rigid` or `youngs_modulus`, not both"));
        }
        if entry.copy_pairs.is_some() && entry.like.is_none() {
            return Err(SceneError::message(format!("{path}.copy_pairs"), "applies to a new kind made with `like`"));
        }
        match (kinds.id(name), &entry.like) {
            (Some(_), Some(like)) => {
                return Err(err(
                    format!("{path}.like"),
                    format!("{like:?}"),
                    format!("kind {name} exists already; `like` is for new kinds"),
                ));
            }
            (Some(id), None) => {
                let mut k = kinds.get(id).clone();
                apply_entry(&mut k, entry);
                k.validate(&path)?;
                kinds.update(id, k)?;
            }
            (None, None) => {
                return Err(SceneError::message(
                    format!("{path}.like"),
                    format!("kind {name} is new: name an existing kind to start from"),
                ));
            }
            (None, Some(like)) => {
                let base =
                    kinds.id(like).ok_or_else(|| err(format!("{path}.like"), format!("{like:?}"), "names no kind"))?;
                let mut k = kinds.get(base).clone();
                k.name = name.clone();
                k.colour = unused_colour(&kinds);
                apply_entry(&mut k, entry);
                k.validate(&path)?;
                kinds.register(k).map_err(|e| err(path.clone(), e.value, e.rule))?;
            }
        }
    }
    let scale = scene.numerics.mass_scale;
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(err("numerics.mass_scale", scale, "must be positive and finite"));
    }
    let resolution = resolution(scene)?;
    let length = resolution.length_factor(scene.dimension);
    let ids: Vec<KindId> = kinds.iter().map(|(id, _)| id).collect();
    for id in ids {
        let mut k = kinds.get(id).clone();
        k.mass *= scale / resolution.0;
        k.radius *= length;
        kinds.update(id, k).map_err(|e| err("numerics.mass_scale", scale, e.rule))?;
    }
    for (_, k) in kinds.iter() {
        k.validate(&format!("kinds.{}", k.name))?;
    }
    Ok(kinds)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::resolve;

    #[test]
    fn an_accuracy_preset_resolves_into_the_mass_scale_and_safety_it_sets() {
        let text = r#"{"version": 1, "dimension": 2, "accuracy": "fast",
                       "protocol": [{"name": "a", "stop": {"steps": 1}}]}"#;
        let scene = resolve(crate::load_scene(text, &[]).unwrap(), None);
        assert_eq!((scene.accuracy, scene.numerics.mass_scale, scene.numerics.time_step.safety), (None, 10.0, 0.9));
        let (plain, fast) = (KindRegistry::paper(), kinds(&scene).unwrap());
        for (id, k) in fast.iter() {
            assert_eq!(k.mass, 10.0 * plain.get(id).mass, "{}", k.name);
        }
        // the resolved form resolves to itself: the preset is not applied twice
        assert_eq!(resolve(scene.clone(), None), scene);
        let bad = crate::load_scene(text, &["numerics.mass_scale=-1".into(), "accuracy=null".into()]).unwrap();
        assert_eq!(kinds(&resolve(bad, None)).unwrap_err().path, "numerics.mass_scale");
    }
}
