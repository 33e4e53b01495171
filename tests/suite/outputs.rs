//! What the outputs say is true: the largest overlap of a run is the largest of every step (not
//! the final state's), the same at every thread count and instruction set, and matches the
//! elastic Hertz impact; series.csv's mean velocity and per-material mean height and vertical
//! velocity are those of the particles.

use crate::common::{law, rel_err, rigid_wall_moduli, same_material_moduli, world, Glass};
use cfddem::dem::diagnostics::{diagnostics, max_overlap_fraction};
use cfddem::dem::time_step::hertz_max_overlap;
use cfddem::dem::walls::box_walls;
use cfddem::dem::{DampingModel, DemWorld, Particles, PlaneWall, SimdLevel, Vec3};
use std::path::Path;
use std::process::Command;

const R: f64 = 0.5e-3;

/// Steps `w` one step at a time for `steps` steps and returns the largest overlap over the
/// smaller diameter that the diagnostics see after the first force evaluation and every step.
fn largest_of_every_step(w: &mut DemWorld, steps: u64) -> f64 {
    w.compute_forces();
    let mut largest = max_overlap_fraction(&w.state).0;
    for _ in 0..steps {
        w.step();
        largest = largest.max(max_overlap_fraction(&w.state).0);
    }
    largest
}

/// A glass sphere hitting a rigid floor at 0.5 m/s and rebounding: the run's largest overlap
/// is the largest of every step, and within 2 % of the elastic Hertz peak (e = 0.99: the
/// damping lowers the peak by well under a per cent); the final state has none.
#[test]
fn a_wall_impact_keeps_its_peak_overlap() {
    let (v, dt) = (0.5, 2e-8);
    let mut p = Particles::default();
    p.push(
        Vec3::new(0.0, 0.0, R * 1.001),
        Vec3::new(0.0, 0.0, -v),
        Vec3::zeros(),
        R,
        Glass::RHO,
        0,
    );
    let (e_star, g_star) = rigid_wall_moduli(Glass::E, Glass::NU);
    let floor = PlaneWall {
        point: Vec3::zeros(),
        normal: Vec3::z(),
        material: 0,
    };
    let lo = Vec3::new(-0.01, -0.01, -0.01);
    let mut w = world(
        p,
        vec![floor],
        law(e_star, g_star, 0.99, 0.3, DampingModel::Exact),
        dt,
        lo,
        -lo,
    );
    let m = w.state.particles.mass[0];
    let largest = largest_of_every_step(&mut w, 2000);
    assert!(w.state.particles.velocity[0].z > 0.9 * v, "no rebound yet");
    assert_eq!(w.state.largest_overlap.to_bits(), largest.to_bits());
    assert_eq!(
        diagnostics(&w.state).max_overlap_over_d,
        0.0,
        "still in contact at the end"
    );
    let hertz = hertz_max_overlap(m, R, e_star, v) / (2.0 * R);
    let err = rel_err(largest, hertz);
    println!(
        "wall impact: largest overlap {largest:.6e} d, elastic Hertz {hertz:.6e} d ({:.2} %)",
        100.0 * err
    );
    assert!(
        largest < hertz && err < 0.02,
        "largest overlap {largest:e} d, Hertz {hertz:e} d"
    );
}

/// Two equal spheres meeting head-on at ±0.5 m/s: the pair contact's peak, as above, with
/// m* = m/2, R* = r/2 and the approach speed 1 m/s.
#[test]
fn a_pair_impact_keeps_its_peak_overlap() {
    let (v, dt) = (0.5, 2e-8);
    let mut p = Particles::default();
    for s in [-1.0, 1.0] {
        p.push(
            Vec3::new(0.0, 0.0, s * R * 1.001),
            Vec3::new(0.0, 0.0, -s * v),
            Vec3::zeros(),
            R,
            Glass::RHO,
            0,
        );
    }
    let (e_star, g_star) = same_material_moduli(Glass::E, Glass::NU);
    let lo = Vec3::new(-0.01, -0.01, -0.01);
    let mut w = world(
        p,
        vec![],
        law(e_star, g_star, 0.99, 0.3, DampingModel::Exact),
        dt,
        lo,
        -lo,
    );
    let m = w.state.particles.mass[0];
    let largest = largest_of_every_step(&mut w, 2000);
    assert_eq!(w.state.largest_overlap.to_bits(), largest.to_bits());
    assert_eq!(
        diagnostics(&w.state).max_overlap_over_d,
        0.0,
        "still in contact at the end"
    );
    let hertz = hertz_max_overlap(0.5 * m, 0.5 * R, e_star, 2.0 * v) / (2.0 * R);
    let err = rel_err(largest, hertz);
    println!(
        "pair impact: largest overlap {largest:.6e} d, elastic Hertz {hertz:.6e} d ({:.2} %)",
        100.0 * err
    );
    assert!(
        largest < hertz && err < 0.02,
        "largest overlap {largest:e} d, Hertz {hertz:e} d"
    );
}

