//! The OpenFOAM case of a cfddem case: the dictionaries cfddemFoam (and, at ε = 1, Debian's own
//! pimpleFoam) reads, written from a [`CaseSpec`] (which `assemble::openfoam_case` makes from the
//! case file's `[domain]`, `[faces]` and `[fluid]`) — or checked against it, so that a case folder
//! holding hand-edited dictionaries cannot drift from its case file.
//!
//! The mesh is one blockMesh block over the domain box, cells numbered x fastest (the order of
//! [`crate::mesh::RectilinearMesh`]); one patch per box face (`xmin` … `zmax`), a wall, an inlet,
//! an outlet or one of a cyclic pair, with the field conditions of [`super::patches`]. The
//! pressure solved for is the kinematic p_rgh = p/ρ − g·h; cfddemFoam reports the full
//! p = p0 + ρ (p_rgh + g·h) with g·h = 0 at the top of the box (`constant/hRef`), which is where
//! the built-in solver puts p0 too.

use std::fs;
use std::path::{Path, PathBuf};

use super::patches::{self, FacePatch};
use crate::mesh::Vec3;

/// Patch names, per axis the low and the high face.
pub const PATCHES: [[&str; 2]; 3] = [["xmin", "xmax"], ["ymin", "ymax"], ["zmin", "zmax"]];

/// Courant number cfddemFoam sub-steps at (controlDict `maxCo`).
pub const MAX_COURANT: f64 = 0.5;

/// A written (or checked) case folder.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseDir {
    pub dir: PathBuf,
    pub cells: [usize; 3],
    /// The files, relative to `dir`.
    pub files: Vec<PathBuf>,
}

impl CaseDir {
    pub fn n_cells(&self) -> usize {
        self.cells.iter().product()
    }
}

/// What the OpenFOAM case holds (all in SI units): made from the case file by
/// `assemble::openfoam_case`, whose checks it relies on.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseSpec {
    pub min: Vec3,
    pub max: Vec3,
    pub cells: [usize; 3],
    pub grading: [f64; 3],
    pub gravity: Vec3,
    pub density: f64,
    pub viscosity: f64,
    pub p0: f64,
    /// G, Pa/m: the mean pressure gradient imposed along the periodic axes (zero on the others).
    pub mean_pressure_gradient: Vec3,
    /// What the liquid sees at each face: per axis, the low and the high face.
    pub faces: [[FacePatch; 2]; 3],
    /// controlDict deltaT: the coupling interval (the standalone time step).
    pub dt: f64,
    pub end_time: f64,
    pub write_interval: f64,
    /// The time directory to start from (a restart), or None for 0.
    pub start: Option<String>,
}

/// A write every whole number of coupling steps nearest the output interval (at least one), so
/// that each write falls on an exchange, where a checkpoint can name it.
pub fn aligned_write_interval(output_interval: f64, coupling_dt: f64, end_time: f64) -> f64 {
    let n = (output_interval / coupling_dt).round().max(1.0);
    let aligned = if (n * coupling_dt - output_interval).abs() <= 1e-9 * output_interval {
        output_interval
    } else {
        n * coupling_dt
    };
    aligned.min(end_time)
}

impl CaseSpec {
    /// hRef of OpenFOAM's gh.H (ghRef = g · (|g_i|/|g|) hRef, gh = g·x − ghRef): the value that
    /// makes g·h zero at the box corner gravity points away from (the top).
    fn h_ref(&self) -> f64 {
        let g = self.gravity;
        let gn = g.norm();
        if gn == 0.0 {
            return 0.0;
        }
        let top = Vec3::from_fn(|a, _| if g[a] > 0.0 { self.min[a] } else { self.max[a] });
        let d = g.abs() / gn;
        g.dot(&top) / g.dot(&d)
    }

    /// g·h on the plane `upper` of `axis` (gh.H: g·x − ghRef), where gravity is normal to that
    /// face or zero (`assemble::openfoam_case` refuses an outlet elsewhere): one value for the face.
    fn gh_on_face(&self, axis: usize, upper: bool) -> f64 {
        let g = self.gravity;
        let gn = g.norm();
        if gn == 0.0 {
            return 0.0;
        }
        let x = if upper { self.max[axis] } else { self.min[axis] };
        let d = g.abs() / gn;
        g[axis] * x - g.dot(&d) * self.h_ref()
    }

    /// The kinematic p_rgh = (p − p0)/ρ − g·h an outlet at `pressure` holds on its face.
    fn outlet_p_rgh(&self, axis: usize, upper: bool, pressure: f64) -> f64 {
        (pressure - self.p0) / self.density - self.gh_on_face(axis, upper)
    }

