//! `cfddem bench …`: reproducible throughput measurements (BENCHMARKS.md quotes their output).

pub mod coupled;
pub mod dem;
pub mod exchange;
pub mod wc;
