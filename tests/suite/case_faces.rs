//! `[faces.<face>]` in the case file (docs/case-file.md, "Faces"): the liquid's and the
//! particles' view of each box face, and the combinations that are case errors naming the fix.

// CaseError carries its whole context (file, line, key, value, hint) by value.
#![allow(clippy::result_large_err)]

use cfddem::scene::{load_str, CaseError, FluidFace, ParticleFace, Scene};
use std::path::Path;

/// A 10 × 10 × 40 mm column of water with a few glass spheres; `faces` is appended.
fn case(faces: &str) -> Result<Scene, CaseError> {
    let text = format!(
        r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.01, 0.01, 0.04]
wall_material = "glass"

[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3

[[particles.lattice]]
material = "glass"
diameter = 0.001
origin = [0.002, 0.002, 0.002]
spacing = 0.002
count = [3, 3, 3]

[time]
end = 0.01
output_interval = 0.005

[fluid]
backend = "wc"
cells = [4, 4, 16]
sound_speed = 5.0
{faces}
"#
    );
    load_str(&text, Path::new("faces/case.toml"))
}

fn error(faces: &str) -> String {
    match case(faces) {
        Ok(_) => panic!("loaded without error:\n{faces}"),
        Err(e) => {
            let text = e.to_string();
            assert!(!text.contains('\n'), "not one line: {text}");
            text
        }
    }
}

fn has(text: &str, words: &[&str]) {
    for w in words {
        assert!(text.contains(w), "{w:?} missing from: {text}");
    }
}

/// The usual bed: z− a wall for the particles and an inlet for the liquid (a distributor), z+ a
/// pressure outlet the particles see as a wall; the other faces stay closed.
#[test]
fn a_distributor_and_an_outlet_are_open_for_the_liquid_and_walls_for_the_particles() {
    let s = case(
        r#"
[faces.z_min]
fluid = "velocity_inlet"
schedule = [[0.0, 0.0, 0.0, 0.002], [1.0, 0.0, 0.0, 0.004]]
between = "step"
[faces.z_max]
fluid = "pressure_outlet"
pressure = 100.0
"#,
    )
    .unwrap();
    assert_eq!(s.walls.len(), 6, "every face is a particle wall");
    assert_eq!(s.particle_faces, [[ParticleFace::Wall; 2]; 3]);
    let FluidFace::VelocityInlet(v) = &s.fluid.faces[2][0] else {
        panic!("z- is {:?}", s.fluid.faces[2][0]);
    };
    assert!(!v.linear);
    assert_eq!(v.rows.len(), 2);
    assert_eq!(v.rows[1].1.z, 0.004);
    assert_eq!(s.fluid.faces[2][1], FluidFace::PressureOutlet { pressure: 100.0 });
    assert_eq!(s.fluid.faces[0], [FluidFace::NoSlip, FluidFace::NoSlip]);
    assert_eq!(s.periodic(), [false; 3]);
}

/// A periodic axis is periodic for both: no box wall there, the other walls kept in order.
#[test]
fn a_periodic_axis_has_no_walls_and_particles_open_at_a_face_lose_theirs() {
    let s = case(
        r#"
[faces.x_min]
fluid = "periodic"
[faces.x_max]
particles = "periodic"
[faces.z_max]
fluid = "pressure_outlet"
particles = "open"
"#,
    )
    .unwrap();
    assert_eq!(s.periodic(), [true, false, false]);
    let names: Vec<&str> = s.walls.iter().map(|w| w.name.as_str()).collect();
    assert_eq!(names, ["y-", "y+", "z-"]);
    assert_eq!(s.particle_faces[2], [ParticleFace::Wall, ParticleFace::Open]);
    assert_eq!(s.fluid.faces[0], [FluidFace::Periodic, FluidFace::Periodic]);
    // The outlet's pressure defaults to [fluid] pressure (0 here).
    assert_eq!(s.fluid.faces[2][1], FluidFace::PressureOutlet { pressure: 0.0 });
}

