//! The case figures of summary.json (docs/cases.md), tracked at every output time:
//! one sphere → its settling velocity; two → the DKT figures; two species of different density →
//! the segregation index. Each also writes its time series as a CSV beside summary.json and as a
//! PNG plot.

use super::plot::{write_png, Chart, Line};
use crate::dem::Particles;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// What the case's particles make worth tracking. Serialisable: a checkpoint keeps the recorder,
/// so that the figures of a restarted run cover all of it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub enum Figures {
    None,
    Settling {
        largest_speed: f64,
        rows: Vec<[f64; 3]>,
    },
    Pair {
        d: f64,
        trailing: usize,
        min_distance: f64,
        kiss_time: Option<f64>,
        /// The box bottom, for heights above the floor.
        z0: f64,
        rows: Vec<[f64; 7]>,
    },
    Segregation {
        heavy: u16,
        light: u16,
        rows: Vec<[f64; 2]>,
    },
}

/// S = 2 (z̄_light − z̄_heavy) / (z̄_light + z̄_heavy), z measured from `z0` (the box bottom).
pub fn segregation_index(p: &Particles, heavy: u16, light: u16, z0: f64) -> f64 {
    let mean = |m: u16| {
        let (s, n) = (0..p.len())
            .filter(|&i| p.material[i] == m)
            .fold((0.0, 0usize), |(s, n), i| (s + p.position[i].z - z0, n + 1));
        s / n.max(1) as f64
    };
    let (zl, zh) = (mean(light), mean(heavy));
    2.0 * (zl - zh) / (zl + zh)
}

impl Figures {
    pub fn for_particles(p: &Particles, densities: &[f64]) -> Self {
        match p.len() {
            1 => Figures::Settling {
                largest_speed: 0.0,
                rows: Vec::new(),
            },
            2 => {
                let trailing = if p.position[0].z >= p.position[1].z { 0 } else { 1 };
                Figures::Pair {
                    d: p.radius[0] + p.radius[1],
                    trailing,
                    min_distance: f64::INFINITY,
                    kiss_time: None,
                    z0: 0.0,
                    rows: Vec::new(),
                }
            }
            _ => {
                let mut mats: Vec<u16> = p.material.clone();
                mats.sort_unstable();
                mats.dedup();
                if mats.len() == 2 && densities[mats[0] as usize] != densities[mats[1] as usize] {
                    let (a, b) = (mats[0], mats[1]);
                    let (heavy, light) = if densities[a as usize] > densities[b as usize] {
                        (a, b)
                    } else {
                        (b, a)
                    };
                    Figures::Segregation {
                        heavy,
                        light,
                        rows: Vec::new(),
                    }
                } else {
                    Figures::None
                }
            }
        }
    }

    pub fn record(&mut self, time: f64, p: &Particles, z0: f64) {
        match self {
            Figures::None => {}
            Figures::Settling { largest_speed, rows } => {
                let v = -p.velocity[0].z;
                *largest_speed = largest_speed.max(v);
                rows.push([time, p.position[0].z - z0, v]);
            }
            Figures::Pair {
                d,
                min_distance,
                kiss_time,
                z0: floor,
                rows,
                ..
            } => {
                *floor = z0;
                let dist = (p.position[0] - p.position[1]).norm();
                *min_distance = min_distance.min(dist);
                if kiss_time.is_none() && dist <= 1.1 * *d {
                    *kiss_time = Some(time);
                }
                let (a, b) = (p.position[0], p.position[1]);
                rows.push([time, a.x, a.y, a.z, b.x, b.y, b.z]);
            }
            Figures::Segregation { heavy, light, rows } => rows.push([time, segregation_index(p, *heavy, *light, z0)]),
        }
    }

