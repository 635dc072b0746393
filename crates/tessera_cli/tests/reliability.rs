//! What a run guarantees when things go wrong: a resume never reports forces
//! it did not measure, a checkpoint is trusted only once checked, a refused
//! resume writes nothing, signals leave a checkpoint, a run directory has one
//! writer and holds no links.

mod common;

use std::{
    fs,
    path::{Path, PathBuf},
    process::Command,
    sync::atomic::{AtomicBool, Ordering},
};

use serde_json::Value;
use sha2::{Digest, Sha256};
use tessera_cli::{RunOptions, run};

use common::{SMALL_SCENE, run_options as options, write_scene};

fn resume_in_place(dir: &Path) -> RunOptions {
    RunOptions {
        scene: None,
        out: dir.to_path_buf(),
        threads: 2,
        seed: None,
        sets: Vec::new(),
        resume: Some(dir.to_path_buf()),
        progress: tessera_cli::Progress::Quiet,
        label: None,
    }
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

/// A summary without what depends on the machine (wall time, stage times).
fn results(dir: &Path) -> Value {
    let mut s = json(&dir.join("summary.json"));
    let map = s.as_object_mut().unwrap();
    map.remove("wall_time_s");
    map.remove("stage_seconds");
    map.remove("threads");
    s
}

const TABLES: [&str; 5] = ["metrics.csv", "walls.csv", "force_displacement.csv", "cells.csv", "frames.pvd"];

fn assert_same_results(a: &Path, b: &Path) {
    assert_eq!(results(a), results(b), "summary.json");
    for file in TABLES {
        assert!(fs::read(a.join(file)).unwrap() == fs::read(b.join(file)).unwrap(), "{file} differs");
    }
    let frames = results(a)["frames"].as_u64().unwrap();
    let last = format!("frames/{:06}.vtp", frames - 1);
    assert!(fs::read(a.join(&last)).unwrap() == fs::read(b.join(&last)).unwrap(), "{last} differs");
}

fn copy_tree(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for entry in fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// Every file under `dir` with its bytes, to show that nothing changed.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.push((path.clone(), fs::read(&path).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// Class 1: resuming a finished run (the final checkpoint) measures the
/// forces it measured the first time, so it rewrites every table, frame and
/// summary metric with the same bits.
#[test]
fn resuming_a_finished_run_changes_no_result() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let first = tmp.path().join("first");
    run(&options(&scene, &first), &AtomicBool::new(false)).unwrap();
    let kept = tmp.path().join("kept");
    copy_tree(&first, &kept);
    run(&resume_in_place(&first), &AtomicBool::new(false)).unwrap();
    assert_same_results(&kept, &first);
    let forces = results(&first)["metrics"]["wall.plate.normal_force_N"].as_f64().unwrap();
    assert!(forces > 0.0, "the plate presses on the cells: {forces}");
}

/// Class 1: a run killed after the checkpoint on its first phase's last step
/// (and before the phase's end was logged) resumes into the same phase
/// metrics, tables and summary as the run that was never stopped.
#[test]
fn a_checkpoint_on_a_phase_s_last_step_resumes_into_the_same_results() {
    let tmp = tempfile::tempdir().unwrap();
    let text = SMALL_SCENE.replace(r#""checkpoint": {"steps": 300}"#, r#""checkpoint": {"steps": 400}"#);
    let scene = write_scene(tmp.path(), "small.json", &text);
    let whole = tmp.path().join("whole");
    // keep the first checkpoint (the relax phase's last step, 400) as it appears
    let saved = tmp.path().join("checkpoint_400.json");
    std::thread::scope(|s| {
        s.spawn(|| {
            let path = whole.join("checkpoint.json");
            while !path.exists() {
                std::thread::yield_now();
            }
            fs::copy(&path, &saved).unwrap();
        });
        run(&options(&scene, &whole), &AtomicBool::new(false)).unwrap();
    });
    let envelope = json(&saved);
    assert_eq!(envelope["checkpoint"]["state"]["step"], 400, "the copy caught a later checkpoint");
    assert_eq!(envelope["checkpoint"]["phase"], 0);
    // the run as a kill right after that checkpoint would have left it
    let killed = tmp.path().join("killed");
    copy_tree(&whole, &killed);
    fs::remove_file(killed.join("summary.json")).unwrap();
    fs::copy(&saved, killed.join("checkpoint.json")).unwrap();
    run(&resume_in_place(&killed), &AtomicBool::new(false)).unwrap();
    assert_same_results(&whole, &killed);
    let relax = &results(&killed)["phases"][0]["metrics"];
    assert!(relax["max_contact_force_N"].as_f64().unwrap() > 0.0, "{relax}");
}

/// An interrupted run of the small scene (its relax phase made long enough
/// to interrupt): its directory, left with a checkpoint.
fn interrupted_run(tmp: &Path, name: &str) -> PathBuf {
    let scene = write_scene(tmp, "small.json", SMALL_SCENE);
    let out = tmp.join(name);
    let flag = AtomicBool::new(false);
    let mut o = options(&scene, &out);
    o.sets = vec!["protocol[0].stop.steps=100000".into()];
    let e = std::thread::scope(|s| {
        s.spawn(|| {
            while !out.join("checkpoint.json").exists() {
                std::thread::yield_now();
            }
            flag.store(true, Ordering::SeqCst);
        });
        run(&o, &flag).unwrap_err()
    });
    assert_eq!(e.exit_code(), 1, "{e}");
    out
}

/// The checkpoint of `dir` edited by `edit` and sealed again with a valid
/// digest, as a careful forger would.
fn forge(dir: &Path, edit: impl FnOnce(&mut Value)) {
    let path = dir.join("checkpoint.json");
    let mut envelope = json(&path);
    edit(&mut envelope["checkpoint"]);
    let body = serde_json::to_string(&envelope["checkpoint"]).unwrap();
    let digest: String = Sha256::digest(body.as_bytes()).iter().map(|b| format!("{b:02x}")).collect();
    let text = format!(
        "{{\"format\":{},\"version\":{},\"sha256\":\"{digest}\",\"checkpoint\":{body}}}",
        envelope["format"], envelope["version"]
    );
    fs::write(&path, text).unwrap();
}

/// Class 2: a damaged checkpoint, or a forged one whose values are out of
/// range or not the scene's, is refused with exit 2, naming the field, and
/// the run directory is left exactly as it was.
#[test]
fn checkpoints_are_checked_before_they_are_trusted() {
    let tmp = tempfile::tempdir().unwrap();
    let original = interrupted_run(tmp.path(), "run");
    type Edit = Box<dyn FnOnce(&mut Value)>;
    let cases: Vec<(&str, Edit, &str)> = vec![
        ("unknown key", Box::new(|c| rename_key(&mut c["state"]["particles"][0], "cell", "cmll")), "cmll"),
        ("wall kind", Box::new(|c| c["state"]["walls"][0]["kind"] = 99.into()), "walls[0]"),
        ("zero dt", Box::new(|c| c["state"]["dt"] = 0.0.into()), "dt"),
        ("phase 99", Box::new(|c| c["phase"] = 99.into()), "checkpoint.phase"),
        ("last step", Box::new(|c| c["state"]["step"] = u64::MAX.into()), "state.step"),
        ("no particles", Box::new(|c| c["state"]["particles"] = Value::Array(vec![])), "particles"),
        ("negative radius", Box::new(|c| c["state"]["particles"][3]["radius"] = (-1e-6).into()), "particles[3].radius"),
        (
            "duplicate id",
            Box::new(|c| c["state"]["particles"][1]["id"] = c["state"]["particles"][0]["id"].clone()),
            "appears twice",
        ),
        ("zero normal", Box::new(|c| c["state"]["walls"][1]["normal"] = serde_json::json!([0.0, 0.0])), "walls[1]"),
        ("a wall less", Box::new(|c| c["state"]["walls"].as_array_mut().unwrap().truncate(1)), "walls"),
        ("frame outside", Box::new(|c| c["frames"][0][1] = "../../x.vtp".into()), "frames[0]"),
        ("rows", Box::new(|c| c["metrics_rows"] = 1_000_000.into()), "fewer rows"),
        ("scene", Box::new(|c| c["scene_sha256"] = "00".into()), "different scene"),
        ("negative time", Box::new(|c| c["state"]["time"] = (-1.0).into()), "time"),
    ];
    for (name, edit, needle) in cases {
        let dir = tmp.path().join(name.replace(' ', "_"));
        copy_tree(&original, &dir);
        forge(&dir, edit);
        let before = snapshot(&dir);
        let e = run(&resume_in_place(&dir), &AtomicBool::new(false)).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{name}: {e}");
        let message = e.to_string();
        assert!(message.starts_with("--resume") && message.contains(needle), "{name}: `{needle}` not in: {message}");
        assert!(snapshot(&dir) == before, "{name}: the refused resume changed the run directory");
    }
    // a bit flipped without sealing the checkpoint again
    let dir = tmp.path().join("flipped");
    copy_tree(&original, &dir);
    let path = dir.join("checkpoint.json");
    let text = fs::read_to_string(&path).unwrap().replacen("\"cell\":", "\"cmll\":", 1);
    fs::write(&path, text).unwrap();
    let e = run(&resume_in_place(&dir), &AtomicBool::new(false)).unwrap_err();
    assert!(e.exit_code() == 2 && e.to_string().contains("sha256"), "{e}");
    // the untouched checkpoint resumes
    run(&resume_in_place(&original), &AtomicBool::new(false)).unwrap();
}

fn rename_key(object: &mut Value, from: &str, to: &str) {
    let map = object.as_object_mut().unwrap();
    let value = map.remove(from).unwrap();
    map.insert(to.to_string(), value);
}

/// Class 3: a resume refused into a new directory creates nothing there.
#[test]
fn a_refused_resume_into_a_new_directory_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let old = interrupted_run(tmp.path(), "old");
    forge(&old, |c| c["state"]["dt"] = (-1.0).into());
    let new = tmp.path().join("new");
    let mut o = resume_in_place(&old);
    o.out = new.clone();
    let e = run(&o, &AtomicBool::new(false)).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(!new.exists(), "the refused resume made {}", new.display());
}

/// Class 3: a resume into a new directory never shows `done` before it is:
/// the old summary is not copied.
#[test]
fn a_resume_into_a_new_directory_copies_no_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let old = interrupted_run(tmp.path(), "old");
    let new = tmp.path().join("new");
    let flag = AtomicBool::new(true);
    let mut o = resume_in_place(&old);
    o.out = new.clone();
    // interrupted at once: the new directory's summary is its own
    assert_eq!(run(&o, &flag).unwrap_err().exit_code(), 1);
    assert_eq!(json(&new.join("summary.json"))["status"], "interrupted");
    run(&resume_in_place(&new), &AtomicBool::new(false)).unwrap();
    assert_eq!(json(&new.join("summary.json"))["status"], "done");
}

