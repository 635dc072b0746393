//! From a scene to a simulation: geometry to SI ([`resolve`]), then every field
//! checked and turned into a [`SimBuilder`], the protocol and the outputs
//! ([`prepare`]). Every error names the scene field it comes from.

use rand::RngExt;
use tessera_core::{CellId, KindId, KindParams, KindRegistry, Real, Vector, rng};
use tessera_integrate::{Guard, Integrator};
use tessera_mechanics::{
    AttractionRange, AttractionScope, AttractionUnits, InteractionSpec, PairSpec, PaperLaw, PaperOverride,
    RelationSelector, Wall,
};
use tessera_sim::{BuildError, ParticleSpec, RuleWhen, SimBuilder, TimeStep, TimeStepPolicy};

use crate::{
    AttractionRangeName, AttractionScopeName, AttractionUnitsName, Builder, ColourBy, Every, IntegratorName,
    InteractionBase, KindBase, KindEntry, LawReadingName, LawSection, LengthUnit, Outputs, RelationName, RuleRegistry,
    Scene, SceneError, TimeStepEntry, material,
};

/// Random-stream purpose of the lattice jitter (keyed by builder index).
const LATTICE_JITTER: u64 = 0x6c61_7474_6963_6501;
/// Random-stream purpose of a cell's seeded radii (keyed by builder index).
const CELL_SEEDING: u64 = 0x6365_6c6c_7365_6501;
/// Random-stream purpose of random-box placement (keyed by builder index).
const RANDOM_BOX: u64 = 0x7261_6e64_626f_7801;

/// Most particles a scene may create (about 10 GB of state at 1e8).
pub const MAX_PARTICLES: u64 = 50_000_000;

/// The scene with its geometry converted to metres (`length_unit` becomes `m`),
/// `seed` replaced when one is given and an `accuracy` preset replaced by what
/// it sets: the form written to
/// `scene.resolved.json`, which reproduces the run on its own.
pub fn resolve(mut scene: Scene, seed: Option<u64>) -> Scene {
    if let Some(seed) = seed {
        scene.seed = seed;
    }
    if let Some(preset) = scene.accuracy.take() {
        scene.numerics.mass_scale = preset.mass_scale();
        scene.numerics.time_step.safety = preset.safety();
    }
    let s = scene.length_unit.metres();
    scene.length_unit = LengthUnit::Metre;
    if s == 1.0 {
        return scene;
    }
    // a vector of the wrong length is left as written, so that its error shows it
    let dimension = usize::from(scene.dimension);
    let scale = |v: &mut Vec<f64>| {
        if v.len() == dimension {
            v.iter_mut().for_each(|c| *c *= s);
        }
    };
    for p in &mut scene.particles {
        scale(&mut p.position);
        p.velocity.iter_mut().for_each(scale);
        p.radius = p.radius.map(|r| r * s);
    }
    for b in &mut scene.builders {
        match b {
            Builder::Lattice(l) => {
                scale(&mut l.origin);
                l.spacing *= s;
                l.radius = l.radius.map(|r| r * s);
            }
            Builder::RandomBox(r) => {
                scale(&mut r.min);
                scale(&mut r.max);
                r.min_distance = r.min_distance.map(|d| d * s);
                r.radius = r.radius.map(|x| x * s);
            }
            Builder::RandomBall(r) => {
                scale(&mut r.centre);
                r.radius *= s;
                r.inner_radius *= s;
                r.min_distance = r.min_distance.map(|d| d * s);
                r.particle_radius = r.particle_radius.map(|x| x * s);
            }
            Builder::Ring(r) => {
                scale(&mut r.centre);
                r.radius *= s;
                r.spacing = r.spacing.map(|d| d * s);
                r.particle_radius = r.particle_radius.map(|x| x * s);
            }
            Builder::Cell(c) => {
                scale(&mut c.centre);
                c.radius *= s;
                c.nucleus_radius = c.nucleus_radius.map(|r| r * s);
                c.membrane_spacing = c.membrane_spacing.map(|d| d * s);
            }
        }
    }
    if let Some(b) = &mut scene.periodic {
        scale(&mut b.origin);
        scale(&mut b.lengths);
    }
    for w in &mut scene.walls {
        scale(&mut w.point);
        w.velocity.iter_mut().for_each(scale);
    }
    for phase in &mut scene.protocol {
        phase.walls.values_mut().for_each(scale);
        if let Some(c) = &mut phase.stop.compression {
            c.reference_length = c.reference_length.map(|l| l * s);
        }
    }
    scene
}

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

/// A scene ready to build in dimension `D`: the simulation builder (to which a
/// program may still add plugins) and the run plan.
pub struct Prepared<const D: usize> {
    /// The simulation builder, with kinds, interactions, particles and walls.
    pub builder: SimBuilder<D>,
    /// Phases and outputs.
    pub plan: Plan<D>,
    /// Pairs of the base matrix before the scene's own (to name engine errors).
    pair_base: usize,
}

impl<const D: usize> Prepared<D> {
    /// Builds the simulation; engine-side checks (the time step against the
    /// critical step, the mixing of every pair) report the scene field at fault.
    pub fn build(self) -> Result<(tessera_sim::Sim<D, PaperLaw>, Plan<D>), SceneError> {
        let sim = self.builder.build().map_err(|e| engine_error(e, self.pair_base))?;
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
}

fn err(path: impl Into<String>, value: impl std::fmt::Display, rule: impl Into<String>) -> SceneError {
    SceneError::new(path, value, rule)
}

fn list(v: &[f64]) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// Reads a vector of exactly `D` finite components.
fn vector<const D: usize>(path: &str, v: &[f64]) -> Result<Vector<D>, SceneError> {
    if v.len() != D {
        return Err(err(path, list(v), format!("expected {D} components in a {D}D scene")));
    }
    if !v.iter().all(|c| c.is_finite()) {
        return Err(err(path, list(v), "must be finite"));
    }
    Ok(Vector::<D>::from_fn(|i, _| v[i]))
}

fn positive(path: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(err(path, v, "must be finite and > 0")) }
}

