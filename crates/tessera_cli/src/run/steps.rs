//! How many steps a run's phases take, at the step each phase runs at: for
//! `tessera check`'s estimate and the progress bar.

use tessera_core::{Real, Vector};
use tessera_mechanics::PairLaw;
use tessera_scene::{Plan, Scene};
use tessera_sim::Sim;

use crate::error::CliError;

/// Each phase's time step: the step chosen at set-up, or the one chosen
/// for the phase's integrator (`protocol[i].integrator`), mass scale
/// (`protocol[i].mass_scale`) and safety factor (`protocol[i].safety`; the
/// step is that factor times the critical step).
pub fn phase_time_steps<const D: usize, L: PairLaw>(
    sim: &mut Sim<D, L>,
    plan: &Plan<D>,
) -> Result<Vec<Real>, CliError> {
    let (here, safety_here, integrator_here) = (sim.mass_scale(), sim.time_step_safety(), sim.integrator());
    plan.phases
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let at_masses = if p.mass_scale == here && p.integrator == integrator_here {
                sim.dt()
            } else {
                let field = if p.integrator == integrator_here { "mass_scale" } else { "integrator" };
                sim.time_step_at(p.integrator, p.mass_scale)
                    .map_err(|e| CliError::BadInput(format!("protocol[{i}].{field}: {e}")))?
            };
            Ok(match (p.safety, safety_here) {
                (Some(phase), Some(now)) if phase != now => at_masses / now * phase,
                _ => at_masses,
            })
        })
        .collect()
}

/// Expected steps of each phase at its time step (`dts`, one per phase). A
/// compression stop counts the wall's travel since t = 0, so a phase that
/// continues a compression begun in an earlier one takes only the remaining
/// travel.
pub fn expected_steps<const D: usize>(plan: &Plan<D>, walls: &[tessera_mechanics::Wall<D>], dts: &[Real]) -> Vec<u64> {
    let mut velocity: Vec<Vector<D>> = walls.iter().map(|w| w.velocity).collect();
    let mut travel: Vec<Real> = vec![0.0; walls.len()];
    plan.phases
        .iter()
        .zip(dts)
        .map(|(p, &dt)| {
            for (w, v) in &p.wall_velocities {
                velocity[*w] = *v;
            }
            let mut n = u64::MAX;
            if let Some(s) = p.stop.steps {
                n = n.min(s);
            }
            if let Some(t) = p.stop.time {
                n = n.min(steps_for(t / dt));
            }
            if let Some(c) = &p.stop.compression {
                let speed = velocity[c.wall].dot(&walls[c.wall].normal);
                if speed > 0.0 {
                    let remaining = (c.strain * c.reference_length - travel[c.wall]).max(0.0);
                    n = n.min(steps_for(remaining / speed / dt));
                }
            }
            if n != u64::MAX {
                for (t, (v, w)) in travel.iter_mut().zip(velocity.iter().zip(walls)) {
                    *t += v.dot(&w.normal) * n as Real * dt;
                }
            }
            n
        })
        .collect()
}

/// Steps to cover `x` steps' worth, rounded up; a count past `u64` is
/// `u64::MAX - 1` (`u64::MAX` means no stop applies).
fn steps_for(x: Real) -> u64 {
    if x >= (u64::MAX - 1) as Real { u64::MAX - 1 } else { x.ceil() as u64 }
}

/// The walls as the scene starts them (for the expected step count).
pub(super) fn scene_walls<const D: usize, L: PairLaw>(
    sim: &Sim<D, L>,
    scene: &Scene,
) -> Vec<tessera_mechanics::Wall<D>> {
    let mut walls = sim.walls().to_vec();
    for (w, entry) in walls.iter_mut().zip(&scene.walls) {
        w.velocity = entry.velocity.as_deref().map_or(Vector::zeros(), |v| Vector::<D>::from_fn(|i, _| v[i]));
    }
    walls
}

/// The steps the whole run is expected to take (`steps`, one per phase),
/// refusing a run that never ends or is expected to take more than
/// `max_steps` (`numerics.max_steps`).
pub fn total_steps<const D: usize>(plan: &Plan<D>, steps: &[u64], max_steps: u64) -> Result<u64, CliError> {
    if let Some((i, p)) = plan.phases.iter().enumerate().zip(steps).find(|(_, n)| **n == u64::MAX).map(|(p, _)| p) {
        return Err(CliError::BadInput(format!(
            "protocol[{i}].stop: phase `{}` never stops (its compression wall does not move towards the \
             opposite wall, and it has no step or time limit)",
            p.name
        )));
    }
    let total = steps.iter().fold(0u64, |a, &b| a.saturating_add(b));
    if total > max_steps {
        let shown = if total > 1_000_000_000_000 { format!("{:.2e}", total as Real) } else { total.to_string() };
        return Err(CliError::BadInput(format!(
            "expected steps: about {shown}, more than numerics.max_steps = {max_steps}: check the units of the \
             speeds, masses and times (a speed in m/s in a micrometre scene, a mass far too light); to run it \
             anyway, raise the limit (--set numerics.max_steps=N)"
        )));
    }
    Ok(total)
}
