//! Every scene bundled in `examples/` is valid: `tessera check` accepts it, so
//! each example's command starts (the long runs themselves are examples, not
//! tests, apart from those in `paper_cells.rs` and `experiments.rs`); and every
//! bundled sweep (`*.sweep.json`) plans, every run's scene resolved and checked.

use std::path::Path;

#[test]
fn every_bundled_scene_checks() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let (mut scenes, mut sweeps) = (Vec::new(), Vec::new());
    for dir in [examples.clone(), examples.join("scenes")] {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            if name.ends_with(".sweep.json") {
                sweeps.push(path);
            } else if name.ends_with(".json") {
                scenes.push(path);
            }
        }
    }
    scenes.sort();
    sweeps.sort();
    assert!(scenes.len() >= 4, "{scenes:?}");
    for scene in &scenes {
        let report = tessera_cli::check(scene, &[], None).unwrap_or_else(|e| panic!("{}: {e}", scene.display()));
        assert!(report.contains("expected steps"), "{}: {report}", scene.display());
        names_the_paper_reading_or_says_why_not(scene);
    }
    let tmp = tempfile::tempdir().unwrap();
    for (i, sweep) in sweeps.iter().enumerate() {
        let dir = tmp.path().join(i.to_string());
        let options = tessera_cli::SweepOptions {
            sweep: Some(sweep.clone()),
            mode: tessera_cli::SweepMode::Plan(dir.clone()),
            jobs: 1,
            threads: 1,
            progress: tessera_cli::Progress::Quiet,
        };
        let report = tessera_cli::sweep(&options, &std::sync::atomic::AtomicBool::new(false))
            .unwrap_or_else(|e| panic!("{}: {e}", sweep.display()));
        assert!(report.runs >= 2 && dir.join("sweep.sbatch").exists(), "{}", sweep.display());
    }
}

/// A bundled scene uses the `paper2015` reading of `docs/units.md`, or its
/// description says why it departs from it.
fn names_the_paper_reading_or_says_why_not(scene: &Path) {
    let text: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(scene).unwrap()).unwrap();
    let reading = text["law"]["reading"].as_str();
    let description = text["description"].as_str().unwrap_or("");
    assert!(
        reading == Some("paper2015") || description.contains("departs from the paper2015 reading"),
        "{}: names neither the paper2015 reading nor why it departs from it",
        scene.display()
    );
}
