//! The run's tables, frames, pictures and plots as they accumulate, and how
//! each is written (atomically, `tessera_io::write_atomic`).

use std::{
    path::{Path, PathBuf},
    time::Instant,
};

use tessera_core::Real;
use tessera_io::{PvdEntry, Series, Table, render_png, svg_plot, write_atomic};
use tessera_mechanics::PairLaw;
use tessera_scene::Plan;
use tessera_sim::Sim;

use super::{
    checkpoint::{Checkpoint, frame_name, walls_name},
    measure::{FORCE_HEADER, METRICS_HEADER, WALLS_HEADER, record_cells},
};
use crate::{
    error::{CliError, io},
    observe,
};

/// The run's outputs as they accumulate.
pub(super) struct Outputs {
    pub dir: PathBuf,
    pub metrics: Table,
    pub walls: Table,
    pub force: Table,
    pub cells: Table,
    pub frames: Vec<(Real, String)>,
    /// The walls' names: each frame has a walls file beside it when there are any.
    pub wall_names: Vec<String>,
    pub images: u64,
    pub last_flush: Instant,
}

impl Outputs {
    /// No rows yet, for a run into `dir` whose `cells.csv` has `cells_header`
    /// and whose walls are `wall_names`.
    pub fn new(dir: &Path, cells_header: &[String], wall_names: &[String]) -> Self {
        Self {
            dir: dir.to_path_buf(),
            metrics: Table::new(METRICS_HEADER),
            walls: Table::new(WALLS_HEADER),
            force: Table::new(FORCE_HEADER),
            cells: Table::new(&cells_header.iter().map(String::as_str).collect::<Vec<_>>()),
            frames: Vec::new(),
            wall_names: wall_names.to_vec(),
            images: 0,
            last_flush: Instant::now(),
        }
    }

    /// The outputs of the run in `from` as they stood at checkpoint `cp`:
    /// its tables cut to the checkpoint's rows, for a run into `dir`.
    pub fn resumed<const D: usize>(
        dir: &Path,
        from: &Path,
        cp: &Checkpoint<D>,
        cells_header: &[String],
        wall_names: &[String],
    ) -> Result<Self, CliError> {
        let read = |name: &str, header: &[&str], rows: usize| -> Result<Table, CliError> {
            let path = from.join(name);
            let mut t = Table::read(&path, header).map_err(|e| CliError::BadInput(format!("--resume: {e}")))?;
            if t.len() < rows {
                return Err(CliError::BadInput(format!(
                    "--resume: {} has fewer rows than its checkpoint ({} of {rows})",
                    path.display(),
                    t.len()
                )));
            }
            t.truncate(rows);
            Ok(t)
        };
        let header: Vec<&str> = cells_header.iter().map(String::as_str).collect();
        for (k, (_, name)) in cp.frames.iter().enumerate() {
            let walls = (!wall_names.is_empty()).then(|| walls_name(k));
            for path in std::iter::once(from.join(name)).chain(walls.map(|w| from.join(w))) {
                if !path.is_file() {
                    return Err(CliError::BadInput(format!(
                        "--resume: {} is missing (checkpoint.frames[{k}])",
                        path.display()
                    )));
                }
            }
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            metrics: read("metrics.csv", METRICS_HEADER, cp.metrics_rows)?,
            walls: read("walls.csv", WALLS_HEADER, cp.walls_rows)?,
            force: read("force_displacement.csv", FORCE_HEADER, cp.force_rows)?,
            cells: read("cells.csv", &header, cp.cells_rows)?,
            frames: cp.frames.clone(),
            wall_names: wall_names.to_vec(),
            images: cp.images,
            last_flush: Instant::now(),
        })
    }

    pub fn flush(&mut self) -> Result<(), CliError> {
        let tables = [
            (&self.metrics, "metrics.csv"),
            (&self.walls, "walls.csv"),
            (&self.force, "force_displacement.csv"),
            (&self.cells, "cells.csv"),
        ];
        for (table, name) in tables {
            let path = self.dir.join(name);
            table.write(&path).map_err(|e| io(&path, e))?;
        }
        let mut entries = Vec::new();
        for (k, (time, file)) in self.frames.iter().enumerate() {
            entries.push(PvdEntry { time: *time, part: 0, file: file.clone() });
            if !self.wall_names.is_empty() {
                entries.push(PvdEntry { time: *time, part: 1, file: walls_name(k) });
            }
        }
        let path = self.dir.join("frames.pvd");
        write_atomic(&path, tessera_io::pvd(&entries).as_bytes()).map_err(|e| io(&path, e))?;
        self.last_flush = Instant::now();
        Ok(())
    }
}

