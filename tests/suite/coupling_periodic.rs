//! The coupling on a mesh with periodic axes (`CouplerSettings::periodic`,
//! `VoidFraction::with_periodic`, `CellInterpolator::with_periodic`): every void-fraction method
//! conserves the solid volume with particles straddling and past the periodic faces, puts a
//! straddling particle's volume on both sides, and is invariant under a shift by whole cells
//! through the face; the interpolation uses the cells across the face; the whole exchange is
//! invariant under such a shift.

use cfddem::coupling::*;
use cfddem::dem::Particles;
use cfddem::mesh::RectilinearMesh;
use rand::{Rng, SeedableRng};

const METHODS: [VoidFractionMethod; 5] = [
    VoidFractionMethod::Centre,
    VoidFractionMethod::Divided { samples_per_axis: 5 },
    VoidFractionMethod::Divided { samples_per_axis: 8 },
    VoidFractionMethod::Kernel { bandwidth: 2.0 },
    VoidFractionMethod::Kernel { bandwidth: 0.5 },
];

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// `count` spheres of radius 0.3 to 1 mm, a third of them within a radius of the periodic x
/// faces (some centres up to 0.3 mm past them, as the DEM leaves them between list builds).
fn particles(lo: Vec3, hi: Vec3, count: usize, seed: u64) -> Particles {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut p = Particles::default();
    for k in 0..count {
        let r = rng.gen_range(0.3e-3..1.0e-3);
        let x = match k % 3 {
            0 => lo.x + rng.gen_range(-0.3e-3..r),
            1 => hi.x - rng.gen_range(-0.3e-3..r),
            _ => rng.gen_range(lo.x..hi.x),
        };
        let y = rng.gen_range(lo.y + r..hi.y - r);
        let z = rng.gen_range(lo.z..hi.z);
        p.push(Vec3::new(x, y, z), Vec3::zeros(), Vec3::zeros(), r, 2500.0, 0);
    }
    p
}

/// On a graded mesh periodic in x and z (walls in y): Σ_c solid_c = Σ_i V_i to 1e-12 and each
/// particle's shares sum to 1 for every method; one cell entry per cell; a sphere straddling
/// the x-min face puts a share of at least 5 % of the other's into each of the first and the last x cells
/// (divided, kernel), and the
/// centre method gives a centre just past it to the last x cell.
#[test]
fn every_method_conserves_the_volume_and_wraps_a_straddling_particle() {
    let (lo, hi) = (Vec3::zeros(), Vec3::new(0.012, 0.01, 0.006));
    let mesh = RectilinearMesh::graded(lo, hi, [7, 5, 4], [2.0, 0.5, 1.5]);
    let axes = [true, false, true];
    let p = particles(lo, hi, 60, 4);
    let total: f64 = (0..p.len()).map(|i| p.volume(i)).sum();
    let [nx, _, _] = mesh.dims();
    for method in METHODS {
        let mut vf = VoidFraction::new(method, 0.0).with_periodic(axes);
        vf.compute(&mesh, &p.position, &p.radius);
        let solid: f64 = vf.solid_volume().iter().sum();
        assert!(rel(solid, total) < 1e-12, "{method:?}: {solid} vs {total}");
        for i in 0..p.len() {
            let w = vf.weights(i);
            let s: f64 = w.iter().map(|w| w.1).sum();
            assert!((s - 1.0).abs() < 1e-13, "{method:?}: particle {i}'s shares sum to {s}");
            let mut cells: Vec<usize> = w.iter().map(|w| w.0).collect();
            cells.sort_unstable();
            cells.dedup();
            assert_eq!(cells.len(), w.len(), "{method:?}: a cell twice in particle {i}'s list");
        }
        // One sphere (r = 1 mm) centred 0.3 mm inside the x-min face, and one 0.3 mm past it.
        let mut one = Particles::default();
        one.push(
            Vec3::new(0.3e-3, 5e-3, 3e-3),
            Vec3::zeros(),
            Vec3::zeros(),
            1e-3,
            2500.0,
            0,
        );
        one.push(
            Vec3::new(-0.3e-3, 5e-3, 3e-3),
            Vec3::zeros(),
            Vec3::zeros(),
            1e-3,
            2500.0,
            0,
        );
        let mut vf = VoidFraction::new(method, 0.0).with_periodic(axes);
        vf.compute(&mesh, &one.position[..1], &one.radius[..1]);
        let side = |vf: &VoidFraction, i: usize| -> f64 {
            (0..mesh.n_cells())
                .filter(|&c| mesh.ijk(c)[0] == i)
                .map(|c| vf.solid_volume()[c])
                .sum()
        };
        let (first, last) = (side(&vf, 0), side(&vf, nx - 1));
        if method == VoidFractionMethod::Centre {
            assert!(first > 0.0 && last == 0.0, "{method:?}: {first:e} {last:e}");
            vf.compute(&mesh, &one.position[1..], &one.radius[1..]);
            assert!(side(&vf, nx - 1) > 0.0 && side(&vf, 0) == 0.0, "centre past the face");
        } else {
            assert!(
                last > 0.05 * first && first > 0.05 * last,
                "{method:?}: first {first:e}, last {last:e}"
            );
        }
    }
    // Closed along x, the same straddler stays on the first side (no wrap).
    let mut one = Particles::default();
    one.push(
        Vec3::new(0.3e-3, 5e-3, 3e-3),
        Vec3::zeros(),
        Vec3::zeros(),
        1e-3,
        2500.0,
        0,
    );
    let mut vf = VoidFraction::new(VoidFractionMethod::divided(), 0.0);
    vf.compute(&mesh, &one.position, &one.radius);
    assert!(vf.weights(0).iter().all(|&(c, _)| mesh.ijk(c)[0] == 0));
}

