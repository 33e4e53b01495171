//! Every file in tests/cases/bad is one kind of bad input; each must fail with a one-line
//! message that names the offending key (or CSV column), the right line, and a hint.

// CaseError carries its whole context (file, line, key, value, hint) by value.
#![allow(clippy::result_large_err)]

use cfddem::scene::{load, load_str, CaseError};
use std::path::{Path, PathBuf};

const BAD: &str = "tests/cases/bad";

fn error_of(name: &str) -> CaseError {
    match load(&Path::new(BAD).join(name)) {
        Ok(_) => panic!("{name} loaded without error"),
        Err(e) => e,
    }
}

/// Asserts the error is in `file` at `line` and that its one-line message contains `words`.
fn expect(name: &str, file: &str, line: Option<usize>, words: &[&str]) {
    let e = error_of(name);
    let text = e.to_string();
    assert!(!text.contains('\n'), "{name}: message is not one line: {text}");
    assert_eq!(e.line, line, "{name}: wrong line in {text}");
    assert!(e.file.ends_with(file), "{name}: wrong file in {text}");
    let prefix = match line {
        Some(l) => format!("{}:{l}: ", Path::new(BAD).join(file).display()),
        None => format!("{}: ", Path::new(BAD).join(file).display()),
    };
    assert!(
        text.starts_with(&prefix),
        "{name}: expected to start with {prefix:?}: {text}"
    );
    for w in words {
        assert!(text.contains(w), "{name}: {w:?} missing from: {text}");
    }
}

fn toml(name: &str, line: Option<usize>, key: &str, words: &[&str]) {
    expect(name, name, line, words);
    assert_eq!(error_of(name).key.as_deref(), Some(key), "{name}: wrong key");
}

#[test]
fn malformed_toml() {
    expect(
        "malformed.toml",
        "malformed.toml",
        Some(20),
        &["TOML syntax error", "invalid table header", "fix the TOML syntax"],
    );
}

#[test]
fn unknown_key_at_top_level() {
    toml(
        "unknown_key_top.toml",
        Some(2),
        "endtime",
        &["unknown field `endtime`", "expected one of", "`seed`", "spelling"],
    );
}

#[test]
fn unknown_key_nested() {
    toml(
        "unknown_key_nested.toml",
        Some(9),
        "materials[0].densty",
        &["`densty`", "`density`", "`youngs_modulus`", "spelling"],
    );
}

#[test]
fn wrong_type_string_for_number() {
    toml(
        "wrong_type.toml",
        Some(9),
        "materials[0].density",
        &["invalid type: string \"2500\"", "without quotes"],
    );
}

#[test]
fn wrong_units_youngs_modulus() {
    toml(
        "wrong_units.toml",
        Some(10),
        "materials[0].youngs_modulus",
        &["= 5:", "plausible", "E is in Pa: 5 MPa = 5.0e6"],
    );
}

#[test]
fn negative_size() {
    toml(
        "negative_size.toml",
        Some(19),
        "particles.lattice[0].spacing",
        &["= -0.0011", "must be > 0", "distance"],
    );
}

#[test]
fn zero_diameter() {
    toml(
        "zero_diameter.toml",
        Some(17),
        "particles.list[0].diameter",
        &["= 0.0", "must be > 0", "1 mm"],
    );
}

#[test]
fn poisson_ratio_one_half() {
    toml(
        "poisson_half.toml",
        Some(11),
        "materials[0].poisson_ratio",
        &["= 0.5", "(-1, 0.5)", "incompressible", "glass: 0.22"],
    );
}

#[test]
fn restitution_zero() {
    toml(
        "restitution_zero.toml",
        Some(12),
        "materials[0].restitution",
        &["= 0.0", "(0, 1]"],
    );
}

#[test]
fn restitution_above_one() {
    toml(
        "restitution_high.toml",
        Some(12),
        "materials[0].restitution",
        &["= 1.5", "(0, 1]", "elastic"],
    );
}

#[test]
fn unknown_material() {
    toml(
        "unknown_material.toml",
        Some(16),
        "particles.list[0].material",
        &["\"glas\"", "unknown material", "defined materials: \"glass\""],
    );
}

#[test]
fn duplicate_material() {
    toml(
        "duplicate_material.toml",
        Some(16),
        "materials[1].name",
        &["duplicate", "materials[0]", "unique"],
    );
}

#[test]
fn particle_outside_the_box() {
    toml(
        "outside_box.toml",
        Some(23),
        "particles.list[1].position",
        &["particle 1", "(0.005, 0.005, 0.0097)", "z+", "beyond", "d/2 inside"],
    );
}

#[test]
fn particle_behind_an_extra_wall() {
    toml(
        "behind_wall.toml",
        Some(29),
        "particles.list[1].position",
        &["particle 1", "behind", "walls[0]", "\"slope\"", "normal"],
    );
}

#[test]
fn overlapping_particles() {
    toml(
        "overlap.toml",
        Some(23),
        "particles.list[1].position",
        &[
            "particle 1 (particles.list[1])",
            "particle 0 (particles.list[0])",
            "10.0 %",
            "move the particles apart",
        ],
    );
}