    /// Gravity along the cyclic axes (zero on the others): cfddemFoam leaves it out of the reported
    /// pressure's hydrostatic part and gives it back to the liquid's momentum, as a periodic
    /// pressure holds no hydrostatic gradient.
    pub fn periodic_gravity(&self) -> Vec3 {
        Vec3::from_fn(|a, _| {
            if self.faces[a][0] == FacePatch::Cyclic {
                self.gravity[a]
            } else {
                0.0
            }
        })
    }

    /// The point whose cell fixes the pressure level in the closed box: the centre of the cell at
    /// the top corner, so that p = p0 + ρ g (h − z) there as in the built-in solver, whose p0 is at
    /// the top. A point rather than a cell index: in a decomposed run the index would be the master
    /// rank's local one.
    fn ref_point(&self) -> Vec3 {
        Vec3::from_fn(|a, _| {
            let h = (self.max[a] - self.min[a]) / self.cells[a] as f64;
            if self.gravity[a] < 0.0 {
                self.max[a] - 0.5 * h
            } else {
                self.min[a] + 0.5 * h
            }
        })
    }
}

/// A number as OpenFOAM reads it back exactly (Rust's shortest round-trip form).
fn num(x: f64) -> String {
    format!("{x:?}")
}

fn vec3(v: Vec3) -> String {
    format!("({} {} {})", num(v[0]), num(v[1]), num(v[2]))
}

fn header(class: &str, location: &str, object: &str) -> String {
    format!(
        "/*--------------------------------*- C++ -*----------------------------------*\\\n\
         \x20 Written by cfddem from the case file; `cfddem` checks it against the case file.\n\
         \\*---------------------------------------------------------------------------*/\n\
         FoamFile\n{{\n    version     2.0;\n    format      ascii;\n    class       {class};\n    \
         location    \"{location}\";\n    object      {object};\n}}\n\n"
    )
}

fn control_dict(s: &CaseSpec) -> String {
    header("dictionary", "system", "controlDict")
        + &format!(
            "// cfddemFoam advances by the dt of each exchange (sub-stepping at maxCo); with -standalone\n\
             // it (like pimpleFoam) runs from startTime to endTime at deltaT.\n\
             application     cfddemFoam;\n\
             startFrom       startTime;\n\
             startTime       {start};\n\
             stopAt          endTime;\n\
             endTime         {end};\n\
             deltaT          {dt};\n\
             writeControl    runTime;\n\
             writeInterval   {wi};\n\
             purgeWrite      0;\n\
             writeFormat     ascii;\n\
             writePrecision  17;\n\
             writeCompression off;\n\
             timeFormat      general;\n\
             timePrecision   10;\n\
             runTimeModifiable false;\n\
             adjustTimeStep  no;\n\
             maxCo           {co};\n",
            end = num(s.end_time),
            dt = num(s.dt),
            wi = num(s.write_interval),
            co = num(MAX_COURANT),
            start = s.start.as_deref().unwrap_or("0"),
        )
}

fn fv_schemes() -> String {
    header("dictionary", "system", "fvSchemes")
        + "// Euler in time: cfddemFoam's d(eps)/dt and its blending of eps over sub-steps assume it.\n\
           ddtSchemes\n{\n    default         Euler;\n}\n\n\
           gradSchemes\n{\n    default         Gauss linear;\n}\n\n\
           // The viscous transpose term under both names: cfddemFoam's nu and pimpleFoam's nuEff.\n\
           divSchemes\n{\n    default         none;\n    div(phi,U)      Gauss limitedLinearV 1;\n    \
           div((nu*dev2(T(grad(U))))) Gauss linear;\n    div((nuEff*dev2(T(grad(U))))) Gauss linear;\n}\n\n\
           laplacianSchemes\n{\n    default         Gauss linear corrected;\n}\n\n\
           interpolationSchemes\n{\n    default         linear;\n}\n\n\
           snGradSchemes\n{\n    default         corrected;\n}\n"
}