fn tessera() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tessera"))
}

/// Classes 4 and 5: SIGTERM (a Slurm time limit) and SIGHUP end a run as
/// Ctrl-C does, with a checkpoint, a summary and exit 1; the hint it prints,
/// `tessera run --resume DIR`, is enough to finish the run, `--set` flags
/// and all.
#[test]
fn sigterm_and_sighup_leave_a_checkpoint_and_the_hint_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    for signal in ["TERM", "HUP", "INT"] {
        let out = tmp.path().join(signal);
        let child = tessera()
            .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .args(["--set", "protocol[0].stop.steps=20000", "--threads", "1"])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        while !out.join("checkpoint.json").exists() {
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let kill = Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().unwrap();
        assert!(kill.success());
        let result = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&result.stderr).to_string();
        assert_eq!(result.status.code(), Some(1), "SIG{signal}: {stderr}");
        assert_eq!(json(&out.join("summary.json"))["status"], "interrupted", "SIG{signal}");
        let hint = stderr.split('`').nth(1).unwrap_or_else(|| panic!("no hint in: {stderr}"));
        assert_eq!(hint, format!("tessera run --resume {}", out.display()));
        let resumed = tessera().args(hint.split(' ').skip(1)).output().unwrap();
        assert_eq!(resumed.status.code(), Some(0), "{}", String::from_utf8_lossy(&resumed.stderr));
        let s = json(&out.join("summary.json"));
        assert_eq!(s["status"], "done");
        assert_eq!(s["phases"][0]["end_step"], 20000, "the resumed run kept --set");
    }
}

