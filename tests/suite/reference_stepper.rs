//! The fast DEM (`DemWorld`: SIMD pair kernels, the fused sweep, the neighbour and near lists,
//! the thread split) held to the plain `dem::reference::ReferenceStepper`, from the same state,
//! at 1 and 2 threads.
//!
//! They cannot agree to the bit: the kernel's lanes evaluate `contact_force`'s law in another
//! arrangement (to ~1e-12 relative), and each particle's contacts are summed in another order.
//! So positions (relative to the diameter), velocities (relative to the largest speed) and spins
//! (relative to the largest spin) are compared to a tolerance every 20 steps, and the
//! particle-particle contact counts exactly (`DemState::contact_count`).
//!
//! Why the differences measured are round-off: at the first comparisons they are 1e-16 to
//! 1e-14, a few ulp; they then grow steadily, about tenfold every 100 to 200 steps (in the
//! pour tenfold over its last 100, once its contacts are dense), as collisions amplify any
//! perturbation of the state; and the engine at 1 and 2 threads, bit-identical, is equally far
//! from the reference. A wrong law, convention or integration step shows at the first
//! comparison as 1e-5 to 1: so did each fault put into the reference to check these tests (the
//! rolling torque dropped, the ½ of the second kick dropped, the springs not carried over, the
//! current instead of the predicted velocities in the contacts, the wall torque's sign, no
//! force evaluation before the first kick). Each tolerance is 8 to 19 times the largest
//! difference its test measured and five orders of magnitude below the smallest fault's.
//! Engine and reference are deterministic, so the figures below are those of every run.

use cfddem::dem::reference::ReferenceStepper;
use cfddem::dem::{DemWorld, Particles};
use cfddem::scene::{load_str, Scene};
use std::path::Path;

/// The largest differences between the engine's state and the reference's, each relative to its
/// scale (see the module doc).
#[derive(Clone, Copy, Debug, Default)]
struct Differences {
    position: f64,
    velocity: f64,
    spin: f64,
}

impl Differences {
    /// Particle by particle, matched by id (the engine may have put its particles in
    /// spatial order; the reference keeps them as given).
    fn between(engine: &Particles, reference: &Particles) -> Self {
        let largest = |a: &[cfddem::dem::Vec3]| a.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let (speed, spin) = (largest(&reference.velocity), largest(&reference.spin));
        let at: std::collections::HashMap<u32, usize> = engine.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
        assert_eq!(at.len(), reference.len(), "the same particles, each id once");
        let mut d = Differences::default();
        for (r, id) in reference.id.iter().enumerate() {
            let i = at[id];
            let diameter = 2.0 * reference.radius[r];
            d.position = d
                .position
                .max((engine.position[i] - reference.position[r]).norm() / diameter);
            d.velocity = d
                .velocity
                .max((engine.velocity[i] - reference.velocity[r]).norm() / speed);
            d.spin = d.spin.max((engine.spin[i] - reference.spin[r]).norm() / spin);
        }
        d
    }

    fn max(self, o: Differences) -> Differences {
        Differences {
            position: self.position.max(o.position),
            velocity: self.velocity.max(o.velocity),
            spin: self.spin.max(o.spin),
        }
    }

    fn within(&self, tolerance: f64) -> bool {
        self.position <= tolerance && self.velocity <= tolerance && self.spin <= tolerance
    }
}

/// The contacts and sliding contacts of the reference's last evaluation in a side-by-side run.
struct Run {
    contacts: usize,
    sliding: usize,
}

/// Runs `world` at 1 and 2 threads and the reference from the same state for `steps` steps,
/// comparing every `every` steps (the engine runs them as one `run_steps` call: its fused
/// multi-step region). Panics at the first comparison beyond `tolerance` or with another
/// contact count.
fn side_by_side(name: &str, world: &DemWorld, steps: u64, every: u64, tolerance: f64) -> Run {
    let pools: Vec<_> = [1, 2]
        .iter()
        .map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap())
        .collect();
    let mut engines = [
        DemWorld::from_state(world.state.clone()),
        DemWorld::from_state(world.state.clone()),
    ];
    let mut p = world.state.particles.clone();
    let mut reference = ReferenceStepper::new();
    let mut worst = Differences::default();
    let mut done = 0;
    while done < steps {
        let k = every.min(steps - done);
        for _ in 0..k {
            reference.step(
                &mut p,
                &world.state.walls,
                &world.state.laws,
                world.state.gravity,
                world.state.dt,
            );
        }
        done += k;
        for (threads, (engine, pool)) in engines.iter_mut().zip(&pools).enumerate() {
            let threads = threads + 1;
            pool.install(|| engine.run_steps(k));
            let d = Differences::between(&engine.state.particles, &p);
            println!(
                "{name} step {done} {threads} thread(s): position {:.2e} d, velocity {:.2e}, spin {:.2e}; contacts {}, sliding {}",
                d.position,
                d.velocity,
                d.spin,
                reference.contact_count(),
                reference.sliding
            );
            assert!(
                d.within(tolerance),
                "{name}, {threads} thread(s), step {done}: the engine is {d:?} from the reference (tolerance {tolerance:e})"
            );
            assert_eq!(
                engine.state.contact_count(),
                reference.contact_count(),
                "{name}, {threads} thread(s), step {done}: contact counts"
            );
            worst = worst.max(d);
        }
    }
    println!(
        "{name}: largest differences {worst:?}; {} contacts, {} sliding",
        reference.contact_count(),
        reference.sliding
    );
    Run {
        contacts: reference.contact_count(),
        sliding: reference.sliding,
    }
}

