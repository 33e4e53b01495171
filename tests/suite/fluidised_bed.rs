//! The fluidised bed of `openfoam-case/fluidised-bed-small` on the wc back-end (docs/beds.md):
//! 1,000 spheres of 1 mm settle on the distributor of a 10 × 10 × 50 mm water column and are
//! fluidised at 30 and 60 mm/s. The figures come from the run's steps.csv through
//! `output::bed::evaluate_expansion`, the function whose numbers VALIDATION.md gives for the
//! full `fluidised-bed` case.
//!
//! What is asserted, and why:
//! - the pressure drop of each fluidised step is the buoyant weight per area within 3 %: the
//!   momentum balance of a bed whose particles are, on average, at rest; the liquid's own wall
//!   friction in this narrow column adds about 1 % at 60 mm/s (laminar square duct,
//!   dp/dz = 28.5 μ U / D²), the step means of a fluctuating bed of 1,000 spheres about as much;
//! - the bed void fraction is the drag law's own homogeneous expansion (the ε at which the
//!   interstitial flow U/ε carries the particles' weight, `coupling::fluidised_void_fraction`)
//!   within 5 %: the coupled solver reproduces the law it is given, through a bed that is not
//!   homogeneous (walls, a rough top counted by the 99 % height rule).
//! - Richardson-Zaki with its wall term is printed, not asserted: at d/D = 0.1 its wall term
//!   (n = 3.8 against 2.7 unbounded, u_i = 0.79 u_t) describes wall retardation that cells of
//!   2.5 d do not resolve (measured −21 % at 30 mm/s, −11 % at 60 mm/s); the full case
//!   (d/D = 1/30) is where VALIDATION.md compares with it.

use crate::ergun::{assert_mass_flux, print_steps};
use crate::shipped::run_case;
use cfddem::coupling::{drag_law_by_name, fluidised_void_fraction};
use cfddem::output::bed::{evaluate_expansion, read_steps_csv, BedProperties};

#[test]
fn a_small_fluidised_bed_carries_its_weight_and_expands_as_its_drag_law_says() {
    let (summary, out) = run_case("fluidised-bed-small", &["--threads", "2"]);
    let steps = read_steps_csv(&out.join("steps.csv")).unwrap();
    assert_eq!(steps.len(), 3);
    assert!(steps.iter().all(|s| s.samples >= 10 && s.particles == 1000.0));
    print_steps(&steps);
    assert_mass_flux(&steps);
    let e = evaluate_expansion(&steps, &BedProperties::GLASS_IN_WATER, 0.01).expect("fluidised steps");
    println!("{e:#?}");
    assert_eq!(e.points.len(), 2);
    let p = BedProperties::GLASS_IN_WATER;
    let law = drag_law_by_name("di_felice").unwrap();
    for q in &e.points {
        let by_law = fluidised_void_fraction(
            law.as_ref(),
            p.diameter,
            p.particle_density,
            p.fluid_density,
            p.viscosity,
            p.gravity,
            q.inlet_velocity,
            0.36,
        );
        let dev = q.bed_void_fraction / by_law - 1.0;
        println!(
            "U = {:.3} m/s: ε = {:.4}, Di Felice's homogeneous bed {by_law:.4} ({:+.2} %), Richardson-Zaki {:.4} ({:+.2} %); ΔP {:.2} Pa vs W {:.2} Pa ({:+.2} %)",
            q.inlet_velocity,
            q.bed_void_fraction,
            100.0 * dev,
            q.richardson_zaki,
            100.0 * q.void_fraction_deviation,
            q.pressure_drop,
            q.buoyant_weight,
            100.0 * q.pressure_deviation
        );
        assert!(
            q.pressure_deviation.abs() < 0.03,
            "ΔP at U = {}: {:+.2} % of the buoyant weight",
            q.inlet_velocity,
            100.0 * q.pressure_deviation
        );
        assert!(
            dev.abs() < 0.05,
            "ε at U = {}: {:+.2} % from the law's",
            q.inlet_velocity,
            100.0 * dev
        );
    }
    // The bed expands with the velocity.
    assert!(e.points[1].bed_void_fraction > e.points[0].bed_void_fraction + 0.1);
    assert!((summary["inlet_velocity"].as_f64().unwrap() - 0.06).abs() < 1e-12);
    for f in [
        "bed_evaluation.json",
        "bed_expansion.png",
        "bed_series.csv",
        "pressure_drop.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    std::fs::remove_dir_all(&out).unwrap();
}