/// Class 6: a run directory has one writer. A directory another process has
/// locked is refused, whether the run is new or a resume in place.
#[test]
fn a_locked_run_directory_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let empty = tmp.path().join("empty");
    fs::create_dir(&empty).unwrap();
    let lock = fs::File::create(empty.join(".tessera.lock")).unwrap();
    lock.lock().unwrap();
    let out = tessera().args(["run", scene.to_str().unwrap(), "--out", empty.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("another tessera run is writing"));
    drop(lock);

    let old = interrupted_run(tmp.path(), "old");
    let held = fs::OpenOptions::new().write(true).open(old.join(".tessera.lock")).unwrap();
    held.lock().unwrap();
    let before = snapshot(&old);
    let e = run(&resume_in_place(&old), &AtomicBool::new(false)).unwrap_err();
    assert!(e.exit_code() == 2 && e.to_string().contains("another tessera run"), "{e}");
    assert!(snapshot(&old) == before);
    // nor is a directory another run writes copied into a new one
    let new = tmp.path().join("new");
    let mut o = resume_in_place(&old);
    o.out = new.clone();
    let e = run(&o, &AtomicBool::new(false)).unwrap_err();
    assert!(e.exit_code() == 2 && e.to_string().starts_with("--resume"), "{e}");
    assert!(!new.exists());
}

