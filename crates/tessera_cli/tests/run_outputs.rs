//! `tessera run` end to end: the run directory's files, read back by VTK's own
//! reader; resume after an interruption equal to the uninterrupted run, bit for
//! bit; exit codes of the binary.

mod common;

use std::{
    path::Path,
    process::Command,
    sync::atomic::{AtomicBool, Ordering},
};

use serde_json::Value;
use tessera_cli::{RunOptions, run};

use common::{SMALL_SCENE, run_options as options, write_scene};

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn run_directory_is_complete_and_vtk_reads_its_frames() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let out = tmp.path().join("run");
    run(&options(&scene, &out), &AtomicBool::new(false)).unwrap();
    for file in [
        "scene.resolved.json",
        "provenance.json",
        "summary.json",
        "frames.pvd",
        "metrics.csv",
        "walls.csv",
        "force_displacement.csv",
        "force_displacement.svg",
        "cells.csv",
        "final.png",
        "images/000000.png",
        "checkpoint.json",
        "frames/000000.vtp",
    ] {
        assert!(out.join(file).is_file(), "{file} is missing");
    }
    let s = summary(&out);
    assert_eq!(s["status"], "done");
    assert_eq!(s["particles"]["total"], 65);
    assert_eq!(s["particles"]["by_kind"]["C"], 65);
    for key in ["steps", "dt_s", "sim_time_s", "wall_time_s"] {
        assert!(s[key].as_f64().is_some_and(|v| v > 0.0), "summary.{key}");
    }
    assert!(s["metrics"]["wall.plate.strain"].as_f64().is_some_and(|e| (0.1..0.101).contains(&e)));
    // one cell (the lattice's), no membrane: nothing can seep
    assert_eq!((s["metrics"]["cells"].as_f64(), s["metrics"]["seepage"].as_f64()), (Some(1.0), Some(0.0)));
    let cells = tessera_io::Table::read(
        &out.join("cells.csv"),
        &[
            "time_s",
            "step",
            "cell",
            "n_M",
            "n_C",
            "n_NM",
            "n_N",
            "n_P",
            "n_BM",
            "centroid_x_m",
            "centroid_y_m",
            "centroid_z_m",
            "area_m2",
            "aspect_ratio",
            "height_m",
            "bm_contact_length_m",
            "seepage",
            "membrane_strain",
            "width_m",
        ],
    )
    .unwrap();
    assert_eq!(cells.len() as u64, s["frames"].as_u64().unwrap(), "one row per cell and frame");
    assert!(cells.rows().iter().all(|r| r[4] == "64"), "the lattice's 64 C (the 65th particle is in no cell)");
    let resolved: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("scene.resolved.json")).unwrap()).unwrap();
    assert_eq!(resolved["length_unit"], "m", "the resolved scene is in SI");

    // VTK's reader finds what we wrote
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_frames.py");
    let py = Command::new("python3").arg(&script).arg(&out).output().expect("python3 must be installed");
    assert!(
        py.status.success(),
        "VTK reader failed (is the `vtk` Python package installed?): {}",
        String::from_utf8_lossy(&py.stderr)
    );
    let vtk: Vec<Value> = serde_json::from_slice(&py.stdout).unwrap();
    assert_eq!(vtk.len(), s["frames"].as_u64().unwrap() as usize);
    let pvd = std::fs::read_to_string(out.join("frames.pvd")).unwrap();
    for (k, frame) in vtk.iter().enumerate() {
        let ours =
            tessera_io::read_vtp(&std::fs::read_to_string(out.join(format!("frames/{k:06}.vtp"))).unwrap()).unwrap();
        assert_eq!(frame["points"], 65);
        assert_eq!(frame["verts"], 65);
        let ids: Vec<u64> = frame["id"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
        assert_eq!(ids, ours.id);
        // sums of f64 in another order: agreement to 1e-12 relative
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300);
        assert!(close(frame["radius_sum"].as_f64().unwrap(), ours.radius.iter().sum()));
        assert!(close(frame["x_sum"].as_f64().unwrap(), ours.position.iter().map(|p| p[0]).sum()));
        assert!(close(frame["y_sum"].as_f64().unwrap(), ours.position.iter().map(|p| p[1]).sum()));
        for name in ["id", "kind", "cell_id", "radius", "velocity", "force", "contact_force"] {
            assert!(frame["arrays"].as_array().unwrap().iter().any(|a| a == name), "frame {k}: no {name}");
        }
        assert!(pvd.contains(&format!("file=\"frames/{k:06}.vtp\"")));
        // a frame names its kinds and holds its time (VTK prints the time to 6 digits)
        let fields = &frame["fields"];
        assert_eq!(fields["kind_names"], serde_json::json!(["M", "C", "NM", "N", "P", "BM"]), "frame {k}");
        let time = frame["time"].as_f64().unwrap();
        let stamped: f64 = fields["TimeValue"][0].as_str().unwrap().parse().unwrap();
        assert!((stamped - time).abs() <= 1e-5 * time.max(1e-300), "frame {k}: TimeValue {stamped} against {time}");
        assert!(frame["kind"].as_array().unwrap().iter().all(|i| i == 1), "every particle is C, kind_names[1]");
        // the walls beside it, at its time: the floor and the plate as lines across the particles
        let walls = &frame["walls"];
        assert_eq!(walls["file"], format!("walls/{k:06}.vtp"));
        assert_eq!(walls["time"], frame["time"]);
        assert_eq!(walls["fields"]["wall_names"], serde_json::json!(["floor", "plate"]));
        assert_eq!((walls["lines"].as_u64(), walls["polys"].as_u64()), (Some(2), Some(0)));
        assert_eq!(walls["normal"], serde_json::json!([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]));
        let ys: Vec<f64> = walls["points"].as_array().unwrap().iter().map(|p| p[1].as_f64().unwrap()).collect();
        let (floor, plate) = (ys[0], ys[2]);
        assert_eq!((ys[1], ys[3]), (floor, plate), "each wall is a line of constant y");
        assert_eq!(floor, -0.3e-6, "the floor does not move");
        // the plate starts at 4 um and moves down at 30 um/s once the relaxation (400 steps) is over
        assert!(plate <= 4.0e-6 && plate > 3.0e-6, "plate at {plate}");
        // the free particle at y = 4.2 um lies outside the plate; the lattice lies between the walls
        assert!(frame["y_min"].as_f64().unwrap() > floor);
        // the particles push the floor down and the plate up, once they touch it
        let force = walls["force"].as_array().unwrap();
        assert!(force[0][1].as_f64().unwrap() <= 0.0 && force[1][1].as_f64().unwrap() >= 0.0, "{force:?}");
    }
    // Tessera reads its own walls back as it wrote them
    let text = std::fs::read_to_string(out.join("walls/000001.vtp")).unwrap();
    let walls = tessera_io::read_walls_vtp(&text).unwrap();
    assert_eq!(walls.walls.iter().map(|w| w.name.as_str()).collect::<Vec<_>>(), ["floor", "plate"]);
}

