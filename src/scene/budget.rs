//! Memory estimate, checked against the machine before any particle is generated, so that a
//! `count = [100000, 100000, 100000]` fails at once instead of exhausting memory.
//!
//! The estimate per particle: ~400 B of state (position, velocity, spin, force, torque, old
//! values, diameter, mass, material, cell index: about 50 f64-sized words) plus neighbour pairs
//! (about 8 neighbour pairs per sphere in a dense bed, ~100 B each with the tangential-spring
//! history, Verlet list entry and contact cache).

pub const STATE_BYTES_PER_PARTICLE: f64 = 400.0;
pub const PAIRS_PER_PARTICLE: f64 = 8.0;
pub const BYTES_PER_PAIR: f64 = 100.0;
/// Assumed when /proc/meminfo cannot be read.
pub const FALLBACK_AVAILABLE: f64 = 16.0 * 1024.0 * 1024.0 * 1024.0;

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MemoryEstimate {
    pub state_bytes: f64,
    pub neighbour_bytes: f64,
    pub total_bytes: f64,
}

pub fn memory_estimate(particles: f64) -> MemoryEstimate {
    let state_bytes = particles * STATE_BYTES_PER_PARTICLE;
    let neighbour_bytes = particles * PAIRS_PER_PARTICLE * BYTES_PER_PAIR;
    MemoryEstimate {
        state_bytes,
        neighbour_bytes,
        total_bytes: state_bytes + neighbour_bytes,
    }
}

/// Bytes the machine can give us (MemAvailable), and where the number came from.
pub fn available_memory() -> (f64, &'static str) {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| parse_mem_available(&s))
        .map_or((FALLBACK_AVAILABLE, "assumed (no /proc/meminfo)"), |b| {
            (b, "MemAvailable")
        })
}

fn parse_mem_available(meminfo: &str) -> Option<f64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// "1.2 GiB", "640 MiB", ...
pub fn bytes(b: f64) -> String {
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut x = b;
    let mut u = 0;
    while x >= 1024.0 && u + 1 < UNITS.len() {
        x /= 1024.0;
        u += 1;
    }
    if u == 0 || x >= 100.0 {
        format!("{x:.0} {}", UNITS[u])
    } else {
        format!("{x:.1} {}", UNITS[u])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimate_is_1200_bytes_per_particle() {
        let m = memory_estimate(10_000.0);
        assert_eq!(m.total_bytes, 12_000_000.0);
    }

    #[test]
    fn parses_meminfo() {
        let s = "MemTotal:  100 kB\nMemAvailable:    2048 kB\n";
        assert_eq!(parse_mem_available(s), Some(2048.0 * 1024.0));
        assert_eq!(parse_mem_available("nothing"), None);
    }

    #[test]
    fn formats_bytes() {
        assert_eq!(bytes(512.0), "512 B");
        assert_eq!(bytes(12_000_000.0), "11.4 MiB");
        assert_eq!(bytes(16.0 * 1024.0 * 1024.0 * 1024.0), "16.0 GiB");
    }
}
