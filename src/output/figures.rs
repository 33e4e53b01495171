//! The case figures of summary.json (cases.md), tracked at every output time:
//! one sphere → its settling velocity; two → the DKT figures; two species of different density →
//! the segregation index. Each also writes its time series as a CSV beside summary.json.

use crate::dem::Particles;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// What the case's particles make worth tracking.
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
                rows,
                ..
            } => {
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

    /// The summary.json figures; writes the series CSV into `dir`.
    pub fn finish(&self, dir: &Path, p: &Particles) -> std::io::Result<BTreeMap<String, Value>> {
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
            }
            Figures::Pair {
                d,
                trailing,
                min_distance,
                kiss_time,
                rows,
            } => {
                write_csv(
                    &dir.join("trajectories.csv"),
                    "time,x0,y0,z0,x1,y1,z1",
                    rows.iter().map(|r| r.to_vec()),
                )?;
                let other = 1 - trailing;
                out.insert("min_distance_over_d".into(), json!(min_distance / d));
                out.insert("kiss_time".into(), json!(kiss_time));
                out.insert("tumbled".into(), json!(p.position[*trailing].z <= p.position[other].z));
            }
            Figures::Segregation { rows, .. } => {
                write_csv(
                    &dir.join("segregation_index.csv"),
                    "time,segregation_index",
                    rows.iter().map(|r| r.to_vec()),
                )?;
                out.insert("segregation_index_final".into(), json!(rows.last().map(|r| r[1])));
            }
        }
        Ok(out)
    }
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
