//! A small valid scene the command tests start from, and readers of what
//! the commands write.

use std::path::{Path, PathBuf};

/// Two phases (relax, then a plate compression to 10%) over a jittered 2D
/// lattice of cytoplasm between two plates: about 2000 steps.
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

/// Writes `text` as `name` in `dir`.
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