fn read(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

#[test]
fn resume_after_interruption_equals_the_uninterrupted_run() {
    resumes_as_the_uninterrupted_run(&[]);
}

/// The first phase runs at twenty times the masses and is interrupted in its
/// middle: the resumed run keeps its masses and step, and the second phase
/// returns to the scene's.
#[test]
fn a_run_interrupted_in_a_heavier_phase_resumes_as_the_uninterrupted_run() {
    let summary = resumes_as_the_uninterrupted_run(&["protocol[0].mass_scale=20"]);
    let phases = summary["phases"].as_array().unwrap();
    assert_eq!((phases[0]["mass_scale"].as_f64(), phases[1]["mass_scale"].as_f64()), (Some(20.0), Some(1.0)));
    let (heavy, plain) = (phases[0]["dt_s"].as_f64().unwrap(), phases[1]["dt_s"].as_f64().unwrap());
    // the step grows as the mass (drag-limited) or as its root (stiffness-limited)
    assert!(heavy > 20f64.sqrt() * 0.999 * plain && heavy < 20.0 * 1.001 * plain, "{heavy} against {plain}");
}

/// The first phase takes a fifth of the scene's safety factor and is
/// interrupted in its middle: the resumed run keeps the phase's step, and
/// the second phase returns to the scene's. The step is the factor times the
/// critical step, so the two steps are in the ratio of the factors.
#[test]
fn a_run_interrupted_in_a_phase_of_its_own_safety_resumes_as_the_uninterrupted_run() {
    let summary = resumes_as_the_uninterrupted_run(&["protocol[0].safety=0.1"]);
    let phases = summary["phases"].as_array().unwrap();
    assert_eq!((phases[0]["safety"].as_f64(), phases[1]["safety"].as_f64()), (Some(0.1), Some(0.5)));
    let (short, plain) = (phases[0]["dt_s"].as_f64().unwrap(), phases[1]["dt_s"].as_f64().unwrap());
    // one multiplication and one division apart from a fifth
    assert!((short / plain - 0.2).abs() <= 4.0 * f64::EPSILON, "{short} against {plain}");
}

/// The first phase runs under the implicit drag and is interrupted in its
/// middle: the resumed run keeps the scheme and its step, and the second
/// phase returns to the paper's Verlet. The drag bounds the lagged scheme's
/// step (this lattice: `2 m / beta` per body and its contacts) and not the
/// implicit one's, whose step is the stiffness's alone and so longer.
#[test]
fn a_run_interrupted_in_a_phase_of_its_own_integrator_resumes_as_the_uninterrupted_run() {
    let summary = resumes_as_the_uninterrupted_run(&["protocol[0].integrator=\"implicit_drag\""]);
    let phases = summary["phases"].as_array().unwrap();
    assert_eq!(
        (phases[0]["integrator"].as_str(), phases[1]["integrator"].as_str()),
        (Some("implicit_drag"), Some("paper_verlet"))
    );
    let (implicit, lagged) = (phases[0]["dt_s"].as_f64().unwrap(), phases[1]["dt_s"].as_f64().unwrap());
    assert!(implicit > lagged, "{implicit} against {lagged}");
}

/// Runs the small scene with `sets` whole, and again interrupted at its
/// first checkpoint and resumed; asserts the two agree, and returns the
/// whole run's summary.
fn resumes_as_the_uninterrupted_run(sets: &[&str]) -> Value {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let options = |scene: &Path, out: &Path| RunOptions {
        sets: sets.iter().map(|s| s.to_string()).collect(),
        ..options(scene, out)
    };
    let whole = tmp.path().join("whole");
    run(&options(&scene, &whole), &AtomicBool::new(false)).unwrap();

    // interrupt as soon as the first interval checkpoint exists
    let parted = tmp.path().join("parted");
    let flag = AtomicBool::new(false);
    let error = std::thread::scope(|s| {
        s.spawn(|| {
            while !parted.join("checkpoint.json").exists() {
                std::thread::yield_now();
            }
            flag.store(true, Ordering::SeqCst);
        });
        run(&options(&scene, &parted), &flag).expect_err("the run is interrupted")
    });
    assert_eq!(error.exit_code(), 1);
    let stopped = summary(&parted);
    assert_eq!(stopped["status"], "interrupted");
    assert!(stopped["steps"].as_u64().unwrap() >= 300);

    let mut again = options(&scene, &parted);
    again.resume = Some(parted.clone());
    again.threads = 1;
    run(&again, &AtomicBool::new(false)).unwrap();
    let (a, b) = (summary(&whole), summary(&parted));
    for key in ["status", "steps", "sim_time_s", "metrics", "phases", "frames", "particles", "neighbour_rebuilds"] {
        assert_eq!(a[key], b[key], "summary.{key}");
    }
    for file in ["metrics.csv", "walls.csv", "force_displacement.csv", "frames.pvd", "final.png"] {
        assert!(read(&whole, file) == read(&parted, file), "{file} differs after resume");
    }
    let frames = a["frames"].as_u64().unwrap();
    for k in 0..frames {
        let f = format!("frames/{k:06}.vtp");
        assert!(read(&whole, &f) == read(&parted, &f), "{f} differs after resume");
    }
    a
}

#[test]
fn nothing_is_overwritten_and_bad_resumes_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let out = tmp.path().join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let e = run(&options(&scene, &out), &AtomicBool::new(false)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("not empty"), "{e}");
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");

    let mut o = options(&scene, &tmp.path().join("fresh"));
    o.resume = Some(tmp.path().join("nowhere"));
    assert_eq!(run(&o, &AtomicBool::new(false)).unwrap_err().exit_code(), 2);
}

