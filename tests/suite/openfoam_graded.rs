//! A graded blockMesh mesh (`[fluid] grading`, blockMesh simpleGrading) on real OpenFOAM: the mesh
//! the coupling locates particles in is the one blockMesh made, and Ten Cate E1 settles as on the
//! uniform mesh. Needs cfddemFoam (adapters/openfoam/build.sh, run by tests/run-all.sh).

use crate::shipped;

use cfddem::mesh::RectilinearMesh;
use shipped::{case_edited, finished, spawn_case_at};

/// Cells from 6.7 to 13.3 mm across x, 13.3 to 6.7 mm across y, and growing 1.5× upward: every
/// axis graded, the sphere (d = 15 mm) falling through cells of changing size.
const GRADING: [f64; 3] = [2.0, 0.5, 1.5];

fn e1(grading: Option<[f64; 3]>) -> std::path::PathBuf {
    case_edited("sedimentation-E1", |doc| {
        if let Some(g) = grading {
            let mut a = toml_edit::Array::new();
            g.iter().for_each(|&v| a.push(v));
            doc["fluid"]["grading"] = toml_edit::value(a);
        }
        // One exchange interval for both runs: the wc back-end's automatic one for this case
        // (the acoustic cap needs the wc solver, which a graded case cannot build).
        doc["fluid"]["coupling"]["interval"] = toml_edit::value(17);
        doc["time"]["output_interval"] = toml_edit::value(0.5);
    })
}

/// The distinct coordinates along each axis of a fluid frame's hexahedra.
fn faces_of(points: &[f64], tol: f64) -> [Vec<f64>; 3] {
    [0, 1, 2].map(|a| {
        let mut v: Vec<f64> = points.chunks(3).map(|p| p[a]).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|x, y| (*x - *y).abs() <= tol);
        v
    })
}

#[test]
fn openfoam_graded_mesh_is_blockmeshs_and_e1_settles_as_on_the_uniform_one() {
    let graded_case = e1(Some(GRADING));
    let (child, out) = spawn_case_at(&graded_case, true, &["--fluid", "openfoam"]);
    let graded = finished(child, "E1 graded on OpenFOAM", &out);

    // The mesh the coupling used (the fluid frames show it) is blockMesh's graded one, to
    // round-off of the 0.16 m box.
    let scene = cfddem::scene::load(&graded_case).unwrap();
    let expected = RectilinearMesh::graded(scene.domain_min, scene.domain_max, scene.fluid.cells, GRADING);
    let frames = cfddem::compare::fields::read_pvd(&out.join("fluid.pvd")).unwrap();
    let points = cfddem::compare::fields::read_points(&frames[0].1).unwrap();
    let got = faces_of(&points, 1e-9);
    for a in 0..3 {
        assert_eq!(got[a].len(), expected.faces[a].len(), "axis {a}: {:?}", got[a]);
        for (x, y) in got[a].iter().zip(&expected.faces[a]) {
            assert!(
                (x - y).abs() < 1e-9,
                "axis {a}: face at {x} m, blockMesh grading gives {y} m"
            );
        }
    }
    let ratio = expected.width(0, 9) / expected.width(0, 0);
    assert!((ratio - 2.0).abs() < 1e-9, "x grading {ratio}");

    // Physics: the terminal velocity within 10 % of the experiment's u∞ (the bound for
    // E1-E4) and within 3 % of the wc back-end on the uniform mesh (the cross-check).
    let (child, out_wc) = spawn_case_at(&e1(None), false, &[]);
    let uniform = finished(child, "E1 uniform on wc", &out_wc);
    let u_g = graded["terminal_velocity"].as_f64().unwrap();
    let u_wc = uniform["terminal_velocity"].as_f64().unwrap();
    let u_inf = graded["experiment_terminal_velocity"].as_f64().unwrap();
    eprintln!("E1: OpenFOAM graded {u_g:.5} m/s, wc uniform {u_wc:.5} m/s, experiment {u_inf} m/s");
    assert!((u_g / u_inf - 1.0).abs() < 0.10, "graded {u_g:.4} vs u∞ {u_inf}");
    assert!(
        (u_g / u_wc - 1.0).abs() < 0.03,
        "graded {u_g:.4} vs wc uniform {u_wc:.4}"
    );
    assert_eq!(graded["cells"], 1600);

    // The wc back-end refuses the graded case with the reason and the fix, before any work.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .args(["run", "--quiet", "--no-vtk", "--fluid", "wc"])
        .arg(&graded_case)
        .arg("--out")
        .arg(out.join("wc-refused"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the wc back-end ran a graded mesh");
    assert!(
        err.contains("grading") && err.contains("--fluid openfoam"),
        "message: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    for d in [&out, &out_wc] {
        let _ = std::fs::remove_dir_all(d);
    }
    let _ = std::fs::remove_dir_all(graded_case.parent().unwrap());
}
