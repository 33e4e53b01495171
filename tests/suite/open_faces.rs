//! Particles leaving through open faces (`DemWorld::remove_past`) and inserted between steps
//! (`DemWorld::insert`): what remains keeps its bits and contact history, the removed mass and
//! momentum are what left, and a state saved after either continues to the bit.

use crate::common::*;
use cfddem::dem::{
    BoxFace, ContactTable, DampingModel, DemWorld, Material, NewParticle, PairProps, Particles, PlaneWall, Vec3,
};
use std::collections::HashMap;

const R: f64 = 0.5e-3;

/// A frictional bed of 144 spheres (on a lattice, slightly overlapping) collapsing in a box
/// periodic in y, closed in z and at x-min, open at its x-max face; a sphere sliding on the
/// floor apart from it (index 1), and one sphere past the open face (index 0).
fn bed_with_a_slider() -> DemWorld {
    let (lat, hi) = lattice([6, 6, 4], 0.999e-3, 1.0e-3, 0.2, 9, 2);
    let hi = Vec3::new(3.0 * hi.x, hi.y, hi.z);
    let mut p = Particles::default();
    p.push(
        Vec3::new(hi.x + 0.2e-3, 3e-3, 3e-3),
        Vec3::new(0.1, 0.0, 0.0),
        Vec3::zeros(),
        R,
        2500.0,
        0,
    );
    p.push(
        Vec3::new(8e-3, 3e-3, R - 1e-6),
        Vec3::new(0.4, 0.0, 0.0),
        Vec3::zeros(),
        R,
        2500.0,
        0,
    );
    for i in 0..lat.len() {
        p.push(lat.position[i], lat.velocity[i], Vec3::zeros(), R, 2500.0, 0);
    }
    let walls: Vec<PlaneWall> = cfddem::dem::walls::box_walls(Vec3::zeros(), hi, 0)
        .into_iter()
        .filter(|w| w.normal.x >= 0.0 && w.normal.y == 0.0)
        .collect();
    let mut w = DemWorld::new(
        p,
        walls,
        ContactTable::uniform(soft_glass(0.5, 0.5)),
        Vec3::new(0.0, 0.0, -9.81),
        1.0e-5,
        Vec3::zeros(),
        hi,
        2.0e-4,
    );
    w.set_periodic([false, true, false]).unwrap();
    w
}

/// Every pair's spring by the pair, with `index` renumbering the particles.
fn springs(w: &DemWorld, index: impl Fn(u32) -> u32) -> HashMap<(u32, u32), [u64; 3]> {
    let nl = &w.state.neighbours;
    (0..nl.pair_count())
        .filter(|&k| nl.history[k] != Vec3::zeros())
        .map(|k| {
            (
                (index(nl.pair_i[k]), index(nl.pair_j[k])),
                nl.history[k].map(f64::to_bits).into(),
            )
        })
        .collect()
}

/// Particle i's position, velocity, spin, force, torque and wall springs as bits.
fn particle_bits(w: &DemWorld, i: usize) -> Vec<u64> {
    let (p, s) = (&w.state.particles, &w.state);
    let nw = s.walls.len();
    let mut v: Vec<u64> = Vec::new();
    for a in [p.position[i], p.velocity[i], p.spin[i], p.force[i], p.torque[i]] {
        v.extend(a.iter().map(|x| x.to_bits()));
    }
    for h in &s.wall_history[i * nw..(i + 1) * nw] {
        v.extend(h.iter().map(|x| x.to_bits()));
    }
    v
}

