//! Conservation laws and determinism of the DEM integrator.

use crate::common;
use cfddem::dem::diagnostics::diagnostics;
use cfddem::dem::{ContactTable, DemWorld, Particles, SimdLevel, Vec3};
use common::*;

#[test]
fn elastic_frictionless_gas_conserves_energy() {
    // 1,000 spheres (d = 1 mm, dem-bed material, e = 1, μ = 0) with random velocities up to
    // 0.5 m/s in a closed box, no gravity: 10^5 steps at Δt = 1e-6 s (≈ 0.016 T_R, ~100 steps per
    // contact at 0.5 m/s). Total energy (kinetic + Hertz elastic) drifts < 0.1 %.
    let (p, hi) = lattice([10, 10, 10], 2.0e-3, 1.0e-3, 0.5, 7, 0);
    let law = soft_glass(1.0, 0.0);
    let mut w = DemWorld::new(
        p,
        box_walls(hi),
        ContactTable::uniform(law),
        Vec3::zeros(),
        1.0e-6,
        Vec3::zeros(),
        hi,
        2.0e-4,
    );
    w.state.max_overlap_fraction = 0.5;
    let e0 = diagnostics(&w.state).total_energy();
    let mut worst: f64 = 0.0;
    let mut collisions = 0;
    for s in 0..100_000 {
        w.step();
        if s % 1000 == 999 {
            let d = diagnostics(&w.state);
            collisions += d.contacts;
            worst = worst.max((d.total_energy() - e0).abs() / e0);
        }
    }
    assert!(collisions > 100, "the gas must collide: {collisions} contacts sampled");
    assert!(worst < 1.0e-3, "energy drift {worst:e}");
    w.check_faults().unwrap();
}

#[test]
fn isolated_cloud_conserves_linear_momentum() {
    // A cloud of 512 spheres with random velocities, no walls, no gravity, with damping (e = 0.5),
    // friction (μ = 0.5) and rolling friction: pair forces are exactly antisymmetric, so the total
    // momentum changes only by summation round-off: |ΔP| < 1e-12 Σ m|v|.
    let (p, hi) = lattice([8, 8, 8], 1.05e-3, 1.0e-3, 0.3, 11, 0);
    let mut law = soft_glass(0.5, 0.5);
    law.rolling_friction = 0.1;
    let mut w = DemWorld::new(
        p,
        vec![],
        ContactTable::uniform(law),
        Vec3::zeros(),
        1.0e-5,
        Vec3::repeat(-0.05),
        hi + Vec3::repeat(0.05),
        2.0e-4,
    );
    let d0 = diagnostics(&w.state);
    let scale: f64 = (0..w.state.particles.len())
        .map(|i| w.state.particles.mass[i] * w.state.particles.velocity[i].norm())
        .sum();
    let mut contacts = 0;
    for _ in 0..5000 {
        w.step();
        contacts = contacts.max(w.state.contact_count());
    }
    let d1 = diagnostics(&w.state);
    assert!(contacts > 50, "the cloud must collide: {contacts}");
    assert!(
        d1.kinetic_translational < d0.kinetic_translational,
        "damping must dissipate"
    );
    for k in 0..3 {
        let dp = (d1.momentum[k] - d0.momentum[k]).abs();
        assert!(
            dp < 1e-12 * scale,
            "momentum component {k} changed by {dp:e} (scale {scale:e})"
        );
    }
}

/// Spheres in the closed box [0, hi] under gravity, Δt = 1e-5 s.
fn boxed_bed(p: cfddem::dem::Particles, hi: Vec3, law: cfddem::dem::ContactLaw, skin: f64) -> DemWorld {
    DemWorld::new(
        p,
        box_walls(hi),
        ContactTable::uniform(law),
        Vec3::new(0.0, 0.0, -9.81),
        1.0e-5,
        Vec3::zeros(),
        hi,
        skin,
    )
}

