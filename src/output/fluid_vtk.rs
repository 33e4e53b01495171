//! The fluid fields as VTK XML unstructured grids of hexahedra (`.vtu`), one per frame, with
//! cell data: void fraction, velocity, pressure and the exchange force density. Hexahedra rather
//! than a `.vtr` rectilinear grid because meshio (the test scripts) reads `.vtu` but not `.vtr`;
//! ParaView reads both alike.

use super::vtk::VtuFrame;
use crate::mesh::{RectilinearMesh, Vec3};
use std::path::Path;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

/// The cell-centred fields of one frame, copied out of the coupling.
pub struct FluidFrame {
    pub time: f64,
    pub mesh: RectilinearMesh,
    pub void_fraction: Vec<f64>,
    pub velocity: Vec<Vec3>,
    pub pressure: Vec<f64>,
    /// The explicit momentum source the particles put on the fluid, N/m³.
    pub force_density: Vec<Vec3>,
}

fn flat(v: &[Vec3]) -> Vec<f64> {
    v.iter().flat_map(|x| [x.x, x.y, x.z]).collect()
}

impl VtuFrame for FluidFrame {
    fn time(&self) -> f64 {
        self.time
    }

    fn write_vtu(self, path: &Path) -> std::io::Result<()> {
        let [nx, ny, nz] = self.mesh.dims();
        let f = &self.mesh.faces;
        let mut points = Vec::with_capacity(3 * (nx + 1) * (ny + 1) * (nz + 1));
        for &z in &f[2] {
            for &y in &f[1] {
                for &x in &f[0] {
                    points.extend_from_slice(&[x, y, z]);
                }
            }
        }
        let point = |i: usize, j: usize, k: usize| ((k * (ny + 1) + j) * (nx + 1) + i) as u64;
        let n = self.mesh.n_cells();
        let mut connectivity = Vec::with_capacity(8 * n);
        for c in 0..n {
            let [i, j, k] = self.mesh.ijk(c);
            // VTK_HEXAHEDRON order: the bottom face counter-clockwise, then the top face.
            connectivity.extend_from_slice(&[
                point(i, j, k),
                point(i + 1, j, k),
                point(i + 1, j + 1, k),
                point(i, j + 1, k),
                point(i, j, k + 1),
                point(i + 1, j, k + 1),
                point(i + 1, j + 1, k + 1),
                point(i, j + 1, k + 1),
            ]);
        }
        let piece = UnstructuredGridPiece {
            points: points.into(),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity,
                    offsets: (1..=n as u64).map(|c| 8 * c).collect(),
                },
                types: vec![CellType::Hexahedron; n],
            },
            data: Attributes {
                point: vec![],
                cell: vec![
                    Attribute::scalars("void_fraction", 1).with_data(self.void_fraction),
                    Attribute::vectors("velocity").with_data(flat(&self.velocity)),
                    Attribute::scalars("pressure", 1).with_data(self.pressure),
                    Attribute::vectors("force_density").with_data(flat(&self.force_density)),
                ],
            },
        };
        let vtk = Vtk {
            version: Version::new((1, 0)),
            title: format!("cfddem fluid t = {:e}", self.time),
            byte_order: ByteOrder::LittleEndian,
            data: DataSet::inline(piece),
            file_path: None,
        };
        super::vtk::write_vtk_atomic(vtk, path)
    }
}