/// Removing the particle past the open face (index 0) and, in another run, inserting one in
/// free space leave the bed and the sliding sphere as they would have been: after 300 more
/// steps every remaining particle's state, force and wall springs and every pair's spring are
/// the same bits as in the run without either, and the slider is still sliding (its floor
/// contact's tangential force at the Coulomb limit μ F_n, to 1e-9).
#[test]
fn removal_and_insertion_leave_the_other_particles_and_their_histories_alone() {
    let mut base = bed_with_a_slider();
    base.run_steps(1500);
    let mut removed = DemWorld::from_state(base.state.clone());
    let mut inserted = DemWorld::from_state(base.state.clone());
    let n = base.state.particles.len();
    let out = removed.remove_past(&[BoxFace::XMax]);
    assert_eq!(out.removed, vec![0], "only the sphere past the open face");
    assert_eq!(out.count, vec![1]);
    assert_eq!(out.mass, vec![base.state.particles.mass[0]]);
    let new = NewParticle {
        position: Vec3::new(10e-3, 3e-3, 4e-3),
        velocity: Vec3::zeros(),
        spin: Vec3::zeros(),
        radius: R,
        density: 2500.0,
        material: 0,
    };
    assert_eq!(inserted.insert(&[new]).unwrap(), n..n + 1);
    for w in [&mut base, &mut removed, &mut inserted] {
        for _ in 0..10 {
            w.run_steps(30);
        }
    }
    for i in 1..n {
        assert_eq!(
            particle_bits(&removed, i - 1),
            particle_bits(&base, i),
            "particle {i} after a removal"
        );
        assert_eq!(
            particle_bits(&inserted, i),
            particle_bits(&base, i),
            "particle {i} after an insertion"
        );
    }
    let nl = &base.state.neighbours;
    let across = (0..nl.pair_count())
        .filter(|&k| base.state.pair_overlap[k] > 0.0 && nl.pair_shift[k] != cfddem::dem::periodic::NO_SHIFT)
        .count();
    assert!(across > 0, "{across} contacts through the periodic y faces");
    let base_springs = springs(&base, |i| i);
    assert!(base_springs.len() > 30, "{} springs", base_springs.len());
    let without_0: HashMap<_, _> = base_springs
        .iter()
        .filter(|(k, _)| k.0 != 0)
        .map(|(k, v)| (*k, *v))
        .collect();
    assert_eq!(springs(&removed, |i| i + 1), without_0);
    assert_eq!(springs(&inserted, |i| i), base_springs);
    // The inserted sphere fell, alone.
    let q = &inserted.state.particles;
    assert!(q.position[n].z < 4e-3 && q.velocity[n].z < 0.0);
    // The slider: its wall contact (force minus gravity) at the Coulomb limit.
    let p = &removed.state.particles;
    let f = p.force[0] - removed.state.gravity * p.mass[0];
    let (f_n, f_t) = (f.z, (f.x * f.x + f.y * f.y).sqrt());
    assert!(p.velocity[0].x > 0.1 && f_n > 0.0, "v {:?}, F {f:?}", p.velocity[0]);
    assert!((f_t / f_n - 0.5).abs() < 1e-9, "F_t / F_n = {}", f_t / f_n);
}

/// Two materials of different density (glass 2500, steel 7800) fall out of a box with an
/// open floor under gravity; removed every 20 steps, the count and mass removed per material
/// are what left: the initial count and mass minus what remains (mass to 1e-12), every removed
/// particle was below the floor and every remaining one is above it.
#[test]
fn the_removed_mass_is_the_mass_that_left() {
    let (lat, hi) = lattice([6, 6, 6], 1.1e-3, 1.0e-3, 0.3, 4, 0);
    let mut p = Particles::default();
    for i in 0..lat.len() {
        let steel = i % 3 == 0;
        let density = if steel { 7800.0 } else { 2500.0 };
        p.push(
            lat.position[i],
            lat.velocity[i],
            Vec3::zeros(),
            R,
            density,
            steel as u16,
        );
    }
    let material = |name: &str, density: f64| Material {
        name: name.into(),
        density,
        youngs_modulus: 5.0e6,
        poisson_ratio: 0.3,
        restitution: 0.5,
        friction: 0.5,
        rolling_friction: 0.0,
    };
    let props = PairProps {
        restitution: 0.5,
        friction: 0.5,
        rolling_friction: 0.0,
    };
    let laws = ContactTable::new(
        &[material("glass", 2500.0), material("steel", 7800.0)],
        &[props; 4],
        DampingModel::Exact,
    );
    let walls: Vec<PlaneWall> = cfddem::dem::walls::box_walls(Vec3::zeros(), hi, 0)
        .into_iter()
        .filter(|w| w.normal.z <= 0.0)
        .collect();
    let mut w = DemWorld::new(
        p,
        walls,
        laws,
        Vec3::new(0.0, 0.0, -9.81),
        1.0e-5,
        Vec3::zeros(),
        hi,
        2.0e-4,
    );
    let per_material = |p: &Particles| {
        let (mut count, mut mass) = ([0usize; 2], [0.0f64; 2]);
        for i in 0..p.len() {
            count[p.material[i] as usize] += 1;
            mass[p.material[i] as usize] += p.mass[i];
        }
        (count, mass)
    };
    let (count0, mass0) = per_material(&w.state.particles);
    let (mut count_out, mut mass_out) = ([0usize; 2], [0.0f64; 2]);
    for _ in 0..150 {
        w.run_steps(20);
        let below: Vec<usize> = (0..w.state.particles.len())
            .filter(|&i| w.state.particles.position[i].z < 0.0)
            .collect();
        let out = w.remove_past(&[BoxFace::ZMin]);
        assert_eq!(out.removed, below);
        for m in 0..2 {
            count_out[m] += out.count[m];
            mass_out[m] += out.mass[m];
        }
        assert!(w.state.particles.position.iter().all(|x| x.z >= 0.0));
        w.check_faults().unwrap();
    }
    let (count1, mass1) = per_material(&w.state.particles);
    eprintln!("removed {count_out:?} of {count0:?}, {mass_out:?} kg");
    assert!(count_out[0] > 20 && count_out[1] > 10 && count1[0] + count1[1] > 20);
    for m in 0..2 {
        assert_eq!(count_out[m] + count1[m], count0[m]);
        let left = mass0[m] - mass1[m];
        assert!(
            (mass_out[m] - left).abs() <= 1e-12 * mass0[m],
            "material {m}: {} vs {left}",
            mass_out[m]
        );
    }
}

