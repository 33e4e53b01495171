//! From the validated case to a ready DEM world.

use super::{ContactTable, DemWorld, Particles, PlaneWall};
use crate::scene::Scene;

pub fn world_from_scene(scene: &Scene, dt: f64) -> DemWorld {
    let particles = Particles::from_set(&scene.particles, &scene.materials);
    let walls = scene
        .walls
        .iter()
        .map(|w| PlaneWall {
            point: w.point,
            normal: w.normal,
            material: w.material as u16,
        })
        .collect();
    let laws = ContactTable::new(&scene.materials, &scene.pairs, scene.dem.damping);
    let mut world = DemWorld::new(
        particles,
        walls,
        laws,
        scene.gravity,
        dt,
        scene.domain_min,
        scene.domain_max,
        scene.dem.skin,
    );
    world.max_overlap_fraction = scene.dem.max_overlap_fraction;
    world
}
