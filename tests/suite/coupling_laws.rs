//! Tests of the coupling layer: drag laws against their published formulas, terminal velocities
//! of docs/physics.md §4.1, void-fraction conservation, interpolation, the exchange (Newton's third
//! law, neutral buoyancy, thread independence) and a fixed bed against Ergun.
//!
//! Reference numbers were computed independently from the published formulas (in their textbook
//! form, not the rearranged one the code uses) with Python 3 floats.

#![allow(clippy::excessive_precision)] // reference values are printed with 17 digits on purpose

use cfddem::coupling::drag::{rong_chi, Beetstra, DiFelice, Gidaspow, KochHill, Rong, SchillerNaumann, WenYu};
use cfddem::coupling::*;
use cfddem::dem::Particles;
use cfddem::mesh::RectilinearMesh;
use rand::{Rng, SeedableRng};
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn input(d: f64, rho_f: f64, mu: f64, eps: f64, slip: [f64; 3]) -> DragInput {
    DragInput {
        diameter: d,
        rho_f,
        mu,
        eps,
        slip: Vec3::new(slip[0], slip[1], slip[2]),
    }
}

/// Compare a law's force componentwise with a reference, to 1e-10 relative of the magnitude.
fn check_point(law: &dyn DragLaw, q: DragInput, expect: [f64; 3]) {
    let out = law.drag(&q);
    let e = Vec3::new(expect[0], expect[1], expect[2]);
    let err = (out.force - e).norm() / e.norm();
    assert!(
        err < 1e-10,
        "{} at {:?}: got {:?}, expected {:?} (rel {err:e})",
        law.name(),
        q,
        out.force,
        e
    );
    // force = β slip with β ≥ 0.
    assert!(out.coefficient >= 0.0);
    assert!((out.force - q.slip * out.coefficient).norm() <= 1e-14 * out.force.norm());
}

#[test]
fn di_felice_matches_published_formula() {
    let l = DiFelice;
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.6, [0.01, 0.0, -0.02]),
        [5.78033534684327239e-07, 0.0, -1.15606706936865448e-06],
    );
    check_point(
        &l,
        input(0.015, 970.0, 0.373, 1.0, [0.0, 0.0, 0.04]),
        [0.0, 0.0, 2.74327707522203966e-03],
    );
    check_point(
        &l,
        input(2e-3, 1000.0, 1e-3, 0.45, [0.3, 0.1, 0.0]),
        [3.48497784827820809e-04, 1.16165928275940270e-04, 0.0],
    );
}

#[test]
fn schiller_naumann_matches_published_formula() {
    let l = SchillerNaumann;
    // ε is ignored by this law (0.7 given on purpose).
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.7, [0.05, 0.0, 0.0]),
        [1.51002177875586251e-06, 0.0, 0.0],
    );
    // Re = 2000: the Newton regime, C_D = 0.44.
    check_point(
        &l,
        input(0.01, 1000.0, 1e-3, 1.0, [0.0, 0.2, 0.0]),
        [0.0, 6.91150383789754718e-04, 0.0],
    );
    check_point(
        &l,
        input(0.015, 965.0, 0.212, 1.0, [0.0, 0.0, -0.06]),
        [0.0, 0.0, -2.50894202714169222e-03],
    );
}

#[test]
fn gidaspow_matches_published_formula() {
    let l = Gidaspow;
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.45, [0.01, 0.0, -0.02]),
        [1.16482151825223580e-06, 0.0, -2.32964303650447159e-06],
    );
    // ε = 0.8 is still Ergun.
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.8, [0.0, 0.05, 0.0]),
        [0.0, 3.27249234748936766e-06, 0.0],
    );
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.9, [0.02, 0.0, 0.03]),
        [6.57388014386245735e-07, 0.0, 9.86082021579368496e-07],
    );
    check_point(
        &l,
        input(2e-3, 1200.0, 2e-3, 0.999, [0.0, 0.0, 0.1]),
        [0.0, 0.0, 1.89739448422376279e-05],
    );
    // ε = 1 exactly: the 1/(1 − ε) is guarded, finite and equal to the Wen-Yu single-sphere drag.
    let out = l.drag(&input(1e-3, 1000.0, 1e-3, 1.0, [0.0, 0.0, 0.01]));
    assert!(out.force.z.is_finite() && out.force.z > 0.0);
}