/// Momentum accounting, no gravity, no walls: (1) two spheres touching through the open x-max
/// face, the outer one removed at a step boundary: after the next step the inner one's momentum
/// is the pair's before minus `Outflow::momentum`, to 1e-15 of it (the contact's share of the
/// half kick, which `momentum` counts, is far above that); (2) a colliding cloud whose spheres
/// leave through every face, removed every 10 steps: the remaining momentum plus all removed
/// is the initial momentum to 1e-12 Σ m|v|, with removed spheres touching remaining ones.
#[test]
fn momentum_after_is_momentum_before_minus_the_removed() {
    let law = soft_glass(0.5, 0.5);
    let hi = Vec3::repeat(10e-3);
    let mut p = Particles::default();
    p.push(
        Vec3::new(hi.x - 0.4 * R, 5e-3, 5e-3),
        Vec3::new(0.05, 0.02, 0.0),
        Vec3::zeros(),
        R,
        2500.0,
        0,
    );
    p.push(
        Vec3::new(hi.x + 1.4 * R, 5e-3 + 0.3 * R, 5e-3),
        Vec3::new(0.1, 0.0, 0.01),
        Vec3::zeros(),
        R,
        2500.0,
        0,
    );
    let mut w = DemWorld::new(
        p,
        vec![],
        ContactTable::uniform(law),
        Vec3::zeros(),
        1e-5,
        Vec3::zeros(),
        hi,
        2e-4,
    );
    w.compute_forces();
    assert_eq!(w.state.contact_count(), 1);
    let p = &w.state.particles;
    let before = p.velocity[0] * p.mass[0] + p.velocity[1] * p.mass[1];
    let half_kick = p.force[1] * (0.5 * w.state.dt);
    let out = w.remove_past(&[BoxFace::XMax]);
    assert_eq!(out.removed, vec![1]);
    w.run_steps(1);
    let after = w.state.particles.velocity[0] * w.state.particles.mass[0];
    let miss = (after - (before - out.momentum)).norm();
    assert!(miss <= 1e-15 * before.norm(), "{miss:e} of {:e}", before.norm());
    assert!(
        half_kick.norm() > 1e6 * miss.max(1e-30),
        "the contact's half kick {:e}",
        half_kick.norm()
    );

    let (p, hi) = lattice([7, 7, 7], 1.05e-3, 1.0e-3, 0.4, 21, 0);
    let mut law = soft_glass(0.5, 0.5);
    law.rolling_friction = 0.1;
    // The open box cuts through the cloud's outer layer: the first removals take spheres that
    // touch the ones inside.
    let (lo, hi) = (Vec3::repeat(1.2e-3), hi - Vec3::repeat(1.2e-3));
    let mut w = DemWorld::new(p, vec![], ContactTable::uniform(law), Vec3::zeros(), 1e-5, lo, hi, 2e-4);
    let momentum = |w: &DemWorld| {
        let p = &w.state.particles;
        (0..p.len()).fold(Vec3::zeros(), |s, i| s + p.velocity[i] * p.mass[i])
    };
    let p0 = momentum(&w);
    let scale: f64 = (0..w.state.particles.len())
        .map(|i| w.state.particles.mass[i] * w.state.particles.velocity[i].norm())
        .sum();
    let (mut gone, mut touching) = (Vec3::zeros(), 0);
    for _ in 0..300 {
        w.run_steps(10);
        let miss = (momentum(&w) + gone - p0).abs().max();
        assert!(miss < 1e-12 * scale, "{miss:e} (scale {scale:e})");
        let s = &w.state;
        let past = |i: u32| {
            BoxFace::ALL
                .iter()
                .any(|f| f.passed(&s.particles.position[i as usize], &s.bounds_lo, &s.bounds_hi))
        };
        let nl = &s.neighbours;
        touching += (0..nl.pair_count())
            .filter(|&k| s.pair_overlap[k] > 0.0 && past(nl.pair_i[k]) != past(nl.pair_j[k]))
            .count();
        gone += w.remove_past(&BoxFace::ALL).momentum;
    }
    let left = w.state.particles.len();
    eprintln!("{left} of 343 left, {touching} removed spheres touching remaining ones");
    assert!(left < 250 && touching > 0, "{left} left, {touching} touching");
}

