//! `tessera check` warns before the traps a scene can fall into that are not
//! errors: a unit slip that makes a run of billions of steps or of particles
//! that never meet, and kinds whose step is far below the bundled scenes'.
//! The bundled scene itself draws no warning.

use std::path::{Path, PathBuf};

fn bundled() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes/round_cell_compression.json")
}

fn warnings(scene: &Path, sets: &[&str]) -> Vec<String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let report = tessera_cli::check(scene, &sets, None).unwrap_or_else(|e| panic!("{e}"));
    report.lines().filter(|l| l.starts_with("warning: ")).map(String::from).collect()
}

#[test]
fn the_bundled_scene_draws_no_warning() {
    assert_eq!(warnings(&bundled(), &[]), Vec::<String>::new());
}

#[test]
fn a_speed_in_m_per_s_in_a_micrometre_scene_is_warned_of() {
    // 25 um/s written as 2.5e-5: a million times slower, 4.9e9 steps (under the 1e10 refusal)
    let w = warnings(&bundled(), &["protocol[1].walls.plate=[0,-2.5e-5]"]);
    assert!(w.iter().any(|l| l.contains("steps expected") && l.contains("more than 1e8")), "{w:?}");
    assert!(w.iter().any(|l| l.contains("protocol[1].walls.plate: a wall speed of 2.500e-11 m/s")), "{w:?}");
}

#[test]
fn a_micrometre_scene_read_in_metres_is_warned_of() {
    // and the plate's 25 um/s read as 25 m/s
    let w = warnings(&bundled(), &["length_unit=\"m\""]);
    assert!(w.iter().any(|l| l.contains("neighbour entries: 0")), "{w:?}");
    assert!(w.iter().any(|l| l.contains("the particles span 1.5") && l.contains("\"m\"")), "{w:?}");
    assert!(w.iter().any(|l| l.contains("a wall speed of 2.500e1 m/s")), "{w:?}");
}

#[test]
fn kinds_with_a_step_far_below_the_bundled_ones_say_why() {
    // the default kinds: the paper's base values, with beta = 5e-2 kg/s, 25 times the bundled 2e-3
    let w = warnings(&bundled(), &["kinds={}"]);
    let step = w.iter().find(|l| l.contains("the critical step")).unwrap_or_else(|| panic!("{w:?}"));
    assert!(step.contains("25 times below") && step.contains("M beta = 5.000e-2 kg/s (bundled 2.000e-3)"), "{step}");
    assert!(step.contains("set by the M-M pair"), "{step}");
}
