//! Periodic axes of the DEM (`DemState::set_periodic`): a contact through a face is the same
//! contact as inside the box, momentum is kept with contacts across faces, the bits are the
//! same at every thread count and instruction set, and the engine agrees with the periodic
//! reference stepper.

use crate::common::*;
use cfddem::dem::periodic::{self, NO_SHIFT};
use cfddem::dem::reference::ReferenceStepper;
use cfddem::dem::{ContactTable, DemWorld, Particles, PlaneWall, SimdLevel, Vec3};

/// List pairs in contact through a face (shift other than none) at the last evaluation.
fn contacts_across(w: &DemWorld) -> usize {
    let nl = &w.state.neighbours;
    (0..nl.pair_count())
        .filter(|&k| w.state.pair_overlap[k] > 0.0 && nl.pair_shift.get(k).is_some_and(|&s| s != NO_SHIFT))
        .count()
}

/// Two spheres touching through the x face (x_A = 1/64, x_B = 0.9541015625 in a unit box, so
/// that x_A − (x_B − 1) = 2r − 1/1024 exactly) get the force, torque and spring, to the bit, of
/// the same two touching in the middle of a closed box (x = 0.5 + 1/64, 0.4541015625): the
/// same distance vector, velocities and spins. Oblique (a y offset), with friction and rolling
/// friction.
#[test]
fn two_spheres_touching_through_the_x_face_feel_the_force_of_two_in_the_middle() {
    let r = 1.0 / 32.0;
    let mut law = soft_glass(0.5, 0.4);
    law.rolling_friction = 0.1;
    let make = |xa: f64, xb: f64, axes: [bool; 3]| {
        let mut p = Particles::default();
        p.push(
            Vec3::new(xa, 0.25, 0.75),
            Vec3::new(-0.1, 0.05, 0.02),
            Vec3::new(3.0, -1.0, 2.0),
            r,
            2500.0,
            0,
        );
        p.push(
            Vec3::new(xb, 0.25 + 1.0 / 256.0, 0.75),
            Vec3::new(0.1, -0.02, 0.01),
            Vec3::new(-1.0, 4.0, 0.5),
            r,
            2500.0,
            0,
        );
        let mut w = DemWorld::new(
            p,
            vec![],
            ContactTable::uniform(law),
            Vec3::new(0.0, 0.0, -9.81),
            1e-6,
            Vec3::zeros(),
            Vec3::repeat(1.0),
            r / 2.0,
        );
        w.set_periodic(axes).unwrap();
        w.compute_forces();
        w
    };
    let across = make(1.0 / 64.0, 0.9541015625, [true, false, false]);
    let middle = make(0.5 + 1.0 / 64.0, 0.4541015625, [false; 3]);
    assert_eq!(contacts_across(&across), 1, "the pair touches through the face");
    assert_eq!(middle.state.contact_count(), 1);
    let bits = |w: &DemWorld| -> Vec<u64> {
        let p = &w.state.particles;
        let mut v: Vec<u64> = Vec::new();
        for i in 0..2 {
            v.extend(p.force[i].iter().chain(p.torque[i].iter()).map(|x| x.to_bits()));
        }
        v.extend(w.state.neighbours.history[0].iter().map(|x| x.to_bits()));
        v.push(w.state.pair_overlap[0].to_bits());
        v
    };
    let (a, b) = (bits(&across), bits(&middle));
    assert!(
        across.state.particles.force[0].x > 0.0 && across.state.neighbours.history[0].norm() > 0.0,
        "a repulsive contact with a spring"
    );
    assert_eq!(
        a, b,
        "through the face: {:?}, in the middle: {:?}",
        across.state.particles.force, middle.state.particles.force
    );
}

