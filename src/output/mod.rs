//! What a run leaves behind: ParaView-ready VTK frames with a .pvd series, a CSV of global
//! series, and `summary.json` (keys listed in docs/cases.md; keep them stable).

pub mod bed;
pub mod fault_cells;
pub mod figures;
pub mod fluid_vtk;
pub mod particle_flow;
pub mod plot;
pub mod series;
pub mod summary;
pub mod vtk;

pub use fluid_vtk::FluidFrame;
pub use particle_flow::ParticleFlow;
pub use series::SeriesWriter;
pub use summary::Summary;
pub use vtk::{FrameSeries, ParticleFrame, VtuFrame};

/// Write `bytes` to `path` atomically: a temporary file beside it, then a rename, so a crash
/// never leaves a half-written file under the final name.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
