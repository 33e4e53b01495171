//! New particles between steps: `DemState::insert` appends them after the others (so every
//! particle keeps its index), with no contact history; the next force evaluation builds the
//! neighbour list anew, carrying every existing pair's spring over.
//!
//! A new particle's first half kick uses gravity and no contact force (its contacts are first
//! evaluated at the end of that step): place new particles clear of the others and of the
//! walls, as inlets do.

use super::{periodic, DemState, Vec3};
use std::ops::Range;

/// A particle to insert.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewParticle {
    pub position: Vec3,
    pub velocity: Vec3,
    pub spin: Vec3,
    pub radius: f64,
    pub density: f64,
    /// Index into the contact table's materials.
    pub material: u16,
}

impl DemState {
    /// Appends `new` after the existing particles and returns their indices. Refused, with
    /// nothing inserted, for a non-finite or non-positive radius or density, a non-finite
    /// position, velocity or spin, a material the contact table lacks, or a radius that makes
    /// a period too short (`periodic::check_period`). Use through `DemWorld::insert`, which
    /// also drops its step engine.
    pub fn insert(&mut self, new: &[NewParticle]) -> Result<Range<usize>, String> {
        let first = self.particles.len();
        let mut r_max = self.particles.max_radius();
        for (k, q) in new.iter().enumerate() {
            let finite = |v: &Vec3| v.iter().all(|c| c.is_finite());
            if !(q.radius.is_finite() && q.radius > 0.0 && q.density.is_finite() && q.density > 0.0) {
                return Err(format!(
                    "new particle {k}: radius {} and density {} must be positive",
                    q.radius, q.density
                ));
            }
            if !(finite(&q.position) && finite(&q.velocity) && finite(&q.spin)) {
                return Err(format!("new particle {k}: a non-finite position, velocity or spin"));
            }
            if q.material as usize >= self.laws.materials() {
                return Err(format!(
                    "new particle {k}: material {} is not among the {} of the contact table",
                    q.material,
                    self.laws.materials()
                ));
            }
            r_max = r_max.max(q.radius);
        }
        periodic::check_period(
            &self.bounds_lo,
            &self.bounds_hi,
            self.periodic,
            r_max,
            self.neighbours.skin,
        )?;
        let nw = self.walls.len().max(1);
        for q in new {
            let i = self.particles.len();
            self.particles
                .push(q.position, q.velocity, q.spin, q.radius, q.density, q.material);
            if self.forces_ready {
                // What the next first half kick uses: gravity (no external force yet).
                self.particles.force[i] = self.gravity * self.particles.mass[i];
            }
        }
        self.wall_history.resize(self.particles.len() * nw, Vec3::zeros());
        self.neighbours.append_particles(new.len());
        Ok(first..self.particles.len())
    }
}
