//! The scene file format, version 1: plain serde structs whose doc comments are
//! the field descriptions of the JSON Schema (`tessera schema`).
//!
//! Every struct rejects unknown fields. Physical quantities are SI; the geometry
//! (positions, radii of placed particles, builder extents, wall points and
//! speeds) is in the unit named by `length_unit`, and is converted to metres
//! when the scene is resolved.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The format version this build reads and writes.
pub const SCENE_VERSION: u32 = 1;

/// A Tessera scene: everything a run needs, in one file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Format version; this build reads version 1.
    pub version: u32,
    /// Short name of the scene, used in outputs.
    #[serde(default)]
    pub name: String,
    /// Free text describing the scene.
    #[serde(default)]
    pub description: String,
    /// Spatial dimension: 2 or 3.
    pub dimension: u8,
    /// Seed of every random draw (builders, stochastic rules).
    #[serde(default)]
    pub seed: u64,
    /// Unit of the scene's geometry: particle positions, velocities and radii,
    /// builder extents, wall points and velocities. Kind parameters, pair
    /// overrides and numerics are always SI.
    #[serde(default)]
    pub length_unit: LengthUnit,
    /// Particle kinds and their parameters.
    #[serde(default)]
    pub kinds: KindsSection,
    /// The pair law's options: for the paper's law, a [`crate::LawSection`]
    /// (a program built on another law reads its own section here).
    #[serde(default = "empty_section")]
    pub law: serde_json::Value,
    /// Which kind pairs interact, with per-pair overrides.
    #[serde(default)]
    pub interactions: InteractionsSection,
    /// Particles placed one by one.
    #[serde(default)]
    pub particles: Vec<ParticleEntry>,
    /// Generators of many particles.
    #[serde(default)]
    pub builders: Vec<Builder>,
    /// Walls and plates (planes).
    #[serde(default)]
    pub walls: Vec<WallEntry>,
    /// A periodic box (in `length_unit`); absent: open space.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodic: Option<PeriodicBox>,
    /// Integrator, time step, neighbour skin and guard.
    #[serde(default)]
    pub numerics: Numerics,
    /// A named speed-accuracy setting: `fast`, `balanced` or `reference`
    /// (docs/accuracy.md); it sets `numerics.mass_scale` and
    /// `numerics.time_step.safety`, replacing what the scene gives for them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<AccuracyPreset>,
    /// Rules the particles follow, by name, with their parameters.
    #[serde(default)]
    pub rules: Vec<RuleEntry>,
    /// The phases of the run, in order; each ends at its stop condition.
    pub protocol: Vec<Phase>,
    /// What the run writes, and how often.
    #[serde(default)]
    pub outputs: Outputs,
}

fn empty_section() -> serde_json::Value {
    serde_json::Value::Object(serde_json::Map::new())
}

/// A box repeated along every axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PeriodicBox {
    /// The box's lowest corner.
    pub origin: Vec<f64>,
    /// Its side lengths (each at least twice the longest listed distance).
    pub lengths: Vec<f64>,
}

/// Unit of the scene's geometry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub enum LengthUnit {
    /// Metres.
    #[default]
    #[serde(rename = "m")]
    Metre,
    /// Micrometres (1e-6 m).
    #[serde(rename = "um")]
    Micrometre,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            Self::Metre => 1.0,
            Self::Micrometre => 1e-6,
        }
    }
}

/// The kinds of the scene.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct KindsSection {
    /// The starting set: `paper` (M, C, NM, N of Table 2, plus the plate P and
    /// the basement membrane BM) or `none`.
    #[serde(default)]
    pub base: KindBase,
    /// Named parameter sets applied in order, e.g. `table4_round_E1.5kPa`; see
    /// `docs/scene-format.md` for the list.
    #[serde(default)]
    pub materials: Vec<String>,
    /// Per-kind edits (for a kind that exists) and new kinds (with `like` or
    /// every field), by kind name. Applied after `materials`.
    #[serde(default)]
    pub set: BTreeMap<String, KindEntry>,
}

/// The starting set of kinds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum KindBase {
    /// Table 2's M, C, NM, N, plus P (rigid plate) and BM (basement membrane).
    #[default]
    Paper,
    /// No kinds: every kind is defined in `set`.
    None,
}

