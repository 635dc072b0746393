//! The interaction matrix of a scene: the base (Table 1 or none), each new
//! kind's copy of its parent's pairs (`like`), pairs removed, then the
//! scene's pairs with their overrides. Each pair keeps the scene field it
//! comes from, so that an engine error about it names that field.

use tessera_core::KindRegistry;
use tessera_mechanics::{InteractionSpec, PairSpec, RelationSelector};

use super::law::SceneLaw;
use crate::validate::{err, kind_id};
use crate::{InteractionBase, RelationName, Scene, SceneError, rule_params};

/// The pairs of a scene's matrix, in the order the engine applies them, and
/// the scene field each comes from.
pub(super) struct Matrix<O> {
    /// The pairs.
    pub spec: InteractionSpec<O>,
    /// Per pair, the field it comes from (`interactions.base`,
    /// `interactions.pairs[i]` or `kinds.set.<kind>.like`).
    pub origins: Vec<String>,
}

impl<O> Matrix<O> {
    /// The kinds that no pair names: they interact with nothing.
    pub fn unpaired(&self, kinds: &KindRegistry) -> Vec<String> {
        let named = |name: &str| self.spec.pairs.iter().any(|p| p.a == name || p.b == name);
        kinds.iter().map(|(_, k)| k.name.clone()).filter(|name| !named(name)).collect()
    }
}

/// The interaction matrix of a scene.
pub(super) fn interactions<L: SceneLaw>(
    scene: &Scene,
    kinds: &KindRegistry,
    added: &[PairSpec<L::Override>],
) -> Result<Matrix<L::Override>, SceneError> {
    let section = &scene.interactions;
    let mut base = match section.base {
        InteractionBase::Table1 => L::table1().into_iter().chain(added.iter().cloned()).collect(),
        InteractionBase::None => Vec::new(),
    };
    let mut own = Vec::new();
    for (i, p) in section.pairs.iter().enumerate() {
        own.push(scene_pair::<L>(&format!("interactions.pairs[{i}]"), p, kinds)?);
    }
    let copied = like_kinds(scene);
    let names_copied = |[a, b]: &[String; 2]| copied.iter().any(|(k, _)| k == a || k == b);
    for (i, pair) in section.remove.iter().enumerate() {
        let path = format!("interactions.remove[{i}]");
        kind_id(kinds, &path, &pair[0])?;
        kind_id(kinds, &path, &pair[1])?;
        if !names_copied(pair) {
            remove(&mut base, |p| p, pair, &path, "is not a pair of the base matrix")?;
        }
    }
    let mut copies: Vec<(PairSpec<L::Override>, String)> = Vec::new();
    for (kind, parent) in &copied {
        let made: Vec<_> = base
            .iter()
            .chain(copies.iter().map(|(p, _)| p))
            .chain(&own)
            .filter(|p| p.a != *kind && p.b != *kind)
            .flat_map(|p| copies_for(p, parent, kind))
            .collect();
        copies.extend(made.into_iter().map(|p| (p, format!("kinds.set.{kind}.like"))));
    }
    for (i, pair) in section.remove.iter().enumerate().filter(|(_, pair)| names_copied(pair)) {
        let path = format!("interactions.remove[{i}]");
        remove(&mut copies, |(p, _)| p, pair, &path, "is not a pair the new kind copies from its parent")?;
    }
    let mut origins = vec!["interactions.base".to_string(); base.len()];
    origins.extend(copies.iter().map(|(_, origin)| origin.clone()));
    origins.extend((0..own.len()).map(|i| format!("interactions.pairs[{i}]")));
    let mut pairs = base;
    pairs.extend(copies.into_iter().map(|(p, _)| p));
    pairs.extend(own);
    Ok(Matrix { spec: InteractionSpec { pairs }, origins })
}

/// The new kinds that copy their parent's pairs, with the parent, in the
/// order they are made (`kinds.set`'s order, so that a kind like a new kind
/// copies the pairs that kind copied).
fn like_kinds(scene: &Scene) -> Vec<(String, String)> {
    scene
        .kinds
        .set
        .iter()
        .filter(|(_, entry)| entry.copy_pairs != Some(false))
        .filter_map(|(name, entry)| entry.like.as_ref().map(|parent| (name.clone(), parent.clone())))
        .collect()
}

