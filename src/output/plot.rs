//! PNG line charts (and stacked bar charts of costs) of the case figures (settling velocity, DKT trajectories, segregation index),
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
    /// Circles at the points: few measured points (a sweep) rather than a time series.
    pub markers: bool,
}

pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub lines: Vec<Line<'a>>,
    /// Same scale on both axes (trajectories in a vertical plane).
    pub equal_aspect: bool,
    /// Lines come in pairs (a result and its reference) that share a colour.
    pub paired_colours: bool,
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
        let slot = if chart.paired_colours { k / 2 } else { k };
        let colour = COLOURS[slot % COLOURS.len()];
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
        if line.markers {
            let pts = line
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite());
            ctx.draw_series(pts.map(|p| Circle::new(p, 4, colour.filled())))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    legend(&mut ctx, err)?;
    root.present().map_err(|e| err(e.to_string()))
}

fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    ctx: &mut ChartContext<'a, DB, CT>,
    err: impl Fn(String) -> std::io::Error,
) -> std::io::Result<()> {
    ctx.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(e.to_string()))
}

/// Stacked bars: one bar per group, each split into the named parts (the same parts, in the
/// same order, for every group), e.g. the cost of a run split into DEM, coupling and fluid.
pub struct Bars<'a> {
    pub title: &'a str,
    pub y_label: &'a str,
    pub parts: Vec<&'a str>,
    /// (group label, one value per part).
    pub groups: Vec<(String, Vec<f64>)>,
}

pub fn write_bars_png(path: &Path, bars: &Bars, width: u32, height: u32) -> std::io::Result<()> {
    register_font();
    let err = |e: String| std::io::Error::other(format!("plot {}: {e}", path.display()));
    let top = bars
        .groups
        .iter()
        .map(|(_, v)| v.iter().filter(|x| x.is_finite()).sum::<f64>())
        .fold(0.0, f64::max);
    if bars.groups.is_empty() || top <= 0.0 {
        return Err(err("no positive values to plot".into()));
    }
    let n = bars.groups.len();
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let mut ctx = ChartBuilder::on(&root)
        .caption(bars.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..n as f64, 0.0..1.25 * top)
        .map_err(|e| err(e.to_string()))?;
    let names: Vec<String> = bars.groups.iter().map(|g| g.0.clone()).collect();
    ctx.configure_mesh()
        .disable_x_mesh()
        .x_labels(n.max(2) * 2 + 1)
        .x_label_formatter(&|x| {
            let i = (x - 0.5).round();
            if (x - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                names[i as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc(bars.y_label)
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    for (k, part) in bars.parts.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let rects = bars.groups.iter().enumerate().map(|(i, (_, v))| {
            let below: f64 = v[..k].iter().filter(|x| x.is_finite()).sum();
            let h = v.get(k).copied().filter(|x| x.is_finite()).unwrap_or(0.0);
            Rectangle::new([(i as f64 + 0.2, below), (i as f64 + 0.8, below + h)], colour.filled())
        });
        ctx.draw_series(rects)
            .map_err(|e| err(e.to_string()))?
            .label(*part)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], colour.filled()));
    }
    legend(&mut ctx, err)?;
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
                    markers: false,
                },
                Line {
                    label: "ref",
                    points: vec![(0.0, 0.5), (0.49, 0.5)],
                    dashed: true,
                    markers: false,
                },
            ],
            equal_aspect: false,
            paired_colours: false,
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
                markers: false,
            }],
            equal_aspect: false,
            paired_colours: false,
        };
        assert!(write_png(&dir.path().join("e.png"), &chart, 100, 100).is_err());
    }
}
