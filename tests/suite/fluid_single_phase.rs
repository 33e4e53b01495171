//! Single-phase validation of the built-in weakly-compressible solver (`cfddem::fluid::wc`).
//! Each test states its tolerance and where it comes from.

use cfddem::fluid::{ExchangeFields, FluidError, FluidSolver, WallBc, WcConfig, WcSolver};
use cfddem::mesh::{RectilinearMesh, Vec3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

fn box_mesh(size: [f64; 3], cells: [usize; 3]) -> RectilinearMesh {
    RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(size[0], size[1], size[2]), cells)
}

fn advance_steps(s: &mut WcSolver, steps: usize) {
    for _ in 0..steps {
        let dt = s.stable_dt();
        s.advance(dt).expect("advance");
    }
}

/// A busy 3-D state: random velocities, gravity, ε varying in space (and in time via
/// `set_void_fraction`), random explicit forces and implicit drag.
fn busy_case(cells: [usize; 3], seed: u64) -> (WcSolver, Vec<f64>) {
    let mesh = box_mesh([0.12, 0.10, 0.08], cells);
    let cfg = WcConfig {
        rho0: 1000.0,
        sound_speed: 10.0,
        mu_s: 1e-3,
        mu_b: 2e-3,
        gravity: Vec3::new(0.0, 0.0, -9.81),
        walls: [
            [
                WallBc::FreeSlip,
                WallBc::NoSlip {
                    velocity: Vec3::new(0.0, 0.05, 0.0),
                },
            ],
            [WallBc::Periodic, WallBc::Periodic],
            [WallBc::STILL, WallBc::FreeSlip],
        ],
        ..WcConfig::default()
    };
    let mut s = WcSolver::new(mesh.clone(), cfg).unwrap();
    let mut rng = Pcg64::seed_from_u64(seed);
    let n = mesh.n_cells();
    let eps: Vec<f64> = (0..n).map(|_| rng.gen_range(0.6..1.0)).collect();
    s.set_initial_void_fraction(&eps).unwrap();
    s.set_hydrostatic().unwrap();
    let vel: Vec<Vec3> = (0..n)
        .map(|_| {
            Vec3::new(
                rng.gen_range(-0.05..0.05),
                rng.gen_range(-0.05..0.05),
                rng.gen_range(-0.05..0.05),
            )
        })
        .collect();
    s.set_velocity(&vel).unwrap();
    let ex = ExchangeFields {
        force_density: (0..n)
            .map(|_| {
                Vec3::new(
                    rng.gen_range(-50.0..50.0),
                    rng.gen_range(-50.0..50.0),
                    rng.gen_range(-50.0..50.0),
                )
            })
            .collect(),
        implicit_coefficient: (0..n).map(|_| rng.gen_range(0.0..2.0e4)).collect(),
        particle_velocity: (0..n).map(|_| Vec3::new(0.0, 0.0, rng.gen_range(-0.02..0.0))).collect(),
    };
    s.set_exchange(&ex);
    (s, eps)
}

/// ε(t) for the busy case: each cell oscillates by ±0.05 around its initial value.
fn eps_at(base: &[f64], t: f64) -> Vec<f64> {
    base.iter()
        .enumerate()
        .map(|(c, &e)| (e + 0.05 * (20.0 * t + c as f64).sin() * (20.0 * t).sin()).clamp(0.3, 1.0))
        .collect()
}

