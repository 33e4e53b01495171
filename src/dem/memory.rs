//! What a DEM world holds in memory, array by array: the heap bytes each part has reserved
//! (capacity, not length, since that is what the process holds). `cfddem bench dem` prints it
//! per particle beside the resident figure the system reports.

use std::mem::size_of;

/// The reserved bytes of one array.
pub(crate) fn bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * size_of::<T>()
}

/// Named parts and their bytes, in the order they were added.
#[derive(Clone, Debug, Default)]
pub struct MemoryReport {
    pub parts: Vec<(&'static str, usize)>,
}

impl MemoryReport {
    pub(crate) fn add(&mut self, name: &'static str, bytes: usize) {
        self.parts.push((name, bytes));
    }

    pub fn total(&self) -> usize {
        self.parts.iter().map(|(_, b)| b).sum()
    }

    /// "name 123, name 45, …" in bytes per particle, the largest first.
    pub fn per_particle(&self, particles: usize) -> String {
        let n = particles.max(1) as f64;
        let mut parts = self.parts.clone();
        parts.sort_by(|a, b| b.1.cmp(&a.1));
        parts
            .iter()
            .filter(|(_, b)| *b > 0)
            .map(|(name, b)| format!("{name} {:.0}", *b as f64 / n))
            .collect::<Vec<_>>()
            .join(", ")
    }
}
