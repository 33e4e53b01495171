//! What identifies a case for a restart: one hash per section of the validated case, so that a
//! refused restart can say which section changed.
//!
//! Hashed after the command-line overrides (`--fluid`, `--drag`), which change the physics just as
//! the case file does. Left out on purpose: `[time] end` and `checkpoint_interval` (extending a
//! run, or checkpointing it more often, is what a restart is for), `[output]` (VTK frames on or
//! off, a reference figure: nothing the state depends on), the case name and path (a case
//! folder may be moved), and the warnings.

use super::file::fnv1a64;
use crate::scene::{FluidBackend, Scene};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// (section as the case file names it, hash of its validated content).
    pub sections: Vec<(String, u64)>,
}

fn hash<T: Serialize + ?Sized>(v: &T) -> u64 {
    fnv1a64(&postcard::to_allocvec(v).expect("the case serialises"))
}

impl Fingerprint {
    pub fn of(scene: &Scene, backend: FluidBackend) -> Self {
        let t = &scene.time;
        let sections = vec![
            (
                "[domain] (box, gravity, walls)",
                hash(&(
                    &scene.domain_min,
                    &scene.domain_max,
                    &scene.gravity,
                    &scene.walls,
                    &scene.particle_faces,
                )),
            ),
            (
                "[[materials]] / [[interactions]]",
                hash(&(&scene.materials, &scene.pairs)),
            ),
            (
                "[particles] / seed",
                hash(&(&scene.particles, &scene.inserts, scene.seed)),
            ),
            ("[time] dt / output_interval", hash(&(&t.dt, t.output_interval))),
            ("[dem]", hash(&scene.dem)),
            ("[fluid] (or --fluid / --drag)", hash(&(&scene.fluid, backend))),
        ];
        Fingerprint {
            sections: sections.into_iter().map(|(n, h)| (n.to_string(), h)).collect(),
        }
    }

    /// The sections of `self` (the checkpoint's) that differ in `now`, as one phrase.
    pub fn changed(&self, now: &Fingerprint) -> Option<String> {
        let differs: Vec<&str> = self
            .sections
            .iter()
            .filter(|(name, h)| now.sections.iter().find(|(n, _)| n == name).map(|(_, g)| g) != Some(h))
            .map(|(name, _)| name.as_str())
            .collect();
        (!differs.is_empty() || self.sections.len() != now.sections.len()).then(|| {
            if differs.is_empty() {
                "the case layout".to_string()
            } else {
                differs.join(", ")
            }
        })
    }
}
