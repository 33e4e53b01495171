//! The particles an open system exchanges with its surroundings over the whole run: those
//! deleted at particle-open faces and those inserted, per material, with their mass. Kept in
//! the checkpoint, so that a restarted run's series and summary count from the run's start.

use crate::dem::Outflow;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParticleFlow {
    /// Per material index: particles deleted so far, and their mass in kg.
    pub deleted: Vec<u64>,
    pub deleted_mass: Vec<f64>,
    /// Per material index: particles inserted so far, and their mass in kg.
    pub inserted: Vec<u64>,
    pub inserted_mass: Vec<f64>,
    /// Per `[[particles.insert]]` entry: particles it has placed so far.
    pub placed_by_source: Vec<u64>,
}

impl ParticleFlow {
    /// No particles exchanged yet, for `materials` materials.
    pub fn new(materials: usize) -> Self {
        ParticleFlow {
            deleted: vec![0; materials],
            deleted_mass: vec![0.0; materials],
            inserted: vec![0; materials],
            inserted_mass: vec![0.0; materials],
            placed_by_source: Vec::new(),
        }
    }

    fn grow(&mut self, materials: usize) {
        if self.deleted.len() < materials {
            self.deleted.resize(materials, 0);
            self.deleted_mass.resize(materials, 0.0);
            self.inserted.resize(materials, 0);
            self.inserted_mass.resize(materials, 0.0);
        }
    }

    /// Counts what one `remove_past` took out.
    pub fn record_outflow(&mut self, out: &Outflow) {
        self.grow(out.count.len());
        for (m, (&n, &mass)) in out.count.iter().zip(&out.mass).enumerate() {
            self.deleted[m] += n as u64;
            self.deleted_mass[m] += mass;
        }
    }

    /// Counts one particle of material `material` and mass `mass` that insertion entry
    /// `source` placed.
    pub fn record_inserted(&mut self, source: usize, material: usize, mass: f64) {
        self.grow(material + 1);
        self.inserted[material] += 1;
        self.inserted_mass[material] += mass;
        if self.placed_by_source.len() <= source {
            self.placed_by_source.resize(source + 1, 0);
        }
        self.placed_by_source[source] += 1;
    }

    /// Particles insertion entry `source` has placed so far.
    pub fn placed(&self, source: usize) -> u64 {
        self.placed_by_source.get(source).copied().unwrap_or(0)
    }

    /// Particles deleted so far, all materials.
    pub fn total_deleted(&self) -> u64 {
        self.deleted.iter().sum()
    }

    /// Particles inserted so far, all materials.
    pub fn total_inserted(&self) -> u64 {
        self.inserted.iter().sum()
    }

    /// Of material `m`: (deleted, deleted mass, inserted), zeros for a material never seen.
    pub fn of(&self, m: usize) -> (u64, f64, u64) {
        (
            self.deleted.get(m).copied().unwrap_or(0),
            self.deleted_mass.get(m).copied().unwrap_or(0.0),
            self.inserted.get(m).copied().unwrap_or(0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::Vec3;

    #[test]
    fn outflows_and_insertions_add_up_per_material() {
        let mut f = ParticleFlow::new(1);
        f.record_outflow(&Outflow {
            count: vec![2, 1],
            mass: vec![2e-6, 5e-7],
            momentum: Vec3::zeros(),
            removed: vec![0, 3, 4],
        });
        f.record_outflow(&Outflow {
            count: vec![1, 0],
            mass: vec![1e-6, 0.0],
            momentum: Vec3::zeros(),
            removed: vec![7],
        });
        f.record_inserted(1, 2, 4e-7);
        assert_eq!(f.deleted, vec![3, 1, 0]);
        assert_eq!(f.deleted_mass, vec![3e-6, 5e-7, 0.0]);
        assert_eq!(f.inserted, vec![0, 0, 1]);
        assert_eq!((f.total_deleted(), f.total_inserted()), (4, 1));
        assert_eq!(f.of(1), (1, 5e-7, 0));
        assert_eq!(f.of(9), (0, 0.0, 0));
        assert_eq!((f.placed(0), f.placed(1), f.placed(5)), (0, 1, 0));
    }
}