    /// The summary.json figures; writes the series CSV and its PNG into `dir`. `reference_velocity`
    /// (the experiment's u∞, when the case gives it) is marked on the settling plot.
    pub fn finish(
        &self,
        dir: &Path,
        p: &Particles,
        reference_velocity: Option<f64>,
    ) -> std::io::Result<BTreeMap<String, Value>> {
        let mut out = BTreeMap::new();
        match self {
            Figures::None => {}
            Figures::Settling { largest_speed, rows } => {
                write_csv(
                    &dir.join("settling.csv"),
                    "time,height,settling_velocity",
                    rows.iter().map(|r| r.to_vec()),
                )?;
                out.insert("terminal_velocity".into(), json!(largest_speed));
                let mut lines = vec![Line {
                    label: "cfddem",
                    points: rows.iter().map(|r| (r[0], r[2])).collect(),
                    dashed: false,
                    markers: false,
                }];
                if let (Some(u), Some(last)) = (reference_velocity, rows.last()) {
                    lines.push(Line {
                        label: "experiment u∞",
                        points: vec![(0.0, u), (last[0], u)],
                        dashed: true,
                        markers: false,
                    });
                }
                plot_if_any(
                    &dir.join("settling.png"),
                    rows.len(),
                    Chart {
                        title: "Settling velocity",
                        x_label: "t (s)",
                        y_label: "settling velocity (m/s)",
                        lines,
                        equal_aspect: false,
                        paired_colours: false,
                    },
                )?;
            }
            Figures::Pair {
                d,
                trailing,
                min_distance,
                kiss_time,
                z0,
                rows,
            } => {
                write_csv(
                    &dir.join("trajectories.csv"),
                    "time,x0,y0,z0,x1,y1,z1",
                    rows.iter().map(|r| r.to_vec()),
                )?;
                let other = 1 - trailing;
                // "Level" allows a tenth of a diameter: two spheres side by side on a floor or in
                // a tumbling pair are never level to round-off.
                let level = |zt: f64, zo: f64| zt <= zo + LEVEL_TOLERANCE * d;
                let (zt, zo) = (3 + 3 * trailing, 3 + 3 * other);
                // Height of the lower centre above where it would rest on the floor, in d: tells a
                // kiss or a tumble in free liquid from one the floor caused.
                let floor = z0 + p.radius[0].min(p.radius[1]);
                let height = |r: &[f64; 7]| (r[zt].min(r[zo]) - floor) / d;
                let kiss_row = kiss_time.and_then(|t| rows.iter().find(|r| r[0] >= t));
                let tumble_row = rows.iter().find(|r| level(r[zt], r[zo]));
                out.insert("min_distance_over_d".into(), json!(min_distance / d));
                out.insert("kiss_time".into(), json!(kiss_time));
                out.insert("kiss_height_over_d".into(), json!(kiss_row.map(height)));
                out.insert(
                    "tumbled".into(),
                    json!(level(p.position[*trailing].z, p.position[other].z)),
                );
                out.insert("tumble_time".into(), json!(tumble_row.map(|r| r[0])));
                out.insert("tumble_height_over_d".into(), json!(tumble_row.map(height)));
                let sphere = |k: usize| if k == *trailing { "trailing" } else { "leading" };
                let chart = |title, x_label, x: usize, equal_aspect| Chart {
                    title,
                    x_label,
                    y_label: "z (m)",
                    lines: (0..2)
                        .map(|k| Line {
                            label: sphere(k),
                            points: rows
                                .iter()
                                .map(|r| (if x == 0 { r[0] } else { r[x + 3 * k] }, r[3 + 3 * k]))
                                .collect(),
                            dashed: false,
                            markers: false,
                        })
                        .collect(),
                    equal_aspect,
                    paired_colours: false,
                };
                plot_if_any(
                    &dir.join("trajectories.png"),
                    rows.len(),
                    chart("DKT: heights of the sphere centres", "t (s)", 0, false),
                )?;
                plot_if_any(
                    &dir.join("trajectories_xz.png"),
                    rows.len(),
                    chart("DKT: paths in the x-z plane", "x (m)", 1, true),
                )?;
            }
            Figures::Segregation { rows, .. } => {
                write_csv(
                    &dir.join("segregation_index.csv"),
                    "time,segregation_index",
                    rows.iter().map(|r| r.to_vec()),
                )?;
                out.insert("segregation_index_final".into(), json!(rows.last().map(|r| r[1])));
                plot_if_any(
                    &dir.join("segregation_index.png"),
                    rows.len(),
                    Chart {
                        title: "Segregation index",
                        x_label: "t (s)",
                        y_label: "S = 2 (z_light - z_heavy) / (z_light + z_heavy)",
                        lines: vec![Line {
                            label: "cfddem",
                            points: rows.iter().map(|r| (r[0], r[1])).collect(),
                            dashed: false,
                            markers: false,
                        }],
                        equal_aspect: false,
                        paired_colours: false,
                    },
                )?;
            }
        }
        Ok(out)
    }
}

/// A pair is level when the trailing centre is at most this many diameters above the other.
const LEVEL_TOLERANCE: f64 = 0.1;

/// A plot needs two points in time; a run shorter than one output interval has none to show.
fn plot_if_any(path: &Path, rows: usize, chart: Chart) -> std::io::Result<()> {
    if rows < 2 {
        return Ok(());
    }
    write_png(path, &chart, 800, 500)
}

fn write_csv(path: &Path, header: &str, rows: impl Iterator<Item = Vec<f64>>) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "{header}")?;
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v:.9e}")).collect();
        writeln!(f, "{}", line.join(","))?;
    }
    f.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::Vec3;

    #[test]
    fn segregation_index_is_zero_mixed_and_one_for_two_layers() {
        let mut p = Particles::default();
        // Mixed: both species at heights 1 and 3.
        for (z, m) in [(1.0, 0), (3.0, 0), (1.0, 1), (3.0, 1)] {
            p.push(Vec3::new(0.0, 0.0, z), Vec3::zeros(), Vec3::zeros(), 0.1, 1000.0, m);
        }
        assert_eq!(segregation_index(&p, 0, 1, 0.0), 0.0);
        // Two equal layers over [0, 2] and [2, 4]: heavy mean 1, light mean 3 → S = 2·2/4 = 1.
        let mut q = Particles::default();
        for (z, m) in [(0.5, 0), (1.5, 0), (2.5, 1), (3.5, 1)] {
            q.push(Vec3::new(0.0, 0.0, z), Vec3::zeros(), Vec3::zeros(), 0.1, 1000.0, m);
        }
        assert!((segregation_index(&q, 0, 1, 0.0) - 1.0).abs() < 1e-15);
    }
}
