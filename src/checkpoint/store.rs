//! The `checkpoint/` folder of a run: one file per checkpoint named by its DEM step, so that the
//! newest is the largest name, and at most [`KEEP`] of them (a crash while writing the newest
//! still leaves the one before, and the atomic write leaves no half file under a final name).

use super::{file, CheckpointError};
use std::path::{Path, PathBuf};

pub const KEEP: usize = 2;
pub const FOLDER: &str = "checkpoint";
const PREFIX: &str = "step-";
const EXT: &str = "ckpt";

pub struct Store {
    dir: PathBuf,
}

/// The step of a checkpoint file name (`step-000000012000.ckpt`).
fn step_of(path: &Path) -> Option<u64> {
    let name = path.file_name()?.to_str()?;
    name.strip_prefix(PREFIX)?
        .strip_suffix(&format!(".{EXT}"))?
        .parse()
        .ok()
}

fn checkpoints(dir: &Path) -> Vec<(u64, PathBuf)> {
    let mut all: Vec<(u64, PathBuf)> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter_map(|p| step_of(&p).map(|s| (s, p)))
                .collect()
        })
        .unwrap_or_default();
    all.sort();
    all
}

impl Store {
    /// The checkpoint folder of the run writing into `run_dir`.
    pub fn new(run_dir: &Path) -> Self {
        Store {
            dir: run_dir.join(FOLDER),
        }
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Removes the checkpoints after DEM step `step` (all with `None`): a fresh run, or a restart
    /// from an older checkpoint, must not leave a stale newer one to be restarted from by mistake.
    pub fn discard_after(&self, step: Option<u64>) -> std::io::Result<()> {
        for (s, p) in checkpoints(&self.dir) {
            if step.is_none_or(|k| s > k) {
                std::fs::remove_file(p)?;
            }
        }
        Ok(())
    }

    /// Writes the checkpoint of DEM step `step` and removes all but the newest [`KEEP`].
    pub fn write(&self, step: u64, bytes: &[u8]) -> Result<PathBuf, CheckpointError> {
        let path = self.dir.join(format!("{PREFIX}{step:012}.{EXT}"));
        let err = |source| CheckpointError::Write {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(&self.dir).map_err(err)?;
        file::write_durable(&path, bytes).map_err(err)?;
        let all = checkpoints(&self.dir);
        for (_, old) in all.iter().take(all.len().saturating_sub(KEEP)) {
            let _ = std::fs::remove_file(old);
        }
        Ok(path)
    }
}

/// The checkpoint file `arg` names: a checkpoint file itself, a checkpoint folder (its newest
/// file), or a run's output folder (the newest file of its checkpoint folder). Also returns the
/// run folder the checkpoint belongs to, where the restarted run goes on writing.
pub fn resolve(arg: &Path) -> Result<(PathBuf, PathBuf), CheckpointError> {
    let not_found = || CheckpointError::NotFound {
        path: arg.to_path_buf(),
    };
    let file = if arg.is_file() {
        arg.to_path_buf()
    } else if arg.is_dir() {
        let dir = if arg.join(FOLDER).is_dir() && checkpoints(arg).is_empty() {
            arg.join(FOLDER)
        } else {
            arg.to_path_buf()
        };
        checkpoints(&dir).pop().map(|(_, p)| p).ok_or_else(not_found)?
    } else {
        return Err(not_found());
    };
    let folder = file
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let folder = if folder.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        folder
    };
    let run_dir = if folder.file_name().and_then(|n| n.to_str()) == Some(FOLDER) {
        folder
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."))
    } else {
        // A checkpoint file outside a checkpoint folder (e.g. fault.ckpt): its own folder.
        folder
    };
    let run_dir = if run_dir.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        run_dir
    };
    Ok((file, run_dir))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_newest_two_and_resolves_them() {
        let run = std::env::temp_dir().join(format!("cfddem-store-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&run);
        let s = Store::new(&run);
        for step in [10, 200, 3000] {
            s.write(step, &file::encode(b"x")).unwrap();
        }
        let left: Vec<u64> = checkpoints(s.dir()).into_iter().map(|(k, _)| k).collect();
        assert_eq!(left, vec![200, 3000]);
        for arg in [run.clone(), run.join(FOLDER)] {
            let (f, r) = resolve(&arg).unwrap();
            assert_eq!(step_of(&f), Some(3000));
            assert_eq!(r, run);
        }
        let (f, r) = resolve(&run.join(FOLDER).join("step-000000000200.ckpt")).unwrap();
        assert_eq!(step_of(&f), Some(200));
        assert_eq!(r, run);
        assert!(resolve(&run.join("nothing")).is_err());
        let _ = std::fs::remove_dir_all(&run);
    }
}