#[test]
fn hydrostatic_box_stays_at_rest() {
    // Water, c0 = 20 m/s, absolute p0 = 1 bar at the top, 0.1 m high, 8×8×16 cubic cells.
    let cfg = WcConfig {
        rho0: 1000.0,
        p0: 1.0e5,
        sound_speed: 20.0,
        mu_s: 1e-3,
        ..WcConfig::default()
    };
    let (g, n) = (9.81, 7.0);
    let mut s = WcSolver::new(box_mesh([0.05, 0.05, 0.1], [8, 8, 16]), cfg.clone()).unwrap();
    s.set_hydrostatic().unwrap();
    advance_steps(&mut s, 2000);
    assert_eq!(s.fluid_steps(), 2000);
    // Tolerance 1e-6 c0 (the brief): the discrete balance is exact, only round-off moves the fluid.
    let umax = s.velocity().iter().map(|v| v.norm()).fold(0.0, f64::max);
    println!("hydrostatic: max |u| = {umax:.3e} m/s after {} s", s.time());
    assert!(umax < 1e-6 * cfg.sound_speed, "max |u| = {umax}");
    let mesh = s.mesh().clone();
    let rho = s.density();
    let (bottom, top) = (mesh.index(3, 4, 0), mesh.index(3, 4, 15));
    let dp = s.pressure()[bottom] - s.pressure()[top];
    let dz = mesh.centre(top).z - mesh.centre(bottom).z;
    let column: Vec<f64> = (0..16).map(|k| rho[mesh.index(3, 4, k)]).collect();
    let rho_mean = column.iter().sum::<f64>() / 16.0;
    // Tolerance 0.1 % against ρ̄ g h (the brief), ρ̄ the column's mean density.
    let rel = (dp / (rho_mean * g * dz) - 1.0).abs();
    // The exact continuous Tait column: ∫ dp/ρ(p) = g Δz with ρ = ρ0 ((p + B)/K)^(1/n), K = ρ0 c0²/n.
    let k = cfg.rho0 * cfg.sound_speed.powi(2) / n;
    let b = k - cfg.p0;
    let e = (n - 1.0) / n;
    let p_top = s.pressure()[top];
    let p_bot = ((p_top + b).powf(e) + g * dz * cfg.rho0 * e / k.powf(1.0 / n)).powf(1.0 / e) - b;
    let rel_exact = (dp / (p_bot - p_top) - 1.0).abs();
    println!("hydrostatic: Δp = {dp:.6} Pa, ρ̄gh error {rel:.2e}, exact-Tait error {rel_exact:.2e}");
    assert!(rel < 1e-3, "Δp = {dp}, ρ̄ g h = {}", rho_mean * g * dz);
    // Tolerance 1e-6 against the exact column: the trapezoidal discrete balance is second order.
    assert!(rel_exact < 1e-6, "Δp = {dp}, exact {}", p_bot - p_top);
}

#[test]
fn pressure_pulse_travels_at_c0() {
    // 400×1×1 cells of 1 cm, free-slip, inviscid, no gravity; Gaussian Δρ/ρ0 = 1e-4, σ = 10 cells.
    let c0 = 10.0;
    let cfg = WcConfig {
        rho0: 1000.0,
        sound_speed: c0,
        mu_s: 0.0,
        gravity: Vec3::zeros(),
        walls: [[WallBc::FreeSlip; 2]; 3],
        ..WcConfig::default()
    };
    let mesh = box_mesh([4.0, 0.01, 0.01], [400, 1, 1]);
    let mut s = WcSolver::new(mesh.clone(), cfg).unwrap();
    let sigma = 0.1;
    let rho: Vec<f64> = (0..400)
        .map(|c| 1000.0 * (1.0 + 1e-4 * (-(mesh.centre(c).x - 2.0).powi(2) / (2.0 * sigma * sigma)).exp()))
        .collect();
    s.set_density(&rho).unwrap();
    let (mut ts, mut xs) = (vec![], vec![]);
    for step in 1..=30 {
        s.advance(0.005).unwrap();
        if step < 6 {
            continue; // let the two halves separate (0.6 m apart = 6 σ at t = 0.03 s)
        }
        let r = s.density();
        let i = (200..399).max_by(|&a, &b| r[a].total_cmp(&r[b])).unwrap();
        // Parabola through the three cells around the maximum: sub-cell peak position.
        let (l, m, h) = (r[i - 1], r[i], r[i + 1]);
        let shift = 0.5 * (l - h) / (l - 2.0 * m + h);
        xs.push(mesh.centre(i).x + shift * 0.01);
        ts.push(s.time());
    }
    let n = ts.len() as f64;
    let (tm, xm) = (ts.iter().sum::<f64>() / n, xs.iter().sum::<f64>() / n);
    let num: f64 = ts.iter().zip(&xs).map(|(t, x)| (t - tm) * (x - xm)).sum();
    let den: f64 = ts.iter().map(|t| (t - tm).powi(2)).sum();
    let speed = num / den;
    let err = (speed / c0 - 1.0).abs();
    println!(
        "pulse: fitted speed {speed:.5} m/s, error {:.3} %, max Mach {:.2e}",
        100.0 * err,
        s.max_mach()
    );
    // Tolerance 2 % (the brief); central MAC differences at 10 cells per σ are good to ~0.1 %.
    assert!(err < 0.02, "pulse speed {speed} vs c0 = {c0}");
}

