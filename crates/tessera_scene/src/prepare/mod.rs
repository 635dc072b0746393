//! From a scene to a simulation: geometry to SI ([`resolve`]), then every field
//! checked and turned into a [`SimBuilder`], the protocol and the outputs
//! ([`prepare`]). Every error names the scene field it comes from.

mod interactions;
mod kinds;
mod law;
mod protocol;

use tessera_core::{KindRegistry, Vector};
use tessera_integrate::{Guard, Integrator};
use tessera_mechanics::{PairLaw, PaperLaw, Wall};
use tessera_sim::{BuildError, RuleWhen, SimBuilder, TimeStep, TimeStepPolicy};

pub use kinds::kinds;
pub use law::{LawReadingName, LawSection, SceneLaw};
pub use protocol::{CompressionStop, Interval, PhaseStop, PreparedPhase};

use crate::geometry::{MAX_PARTICLES, particles};
use crate::validate::{err, kind_id, list, positive, vector};
use crate::{ColourBy, Extensions, IntegratorName, RuleSite, Scene, SceneError, rule_params};
use interactions::interactions;
use protocol::{outputs_intervals, phases};

/// A scene ready to build in dimension `D`: the simulation builder (to which a
/// program may still add plugins) and the run plan.
pub struct Prepared<const D: usize, L: PairLaw = PaperLaw> {
    /// The simulation builder, with kinds, interactions, particles and walls.
    pub builder: SimBuilder<D, L>,
    /// Phases and outputs.
    pub plan: Plan<D>,
    /// Per pair of the matrix, the scene field it comes from (to name engine errors).
    pair_origins: Vec<String>,
}

impl<const D: usize, L: PairLaw> Prepared<D, L> {
    /// Builds the simulation; engine-side checks (the time step against the
    /// critical step, the mixing of every pair) report the scene field at fault.
    pub fn build(self) -> Result<(tessera_sim::Sim<D, L>, Plan<D>), SceneError> {
        let sim = self.builder.build().map_err(|e| engine_error(e, &self.pair_origins))?;
        Ok((sim, self.plan))
    }
}

/// What a run does beyond stepping: its phases and outputs.
#[derive(Clone, Debug)]
pub struct Plan<const D: usize> {
    /// The kinds.
    pub kinds: KindRegistry,
    /// The phases.
    pub phases: Vec<PreparedPhase<D>>,
    /// Frame interval (None: no frames).
    pub frames: Option<Interval>,
    /// Metrics interval.
    pub metrics: Interval,
    /// Image interval (None: final image only).
    pub images: Option<Interval>,
    /// Checkpoint interval (None: at the end and on interrupt only).
    pub checkpoint: Option<Interval>,
    /// Image colouring.
    pub colour_by: ColourBy,
    /// Image width, pixels.
    pub width_px: u32,
    /// Whether `images/<phase>.png` is written at the end of each phase.
    pub images_at_phase_ends: bool,
    /// Wall names, by index.
    pub wall_names: Vec<String>,
    /// Particles created.
    pub particle_count: usize,
    /// The kinds that no interaction pair names: they interact with nothing
    /// (`tessera check` warns of them).
    pub unpaired_kinds: Vec<String>,
}

/// Maps an engine error's field to the scene field it comes from.
fn engine_error(e: BuildError, pair_origins: &[String]) -> SceneError {
    match e {
        BuildError::Parameter(p) => {
            let field = if let Some(rest) = p.field.strip_prefix("interactions.pairs[") {
                let (index, tail) = rest.split_once(']').unwrap_or((rest, ""));
                match index.parse::<usize>().ok().and_then(|k| pair_origins.get(k)) {
                    Some(origin) if origin.starts_with("interactions.pairs[") => format!("{origin}{tail}"),
                    Some(origin) => origin.clone(),
                    None => "interactions".to_string(),
                }
            } else if p.field.starts_with("time_step") || p.field == "skin" {
                format!("numerics.{}", p.field)
            } else if let Some(rest) = p.field.strip_prefix("kinds.") {
                format!("kinds.set.{rest}")
            } else if let Some(rest) = p.field.strip_prefix("boundary.") {
                format!("periodic.{rest}")
            } else {
                p.field
            };
            SceneError { path: field, value: p.value, rule: p.rule }
        }
        BuildError::AboveCritical { dt, critical, source_text } => err(
            "numerics.time_step.dt",
            format!("{dt:e}"),
            format!("must not exceed the critical step {critical:.4e} s (set by {source_text})"),
        ),
        BuildError::Schedule(e) => SceneError::message("rules", format!("the rules' systems cannot be ordered: {e}")),
        BuildError::Unconstrained => SceneError::message(
            "numerics.time_step",
            "nothing constrains an automatic step (no interacting particles); give numerics.time_step.dt",
        ),
    }
}

