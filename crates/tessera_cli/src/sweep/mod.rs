//! `tessera sweep`: a parameter grid over `--set` paths.
//!
//! `--out DIR` plans the sweep into DIR and runs it here, `--jobs` runs at a
//! time; `--plan DIR` only plans it, with a Slurm job-array script that runs
//! the same scenes on a cluster; `--collect DIR` gathers what the runs left
//! into `sweep.csv` and `contact_sheet.png`. Every run is reproducible from
//! its own resolved scene, `DIR/scenes/run_NNN.json`.

mod collect;
mod plan;
mod spec;

use std::{
    fs,
    path::{Path, PathBuf},
    sync::atomic::{AtomicBool, AtomicUsize, Ordering},
    time::Instant,
};

use crate::{
    Tessera,
    error::CliError,
    run::{Progress, RunOptions},
};

/// What `tessera sweep` is asked to do.
#[derive(Clone, Debug)]
pub enum SweepMode {
    /// Plan into the directory and run every run here.
    Run(PathBuf),
    /// Plan into the directory only (scenes and a Slurm script).
    Plan(PathBuf),
    /// Gather the results of a planned sweep's directory.
    Collect(PathBuf),
}

/// The options of `tessera sweep`.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The sweep file (not needed to collect).
    pub sweep: Option<PathBuf>,
    /// Run, plan or collect.
    pub mode: SweepMode,
    /// Runs at a time (0: one per core).
    pub jobs: usize,
    /// Worker threads of each run.
    pub threads: usize,
    /// How the sweep reports: each run's lines carry its id; a bar (which
    /// runs side by side cannot share) reports as lines do without them,
    /// one line as each run ends.
    pub progress: Progress,
}

/// What a sweep reports.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Runs in the sweep.
    pub runs: usize,
    /// Runs that finished (`done`).
    pub done: usize,
    /// The sweep directory.
    pub dir: PathBuf,
}

/// Runs `tessera sweep`. A sweep whose runs did not all finish returns an
/// error after writing what there is: exit code 3 when some went unstable, 1
/// when some failed, were interrupted or have not run.
pub fn sweep<L: tessera_scene::SceneLaw>(
    command: &Tessera<L>,
    options: &SweepOptions,
    interrupt: &AtomicBool,
) -> Result<SweepReport, CliError> {
    let spec_file = || {
        options
            .sweep
            .as_deref()
            .ok_or_else(|| CliError::BadInput("a sweep file is needed to plan or run a sweep".into()))
    };
    let dir = match &options.mode {
        SweepMode::Plan(dir) => {
            let file = spec_file()?;
            let planned = plan::write(command, file, &spec::read(file)?, dir)?;
            options.progress.say(&format!(
                "planned {} runs in {}: submit with `cd {} && sbatch sweep.sbatch`, then `{} sweep --collect {}`",
                planned.runs.len(),
                dir.display(),
                dir.display(),
                command.program(),
                dir.display()
            ));
            return Ok(SweepReport { runs: planned.runs.len(), done: 0, dir: dir.clone() });
        }
        SweepMode::Run(dir) => {
            let file = spec_file()?;
            let planned = plan::write(command, file, &spec::read(file)?, dir)?;
            run_all(command, &planned, dir, options, interrupt)?;
            dir
        }
        SweepMode::Collect(dir) => dir,
    };
    let collected = collect::collect(dir)?;
    let (runs, done) = (collected.results.len(), collected.count("done"));
    let report = SweepReport { runs, done, dir: dir.clone() };
    if done == runs {
        return Ok(report);
    }
    let unfinished: Vec<String> = ["unstable", "failed", "interrupted", "missing"]
        .into_iter()
        .filter_map(|s| match collected.count(s) {
            0 => None,
            n => Some(format!("{n} {s}")),
        })
        .collect();
    let message =
        format!("{done} of {runs} runs done ({}); see {}", unfinished.join(", "), dir.join("sweep.csv").display());
    if collected.count("unstable") > 0 && collected.count("unstable") + done == runs {
        Err(CliError::Unstable(message))
    } else {
        Err(CliError::Other(message))
    }
}

/// Runs every planned run, `jobs` at a time, each from its resolved scene.
fn run_all<L: tessera_scene::SceneLaw>(
    command: &Tessera<L>,
    plan: &plan::Plan,
    dir: &Path,
    options: &SweepOptions,
    interrupt: &AtomicBool,
) -> Result<(), CliError> {
    let jobs = match options.jobs {
        0 => std::thread::available_parallelism().map_or(1, usize::from),
        n => n,
    }
    .min(plan.runs.len().max(1));
    let next = AtomicUsize::new(0);
    let started = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(run_plan) = plan.runs.get(k) else { break };
                    if interrupt.load(Ordering::SeqCst) {
                        break;
                    }
                    let out = dir.join(plan::Plan::dir_of(run_plan));
                    let opts = RunOptions {
                        scene: Some(dir.join(plan::Plan::scene_of(run_plan))),
                        out: out.clone(),
                        threads: options.threads,
                        seed: None,
                        sets: Vec::new(),
                        resume: None,
                        progress: match &options.progress {
                            Progress::Bar => Progress::Quiet,
                            lines => lines.clone(),
                        },
                        label: Some(run_plan.id.clone()),
                    };
                    let outcome = match command.run(&opts, interrupt) {
                        Ok(r) => format!("done: {} steps", r.steps),
                        Err(e) => {
                            if !out.join("summary.json").exists() {
                                let _ = fs::create_dir_all(&out);
                                let _ = fs::write(out.join(collect::ERROR_FILE), format!("{e}\n"));
                            }
                            e.to_string()
                        }
                    };
                    options.progress.say(&format!(
                        "[{:>8.1} s] {} ({}): {outcome}",
                        started.elapsed().as_secs_f64(),
                        run_plan.id,
                        run_plan.sets.join(" ")
                    ));
                }
            });
        }
    });
    if interrupt.load(Ordering::SeqCst) {
        // what finished is still collected; the caller reports the rest
        tracing::warn!("sweep interrupted");
    }
    Ok(())
}
