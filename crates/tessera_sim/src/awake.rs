//! Keeps the thread pool's other threads awake while a run steps.
//!
//! A step of a small scene is a few short parallel regions (the skin check,
//! the colours of the force pass, the integration) with short serial gaps
//! between them. A rayon thread that finds no work spins for some tens of
//! microseconds and then sleeps; waking it takes longer than such a region
//! lasts, so the thread that drives the step ends up doing most regions
//! alone. While [`awake`] runs its closure, every other thread of the pool
//! runs a keeper that takes pending work as soon as it appears and otherwise
//! yields the processor to the operating system, so it never sleeps. The
//! cost: those threads stay busy through the serial parts of the step. The
//! results do not depend on which thread runs what (the passes fix the order
//! of every sum), so they are the same bits with or without keepers.

use std::sync::atomic::{AtomicBool, Ordering};

thread_local! {
    /// Whether this thread drives an [`awake`] run already.
    static DRIVING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` on the current thread with a keeper on each other thread of the
/// current rayon pool (none on a pool of one thread, nor inside a run that
/// keeps them already). Call it from inside the pool (`ThreadPool::install`).
pub(crate) fn awake<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    let others = rayon::current_num_threads().saturating_sub(1);
    if others == 0 || DRIVING.get() {
        return f();
    }
    let stop = AtomicBool::new(false);
    let driver = rayon::current_thread_index();
    rayon::scope(|scope| {
        for _ in 0..others {
            // a keeper that the driver itself picks up (while it waits on a
            // region) returns at once: the driver has steps to take
            scope.spawn(|_| {
                if rayon::current_thread_index() != driver {
                    keep(&stop);
                }
            });
        }
        // the keepers stop however `f` ends, a panic included
        let _stop = StopOnDrop(&stop);
        DRIVING.set(true);
        let _driving = DrivingOnDrop;
        f()
    })
}

/// Clears [`DRIVING`] when dropped.
struct DrivingOnDrop;

impl Drop for DrivingOnDrop {
    fn drop(&mut self) {
        DRIVING.set(false);
    }
}

/// Takes pending work until `stop` is set, yielding to the operating system
/// whenever there is none.
fn keep(stop: &AtomicBool) {
    while !stop.load(Ordering::Acquire) {
        if rayon::yield_now() != Some(rayon::Yield::Executed) {
            std::thread::yield_now();
        }
    }
}

/// Sets the flag when dropped.
struct StopOnDrop<'a>(&'a AtomicBool);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn the_closure_runs_and_its_regions_use_the_pool() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let sum: u64 = pool.install(|| awake(|| (0..100_000u64).into_par_iter().sum()));
        assert_eq!(sum, 99_999 * 100_000 / 2);
        // and again, once the keepers of the first call have stopped, with a
        // run inside the run (which keeps no second set of keepers)
        let again: u64 = pool.install(|| awake(|| awake(|| (0..10u64).into_par_iter().sum())));
        assert_eq!(again, 45);
    }

    #[test]
    fn a_panic_in_the_closure_stops_the_keepers_and_reaches_the_caller() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pool.install(|| awake(|| -> u32 { panic!("inside the run") }))
        }));
        assert!(result.is_err());
        // the pool still serves work: no keeper was left spinning on it
        assert_eq!(pool.install(|| (0..4u32).into_par_iter().sum::<u32>()), 6);
    }
}
