//! report.md and report.json of a comparison: the case figures side by side, the field
//! differences, the cost split and ratio, the Mach sweep and its verdict.

use super::fields::{self, FieldDifference};
use super::{bed, curves, plots, BackendRun, Comparison};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The figures compared, in the order the report lists them; the first one a case has is its
/// headline (what the Mach sweep judges).
const FIGURES: [&str; 11] = [
    "terminal_velocity",
    "segregation_index_final",
    "kiss_time",
    "min_distance_over_d",
    "tumble_time",
    "kiss_height_over_d",
    "max_overlap_over_d",
    "final_kinetic_energy",
    "pressure_drop",
    "bed_height",
    "bed_void_fraction",
];

#[derive(Clone, Debug, Serialize)]
pub struct FigureRow {
    pub key: String,
    pub wc: Option<f64>,
    pub openfoam: Option<f64>,
    /// (wc − OpenFOAM) / |OpenFOAM|.
    pub relative_difference: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct CostRow {
    pub backend: String,
    pub wall_seconds: f64,
    pub simulated_seconds: f64,
    pub wall_per_simulated_second: f64,
    pub dem_seconds: f64,
    pub coupling_seconds: f64,
    pub fluid_seconds: f64,
    /// The fluid solver's own time (OpenFOAM) and its pressure equation's part.
    pub fluid_solver_seconds: Option<f64>,
    pub fluid_pressure_seconds: Option<f64>,
    pub fluid_steps: f64,
    pub max_mach: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    pub sound_speed: f64,
    pub max_mach: Option<f64>,
    pub max_density_variation: Option<f64>,
    pub headline: Option<f64>,
    pub relative_difference: Option<f64>,
    pub curve_difference: Option<f64>,
    /// The largest RMS |u − u_OpenFOAM| / RMS |u_OpenFOAM| over the common output times: the
    /// liquid's acoustic content, which shrinks as c0 grows.
    pub velocity_difference: Option<f64>,
    pub fluid_per_simulated_second: f64,
    pub wall_per_simulated_second: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub case: String,
    pub date: String,
    pub machine: String,
    pub particles: usize,
    pub cells: usize,
    pub end_time: f64,
    pub initial_particles_identical: Option<bool>,
    pub figures: Vec<FigureRow>,
    /// Largest difference of the case's curves over time, relative to OpenFOAM's largest value.
    pub curve_difference: Option<f64>,
    /// A bed case: its velocity steps on both back-ends.
    pub bed: Option<bed::BedComparison>,
    pub field_differences: Vec<FieldDifference>,
    pub profile_times: Vec<f64>,
    pub cost: Vec<CostRow>,
    /// OpenFOAM's cost over wc's: the fluid part, and the whole run.
    pub fluid_cost_ratio: f64,
    pub wall_ratio: f64,
    /// The OpenFOAM run's DEM seconds over the wc run's: the same DEM work in both, so how far
    /// this is from 1 shows how much the host's speed differed between the runs.
    pub dem_time_ratio: f64,
    /// The slices of simulated time the runs took turns in (1: one after the other).
    pub slices: usize,
    pub headline: Option<String>,
    pub tolerance: f64,
    pub sweep: Vec<SweepRow>,
    /// The cheapest swept c0 whose headline figure is within the tolerance of OpenFOAM's.
    pub cheapest_sound_speed_within_tolerance: Option<f64>,
    pub plots: Vec<String>,
}

fn cost_row(r: &BackendRun) -> CostRow {
    let g = |k: &str| r.get(k).unwrap_or(0.0);
    let sim = g("simulated_seconds").max(1e-300);
    CostRow {
        backend: r.label.clone(),
        wall_seconds: g("wall_seconds"),
        simulated_seconds: g("simulated_seconds"),
        wall_per_simulated_second: g("wall_seconds") / sim,
        dem_seconds: g("dem_seconds"),
        coupling_seconds: g("coupling_seconds"),
        fluid_seconds: g("fluid_seconds"),
        fluid_solver_seconds: r.get("fluid_solver_seconds"),
        fluid_pressure_seconds: r.get("fluid_pressure_seconds"),
        fluid_steps: g("fluid_steps"),
        max_mach: r.get("max_mach"),
    }
}

/// The five parts of the cost bars, per simulated second.
fn cost_parts(c: &CostRow) -> Vec<f64> {
    let s = c.simulated_seconds.max(1e-300);
    let (solve, pressure, exchange) = match (c.fluid_solver_seconds, c.fluid_pressure_seconds) {
        (Some(solver), Some(p)) => (solver - p, p, (c.fluid_seconds - solver).max(0.0)),
        _ => (c.fluid_seconds, 0.0, 0.0),
    };
    [c.dem_seconds, c.coupling_seconds, solve, pressure, exchange]
        .iter()
        .map(|x| x / s)
        .collect()
}

fn relative(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b != 0.0 => Some((a - b) / b.abs()),
        _ => None,
    }
}