#[test]
fn beetstra_matches_published_formula() {
    let l = Beetstra;
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.6, [0.01, 0.0, -0.02]),
        [8.05191078236339098e-07, 0.0, -1.61038215647267820e-06],
    );
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.9, [0.2, 0.1, 0.0]),
        [2.30911328917200617e-05, 1.15455664458600309e-05, 0.0],
    );
    check_point(
        &l,
        input(3e-3, 1000.0, 1e-3, 0.45, [0.0, 0.0, 0.5]),
        [0.0, 0.0, 1.58362358727686206e-03],
    );
}

#[test]
fn wen_yu_matches_published_formula() {
    let l = WenYu;
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.45, [0.01, 0.0, -0.02]),
        [1.35515528560827433e-06, 0.0, -2.71031057121654867e-06],
    );
    // Re = 2500: the Newton regime of its C_D.
    check_point(
        &l,
        input(0.01, 1000.0, 1e-3, 0.5, [0.0, 0.5, 0.0]),
        [0.0, 1.35566400094169395e-02, 0.0],
    );
    // Above ε = 0.8 it is Gidaspow's dilute branch: the same references as there, and the same
    // bits; below, Gidaspow is Ergun and the two part.
    for (eps, slip) in [
        (0.9, [0.02, 0.0, 0.03]),
        (0.999, [0.0, 0.0, 0.1]),
        (1.0, [0.0, 0.0, 0.01]),
    ] {
        let q = input(1e-3, 1000.0, 1e-3, eps, slip);
        assert_eq!(l.drag(&q), Gidaspow.drag(&q), "ε = {eps}");
    }
    check_point(
        &l,
        input(2e-3, 1200.0, 2e-3, 0.999, [0.0, 0.0, 0.1]),
        [0.0, 0.0, 1.89739448422376279e-05],
    );
    let q = input(1e-3, 1000.0, 1e-3, 0.45, [0.01, 0.0, -0.02]);
    assert!(rel(l.drag(&q).coefficient, Gidaspow.drag(&q).coefficient) > 0.1);
}

#[test]
fn koch_hill_matches_published_formula() {
    let l = KochHill;
    // φ = 0.4: the dense branch F0 = 10 φ / ε³.
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.6, [0.01, 0.0, -0.02]),
        [7.30843641105177217e-07, 0.0, -1.46168728221035443e-06],
    );
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.9, [0.2, 0.1, 0.0]),
        [2.39431768839940591e-05, 1.19715884419970295e-05, 0.0],
    );
    check_point(
        &l,
        input(3e-3, 1000.0, 1e-3, 0.45, [0.0, 0.0, 0.5]),
        [0.0, 0.0, 1.56521854521192655e-03],
    );
    check_point(
        &l,
        input(2e-3, 1000.0, 1e-3, 0.7, [0.0, 0.05, 0.0]),
        [0.0, 8.70524263348359235e-06, 0.0],
    );
    // Dense and creeping, the force on the liquid per bed volume with its pressure-gradient
    // share (n D / ε, model B) is Carman-Kozeny's 180 μ φ² U / (ε³ d²) at superficial U = ε slip.
    let (d, mu) = (1e-3, 1e-3);
    for eps in [0.4, 0.5, 0.6] {
        let u = 1e-9;
        let out = l.drag(&input(d, 1000.0, mu, eps, [0.0, 0.0, u / eps]));
        let phi = 1.0 - eps;
        let n = phi / (PI * d * d * d / 6.0);
        let carman_kozeny = 180.0 * mu * phi * phi * u / (eps * eps * eps * d * d);
        assert!(rel(n * out.force.z / eps, carman_kozeny) < 1e-6, "ε = {eps}");
    }
}

