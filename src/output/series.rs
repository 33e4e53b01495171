//! The CSV of global quantities over time, one row per output interval.

use super::particle_flow::ParticleFlow;
use crate::dem::diagnostics::Diagnostics;
use std::io::Write;
use std::path::Path;

pub struct SeriesWriter {
    out: std::io::BufWriter<std::fs::File>,
    /// The material indices with particles, in column order.
    species: Vec<usize>,
    /// Whether the run exchanges particles (open faces, insertion): the flow columns.
    flow: bool,
}

/// The columns of every run; then the mean particle velocity, then per particle material its
/// mean height and vertical velocity (`header`).
pub const HEADER: &str = "time,kinetic_translational,kinetic_rotational,potential_gravity,elastic,momentum_x,momentum_y,momentum_z,contacts,wall_contacts,max_overlap_over_d";

/// The header for particle materials `species` (material index, name): `HEADER`, then
/// `mean_vx,mean_vy,mean_vz`, then `z_mean_<name>,vz_mean_<name>` for each, the name with
/// anything but letters, digits and `_` made `_` (and the index added if that makes two alike).
/// With `flow` (a run that deletes or inserts particles) then, for each, the particles now in
/// the box and those deleted (with their mass, kg) and inserted since the start:
/// `particles_<name>,deleted_<name>,deleted_mass_<name>,inserted_<name>`.
pub fn header(species: &[(usize, String)], flow: bool) -> String {
    let clean = |n: &str| -> String {
        n.chars()
            .map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' })
            .collect()
    };
    let names: Vec<String> = species.iter().map(|(_, n)| clean(n)).collect();
    let unique: Vec<String> = (species.iter().enumerate())
        .map(
            |(k, (index, _))| match names.iter().filter(|n| **n == names[k]).count() {
                1 => names[k].clone(),
                _ => format!("{}_{index}", names[k]),
            },
        )
        .collect();
    let mut h = format!("{HEADER},mean_vx,mean_vy,mean_vz");
    for name in &unique {
        h += &format!(",z_mean_{name},vz_mean_{name}");
    }
    if flow {
        for name in &unique {
            h += &format!(",particles_{name},deleted_{name},deleted_mass_{name},inserted_{name}");
        }
    }
    h
}

impl SeriesWriter {
    /// A new series for a run whose particles are of the materials `species` (index, name).
    /// With `flow`, the columns of particles deleted and inserted (`header`).
    pub fn create(path: &Path, species: &[(usize, String)], flow: bool) -> std::io::Result<Self> {
        let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(out, "{}", header(species, flow))?;
        Ok(SeriesWriter {
            out,
            species: species.iter().map(|(i, _)| *i).collect(),
            flow,
        })
    }

    /// Continues the series of a restarted run: the file cut to `len` bytes (its length at the
    /// checkpoint, so that rows written after it are not repeated), then appended to.
    pub fn resume(path: &Path, len: u64, species: &[(usize, String)], flow: bool) -> std::io::Result<Self> {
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
            species: species.iter().map(|(i, _)| *i).collect(),
            flow,
        })
    }

    /// Bytes written so far (every row is flushed).
    pub fn bytes_written(&self) -> std::io::Result<u64> {
        Ok(self.out.get_ref().metadata()?.len())
    }

    /// One row; `flow` is what the run has exchanged so far (read only with the flow columns).
    pub fn row(&mut self, d: &Diagnostics, flow: &ParticleFlow) -> std::io::Result<()> {
        write!(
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
        let v = d.mean_velocity;
        write!(self.out, ",{:.9e},{:.9e},{:.9e}", v[0], v[1], v[2])?;
        for &m in &self.species {
            let means = d.materials.get(m).copied().unwrap_or_default();
            write!(self.out, ",{:.9e},{:.9e}", means.mean_z, means.mean_vz)?;
        }
        if self.flow {
            for &m in &self.species {
                let count = d.materials.get(m).map_or(0, |means| means.count);
                let (deleted, mass, inserted) = flow.of(m);
                write!(self.out, ",{count},{deleted},{mass:.9e},{inserted}")?;
            }
        }
        writeln!(self.out)?;
        // Flushed every row: the series is how one watches a long run from outside.
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_names_each_species_once_and_cleanly() {
        let h = header(&[(0, "glass".into()), (2, "light beads".into())], false);
        assert!(h.starts_with(HEADER));
        assert!(
            h.ends_with(",mean_vx,mean_vy,mean_vz,z_mean_glass,vz_mean_glass,z_mean_light_beads,vz_mean_light_beads")
        );
        let alike = header(&[(0, "a b".into()), (1, "a_b".into())], false);
        assert!(
            alike.ends_with("z_mean_a_b_0,vz_mean_a_b_0,z_mean_a_b_1,vz_mean_a_b_1"),
            "{alike}"
        );
        let flow = header(&[(0, "glass".into())], true);
        assert!(
            flow.ends_with(
                ",z_mean_glass,vz_mean_glass,particles_glass,deleted_glass,deleted_mass_glass,inserted_glass"
            ),
            "{flow}"
        );
    }
}
