//! A program of one's own built on the command: `examples/custom_cli`, a
//! crate outside the workspace with two kinds and a rule of its own, built
//! as its user would build it and run through every verb it inherits.

use std::{
    path::{Path, PathBuf},
    process::Command,
};

use serde_json::Value;

fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// Builds `examples/custom_cli` in its own target directory (the tests' cargo
/// holds the workspace's), from its own lock file, and returns the binary.
fn build() -> PathBuf {
    let crate_dir = repository().join("examples/custom_cli");
    let target = repository().join("target/custom_cli");
    let status = Command::new(env!("CARGO"))
        .args(["build", "--release", "--locked", "--manifest-path", "Cargo.toml", "--target-dir"])
        .arg(&target)
        .current_dir(&crate_dir)
        .status()
        .unwrap();
    assert!(
        status.success(),
        "cargo build of examples/custom_cli failed (after a dependency change in the workspace, bring its \
         lock file up to date: cargo tree --manifest-path examples/custom_cli/Cargo.toml)"
    );
    target.join("release/collagen_tessera")
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_program_of_ones_own_runs_its_rule_and_kinds_through_every_verb() {
    let binary = build();
    let scene = repository().join("examples/custom_cli/scene.json");
    let tmp = tempfile::tempdir().unwrap();
    let command = |args: &[&str]| Command::new(&binary).args(args).current_dir(tmp.path()).output().unwrap();

    // the schema checks the rule's parameters
    let schema: Value = serde_json::from_slice(&command(&["schema"]).stdout).unwrap();
    let variants = schema["$defs"]["RuleEntry"]["oneOf"].as_array().unwrap();
    let stiffen = variants.iter().find(|v| v["properties"]["rule"]["const"] == "stiffen").expect("stiffen");
    assert!(stiffen["properties"]["params"]["properties"]["persist"].is_object(), "{stiffen}");
    assert!(variants.iter().any(|v| v["properties"]["rule"]["const"] == "growth_division"), "the bundled rules stay");

    // check knows the program's kinds
    let checked = command(&["check", scene.to_str().unwrap()]);
    assert_eq!(checked.status.code(), Some(0), "{}", String::from_utf8_lossy(&checked.stderr));
    assert!(String::from_utf8_lossy(&checked.stdout).contains("COL          128"));

    // a run into a complete run directory
    let out = tmp.path().join("run");
    let run = command(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "2"]);
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    for file in ["metrics.csv", "walls.csv", "cells.csv", "frames.pvd", "final.png", "checkpoint.json"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["status"], "done");
    let provenance = json(&out.join("provenance.json"));
    assert_eq!(provenance["program"], "collagen_tessera");
    assert_eq!(provenance["rules"][0]["name"], "stiffen");
    assert_eq!(provenance["rules"][0]["parameters"]["persist"], 5);
    // at 10% every fibre has carried more than 2 nN for 5 runs: all stiffened
    assert_eq!(summary["particles"]["by_kind"]["COL_taut"], 128, "{}", summary["particles"]);

    // Hertz forces scale with E* (eqs 2, 7): once every fibre is taut the plate
    // force at equal compression is 3 times the rule-free block's; 5% allows
    // for the overlaps that differ between the runs after the switch
    let plain = tmp.path().join("plain");
    let unruled = command(&["run", scene.to_str().unwrap(), "--out", plain.to_str().unwrap(), "--set", "rules=[]"]);
    assert_eq!(unruled.status.code(), Some(0), "{}", String::from_utf8_lossy(&unruled.stderr));
    let force = |dir: &Path| json(&dir.join("summary.json"))["metrics"]["wall.top.force_geometric_N"].as_f64().unwrap();
    let ratio = force(&out) / force(&plain);
    assert!((ratio - 3.0).abs() < 0.15, "force ratio {ratio}");

    // a sweep planned by the program runs the program
    let sweep_file = tmp.path().join("persist.sweep.json");
    std::fs::write(
        &sweep_file,
        format!(
            r#"{{"version": 1, "name": "persist", "scene": {:?},
                "grid": [{{"path": "rules[0].params.persist", "values": [2, 8]}}]}}"#,
            scene.to_str().unwrap()
        ),
    )
    .unwrap();
    let plan = tmp.path().join("plan");
    let planned = command(&["sweep", sweep_file.to_str().unwrap(), "--plan", plan.to_str().unwrap()]);
    assert_eq!(planned.status.code(), Some(0), "{}", String::from_utf8_lossy(&planned.stderr));
    let script = std::fs::read_to_string(plan.join("sweep.sbatch")).unwrap();
    assert!(script.contains("PROGRAM=collagen_tessera\n"), "{script}");
    assert!(String::from_utf8_lossy(&planned.stderr).contains("collagen_tessera sweep --collect"));

    // a bad parameter of the program's rule names its field, as the bundled rules' do
    let bad = command(&["check", scene.to_str().unwrap(), "--set", "rules[0].params.persist=0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("rules[0].params.persist"));
}
