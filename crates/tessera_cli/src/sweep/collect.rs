//! Gathering a sweep's results: every run's `summary.json` into one row of
//! `sweep.csv` (its final metrics, then each phase's metrics at the phase's
//! end as `<phase>.<metric>`), and every run's `final.png` into `contact_sheet.png`, laid out
//! as the grid (the last axis, times the seeds, across; the other axes down);
//! one sheet per phase-end picture (`contact_sheet_<phase>.png`); and, for
//! compressions, every run's force-strain curve in `force_strain.svg`.

use std::{collections::BTreeSet, fs, path::Path};

use serde_json::Value;
use tessera_io::{Series, SheetTile, Table, contact_sheet, svg_plot, write_atomic};

use super::plan::{self, Plan};
use crate::error::{CliError, io};

/// The error file a local sweep leaves in a run directory whose run failed
/// before it could write `summary.json`.
pub const ERROR_FILE: &str = "error.txt";

/// Width of one contact-sheet tile, pixels, for grids of up to
/// `SHEET_WIDTH / TILE_WIDTH` columns; wider grids get narrower tiles.
const TILE_WIDTH: u32 = 320;
/// Widest contact sheet, pixels.
const SHEET_WIDTH: u32 = 16_000;
/// Narrowest tile, pixels (the labels are 16 px per character).
const MIN_TILE_WIDTH: u32 = 64;

/// What one run left behind.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// `done`, `unstable`, `interrupted`, `failed` (no summary; see `message`)
    /// or `missing` (not run yet).
    pub status: String,
    summary: Option<Value>,
    message: String,
}

/// The outcome of a collection.
#[derive(Clone, Debug)]
pub struct Collected {
    /// Each run's result, in plan order.
    pub results: Vec<RunResult>,
}

impl Collected {
    /// The number of runs with `status`.
    pub fn count(&self, status: &str) -> usize {
        self.results.iter().filter(|r| r.status == status).count()
    }
}

/// A value as a table cell or label: strings bare, a one-element list as its
/// element, anything else as compact JSON.
pub fn display(value: &Value) -> String {
    match value {
        Value::String(s) => s.clone(),
        Value::Array(items) if items.len() == 1 => display(&items[0]),
        other => other.to_string(),
    }
}

fn result_of(dir: &Path) -> RunResult {
    if let Ok(text) = fs::read_to_string(dir.join("summary.json")) {
        return match serde_json::from_str::<Value>(&text) {
            Ok(summary) => RunResult {
                status: summary["status"].as_str().unwrap_or("failed").to_string(),
                message: summary["error"]["message"].as_str().unwrap_or("").to_string(),
                summary: Some(summary),
            },
            Err(e) => RunResult { status: "failed".into(), summary: None, message: format!("summary.json: {e}") },
        };
    }
    match fs::read_to_string(dir.join(ERROR_FILE)) {
        Ok(text) => RunResult { status: "failed".into(), summary: None, message: text.trim().to_string() },
        Err(_) => RunResult { status: "missing".into(), summary: None, message: String::new() },
    }
}

/// Reads every run of the sweep in `dir` and writes `sweep.csv` and
/// `contact_sheet.png` there.
pub fn collect(dir: &Path) -> Result<Collected, CliError> {
    let plan = plan::read(dir)?;
    let results: Vec<RunResult> = plan.runs.iter().map(|r| result_of(&dir.join(Plan::dir_of(r)))).collect();
    let metric_names: BTreeSet<String> = results
        .iter()
        .filter_map(|r| r.summary.as_ref()?.get("metrics")?.as_object())
        .flat_map(|m| m.keys().cloned())
        .collect();
    // each phase's metrics at its end, as `<phase>.<metric>`
    let phase_names: BTreeSet<String> = results
        .iter()
        .filter_map(|r| r.summary.as_ref()?.get("phases")?.as_array())
        .flatten()
        .filter_map(|p| {
            let name = p.get("name")?.as_str()?;
            Some(p.get("metrics")?.as_object()?.keys().map(|m| format!("{name}.{m}")).collect::<Vec<_>>())
        })
        .flatten()
        .collect();
    let mut header: Vec<String> = vec!["run".into()];
    header.extend(plan.axes.iter().map(|a| a.label.clone()));
    header.extend(["seed", "status", "steps", "sim_time_s", "wall_time_s"].map(String::from));
    header.extend(metric_names.iter().cloned());
    header.extend(phase_names.iter().cloned());
    header.push("message".into());
    let mut table = Table::new(&header.iter().map(String::as_str).collect::<Vec<_>>());
    for (run, result) in plan.runs.iter().zip(&results) {
        let field = |key: &str| result.summary.as_ref().and_then(|s| s.get(key)).map_or(String::new(), display);
        let mut row = vec![run.id.clone()];
        row.extend(run.values.iter().map(display));
        row.extend([
            run.seed.to_string(),
            result.status.clone(),
            field("steps"),
            field("sim_time_s"),
            field("wall_time_s"),
        ]);
        let metrics = result.summary.as_ref().and_then(|s| s.get("metrics"));
        row.extend(metric_names.iter().map(|m| metrics.and_then(|v| v.get(m)).map_or(String::new(), display)));
        row.extend(phase_names.iter().map(|key| phase_metric(result, key).map_or(String::new(), display)));
        row.push(result.message.clone());
        table.push(row);
    }
    let path = dir.join("sweep.csv");
    table.write(&path).map_err(|e| io(&path, e))?;
    write_sheet(dir, &plan, &results, "final.png", "contact_sheet.png")?;
    // a sheet per phase-end picture (`outputs.images.phase_ends`)
    let phase_pictures: BTreeSet<String> = results
        .iter()
        .filter_map(|r| r.summary.as_ref()?.get("phases")?.as_array())
        .flatten()
        .filter_map(|p| p.get("name")?.as_str().map(String::from))
        .filter(|name| plan.runs.iter().any(|r| dir.join(Plan::dir_of(r)).join(format!("images/{name}.png")).exists()))
        .collect();
    for name in phase_pictures {
        write_sheet(dir, &plan, &results, &format!("images/{name}.png"), &format!("contact_sheet_{name}.png"))?;
    }
    write_force_strain(dir, &plan)?;
    Ok(Collected { results })
}