/// The copies of `pair` for `kind`, made like `parent`: `parent`-X gives
/// `kind`-X, and `parent`-`parent` gives `kind`-`parent` and `kind`-`kind`.
fn copies_for<O: Clone>(pair: &PairSpec<O>, parent: &str, kind: &str) -> Vec<PairSpec<O>> {
    let with = |a: &str, b: &str| PairSpec { a: a.into(), b: b.into(), ..pair.clone() };
    match (pair.a == parent, pair.b == parent) {
        (true, true) => vec![with(kind, parent), with(kind, kind)],
        (true, false) => vec![with(kind, &pair.b)],
        (false, true) => vec![with(&pair.a, kind)],
        (false, false) => Vec::new(),
    }
}

fn same_kinds<O>(p: &PairSpec<O>, [a, b]: &[String; 2]) -> bool {
    (p.a == *a && p.b == *b) || (p.a == *b && p.b == *a)
}

/// Removes every item whose pair has the two kinds; an error when there is none.
fn remove<T, O>(
    items: &mut Vec<T>,
    pair_of: impl Fn(&T) -> &PairSpec<O>,
    pair: &[String; 2],
    path: &str,
    rule: &str,
) -> Result<(), SceneError> {
    let before = items.len();
    items.retain(|item| !same_kinds(pair_of(item), pair));
    if items.len() == before {
        return Err(err(path, format!("[{:?}, {:?}]", pair[0], pair[1]), rule));
    }
    Ok(())
}

/// One pair of `interactions.pairs`, its overrides read and checked by the law.
fn scene_pair<L: SceneLaw>(
    path: &str,
    p: &crate::PairEntry,
    kinds: &KindRegistry,
) -> Result<PairSpec<L::Override>, SceneError> {
    for (w, name) in p.kinds.iter().enumerate() {
        kind_id(kinds, &format!("{path}.kinds[{w}]"), name)?;
    }
    let overrides: L::Override = rule_params(&serde_json::Value::Object(p.overrides.clone()), path)?;
    L::check_override(&overrides, path)?;
    Ok(PairSpec {
        a: p.kinds[0].clone(),
        b: p.kinds[1].clone(),
        relation: match p.relation {
            RelationName::Any => RelationSelector::Any,
            RelationName::SameCell => RelationSelector::SameCell,
            RelationName::OtherCell => RelationSelector::OtherCell,
        },
        overrides,
    })
}

#[cfg(test)]
mod tests {
    use tessera_mechanics::PaperLaw;
    use tessera_sim::Sim;

    use crate::{kinds, load_scene, prepare, resolve};