/// Class 9: a run directory holding a link is not resumed, in place or into
/// a new directory, and what the link points to is neither read nor copied.
#[cfg(unix)]
#[test]
fn a_run_directory_with_a_link_is_not_resumed() {
    let tmp = tempfile::tempdir().unwrap();
    let secret = tmp.path().join("secret.txt");
    fs::write(&secret, "not yours").unwrap();
    for (link, target) in [("notes.txt", secret.clone()), ("frames/loop", tmp.path().to_path_buf())] {
        let old = interrupted_run(tmp.path(), &format!("old_{}", link.replace('/', "_")));
        std::os::unix::fs::symlink(&target, old.join(link)).unwrap();
        let new = tmp.path().join(format!("new_{}", link.replace('/', "_")));
        let mut o = resume_in_place(&old);
        o.out = new.clone();
        let e = run(&o, &AtomicBool::new(false)).unwrap_err();
        assert!(e.exit_code() == 2 && e.to_string().contains("symbolic link"), "{e}");
        assert!(!new.exists());
        let e = run(&resume_in_place(&old), &AtomicBool::new(false)).unwrap_err();
        assert!(e.exit_code() == 2 && e.to_string().contains("symbolic link"), "{e}");
    }
    assert_eq!(fs::read_to_string(&secret).unwrap(), "not yours");
}

/// Class 15: an `--out` that is a file is bad input (exit 2), and the file
/// is left as it was.
#[test]
fn an_out_that_is_a_file_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let file = tmp.path().join("README.md");
    fs::write(&file, "mine").unwrap();
    let e = run(&options(&scene, &file), &AtomicBool::new(false)).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert_eq!(fs::read_to_string(&file).unwrap(), "mine");
}

