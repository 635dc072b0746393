//! The paper's round cell (`examples/round_cell.json`), run as bundled: it ends
//! within 5% of the paper's 981 particles, stays round and intact through
//! growth and relaxation, and is the same on 1 and 2 threads.

use std::{path::Path, sync::atomic::AtomicBool};

use tessera_cli::{RunOptions, run};

fn run_round_cell(out: &Path, threads: usize) {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/round_cell.json");
    let options = RunOptions {
        scene,
        out: out.to_path_buf(),
        threads,
        seed: None,
        sets: Vec::new(),
        resume: None,
        progress: false,
    };
    run(&options, &AtomicBool::new(false)).unwrap();
}

#[test]
fn the_round_cell_is_the_papers_and_stays_round_and_intact() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    run_round_cell(&one, 1);
    run_round_cell(&two, 2);

    let cells = std::fs::read_to_string(one.join("cells.csv")).unwrap();
    let mut lines = cells.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 10, "a row per frame");
    for r in &rows {
        let aspect: f64 = r[col("aspect_ratio")].parse().unwrap();
        assert!(aspect < 1.1, "round: aspect ratio {aspect} at t = {}", r[0]);
        assert_eq!(r[col("seepage")], "0", "intact at t = {}", r[0]);
    }
    let last = rows.last().unwrap();
    let n = |k: &str| last[col(&format!("n_{k}"))].parse::<f64>().unwrap();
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
