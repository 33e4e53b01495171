//! The valid cases in tests/cases/good load, and their derived values are right.

// CaseError carries its whole context (file, line, key, value, hint) by value.
#![allow(clippy::result_large_err)]

use cfddem::dem::time_step::rayleigh_time;
use cfddem::scene::report;
use cfddem::scene::{load, load_str, mixing_rule, DampingModel, FluidBackend, Scene, TimeStep, Vec3};
use std::path::Path;

fn good(name: &str) -> Scene {
    match load(&Path::new("tests/cases/good").join(name)) {
        Ok(s) => s,
        Err(e) => panic!("{name}: {e}"),
    }
}

fn text(name: &str) -> String {
    std::fs::read_to_string(Path::new("tests/cases/good").join(name).join("case.toml")).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Brute force: no two spheres overlap (touching is allowed).
fn assert_no_overlaps(s: &Scene) {
    let p = &s.particles;
    for i in 0..p.len() {
        for j in 0..i {
            let reach = 0.5 * (p.diameter[i] + p.diameter[j]);
            let d2 = (p.position[i] - p.position[j]).norm_squared();
            assert!(d2 >= reach * reach * (1.0 - 1e-12), "particles {i} and {j} overlap");
        }
    }
}

fn smallest_rayleigh_by_hand(s: &Scene) -> f64 {
    (0..s.particles.len())
        .map(|i| {
            let m = &s.materials[s.particles.material[i] as usize];
            rayleigh_time(
                0.5 * s.particles.diameter[i],
                m.density,
                m.youngs_modulus,
                m.poisson_ratio,
            )
        })
        .fold(f64::INFINITY, f64::min)
}

/// Site (i, j, k) of the test lattices: first site at a/2 = 0.55 mm, spacing a = 1.1 mm.
fn site(i: usize, j: usize, k: usize) -> Vec3 {
    Vec3::new(
        0.00055 + i as f64 * 0.0011,
        0.00055 + j as f64 * 0.0011,
        0.00055 + k as f64 * 0.0011,
    )
}

#[test]
fn lattice_sites_are_exact() {
    let s = good("lattice");
    assert_eq!(s.name, "dem-bed-small");
    assert_eq!(s.seed, 42);
    assert_eq!(s.particles.len(), 4 * 5 * 6);
    for k in 0..6 {
        for j in 0..5 {
            for i in 0..4 {
                let n = i + 4 * (j + 5 * k);
                assert_eq!(s.particles.position[n], site(i, j, k), "site {i} {j} {k}");
                assert_eq!(s.particles.diameter[n], 0.001);
                assert_eq!(s.particles.material[n], 0);
            }
        }
    }
    // random_velocity = 0.05: uniform in ±0.05 per component, seeded, not all equal.
    let v = &s.particles.velocity;
    assert!(v.iter().all(|v| v.iter().all(|c| c.abs() <= 0.05)));
    assert!(v.iter().any(|v| v.x > 0.03) && v.iter().any(|v| v.x < -0.03));
    assert_eq!(s.particles.velocity, good("lattice").particles.velocity, "reproducible");
    assert!(s.particles.spin.iter().all(|w| *w == Vec3::zeros()));
}

/// A lattice longest along x is numbered y fastest, then z, then x (the axis of the most sites
/// slowest, the others in x, y, z order), so that index ranges cut it across its long side.
/// Exact: every site where the rule puts it.
#[test]
fn lattice_numbering_runs_along_its_longest_axis_last() {
    let text = std::fs::read_to_string("tests/cases/good/lattice/case.toml")
        .unwrap()
        .replace("max = [0.0044, 0.0055, 0.0088]", "max = [0.0066, 0.0044, 0.0033]")
        .replace("count = [4, 5, 6]", "count = [6, 4, 3]");
    let s = load_str(&text, Path::new("lattice-along-x/case.toml")).unwrap();
    assert_eq!(s.particles.len(), 6 * 4 * 3);
    for i in 0..6 {
        for k in 0..3 {
            for j in 0..4 {
                let n = j + 4 * (k + 3 * i);
                assert_eq!(s.particles.position[n], site(i, j, k), "site {i} {j} {k}");
            }
        }
    }
}

#[test]
fn lattice_box_walls_and_fixed_dt() {
    let s = good("lattice");
    let names: Vec<&str> = s.walls.iter().map(|w| w.name.as_str()).collect();
    assert_eq!(names, ["x-", "x+", "y-", "y+", "z-", "z+"]);
    assert_eq!(s.walls[5].point, Vec3::new(0.0044, 0.0055, 0.0088));
    assert_eq!(s.walls[5].normal, Vec3::new(0.0, 0.0, -1.0));
    assert_eq!(s.walls[0].normal, Vec3::new(1.0, 0.0, 0.0));
    assert_eq!(s.time.dt, TimeStep::Fixed(1e-5));
    assert_eq!(s.time_step(), 1e-5);
    // T_R for d = 1 mm, ρ = 2500, E = 5e6, ν = 0.3, by hand: π·5e-4·√(2500·2.6/5e6)/0.92553.
    let tr = std::f64::consts::PI * 5e-4 * (2500.0f64 * 2.6 / 5e6).sqrt() / 0.92553;
    assert!(rel(tr, 6.11929e-5) < 1e-5);
    let r = report::report(&s);
    assert!(rel(r.rayleigh.as_ref().unwrap().time, tr) < 1e-12);
    assert_eq!(r.dt_rule, "fixed 1e-5 s = 0.16 T_R");
    assert_eq!(r.steps, 20_000);
    assert_eq!(r.output_frames, 21);
    assert_eq!(s.dem.skin, 0.2 * 0.001);
    assert_eq!(s.dem.max_overlap_fraction, 0.1);
    assert_eq!(s.dem.damping, DampingModel::Exact);
    assert!(!s.dem.rolling_resistance);
    assert!(s.output.vtk);
    assert_eq!(s.fluid.backend, FluidBackend::None);
}

#[test]
fn fill_count_region_no_overlaps() {
    let s = good("fill");
    let p = &s.particles;
    assert_eq!(p.len(), 500);
    assert_eq!(p.material.iter().filter(|&&m| m == 0).count(), 300);
    assert_eq!(p.material.iter().filter(|&&m| m == 1).count(), 200);
    for i in 0..p.len() {
        let (x, r) = (p.position[i], 0.5 * p.diameter[i]);
        assert!((0.0008..=0.0012).contains(&p.diameter[i]));
        // Region z from 0.005 to 0.04, clipped by the box to 0.03.
        assert!(x.x >= r && x.x <= 0.01 - r && x.y >= r && x.y <= 0.01 - r, "{i}");
        assert!(x.z >= 0.005 + r && x.z <= 0.03 - r, "{i}");
        let v = if p.material[i] == 1 {
            Vec3::new(0.0, 0.0, -0.1)
        } else {
            Vec3::zeros()
        };
        assert_eq!(p.velocity[i], v);
    }
    assert_no_overlaps(&s);
    // Both species spread through the region: mixed, not layered by species.
    let mean_z = |m: u16| {
        let z: Vec<f64> = (0..p.len())
            .filter(|&i| p.material[i] == m)
            .map(|i| p.position[i].z)
            .collect();
        z.iter().sum::<f64>() / z.len() as f64
    };
    assert!((mean_z(0) - mean_z(1)).abs() < 0.002);
}

#[test]
fn fill_is_reproducible_and_seed_dependent() {
    let a = good("fill");
    let b = good("fill");
    assert_eq!(a.particles, b.particles);
    let file = Path::new("tests/cases/good/fill/case.toml");
    let other = load_str(&text("fill").replace("seed = 7", "seed = 8"), file).unwrap();
    assert_eq!(other.particles.len(), 500);
    assert_ne!(a.particles.position, other.particles.position);
    // The entry has its own seed: changing the global one does not move it.
    let global = load_str(&text("fill").replace("seed = 3", "seed = 4"), file).unwrap();
    assert_eq!(a.particles, global.particles);
}

#[test]
fn auto_dt_is_the_fraction_of_the_smallest_rayleigh_time() {
    for (case, fraction) in [("fill", 0.2), ("csv", 0.2), ("segregation", 0.2), ("list", 0.15)] {
        let s = good(case);
        assert_eq!(s.time.dt, TimeStep::Auto { fraction });
        let dt = fraction * smallest_rayleigh_by_hand(&s);
        assert!(rel(s.time_step(), dt) < 1e-12, "{case}");
        let r = report::report(&s);
        assert!(rel(r.dt, dt) < 1e-12);
        assert_eq!(r.dt_rule, format!("auto: {fraction:.2} × T_R"));
    }
}

#[test]
fn segregation_fill_of_10000_is_fast_and_mixed() {
    let t = std::time::Instant::now();
    let s = good("segregation");
    let elapsed = t.elapsed().as_secs_f64();
    let limit = if cfg!(debug_assertions) { 10.0 } else { 0.5 };
    assert!(elapsed < limit, "{elapsed} s");
    let p = &s.particles;
    assert_eq!(p.len(), 10_000);
    assert_eq!(p.material.iter().filter(|&&m| m == 0).count(), 5000);
    assert_no_overlaps(&s);
    assert!(p
        .position
        .iter()
        .all(|x| (0..3).all(|a| x[a] >= 0.0005 && x[a] <= [0.02, 0.02, 0.06][a] - 0.0005)));
    let r = report::report(&s);
    assert!(rel(r.solid_fraction, 10_000.0 * std::f64::consts::PI * 1e-9 / 6.0 / 2.4e-5) < 1e-12);
    assert!((r.solid_fraction - 0.218).abs() < 0.001);
    assert_eq!(s.fluid.backend, FluidBackend::Wc);
}

#[test]
fn list_values_overrides_and_mixing() {
    let s = good("list");
    let p = &s.particles;
    assert_eq!(p.len(), 3);
    assert_eq!(p.position[0], Vec3::new(0.00501, 0.005, 0.035));
    assert_eq!(p.velocity[1], Vec3::new(0.0, 0.0, -0.05));
    assert_eq!(p.spin[1], Vec3::new(0.0, 10.0, 0.0));
    assert_eq!(p.diameter[2], 0.002);
    let idx = |n: &str| s.materials.iter().position(|m| m.name == n).unwrap();
    let (glass, steel, pom) = (idx("glass"), idx("steel"), idx("pom"));
    assert_eq!(p.material.to_vec(), vec![glass as u16, pom as u16, steel as u16]);
    // Override, with the value it leaves out mixed: √(0.01 · 0) = 0.
    let gs = s.pair(glass, steel);
    assert_eq!((gs.restitution, gs.friction, gs.rolling_friction), (0.7, 0.3, 0.0));
    assert_eq!(s.pair(steel, glass), gs);
    // Mixing rule: geometric mean.
    let gp = s.pair(glass, pom);
    assert!(rel(gp.restitution, (0.9f64 * 0.6).sqrt()) < 1e-15);
    assert!(rel(gp.friction, (0.4f64 * 0.25).sqrt()) < 1e-15);
    assert_eq!(gp, mixing_rule(&s.materials[glass], &s.materials[pom]));
    // Same material: its own values.
    let gg = s.pair(glass, glass);
    assert_eq!((gg.restitution, gg.friction, gg.rolling_friction), (0.9, 0.4, 0.01));
    let mixing: Vec<&String> = s.warnings.iter().filter(|w| w.contains("mixing rule")).collect();
    assert_eq!(mixing.len(), 1);
    assert!(mixing[0].contains("glass-pom") && mixing[0].contains("steel-pom") && !mixing[0].contains("glass-steel"));
}

#[test]
fn list_walls_and_settings() {
    let s = good("list");
    let names: Vec<&str> = s.walls.iter().map(|w| w.name.as_str()).collect();
    assert_eq!(names, ["x-", "x+", "y-", "y+", "z-", "slope"]);
    let n = s.walls[5].normal;
    assert!((n - Vec3::new(0.0, 1.0, 10.0) / 101f64.sqrt()).norm() < 1e-15);
    assert_eq!(s.walls[5].point, Vec3::new(0.0, 0.0, 0.002));
    assert_eq!(s.dem.damping, DampingModel::Liggghts);
    assert_eq!(s.dem.skin, 0.0003);
    assert_eq!(s.dem.max_overlap_fraction, 0.05);
    assert!(s.dem.rolling_resistance);
    assert!(!s.output.vtk);
    assert_eq!(s.time.checkpoint_interval, Some(0.5));
    assert_eq!(s.gravity, Vec3::new(0.0, 0.0, -9.81));
}

#[test]
fn csv_values_are_read_exactly() {
    let s = good("csv");
    assert_eq!(s.name, "csv", "default name: the case folder's");
    assert!(s.walls.is_empty());
    let p = &s.particles;
    assert_eq!(p.len(), 4);
    assert_eq!(p.position[0], Vec3::new(0.002, 0.002, 0.002));
    assert_eq!(p.velocity[0], Vec3::new(0.1, 0.0, -0.2));
    assert_eq!(p.spin[0], Vec3::new(0.0, 5.0, 0.0));
    assert_eq!(p.diameter[1], 0.0012);
    assert_eq!(p.material.to_vec(), vec![0, 1, 0, 1]);
    assert_eq!(p.position[2], Vec3::new(0.002, 0.004, 0.002));
    assert_eq!(p.velocity[2], Vec3::new(-0.3, 0.0, 0.25));
    assert_eq!(p.diameter[2], 0.0009);
    assert_eq!(p.spin[3], Vec3::new(0.0, -150.0, 0.0));
}

#[test]
fn folder_and_file_paths_load_the_same_case() {
    let a = load(Path::new("tests/cases/good/csv")).unwrap();
    let b = load(Path::new("tests/cases/good/csv/case.toml")).unwrap();
    assert_eq!(a.particles, b.particles);
    assert_eq!(b.case_file, Path::new("tests/cases/good/csv/case.toml"));
    // load_str resolves the CSV against the folder of the case file it is given.
    let c = load_str(&text("csv"), Path::new("tests/cases/good/csv/case.toml")).unwrap();
    assert_eq!(a.particles, c.particles);
    let e = load_str(&text("csv"), Path::new("elsewhere/case.toml")).unwrap_err();
    assert!(e.to_string().contains("elsewhere/particles.csv"), "{e}");
}

#[test]
fn check_report_text_and_json() {
    let s = good("fill");
    let r = report::report(&s);
    assert_eq!(r.particles, 500);
    assert_eq!(r.per_material.len(), 2);
    assert_eq!(r.per_material[0].count + r.per_material[1].count, 500);
    let mass: f64 = (0..500)
        .map(|i| {
            s.materials[s.particles.material[i] as usize].density
                * std::f64::consts::PI
                * s.particles.diameter[i].powi(3)
                / 6.0
        })
        .sum();
    assert!(rel(r.total_mass, mass) < 1e-12);
    assert_eq!(r.domain_size, [0.01, 0.01, 0.03]);
    assert!(rel(r.domain_volume, 3e-6) < 1e-12);
    assert_eq!(r.memory.total_bytes, 500.0 * 1200.0);
    // v_c = √(2 g H), H = 0.03 m along g.
    let c = r.contact.as_ref().unwrap();
    assert!(rel(c.impact_speed, (2.0f64 * 9.81 * 0.03).sqrt()) < 1e-12);
    // The shortest contact is between particles (a wall of the same material gives the longer
    // one), head-on at twice the largest particle speed.
    assert!(c.pair.contains(" on ") && !c.pair.contains("wall"), "{}", c.pair);
    assert!(rel(c.approach_speed, 2.0 * c.impact_speed) < 1e-12);
    assert!(rel(c.steps_per_contact, c.duration / r.dt) < 1e-12);
    let txt = r.to_string();
    for w in [
        "fill",
        "500",
        "glass 300",
        "light 200",
        "auto: 0.20 × T_R",
        "Rayleigh",
        "t_c",
        "memory",
        "mixing rule",
    ] {
        assert!(txt.contains(w), "{w} missing from\n{txt}");
    }
    let json = serde_json::to_value(&r).unwrap();
    for k in [
        "case",
        "particles",
        "per_material",
        "total_mass",
        "solid_fraction",
        "rayleigh",
        "dt",
        "dt_rule",
        "contact",
        "steps",
        "memory",
        "warnings",
    ] {
        assert!(json.get(k).is_some(), "{k}");
    }
}

/// In a liquid the fall bound is √(2|g||1 − ρf/ρp|H) per material (the energy a particle can
/// gain against buoyancy), and two particles meet at the sum of their bounds: the shipped
/// segregation case (heavy 2500, light 1500 kg/m³ in water, H its box height).
#[test]
fn in_a_liquid_the_impact_speed_is_the_buoyant_fall() {
    let s = load(Path::new("openfoam-case/segregation")).unwrap();
    assert_eq!(s.fluid.density, 1000.0);
    let g = s.gravity.norm();
    let h = (s.domain_max - s.domain_min).z;
    let c = report::report(&s).contact.unwrap();
    let bound = |rho: f64| (2.0 * g * (1.0 - 1000.0 / rho) * h).sqrt();
    let (light, heavy) = (bound(1500.0), bound(2500.0));
    assert!(c.pair.contains(" on "), "{}", c.pair);
    let expected = if c.pair.contains("heavy") && c.pair.contains("light") {
        light + heavy
    } else if c.pair.contains("heavy") {
        2.0 * heavy
    } else {
        2.0 * light
    };
    assert!(
        rel(c.approach_speed, expected) < 1e-12,
        "{} vs {expected}",
        c.approach_speed
    );
    assert!(c.impact_speed_from.contains("buoyancy"), "{}", c.impact_speed_from);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

/// A two-particle case for the warning rules; `time` is spliced into `[time]` (with
/// `end = 0.1` unless it sets `end`), `z2` places the second sphere.
fn two(z2: f64, time: &str) -> Result<Scene, cfddem::scene::CaseError> {
    let end = if time.contains("end =") { "" } else { "end = 0.1" };
    let t = format!(
        r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.01, 0.01, 0.01]
wall_material = "glass"
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.5
[[particles.list]]
material = "glass"
diameter = 0.001
position = [0.005, 0.005, 0.005]
[[particles.list]]
material = "glass"
diameter = 0.001
position = [0.005, 0.005, {z2}]
[time]
{end}
output_interval = 0.01
{time}
"#
    );
    load_str(&t, Path::new("mem/case.toml"))
}

#[test]
fn slight_overlap_is_a_warning() {
    let s = two(0.005 + 0.000995, "").unwrap();
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("overlap slightly") && w.contains("0.500 %")),
        "{:?}",
        s.warnings
    );
    assert!(two(0.005 + 0.000985, "").is_err());
    let clean = two(0.005 + 0.001, "").unwrap();
    assert!(!clean.warnings.iter().any(|w| w.contains("overlap")));
}