/// On a uniform mesh periodic in x and y, moving every particle by whole cells (3 in x, 2 in
/// y, wrapped as the DEM does, many through a face) rolls the solid volume by those cells, to
/// 1e-12 of the largest cell's, for every method; and a kernel wider than the period (0.5 d
/// bandwidth on a 6-cell axis) reaches cells through two images and still conserves.
#[test]
fn a_shift_by_whole_cells_rolls_the_void_fraction() {
    let (lo, hi) = (Vec3::zeros(), Vec3::new(0.008, 0.006, 0.005));
    let mesh = RectilinearMesh::uniform(lo, hi, [8, 6, 5]);
    let axes = [true, true, false];
    let p = particles(lo, hi, 50, 7);
    let (dx, dy) = (3usize, 2usize);
    let shift = Vec3::new(dx as f64 * 1e-3, dy as f64 * 1e-3, 0.0);
    let moved: Vec<Vec3> = p
        .position
        .iter()
        .map(|x| cfddem::dem::periodic::wrap(&(x + shift), &lo, &hi, axes))
        .collect();
    let [nx, ny, _] = mesh.dims();
    for method in METHODS
        .into_iter()
        .chain([VoidFractionMethod::Kernel { bandwidth: 4.0 }])
    {
        let mut a = VoidFraction::new(method, 0.0).with_periodic(axes);
        let mut b = VoidFraction::new(method, 0.0).with_periodic(axes);
        a.compute(&mesh, &p.position, &p.radius);
        b.compute(&mesh, &moved, &p.radius);
        let scale = a.solid_volume().iter().cloned().fold(0.0, f64::max);
        for c in 0..mesh.n_cells() {
            let [i, j, k] = mesh.ijk(c);
            let to = mesh.index((i + dx) % nx, (j + dy) % ny, k);
            let (x, y) = (a.solid_volume()[c], b.solid_volume()[to]);
            assert!((x - y).abs() <= 1e-12 * scale, "{method:?}: cell {c}: {x:e} vs {y:e}");
        }
        let total: f64 = (0..p.len()).map(|i| p.volume(i)).sum();
        assert!(rel(b.solid_volume().iter().sum(), total) < 1e-12, "{method:?}");
    }
}

/// Along a periodic x axis (uniform, 8 cells of 1 mm), a point between the last centre and
/// the face, or past the face, or between the face and the first centre is interpolated
/// between the last and the first cell by its distance across the face; a point just past the
/// face gives what its image inside gives; and a field rolled by whole cells, at a point moved
/// by them, gives the same value (to 1e-12) everywhere, through the face or not. Closed, the
/// first two are clamped to the end cell.
#[test]
fn interpolation_across_a_periodic_face_uses_the_cells_on_both_sides() {
    let (lo, hi) = (Vec3::zeros(), Vec3::new(0.008, 0.004, 0.004));
    let mesh = RectilinearMesh::uniform(lo, hi, [8, 4, 4]);
    let axes = [true, false, false];
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    let field: Vec<f64> = (0..mesh.n_cells()).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let mut interp = CellInterpolator::new(&mesh).with_periodic(axes);
    interp.rebuild(&mesh);
    let closed = CellInterpolator::new(&mesh);
    let (y, z) = (1.5e-3, 2.5e-3);
    let cell = |i: usize| mesh.index(i, 1, 2);
    for (x, t) in [(7.75e-3, 0.25), (8.25e-3, 0.75), (0.25e-3, 0.75), (-0.25e-3, 0.25)] {
        let v = interp.stencil(&mesh, &Vec3::new(x, y, z)).scalar(&field);
        let expected = (1.0 - t) * field[cell(7)] + t * field[cell(0)];
        assert!((v - expected).abs() < 1e-12, "x = {x}: {v} vs {expected}");
    }
    let wall = closed.stencil(&mesh, &Vec3::new(7.75e-3, y, z)).scalar(&field);
    assert!((wall - field[cell(7)]).abs() < 1e-14);
    let past = interp.stencil(&mesh, &Vec3::new(8.3e-3, y, z)).scalar(&field);
    let image = interp.stencil(&mesh, &Vec3::new(0.3e-3, y, z)).scalar(&field);
    assert!((past - image).abs() < 1e-12);
    let rolled: Vec<f64> = (0..mesh.n_cells())
        .map(|c| {
            let [i, j, k] = mesh.ijk(c);
            field[mesh.index((i + 8 - 3) % 8, j, k)]
        })
        .collect();
    for _ in 0..300 {
        let x = Vec3::new(
            rng.gen_range(-0.5e-3..8.5e-3),
            rng.gen_range(0.0..4e-3),
            rng.gen_range(0.0..4e-3),
        );
        let moved = Vec3::new(x.x + 3e-3, x.y, x.z);
        let a = interp.stencil(&mesh, &x).scalar(&field);
        let b = interp.stencil(&mesh, &moved).scalar(&rolled);
        assert!((a - b).abs() < 1e-12, "at {x:?}: {a} vs {b}");
    }
}

