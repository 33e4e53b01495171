//! The case's figures over time, read back from the CSV a run writes beside summary.json
//! (output/figures.rs): the settling velocity of one sphere, the heights of a DKT pair, or the
//! segregation index.

use std::path::Path;

/// One named curve y(t).
#[derive(Clone, Debug)]
pub struct Curve {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// What the case tracks, with its curves and the unit of y for the plots.
#[derive(Clone, Debug)]
pub struct CaseCurves {
    pub title: &'static str,
    pub y_label: &'static str,
    pub curves: Vec<Curve>,
}

/// The numeric rows of a CSV file with one header line.
pub fn read_csv(path: &Path) -> Result<Vec<Vec<f64>>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<Vec<_>, _>>()
                .map_err(|_| format!("{}: a row that is not numbers: {l}", path.display()))
        })
        .collect()
}

fn column(rows: &[Vec<f64>], x: usize, y: usize) -> Vec<(f64, f64)> {
    rows.iter()
        .filter(|r| r.len() > x.max(y))
        .map(|r| (r[x], r[y]))
        .collect()
}

/// The curves of the run in `dir`, or None when the case tracks none (e.g. a plain bed).
pub fn read(dir: &Path) -> Result<Option<CaseCurves>, String> {
    let settling = dir.join("settling.csv");
    let pair = dir.join("trajectories.csv");
    let segregation = dir.join("segregation_index.csv");
    if settling.exists() {
        let rows = read_csv(&settling)?;
        return Ok(Some(CaseCurves {
            title: "Settling velocity",
            y_label: "settling velocity (m/s)",
            curves: vec![Curve {
                name: "settling velocity".into(),
                points: column(&rows, 0, 2),
            }],
        }));
    }
    if pair.exists() {
        let rows = read_csv(&pair)?;
        return Ok(Some(CaseCurves {
            title: "DKT: heights of the sphere centres",
            y_label: "z (m)",
            curves: vec![
                Curve {
                    name: "sphere 0".into(),
                    points: column(&rows, 0, 3),
                },
                Curve {
                    name: "sphere 1".into(),
                    points: column(&rows, 0, 6),
                },
            ],
        }));
    }
    if segregation.exists() {
        let rows = read_csv(&segregation)?;
        return Ok(Some(CaseCurves {
            title: "Segregation index",
            y_label: "S",
            curves: vec![Curve {
                name: "segregation index".into(),
                points: column(&rows, 0, 1),
            }],
        }));
    }
    Ok(None)
}

/// b(t) by linear interpolation (held constant outside its range).
fn at(b: &[(f64, f64)], t: f64) -> f64 {
    match b.iter().position(|p| p.0 >= t) {
        None => b.last().map_or(f64::NAN, |p| p.1),
        Some(0) => b[0].1,
        Some(i) => {
            let (p, q) = (b[i - 1], b[i]);
            p.1 + (q.1 - p.1) * (t - p.0) / (q.0 - p.0)
        }
    }
}

/// The largest |a(t) − b(t)| over a's times, divided by the largest |b|: "the curves are within
/// x %" reads this number.
pub fn max_relative_difference(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    let scale = b.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    if b.is_empty() || scale == 0.0 {
        return f64::NAN;
    }
    a.iter().map(|&(t, y)| (y - at(b, t)).abs()).fold(0.0, f64::max) / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_difference_of_two_curves() {
        let b = vec![(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)];
        // a is 5 % of max|b| = 2 above b at t = 1.5 (b interpolated to 1.5).
        let a = vec![(0.0, 0.0), (1.5, 1.6), (2.0, 2.0)];
        assert!((max_relative_difference(&a, &b) - 0.05).abs() < 1e-12);
        assert_eq!(max_relative_difference(&b, &b), 0.0);
        assert!(max_relative_difference(&a, &[]).is_nan());
    }

    #[test]
    fn reads_the_segregation_csv() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("segregation_index.csv"),
            "time,segregation_index\n0.0,0.01\n0.5,0.2\n",
        )
        .unwrap();
        let c = read(dir.path()).unwrap().unwrap();
        assert_eq!(c.curves[0].points, vec![(0.0, 0.01), (0.5, 0.2)]);
        assert!(read(tempfile::tempdir().unwrap().path()).unwrap().is_none());
    }
}
