//! OpenFOAM's own tools (blockMesh, decomposePar) run on the case folder, and where the built
//! cfddemFoam is.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::launch::{tail, WM_PROJECT_DIR};

/// cfddemFoam: `CFDDEM_FOAM_SOLVER` if set, else `openfoam/bin/cfddemFoam` in the Cargo target
/// folder this cfddem binary was built into (where adapters/openfoam/build.sh puts it).
pub fn solver_path() -> Result<PathBuf, String> {
    if let Ok(p) = std::env::var("CFDDEM_FOAM_SOLVER") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the cfddem executable: {e}"))?;
    // target/release/cfddem (or target/release/deps/<test> for the test binaries).
    let candidates: Vec<PathBuf> = exe
        .ancestors()
        .skip(1)
        .take(3)
        .map(|d| d.join("openfoam/bin/cfddemFoam"))
        .collect();
    candidates.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
        format!(
            "cfddemFoam is not built (looked for {}): run adapters/openfoam/build.sh (it installs OpenFOAM v1912 and builds the adapter), or set CFDDEM_FOAM_SOLVER",
            candidates[0].display()
        )
    })
}

/// Runs an OpenFOAM utility in `case_dir`, its output in `log.<tool>`; on failure the error
/// names the tool, its exit and the log's last lines.
pub fn run_tool(case_dir: &Path, tool: &str, args: &[&str]) -> Result<(), String> {
    let log_path = case_dir.join(format!("log.{tool}"));
    let log = std::fs::File::create(&log_path).map_err(|e| format!("cannot write {}: {e}", log_path.display()))?;
    let err = log.try_clone().map_err(|e| e.to_string())?;
    let status = Command::new(tool)
        .args(args)
        .current_dir(case_dir)
        .env("WM_PROJECT_DIR", WM_PROJECT_DIR)
        .stdout(log)
        .stderr(err)
        .status()
        .map_err(|e| {
            format!("cannot run OpenFOAM's {tool}: {e}; install OpenFOAM with adapters/openfoam/install.sh")
        })?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "OpenFOAM's {tool} failed in {} ({status}); last lines of {}:\n{}",
            case_dir.display(),
            log_path.display(),
            tail(&log_path, 8)
        ))
    }
}