fn interval(path: &str, every: &Every) -> Result<Interval, SceneError> {
    match (every.steps, every.time) {
        (Some(0), None) => Err(err(format!("{path}.steps"), 0, "must be >= 1")),
        (Some(n), None) => Ok(Interval::Steps(n)),
        (None, Some(t)) => Ok(Interval::Time(positive(&format!("{path}.time"), t)?)),
        _ => Err(SceneError::message(path, "give exactly one of `steps` and `time`")),
    }
}

/// Applies an entry's fields to `k`.
fn apply_entry(k: &mut KindParams, e: &KindEntry) {
    let set = |field: &mut Real, v: Option<Real>| {
        if let Some(v) = v {
            *field = v;
        }
    };
    set(&mut k.radius, e.radius);
    set(&mut k.attraction_force, e.attraction_force);
    set(&mut k.influence_radius, e.influence_radius);
    set(&mut k.attraction_stiffness, e.attraction_stiffness);
    set(&mut k.youngs_modulus, e.youngs_modulus);
    if e.rigid == Some(true) {
        k.youngs_modulus = Real::INFINITY;
    }
    set(&mut k.poisson_ratio, e.poisson_ratio);
    set(&mut k.drag, e.drag);
    set(&mut k.medium_drag, e.medium_drag);
    set(&mut k.mass, e.mass);
    if let Some(f) = e.fixed {
        k.fixed = f;
    }
    if let Some(c) = e.colour {
        k.colour = c;
    }
}

/// The kinds of a scene: base, then materials, then `set`.
pub fn kinds(scene: &Scene) -> Result<KindRegistry, SceneError> {
    let section = &scene.kinds;
    let mut kinds = match section.base {
        KindBase::Paper => KindRegistry::paper(),
        KindBase::None => KindRegistry::empty(),
    };
    for (i, name) in section.materials.iter().enumerate() {
        let path = format!("kinds.materials[{i}]");
        let m = material(name)
            .ok_or_else(|| err(&path, format!("{name:?}"), "names no parameter set (see docs/scene-format.md)"))?;
        for (kind, entry) in &m.edits {
            let id = kinds.id(kind).ok_or_else(|| {
                err(&path, format!("{name:?}"), format!("sets kind {kind}, which the scene does not have"))
            })?;
            let mut k = kinds.get(id).clone();
            apply_entry(&mut k, entry);
            kinds.update(id, k).map_err(|e| err(&path, e.value, e.rule))?;
        }
    }
    for (name, entry) in &section.set {
        let path = format!("kinds.set.{name}");
        if entry.rigid == Some(true) && entry.youngs_modulus.is_some() {
            return Err(SceneError::message(path, "give `rigid` or `youngs_modulus`, not both"));
        }
        match (kinds.id(name), &entry.like) {
            (Some(_), Some(like)) => {
                return Err(err(
                    format!("{path}.like"),
                    format!("{like:?}"),
                    format!("kind {name} exists already; `like` is for new kinds"),
                ));
            }
            (Some(id), None) => {
                let mut k = kinds.get(id).clone();
                apply_entry(&mut k, entry);
                k.validate(&path)?;
                kinds.update(id, k)?;
            }
            (None, None) => {
                return Err(SceneError::message(
                    format!("{path}.like"),
                    format!("kind {name} is new: name an existing kind to start from"),
                ));
            }
            (None, Some(like)) => {
                let base =
                    kinds.id(like).ok_or_else(|| err(format!("{path}.like"), format!("{like:?}"), "names no kind"))?;
                let mut k = kinds.get(base).clone();
                k.name = name.clone();
                apply_entry(&mut k, entry);
                k.validate(&path)?;
                kinds.register(k).map_err(|e| err(path.clone(), e.value, e.rule))?;
            }
        }
    }
    let scale = scene.numerics.mass_scale;
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(err("numerics.mass_scale", scale, "must be positive and finite"));
    }
    let resolution = resolution(scene)?;
    let length = resolution.length_factor(scene.dimension);
    let ids: Vec<KindId> = kinds.iter().map(|(id, _)| id).collect();
    for id in ids {
        let mut k = kinds.get(id).clone();
        k.mass *= scale / resolution.0;
        k.radius *= length;
        kinds.update(id, k).map_err(|e| err("numerics.mass_scale", scale, e.rule))?;
    }
    for (_, k) in kinds.iter() {
        k.validate(&format!("kinds.{}", k.name))?;
    }
    Ok(kinds)
}

fn kind_id(kinds: &KindRegistry, path: &str, name: &str) -> Result<KindId, SceneError> {
    kinds.id(name).ok_or_else(|| {
        let known: Vec<_> = kinds.iter().map(|(_, k)| k.name.as_str()).collect();
        err(path, format!("{name:?}"), format!("names no kind (known: {})", known.join(", ")))
    })
}

