//! Open and periodic particle faces through the real `cfddem run` (issue 26 §4):
//! - spheres falling through a particle-open floor are deleted when free fall says their
//!   centre has passed it, counted per material with their mass in series.csv and summary.json,
//!   and a run stopped and restarted in between counts the same to the bit;
//! - two spheres meeting head-on across a periodic face collide there (the restitution of the
//!   contact law, momentum kept), and the VTK frames show every sphere inside the box.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const G: f64 = 9.81;
const D: f64 = 1.0e-3;

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cfddem-open-run-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn cfddem(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cfddem")).args(args).output().unwrap()
}

fn assert_ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
}

const MATERIAL: &str = r#"
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
"#;

/// Initial heights of the falling spheres: 2 to 46 mm, 2 mm apart, each on its own column.
fn heights() -> Vec<(f64, f64, f64)> {
    (0..23)
        .map(|k| {
            let (i, j) = (k % 5, k / 5);
            (
                2.0e-3 + 3.0e-3 * i as f64,
                2.0e-3 + 3.0e-3 * j as f64,
                2.0e-3 * (k + 1) as f64,
            )
        })
        .collect()
}

fn falling_case(dir: &Path) -> PathBuf {
    let mut text = String::from(
        r#"name = "open-floor"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.016, 0.016, 0.05]
gravity = [0.0, 0.0, -9.81]
wall_material = "glass"

[faces.z_min]
particles = "open"

[time]
end = 0.11
dt = "auto"
output_interval = 0.004
checkpoint_interval = 0.02
"#,
    );
    text += MATERIAL;
    for (x, y, z) in heights() {
        text += &format!("[[particles.list]]\nmaterial = \"glass\"\ndiameter = {D}\nposition = [{x}, {y}, {z}]\n");
    }
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// series.csv as rows of named columns.
fn series(out: &Path) -> Vec<std::collections::HashMap<String, f64>> {
    let text = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    lines
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(|v| v.parse::<f64>().unwrap()))
                .collect()
        })
        .collect()
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn run(case: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", case.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    cfddem(&args)
}

/// The summary's simulated figures (wall-clock figures and file locations differ by run).
fn simulated(v: serde_json::Value) -> serde_json::Value {
    crate::common::simulated_figures(v)
}

/// Runs `case` into `b` stopped at `stop` and restarted, and asserts that it ends as the
/// uninterrupted run in `a` did: series.csv, the summary's simulated figures and the DEM state
/// to the bit.
fn assert_restart_matches(case: &Path, a: &Path, b: &Path, stop: &str) {
    assert_ok(&run(case, b, &["--stop-at", stop]), "the stopped run");
    let o = cfddem(&[
        "run",
        case.to_str().unwrap(),
        "--quiet",
        "--restart",
        b.to_str().unwrap(),
    ]);
    assert_ok(&o, "the restarted run");
    assert!(
        std::fs::read(a.join("series.csv")).unwrap() == std::fs::read(b.join("series.csv")).unwrap(),
        "series.csv differs after the restart"
    );
    assert_eq!(simulated(summary(a)), simulated(summary(b)));
    assert!(
        final_state(a) == final_state(b),
        "the final DEM states differ after the restart"
    );
}

