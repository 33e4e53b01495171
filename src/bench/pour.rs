//! `cfddem bench pour`: the pour case (docs/cases.md) — the dem-bed's spheres released from a
//! loose lattice of spacing 2 d and timed over the first 0.2 s of their fall into the box, from
//! release: the loose, fast-moving regime (many neighbour-list builds, few contacts), where the
//! dem-bed is the dense one. Optionally runs LIGGGHTS on the same set-up
//! (benches/peers/liggghts-pour.sh) block by block on the same cores and prints the ratio.

use super::dem::{self, LatticeCase};
use super::stats;
use crate::assemble;
use crate::scene;
use std::path::Path;
use std::time::Instant;

/// Lattice spacing a = 2 d, d = 1 mm: no two spheres within reach of the list at release.
pub const SPACING: f64 = 2.0e-3;

/// Half-width of the seeded random velocity per component, m/s. At rest exactly, every force
/// of a column of the lattice is along z to the last bit, so the lattice would fall as nx × ny
/// separate columns bouncing in place in both codes; 1 mm/s (0.1 % of the landing speeds,
/// 1e-6 of the fall's energy) lets the first impacts scatter them.
pub const RANDOM_VELOCITY: f64 = 1.0e-3;

/// 0.2 s at dt = 1e-5 s.
pub const STEPS: u64 = 20_000;

/// The pour case file for a lattice of `n` sites, run for `steps` steps.
pub fn case_text(n: [usize; 3], steps: u64) -> String {
    let [nx, ny, nz] = n;
    dem::lattice_case_text(&LatticeCase {
        name: "pour",
        header: format!(
            r#"# DEM pour benchmark (docs/cases.md, "pour"); the same set-up as
# benches/peers/liggghts/pour.in: {nx} x {ny} x {nz} spheres of d = 1 mm on a lattice of spacing
# 2 d, released nearly at rest (random velocities in ±1 mm/s) and falling into a closed box.
# LIGGGHTS damping form, so the two codes integrate the same equations.
"#
        ),
        n,
        spacing: SPACING,
        random_velocity: RANDOM_VELOCITY,
        end_steps: steps,
    })
}

/// One timed pour of cfddem.
pub struct PourBlock {
    pub particles: usize,
    pub seconds: f64,
    pub particle_steps_per_second: f64,
    pub contacts: usize,
    pub builds: u64,
    /// Mean height of the centres at the end, m.
    pub mean_height: f64,
}

/// One pour from release in a fresh world of `scene`, timed over `steps` steps on the current pool.
pub fn pour_once(scene: &scene::Scene, threads: usize, steps: u64) -> Result<PourBlock, String> {
    let mut world = assemble::dem_world(scene, scene.time_step())?;
    let t0 = Instant::now();
    world.run_steps(steps);
    let seconds = t0.elapsed().as_secs_f64();
    world.check_faults().map_err(|e| e.to_string())?;
    let contacts = world.state.contact_count();
    let p = &world.state.particles;
    let np = p.len();
    let mean_height = p.position.iter().map(|x| x.z).sum::<f64>() / np as f64;
    dem::print_split(&world, seconds, contacts);
    let b = PourBlock {
        particles: np,
        seconds,
        particle_steps_per_second: np as f64 * steps as f64 / seconds,
        contacts,
        builds: world.state.neighbours.builds,
        mean_height,
    };
    println!(
        "cfddem particles={} steps={steps} threads={threads} seconds={:.3} particle_steps_per_second={:.4e} contacts={} builds={} mean_z={:.6}",
        b.particles, b.seconds, b.particle_steps_per_second, b.contacts, b.builds, b.mean_height
    );
    Ok(b)
}

