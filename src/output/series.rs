//! The CSV of global quantities over time, one row per output interval.

use crate::dem::diagnostics::Diagnostics;
use std::io::Write;
use std::path::Path;

pub struct SeriesWriter {
    out: std::io::BufWriter<std::fs::File>,
}

pub const HEADER: &str = "time,kinetic_translational,kinetic_rotational,potential_gravity,elastic,momentum_x,momentum_y,momentum_z,contacts,wall_contacts,max_overlap_over_d";

impl SeriesWriter {
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(out, "{HEADER}")?;
        Ok(SeriesWriter { out })
    }

    pub fn row(&mut self, d: &Diagnostics) -> std::io::Result<()> {
        writeln!(
            self.out,
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{},{},{:.6e}",
            d.time,
            d.kinetic_translational,
            d.kinetic_rotational,
            d.potential_gravity,
            d.elastic,
            d.momentum[0],
            d.momentum[1],
            d.momentum[2],
            d.contacts,
            d.wall_contacts,
            d.max_overlap_over_d
        )?;
        // Flushed every row: the series is how one watches a long run from outside.
        self.out.flush()
    }
}