fn scene(text: &str) -> Scene {
    load_str(text, Path::new("reference/case.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn world(scene: &Scene) -> DemWorld {
    cfddem::assemble::dem_world(scene, scene.time_step()).unwrap()
}

/// The particles in the order `order` (so that index order is no longer spatial order).
fn reordered(p: &Particles, order: &[usize]) -> Particles {
    fn pick<T: Clone>(v: &[T], order: &[usize]) -> Vec<T> {
        order.iter().map(|&i| v[i].clone()).collect()
    }
    Particles {
        position: pick(&p.position, order),
        velocity: pick(&p.velocity, order),
        spin: pick(&p.spin, order),
        force: pick(&p.force, order),
        torque: pick(&p.torque, order),
        velocity_predicted: pick(&p.velocity_predicted, order),
        spin_predicted: pick(&p.spin_predicted, order),
        external_force: pick(&p.external_force, order),
        external_torque: pick(&p.external_torque, order),
        radius: pick(&p.radius, order),
        mass: pick(&p.mass, order),
        inv_mass: pick(&p.inv_mass, order),
        inv_inertia: pick(&p.inv_inertia, order),
        material: pick(&p.material, order),
        id: pick(&p.id, order),
        next_id: p.next_id,
    }
}

const POUR: &str = r#"
name = "reference-pour"
seed = 3

[domain]
min = [0.0, 0.0, 0.0]
max = [0.0144, 0.0144, 0.016]
wall_material = "steel"

[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.5
friction = 0.5

[[materials]]
name = "steel"
density = 7800.0
youngs_modulus = 2.0e8
poisson_ratio = 0.3
restitution = 0.5
friction = 0.5

[[particles.lattice]]
material = "glass"
diameter = 0.001
origin = [0.0006, 0.0006, 0.0006]
spacing = 0.0012
count = [12, 12, 10]
velocity = [0.0, 0.0, -1.0]
random_velocity = 0.5

[time]
end = 0.01
dt = "auto"
output_interval = 0.01
"#;

/// 1,440 spheres released from a loose lattice towards the floor at about 1 m/s: they hit the
/// floor and each other, some 1,800 contacts by step 400, half of them sliding. The engine
/// puts them in spatial order at its first build (and every 25th). Tolerance 1e-9; largest
/// differences over 400 steps 5.1e-12 d (positions), 4.7e-11 (velocities), 9.9e-11 (spins),
/// all at the last step.
#[test]
fn a_pour_agrees_with_the_reference() {
    let s = scene(POUR);
    let w = world(&s);
    assert_eq!(w.state.particles.len(), 1440);
    let run = side_by_side("pour", &w, 400, 20, 1e-9);
    assert!(
        run.contacts > 1500 && run.sliding > 500,
        "{} contacts, {} sliding",
        run.contacts,
        run.sliding
    );
}

/// The pour with the engine sorting its particles into spatial order at every other
/// neighbour build (`DemState::sort_interval` = 2), so that the sorts come while some 1,800
/// contacts carry springs, half of them sliding: every pair's spring, overlap and wall spring
/// must follow its particles through the permutation: with the sign of a swapped pair's spring
/// kept, or the wall springs left in the old order, the engine is 2e-3 d from the reference at
/// step 40. Compared by particle id, tolerance 1e-9 as for the pour; largest differences
/// 7.1e-12 d, 5.1e-11, 1.0e-10, at the last step; 30 sorts in 61 builds.
#[test]
fn a_pour_sorted_at_every_other_build_agrees_with_the_reference() {
    let s = scene(POUR);
    let mut w = world(&s);
    w.state.sort_interval = 2;
    let run = side_by_side("pour, sorted every 2 builds", &w, 400, 20, 1e-9);
    assert!(
        run.contacts > 1500 && run.sliding > 500,
        "{} contacts, {} sliding",
        run.contacts,
        run.sliding
    );
    let mut after = DemWorld::from_state(w.state.clone());
    after.run_steps(400);
    let builds = after.state.neighbours.builds;
    let moved = after
        .state
        .particles
        .id
        .iter()
        .enumerate()
        .filter(|&(k, &id)| k as u32 != id)
        .count();
    println!(
        "{builds} builds, last sort at {:?}, {moved} particles off their first index",
        after.state.sorted_at_build
    );
    assert!(
        builds >= 10 && after.state.sorted_at_build >= Some(builds - 2),
        "sorted late in the run"
    );
    assert!(
        moved > 1000,
        "the sorts moved the particles ({moved} of 1440 off their first index)"
    );
}

/// The benchmark bed of 1,000 spheres settled 4,000 steps by the engine, then compared for
/// 400: some 1,700 contacts and 250 with walls, 500 sliding. Both sides start that part with
/// no springs (the settled engine's are not read: the reference keeps its own history), so
/// every contact builds its spring from zero. Tolerance 1e-10; largest differences 1.4e-13 d,
/// 4.6e-12, 5.2e-12 (1.6e-14 d, 6.9e-13, 1.2e-12 at step 200).
#[test]
fn a_dense_bed_agrees_with_the_reference() {
    let s = scene(&cfddem::bench::dem::case_text([10, 10, 10], 1000));
    let mut settled = world(&s);
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| settled.run_steps(4000));
    let mut w = world(&s);
    w.state.particles = settled.state.particles.clone();
    let run = side_by_side("dense bed", &w, 400, 20, 1e-10);
    assert!(
        run.contacts > 1500 && run.sliding > 300,
        "{} contacts, {} sliding",
        run.contacts,
        run.sliding
    );
}

const MIXED: &str = r#"
name = "reference-mixed"
seed = 5

[domain]
min = [0.0, 0.0, 0.0]
max = [0.0105, 0.0105, 0.016]
wall_material = "steel"

[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.6
friction = 0.5
rolling_friction = 0.05

[[materials]]
name = "steel"
density = 7800.0
youngs_modulus = 2.0e7
poisson_ratio = 0.28
restitution = 0.8
friction = 0.3
rolling_friction = 0.02

[[interactions]]
materials = ["glass", "steel"]
restitution = 0.7
friction = 0.4

[[particles.lattice]]
material = "glass"
diameter = 0.001
origin = [0.000525, 0.000525, 0.000525]
spacing = [0.0021, 0.00105, 0.00105]
count = [5, 10, 10]
velocity = [0.0, 0.0, -0.3]
random_velocity = 0.3

[[particles.lattice]]
material = "steel"
diameter = 0.0008
origin = [0.001575, 0.000525, 0.000525]
spacing = [0.0021, 0.00105, 0.00105]
count = [5, 10, 10]
velocity = [0.0, 0.0, -0.3]
random_velocity = 0.3

[time]
end = 0.01
dt = "auto"
output_interval = 0.01
"#;

/// Glass (1 mm, rolling friction 0.05) and stiffer, denser steel (0.8 mm, 0.02) spheres
/// interleaved on a lattice, stored in random order, settled 3,000 steps by the engine, then
/// compared for 400: some 1,450 contacts, 600 sliding, three laws with rolling resistance
/// (the engine's per-lane laws and rolling hand-out). Tolerance 1e-10; largest differences
/// 1.8e-13 d, 4.6e-12, 6.9e-12 (1.5e-14 d, 1.6e-13, 4.1e-13 at step 200).
#[test]
fn two_materials_with_rolling_friction_agree_with_the_reference() {
    use rand::seq::SliceRandom;
    use rand::SeedableRng;
    let s = scene(MIXED);
    let mut w = world(&s);
    assert!(w.state.laws.any_rolling_friction());
    // Stored in random order, most particles have partners far away in index: at 2 threads
    // many are summed after the barrier (the engine's deferred path).
    let mut order: Vec<usize> = (0..w.state.particles.len()).collect();
    order.shuffle(&mut rand_pcg::Pcg64::seed_from_u64(7));
    w.state.particles = reordered(&w.state.particles, &order);
    let mut settled = DemWorld::from_state(w.state.clone());
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| settled.run_steps(3000));
    w.state.particles = settled.state.particles.clone();
    let run = side_by_side("two materials, rolling", &w, 400, 20, 1e-10);
    assert!(
        run.contacts > 1200 && run.sliding > 300,
        "{} contacts, {} sliding",
        run.contacts,
        run.sliding
    );
}
