//! The paper's cells, run as bundled:
//! - the round cell (`examples/round_cell.json`) ends within 5% of the paper's
//!   981 particles, stays round and intact through growth and relaxation, and
//!   is the same on 1 and 2 threads;
//! - the spherical 3D cell (`examples/sphere_cell.json`) built the same way
//!   reaches its targets and stays intact and near-spherical.

use std::{path::Path, sync::atomic::AtomicBool};

use tessera_cli::{RunOptions, run};

fn run_example(name: &str, out: &Path, threads: usize) {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name);
    let options = RunOptions {
        scene: Some(scene),
        out: out.to_path_buf(),
        threads,
        seed: None,
        sets: Vec::new(),
        resume: None,
        progress: tessera_cli::Progress::Quiet,
        label: None,
    };
    run(&options, &AtomicBool::new(false)).unwrap();
}

#[test]
fn the_round_cell_is_the_papers_and_stays_round_and_intact() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    run_example("round_cell.json", &one, 1);
    run_example("round_cell.json", &two, 2);

    let cells = CellRows::read(&one);
    cells.assert_round_and_intact();
    let n = |k: &str| cells.last(&format!("n_{k}"));
    let total = n("M") + n("C") + n("NM") + n("N");
    // the paper: 981 = 726 C + 155 M + 100 nucleus (read as NM + N)
    assert!((total - 981.0).abs() <= 0.05 * 981.0, "{total} particles");
    assert_eq!(n("C"), 726.0);
    assert_eq!(n("NM") + n("N"), 100.0);

    for file in ["cells.csv", "metrics.csv", "final.png"] {
        assert!(
            std::fs::read(one.join(file)).unwrap() == std::fs::read(two.join(file)).unwrap(),
            "{file}: 1 vs 2 threads"
        );
    }
}

#[test]
fn a_spherical_cell_built_the_same_way_stays_intact() {
    let tmp = tempfile::tempdir().unwrap();
    run_example("sphere_cell.json", tmp.path(), 2);
    let cells = CellRows::read(tmp.path());
    cells.assert_round_and_intact();
    // grown to its targets (the scene's 440 C and 16 N) from 1/sqrt(2) of them
    assert_eq!(cells.last("n_C"), 440.0);
    assert_eq!(cells.last("n_N"), 16.0);
    // the volume inside the shell holds through the relaxation (last 0.1 s):
    // within 5% of its value at the start of it, where the 1.3% drift we
    // measure is the slow creep of the soft cytoplasm
    let volume = cells.column("volume_m3");
    let relax_start = volume[volume.len() * 2 / 3];
    let end = volume[volume.len() - 1];
    assert!((end - relax_start).abs() <= 0.05 * relax_start, "volume {relax_start} -> {end}");
}

/// `cells.csv` of a one-cell run.
struct CellRows {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl CellRows {
    fn read(run: &Path) -> Self {
        let text = std::fs::read_to_string(run.join("cells.csv")).unwrap();
        let mut lines = text.lines().map(|l| l.split(',').map(String::from).collect::<Vec<_>>());
        let header = lines.next().unwrap();
        let rows: Vec<_> = lines.collect();
        assert!(rows.len() > 10, "a row per frame");
        Self { header, rows }
    }

    fn column(&self, name: &str) -> Vec<f64> {
        let col = self.header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
        self.rows.iter().map(|r| r[col].parse().unwrap()).collect()
    }

    fn last(&self, name: &str) -> f64 {
        *self.column(name).last().unwrap()
    }

    /// Round (aspect ratio below 1.1) and intact (no seepage) at every frame.
    fn assert_round_and_intact(&self) {
        let time = self.column("time_s");
        for ((t, aspect), seepage) in time.iter().zip(self.column("aspect_ratio")).zip(self.column("seepage")) {
            assert!(aspect < 1.1, "round: aspect ratio {aspect} at t = {t}");
            assert_eq!(seepage, 0.0, "intact at t = {t}");
        }
    }
}
