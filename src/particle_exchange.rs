//! The particles an open system exchanges between two steps: those past a particle-open face
//! leave (`DemWorld::remove_past`), and each `[[particles.insert]]` entry adds the particles its
//! rate has made due (`scene::insert::place`, `DemWorld::insert`).
//!
//! The run does both only at its regular step boundaries (fault checks, exchanges, outputs),
//! never at one a checkpoint or a stop adds, so that an interrupted and restarted run deletes
//! and inserts at the very steps the uninterrupted one does. Deletion comes first: a particle
//! that left frees its room for one inserted at the same boundary.

use crate::dem::{BoxFace, DemWorld, NewParticle, Vec3};
use crate::output::ParticleFlow;
use crate::scene::insert::{self, Surroundings};
use crate::scene::{InsertSource, ParticleFace, Scene};

pub struct ParticleExchange {
    open_faces: Vec<BoxFace>,
    sources: Vec<InsertSource>,
    /// Density per material index, for the new particles' mass.
    densities: Vec<f64>,
}

/// One insertion entry that could not place all it should have by the run's end.
#[derive(Clone, Debug, PartialEq)]
pub struct Shortfall {
    pub entry: usize,
    pub due: u64,
    pub placed: u64,
}

impl ParticleExchange {
    pub fn new(scene: &Scene) -> Self {
        ParticleExchange {
            open_faces: BoxFace::ALL
                .into_iter()
                .filter(|f| scene.particle_faces[f.axis()][f.is_max() as usize] == ParticleFace::Open)
                .collect(),
            sources: scene.inserts.clone(),
            densities: scene.materials.iter().map(|m| m.density).collect(),
        }
    }

    /// Whether the case exchanges particles at all (its outputs then count them).
    pub fn is_active(&self) -> bool {
        !self.open_faces.is_empty() || !self.sources.is_empty()
    }

    /// The faces particles leave through.
    pub fn open_faces(&self) -> &[BoxFace] {
        &self.open_faces
    }

    /// Deletes the particles past the open faces, then inserts what each entry has due by
    /// now, counting both in `flow`. Fails only if the DEM refuses a new particle, which the
    /// case file's checks rule out.
    pub fn apply(&self, world: &mut DemWorld, flow: &mut ParticleFlow) -> Result<(), String> {
        if !self.open_faces.is_empty() {
            let out = world.remove_past(&self.open_faces);
            flow.record_outflow(&out);
        }
        let t = world.state.time;
        for s in &self.sources {
            let due = s.due_by(t).saturating_sub(flow.placed(s.entry));
            if due == 0 {
                continue;
            }
            let st = &world.state;
            let walls: Vec<(Vec3, Vec3)> = st.walls.iter().map(|w| (w.point, w.normal)).collect();
            let placed = insert::place(
                s,
                st.steps,
                due,
                &Surroundings {
                    position: &st.particles.position,
                    radius: &st.particles.radius,
                    walls: &walls,
                    periodic: st.periodic,
                },
            );
            let density = self.densities[s.material as usize];
            let new: Vec<NewParticle> = placed
                .iter()
                .map(|&(x, d)| NewParticle {
                    position: x,
                    velocity: s.velocity,
                    spin: Vec3::zeros(),
                    radius: 0.5 * d,
                    density,
                    material: s.material,
                })
                .collect();
            let added = world
                .insert(&new)
                .map_err(|e| format!("particles.insert[{}]: {e}", s.entry))?;
            for i in added {
                flow.record_inserted(s.entry, s.material as usize, world.state.particles.mass[i]);
            }
        }
        Ok(())
    }

    /// The entries that placed fewer than they should have by time `t` (no room in their
    /// region), for the summary and a warning.
    pub fn shortfalls(&self, flow: &ParticleFlow, t: f64) -> Vec<Shortfall> {
        self.sources
            .iter()
            .map(|s| Shortfall {
                entry: s.entry,
                due: s.due_by(t),
                placed: flow.placed(s.entry),
            })
            .filter(|s| s.placed < s.due)
            .collect()
    }
}