/// Parameters of one kind; absent fields keep the base (or `like`) value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct KindEntry {
    /// For a new kind: the existing kind it starts from. The new kind takes
    /// the parent's parameters and a copy of every interaction pair that
    /// names the parent (unless `copy_pairs` is false), and a colour of its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub like: Option<String>,
    /// For a new kind made with `like`: whether it copies the parent's
    /// interaction pairs (default true). Without them it interacts only
    /// through the pairs `interactions.pairs` lists for it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub copy_pairs: Option<bool>,
    /// Default radius R_I, m (Table 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Constant same-kind attraction F_I^a, N (eq 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction_force: Option<f64>,
    /// Influence radius delta_I, m (eq 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub influence_radius: Option<f64>,
    /// Attraction spring constant k_I^a, N/m (eqs 4, 6).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attraction_stiffness: Option<f64>,
    /// Young's modulus E_I, Pa (eq 7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    /// Whether the kind is rigid (infinite Young's modulus, as a plate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rigid: Option<bool>,
    /// Poisson's ratio nu_I (eq 7), in [0, 0.5].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// Relative drag factor beta_I, kg/s (eqs 8, 11).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag: Option<f64>,
    /// Absolute (medium) drag gamma_I, kg/s; required by the overdamped integrator.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub medium_drag: Option<f64>,
    /// Particle mass m_I, kg (eq 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Whether particles of this kind are held fixed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed: Option<bool>,
    /// Display colour, sRGB bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colour: Option<[u8; 3]>,
}

/// The interaction matrix.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InteractionsSection {
    /// The starting matrix: `table1` (the paper's Table 1, with the M-BM
    /// adhesion of Fig 3c) or `none`.
    #[serde(default)]
    pub base: InteractionBase,
    /// Pairs added to the base, or refining it (per relation, with overrides).
    #[serde(default)]
    pub pairs: Vec<PairEntry>,
    /// Pairs removed from the base, as `[kind, kind]`.
    #[serde(default)]
    pub remove: Vec<[String; 2]>,
}

/// The starting interaction matrix.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum InteractionBase {
    /// Table 1 of the paper.
    #[default]
    Table1,
    /// No pair interacts unless listed in `pairs`.
    None,
}

/// One interacting pair: its kinds and relation, and the pair law's
/// overrides of the mixed coefficients (for the paper's law, the fields of
/// a `PaperOverride`: `attraction_force`, `influence_radius`,
/// `attraction_stiffness`, `repulsion_stiffness`, `attraction_units`,
/// `attraction_range`). The law reads and checks them when the scene is
/// prepared, so an unknown or mistyped one is refused there, by its path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PairEntry {
    /// The two kinds (in either order).
    pub kinds: [String; 2],
    /// Which pairs the entry applies to: `any`, `same_cell` or `other_cell`.
    #[serde(default)]
    pub relation: RelationName,
    /// The law's overrides for the pair, by field name.
    #[serde(flatten)]
    pub overrides: serde_json::Map<String, serde_json::Value>,
}

/// How two particles relate through their cells.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RelationName {
    /// Both same-cell and other-cell pairs.
    #[default]
    Any,
    /// Pairs inside one cell.
    SameCell,
    /// Pairs across cells, or with a particle in no cell.
    OtherCell,
}

/// One particle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParticleEntry {
    /// Kind name.
    pub kind: String,
    /// Position, in `length_unit`.
    pub position: Vec<f64>,
    /// Initial velocity, in `length_unit` per second (default zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Radius, in `length_unit` (default: the kind's radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// The cell the particle belongs to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<u64>,
}

/// A generator of particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Builder {
    /// A rectangular lattice of one kind.
    Lattice(LatticeBuilder),
    /// Particles at random positions in a box, kept apart by a minimum distance.
    RandomBox(RandomBoxBuilder),
    /// Particles at random positions in a disc (2D) or ball (3D), or in the
    /// annulus or shell between two radii.
    RandomBall(RandomBallBuilder),
    /// Equally spaced particles on a circle (2D) or sphere (3D): a membrane.
    Ring(RingBuilder),
    /// A whole cell as the paper initialises one: membrane and nuclear
    /// membrane rings (shells in 3D), cytoplasm and nucleoplasm seeded at random
    /// with a fraction of their target counts (1/sqrt 2) and varied radii, to be
    /// grown by the `growth_division` rule.
    Cell(CellBuilder),
}

