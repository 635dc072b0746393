//! Where a step's time goes: wall time per stage of the schedule.
//!
//! Timing costs a clock read between stages, so it is off unless asked for
//! ([`crate::SimBuilder::time_stages`]). Marker systems run between the chained
//! sets (the first before `Rules` and what prepares for it, the last after
//! `Observe`); each adds the time since the previous marker to the stage
//! between them. The `Rules` stage therefore holds cell sensing and the copy
//! into components that a rule's step needs, besides the rules themselves.

use std::time::{Duration, Instant};

use bevy_ecs::{resource::Resource, schedule::IntoScheduleConfigs, system::ResMut};

use crate::{TesseraSet, systems::SyncForRules};

/// Wall time spent in each stage so far, in [`TesseraSet::ALL`] order.
#[derive(Resource, Clone, Debug, Default)]
pub struct StageTimes {
    /// Accumulated time per stage.
    pub total: [Duration; TesseraSet::ALL.len()],
    last: Option<Instant>,
}

impl StageTimes {
    /// The stages with their accumulated time, in step order.
    pub fn stages(&self) -> impl Iterator<Item = (TesseraSet, Duration)> + '_ {
        TesseraSet::ALL.iter().copied().zip(self.total.iter().copied())
    }

    /// Clears the totals (for example after a warm-up).
    pub fn reset(&mut self) {
        self.total = Default::default();
        self.last = None;
    }
}

/// The marker after stage `index - 1` (0: the step's start).
fn mark<const INDEX: usize>(mut times: ResMut<StageTimes>) {
    let now = Instant::now();
    if INDEX > 0
        && let Some(last) = times.last
    {
        times.total[INDEX - 1] += now - last;
    }
    times.last = if INDEX == TesseraSet::ALL.len() { None } else { Some(now) };
}

/// Adds the markers to a step schedule.
pub(crate) fn add_markers(schedule: &mut bevy_ecs::schedule::Schedule) {
    use TesseraSet::*;
    schedule.add_systems((
        mark::<0>.before(SyncForRules),
        mark::<1>.after(Rules).before(Structure),
        mark::<2>.after(Structure).before(Pack),
        mark::<3>.after(Pack).before(Neighbours),
        mark::<4>.after(Neighbours).before(Forces),
        mark::<5>.after(Forces).before(Integrate),
        mark::<6>.after(Integrate).before(Writeback),
        mark::<7>.after(Writeback).before(Observe),
        mark::<8>.after(Observe),
    ));
}