fn fv_solution(s: &CaseSpec) -> String {
    let r = vec3(s.ref_point());
    header("dictionary", "system", "fvSolution")
        + "// p for pimpleFoam on the same case, p_rgh for cfddemFoam. The pressure is converged to an\n\
           // absolute tolerance far below the exchange's scale (kinematic, m^2/s^2).\n\
           solvers\n{\n    \"(p|p_rgh)\"\n    {\n        solver          PCG;\n        preconditioner  DIC;\n        \
           tolerance       1e-10;\n        relTol          0.01;\n    }\n\n    \"(p|p_rgh)Final\"\n    {\n        \
           $p_rgh;\n        relTol          0;\n    }\n\n    \"(U|UFinal)\"\n    {\n        solver          smoothSolver;\n        \
           smoother        symGaussSeidel;\n        tolerance       1e-10;\n        relTol          0;\n    }\n}\n\n\
           // Without an outlet the pressure level is fixed in the top corner cell, under the field's\n\
           // name (setRefCell): p_rgh for cfddemFoam, p for pimpleFoam; an outlet fixes it itself.\n"
        + &format!(
            "PIMPLE\n{{\n    momentumPredictor yes;\n    nOuterCorrectors 1;\n    nCorrectors     2;\n    \
             nNonOrthogonalCorrectors 0;\n    p_rghRefPoint   {r};\n    p_rghRefValue   0;\n    pRefPoint       {r};\n    \
             pRefValue       0;\n}}\n"
        )
}

fn block_mesh_dict(s: &CaseSpec) -> String {
    let (lo, hi) = (s.min, s.max);
    let corners = [
        Vec3::new(lo[0], lo[1], lo[2]),
        Vec3::new(hi[0], lo[1], lo[2]),
        Vec3::new(hi[0], hi[1], lo[2]),
        Vec3::new(lo[0], hi[1], lo[2]),
        Vec3::new(lo[0], lo[1], hi[2]),
        Vec3::new(hi[0], lo[1], hi[2]),
        Vec3::new(hi[0], hi[1], hi[2]),
        Vec3::new(lo[0], hi[1], hi[2]),
    ];
    // Outward-facing quads of the hex (0 1 2 3 4 5 6 7), per axis low and high.
    let quads = [
        ["(0 4 7 3)", "(2 6 5 1)"],
        ["(1 5 4 0)", "(3 7 6 2)"],
        ["(0 3 2 1)", "(4 5 6 7)"],
    ];
    let mut t = header("dictionary", "system", "blockMeshDict");
    t += "// One block over the domain box (graded as the case file says): cells are numbered x fastest, then y, then z.\n";
    t += "scale 1;\n\nvertices\n(\n";
    for c in corners {
        t += &format!("    {}\n", vec3(c));
    }
    let [nx, ny, nz] = s.cells;
    let [gx, gy, gz] = s.grading;
    t += &format!(
        ");\n\nblocks\n(\n    hex (0 1 2 3 4 5 6 7) ({nx} {ny} {nz}) simpleGrading ({gx:e} {gy:e} {gz:e})\n);\n\nedges\n(\n);\n\n"
    );
    t += "boundary\n(\n";
    for (a, names) in PATCHES.iter().enumerate() {
        for (side, name) in names.iter().enumerate() {
            t += &format!(
                "    {name}\n    {{\n{}        faces ({});\n    }}\n",
                patches::mesh_entry(&s.faces[a][side], names[1 - side]),
                quads[a][side]
            );
        }
    }
    t += ");\n\nmergePatchPairs\n(\n);\n";
    t
}

fn transport_properties(s: &CaseSpec) -> String {
    header("dictionary", "constant", "transportProperties")
        + &format!(
            "// nu = mu/rho of the case file; rho converts the kinematic solution to SI; p0 is the pressure\n\
             // at the top of the liquid.\n\
             transportModel  Newtonian;\n\
             nu              [0 2 -1 0 0 0 0] {nu};\n\
             rho             [1 -3 0 0 0 0 0] {rho};\n\
             p0              {p0};\n\
             // The mean pressure gradient G (Pa/m) along the periodic axes: the liquid's momentum gets -G,\n\
             // the particles feel grad(p') + G; and gravity along the periodic axes, where p holds no\n\
             // hydrostatic part.\n\
             meanPressureGradient {g_mean};\n\
             periodicGravity {g_per};\n",
            nu = num(s.viscosity / s.density),
            rho = num(s.density),
            p0 = num(s.p0),
            g_mean = vec3(s.mean_pressure_gradient),
            g_per = vec3(s.periodic_gravity()),
        )
}

fn gravity(s: &CaseSpec) -> String {
    header("uniformDimensionedVectorField", "constant", "g")
        + &format!(
            "dimensions      [0 1 -2 0 0 0 0];\nvalue           {};\n",
            vec3(s.gravity)
        )
}