#[test]
fn rong_matches_published_formula() {
    let l = Rong;
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.6, [0.01, 0.0, -0.02]),
        [5.99573720924404758e-07, 0.0, -1.19914744184880952e-06],
    );
    check_point(
        &l,
        input(1e-3, 1000.0, 1e-3, 0.9, [0.2, 0.1, 0.0]),
        [1.98531660864394770e-05, 9.92658304321973852e-06, 0.0],
    );
    check_point(
        &l,
        input(3e-3, 1000.0, 1e-3, 0.45, [0.0, 0.0, 0.5]),
        [0.0, 0.0, 1.99126731297227366e-03],
    );
    // χ → 2.65 (ε + 1) as Re → 0; at ε = 1 the drag is Di Felice's single sphere.
    for eps in [0.4, 0.7, 1.0] {
        assert_eq!(rong_chi(eps, 0.0), 2.65 * (eps + 1.0));
        assert!(rel(rong_chi(eps, 1e-12), 2.65 * (eps + 1.0)) < 1e-12);
    }
    let q = input(1e-3, 1000.0, 1e-3, 1.0, [0.0, 0.0, 0.05]);
    assert!(rel(l.drag(&q).force.z, DiFelice.drag(&q).force.z) < 1e-14);
}

#[test]
fn stokes_limit_at_vanishing_reynolds_number() {
    let (d, rho, mu) = (1e-3, 1000.0, 1e-3);
    let slip = 1e-9; // Re = 1e-9
    let stokes = 3.0 * PI * mu * d * slip;
    for law in [
        &SchillerNaumann as &dyn DragLaw,
        &Gidaspow,
        &Beetstra,
        &WenYu,
        &KochHill,
    ] {
        let f = law.drag(&input(d, rho, mu, 1.0, [slip, 0.0, 0.0])).force.x;
        assert!(rel(f, stokes) < 0.01, "{}: {f} vs Stokes {stokes}", law.name());
    }
    // Di Felice and Rong: C_D·Re → 4.8² = 23.04, not 24, so the drag tends to 0.96 × Stokes.
    for law in [&DiFelice as &dyn DragLaw, &Rong] {
        let f = law.drag(&input(d, rho, mu, 1.0, [slip, 0.0, 0.0])).force.x;
        assert!(rel(f, 0.96 * stokes) < 1e-3, "{}: {} × Stokes", law.name(), f / stokes);
    }
    // Zero slip: zero force but a finite coefficient for every law.
    for name in DRAG_LAW_NAMES {
        let law = drag_law_by_name(name).unwrap();
        let out = law.drag(&input(d, rho, mu, 0.5, [0.0; 3]));
        assert_eq!(out.force, Vec3::zeros());
        assert!(out.coefficient.is_finite() && out.coefficient > 0.0, "{name}");
    }
}

#[test]
fn drag_laws_by_name_and_bad_input() {
    assert_eq!(DEFAULT_DRAG_LAW, "di_felice");
    for name in DRAG_LAW_NAMES {
        let law = drag_law_by_name(name).unwrap();
        assert_eq!(law.name(), name);
        for q in [
            input(f64::NAN, 1000.0, 1e-3, 0.5, [1.0, 0.0, 0.0]),
            input(1e-3, 1000.0, 0.0, 0.5, [1.0, 0.0, 0.0]),
            input(-1e-3, 1000.0, 1e-3, 0.5, [1.0, 0.0, 0.0]),
            input(1e-3, 1000.0, 1e-3, 0.5, [f64::INFINITY, 0.0, 0.0]),
        ] {
            let out = law.drag(&q);
            assert_eq!(out.force, Vec3::zeros(), "{name} {q:?}");
            assert_eq!(out.coefficient, 0.0);
        }
        // ε = 0 or below is floored, never NaN.
        let out = law.drag(&input(1e-3, 1000.0, 1e-3, -0.3, [0.1, 0.0, 0.0]));
        assert!(out.force.x.is_finite());
    }
    assert!(matches!(
        drag_law_by_name("stokes"),
        Err(CouplingError::UnknownDragLaw(_))
    ));
}