/// The interaction matrix of a scene.
fn interactions(scene: &Scene, kinds: &KindRegistry) -> Result<(InteractionSpec<PaperOverride>, usize), SceneError> {
    let section = &scene.interactions;
    let mut spec = match section.base {
        InteractionBase::Table1 => InteractionSpec::paper(),
        InteractionBase::None => InteractionSpec { pairs: Vec::new() },
    };
    for (i, [a, b]) in section.remove.iter().enumerate() {
        let path = format!("interactions.remove[{i}]");
        kind_id(kinds, &path, a)?;
        kind_id(kinds, &path, b)?;
        let before = spec.pairs.len();
        spec.pairs.retain(|p| !((p.a == *a && p.b == *b) || (p.a == *b && p.b == *a)));
        if spec.pairs.len() == before {
            return Err(err(path, format!("[{a:?}, {b:?}]"), "is not a pair of the base matrix"));
        }
    }
    let base_len = spec.pairs.len();
    for (i, p) in section.pairs.iter().enumerate() {
        let path = format!("interactions.pairs[{i}]");
        for (w, name) in p.kinds.iter().enumerate() {
            kind_id(kinds, &format!("{path}.kinds[{w}]"), name)?;
        }
        let check = |field: &str, v: Option<f64>| match v {
            Some(v) if !(v.is_finite() && v >= 0.0) => {
                Err(err(format!("{path}.{field}"), v, "must be finite and >= 0"))
            }
            _ => Ok(v),
        };
        spec.pairs.push(PairSpec {
            a: p.kinds[0].clone(),
            b: p.kinds[1].clone(),
            relation: match p.relation {
                RelationName::Any => RelationSelector::Any,
                RelationName::SameCell => RelationSelector::SameCell,
                RelationName::OtherCell => RelationSelector::OtherCell,
            },
            overrides: PaperOverride {
                attraction_force: check("attraction_force", p.attraction_force)?,
                influence_radius: check("influence_radius", p.influence_radius)?,
                attraction_stiffness: check("attraction_stiffness", p.attraction_stiffness)?,
                repulsion_stiffness: check("repulsion_stiffness", p.repulsion_stiffness)?,
                attraction_units: p.attraction_units.map(units),
                attraction_range: p.attraction_range.map(range),
            },
        });
    }
    Ok((spec, base_len))
}

/// The law's reading of the linear attraction branch a scene names.
fn units(name: AttractionUnitsName) -> AttractionUnits {
    match name {
        AttractionUnitsName::SiLiteral => AttractionUnits::SiLiteral,
        AttractionUnitsName::SiWithoutRadius => AttractionUnits::SiWithoutRadius,
        AttractionUnitsName::MicrometreLengths => AttractionUnits::MicrometreLengths,
    }
}

/// Where F^a acts, as a scene names it.
fn range(name: AttractionRangeName) -> AttractionRange {
    match name {
        AttractionRangeName::Influence => AttractionRange::Influence,
        AttractionRangeName::Contact => AttractionRange::Contact,
    }
}

/// Between which particles F^a acts, as a scene names it.
fn scope(name: AttractionScopeName) -> AttractionScope {
    match name {
        AttractionScopeName::AnyCell => AttractionScope::AnyCell,
        AttractionScopeName::SameCell => AttractionScope::SameCell,
    }
}

/// The law a scene's `law` section names: its reading's options, replaced
/// by those the section gives.
fn law(section: &LawSection) -> PaperLaw {
    let reading = match section.reading {
        None => PaperLaw::default(),
        Some(LawReadingName::Paper2015) => PaperLaw::paper2015(),
    };
    PaperLaw {
        attraction_units: section.attraction_units.map_or(reading.attraction_units, units),
        attraction_range: section.attraction_range.map_or(reading.attraction_range, range),
        attraction_scope: section.attraction_scope.map_or(reading.attraction_scope, scope),
    }
}

/// Whether a wall whose scene leaves `drag` out counts in eq 11's
/// neighbours: yes, except for a basement membrane under `paper2015`, where
/// the paper's cells "adhere to the basement membrane with a relatively weak
/// (lateral) force" that eq 11's drag against a still wall would exceed some
/// 180 times (`docs/units.md`).
fn wall_drag_default(law: &LawSection, kind: &str) -> bool {
    !(law.reading == Some(LawReadingName::Paper2015) && kind == "BM")
}