pub(super) fn write_frame<const D: usize, L: PairLaw>(sim: &mut Sim<D, L>, out: &mut Outputs) -> Result<(), CliError> {
    let frame = observe::frame(sim);
    let finite3 = |v: &[[f64; 3]]| v.iter().all(|x| x.iter().all(|c| c.is_finite()));
    let finite = finite3(&frame.position)
        && finite3(&frame.velocity)
        && finite3(&frame.force)
        && frame.radius.iter().chain(&frame.contact_force).all(|r| r.is_finite());
    if !finite {
        return Err(CliError::Unstable(format!(
            "a particle's state is not finite at step {}: the frame is not written",
            sim.clock().step
        )));
    }
    record_cells(sim, &frame, out);
    let name = frame_name(out.frames.len());
    if !out.wall_names.is_empty() {
        let path = out.dir.join(walls_name(out.frames.len()));
        let walls = observe::wall_frame(sim, &frame, &out.wall_names);
        write_atomic(&path, tessera_io::walls_vtp(&walls).as_bytes()).map_err(|e| io(&path, e))?;
    }
    let path = out.dir.join(&name);
    write_atomic(&path, tessera_io::vtp(&frame).as_bytes()).map_err(|e| io(&path, e))?;
    out.frames.push((sim.clock().time, name));
    out.flush()
}

/// A picture of the current state, stamped with the compression's `strain` if one runs.
pub(super) fn write_picture<const D: usize, L: PairLaw>(
    sim: &mut Sim<D, L>,
    plan: &Plan<D>,
    path: &Path,
    strain: Option<Real>,
) -> Result<(), CliError> {
    let frame = observe::frame(sim);
    let input = observe::picture(&frame, D, observe::wall_marks(sim), plan.colour_by, strain);
    let png = render_png(&input, plan.width_px).map_err(|e| io(path, e))?;
    write_atomic(path, &png).map_err(|e| io(path, e))
}

/// The force-displacement plots: the wall reaction (`force_displacement.svg`)
/// and, for a 2D section, eq 13's plate force (`force_eq13.svg`).
pub(super) fn write_force_plots(out: &Outputs, dir: &Path) -> Result<(), CliError> {
    let plots = [
        (5, "force_displacement.svg", "Force against wall displacement", "force on the wall (nN)"),
        (6, "force_eq13.svg", "Plate force (eq 13) against wall displacement", "eq 13 plate force (nN)"),
    ];
    for (column, file, title, y_label) in plots {
        let mut series: Vec<Series> = Vec::new();
        for row in out.force.rows() {
            let (Ok(x), Ok(y)) = (row[3].parse::<f64>(), row[column].parse::<f64>()) else { continue };
            // plotted in the units a reader of cells thinks in: um and nN (the table stays SI)
            let (x, y) = (x * 1e6, y * 1e9);
            match series.iter_mut().find(|s| s.name == row[2]) {
                Some(s) => s.points.push((x, y)),
                None => series.push(Series { name: row[2].clone(), points: vec![(x, y)] }),
            }
        }
        if series.is_empty() {
            continue;
        }
        let svg = svg_plot(title, "wall displacement (µm)", y_label, &series);
        let path = dir.join(file);
        write_atomic(&path, svg.as_bytes()).map_err(|e| io(&path, e))?;
    }
    Ok(())
}
