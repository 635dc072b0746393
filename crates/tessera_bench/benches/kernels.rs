//! The step's kernels one by one, on the peer workloads (W1 `hertz-short`,
//! W2 `long-attraction`) at several sizes: what each stage
//! costs per particle, and how that cost grows with N as the state outgrows
//! the caches.
//!
//! Each size runs the workload through the engine for [`SETTLE_STEPS`]
//! first, takes its packed buffers, re-sorts them as a rebuild does, and
//! times the functions the engine's systems call on that state:
//!
//! - `sort`: the re-sort of a rebuild (the cell grid, the spatial order and
//!   every buffer permuted by it);
//! - `list`: the Verlet list on the ordered grid;
//! - `forces`: the force pass of a step;
//! - `forces_and_bound`: the force pass after a rebuild, which also bounds
//!   the critical step;
//! - `integrate`: the velocity Verlet step from the pass's sums;
//! - `skin_check`: the rebuild criterion every step asks.
//!
//! Run: `cargo bench -p tessera_bench --bench kernels` (criterion's
//! throughput is in particles: its time per element is the cost per
//! particle). `KERNEL_SIZES="10000 100000"` chooses the sizes of W1 (W2
//! runs at those up to 1e5), and `KERNEL_THREADS=2` the threads (one by
//! default).

use criterion::{
    Bencher, BenchmarkGroup, Criterion, Throughput, criterion_group, criterion_main, measurement::WallTime,
};
use rayon::ThreadPool;
use std::{hint::black_box, time::Instant};
use tessera::{
    core::Vector,
    mechanics::{PairSums, kernel},
    prelude::Sim,
    sim::{Model, Packed, Settings, WallSet, scene_extent},
    spatial::SkinTracker,
};
use tessera_bench::workload::{self, Workload, WorkloadLaw};

/// Steps each size runs before it is timed.
const SETTLE_STEPS: u64 = 20;

/// The largest W2 size (its pass costs about 100 times W1's).
const W2_MAX: usize = 100_000;

/// The workloads, by their names in the kit (and in the bench's groups).
const WORKLOADS: [&str; 2] = ["hertz-short", "long-attraction"];

/// The W1 sizes: `KERNEL_SIZES` (even particle counts), or 1e4, 1e5 and 1e6.
fn sizes() -> Result<Vec<usize>, String> {
    let Ok(list) = std::env::var("KERNEL_SIZES") else {
        return Ok(vec![10_000, 100_000, 1_000_000]);
    };
    list.split_whitespace()
        .map(|n| match n.parse::<usize>() {
            Ok(n) if n >= 2 && n % 2 == 0 => Ok(n),
            _ => Err(format!("KERNEL_SIZES: `{n}` is not an even particle count of at least 2")),
        })
        .collect()
}

/// `workload` at `n` particles on one thread, run for [`SETTLE_STEPS`].
fn settled(workload: Workload, n: usize) -> Sim<2, WorkloadLaw> {
    let lattice = workload::lattice(n).expect("an even particle count has a lattice");
    let mut sim = workload::builder(workload, &lattice, 1).build().expect("the peer workloads build");
    sim.run_steps(SETTLE_STEPS).expect("the peer workloads are stable");
    sim
}

/// Times each kernel on `sim`'s state, one particle as the element.
fn kernels(group: &mut BenchmarkGroup<WallTime>, pool: &ThreadPool, sim: &mut Sim<2, WorkloadLaw>) {
    // the buffers as a rebuild leaves them: re-sorted, with the ordered grid
    let mut packed = std::mem::take(&mut *sim.world_mut().resource_mut::<Packed<2>>());
    let world = sim.world();
    let model = world.resource::<Model<WorkloadLaw>>();
    let settings = world.resource::<Settings>();
    let walls = world.resource::<WallSet<2>>();
    let n = packed.len();
    let cell_size = packed.list_cell_size(model, settings.skin);
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function("sort", |b| {
        timed_on(b, pool, || {
            black_box(packed.sort_spatially(cell_size));
        })
    });
    let (grid, _) = packed.sort_spatially(cell_size);
    let list = packed.list_on_grid(&grid, model, settings.skin);
    let fm = model.force_model(settings);
    let view = packed.view();
    let scene = scene_extent(model, settings, walls);
    let mut sums = PairSums::default();
    let mut scratch = kernel::BoundScratch::default();
    let (mut x, mut v) = (vec![Vector::<2>::zeros(); n], vec![Vector::<2>::zeros(); n]);
    let mut tracker = SkinTracker::new(settings.skin);
    tracker.record(&packed.position, &packed.radius);

    group.bench_function("list", |b| {
        timed_on(b, pool, || {
            black_box(packed.list_on_grid(&grid, model, settings.skin));
        })
    });
    group.bench_function("forces", |b| {
        timed_on(b, pool, || kernel::pair_forces(&fm, &view, &list, black_box(&mut sums)))
    });
    group.bench_function("forces_and_bound", |b| {
        timed_on(b, pool, || {
            let dynamics = settings.dynamics();
            black_box(kernel::pair_forces_and_bound(&fm, &view, &list, &mut sums, &mut scratch, dynamics, &scene, 0.0));
        })
    });
    group.bench_function("integrate", |b| {
        timed_on(b, pool, || packed.advance_into(model, settings, black_box(&mut x), &mut v).expect("a stable step"))
    });
    group.bench_function("skin_check", |b| {
        timed_on(b, pool, || {
            black_box(tracker.needs_rebuild(&packed.position, &packed.radius));
        })
    });
}

/// Times `kernel` inside `pool`, as the engine runs its stages: a sample's
/// iterations all run in one call into the pool, so no iteration pays for
/// entering it.
fn timed_on(b: &mut Bencher, pool: &ThreadPool, mut kernel: impl FnMut() + Send) {
    b.iter_custom(|iterations| {
        pool.install(|| {
            let start = Instant::now();
            for _ in 0..iterations {
                kernel();
            }
            start.elapsed()
        })
    });
}

/// The threads the kernels run on: `KERNEL_THREADS`, or one (as the
/// scaling table's rows).
fn threads() -> Result<usize, String> {
    let Ok(threads) = std::env::var("KERNEL_THREADS") else {
        return Ok(1);
    };
    match threads.parse::<usize>() {
        Ok(t) if t >= 1 => Ok(t),
        _ => Err(format!("KERNEL_THREADS: `{threads}` is not a thread count of at least 1")),
    }
}

fn peer_workloads(c: &mut Criterion) {
    let (sizes, threads) = match (sizes(), threads()) {
        (Ok(sizes), Ok(threads)) => (sizes, threads),
        (Err(message), _) | (_, Err(message)) => {
            eprintln!("error: {message}");
            std::process::exit(2)
        }
    };
    // the kernels parallelise with rayon, on a pool of their own
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool of `threads` threads");
    for n in sizes {
        for name in WORKLOADS {
            let workload = Workload::from_name(name).expect("a name of the kit");
            if workload == Workload::LongAttraction && n > W2_MAX {
                continue;
            }
            let mut sim = settled(workload, n);
            let mut group = c.benchmark_group(format!("{name}/{n}"));
            group.sample_size(20);
            kernels(&mut group, &pool, &mut sim);
            group.finish();
        }
    }
}

criterion_group!(benches, peer_workloads);
criterion_main!(benches);