fn tessera(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_tessera")).args(args).output().unwrap()
}

#[test]
fn the_version_says_which_lanes_the_force_pass_takes() {
    let out = tessera(&["--version"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0));
    // the workspace builds for x86-64-v3 (.cargo/config.toml)
    assert!(text.starts_with("tessera 0.1.0 (force pass: AVX2 lanes"), "{text}");
}

#[test]
fn binary_exit_codes_and_messages() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let s = scene.to_str().unwrap();

    let ok = tessera(&["check", s]);
    assert_eq!(ok.status.code(), Some(0));
    let report = String::from_utf8_lossy(&ok.stdout);
    for needle in [
        "particles: 65",
        "critical dt:",
        "chosen dt:",
        "expected steps:",
        "neighbour entries:",
        "free particles: 0",
        "memory estimate:",
    ] {
        assert!(report.contains(needle), "check report lacks `{needle}`:\n{report}");
    }
    assert!(!report.contains("warning"), "{report}");
    // a new kind that copies no pair interacts with nothing: check says so
    let lone = tessera(&[
        "check",
        s,
        "--set",
        r#"kinds.set.C2={"like": "C", "copy_pairs": false}"#,
        "--set",
        "particles[0].kind=\"C2\"",
    ]);
    let report = String::from_utf8_lossy(&lone.stdout);
    assert!(
        report.contains("warning: kind C2 (1 particle) is named by no interaction pair, so nothing touches it"),
        "{report}"
    );

    let bad = tessera(&["check", s, "--set", "walls[1].velocity=[0,0,1]"]);
    assert_eq!(bad.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(stderr.trim(), "error: walls[1].velocity: expected 2 components in a 2D scene, got [0.0,0.0,1.0]");

    // a guard no step can pass: the run halts with the typed message, exit 3
    let out = tmp.path().join("unstable");
    let unstable = tessera(&["run", s, "--out", out.to_str().unwrap(), "--set", "numerics.max_step_fraction=1e-12"]);
    assert_eq!(unstable.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&unstable.stderr);
    assert!(stderr.contains("step 0") && stderr.contains("particle"), "{stderr}");
    let sum = summary(&out);
    assert_eq!(sum["status"], "unstable");
    assert!(sum["error"]["limit"].as_f64().is_some());
    for file in ["metrics.csv", "walls.csv"] {
        let text = std::fs::read_to_string(out.join(file)).unwrap();
        assert!(!text.to_lowercase().contains("nan"), "{file} holds NaN");
    }

    let schema = tessera(&["schema"]);
    assert_eq!(schema.status.code(), Some(0));
    let v: Value = serde_json::from_slice(&schema.stdout).unwrap();
    assert!(v["properties"]["protocol"].is_object() && v["properties"]["walls"].is_object());

    assert_eq!(tessera(&["run"]).status.code(), Some(2), "a missing argument is bad input");
    let png = tmp.path().join("frame.png");
    let frame = out.join("frames/000000.vtp");
    let render =
        tessera(&["render", frame.to_str().unwrap(), "--out", png.to_str().unwrap(), "--colour-by", "contact-force"]);
    assert_eq!(render.status.code(), Some(0), "{}", String::from_utf8_lossy(&render.stderr));
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
}