#[test]
fn lid_driven_cavity_re100_matches_ghia() {
    // Re = U L ρ/μ = 100 with U = 1, L = 1, ρ0 = 1, μ = 0.01; c0 = 10 U (Mach ≤ 0.1); 64×64×1.
    let n = 64;
    let cfg = WcConfig {
        rho0: 1.0,
        sound_speed: 10.0,
        mu_s: 0.01,
        gravity: Vec3::zeros(),
        walls: [
            [WallBc::STILL, WallBc::STILL],
            [
                WallBc::STILL,
                WallBc::NoSlip {
                    velocity: Vec3::new(1.0, 0.0, 0.0),
                },
            ],
            [WallBc::FreeSlip, WallBc::FreeSlip],
        ],
        ..WcConfig::default()
    };
    let mut s = WcSolver::new(box_mesh([1.0, 1.0, 1.0 / n as f64], [n, n, 1]), cfg).unwrap();
    // To steady state: 20 L/U; the centre-line u must change by < 1e-4 U over the last 1 L/U.
    let mut prev = vec![0.0; n];
    let mut change = f64::INFINITY;
    while s.time() < 20.0 - 1e-9 {
        s.advance(1.0).unwrap();
        let now: Vec<f64> = (0..n).map(|j| s.face_velocity(0, [n / 2, j, 0]).unwrap()).collect();
        change = now.iter().zip(&prev).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        prev = now;
    }
    println!(
        "cavity: last change per 1 L/U {change:.2e}, max Mach {:.3}",
        s.max_mach()
    );
    assert!(change < 1e-4);
    let interp = |pts: &[(f64, f64)], x: f64| {
        let i = pts.partition_point(|p| p.0 < x).clamp(1, pts.len() - 1);
        let ((x0, y0), (x1, y1)) = (pts[i - 1], pts[i]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    };
    let h = 1.0 / n as f64;
    // u on the vertical centre line x = 0.5 (a face column), walls u = 0 and the lid u = 1.
    let mut u_line = vec![(0.0, 0.0)];
    u_line.extend((0..n).map(|j| ((j as f64 + 0.5) * h, s.face_velocity(0, [n / 2, j, 0]).unwrap())));
    u_line.push((1.0, 1.0));
    let mut v_line = vec![(0.0, 0.0)];
    v_line.extend((0..n).map(|i| ((i as f64 + 0.5) * h, s.face_velocity(1, [i, n / 2, 0]).unwrap())));
    v_line.push((1.0, 0.0));
    // Ghia, Ghia & Shin (1982), J. Comput. Phys. 48:387, Tables I and II, Re = 100.
    let ghia_u = [
        (1.0000, 1.00000),
        (0.9766, 0.84123),
        (0.9688, 0.78871),
        (0.9609, 0.73722),
        (0.9531, 0.68717),
        (0.8516, 0.23151),
        (0.7344, 0.00332),
        (0.6172, -0.13641),
        (0.5000, -0.20581),
        (0.4531, -0.21090),
        (0.2813, -0.15662),
        (0.1719, -0.10150),
        (0.1016, -0.06434),
        (0.0703, -0.04775),
        (0.0625, -0.04192),
        (0.0547, -0.03717),
        (0.0000, 0.0),
    ];
    let ghia_v = [
        (1.0000, 0.0),
        (0.9688, -0.05906),
        (0.9609, -0.07391),
        (0.9531, -0.08864),
        (0.9453, -0.10313),
        (0.9063, -0.16914),
        (0.8594, -0.22445),
        (0.8047, -0.24533),
        (0.5000, 0.05454),
        (0.2344, 0.17527),
        (0.2266, 0.17507),
        (0.1563, 0.16077),
        (0.0938, 0.12317),
        (0.0781, 0.10890),
        (0.0703, 0.10091),
        (0.0625, 0.09233),
        (0.0000, 0.0),
    ];
    let err_u = ghia_u
        .iter()
        .map(|&(y, u)| (interp(&u_line, y) - u).abs())
        .fold(0.0, f64::max);
    let err_v = ghia_v
        .iter()
        .map(|&(x, v)| (interp(&v_line, x) - v).abs())
        .fold(0.0, f64::max);
    println!("cavity: max |u − Ghia| = {err_u:.4} U, max |v − Ghia| = {err_v:.4} U");
    // Tolerance 5 % of U at each of Ghia's points (the brief).
    assert!(err_u < 0.05 && err_v < 0.05);
}

#[test]
fn mass_is_conserved_with_moving_void_fraction() {
    let (mut s, base) = busy_case([12, 10, 8], 7);
    let m0 = s.total_mass();
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let dt = s.stable_dt();
        s.set_void_fraction(&eps_at(&base, s.time() + dt));
        s.advance(dt).unwrap();
        worst = worst.max((s.total_mass() / m0 - 1.0).abs());
    }
    println!(
        "mass: worst relative drift {worst:.2e} over 500 steps, max Mach {:.3}",
        s.max_mach()
    );
    // Tolerance 1e-12 relative (the brief): the flux form conserves Σ ε ρ ΔV to round-off.
    assert!(worst < 1e-12);
}