#[test]
fn dt_rules() {
    // T_R = 6.119e-5 s: 0.4 T_R warns, 0.2 T_R does not, 0.6 T_R is refused.
    let s = two(0.007, "dt = 2.45e-5").unwrap();
    assert!(s.warnings.iter().any(|w| w.contains("0.40 T_R")), "{:?}", s.warnings);
    let s = two(0.007, "dt = 1.2e-5").unwrap();
    assert!(!s.warnings.iter().any(|w| w.contains("T_R")), "{:?}", s.warnings);
    let e = two(0.007, "dt = 3.7e-5").unwrap_err();
    assert!(e.to_string().contains("stability limit"));
    // output_interval < Δt: a warning; end < Δt: an error.
    let s = two(0.007, "dt = 1e-5\ncheckpoint_interval = 1e-6").unwrap();
    assert!(s.warnings.iter().any(|w| w.contains("checkpoint_interval")));
    let e = two(0.007, "dt = 1e-5\nend = 1e-6").unwrap_err();
    assert!(e.to_string().contains("time.end"), "{e}");
    let e = two(0.007, "dt_fraction = 0.6").unwrap_err();
    assert!(e.to_string().contains("time.dt_fraction"), "{e}");
    let s = two(0.007, "dt_fraction = 0.35").unwrap();
    assert!(s.warnings.iter().any(|w| w.contains("0.35 T_R")), "{:?}", s.warnings);
}

#[test]
fn the_example_in_the_docs_loads() {
    let doc = std::fs::read_to_string("docs/case-file.md").unwrap();
    let start = doc.rfind("```toml\n").unwrap() + "```toml\n".len();
    let end = start + doc[start..].find("```").unwrap();
    let s = load_str(&doc[start..end], Path::new("dem-bed/case.toml")).unwrap();
    assert_eq!(s.particles.len(), 10_000);
    let r = report::report(&s);
    assert_eq!(r.dt_rule, "fixed 1e-5 s = 0.16 T_R");
    assert_eq!(r.steps, 25_000);
    assert_eq!(r.output_frames, 26);
}