/// 512 spheres with random velocities in a box periodic along all three axes, no walls, no
/// gravity, with damping, friction and rolling friction: the pair forces are antisymmetric
/// whichever image they act through, so the total momentum changes by summation round-off
/// only, |ΔP| < 1e-12 Σ m|v|, over 6,000 steps in which contacts act through faces and the
/// particles wrap.
#[test]
fn a_periodic_gas_keeps_its_momentum_with_contacts_through_faces() {
    let (p, hi) = lattice([8, 8, 8], 1.05e-3, 1.0e-3, 0.4, 11, 0);
    let mut law = soft_glass(0.5, 0.5);
    law.rolling_friction = 0.1;
    let mut w = DemWorld::new(
        p,
        vec![],
        ContactTable::uniform(law),
        Vec3::zeros(),
        1.0e-5,
        Vec3::zeros(),
        hi,
        2.0e-4,
    );
    w.set_periodic([true; 3]).unwrap();
    let momentum = |w: &DemWorld| -> Vec3 {
        let p = &w.state.particles;
        (0..p.len()).fold(Vec3::zeros(), |s, i| s + p.velocity[i] * p.mass[i])
    };
    let p0 = momentum(&w);
    let scale: f64 = (0..w.state.particles.len())
        .map(|i| w.state.particles.mass[i] * w.state.particles.velocity[i].norm())
        .sum();
    let (mut across, mut contacts, mut wrapped) = (0, 0, 0);
    let mut last = w.state.particles.position.clone();
    for _ in 0..600 {
        w.run_steps(10);
        across += contacts_across(&w);
        contacts = contacts.max(w.state.contact_count());
        let x = &w.state.particles.position;
        wrapped += (0..x.len())
            .filter(|&i| (x[i] - last[i]).abs().max() > 0.5 * hi.x)
            .count();
        last.clone_from(x);
        w.check_faults().unwrap();
    }
    let dp = (momentum(&w) - p0).abs().max();
    eprintln!("{across} contacts through faces sampled, {wrapped} wraps, |ΔP| = {dp:e} of {scale:e}");
    assert!(
        contacts > 50 && across > 100 && wrapped > 100,
        "{contacts} contacts, {across} through faces, {wrapped} wraps"
    );
    assert!(dp < 1e-12 * scale, "momentum changed by {dp:e} (scale {scale:e})");
    // Every particle is in the box but for what it drifted since the last list build.
    let x = &w.state.particles.position;
    assert!(x
        .iter()
        .all(|x| (0..3).all(|k| x[k] > -1.0001e-4 && x[k] < hi[k] + 1.0001e-4)));
}

/// A bed periodic in x and y, floor and lid walls in z, collapsing under gravity with friction
/// and (optionally) rolling resistance; stored in random order if `shuffled` (the deferred
/// path at several threads).
fn periodic_bed(threads: usize, steps: u64, shuffled: bool, simd: Option<SimdLevel>, rolling: f64) -> DemWorld {
    let (mut p, hi) = lattice([12, 12, 8], 1.05e-3, 1.0e-3, 0.3, 5, 4);
    if shuffled {
        use rand::seq::SliceRandom;
        use rand::SeedableRng;
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.shuffle(&mut rand_pcg::Pcg64::seed_from_u64(2));
        let mut q = Particles::default();
        for &i in &order {
            q.push(p.position[i], p.velocity[i], p.spin[i], p.radius[i], 2500.0, 0);
        }
        p = q;
    }
    let mut law = soft_glass(0.5, 0.5);
    law.rolling_friction = rolling;
    let walls: Vec<PlaneWall> = cfddem::dem::walls::box_walls(Vec3::zeros(), hi, 0)
        .into_iter()
        .filter(|w| w.normal.z != 0.0)
        .collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut w = DemWorld::new(
            p,
            walls,
            ContactTable::uniform(law),
            Vec3::new(0.0, 0.0, -9.81),
            1.0e-5,
            Vec3::zeros(),
            hi,
            2.0e-4,
        );
        w.set_periodic([true, true, false]).unwrap();
        if shuffled {
            // Kept in random order (no spatial sort), so that the deferred path stays busy.
            w.state.sort_interval = 0;
        }
        if let Some(level) = simd {
            w.set_simd(level).unwrap();
        }
        // In blocks, as a coupled run steps it.
        let mut left = steps;
        while left > 0 {
            let k = left.min(37);
            w.run_steps(k);
            left -= k;
        }
        w
    })
}

/// Positions, velocities, spins and contact springs as bits.
fn state_bits(w: &DemWorld) -> Vec<u64> {
    let p = &w.state.particles;
    let mut v: Vec<u64> = (0..p.len())
        .flat_map(|i| {
            p.position[i]
                .iter()
                .chain(p.velocity[i].iter())
                .chain(p.spin[i].iter())
                .map(|x| x.to_bits())
                .collect::<Vec<_>>()
        })
        .collect();
    v.extend(
        w.state
            .neighbours
            .history
            .iter()
            .flat_map(|h| h.iter().map(|x| x.to_bits())),
    );
    v
}

