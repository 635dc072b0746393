//! The sweep file: a scene, fixed overrides, a grid of `--set` paths and
//! seeds; and its expansion into runs, in a fixed order (the first axis
//! slowest, seeds fastest), each one scene resolved on its own.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::{error::CliError, scene_io};
use tessera_scene::{Extensions, SceneLaw};

/// Most runs one sweep may expand to.
pub const MAX_RUNS: usize = 100_000;

/// A sweep file (version 1).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// `1`.
    pub version: u32,
    /// Shown in the job name and the plan.
    #[serde(default)]
    pub name: String,
    /// The scene, relative to the sweep file.
    pub scene: PathBuf,
    /// `PATH=VALUE` overrides applied to every run, before the grid's.
    #[serde(default)]
    pub sets: Vec<String>,
    /// The axes of the grid; every combination is one run (per seed).
    #[serde(default)]
    pub grid: Vec<Axis>,
    /// Seeds; every grid point runs once per seed (none: the scene's seed).
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// What `sweep.sbatch` asks Slurm for.
    #[serde(default)]
    pub slurm: SlurmOptions,
}

/// What each task of `sweep.sbatch` asks Slurm for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmOptions {
    /// The time limit of each task (`--time`), e.g. `24:00:00` or `2-00:00:00`.
    #[serde(default = "default_time")]
    pub time: String,
    /// The memory of each task (`--mem`), e.g. `4G`.
    #[serde(default = "default_mem")]
    pub mem: String,
    /// Seconds before the time limit at which Slurm sends SIGTERM
    /// (`--signal=B:TERM@N`): the run then stops at the end of its step and
    /// writes its checkpoint and summary.
    #[serde(default = "default_signal_lead")]
    pub signal_lead_s: u32,
    /// Threads per task (`--cpus-per-task`).
    #[serde(default = "default_cpus")]
    pub cpus_per_task: u32,
}

fn default_time() -> String {
    "24:00:00".into()
}

fn default_mem() -> String {
    "4G".into()
}

fn default_signal_lead() -> u32 {
    300
}

fn default_cpus() -> u32 {
    1
}

impl Default for SlurmOptions {
    fn default() -> Self {
        Self {
            time: default_time(),
            mem: default_mem(),
            signal_lead_s: default_signal_lead(),
            cpus_per_task: default_cpus(),
        }
    }
}

impl SlurmOptions {
    /// Checks every value against the form Slurm reads, so that none can
    /// carry anything else into the script; names the field.
    fn check(&self) -> Result<(), (String, String)> {
        let digits = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_digit());
        // minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS
        let (days, clock) = self.time.split_once('-').map_or((None, self.time.as_str()), |(d, c)| (Some(d), c));
        let parts: Vec<&str> = clock.split(':').collect();
        let time_ok = days.is_none_or(digits) && parts.len() <= 3 && parts.iter().all(|p| digits(p));
        if !time_ok {
            return Err(("slurm.time".into(), format!("{:?}: expected minutes, HH:MM:SS or D-HH:MM:SS", self.time)));
        }
        let number = self.mem.trim_end_matches(['K', 'M', 'G', 'T']);
        if !digits(number) || self.mem.len() > number.len() + 1 {
            return Err(("slurm.mem".into(), format!("{:?}: expected a size such as 4G or 500M", self.mem)));
        }
        if !(1..=65_535).contains(&self.signal_lead_s) {
            return Err(("slurm.signal_lead_s".into(), format!("{}: must be 1 to 65535", self.signal_lead_s)));
        }
        if self.cpus_per_task == 0 {
            return Err(("slurm.cpus_per_task".into(), "0: must be at least 1".into()));
        }
        Ok(())
    }
}

/// One axis: the scene paths it sets and the values it takes.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// A field path, as for `--set` (`kinds.set.C.youngs_modulus`), or a list
    /// of paths set together (each value is then a list, one element per path).
    pub path: Paths,
    /// The values (JSON), in order.
    pub values: Vec<Value>,
    /// The column name in `sweep.csv` and the label on the contact sheet
    /// (default: the path, or the paths joined by `+`).
    #[serde(default)]
    pub label: Option<String>,
}

/// The path or paths an axis sets.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum Paths {
    /// One path, set to each value.
    One(String),
    /// Several paths, set to the elements of each value in turn.
    Many(Vec<String>),
}

impl From<Paths> for Vec<String> {
    fn from(p: Paths) -> Self {
        match p {
            Paths::One(p) => vec![p],
            Paths::Many(ps) => ps,
        }
    }
}