/// Class 14: a run expected to take more than `numerics.max_steps` (1e10 by
/// default) or never to stop is refused by `check` and by `run`, naming the
/// limit, before anything is written; raising the limit lets it through.
#[test]
fn endless_runs_are_refused_unless_asked() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let s = scene.to_str().unwrap();
    let cases = [
        ("protocol[1].walls.plate=[0,-3e-11]", "numerics.max_steps"),
        ("kinds.set.C.mass=1e-36", "numerics.max_steps"),
        ("numerics.time_step.dt=1e-300", "numerics.max_steps"),
        ("protocol[0].stop={\"steps\":10000000000000000000}", "numerics.max_steps"),
        ("protocol[0].stop={\"time\":1e300}", "numerics.max_steps"),
    ];
    for (set, needle) in cases {
        for verb in ["check", "run"] {
            let out = tmp.path().join("out");
            let mut args = vec![verb, s, "--set", set];
            if verb == "run" {
                args.extend(["--out", out.to_str().unwrap()]);
            }
            let result = tessera().args(&args).output().unwrap();
            let stderr = String::from_utf8_lossy(&result.stderr);
            assert_eq!(result.status.code(), Some(2), "{verb} --set {set}: {stderr}");
            assert!(stderr.contains(needle), "{verb} --set {set}: {stderr}");
            assert!(!out.exists(), "{verb} --set {set} wrote {}", out.display());
        }
    }
    let raised =
        tessera().args(["check", s, "--set", cases[0].0, "--set", "numerics.max_steps=1e15"]).output().unwrap();
    assert_eq!(raised.status.code(), Some(2), "max_steps is an integer");
    let raised = tessera()
        .args(["check", s, "--set", cases[0].0, "--set", "numerics.max_steps=1000000000000000"])
        .output()
        .unwrap();
    assert_eq!(raised.status.code(), Some(0), "{}", String::from_utf8_lossy(&raised.stderr));
    let report = String::from_utf8_lossy(&raised.stdout);
    assert!(report.contains("wall time estimate: about"), "{report}");
}

/// Every file of a run directory that is text, for a look for NaN and inf.
fn text_files(dir: &Path) -> Vec<(PathBuf, String)> {
    snapshot(dir).into_iter().filter_map(|(p, bytes)| String::from_utf8(bytes).ok().map(|t| (p, t))).collect()
}

/// Class 12: a result that is not finite, or a phase stop that overshoots
/// its target, ends the run as unstable (exit 3) with the quantity named;
/// no file it leaves holds NaN or inf, and no summary says `done`.
#[test]
fn results_that_are_not_finite_end_the_run_and_are_never_written() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let cases = [
        ("particles[0].position=[1e300,0]", 3, "is not finite"),
        ("particles[0].velocity=[1e300,0]", 3, "is not finite"),
        ("protocol[1].walls.plate=[0,-1e300]", 3, "past its target"),
        ("protocol[0].mass_scale=1e-300", 2, "protocol[0].mass_scale"),
    ];
    for (k, (set, code, needle)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("run{k}"));
        let result =
            tessera().args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--set", set]).output();
        let result = result.unwrap();
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(*code), "--set {set}: {stderr}");
        assert!(stderr.contains(needle), "--set {set}: {stderr}");
        if out.exists() {
            for (path, text) in text_files(&out) {
                for token in ["NaN", "inf"] {
                    let words = text.split(|c: char| !c.is_ascii_alphanumeric());
                    assert!(!words.clone().any(|w| w == token), "--set {set}: {} holds {token}", path.display());
                }
            }
            let summary = out.join("summary.json");
            if summary.exists() {
                let s = json(&summary);
                assert_ne!(s["status"], "done", "--set {set}");
                let nulls = |v: &Value| v.as_object().is_some_and(|m| m.values().any(Value::is_null));
                assert!(!nulls(&s["metrics"]), "--set {set}: a metric is null: {}", s["metrics"]);
            }
        }
    }
}