fn dense_bed(threads: usize, steps: usize, shuffled: bool) -> DemWorld {
    dense_bed_at(threads, steps, shuffled, None, 0.05)
}

fn dense_bed_at(threads: usize, steps: usize, shuffled: bool, simd: Option<SimdLevel>, rolling: f64) -> DemWorld {
    // 4,000 spheres (lattice spacing 1.05 d) collapsing under gravity with friction, damping and
    // rolling resistance (`rolling`) in a closed box: a dense, sheared packing with many
    // contacts. Without rolling resistance the DEM hands a batch's results out by other code
    // (vectors at AVX-512), so the bit tests run both.
    let (mut p, hi) = lattice([20, 20, 10], 1.05e-3, 1.0e-3, 0.2, 3, 5);
    if shuffled {
        // Stored in random order, most particles have partners far away in index: with several
        // threads most of them are summed after the barrier (the DEM's deferred path).
        use rand::seq::SliceRandom;
        use rand::SeedableRng;
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.shuffle(&mut rand_pcg::Pcg64::seed_from_u64(11));
        let mut q = Particles::default();
        for &i in &order {
            q.push(p.position[i], p.velocity[i], p.spin[i], p.radius[i], 2500.0, 0);
        }
        p = q;
    }
    let mut law = soft_glass(0.5, 0.5);
    law.rolling_friction = rolling;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut w = boxed_bed(p, hi, law, 2.0e-4);
        if shuffled {
            // Kept in random order (no spatial sort), so that the deferred path stays busy.
            w.state.sort_interval = 0;
        }
        if let Some(level) = simd {
            w.set_simd(level).unwrap();
        }
        for _ in 0..steps {
            w.step();
        }
        w
    })
}

/// Positions, velocities and spins, and the contact springs, as bits.
fn state_bits(w: &DemWorld) -> (Vec<u64>, Vec<u64>) {
    let p = &w.state.particles;
    let state = (0..p.len())
        .flat_map(|i| {
            p.position[i]
                .iter()
                .chain(p.velocity[i].iter())
                .chain(p.spin[i].iter())
                .map(|x| x.to_bits())
                .collect::<Vec<_>>()
        })
        .collect();
    let springs = w
        .state
        .neighbours
        .history
        .iter()
        .flat_map(|h| h.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        .collect();
    (state, springs)
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    let a = dense_bed(1, 10_000, false);
    assert!(a.state.contact_count() > 4000, "must be dense");
    assert!(a.state.neighbours.builds > 1, "the list must have been rebuilt");
    let (bits_a, springs_a) = state_bits(&a);
    // 3 threads: a member between two others, whose first particles wait for the one before.
    for threads in [2, 3] {
        let (bits, springs) = state_bits(&dense_bed(threads, 10_000, false));
        assert!(bits == bits_a, "1 and {threads} threads differ");
        assert!(
            springs == springs_a,
            "contact history differs between 1 and {threads} threads"
        );
    }
    // The same in random storage order, where most particles take the deferred path.
    let a = dense_bed(1, 3_000, true);
    let b = dense_bed(2, 3_000, true);
    assert!(
        state_bits(&a) == state_bits(&b),
        "1 and 2 threads differ in random storage order"
    );
    // Without rolling resistance (the other hand-out), in both storage orders.
    for shuffled in [false, true] {
        let a = dense_bed_at(1, 3_000, shuffled, None, 0.0);
        let b = dense_bed_at(2, 3_000, shuffled, None, 0.0);
        assert!(
            state_bits(&a) == state_bits(&b),
            "1 and 2 threads differ without rolling resistance (shuffled: {shuffled})"
        );
    }
}

/// The near list (pairs close to contact, tested instead of the whole Verlet list while no
/// particle can have crossed half its gap) must change no bit: the collapsing frictional bed,
/// fast at first (no near list), then slowing (near lists built, lasting a few steps and then
/// many), stepped in blocks as a coupled run steps it, with 1 and 2 threads.
#[test]
fn the_near_list_changes_no_bit() {
    let run = |threads: usize, near: bool| {
        let (p, hi) = lattice([20, 20, 10], 1.05e-3, 1.0e-3, 0.02, 3, 5);
        let mut law = soft_glass(0.5, 0.5);
        law.rolling_friction = 0.05;
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut w = boxed_bed(p, hi, law, 2.0e-4);
            w.use_near_list(near);
            let mut used_at = Vec::new();
            for block in 0..80 {
                w.run_steps(if block % 2 == 0 { 97 } else { 1 });
                used_at.push(w.near_list_report());
            }
            (w, used_at)
        })
    };
    for threads in [1, 2] {
        let (with, report) = run(threads, true);
        let (without, off) = run(threads, false);
        assert!(
            off.iter().all(|r| *r == (0, 0)),
            "a near list was built while switched off"
        );
        let (builds, _) = report[report.len() - 1];
        let in_use = report.iter().filter(|r| r.1 > 0).count();
        eprintln!(
            "{threads} thread(s): {builds} near-list builds in {} steps, in use after {in_use} of {} blocks",
            with.state.steps,
            report.len()
        );
        assert!(
            builds >= 10 && builds * 4 < with.state.steps,
            "{builds} builds in {} steps: the near list must be built and used",
            with.state.steps
        );
        assert!(
            in_use >= 10 && in_use < report.len(),
            "the near list in use after {in_use} of {} blocks",
            report.len()
        );
        assert!(with.state.contact_count() > 4000, "must be dense");
        assert!(
            state_bits(&with) == state_bits(&without),
            "the near list changed the result ({threads} thread(s))"
        );
    }
}

