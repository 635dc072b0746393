//! A pair law of one's own from a scene file: the command generic over the
//! law, the law owning its `law` section and its pair overrides.

use std::sync::atomic::AtomicBool;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use tessera_cli::{RunOptions, Tessera};
use tessera_core::{KindParams, ParameterError, Real};
use tessera_mechanics::{PairLaw, PairSpec, law::Pairing};
use tessera_scene::SceneLaw;

/// A linear repulsion: `F = -k alpha` in overlap, nothing apart.
#[derive(Clone, Debug)]
struct Linear {
    stiffness: Real,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Spring {
    stiffness: Real,
}

/// The law's pair overrides, as a scene writes them beside `kinds`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct SpringOverride {
    /// Replaces the pair's spring, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    stiffness: Option<Real>,
}

/// The law's `law` section.
#[derive(Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct LinearSection {
    /// Every pair's spring, N/m.
    stiffness: Real,
}

impl PairLaw for Linear {
    type Coefficients = Spring;
    type Override = SpringOverride;

    fn name(&self) -> &'static str {
        "linear"
    }

    fn parameters(&self) -> serde_json::Value {
        serde_json::json!({"stiffness": self.stiffness})
    }

    fn mix(&self, _: &KindParams, _: &KindParams, _: Pairing) -> Result<Spring, ParameterError> {
        Ok(Spring { stiffness: self.stiffness })
    }

    fn apply_override(&self, c: &mut Spring, o: &SpringOverride, _: &str) -> Result<(), ParameterError> {
        if let Some(k) = o.stiffness {
            c.stiffness = k;
        }
        Ok(())
    }

    fn range(&self, _: &Spring) -> Real {
        0.0
    }

    fn force(&self, c: &Spring, alpha: Real, _: Real) -> Real {
        if alpha > 0.0 { -c.stiffness * alpha } else { 0.0 }
    }

    fn stiffness(&self, c: &Spring, alpha: Real, _: Real) -> Real {
        if alpha > 0.0 { c.stiffness } else { 0.0 }
    }

    fn max_stiffness(&self, c: &Spring, _: Real, _: Real) -> Real {
        c.stiffness
    }

    fn potential(&self, c: &Spring, alpha: Real, _: Real) -> Real {
        if alpha > 0.0 { 0.5 * c.stiffness * alpha * alpha } else { 0.0 }
    }
}

impl SceneLaw for Linear {
    type Section = LinearSection;

    fn from_section(section: &LinearSection) -> Self {
        Linear { stiffness: section.stiffness }
    }

    fn table1() -> Vec<PairSpec<SpringOverride>> {
        Vec::new()
    }
}

/// Two C-C particles and, far away, a C-N pair, each 0.1 um into each other.
const SCENE: &str = r#"{
  "version": 1, "dimension": 2, "length_unit": "um",
  "law": {"stiffness": 1e-3},
  "interactions": {"base": "none", "pairs": [{"kinds": ["C", "C"]}, {"kinds": ["C", "N"], "stiffness": 3e-3}]},
  "particles": [
    {"kind": "C", "position": [0, 0]}, {"kind": "C", "position": [0.4, 0]},
    {"kind": "C", "position": [20, 0]}, {"kind": "N", "position": [20.4, 0]}
  ],
  "numerics": {"time_step": {"dt": 1e-12}},
  "protocol": [{"name": "touch", "stop": {"steps": 1}}]
}"#;

#[test]
fn a_law_of_ones_own_reads_its_section_and_overrides_from_the_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("scene.json");
    std::fs::write(&scene, SCENE).unwrap();
    let command = Tessera::<Linear>::with_law();
    let options = |out: &str, sets: &[&str]| RunOptions {
        scene: Some(scene.clone()),
        out: tmp.path().join(out),
        threads: 1,
        seed: None,
        sets: sets.iter().map(|s| s.to_string()).collect(),
        resume: None,
        progress: tessera_cli::Progress::Quiet,
        label: None,
    };
    command.run(&options("run", &[]), &AtomicBool::new(false)).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("run/summary.json")).unwrap()).unwrap();
    // F = k alpha, alpha = 0.25 + 0.25 - 0.4 um: 1e-10 N for C-C, 3e-10 N for
    // the overridden C-N; one step of 1e-12 s moves nothing measurable
    let largest = summary["metrics"]["max_contact_force_N"].as_f64().unwrap();
    assert!((largest / 3e-10 - 1.0).abs() < 1e-6, "{largest}");
    let provenance: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("run/provenance.json")).unwrap()).unwrap();
    assert_eq!(provenance["simulation"]["law"]["name"], "linear", "{}", provenance["simulation"]["law"]);

    // the law's own fields are its to check: the paper's are unknown to it
    let e = command.run(&options("bad_law", &[r#"law={"reading": "paper2015"}"#]), &AtomicBool::new(false));
    let e = e.unwrap_err().to_string();
    assert!(e.starts_with("law.reading: unknown field `reading`"), "{e}");
    let e = command.run(
        &options("bad_pair", &[r#"interactions.pairs[1]={"kinds": ["C", "N"], "influence_radius": 1e-6}"#]),
        &AtomicBool::new(false),
    );
    let e = e.unwrap_err().to_string();
    assert!(e.starts_with("interactions.pairs[1].influence_radius: unknown field `influence_radius`"), "{e}");

    // its schema describes its section and overrides
    let schema = command.schema();
    assert!(schema["properties"]["law"]["properties"]["stiffness"].is_object(), "{}", schema["properties"]["law"]);
    assert!(schema["$defs"]["PairEntry"]["properties"]["stiffness"].is_object());
    assert!(schema["$defs"]["PairEntry"]["properties"]["influence_radius"].is_null());
}