#[test]
fn terminal_velocity_of_the_ten_cate_sphere() {
    // docs/physics.md §4.1: d = 15 mm, ρp = 1120, fluids E1–E4.
    let fluids = [(970.0, 0.373), (965.0, 0.212), (962.0, 0.113), (960.0, 0.058)];
    let di_felice = [0.0382, 0.0586, 0.0866, 0.1197];
    let schiller = [0.0409, 0.0635, 0.0939, 0.1290];
    for (k, &(rho_f, mu)) in fluids.iter().enumerate() {
        let u_df = terminal_velocity(&DiFelice, 0.015, 1120.0, rho_f, mu, 9.81);
        let u_sn = terminal_velocity(&SchillerNaumann, 0.015, 1120.0, rho_f, mu, 9.81);
        println!("E{}: di_felice {u_df:.6} m/s, schiller_naumann {u_sn:.6} m/s", k + 1);
        assert!(rel(u_df, di_felice[k]) < 1e-3, "E{} di_felice {u_df}", k + 1);
        assert!(rel(u_sn, schiller[k]) < 1e-3, "E{} schiller_naumann {u_sn}", k + 1);
        // The drag balances the net weight at the solution.
        let w = (1120.0 - rho_f) * PI / 6.0 * 0.015f64.powi(3) * 9.81;
        let d = DiFelice.drag(&input(0.015, rho_f, mu, 1.0, [0.0, 0.0, u_df])).force.z;
        assert!(rel(d, w) < 1e-10);
    }
    // A light sphere rises (negative), a neutral one stays, bad input is NaN (no panic).
    assert!(terminal_velocity(&Beetstra, 1e-3, 500.0, 1000.0, 1e-3, 9.81) < 0.0);
    assert_eq!(terminal_velocity(&Gidaspow, 1e-3, 1000.0, 1000.0, 1e-3, 9.81), 0.0);
    assert!(terminal_velocity(&Gidaspow, 0.0, 2000.0, 1000.0, 1e-3, 9.81).is_nan());
}

/// A graded mesh: geometric spacing along x and z, uniform along y.
fn graded_mesh() -> RectilinearMesh {
    let geometric = |n: usize, len: f64, ratio: f64| {
        let mut f = vec![0.0];
        let mut h = len * (ratio - 1.0) / (ratio.powi(n as i32) - 1.0);
        for _ in 0..n {
            let last = *f.last().unwrap();
            f.push(last + h);
            h *= ratio;
        }
        *f.last_mut().unwrap() = len;
        f
    };
    RectilinearMesh {
        faces: [
            geometric(7, 0.05, 1.25),
            (0..=5).map(|j| 0.04 * j as f64 / 5.0).collect(),
            geometric(6, 0.06, 0.8),
        ],
    }
}

/// Random particles in and slightly outside the mesh, radii from a tenth of a cell to bigger than
/// a cell, some touching walls.
fn random_particles(mesh: &RectilinearMesh, n: usize, seed: u64) -> Particles {
    random_particles_up_to(mesh, n, seed, 0.006)
}

fn random_particles_up_to(mesh: &RectilinearMesh, n: usize, seed: u64, r_max: f64) -> Particles {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let (lo, hi) = (mesh.min(), mesh.max());
    let mut p = Particles::default();
    for _ in 0..n {
        let x = Vec3::new(
            rng.gen_range(lo.x - 0.002..hi.x + 0.002),
            rng.gen_range(lo.y..hi.y),
            rng.gen_range(lo.z..hi.z),
        );
        let v = Vec3::new(
            rng.gen_range(-0.1..0.1),
            rng.gen_range(-0.1..0.1),
            rng.gen_range(-0.1..0.1),
        );
        let r = rng.gen_range(0.0005..r_max);
        p.push(x, v, Vec3::zeros(), r, rng.gen_range(1000.0..3000.0), 0);
    }
    p
}

fn total_particle_volume(p: &Particles) -> f64 {
    (0..p.len()).map(|i| p.volume(i)).sum()
}

