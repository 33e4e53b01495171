//! `cfddem bench …`: reproducible throughput measurements (BENCHMARKS.md quotes their output).

pub mod coupled;
pub mod dem;
pub mod exchange;
pub mod pour;
pub mod stats;
pub mod wc;

/// The CPU model from /proc/cpuinfo, for the record beside a measurement.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}
