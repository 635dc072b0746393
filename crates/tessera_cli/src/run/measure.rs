//! What a run measures at each metrics interval: the rows of `metrics.csv`,
//! `walls.csv`, `force_displacement.csv` and `cells.csv`, and the same values
//! by name for `summary.json`.

use std::collections::BTreeSet;

use tessera_core::{ParticleId, Real, Vector};
use tessera_mechanics::{PairLaw, anchoring::Tie};
use tessera_scene::{CompressionStop, Plan};
use tessera_sim::Sim;

use super::outputs::Outputs;
use crate::observe;

pub(super) const METRICS_HEADER: &[&str] = &[
    "time_s",
    "step",
    "phase",
    "kinetic_energy_J",
    "max_speed_m_per_s",
    "max_contact_force_N",
    "neighbour_entries",
    "neighbour_rebuilds",
    "cells",
    "seepage",
    "aspect_ratio_max",
    "aspect_ratio_mean",
    "buckles",
    "max_height_um",
    "detached_cells",
    "free_particles",
];
pub(super) const WALLS_HEADER: &[&str] = &[
    "time_s",
    "step",
    "wall",
    "travel_m",
    "point_x_m",
    "point_y_m",
    "point_z_m",
    "force_x_N",
    "force_y_N",
    "force_z_N",
    "normal_force_N",
];
pub(super) const FORCE_HEADER: &[&str] =
    &["time_s", "step", "wall", "displacement_m", "strain", "force_N", "force_eq13_N", "force_geometric_N"];

/// Wall geometry the metrics need: initial point, normal, and the reference
/// length of a compression, if any phase names one.
pub(super) struct WallInfo<const D: usize> {
    pub name: String,
    start: Vector<D>,
    normal: Vector<D>,
    moving: bool,
    reference_length: Option<Real>,
}

pub(super) fn wall_infos<const D: usize, L: PairLaw>(sim: &Sim<D, L>, plan: &Plan<D>) -> Vec<WallInfo<D>> {
    sim.walls()
        .iter()
        .enumerate()
        .map(|(i, w)| WallInfo {
            name: w.name.clone(),
            start: w.origin,
            normal: w.normal,
            moving: w.velocity.norm() > 0.0
                || plan.phases.iter().any(|p| p.wall_velocities.iter().any(|(k, v)| *k == i && v.norm() > 0.0)),
            reference_length: plan
                .phases
                .iter()
                .filter_map(|p| p.stop.compression.as_ref())
                .find(|c| c.wall == i)
                .map(|c| c.reference_length),
        })
        .collect()
}

pub(super) fn travel<const D: usize, L: PairLaw>(sim: &Sim<D, L>, info: &WallInfo<D>, index: usize) -> Real {
    let w = &sim.walls()[index];
    (w.origin + w.velocity * sim.clock().time - info.start).dot(&info.normal)
}

/// Strain a compression has reached: the moving wall's travel over the
/// compression's reference length.
pub(super) fn compression_strain<const D: usize, L: PairLaw>(
    sim: &Sim<D, L>,
    walls: &[WallInfo<D>],
    compression: &CompressionStop,
) -> Real {
    travel(sim, &walls[compression.wall], compression.wall) / compression.reference_length
}

pub(super) fn num(v: f64) -> String {
    format!("{v:e}")
}

/// One row set of `metrics.csv`, `walls.csv` and `force_displacement.csv`, and
/// the same values by name for `summary.json`.
pub(super) struct Measurement {
    pub metrics: Vec<String>,
    pub walls: Vec<Vec<String>>,
    pub force: Vec<Vec<String>>,
    pub named: Vec<(String, f64)>,
    pub ties: Ties,
}

/// What the drag ties each particle to ([`Sim::drag_ties`]) at one
/// measurement, sorted by id, with each particle's cell (-1: none).
pub(super) struct Ties {
    ties: Vec<(ParticleId, Tie)>,
    cells: Vec<i64>,
}

impl Ties {
    pub(super) fn read<const D: usize, L: PairLaw>(sim: &Sim<D, L>, frame: &tessera_io::Frame) -> Self {
        let ties = sim.drag_ties();
        let cells =
            ties.iter().map(|(id, _)| frame.id.binary_search(&id.0).map_or(-1, |row| frame.cell[row])).collect();
        Self { ties, cells }
    }

