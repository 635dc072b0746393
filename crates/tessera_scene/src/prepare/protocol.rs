//! The protocol and the output schedule: each phase's stop condition, wall
//! velocities, mass scale and safety, and how often each output is written.

use tessera_core::{Real, Vector};

use tessera_integrate::Integrator;

use super::integrator_named;
use crate::validate::{err, interval, positive, vector};
use crate::{Outputs, Scene, SceneError, TimeStepEntry};

/// When a phase ends.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseStop {
    /// Duration, s.
    pub time: Option<Real>,
    /// Steps.
    pub steps: Option<u64>,
    /// Compression: (wall index, reference length in m, strain).
    pub compression: Option<CompressionStop>,
}

/// A compression stop condition, resolved to wall indices.
#[derive(Clone, Debug, PartialEq)]
pub struct CompressionStop {
    /// The moving wall.
    pub wall: usize,
    /// Reference length, m.
    pub reference_length: Real,
    /// Strain that ends the phase.
    pub strain: Real,
}

/// One phase, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedPhase<const D: usize> {
    /// Name.
    pub name: String,
    /// Stop conditions.
    pub stop: PhaseStop,
    /// New wall velocities at the start of the phase, m/s.
    pub wall_velocities: Vec<(usize, Vector<D>)>,
    /// The factor on the masses as built during the phase
    /// (`protocol[i].mass_scale`, default 1).
    pub mass_scale: Real,
    /// The time step's safety factor during the phase (`protocol[i].safety`,
    /// default `numerics.time_step.safety`); `None` for a fixed step.
    pub safety: Option<Real>,
    /// The time-integration scheme during the phase
    /// (`protocol[i].integrator`, default `numerics.integrator`).
    pub integrator: Integrator,
}

/// How often an output is written, resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interval {
    /// Every n steps.
    Steps(u64),
    /// Every t seconds of simulated time.
    Time(Real),
}

impl Interval {
    /// Whether the step just taken, from `before` to `after` (s), crosses an
    /// output time.
    pub fn due(&self, step: u64, before: Real, after: Real) -> bool {
        match *self {
            Self::Steps(n) => step.is_multiple_of(n),
            Self::Time(t) => (after / t).floor() > (before / t).floor(),
        }
    }
}

type Intervals = (Option<Interval>, Interval, Option<Interval>, Option<Interval>);

pub(super) fn outputs_intervals(o: &Outputs) -> Result<Intervals, SceneError> {
    Ok((
        o.frames.as_ref().map(|e| interval("outputs.frames", e)).transpose()?,
        interval("outputs.metrics", &o.metrics)?,
        o.images.every.as_ref().map(|e| interval("outputs.images.every", e)).transpose()?,
        o.checkpoint.as_ref().map(|e| interval("outputs.checkpoint", e)).transpose()?,
    ))
}

