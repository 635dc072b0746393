//! A custom particle kind and a custom rule, written as a user would: collagen
//! fibre particles that stiffen when loaded.
//!
//! - Two new kinds: `COL` (collagen at rest, E = 1 MPa) and `COL_taut`
//!   (loaded collagen, E = 3 MPa), interacting with each other and with the
//!   plates, without attraction (a packing of fibre segments). They move
//!   overdamped in a medium of drag 1e-4 N s/m, so that at the example's
//!   plate speed the block's response is elastic, not drag-limited.
//! - Agent state as a component: every collagen particle carries [`Load`], the
//!   number of consecutive runs of the rule at which its contact force exceeded
//!   the threshold.
//! - The rule, `stiffen`: a `COL` particle loaded for `PERSIST` consecutive
//!   runs asks to become `COL_taut` (a kind change: its parameters change).
//!
//! A block of collagen confined by a floor and side walls is compressed by the
//! top plate, once
//! with the rule and once without; the example prints the plate force at
//! equal compressions and how many particles stiffened.
//!
//! Run: `cargo run --release --example collagen`

use tessera::ecs::{
    component::Component,
    system::{Query, Res, ResMut},
};
use tessera::mechanics::InteractionSpec;
use tessera::prelude::*;
use tessera::sim::{Edits, RuleWhen};

/// Contact force above which a fibre particle counts as loaded, N.
const THRESHOLD: f64 = 2e-9;
/// Consecutive loaded runs before it stiffens.
const PERSIST: u32 = 5;
/// The rule runs every this many steps.
const EVERY: u64 = 10;

/// A fibre particle's load history: its agent state.
#[derive(Component, Clone, Copy, Debug, Default)]
struct Load {
    /// Consecutive runs with a contact force above the threshold.
    loaded_runs: u32,
}

/// The two collagen kinds, resolved once.
#[derive(tessera::ecs::resource::Resource, Clone, Copy)]
struct Collagen {
    relaxed: KindId,
    taut: KindId,
}

/// The rule: count loaded runs; stiffen after `PERSIST` of them.
fn stiffen(
    collagen: Res<Collagen>,
    mut edits: ResMut<Edits<2>>,
    mut fibres: Query<(&Particle, &Kind, &ContactForce, &mut Load)>,
) {
    for (p, kind, force, mut load) in &mut fibres {
        if kind.0 != collagen.relaxed {
            continue;
        }
        load.loaded_runs = if force.0 > THRESHOLD { load.loaded_runs + 1 } else { 0 };
        if load.loaded_runs >= PERSIST {
            edits.set_kind(p.0, collagen.taut);
        }
    }
}

/// The paper's kinds plus the two collagen kinds.
fn kinds() -> Result<(KindRegistry, Collagen), ParameterError> {
    let mut kinds = KindRegistry::paper();
    let base = kinds.get(kinds.id("C").expect("the paper's kinds have C")).clone();
    let relaxed = kinds.register(KindParams {
        name: "COL".into(),
        radius: 0.25 * MICROMETRE,
        youngs_modulus: 1.0e6,
        drag: 0.0,
        medium_drag: 1.0e-4,
        attraction_force: 0.0,
        attraction_stiffness: 0.0,
        influence_radius: 0.05 * MICROMETRE,
        colour: [230, 230, 200],
        ..base.clone()
    })?;
    let taut = kinds.register(KindParams {
        name: "COL_taut".into(),
        youngs_modulus: 3.0e6,
        drag: 0.0,
        medium_drag: 1.0e-4,
        attraction_force: 0.0,
        attraction_stiffness: 0.0,
        influence_radius: 0.05 * MICROMETRE,
        colour: [200, 90, 40],
        ..base
    })?;
    Ok((kinds, Collagen { relaxed, taut }))
}

/// What one compression measured.
struct Compression {
    /// (compression, top-plate force in N) samples.
    samples: Vec<(f64, f64)>,
    /// Particles of kind `COL_taut` at the end.
    taut: usize,
}

