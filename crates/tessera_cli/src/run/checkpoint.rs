//! Checkpoints: where a run stood, saved so that it resumes bit for bit, and
//! checked as strictly as a scene before a resume trusts one.
//!
//! On disk a checkpoint is an envelope, `{"format", "version", "sha256",
//! "checkpoint"}`, whose `sha256` is the digest of the `checkpoint` text
//! exactly as written: a bit flipped anywhere (a key renamed, a digit
//! changed) is refused before anything is read from it. Inside, the
//! checkpoint names its scene by the digest of the resolved scene
//! (`scene.resolved.json`), so it binds the state to the scene it came from
//! without copying the scene (and its description) into every checkpoint.
//! Unknown and duplicate keys are refused; every value is checked for range
//! and against the scene and its protocol ([`Checkpoint::check`], and
//! [`tessera_sim::SimState::check`] for the simulation's own state).

use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::{Value, value::RawValue};
use sha2::{Digest, Sha256};
use tessera_core::Real;
use tessera_io::write_atomic;
use tessera_scene::Plan;
use tessera_sim::SimState;

use crate::error::{CliError, io};

/// The checkpoint's file in a run directory.
pub(super) const CHECKPOINT_FILE: &str = "checkpoint.json";
const FORMAT: &str = "tessera-checkpoint";
const VERSION: u32 = 2;

/// The simulation state and where the run stood in its protocol and outputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound(deserialize = ""), deny_unknown_fields)]
pub(super) struct Checkpoint<const D: usize> {
    /// SHA-256 of the resolved scene as compact JSON ([`scene_digest`]).
    pub scene_sha256: String,
    pub state: SimState<D>,
    /// The phase running (the number of phases once the run has ended).
    pub phase: usize,
    pub phase_start_step: u64,
    pub phase_start_time: Real,
    /// The frames written so far: time and file name.
    pub frames: Vec<(Real, String)>,
    pub images: u64,
    pub metrics_rows: usize,
    pub walls_rows: usize,
    pub force_rows: usize,
    pub cells_rows: usize,
    /// The phases ended so far, as `summary.json` lists them.
    pub phases_done: Vec<Value>,
    pub wall_time_s: f64,
}

/// The envelope as read: the digest and the checkpoint's text as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Envelope<'a> {
    format: String,
    version: u32,
    sha256: String,
    #[serde(borrow)]
    checkpoint: &'a RawValue,
}

fn hex_sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// The digest that names a resolved scene in its checkpoints.
pub(super) fn scene_digest(scene: &Value) -> String {
    hex_sha256(serde_json::to_string(scene).unwrap_or_default().as_bytes())
}

fn refused(path: &Path, why: impl std::fmt::Display) -> CliError {
    CliError::BadInput(format!("--resume {}: {why}", path.display()))
}

impl<const D: usize> Checkpoint<D> {
    /// Writes the checkpoint into `dir`, atomically.
    pub fn write(&self, dir: &Path) -> Result<(), CliError> {
        let body = serde_json::to_string(self).map_err(|e| CliError::Other(e.to_string()))?;
        let text = format!(
            "{{\"format\":\"{FORMAT}\",\"version\":{VERSION},\"sha256\":\"{}\",\"checkpoint\":{body}}}",
            hex_sha256(body.as_bytes())
        );
        let path = dir.join(CHECKPOINT_FILE);
        write_atomic(&path, text.as_bytes()).map_err(|e| io(&path, e))
    }

