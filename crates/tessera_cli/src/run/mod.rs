//! `tessera run`: a scene through its protocol phases into a run directory,
//! with checkpoints that resume bit for bit.
//!
//! Every file is written atomically. `summary.json` is written last, so a run
//! directory without one (or with a `status` other than `done`) is visibly
//! incomplete. What lives where: [`out_dir`] (the directory, its lock, the
//! copy of a resumed run), [`checkpoint`] (saved and checked), [`measure`]
//! (the tables' rows), [`outputs`] (the files), [`steps`] (how many steps a
//! phase takes); this module drives the phases.

mod checkpoint;
mod measure;
mod out_dir;
mod outputs;
mod progress;
mod steps;

use std::{
    collections::BTreeMap,
    path::PathBuf,
    sync::atomic::{AtomicBool, Ordering},
    time::Instant,
};

use serde_json::{Value, json};
use tessera_core::Real;
use tessera_io::write_atomic;
use tessera_mechanics::PairLaw;
use tessera_scene::{Interval, Plan, Scene, SceneLaw};
use tessera_sim::{Sim, SimError};

use checkpoint::{CHECKPOINT_FILE, Checkpoint, scene_digest};
use measure::{FreeWatch, WallInfo, cells_header, compression_strain, measure, travel, wall_infos};
use outputs::{Outputs, write_force_plots, write_frame, write_picture};
pub use progress::Progress;
use progress::{Position, Reporter};
use steps::scene_walls;
pub use steps::{expected_steps, phase_time_steps, total_steps};

use crate::{
    Tessera,
    error::{CliError, io},
    observe, scene_io,
};

/// The options of `tessera run`.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The scene file. A resume may leave it out: it then continues the
    /// scene the run directory holds (`scene.resolved.json`).
    pub scene: Option<PathBuf>,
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
    /// How the run reports its progress on standard error.
    pub progress: Progress,
    /// The run's name in progress lines (a sweep names its runs by id).
    pub label: Option<String>,
}

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// Steps taken in all.
    pub steps: u64,
    /// Simulated time, s.
    pub time: Real,
}

/// The resolved scene a run directory keeps.
const RESOLVED_SCENE_FILE: &str = "scene.resolved.json";

/// Runs a scene as `tessera run` does.
pub fn run<L: SceneLaw>(
    command: &Tessera<L>,
    options: &RunOptions,
    interrupt: &AtomicBool,
) -> Result<RunReport, CliError> {
    if let Some(dir) = options.resume.as_ref().filter(|d| !d.is_dir()) {
        return Err(CliError::BadInput(format!("--resume {}: not a run directory", dir.display())));
    }
    let scene = match (&options.scene, &options.resume) {
        (Some(path), _) => scene_io::load(path, &options.sets, options.seed)?,
        (None, Some(dir)) => scene_io::load(&dir.join(RESOLVED_SCENE_FILE), &options.sets, options.seed)?,
        (None, None) => return Err(CliError::BadInput("a scene file is needed (or --resume DIR)".into())),
    };
    match scene.dimension {
        2 => run_in::<2, L>(command, options, &scene, interrupt),
        3 => run_in::<3, L>(command, options, &scene, interrupt),
        d => Err(CliError::BadInput(format!("dimension: must be 2 or 3, got {d}"))),
    }
}