fn h_ref(s: &CaseSpec) -> String {
    header("uniformDimensionedScalarField", "constant", "hRef")
        + &format!(
            "// g.h = 0 at the top of the box (the face gravity points away from)\n\
             dimensions      [0 1 0 0 0 0 0];\nvalue           {};\n",
            num(s.h_ref())
        )
}

fn turbulence_properties() -> String {
    header("dictionary", "constant", "turbulenceProperties")
        + "// Read by pimpleFoam only (cfddemFoam is laminar): the same equations at eps = 1.\nsimulationType  laminar;\n"
}

/// `entry(face patch, axis, upper)` gives each patch's lines.
fn boundary_field(s: &CaseSpec, entry: impl Fn(&FacePatch, usize, bool) -> String) -> String {
    let mut t = String::from("boundaryField\n{\n");
    for (a, names) in PATCHES.iter().enumerate() {
        for (side, name) in names.iter().enumerate() {
            t += &format!("    {name}\n    {{\n{}    }}\n", entry(&s.faces[a][side], a, side == 1));
        }
    }
    t + "}\n"
}

fn field_u(s: &CaseSpec) -> String {
    header("volVectorField", "0", "U")
        + "// Interstitial velocity; an inlet holds the superficial one (epsilon = 1 on its face).\n\
           dimensions      [0 1 -1 0 0 0 0];\n\ninternalField   uniform (0 0 0);\n\n"
        + &boundary_field(s, |f, _, _| patches::u_entry(f))
}

fn field_p_rgh(s: &CaseSpec) -> String {
    header("volScalarField", "0", "p_rgh")
        + "// Kinematic p_rgh = (p - p0)/rho - g.h, m^2/s^2: uniform at rest; an outlet holds its pressure.\n\
           dimensions      [0 2 -2 0 0 0 0];\n\ninternalField   uniform 0;\n\n"
        + &boundary_field(s, |f, axis, upper| {
            let p_rgh = match f {
                FacePatch::PressureOutlet { pressure } => s.outlet_p_rgh(axis, upper, *pressure),
                _ => 0.0,
            };
            patches::p_rgh_entry(f, p_rgh)
        })
}

fn field_epsilon(s: &CaseSpec) -> String {
    header("volScalarField", "0", "epsilon")
        + "// Fluid volume fraction: cfddem sends it at every exchange; 1 on an inlet (pure liquid enters).\n\
           dimensions      [0 0 0 0 0 0 0];\n\ninternalField   uniform 1;\n\n"
        + &boundary_field(s, |f, _, _| patches::epsilon_entry(f))
}

fn files(s: &CaseSpec) -> Vec<(&'static str, String)> {
    vec![
        ("system/controlDict", control_dict(s)),
        ("system/fvSchemes", fv_schemes()),
        ("system/fvSolution", fv_solution(s)),
        ("system/blockMeshDict", block_mesh_dict(s)),
        ("constant/transportProperties", transport_properties(s)),
        ("constant/turbulenceProperties", turbulence_properties()),
        ("constant/g", gravity(s)),
        ("constant/hRef", h_ref(s)),
        ("0/U", field_u(s)),
        ("0/p_rgh", field_p_rgh(s)),
        ("0/epsilon", field_epsilon(s)),
    ]
}

/// The text of every file of the case, by path relative to the case folder.
pub fn case_files(spec: &CaseSpec) -> Vec<(PathBuf, String)> {
    files(spec).into_iter().map(|(p, t)| (PathBuf::from(p), t)).collect()
}

