//! The shipped dem-bed case is the benchmark's own text, so `cfddem run openfoam-case/dem-bed`
//! and `cfddem bench dem` run the same set-up (docs/cases.md).

#[test]
fn shipped_dem_bed_case_is_the_benchmark_case() {
    let shipped =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openfoam-case/dem-bed/case.toml")).unwrap();
    let generated = cfddem::bench::dem::case_text([20, 20, 25], 25_000);
    if std::env::var_os("CFDDEM_WRITE_CASES").is_some() {
        std::fs::write(
            concat!(env!("CARGO_MANIFEST_DIR"), "/openfoam-case/dem-bed/case.toml"),
            &generated,
        )
        .unwrap();
        return;
    }
    assert_eq!(
        shipped, generated,
        "regenerate with CFDDEM_WRITE_CASES=1 cargo test --test suite dem_bed_case::"
    );
    let scene = cfddem::scene::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/openfoam-case/dem-bed"
    )))
    .unwrap();
    assert_eq!(scene.particles.len(), 10_000);
    assert_eq!(scene.time_step(), 1.0e-5);
}

#[test]
fn every_shipped_case_loads() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/openfoam-case");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.join("case.toml").exists() {
            let scene = cfddem::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            assert!(scene.warnings.is_empty(), "{}: {:?}", path.display(), scene.warnings);
            n += 1;
        }
    }
    assert!(n >= 8, "{n} cases");
}