/// Builds the scene, reads and checks a checkpoint to resume from (all
/// before the run directory is touched, so a refused resume writes nothing),
/// then takes the run directory and drives the run.
fn run_in<const D: usize, L: SceneLaw>(
    command: &Tessera<L>,
    options: &RunOptions,
    scene: &Scene,
    interrupt: &AtomicBool,
) -> Result<RunReport, CliError> {
    let started = Instant::now();
    let scene_value = serde_json::to_value(scene).map_err(|e| CliError::Other(e.to_string()))?;
    let mut prepared = tessera_scene::prepare_with::<D, L>(scene, command.extensions())?;
    crate::memory::scene_fits(prepared.plan.particle_count, scene.numerics.resolution)?;
    // the stage clock costs nine clock reads per step (a fraction of a
    // microsecond against steps of milliseconds): every run reports where its
    // time went, in summary.json's `stage_seconds`
    prepared.builder = prepared.builder.threads(options.threads).time_stages(true);
    let (mut sim, plan) = prepared.build()?;
    for name in &plan.unpaired_kinds {
        tracing::warn!("kind {name} is named by no interaction pair, so nothing touches it");
    }
    let header = cells_header(&sim);
    // the walls as built: their start, which travel and strain count from,
    // and the steps the whole run is expected to take
    let walls = wall_infos(&sim, &plan);
    let dts = phase_time_steps(&mut sim, &plan)?;
    let steps = expected_steps(&plan, &scene_walls(&sim, scene), &dts);
    let expected = total_steps(&plan, &steps, scene.numerics.max_steps)?;
    let wall_names: Vec<String> = walls.iter().map(|w| w.name.clone()).collect();
    let (checkpoint, out) = match &options.resume {
        None => (None, Outputs::new(&options.out, &header, &wall_names)),
        Some(dir) => {
            out_dir::refuse_links(dir)?;
            let cp = Checkpoint::<D>::read(dir, &scene_value)?;
            let path = dir.join(CHECKPOINT_FILE);
            cp.check(&plan, scene.numerics.max_steps, &path)?;
            sim.restore_state(&cp.state)
                .map_err(|e| CliError::BadInput(format!("--resume {}: checkpoint.state.{e}", path.display())))?;
            let out = Outputs::resumed(&options.out, dir, &cp, &header, &wall_names)?;
            (Some(cp), out)
        }
    };
    let _locked = out_dir::prepare(&options.out, options.resume.as_deref())?;
    // one entry into the thread pool for the whole run, not one per step
    sim.in_pool(|sim| {
        let run = Driven { plan: &plan, walls: &walls, expected, options, scene, scene_value: &scene_value };
        drive(sim, &run, checkpoint, out, interrupt, started, command.program())
    })
}

/// What a run drives: the plan, the walls as built, the steps expected, the
/// options and the scene (as read and as written to `scene.resolved.json`).
#[derive(Clone, Copy)]
struct Driven<'a, const D: usize> {
    plan: &'a Plan<D>,
    walls: &'a [WallInfo<D>],
    expected: u64,
    options: &'a RunOptions,
    scene: &'a Scene,
    scene_value: &'a Value,
}