#[test]
fn void_fraction_conserves_particle_volume() {
    let mesh = graded_mesh();
    // Dense (some cells clamped) and dilute (none clamped, so ε itself is checked).
    for p in [
        random_particles(&mesh, 40, 3),
        random_particles_up_to(&mesh, 10, 3, 0.002),
    ] {
        let total = total_particle_volume(&p);
        for method in [
            VoidFractionMethod::Centre,
            VoidFractionMethod::divided(),
            VoidFractionMethod::Divided { samples_per_axis: 8 },
            VoidFractionMethod::kernel(),
            VoidFractionMethod::Kernel { bandwidth: 0.5 },
        ] {
            let mut vf = VoidFraction::new(method, 0.0);
            vf.compute(&mesh, &p.position, &p.radius);
            // Before the ε_min clamp (Centre puts big spheres into small cells: ε < 0 there).
            let solid: f64 = vf.solid_volume().iter().sum();
            assert!(rel(solid, total) < 1e-12, "{method:?}: {solid} vs {total}");
            let from_eps: f64 = (0..mesh.n_cells()).map(|c| (1.0 - vf.eps()[c]) * mesh.volume(c)).sum();
            if vf.clamped_cells() == 0 {
                assert!(rel(from_eps, total) < 1e-12, "{method:?}: {from_eps} vs {total}");
            }
            println!(
                "{method:?}: clamped {} cells, Σ(1−ε)ΔV / ΣV − 1 = {:e}",
                vf.clamped_cells(),
                from_eps / total - 1.0
            );
            for i in 0..p.len() {
                let s: f64 = vf.weights(i).iter().map(|w| w.1).sum();
                assert!((s - 1.0).abs() < 1e-13);
            }
        }
    }
}

#[test]
fn void_fraction_methods_and_clamp() {
    let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::repeat(0.04), [4, 4, 4]);
    // A tiny particle: Divided gives the same as Centre.
    let mut p = Particles::default();
    p.push(
        Vec3::new(0.015, 0.015, 0.015),
        Vec3::zeros(),
        Vec3::zeros(),
        1e-4,
        1000.0,
        0,
    );
    let mut a = VoidFraction::new(VoidFractionMethod::Centre, 0.1);
    let mut b = VoidFraction::new(VoidFractionMethod::divided(), 0.1);
    a.compute(&mesh, &p.position, &p.radius);
    b.compute(&mesh, &p.position, &p.radius);
    assert_eq!(a.eps(), b.eps());
    // A sphere larger than a cell (d = 15 mm, cell 10 mm) on a cell corner: Centre drives one cell
    // below zero and is clamped; Divided spreads it over the 8 cells around the corner.
    let mut big = Particles::default();
    big.push(Vec3::repeat(0.02), Vec3::zeros(), Vec3::zeros(), 0.0075, 1120.0, 0);
    a.compute(&mesh, &big.position, &big.radius);
    assert_eq!(a.clamped_cells(), 1);
    assert!(a.min_unclamped_eps() < 0.0);
    assert_eq!(a.eps().iter().cloned().fold(1.0, f64::min), 0.1);
    b.compute(&mesh, &big.position, &big.radius);
    assert_eq!(b.clamped_cells(), 0);
    assert_eq!(b.weights(0).len(), 8);
    let min_eps = b.eps().iter().cloned().fold(1.0, f64::min);
    let expect = 1.0 - big.volume(0) / 8.0 / 1e-6;
    assert!((min_eps - expect).abs() < 1e-12, "{min_eps} vs {expect}");
    // Kernel reaches further and is smoother.
    let mut k = VoidFraction::new(VoidFractionMethod::kernel(), 0.1);
    k.compute(&mesh, &big.position, &big.radius);
    assert!(k.weights(0).len() > 8);
    assert!(k.eps().iter().cloned().fold(1.0, f64::min) > min_eps);
}

