//! Particles as VTK XML unstructured grids of vertex cells (`.vtu`: read by ParaView and by
//! meshio), one file per frame, and the `.pvd` collection that makes them a time series.

use crate::dem::{DemWorld, Vec3};
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

/// The per-particle fields of one frame, copied out of the world.
pub struct ParticleFrame {
    pub time: f64,
    pub position: Vec<f64>,
    pub diameter: Vec<f64>,
    pub mass: Vec<f64>,
    pub velocity: Vec<f64>,
    pub spin: Vec<f64>,
    pub force: Vec<f64>,
    pub material: Vec<i32>,
    pub id: Vec<i64>,
}

fn flat(v: &[Vec3]) -> Vec<f64> {
    v.iter().flat_map(|x| [x.x, x.y, x.z]).collect()
}

impl ParticleFrame {
    pub fn from_world(world: &DemWorld) -> Self {
        let (p, st) = (&world.state.particles, &world.state);
        // Between list builds a particle may be up to half the skin past a periodic face: shown
        // where it is, inside the box.
        let position = match crate::dem::periodic::any(st.periodic) {
            false => flat(&p.position),
            true => flat(
                &(p.position.iter())
                    .map(|x| crate::dem::periodic::wrap(x, &st.bounds_lo, &st.bounds_hi, st.periodic))
                    .collect::<Vec<_>>(),
            ),
        };
        ParticleFrame {
            time: world.state.time,
            position,
            diameter: p.radius.iter().map(|r| 2.0 * r).collect(),
            mass: p.mass.clone(),
            velocity: flat(&p.velocity),
            spin: flat(&p.spin),
            force: flat(&p.force),
            material: p.material.iter().map(|&m| m as i32).collect(),
            id: p.id.iter().map(|&i| i as i64).collect(),
        }
    }
}

/// One frame of a `.pvd` series: anything that writes itself as a `.vtu` at a time.
pub trait VtuFrame {
    fn time(&self) -> f64;
    fn write_vtu(self, path: &Path) -> std::io::Result<()>;
}

impl VtuFrame for ParticleFrame {
    fn time(&self) -> f64 {
        self.time
    }

    fn write_vtu(self, path: &Path) -> std::io::Result<()> {
        let n = self.diameter.len() as u64;
        let piece = UnstructuredGridPiece {
            points: self.position.into(),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity: (0..n).collect(),
                    offsets: (1..=n).collect(),
                },
                types: vec![CellType::Vertex; n as usize],
            },
            data: Attributes {
                point: vec![
                    Attribute::scalars("diameter", 1).with_data(self.diameter),
                    Attribute::scalars("mass", 1).with_data(self.mass),
                    Attribute::vectors("velocity").with_data(self.velocity),
                    Attribute::vectors("spin").with_data(self.spin),
                    Attribute::vectors("force").with_data(self.force),
                    Attribute::scalars("material", 1).with_data(self.material),
                    Attribute::scalars("id", 1).with_data(self.id),
                ],
                cell: vec![],
            },
        };
        let vtk = Vtk {
            version: Version::new((1, 0)),
            title: format!("cfddem particles t = {:e}", self.time),
            byte_order: ByteOrder::LittleEndian,
            data: DataSet::inline(piece),
            file_path: None,
        };
        write_vtk_atomic(vtk, path)
    }
}

/// Writes `vtk` as XML to a temporary file, then renames it: a reader never sees half a frame.
pub(super) fn write_vtk_atomic(vtk: Vtk, path: &Path) -> std::io::Result<()> {
    let tmp = path.with_extension("vtu.tmp");
    let file = std::fs::File::create(&tmp)?;
    vtk.write_xml(std::io::BufWriter::new(file))
        .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
    std::fs::rename(&tmp, path)
}

/// The frames written so far, rewritten as a .pvd after each frame so that an interrupted run
/// can still be opened in ParaView.
pub struct FrameSeries {
    dir: PathBuf,
    stem: String,
    frames: Vec<(f64, String)>,
}

impl FrameSeries {
    pub fn new(dir: &Path, stem: &str) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir.join("vtk"))?;
        Ok(FrameSeries {
            dir: dir.to_path_buf(),
            stem: stem.to_string(),
            frames: Vec::new(),
        })
    }

    /// Continues the series of a restarted run with the frames written up to its checkpoint.
    pub fn resume(dir: &Path, stem: &str, frames: Vec<(f64, String)>) -> std::io::Result<Self> {
        let mut s = FrameSeries::new(dir, stem)?;
        s.frames = frames;
        s.write_pvd()?;
        Ok(s)
    }

    /// (time, file relative to the output folder) of each frame written.
    pub fn frames(&self) -> &[(f64, String)] {
        &self.frames
    }

    pub fn write(&mut self, frame: impl VtuFrame) -> std::io::Result<PathBuf> {
        let name = format!("vtk/{}_{:06}.vtu", self.stem, self.frames.len());
        let time = frame.time();
        let path = self.dir.join(&name);
        frame.write_vtu(&path)?;
        self.frames.push((time, name));
        self.write_pvd()?;
        Ok(path)
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    fn write_pvd(&self) -> std::io::Result<()> {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
        for (t, f) in &self.frames {
            s.push_str(&format!(
                "    <DataSet timestep=\"{t:.9e}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"
            ));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        super::write_atomic(&self.dir.join(format!("{}.pvd", self.stem)), s.as_bytes())
    }
}
