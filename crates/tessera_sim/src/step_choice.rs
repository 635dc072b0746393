//! Choosing the time step from the critical-step estimates: once at set-up,
//! and again whenever the masses change during a run
//! ([`crate::Sim::set_mass_scale`]).

use bevy_ecs::world::World;
use tessera_core::Real;
use tessera_mechanics::{
    CriticalStep, PairLaw,
    timestep::{SceneExtent, pair_type_critical_step},
};

use crate::{
    BuildError, Sim, TimeStep,
    resources::{Clock, Model, Neighbourhood, Packed, Settings, WallSet},
    systems,
};

/// The critical step of a scene and the step taken from it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct StepChoice {
    /// The critical step, and what sets it.
    pub critical: CriticalStep,
    /// The step the policy takes, s.
    pub dt: Real,
}

/// The critical step of the scene as it stands, and the step its policy
/// (`Settings::time_step`) takes from it. An automatic or fixed step is held
/// to the smaller of two estimates: the pair-type estimate at the overlap cap
/// over every kind present (`Model::present_radius`), and the configuration
/// estimate over the current neighbour list. An adaptive step takes the
/// configuration estimate alone. The neighbour list must be current.
pub(crate) fn choose_step<L: PairLaw, const D: usize>(world: &World) -> Result<StepChoice, BuildError> {
    let (model, settings) = (world.resource::<Model<L>>(), world.resource::<Settings>());
    let walls = world.resource::<WallSet<D>>();
    let scene = SceneExtent {
        max_radius: &model.present_radius,
        inertia: &model.inertia,
        walls: &walls.walls,
        overlap_cap: settings.overlap_cap,
        overlap_margin: 0.0,
    };
    let configuration = systems::configuration_step(
        world.resource::<Packed<D>>(),
        &world.resource::<Neighbourhood<D>>().list,
        model,
        settings,
        walls,
        world.resource::<Clock>().time,
    );
    let critical = match settings.time_step {
        TimeStep::Adaptive { .. } => configuration,
        _ => pair_type_critical_step(&model.law, &model.table, settings.dynamics(), &scene).min(configuration),
    };
    let dt = match settings.time_step {
        TimeStep::Auto { safety } | TimeStep::Adaptive { safety } => {
            if !critical.dt.is_finite() {
                return Err(BuildError::Unconstrained);
            }
            safety * critical.dt
        }
        TimeStep::Fixed { dt } => {
            if dt > critical.dt && !settings.allow_above_critical {
                let source_text = Sim::<D, L>::describe_source(world, &critical);
                return Err(BuildError::AboveCritical { dt, critical: critical.dt, source_text });
            }
            dt
        }
    };
    Ok(StepChoice { critical, dt })
}
