//! 10,000 spheres poured into a box come to rest with overlaps below 1 % of d, run through the
//! command line as a user would.

use std::process::Command;

#[test]
fn poured_bed_comes_to_rest_with_small_overlaps() {
    let out = std::env::temp_dir().join(format!("cfddem-pour-{}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .args([
            "run",
            concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/pour"),
            "--threads",
            "2",
            "--no-vtk",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["particles"], 10_000);
    // At rest: rms speed below 1 mm/s, i.e. kinetic energy per particle below ½ m (1e-3 m/s)².
    let m = 2500.0 * std::f64::consts::PI / 6.0 * 1.0e-9;
    let ke = summary["final_kinetic_energy"].as_f64().unwrap();
    assert!(ke / 10_000.0 < 0.5 * m * 1.0e-6, "not at rest: kinetic energy {ke:e} J");
    let overlap = summary["final_max_overlap_over_d"].as_f64().unwrap();
    assert!(overlap < 0.01, "largest overlap at rest {overlap} d");
    // The impacts of the pour press deeper than the bed at rest, and stay below the fault limit.
    let peak = summary["max_overlap_over_d"].as_f64().unwrap();
    assert!(peak >= overlap && peak < 0.1, "largest overlap of the run {peak} d");
    // Every particle is in the bed: the series shows contacts with the floor and each other.
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let last: Vec<&str> = series.lines().last().unwrap().split(',').collect();
    let contacts: usize = last[8].parse().unwrap();
    assert!(
        contacts > 20_000,
        "a dense bed has > 2 contacts per particle: {contacts}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
