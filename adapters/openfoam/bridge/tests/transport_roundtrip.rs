//! Transport tests (not OpenFOAM): cfddem's OpenFOAM back-end against the transport test peer,
//! which answers each step with a known function of its input. Every field makes the round trip
//! for 1 and 2 ranks, on a uniform and a graded mesh, and nothing is left in shared memory.

mod transport_common;
use cfddem::fluid::FluidSolver;
use cfddem::transport::leftovers;
use transport_common::*;

fn round_trip(dims: [usize; 3], graded: bool, ranks: usize) {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), dims, graded, ranks, &[]);
    let mut s = cfddem::fluid::openfoam::OpenFoamSolver::start(&cfg).unwrap();
    let run = s.run_id().to_string();
    // The mesh is rebuilt from the ranks' cell bounds, graded faces included.
    let want = expected_faces(dims, graded);
    assert_eq!(s.mesh().dims(), dims);
    for a in 0..3 {
        for (x, y) in s.mesh().faces[a].iter().zip(&want[a]) {
            assert!((x - y).abs() < 1e-12, "face {x} vs {y}");
        }
    }
    let n = s.mesh().n_cells();
    let (eps0, _) = random_inputs(n, 7);
    s.init(&eps0).unwrap();
    let zero = cfddem::fluid::ExchangeFields {
        force_density: vec![Default::default(); n],
        implicit_coefficient: vec![0.0; n],
        particle_velocity: vec![Default::default(); n],
    };
    check_fields(&s, &eps0, &zero, 0, 0.0);
    let dt = 1e-3;
    let mut last_eps = eps0.clone();
    for step in 1..=3 {
        let (eps, ex) = random_inputs(n, 100 + step as u64);
        last_eps.clone_from(&eps);
        s.set_void_fraction(&eps);
        s.set_exchange(&ex);
        let t0 = s.time();
        s.advance(dt).unwrap();
        check_fields(&s, &eps, &ex, step, t0);
        assert!((s.time() - (t0 + dt)).abs() < 1e-15);
        assert_eq!(s.fluid_steps(), step as u64);
    }
    // The slowest rank's seconds per step (the peer reports 0.25 ms × (rank + 1)).
    let per_step = 0.25e-3 * ranks as f64;
    assert!(
        (s.pressure_seconds() - 4.0 * per_step).abs() < 1e-12,
        "{}",
        s.pressure_seconds()
    );
    assert_eq!(s.max_courant(), 0.1 + (ranks - 1) as f64);
    let mass: f64 = (0..n).map(|c| s.mesh().volume(c) * 1000.0 * last_eps[c]).sum();
    assert!((s.total_mass() - mass).abs() < 1e-9 * mass);
    s.finish(std::time::Duration::from_secs(10)).unwrap();
    drop(s);
    assert_eq!(leftovers(&run, ranks), Vec::<String>::new());
}

#[test]
fn transport_round_trip_one_rank_uniform_mesh() {
    round_trip([4, 3, 5], false, 1);
}

#[test]
fn transport_round_trip_two_ranks_graded_mesh() {
    round_trip([5, 4, 6], true, 2);
}

#[test]
fn transport_round_trip_two_ranks_under_mpirun() {
    if std::process::Command::new("mpirun").arg("--version").output().is_err() {
        eprintln!("mpirun not found: skipped");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = config(dir.path(), [3, 3, 4], true, 1, &[]);
    cfg.launch.np = 2;
    cfg.launch.ranks_per_process = 1;
    cfg.startup_timeout = std::time::Duration::from_secs(60);
    let mut s = cfddem::fluid::openfoam::OpenFoamSolver::start(&cfg).unwrap_or_else(|e| panic!("{e}"));
    let n = s.mesh().n_cells();
    let (eps, ex) = random_inputs(n, 5);
    s.init(&eps).unwrap();
    s.set_exchange(&ex);
    let t0 = s.time();
    s.advance(1e-3).unwrap();
    check_fields(&s, &eps, &ex, 1, t0);
    s.finish(std::time::Duration::from_secs(20)).unwrap();
}

#[test]
fn transport_refuses_a_mesh_that_is_not_a_tensor_product_hex_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), [3, 3, 3], false, 1, &["--mode", "nonhex"]);
    let e = match cfddem::fluid::openfoam::OpenFoamSolver::start(&cfg) {
        Ok(_) => panic!("a non-hex cell was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("tensor-product hex mesh"), "{e}");
}

#[test]
fn transport_two_runs_at_once_do_not_cross() {
    // Different meshes and inputs: a crossed message would fail the size or the value checks.
    let a = std::thread::spawn(|| round_trip([3, 4, 5], false, 1));
    let b = std::thread::spawn(|| round_trip([6, 2, 3], true, 2));
    a.join().unwrap();
    b.join().unwrap();
}

#[test]
fn transport_rank_count_mismatch_is_reported_at_once() {
    let dir = tempfile::tempdir().unwrap();
    // cfddem expects 2 ranks, the peer runs 1.
    let mut cfg = config(dir.path(), [3, 3, 4], false, 1, &[]);
    cfg.launch.ranks_per_process = 2;
    let t = std::time::Instant::now();
    let e = match cfddem::fluid::openfoam::OpenFoamSolver::start(&cfg) {
        Ok(_) => panic!("a rank-count mismatch was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(t.elapsed() < std::time::Duration::from_secs(5));
    assert!(e.contains("the solver runs 1 rank(s); cfddem expects 2"), "{e}");
}