/// Insertion, then removal, each followed by a save (the state through postcard, as a
/// checkpoint holds it) and a restore: the restored world, on 2 threads, continues to the same
/// bits as the original on 1 thread. A chute: periodic in y, floor, lid and an x-min wall,
/// gravity tilted towards the open x-max face.
#[test]
fn a_state_saved_after_an_insertion_or_a_removal_continues_to_the_bit() {
    let (p, hi) = lattice([6, 6, 5], 0.999e-3, 1.0e-3, 0.2, 8, 3);
    let walls: Vec<PlaneWall> = cfddem::dem::walls::box_walls(Vec3::zeros(), hi, 0)
        .into_iter()
        .filter(|w| w.normal.y == 0.0 && w.normal.x >= 0.0)
        .collect();
    let mut w = DemWorld::new(
        p,
        walls,
        ContactTable::uniform(soft_glass(0.5, 0.5)),
        Vec3::new(4.0, 0.0, -9.0),
        1e-5,
        Vec3::zeros(),
        hi,
        2e-4,
    );
    w.set_periodic([false, true, false]).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let save = |w: &DemWorld| postcard::to_allocvec(&w.state).unwrap();
    let restore = |bytes: &[u8]| DemWorld::from_state(postcard::from_bytes(bytes).unwrap());
    let continues = |w: &mut DemWorld, what: &str| {
        let mut back = restore(&save(w));
        assert!(save(&back) == save(w), "{what}: the state does not round-trip");
        one.install(|| w.run_steps(200));
        two.install(|| back.run_steps(200));
        assert!(save(&back) == save(w), "{what}: the restored run differs");
    };
    one.install(|| w.run_steps(300));
    let new: Vec<NewParticle> = (0..12)
        .map(|k| NewParticle {
            position: Vec3::new(1e-3 + 2e-3 * (k % 3) as f64, 1.5e-3 * (k / 3) as f64, hi.z - 1e-3),
            velocity: Vec3::new(0.0, 0.05, -0.2),
            spin: Vec3::zeros(),
            radius: R,
            density: 2500.0,
            material: 0,
        })
        .collect();
    let n = w.state.particles.len();
    assert_eq!(w.insert(&new).unwrap(), n..n + 12);
    continues(&mut w, "after an insertion");
    let (mut removals, mut contacts) = (0, 0);
    for _ in 0..40 {
        one.install(|| w.run_steps(25));
        contacts = contacts.max(w.state.contact_count());
        let out = w.remove_past(&[BoxFace::XMax]);
        if !out.removed.is_empty() {
            removals += out.total();
            continues(&mut w, "after a removal");
        }
    }
    assert!(removals > 5 && contacts > 50, "{removals} removed, {contacts} contacts");
}

/// Bad new particles are refused, with nothing inserted.
#[test]
fn bad_new_particles_are_refused() {
    let mut w = bed_with_a_slider();
    let n = w.state.particles.len();
    let good = NewParticle {
        position: Vec3::new(1e-3, 1e-3, 4e-3),
        velocity: Vec3::zeros(),
        spin: Vec3::zeros(),
        radius: R,
        density: 2500.0,
        material: 0,
    };
    let bad = [
        NewParticle { radius: 0.0, ..good },
        NewParticle {
            density: f64::NAN,
            ..good
        },
        NewParticle { material: 1, ..good },
        NewParticle {
            velocity: Vec3::new(f64::INFINITY, 0.0, 0.0),
            ..good
        },
    ];
    for b in bad {
        let e = w.insert(&[good, b]).unwrap_err();
        assert!(e.contains("new particle 1"), "{e}");
        assert_eq!(w.state.particles.len(), n);
    }
}