#[test]
fn uniform_force_changes_momentum_by_f_v_t() {
    // Periodic in x, free-slip y and z walls (parallel to x: they exert no x force), no gravity,
    // random initial velocity and a spatially varying ε; a uniform F along x for time T.
    let cfg = WcConfig {
        rho0: 1000.0,
        sound_speed: 10.0,
        mu_s: 1e-3,
        gravity: Vec3::zeros(),
        walls: [[WallBc::Periodic; 2], [WallBc::FreeSlip; 2], [WallBc::FreeSlip; 2]],
        ..WcConfig::default()
    };
    let mesh = box_mesh([0.1, 0.08, 0.06], [10, 8, 6]);
    let n = mesh.n_cells();
    let mut s = WcSolver::new(mesh, cfg).unwrap();
    let mut rng = Pcg64::seed_from_u64(3);
    let eps: Vec<f64> = (0..n).map(|_| rng.gen_range(0.7..1.0)).collect();
    s.set_initial_void_fraction(&eps).unwrap();
    let vel: Vec<Vec3> = (0..n)
        .map(|_| Vec3::new(rng.gen_range(-0.02..0.02), rng.gen_range(-0.02..0.02), 0.0))
        .collect();
    s.set_velocity(&vel).unwrap();
    let f = 20.0;
    s.set_exchange(&ExchangeFields {
        force_density: vec![Vec3::new(f, 0.0, 0.0); n],
        implicit_coefficient: vec![0.0; n],
        particle_velocity: vec![Vec3::zeros(); n],
    });
    let p0 = s.total_momentum().x;
    let t = 0.1;
    s.advance(t).unwrap();
    let expected = f * 0.1 * 0.08 * 0.06 * t;
    let rel = ((s.total_momentum().x - p0) / expected - 1.0).abs();
    println!(
        "momentum: ΔP_x relative error {rel:.2e} over {} sub-steps",
        s.fluid_steps()
    );
    // Tolerance 1e-10 relative (the brief): every momentum term is a flux difference.
    assert!(rel < 1e-10);
}

