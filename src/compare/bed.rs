//! A bed case on both back-ends (docs/beds.md): each velocity step's pressure drop, bed height
//! and bed void fraction side by side from the runs' `steps.csv`, and ΔP(t) and bed height(t)
//! from their `bed_series.csv`. The steps' last-quarter means are what the comparison judges:
//! a fluidised bed's instantaneous figures fluctuate chaotically and differ sample by sample on
//! any two solvers, while their step means are the bed's state.

use crate::output::bed::read_steps_csv;
use crate::output::plot::{write_png, Chart, Line};
use serde::Serialize;
use std::path::Path;

/// One velocity step on both back-ends.
#[derive(Clone, Debug, Serialize)]
pub struct StepRow {
    pub inlet_velocity: f64,
    pub pressure_drop_wc: f64,
    pub pressure_drop_openfoam: f64,
    /// wc / OpenFOAM − 1.
    pub pressure_drop_difference: f64,
    pub bed_height_wc: f64,
    pub bed_height_openfoam: f64,
    pub bed_height_difference: f64,
    pub bed_void_fraction_wc: f64,
    pub bed_void_fraction_openfoam: f64,
    pub buoyant_weight: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct BedComparison {
    pub steps: Vec<StepRow>,
    /// The largest |difference| over the steps with flow (U > 0): at rest ΔP is zero on both.
    pub pressure_drop_max_difference: f64,
    pub bed_height_max_difference: f64,
}

/// bed_series.csv: time, inlet velocity, pressure drop, bed height, bed ε, buoyant weight.
fn read_series(path: &Path) -> Result<Vec<Vec<f64>>, String> {
    let rows = super::curves::read_csv(path)?;
    match rows.iter().find(|r| r.len() != 6) {
        Some(r) => Err(format!("{}: a row of {} numbers, not six", path.display(), r.len())),
        None => Ok(rows),
    }
}

/// The comparison of two bed runs, or None when either run has no `steps.csv` (not a bed case).
/// Writes `bed_pressure_drop.png` and `bed_height.png` into `out`; returns the plots written.
pub fn compare(wc: &Path, of: &Path, out: &Path) -> Result<Option<(BedComparison, Vec<String>)>, String> {
    let (sw, so) = (wc.join("steps.csv"), of.join("steps.csv"));
    if !sw.exists() || !so.exists() {
        return Ok(None);
    }
    let (a, b) = (read_steps_csv(&sw)?, read_steps_csv(&so)?);
    let rel = |x: f64, y: f64| if y != 0.0 { x / y - 1.0 } else { f64::NAN };
    let steps: Vec<StepRow> = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.samples > 0 && y.samples > 0)
        .map(|(x, y)| StepRow {
            inlet_velocity: x.inlet_velocity,
            pressure_drop_wc: x.pressure_drop,
            pressure_drop_openfoam: y.pressure_drop,
            pressure_drop_difference: rel(x.pressure_drop, y.pressure_drop),
            bed_height_wc: x.bed_height,
            bed_height_openfoam: y.bed_height,
            bed_height_difference: rel(x.bed_height, y.bed_height),
            bed_void_fraction_wc: x.bed_void_fraction,
            bed_void_fraction_openfoam: y.bed_void_fraction,
            buoyant_weight: y.buoyant_weight,
        })
        .collect();
    let largest = |f: fn(&StepRow) -> f64| {
        steps
            .iter()
            .filter(|s| s.inlet_velocity > 0.0)
            .map(|s| f(s).abs())
            .fold(0.0, f64::max)
    };
    let comparison = BedComparison {
        pressure_drop_max_difference: largest(|s| s.pressure_drop_difference),
        bed_height_max_difference: largest(|s| s.bed_height_difference),
        steps,
    };
    let mut plots = Vec::new();
    let (rw, ro) = (
        read_series(&wc.join("bed_series.csv")),
        read_series(&of.join("bed_series.csv")),
    );
    if let (Ok(rw), Ok(ro)) = (rw, ro) {
        for (file, title, y_label, column) in [
            (
                "bed_pressure_drop.png",
                "Bed pressure drop: wc (solid) and OpenFOAM (dashed)",
                "pressure drop (Pa)",
                2,
            ),
            (
                "bed_height.png",
                "Bed height: wc (solid) and OpenFOAM (dashed)",
                "bed height (m)",
                3,
            ),
        ] {
            let curve = |r: &[Vec<f64>]| r.iter().map(|x| (x[0], x[column])).collect::<Vec<_>>();
            let line = |label, points, dashed| Line {
                label,
                points,
                dashed,
                markers: false,
            };
            let mut lines = vec![line("wc", curve(&rw), false), line("OpenFOAM", curve(&ro), true)];
            if column == 2 {
                lines.push(line(
                    "buoyant weight / A",
                    rw.iter().map(|x| (x[0], x[5])).collect(),
                    true,
                ));
            }
            write_png(
                &out.join(file),
                &Chart {
                    title,
                    x_label: "t (s)",
                    y_label,
                    lines,
                    equal_aspect: false,
                    paired_colours: false,
                },
                900,
                560,
            )
            .map_err(|e| format!("{}: {e}", out.join(file).display()))?;
            plots.push(file.to_string());
        }
    }
    Ok(Some((comparison, plots)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::bed::step_figures::write_steps_csv;
    use crate::output::bed::StepFigures;

    #[test]
    fn steps_compare_by_their_means_and_rest_does_not_count() {
        let dir = std::env::temp_dir().join(format!("cfddem-bed-compare-{}", std::process::id()));
        let (wc, of) = (dir.join("wc"), dir.join("of"));
        std::fs::create_dir_all(&wc).unwrap();
        std::fs::create_dir_all(&of).unwrap();
        let step = |u: f64, dp: f64, h: f64| StepFigures {
            inlet_velocity: u,
            pressure_drop: dp,
            bed_height: h,
            bed_void_fraction: 0.5,
            buoyant_weight: 100.0,
            samples: 4,
            ..Default::default()
        };
        write_steps_csv(
            &wc.join("steps.csv"),
            &[step(0.0, 0.01, 0.01), step(0.02, 102.0, 0.0099)],
        )
        .unwrap();
        write_steps_csv(&of.join("steps.csv"), &[step(0.0, 0.02, 0.01), step(0.02, 100.0, 0.01)]).unwrap();
        let (c, plots) = compare(&wc, &of, &dir).unwrap().unwrap();
        assert!(plots.is_empty(), "no bed_series.csv, no plots");
        assert_eq!(c.steps.len(), 2);
        assert!((c.pressure_drop_max_difference - 0.02).abs() < 1e-12);
        assert!((c.bed_height_max_difference - 0.01).abs() < 1e-12);
        assert!(compare(&wc, &dir.join("none"), &dir).unwrap().is_none());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
