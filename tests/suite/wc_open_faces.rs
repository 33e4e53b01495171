//! The weakly-compressible solver with open faces (docs/fluid-wc.md, "Open faces"): sound leaves
//! through a characteristic outlet, mass is accounted for exactly, an inlet fixes the mass flux
//! whatever the void fraction next to it, and a column at rest under an outlet stays at rest.

use cfddem::fluid::{FluidSolver, InletBc, OutletBc, VelocitySchedule, WallBc, WcConfig, WcSolver};
use cfddem::mesh::{RectilinearMesh, Vec3};

fn advance_to(s: &mut WcSolver, t_end: f64, dt: f64) {
    while s.time() < t_end - 1e-12 {
        s.advance(dt.min(t_end - s.time())).expect("advance");
    }
}

/// A 1 m long channel along x of 200 cells, free-slip sides, no gravity or viscosity, x+ an
/// outlet: a right-going Gaussian pulse p' = A exp(−(x−x0)²/w²), u = p'/(ρ0 c0), set at
/// x0 = 0.7 m, w = 0.03 m (6 cells). Returns the largest |p'| in x ≥ 0.4 m once the pulse has
/// travelled 0.6 m (the reflection, centred back at 0.7 m), over A. The small left-going part of
/// the discrete start is then near x = 0.1 m, outside the window.
fn pulse_reflection(outlet: OutletBc) -> (f64, f64) {
    let (n, length, c0, rho0, amp) = (200, 1.0, 20.0, 1000.0, 1.0);
    let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(length, 0.005, 0.005), [n, 1, 1]);
    let cfg = WcConfig {
        rho0,
        sound_speed: c0,
        mu_s: 0.0,
        gravity: Vec3::zeros(),
        walls: [
            [WallBc::FreeSlip, WallBc::Outlet { pressure: 0.0 }],
            [WallBc::FreeSlip; 2],
            [WallBc::FreeSlip; 2],
        ],
        outlet,
        ..WcConfig::default()
    };
    let mut s = WcSolver::new(mesh, cfg).unwrap();
    let h = length / n as f64;
    let pulse = |x: f64| amp * (-((x - 0.7) / 0.03f64).powi(2)).exp();
    let tait = *s.tait();
    let rho: Vec<f64> = (0..n)
        .map(|i| tait.density(pulse((i as f64 + 0.5) * h)).unwrap())
        .collect();
    let vel: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(pulse((i as f64 + 0.5) * h) / (rho0 * c0), 0.0, 0.0))
        .collect();
    s.set_velocity(&vel).unwrap();
    s.set_density(&rho).unwrap();
    let start = s.pressure().iter().cloned().fold(0.0, f64::max);
    advance_to(&mut s, 0.6 / c0, 1e-4);
    let window = (0..n).filter(|&i| (i as f64 + 0.5) * h >= 0.4);
    let back = window.map(|i| s.pressure()[i].abs()).fold(0.0, f64::max);
    (back / amp, start / amp)
}

/// A characteristic outlet lets an acoustic pulse leave: the reflected amplitude is ≤ 5 % of the
/// incident (the bound); the plain fixed-pressure outlet reflects it whole (≥ 90 %, the
/// rest lost to the central scheme's dispersion of a 6-cell pulse over 0.6 m).
#[test]
fn a_characteristic_outlet_lets_sound_leave_and_a_fixed_pressure_one_reflects_it() {
    let (fixed, a0) = pulse_reflection(OutletBc::FixedPressure);
    let (characteristic, _) = pulse_reflection(OutletBc::Characteristic { relaxation: 0.25 });
    eprintln!("incident {a0:.4}, reflected: fixed pressure {fixed:.4}, characteristic {characteristic:.4}");
    assert!((a0 - 1.0).abs() < 0.01, "the pulse starts at amplitude {a0}");
    assert!(
        fixed >= 0.9,
        "a fixed-pressure outlet reflects {fixed} of the pulse, expected ~1"
    );
    assert!(
        characteristic <= 0.05,
        "the characteristic outlet reflects {characteristic} of the pulse, bound 0.05"
    );
}

