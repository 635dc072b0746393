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
    scene_with_skin(kinds, spec, a, b, None)
}

/// A skin wide enough that no rebuild happens in the timed steps isolates the
/// force pass (the undamped variant moves faster and would rebuild more often).
fn scene_with_skin(
    kinds: &KindRegistry,
    spec: &InteractionSpec<PaperOverride>,
    a: &str,
    b: &str,
    skin: Option<Real>,
) -> Sim<2, PaperLaw> {
    let (ka, kb) = (kinds.id(a).unwrap(), kinds.id(b).unwrap());
    // a generous guard: these scenes measure cost, and the undamped variant swings hard
    let mut builder = SimBuilder::<2>::new()
        .kinds(kinds.clone())
        .interactions(spec.clone())
        .guard(Guard { max_step_fraction: 10.0 })
        .threads(1);
    if let Some(skin) = skin {
        builder = builder.skin(skin);
    }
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

fn drag(c: &mut Criterion) {
    let mut kinds = calibrated();
    let spec = InteractionSpec::paper();
    let id = kinds.id("C").unwrap();
    let with_drag = kinds.clone();
    let wide = Some(1.0e-6);
    step_cost(c, "drag/on", || scene_with_skin(&with_drag, &spec, "C", "C", wide));
    let mut no_drag = kinds.get(id).clone();
    no_drag.drag = 0.0;
    kinds.update(id, no_drag).unwrap();
    step_cost(c, "drag/off", || scene_with_skin(&kinds, &spec, "C", "C", wide));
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
