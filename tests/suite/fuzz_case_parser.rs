//! A bounded fuzz of the case-file parser and the particle CSV reader (issue 6 §4): thousands of
//! random mutations of the shipped and test case files and CSVs, each loaded with
//! `scene::load`; every outcome must be Ok or a one-line error — never a panic. Deterministic
//! (fixed seed); `CFDDEM_FUZZ_SECONDS` lengthens it by hand (default: 3,000 cases or 60 s).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn seeds() -> Vec<(String, Option<String>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut v = Vec::new();
    for dir in ["openfoam-case", "tests/cases/good"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap().flatten() {
            let case = e.path().join("case.toml");
            if let Ok(text) = std::fs::read_to_string(&case) {
                let csv = std::fs::read_to_string(e.path().join("particles.csv")).ok();
                v.push((text, csv));
            }
        }
    }
    assert!(v.len() >= 8, "too few seed cases");
    v
}

const TOKENS: &[&str] = &[
    "=",
    "[",
    "]",
    "{",
    "}",
    "\"",
    ",",
    ".",
    "-",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e-320",
    "-0.0",
    "0",
    "1e999",
    "999999999999999999999",
    "true",
    "\n",
    "[[particles.fill]]\n",
    "[fluid]\n",
    "count = 4000000000\n",
    "diameter = -1\n",
    "\u{0}",
    "é",
    "#",
    "'''",
    "[[materials]]\nname = \"glass\"\n",
    "dt = \"auto\"\n",
];

fn mutate(rng: &mut Pcg64, text: &str) -> String {
    let mut b: Vec<char> = text.chars().collect();
    for _ in 0..rng.gen_range(1..4) {
        let n = b.len().max(1);
        let at = rng.gen_range(0..n);
        match rng.gen_range(0..6) {
            0 => {
                let len = rng.gen_range(1..20).min(b.len().saturating_sub(at));
                b.drain(at..at + len);
            }
            1 => {
                let t = TOKENS[rng.gen_range(0..TOKENS.len())];
                b.splice(at.min(b.len())..at.min(b.len()), t.chars());
            }
            2 => {
                // Replace a number with a token.
                if let Some(p) = (at..b.len()).find(|&i| b[i].is_ascii_digit()) {
                    let end = (p..b.len())
                        .find(|&i| !(b[i].is_ascii_alphanumeric() || b[i] == '.' || b[i] == '-'))
                        .unwrap_or(b.len());
                    let t = TOKENS[rng.gen_range(0..TOKENS.len())];
                    b.splice(p..end, t.chars());
                }
            }
            3 => {
                let len = rng.gen_range(1..40).min(b.len().saturating_sub(at));
                let dup: Vec<char> = b[at..at + len].to_vec();
                b.splice(at..at, dup);
            }
            4 => {
                if at < b.len() {
                    b[at] = char::from(rng.gen_range(0x20u8..0x7f));
                }
            }
            _ => b.truncate(at),
        }
    }
    b.into_iter().collect()
}

#[test]
fn mutated_case_files_and_csvs_never_panic() {
    let seeds = seeds();
    let mut rng = Pcg64::seed_from_u64(2014);
    let dir = tempfile::tempdir().unwrap();
    let limit = std::env::var("CFDDEM_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .map(Duration::from_secs_f64);
    let (max_cases, max_time) = match limit {
        Some(t) => (usize::MAX, t),
        None => (3000, Duration::from_secs(60)),
    };
    let t0 = Instant::now();
    let (mut cases, mut ok, mut errors) = (0usize, 0usize, 0usize);
    // Silence the default hook so a caught panic is reported once, by the assertion below.
    std::panic::set_hook(Box::new(|_| {}));
    while cases < max_cases && t0.elapsed() < max_time {
        let (text, csv) = &seeds[rng.gen_range(0..seeds.len())];
        let case_text = if rng.gen_bool(0.8) {
            mutate(&mut rng, text)
        } else {
            text.clone()
        };
        let case: PathBuf = dir.path().join("case.toml");
        std::fs::write(&case, &case_text).unwrap();
        let csv_path = dir.path().join("particles.csv");
        match csv {
            Some(c) => std::fs::write(
                &csv_path,
                if rng.gen_bool(0.7) {
                    mutate(&mut rng, c)
                } else {
                    c.clone()
                },
            )
            .unwrap(),
            None => {
                let _ = std::fs::remove_file(&csv_path);
            }
        }
        let result = std::panic::catch_unwind(|| cfddem::scene::load(&case).map(|_| ()).map_err(|e| e.to_string()));
        match result {
            Ok(Ok(())) => ok += 1,
            Ok(Err(msg)) => {
                errors += 1;
                assert!(!msg.trim().is_empty(), "empty error message for:\n{case_text}");
                assert!(!msg.contains("panicked"), "{msg}");
            }
            Err(_) => {
                let _ = std::panic::take_hook();
                panic!(
                    "the parser panicked on this case file:\n{case_text}\n--- csv:\n{}",
                    csv.as_deref()
                        .map(|_| std::fs::read_to_string(&csv_path).unwrap_or_default())
                        .unwrap_or_default()
                );
            }
        }
        cases += 1;
    }
    let _ = std::panic::take_hook();
    eprintln!(
        "fuzz: {cases} cases in {:.1?}: {ok} loaded, {errors} refused with an error",
        t0.elapsed()
    );
    assert!(cases >= 500, "only {cases} cases in the time limit");
    assert!(
        errors > cases / 4 && ok > 0,
        "mutations not exercising both paths: {ok} ok, {errors} errors"
    );
}
