//! Where each initial particle came from, so that a message can point at its line.

use super::ctx::Ctx;
use super::error::CaseError;
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Origin {
    List {
        index: usize,
    },
    /// `line` is the CSV line of the particle's row.
    File {
        entry: usize,
        line: usize,
    },
    Lattice {
        entry: usize,
        site: [u64; 3],
    },
    Fill {
        entry: usize,
        species: usize,
    },
}

/// One origin per particle (same order as the `ParticleSet`) plus the resolved CSV paths.
#[derive(Default)]
pub struct Origins {
    pub of: Vec<Origin>,
    /// Resolved path of `particles.file[i]`.
    pub files: Vec<PathBuf>,
}

impl Origins {
    /// "particles.list[3]", "particles.file[0] line 12", ...
    pub fn describe(&self, i: usize) -> String {
        match self.of.get(i) {
            Some(Origin::List { index }) => format!("particles.list[{index}]"),
            Some(Origin::File { entry, line }) => format!("particles.file[{entry}] line {line}"),
            Some(Origin::Lattice { entry, site }) => {
                format!(
                    "particles.lattice[{entry}] site [{}, {}, {}]",
                    site[0], site[1], site[2]
                )
            }
            Some(Origin::Fill { entry, species }) => {
                format!("particles.fill[{entry}].species[{species}]")
            }
            None => "unknown source".to_string(),
        }
    }

    /// An error located at particle `i`'s source: its CSV line, or its table in the case file.
    pub fn error(&self, ctx: &Ctx, i: usize, message: impl Into<String>) -> CaseError {
        match self.of.get(i) {
            Some(Origin::File { entry, line }) => {
                let file = self.files.get(*entry).cloned().unwrap_or_default();
                CaseError::new(&file, message)
                    .line(Some(*line))
                    .key(format!("particles.file[{entry}]"))
            }
            // The message states the position; the key points at the line that sets it.
            Some(Origin::List { index }) => at(ctx, format!("particles.list[{index}].position"), message),
            Some(Origin::Lattice { entry, .. }) => at(ctx, format!("particles.lattice[{entry}]"), message),
            Some(Origin::Fill { entry, species }) => {
                at(ctx, format!("particles.fill[{entry}].species[{species}]"), message)
            }
            None => CaseError::new(ctx.file, message),
        }
    }
}

fn at(ctx: &Ctx, key: String, message: impl Into<String>) -> CaseError {
    CaseError::new(ctx.file, message).line(ctx.loc.line_of(&key)).key(key)
}