/// `force_strain.svg`: every run's plate force against strain, one curve per
/// run (eq 13's force where the runs are 2D sections, the wall reaction
/// otherwise), when the runs compress.
fn write_force_strain(dir: &Path, plan: &Plan) -> Result<(), CliError> {
    let mut series = Vec::new();
    let mut eq13 = true;
    for run in &plan.runs {
        let path = dir.join(Plan::dir_of(run)).join("force_displacement.csv");
        let Ok(mut reader) = csv::Reader::from_path(&path) else { continue };
        let mut points: Vec<(f64, f64, Option<f64>)> = Vec::new();
        for record in reader.records().flatten() {
            let number = |k: usize| record.get(k).and_then(|v| v.parse::<f64>().ok());
            if let (Some(strain), Some(force)) = (number(4), number(5)) {
                points.push((strain, force, number(6)));
            }
        }
        if points.is_empty() {
            continue;
        }
        eq13 &= points.iter().all(|p| p.2.is_some());
        let mut name =
            plan.axes.iter().zip(&run.values).map(|(a, v)| format!("{}={}", a.label, display(v))).collect::<Vec<_>>();
        if plan.seeds.len() > 1 || name.is_empty() {
            name.push(format!("seed {}", run.seed));
        }
        series.push((name.join(", "), points));
    }
    if series.is_empty() {
        return Ok(());
    }
    let curves: Vec<Series> = series
        .into_iter()
        .map(|(name, points)| Series {
            name,
            points: points.iter().map(|&(x, f, g)| (x, if eq13 { g.unwrap_or(f) } else { f })).collect(),
        })
        .collect();
    let y = if eq13 { "plate force, eq 13 (N)" } else { "force on the wall (N)" };
    let svg = svg_plot("Plate force against strain", "strain", y, &curves);
    let path = dir.join("force_strain.svg");
    write_atomic(&path, svg.as_bytes()).map_err(|e| io(&path, e))
}

/// The value of `<phase>.<metric>` in a run's summary.
fn phase_metric<'a>(result: &'a RunResult, key: &str) -> Option<&'a Value> {
    result.summary.as_ref()?.get("phases")?.as_array()?.iter().find_map(|p| {
        let name = p.get("name")?.as_str()?;
        let metric = key.strip_prefix(name)?.strip_prefix('.')?;
        p.get("metrics")?.get(metric)
    })
}

/// A contact sheet of every run's picture `picture` (relative to its run
/// directory), written as `file`.
fn write_sheet(dir: &Path, plan: &Plan, results: &[RunResult], picture: &str, file: &str) -> Result<(), CliError> {
    let tiles: Vec<SheetTile> = plan
        .runs
        .iter()
        .zip(results)
        .map(|(run, result)| {
            let mut label = vec![run.id.clone()];
            label.extend(plan.axes.iter().zip(&run.values).map(|(a, v)| format!("{}={}", a.label, display(v))));
            if plan.seeds.len() > 1 {
                label.push(format!("seed={}", run.seed));
            }
            if result.status != "done" {
                label.push(result.status.clone());
            }
            let png = fs::read(dir.join(Plan::dir_of(run)).join(picture)).ok();
            SheetTile { png, label }
        })
        .collect();
    let columns = plan.columns.max(1);
    let width = (SHEET_WIDTH / columns as u32).clamp(MIN_TILE_WIDTH, TILE_WIDTH);
    let path = dir.join(file);
    match contact_sheet(&tiles, columns, width) {
        Ok(png) => write_atomic(&path, &png).map_err(|e| io(&path, e)),
        // a grid too large to picture still has its table
        Err(e) => {
            eprintln!("warning: {} not written: {e}", path.display());
            Ok(())
        }
    }
}