#[test]
fn fixed_dt_above_the_acoustic_limit_is_refused() {
    let mesh = box_mesh([0.1, 0.1, 0.1], [10, 10, 10]);
    let limit = 0.5 * 0.01 / 20.0;
    let cfg = WcConfig {
        dt: Some(2.0 * limit),
        ..WcConfig::default()
    };
    match WcSolver::new(mesh.clone(), cfg) {
        Err(
            e @ FluidError::DtAboveLimit {
                limit: l, limit_name, ..
            },
        ) => {
            println!("refusal: {e}");
            assert_eq!(limit_name, "acoustic");
            // Tolerance 1e-12 relative: the limit at rest is exactly CFL·Δx/c0.
            assert!((l / limit - 1.0).abs() < 1e-12, "limit {l} vs {limit}");
            assert!(e.to_string().contains("dt = \"auto\""));
        }
        other => panic!("expected a refusal, got {:?}", other.map(|_| ())),
    }
    let ok = WcConfig {
        dt: Some(0.9 * limit),
        ..WcConfig::default()
    };
    let mut s = WcSolver::new(mesh, ok).unwrap();
    let rep = s.advance(10.0 * limit).unwrap();
    assert_eq!(rep.sub_steps, 12);
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    // 16×12×10 is one rayon task (runs on the calling thread); 40×30×12 (18,816 padded values)
    // splits into three, so the passes' task split is exercised on 2 threads.
    for (cells, steps) in [([16, 12, 10], 200), ([40, 30, 12], 40)] {
        one_and_two_threads_give_identical_bits_on(cells, steps);
    }
}

fn one_and_two_threads_give_identical_bits_on(cells: [usize; 3], steps: usize) {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let (mut s, base) = busy_case(cells, 11);
            for _ in 0..steps {
                let dt = s.stable_dt();
                s.set_void_fraction(&eps_at(&base, s.time() + dt));
                s.advance(dt).unwrap();
            }
            let mut bits: Vec<u64> = vec![];
            for v in s
                .velocity()
                .iter()
                .chain(s.pressure_gradient())
                .chain(s.viscous_stress_divergence())
            {
                bits.extend(v.iter().map(|x| x.to_bits()));
            }
            bits.extend(s.pressure().iter().chain(&s.density()).map(|x| x.to_bits()));
            bits.push(s.total_mass().to_bits());
            bits.push(s.max_mach().to_bits());
            bits
        })
    };
    // Tolerance: none, bit-identical.
    assert!(run(1) == run(2), "{cells:?}");
}

#[test]
#[ignore = "performance measurement: cargo test --release --test suite fluid_single_phase:: -- --ignored --nocapture"]
fn throughput_64_cubed() {
    let cfg = WcConfig {
        sound_speed: 20.0,
        ..WcConfig::default()
    };
    let n = 64;
    let mut s = WcSolver::new(box_mesh([0.064, 0.064, 0.064], [n, n, n]), cfg).unwrap();
    s.set_hydrostatic().unwrap();
    s.set_velocity_with(|x| Vec3::new((x.y * 50.0).sin() * 0.05, (x.z * 50.0).sin() * 0.05, 0.0))
        .unwrap();
    advance_steps(&mut s, 5);
    let (steps0, t) = (s.fluid_steps(), std::time::Instant::now());
    advance_steps(&mut s, 50);
    let secs = t.elapsed().as_secs_f64();
    // Count sub-steps, not advances: a cell-update is one cell for one full (three-stage) step.
    let steps = (s.fluid_steps() - steps0) as usize;
    let rate = (n * n * n * steps) as f64 / secs;
    println!(
        "throughput: {rate:.3e} cell-updates/s on {} threads ({:.3e} per thread), {steps} steps in {secs:.2} s",
        rayon::current_num_threads(),
        rate / rayon::current_num_threads() as f64
    );
}