impl Paths {
    fn list(&self) -> Vec<&str> {
        match self {
            Self::One(p) => vec![p.as_str()],
            Self::Many(ps) => ps.iter().map(String::as_str).collect(),
        }
    }
}

impl Axis {
    /// The label, or the path(s) when none is given.
    pub fn name(&self) -> String {
        self.label.clone().unwrap_or_else(|| self.path.list().join("+"))
    }

    /// The `PATH=VALUE` overrides that give this axis the value `value`.
    fn sets(&self, value: &Value) -> Vec<String> {
        match (&self.path, value) {
            (Paths::One(path), v) => vec![format!("{path}={v}")],
            (Paths::Many(paths), Value::Array(items)) => {
                paths.iter().zip(items).map(|(p, v)| format!("{p}={v}")).collect()
            }
            // refused by `read`
            (Paths::Many(_), _) => Vec::new(),
        }
    }
}

/// One run of a sweep, as the plan records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannedRun {
    /// `run_000`, ...: the names of its scene file and run directory.
    pub id: String,
    /// The value of each axis, in the grid's order.
    pub values: Vec<Value>,
    /// The seed.
    pub seed: u64,
    /// Every override applied, in order (the fixed ones, then the grid's).
    pub sets: Vec<String>,
}

/// Reads and checks a sweep file.
pub fn read(path: &Path) -> Result<SweepSpec, CliError> {
    let bad = |field: &str, message: String| CliError::BadInput(format!("{}: {field}: {message}", path.display()));
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::BadInput(format!("{}: cannot read the sweep ({e})", path.display())))?;
    let value: Value = tessera_scene::parse_strict_json(&text).map_err(|e| bad("", format!("not valid JSON ({e})")))?;
    let spec: SweepSpec = serde_path_to_error::deserialize(value).map_err(|e| {
        let field = e.path().to_string();
        bad(&field, e.into_inner().to_string())
    })?;
    if spec.version != 1 {
        return Err(bad("version", format!("{}: this build reads version 1", spec.version)));
    }
    if let Some(c) = spec.name.chars().find(|c| c.is_control()) {
        return Err(bad("name", format!("{:?}: holds the control character {c:?}", spec.name)));
    }
    if let Some(c) = spec.scene.to_string_lossy().chars().find(|c| c.is_control()) {
        return Err(bad("scene", format!("{:?}: holds the control character {c:?}", spec.scene)));
    }
    spec.slurm.check().map_err(|(field, message)| bad(&field, message))?;
    if let Some(j) = spec.sets.iter().position(|s| s.split_once('=').is_some_and(|(p, _)| p.trim() == "seed")) {
        return Err(bad(
            &format!("sets[{j}]"),
            "seed: list the seeds in `seeds` instead (each run's seed replaces the scene's)".into(),
        ));
    }
    let mut runs: usize = spec.seeds.len().max(1);
    for (i, axis) in spec.grid.iter().enumerate() {
        if axis.values.is_empty() {
            return Err(bad(&format!("grid[{i}].values"), "must list at least one value".into()));
        }
        let paths = axis.path.list();
        if paths.is_empty() {
            return Err(bad(&format!("grid[{i}].path"), "must name at least one field path".into()));
        }
        if let Some(p) = paths.iter().find(|p| p.is_empty() || p.contains('=')) {
            return Err(bad(&format!("grid[{i}].path"), format!("{p:?}: must be a field path")));
        }
        if paths.iter().any(|p| p.trim() == "seed") {
            return Err(bad(
                &format!("grid[{i}].path"),
                "\"seed\": list the seeds in `seeds` instead (each run's seed replaces the scene's)".into(),
            ));
        }
        if let Paths::Many(_) = axis.path {
            for (j, v) in axis.values.iter().enumerate() {
                if v.as_array().is_none_or(|items| items.len() != paths.len()) {
                    return Err(bad(
                        &format!("grid[{i}].values[{j}]"),
                        format!("{v}: must list one value per path ({})", paths.len()),
                    ));
                }
            }
        }
        runs = runs.saturating_mul(axis.values.len());
    }
    if runs > MAX_RUNS {
        return Err(bad("grid", format!("{runs} runs: at most {MAX_RUNS} per sweep")));
    }
    Ok(spec)
}

/// The scene file a sweep names, resolved against the sweep file's folder.
pub fn scene_path(sweep_file: &Path, spec: &SweepSpec) -> PathBuf {
    match sweep_file.parent() {
        Some(dir) if spec.scene.is_relative() => dir.join(&spec.scene),
        _ => spec.scene.clone(),
    }
}

