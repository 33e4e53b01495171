//! The bed recorder: at every output time of a run whose column has a velocity inlet, the bed
//! figures and the excess-pressure profile are sampled and summed into the velocity step the
//! time falls in (its last quarter); at the end it writes `steps.csv`, `profiles.csv`,
//! `bed_series.csv`, the plots and, for a defluidisation sweep, `bed_evaluation.json`.
//! Serialisable: a checkpoint keeps it, so the figures of a restarted run cover all of it.

use super::ergun::{ergun_gradient, evaluate, BedEvaluation, BedProperties};
use super::expansion::{evaluate_expansion, ExpansionEvaluation};
use super::height::{bed_height, BED_VOLUME_FRACTION};
use super::pressure_drop::{excess_profile, pressure_drop};
use super::step_figures::{write_steps_csv, StepFigures};
use super::steps::{velocity_steps, VelocityStep};
use super::void_fraction::bed_void_fraction;
use crate::dem::Particles;
use crate::fluid::{FluidSolver, VelocitySchedule};
use crate::output::plot::{write_png, Chart, Line};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::io::Write;
use std::path::Path;

/// The column as the bed figures see it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedColumn {
    /// The column's axis and whether the inlet (the distributor) is its upper face.
    pub axis: usize,
    pub inlet_upper: bool,
    /// Coordinate of the inlet face along the axis, and the column's length and cross-section.
    pub inlet: f64,
    pub length: f64,
    pub area: f64,
    /// 4 A / perimeter: D of Richardson-Zaki's wall term (the side of a square column); zero in
    /// a checkpoint written before it was kept, read as √A.
    #[serde(default)]
    pub hydraulic_diameter: f64,
    /// The inlet's superficial velocity into the column (m/s) in time.
    pub schedule: VelocitySchedule,
    pub fluid_density: f64,
    pub viscosity: f64,
    /// |g|, m/s².
    pub gravity: f64,
}

/// What one sample measured, in `StepFigures` order, with the profile's excess pressures.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Sums {
    samples: u64,
    values: [f64; 7],
    profile: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BedRecorder {
    column: BedColumn,
    steps: Vec<VelocityStep>,
    sums: Vec<Sums>,
    /// Heights of the profile's layer centres above the inlet.
    heights: Vec<f64>,
    /// (t, U, ΔP, bed height, bed ε, buoyant weight) at every sample.
    series: Vec<[f64; 6]>,
}

impl BedRecorder {
    /// A recorder for a run ending at `end`.
    pub fn new(column: BedColumn, end: f64) -> Self {
        let rows = &column.schedule.rows;
        let steps = velocity_steps(rows, column.schedule.linear, end);
        BedRecorder {
            sums: vec![Sums::default(); steps.len()],
            steps,
            heights: Vec::new(),
            series: Vec::new(),
            column,
        }
    }

    /// Whether a sample at time `t` counts for a step's means (it lies in a step's last quarter).
    pub fn averaging(&self, t: f64) -> bool {
        let n = self.steps.len();
        (0..n).any(|k| self.steps[k].averages(t, k + 1 == n))
    }

    /// Samples the bed at time `t`: the particles, the fluid and its void fraction `eps` (cells).
    /// Every call counts for the step means; `series_row` also writes the sample to
    /// bed_series.csv (at output times, while the means take every exchange of the last quarter:
    /// a fluidised bed's pressure drop fluctuates faster than the output frames follow).
    pub fn record(&mut self, t: f64, p: &Particles, fluid: &dyn FluidSolver, eps: &[f64], series_row: bool) {
        let c = &self.column;
        let Some(rest) = fluid.rest_pressure() else {
            return;
        };
        let sign = if c.inlet_upper { -1.0 } else { 1.0 };
        let above: Vec<f64> = p.position.iter().map(|x| sign * (x[c.axis] - c.inlet)).collect();
        let h = bed_height(&above, &p.radius, BED_VOLUME_FRACTION);
        let volumes: Vec<f64> = p.radius.iter().map(|r| 4.0 / 3.0 * PI * r * r * r).collect();
        let v_p: f64 = volumes.iter().sum();
        let weight = (0..p.len())
            .map(|i| (p.mass[i] - c.fluid_density * volumes[i]) * c.gravity)
            .sum::<f64>()
            / c.area;
        let mesh = fluid.mesh();
        let profile = excess_profile(mesh, fluid.pressure(), &rest, c.axis, c.inlet_upper);
        let dp = pressure_drop(&profile, c.length);
        let (mut flux, mut volume) = (0.0, 0.0);
        for (k, u) in fluid.velocity().iter().enumerate() {
            let v = mesh.volume(k);
            flux += eps.get(k).copied().unwrap_or(1.0) * sign * u[c.axis] * v;
            volume += v;
        }
        let u_in = c.schedule.at(t);
        let values = [
            u_in,
            dp,
            h,
            bed_void_fraction(v_p, c.area, h),
            p.len() as f64,
            flux / volume,
            weight,
        ];
        if series_row {
            self.series.push([t, u_in, dp, h, values[3], weight]);
        }
        if self.heights.is_empty() {
            self.heights = profile.iter().map(|q| q.0).collect();
        }
        let n = self.steps.len();
        let Some(k) = (0..n).find(|&k| self.steps[k].averages(t, k + 1 == n)) else {
            return;
        };
        let s = &mut self.sums[k];
        s.samples += 1;
        s.values.iter_mut().zip(values).for_each(|(a, v)| *a += v);
        s.profile.resize(profile.len(), 0.0);
        s.profile.iter_mut().zip(&profile).for_each(|(a, q)| *a += q.1);
    }

