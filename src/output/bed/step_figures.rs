//! One velocity step's figures, averaged over its last quarter: a row of `steps.csv` (the
//! columns are named as the summary.json keys), and the file read back for scripts and tests.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepFigures {
    /// When the step began and ended, s.
    pub start: f64,
    pub end: f64,
    /// The inlet's superficial velocity, m/s.
    pub inlet_velocity: f64,
    /// Inlet-face minus outlet-face pressure minus the liquid column at rest, Pa.
    pub pressure_drop: f64,
    /// Height above the distributor below which 99 % of the particle volume lies, m.
    pub bed_height: f64,
    /// 1 − V_particles / (A · bed_height).
    pub bed_void_fraction: f64,
    /// Particles in the run.
    pub particles: f64,
    /// Volume mean of ε u along the column axis over the fluid mesh, m/s: the inlet velocity
    /// when the liquid's mass flux is the same through every cross-section.
    pub superficial_velocity: f64,
    /// Σ V_p (ρp − ρf) g / A: the pressure drop of a fully fluidised bed, Pa.
    pub buoyant_weight: f64,
    /// Samples averaged.
    pub samples: u64,
}

pub const STEPS_HEADER: &str = "start,end,inlet_velocity,pressure_drop,bed_height,bed_void_fraction,particles,superficial_velocity,buoyant_weight,samples";

impl StepFigures {
    fn values(&self) -> [f64; 10] {
        [
            self.start,
            self.end,
            self.inlet_velocity,
            self.pressure_drop,
            self.bed_height,
            self.bed_void_fraction,
            self.particles,
            self.superficial_velocity,
            self.buoyant_weight,
            self.samples as f64,
        ]
    }
}

pub fn write_steps_csv(path: &Path, steps: &[StepFigures]) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "{STEPS_HEADER}")?;
    for s in steps {
        let v: Vec<String> = s.values().iter().map(|v| format!("{v:.9e}")).collect();
        writeln!(f, "{}", v.join(","))?;
    }
    f.flush()
}

/// `steps.csv` as `write_steps_csv` wrote it; an error names the line that does not fit.
pub fn read_steps_csv(path: &Path) -> Result<Vec<StepFigures>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines();
    if lines.next() != Some(STEPS_HEADER) {
        return Err(format!("{}: the header is not `{STEPS_HEADER}`", path.display()));
    }
    lines
        .enumerate()
        .map(|(k, line)| {
            let v: Result<Vec<f64>, _> = line.split(',').map(str::parse::<f64>).collect();
            match v {
                Ok(v) if v.len() == 10 => Ok(StepFigures {
                    start: v[0],
                    end: v[1],
                    inlet_velocity: v[2],
                    pressure_drop: v[3],
                    bed_height: v[4],
                    bed_void_fraction: v[5],
                    particles: v[6],
                    superficial_velocity: v[7],
                    buoyant_weight: v[8],
                    samples: v[9] as u64,
                }),
                _ => Err(format!("{}:{}: not 10 numbers: {line}", path.display(), k + 2)),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_csv_reads_back_what_was_written() {
        let dir = std::env::temp_dir().join(format!("cfddem-steps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("steps.csv");
        let s = StepFigures {
            start: 1.0,
            end: 2.0,
            inlet_velocity: 0.005,
            pressure_drop: 80.25,
            bed_height: 0.0111,
            bed_void_fraction: 0.41,
            particles: 5000.0,
            superficial_velocity: 0.00499,
            buoyant_weight: 96.3,
            samples: 25,
        };
        write_steps_csv(&path, &[s, s]).unwrap();
        let back = read_steps_csv(&path).unwrap();
        assert_eq!(back.len(), 2);
        assert!((back[1].pressure_drop - 80.25).abs() < 1e-9 && back[1].samples == 25);
        std::fs::write(&path, "x\n").unwrap();
        assert!(read_steps_csv(&path).unwrap_err().contains("header"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
