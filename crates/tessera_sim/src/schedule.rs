//! The public system sets of one time step, in order.

use bevy_ecs::schedule::{IntoScheduleConfigs, LogLevel, Schedule, ScheduleBuildSettings, SystemSet};

/// The stages of one step. Users order their own systems against these sets only.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TesseraSet {
    /// Agents sense (read-only neighbourhood) and decide; structural edits are requests.
    Rules,
    /// Requests (spawn, despawn, change kind) are applied in id order.
    Structure,
    /// Components are copied into the packed buffers.
    Pack,
    /// The neighbour list is rebuilt when a particle may have moved past the skin.
    Neighbours,
    /// Pair laws, walls and drag: each particle gathers its own force.
    Forces,
    /// The state advances; the guard checks it.
    Integrate,
    /// Buffers are copied back into components.
    Writeback,
    /// Metrics and writers.
    Observe,
}

impl TesseraSet {
    /// Every set, in step order.
    pub const ALL: [Self; 8] = [
        Self::Rules,
        Self::Structure,
        Self::Pack,
        Self::Neighbours,
        Self::Forces,
        Self::Integrate,
        Self::Writeback,
        Self::Observe,
    ];
}

/// A schedule with the sets chained and ambiguous system orderings an error.
pub(crate) fn step_schedule() -> Schedule {
    let mut schedule = Schedule::default();
    schedule.set_build_settings(ScheduleBuildSettings { ambiguity_detection: LogLevel::Error, ..Default::default() });
    use TesseraSet::*;
    schedule.configure_sets((Rules, Structure, Pack, Neighbours, Forces, Integrate, Writeback, Observe).chain());
    schedule
}
