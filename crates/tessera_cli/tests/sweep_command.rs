//! `tessera sweep`: a grid run here, the same grid planned as a Slurm job
//! array and run task by task through its script, then collected; the two give
//! the same numbers. And every way a sweep file can be wrong.

mod common;

use std::{collections::BTreeMap, path::Path, process::Command};

use common::{SMALL_SCENE, sweep_rows, write_scene};

fn tessera(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_tessera")).args(args).output().unwrap()
}

const SWEEP: &str = r#"{
  "version": 1,
  "name": "small grid",
  "scene": "small.json",
  "sets": ["outputs.frames=null"],
  "grid": [
    {"path": "kinds.set.C.youngs_modulus", "label": "E_C", "values": [1000, 3000]},
    {"path": "protocol[1].stop.compression.strain", "values": [0.05, 0.1]}
  ]
}"#;

fn setup(dir: &Path) -> std::path::PathBuf {
    write_scene(dir, "small.json", SMALL_SCENE);
    write_scene(dir, "grid.sweep.json", SWEEP)
}

#[test]
fn a_local_sweep_and_a_slurm_plan_give_the_same_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = setup(tmp.path());
    let local = tmp.path().join("local");
    let out = tessera(&["sweep", sweep.to_str().unwrap(), "--out", local.to_str().unwrap(), "--jobs", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let local_rows = sweep_rows(&local);
    assert_eq!(local_rows.len(), 4);
    // the first axis slowest: E_C 1000, 1000, 3000, 3000
    let e: Vec<&str> = local_rows.iter().map(|r| r["E_C"].as_str()).collect();
    assert_eq!(e, ["1000", "1000", "3000", "3000"]);
    for (i, r) in local_rows.iter().enumerate() {
        assert_eq!(r["status"], "done", "{r:?}");
        assert_eq!(r["run"], format!("run_{i:03}"));
        let strain: f64 = r["wall.plate.strain"].parse().unwrap();
        let asked: f64 = r["protocol[1].stop.compression.strain"].parse().unwrap();
        // the compression stops within one step of the asked strain
        assert!(strain >= asked && strain < asked + 1e-3, "{strain} vs {asked}");
        // each run is reproducible from its own resolved scene
        let planned = std::fs::read_to_string(local.join(format!("scenes/run_{i:03}.json"))).unwrap();
        let resolved = std::fs::read_to_string(local.join(format!("runs/run_{i:03}/scene.resolved.json"))).unwrap();
        let (a, b): (serde_json::Value, serde_json::Value) =
            (serde_json::from_str(&planned).unwrap(), serde_json::from_str(&resolved).unwrap());
        assert_eq!(a, b);
    }
    // a stiffer cytoplasm pushes the plate back harder at the same strain
    let force = |r: &BTreeMap<String, String>| r["wall.plate.normal_force_N"].parse::<f64>().unwrap();
    assert!(force(&local_rows[3]) > force(&local_rows[1]));
    let sheet = tiny_skia::Pixmap::decode_png(&std::fs::read(local.join("contact_sheet.png")).unwrap()).unwrap();
    // two tiles per row (the last axis), two rows
    assert!(sheet.width() > 2 * 320 && sheet.width() < 3 * 320, "{}", sheet.width());

    // the same grid as a job array, each task run by its script as Slurm would
    let planned = tmp.path().join("planned");
    let out = tessera(&["sweep", sweep.to_str().unwrap(), "--plan", planned.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let script = std::fs::read_to_string(planned.join("sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --array=0-3"), "{script}");
    // nothing has run yet: collecting reports four missing runs
    let out = tessera(&["sweep", "--collect", planned.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("0 of 4 runs done (4 missing)"));
    for task in 0..4 {
        let status = Command::new("bash")
            .arg("sweep.sbatch")
            .current_dir(&planned)
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("TESSERA", env!("CARGO_BIN_EXE_tessera"))
            .output()
            .unwrap();
        assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    }
    let out = tessera(&["sweep", "--collect", planned.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let cluster_rows = sweep_rows(&planned);
    for (a, b) in local_rows.iter().zip(&cluster_rows) {
        for (key, value) in a {
            if key != "wall_time_s" {
                assert_eq!(value, &b[key], "{key}");
            }
        }
    }
}

#[test]
fn an_unstable_run_is_a_row_and_exit_code_3() {
    let tmp = tempfile::tempdir().unwrap();
    write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let sweep = write_scene(
        tmp.path(),
        "s.json",
        r#"{"version": 1, "scene": "small.json", "sets": ["outputs.frames=null"],
            "grid": [{"path": "numerics.max_step_fraction", "values": [0.25, 1e-9]}]}"#,
    );
    let dir = tmp.path().join("out");
    let out = tessera(&["sweep", sweep.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let r = sweep_rows(&dir);
    assert_eq!((r[0]["status"].as_str(), r[1]["status"].as_str()), ("done", "unstable"));
    assert!(r[1]["message"].contains("step"), "{}", r[1]["message"]);
}

#[test]
fn bad_sweeps_name_the_field_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let cases = [
        (r#"{"version": 1, "scene": "small.json", "grids": []}"#, "unknown field `grids`"),
        (r#"{"version": 2, "scene": "small.json"}"#, "version: 2"),
        (r#"{"version": 1, "scene": "small.json", "grid": [{"path": "seed", "values": []}]}"#, "grid[0].values"),
        (r#"{"version": 1, "scene": "nowhere.json"}"#, "nowhere.json: cannot read the scene"),
        (
            r#"{"version": 1, "scene": "small.json", "grid": [{"path": "kinds.set.C.youngs_modulus", "values": [1e3, -5]}]}"#,
            "run_001 (kinds.set.C.youngs_modulus=-5): kinds.set.C.youngs_modulus",
        ),
        (
            r#"{"version": 1, "scene": "small.json", "grid": [{"path": "walls[7].velocity", "values": [[0, 1]]}]}"#,
            "walls[7]",
        ),
    ];
    for (i, (text, expected)) in cases.iter().enumerate() {
        let sweep = write_scene(tmp.path(), &format!("bad{i}.json"), text);
        let dir = tmp.path().join(format!("out{i}"));
        let out = tessera(&["sweep", sweep.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{text}: {stderr}");
        assert!(stderr.contains(expected), "{text}: {stderr}");
        assert!(!dir.exists(), "{text}: the sweep directory was created");
    }
    // a sweep directory in use is never overwritten
    let sweep = write_scene(tmp.path(), "ok.json", r#"{"version": 1, "scene": "small.json"}"#);
    let used = tmp.path().join("used");
    std::fs::create_dir_all(&used).unwrap();
    std::fs::write(used.join("keep.txt"), "mine").unwrap();
    let out = tessera(&["sweep", sweep.to_str().unwrap(), "--plan", used.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(used.join("keep.txt")).unwrap(), "mine");
    // collecting a directory without a plan is bad input
    let out = tessera(&["sweep", "--collect", tmp.path().to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("plan.json"));
}
