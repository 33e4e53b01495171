//! A single small sphere settling in a box wide enough to be unbounded (30 d wide, cells of 3 d)
//! on the built-in wc solver reaches the chosen drag law's own terminal velocity (C_D(Re) solved
//! exactly, ε = 1) within 2 % (issue 3 §4): this tests the coupling, whatever the law.

use std::process::Command;

fn settle(drag: &str) -> (f64, f64) {
    let dir = std::env::temp_dir().join(format!("cfddem-settle-{drag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let case = format!(
        r#"name = "settle-{drag}"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.03, 0.03, 0.06]
wall_material = "glass"
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 1.0e7
poisson_ratio = 0.3
restitution = 0.5
friction = 0.3
[[particles.list]]
material = "glass"
diameter = 0.001
position = [0.015, 0.015, 0.05]
[time]
end = 0.2
dt = "auto"
output_interval = 0.005
[fluid]
backend = "wc"
cells = [10, 10, 20]
density = 1000.0
viscosity = 1.0e-3
sound_speed = 3.0
[fluid.coupling]
drag = "{drag}"
"#
    );
    std::fs::write(dir.join("case.toml"), case).unwrap();
    let out = dir.join("out");
    let status = Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .args([
            "run",
            dir.to_str().unwrap(),
            "--no-vtk",
            "--quiet",
            "--threads",
            "2",
            "--out",
            out.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(status.success());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let law = cfddem::coupling::drag_law_by_name(drag).unwrap();
    let expected = cfddem::coupling::terminal_velocity(&*law, 1.0e-3, 2500.0, 1000.0, 1.0e-3, 9.81);
    let got = s["terminal_velocity"].as_f64().unwrap();
    let mach = s["max_mach"].as_f64().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(mach < 0.1, "Mach {mach}");
    (got, expected)
}

#[test]
fn di_felice_settling_matches_its_terminal_velocity() {
    let (got, expected) = settle("di_felice");
    assert!(
        (got / expected - 1.0).abs() < 0.02,
        "settled at {got} m/s, Di Felice terminal velocity {expected} m/s"
    );
}

#[test]
fn schiller_naumann_settling_matches_its_terminal_velocity() {
    let (got, expected) = settle("schiller_naumann");
    assert!(
        (got / expected - 1.0).abs() < 0.02,
        "settled at {got} m/s, Schiller-Naumann terminal velocity {expected} m/s"
    );
}
