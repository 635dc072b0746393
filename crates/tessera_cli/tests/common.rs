//! A small valid scene the command tests start from, a runner of the bundled
//! scenes, and readers of what the commands write.

use std::path::{Path, PathBuf};

/// Two phases (relax, then a plate compression to 10%) over a jittered 2D
/// lattice of cytoplasm between two plates: about 2000 steps.
#[allow(dead_code)] // not every test binary starts from it
pub const SMALL_SCENE: &str = r#"{
  "version": 1,
  "name": "small",
  "dimension": 2,
  "seed": 5,
  "length_unit": "um",
  "kinds": {"materials": ["table4_round_E1.5kPa"]},
  "law": {"attraction_units": "si_without_radius"},
  "interactions": {"pairs": [{"kinds": ["C", "P"]}]},
  "builders": [{"lattice": {"kind": "C", "origin": [0, 0], "spacing": 0.48, "count": [8, 8], "jitter": 0.1, "cell": 1}}],
  "particles": [{"kind": "C", "position": [1.7, 4.2]}],
  "walls": [
    {"name": "floor", "normal": [0, 1], "point": [0, -0.3]},
    {"name": "plate", "normal": [0, -1], "point": [0, 4.0]}
  ],
  "protocol": [
    {"name": "relax", "stop": {"steps": 400}},
    {"name": "compress", "walls": {"plate": [0, -30]}, "stop": {"compression": {"wall": "plate", "opposite": "floor", "strain": 0.1}}}
  ],
  "outputs": {"frames": {"steps": 250}, "metrics": {"steps": 25}, "checkpoint": {"steps": 300}, "images": {"every": {"steps": 500}}}
}"#;

/// The options of a run of `scene` into `out` on two threads, as
/// `tessera run SCENE --out OUT --threads 2` gives them.
#[allow(dead_code)] // not every test binary runs scenes through the library
pub fn run_options(scene: &Path, out: &Path) -> tessera_cli::RunOptions {
    tessera_cli::RunOptions {
        scene: Some(scene.to_path_buf()),
        out: out.to_path_buf(),
        threads: 2,
        seed: None,
        sets: Vec::new(),
        resume: None,
        progress: tessera_cli::Progress::Quiet,
        label: None,
    }
}

/// Runs the bundled scene `examples/NAME` with `sets` on two threads into
/// `out`, with no frames, checkpoints or pictures unless `sets` asks for them,
/// and returns its `summary.json`.
#[allow(dead_code)] // not every test binary runs the bundled scenes
pub fn run_example(name: &str, out: &Path, sets: &[&str]) -> serde_json::Value {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name);
    let mut options = run_options(&scene, out);
    let quiet = ["outputs.frames=null", "outputs.checkpoint=null", r#"outputs.images={}"#];
    options.sets = quiet.iter().chain(sets).map(|s| s.to_string()).collect();
    tessera_cli::run(&options, &std::sync::atomic::AtomicBool::new(false)).unwrap();
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The columns `names` of every row of a run's `cells.csv`, in file order.
#[allow(dead_code)] // not every test binary reads cells
pub fn cell_columns<const N: usize>(out: &Path, names: [&str; N]) -> Vec<[f64; N]> {
    let mut reader = csv::Reader::from_path(out.join("cells.csv")).unwrap();
    let header = reader.headers().unwrap().clone();
    let columns = names.map(|name| header.iter().position(|h| h == name).unwrap());
    reader.records().map(|r| columns.map(|c| r.as_ref().unwrap()[c].parse().unwrap())).collect()
}

/// Writes `text` as `name` in `dir`.
#[allow(dead_code)] // not every test binary writes scenes
pub fn write_scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A sweep directory's `sweep.csv`, as rows of column -> value.
#[allow(dead_code)] // not every test binary reads sweeps
pub fn sweep_rows(dir: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let mut reader = csv::Reader::from_path(dir.join("sweep.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    reader.records().map(|r| header.iter().cloned().zip(r.unwrap().iter().map(String::from)).collect()).collect()
}
