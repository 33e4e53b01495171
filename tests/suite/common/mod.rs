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
    ContactLaw::from_moduli(
        e_star,
        g_star,
        PairProps {
            restitution,
            friction,
            rolling_friction: 0.0,
        },
        model,
    )
}

pub fn world(particles: Particles, walls: Vec<PlaneWall>, law: ContactLaw, dt: f64, lo: Vec3, hi: Vec3) -> DemWorld {
    let skin = 0.1 * 2.0 * particles.max_radius();
    let mut w = DemWorld::new(
        particles,
        walls,
        ContactTable::uniform(law),
        Vec3::zeros(),
        dt,
        lo,
        hi,
        skin,
    );
    w.state.max_overlap_fraction = 1.0;
    w
}

pub fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The dem-bed material (docs/cases.md): E = 5 MPa, ν = 0.3, ρ = 2500.
pub fn soft_glass(restitution: f64, friction: f64) -> ContactLaw {
    let (es, gs) = same_material_moduli(5.0e6, 0.3);
    law(es, gs, restitution, friction, DampingModel::Exact)
}

/// Spheres of diameter `d` on a simple-cubic lattice of spacing `a`, first site at a/2, with
/// velocities uniform in ±`v_amp` per component from a fixed seed. Returns the particles and
/// the box that holds the lattice (with `extra_layers` of empty space on top).
pub fn lattice(n: [usize; 3], a: f64, d: f64, v_amp: f64, seed: u64, extra_layers: usize) -> (Particles, Vec3) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut p = Particles::default();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let x = Vec3::new((i as f64 + 0.5) * a, (j as f64 + 0.5) * a, (k as f64 + 0.5) * a);
                let v = Vec3::new(
                    rng.gen_range(-v_amp..v_amp),
                    rng.gen_range(-v_amp..v_amp),
                    rng.gen_range(-v_amp..v_amp),
                );
                p.push(x, v, Vec3::zeros(), 0.5 * d, 2500.0, 0);
            }
        }
    }
    (
        p,
        Vec3::new(n[0] as f64 * a, n[1] as f64 * a, (n[2] + extra_layers) as f64 * a),
    )
}

/// The six faces of the box [0, hi] as walls of material 0.
pub fn box_walls(hi: Vec3) -> Vec<PlaneWall> {
    cfddem::dem::walls::box_walls(Vec3::zeros(), hi, 0)
}

/// A summary.json without what differs between runs of the same simulation: wall-clock
/// figures, where the files are, and what the thread count sets (the threads, the particles
/// deferred past their barrier).
pub fn simulated_figures(mut summary: serde_json::Value) -> serde_json::Value {
    if let Some(m) = summary.as_object_mut() {
        m.retain(|k, _| {
            !k.contains("seconds")
                && !k.contains("per_second")
                && !["threads", "checkpoint", "deferred_particles"].contains(&k.as_str())
        });
    }
    summary
}