    /// Each step's averages (steps without samples have zeros and `samples` 0).
    pub fn step_figures(&self) -> Vec<StepFigures> {
        self.steps
            .iter()
            .zip(&self.sums)
            .map(|(st, s)| {
                let m = |k: usize| s.values[k] / s.samples.max(1) as f64;
                StepFigures {
                    start: st.start,
                    end: st.end,
                    // The schedule's own value: the mean of equal samples can differ in the last bit.
                    inlet_velocity: st.velocity,
                    pressure_drop: m(1),
                    bed_height: m(2),
                    bed_void_fraction: m(3),
                    particles: m(4),
                    superficial_velocity: m(5),
                    buoyant_weight: m(6),
                    samples: s.samples,
                }
            })
            .collect()
    }

    /// The liquid and particles of the bed for the correlations: the Sauter-mean diameter and the
    /// particles' mean density.
    pub fn properties(&self, p: &Particles) -> BedProperties {
        let (mut d2, mut d3, mut m) = (0.0, 0.0, 0.0);
        for i in 0..p.len() {
            let d = 2.0 * p.radius[i];
            (d2, d3, m) = (d2 + d * d, d3 + d * d * d, m + p.mass[i]);
        }
        let c = &self.column;
        BedProperties {
            diameter: if d2 > 0.0 { d3 / d2 } else { 0.0 },
            particle_density: if d3 > 0.0 { m / (PI / 6.0 * d3) } else { 0.0 },
            fluid_density: c.fluid_density,
            viscosity: c.viscosity,
            gravity: c.gravity,
        }
    }

    /// The summary.json keys of the last step with samples; writes the files into `dir`.
    pub fn finish(&self, dir: &Path, p: &Particles) -> std::io::Result<BTreeMap<String, Value>> {
        let steps = self.step_figures();
        write_steps_csv(&dir.join("steps.csv"), &steps)?;
        self.write_profiles(&dir.join("profiles.csv"))?;
        self.write_series(&dir.join("bed_series.csv"))?;
        let props = self.properties(p);
        let evaluation = evaluate(&steps, &props);
        let expansion = evaluate_expansion(&steps, &props, self.column_diameter());
        if evaluation.is_some() || expansion.is_some() {
            let mut doc = json!({ "properties": props });
            if let Some(e) = &evaluation {
                doc["evaluation"] = json!(e);
            }
            if let Some(e) = &expansion {
                doc["expansion"] = json!(e);
            }
            let bytes = serde_json::to_vec_pretty(&doc).map_err(std::io::Error::other)?;
            crate::output::write_atomic(&dir.join("bed_evaluation.json"), &bytes)?;
        }
        self.plot(dir, &steps, evaluation.as_ref(), &props)?;
        if let Some(e) = &expansion {
            plot_expansion(&dir.join("bed_expansion.png"), e)?;
        }
        let mut out = BTreeMap::new();
        if let Some(s) = steps.iter().rev().find(|s| s.samples > 0) {
            out.insert("inlet_velocity".into(), json!(s.inlet_velocity));
            out.insert("pressure_drop".into(), json!(s.pressure_drop));
            out.insert("bed_height".into(), json!(s.bed_height));
            out.insert("bed_void_fraction".into(), json!(s.bed_void_fraction));
        }
        Ok(out)
    }

    /// D of the wall term: the hydraulic diameter, √A where the checkpoint did not keep it.
    fn column_diameter(&self) -> f64 {
        let c = &self.column;
        if c.hydraulic_diameter > 0.0 {
            c.hydraulic_diameter
        } else {
            c.area.sqrt()
        }
    }

    fn write_profiles(&self, path: &Path) -> std::io::Result<()> {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(f, "step,inlet_velocity,height,pressure")?;
        for (k, (st, s)) in self.steps.iter().zip(&self.sums).enumerate() {
            for (h, v) in self.heights.iter().zip(&s.profile) {
                let u = st.velocity;
                writeln!(f, "{k},{u:.9e},{h:.9e},{:.9e}", v / s.samples.max(1) as f64)?;
            }
        }
        f.flush()
    }

