//! "Model only what a scene requires", measured: the cost of a step with and
//! without unused kinds, drag and blank interaction pairs.
//!
//! Run: `cargo bench -p tessera_bench --bench model_only_what_is_used`

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use tessera::prelude::*;

/// A 2D patch of `n x n` particles on a jittered square lattice, kinds alternating
/// between `a` and `b`.
fn patch(builder: &mut SimBuilder<2>, n: usize, a: KindId, b: KindId) {
    for i in 0..n {
        for j in 0..n {
            let jitter = ((i * 7 + j * 13) % 10) as f64 * 0.004e-6;
            let x = Vector::<2>::new(0.48e-6 * i as f64 + jitter, 0.48e-6 * j as f64 - jitter);
            builder.add_particle(ParticleSpec::new(if (i + j) % 2 == 0 { a } else { b }, x));
        }
    }
}

/// Times 10 steps from the same fresh state (built outside the timing), so that
/// every variant measures the same configuration.
fn step_cost(c: &mut Criterion, name: &str, make: impl Fn() -> Sim<2, PaperLaw>) {
    c.bench_function(name, |bench| {
        bench.iter_batched(
            &make,
            |mut sim| {
                sim.run_steps(10).expect("benchmark scenes are stable");
                black_box(sim.clock())
            },
            BatchSize::PerIteration,
        )
    });
}

/// The paper's kinds with Table 4's round-cell values for the cytoplasm.
fn calibrated() -> KindRegistry {
    let mut kinds = KindRegistry::paper();
    for name in ["C", "N"] {
        let id = kinds.id(name).unwrap();
        let mut k = kinds.get(id).clone();
        k.youngs_modulus = 1.0e3;
        k.attraction_force = 2.5e-12;
        k.drag = 0.002;
        kinds.update(id, k).unwrap();
    }
    kinds
}

fn scene(kinds: &KindRegistry, spec: &InteractionSpec<PaperOverride>, a: &str, b: &str) -> Sim<2, PaperLaw> {
    let (ka, kb) = (kinds.id(a).unwrap(), kinds.id(b).unwrap());
    let mut builder = SimBuilder::<2>::new().kinds(kinds.clone()).interactions(spec.clone()).threads(1);
    patch(&mut builder, 64, ka, kb);
    builder.build().unwrap()
}

fn unused_kinds(c: &mut Criterion) {
    let paper = calibrated();
    let spec = InteractionSpec::paper();
    step_cost(c, "kinds/6_registered", || scene(&paper, &spec, "C", "C"));
    let mut many = paper.clone();
    let mut spec = InteractionSpec::paper();
    for n in 0..58 {
        let mut k = paper.get(paper.id("N").unwrap()).clone();
        k.name = format!("extra{n}");
        many.register(k).unwrap();
        spec = spec.with_pair(&format!("extra{n}"), "C");
    }
    step_cost(c, "kinds/64_registered", || scene(&many, &spec, "C", "C"));
}

/// Positions of the C patch after `steps` steps with a strong medium drag: a
/// configuration at rest (speeds near 1e-6 m/s), so that the timed steps of both
/// drag variants move too little to rebuild the neighbour list.
fn relaxed_patch(kinds: &KindRegistry, spec: &InteractionSpec<PaperOverride>, steps: u64) -> Vec<Vector<2>> {
    let mut damped = kinds.clone();
    let id = damped.id("C").unwrap();
    let mut k = damped.get(id).clone();
    k.medium_drag = 1.0e-5;
    damped.update(id, k).unwrap();
    let mut sim = scene(&damped, spec, "C", "C");
    sim.run_steps(steps).expect("the damped patch relaxes stably");
    sim.positions()
}

/// The drag pass in isolation: both variants start at rest from the same relaxed
/// configuration and keep one neighbour list through the timed steps.
fn drag(c: &mut Criterion) {
    let with_drag = calibrated();
    let spec = InteractionSpec::paper();
    let rest = relaxed_patch(&with_drag, &spec, 4000);
    let mut without_drag = with_drag.clone();
    let id = without_drag.id("C").unwrap();
    let mut k = without_drag.get(id).clone();
    k.drag = 0.0;
    without_drag.update(id, k).unwrap();
    let at_rest = |kinds: &KindRegistry| {
        let mut builder = SimBuilder::<2>::new().kinds(kinds.clone()).interactions(spec.clone()).threads(1);
        for x in &rest {
            builder.add_particle(ParticleSpec::new(id, *x));
        }
        builder.build().unwrap()
    };
    for (name, kinds) in [("drag/on", &with_drag), ("drag/off", &without_drag)] {
        let mut probe = at_rest(kinds);
        probe.run_steps(10).expect("the relaxed patch is stable");
        assert_eq!(probe.neighbour_rebuilds(), 1, "{name}: the timed steps must not rebuild the neighbour list");
        eprintln!("{name}: {:.0} neighbour entries per particle", probe.neighbour_entries() as f64 / rest.len() as f64);
        step_cost(c, name, || at_rest(kinds));
    }
}

fn blank_pairs(c: &mut Criterion) {
    // M and N particles interleaved: Table 1 leaves M-N blank
    let kinds = calibrated();
    let (blank, enabled) = (InteractionSpec::paper(), InteractionSpec::paper().with_pair("M", "N"));
    step_cost(c, "pairs/m_n_blank", || scene(&kinds, &blank, "M", "N"));
    step_cost(c, "pairs/m_n_enabled", || scene(&kinds, &enabled, "M", "N"));
}

criterion_group!(benches, unused_kinds, drag, blank_pairs);
criterion_main!(benches);