#[test]
fn empty_case() {
    toml(
        "empty.toml",
        None,
        "particles",
        &["no particles", "[[particles.lattice]]"],
    );
}

#[test]
fn huge_count_fails_before_generating() {
    let t = std::time::Instant::now();
    toml(
        "huge_count.toml",
        Some(20),
        "particles.lattice[0].count",
        &["1e15 particles", "memory", "available", "reduce"],
    );
    assert!(t.elapsed().as_secs_f64() < 1.0);
}

#[test]
fn dt_above_the_stability_limit() {
    toml(
        "dt_unstable.toml",
        Some(22),
        "time.dt",
        &["= 1.0e-4", "stability limit", "T_R = 6.119e-5 s", "dt = \"auto\""],
    );
}

#[test]
fn missing_csv() {
    toml(
        "missing_csv.toml",
        Some(16),
        "particles.file[0].path",
        &["no such file", "tests/cases/bad/no-such-file.csv", "relative"],
    );
}

#[test]
fn csv_bad_number() {
    expect(
        "csv_bad_number.toml",
        "csv_bad_number.csv",
        Some(3),
        &["particles.file[0] column z = \"O.002\"", "not a number"],
    );
    assert_eq!(error_of("csv_bad_number.toml").column.as_deref(), Some("z"));
}

#[test]
fn csv_missing_column() {
    expect(
        "csv_missing_column.toml",
        "csv_missing_column.csv",
        Some(1),
        &["column d", "missing", "header row"],
    );
}

#[test]
fn csv_unknown_column() {
    expect(
        "csv_unknown_column.toml",
        "csv_unknown_column.csv",
        Some(1),
        &["column \"colour\"", "unknown column", "vx,vy,vz"],
    );
}

#[test]
fn fill_too_dense() {
    toml(
        "fill_too_dense.toml",
        Some(15),
        "particles.fill[0]",
        &[
            "placed",
            "of 150 particles",
            "solid fraction of 0.63",
            "about 0.3",
            "larger region",
            "fewer particles",
        ],
    );
}

#[test]
fn domain_min_not_below_max() {
    toml(
        "min_ge_max.toml",
        Some(4),
        "domain.max[2]",
        &["= 0.0", "greater than domain.min", "opposite corners"],
    );
}

fn case_files(dir: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = walk(Path::new(dir))
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn every_bad_file_is_tested_here() {
    let source = include_str!("case_errors.rs");
    for f in case_files(BAD) {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        assert!(source.contains(&format!("\"{name}\"")), "{name} has no test");
    }
}

#[test]
fn no_bad_file_panics() {
    for f in case_files(BAD) {
        let r = std::panic::catch_unwind(|| load(&f));
        match r {
            Ok(Err(e)) => assert!(!e.to_string().contains('\n')),
            Ok(Ok(_)) => panic!("{} loaded", f.display()),
            Err(_) => panic!("{} panicked", f.display()),
        }
    }
}

/// Every line-prefix and many seeded one-character mutations of every case file: any result is
/// fine except a panic or a multi-line message.
#[test]
fn no_mutated_case_panics() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    const ALPHABET: &[u8] = b"0123456789.-+e[]{}=\",# \nabcxyz_";
    let mut files = case_files(BAD);
    files.extend(case_files("tests/cases/good"));
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let mut variants: Vec<String> = Vec::new();
        let mut prefix = String::new();
        for line in text.lines() {
            prefix.push_str(line);
            prefix.push('\n');
            variants.push(prefix.clone());
        }
        for _ in 0..60 {
            let mut bytes = text.clone().into_bytes();
            let at = rng.gen_range(0..bytes.len());
            match rng.gen_range(0..3) {
                0 => bytes[at] = ALPHABET[rng.gen_range(0..ALPHABET.len())],
                1 => {
                    bytes.remove(at);
                }
                _ => bytes.insert(at, ALPHABET[rng.gen_range(0..ALPHABET.len())]),
            }
            if let Ok(s) = String::from_utf8(bytes) {
                variants.push(s);
            }
        }
        for v in variants {
            let r = std::panic::catch_unwind(|| load_str(&v, &f));
            match r {
                Ok(Err(e)) => assert!(!e.to_string().contains('\n'), "multi-line: {e}"),
                Ok(Ok(_)) => {}
                Err(_) => panic!("{} panicked on:\n{v}", f.display()),
            }
        }
    }
}

#[test]
fn fluid_unknown_drag_law() {
    toml(
        "fluid_unknown_drag.toml",
        Some(30),
        "fluid.coupling.drag",
        &["unknown drag law \"stokes\"", "\"di_felice\""],
    );
}

#[test]
fn fluid_wc_without_sound_speed() {
    toml(
        "fluid_missing_sound_speed.toml",
        Some(24),
        "fluid.sound_speed",
        &["required with backend = \"wc\"", "Mach"],
    );
}

#[test]
fn fluid_backend_without_cells() {
    toml(
        "fluid_missing_cells.toml",
        Some(24),
        "fluid.cells",
        &["required with backend", "cells = ["],
    );
}

#[test]
fn fluid_zero_grading() {
    toml(
        "fluid_zero_grading.toml",
        Some(27),
        "fluid.grading[1]",
        &["= 0", "outside the plausible range", "simpleGrading"],
    );
}