#[test]
fn bad_face_combinations_are_case_errors_that_name_the_fix() {
    has(
        &error("[faces.x_min]\nfluid = \"periodic\"\n"),
        &[
            "faces.x_min",
            "partner x_max is not",
            "[faces.x_max] with fluid = \"periodic\"",
        ],
    );
    has(
        &error("[faces.z_min]\nfluid = \"velocity_inlet\"\nvelocity = [0.0, 0.0, 0.01]\n"),
        &["faces.z_min.fluid", "needs a pressure outlet", "pressure_outlet"],
    );
    has(
        &error("[faces.z_min]\nfluid = \"velocity_inlet\"\nvelocity = [0.0, 0.0, 0.01]\nparticles = \"open\"\n[faces.z_max]\nfluid = \"pressure_outlet\"\n"),
        &["faces.z_min.particles", "cannot be open for the particles", "distributor"],
    );
    has(
        &error("[faces.z_min]\nfluid = \"velocity_inlet\"\nvelocity = [0.0, 0.0, -0.01]\n[faces.z_max]\nfluid = \"pressure_outlet\"\n"),
        &["faces.z_min.velocity", "points out of the box", "+z"],
    );
    has(
        &error("[faces.z_min]\nfluid = \"velocity_inlet\"\nvelocity = [0.001, 0.0, 0.01]\n[faces.z_max]\nfluid = \"pressure_outlet\"\n"),
        &["faces.z_min.velocity", "component along the z_min face", "only the z component"],
    );
    has(
        &error("[faces.z_min]\nfluid = \"velocity_inlet\"\n[faces.z_max]\nfluid = \"pressure_outlet\"\n"),
        &["faces.z_min.velocity", "needs its velocity"],
    );
    has(
        &error("[faces.z_min]\nfluid = \"velocity_inlet\"\nschedule = [[1.0, 0.0, 0.0, 0.01], [0.5, 0.0, 0.0, 0.02]]\n[faces.z_max]\nfluid = \"pressure_outlet\"\n"),
        &["faces.z_min.schedule[1]", "not after the previous row"],
    );
    has(
        &error("[faces.z_max]\nfluid = \"wall\"\npressure = 10.0\n"),
        &["faces.z_max.pressure", "applies only to fluid = \"pressure_outlet\""],
    );
    has(
        &error("[faces.y_max]\nfluid = \"periodic\"\nparticles = \"wall\"\n[faces.y_min]\nfluid = \"periodic\"\n"),
        &["faces.y_max.particles", "periodic"],
    );
    has(
        &error("[faces.z_top]\nfluid = \"wall\"\n"),
        &["unknown field `z_top`", "`z_max`"],
    );
}

/// box_walls and the faces' particle view must agree when both are written.
#[test]
fn box_walls_and_the_particle_view_must_agree() {
    let e = load_str(
        r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.01, 0.01, 0.04]
box_walls = ["x-", "x+", "y-", "y+", "z-", "z+"]
wall_material = "glass"
[faces.z_max]
particles = "open"
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
[[particles.list]]
material = "glass"
diameter = 0.001
position = [0.005, 0.005, 0.005]
[time]
end = 0.01
output_interval = 0.005
"#,
        Path::new("faces/case.toml"),
    )
    .unwrap_err()
    .to_string();
    has(
        &e,
        &[
            "faces.z_max.particles",
            "lists z+ as a wall",
            "remove \"z+\" from domain.box_walls",
        ],
    );
}

#[test]
fn an_insertion_is_checked_like_the_other_sources_and_a_short_period_is_refused() {
    let insert = |keys: &str| format!("[[particles.insert]]\nmaterial = \"glass\"\ndiameter = 0.001\n{keys}\n");
    let s = case(&insert(
        "region_min = [0.0, 0.0, 0.03]\nregion_max = [0.01, 0.01, 0.04]\ncount = 50\nstart = 0.002",
    ))
    .unwrap();
    let src = &s.inserts[0];
    // A count alone is spread over start..end, end being the run's.
    assert_eq!((src.start, src.end, src.count), (0.002, 0.01, Some(50)));
    assert!((src.rate - 50.0 / 0.008).abs() < 1e-9);
    assert_eq!(src.due_by(0.01), 50);
    has(
        &error(&insert(
            "region_min = [0.0, 0.0, 0.03]\nregion_max = [0.01, 0.01, 0.04]",
        )),
        &["particles.insert[0].rate", "a rate or a count"],
    );
    has(
        &error(&insert(
            "region_min = [0.0, 0.0, 0.05]\nregion_max = [0.01, 0.01, 0.06]\nrate = 10.0",
        )),
        &["particles.insert[0].region_min", "does not overlap the domain box"],
    );
    has(
        &error(&insert(
            "region_min = [0.0, 0.0, 0.03]\nregion_max = [0.01, 0.01, 0.04]\nrate = 10.0\nstart = 0.005\nend = 0.004",
        )),
        &["particles.insert[0].end", "must come after start"],
    );
    has(
        &error(&insert(
            "region_min = [0.0, 0.0, 0.03]\nregion_max = [0.01, 0.01, 0.0305]\nrate = 10.0",
        )),
        &["particles.insert[0].diameter", "thinner than the largest diameter"],
    );
    // A period must hold twice the list's reach (d + skin = 1.2 mm): 2 mm is too short.
    let short = "[faces.x_min]\nfluid = \"periodic\"\n[faces.x_max]\nfluid = \"periodic\"\n";
    let text = |max_x: f64| {
        format!(
            r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [{max_x}, 0.01, 0.01]
wall_material = "glass"
box_walls = ["y-", "y+", "z-", "z+"]
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
[[particles.list]]
material = "glass"
diameter = 0.001
position = [0.001, 0.005, 0.005]
[time]
end = 0.01
output_interval = 0.005
{short}"#
        )
    };
    let e = load_str(&text(0.002), Path::new("faces/case.toml"))
        .unwrap_err()
        .to_string();
    has(&e, &["faces", "period along x", "lengthen the box"]);
    assert!(load_str(&text(0.006), Path::new("faces/case.toml")).is_ok());
}