/// One LIGGGHTS pour: its result line's particle-steps per second.
pub fn liggghts(n: [usize; 3], ranks: usize, steps: u64) -> Result<f64, String> {
    let args = [n[0], n[1], n[2], steps as usize, ranks].map(|v| v.to_string());
    let line = dem::run_liggghts_script(&dem::peer_script("liggghts-pour.sh"), &args)?;
    dem::field(&line, "particle_steps_per_second")
}

/// Pours with cfddem (and LIGGGHTS) `repeats` times each, alternating block by block, and prints
/// `bench dem`'s report: the medians, the blocks' spreads, the ratios and the scaling.
pub fn run(particles: usize, threads: &[usize], steps: u64, repeats: usize, with_liggghts: bool) -> Result<(), String> {
    let n = dem::lattice_for(particles);
    let [lx, ly, lz] = dem::lattice_box(n, SPACING);
    println!(
        "cfddem bench pour: {} x {} x {} = {} particles at spacing {} mm in a box {:.0} x {:.0} x {:.0} mm, {steps} steps from release; {}; DEM kernels {}",
        n[0],
        n[1],
        n[2],
        n[0] * n[1] * n[2],
        SPACING * 1e3,
        lx * 1e3,
        ly * 1e3,
        lz * 1e3,
        super::cpu_model(),
        crate::dem::SimdLevel::best()
    );
    let repeats = repeats.max(1);
    let text = case_text(n, steps);
    let scene = scene::load_str(&text, Path::new("pour/case.toml")).map_err(|e| e.to_string())?;
    let pools = threads
        .iter()
        .map(|&t| dem::team_pool(t))
        .collect::<Result<Vec<_>, _>>()?;
    let mut ours = vec![Vec::new(); threads.len()];
    let mut theirs = vec![Vec::new(); threads.len()];
    let mut np = 0;
    // Rounds as in `bench dem`: every thread count once per round, in ascending order in even
    // rounds and descending in odd ones, each cfddem block followed by LIGGGHTS's.
    for round in 0..repeats {
        for k in stats::round_order(round, threads.len()) {
            let t = threads[k];
            let b = pools[k].install(|| pour_once(&scene, t, steps))?;
            np = b.particles;
            ours[k].push(b.particle_steps_per_second);
            if with_liggghts {
                theirs[k].push(liggghts(n, t, steps)?);
            }
        }
    }
    dem::report(np, threads, &ours, &theirs, with_liggghts);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lattice_fits_the_box_with_a_margin() {
        for particles in [10_000, 100_000, 1_234] {
            let n = dem::lattice_for(particles);
            assert!(n[0] * n[1] * n[2] >= particles);
            let b = dem::lattice_box(n, SPACING);
            let r = 0.5e-3;
            for axis in 0..3 {
                // First site a/2 = d from the walls, the last one likewise on x, y and 2.5 a
                // below the lid.
                let first = 0.5 * SPACING;
                let last = first + (n[axis] - 1) as f64 * SPACING;
                assert!(first - r >= 0.5e-3 - 1e-12);
                assert!(b[axis] - (last + r) >= 0.5e-3 - 1e-12, "axis {axis}: {b:?}");
            }
            assert!((b[2] - (n[2] + 2) as f64 * SPACING).abs() < 1e-12);
        }
        assert_eq!(dem::lattice_box(dem::lattice_for(10_000), SPACING), [0.04, 0.04, 0.054]);
    }

    #[test]
    fn the_pour_case_loads_at_rest_nearly() {
        let text = case_text([20, 20, 25], STEPS);
        let scene = scene::load_str(&text, Path::new("pour/case.toml")).unwrap();
        assert_eq!(scene.particles.len(), 10_000);
        assert_eq!(scene.time_step(), 1.0e-5);
        assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
        assert!((scene.time.end - 0.2).abs() < 1e-12);
        let v = &scene.particles.velocity;
        assert!(v.iter().all(|v| v.amax() <= RANDOM_VELOCITY));
        assert!(v.iter().any(|v| v.amax() > 0.5 * RANDOM_VELOCITY));
    }
}
