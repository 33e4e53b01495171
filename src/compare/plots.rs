//! The report's PNGs: the case's curves on both back-ends, the field differences over time,
//! the ε and u_z profiles at chosen times, the cost split and the Mach sweep.

use super::curves::CaseCurves;
use super::fields::FieldDifference;
use crate::output::plot::{write_bars_png, write_png, Bars, Chart, Line};
use std::path::Path;

const W: u32 = 900;
const H: u32 = 560;

fn line(label: &str, points: Vec<(f64, f64)>, dashed: bool, markers: bool) -> Line<'_> {
    Line {
        label,
        points,
        dashed,
        markers,
    }
}

/// wc solid, OpenFOAM dashed, curve by curve.
pub fn case_curves(path: &Path, wc: &CaseCurves, of: &CaseCurves) -> std::io::Result<()> {
    let labels: Vec<(String, String)> = wc
        .curves
        .iter()
        .map(|c| (format!("{} (wc)", c.name), format!("{} (OpenFOAM)", c.name)))
        .collect();
    let mut lines = Vec::new();
    for (k, (a, b)) in wc.curves.iter().zip(&of.curves).enumerate() {
        lines.push(line(&labels[k].0, a.points.clone(), false, false));
        lines.push(line(&labels[k].1, b.points.clone(), true, false));
    }
    let title = format!("{}: wc (solid) and OpenFOAM (dashed)", wc.title);
    write_png(
        path,
        &Chart {
            title: &title,
            x_label: "t (s)",
            y_label: wc.y_label,
            lines,
            equal_aspect: false,
            paired_colours: wc.curves.len() > 1,
        },
        W,
        H,
    )
}

pub fn field_differences(path: &Path, d: &[FieldDifference]) -> std::io::Result<()> {
    let rel = |x: &FieldDifference| {
        if x.u_rms_reference > 0.0 {
            x.u_rms / x.u_rms_reference
        } else {
            f64::NAN
        }
    };
    write_png(
        path,
        &Chart {
            title: "Field differences wc − OpenFOAM",
            x_label: "t (s)",
            y_label: "difference (dimensionless)",
            lines: vec![
                line(
                    "max |Δε|",
                    d.iter().map(|x| (x.time, x.eps_max_abs)).collect(),
                    false,
                    true,
                ),
                line("RMS Δε", d.iter().map(|x| (x.time, x.eps_rms)).collect(), false, true),
                line(
                    "RMS |Δu| / RMS |u_OpenFOAM|",
                    d.iter().map(|x| (x.time, rel(x))).collect(),
                    false,
                    true,
                ),
            ],
            equal_aspect: false,
            paired_colours: false,
        },
        W,
        H,
    )
}

/// Vertical profiles (quantity on x, height on y) at the chosen times: wc solid, OpenFOAM dashed.
pub fn profiles(
    path: &Path,
    title: &str,
    quantity: &str,
    series: &[(f64, Vec<(f64, f64)>, Vec<(f64, f64)>)],
) -> std::io::Result<()> {
    let labels: Vec<(String, String)> = series
        .iter()
        .map(|(t, _, _)| (format!("wc t = {t:.3} s"), format!("OpenFOAM t = {t:.3} s")))
        .collect();
    let mut lines = Vec::new();
    for (k, (_, a, b)) in series.iter().enumerate() {
        lines.push(line(&labels[k].0, a.clone(), false, false));
        lines.push(line(&labels[k].1, b.clone(), true, false));
    }
    write_png(
        path,
        &Chart {
            title,
            x_label: quantity,
            y_label: "z (m)",
            lines,
            equal_aspect: false,
            paired_colours: true,
        },
        W,
        H,
    )
}

/// Seconds per simulated second, split: (label, [DEM, coupling, fluid solve, pressure solve,
/// exchange and waiting]).
pub fn cost(path: &Path, groups: Vec<(String, Vec<f64>)>) -> std::io::Result<()> {
    write_bars_png(
        path,
        &Bars {
            title: "Cost: wall seconds per simulated second",
            y_label: "s / simulated s",
            parts: vec![
                "DEM",
                "coupling (ε, forces)",
                "fluid solve",
                "fluid: pressure equation",
                "fluid: exchange + waiting",
            ],
            groups,
        },
        W,
        H,
    )
}

/// The wc result against c0 with OpenFOAM's value and the tolerance band.
pub fn sweep_result(
    path: &Path,
    figure: &str,
    points: Vec<(f64, f64)>,
    reference: f64,
    tolerance: f64,
) -> std::io::Result<()> {
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let band = |f: f64| vec![(lo, reference * f), (hi, reference * f)];
    let upper = format!("OpenFOAM + {:.1} %", 100.0 * tolerance);
    let lower = format!("OpenFOAM − {:.1} %", 100.0 * tolerance);
    let title = format!("Mach sweep: {figure} of the wc method against c0");
    write_png(
        path,
        &Chart {
            title: &title,
            x_label: "sound speed c0 (m/s)",
            y_label: figure,
            lines: vec![
                line("wc", points, false, true),
                line("OpenFOAM", band(1.0), true, false),
                line(&upper, band(1.0 + tolerance), true, false),
                line(&lower, band(1.0 - tolerance), true, false),
            ],
            equal_aspect: false,
            paired_colours: false,
        },
        W,
        H,
    )
}

pub fn sweep_cost(path: &Path, fluid: Vec<(f64, f64)>, wall: Vec<(f64, f64)>, of: (f64, f64)) -> std::io::Result<()> {
    let (lo, hi) = fluid
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    write_png(
        path,
        &Chart {
            title: "Mach sweep: cost against c0",
            x_label: "sound speed c0 (m/s)",
            y_label: "wall s / simulated s",
            lines: vec![
                line("wc fluid", fluid, false, true),
                line("wc whole run", wall, false, true),
                line("OpenFOAM fluid", vec![(lo, of.0), (hi, of.0)], true, false),
                line("OpenFOAM whole run", vec![(lo, of.1), (hi, of.1)], true, false),
            ],
            equal_aspect: false,
            paired_colours: false,
        },
        W,
        H,
    )
}