/// Runs a built simulation through the scene's phases, writing its outputs.
fn drive<const D: usize, L: PairLaw>(
    sim: &mut Sim<D, L>,
    run: &Driven<'_, D>,
    checkpoint: Option<Checkpoint<D>>,
    mut out: Outputs,
    interrupt: &AtomicBool,
    started: Instant,
    program: &str,
) -> Result<RunReport, CliError> {
    let Driven { plan, walls, expected, options, scene, scene_value } = *run;
    let dir = options.out.as_path();
    out_dir::subdirectories(dir, &["frames", "walls", "images"])?;
    let resolved_path = dir.join(RESOLVED_SCENE_FILE);
    let resolved_text = serde_json::to_string_pretty(&scene_value).unwrap_or_default();
    write_atomic(&resolved_path, resolved_text.as_bytes()).map_err(|e| io(&resolved_path, e))?;
    let simulation = sim.describe();
    let provenance = json!({
        "program": program,
        "tessera_version": env!("CARGO_PKG_VERSION"),
        "git_revision": env!("TESSERA_GIT_REVISION"),
        "seed": scene.seed,
        "threads": options.threads,
        "command": std::env::args().collect::<Vec<_>>(),
        "scene_file": options.scene.as_ref().map(|p| p.display().to_string()),
        "sets": options.sets,
        "resumed_from": options.resume.as_ref().map(|p| p.display().to_string()),
        "rules": simulation["rules"],
        "simulation": simulation,
    });
    let provenance_path = dir.join("provenance.json");
    write_atomic(&provenance_path, serde_json::to_string_pretty(&provenance).unwrap_or_default().as_bytes())
        .map_err(|e| io(&provenance_path, e))?;

    let (mut phase_index, mut phase_start_step, mut phase_start_time, mut previous_wall_time) = (0, 0, 0.0, 0.0);
    let mut resumed_mid_phase = false;
    let mut phase_log: Vec<Value> = Vec::new();
    let mut initial_failure = None;
    if let Some(cp) = &checkpoint {
        (phase_index, phase_start_step, phase_start_time) = (cp.phase, cp.phase_start_step, cp.phase_start_time);
        previous_wall_time = cp.wall_time_s;
        phase_log = cp.phases_done.clone();
        resumed_mid_phase = true;
    } else {
        let m = measure(sim, walls, &plan.phases[0].name);
        match m.non_finite() {
            Some(what) => initial_failure = Some(Failure::not_finite(&what, sim.clock())),
            None => {
                m.record(&mut out);
                if plan.frames.is_some() {
                    write_frame(sim, &mut out)?;
                }
            }
        }
    }

    let mut free_watch = FreeWatch::default();
    free_watch.remember(&sim.drag_ties());
    // the step as the run starts (or resumes); each phase's own is in `phases`
    let dt = sim.dt();
    let mut reporter = Reporter::new(&options.progress, options.label.clone(), expected, sim.clock().step);
    reporter.starts(sim.particle_count(), dt, checkpoint.as_ref().map(|cp| cp.state.step));
    let mut failure: Option<Failure> = initial_failure;
    // a rule that makes particles without bound is stopped while the memory
    // still holds a doubling (a division step) more
    let most_particles = (crate::memory::particles_that_fit(crate::memory::available()) / 2)
        .min(scene.numerics.max_particles)
        .min(tessera_scene::MAX_PARTICLES) as usize;
    let mut interrupted = false;

    'phases: while failure.is_none() && phase_index < plan.phases.len() {
        let phase = &plan.phases[phase_index];
        if !resumed_mid_phase {
            for (w, v) in &phase.wall_velocities {
                sim.set_wall_velocity(*w, *v);
            }
            phase_start_step = sim.clock().step;
            phase_start_time = sim.clock().time;
            if phase.integrator != sim.integrator() {
                sim.set_integrator(phase.integrator)
                    .map_err(|e| CliError::BadInput(format!("protocol[{phase_index}].integrator: {e}")))?;
            }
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
        let strain = |sim: &Sim<D, L>| phase.stop.compression.as_ref().map(|c| compression_strain(sim, walls, c));
        let clock = sim.clock();
        reporter.phase_starts(&Position {
            phase: &phase.name,
            step: clock.step,
            time_s: clock.time,
            strain: strain(sim),
        });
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
                failure = Some(Failure::Sim(e));
                break 'phases;
            }
            let clock = sim.clock();
            if sim.particle_count() > most_particles {
                failure = Some(Failure::Result(format!(
                    "the scene grew to {} particles by step {}, more than the {most_particles} this run allows \
                     (numerics.max_particles = {}, and half the memory available): a rule makes particles \
                     without bound (check its rates and targets)",
                    sim.particle_count(),
                    clock.step,
                    scene.numerics.max_particles
                )));
                break 'phases;
            }
            if plan.metrics.due(clock.step, before, clock.time) {
                let m = measure(sim, walls, &phase.name);
                if let Some(what) = m.non_finite() {
                    failure = Some(Failure::not_finite(&what, clock));
                    break 'phases;
                }
                free_watch.check(&m.ties, clock.time, clock.step);
                m.record(&mut out);
            }
            if plan.frames.is_some_and(|f| f.due(clock.step, before, clock.time)) {
                write_frame(sim, &mut out)?;
            }
            if plan.images.is_some_and(|f| f.due(clock.step, before, clock.time)) {
                let path = dir.join(format!("images/{:06}.png", out.images));
                write_picture(sim, plan, &path, strain(sim))?;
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
                let at = Position { phase: &phase.name, step: clock.step, time_s: clock.time, strain: strain(sim) };
                reporter.tick(&at);
            }
        };
        let clock = sim.clock();
        if let Some(c) = phase.stop.compression.as_ref().filter(|_| stopped_by == "compression") {
            let reached = compression_strain(sim, walls, c);
            if reached > c.strain * (1.0 + OVERSHOOT) {
                failure = Some(Failure::Result(format!(
                    "protocol[{phase_index}].stop.compression: phase `{}` ended at strain {reached:.4e}, past its \
                     target {:.4e} by more than {:.0}%: one step moves the wall too far (step {:.4e} s); lower \
                     the wall's speed or the step",
                    phase.name,
                    c.strain,
                    OVERSHOOT * 100.0,
                    sim.dt()
                )));
                break 'phases;
            }
        }
        let at_end = measure(sim, walls, &phase.name);
        if let Some(what) = at_end.non_finite() {
            failure = Some(Failure::not_finite(&what, clock));
            break 'phases;
        }
        if plan.images_at_phase_ends {
            write_picture(sim, plan, &dir.join(format!("images/{}.png", phase.name)), strain(sim))?;
        }
        let at_end: serde_json::Map<String, Value> = at_end.named.into_iter().map(|(k, v)| (k, json!(v))).collect();
        phase_log.push(json!({
            "name": phase.name,
            "end_step": clock.step,
            "end_time_s": clock.time,
            "stopped_by": stopped_by,
            "mass_scale": sim.mass_scale(),
            "safety": sim.time_step_safety(),
            "integrator": sim.integrator().name(),
            "dt_s": sim.dt(),
            "metrics": at_end,
        }));
        phase_index += 1;
    }
    reporter.finish();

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
    let last = measure(sim, walls, last_phase);
    let finite = last.non_finite().is_none();
    let finals: Vec<(String, f64)> = last.named.iter().filter(|(_, v)| v.is_finite()).cloned().collect();
    if finite && out.metrics.rows().last().is_none_or(|r| r[1] != clock.step.to_string()) {
        last.record(&mut out);
    }
    if finite && plan.frames.is_some() && out.frames.last().is_none_or(|f| f.0 != clock.time) {
        write_frame(sim, &mut out)?;
    }
    let final_strain = plan
        .phases
        .get(phase_index.min(plan.phases.len() - 1))
        .and_then(|p| p.stop.compression.as_ref().map(|c| compression_strain(sim, walls, c)));
    write_picture(sim, plan, &dir.join("final.png"), final_strain)?;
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
    if let Some(Failure::Result(message)) = &failure {
        summary["error"] = json!({ "message": message, "step": clock.step, "time_s": clock.time });
    }
    if let Some(Failure::Sim(SimError::Unstable(e))) = &failure {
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
    match failure {
        Some(Failure::Sim(SimError::Unstable(e))) => return Err(CliError::Unstable(e.to_string())),
        Some(Failure::Result(message)) => return Err(CliError::Unstable(message)),
        None => {}
    }
    if interrupted {
        return Err(CliError::Other(format!(
            "interrupted at step {}; a checkpoint is in {}: continue with `{} run --resume {}`",
            clock.step,
            dir.display(),
            crate::shell::quote(program),
            crate::shell::quote(&dir.display().to_string())
        )));
    }
    Ok(RunReport { steps: clock.step, time: clock.time })
}

/// How far past its target strain a compression phase may end (one step's
/// travel of the wall, at any sound speed and step, is far less).
const OVERSHOOT: Real = 0.01;

/// Why a run ended before its protocol did.
enum Failure {
    /// A step failed (the simulation went unstable).
    Sim(SimError),
    /// A result the run would report is wrong: not finite, or a phase that
    /// overshot its stop. The message says which, where and when.
    Result(String),
}

impl Failure {
    fn not_finite(what: &str, clock: tessera_sim::Clock) -> Self {
        Self::Result(format!(
            "{what} is not finite at step {} (t = {:.4e} s): the state is no longer physical, so the run stops \
             before writing it",
            clock.step, clock.time
        ))
    }
}

/// Flushes the outputs, then saves where the run stands beside them.
fn write_checkpoint<const D: usize, L: PairLaw>(
    sim: &Sim<D, L>,
    scene: &Value,
    (phase, phase_start_step, phase_start_time): (usize, u64, Real),
    phases_done: &[Value],
    out: &mut Outputs,
    wall_time_s: f64,
) -> Result<(), CliError> {
    let cp = Checkpoint {
        scene_sha256: scene_digest(scene),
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
    cp.write(&out.dir)
}
