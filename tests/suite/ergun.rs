//! The packed and fluidised bed of `openfoam-case/ergun-small` on the wc back-end (docs/beds.md):
//! 800 spheres of 1 mm settle on the distributor of a 10 × 10 × 30 mm water column, are
//! fluidised at 30 and 20 mm/s and defluidised to three fixed-bed steps at 5, 3.5 and 2 mm/s.
//! The figures come from the run's steps.csv through `output::bed::evaluate`, the same function
//! whose numbers VALIDATION.md gives for the full `ergun` case.
//!
//! Bounds and why they are looser than the full case's (10 % Ergun, 2 % plateau, 15 % U_mf):
//! the column is ten diameters wide, so the looser packing next to its four walls (void
//! fraction ~0.5 within half a diameter of a wall, a fifth of the cross-section here) carries
//! more of the liquid past the bed, and the bed is under eight diameters high, so its rough top
//! (counted in bed_height by the 99 % rule) makes its ε 0.45 rather than the core's ~0.4; both
//! lower the pressure drop below Ergun's at the bed's own ε and L (measured −28 … −30 %, of it
//! −11 % from the Rong law itself at ε = 0.45). The fluidised steps are short (0.3–0.45 s):
//! the 30 mm/s bed is still settling into its expansion (measured −4 %, 20 mm/s +0.5 %).

use crate::shipped::{case_edited, finished, run_case, spawn_case_at};
use cfddem::output::bed::{evaluate, read_steps_csv, BedProperties, StepFigures};

