//! Benchmarks of Tessera's engine: criterion benches in `benches/`, and
//! [`workload`], the peer workloads the `tessera bench` command runs side by
//! side with LAMMPS.

pub mod workload;