fn pct(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{:+.2} %", 100.0 * v))
}

fn num(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.4e}"))
}

fn machine() -> String {
    let cpu = crate::bench::cpu_model();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {cores} cores")
}

/// Today's UTC date as YYYY-MM-DD (civil-from-days, H. Hinnant's algorithm).
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The output times nearest to the requested ones (default: 1/4, 1/2, 3/4 and the end).
fn pick_times(available: &[f64], requested: Option<&Vec<f64>>, end: f64) -> Vec<f64> {
    let wanted = requested
        .cloned()
        .unwrap_or_else(|| vec![0.25 * end, 0.5 * end, 0.75 * end, end]);
    let mut out: Vec<f64> = wanted
        .iter()
        .filter_map(|&t| {
            available
                .iter()
                .copied()
                .min_by(|a, b| (a - t).abs().total_cmp(&(b - t).abs()))
        })
        .collect();
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

fn io(e: std::io::Error) -> String {
    e.to_string()
}

pub fn write(c: &Comparison) -> Result<Report, String> {
    let out = &c.opts.out_dir;
    let mut plots_written = Vec::new();
    let (wc, of) = (&c.wc, &c.openfoam);

    // The same initial particles: the first frames of both runs.
    let first = |r: &BackendRun| fields::read_points(&r.dir.join("vtk/particles_000000.vtu"));
    let initial_particles_identical = match (first(wc), first(of)) {
        (Ok(a), Ok(b)) => Some(a == b),
        _ => None,
    };

    let figures: Vec<FigureRow> = FIGURES
        .iter()
        .filter(|k| wc.summary.get(**k).is_some() || of.summary.get(**k).is_some())
        .map(|k| FigureRow {
            key: k.to_string(),
            wc: wc.get(k),
            openfoam: of.get(k),
            relative_difference: relative(wc.get(k), of.get(k)),
        })
        .collect();
    let headline = figures.iter().find(|f| f.openfoam.is_some()).map(|f| f.key.clone());

    let (cw, co) = (curves::read(&wc.dir)?, curves::read(&of.dir)?);
    let curve_difference = match (&cw, &co) {
        (Some(a), Some(b)) => {
            plots::case_curves(&out.join("case_curves.png"), a, b).map_err(io)?;
            plots_written.push("case_curves.png".to_string());
            a.curves
                .iter()
                .zip(&b.curves)
                .map(|(x, y)| curves::max_relative_difference(&x.points, &y.points))
                .reduce(f64::max)
        }
        _ => None,
    };

    let bed = match bed::compare(&wc.dir, &of.dir, out)? {
        Some((b, written)) => {
            plots_written.extend(written);
            Some(b)
        }
        None => None,
    };

    // Fields at every common output time.
    let fw = fields::read_pvd(&wc.dir.join("fluid.pvd"))?;
    let fo = fields::read_pvd(&of.dir.join("fluid.pvd"))?;
    let tol = 0.5 * c.scene.time.output_interval;
    let common = fields::common_frames(&fw, &fo, tol);
    let mut field_differences = Vec::new();
    let mut snapshots = Vec::new();
    for (t, a, b) in &common {
        let (sa, sb) = (fields::read_fluid(a)?, fields::read_fluid(b)?);
        field_differences.push(fields::difference(*t, &sa, &sb)?);
        snapshots.push((*t, sa, sb));
    }
    if field_differences.len() >= 2 {
        plots::field_differences(&out.join("field_differences.png"), &field_differences).map_err(io)?;
        plots_written.push("field_differences.png".into());
    }
    let available: Vec<f64> = common.iter().map(|x| x.0).collect();
    let profile_times = pick_times(&available, c.opts.times.as_ref(), c.scene.time.end);
    let cells = c.scene.fluid.cells;
    let (z0, z1) = (c.scene.domain_min.z, c.scene.domain_max.z);
    let mut eps_series = Vec::new();
    let mut uz_series = Vec::new();
    for (t, a, b) in snapshots.iter().filter(|s| profile_times.contains(&s.0)) {
        let (pa, pb) = (fields::profiles(a, cells, z0, z1), fields::profiles(b, cells, z0, z1));
        let e = |p: &[(f64, f64, f64)]| p.iter().map(|x| (x.1, x.0)).collect::<Vec<_>>();
        let u = |p: &[(f64, f64, f64)]| p.iter().map(|x| (x.2, x.0)).collect::<Vec<_>>();
        eps_series.push((*t, e(&pa), e(&pb)));
        uz_series.push((*t, u(&pa), u(&pb)));
    }
    if !eps_series.is_empty() {
        plots::profiles(
            &out.join("profiles_void_fraction.png"),
            "Void fraction, horizontal mean",
            "ε",
            &eps_series,
        )
        .map_err(io)?;
        plots::profiles(
            &out.join("profiles_velocity_z.png"),
            "Liquid velocity u_z, horizontal mean",
            "u_z (m/s)",
            &uz_series,
        )
        .map_err(io)?;
        plots_written.push("profiles_void_fraction.png".into());
        plots_written.push("profiles_velocity_z.png".into());
    }

    let cost = vec![cost_row(wc), cost_row(of)];
    plots::cost(
        &out.join("cost.png"),
        cost.iter().map(|r| (r.backend.clone(), cost_parts(r))).collect(),
    )
    .map_err(io)?;
    plots_written.push("cost.png".into());
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    let fluid_cost_ratio = ratio(cost[1].fluid_seconds, cost[0].fluid_seconds);
    let wall_ratio = ratio(cost[1].wall_seconds, cost[0].wall_seconds);
    let dem_time_ratio = ratio(cost[1].dem_seconds, cost[0].dem_seconds);

    // The sweep, judged on the headline figure.
    let of_curves = co.as_ref();
    let sweep: Vec<SweepRow> = c
        .sweep
        .iter()
        .map(|r| {
            let sim = r.get("simulated_seconds").unwrap_or(0.0).max(1e-300);
            let h = headline.as_ref().and_then(|k| r.get(k));
            let curve_difference = match (curves::read(&r.dir), of_curves) {
                (Ok(Some(a)), Some(b)) => a
                    .curves
                    .iter()
                    .zip(&b.curves)
                    .map(|(x, y)| curves::max_relative_difference(&x.points, &y.points))
                    .reduce(f64::max),
                _ => None,
            };
            let velocity_difference = velocity_difference(&r.dir, &fo, tol).ok().flatten();
            SweepRow {
                velocity_difference,
                sound_speed: r.sound_speed.unwrap_or(f64::NAN),
                max_mach: r.get("max_mach"),
                max_density_variation: r.get("max_density_variation"),
                headline: h,
                relative_difference: relative(h, headline.as_ref().and_then(|k| of.get(k))),
                curve_difference,
                fluid_per_simulated_second: r.get("fluid_seconds").unwrap_or(0.0) / sim,
                wall_per_simulated_second: r.get("wall_seconds").unwrap_or(0.0) / sim,
            }
        })
        .collect();
    let cheapest = sweep
        .iter()
        .filter(|s| s.relative_difference.is_some_and(|d| d.abs() <= c.opts.tolerance))
        .min_by(|a, b| a.fluid_per_simulated_second.total_cmp(&b.fluid_per_simulated_second))
        .map(|s| s.sound_speed);
    if sweep.len() >= 2 {
        if let (Some(k), Some(reference)) = (&headline, headline.as_ref().and_then(|k| of.get(k))) {
            let pts = sweep
                .iter()
                .filter_map(|s| s.headline.map(|h| (s.sound_speed, h)))
                .collect();
            plots::sweep_result(&out.join("mach_sweep.png"), k, pts, reference, c.opts.tolerance).map_err(io)?;
            plots_written.push("mach_sweep.png".into());
        }
        plots::sweep_cost(
            &out.join("mach_sweep_cost.png"),
            sweep
                .iter()
                .map(|s| (s.sound_speed, s.fluid_per_simulated_second))
                .collect(),
            sweep
                .iter()
                .map(|s| (s.sound_speed, s.wall_per_simulated_second))
                .collect(),
            (
                cost[1].fluid_seconds / cost[1].simulated_seconds.max(1e-300),
                cost[1].wall_per_simulated_second,
            ),
        )
        .map_err(io)?;
        plots_written.push("mach_sweep_cost.png".into());
    }

    let report = Report {
        case: c.scene.name.clone(),
        date: today(),
        machine: machine(),
        particles: c.scene.particles.len(),
        cells: cells.iter().product(),
        end_time: c.scene.time.end,
        initial_particles_identical,
        figures,
        curve_difference,
        bed,
        field_differences,
        profile_times,
        cost,
        fluid_cost_ratio,
        wall_ratio,
        dem_time_ratio,
        slices: c.opts.slices,
        headline,
        tolerance: c.opts.tolerance,
        sweep,
        cheapest_sound_speed_within_tolerance: cheapest,
        plots: plots_written,
    };
    let json = serde_json::to_vec_pretty(&report).map_err(|e| e.to_string())?;
    crate::output::write_atomic(&out.join("report.json"), &json).map_err(io)?;
    crate::output::write_atomic(&out.join("report.md"), markdown(c, &report).as_bytes()).map_err(io)?;
    Ok(report)
}

/// max over common times of RMS |Δu| / RMS |u_ref| between the run in `dir` and the reference
/// frames `reference` (times with a still reference liquid are skipped).
fn velocity_difference(dir: &Path, reference: &[(f64, std::path::PathBuf)], tol: f64) -> Result<Option<f64>, String> {
    let frames = fields::read_pvd(&dir.join("fluid.pvd"))?;
    let mut worst: Option<f64> = None;
    for (t, a, b) in fields::common_frames(&frames, reference, tol) {
        let d = fields::difference(t, &fields::read_fluid(&a)?, &fields::read_fluid(&b)?)?;
        if d.u_rms_reference > 0.0 {
            let rel = d.u_rms / d.u_rms_reference;
            worst = Some(worst.map_or(rel, |w: f64| w.max(rel)));
        }
    }
    Ok(worst)
}

fn rel_path(dir: &Path, base: &Path) -> String {
    dir.strip_prefix(base).unwrap_or(dir).display().to_string()
}

fn markdown(c: &Comparison, r: &Report) -> String {
    let mut s = String::new();
    let out = &c.opts.out_dir;
    let _ = writeln!(s, "# {}: weakly-compressible (wc) against OpenFOAM\n", r.case);
    let _ = writeln!(
        s,
        "{} particles, {} fluid cells, {} s simulated; {} on {}. Runs: `{}/` (wc, c0 = {} m/s) and `{}/` (OpenFOAM cfddemFoam, PIMPLE, {} rank(s)), each with summary.json, series.csv and a ParaView series (particles.pvd, fluid.pvd).\n",
        r.particles,
        r.cells,
        r.end_time,
        r.date,
        r.machine,
        rel_path(&c.wc.dir, out),
        c.scene.fluid.sound_speed,
        rel_path(&c.openfoam.dir, out),
        c.opts.np
    );
    let _ = writeln!(
        s,
        "Same initial particles on both: {}.\n",
        match r.initial_particles_identical {
            Some(true) => "yes (first frames identical bit for bit)",
            Some(false) => "**no** (the first frames differ)",
            None => "not checked (no VTK frames)",
        }
    );
    let _ = writeln!(
        s,
        "## Results\n\n| figure | wc | OpenFOAM | wc − OpenFOAM |\n|---|---:|---:|---:|"
    );
    for f in &r.figures {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} |",
            f.key,
            num(f.wc),
            num(f.openfoam),
            pct(f.relative_difference)
        );
    }
    if let Some(d) = r.curve_difference {
        let _ = writeln!(
            s,
            "\nThe case's curves over time differ by at most {:.2} % of OpenFOAM's largest value.\n\n![case curves](case_curves.png)",
            100.0 * d
        );
    }
    if let Some(b) = &r.bed {
        let _ = writeln!(
            s,
            "\n## The bed, step by step\n\nEach velocity step's last-quarter means (steps.csv of each run). Over the steps with flow, wc and OpenFOAM differ by at most {:.2} % in pressure drop and {:.2} % in bed height.\n\n| U (m/s) | ΔP wc (Pa) | ΔP OpenFOAM (Pa) | wc − OpenFOAM | bed height wc (mm) | OpenFOAM (mm) | wc − OpenFOAM | ε wc | ε OpenFOAM | buoyant weight / A (Pa) |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
            100.0 * b.pressure_drop_max_difference,
            100.0 * b.bed_height_max_difference
        );
        for q in &b.steps {
            let _ = writeln!(
                s,
                "| {:.4} | {:.2} | {:.2} | {} | {:.2} | {:.2} | {} | {:.4} | {:.4} | {:.2} |",
                q.inlet_velocity,
                q.pressure_drop_wc,
                q.pressure_drop_openfoam,
                pct(Some(q.pressure_drop_difference)),
                1e3 * q.bed_height_wc,
                1e3 * q.bed_height_openfoam,
                pct(Some(q.bed_height_difference)),
                q.bed_void_fraction_wc,
                q.bed_void_fraction_openfoam,
                q.buoyant_weight
            );
        }
        for p in r.plots.iter().filter(|p| p.starts_with("bed_")) {
            let _ = writeln!(s, "\n![{p}]({p})");
        }
    }
    let _ = writeln!(s, "\n## Fields\n");
    if r.field_differences.is_empty() {
        let _ = writeln!(s, "No common fluid frames (VTK output off?).");
    } else {
        let _ = writeln!(
            s,
            "ε is the coupling's (the same code on both), so its difference measures how far the particles moved apart; u is each solver's own.\n\n| t (s) | max \\|Δε\\| | RMS Δε | max \\|Δu\\| (m/s) | RMS \\|Δu\\| (m/s) | RMS \\|u\\| OpenFOAM (m/s) |\n|---:|---:|---:|---:|---:|---:|"
        );
        for d in r.field_differences.iter().filter(|d| r.profile_times.contains(&d.time)) {
            let _ = writeln!(
                s,
                "| {:.4} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} |",
                d.time, d.eps_max_abs, d.eps_rms, d.u_max_abs, d.u_rms, d.u_rms_reference
            );
        }
        for p in &r.plots {
            if p.starts_with("field_") || p.starts_with("profiles_") {
                let _ = writeln!(s, "\n![{p}]({p})");
            }
        }
    }
    let _ = writeln!(
        s,
        "\n## Cost\n\n| back-end | wall (s) | wall / simulated s | DEM (s) | coupling (s) | fluid (s) | fluid solver (s) | pressure equation (s) | fluid steps | max Mach |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for k in &r.cost {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.1} | {:.2} | {:.2} | {:.2} | {} | {} | {} | {} |",
            k.backend,
            k.wall_seconds,
            k.wall_per_simulated_second,
            k.dem_seconds,
            k.coupling_seconds,
            k.fluid_seconds,
            k.fluid_solver_seconds.map_or("–".into(), |x| format!("{x:.2}")),
            k.fluid_pressure_seconds.map_or("–".into(), |x| format!("{x:.2}")),
            k.fluid_steps,
            k.max_mach.map_or("–".into(), |x| format!("{x:.3}")),
        );
    }
    let _ = writeln!(
        s,
        "\nOpenFOAM / wc: fluid part **{:.1}×**, whole run **{:.2}×**. For OpenFOAM, \"fluid\" is cfddem's wall time from sending the exchange to receiving the answer: the solver's own time (its pressure equation's part beside it) plus the exchange and waiting.",
        r.fluid_cost_ratio, r.wall_ratio
    );
    let turns = if r.slices > 1 {
        format!("The runs took turns in {} slices of simulated time, each going on from its checkpoint, so that a change of the host's speed during the study falls on both alike.", r.slices)
    } else {
        "The runs ran one after the other (`--slices 1`): a change of the host's speed between them goes into the ratios.".to_string()
    };
    let _ = writeln!(
        s,
        "\n{turns} Both runs do the same DEM work; its time, OpenFOAM run over wc run, is **{:.2}** (1 means the host ran at the same speed for both).\n\n![cost](cost.png)",
        r.dem_time_ratio
    );
    if !r.sweep.is_empty() {
        let h = r.headline.as_deref().unwrap_or("–");
        let _ = writeln!(
            s,
            "\n## Mach sweep\n\nThe wc back-end at several sound speeds c0, judged on `{h}` against OpenFOAM (tolerance {:.1} %).\n\n| c0 (m/s) | max Mach | max density variation | `{h}` | vs OpenFOAM | curves vs OpenFOAM | u vs OpenFOAM (RMS) | fluid s / simulated s | wall s / simulated s |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
            100.0 * r.tolerance
        );
        for w in &r.sweep {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} |",
                w.sound_speed,
                w.max_mach.map_or("–".into(), |x| format!("{x:.3}")),
                w.max_density_variation
                    .map_or("–".into(), |x| format!("{:.2} %", 100.0 * x)),
                num(w.headline),
                pct(w.relative_difference),
                w.curve_difference.map_or("–".into(), |x| format!("{:.2} %", 100.0 * x)),
                w.velocity_difference
                    .map_or("–".into(), |x| format!("{:.0} %", 100.0 * x)),
                w.fluid_per_simulated_second,
                w.wall_per_simulated_second
            );
        }
        let _ = writeln!(
            s,
            "\n{}",
            match r.cheapest_sound_speed_within_tolerance {
                Some(c0) => format!(
                    "**The cheapest c0 within {:.1} % of OpenFOAM: {c0} m/s.**",
                    100.0 * r.tolerance
                ),
                None => format!(
                    "**No swept c0 is within {:.1} % of OpenFOAM** on `{h}`.",
                    100.0 * r.tolerance
                ),
            }
        );
        for p in ["mach_sweep.png", "mach_sweep_cost.png"] {
            if r.plots.iter().any(|x| x == p) {
                let _ = writeln!(s, "\n![{p}]({p})");
            }
        }
    }
    s
}