    fn write_series(&self, path: &Path) -> std::io::Result<()> {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(
            f,
            "time,inlet_velocity,pressure_drop,bed_height,bed_void_fraction,buoyant_weight"
        )?;
        for r in &self.series {
            let v: Vec<String> = r.iter().map(|v| format!("{v:.9e}")).collect();
            writeln!(f, "{}", v.join(","))?;
        }
        f.flush()
    }

    fn plot(
        &self,
        dir: &Path,
        steps: &[StepFigures],
        evaluation: Option<&BedEvaluation>,
        props: &BedProperties,
    ) -> std::io::Result<()> {
        if self.series.len() < 2 {
            return Ok(());
        }
        let (t0, t1) = (self.series[0][0], self.series[self.series.len() - 1][0]);
        let line = |label, points, dashed, markers| Line {
            label,
            points,
            dashed,
            markers,
        };
        let chart = |title, x_label, y_label, lines| Chart {
            title,
            x_label,
            y_label,
            lines,
            equal_aspect: false,
            paired_colours: false,
        };
        let weight = self.series[self.series.len() - 1][5];
        write_png(
            &dir.join("pressure_drop.png"),
            &chart(
                "Bed pressure drop",
                "t (s)",
                "pressure drop (Pa)",
                vec![
                    line(
                        "cfddem",
                        self.series.iter().map(|r| (r[0], r[2])).collect(),
                        false,
                        false,
                    ),
                    line("buoyant weight / A", vec![(t0, weight), (t1, weight)], true, false),
                ],
            ),
            800,
            500,
        )?;
        write_png(
            &dir.join("bed_height.png"),
            &chart(
                "Bed height (99 % of the particle volume below)",
                "t (s)",
                "bed height (m)",
                vec![line(
                    "cfddem",
                    self.series.iter().map(|r| (r[0], r[3])).collect(),
                    false,
                    false,
                )],
            ),
            800,
            500,
        )?;
        // ΔP(U) of the defluidisation curve: the steps from the highest velocity on.
        let sampled: Vec<&StepFigures> = steps.iter().filter(|s| s.samples > 0).collect();
        let top = sampled.iter().map(|s| s.inlet_velocity).fold(0.0, f64::max);
        let Some(first) = sampled.iter().position(|s| s.inlet_velocity == top) else {
            return Ok(());
        };
        let down: Vec<(f64, f64)> = sampled[first..]
            .iter()
            .map(|s| (s.inlet_velocity, s.pressure_drop))
            .collect();
        if down.len() < 2 {
            return Ok(());
        }
        let mut lines = vec![line("cfddem (last quarter of each step)", down, false, true)];
        if let Some(e) = evaluation {
            let n = 60;
            let curve = (0..=n)
                .map(|k| {
                    let u = top * k as f64 / n as f64;
                    let dp = ergun_gradient(u, e.void_fraction_mf, props) * e.bed_height_mf;
                    (u, dp.min(1.5 * e.buoyant_weight))
                })
                .collect();
            lines.push(line("Ergun at the measured eps_mf, L_mf", curve, true, false));
            lines.push(line(
                "buoyant weight / A",
                vec![(0.0, e.buoyant_weight), (top, e.buoyant_weight)],
                true,
                false,
            ));
        }
        write_png(
            &dir.join("pressure_drop_velocity.png"),
            &chart(
                "Defluidisation: pressure drop per velocity step",
                "U (m/s)",
                "pressure drop (Pa)",
                lines,
            ),
            800,
            500,
        )
    }
}

/// ε(U) of the fluidised steps with Richardson-Zaki's curve and its ±5 % band.
fn plot_expansion(path: &Path, e: &ExpansionEvaluation) -> std::io::Result<()> {
    let rz = &e.correlation;
    let top = e.points.iter().map(|q| q.inlet_velocity).fold(0.0, f64::max);
    let n = 60;
    let curve = |scale: f64| -> Vec<(f64, f64)> {
        (1..=n)
            .map(|k| {
                let u = 1.2 * top * k as f64 / n as f64;
                (u, (scale * rz.void_fraction(u)).min(1.0))
            })
            .collect()
    };
    let rz_label = format!(
        "Richardson-Zaki, n = {:.2}, u_i = {:.4} m/s",
        rz.exponent, rz.intercept_velocity
    );
    let line = |label, points, dashed, markers| Line {
        label,
        points,
        dashed,
        markers,
    };
    let lines = vec![
        line(
            "cfddem (last quarter of each step)",
            e.points
                .iter()
                .map(|q| (q.inlet_velocity, q.bed_void_fraction))
                .collect(),
            false,
            true,
        ),
        line(&rz_label, curve(1.0), true, false),
        line("+5 %", curve(1.05), true, false),
        line("-5 %", curve(0.95), true, false),
    ];
    write_png(
        path,
        &Chart {
            title: "Bed expansion: void fraction per velocity step",
            x_label: "U (m/s)",
            y_label: "bed void fraction",
            lines,
            equal_aspect: false,
            paired_colours: false,
        },
        800,
        500,
    )
}