/// A reader that stops early closes the pipe (`tessera bench ... | head -1`):
/// the command ends quietly with success, as `cat` does, and no panic is
/// printed. The pipe is closed before the child starts writing, so its write
/// meets the closed pipe (or, should it win the race, the test still asserts
/// a clean exit).
#[test]
fn a_closed_standard_output_ends_a_command_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .arg("schema")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn a_3d_scene_runs_and_is_pictured_in_two_panels() {
    let tmp = tempfile::tempdir().unwrap();
    let text = r#"{
      "version": 1, "dimension": 3, "length_unit": "um", "seed": 2,
      "kinds": {"materials": ["table4_round_E1.5kPa"], "set": {"M": {"youngs_modulus": 1e7}}},
      "law": {"attraction_units": "si_without_radius"},
      "builders": [
        {"ring": {"kind": "M", "centre": [0, 0, 0], "radius": 1.5, "cell": 1}},
        {"random_ball": {"kind": "C", "centre": [0, 0, 0], "radius": 1.2, "count": 40, "cell": 1}}
      ],
      "walls": [{"name": "floor", "normal": [0, 1, 0], "point": [0, -1.7, 0]}],
      "protocol": [{"name": "relax", "stop": {"steps": 100}}],
      "outputs": {"frames": {"steps": 50}, "images": {"width_px": 400}}
    }"#;
    let scene = write_scene(tmp.path(), "ball.json", text);
    let out = tmp.path().join("run");
    run(&options(&scene, &out), &AtomicBool::new(false)).unwrap();
    let s = summary(&out);
    assert_eq!(s["status"], "done");
    // a ring of 1.5 um radius at the membrane diameter: 4 pi r^2 / (sqrt(3)/2 d^2) = 363 particles
    assert_eq!(s["particles"]["by_kind"]["M"], 363);
    let frame = tessera_io::read_vtp(&std::fs::read_to_string(out.join("frames/000002.vtp")).unwrap()).unwrap();
    assert!(frame.position.iter().any(|p| p[2].abs() > 1e-7), "3D frames carry z");
    // the floor is a quadrilateral in its plane, y = -1.7 um, wider than the ball (1.5 um radius)
    let walls = tessera_io::read_walls_vtp(&std::fs::read_to_string(out.join("walls/000002.vtp")).unwrap()).unwrap();
    let outline = &walls.walls[0].outline;
    assert_eq!(outline.len(), 4);
    assert!(outline.iter().all(|p| (p[1] + 1.7e-6).abs() < 1e-12), "{outline:?}");
    assert!(outline.iter().all(|p| p[0].abs() > 1.5e-6 && p[2].abs() > 1.5e-6), "{outline:?}");
    let png = std::fs::read(out.join("final.png")).unwrap();
    // PNG header: width at bytes 16..20
    assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 400);
}

