//! A planned sweep on disk: `plan.json` (the axes and every run), one resolved
//! scene per run in `scenes/`, and `sweep.sbatch`, a Slurm job-array script
//! that runs them unchanged on a cluster. A local sweep writes the same plan
//! and runs it itself, so both ways give the same runs.

use std::{fs, path::Path};

use serde::{Deserialize, Serialize};
use tessera_io::write_atomic;

use super::spec::{self, PlannedRun, SlurmOptions, SweepSpec};
use crate::{
    Tessera,
    error::{CliError, io},
};

/// The plan's file name inside the sweep directory.
pub const PLAN_FILE: &str = "plan.json";
const PLAN_FORMAT: &str = "tessera-sweep-plan";

/// One axis as the plan records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanAxis {
    /// The field path, or the paths set together.
    pub path: Vec<String>,
    /// The column and label name.
    pub label: String,
    /// Its values.
    pub values: Vec<serde_json::Value>,
}

/// `plan.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// `tessera-sweep-plan`.
    pub format: String,
    /// 1.
    pub version: u32,
    /// The sweep's name.
    pub name: String,
    /// The sweep file it was planned from.
    pub sweep_file: String,
    /// The scene every run starts from.
    pub scene_file: String,
    /// The grid's axes.
    pub axes: Vec<PlanAxis>,
    /// Seeds per grid point.
    pub seeds: Vec<u64>,
    /// Tiles per row of the contact sheet: the last axis's values times the seeds.
    pub columns: usize,
    /// Every run, in order.
    pub runs: Vec<PlannedRun>,
    /// What `sweep.sbatch` asks Slurm for.
    #[serde(default)]
    pub slurm: SlurmOptions,
    /// The program that planned the sweep and that `sweep.sbatch` runs
    /// (`tessera`, or a program built on it with rules of its own).
    #[serde(default = "standard_program")]
    pub program: String,
}

fn standard_program() -> String {
    "tessera".into()
}

impl Plan {
    /// The resolved scene of run `run`, relative to the sweep directory.
    pub fn scene_of(run: &PlannedRun) -> String {
        format!("scenes/{}.json", run.id)
    }

    /// The run directory of run `run`, relative to the sweep directory.
    pub fn dir_of(run: &PlannedRun) -> String {
        format!("runs/{}", run.id)
    }
}

/// Writes the plan of `spec` (read from `sweep_file`) into `dir`, which must be
/// new or empty: every run's scene is resolved and checked first, so nothing
/// is written for a sweep with a bad run.
pub fn write<L: tessera_scene::SceneLaw>(
    command: &Tessera<L>,
    sweep_file: &Path,
    spec: &SweepSpec,
    dir: &Path,
) -> Result<Plan, CliError> {
    let scene_file = spec::scene_path(sweep_file, spec);
    let base = crate::scene_io::load(&scene_file, &spec.sets, None)?;
    let runs = spec::expand(spec, base.seed);
    let scenes: Vec<String> = runs
        .iter()
        .map(|run| spec::resolved_scene(command.extensions(), &scene_file, run))
        .collect::<Result<_, _>>()?;
    if dir.exists() && fs::read_dir(dir).map_err(|e| io(dir, e))?.next().is_some() {
        return Err(CliError::BadInput(format!(
            "{}: the sweep directory exists and is not empty; choose a new one (nothing was overwritten)",
            dir.display()
        )));
    }
    for sub in ["scenes", "runs", "logs"] {
        fs::create_dir_all(dir.join(sub)).map_err(|e| io(&dir.join(sub), e))?;
    }
    let last = spec.grid.last().map_or(1, |a| a.values.len());
    let plan = Plan {
        format: PLAN_FORMAT.into(),
        version: 1,
        name: spec.name.clone(),
        sweep_file: sweep_file.display().to_string(),
        scene_file: scene_file.display().to_string(),
        axes: spec
            .grid
            .iter()
            .map(|a| PlanAxis { path: a.path.clone().into(), label: a.name(), values: a.values.clone() })
            .collect(),
        seeds: runs.iter().map(|r| r.seed).take(spec.seeds.len().max(1)).collect(),
        columns: last * spec.seeds.len().max(1),
        runs,
        slurm: spec.slurm.clone(),
        program: command.program().to_string(),
    };
    for (run, text) in plan.runs.iter().zip(&scenes) {
        let path = dir.join(Plan::scene_of(run));
        write_atomic(&path, text.as_bytes()).map_err(|e| io(&path, e))?;
    }
    let path = dir.join("sweep.sbatch");
    write_atomic(&path, slurm_script(&plan).as_bytes()).map_err(|e| io(&path, e))?;
    let path = dir.join(PLAN_FILE);
    let text = serde_json::to_string_pretty(&plan).map_err(|e| CliError::Other(e.to_string()))?;
    write_atomic(&path, text.as_bytes()).map_err(|e| io(&path, e))?;
    Ok(plan)
}