/// A cell of the paper's anatomy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CellBuilder {
    /// The cell's id.
    pub id: u64,
    /// Centre, in `length_unit`.
    pub centre: Vec<f64>,
    /// Radius of the membrane, in `length_unit`.
    pub radius: f64,
    /// Radius of the nuclear membrane, in `length_unit` (none: no nucleus).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nucleus_radius: Option<f64>,
    /// Spacing of membrane particles, in `length_unit` (default: the membrane
    /// particle diameter).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub membrane_spacing: Option<f64>,
    /// Target number of cytoplasm particles.
    pub cytoplasm: u32,
    /// Target number of nucleoplasm particles.
    #[serde(default)]
    pub nucleoplasm: u32,
    /// Fraction of the targets seeded (the paper's 1/sqrt 2).
    #[serde(default = "inverse_sqrt2")]
    pub seed_fraction: f64,
    /// Relative spread of the seeded radii: uniform in R (1 +- this) (the
    /// paper's 30%).
    #[serde(default = "thirty_percent")]
    pub radius_variance: f64,
    /// The kinds of the four parts (default the paper's M, C, NM, N).
    #[serde(default)]
    pub kinds: CellKinds,
}

fn inverse_sqrt2() -> f64 {
    std::f64::consts::FRAC_1_SQRT_2
}

fn thirty_percent() -> f64 {
    0.3
}

/// The kinds of a cell's four parts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CellKinds {
    /// Membrane.
    #[serde(default = "kind_m")]
    pub membrane: String,
    /// Cytoplasm.
    #[serde(default = "kind_c")]
    pub cytoplasm: String,
    /// Nuclear membrane.
    #[serde(default = "kind_nm")]
    pub nuclear_membrane: String,
    /// Nucleoplasm.
    #[serde(default = "kind_n")]
    pub nucleoplasm: String,
}

fn kind_m() -> String {
    "M".into()
}
fn kind_c() -> String {
    "C".into()
}
fn kind_nm() -> String {
    "NM".into()
}
fn kind_n() -> String {
    "N".into()
}

impl Default for CellKinds {
    fn default() -> Self {
        Self { membrane: kind_m(), cytoplasm: kind_c(), nuclear_membrane: kind_nm(), nucleoplasm: kind_n() }
    }
}

/// Random positions in a disc, ball, annulus or spherical shell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RandomBallBuilder {
    /// Kind name.
    pub kind: String,
    /// Centre, in `length_unit`.
    pub centre: Vec<f64>,
    /// Outer radius of the region, in `length_unit`.
    pub radius: f64,
    /// Inner radius of the region (0 for a full disc or ball), in `length_unit`.
    #[serde(default)]
    pub inner_radius: f64,
    /// Number of particles.
    pub count: u32,
    /// Smallest allowed distance between centres, in `length_unit` (default:
    /// 1.6 particle radii).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_distance: Option<f64>,
    /// Particle radius, in `length_unit` (default: the kind's radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particle_radius: Option<f64>,
    /// The cell the particles belong to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<u64>,
}

/// Equally spaced particles on a circle or sphere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RingBuilder {
    /// Kind name.
    pub kind: String,
    /// Centre, in `length_unit`.
    pub centre: Vec<f64>,
    /// Radius of the circle or sphere, in `length_unit`.
    pub radius: f64,
    /// Distance between neighbouring particles, in `length_unit` (default: the
    /// particle diameter, so that neighbours touch).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
    /// Particle radius, in `length_unit` (default: the kind's radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particle_radius: Option<f64>,
    /// The cell the particles belong to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<u64>,
}

/// A rectangular lattice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LatticeBuilder {
    /// Kind name.
    pub kind: String,
    /// Position of the first particle, in `length_unit`.
    pub origin: Vec<f64>,
    /// Distance between lattice neighbours, in `length_unit`.
    pub spacing: f64,
    /// Particles along each axis.
    pub count: Vec<u32>,
    /// Random displacement of each particle along each axis, as a fraction of
    /// `spacing` (uniform in [-jitter/2, jitter/2]).
    #[serde(default)]
    pub jitter: f64,
    /// Radius, in `length_unit` (default: the kind's radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// The cell the particles belong to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<u64>,
}

