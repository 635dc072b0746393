//! `tessera bench`: a peer workload through the same engine path as `tessera
//! run` (the ECS world, the step schedule, pack, neighbours, forces,
//! integration and writeback), timed, with the benchmark kit's last line:
//! `particle_steps_per_s=<x> pair_evals_per_s=<y>`. The kit's workloads
//! live here; the bundled tissue (`epithelium`) in [`tissue`].

mod tissue;

use std::time::Instant;

use tessera_bench::workload::{self, Workload};
use tessera_core::{Boundary, Particle, Position, Radius, Real, Vector, Velocity};
use tessera_mechanics::PairLaw;
use tessera_sim::Sim;
use tessera_spatial::VerletList;

use crate::CliError;

/// What to run.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// The kit's workload name (`hertz-short`, `hertz-short-table`,
    /// `long-attraction`), or `epithelium` (the bundled Fig 10a layer).
    pub workload: String,
    /// Particles (even; the epithelium has its own).
    pub n: usize,
    /// Timed steps.
    pub steps: u64,
    /// Worker threads (0: one per core).
    pub threads: usize,
}

/// What a bench run measured.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// Wall time of the timed steps, s (building the simulation, its first
    /// neighbour list and the pair counts are not timed).
    pub loop_time: Real,
    /// Directed pairs within the cutoff per particle, at the start and the end.
    pub neighbours: (Real, Real),
    /// Neighbour-list entries (full list, with skin) per particle at the end.
    pub listed: Real,
    /// Neighbour-list rebuilds in the timed steps.
    pub rebuilds: u64,
    /// Particles.
    pub n: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall time per stage of the step over the timed steps, s, in step order.
    pub stages: Vec<(String, Real)>,
    /// A digest of the bits of every final position and velocity, with each
    /// particle's id (the wrapping sum of each particle's FNV-1a): two
    /// builds, thread counts or versions that give the same digest gave the
    /// same numbers.
    pub digest: u64,
    /// Simulated seconds over the timed steps, for a tissue (whose step is
    /// its own); `None` for the kit's workloads.
    pub simulated: Option<Real>,
}

impl BenchReport {
    /// Particle-steps per second.
    pub fn particle_steps_per_s(&self) -> Real {
        self.n as Real * self.steps as Real / self.loop_time
    }

    /// Directed in-cutoff pair evaluations per second (mean of start and end).
    pub fn pair_evals_per_s(&self) -> Real {
        0.5 * (self.neighbours.0 + self.neighbours.1) * self.n as Real * self.steps as Real / self.loop_time
    }

    /// The lines the command prints; the last is the kit's format. For a
    /// tissue the second line adds `sim_seconds_per_s` (simulated seconds
    /// per wall second), and the neighbours are the listed entries.
    pub fn lines(&self) -> [String; 3] {
        let total: Real = self.stages.iter().map(|(_, t)| t).sum();
        let shares: Vec<String> = self
            .stages
            .iter()
            .filter(|(_, t)| *t > 0.0)
            .map(|(name, t)| format!("{name}={:.1}%", 100.0 * t / total.max(Real::MIN_POSITIVE)))
            .collect();
        [
            format!("stage_share {}", shares.join(" ")),
            format!(
                "loop_time_s={:.6} neighbours_per_particle_start={:.2} neighbours_per_particle_end={:.2} \
                 listed_per_particle={:.2} list_builds={} state_digest={:016x}",
                self.loop_time, self.neighbours.0, self.neighbours.1, self.listed, self.rebuilds, self.digest
            ) + &self.simulated.map_or(String::new(), |t| format!(" sim_seconds_per_s={:.6e}", t / self.loop_time)),
            format!(
                "particle_steps_per_s={:.6e} pair_evals_per_s={:.6e}",
                self.particle_steps_per_s(),
                self.pair_evals_per_s()
            ),
        ]
    }
}