#[test]
fn a_small_bed_follows_ergun_fixed_and_carries_its_weight_fluidised() {
    let (summary, out) = run_case("ergun-small", &["--threads", "2"]);
    let steps = read_steps_csv(&out.join("steps.csv")).unwrap();
    print_steps(&steps);
    assert_eq!(steps.len(), 6);
    assert!(steps.iter().all(|s| s.samples >= 10 && s.particles == 800.0));
    assert_mass_flux(&steps);
    let e = evaluate(&steps, &BedProperties::GLASS_IN_WATER).expect("fixed and fluidised steps");
    println!("{e:#?}");
    assert_eq!((e.fixed_bed.len(), e.plateau.len()), (3, 2));
    // Fixed bed: ΔP ∝ U (Darcy at Re ≤ 5; Ergun's inertial term is 2–7 % of it here) and below
    // Ergun by the wall channelling stated above.
    for f in &e.fixed_bed {
        assert!(
            (-0.35..=0.0).contains(&f.deviation),
            "fixed bed at U = {}: ΔP {:.3} Pa vs Ergun {:.3} Pa ({:+.1} %)",
            f.inlet_velocity,
            f.pressure_drop,
            f.ergun,
            100.0 * f.deviation
        );
    }
    let per_u: Vec<f64> = e.fixed_bed.iter().map(|f| f.pressure_drop / f.inlet_velocity).collect();
    let spread = per_u.iter().fold(0.0f64, |m, v| m.max((v / per_u[0] - 1.0).abs()));
    assert!(spread < 0.1, "ΔP/U of the fixed bed varies by {spread:.3}");
    // Fluidised: the buoyant weight per area.
    for q in &e.plateau {
        assert!(
            q.deviation.abs() < 0.06,
            "plateau at U = {}: {:+.2} %",
            q.inlet_velocity,
            100.0 * q.deviation
        );
    }
    assert!(
        e.plateau_deviation.abs() < 0.03,
        "plateau {:+.2} %",
        100.0 * e.plateau_deviation
    );
    // U_mf: less drag than Ergun's fluidises later, by about as much.
    assert!(
        e.umf_measured > e.umf_ergun && e.umf_deviation < 0.45,
        "U_mf {:.4} m/s vs Ergun {:.4} m/s",
        e.umf_measured,
        e.umf_ergun
    );
    // The summary holds the last step.
    let last: &StepFigures = steps.last().unwrap();
    let u_last = summary["inlet_velocity"].as_f64().unwrap();
    assert!(
        (u_last / last.inlet_velocity - 1.0).abs() < 1e-8,
        "{u_last} vs {}",
        last.inlet_velocity
    );
    for key in ["pressure_drop", "bed_height", "bed_void_fraction"] {
        assert!(summary[key].as_f64().is_some(), "summary.json lacks {key}");
    }
    for f in [
        "profiles.csv",
        "bed_series.csv",
        "bed_evaluation.json",
        "pressure_drop.png",
        "bed_height.png",
        "pressure_drop_velocity.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_bed_recorder_survives_a_restart() {
    // Settling and the first fluidised step, stopped in the first and restarted: the same
    // steps.csv and profiles.csv as the run that was not stopped.
    let case = case_edited("ergun-small", |doc| {
        doc["time"]["end"] = toml_edit::value(0.4);
    });
    let (child, whole) = spawn_case_at(&case, false, &["--threads", "2"]);
    finished(child, "the whole run", &whole);
    let (child, parts) = spawn_case_at(&case, false, &["--threads", "2", "--stop-at", "0.2"]);
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let restart = std::process::Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .arg("run")
        .arg(&case)
        .args(["--no-vtk", "--quiet", "--threads", "2", "--restart"])
        .arg(&parts)
        .output()
        .unwrap();
    assert!(restart.status.success(), "{}", String::from_utf8_lossy(&restart.stderr));
    for f in ["steps.csv", "profiles.csv", "bed_series.csv"] {
        let (a, b) = (
            std::fs::read_to_string(whole.join(f)).unwrap(),
            std::fs::read_to_string(parts.join(f)).unwrap(),
        );
        assert_eq!(a, b, "{f} differs after the restart");
    }
    for d in [&whole, &parts, &case] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Each step's figures, for the test's log.
pub fn print_steps(steps: &[StepFigures]) {
    for s in steps {
        println!(
            "U = {:.4} m/s: ΔP = {:.3} Pa, bed {:.3} mm, ε = {:.4}, εu = {:.5} m/s, W = {:.3} Pa ({} samples)",
            s.inlet_velocity,
            s.pressure_drop,
            1e3 * s.bed_height,
            s.bed_void_fraction,
            s.superficial_velocity,
            s.buoyant_weight,
            s.samples
        );
    }
}

/// The liquid's mass flux: the column's mean ε u is the inlet's U within 1 % in every flowing step.
pub fn assert_mass_flux(steps: &[StepFigures]) {
    for s in steps.iter().filter(|s| s.inlet_velocity > 0.0) {
        let e = s.superficial_velocity / s.inlet_velocity - 1.0;
        assert!(
            e.abs() < 0.01,
            "mass flux at U = {}: ε u off by {e:.4}",
            s.inlet_velocity
        );
    }
}

/// profiles.csv: per step index, the cross-section mean excess pressure of each cell layer, from
/// the inlet up.
fn read_profiles(path: &std::path::Path) -> Vec<(f64, Vec<f64>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut steps: Vec<(f64, Vec<f64>)> = Vec::new();
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let k = v[0] as usize;
        if steps.len() <= k {
            steps.resize(k + 1, (v[1], Vec::new()));
        }
        steps[k].1.push(v[3]);
    }
    steps
}

/// The bed on OpenFOAM: through a bed with upward flow the excess pressure can only fall with
/// height, in every flowing step; cell-centred body forces beside a face pressure gradient made
/// it oscillate from layer to layer where the bed's ε and drag jump (26.1 then 30.9 Pa at 3 and
/// 5 mm in the 30 mm/s step). Bound: a rise of at most 1 Pa between neighbouring layers, 1.6 %
/// of the bed's 61.6 Pa buoyant weight, for the samples' noise above the bed, where the excess
/// pressure is level.
#[test]
fn openfoam_a_bed_s_pressure_falls_through_it_layer_by_layer() {
    let (_, out) = run_case("ergun-small", &["--fluid", "openfoam", "--threads", "2"]);
    let steps = read_steps_csv(&out.join("steps.csv")).unwrap();
    print_steps(&steps);
    assert_mass_flux(&steps);
    let profiles = read_profiles(&out.join("profiles.csv"));
    assert_eq!(profiles.len(), steps.len());
    for (u, p) in profiles.iter().filter(|(u, _)| *u > 0.0) {
        println!("U = {u:.4} m/s: layers {p:.2?} Pa");
        for (k, w) in p.windows(2).enumerate() {
            assert!(
                w[1] <= w[0] + 1.0,
                "U = {u} m/s: the excess pressure rises from layer {k} to {} ({:.2} → {:.2} Pa)",
                k + 1,
                w[0],
                w[1]
            );
        }
    }
    std::fs::remove_dir_all(&out).unwrap();
}