#[test]
fn spheres_leave_an_open_floor_when_free_fall_says_and_a_restart_counts_the_same() {
    let dir = out_dir("fall");
    let case = falling_case(&dir);
    let (a, b) = (dir.join("a"), dir.join("b"));
    assert_ok(&run(&case, &a, &[]), "the run");
    let mass = 2500.0 * std::f64::consts::PI * D * D * D / 6.0;
    let n = heights().len() as f64;
    let rows = series(&a);
    assert!(rows.len() > 20, "{} rows", rows.len());
    let mut seen_partial = false;
    for r in &rows {
        // Velocity Verlet integrates constant gravity exactly: a centre is below the floor when
        // z0 − g t²/2 < 0. Deletion happens before every output, so the count is exact.
        let t = r["time"];
        let gone = heights().iter().filter(|h| h.2 - 0.5 * G * t * t < 0.0).count() as f64;
        assert_eq!(r["deleted_glass"], gone, "deleted at t = {t}");
        assert_eq!(r["particles_glass"] + r["deleted_glass"], n, "at t = {t}");
        assert!(
            // series.csv holds 10 significant digits.
            (r["deleted_mass_glass"] - gone * mass).abs() <= 1e-9 * mass * n,
            "deleted mass at t = {t}: {} vs {}",
            r["deleted_mass_glass"],
            gone * mass
        );
        assert_eq!(r["inserted_glass"], 0.0);
        seen_partial |= gone > 0.0 && gone < n;
    }
    assert!(seen_partial, "no row between the first and the last deletion");
    let s = summary(&a);
    assert_eq!(s["particles_deleted"], serde_json::json!(23));
    assert_eq!(s["particles_inserted"], serde_json::json!(0));
    assert_eq!(s["particles"], serde_json::json!(0));
    let m = s["particles_deleted_mass"].as_f64().unwrap();
    assert!((m - n * mass).abs() < 1e-12 * n * mass, "{m}");

    // Stopped when half have left, restarted: the same series and summary to the bit.
    assert_restart_matches(&case, &a, &b, "0.07");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two spheres on the x axis of a box periodic in x, 1.5 mm either side of the x faces, moving
/// towards those faces at `speed`; no gravity.
fn periodic_case(dir: &Path, speed: f64) -> PathBuf {
    let mut text = format!(
        r#"name = "periodic-pair"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.012, 0.006, 0.006]
gravity = [0.0, 0.0, 0.0]
wall_material = "glass"
box_walls = ["y-", "y+", "z-", "z+"]

[faces.x_min]
particles = "periodic"
[faces.x_max]
particles = "periodic"

[time]
end = 0.03
dt = "auto"
output_interval = 0.001

[[particles.list]]
material = "glass"
diameter = {D}
position = [0.0015, 0.003, 0.003]
velocity = [-{speed}, 0.0, 0.0]
[[particles.list]]
material = "glass"
diameter = {D}
position = [0.0105, 0.003, 0.003]
velocity = [{speed}, 0.0, 0.0]
"#
    );
    text += MATERIAL;
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The final positions (the last checkpoint's), wrapped into the box.
fn final_positions(out: &Path) -> Vec<[f64; 3]> {
    let (file, _) = cfddem::checkpoint::store::resolve(out).unwrap();
    let ck = cfddem::checkpoint::Checkpoint::read(&file).unwrap();
    let p = &ck.dem.particles;
    (0..p.len())
        .map(|i| {
            let x = cfddem::dem::periodic::wrap(&p.position[i], &ck.dem.bounds_lo, &ck.dem.bounds_hi, ck.dem.periodic);
            [x.x, x.y, x.z]
        })
        .collect()
}

#[test]
fn spheres_collide_across_a_periodic_face_with_the_laws_restitution() {
    let dir = out_dir("periodic");
    let speed = 0.1;
    let case = periodic_case(&dir, speed);
    let out = dir.join("run");
    assert_ok(&run(&case, &out, &[]), "the periodic run");
    let rows = series(&out);
    // Head-on across the x faces: the gap of 2 mm closes at 2v, the spheres touch after 10 ms at
    // the face; afterwards each moves back at e·v (equal masses, the contact law's restitution).
    let last = rows.last().unwrap();
    let ke0 = rows[0]["kinetic_translational"];
    let ke1 = last["kinetic_translational"];
    let e = (ke1 / ke0).sqrt();
    assert!((e - 0.9).abs() < 0.01, "restitution across the periodic face {e}");
    for r in &rows {
        assert!(
            r["momentum_x"].abs() < 1e-9 * 1.3e-6 * speed,
            "momentum {} at t = {}",
            r["momentum_x"],
            r["time"]
        );
    }
    // After the collision sphere 0 moves +x at e·v from its contact point at x = 0 + D/2.
    let x = final_positions(&out);
    let t_contact = (3.0e-3 - D) / (2.0 * speed);
    let x0 = 0.5 * D + e * speed * (0.03 - t_contact);
    // The contact's own duration (about 0.2 ms) shifts the free-flight estimate by a few µm.
    assert!(
        (x[0][0] - x0).abs() < 0.05 * D,
        "sphere 0 at x = {} (free flight says {x0})",
        x[0][0]
    );
    assert!((x[1][0] - (0.012 - x0)).abs() < 0.05 * D, "sphere 1 at x = {}", x[1][0]);
    // Every VTK frame holds both spheres inside the box, though between list builds a centre
    // may lie past a periodic face.
    let frames: Vec<PathBuf> = std::fs::read_dir(out.join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().contains("particles"))
        .collect();
    assert!(frames.len() >= 30, "{} frames", frames.len());
    for f in frames {
        let vtk = vtkio::Vtk::import(&f).unwrap_or_else(|e| panic!("{}: {e:?}", f.display()));
        let vtkio::model::DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("{}: not an unstructured grid", f.display())
        };
        let vtkio::model::Piece::Inline(piece) = &pieces[0] else {
            panic!("{}: not inline", f.display())
        };
        let points: Vec<f64> = piece.points.clone().cast_into().unwrap();
        assert_eq!(points.len(), 6);
        for x in points.chunks(3) {
            assert!((0.0..0.012).contains(&x[0]), "{}: x = {}", f.display(), x[0]);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn insert_case(dir: &Path, name: &str, insert: &str, gravity: f64, end: f64) -> PathBuf {
    let mut text = format!(
        r#"name = "{name}"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.01, 0.01, 0.03]
gravity = [0.0, 0.0, {gravity}]
wall_material = "glass"

[time]
end = {end}
dt = "auto"
output_interval = 0.005
checkpoint_interval = 0.02

[[particles.insert]]
material = "glass"
diameter = {D}
{insert}
"#
    );
    text += MATERIAL;
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn an_insertion_adds_what_its_rate_makes_due_and_a_restart_places_the_same_particles() {
    let dir = out_dir("insert");
    let case = insert_case(
        &dir,
        "rain",
        "region_min = [0.0, 0.0, 0.02]\nregion_max = [0.01, 0.01, 0.028]\nrate = 4000.0\nend = 0.05\nvelocity = [0.0, 0.0, -0.2]",
        -9.81,
        0.1,
    );
    let (a, b) = (dir.join("a"), dir.join("b"));
    let o = run(&case, &a, &[]);
    assert_ok(&o, "the run");
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("particles.insert[0] placed"),
        "a shortfall where the region has room"
    );
    for r in series(&a) {
        // Insertion happens before every output: the count is the rate's, to the particle.
        let t = r["time"];
        let due = ((4000.0 * t.min(0.05) * (1.0 + 1e-12)).floor()).min(200.0);
        assert_eq!(r["inserted_glass"], due, "inserted by t = {t}");
        assert_eq!(r["particles_glass"], due, "in the box at t = {t}");
    }
    let s = summary(&a);
    assert_eq!(s["particles_inserted"], serde_json::json!(200));
    assert_eq!(s["particles"], serde_json::json!(200));
    assert!(s.get("insert_shortfall").is_none(), "{s}");
    // The rain lands on the floor at about 0.8 m/s, where a Hertz impact of these soft spheres
    // overlaps by about 4 % of d; a placement on top of another particle would start at up to
    // a whole diameter.
    let overlap = s["max_overlap_over_d"].as_f64().unwrap();
    assert!(overlap < 0.1, "largest overlap {overlap} d");

    assert_restart_matches(&case, &a, &b, "0.032");
    let _ = std::fs::remove_dir_all(&dir);
}

fn final_state(out: &Path) -> Vec<u8> {
    let (file, _) = cfddem::checkpoint::store::resolve(out).unwrap();
    postcard::to_allocvec(&cfddem::checkpoint::Checkpoint::read(&file).unwrap().dem).unwrap()
}

#[test]
fn an_insertion_without_room_says_how_many_it_could_not_place() {
    let dir = out_dir("full");
    // 100 spheres of 1 mm at once into a 3 mm cube at rest: random addition fits about 15.
    let case = insert_case(
        &dir,
        "crowd",
        "region_min = [0.0, 0.0, 0.0]\nregion_max = [0.003, 0.003, 0.003]\ncount = 100\nrate = 1.0e7",
        0.0,
        0.01,
    );
    let out = dir.join("run");
    let o = run(&case, &out, &[]);
    assert_ok(&o, "the run");
    let err = String::from_utf8_lossy(&o.stderr);
    let s = summary(&out);
    let short = &s["insert_shortfall"][0];
    let placed = short["placed"].as_u64().unwrap();
    assert_eq!(short["due"], serde_json::json!(100), "{s}");
    assert!((5..40).contains(&placed), "placed {placed}");
    assert_eq!(s["particles_inserted"], serde_json::json!(placed));
    assert!(
        err.contains(&format!("particles.insert[0] placed {placed} of the 100")),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