    pub(super) fn free(&self) -> usize {
        self.ties.iter().filter(|(_, t)| *t == Tie::Free).count()
    }
}

/// Says once per run, in the log, when particles the drag held at an earlier
/// measurement (through a wall, a fixed particle or a medium drag) are free
/// now, 1% of the particles or more: cells, or parts of them, that left
/// every wall's reach and fly on at a speed set by their masses
/// (`docs/accuracy.md`, "Below x10"). Particles free from the start (a cell
/// in open space, and what it grows) never count; the margin keeps quiet
/// about the few nucleoplasm particles that drift apart inside a nucleus.
#[derive(Default)]
pub(super) struct FreeWatch {
    held: BTreeSet<u64>,
    said: bool,
}

impl FreeWatch {
    /// Remembers the particles held now.
    pub(super) fn remember(&mut self, ties: &[(ParticleId, Tie)]) {
        self.held.extend(ties.iter().filter(|(_, t)| *t == Tie::Held).map(|(id, _)| id.0));
    }

    /// Logs the warning if it is due at this measurement, and remembers the
    /// particles held now; returns whether it warned.
    pub(super) fn check(&mut self, ties: &Ties, time: Real, step: u64) -> bool {
        let lost: Vec<usize> = (0..ties.ties.len())
            .filter(|&k| ties.ties[k].1 == Tie::Free && self.held.contains(&ties.ties[k].0.0))
            .collect();
        self.remember(&ties.ties);
        if self.said || lost.len() < ties.ties.len().div_ceil(100).max(1) {
            return false;
        }
        self.said = true;
        let mut cells: Vec<i64> = lost.iter().map(|&k| ties.cells[k]).collect();
        cells.sort_unstable();
        cells.dedup();
        let cells: Vec<String> = cells.iter().map(|c| if *c < 0 { "none".into() } else { c.to_string() }).collect();
        tracing::warn!(
            time_s = time,
            step,
            particles = lost.len(),
            cells = %cells.join(" "),
            "particles the drag held have left the reach of every wall, fixed particle and medium drag: eq 11's \
             drag does not damp their group, which flies at its impulse over its mass, faster the lighter the \
             masses (docs/accuracy.md); `free_particles` in metrics.csv counts the free particles"
        );
        true
    }
}

impl Measurement {
    /// The first quantity that is not finite (NaN or infinite), by name.
    pub(super) fn non_finite(&self) -> Option<String> {
        if let Some((name, _)) = self.named.iter().find(|(_, v)| !v.is_finite()) {
            return Some(name.clone());
        }
        let bad = |cell: &String| cell.parse::<f64>().is_ok_and(|v| !v.is_finite());
        if let Some(k) = self.metrics.iter().position(bad) {
            return Some(METRICS_HEADER.get(k).map_or_else(|| format!("metrics column {k}"), |h| h.to_string()));
        }
        let rows = self.walls.iter().map(|r| (r, WALLS_HEADER)).chain(self.force.iter().map(|r| (r, FORCE_HEADER)));
        for (row, header) in rows {
            if let Some(k) = row.iter().position(bad) {
                return Some(format!("{} of wall `{}`", header.get(k).copied().unwrap_or("a column"), row[2]));
            }
        }
        None
    }

    /// Appends the rows to the tables; returns the named values.
    pub(super) fn record(self, out: &mut Outputs) -> Vec<(String, f64)> {
        out.metrics.push(self.metrics);
        self.walls.into_iter().for_each(|r| out.walls.push(r));
        self.force.into_iter().for_each(|r| out.force.push(r));
        self.named
    }
}