/// A loose lattice of 1,200 spheres of two sizes falling into a box (pair and wall contacts,
/// list rebuilds, many batches): the largest overlap is the largest of every step, to the bit,
/// at 1 and 2 threads and every instruction set this CPU has.
#[test]
fn the_largest_overlap_is_the_same_at_every_thread_count_and_level() {
    let make = || {
        let mut p = Particles::default();
        let a = 2.4 * R;
        for k in 0..1200usize {
            let (i, j, l) = (k % 10, (k / 10) % 10, k / 100);
            let r = if k % 3 == 0 { 0.7 * R } else { R };
            let x = Vec3::new((i as f64 + 0.5) * a, (j as f64 + 0.5) * a, (l as f64 + 0.5) * a);
            let v = Vec3::new(
                0.05 * ((k * 7 % 5) as f64 - 2.0),
                0.04 * ((k * 3 % 4) as f64 - 1.5),
                -0.3,
            );
            p.push(x, v, Vec3::zeros(), r, 2500.0, 0);
        }
        let (e_star, g_star) = same_material_moduli(5e6, 0.3);
        let hi = Vec3::new(10.0 * a, 10.0 * a, 12.0 * a);
        let mut w = world(
            p,
            box_walls(Vec3::zeros(), hi, 0),
            law(e_star, g_star, 0.5, 0.5, DampingModel::Exact),
            1e-5,
            Vec3::zeros(),
            hi,
        );
        w.state.gravity = Vec3::new(0.0, 0.0, -9.81);
        w
    };
    let mut results = Vec::new();
    for threads in [1, 2] {
        for level in SimdLevel::ALL.into_iter().filter(|l| l.available()) {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let (engine, stepped) = pool.install(|| {
                let mut a = make();
                a.set_simd(level).unwrap();
                a.compute_forces();
                a.run_steps(1500);
                let mut b = make();
                b.set_simd(level).unwrap();
                let stepped = largest_of_every_step(&mut b, 1500);
                (a.state.largest_overlap, stepped)
            });
            assert_eq!(engine.to_bits(), stepped.to_bits(), "{threads} thread(s), {level}");
            results.push((threads, level, engine));
        }
    }
    println!("largest overlap over 1,500 steps: {:.6e} d", results[0].2);
    assert!(results[0].2 > 1e-3, "the spheres barely touched: {:e} d", results[0].2);
    assert!(
        results.iter().all(|r| r.2.to_bits() == results[0].2.to_bits()),
        "{results:?}"
    );
}

fn run_case(text: &str, name: &str) -> (std::path::PathBuf, serde_json::Value, String) {
    let dir = std::env::temp_dir().join(format!("cfddem-outputs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("case.toml"), text).unwrap();
    let out = dir.join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .args(["run", dir.to_str().unwrap(), "--threads", "2", "--no-vtk", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let summary = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (dir, summary, String::from_utf8_lossy(&run.stdout).into_owned())
}

/// A dropped sphere bounces off the floor and is in flight at the end: summary.json's
/// `max_overlap_over_d` is the impact's, `final_max_overlap_over_d` is 0, and the closing
/// line's "largest overlap" is the impact's.
#[test]
fn the_summary_reports_the_largest_overlap_of_the_run() {
    let case = r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.01, 0.01, 0.02]
wall_material = "glass"
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
[[particles.list]]
material = "glass"
diameter = 0.001
position = [0.005, 0.005, 0.01]
[time]
end = 0.06
dt = "auto"
output_interval = 0.01
"#;
    let (dir, summary, stdout) = run_case(case, "bounce");
    let largest = summary["max_overlap_over_d"].as_f64().unwrap();
    let last = summary["final_max_overlap_over_d"].as_f64().unwrap();
    // Free fall from 9.5 mm: 0.43 m/s at the floor, about 2.8 % of d for this soft glass.
    assert!(largest > 0.01 && largest < 0.05, "largest overlap {largest} d");
    assert_eq!(last, 0.0, "the sphere should be in flight at the end");
    assert!(
        stdout.contains(&format!("largest overlap {:.3} % of d", 100.0 * largest)),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The first 0.05 s of the small segregation case: series.csv's per-material mean heights
/// start at the particles' own, the mean velocity is the two species' count-weighted mean, and
/// the heavy species sinks faster than the light one.
#[test]
fn the_series_has_the_mean_velocity_and_each_materials_settling() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("openfoam-case/segregation-small/case.toml");
    let text = std::fs::read_to_string(&shipped).unwrap();
    let text: String = text
        .lines()
        .map(|l| if l.starts_with("end = ") { "end = 0.05" } else { l })
        .collect::<Vec<_>>()
        .join("\n");
    let scene = cfddem::scene::load_str(&text, &shipped).unwrap();
    let (dir, _, _) = run_case(&text, "series");
    let series = std::fs::read_to_string(dir.join("out/series.csv")).unwrap();
    let mut lines = series.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    assert_eq!(&header[11..14], &["mean_vx", "mean_vy", "mean_vz"]);
    for (m, species) in ["heavy", "light"].iter().enumerate() {
        let p = &scene.particles;
        let zs: Vec<f64> = (0..p.len())
            .filter(|&i| p.material[i] as usize == m)
            .map(|i| p.position[i].z)
            .collect();
        let z0 = zs.iter().sum::<f64>() / zs.len() as f64;
        assert_eq!(scene.materials[m].name, *species);
        assert!(rel_err(rows[0][col(&format!("z_mean_{species}"))], z0) < 1e-9);
        assert_eq!(rows[0][col(&format!("vz_mean_{species}"))], 0.0);
    }
    let last = rows.last().unwrap();
    let (heavy, light) = (last[col("vz_mean_heavy")], last[col("vz_mean_light")]);
    println!("at {:.3} s: heavy {heavy:.4e} m/s, light {light:.4e} m/s", last[0]);
    assert!(heavy < light && light < 0.0, "heavy {heavy}, light {light}");
    // 500 of each: the mean of all is the mean of the two means.
    assert!(rel_err(last[col("mean_vz")], 0.5 * (heavy + light)) < 1e-8);
    let _ = std::fs::remove_dir_all(&dir);
}