/// Class 13: a key given twice in one object of a scene, a `--set` value or
/// a sweep file is refused (exit 2) with the key's path, where JSON readers
/// commonly keep the last.
#[test]
fn duplicate_keys_are_refused_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let twice = SMALL_SCENE.replace(r#""dimension": 2,"#, r#""dimension": 2, "dimension": 3,"#);
    let scene = write_scene(tmp.path(), "twice.json", &twice);
    let out = tessera().args(["check", scene.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("dimension: appears twice"));
    let nested = SMALL_SCENE.replace(r#""name": "plate","#, r#""name": "plate", "name": "top","#);
    let scene = write_scene(tmp.path(), "nested.json", &nested);
    let out = tessera().args(["check", scene.to_str().unwrap()]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("walls[1].name: appears twice"));

    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let out = tessera()
        .args(["check", scene.to_str().unwrap(), "--set", r#"law={"reading":"paper2015","reading":"x"}"#])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("reading: appears twice"));

    let sweep = tmp.path().join("sweep.json");
    let text =
        format!(r#"{{"version": 1, "name": "s", "name": "t", "scene": "{}", "seeds": [1, 2]}}"#, scene.display());
    fs::write(&sweep, text).unwrap();
    let plan = tmp.path().join("plan");
    let out = tessera().args(["sweep", sweep.to_str().unwrap(), "--plan", plan.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("name: appears twice"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Class 7: a sweep axis (or fixed override) over `seed`, which each run's
/// own seed would replace, is refused, pointing to `seeds`.
#[test]
fn a_sweep_over_seed_is_refused_for_seeds() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    for body in [r#""grid": [{"path": "seed", "values": [1, 2, 3]}]"#, r#""sets": ["seed=4"]"#] {
        let sweep = tmp.path().join("sweep.json");
        fs::write(&sweep, format!(r#"{{"version": 1, "scene": "{}", {body}}}"#, scene.display())).unwrap();
        let plan = tmp.path().join("plan");
        let out = tessera().args(["sweep", sweep.to_str().unwrap(), "--plan", plan.to_str().unwrap()]).output();
        let out = out.unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("`seeds`"), "{stderr}");
        assert!(!plan.exists());
    }
}

/// Class 8: nothing from a sweep file reaches `sweep.sbatch` but values of
/// the forms Slurm reads. A name with a newline is refused, and so are Slurm
/// settings that are not times, sizes or counts; the `#SBATCH` lines come
/// first, where sbatch reads them; the script, run by hand, runs its task,
/// and run again leaves a finished run as it is.
#[test]
fn nothing_from_a_sweep_file_runs_in_its_script() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let bad = [
        (r#""name": "x\ntouch /tmp/owned""#, "name"),
        (r#""name": "ok", "slurm": {"time": "1:00\ntouch x"}"#, "slurm.time"),
        (r#""name": "ok", "slurm": {"mem": "4G; touch x"}"#, "slurm.mem"),
        (r#""name": "ok", "slurm": {"signal_lead_s": 0}"#, "slurm.signal_lead_s"),
    ];
    for (k, (fields, needle)) in bad.iter().enumerate() {
        let sweep = tmp.path().join(format!("bad{k}.json"));
        fs::write(&sweep, format!(r#"{{"version": 1, "scene": "{}", {fields}}}"#, scene.display())).unwrap();
        let plan = tmp.path().join(format!("plan{k}"));
        let out = tessera().args(["sweep", sweep.to_str().unwrap(), "--plan", plan.to_str().unwrap()]).output();
        let out = out.unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{fields}: {stderr}");
        assert!(stderr.contains(needle), "{fields}: {stderr}");
    }
    let sweep = tmp.path().join("good.json");
    let slurm = r#""slurm": {"time": "2-00:00:00", "mem": "8G", "signal_lead_s": 120}"#;
    let text =
        format!(r#"{{"version": 1, "name": "it's $(x)", "scene": "{}", "seeds": [7], {slurm}}}"#, scene.display());
    fs::write(&sweep, text).unwrap();
    let plan = tmp.path().join("plan");
    let out = tessera().args(["sweep", sweep.to_str().unwrap(), "--plan", plan.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let script = fs::read_to_string(plan.join("sweep.sbatch")).unwrap();
    let lines: Vec<&str> = script.lines().collect();
    let first_command = lines.iter().skip(1).position(|l| !l.starts_with('#')).unwrap() + 1;
    let last_sbatch = lines.iter().rposition(|l| l.starts_with("#SBATCH")).unwrap();
    assert!(last_sbatch < first_command, "an #SBATCH line after a command is ignored:\n{script}");
    for wanted in ["#SBATCH --time=2-00:00:00", "#SBATCH --mem=8G", "#SBATCH --signal=B:TERM@120"] {
        assert!(lines.contains(&wanted), "{wanted} missing:\n{script}");
    }
    let by_hand = || {
        Command::new("bash")
            .arg("sweep.sbatch")
            .current_dir(&plan)
            .env("SLURM_ARRAY_TASK_ID", "0")
            .env("TESSERA", env!("CARGO_BIN_EXE_tessera"))
            .output()
            .unwrap()
    };
    let first = by_hand();
    assert_eq!(first.status.code(), Some(0), "{}", String::from_utf8_lossy(&first.stderr));
    assert_eq!(json(&plan.join("runs/run_000/summary.json"))["status"], "done");
    let again = by_hand();
    assert_eq!(again.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&again.stdout).contains("run_000 is done"));
}

/// Class 10: a rule that makes particles without bound (a growth rate of
/// 1e300) ends the run as unstable when it passes `numerics.max_particles`
/// (or half the memory available), naming the count, instead of running
/// the machine out of memory; a scene too large for the memory is refused
/// before it is built.
#[test]
fn runaway_growth_and_scenes_past_the_memory_end_with_the_count_named() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/round_cell.json");
    let out = tmp.path().join("grown");
    let result = tessera()
        .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"])
        .args(["--set", "rules[0].params.rate=1e300", "--set", r#"rules[0].params.targets={"C":100000000,"N":37}"#])
        .args(["--set", "numerics.max_particles=4000", "--set", "outputs.frames=null"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("grew to") && stderr.contains("numerics.max_particles = 4000"), "{stderr}");
    assert_eq!(json(&out.join("summary.json"))["status"], "unstable");

    let small = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let too_many =
        tessera().args(["check", small.to_str().unwrap(), "--set", "numerics.max_particles=0"]).output().unwrap();
    assert_eq!(too_many.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&too_many.stderr).contains("numerics.max_particles"));
}

/// Class 15: two phases with one name (which would share
/// `images/<phase>.png` and the summary's phase metrics) are refused, and a
/// builder that fails only once resampled names the resolution.
#[test]
fn phase_names_are_unique_and_a_resampled_builder_names_the_resolution() {
    let tmp = tempfile::tempdir().unwrap();
    let small = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let twice = tessera().args(["check", small.to_str().unwrap(), "--set", r#"protocol[1].name="relax""#]).output();
    let twice = twice.unwrap();
    assert_eq!(twice.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&twice.stderr).contains("protocol[1].name: is protocol[0]'s name too"));
    let fig8 = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/round_cell_compression_fig8.json");
    let coarse = tessera().args(["check", fig8.to_str().unwrap(), "--set", "numerics.resolution=1e-9"]).output();
    let coarse = coarse.unwrap();
    assert_eq!(coarse.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&coarse.stderr).contains("numerics.resolution = 0.000000001"));
}

/// Class 15: a checkpoint names its scene by digest, so a long description
/// is not copied into every checkpoint (it stays in `scene.resolved.json`).
#[test]
fn a_checkpoint_does_not_copy_the_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let description = "a long description ".repeat(20_000);
    let text =
        SMALL_SCENE.replace(r#""name": "small","#, &format!(r#""name": "small", "description": "{description}","#));
    let scene = write_scene(tmp.path(), "small.json", &text);
    let out = tmp.path().join("run");
    run(&options(&scene, &out), &AtomicBool::new(false)).unwrap();
    let checkpoint = fs::read_to_string(out.join("checkpoint.json")).unwrap();
    assert!(!checkpoint.contains("a long description"));
    assert!(fs::read_to_string(out.join("scene.resolved.json")).unwrap().contains(&description));
    run(&resume_in_place(&out), &AtomicBool::new(false)).unwrap();
}
