//! The acoustic limit on the exchange interval (coupled.rs `auto_interval`, VALIDATION.md).
//!
//! Between exchanges the wc fluid feels the particles' force of the last exchange. Held for longer
//! than the time sound takes to cross a cell, that delayed force pumps the acoustic modes: on
//! segregation-small at c0 = 12 m/s an interval of 50 DEM steps (2.5 cell-crossing times) grows
//! until the Mach limit stops the run at t ≈ 0.17 s, while the capped automatic interval (20 steps
//! there) stays at Mach < 0.01. This test runs both, so it fails if the cap goes away (the
//! automatic interval would then be the DEM's 50) or if the instability it guards against is no
//! longer there to guard against (then the cap is costing exchanges for nothing).

use crate::shipped;

use serde_json::Value;
use shipped::{case_edited, spawn_case_at};

/// segregation-small at c0 = 12 m/s to 0.25 s, with the exchange interval `interval` (None: auto).
fn run(interval: Option<i64>) -> Value {
    let case = case_edited("segregation-small", |doc| {
        doc["time"]["end"] = toml_edit::value(0.25);
        doc["fluid"]["sound_speed"] = toml_edit::value(12.0);
        if let Some(k) = interval {
            doc["fluid"]["coupling"]["interval"] = toml_edit::value(k);
        }
    });
    let (child, out) = spawn_case_at(&case, false, &["--threads", "2"]);
    let o = child.wait_with_output().unwrap();
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .unwrap_or_else(|e| panic!("no summary.json ({e}); stderr: {}", String::from_utf8_lossy(&o.stderr)));
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(case.parent().unwrap());
    serde_json::from_str(&summary).unwrap()
}

#[test]
fn the_capped_interval_is_stable_where_a_longer_one_blows_up() {
    // Automatic interval: within one acoustic cell-crossing time Δx/(c + |u|).
    let auto = run(None);
    let k = auto["coupling_interval"].as_u64().unwrap();
    let dem_dt = auto["dem_dt"].as_f64().unwrap();
    let c0 = auto["sound_speed"].as_f64().unwrap();
    let dx = 0.00928 / 4.0;
    println!(
        "auto: interval {k} DEM steps of {dem_dt:.3e} s; Δx/c0 = {:.3e} s; summary {auto}",
        dx / c0
    );
    assert!(auto["fault"].is_null(), "the capped run faulted: {}", auto["fault"]);
    // c/√ε > c0 inside the suspension, so the cap is below Δx/c0.
    assert!(
        k as f64 * dem_dt <= dx / c0,
        "interval {k} × {dem_dt:.3e} s exceeds Δx/c0 = {:.3e} s",
        dx / c0
    );
    assert!(k < 50, "the automatic interval {k} is not below the DEM's own 50 steps");
    // Nearly incompressible throughout: Mach < 0.02 and density within 1 % (the settling speed
    // is ~0.07 m/s, Mach 0.006 at c0 = 12).
    let mach = auto["max_mach"].as_f64().unwrap();
    let drho = auto["max_density_variation"].as_f64().unwrap();
    assert!(mach < 0.02, "max Mach {mach:.4} ≥ 0.02 with the capped interval");
    assert!(
        drho < 0.01,
        "density variation {:.2} % ≥ 1 % with the capped interval",
        100.0 * drho
    );

    // 50 DEM steps, 2.5 crossing times: the acoustic modes grow until the Mach limit (0.3)
    // stops the run, or at the least the liquid is far from incompressible.
    let long = run(Some(50));
    println!("interval 50: {long}");
    let fault = long["fault"].as_str().unwrap_or("");
    let long_drho = long["max_density_variation"].as_f64().unwrap();
    assert!(
        fault.contains("Mach") || long_drho > 0.05,
        "interval 50 stayed stable (density variation {:.2} %, fault {fault:?}): the instability the cap \
         guards against is gone, so the cap (and this test) should be revisited",
        100.0 * long_drho
    );
}

/// The cap uses the fluid's sound speed at the initial ε (c/√ε, faster than c0 where particles
/// are) and sits 5 % below that crossing time, so that an exchange is two whole wc sub-steps at
/// the start. Fails if the cap goes back to c0 at ε = 1 (the interval would be ~20 % longer than
/// the true crossing time on the segregation case) or loses its margin.
#[test]
fn the_automatic_interval_is_within_the_crossing_time_at_the_initial_void_fraction() {
    use cfddem::fluid::FluidSolver;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("openfoam-case/segregation/case.toml");
    let s = cfddem::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut world = cfddem::assemble::dem_world(&s, s.time_step()).unwrap();
    let at_c0 = cfddem::assemble::wc_solver(&s)
        .unwrap()
        .acoustic_crossing_time()
        .unwrap();
    let c = cfddem::assemble::coupled_fluid(
        &s,
        cfddem::scene::FluidBackend::Wc,
        &mut world,
        std::path::Path::new(""),
        1,
    )
    .unwrap()
    .unwrap();
    let span = c.interval as f64 * world.state.dt;
    let crossing = c.fluid.acoustic_crossing_time().unwrap();
    println!(
        "interval {} steps = {span:.4e} s; crossing at the initial ε {crossing:.4e} s, at ε = 1 {at_c0:.4e} s; sub-step limit {:.4e} s",
        c.interval,
        c.fluid.stable_dt()
    );
    assert!(
        crossing < 0.9 * at_c0,
        "ε did not raise the sound speed: {crossing:.4e} vs {at_c0:.4e} s"
    );
    assert!(
        span <= 0.95 * crossing && span > 0.95 * crossing - world.state.dt,
        "interval {span:.4e} s is not the last whole DEM step below 0.95 × {crossing:.4e} s"
    );
    assert!(
        span <= 2.0 * c.fluid.stable_dt(),
        "an exchange takes more than two wc sub-steps at the start"
    );
}
