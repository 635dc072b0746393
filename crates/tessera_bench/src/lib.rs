//! Benchmarks of Tessera's engine; see `benches/`.