/// Random positions in an axis-aligned box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RandomBoxBuilder {
    /// Kind name.
    pub kind: String,
    /// Lower corner, in `length_unit`.
    pub min: Vec<f64>,
    /// Upper corner, in `length_unit`.
    pub max: Vec<f64>,
    /// Number of particles.
    pub count: u32,
    /// Smallest allowed distance between centres, in `length_unit` (default:
    /// 1.6 radii, a 20% overlap at most).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_distance: Option<f64>,
    /// Radius, in `length_unit` (default: the kind's radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// The cell the particles belong to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<u64>,
}

/// A wall or plate: a plane whose normal points towards the particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WallEntry {
    /// Unique name, used in `walls.csv`, the protocol and the metrics.
    pub name: String,
    /// Kind of the wall (default `P`, the paper's plate).
    #[serde(default = "plate")]
    pub kind: String,
    /// Normal towards the particles (normalised on load).
    pub normal: Vec<f64>,
    /// A point of the plane at t = 0, in `length_unit`.
    pub point: Vec<f64>,
    /// Velocity before the protocol changes it, in `length_unit` per second.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Whether the wall counts as a neighbour in the relative drag of eq 11.
    /// Left out: yes, except for a basement membrane (kind `BM`) under the
    /// `paper2015` reading (`docs/units.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag: Option<bool>,
}

fn plate() -> String {
    "P".into()
}

fn yes() -> bool {
    true
}

/// Numerical settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// The integrator: `paper_verlet`, `velocity_verlet` or `overdamped`.
    #[serde(default)]
    pub integrator: IntegratorName,
    /// The time step policy.
    #[serde(default)]
    pub time_step: TimeStepEntry,
    /// Verlet-list skin, m (default: 0.3 x the smallest radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skin: Option<f64>,
    /// Largest displacement in one step, as a fraction of the particle's radius,
    /// before the run halts as unstable.
    #[serde(default = "default_step_fraction")]
    pub max_step_fraction: f64,
    /// Multiplies every kind's mass (the paper states none: it is a numerical
    /// parameter). Heavier particles take longer steps, at the price of
    /// inertia in a quasi-static load (docs/accuracy.md).
    #[serde(default = "unit_scale", skip_serializing_if = "is_unit_scale")]
    pub mass_scale: f64,
    /// Particles per volume, as a multiple of what the scene's builders state
    /// (docs/accuracy.md). Every length of the discretisation (kind radii,
    /// spacings, minimum distances) scales by `resolution^(-1/D)`, every
    /// bulk count by `resolution`, and every kind's mass by `1/resolution`,
    /// so bodies keep their size and mass; membranes follow their spacing.
    /// The pair parameters are kept. For scenes built whole: a scene with
    /// rules or explicit particles must state its own counts.
    #[serde(default = "unit_scale", skip_serializing_if = "is_unit_scale")]
    pub resolution: f64,
    /// The most steps a run may be expected to take (default 1e10): `check`
    /// and `run` refuse a longer run, most often a unit slip (a speed in m/s
    /// in a micrometre scene, a mass far too light), unless this is raised.
    #[serde(default = "default_max_steps", skip_serializing_if = "is_default_max_steps")]
    pub max_steps: u64,
    /// The most particles a run may hold (default and at most 5e7, and no
    /// more than half of what fits in the memory available): a rule that
    /// makes particles past it (a growth rate written in the wrong unit)
    /// ends the run as unstable, naming the count.
    #[serde(default = "default_max_particles", skip_serializing_if = "is_default_max_particles")]
    pub max_particles: u64,
}

fn default_max_particles() -> u64 {
    crate::MAX_PARTICLES
}

fn is_default_max_particles(n: &u64) -> bool {
    *n == crate::MAX_PARTICLES
}

/// The default of `numerics.max_steps`.
pub const DEFAULT_MAX_STEPS: u64 = 10_000_000_000;

fn default_max_steps() -> u64 {
    DEFAULT_MAX_STEPS
}