/// The whole exchange on a mesh periodic in x: particles straddling the faces, random fluid
/// fields; moving the particles by 3 cells (wrapped) and rolling the fields by 3 cells gives
/// each particle the same fluid force (to 1e-10 of the largest) and rolls the momentum source
/// (1e-10), for each void-fraction method and sampling; and Newton's third law holds (1e-12).
#[test]
fn a_periodic_exchange_is_invariant_under_a_shift_by_whole_cells() {
    let (lo, hi) = (Vec3::zeros(), Vec3::new(0.008, 0.006, 0.005));
    let mesh = RectilinearMesh::uniform(lo, hi, [8, 6, 5]);
    let n = mesh.n_cells();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
    let mut v = |s: f64| Vec3::new(rng.gen_range(-s..s), rng.gen_range(-s..s), rng.gen_range(-s..s));
    let u: Vec<Vec3> = (0..n).map(|_| v(0.2)).collect();
    let gp: Vec<Vec3> = (0..n).map(|_| v(1e4)).collect();
    let tau: Vec<Vec3> = (0..n).map(|_| v(10.0)).collect();
    let roll = |f: &[Vec3]| -> Vec<Vec3> {
        (0..n)
            .map(|c| {
                let [i, j, k] = mesh.ijk(c);
                f[mesh.index((i + 8 - 3) % 8, j, k)]
            })
            .collect()
    };
    let (u2, gp2, tau2) = (roll(&u), roll(&gp), roll(&tau));
    let fields = |u: &'static [Vec3], gp: &'static [Vec3], tau: &'static [Vec3]| FluidFields {
        velocity: u,
        grad_p: gp,
        div_tau: tau,
        density: CellScalar::Uniform(998.0),
        viscosity: CellScalar::Uniform(1e-3),
    };
    let leak = |f: Vec<Vec3>| -> &'static [Vec3] { Box::leak(f.into_boxed_slice()) };
    let (a, b) = (
        fields(leak(u.clone()), leak(gp.clone()), leak(tau.clone())),
        fields(leak(u2), leak(gp2), leak(tau2)),
    );
    for (void_fraction, sampling) in [
        (VoidFractionMethod::Centre, FieldSampling::CellValue),
        (VoidFractionMethod::divided(), FieldSampling::Interpolated),
        (VoidFractionMethod::kernel(), FieldSampling::Interpolated),
    ] {
        let settings = CouplerSettings {
            void_fraction,
            sampling,
            periodic: [true, false, false],
            ..Default::default()
        };
        let mut p = particles(lo, hi, 40, 3);
        for i in 0..p.len() {
            p.velocity[i] = Vec3::new(0.01 * (i % 5) as f64, -0.02, 0.005 * (i % 3) as f64);
        }
        let mut q = p.clone();
        for x in &mut q.position {
            *x = cfddem::dem::periodic::wrap(&(*x + Vec3::new(3e-3, 0.0, 0.0)), &lo, &hi, [true, false, false]);
        }
        let mut ca = Coupler::with_law_name(settings, "di_felice").unwrap();
        let mut cb = Coupler::with_law_name(settings, "di_felice").unwrap();
        let ra = ca.exchange(&mesh, &mut p, &a).unwrap();
        cb.exchange(&mesh, &mut q, &b).unwrap();
        let scale = p.external_force.iter().map(|f| f.norm()).fold(0.0, f64::max);
        for i in 0..p.len() {
            let d = (p.external_force[i] - q.external_force[i]).norm();
            assert!(
                d <= 1e-10 * scale,
                "{void_fraction:?}: particle {i}: {d:e} of {scale:e}"
            );
        }
        let (fa, fb) = (ca.fields(), cb.fields());
        let dscale = fa.force_density.iter().map(|f| f.norm()).fold(0.0, f64::max);
        for c in 0..n {
            let [i, j, k] = mesh.ijk(c);
            let d = (fa.force_density[c] - fb.force_density[mesh.index((i + 3) % 8, j, k)]).norm();
            assert!(d <= 1e-10 * dscale, "{void_fraction:?}: cell {c}: {d:e} of {dscale:e}");
        }
        let sum: f64 = p.external_force.iter().map(|f| f.norm()).sum();
        assert!((ra.total_force_on_fluid + ra.total_force_on_particles).norm() < 1e-12 * sum);
    }
}
