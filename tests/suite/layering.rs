//! The layers import downward only: `scene → assemble → dem | coupling | fluid → output`, with
//! the coupling and the fluid back-ends meeting only in `cell_fields`. Each module of `src/` may
//! name only the crate modules its row allows (a test module at the end of a file is exempt:
//! tests may build their inputs from a case file). A new import across the layers fails here.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Per top-level module of `src/`, the other top-level modules it may import. Modules not
/// listed (run, checkpoint, compare, bench, main, lib) string the layers together and may
/// import any.
const ALLOWED: &[(&str, &[&str])] = &[
    ("dem", &[]),
    ("mesh", &[]),
    ("transport", &[]),
    ("cell_fields", &["mesh"]),
    ("coupling", &["dem", "mesh", "cell_fields"]),
    ("fluid", &["mesh", "cell_fields", "transport"]),
    // The case file speaks the DEM's vocabulary (materials, damping, time-step formulas).
    ("scene", &["dem", "mesh"]),
    // The outputs come last: they read the DEM's state and, for the bed figures, the fluid's
    // (through its trait, as the DEM's through `DemState`); neither reads the outputs.
    ("output", &["dem", "mesh", "cell_fields", "fluid"]),
    (
        "coupled_fluid",
        &["coupling", "dem", "fluid", "mesh", "cell_fields", "output"],
    ),
    // assemble reads the scene for every part below it, the bed recorder of the outputs too.
    (
        "assemble",
        &["scene", "dem", "coupling", "fluid", "mesh", "coupled_fluid", "output"],
    ),
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of a source file under `src/` (`src/fluid/wc/grid.rs` → fluid, wc, grid).
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

/// The code of a file without comments and without its `#[cfg(test)]` module.
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The top-level crate modules a file's code names, through `crate::` or through as many
/// `super::` as lead out of its top-level module (groups `{a, b::c}` included).
fn crate_modules(code: &str, module: &[String]) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let bytes = code.as_bytes();
    let ident = |s: &str| -> String { s.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect() };
    let mut i = 0;
    while i < code.len() {
        let rest = &code[i..];
        let at_word = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        let (depth, after) = if at_word && rest.starts_with("crate::") {
            (Some(0usize), "crate::".len())
        } else if at_word && rest.starts_with("super::") {
            let mut n = 0;
            let mut k = 0;
            while rest[k..].starts_with("super::") {
                n += 1;
                k += "super::".len();
            }
            // A file's own module is `module`; each `super` goes one up from it (a `mod.rs`
            // is its folder's module, so its first `super` leaves the folder).
            let levels = module.len();
            (levels.checked_sub(n), k)
        } else {
            (None, 0)
        };
        match depth {
            Some(0) => {
                let tail = &rest[after..];
                if let Some(group) = tail.strip_prefix('{') {
                    let end = group.find('}').unwrap_or(group.len());
                    for item in group[..end].split(',') {
                        let name = ident(item.trim());
                        if !name.is_empty() && name != "self" {
                            found.insert(name);
                        }
                    }
                } else {
                    let name = ident(tail);
                    if !name.is_empty() {
                        found.insert(name);
                    }
                }
                i += after;
            }
            Some(_) => i += after,
            None => i += rest.chars().next().map_or(1, char::len_utf8),
        }
    }
    found
}

#[test]
fn layers_import_downward_only() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let tops: BTreeSet<String> = files.iter().map(|f| module_path(&src, f)[0].clone()).collect();
    let mut problems = Vec::new();
    for file in &files {
        let module = module_path(&src, file);
        let Some((_, allowed)) = ALLOWED.iter().find(|(m, _)| *m == module[0]) else {
            continue;
        };
        let text = std::fs::read_to_string(file).unwrap();
        for name in crate_modules(&code_of(&text), &module) {
            if name != module[0] && tops.contains(&name) && !allowed.contains(&name.as_str()) {
                problems.push(format!(
                    "{} imports crate::{name}, which `{}` may not (allowed: {allowed:?})",
                    file.strip_prefix(&src).unwrap().display(),
                    module[0]
                ));
            }
        }
    }
    assert!(problems.is_empty(), "layering broken:\n{}", problems.join("\n"));
}

/// The scanner sees the forms an import can take, so the test above can fail.
#[test]
fn the_scanner_finds_every_form_of_import() {
    let m = |parts: &[&str]| parts.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let code = "use crate::scene::Scene;\nuse crate::{mesh::X, dem};\nfn f() { crate::fluid::x(); }\nuse super::super::transport::Y;\nuse super::grid;";
    let found = crate_modules(code, &m(&["coupling", "exchange"]));
    let want: BTreeSet<String> = ["scene", "mesh", "dem", "fluid", "transport"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(found, want);
    // `super::grid` from fluid/wc/x.rs stays inside fluid; two supers from fluid/mod.rs leave it.
    assert!(crate_modules("use super::grid;", &m(&["fluid", "wc", "x"])).is_empty());
    assert_eq!(
        crate_modules("use super::scene;", &m(&["fluid"])),
        ["scene".to_string()].into()
    );
    assert!(code_of("use crate::a; // crate::scene\n#[cfg(test)]\nuse crate::scene;").contains("crate::a"));
    assert!(!code_of("use crate::a; // crate::scene\n#[cfg(test)]\nuse crate::scene;").contains("scene"));
}
