//! `tessera bench epithelium`: the bundled Fig 10a layer
//! (`examples/epithelium_fig10a.json`, 20 cells on a basement membrane,
//! 15,180 particles as built) in its compression phase, timed through the
//! same path as `tessera run`: the tissue's cost beside the kit's workloads.

use std::time::Instant;

use tessera_core::Real;
use tessera_mechanics::PaperLaw;

use super::{BenchOptions, BenchReport, state_digest};
use crate::{CliError, Tessera};

/// The scene, carried by the program so that the bench needs no checkout.
const SCENE: &str = include_str!("../../../../examples/epithelium_fig10a.json");

/// The workload's name.
pub const NAME: &str = "epithelium";

/// Builds the layer as the scene does, sets its compression phase going (the
/// left wall at 0.25 um/s, masses x100) and times `options.steps` steps.
/// The cells are as built, not grown for 0.2 s and settled for 0.3 s as a
/// run grows them first: the same particles and neighbours a step later.
pub fn bench(options: &BenchOptions) -> Result<BenchReport, CliError> {
    let scene = tessera_scene::resolve(tessera_scene::load_scene(SCENE, &[])?, None);
    let command = Tessera::new();
    let mut prepared = tessera_scene::prepare_with::<2, PaperLaw>(&scene, command.extensions())?;
    prepared.builder = prepared.builder.threads(options.threads).time_stages(true);
    let (mut sim, plan) = prepared.build()?;
    let phase = plan
        .phases
        .iter()
        .find(|p| p.stop.compression.is_some())
        .ok_or_else(|| CliError::Other("the bundled layer has no compression phase".into()))?;
    for (w, v) in &phase.wall_velocities {
        sim.set_wall_velocity(*w, *v);
    }
    sim.set_mass_scale(phase.mass_scale).map_err(|e| CliError::Other(format!("mass_scale: {e}")))?;
    sim.set_phase(&phase.name);
    let n = sim.particle_count();
    let listed_start = sim.neighbour_entries() as Real / n as Real;
    let rebuilds = sim.neighbour_rebuilds();
    if let Some(mut times) = sim.stage_times_mut() {
        times.reset();
    }
    let (started_at, clock) = (sim.clock().time, Instant::now());
    sim.in_pool(|sim| sim.run_steps(options.steps)).map_err(|e| CliError::Unstable(e.to_string()))?;
    let loop_time = clock.elapsed().as_secs_f64();
    let stages = sim
        .stage_times()
        .map(|t| t.stages().map(|(set, d)| (format!("{set:?}").to_lowercase(), d.as_secs_f64())).collect())
        .unwrap_or_default();
    let listed_end = sim.neighbour_entries() as Real / n as Real;
    Ok(BenchReport {
        loop_time,
        neighbours: (listed_start, listed_end),
        listed: listed_end,
        rebuilds: sim.neighbour_rebuilds() - rebuilds,
        n,
        steps: options.steps,
        stages,
        digest: state_digest(&mut sim),
        simulated: Some(sim.clock().time - started_at),
    })
}