pub(super) fn measure<const D: usize, L: PairLaw>(
    sim: &mut Sim<D, L>,
    walls: &[WallInfo<D>],
    phase: &str,
) -> Measurement {
    let frame = observe::frame(sim);
    let masses: Vec<Real> = sim.kinds().iter().map(|(_, k)| if k.fixed { Real::INFINITY } else { k.mass }).collect();
    let clock = sim.clock();
    let metrics = observe::metrics(&frame, &masses);
    let mut row = vec![num(clock.time), clock.step.to_string(), phase.to_string()];
    row.extend(metrics.iter().map(|(_, v)| num(*v)));
    row.push(sim.neighbour_entries().to_string());
    row.push(sim.neighbour_rebuilds().to_string());
    let (cells, layer) = observe::cells_and_layer(sim, &frame);
    let seepage: usize = cells.iter().map(|c| c.seepage).sum();
    let aspect = cells.iter().map(|c| c.aspect_ratio).fold(0.0, Real::max);
    let aspect_mean = cells.iter().map(|c| c.aspect_ratio).sum::<Real>() / cells.len().max(1) as Real;
    row.extend([cells.len().to_string(), seepage.to_string(), num(aspect)]);
    row.push(if cells.is_empty() { String::new() } else { num(aspect_mean) });
    match &layer {
        Some(l) => row.extend([l.buckles.to_string(), num(l.max_height * 1e6), l.detached_cells.to_string()]),
        None => row.extend([String::new(), String::new(), String::new()]),
    }
    let ties = Ties::read(sim, &frame);
    let free = ties.free();
    row.push(free.to_string());
    let named_free = ("free_particles".to_string(), free as f64);
    let mut m = Measurement { metrics: row, walls: Vec::new(), force: Vec::new(), named: Vec::new(), ties };
    m.named = metrics.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    m.named.extend([
        ("cells".to_string(), cells.len() as f64),
        ("seepage".to_string(), seepage as f64),
        ("aspect_ratio_max".to_string(), aspect),
    ]);
    if !cells.is_empty() {
        let shape = cells.iter().map(|c| c.height / c.width).sum::<Real>() / cells.len() as Real;
        m.named.extend([("aspect_ratio_mean".to_string(), aspect_mean), ("height_over_width_mean".to_string(), shape)]);
    }
    if sim.kinds().id("BM").is_some() && !cells.is_empty() {
        let contact = if D == 2 { "bm_contact_length_mean_m" } else { "bm_contact_area_mean_m2" };
        let mean = cells.iter().map(|c| c.basement_contact).sum::<Real>() / cells.len() as Real;
        m.named.push((contact.to_string(), mean));
    }
    m.named.push(named_free);
    if let Some(l) = &layer {
        m.named.extend([
            ("buckles".to_string(), l.buckles as f64),
            ("max_height_um".to_string(), l.max_height * 1e6),
            ("detached_cells".to_string(), l.detached_cells as f64),
        ]);
    }
    let reactions = sim.wall_reactions().to_vec();
    for (i, info) in walls.iter().enumerate() {
        let w = &sim.walls()[i];
        let point = w.origin + w.velocity * clock.time;
        let force = reactions.get(i).map_or(Vector::<D>::zeros(), |r| r.total());
        // the force the particles press the wall with, against its normal
        // (0 - f, not -f: an untouched wall reads 0, not -0)
        let normal_force = 0.0 - force.dot(&info.normal);
        let t = travel(sim, info, i);
        let c = |v: &Vector<D>, d: usize| if d < D { num(v[d]) } else { num(0.0) };
        m.walls.push(vec![
            num(clock.time),
            clock.step.to_string(),
            info.name.clone(),
            num(t),
            c(&point, 0),
            c(&point, 1),
            c(&point, 2),
            c(&force, 0),
            c(&force, 1),
            c(&force, 2),
            num(normal_force),
        ]);
        if info.moving {
            let strain = info.reference_length.map(|l| t / l);
            let section = (D == 2).then(|| section_plate_forces(sim, &frame, &masses, i));
            m.force.push(vec![
                num(clock.time),
                clock.step.to_string(),
                info.name.clone(),
                num(t),
                strain.map_or(String::new(), num),
                num(normal_force),
                section.map_or(String::new(), |(f, _)| num(f)),
                section.map_or(String::new(), |(_, g)| num(g)),
            ]);
            if let Some(strain) = strain {
                m.named.push((format!("wall.{}.strain", info.name), strain));
            }
            if let Some((eq13, geometric)) = section {
                m.named.push((format!("wall.{}.force_eq13_N", info.name), eq13));
                m.named.push((format!("wall.{}.force_geometric_N", info.name), geometric));
            }
        }
        m.named.push((format!("wall.{}.travel_m", info.name), t));
        m.named.push((format!("wall.{}.normal_force_N", info.name), normal_force));
    }
    m.named.push(("neighbour_entries".into(), sim.neighbour_entries() as f64));
    m
}