/// The periodic bed gives the same bits at 1, 2 and 3 threads (in index order and in random
/// order) and at every instruction set this CPU runs, with and without rolling resistance
/// (the two hand-outs), with contacts through the faces.
#[test]
fn a_periodic_bed_gives_the_same_bits_at_any_thread_count_and_simd_level() {
    for (rolling, shuffled) in [(0.05, false), (0.0, true)] {
        let one = periodic_bed(1, 2000, shuffled, None, rolling);
        assert!(one.state.contact_count() > 1000, "dense: {}", one.state.contact_count());
        let across = contacts_across(&one);
        assert!(across > 50, "{across} contacts through faces");
        assert!(one.state.neighbours.builds > 2);
        let bits = state_bits(&one);
        for threads in [2, 3] {
            assert!(
                state_bits(&periodic_bed(threads, 2000, shuffled, None, rolling)) == bits,
                "1 and {threads} threads differ (rolling {rolling}, shuffled {shuffled})"
            );
        }
        for level in SimdLevel::ALL {
            if !level.available() {
                eprintln!("this CPU has no {level}: not compared");
                continue;
            }
            assert!(
                state_bits(&periodic_bed(2, 2000, shuffled, Some(level), rolling)) == bits,
                "{level} differs (rolling {rolling}, shuffled {shuffled})"
            );
        }
    }
}

/// The largest distance between the engine's and the reference's positions (over the
/// diameter, modulo the period along the periodic axes), velocities (over the largest speed)
/// and spins (over the largest spin), particle by particle matched by id (the engine puts
/// its particles in spatial order; the reference keeps them as given).
fn differences(engine: &Particles, reference: &Particles, hi: Vec3, axes: [bool; 3]) -> f64 {
    let largest = |a: &[Vec3]| a.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let (speed, spin) = (largest(&reference.velocity), largest(&reference.spin));
    let at: std::collections::HashMap<u32, usize> = engine.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    assert_eq!(at.len(), reference.len(), "the same particles, each id once");
    let mut worst: f64 = 0.0;
    for (r, id) in reference.id.iter().enumerate() {
        let e = at[id];
        let mut d = engine.position[e] - reference.position[r];
        let s = periodic::nearest_image_shift(&d, &Vec3::zeros(), &hi, axes);
        for k in 0..3 {
            d[k] -= s[k] as f64 * hi[k];
        }
        worst = worst
            .max(d.norm() / (2.0 * reference.radius[r]))
            .max((engine.velocity[e] - reference.velocity[r]).norm() / speed)
            .max((engine.spin[e] - reference.spin[r]).norm() / spin);
    }
    worst
}

/// The periodic bed, settled 1,500 steps by the engine, then run side by side with the
/// periodic reference stepper (every pair at its nearest image, all pairs tested) for 400
/// steps from fresh springs, at 1 and 2 threads, compared every 20: positions (modulo the
/// period), velocities and spins within 1e-9 of their scales, the same contact count at every
/// comparison, with contacts through the faces, sliding ones among them, and list builds that
/// wrap particles. (The engine's kernel arranges the law's arithmetic otherwise and sums in
/// another order: round-off, growing as collisions amplify it; see reference_stepper.rs.)
#[test]
fn a_periodic_bed_agrees_with_the_reference() {
    let settled = periodic_bed(2, 1500, false, None, 0.05);
    let (hi, axes) = (settled.state.bounds_hi, settled.state.periodic);
    let mut start = periodic_bed(1, 0, false, None, 0.05);
    start.state.particles = settled.state.particles.clone();
    let pools: Vec<_> = [1, 2]
        .iter()
        .map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap())
        .collect();
    let mut engines = [
        DemWorld::from_state(start.state.clone()),
        DemWorld::from_state(start.state.clone()),
    ];
    let mut p = start.state.particles.clone();
    let mut reference = ReferenceStepper::periodic(Vec3::zeros(), hi, axes);
    let (mut worst, mut across, mut sliding): (f64, usize, usize) = (0.0, 0, 0);
    let builds0 = engines[0].state.neighbours.builds;
    for block in 1..=20 {
        for _ in 0..20 {
            reference.step(
                &mut p,
                &start.state.walls,
                &start.state.laws,
                start.state.gravity,
                start.state.dt,
            );
        }
        sliding = sliding.max(reference.sliding);
        for (engine, pool) in engines.iter_mut().zip(&pools) {
            pool.install(|| engine.run_steps(20));
            let d = differences(&engine.state.particles, &p, hi, axes);
            assert!(d < 1e-9, "step {}: {d:e} from the reference", 20 * block);
            assert_eq!(
                engine.state.contact_count(),
                reference.contact_count(),
                "step {}",
                20 * block
            );
            worst = worst.max(d);
            across = across.max(contacts_across(engine));
        }
    }
    let builds = engines[0].state.neighbours.builds - builds0;
    eprintln!("largest difference {worst:e}; {across} contacts through faces, {sliding} sliding, {builds} list builds");
    assert!(
        across > 50 && sliding > 100 && builds >= 4,
        "{across} through faces, {sliding} sliding, {builds} builds"
    );
}
