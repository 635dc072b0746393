//! `tessera run`: a scene through its protocol phases into a run directory,
//! with checkpoints that resume bit for bit.
//!
//! Every file is written atomically. `summary.json` is written last, so a run
//! directory without one (or with a `status` other than `done`) is visibly
//! incomplete.

use std::{
    collections::{BTreeMap, BTreeSet},
    fs,
    path::{Path, PathBuf},
    sync::atomic::{AtomicBool, Ordering},
    time::Instant,
};

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use tessera_core::{ParticleId, Real, Vector};
use tessera_io::{Series, Table, render_png, svg_plot, write_atomic};
use tessera_mechanics::{PaperLaw, anchoring::Tie};
use tessera_scene::{Interval, Plan, Scene};
use tessera_sim::{Sim, SimError, SimState};

use crate::{
    error::{CliError, io},
    observe, scene_io,
};

/// The options of `tessera run`.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The scene file.
    pub scene: PathBuf,
    /// The run directory.
    pub out: PathBuf,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Replaces the scene's seed.
    pub seed: Option<u64>,
    /// `PATH=VALUE` overrides.
    pub sets: Vec<String>,
    /// A run directory to continue from its checkpoint.
    pub resume: Option<PathBuf>,
    /// Whether to draw a progress bar (on a terminal).
    pub progress: bool,
}

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// Steps taken in all.
    pub steps: u64,
    /// Simulated time, s.
    pub time: Real,
}

/// A checkpoint: the resolved scene it belongs to, the simulation state, and
/// where the run stood in its protocol and outputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound(deserialize = ""))]
struct Checkpoint<const D: usize> {
    format: String,
    version: u32,
    scene: Value,
    state: SimState<D>,
    phase: usize,
    phase_start_step: u64,
    phase_start_time: Real,
    frames: Vec<(Real, String)>,
    images: u64,
    metrics_rows: usize,
    walls_rows: usize,
    force_rows: usize,
    cells_rows: usize,
    phases_done: Vec<Value>,
    wall_time_s: f64,
}

const CHECKPOINT_FORMAT: &str = "tessera-checkpoint";
const CHECKPOINT_FILE: &str = "checkpoint.json";

const METRICS_HEADER: &[&str] = &[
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
const WALLS_HEADER: &[&str] = &[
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
const FORCE_HEADER: &[&str] =
    &["time_s", "step", "wall", "displacement_m", "strain", "force_N", "force_eq13_N", "force_geometric_N"];

/// Runs a scene as `tessera run` does.
pub fn run(options: &RunOptions, interrupt: &AtomicBool) -> Result<RunReport, CliError> {
    let scene = scene_io::load(&options.scene, &options.sets, options.seed)?;
    let resume_from = match &options.resume {
        Some(dir) => Some(read_checkpoint_value(dir)?),
        None => None,
    };
    prepare_out_dir(options)?;
    match scene.dimension {
        2 => run_in::<2>(options, &scene, resume_from, interrupt),
        3 => run_in::<3>(options, &scene, resume_from, interrupt),
        d => Err(CliError::BadInput(format!("dimension: must be 2 or 3, got {d}"))),
    }
}

fn read_checkpoint_value(dir: &Path) -> Result<Value, CliError> {
    let path = dir.join(CHECKPOINT_FILE);
    let text = fs::read_to_string(&path)
        .map_err(|e| CliError::BadInput(format!("--resume {}: no readable checkpoint ({e})", dir.display())))?;
    serde_json::from_str(&text).map_err(|e| CliError::BadInput(format!("--resume {}: {e}", path.display())))
}

/// The run directory must be new or empty, unless the run resumes in place; a
/// resume into a new directory copies the old one first. Nothing is overwritten.
fn prepare_out_dir(options: &RunOptions) -> Result<(), CliError> {
    let out = &options.out;
    let same = options
        .resume
        .as_ref()
        .is_some_and(|r| fs::canonicalize(r).ok().zip(fs::canonicalize(out).ok()).is_some_and(|(a, b)| a == b));
    if same {
        return Ok(());
    }
    if out.exists() && fs::read_dir(out).map_err(|e| io(out, e))?.next().is_some() {
        return Err(CliError::BadInput(format!(
            "--out {}: the directory exists and is not empty; choose a new one (nothing was overwritten)",
            out.display()
        )));
    }
    fs::create_dir_all(out).map_err(|e| io(out, e))?;
    if let Some(from) = &options.resume {
        copy_dir(from, out)?;
    }
    Ok(())
}

fn copy_dir(from: &Path, to: &Path) -> Result<(), CliError> {
    for entry in fs::read_dir(from).map_err(|e| io(from, e))? {
        let entry = entry.map_err(|e| io(from, e))?;
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            fs::create_dir_all(&target).map_err(|e| io(&target, e))?;
            copy_dir(&entry.path(), &target)?;
        } else {
            fs::copy(entry.path(), &target).map_err(|e| io(&target, e))?;
        }
    }
    Ok(())
}

/// The run's outputs as they accumulate.
struct Outputs<'a> {
    dir: &'a Path,
    metrics: Table,
    walls: Table,
    force: Table,
    cells: Table,
    frames: Vec<(Real, String)>,
    images: u64,
    last_flush: Instant,
}

