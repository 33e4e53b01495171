//! Small builders shared by the physics tests: a world of given spheres without a case file.
#![allow(dead_code)]

use cfddem::dem::{ContactLaw, ContactTable, DemWorld, Particles, PlaneWall, Vec3};
use cfddem::scene::{DampingModel, PairProps};

pub struct Glass;
impl Glass {
    pub const E: f64 = 7.0e10;
    pub const NU: f64 = 0.22;
    pub const RHO: f64 = 2500.0;
}

/// E*, G* of two spheres of the same material.
pub fn same_material_moduli(e: f64, nu: f64) -> (f64, f64) {
    let e_star = e / (2.0 * (1.0 - nu * nu));
    let g_star = e / (4.0 * (2.0 - nu) * (1.0 + nu));
    (e_star, g_star)
}

/// E*, G* of a sphere against a rigid wall (the wall contributes no compliance).
pub fn rigid_wall_moduli(e: f64, nu: f64) -> (f64, f64) {
    let e_star = e / (1.0 - nu * nu);
    let g_star = e / (2.0 * (2.0 - nu) * (1.0 + nu));
    (e_star, g_star)
}

pub fn law(e_star: f64, g_star: f64, restitution: f64, friction: f64, model: DampingModel) -> ContactLaw {
    ContactLaw::from_moduli(e_star, g_star, PairProps { restitution, friction, rolling_friction: 0.0 }, model)
}

pub fn world(particles: Particles, walls: Vec<PlaneWall>, law: ContactLaw, dt: f64, lo: Vec3, hi: Vec3) -> DemWorld {
    let skin = 0.1 * 2.0 * particles.max_radius();
    let mut w = DemWorld::new(particles, walls, ContactTable::uniform(law), Vec3::zeros(), dt, lo, hi, skin);
    w.max_overlap_fraction = 1.0;
    w
}

pub fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}
