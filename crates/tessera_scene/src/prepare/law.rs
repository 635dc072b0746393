//! A pair law as scenes name it ([`SceneLaw`]): its `law` section, its
//! per-pair overrides and the base matrix `table1`; and the paper's law in
//! those terms: a named reading, its options ([`LawSection`]), and which
//! walls count in eq 11's drag under it.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use tessera_mechanics::{
    AttractionRange, AttractionScope, AttractionUnits, InteractionSpec, PairLaw, PairSpec, PaperLaw, PaperOverride,
};

use crate::SceneError;

/// A pair law that scenes can name. The law owns its part of the scene
/// format: the `law` section ([`Self::Section`]) and the overrides an
/// `interactions.pairs` entry gives beside `kinds` and `relation`
/// (`PairLaw::Override`), each read with field paths and described in the
/// scene schema (`tessera_scene::schema_with`).
pub trait SceneLaw: PairLaw<Override: JsonSchema> {
    /// The scene's `law` section.
    type Section: Serialize + DeserializeOwned + JsonSchema + Default;

    /// The law a section names.
    fn from_section(section: &Self::Section) -> Self;

    /// Whether a wall whose scene leaves `drag` out counts in eq 11's
    /// neighbours (default: every wall does).
    fn wall_drag_default(_section: &Self::Section, _wall_kind: &str) -> bool {
        true
    }

    /// The pairs of `interactions.base = "table1"`.
    fn table1() -> Vec<PairSpec<Self::Override>>;

    /// Checks a pair's overrides at `path` (`interactions.pairs[i]`), when
    /// the scene is prepared (default: nothing to check).
    fn check_override(_overrides: &Self::Override, _path: &str) -> Result<(), SceneError> {
        Ok(())
    }
}

/// Options of the paper's pair law (eqs 1-7), the `law` section of a scene.
/// A named `reading` sets every option the section leaves out; without one,
/// an option left out takes its first-listed value (`micrometre_lengths`,
/// `influence`, `any_cell`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LawSection {
    /// A named reading of the paper (`paper2015`, `docs/units.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reading: Option<LawReadingName>,
    /// Reading of the linear attraction branch k R* alpha (see `docs/units.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction_units: Option<AttractionUnits>,
    /// Where the constant attraction F^a acts: `influence` (every pair inside
    /// delta, eq 4's text) or `contact` (overlapping pairs only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction_range: Option<AttractionRange>,
    /// Between which particles of one kind F^a acts: `any_cell`, or
    /// `same_cell` (pairs across two cells then adhere through k^a and delta alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction_scope: Option<AttractionScope>,
}

/// A named reading of the paper's law: one value for each of the law's options.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LawReadingName {
    /// The reading chosen by the measurements of `docs/units.md`: F^a only in
    /// contact and only inside one cell, the linear branch read `k alpha`
    /// (adhesion pairs name their micrometre reading per pair), and a
    /// basement-membrane wall outside eq 11's drag neighbours unless its
    /// `drag` says otherwise.
    Paper2015,
}

impl SceneLaw for PaperLaw {
    type Section = LawSection;

    /// The reading's options, replaced by those the section gives.
    fn from_section(section: &LawSection) -> Self {
        let reading = match section.reading {
            None => PaperLaw::default(),
            Some(LawReadingName::Paper2015) => PaperLaw::paper2015(),
        };
        PaperLaw {
            attraction_units: section.attraction_units.unwrap_or(reading.attraction_units),
            attraction_range: section.attraction_range.unwrap_or(reading.attraction_range),
            attraction_scope: section.attraction_scope.unwrap_or(reading.attraction_scope),
        }
    }

    /// Yes, except for a basement membrane under `paper2015`, where the
    /// paper's cells "adhere to the basement membrane with a relatively weak
    /// (lateral) force" that eq 11's drag against a still wall would exceed
    /// some 180 times (`docs/units.md`).
    fn wall_drag_default(section: &LawSection, kind: &str) -> bool {
        !(section.reading == Some(LawReadingName::Paper2015) && kind == "BM")
    }

    fn table1() -> Vec<PairSpec<PaperOverride>> {
        InteractionSpec::paper().pairs
    }

    fn check_override(o: &PaperOverride, path: &str) -> Result<(), SceneError> {
        let values = [
            ("attraction_force", o.attraction_force),
            ("influence_radius", o.influence_radius),
            ("attraction_stiffness", o.attraction_stiffness),
            ("repulsion_stiffness", o.repulsion_stiffness),
        ];
        for (field, value) in values {
            if let Some(v) = value.filter(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(SceneError::new(format!("{path}.{field}"), v, "must be finite and >= 0"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_named_reading_sets_the_options_a_scene_leaves_out() {
        let section = |text: &str| serde_json::from_str::<LawSection>(text).unwrap();
        assert_eq!(PaperLaw::from_section(&section("{}")), PaperLaw::default(), "no reading: the law's defaults");
        assert_eq!(PaperLaw::from_section(&section(r#"{"reading": "paper2015"}"#)), PaperLaw::paper2015());
        let departed = PaperLaw::from_section(&section(r#"{"reading": "paper2015", "attraction_range": "influence"}"#));
        assert_eq!(departed.attraction_range, AttractionRange::Influence, "a given option replaces the reading's");
        assert_eq!(departed.attraction_scope, AttractionScope::SameCell, "the others stay the reading's");
        assert!(serde_json::from_str::<LawSection>(r#"{"reading": "paper2014"}"#).is_err());
    }

    #[test]
    fn under_paper2015_a_basement_membrane_is_no_drag_neighbour_unless_a_scene_says_so() {
        let reading = serde_json::from_str::<LawSection>(r#"{"reading": "paper2015"}"#).unwrap();
        assert!(!PaperLaw::wall_drag_default(&reading, "BM"));
        assert!(PaperLaw::wall_drag_default(&reading, "P"), "a plate stays a drag neighbour");
        assert!(PaperLaw::wall_drag_default(&LawSection::default(), "BM"), "without the reading every wall is one");
    }
}