#[test]
fn interpolation_reproduces_linear_and_constant_fields() {
    let mesh = graded_mesh();
    let interp = CellInterpolator::new(&mesh);
    let lin = |x: &Vec3| 3.0 + 2.0 * x.x - 5.0 * x.y + 7.0 * x.z;
    let field: Vec<f64> = (0..mesh.n_cells()).map(|c| lin(&mesh.centre(c))).collect();
    let constant = vec![Vec3::new(1.5, -2.0, 0.25); mesh.n_cells()];
    let (cmin, cmax) = (mesh.centre(0), mesh.centre(mesh.n_cells() - 1));
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    for _ in 0..500 {
        // Inside the hull of the cell centres: exact for a linear field.
        let x = Vec3::new(
            rng.gen_range(cmin.x..cmax.x),
            rng.gen_range(cmin.y..cmax.y),
            rng.gen_range(cmin.z..cmax.z),
        );
        let st = interp.stencil(&mesh, &x);
        assert!((st.scalar(&field) - lin(&x)).abs() < 1e-13, "at {x:?}");
        // Anywhere (even outside the mesh): a constant field is constant.
        let y = Vec3::new(
            rng.gen_range(-0.1..0.2),
            rng.gen_range(-0.1..0.2),
            rng.gen_range(-0.1..0.2),
        );
        let v = interp.stencil(&mesh, &y).vector(&constant);
        assert!((v - constant[0]).norm() < 1e-14);
    }
    // Between the wall and the first centre: clamped to the boundary cell's value.
    let wall = Vec3::new(0.0, cmin.y, cmin.z);
    assert!((interp.stencil(&mesh, &wall).scalar(&field) - field[0]).abs() < 1e-14);
}

/// Random cell fields for the exchange tests.
struct Fields {
    u: Vec<Vec3>,
    gp: Vec<Vec3>,
    tau: Vec<Vec3>,
    rho: Vec<f64>,
}

fn random_fields(n: usize, seed: u64) -> Fields {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut v = |s: f64| Vec3::new(rng.gen_range(-s..s), rng.gen_range(-s..s), rng.gen_range(-s..s));
    let u = (0..n).map(|_| v(0.2)).collect();
    let gp = (0..n).map(|_| v(1e4)).collect();
    let tau = (0..n).map(|_| v(10.0)).collect();
    let rho = (0..n).map(|k| 990.0 + (k % 7) as f64).collect();
    Fields { u, gp, tau, rho }
}

fn fluid(f: &Fields) -> FluidFields<'_> {
    FluidFields {
        velocity: &f.u,
        grad_p: &f.gp,
        div_tau: &f.tau,
        density: CellScalar::PerCell(&f.rho),
        viscosity: CellScalar::Uniform(1e-3),
    }
}

#[test]
fn exchange_obeys_newtons_third_law() {
    let mesh = graded_mesh();
    let f = random_fields(mesh.n_cells(), 5);
    for name in DRAG_LAW_NAMES {
        for semi_implicit in [false, true] {
            for (void_fraction, sampling) in [
                (VoidFractionMethod::Centre, FieldSampling::CellValue),
                (VoidFractionMethod::divided(), FieldSampling::Interpolated),
                (VoidFractionMethod::kernel(), FieldSampling::Interpolated),
            ] {
                let settings = CouplerSettings {
                    void_fraction,
                    sampling,
                    semi_implicit,
                    ..Default::default()
                };
                let mut p = random_particles(&mesh, 60, 9);
                let mut c = Coupler::with_law_name(settings, name).unwrap();
                let report = c.exchange(&mesh, &mut p, &fluid(&f)).unwrap();
                let on_particles: Vec3 = p.external_force.iter().sum();
                let scale: f64 = p.external_force.iter().map(|v| v.norm()).sum();
                let fx = c.fields();
                let mut on_fluid = Vec3::zeros();
                for cell in 0..mesh.n_cells() {
                    let implicit = (fx.particle_velocity[cell] - f.u[cell]) * fx.implicit_coefficient[cell];
                    on_fluid += (fx.force_density[cell] + implicit) * mesh.volume(cell);
                }
                let err = (on_fluid + on_particles).norm() / scale;
                println!("third law {name} semi={semi_implicit} {void_fraction:?}: {err:.2e}");
                assert!(err < 1e-12, "{name} semi={semi_implicit} {void_fraction:?}: {err:e}");
                assert!((report.total_force_on_fluid + report.total_force_on_particles).norm() / scale < 1e-12);
                if !semi_implicit {
                    assert!(fx.implicit_coefficient.iter().all(|&k| k == 0.0));
                } else {
                    assert!(fx.implicit_coefficient.iter().any(|&k| k > 0.0));
                }
                assert!(p.external_torque.iter().all(|t| *t == Vec3::zeros()));
            }
        }
    }
}