/// Reads `plan.json` from a sweep directory.
pub fn read(dir: &Path) -> Result<Plan, CliError> {
    let path = dir.join(PLAN_FILE);
    let text = fs::read_to_string(&path)
        .map_err(|e| CliError::BadInput(format!("{}: no readable sweep plan ({e})", path.display())))?;
    let plan: Plan = serde_json::from_str(&text).map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))?;
    if plan.format != PLAN_FORMAT || plan.version != 1 {
        return Err(CliError::BadInput(format!(
            "{}: not a version 1 Tessera sweep plan ({} v{})",
            path.display(),
            plan.format,
            plan.version
        )));
    }
    Ok(plan)
}

/// Text for a comment line of the script: a control character (a newline
/// would end the comment, and the next line would run) shown as `?`.
fn comment_text(text: &str) -> String {
    text.chars().map(|c| if c.is_control() { '?' } else { c }).collect()
}

/// The job-array script: task `i` runs `scenes/run_i.json` into `runs/run_i`,
/// or resumes `runs/run_i` where a checkpoint is there (a task that met its
/// time limit, submitted again). Submitted from the sweep directory;
/// `TESSERA` names the binary. The `#SBATCH` lines come first, where sbatch
/// reads them; every value in them was checked when the sweep was read.
fn slurm_script(plan: &Plan) -> String {
    let width = plan.runs.first().map_or(3, |r| r.id.len() - "run_".len());
    let job = if plan.name.is_empty() { "tessera-sweep".to_string() } else { format!("tessera-{}", plan.name) };
    let job: String =
        job.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    let slurm = &plan.slurm;
    format!(
        r#"#!/bin/bash
#SBATCH --job-name={job}
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task={cpus}
#SBATCH --time={time}
#SBATCH --mem={mem}
#SBATCH --signal=B:TERM@{lead}
#SBATCH --output=logs/%x-%a.out
# The sweep `{name}`: {n} runs of {scene}, one per array task.
# Submit it from this directory, then gather the results:
#   cd <this directory> && sbatch sweep.sbatch
#   {program_comment} sweep --collect <this directory>
# Set TESSERA to the {program_comment} binary if it is not on PATH; each task uses
# --cpus-per-task threads (results do not depend on the thread count).
# {lead} s before the time limit Slurm sends SIGTERM: the run writes its
# checkpoint and summary (status interrupted); submitting the script again
# resumes every run that has a checkpoint; a finished run is left as it is.
set -euo pipefail
PROGRAM={program}
TESSERA="${{TESSERA:-$PROGRAM}}"
RUN=$(printf 'run_%0{width}d' "$SLURM_ARRAY_TASK_ID")
THREADS="${{SLURM_CPUS_PER_TASK:-1}}"
if [ -f "runs/$RUN/summary.json" ] && grep -q '"status": "done"' "runs/$RUN/summary.json"; then
  echo "$RUN is done"
  exit 0
fi
if [ -f "runs/$RUN/checkpoint.json" ]; then
  exec "$TESSERA" run --resume "runs/$RUN" --threads "$THREADS"
fi
exec "$TESSERA" run "scenes/$RUN.json" --out "runs/$RUN" --threads "$THREADS"
"#,
        name = comment_text(&plan.name),
        n = plan.runs.len(),
        scene = comment_text(&plan.scene_file),
        last = plan.runs.len().saturating_sub(1),
        cpus = slurm.cpus_per_task,
        time = slurm.time,
        mem = slurm.mem,
        lead = slurm.signal_lead_s,
        program = crate::shell::quote(&plan.program),
        program_comment = comment_text(&plan.program),
    )
}