impl Outputs<'_> {
    fn flush(&mut self) -> Result<(), CliError> {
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
        let path = self.dir.join("frames.pvd");
        write_atomic(&path, tessera_io::pvd(&self.frames).as_bytes()).map_err(|e| io(&path, e))?;
        self.last_flush = Instant::now();
        Ok(())
    }
}

/// Wall geometry the metrics need: initial point, normal, and the reference
/// length of a compression, if any phase names one.
struct WallInfo<const D: usize> {
    name: String,
    start: Vector<D>,
    normal: Vector<D>,
    moving: bool,
    reference_length: Option<Real>,
}

fn wall_infos<const D: usize>(sim: &Sim<D, PaperLaw>, plan: &Plan<D>) -> Vec<WallInfo<D>> {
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

fn travel<const D: usize>(sim: &Sim<D, PaperLaw>, info: &WallInfo<D>, index: usize) -> Real {
    let w = &sim.walls()[index];
    (w.origin + w.velocity * sim.clock().time - info.start).dot(&info.normal)
}

fn num(v: f64) -> String {
    format!("{v:e}")
}

/// One row set of `metrics.csv`, `walls.csv` and `force_displacement.csv`, and
/// the same values by name for `summary.json`.
struct Measurement {
    metrics: Vec<String>,
    walls: Vec<Vec<String>>,
    force: Vec<Vec<String>>,
    named: Vec<(String, f64)>,
    ties: Ties,
}

/// What the drag ties each particle to ([`Sim::drag_ties`]) at one
/// measurement, sorted by id, with each particle's cell (-1: none).
struct Ties {
    ties: Vec<(ParticleId, Tie)>,
    cells: Vec<i64>,
}

impl Ties {
    fn read<const D: usize>(sim: &Sim<D, PaperLaw>, frame: &tessera_io::Frame) -> Self {
        let ties = sim.drag_ties();
        let cells =
            ties.iter().map(|(id, _)| frame.id.binary_search(&id.0).map_or(-1, |row| frame.cell[row])).collect();
        Self { ties, cells }
    }

    fn free(&self) -> usize {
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
struct FreeWatch {
    held: BTreeSet<u64>,
    said: bool,
}

impl FreeWatch {
    /// Remembers the particles held now.
    fn remember(&mut self, ties: &[(ParticleId, Tie)]) {
        self.held.extend(ties.iter().filter(|(_, t)| *t == Tie::Held).map(|(id, _)| id.0));
    }

    /// Logs the warning if it is due at this measurement, and remembers the
    /// particles held now; returns whether it warned.
    fn check(&mut self, ties: &Ties, time: Real, step: u64) -> bool {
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
    /// Appends the rows to the tables; returns the named values.
    fn record(self, out: &mut Outputs) -> Vec<(String, f64)> {
        out.metrics.push(self.metrics);
        self.walls.into_iter().for_each(|r| out.walls.push(r));
        self.force.into_iter().for_each(|r| out.force.push(r));
        self.named
    }
}

fn measure<const D: usize>(sim: &mut Sim<D, PaperLaw>, walls: &[WallInfo<D>], phase: &str) -> Measurement {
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
        let normal_force = -force.dot(&info.normal);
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
fn section_plate_forces<const D: usize>(
    sim: &mut Sim<D, PaperLaw>,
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
fn cells_header<const D: usize>(sim: &Sim<D, PaperLaw>) -> Vec<String> {
    let mut h: Vec<String> = ["time_s", "step", "cell"].map(String::from).to_vec();
    h.extend(sim.kinds().iter().map(|(_, k)| format!("n_{}", k.name)));
    h.extend(["centroid_x_m", "centroid_y_m", "centroid_z_m"].map(String::from));
    let (size, contact) = if D == 2 { ("area_m2", "bm_contact_length_m") } else { ("volume_m3", "bm_contact_area_m2") };
    h.extend([size, "aspect_ratio", "height_m", contact, "seepage", "membrane_strain", "width_m"].map(String::from));
    h
}

fn record_cells<const D: usize>(sim: &Sim<D, PaperLaw>, frame: &tessera_io::Frame, out: &mut Outputs) {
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

fn write_frame<const D: usize>(sim: &mut Sim<D, PaperLaw>, out: &mut Outputs) -> Result<(), CliError> {
    let frame = observe::frame(sim);
    record_cells(sim, &frame, out);
    let name = format!("frames/{:06}.vtp", out.frames.len());
    let path = out.dir.join(&name);
    write_atomic(&path, tessera_io::vtp(&frame).as_bytes()).map_err(|e| io(&path, e))?;
    out.frames.push((sim.clock().time, name));
    out.flush()
}

fn write_picture<const D: usize>(sim: &mut Sim<D, PaperLaw>, plan: &Plan<D>, path: &Path) -> Result<(), CliError> {
    let frame = observe::frame(sim);
    let input = observe::picture(&frame, D, observe::wall_marks(sim), plan.colour_by);
    let png = render_png(&input, plan.width_px).map_err(|e| io(path, e))?;
    write_atomic(path, &png).map_err(|e| io(path, e))
}

/// Each phase's time step: the step chosen at set-up, or the one chosen
/// for the phase's mass scale (`protocol[i].mass_scale`) and safety factor
/// (`protocol[i].safety`; the step is that factor times the critical step).
pub fn phase_time_steps<const D: usize>(sim: &mut Sim<D, PaperLaw>, plan: &Plan<D>) -> Result<Vec<Real>, CliError> {
    let (here, safety_here) = (sim.mass_scale(), sim.time_step_safety());
    plan.phases
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let at_masses = if p.mass_scale == here {
                sim.dt()
            } else {
                sim.time_step_at_mass_scale(p.mass_scale)
                    .map_err(|e| CliError::BadInput(format!("protocol[{i}].mass_scale: {e}")))?
            };
            Ok(match (p.safety, safety_here) {
                (Some(phase), Some(now)) if phase != now => at_masses / now * phase,
                _ => at_masses,
            })
        })
        .collect()
}

/// Expected steps of each phase at its time step (`dts`, one per phase). A
/// compression stop counts the wall's travel since t = 0, so a phase that
/// continues a compression begun in an earlier one takes only the remaining
/// travel.
pub fn expected_steps<const D: usize>(plan: &Plan<D>, walls: &[tessera_mechanics::Wall<D>], dts: &[Real]) -> Vec<u64> {
    let mut velocity: Vec<Vector<D>> = walls.iter().map(|w| w.velocity).collect();
    let mut travel: Vec<Real> = vec![0.0; walls.len()];
    plan.phases
        .iter()
        .zip(dts)
        .map(|(p, &dt)| {
            for (w, v) in &p.wall_velocities {
                velocity[*w] = *v;
            }
            let mut n = u64::MAX;
            if let Some(s) = p.stop.steps {
                n = n.min(s);
            }
            if let Some(t) = p.stop.time {
                n = n.min((t / dt).ceil() as u64);
            }
            if let Some(c) = &p.stop.compression {
                let speed = velocity[c.wall].dot(&walls[c.wall].normal);
                if speed > 0.0 {
                    let remaining = (c.strain * c.reference_length - travel[c.wall]).max(0.0);
                    n = n.min((remaining / speed / dt).ceil() as u64);
                }
            }
            if n != u64::MAX {
                for (t, (v, w)) in travel.iter_mut().zip(velocity.iter().zip(walls)) {
                    *t += v.dot(&w.normal) * n as Real * dt;
                }
            }
            n
        })
        .collect()
}

#[allow(clippy::too_many_lines)]
fn run_in<const D: usize>(
    options: &RunOptions,
    scene: &Scene,
    resume: Option<Value>,
    interrupt: &AtomicBool,
) -> Result<RunReport, CliError> {
    let started = Instant::now();
    let scene_value = serde_json::to_value(scene).map_err(|e| CliError::Other(e.to_string()))?;
    let checkpoint: Option<Checkpoint<D>> = match resume {
        None => None,
        Some(v) => {
            let cp: Checkpoint<D> = serde_json::from_value(v)
                .map_err(|e| CliError::BadInput(format!("--resume: not a {D}D Tessera checkpoint ({e})")))?;
            if cp.format != CHECKPOINT_FORMAT || cp.version != 1 {
                return Err(CliError::BadInput(format!(
                    "--resume: unsupported checkpoint {} v{}",
                    cp.format, cp.version
                )));
            }
            if cp.scene != scene_value {
                return Err(CliError::BadInput(
                    "--resume: the checkpoint was written for a different scene (compare scene.resolved.json; the same --set and --seed must be given)".into(),
                ));
            }
            Some(cp)
        }
    };
    let mut prepared = tessera_scene::prepare_with::<D>(scene, &crate::registry::rules::<D>())?;
    // the stage clock costs nine clock reads per step (a fraction of a
    // microsecond against steps of milliseconds): every run reports where its
    // time went, in summary.json's `stage_seconds`
    prepared.builder = prepared.builder.threads(options.threads).time_stages(true);
    let (mut sim, plan) = prepared.build()?;
    // one entry into the thread pool for the whole run, not one per step
    sim.in_pool(|sim| drive(sim, &plan, options, scene, &scene_value, checkpoint, interrupt, started))
}

/// Runs a built simulation through the scene's phases, writing its outputs.
#[allow(clippy::too_many_arguments)]
fn drive<const D: usize>(
    sim: &mut Sim<D, PaperLaw>,
    plan: &Plan<D>,
    options: &RunOptions,
    scene: &Scene,
    scene_value: &Value,
    checkpoint: Option<Checkpoint<D>>,
    interrupt: &AtomicBool,
    started: Instant,
) -> Result<RunReport, CliError> {
    let dir = options.out.as_path();
    for sub in ["frames", "images"] {
        fs::create_dir_all(dir.join(sub)).map_err(|e| io(&dir.join(sub), e))?;
    }
    let resolved_path = dir.join("scene.resolved.json");
    let resolved_text = serde_json::to_string_pretty(&scene_value).unwrap_or_default();
    write_atomic(&resolved_path, resolved_text.as_bytes()).map_err(|e| io(&resolved_path, e))?;
    let provenance = json!({
        "tessera_version": env!("CARGO_PKG_VERSION"),
        "git_revision": env!("TESSERA_GIT_REVISION"),
        "seed": scene.seed,
        "threads": options.threads,
        "command": std::env::args().collect::<Vec<_>>(),
        "scene_file": options.scene.display().to_string(),
        "sets": options.sets,
        "resumed_from": options.resume.as_ref().map(|p| p.display().to_string()),
        "simulation": sim.describe(),
        "plugins": [],
        "rules": [],
    });
    let provenance_path = dir.join("provenance.json");
    write_atomic(&provenance_path, serde_json::to_string_pretty(&provenance).unwrap_or_default().as_bytes())
        .map_err(|e| io(&provenance_path, e))?;

    let walls = wall_infos(sim, plan);
    let cells_header = cells_header(sim);
    let mut out = Outputs {
        dir,
        metrics: Table::new(METRICS_HEADER),
        walls: Table::new(WALLS_HEADER),
        force: Table::new(FORCE_HEADER),
        cells: Table::new(&cells_header.iter().map(String::as_str).collect::<Vec<_>>()),
        frames: Vec::new(),
        images: 0,
        last_flush: Instant::now(),
    };
    let (mut phase_index, mut phase_start_step, mut phase_start_time, mut previous_wall_time) = (0, 0, 0.0, 0.0);
    let mut resumed_mid_phase = false;
    let mut phase_log: Vec<Value> = Vec::new();
    if let Some(cp) = &checkpoint {
        sim.restore_state(&cp.state).map_err(|e| CliError::BadInput(format!("--resume: {e}")))?;
        let read = |name: &str, header: &[&str], rows: usize| -> Result<Table, CliError> {
            let path = dir.join(name);
            let mut t = Table::read(&path, header).map_err(|e| CliError::BadInput(format!("--resume: {e}")))?;
            if t.len() < rows {
                return Err(CliError::BadInput(format!(
                    "--resume: {} has fewer rows than its checkpoint",
                    path.display()
                )));
            }
            t.truncate(rows);
            Ok(t)
        };
        out.metrics = read("metrics.csv", METRICS_HEADER, cp.metrics_rows)?;
        out.walls = read("walls.csv", WALLS_HEADER, cp.walls_rows)?;
        out.force = read("force_displacement.csv", FORCE_HEADER, cp.force_rows)?;
        let header: Vec<&str> = cells_header.iter().map(String::as_str).collect();
        out.cells = read("cells.csv", &header, cp.cells_rows)?;
        out.frames = cp.frames.clone();
        out.images = cp.images;
        (phase_index, phase_start_step, phase_start_time) = (cp.phase, cp.phase_start_step, cp.phase_start_time);
        previous_wall_time = cp.wall_time_s;
        phase_log = cp.phases_done.clone();
        resumed_mid_phase = true;
        tracing::info!(step = cp.state.step, "resumed from checkpoint");
    } else {
        measure(sim, &walls, &plan.phases[0].name).record(&mut out);
        if plan.frames.is_some() {
            write_frame(sim, &mut out)?;
        }
    }

    let mut free_watch = FreeWatch::default();
    free_watch.remember(&sim.drag_ties());
    // the step as the run starts (or resumes); each phase's own is in `phases`
    let dt = sim.dt();
    let dts = phase_time_steps(sim, plan)?;
    let expected: u64 =
        expected_steps(plan, &scene_walls(sim, scene), &dts).iter().fold(0u64, |a, &b| a.saturating_add(b));
    let bar = progress_bar(options.progress, expected, sim.clock().step);
    let mut failure: Option<SimError> = None;
    let (mut last_log, first_step) = (Instant::now(), sim.clock().step);
    let mut interrupted = false;

    'phases: while phase_index < plan.phases.len() {
        let phase = &plan.phases[phase_index];
        if !resumed_mid_phase {
            for (w, v) in &phase.wall_velocities {
                sim.set_wall_velocity(*w, *v);
            }
            phase_start_step = sim.clock().step;
            phase_start_time = sim.clock().time;
            if let Some(safety) = phase.safety
                && Some(safety) != sim.time_step_safety()
            {
                sim.set_time_step_safety(safety)
                    .map_err(|e| CliError::BadInput(format!("protocol[{phase_index}].safety: {e}")))?;
            }
            if phase.mass_scale != sim.mass_scale() {
                sim.set_mass_scale(phase.mass_scale)
                    .map_err(|e| CliError::BadInput(format!("protocol[{phase_index}].mass_scale: {e}")))?;
            }
        }
        resumed_mid_phase = false;
        sim.set_phase(&phase.name);
        tracing::info!(phase = %phase.name, step = sim.clock().step, time_s = sim.clock().time, "phase starts");
        let stopped_by = loop {
            let clock = sim.clock();
            if let Some(s) = phase.stop.steps
                && clock.step - phase_start_step >= s
            {
                break "steps";
            }
            if let Some(t) = phase.stop.time
                && clock.time - phase_start_time >= t * (1.0 - 1e-12)
            {
                break "time";
            }
            if let Some(c) = &phase.stop.compression
                && travel(sim, &walls[c.wall], c.wall) >= c.strain * c.reference_length
            {
                break "compression";
            }
            if interrupt.load(Ordering::SeqCst) {
                interrupted = true;
                break 'phases;
            }
            let before = clock.time;
            if let Err(e) = sim.step() {
                failure = Some(e);
                break 'phases;
            }
            let clock = sim.clock();
            if plan.metrics.due(clock.step, before, clock.time) {
                let m = measure(sim, &walls, &phase.name);
                free_watch.check(&m.ties, clock.time, clock.step);
                m.record(&mut out);
            }
            if plan.frames.is_some_and(|f| f.due(clock.step, before, clock.time)) {
                write_frame(sim, &mut out)?;
            }
            if plan.images.is_some_and(|f| f.due(clock.step, before, clock.time)) {
                let path = dir.join(format!("images/{:06}.png", out.images));
                write_picture(sim, plan, &path)?;
                out.images += 1;
            }
            if plan.checkpoint.is_some_and(|f: Interval| f.due(clock.step, before, clock.time)) {
                let wall = previous_wall_time + started.elapsed().as_secs_f64();
                write_checkpoint(
                    sim,
                    scene_value,
                    (phase_index, phase_start_step, phase_start_time),
                    &phase_log,
                    &mut out,
                    wall,
                )?;
            }
            if out.last_flush.elapsed().as_secs_f64() > 2.0 {
                out.flush()?;
            }
            if clock.step.is_multiple_of(64) {
                bar.set_position(clock.step);
                bar.set_message(format!("t = {:.4e} s, phase {}", clock.time, phase.name));
                if last_log.elapsed().as_secs_f64() > 10.0 {
                    last_log = Instant::now();
                    let rate = (clock.step - first_step) as f64 / started.elapsed().as_secs_f64().max(1e-9);
                    tracing::info!(
                        step = clock.step,
                        time_s = clock.time,
                        steps_per_s = rate,
                        expected_steps = expected,
                        "progress"
                    );
                }
            }
        };
        if plan.images_at_phase_ends {
            write_picture(sim, plan, &dir.join(format!("images/{}.png", phase.name)))?;
        }
        let clock = sim.clock();
        let at_end: serde_json::Map<String, Value> =
            measure(sim, &walls, &phase.name).named.into_iter().map(|(k, v)| (k, json!(v))).collect();
        phase_log.push(json!({
            "name": phase.name,
            "end_step": clock.step,
            "end_time_s": clock.time,
            "stopped_by": stopped_by,
            "mass_scale": sim.mass_scale(),
            "safety": sim.time_step_safety(),
            "dt_s": sim.dt(),
            "metrics": at_end,
        }));
        phase_index += 1;
    }
    bar.finish_and_clear();

    let clock = sim.clock();
    let wall_time = previous_wall_time + started.elapsed().as_secs_f64();
    if failure.is_none() {
        // an unstable state is never checkpointed; a finished run's checkpoint
        // resumes into the same ending
        write_checkpoint(
            sim,
            scene_value,
            (phase_index, phase_start_step, phase_start_time),
            &phase_log,
            &mut out,
            wall_time,
        )?;
    }
    // the final state (the last good one when the run went unstable)
    let last_phase = plan.phases.get(phase_index.min(plan.phases.len() - 1)).map_or("", |p| p.name.as_str());
    let last = measure(sim, &walls, last_phase);
    let finals = last.named.clone();
    if out.metrics.rows().last().is_none_or(|r| r[1] != clock.step.to_string()) {
        last.record(&mut out);
    }
    if plan.frames.is_some() && out.frames.last().is_none_or(|f| f.0 != clock.time) {
        write_frame(sim, &mut out)?;
    }
    write_picture(sim, plan, &dir.join("final.png"))?;
    write_force_plots(&out, dir)?;
    out.flush()?;

    let status = if failure.is_some() {
        "unstable"
    } else if interrupted {
        "interrupted"
    } else {
        "done"
    };
    let mut by_kind = BTreeMap::new();
    let frame = observe::frame(sim);
    for k in &frame.kind {
        *by_kind.entry(sim.kinds().name(tessera_core::KindId(*k as u16)).to_string()).or_insert(0u64) += 1;
    }
    let mut metrics = serde_json::Map::new();
    for (k, v) in &finals {
        metrics.insert(k.clone(), json!(v));
    }
    let mut summary = json!({
        "status": status,
        "steps": clock.step,
        "dt_s": dt,
        "critical_dt_s": sim.critical_step().dt,
        "critical_dt_source": sim.critical_step_source(),
        "sim_time_s": clock.time,
        "wall_time_s": wall_time,
        "threads": options.threads,
        "seed": scene.seed,
        "particles": {"total": frame.kind.len(), "by_kind": by_kind},
        "phases": phase_log,
        "frames": out.frames.len(),
        "neighbour_rebuilds": sim.neighbour_rebuilds(),
        "metrics": metrics,
    });
    if let Some(times) = sim.stage_times() {
        let stages: serde_json::Map<String, serde_json::Value> =
            times.stages().map(|(set, d)| (format!("{set:?}").to_lowercase(), json!(d.as_secs_f64()))).collect();
        summary["stage_seconds"] = serde_json::Value::Object(stages);
    }
    if let Some(SimError::Unstable(e)) = &failure {
        summary["error"] = json!({
            "message": e.to_string(),
            "step": e.step,
            "time_s": e.time,
            "particle": e.particle.0,
            "partner": e.partner.map(|p| p.0),
            "quantity": format!("{:?}", e.quantity),
            "value": e.value,
            "limit": e.limit,
        });
    }
    let summary_path = dir.join("summary.json");
    write_atomic(&summary_path, serde_json::to_string_pretty(&summary).unwrap_or_default().as_bytes())
        .map_err(|e| io(&summary_path, e))?;
    if let Some(SimError::Unstable(e)) = failure {
        return Err(CliError::Unstable(e.to_string()));
    }
    if interrupted {
        return Err(CliError::Other(format!(
            "interrupted at step {}; a checkpoint is in {}: continue with `tessera run {} --out {} --resume {}`",
            clock.step,
            dir.display(),
            options.scene.display(),
            dir.display(),
            dir.display()
        )));
    }
    Ok(RunReport { steps: clock.step, time: clock.time })
}

/// The walls as the scene starts them (for the expected step count).
fn scene_walls<const D: usize>(sim: &Sim<D, PaperLaw>, scene: &Scene) -> Vec<tessera_mechanics::Wall<D>> {
    let mut walls = sim.walls().to_vec();
    for (w, entry) in walls.iter_mut().zip(&scene.walls) {
        w.velocity = entry.velocity.as_deref().map_or(Vector::zeros(), |v| Vector::<D>::from_fn(|i, _| v[i]));
    }
    walls
}

fn write_checkpoint<const D: usize>(
    sim: &Sim<D, PaperLaw>,
    scene: &Value,
    (phase, phase_start_step, phase_start_time): (usize, u64, Real),
    phases_done: &[Value],
    out: &mut Outputs,
    wall_time_s: f64,
) -> Result<(), CliError> {
    let cp = Checkpoint {
        format: CHECKPOINT_FORMAT.into(),
        version: 1,
        scene: scene.clone(),
        state: sim.save_state(),
        phase,
        phase_start_step,
        phase_start_time,
        frames: out.frames.clone(),
        images: out.images,
        metrics_rows: out.metrics.len(),
        walls_rows: out.walls.len(),
        force_rows: out.force.len(),
        cells_rows: out.cells.len(),
        phases_done: phases_done.to_vec(),
        wall_time_s,
    };
    out.flush()?;
    let path = out.dir.join(CHECKPOINT_FILE);
    let text = serde_json::to_string(&cp).map_err(|e| CliError::Other(e.to_string()))?;
    write_atomic(&path, text.as_bytes()).map_err(|e| io(&path, e))
}

/// The force-displacement plots: the wall reaction (`force_displacement.svg`)
/// and, for a 2D section, eq 13's plate force (`force_eq13.svg`).
fn write_force_plots(out: &Outputs, dir: &Path) -> Result<(), CliError> {
    let plots = [
        (5, "force_displacement.svg", "Force against wall displacement", "force on the wall (N)"),
        (6, "force_eq13.svg", "Plate force (eq 13) against wall displacement", "eq 13 plate force (N)"),
    ];
    for (column, file, title, y_label) in plots {
        let mut series: Vec<Series> = Vec::new();
        for row in out.force.rows() {
            let (Ok(x), Ok(y)) = (row[3].parse::<f64>(), row[column].parse::<f64>()) else { continue };
            match series.iter_mut().find(|s| s.name == row[2]) {
                Some(s) => s.points.push((x, y)),
                None => series.push(Series { name: row[2].clone(), points: vec![(x, y)] }),
            }
        }
        if series.is_empty() {
            continue;
        }
        let svg = svg_plot(title, "wall displacement (m)", y_label, &series);
        let path = dir.join(file);
        write_atomic(&path, svg.as_bytes()).map_err(|e| io(&path, e))?;
    }
    Ok(())
}

fn progress_bar(enabled: bool, total: u64, position: u64) -> indicatif::ProgressBar {
    if !enabled {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(Some(total), indicatif::ProgressDrawTarget::stderr());
    if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:30} step {pos}/{len} ({per_sec}, ETA {eta}) {msg}")
    {
        bar.set_style(style);
    }
    bar.set_position(position);
    bar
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