#[test]
fn neutrally_buoyant_particle_in_hydrostatic_fluid_stays_at_rest() {
    let mesh = graded_mesh();
    let n = mesh.n_cells();
    let rho = 998.0;
    let g = Vec3::new(0.0, 0.0, -9.81);
    let u = vec![Vec3::zeros(); n];
    let gp = vec![g * rho; n];
    let tau = vec![Vec3::zeros(); n];
    let fluid = FluidFields {
        velocity: &u,
        grad_p: &gp,
        div_tau: &tau,
        density: CellScalar::Uniform(rho),
        viscosity: CellScalar::Uniform(1e-3),
    };
    for name in DRAG_LAW_NAMES {
        let mut p = Particles::default();
        p.push(
            Vec3::new(0.021, 0.013, 0.032),
            Vec3::zeros(),
            Vec3::zeros(),
            0.004,
            rho,
            0,
        );
        p.push(Vec3::new(0.0, 0.04, 0.0), Vec3::zeros(), Vec3::zeros(), 0.001, rho, 0);
        let mut c = Coupler::with_law_name(CouplerSettings::default(), name).unwrap();
        c.exchange(&mesh, &mut p, &fluid).unwrap();
        for i in 0..p.len() {
            let mg = g * p.mass[i];
            let err = (p.external_force[i] + mg).norm() / mg.norm();
            assert!(
                err < 1e-12,
                "{name} particle {i}: {:?} vs {:?}",
                p.external_force[i],
                -mg
            );
        }
    }
}

