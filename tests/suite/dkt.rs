//! Drafting, kissing and tumbling of two spheres (docs/physics.md §4.2) on the built-in wc back-end:
//! a real `cfddem run` of openfoam-case/dkt (issue 3 §4). In an unresolved model the result is
//! qualitative; what must hold:
//! - drafting: the trailing sphere closes the 3.4 mm gap (2.04 d) faster than the pair falls;
//! - kissing: the centres come within 1.1 d, in free liquid (the lower sphere more than 2 d above
//!   the floor), not because the leading sphere stopped on the floor;
//! - tumbling: the vertical doublet is unstable: its horizontal offset grows at least tenfold
//!   from the initial 0.01 mm before the pair reaches the floor, and the pair ends side by side
//!   (`tumbled`, docs/cases.md).

use crate::shipped;
use shipped::run_case;

fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).unwrap();
    lines.map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
}

#[test]
fn dkt_drafts_kisses_and_tumbles() {
    let (s, out) = run_case("dkt", &[]);
    let csv = std::fs::read_to_string(out.join("trajectories.csv")).unwrap();
    assert!(out.join("trajectories.png").exists() && out.join("trajectories_xz.png").exists());
    let d = 0.0016667;
    let (t, x0, z0, x1, z1) = (
        column(&csv, "time"),
        column(&csv, "x0"),
        column(&csv, "z0"),
        column(&csv, "x1"),
        column(&csv, "z1"),
    );
    // Particle 0 starts on top (35 mm), particle 1 leads (31.6 mm).
    assert!(z0[0] > z1[0]);

    let min_distance = s["min_distance_over_d"].as_f64().unwrap();
    let kiss_time = s["kiss_time"].as_f64().expect("the spheres never came within 1.1 d");
    let kiss_height = s["kiss_height_over_d"].as_f64().unwrap();
    assert!(min_distance <= 1.1, "closest approach {min_distance:.3} d > 1.1 d");
    assert!(
        kiss_height > 2.0,
        "kiss only {kiss_height:.2} d above the floor: caused by the floor, not the wake"
    );

    // Drafting: by the kiss the gap closed by more than 0.9 d while the leader fell freely.
    let k = t.iter().position(|&ti| ti >= kiss_time).unwrap();
    let gap0 = z0[0] - z1[0];
    let gap = z0[k] - z1[k];
    assert!(gap0 - gap > 0.9 * d, "gap {:.2} d → {:.2} d only", gap0 / d, gap / d);

    // Tumbling onset in free liquid: while the lower sphere is still > 2 d above its resting
    // height, the horizontal offset has grown at least tenfold from 0.01 mm.
    let floor = d / 2.0;
    let offset_in_free_liquid = (0..t.len())
        .filter(|&i| z0[i].min(z1[i]) - floor > 2.0 * d)
        .map(|i| (x0[i] - x1[i]).abs())
        .fold(0.0, f64::max);
    assert!(
        offset_in_free_liquid > 10.0 * 1e-5,
        "horizontal offset grew only to {:.4} mm before the floor",
        offset_in_free_liquid * 1e3
    );
    assert_eq!(s["tumbled"], true, "the pair did not end side by side");
    assert!(s["max_mach"].as_f64().unwrap() < 0.1);
    let _ = std::fs::remove_dir_all(&out);
}
