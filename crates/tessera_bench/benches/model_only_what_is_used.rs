//! "Model only what a scene requires", measured: the cost of a step with and
//! without unused kinds, drag and blank interaction pairs.
//!
//! Run: `cargo bench -p tessera_bench --bench model_only_what_is_used`

use criterion::{Criterion, criterion_group, criterion_main};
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

fn step_cost(c: &mut Criterion, name: &str, mut sim: Sim<2, PaperLaw>) {
    c.bench_function(name, |bench| bench.iter(|| black_box(sim.step()).ok()));
}

fn scene(kinds: KindRegistry, spec: InteractionSpec<PaperOverride>, a: &str, b: &str) -> Sim<2, PaperLaw> {
    let (ka, kb) = (kinds.id(a).unwrap(), kinds.id(b).unwrap());
    let mut builder = SimBuilder::<2>::new().kinds(kinds).interactions(spec).threads(1);
    patch(&mut builder, 64, ka, kb);
    builder.build().unwrap()
}

fn unused_kinds(c: &mut Criterion) {
    let paper = KindRegistry::paper();
    step_cost(c, "kinds/6_registered", scene(paper.clone(), InteractionSpec::paper(), "C", "C"));
    let mut many = paper.clone();
    let mut spec = InteractionSpec::paper();
    for n in 0..58 {
        let mut k = paper.get(paper.id("N").unwrap()).clone();
        k.name = format!("extra{n}");
        many.register(k).unwrap();
        spec = spec.with_pair(&format!("extra{n}"), "C");
    }
    step_cost(c, "kinds/64_registered", scene(many, spec, "C", "C"));
}

fn drag(c: &mut Criterion) {
    let mut kinds = KindRegistry::paper();
    let id = kinds.id("C").unwrap();
    step_cost(c, "drag/on", scene(kinds.clone(), InteractionSpec::paper(), "C", "C"));
    let mut no_drag = kinds.get(id).clone();
    no_drag.drag = 0.0;
    kinds.update(id, no_drag).unwrap();
    step_cost(c, "drag/off", scene(kinds, InteractionSpec::paper(), "C", "C"));
}

fn blank_pairs(c: &mut Criterion) {
    // M and N particles interleaved: Table 1 leaves M-N blank
    let kinds = KindRegistry::paper();
    step_cost(c, "pairs/m_n_blank", scene(kinds.clone(), InteractionSpec::paper(), "M", "N"));
    step_cost(c, "pairs/m_n_enabled", scene(kinds, InteractionSpec::paper().with_pair("M", "N"), "M", "N"));
}

criterion_group!(benches, unused_kinds, drag, blank_pairs);
criterion_main!(benches);
