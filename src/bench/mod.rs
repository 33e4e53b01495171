//! `cfddem bench …`: reproducible throughput measurements (BENCHMARKS.md quotes their output).

pub mod dem;
pub mod exchange;