#[test]
fn every_simd_level_gives_identical_bits() {
    // The contact test and the contact law exist as plain, AVX2 and AVX-512 code (chosen at run
    // time): each must perform the same IEEE operations in the same order. Levels this CPU
    // lacks are skipped, and said so.
    let levels: Vec<SimdLevel> = SimdLevel::ALL.into_iter().filter(|l| l.available()).collect();
    for l in SimdLevel::ALL.into_iter().filter(|l| !l.available()) {
        eprintln!("this CPU has no {l}: not compared");
    }
    for rolling in [0.05, 0.0] {
        let reference = dense_bed_at(2, 3_000, false, Some(SimdLevel::Baseline), rolling);
        assert!(reference.state.contact_count() > 4000, "must be dense");
        let bits = state_bits(&reference);
        for &level in &levels[1..] {
            assert!(
                state_bits(&dense_bed_at(2, 3_000, false, Some(level), rolling)) == bits,
                "{level} differs from the baseline code (rolling friction {rolling})"
            );
        }
    }
}

#[test]
fn contact_history_survives_neighbour_rebuilds() {
    // The same frictional bed with a skin of 0.2 d (many list rebuilds) and 1.0 d (few): the
    // contact history is carried across every rebuild, so the two runs agree to the bit.
    let run = |skin: f64| {
        let (p, hi) = lattice([10, 10, 10], 1.05e-3, 1.0e-3, 0.2, 5, 5);
        let law = soft_glass(0.5, 0.5);
        let mut w = boxed_bed(p, hi, law, skin);
        for _ in 0..5_000 {
            w.step();
        }
        w
    };
    let a = run(2.0e-4);
    let b = run(1.0e-3);
    assert!(
        a.state.neighbours.builds > 3 * b.state.neighbours.builds,
        "builds {} vs {}",
        a.state.neighbours.builds,
        b.state.neighbours.builds
    );
    assert!(a.state.contact_count() > 1000);
    let same = (0..a.state.particles.len()).all(|i| {
        a.state.particles.position[i] == b.state.particles.position[i]
            && a.state.particles.spin[i] == b.state.particles.spin[i]
    });
    assert!(same, "history lost or changed at a rebuild");
}
