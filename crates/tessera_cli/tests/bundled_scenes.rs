//! Every scene bundled in `examples/` is valid: `tessera check` accepts it, so
//! each example's command starts (the long runs themselves are examples, not
//! tests, apart from those in `paper_cells.rs`).

use std::path::Path;

#[test]
fn every_bundled_scene_checks() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut scenes = Vec::new();
    for dir in [examples.clone(), examples.join("scenes")] {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "json") {
                scenes.push(path);
            }
        }
    }
    scenes.sort();
    assert!(scenes.len() >= 4, "{scenes:?}");
    for scene in &scenes {
        let report = tessera_cli::check(scene, &[], None).unwrap_or_else(|e| panic!("{}: {e}", scene.display()));
        assert!(report.contains("expected steps"), "{}: {report}", scene.display());
    }
}
