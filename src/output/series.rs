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

    /// Continues the series of a restarted run: the file cut to `len` bytes (its length at the
    /// checkpoint, so that rows written after it are not repeated), then appended to.
    pub fn resume(path: &Path, len: u64) -> std::io::Result<Self> {
        let file = std::fs::OpenOptions::new().read(true).write(true).open(path)?;
        if file.metadata()?.len() < len {
            return Err(std::io::Error::other(format!(
                "it is shorter than at the checkpoint ({len} bytes)"
            )));
        }
        file.set_len(len)?;
        let mut file = file;
        std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0))?;
        Ok(SeriesWriter {
            out: std::io::BufWriter::new(file),
        })
    }

    /// Bytes written so far (every row is flushed).
    pub fn bytes_written(&self) -> std::io::Result<u64> {
        Ok(self.out.get_ref().metadata()?.len())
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