/// A 2D section's force on wall `index` scaled to the axisymmetric 3D cell:
/// eq 13 literally and the geometric count (`tessera_cells::plate_force_eq13`).
/// The axis of symmetry passes through the centroid of the mobile particles.
fn section_plate_forces<const D: usize, L: PairLaw>(
    sim: &mut Sim<D, L>,
    frame: &tessera_io::Frame,
    masses: &[Real],
    index: usize,
) -> (Real, Real) {
    let (mut sum, mut count) = (Vector::<D>::zeros(), 0usize);
    for (x, &k) in frame.position.iter().zip(&frame.kind) {
        if masses.get(k as usize).is_some_and(|m| m.is_finite()) {
            sum += Vector::<D>::from_fn(|d, _| x[d]);
            count += 1;
        }
    }
    let axis = sum / count.max(1) as Real;
    let normal = sim.walls()[index].normal;
    let contacts: Vec<tessera_cells::PlateContact<D>> = sim
        .wall_contacts(index)
        .into_iter()
        .map(|c| tessera_cells::PlateContact { position: c.position, radius: c.radius, force: c.normal_force })
        .collect();
    (
        tessera_cells::plate_force_eq13(&contacts, &axis, &normal),
        tessera_cells::plate_force_geometric(&contacts, &axis, &normal),
    )
}

/// The header of `cells.csv`: counts by kind, then the measurements.
pub(super) fn cells_header<const D: usize, L: PairLaw>(sim: &Sim<D, L>) -> Vec<String> {
    let mut h: Vec<String> = ["time_s", "step", "cell"].map(String::from).to_vec();
    h.extend(sim.kinds().iter().map(|(_, k)| format!("n_{}", k.name)));
    h.extend(["centroid_x_m", "centroid_y_m", "centroid_z_m"].map(String::from));
    let (size, contact) = if D == 2 { ("area_m2", "bm_contact_length_m") } else { ("volume_m3", "bm_contact_area_m2") };
    h.extend([size, "aspect_ratio", "height_m", contact, "seepage", "membrane_strain", "width_m"].map(String::from));
    h
}

pub(super) fn record_cells<const D: usize, L: PairLaw>(sim: &Sim<D, L>, frame: &tessera_io::Frame, out: &mut Outputs) {
    let clock = sim.clock();
    let kinds = sim.kinds().len();
    for c in observe::cells(sim, frame) {
        let mut row = vec![num(clock.time), clock.step.to_string(), c.cell.to_string()];
        row.extend((0..kinds).map(|k| c.count.get(&tessera_core::KindId(k as u16)).copied().unwrap_or(0).to_string()));
        row.extend((0..3).map(|d| num(if d < D { c.centroid[d] } else { 0.0 })));
        row.extend([
            num(c.size),
            num(c.aspect_ratio),
            num(c.height),
            num(c.basement_contact),
            c.seepage.to_string(),
            num(c.membrane_strain),
            num(c.width),
        ]);
        out.cells.push(row);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_free_particle_warning_comes_once_for_particles_held_before() {
        // 200 particles of cells 0 and 1; `held` of them held, `free` from `first_free` on free
        let ties = |held: usize, first_free: usize| {
            let tie = |k: usize| {
                if k < held {
                    Tie::Held
                } else if k >= first_free {
                    Tie::Free
                } else {
                    Tie::Alone
                }
            };
            Ties {
                ties: (0..200).map(|k| (ParticleId(k as u64), tie(k))).collect(),
                cells: (0..200).map(|k| (k / 100) as i64).collect(),
            }
        };
        let mut watch = FreeWatch::default();
        // 100 free from the start (a cell in open space): nothing to say
        assert!(!watch.check(&ties(100, 100), 0.0, 0));
        // one particle held before is free now: under the 1% margin (2 of 200)
        assert!(!watch.check(&ties(99, 99), 1.0, 10));
        assert!(watch.check(&ties(90, 90), 2.0, 20));
        assert!(!watch.check(&ties(0, 0), 3.0, 30), "once per run");
    }
}