/// Compresses the block, with or without the rule.
fn compress(with_rule: bool) -> Result<Compression, Box<dyn std::error::Error>> {
    let (kinds, collagen) = kinds()?;
    let plate = kinds.id("P").ok_or("no kind P")?;
    let mut interactions =
        InteractionSpec::paper().with_pair("COL", "COL").with_pair("COL", "COL_taut").with_pair("COL_taut", "COL_taut");
    interactions = interactions.with_pair("COL", "P").with_pair("COL_taut", "P");
    let mut builder = SimBuilder::<2>::new()
        .kinds(kinds)
        .interactions(interactions)
        .integrator(Integrator::Overdamped)
        .track_contact_force(true);
    // a 16 x 8 block of touching fibre particles, 0.5 um apart
    let spacing = 0.5 * MICROMETRE;
    for i in 0..16 {
        for j in 0..8 {
            let x = Vector::<2>::new(spacing * i as f64, spacing * (j as f64 + 0.5));
            builder.add_particle(ParticleSpec::new(collagen.relaxed, x));
        }
    }
    let height = 8.0 * spacing;
    let speed = 2e-7; // m/s: slow against the block's elastic relaxation
    // the plates push, and do not drag the fibres along (drag off: eq 11 would
    // count every particle within the attraction range as the plate's neighbour)
    let floor = Wall { drag: false, ..Wall::fixed("floor", plate, Vector::<2>::new(0.0, 1.0), Vector::<2>::zeros()) };
    let top = Wall::fixed("top", plate, Vector::<2>::new(0.0, -1.0), Vector::<2>::new(0.0, height))
        .moving(Vector::<2>::new(0.0, -speed));
    builder.add_wall(floor);
    builder.add_wall(Wall { drag: false, ..top });
    // side walls confine the block: it is compressed, not squeezed out sideways
    let width = 16.0 * spacing;
    let left = Wall::fixed("left", plate, Vector::<2>::new(1.0, 0.0), Vector::<2>::new(-0.5 * spacing, 0.0));
    let right = Wall::fixed("right", plate, Vector::<2>::new(-1.0, 0.0), Vector::<2>::new(width - 0.5 * spacing, 0.0));
    builder.add_wall(Wall { drag: false, ..left });
    builder.add_wall(Wall { drag: false, ..right });
    if with_rule {
        // fibres may stiffen: choose the time step for COL_taut too
        builder.expect_particles(collagen.taut, None);
        builder.insert_resource(collagen);
        builder.add_rule(
            "stiffen",
            serde_json::json!({ "threshold_N": THRESHOLD, "persist": PERSIST }),
            RuleWhen::every(EVERY),
            stiffen,
        );
    }
    let mut sim = builder.build()?;
    // every fibre particle starts unloaded: agent state is an ordinary component
    let world = sim.world_mut();
    let entities: Vec<_> =
        world.query::<(tessera::ecs::entity::Entity, &Particle)>().iter(world).map(|(e, _)| e).collect();
    for e in entities {
        world.entity_mut(e).insert(Load::default());
    }
    let mut samples = Vec::new();
    for target in [0.02, 0.04, 0.06, 0.08, 0.10] {
        let steps = ((target * height / speed - sim.clock().time) / sim.dt()).ceil().max(0.0) as u64;
        sim.run_steps(steps)?;
        samples.push((target, sim.wall_reactions()[1].contact[1].abs()));
    }
    let taut = sim.particles().iter().filter(|p| p.kind == collagen.taut).count();
    Ok(Compression { samples, taut })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let plain = compress(false)?.samples;
    let Compression { samples: stiffening, taut } = compress(true)?;
    println!("compression | top-plate force without the rule (N) | with the rule (N) | ratio");
    for ((c, f0), (_, f1)) in plain.iter().zip(&stiffening) {
        println!("{:>10.0}% | {f0:>36.3e} | {f1:>16.3e} | {:.2}", c * 100.0, f1 / f0);
    }
    println!("(a fully stiffened block at the same compression: ratio 3, the ratio of the Young's moduli)");
    println!("{taut} of 128 fibre particles stiffened (kind COL_taut)");
    // At equal overlaps Hertz forces scale with E*, so once every particle has
    // stiffened the ratio is 3; the medium drag at the plate speed (2e-11 N per
    // particle) is below 1e-3 of the contact forces. 5% allows for the
    // overlaps that differ between the two runs after the switch.
    let (_, f0) = plain[plain.len() - 1];
    let (_, f1) = stiffening[stiffening.len() - 1];
    if taut != 128 || (f1 / f0 - 3.0).abs() > 0.15 {
        return Err(
            format!("expected all 128 stiffened and a force ratio of 3 +- 5%, got {taut} and {:.3}", f1 / f0).into()
        );
    }
    Ok(())
}