pub(super) fn phases<const D: usize>(scene: &Scene, walls: &[String]) -> Result<Vec<PreparedPhase<D>>, SceneError> {
    if scene.protocol.is_empty() {
        return Err(SceneError::message("protocol", "needs at least one phase"));
    }
    let wall_index = |path: &str, name: &str| {
        walls.iter().position(|w| w == name).ok_or_else(|| {
            err(
                path,
                format!("{name:?}"),
                format!("names no wall (walls: {})", if walls.is_empty() { "none".into() } else { walls.join(", ") }),
            )
        })
    };
    let wall_geometry: Vec<(Vector<D>, Vector<D>, Vector<D>)> = scene
        .walls
        .iter()
        .map(|w| {
            let v = |x: &[f64]| Vector::<D>::from_fn(|i, _| x.get(i).copied().unwrap_or(0.0));
            let n = v(&w.normal);
            (n / n.norm(), v(&w.point), w.velocity.as_deref().map(v).unwrap_or_else(Vector::zeros))
        })
        .collect();
    let mut velocity: Vec<Vector<D>> = wall_geometry.iter().map(|g| g.2).collect();
    let mut out = Vec::new();
    for (i, phase) in scene.protocol.iter().enumerate() {
        let path = format!("protocol[{i}]");
        if let Some(first) = scene.protocol[..i].iter().position(|p| p.name == phase.name) {
            return Err(err(
                format!("{path}.name"),
                format!("{:?}", phase.name),
                format!("is protocol[{first}]'s name too; phases are told apart by name (metrics, pictures)"),
            ));
        }
        let file_safe = !phase.name.is_empty()
            && phase.name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
            && !phase.name.starts_with('.');
        if scene.outputs.images.phase_ends && !file_safe {
            return Err(err(
                format!("{path}.name"),
                format!("{:?}", phase.name),
                "must be a file name (letters, digits, '_', '-', '.') when outputs.images.phase_ends is on",
            ));
        }
        let mut wall_velocities = Vec::new();
        for (name, v) in &phase.walls {
            let w = wall_index(&format!("{path}.walls"), name)?;
            let v = vector::<D>(&format!("{path}.walls.{name}"), v)?;
            velocity[w] = v;
            wall_velocities.push((w, v));
        }
        let stop = &phase.stop;
        if stop.time.is_none() && stop.steps.is_none() && stop.compression.is_none() {
            return Err(SceneError::message(
                format!("{path}.stop"),
                "give at least one of `time`, `steps` and `compression`",
            ));
        }
        let time = stop.time.map(|t| positive(&format!("{path}.stop.time"), t)).transpose()?;
        if stop.steps == Some(0) {
            return Err(err(format!("{path}.stop.steps"), 0, "must be >= 1"));
        }
        let compression = match &stop.compression {
            None => None,
            Some(c) => {
                let cpath = format!("{path}.stop.compression");
                let wall = wall_index(&format!("{cpath}.wall"), &c.wall)?;
                if !(c.strain > 0.0 && c.strain < 1.0) {
                    return Err(err(format!("{cpath}.strain"), c.strain, "must lie in (0, 1)"));
                }
                let (normal, point, _) = wall_geometry[wall];
                let reference_length = match (&c.opposite, c.reference_length) {
                    (Some(o), None) => {
                        let other = wall_index(&format!("{cpath}.opposite"), o)?;
                        if other == wall {
                            return Err(err(format!("{cpath}.opposite"), format!("{o:?}"), "must differ from `wall`"));
                        }
                        let gap = (wall_geometry[other].1 - point).dot(&normal);
                        positive(&format!("{cpath}.opposite"), gap).map_err(|_| {
                            err(
                                format!("{cpath}.opposite"),
                                format!("{gap:e} m"),
                                "must lie in front of the moving wall (positive gap along its normal)",
                            )
                        })?
                    }
                    (None, Some(l)) => positive(&format!("{cpath}.reference_length"), l)?,
                    _ => {
                        return Err(SceneError::message(
                            cpath,
                            "give exactly one of `opposite` and `reference_length`",
                        ));
                    }
                };
                if !(velocity[wall].dot(&normal) > 0.0) && time.is_none() && stop.steps.is_none() {
                    return Err(err(
                        format!("{cpath}.wall"),
                        format!("{:?}", c.wall),
                        "does not move along its normal in this phase, so the strain is never reached; give it a velocity or add `time` or `steps`",
                    ));
                }
                Some(CompressionStop { wall, reference_length, strain: c.strain })
            }
        };
        let mass_scale = phase.mass_scale.map_or(Ok(1.0), |m| positive(&format!("{path}.mass_scale"), m))?;
        out.push(PreparedPhase {
            name: phase.name.clone(),
            stop: PhaseStop { time, steps: stop.steps, compression },
            wall_velocities,
            mass_scale,
            safety: phase_safety(&format!("{path}.safety"), phase.safety, &scene.numerics.time_step)?,
            integrator: integrator_named(phase.integrator.unwrap_or(scene.numerics.integrator)),
        });
    }
    Ok(out)
}

/// A phase's safety factor: its own, or the scene's; none for a fixed step,
/// which a phase cannot give one.
fn phase_safety(path: &str, own: Option<f64>, scene: &TimeStepEntry) -> Result<Option<Real>, SceneError> {
    match (own, scene.dt) {
        (Some(s), Some(_)) => Err(err(path, s, "needs an automatic step: remove numerics.time_step.dt")),
        (Some(s), None) if !(s > 0.0 && s <= 1.0) => Err(err(path, s, "must lie in (0, 1]")),
        (Some(s), None) => Ok(Some(s)),
        (None, Some(_)) => Ok(None),
        (None, None) => Ok(Some(scene.safety)),
    }
}