    /// Reads the checkpoint of run directory `dir`, refusing one that is
    /// damaged, of another format or version, or of another scene than
    /// `scene` (the resolved scene of the run that resumes).
    pub fn read(dir: &Path, scene: &Value) -> Result<Self, CliError> {
        let path = dir.join(CHECKPOINT_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| refused(dir, format!("no readable checkpoint ({e})")))?;
        let envelope: Envelope = serde_json::from_str(&text).map_err(|e| refused(&path, e))?;
        if envelope.format != FORMAT || envelope.version != VERSION {
            return Err(refused(
                &path,
                format!(
                    "a {} v{} file; this Tessera resumes {FORMAT} v{VERSION} (rerun from the scene)",
                    envelope.format, envelope.version
                ),
            ));
        }
        let body = envelope.checkpoint.get();
        if hex_sha256(body.as_bytes()) != envelope.sha256 {
            return Err(refused(
                &path,
                "the checkpoint does not match its sha256: it was damaged or edited after it was written",
            ));
        }
        let mut reader = serde_json::Deserializer::from_str(body);
        let cp: Self = serde_path_to_error::deserialize(&mut reader)
            .map_err(|e| refused(&path, format!("checkpoint.{}: {}", e.path(), e.inner())))?;
        if cp.scene_sha256 != scene_digest(scene) {
            return Err(refused(
                &path,
                "the checkpoint was written for a different scene (compare scene.resolved.json; give the same \
                 --set and --seed, or leave out the scene to resume the run directory's own)",
            ));
        }
        Ok(cp)
    }

    /// Checks where the checkpoint says the run stood against the scene's
    /// protocol: the phase and its start, the phases ended, the frames.
    /// A run takes at most `max_steps` steps (`numerics.max_steps`).
    pub fn check(&self, plan: &Plan<D>, max_steps: u64, path: &Path) -> Result<(), CliError> {
        let bad = |field: &str, why: String| refused(path, format!("checkpoint.{field}: {why}"));
        let phases = plan.phases.len();
        if self.phase > phases {
            return Err(bad("phase", format!("{} is past the protocol's {phases} phases", self.phase)));
        }
        if self.phases_done.len() != self.phase {
            return Err(bad(
                "phases_done",
                format!("{} phases ended, but the run stands in phase {}", self.phases_done.len(), self.phase),
            ));
        }
        let (step, time) = (self.state.step, self.state.time);
        if step > max_steps {
            return Err(bad("state.step", format!("{step} is more than numerics.max_steps = {max_steps}")));
        }
        if self.phase_start_step > step {
            return Err(bad("phase_start_step", format!("{} is after the state's step {step}", self.phase_start_step)));
        }
        if !(self.phase_start_time.is_finite() && self.phase_start_time >= 0.0 && self.phase_start_time <= time) {
            return Err(bad(
                "phase_start_time",
                format!("{:e} s must lie between 0 and the state's time {time:e} s", self.phase_start_time),
            ));
        }
        if let Some(phase) = plan.phases.get(self.phase) {
            if let Some(limit) = phase.stop.steps
                && step - self.phase_start_step > limit
            {
                return Err(bad(
                    "state.step",
                    format!(
                        "{step} is {} steps into phase `{}`, which stops after {limit}",
                        step - self.phase_start_step,
                        phase.name
                    ),
                ));
            }
            if let Some(limit) = phase.stop.time
                && time - self.phase_start_time > limit * (1.0 + 1e-9) + self.state.dt
            {
                return Err(bad(
                    "state.time",
                    format!(
                        "{time:e} s is {:e} s into phase `{}`, which stops after {limit:e} s",
                        time - self.phase_start_time,
                        phase.name
                    ),
                ));
            }
        }
        for (k, (t, name)) in self.frames.iter().enumerate() {
            if *name != frame_name(k) {
                return Err(bad(&format!("frames[{k}]"), format!("`{name}` must be `{}`", frame_name(k))));
            }
            if !(t.is_finite() && *t >= 0.0 && *t <= time) {
                return Err(bad(&format!("frames[{k}]"), format!("time {t:e} s is not between 0 and {time:e} s")));
            }
        }
        if !(self.wall_time_s.is_finite() && self.wall_time_s >= 0.0) {
            return Err(bad("wall_time_s", format!("must be finite and not negative, got {:e}", self.wall_time_s)));
        }
        Ok(())
    }
}

/// The file name of the run's `k`-th frame.
pub(super) fn frame_name(k: usize) -> String {
    format!("frames/{k:06}.vtp")
}

/// The walls of frame `k` (in a scene with walls), relative to the run directory.
pub(super) fn walls_name(k: usize) -> String {
    format!("walls/{k:06}.vtp")
}