fn is_default_max_steps(n: &u64) -> bool {
    *n == DEFAULT_MAX_STEPS
}

fn unit_scale() -> f64 {
    1.0
}

fn is_unit_scale(x: &f64) -> bool {
    *x == 1.0
}

/// A named speed-accuracy setting (docs/accuracy.md). The scene's resolved
/// form replaces it by what it sets: `numerics.mass_scale` and
/// `numerics.time_step.safety`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum AccuracyPreset {
    /// Masses x 10, safety 0.9.
    Fast,
    /// The default masses, safety 0.9.
    Balanced,
    /// Masses x 0.1, safety 0.9.
    Reference,
}

impl AccuracyPreset {
    /// The mass scale it sets.
    pub fn mass_scale(self) -> f64 {
        match self {
            Self::Fast => 10.0,
            Self::Balanced => 1.0,
            Self::Reference => 0.1,
        }
    }

    /// The time-step safety factor it sets: the critical step bounds
    /// stability, and 0.9 of it costs no measured accuracy.
    pub fn safety(self) -> f64 {
        0.9
    }
}

fn default_step_fraction() -> f64 {
    0.25
}

impl Default for Numerics {
    fn default() -> Self {
        Self {
            integrator: IntegratorName::default(),
            time_step: TimeStepEntry::default(),
            skin: None,
            max_step_fraction: default_step_fraction(),
            mass_scale: 1.0,
            resolution: 1.0,
            max_steps: DEFAULT_MAX_STEPS,
            max_particles: crate::MAX_PARTICLES,
        }
    }
}

/// The integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorName {
    /// The paper's Verlet with velocities one step behind (eqs 10, 12).
    #[default]
    PaperVerlet,
    /// Velocity Verlet.
    VelocityVerlet,
    /// The paper's Verlet with the drag at the new velocity: only the
    /// stiffness bounds the step (docs/accuracy.md).
    ImplicitDrag,
    /// First-order overdamped dynamics (needs a medium drag on every mobile kind).
    Overdamped,
}

/// The time step: a safety factor times the critical step, or a fixed dt.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TimeStepEntry {
    /// dt = safety x critical step, in (0, 1]. Ignored when `dt` is given.
    #[serde(default = "default_safety")]
    pub safety: f64,
    /// A fixed time step, s; refused when above the critical step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Largest overlap assumed by the pair-type critical-step estimate, as a
    /// fraction of the smaller radius.
    #[serde(default = "default_overlap_cap")]
    pub overlap_cap: f64,
    /// Whether the critical step is re-checked at every neighbour-list rebuild.
    #[serde(default = "yes")]
    pub recheck: bool,
    /// An adaptive step: dt = safety x the critical step of the current
    /// contacts, each overlap deepened by the neighbour skin, chosen again at
    /// every neighbour-list rebuild (the overlap cap is then not used).
    /// Cannot be combined with `dt`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub adaptive: bool,
}

fn default_safety() -> f64 {
    0.5
}

fn default_overlap_cap() -> f64 {
    0.2
}

impl Default for TimeStepEntry {
    fn default() -> Self {
        Self { safety: default_safety(), dt: None, overlap_cap: default_overlap_cap(), recheck: true, adaptive: false }
    }
}

/// A rule the scene uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RuleEntry {
    /// The rule's registered name, e.g. `growth_division`.
    pub rule: String,
    /// The rule's parameters (see the rule's documentation).
    #[serde(default = "empty_object")]
    pub params: serde_json::Value,
    /// Run at steps that are multiples of this.
    #[serde(default = "one")]
    pub every: u64,
    /// The protocol phases in which the rule runs; empty for all.
    #[serde(default)]
    pub phases: Vec<String>,
    /// The kinds the rule acts on; empty for all the kinds its parameters name.
    #[serde(default)]
    pub kinds: Vec<String>,
}

fn empty_object() -> serde_json::Value {
    serde_json::Value::Object(Default::default())
}

fn one() -> u64 {
    1
}