/// Runs the workload.
pub fn bench(options: &BenchOptions) -> Result<BenchReport, CliError> {
    if options.workload == tissue::NAME {
        return tissue::bench(options);
    }
    let w = Workload::from_name(&options.workload).ok_or_else(|| {
        CliError::BadInput(format!(
            "WORKLOAD: {:?} names no workload (known: {}, {})",
            options.workload,
            Workload::NAMES.join(", "),
            tissue::NAME
        ))
    })?;
    if options.n < 2 || !options.n.is_multiple_of(2) {
        return Err(CliError::BadInput(format!("--n: must be even and at least 2, got {}", options.n)));
    }
    crate::memory::fits(options.n, crate::memory::available(), "--n")?;
    let lattice = workload::lattice(options.n)
        .ok_or_else(|| CliError::BadInput(format!("--n: no lattice of {} particles", options.n)))?;
    let boundary = Boundary::Periodic {
        origin: Vector::<2>::zeros(),
        lengths: Vector::<2>::new(lattice.lengths[0], lattice.lengths[1]),
    };
    let mut sim = workload::builder(w, &lattice, options.threads)
        .time_stages(true)
        .build()
        .map_err(|e| CliError::BadInput(format!("the workload does not build: {e}")))?;
    // the simulation holds its own copy now: the peak memory is the run's
    drop(lattice);
    let start = in_cutoff(&mut sim, w, &boundary);
    let rebuilds = sim.neighbour_rebuilds();
    if let Some(mut times) = sim.stage_times_mut() {
        times.reset();
    }
    let clock = Instant::now();
    sim.run_steps(options.steps).map_err(|e| CliError::Unstable(e.to_string()))?;
    let loop_time = clock.elapsed().as_secs_f64();
    let rebuilds = sim.neighbour_rebuilds() - rebuilds;
    let stages = sim
        .stage_times()
        .map(|t| t.stages().map(|(set, d)| (format!("{set:?}").to_lowercase(), d.as_secs_f64())).collect())
        .unwrap_or_default();
    let end = in_cutoff(&mut sim, w, &boundary);
    let digest = state_digest(&mut sim);
    let n = options.n as Real;
    Ok(BenchReport {
        loop_time,
        neighbours: (start as Real / n, end as Real / n),
        listed: sim.neighbour_entries() as Real / n,
        rebuilds,
        n: options.n,
        steps: options.steps,
        stages,
        digest,
        simulated: None,
    })
}

/// [`BenchReport::digest`] of the simulation's state: the wrapping sum over
/// the particles of each one's FNV-1a, so that it needs neither their order
/// nor a copy of them (at 1e6 particles a sorted copy would raise the run's
/// peak memory by a sixteenth).
fn state_digest<L: PairLaw>(sim: &mut Sim<2, L>) -> u64 {
    let world = sim.world();
    let Some(mut query) = world.try_query::<(&Particle, &Position<2>, &Velocity<2>)>() else {
        return 0;
    };
    query.iter(world).fold(0, |digest, (id, x, v)| {
        let words = [id.0.0, x.0.x.to_bits(), x.0.y.to_bits(), v.0.x.to_bits(), v.0.y.to_bits()];
        let hash = words
            .iter()
            .flat_map(|w| w.to_le_bytes())
            .fold(FNV_OFFSET, |hash, byte| (hash ^ byte as u64).wrapping_mul(FNV_PRIME));
        digest.wrapping_add(hash)
    })
}

/// FNV-1a's 64-bit offset basis and prime.
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// Directed pairs within the workload's cutoff (`R_i + R_j` plus its range).
fn in_cutoff<L: PairLaw>(sim: &mut Sim<2, L>, w: Workload, boundary: &Boundary<2>) -> usize {
    // read from the components (any order serves a count), without a
    // snapshot of every particle beside them
    let world = sim.world();
    let (x, r): (Vec<Vector<2>>, Vec<Real>) = match world.try_query::<(&Position<2>, &Radius)>() {
        Some(mut query) => query.iter(world).map(|(x, r)| (x.0, r.0)).unzip(),
        None => return 0,
    };
    let largest = 2.0 * workload::class_radius(workload::CLASSES - 1) + w.range();
    VerletList::count_in(&x, largest, 0.0, boundary, |i, j| Some(r[i] + r[j] + w.range()))
}
