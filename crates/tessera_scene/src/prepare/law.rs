//! The paper's pair law as a scene names it: a named reading, its options,
//! and which walls count in eq 11's drag under it.

use tessera_mechanics::{AttractionRange, AttractionScope, AttractionUnits, PaperLaw};

use crate::{AttractionRangeName, AttractionScopeName, AttractionUnitsName, LawReadingName, LawSection};

/// The law's reading of the linear attraction branch a scene names.
pub(super) fn units(name: AttractionUnitsName) -> AttractionUnits {
    match name {
        AttractionUnitsName::SiLiteral => AttractionUnits::SiLiteral,
        AttractionUnitsName::SiWithoutRadius => AttractionUnits::SiWithoutRadius,
        AttractionUnitsName::MicrometreLengths => AttractionUnits::MicrometreLengths,
    }
}

/// Where F^a acts, as a scene names it.
pub(super) fn range(name: AttractionRangeName) -> AttractionRange {
    match name {
        AttractionRangeName::Influence => AttractionRange::Influence,
        AttractionRangeName::Contact => AttractionRange::Contact,
    }
}

/// Between which particles F^a acts, as a scene names it.
fn scope(name: AttractionScopeName) -> AttractionScope {
    match name {
        AttractionScopeName::AnyCell => AttractionScope::AnyCell,
        AttractionScopeName::SameCell => AttractionScope::SameCell,
    }
}

/// The law a scene's `law` section names: its reading's options, replaced
/// by those the section gives.
pub(super) fn law(section: &LawSection) -> PaperLaw {
    let reading = match section.reading {
        None => PaperLaw::default(),
        Some(LawReadingName::Paper2015) => PaperLaw::paper2015(),
    };
    PaperLaw {
        attraction_units: section.attraction_units.map_or(reading.attraction_units, units),
        attraction_range: section.attraction_range.map_or(reading.attraction_range, range),
        attraction_scope: section.attraction_scope.map_or(reading.attraction_scope, scope),
    }
}

/// Whether a wall whose scene leaves `drag` out counts in eq 11's
/// neighbours: yes, except for a basement membrane under `paper2015`, where
/// the paper's cells "adhere to the basement membrane with a relatively weak
/// (lateral) force" that eq 11's drag against a still wall would exceed some
/// 180 times (`docs/units.md`).
pub(super) fn wall_drag_default(law: &LawSection, kind: &str) -> bool {
    !(law.reading == Some(LawReadingName::Paper2015) && kind == "BM")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_named_reading_sets_the_options_a_scene_leaves_out() {
        let section = |text: &str| serde_json::from_str::<LawSection>(text).unwrap();
        assert_eq!(law(&section("{}")), PaperLaw::default(), "no reading: the law's defaults");
        assert_eq!(law(&section(r#"{"reading": "paper2015"}"#)), PaperLaw::paper2015());
        let departed = law(&section(r#"{"reading": "paper2015", "attraction_range": "influence"}"#));
        assert_eq!(departed.attraction_range, AttractionRange::Influence, "a given option replaces the reading's");
        assert_eq!(departed.attraction_scope, AttractionScope::SameCell, "the others stay the reading's");
        assert!(serde_json::from_str::<LawSection>(r#"{"reading": "paper2014"}"#).is_err());
    }

    #[test]
    fn under_paper2015_a_basement_membrane_is_no_drag_neighbour_unless_a_scene_says_so() {
        let reading = serde_json::from_str::<LawSection>(r#"{"reading": "paper2015"}"#).unwrap();
        assert!(!wall_drag_default(&reading, "BM"));
        assert!(wall_drag_default(&reading, "P"), "a plate stays a drag neighbour");
        assert!(wall_drag_default(&LawSection::default(), "BM"), "without the reading every wall is one");
    }
}