/// A column 40 mm deep with a bed-like void fraction (0.4 in the lowest quarter), a velocity
/// inlet at z− ramping from 0 to 5 mm/s, a characteristic outlet at z+: the mass in the box
/// changes by exactly what came in through the open faces, |M(t) − M(0) − inflow| ≤ 1e-12 M.
/// Then, with the characteristic outlet, the superficial mass flux through every z-plane is ρ0·U
/// within 0.1 % at t = 0.3 s (the inlet fixes it whatever ε is next to it; the rest is the
/// column's compressibility and what is left of the start-up sound).
#[test]
fn open_faces_balance_the_mass_and_an_inlet_fixes_the_flux_through_a_bed() {
    for outlet in [OutletBc::Characteristic { relaxation: 0.25 }, OutletBc::FixedPressure] {
        let cells = [4, 4, 16];
        let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.01, 0.01, 0.04), cells);
        let u_in = 0.005;
        let cfg = WcConfig {
            sound_speed: 5.0,
            walls: [
                [WallBc::STILL; 2],
                [WallBc::STILL; 2],
                [WallBc::Inlet, WallBc::Outlet { pressure: 0.0 }],
            ],
            inlets: vec![InletBc {
                axis: 2,
                upper: false,
                velocity: VelocitySchedule {
                    rows: vec![(0.0, 0.0), (0.05, u_in)],
                    linear: true,
                },
            }],
            outlet,
            ..WcConfig::default()
        };
        let mut s = WcSolver::new(mesh.clone(), cfg).unwrap();
        let eps: Vec<f64> = (0..mesh.n_cells())
            .map(|c| if mesh.ijk(c)[2] < 4 { 0.4 } else { 1.0 })
            .collect();
        s.set_initial_void_fraction(&eps).unwrap();
        s.set_hydrostatic().unwrap();
        let m0 = s.total_mass();
        let (mut worst, mut change): (f64, f64) = (0.0, 0.0);
        for _ in 0..60 {
            s.advance(0.005).unwrap();
            worst = worst.max((s.total_mass() - m0 - s.inflow_mass()).abs() / m0);
            change = change.max((s.total_mass() - m0).abs() / m0);
        }
        // The column compresses as the flow starts: the balance has something to account for.
        assert!(
            change > 1e-8,
            "{outlet:?}: the mass changed by only {change:e}: the test would not test"
        );
        assert!(worst <= 1e-12, "{outlet:?}: mass balance off by {worst:e} of the mass");
        let rho = s.density();
        let mut flux_error: f64 = 0.0;
        for k in 0..=cells[2] {
            let mut flux = 0.0;
            for j in 0..cells[1] {
                for i in 0..cells[0] {
                    // The face's ε ρ is the mean of its cells' (the inlet and outlet faces: the
                    // cell's): the superficial mass flux is (ε ρ)_f u.
                    let below = (k > 0).then(|| mesh.index(i, j, k - 1));
                    let above = (k < cells[2]).then(|| mesh.index(i, j, k));
                    let q = |c: Option<usize>| c.map(|c| eps[c] * rho[c]);
                    let qf = match (q(below), q(above)) {
                        (Some(a), Some(b)) => 0.5 * (a + b),
                        (a, b) => a.or(b).unwrap(),
                    };
                    flux += qf * s.face_velocity(2, [i, j, k]).unwrap();
                }
            }
            let mean = flux / (cells[0] * cells[1]) as f64;
            flux_error = flux_error.max((mean / (1000.0 * u_in) - 1.0).abs());
        }
        eprintln!("{outlet:?}: balance {worst:e}, largest plane flux error {flux_error:e}");
        // The fixed-pressure outlet keeps the start-up sound in the box (it reflects it), so its
        // flux still rings at t = 0.3 s (about 1 %); the bound is for the characteristic outlet.
        if matches!(outlet, OutletBc::Characteristic { .. }) {
            assert!(flux_error <= 1e-3, "plane mass flux off by {flux_error:e} of ρ0·U");
        }
    }
}

/// Water at rest in discrete hydrostatic balance under an outlet at p0 stays at rest: the
/// outlet face's half-cell momentum balance is the first step of the hydrostatic march.
#[test]
fn a_column_at_rest_under_an_outlet_stays_at_rest() {
    for outlet in [OutletBc::Characteristic { relaxation: 0.25 }, OutletBc::FixedPressure] {
        let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.01, 0.01, 0.05), [3, 3, 10]);
        let cfg = WcConfig {
            sound_speed: 10.0,
            walls: [
                [WallBc::STILL; 2],
                [WallBc::STILL; 2],
                [WallBc::STILL, WallBc::Outlet { pressure: 0.0 }],
            ],
            outlet,
            ..WcConfig::default()
        };
        let mut s = WcSolver::new(mesh, cfg).unwrap();
        s.set_hydrostatic().unwrap();
        let m0 = s.total_mass();
        s.advance(0.05).unwrap();
        let umax = s.velocity().iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert!(umax < 1e-12, "{outlet:?}: the column moves at {umax:e} m/s");
        assert!((s.total_mass() - m0).abs() < 1e-13 * m0);
    }
}