/// Maps an engine error's field to the scene field it comes from.
fn engine_error(e: BuildError, pair_base: usize) -> SceneError {
    match e {
        BuildError::Parameter(p) => {
            let field = if let Some(rest) = p.field.strip_prefix("interactions.pairs[") {
                let (index, tail) = rest.split_once(']').unwrap_or((rest, ""));
                match index.parse::<usize>() {
                    Ok(k) if k >= pair_base => format!("interactions.pairs[{}]{tail}", k - pair_base),
                    _ => "interactions.base".to_string(),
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
/// names rules needs [`prepare_with`] and a registry that knows them.
pub fn prepare<const D: usize>(scene: &Scene) -> Result<Prepared<D>, SceneError> {
    prepare_with(scene, &RuleRegistry::default())
}

/// [`prepare`], with the rules the scene may name.
pub fn prepare_with<const D: usize>(scene: &Scene, rules: &RuleRegistry<D>) -> Result<Prepared<D>, SceneError> {
    if usize::from(scene.dimension) != D {
        return Err(err("dimension", scene.dimension, format!("this builder makes {D}D scenes")));
    }
    let kinds = kinds(scene)?;
    let (spec, pair_base) = interactions(scene, &kinds)?;
    let numerics = &scene.numerics;
    let integrator = match numerics.integrator {
        IntegratorName::PaperVerlet => Integrator::PaperVerlet,
        IntegratorName::VelocityVerlet => Integrator::VelocityVerlet,
        IntegratorName::Overdamped => Integrator::Overdamped,
    };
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
    let law = law(&scene.law);
    let mut builder = SimBuilder::<D>::with_law(law, spec)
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
        let install = rules.get(&entry.rule).ok_or_else(|| {
            let known = rules.names();
            err(
                format!("{path}.rule"),
                format!("{:?}", entry.rule),
                format!("names no rule (known: {})", if known.is_empty() { "none".into() } else { known.join(", ") }),
            )
        })?;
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
        install(&entry.params, &format!("{path}.params"), when, &kinds, &mut builder)?;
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
            drag: w.drag.unwrap_or_else(|| wall_drag_default(&scene.law, &w.kind)),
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
    };
    Ok(Prepared { builder, plan, pair_base })
}

type Intervals = (Option<Interval>, Interval, Option<Interval>, Option<Interval>);

fn outputs_intervals(o: &Outputs) -> Result<Intervals, SceneError> {
    Ok((
        o.frames.as_ref().map(|e| interval("outputs.frames", e)).transpose()?,
        interval("outputs.metrics", &o.metrics)?,
        o.images.every.as_ref().map(|e| interval("outputs.images.every", e)).transpose()?,
        o.checkpoint.as_ref().map(|e| interval("outputs.checkpoint", e)).transpose()?,
    ))
}

fn phases<const D: usize>(scene: &Scene, walls: &[String]) -> Result<Vec<PreparedPhase<D>>, SceneError> {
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

/// `numerics.resolution`: particles per volume as a multiple of the scene's own.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Resolution(f64);

impl Resolution {
    /// The factor of every length of the discretisation, `resolution^(-1/D)`.
    fn length_factor(self, dimension: u8) -> f64 {
        if self.0 == 1.0 { 1.0 } else { self.0.powf(-1.0 / f64::from(dimension)) }
    }

    /// A bulk count at this resolution: at least one particle.
    fn count(self, n: u32) -> u32 {
        ((f64::from(n) * self.0).round() as u32).max(1)
    }

    /// `builder` at this resolution: its lengths scaled, its bulk counts
    /// resampled. A lattice keeps its extent (its count per axis scales by
    /// the inverse of the length factor); rings and shells keep their radius,
    /// so their counts follow from the spacing.
    fn resample(self, builder: &Builder, dimension: u8) -> Builder {
        let mut b = builder.clone();
        if self.0 == 1.0 {
            return b;
        }
        let f = self.length_factor(dimension);
        let length = |x: &mut Option<f64>| *x = x.map(|x| x * f);
        match &mut b {
            Builder::Lattice(l) => {
                l.spacing *= f;
                l.count.iter_mut().for_each(|c| *c = ((f64::from(*c) / f).round() as u32).max(1));
                length(&mut l.radius);
            }
            Builder::RandomBox(r) => {
                r.count = self.count(r.count);
                length(&mut r.min_distance);
                length(&mut r.radius);
            }
            Builder::RandomBall(r) => {
                r.count = self.count(r.count);
                length(&mut r.min_distance);
                length(&mut r.particle_radius);
            }
            Builder::Ring(r) => {
                length(&mut r.spacing);
                length(&mut r.particle_radius);
            }
            Builder::Cell(c) => {
                c.cytoplasm = self.count(c.cytoplasm);
                c.nucleoplasm = self.count(c.nucleoplasm);
                length(&mut c.membrane_spacing);
            }
        }
        b
    }
}

/// Reads `numerics.resolution`, which applies only to scenes whose particles
/// all come from builders and that no rule resamples.
fn resolution(scene: &Scene) -> Result<Resolution, SceneError> {
    let r = scene.numerics.resolution;
    if !(r > 0.0 && r.is_finite()) {
        return Err(err("numerics.resolution", r, "must be positive and finite"));
    }
    if r != 1.0 && !scene.rules.is_empty() {
        return Err(err(
            "numerics.resolution",
            r,
            "applies to scenes built whole: rules count particles at the scene's own resolution (growth_division's targets); set the counts instead",
        ));
    }
    if r != 1.0 && !scene.particles.is_empty() {
        return Err(err(
            "numerics.resolution",
            r,
            "applies to particles made by builders; explicit `particles` cannot be resampled",
        ));
    }
    Ok(Resolution(r))
}

/// The particles of a scene: explicit ones, then each builder's, in order.
fn particles<const D: usize>(scene: &Scene, kinds: &KindRegistry) -> Result<Vec<ParticleSpec<D>>, SceneError> {
    let mut out = Vec::new();
    let radius = |path: String, r: Option<f64>| r.map(|r| positive(&path, r)).transpose();
    for (i, p) in scene.particles.iter().enumerate() {
        let path = format!("particles[{i}]");
        let kind = kind_id(kinds, &format!("{path}.kind"), &p.kind)?;
        let mut spec = ParticleSpec::new(kind, vector::<D>(&format!("{path}.position"), &p.position)?);
        if let Some(v) = &p.velocity {
            spec = spec.with_velocity(vector::<D>(&format!("{path}.velocity"), v)?);
        }
        if let Some(r) = radius(format!("{path}.radius"), p.radius)? {
            spec = spec.with_radius(r);
        }
        if let Some(c) = p.cell {
            spec = spec.in_cell(CellId(c));
        }
        out.push(spec);
    }
    let resolution = resolution(scene)?;
    let builders: Vec<Builder> = scene.builders.iter().map(|b| resolution.resample(b, scene.dimension)).collect();
    for (b, builder) in builders.iter().enumerate() {
        match builder {
            Builder::Lattice(l) => {
                let path = format!("builders[{b}].lattice");
                let kind = kind_id(kinds, &format!("{path}.kind"), &l.kind)?;
                let origin = vector::<D>(&format!("{path}.origin"), &l.origin)?;
                let spacing = positive(&format!("{path}.spacing"), l.spacing)?;
                if l.count.len() != D {
                    return Err(err(
                        format!("{path}.count"),
                        format!("{:?}", l.count),
                        format!("expected {D} components in a {D}D scene"),
                    ));
                }
                let total: u64 = l.count.iter().map(|&c| u64::from(c)).product();
                if total == 0 || total > MAX_PARTICLES {
                    return Err(err(
                        format!("{path}.count"),
                        format!("{:?}", l.count),
                        format!("must make between 1 and {MAX_PARTICLES} particles"),
                    ));
                }
                if !(l.jitter >= 0.0 && l.jitter < 1.0) {
                    return Err(err(format!("{path}.jitter"), l.jitter, "must lie in [0, 1)"));
                }
                let r = radius(format!("{path}.radius"), l.radius)?;
                let mut rng = rng::stream(scene.seed, b as u64, 0, LATTICE_JITTER);
                for n in 0..total {
                    let mut rest = n;
                    let x = Vector::<D>::from_fn(|d, _| {
                        let c = u64::from(l.count[d]);
                        let index = rest % c;
                        rest /= c;
                        let jitter = if l.jitter > 0.0 { (rng.random::<f64>() - 0.5) * l.jitter } else { 0.0 };
                        origin[d] + spacing * (index as f64 + jitter)
                    });
                    out.push(with_options(ParticleSpec::new(kind, x), r, l.cell));
                }
            }
            Builder::RandomBox(rb) => {
                let path = format!("builders[{b}].random_box");
                let kind = kind_id(kinds, &format!("{path}.kind"), &rb.kind)?;
                let min = vector::<D>(&format!("{path}.min"), &rb.min)?;
                let max = vector::<D>(&format!("{path}.max"), &rb.max)?;
                if (0..D).any(|d| !(max[d] > min[d])) {
                    return Err(err(format!("{path}.max"), list(&rb.max), "must exceed `min` on every axis"));
                }
                random_count(&path, rb.count)?;
                let r = radius(format!("{path}.radius"), rb.radius)?;
                let r_kind = r.unwrap_or(kinds.get(kind).radius);
                let d_min = match rb.min_distance {
                    Some(d) if !(d.is_finite() && d >= 0.0) => {
                        return Err(err(format!("{path}.min_distance"), d, "must be finite and >= 0"));
                    }
                    Some(d) => d,
                    None => 1.6 * r_kind,
                };
                let placed = random_region::<D>(scene.seed, b as u64, (min, max), |_| true, rb.count as usize, d_min)
                    .map_err(|placed| too_dense(&path, rb.count, placed, d_min))?;
                out.extend(placed.into_iter().map(|x| with_options(ParticleSpec::new(kind, x), r, rb.cell)));
            }
            Builder::RandomBall(rb) => {
                let path = format!("builders[{b}].random_ball");
                let kind = kind_id(kinds, &format!("{path}.kind"), &rb.kind)?;
                let centre = vector::<D>(&format!("{path}.centre"), &rb.centre)?;
                let outer = positive(&format!("{path}.radius"), rb.radius)?;
                if !(rb.inner_radius >= 0.0 && rb.inner_radius < outer) {
                    return Err(err(format!("{path}.inner_radius"), rb.inner_radius, "must lie in [0, radius)"));
                }
                random_count(&path, rb.count)?;
                let r = radius(format!("{path}.particle_radius"), rb.particle_radius)?;
                let d_min = min_distance(&path, rb.min_distance, r.unwrap_or(kinds.get(kind).radius))?;
                let placed =
                    fill_shell::<D>(scene.seed, b as u64, centre, (rb.inner_radius, outer), rb.count as usize, d_min)
                        .map_err(|placed| too_dense(&path, rb.count, placed, d_min))?;
                out.extend(placed.into_iter().map(|x| with_options(ParticleSpec::new(kind, x), r, rb.cell)));
            }
            Builder::Ring(ring) => {
                let path = format!("builders[{b}].ring");
                let kind = kind_id(kinds, &format!("{path}.kind"), &ring.kind)?;
                let centre = vector::<D>(&format!("{path}.centre"), &ring.centre)?;
                let big = positive(&format!("{path}.radius"), ring.radius)?;
                let r = radius(format!("{path}.particle_radius"), ring.particle_radius)?;
                let spacing = match ring.spacing {
                    Some(s) => positive(&format!("{path}.spacing"), s)?,
                    None => 2.0 * r.unwrap_or(kinds.get(kind).radius),
                };
                let count = if D == 2 {
                    (std::f64::consts::TAU * big / spacing).round()
                } else {
                    // a hexagonal covering of the sphere: area sqrt(3)/2 s^2 per particle
                    (4.0 * std::f64::consts::PI * big * big / (0.75f64.sqrt() * spacing * spacing)).round()
                };
                if !(count >= 3.0) || count > MAX_PARTICLES as f64 {
                    return Err(err(
                        format!("{path}.spacing"),
                        spacing,
                        format!("gives {count} particles; need between 3 and {MAX_PARTICLES}"),
                    ));
                }
                out.extend(
                    sphere_points::<D>(count as usize)
                        .into_iter()
                        .map(|u| with_options(ParticleSpec::new(kind, centre + u * big), r, ring.cell)),
                );
            }
            Builder::Cell(cell) => out.extend(paper_cell::<D>(scene.seed, b, cell, kinds)?),
        }
        if out.len() as u64 > MAX_PARTICLES {
            return Err(err(
                format!("builders[{b}]"),
                out.len(),
                format!("the scene may create at most {MAX_PARTICLES} particles"),
            ));
        }
    }
    Ok(out)
}

/// A cell as the paper initialises one (see [`crate::CellBuilder`]).
fn paper_cell<const D: usize>(
    seed: u64,
    b: usize,
    cell: &crate::CellBuilder,
    kinds: &KindRegistry,
) -> Result<Vec<ParticleSpec<D>>, SceneError> {
    let path = format!("builders[{b}].cell");
    let kind = |field: &str, name: &str| kind_id(kinds, &format!("{path}.kinds.{field}"), name);
    let (m, c) = (kind("membrane", &cell.kinds.membrane)?, kind("cytoplasm", &cell.kinds.cytoplasm)?);
    let centre = vector::<D>(&format!("{path}.centre"), &cell.centre)?;
    let outer = positive(&format!("{path}.radius"), cell.radius)?;
    if !(cell.seed_fraction > 0.0 && cell.seed_fraction <= 1.0) {
        return Err(err(format!("{path}.seed_fraction"), cell.seed_fraction, "must lie in (0, 1]"));
    }
    if !(cell.radius_variance >= 0.0 && cell.radius_variance < 1.0) {
        return Err(err(format!("{path}.radius_variance"), cell.radius_variance, "must lie in [0, 1)"));
    }
    let (r_m, r_c) = (kinds.get(m).radius, kinds.get(c).radius);
    let spacing = match cell.membrane_spacing {
        Some(s) => positive(&format!("{path}.membrane_spacing"), s)?,
        None => 2.0 * r_m,
    };
    let id = CellId(cell.id);
    let mut rng = rng::stream(seed, b as u64, 0, CELL_SEEDING);
    let mut varied = |base: Real| base * (1.0 + cell.radius_variance * (2.0 * rng.random::<f64>() - 1.0));
    let shell = |r: Real| {
        let n = if D == 2 {
            (std::f64::consts::TAU * r / spacing).round()
        } else {
            (4.0 * std::f64::consts::PI * r * r / (0.75f64.sqrt() * spacing * spacing)).round()
        };
        sphere_points::<D>(n.max(3.0) as usize).into_iter().map(move |u| centre + u * r)
    };
    let mut out: Vec<ParticleSpec<D>> = shell(outer).map(|x| ParticleSpec::new(m, x).in_cell(id)).collect();
    let seeded = |target: u32| (f64::from(target) * cell.seed_fraction).round() as usize;
    let mut inner_edge = 0.0;
    if let Some(rn) = cell.nucleus_radius {
        let (nm, n) =
            (kind("nuclear_membrane", &cell.kinds.nuclear_membrane)?, kind("nucleoplasm", &cell.kinds.nucleoplasm)?);
        let (r_nm, r_n) = (kinds.get(nm).radius, kinds.get(n).radius);
        let rn = positive(&format!("{path}.nucleus_radius"), rn)?;
        if !(rn + r_nm + 2.0 * r_c < outer - r_m) {
            return Err(err(format!("{path}.nucleus_radius"), rn, "leaves no room for cytoplasm inside the membrane"));
        }
        out.extend(shell(rn).map(|x| ParticleSpec::new(nm, x).in_cell(id)));
        inner_edge = rn + r_nm + r_c;
        let core = rn - r_nm - r_n;
        if cell.nucleoplasm > 0 {
            if !(core > 0.0) {
                return Err(err(format!("{path}.nucleus_radius"), rn, "leaves no room for nucleoplasm"));
            }
            let placed =
                fill_shell::<D>(seed, (b as u64) << 1, centre, (0.0, core), seeded(cell.nucleoplasm), 1.6 * r_n)
                    .map_err(|k| too_dense(&format!("{path}.nucleoplasm"), cell.nucleoplasm, k, 1.6 * r_n))?;
            out.extend(placed.into_iter().map(|x| ParticleSpec::new(n, x).with_radius(varied(r_n)).in_cell(id)));
        }
    } else if cell.nucleoplasm > 0 {
        return Err(err(format!("{path}.nucleoplasm"), cell.nucleoplasm, "needs a nucleus_radius"));
    }
    let edge = outer - r_m - r_c;
    if !(edge > inner_edge) {
        return Err(err(format!("{path}.radius"), outer, "leaves no room for cytoplasm"));
    }
    let placed =
        fill_shell::<D>(seed, ((b as u64) << 1) | 1, centre, (inner_edge, edge), seeded(cell.cytoplasm), 1.6 * r_c)
            .map_err(|k| too_dense(&format!("{path}.cytoplasm"), cell.cytoplasm, k, 1.6 * r_c))?;
    out.extend(placed.into_iter().map(|x| ParticleSpec::new(c, x).with_radius(varied(r_c)).in_cell(id)));
    Ok(out)
}

/// Random placement in the shell (annulus in 2D) `inner <= |x - centre| <= outer`.
fn fill_shell<const D: usize>(
    seed: u64,
    stream: u64,
    centre: Vector<D>,
    (inner, outer): (Real, Real),
    count: usize,
    d_min: Real,
) -> Result<Vec<Vector<D>>, usize> {
    let inside = |x: &Vector<D>| {
        let d = (x - centre).norm();
        d <= outer && d >= inner
    };
    let corner = Vector::<D>::repeat(outer);
    random_region::<D>(seed, stream, (centre - corner, centre + corner), inside, count, d_min)
}

/// Checks the particle count of a random builder.
fn random_count(path: &str, count: u32) -> Result<(), SceneError> {
    if count == 0 || u64::from(count) > MAX_PARTICLES {
        return Err(err(format!("{path}.count"), count, format!("must lie in [1, {MAX_PARTICLES}]")));
    }
    Ok(())
}

fn min_distance(path: &str, given: Option<f64>, particle_radius: Real) -> Result<Real, SceneError> {
    match given {
        Some(d) if !(d.is_finite() && d >= 0.0) => {
            Err(err(format!("{path}.min_distance"), d, "must be finite and >= 0"))
        }
        Some(d) => Ok(d),
        None => Ok(1.6 * particle_radius),
    }
}

fn too_dense(path: &str, count: u32, placed: usize, d_min: Real) -> SceneError {
    err(
        format!("{path}.count"),
        count,
        format!(
            "only {placed} particles fit {d_min:e} m apart in the region; lower `count` or `min_distance`, or enlarge the region"
        ),
    )
}

/// `n` unit vectors spread evenly: on the circle at equal angles (2D), on the
/// sphere by the golden-angle spiral (3D).
fn sphere_points<const D: usize>(n: usize) -> Vec<Vector<D>> {
    (0..n)
        .map(|k| {
            if D == 2 {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                Vector::<D>::from_fn(|d, _| if d == 0 { a.cos() } else { a.sin() })
            } else {
                let z = 1.0 - (2.0 * k as f64 + 1.0) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let a = std::f64::consts::PI * (3.0 - 5f64.sqrt()) * k as f64;
                Vector::<D>::from_fn(|d, _| [r * a.cos(), r * a.sin(), z][d])
            }
        })
        .collect()
}

fn with_options<const D: usize>(mut p: ParticleSpec<D>, radius: Option<Real>, cell: Option<u64>) -> ParticleSpec<D> {
    if let Some(r) = radius {
        p = p.with_radius(r);
    }
    if let Some(c) = cell {
        p = p.in_cell(CellId(c));
    }
    p
}

/// Random sequential placement with a minimum distance, on a hash grid; `Err`
/// with the count placed when 10 000 consecutive draws fail.
fn random_region<const D: usize>(
    seed: u64,
    stream: u64,
    (min, max): (Vector<D>, Vector<D>),
    inside: impl Fn(&Vector<D>) -> bool,
    count: usize,
    d_min: Real,
) -> Result<Vec<Vector<D>>, usize> {
    use std::collections::HashMap;
    let mut rng = rng::stream(seed, stream, 0, RANDOM_BOX);
    // buckets of at least d_min (neighbours within it lie in adjacent ones),
    // and no finer than a millionth of the region, so that a tiny or zero
    // d_min neither overflows the keys nor puts every point in one bucket
    let extent = (0..D).map(|d| max[d] - min[d]).fold(0.0, Real::max);
    let cell = d_min.max(extent * 1e-6).max(Real::MIN_POSITIVE);
    let key = |x: &Vector<D>| -> [i64; 3] {
        let mut k = [0i64; 3];
        for d in 0..D {
            k[d] = ((x[d] - min[d]) / cell).floor() as i64;
        }
        k
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut out: Vec<Vector<D>> = Vec::with_capacity(count);
    let mut failures = 0u32;
    while out.len() < count {
        let x = Vector::<D>::from_fn(|d, _| min[d] + (max[d] - min[d]) * rng.random::<f64>());
        let k = key(&x);
        let mut free = inside(&x);
        'search: for dx in -1..=1i64 {
            // a zero d_min keeps every point inside: nothing to compare
            if !free || d_min <= 0.0 {
                break;
            }
            for dy in -1..=1i64 {
                for dz in if D == 3 { -1..=1i64 } else { 0..=0 } {
                    if let Some(list) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz])
                        && list.iter().any(|&j| (out[j] - x).norm() < d_min)
                    {
                        free = false;
                        break 'search;
                    }
                }
            }
        }
        if free {
            grid.entry(k).or_default().push(out.len());
            out.push(x);
            failures = 0;
        } else {
            failures += 1;
            if failures > 10_000 {
                return Err(out.len());
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A zero or tiny minimum distance is honoured without every point
    /// falling into one bucket (which made placement quadratic: 100 000
    /// particles took 30 s) or the bucket keys overflowing.
    #[test]
    fn random_placement_with_a_tiny_or_zero_minimum_distance_stays_linear_and_exact() {
        let region = (Vector::<2>::zeros(), Vector::<2>::new(1e-4, 1e-4));
        let placed = random_region::<2>(3, 0, region, |_| true, 100_000, 0.0).unwrap();
        assert_eq!(placed.len(), 100_000);
        for d_min in [1e-15, 1e-300] {
            let placed = random_region::<2>(3, 0, region, |_| true, 2_000, d_min).unwrap();
            for (i, a) in placed.iter().enumerate() {
                assert!(placed[i + 1..].iter().all(|b| (a - b).norm() >= d_min));
            }
        }
        // d_min above a millionth of the region: the buckets are d_min, as before
        let placed = random_region::<2>(3, 0, region, |_| true, 500, 2e-6).unwrap();
        for (i, a) in placed.iter().enumerate() {
            assert!(placed[i + 1..].iter().all(|b| (a - b).norm() >= 2e-6));
        }
    }

    fn paper_cell_scene(seed: u64) -> Scene {
        let text = r#"{
          "version": 1, "dimension": 2, "length_unit": "um",
          "builders": [{"cell": {"id": 4, "centre": [1, 2], "radius": 7.5, "nucleus_radius": 3.0,
                                 "membrane_spacing": 0.3, "cytoplasm": 726, "nucleoplasm": 100}}],
          "protocol": [{"name": "grow", "stop": {"steps": 1}}]
        }"#;
        resolve(crate::load_scene(text, &[]).unwrap(), Some(seed))
    }

    #[test]
    fn an_accuracy_preset_resolves_into_the_mass_scale_and_safety_it_sets() {
        let text = r#"{"version": 1, "dimension": 2, "accuracy": "fast",
                       "protocol": [{"name": "a", "stop": {"steps": 1}}]}"#;
        let scene = resolve(crate::load_scene(text, &[]).unwrap(), None);
        assert_eq!((scene.accuracy, scene.numerics.mass_scale, scene.numerics.time_step.safety), (None, 10.0, 0.9));
        let (plain, fast) = (KindRegistry::paper(), kinds(&scene).unwrap());
        for (id, k) in fast.iter() {
            assert_eq!(k.mass, 10.0 * plain.get(id).mass, "{}", k.name);
        }
        // the resolved form resolves to itself: the preset is not applied twice
        assert_eq!(resolve(scene.clone(), None), scene);
        let bad = crate::load_scene(text, &["numerics.mass_scale=-1".into(), "accuracy=null".into()]).unwrap();
        assert_eq!(kinds(&resolve(bad, None)).unwrap_err().path, "numerics.mass_scale");
    }

    #[test]
    fn a_resolution_resamples_the_counts_and_scales_radii_and_masses() {
        let mut resampled = paper_cell_scene(3);
        resampled.numerics.resolution = 2.0;
        let (plain, scaled) = (kinds(&paper_cell_scene(3)).unwrap(), kinds(&resampled).unwrap());
        for (id, k) in scaled.iter() {
            // in 2D lengths go by 2^(-1/2) and masses by 1/2
            let (r, m) = (plain.get(id).radius, plain.get(id).mass);
            assert!((k.radius / r - 0.5f64.sqrt()).abs() < 1e-15 && (k.mass / m - 0.5).abs() < 1e-15, "{}", k.name);
        }
        let p = particles::<2>(&resampled, &scaled).unwrap();
        let count = |name: &str| p.iter().filter(|s| s.kind == scaled.id(name).unwrap()).count();
        // rings at 1/sqrt 2 of the spacing: 2 pi 7.5 / 0.2121 = 222.1 and
        // 2 pi 3 / 0.2121 = 88.9; targets doubled (1452 and 200), seeded at
        // 1/sqrt 2: 1026.7 and 141.4
        assert_eq!((count("M"), count("NM"), count("C"), count("N")), (222, 89, 1027, 141));
        // coarser particles crowd the annulus between the rings: the error says so
        resampled.numerics.resolution = 0.5;
        let crowded = particles::<2>(&resampled, &kinds(&resampled).unwrap()).unwrap_err();
        assert_eq!(crowded.path, "builders[0].cell.cytoplasm.count");
        // nothing states the counts of rules and explicit particles
        for extra in [
            r#""rules": [{"rule": "growth_division", "params": {}}]"#,
            r#""particles": [{"kind": "C", "position": [0, 0]}]"#,
        ] {
            let text = format!(
                r#"{{"version": 1, "dimension": 2, {extra}, "protocol": [{{"name": "a", "stop": {{"steps": 1}}}}]}}"#
            );
            let scene = crate::load_scene(&text, &["numerics.resolution=0.5".into()]).unwrap();
            assert_eq!(kinds(&scene).unwrap_err().path, "numerics.resolution", "{extra}");
        }
        resampled.numerics.resolution = 0.0;
        assert_eq!(kinds(&resampled).unwrap_err().path, "numerics.resolution");
    }

    #[test]
    fn the_paper_cell_seeds_rings_and_a_fraction_of_its_targets() {
        let scene = paper_cell_scene(3);
        let kinds = kinds(&scene).unwrap();
        let p = particles::<2>(&scene, &kinds).unwrap();
        let count = |name: &str| p.iter().filter(|s| s.kind == kinds.id(name).unwrap()).count();
        // rings: 2 pi 7.5 / 0.3 = 157.08 and 2 pi 3 / 0.3 = 62.8; seeds: 726 / sqrt 2 = 513.4, 100 / sqrt 2 = 70.7
        assert_eq!((count("M"), count("NM"), count("C"), count("N")), (157, 63, 513, 71));
        let centre = Vector::<2>::new(1e-6, 2e-6);
        for s in &p {
            assert_eq!(s.cell, Some(CellId(4)));
            let k = kinds.get(s.kind);
            let r = s.radius.unwrap_or(k.radius);
            let d = (s.position - centre).norm();
            match k.name.as_str() {
                "M" => assert!((d - 7.5e-6).abs() < 1e-12),
                "NM" => assert!((d - 3.0e-6).abs() < 1e-12),
                "C" => {
                    assert!((0.7 * k.radius..=1.3 * k.radius).contains(&r), "radius {r}");
                    // between the nuclear membrane and the membrane, clear of both
                    assert!((3.0e-6 + 0.15e-6 + 0.25e-6 - 1e-12..=7.5e-6 - 0.15e-6 - 0.25e-6 + 1e-12).contains(&d));
                }
                "N" => assert!(d <= 3.0e-6 - 0.15e-6 - 0.25e-6 + 1e-12),
                other => panic!("unexpected kind {other}"),
            }
        }
        let again = particles::<2>(&paper_cell_scene(3), &kinds).unwrap();
        assert_eq!(p, again, "the same seed gives the same cell");
        assert_ne!(p, particles::<2>(&paper_cell_scene(4), &kinds).unwrap(), "another seed, another cell");
    }

    #[test]
    fn a_named_reading_sets_the_options_a_scene_leaves_out() {
        let section = |text: &str| serde_json::from_str::<LawSection>(text).unwrap();
        assert_eq!(law(&section("{}")), PaperLaw::default(), "no reading: the law's defaults");
        assert_eq!(law(&section(r#"{"reading": "paper2015"}"#)), PaperLaw::paper2015());
        let departed = law(&section(r#"{"reading": "paper2015", "attraction_range": "influence"}"#));
        assert_eq!(departed.attraction_range, AttractionRange::Influence, "a given option replaces the reading's");
        assert_eq!(departed.attraction_scope, AttractionScope::SameCell, "the others stay the reading's");
        assert!(serde_json::from_str::<LawSection>(r#"{"reading": "paper2014"}"#).is_err());
    }

    #[test]
    fn under_paper2015_a_basement_membrane_is_no_drag_neighbour_unless_a_scene_says_so() {
        let reading = serde_json::from_str::<LawSection>(r#"{"reading": "paper2015"}"#).unwrap();
        assert!(!wall_drag_default(&reading, "BM"));
        assert!(wall_drag_default(&reading, "P"), "a plate stays a drag neighbour");
        assert!(wall_drag_default(&LawSection::default(), "BM"), "without the reading every wall is one");
    }
}