/// One phase of the protocol.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Phase {
    /// Name of the phase, in the metrics and the summary.
    pub name: String,
    /// When the phase ends: the first condition reached.
    pub stop: Stop,
    /// Wall velocities from the start of the phase, by wall name, in
    /// `length_unit` per second. Walls not named keep their velocity.
    #[serde(default)]
    pub walls: BTreeMap<String, Vec<f64>>,
    /// A factor on every kind's mass during this phase, on top of
    /// `numerics.mass_scale` (default 1). Each particle keeps its momentum
    /// as the phase starts, and the time step is chosen again. For slow
    /// relaxations, such as spreading (`docs/accuracy.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_scale: Option<f64>,
    /// The time step's safety factor during this phase, in (0, 1] (default
    /// `numerics.time_step.safety`); the step is chosen again as the phase
    /// starts. For a convergence study of one phase in the step, with the
    /// phases before it unchanged. Needs an automatic step (no
    /// `numerics.time_step.dt`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<f64>,
    /// The time-integration scheme during this phase (default
    /// `numerics.integrator`); the step is chosen again for it as the phase
    /// starts. For the compression of a drag-dominated tissue under
    /// `implicit_drag` after a growth under the paper's Verlet
    /// (`docs/accuracy.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integrator: Option<IntegratorName>,
}

/// Stop conditions of a phase; at least one is required, the first reached ends it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Stop {
    /// Duration of the phase, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// Steps in the phase.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
    /// Compression strain reached by a moving wall.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compression: Option<Compression>,
}

/// Compression by a wall: strain = wall travel along its normal / reference length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Compression {
    /// The moving wall.
    pub wall: String,
    /// The wall it moves towards; the reference length is their gap at the
    /// start of the run. Give this or `reference_length`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opposite: Option<String>,
    /// Reference length, in `length_unit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_length: Option<f64>,
    /// Strain at which the phase ends, in (0, 1).
    pub strain: f64,
}

/// How often something is written: every so many steps or every so much time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Every {
    /// Every this many steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
    /// Every this much simulated time, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
}

impl Every {
    /// Every `n` steps.
    pub fn steps(n: u64) -> Self {
        Self { steps: Some(n), time: None }
    }
}

/// The run's outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Outputs {
    /// ParaView frames (`frames/NNNNNN.vtp`, `frames.pvd`); null for none. The
    /// first and last states are always written when frames are on.
    #[serde(default = "default_frames")]
    pub frames: Option<Every>,
    /// Rows of `metrics.csv` and `walls.csv`.
    #[serde(default = "default_metrics")]
    pub metrics: Every,
    /// PNG snapshots in `images/`; `final.png` is always written.
    #[serde(default)]
    pub images: Images,
    /// Checkpoints (also written at the end and on Ctrl-C); null for only those.
    #[serde(default = "default_checkpoints")]
    pub checkpoint: Option<Every>,
}

fn default_frames() -> Option<Every> {
    Some(Every::steps(1000))
}

fn default_metrics() -> Every {
    Every::steps(100)
}

fn default_checkpoints() -> Option<Every> {
    Some(Every::steps(10_000))
}

impl Default for Outputs {
    fn default() -> Self {
        Self {
            frames: default_frames(),
            metrics: default_metrics(),
            images: Images::default(),
            checkpoint: default_checkpoints(),
        }
    }
}

/// PNG snapshots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Images {
    /// How often a snapshot is written to `images/`; null for the final one only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every: Option<Every>,
    /// The colouring: `kind`, `contact_force`, `speed` or `cell`.
    #[serde(default)]
    pub colour_by: ColourBy,
    /// Width of the picture, pixels.
    #[serde(default = "default_width")]
    pub width_px: u32,
    /// Whether a snapshot `images/<phase>.png` is written as each protocol
    /// phase ends (e.g. at 10, 20 and 30% strain of a compression split into
    /// three phases).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub phase_ends: bool,
}

fn default_width() -> u32 {
    1000
}

impl Default for Images {
    fn default() -> Self {
        Self { every: None, colour_by: ColourBy::default(), width_px: default_width(), phase_ends: false }
    }
}

/// What colours a particle in a picture.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ColourBy {
    /// The kind's colour.
    #[default]
    Kind,
    /// The net contact force magnitude, on a sequential colour map (as Fig 3).
    ContactForce,
    /// The speed, on a sequential colour map.
    Speed,
    /// The cell id, one colour per cell.
    Cell,
}