/// Writes the OpenFOAM case into `dir` (created if missing; other files are left alone).
pub fn write_case(spec: &CaseSpec, dir: &Path) -> Result<CaseDir, String> {
    let files = case_files(spec);
    for (rel, text) in &files {
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok(CaseDir {
        dir: dir.to_path_buf(),
        cells: spec.cells,
        files: files.into_iter().map(|(p, _)| p).collect(),
    })
}

/// `system/decomposeParDict` for a run on `n_ranks` ranks: the box of `cells` cut into `n_ranks`
/// slabs across its axis of most cells (the "simple" method needs no graph library; slabs keep
/// the interfaces flat and few). Fails when that axis has fewer cells than ranks.
pub fn write_decompose_par_dict(cells: [usize; 3], dir: &Path, n_ranks: usize) -> Result<PathBuf, String> {
    let axis = (0..3).max_by_key(|&a| (cells[a], 2 - a)).unwrap();
    if n_ranks == 0 || cells[axis] < n_ranks {
        return Err(format!(
            "cannot cut {cells:?} cells into {n_ranks} slabs along axis {axis}: use at most {} ranks",
            cells[axis]
        ));
    }
    let mut n = [1; 3];
    n[axis] = n_ranks;
    let text = header("dictionary", "system", "decomposeParDict")
        + &format!(
            "numberOfSubdomains {n_ranks};\nmethod          simple;\n\ncoeffs\n{{\n    n               ({} {} {});\n}}\n",
            n[0], n[1], n[2]
        );
    let path = dir.join("system/decomposeParDict");
    fs::create_dir_all(dir.join("system")).map_err(|e| format!("cannot create {}/system: {e}", dir.display()))?;
    fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}

/// Checks that `dir` holds exactly the case `write_case` would write; the error names every file
/// that is missing or differs (and the first differing line of each).
pub fn check_case(spec: &CaseSpec, dir: &Path) -> Result<CaseDir, String> {
    let files = case_files(spec);
    let mut problems = Vec::new();
    for (rel, want) in &files {
        let path = dir.join(rel);
        match fs::read_to_string(&path) {
            Err(e) => problems.push(format!("{}: {e}", rel.display())),
            Ok(have) if have != *want => {
                let line = have
                    .lines()
                    .zip(want.lines())
                    .position(|(h, w)| h != w)
                    .unwrap_or_else(|| have.lines().count().min(want.lines().count()));
                let show = |t: &str| t.lines().nth(line).unwrap_or("<end of file>").trim().to_string();
                problems.push(format!(
                    "{} line {}: has `{}`, the case file gives `{}`",
                    rel.display(),
                    line + 1,
                    show(&have),
                    show(want)
                ));
            }
            Ok(_) => {}
        }
    }
    if problems.is_empty() {
        Ok(CaseDir {
            dir: dir.to_path_buf(),
            cells: spec.cells,
            files: files.into_iter().map(|(p, _)| p).collect(),
        })
    } else {
        Err(format!(
            "the OpenFOAM case in {} does not match the case file: {}",
            dir.display(),
            problems.join("; ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal reader of OpenFOAM dictionaries (what the tests need): `key value;` entries,
    /// nested `name { ... }` dictionaries, `( ... )` lists and `[ ... ]` dimensions, comments.
    #[derive(Debug, Clone, PartialEq)]
    enum Entry {
        Value(Vec<String>),
        Dict(Vec<(String, Entry)>),
    }

    fn tokens(text: &str) -> Vec<String> {
        let mut out = Vec::new();
        let mut chars = text.chars().peekable();
        while let Some(&c) = chars.peek() {
            if c.is_whitespace() {
                chars.next();
            } else if c == '/' {
                chars.next();
                match chars.peek() {
                    Some('/') => while chars.next().is_some_and(|c| c != '\n') {},
                    Some('*') => {
                        chars.next();
                        let mut prev = ' ';
                        for c in chars.by_ref() {
                            if prev == '*' && c == '/' {
                                break;
                            }
                            prev = c;
                        }
                    }
                    _ => out.push("/".into()),
                }
            } else if "{}();[]".contains(c) {
                out.push(c.to_string());
                chars.next();
            } else if c == '"' {
                chars.next();
                let mut s = String::new();
                for c in chars.by_ref() {
                    if c == '"' {
                        break;
                    }
                    s.push(c);
                }
                out.push(s);
            } else {
                let mut s = String::new();
                while let Some(&c) = chars.peek() {
                    if c.is_whitespace() || "{}();[]\"".contains(c) {
                        break;
                    }
                    s.push(c);
                    chars.next();
                }
                out.push(s);
            }
        }
        out
    }

    fn parse_dict(t: &[String], i: &mut usize) -> Vec<(String, Entry)> {
        let mut entries = Vec::new();
        while *i < t.len() && t[*i] != "}" {
            let key = t[*i].clone();
            *i += 1;
            if t[*i] == "{" {
                *i += 1;
                let d = parse_dict(t, i);
                assert_eq!(t[*i], "}", "unclosed dictionary {key}");
                *i += 1;
                entries.push((key, Entry::Dict(d)));
            } else {
                let mut value = Vec::new();
                let mut depth = 0;
                while depth > 0 || t[*i] != ";" {
                    match t[*i].as_str() {
                        "(" | "[" => depth += 1,
                        ")" | "]" => depth -= 1,
                        _ => {}
                    }
                    assert!(depth >= 0, "unbalanced list in {key}");
                    value.push(t[*i].clone());
                    *i += 1;
                }
                *i += 1;
                entries.push((key, Entry::Value(value)));
            }
        }
        entries
    }

    fn parse(text: &str) -> Entry {
        let t = tokens(text);
        let mut i = 0;
        let d = parse_dict(&t, &mut i);
        assert_eq!(i, t.len(), "trailing tokens");
        Entry::Dict(d)
    }

    impl Entry {
        fn get(&self, path: &str) -> &Entry {
            let mut e = self;
            for key in path.split('/') {
                let Entry::Dict(d) = e else {
                    panic!("{key}: not a dictionary")
                };
                e = &d
                    .iter()
                    .find(|(k, _)| k == key)
                    .unwrap_or_else(|| panic!("no {key} in {path}"))
                    .1;
            }
            e
        }
        fn words(&self) -> &[String] {
            match self {
                Entry::Value(v) => v,
                Entry::Dict(_) => panic!("a dictionary, not a value"),
            }
        }
        fn word(&self) -> &str {
            &self.words()[0]
        }
        /// The numbers of a value, brackets and dimensions skipped.
        fn numbers(&self) -> Vec<f64> {
            let w = self.words();
            let start = w.iter().rposition(|s| s == "]").map_or(0, |p| p + 1);
            w[start..].iter().filter_map(|s| s.parse().ok()).collect()
        }
        fn number(&self) -> f64 {
            self.numbers()[0]
        }
        fn keys(&self) -> Vec<&str> {
            match self {
                Entry::Dict(d) => d.iter().map(|(k, _)| k.as_str()).collect(),
                Entry::Value(_) => panic!("not a dictionary"),
            }
        }
    }

    /// A free-slip box of 8 × 6 × 24 cells of water-like liquid, as `assemble::openfoam_case`
    /// makes it, with exchanges every `dt`.
    fn spec(dt: f64, end_time: f64) -> CaseSpec {
        CaseSpec {
            min: Vec3::new(0.0, -0.01, 0.0),
            max: Vec3::new(0.02, 0.01, 0.06),
            cells: [8, 6, 24],
            grading: [1.0; 3],
            gravity: Vec3::new(0.0, 0.0, -9.81),
            density: 998.0,
            viscosity: 1.002e-3,
            p0: 101325.0,
            mean_pressure_gradient: Vec3::zeros(),
            faces: std::array::from_fn(|_| [FacePatch::Slip, FacePatch::Slip]),
            dt,
            end_time,
            write_interval: aligned_write_interval(0.05, dt, end_time),
            start: None,
        }
    }

    fn file(files: &[(PathBuf, String)], name: &str) -> Entry {
        let text = &files.iter().find(|(p, _)| p == Path::new(name)).unwrap().1;
        parse(text)
    }

    #[test]
    fn every_file_parses_and_has_its_header() {
        let files = case_files(&spec(1.0e-3, 0.5));
        assert_eq!(files.len(), 11);
        for (path, text) in &files {
            let d = parse(text);
            let object = d.get("FoamFile/object").word().to_string();
            assert_eq!(
                object,
                path.file_name().unwrap().to_str().unwrap(),
                "{}",
                path.display()
            );
        }
    }

    #[test]
    fn mesh_numbers_follow_the_domain_and_cells() {
        let files = case_files(&spec(1.0e-3, 0.5));
        let b = file(&files, "system/blockMeshDict");
        let v = b.get("vertices").numbers();
        assert_eq!(v.len(), 24);
        assert_eq!(&v[0..3], &[0.0, -0.01, 0.0]);
        assert_eq!(&v[18..21], &[0.02, 0.01, 0.06]);
        assert_eq!(b.get("blocks").numbers()[8..11], [8.0, 6.0, 24.0]);
        let boundary = b.get("boundary").words().join(" ");
        for name in PATCHES.iter().flatten() {
            assert!(boundary.contains(&format!("{name} {{ type wall ;")) || boundary.contains(name));
        }
        // The mesh's own view of the same box: cell 0 at the low corner, x fastest.
        let mesh = crate::mesh::RectilinearMesh::uniform(spec(1e-3, 0.5).min, spec(1e-3, 0.5).max, [8, 6, 24]);
        assert_eq!(mesh.index(1, 0, 0), 1);
    }

    #[test]
    fn liquid_gravity_and_reference_height() {
        let files = case_files(&spec(1.0e-3, 0.5));
        let t = file(&files, "constant/transportProperties");
        assert!((t.get("nu").number() - 1.002e-3 / 998.0).abs() < 1e-20);
        assert_eq!(t.get("rho").number(), 998.0);
        assert_eq!(t.get("p0").number(), 101325.0);
        assert_eq!(file(&files, "constant/g").get("value").numbers(), vec![0.0, 0.0, -9.81]);
        // gh.H: ghRef = g·(|g|/|g|) hRef = -9.81 hRef; g·h = 0 at the top z = 0.06.
        assert_eq!(file(&files, "constant/hRef").get("value").number(), 0.06);
    }

    #[test]
    fn the_mean_gradient_and_the_periodic_gravity_reach_cfddem_foam() {
        let mut s = spec(1e-3, 1.0);
        let t = file(&case_files(&s), "constant/transportProperties");
        assert_eq!(t.get("meanPressureGradient").numbers(), vec![0.0; 3]);
        assert_eq!(t.get("periodicGravity").numbers(), vec![0.0; 3]);
        s.faces[2] = [FacePatch::Cyclic, FacePatch::Cyclic];
        s.mean_pressure_gradient = Vec3::new(0.0, 0.0, -11281.6);
        let t = file(&case_files(&s), "constant/transportProperties");
        assert_eq!(t.get("meanPressureGradient").numbers(), vec![0.0, 0.0, -11281.6]);
        assert_eq!(t.get("periodicGravity").numbers(), vec![0.0, 0.0, -9.81]);
    }

    #[test]
    fn h_ref_puts_the_zero_on_the_face_gravity_points_away_from() {
        let mut s = spec(1e-3, 1.0);
        for (g, top) in [
            (Vec3::new(0.0, 0.0, 9.81), 0.0),
            (Vec3::new(-9.81, 0.0, 0.0), 0.02),
            (Vec3::new(0.0, 9.81, 0.0), -0.01),
            (Vec3::zeros(), 0.0),
        ] {
            s.gravity = g;
            let h = s.h_ref();
            assert!((h - top).abs() < 1e-15, "{g:?}: {h}");
        }
    }

    #[test]
    fn walls_become_velocity_conditions_per_face() {
        let mut s = spec(1.0e-3, 0.5);
        s.faces[2][1] = FacePatch::NoSlip;
        let files = case_files(&s);
        let u = file(&files, "0/U");
        assert_eq!(
            u.get("boundaryField").keys(),
            PATCHES.iter().flatten().copied().collect::<Vec<_>>()
        );
        for name in ["xmin", "xmax", "ymin", "ymax", "zmin"] {
            assert_eq!(u.get(&format!("boundaryField/{name}/type")).word(), "slip", "{name}");
        }
        assert_eq!(u.get("boundaryField/zmax/type").word(), "noSlip");
        let p = file(&files, "0/p_rgh");
        assert_eq!(p.get("boundaryField/zmin/type").word(), "fixedFluxPressure");
        assert_eq!(file(&files, "0/epsilon").get("internalField").number(), 1.0);
    }

    #[test]
    fn open_and_periodic_faces_get_their_patches_in_every_file() {
        let mut s = spec(1.0e-3, 0.5);
        s.faces[0] = [FacePatch::Cyclic, FacePatch::Cyclic];
        s.faces[2] = [
            FacePatch::VelocityInlet {
                rows: vec![(0.0, Vec3::new(0.0, 0.0, 0.002)), (1.0, Vec3::new(0.0, 0.0, 0.004))],
                linear: false,
            },
            FacePatch::PressureOutlet {
                pressure: 101325.0 + 998.0,
            },
        ];
        let files = case_files(&s);
        let b = file(&files, "system/blockMeshDict");
        let boundary = b.get("boundary").words().join(" ");
        assert!(
            boundary.contains("xmin { type cyclic ; neighbourPatch xmax ;"),
            "{boundary}"
        );
        assert!(
            boundary.contains("xmax { type cyclic ; neighbourPatch xmin ;"),
            "{boundary}"
        );
        assert!(boundary.contains("zmin { type patch ;") && boundary.contains("zmax { type patch ;"));
        assert!(boundary.contains("ymin { type wall ;"));
        let u = file(&files, "0/U");
        let p = file(&files, "0/p_rgh");
        let e = file(&files, "0/epsilon");
        for name in ["xmin", "xmax"] {
            for f in [&u, &p, &e] {
                assert_eq!(f.get(&format!("boundaryField/{name}/type")).word(), "cyclic");
            }
        }
        assert_eq!(u.get("boundaryField/zmin/type").word(), "uniformFixedValue");
        // The step at t = 1 s: two rows a hair apart.
        let table = u.get("boundaryField/zmin/uniformValue").numbers();
        assert_eq!(table.len(), 3 * 4, "{table:?}");
        assert_eq!(&table[4..8], &[1.0 - 1.0e-9, 0.0, 0.0, 0.002]);
        assert_eq!(&table[8..12], &[1.0, 0.0, 0.0, 0.004]);
        assert_eq!(p.get("boundaryField/zmin/type").word(), "fixedFluxPressure");
        assert_eq!(e.get("boundaryField/zmin/type").word(), "fixedValue");
        assert_eq!(e.get("boundaryField/zmin/value").number(), 1.0);
        assert_eq!(u.get("boundaryField/zmax/type").word(), "inletOutlet");
        // p = p0 + rho (p_rgh + g.h) with g.h = 0 at the top: 1 m of water above p0 is p_rgh = 1.
        assert_eq!(p.get("boundaryField/zmax/type").word(), "fixedValue");
        assert!((p.get("boundaryField/zmax/value").number() - 1.0).abs() < 1e-12);
        assert_eq!(e.get("boundaryField/zmax/type").word(), "zeroGradient");
    }

    #[test]
    fn an_outlet_at_the_bottom_holds_its_pressure_through_g_h() {
        let mut s = spec(1.0e-3, 0.5);
        s.faces[2][0] = FacePatch::PressureOutlet { pressure: 101325.0 };
        // The bottom is 0.06 m below the top, g.h = 9.81 * 0.06 there: p = p0 needs p_rgh = -g.h.
        assert!((s.outlet_p_rgh(2, false, 101325.0) + 9.81 * 0.06).abs() < 1e-12);
        assert!(s.outlet_p_rgh(2, true, 101325.0).abs() < 1e-12);
        s.gravity = Vec3::zeros();
        assert_eq!(s.outlet_p_rgh(2, false, 101325.0 + 998.0), 1.0);
    }

    #[test]
    fn control_dict_times_and_pressure_reference() {
        let files = case_files(&spec(2.5e-4, 0.5));
        let c = file(&files, "system/controlDict");
        assert_eq!(c.get("deltaT").number(), 2.5e-4);
        assert_eq!(c.get("endTime").number(), 0.5);
        assert_eq!(c.get("writeInterval").number(), 0.05);
        assert_eq!(c.get("maxCo").number(), MAX_COURANT);
        let s = file(&files, "system/fvSolution");
        // The centre of the top corner cell of 8 x 6 x 24 over [0, 0.02] x [-0.01, 0.01] x [0, 0.06]
        // under gravity along -z.
        for key in ["PIMPLE/p_rghRefPoint", "PIMPLE/pRefPoint"] {
            let p = s.get(key).numbers();
            let want = [0.00125, -0.01 + 0.02 / 12.0, 0.06 - 0.00125];
            assert!(p.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-15), "{key}: {p:?}");
        }
        assert_eq!(
            file(&files, "system/fvSchemes").get("ddtSchemes/default").word(),
            "Euler"
        );
    }

    #[test]
    fn decomposition_cuts_the_longest_axis_into_slabs() {
        let dir = tempfile::tempdir().unwrap();
        let path = write_decompose_par_dict([8, 6, 24], dir.path(), 2).unwrap();
        let d = parse(&fs::read_to_string(path).unwrap());
        assert_eq!(d.get("numberOfSubdomains").number(), 2.0);
        assert_eq!(d.get("method").word(), "simple");
        assert_eq!(d.get("coeffs/n").numbers(), vec![1.0, 1.0, 2.0]);
        assert!(write_decompose_par_dict([8, 6, 24], dir.path(), 25).is_err());
        assert!(write_decompose_par_dict([8, 6, 24], dir.path(), 0).is_err());
    }

    #[test]
    fn check_accepts_what_write_wrote_and_names_a_drift() {
        let dir = tempfile::tempdir().unwrap();
        let sc = spec(1e-3, 0.5);
        let written = write_case(&sc, dir.path()).unwrap();
        assert_eq!(written.n_cells(), 8 * 6 * 24);
        assert!(dir.path().join("system/blockMeshDict").is_file());
        check_case(&sc, dir.path()).unwrap();

        let mut other = sc.clone();
        other.cells = [8, 6, 25];
        let e = check_case(&other, dir.path()).unwrap_err();
        assert!(e.contains("system/blockMeshDict line") && e.contains("(8 6 25)"), "{e}");

        fs::remove_file(dir.path().join("0/U")).unwrap();
        let e = check_case(&sc, dir.path()).unwrap_err();
        assert!(e.contains("0/U"), "{e}");
    }
}