/// Checks a resolved scene and turns it into a simulation builder, phases and
/// outputs for dimension `D` (which must equal `scene.dimension`). A scene that
/// names rules needs [`prepare_with`] and extensions that know them.
pub fn prepare<const D: usize>(scene: &Scene) -> Result<Prepared<D>, SceneError> {
    prepare_with(scene, &Extensions::default())
}

/// [`prepare`], with the rules the scene may name.
pub fn prepare_with<const D: usize, L: SceneLaw>(
    scene: &Scene,
    extensions: &Extensions<L>,
) -> Result<Prepared<D, L>, SceneError> {
    if usize::from(scene.dimension) != D {
        return Err(err("dimension", scene.dimension, format!("this builder makes {D}D scenes")));
    }
    let kinds = kinds::scene_kinds(scene, extensions)?;
    let matrix = interactions::<L>(scene, &kinds, extensions.pairs())?;
    let unpaired_kinds = matrix.unpaired(&kinds);
    let numerics = &scene.numerics;
    let integrator = integrator_named(numerics.integrator);
    let ts = &numerics.time_step;
    let step = match ts.dt {
        Some(dt) if ts.adaptive => {
            return Err(err(
                "numerics.time_step.adaptive",
                true,
                format!("cannot be combined with a fixed dt ({dt:e} s)"),
            ));
        }
        Some(dt) => TimeStep::Fixed { dt: positive("numerics.time_step.dt", dt)? },
        None if !(ts.safety > 0.0 && ts.safety <= 1.0) => {
            return Err(err("numerics.time_step.safety", ts.safety, "must lie in (0, 1]"));
        }
        None if ts.adaptive => TimeStep::Adaptive { safety: ts.safety },
        None => TimeStep::Auto { safety: ts.safety },
    };
    positive("numerics.time_step.overlap_cap", ts.overlap_cap)?;
    positive("numerics.max_step_fraction", numerics.max_step_fraction)?;
    if numerics.max_particles == 0 || numerics.max_particles > MAX_PARTICLES {
        return Err(err("numerics.max_particles", numerics.max_particles, format!("must lie in [1, {MAX_PARTICLES}]")));
    }
    let section: L::Section = rule_params(&scene.law, "law")?;
    let mut builder = SimBuilder::<D, L>::with_law(L::from_section(&section), matrix.spec)
        .kinds(kinds.clone())
        .integrator(integrator)
        .time_step(TimeStepPolicy {
            step,
            overlap_cap: ts.overlap_cap,
            recheck: ts.recheck,
            allow_above_critical: false,
        })
        .guard(Guard { max_step_fraction: numerics.max_step_fraction })
        .seed(scene.seed)
        .track_contact_force(true);
    if let Some(b) = &scene.periodic {
        let vector = |field: &str, v: &[f64]| {
            if v.len() != D {
                return Err(err(format!("periodic.{field}"), format!("{v:?}"), format!("must have {D} components")));
            }
            Ok(Vector::<D>::from_fn(|d, _| v[d]))
        };
        let (origin, lengths) = (vector("origin", &b.origin)?, vector("lengths", &b.lengths)?);
        builder = builder.boundary(tessera_core::Boundary::Periodic { origin, lengths });
    }
    if let Some(skin) = numerics.skin {
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(err("numerics.skin", skin, "must be finite and >= 0"));
        }
        builder = builder.skin(skin);
    }

    for (i, entry) in scene.rules.iter().enumerate() {
        let path = format!("rules[{i}]");
        let rules = &extensions.rules;
        if !rules.names().contains(&entry.rule.as_str()) {
            let known = rules.names();
            return Err(err(
                format!("{path}.rule"),
                format!("{:?}", entry.rule),
                format!("names no rule (known: {})", if known.is_empty() { "none".into() } else { known.join(", ") }),
            ));
        }
        if scene.rules[..i].iter().any(|earlier| earlier.rule == entry.rule) {
            return Err(err(
                format!("{path}.rule"),
                format!("{:?}", entry.rule),
                "appears twice; a rule is installed once (its parameters apply to every kind it names)",
            ));
        }
        if entry.every == 0 {
            return Err(err(format!("{path}.every"), 0, "must be >= 1"));
        }
        for (k, phase) in entry.phases.iter().enumerate() {
            if !scene.protocol.iter().any(|p| &p.name == phase) {
                return Err(err(format!("{path}.phases[{k}]"), format!("{phase:?}"), "names no protocol phase"));
            }
        }
        let mut on = Vec::new();
        for (k, name) in entry.kinds.iter().enumerate() {
            on.push(
                kinds
                    .id(name)
                    .ok_or_else(|| err(format!("{path}.kinds[{k}]"), format!("{name:?}"), "names no kind"))?,
            );
        }
        let when = RuleWhen { every: entry.every, phases: entry.phases.clone(), kinds: on };
        let params_path = format!("{path}.params");
        let site = RuleSite { path: &params_path, when, kinds: &kinds };
        if let Some(installed) = rules.install(&entry.rule, &mut builder, &entry.params, &site) {
            installed?;
        }
    }

    let particles = particles::<D>(scene, &kinds).map_err(|e| {
        // a builder's value that fails only once resampled: the cause is the resolution
        let r = scene.numerics.resolution;
        if r != 1.0 && e.path.starts_with("builders[") {
            SceneError { rule: format!("{} (as resampled by numerics.resolution = {r})", e.rule), ..e }
        } else {
            e
        }
    })?;
    let particle_count = particles.len();
    for p in particles {
        builder.add_particle(p);
    }

    let mut wall_names: Vec<String> = Vec::new();
    for (i, w) in scene.walls.iter().enumerate() {
        let path = format!("walls[{i}]");
        if w.name.is_empty() {
            return Err(err(format!("{path}.name"), "\"\"", "must not be empty"));
        }
        if wall_names.contains(&w.name) {
            return Err(err(format!("{path}.name"), format!("{:?}", w.name), "is used by another wall"));
        }
        let kind = kind_id(&kinds, &format!("{path}.kind"), &w.kind)?;
        let normal = vector::<D>(&format!("{path}.normal"), &w.normal)?;
        if !(normal.norm() > 0.0) {
            return Err(err(format!("{path}.normal"), list(&w.normal), "must not be zero"));
        }
        let point = vector::<D>(&format!("{path}.point"), &w.point)?;
        let velocity = match &w.velocity {
            Some(v) => vector::<D>(&format!("{path}.velocity"), v)?,
            None => Vector::zeros(),
        };
        builder.add_wall(Wall {
            name: w.name.clone(),
            kind,
            normal: normal.normalize(),
            origin: point,
            velocity,
            drag: w.drag.unwrap_or_else(|| L::wall_drag_default(&section, &w.kind)),
        });
        wall_names.push(w.name.clone());
    }

    let phases = phases::<D>(scene, &wall_names)?;
    let outputs = &scene.outputs;
    let (frames, metrics, images, checkpoint) = outputs_intervals(outputs)?;
    if outputs.images.width_px < 16 || outputs.images.width_px > 16_384 {
        return Err(err("outputs.images.width_px", outputs.images.width_px, "must lie in [16, 16384]"));
    }
    let plan = Plan {
        kinds,
        phases,
        frames,
        metrics,
        images,
        checkpoint,
        colour_by: outputs.images.colour_by,
        width_px: outputs.images.width_px,
        images_at_phase_ends: outputs.images.phase_ends,
        wall_names,
        particle_count,
        unpaired_kinds,
    };
    Ok(Prepared { builder, plan, pair_origins: matrix.origins })
}

/// The scheme a scene's `integrator` names.
pub(crate) fn integrator_named(name: IntegratorName) -> Integrator {
    match name {
        IntegratorName::PaperVerlet => Integrator::PaperVerlet,
        IntegratorName::VelocityVerlet => Integrator::VelocityVerlet,
        IntegratorName::ImplicitDrag => Integrator::ImplicitDrag,
        IntegratorName::Overdamped => Integrator::Overdamped,
    }
}
