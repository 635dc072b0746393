//! `tessera run` as a batch system keeps its log: standard error is a file,
//! not a terminal, so the run writes plain progress lines (no colour codes),
//! JSON lines with `--log-format json`, and nothing with `--quiet`.

mod common;

use std::process::Command;

use common::{SMALL_SCENE, write_scene};

/// Runs the small scene with standard error captured (a pipe, as a batch
/// log is a file) and returns what it wrote there. Lines are asked for every
/// microsecond, so that each check of the clock (every 64 steps) writes one.
fn run_logged(flags: &[&str]) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let out = tmp.path().join("run");
    let output = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"])
        .args(["--progress-every", "0.000001"])
        .args(flags)
        .output()
        .unwrap();
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert_eq!(output.status.code(), Some(0), "{stderr}");
    stderr
}

#[test]
fn a_batch_log_gets_plain_progress_lines() {
    let log = run_logged(&[]);
    assert!(!log.contains('\u{1b}'), "no colour codes in a file:\n{log}");
    let lines: Vec<&str> = log.lines().collect();
    // a timestamped line for the start, each phase and the progress, then the closing line
    for line in &lines[..lines.len() - 1] {
        assert!(line.starts_with("20") && line.contains(" INFO tessera::progress: "), "{line}");
    }
    assert!(lines.iter().any(|l| l.contains("phase relax starts at step 0")), "{log}");
    assert!(lines.iter().any(|l| l.contains("phase compress starts at step 400")), "{log}");
    let compressing: Vec<&&str> = lines.iter().filter(|l| l.contains("phase compress, step ")).collect();
    assert!(!compressing.is_empty(), "{log}");
    for line in compressing {
        for part in ["strain ", "steps/s", " left", "t = "] {
            assert!(line.contains(part), "a progress line says {part:?}: {line}");
        }
    }
    assert!(lines[lines.len() - 1].starts_with("done: "), "{log}");
}

#[test]
fn json_lines_carry_the_progress_as_fields() {
    let log = run_logged(&["--log-format", "json"]);
    let events: Vec<serde_json::Value> =
        log.lines().map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"))).collect();
    let progress: Vec<&serde_json::Value> =
        events.iter().filter(|e| e["fields"]["message"] == "progress").map(|e| &e["fields"]).collect();
    assert!(!progress.is_empty(), "{log}");
    for fields in &progress {
        for key in ["phase", "step", "expected_steps", "time_s", "steps_per_s"] {
            assert!(!fields[key].is_null(), "{key} in {fields}");
        }
    }
    // the compression's strain rises to its target, 0.1 (the closing step overshoots by less than 1%)
    let strains: Vec<f64> = progress.iter().filter_map(|f| f["strain"].as_f64()).collect();
    assert!(strains.windows(2).all(|w| w[1] >= w[0]) && strains.iter().all(|&s| s < 0.101), "{strains:?}");
    assert!(events.last().unwrap()["fields"]["message"].as_str().unwrap().starts_with("done: "));
}

#[test]
fn quiet_writes_nothing_on_success() {
    assert_eq!(run_logged(&["--quiet"]), "");
}