/// The runs of a sweep, in order, with ids padded to a common width.
pub fn expand(spec: &SweepSpec, scene_seed: u64) -> Vec<PlannedRun> {
    let seeds = if spec.seeds.is_empty() { vec![scene_seed] } else { spec.seeds.clone() };
    let mut points: Vec<Vec<Value>> = vec![Vec::new()];
    for axis in &spec.grid {
        points = points
            .into_iter()
            .flat_map(|p| {
                axis.values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(v.clone());
                    q
                })
            })
            .collect();
    }
    let total = points.len() * seeds.len();
    let width = total.saturating_sub(1).to_string().len().max(3);
    let mut runs = Vec::with_capacity(total);
    for values in points {
        for &seed in &seeds {
            let mut sets = spec.sets.clone();
            sets.extend(spec.grid.iter().zip(&values).flat_map(|(a, v)| a.sets(v)));
            runs.push(PlannedRun { id: format!("run_{:0width$}", runs.len()), values: values.clone(), seed, sets });
        }
    }
    runs
}

/// The resolved scene of one run (JSON text), checked as `tessera check` would
/// before any particle is made; an error names the run and the field.
pub fn resolved_scene<L: SceneLaw>(
    extensions: &Extensions<L>,
    scene: &Path,
    run: &PlannedRun,
) -> Result<String, CliError> {
    let named = |e: CliError| CliError::BadInput(format!("{} ({}): {e}", run.id, run.sets.join(" ")));
    let resolved = scene_io::load(scene, &run.sets, Some(run.seed)).map_err(named)?;
    let count = match resolved.dimension {
        2 => tessera_scene::prepare_with::<2, L>(&resolved, extensions).map(|p| p.plan.particle_count),
        3 => tessera_scene::prepare_with::<3, L>(&resolved, extensions).map(|p| p.plan.particle_count),
        d => return Err(named(CliError::BadInput(format!("dimension: must be 2 or 3, got {d}")))),
    };
    let count = count.map_err(|e| named(e.into()))?;
    crate::memory::scene_fits(count, resolved.numerics.resolution).map_err(named)?;
    serde_json::to_string_pretty(&resolved).map_err(|e| CliError::Other(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> SweepSpec {
        serde_json::from_str(text).unwrap()
    }

    #[test]
    fn runs_go_first_axis_slowest_and_seeds_fastest() {
        let s = spec(
            r#"{"version": 1, "scene": "s.json", "sets": ["a=1"],
                "grid": [{"path": "x", "values": [1, 2]}, {"path": "y", "values": ["p", "q", "r"], "label": "Y"}],
                "seeds": [5, 6]}"#,
        );
        let runs = expand(&s, 0);
        assert_eq!(runs.len(), 12);
        assert_eq!(runs[0].id, "run_000");
        assert_eq!(runs[1].values, vec![Value::from(1), Value::from("p")]);
        assert_eq!((runs[0].seed, runs[1].seed), (5, 6));
        assert_eq!(runs[2].values, vec![Value::from(1), Value::from("q")]);
        assert_eq!(runs[11].values, vec![Value::from(2), Value::from("r")]);
        assert_eq!(runs[3].sets, vec!["a=1".to_string(), "x=1".into(), "y=\"q\"".into()]);
        assert_eq!(s.grid[1].name(), "Y");
    }

    #[test]
    fn an_axis_may_set_several_paths_together() {
        let s =
            spec(r#"{"version": 1, "scene": "s", "grid": [{"path": ["a", "b.c"], "values": [[1, "x"], [2, "y"]]}]}"#);
        let runs = expand(&s, 0);
        assert_eq!(runs[1].sets, vec!["a=2".to_string(), "b.c=\"y\"".into()]);
        assert_eq!(s.grid[0].name(), "a+b.c");
    }

    #[test]
    fn no_grid_and_no_seeds_is_one_run_at_the_scene_seed() {
        let runs = expand(&spec(r#"{"version": 1, "scene": "s.json"}"#), 42);
        assert_eq!(runs.len(), 1);
        assert_eq!(runs[0].seed, 42);
    }

    #[test]
    fn ids_widen_with_the_run_count() {
        let values: Vec<String> = (0..1500).map(|i| i.to_string()).collect();
        let s = spec(&format!(
            r#"{{"version": 1, "scene": "s", "grid": [{{"path": "x", "values": [{}]}}]}}"#,
            values.join(",")
        ));
        let runs = expand(&s, 0);
        assert_eq!((runs[0].id.as_str(), runs[1499].id.as_str()), ("run_0000", "run_1499"));
    }
}
