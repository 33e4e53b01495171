//! The main job, openfoam-case/segregation-small on the wc back-end, run to the end (3 s): the
//! mixture must segregate by density (the heavy species ends below: S > 0.15, against 0 for a
//! uniform mixture; the run gives 0.29), at weakly-compressible conditions (Mach < 0.1, density
//! variation < 2 %), with its CSV and PNG written.

use crate::shipped;
use shipped::run_case;

#[test]
fn segregation_small_separates_the_heavy_species_below() {
    let (s, out) = run_case("segregation-small", &[]);
    let csv = std::fs::read_to_string(out.join("segregation_index.csv")).unwrap();
    assert!(out.join("segregation_index.png").exists());
    let first: f64 = csv.lines().nth(1).unwrap().split(',').nth(1).unwrap().parse().unwrap();
    let last = s["segregation_index_final"].as_f64().unwrap();
    assert!(
        first.abs() < 0.1,
        "the initial mixture is not uniform: S(0) = {first:.3}"
    );
    assert!(last > 0.15, "no density segregation: S = {last:.3}");
    assert!(s["max_mach"].as_f64().unwrap() < 0.1);
    assert!(s["max_density_variation"].as_f64().unwrap() < 0.02);
    assert_eq!(s["particles"], 1000);
    assert!((s["simulated_seconds"].as_f64().unwrap() - 3.0).abs() < 1e-6);
    let _ = std::fs::remove_dir_all(&out);
}