    /// A kind `K` and a cytoplasm particle 20% into each other (radii 0.15
    /// and 0.25 um, 0.32 um apart), with `sets` applied.
    fn pressed(k: &str, sets: &[&str]) -> crate::Scene {
        let text = format!(
            r#"{{"version": 1, "dimension": 2, "length_unit": "um",
                "particles": [{{"kind": "{k}", "position": [0, 0]}}, {{"kind": "C", "position": [0.32, 0]}}],
                "numerics": {{"time_step": {{"dt": 1e-9}}}},
                "protocol": [{{"name": "a", "stop": {{"steps": 1}}}}]}}"#
        );
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        resolve(load_scene(&text, &sets).unwrap(), None)
    }

    fn forces(scene: &crate::Scene) -> Vec<f64> {
        let (mut sim, _): (Sim<2, PaperLaw>, _) = prepare::<2>(scene).unwrap().build().unwrap();
        sim.run_steps(1).unwrap();
        sim.last_forces().iter().map(|f| f.total.x).collect()
    }

    /// A new kind made `like` the membrane pushes and pulls a cytoplasm
    /// particle bit for bit as the membrane does: it copied the M-C pair.
    #[test]
    fn a_new_kind_interacts_as_its_parent_does() {
        let parent = forces(&pressed("M", &[]));
        assert!(parent[0].abs() > 0.0, "the M-C pair interacts");
        let child = forces(&pressed("M2", &[r#"kinds.set.M2={"like": "M"}"#]));
        assert_eq!(child, parent);
        // a copy of every pair naming M: M-M gives M2-M and M2-M2, M-X gives M2-X
        let scene = pressed("M2", &[r#"kinds.set.M2={"like": "M"}"#]);
        let matrix = super::interactions::<PaperLaw>(&scene, &kinds(&scene).unwrap(), &[]).unwrap();
        let mut copied: Vec<String> = matrix
            .spec
            .pairs
            .iter()
            .zip(&matrix.origins)
            .filter(|(_, origin)| *origin == "kinds.set.M2.like")
            .map(|(p, _)| format!("{}-{}", p.a, p.b))
            .collect();
        copied.sort();
        assert_eq!(copied, ["M2-BM", "M2-C", "M2-M", "M2-M2", "M2-P"]);
        assert!(matrix.unpaired(&kinds(&scene).unwrap()).is_empty());
    }

    /// The scene's own overrides of the parent's pairs are copied too, and a
    /// pair the scene lists for the new kind refines its copy.
    #[test]
    fn copies_carry_the_scenes_overrides_and_the_new_kinds_own_pairs_refine_them() {
        let stiffer = r#"interactions.pairs=[{"kinds": ["M", "C"], "repulsion_stiffness": 1e5}]"#;
        let parent = forces(&pressed("M", &[stiffer]));
        let child = forces(&pressed("M2", &[r#"kinds.set.M2={"like": "M"}"#, stiffer]));
        assert_eq!(child, parent);
        let own = r#"interactions.pairs=[{"kinds": ["M", "C"], "repulsion_stiffness": 1e5},
                                          {"kinds": ["M2", "C"], "repulsion_stiffness": 2e5}]"#;
        let refined = forces(&pressed("M2", &[r#"kinds.set.M2={"like": "M"}"#, own]));
        // Hertz in overlap: the force scales with k^r (eq 2)
        assert!((refined[0] / parent[0] - 2.0).abs() < 1e-12, "{refined:?} against {parent:?}");
    }

    /// `copy_pairs: false` gives a kind that interacts only through the pairs
    /// listed for it; a pair it copied can be removed by name.
    #[test]
    fn a_kind_may_opt_out_of_its_parents_pairs_or_remove_one() {
        let alone = pressed("M2", &[r#"kinds.set.M2={"like": "M", "copy_pairs": false}"#]);
        assert_eq!(forces(&alone), [0.0, 0.0]);
        let matrix = super::interactions::<PaperLaw>(&alone, &kinds(&alone).unwrap(), &[]).unwrap();
        assert_eq!(matrix.unpaired(&kinds(&alone).unwrap()), ["M2"]);
        let removed = pressed("M2", &[r#"kinds.set.M2={"like": "M"}"#, r#"interactions.remove=[["C", "M2"]]"#]);
        assert_eq!(forces(&removed), [0.0, 0.0]);
        let e = super::interactions::<PaperLaw>(
            &pressed("M2", &[r#"kinds.set.M2={"like": "M"}"#, r#"interactions.remove=[["N", "M2"]]"#]),
            &kinds(&alone).unwrap(),
            &[],
        )
        .err()
        .unwrap();
        assert_eq!(
            e.to_string(),
            r#"interactions.remove[0]: is not a pair the new kind copies from its parent, got ["N", "M2"]"#
        );
        let e = kinds(&pressed("M", &["kinds.set.M.copy_pairs=false"])).unwrap_err();
        assert_eq!(e.path, "kinds.set.M.copy_pairs");
    }

    /// A new kind gets a colour no kind has, unless the scene gives one.
    #[test]
    fn a_new_kind_gets_a_colour_of_its_own() {
        let scene = pressed("M2", &[r#"kinds.set.M2={"like": "M"}"#, r#"kinds.set.M3={"like": "M2"}"#]);
        let kinds = kinds(&scene).unwrap();
        let colours: Vec<[u8; 3]> = kinds.iter().map(|(_, k)| k.colour).collect();
        for (i, c) in colours.iter().enumerate() {
            assert!(!colours[..i].contains(c), "{c:?} is taken twice in {colours:?}");
        }
        let given = pressed("M2", &[r#"kinds.set.M2={"like": "M", "colour": [1, 2, 3]}"#]);
        assert_eq!(crate::kinds(&given).unwrap().iter().last().unwrap().1.colour, [1, 2, 3]);
    }
}
