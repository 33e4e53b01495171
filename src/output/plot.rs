//! PNG line charts of the case figures (settling velocity, DKT trajectories, segregation index),
//! where a person would rather look than read the CSV beside them. Drawn with plotters' bitmap
//! backend and an embedded DejaVu Sans, so no system font or fontconfig is needed.

use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// One curve.
pub struct Line<'a> {
    pub label: &'a str,
    pub points: Vec<(f64, f64)>,
    /// Dashed curves mark references (experiment, analytic), solid ones results.
    pub dashed: bool,
}

pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub lines: Vec<Line<'a>>,
    /// Same scale on both axes (trajectories in a vertical plane).
    pub equal_aspect: bool,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(0, 0, 0),
];

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // Only fails on bytes that are not a font; these are the crate's own DejaVu Sans.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

fn bounds(lines: &[Line]) -> Option<((f64, f64), (f64, f64))> {
    let pts = lines
        .iter()
        .flat_map(|l| l.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let mut b: Option<((f64, f64), (f64, f64))> = None;
    for &(x, y) in pts {
        b = Some(match b {
            None => ((x, x), (y, y)),
            Some(((x0, x1), (y0, y1))) => ((x0.min(x), x1.max(x)), (y0.min(y), y1.max(y))),
        });
    }
    b
}

fn padded((lo, hi): (f64, f64)) -> (f64, f64) {
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        0.5 * lo.abs().max(1e-12)
    };
    (lo - pad, hi + pad)
}

/// Draws the chart into a `width` × `height` PNG at `path`.
pub fn write_png(path: &Path, chart: &Chart, width: u32, height: u32) -> std::io::Result<()> {
    register_font();
    let err = |e: String| std::io::Error::other(format!("plot {}: {e}", path.display()));
    let Some((xr, yr)) = bounds(&chart.lines) else {
        return Err(err("no finite points to plot".into()));
    };
    let (mut xr, mut yr) = (padded(xr), padded(yr));
    if chart.equal_aspect {
        // Widen the narrower range so one metre is as long on both axes (plot area ≈ w-90 × h-90).
        let (pw, ph) = (width.saturating_sub(90) as f64, height.saturating_sub(90) as f64);
        let scale = ((xr.1 - xr.0) / pw).max((yr.1 - yr.0) / ph);
        let (cx, cy) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
        xr = (cx - 0.5 * scale * pw, cx + 0.5 * scale * pw);
        yr = (cy - 0.5 * scale * ph, cy + 0.5 * scale * ph);
    }
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut ctx = ChartBuilder::on(&root)
        .caption(chart.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(|e| err(e.to_string()))?;
    ctx.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, line) in chart.lines.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let style = colour.stroke_width(2);
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let series = if line.dashed {
            ctx.draw_series(DashedLineSeries::new(pts, 8, 5, style))
        } else {
            ctx.draw_series(LineSeries::new(pts, style))
        }
        .map_err(|e| err(e.to_string()))?;
        series
            .label(line.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    ctx.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    root.present().map_err(|e| err(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_png_with_the_curves() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.png");
        let chart = Chart {
            title: "test",
            x_label: "t (s)",
            y_label: "v (m/s)",
            lines: vec![
                Line {
                    label: "v",
                    points: (0..50).map(|i| (i as f64 * 0.01, (i as f64 * 0.1).sin())).collect(),
                    dashed: false,
                },
                Line {
                    label: "ref",
                    points: vec![(0.0, 0.5), (0.49, 0.5)],
                    dashed: true,
                },
            ],
            equal_aspect: false,
        };
        write_png(&path, &chart, 640, 400).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        // Lines drawn: the image is far from blank (a blank 640×400 PNG compresses to < 2 kB).
        assert!(bytes.len() > 5000, "PNG only {} bytes", bytes.len());
    }

    #[test]
    fn refuses_a_chart_with_nothing_to_draw() {
        let dir = tempfile::tempdir().unwrap();
        let chart = Chart {
            title: "empty",
            x_label: "x",
            y_label: "y",
            lines: vec![Line {
                label: "nan",
                points: vec![(f64::NAN, 1.0)],
                dashed: false,
            }],
            equal_aspect: false,
        };
        assert!(write_png(&dir.path().join("e.png"), &chart, 100, 100).is_err());
    }
}