#[test]
fn exchange_is_bit_identical_on_one_and_two_threads() {
    let mesh = graded_mesh();
    let f = random_fields(mesh.n_cells(), 21);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let settings = CouplerSettings {
                semi_implicit: true,
                ..Default::default()
            };
            let mut p = random_particles(&mesh, 400, 4);
            let mut c = Coupler::with_law_name(settings, "di_felice").unwrap();
            // Twice: the second step reuses the buffers.
            c.exchange(&mesh, &mut p, &fluid(&f)).unwrap();
            c.exchange(&mesh, &mut p, &fluid(&f)).unwrap();
            (
                p.external_force.clone(),
                c.fields().clone(),
                c.void_fraction().eps().to_vec(),
            )
        })
    };
    let bits = |v: &[Vec3]| {
        v.iter()
            .flat_map(|x| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    let (f1, e1, v1) = run(1);
    let (f2, e2, v2) = run(2);
    assert_eq!(bits(&f1), bits(&f2));
    assert_eq!(bits(&e1.force_density), bits(&e2.force_density));
    assert_eq!(bits(&e1.particle_velocity), bits(&e2.particle_velocity));
    assert_eq!(
        e1.implicit_coefficient.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        e2.implicit_coefficient.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(
        v1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        v2.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn fixed_bed_gives_the_ergun_pressure_gradient() {
    // A cubic lattice of d = 1 mm spheres at spacing a with ε = 1 − (π/6) d³/a³ = 0.45, filling
    // the whole mesh (4 × 4 × 4 cells of 4 × 4 × 4 spacings). Water at superficial velocity U.
    let (d, rho, mu, u_sup) = (1e-3, 1000.0, 1e-3, 0.01);
    let eps_target: f64 = 0.45;
    let a = d * (PI / 6.0 / (1.0 - eps_target)).cbrt();
    let per_axis = 16;
    let len = a * per_axis as f64;
    let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::repeat(len), [4, 4, 4]);
    let mut p = Particles::default();
    for k in 0..per_axis {
        for j in 0..per_axis {
            for i in 0..per_axis {
                let x = Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * a;
                p.push(x, Vec3::zeros(), Vec3::zeros(), 0.5 * d, 2500.0, 0);
            }
        }
    }
    let n = mesh.n_cells();
    let ergun = 150.0 * mu * (1.0 - eps_target).powi(2) * u_sup / (eps_target.powi(3) * d * d)
        + 1.75 * (1.0 - eps_target) * rho * u_sup * u_sup / (eps_target.powi(3) * d);
    // The fluid moves at the interstitial velocity U/ε through the bed; the pressure gradient is
    // Ergun's (pressure falling along the flow).
    let u = vec![Vec3::new(u_sup / eps_target, 0.0, 0.0); n];
    let gp = vec![Vec3::new(-ergun, 0.0, 0.0); n];
    let tau = vec![Vec3::zeros(); n];
    let fluid = FluidFields {
        velocity: &u,
        grad_p: &gp,
        div_tau: &tau,
        density: CellScalar::Uniform(rho),
        viscosity: CellScalar::Uniform(mu),
    };
    let settings = CouplerSettings {
        void_fraction: VoidFractionMethod::divided(),
        ..Default::default()
    };
    let mut c = Coupler::with_law_name(settings, "gidaspow").unwrap();
    c.exchange(&mesh, &mut p, &fluid).unwrap();
    let eps_mean: f64 = c.void_fraction().eps().iter().sum::<f64>() / n as f64;
    assert!((eps_mean - eps_target).abs() < 1e-3, "bed ε = {eps_mean}");
    // Fluid momentum balance of the bed (eq. 2, steady, no wall shear): −∇p V_bed + Σ_c S_c ΔV_c
    // = 0 with S_c = −Σ_i w_ic f_fp,i / ΔV_c. Solving it for ∇p from the drag alone:
    // ΔP/L = Σ_i D_i / (V_bed − Σ_i V_i) = Σ D / (ε V_bed).
    let v_bed = len * len * len;
    let drag: f64 = c.drag_force().iter().map(|f| f.x).sum();
    let implied = drag / (v_bed - total_particle_volume(&p));
    println!("fixed bed: ε = {eps_mean:.6}, Ergun ΔP/L = {ergun:.3} Pa/m, from Gidaspow drag {implied:.3} Pa/m");
    assert!(rel(implied, ergun) < 0.05);
    let mut residual = 0.0;
    for (cell, (g, s)) in gp.iter().zip(&c.fields().force_density).enumerate() {
        residual += (s.x - g.x) * mesh.volume(cell);
    }
    assert!(
        residual.abs() / (ergun * v_bed) < 0.05,
        "momentum residual {}",
        residual / (ergun * v_bed)
    );
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let mesh = graded_mesh();
    let f = random_fields(mesh.n_cells(), 1);
    let mut p = random_particles(&mesh, 3, 1);
    let mut c = Coupler::new(CouplerSettings::default(), Box::new(DiFelice));
    let short = &f.u[..3];
    let bad = FluidFields {
        velocity: short,
        ..fluid(&f)
    };
    assert!(matches!(
        c.exchange(&mesh, &mut p, &bad),
        Err(CouplingError::FieldLength { .. })
    ));
    let empty = RectilinearMesh {
        faces: [vec![0.0], vec![0.0, 1.0], vec![]],
    };
    assert_eq!(c.exchange(&empty, &mut p, &fluid(&f)), Err(CouplingError::EmptyMesh));
    // NaN positions and radii do not panic.
    p.position[0] = Vec3::repeat(f64::NAN);
    p.radius[1] = f64::NAN;
    assert!(c.exchange(&mesh, &mut p, &fluid(&f)).is_ok());
}

#[test]
fn case_file_knows_exactly_the_coupling_drag_laws() {
    let mut a: Vec<&str> = cfddem::scene::fluid::DRAG_LAWS.to_vec();
    let mut b: Vec<&str> = cfddem::coupling::DRAG_LAW_NAMES.to_vec();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b);
}