#[test]
fn ctrl_c_checkpoints_and_exits_with_code_1() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), "small.json", SMALL_SCENE);
    let out = tmp.path().join("run");
    let child = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--set",
            "protocol[0].stop.steps=1000000",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    while !out.join("checkpoint.json").exists() {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let result = child.wait_with_output().unwrap();
    assert_eq!(result.status.code(), Some(1), "{}", String::from_utf8_lossy(&result.stderr));
    assert!(String::from_utf8_lossy(&result.stderr).contains("--resume"));
    assert_eq!(summary(&out)["status"], "interrupted");
}

#[test]
fn a_scene_names_a_rule_and_its_run_records_it() {
    let tmp = tempfile::tempdir().unwrap();
    // three C particles far apart grow at 1e-2 m/s; with dt fixed at 1e-6 s each
    // gains 1e-8 m per step and divides at step 11 (sqrt 2 R), in the `grow` phase only
    let text = r#"{
      "version": 1, "dimension": 2, "length_unit": "um", "seed": 4,
      "particles": [
        {"kind": "C", "position": [0, 0], "cell": 1},
        {"kind": "C", "position": [20, 0], "cell": 2},
        {"kind": "C", "position": [40, 0], "cell": 3}
      ],
      "numerics": {"time_step": {"dt": 1e-6}},
      "rules": [{"rule": "growth_division", "params": {"rate": 1e-2}, "phases": ["grow"]}],
      "protocol": [{"name": "grow", "stop": {"steps": 12}}, {"name": "rest", "stop": {"steps": 30}}],
      "outputs": {"frames": null, "metrics": {"steps": 6}}
    }"#;
    let scene = write_scene(tmp.path(), "grow.json", text);
    let out = tmp.path().join("run");
    run(&options(&scene, &out), &AtomicBool::new(false)).unwrap();
    let s = summary(&out);
    assert_eq!(s["particles"]["total"], 6, "each particle divided once");
    let provenance: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("provenance.json")).unwrap()).unwrap();
    let rule = &provenance["simulation"]["rules"][0];
    assert_eq!(rule["name"], "growth_division");
    assert_eq!(rule["parameters"]["rate"], 1e-2);
    assert_eq!(rule["when"]["phases"][0], "grow");
}

#[test]
fn a_pair_out_of_every_walls_reach_is_counted_free() {
    // a lattice on a floor, held by it; a touching pair of C 30 um above,
    // out of the floor's reach (delta_C = 2 um), held by nothing
    let scene = r#"{
      "version": 1,
      "name": "free_pair",
      "dimension": 2,
      "seed": 1,
      "length_unit": "um",
      "kinds": {"materials": ["table4_round_E1.5kPa"]},
      "interactions": {"pairs": [{"kinds": ["C", "C"]}, {"kinds": ["C", "P"]}]},
      "builders": [{"lattice": {"kind": "C", "origin": [0, 0.3], "spacing": 0.5, "count": [6, 3], "cell": 1}}],
      "particles": [{"kind": "C", "position": [1.0, 30.0]}, {"kind": "C", "position": [1.5, 30.0]}],
      "walls": [{"name": "floor", "normal": [0, 1], "point": [0, 0]}],
      "protocol": [{"name": "rest", "stop": {"steps": 60}}],
      "outputs": {"metrics": {"steps": 20}}
    }"#;
    let tmp = tempfile::tempdir().unwrap();
    let path = write_scene(tmp.path(), "free_pair.json", scene);
    let out = tmp.path().join("run");
    run(&options(&path, &out), &AtomicBool::new(false)).unwrap();
    assert_eq!(summary(&out)["metrics"]["free_particles"].as_f64(), Some(2.0));
    let mut metrics = csv::Reader::from_path(out.join("metrics.csv")).unwrap();
    let column =
        metrics.headers().unwrap().iter().position(|h| h == "free_particles").expect("a free_particles column");
    let counts: Vec<String> = metrics.records().map(|r| r.unwrap()[column].to_string()).collect();
    assert_eq!(counts, ["2", "2", "2", "2"], "rows at steps 0, 20, 40 and 60");
}
