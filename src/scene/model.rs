//! The validated, resolved case: what every later stage (DEM, coupling, fluid, output) reads.
//! Nothing here is raw TOML; `scene::load` turns the case file into these types or fails with a
//! `CaseError` that names the key and line.

pub use crate::dem::material::{DampingModel, Material, PairProps};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

pub type Vec3 = nalgebra::Vector3<f64>;

/// An infinite plane wall. `normal` is a unit vector pointing into the domain (the side the
/// particles are on).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub name: String,
    pub point: Vec3,
    pub normal: Vec3,
    pub material: usize,
}

/// The initial particles, struct-of-arrays, in SI units.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParticleSet {
    pub position: Vec<Vec3>,
    pub velocity: Vec<Vec3>,
    pub spin: Vec<Vec3>,
    pub diameter: Vec<f64>,
    /// Index into `Scene::materials`.
    pub material: Vec<u16>,
}

impl ParticleSet {
    pub fn len(&self) -> usize {
        self.position.len()
    }
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
    pub fn push(&mut self, position: Vec3, velocity: Vec3, spin: Vec3, diameter: f64, material: u16) {
        self.position.push(position);
        self.velocity.push(velocity);
        self.spin.push(spin);
        self.diameter.push(diameter);
        self.material.push(material);
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum TimeStep {
    /// Δt = fraction × the smallest Rayleigh time of the particles.
    Auto {
        fraction: f64,
    },
    Fixed(f64),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeSettings {
    /// Simulated end time, s.
    pub end: f64,
    pub dt: TimeStep,
    /// Interval between VTK frames and CSV rows, s.
    pub output_interval: f64,
    /// Interval between checkpoints, s (None: only at the end and on a signal).
    pub checkpoint_interval: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemSettings {
    pub damping: DampingModel,
    /// Verlet skin, m (absolute).
    pub skin: f64,
    /// Fault limit: the run stops when an overlap exceeds this fraction of the smaller diameter.
    pub max_overlap_fraction: f64,
    pub rolling_resistance: bool,
    /// Neighbour builds between two sorts of the particles into spatial order (0: never).
    pub sort_interval: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FluidBackend {
    None,
    Wc,
    OpenFoam,
}

impl FluidBackend {
    pub fn name(self) -> &'static str {
        match self {
            FluidBackend::None => "none",
            FluidBackend::Wc => "wc",
            FluidBackend::OpenFoam => "openfoam",
        }
    }
}

/// Velocity condition of the fluid at a closed box face (`[fluid] walls`, the default of every face).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FluidWall {
    NoSlip,
    FreeSlip,
}

/// What the liquid sees at one box face (`[faces.<face>] fluid`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum FluidFace {
    NoSlip,
    FreeSlip,
    /// A uniform superficial velocity: the mass flux ρf0·U·A is fixed whatever ε is at the face.
    VelocityInlet(InletVelocity),
    /// A fixed pressure (Pa) on the face.
    PressureOutlet {
        pressure: f64,
    },
    /// Both faces of the axis; the particles are periodic there too.
    Periodic,
}

impl FluidFace {
    pub fn is_open(&self) -> bool {
        matches!(self, FluidFace::VelocityInlet(_) | FluidFace::PressureOutlet { .. })
    }
}

/// The inlet's superficial velocity in time: (t, U) rows, t increasing; before the first row the
/// first velocity holds, after the last the last.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InletVelocity {
    pub rows: Vec<(f64, Vec3)>,
    /// Linear between rows (a ramp) or held until the next row (steps).
    pub linear: bool,
}

impl InletVelocity {
    pub fn constant(u: Vec3) -> Self {
        InletVelocity {
            rows: vec![(0.0, u)],
            linear: true,
        }
    }
}

/// `[[particles.insert]]` after validation: particles added during the run, at `rate` per
/// second from `start` to `end` (at most `count`), at random places in a region clear of the
/// other particles and the walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InsertSource {
    pub entry: usize,
    pub material: u16,
    pub diameter: super::raw::DiameterSpec,
    /// The region intersected with the domain box.
    pub lo: Vec3,
    pub hi: Vec3,
    /// Particles per second.
    pub rate: f64,
    /// The most it inserts (None: as many as the rate gives by `end`).
    pub count: Option<u64>,
    pub start: f64,
    pub end: f64,
    pub velocity: Vec3,
    pub seed: u64,
}

impl InsertSource {
    /// How many particles it should have inserted by time `t` (those already in included).
    pub fn due_by(&self, t: f64) -> u64 {
        if t < self.start {
            return 0;
        }
        // The small allowance keeps count/(end − start) × (end − start) from rounding below count.
        let n = (self.rate * (t.min(self.end) - self.start) * (1.0 + 1e-12))
            .floor()
            .max(0.0) as u64;
        self.count.map_or(n, |c| n.min(c))
    }
}

/// What the particles see at one box face.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParticleFace {
    /// A plane wall of `domain.wall_material`.
    Wall,
    /// Particles whose centre passes the face leave the run (deleted, counted in series.csv).
    Open,
    /// Particles wrap to the opposite face; contacts act across it.
    Periodic,
    /// No wall (left out of `domain.box_walls`): a particle past it stops the run.
    Unbounded,
}

/// How the weakly-compressible solver treats its pressure outlets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum OutletTreatment {
    /// The incoming characteristic set from the outlet pressure, relaxed with σ: sound leaves.
    Characteristic { relaxation: f64 },
    /// The face pressure held fixed: sound reflects (for comparison).
    FixedPressure,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum VoidFractionSpec {
    /// The whole particle volume to the cell holding its centre (the paper's rule).
    Centre,
    /// The volume split among the cells the sphere overlaps, by samples³ sub-sample points.
    Divided { samples: usize },
    /// A Gaussian smoothing kernel of this bandwidth, in particle diameters.
    Kernel { bandwidth: f64 },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Interpolation {
    Trilinear,
    Cell,
}

/// How the particles and the fluid exchange momentum (both back-ends).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CouplingSettings {
    /// Drag law by name: di_felice, schiller_naumann, gidaspow, beetstra, wen_yu, koch_hill, rong.
    pub drag: String,
    pub void_fraction: VoidFractionSpec,
    /// Lower clamp on ε (documented in docs/case-file.md).
    pub min_void_fraction: f64,
    pub interpolation: Interpolation,
    pub semi_implicit: bool,
    /// DEM steps per fluid step (None: chosen automatically).
    pub interval: Option<u32>,
}

/// `[fluid]`: the back-end and the liquid. The fluid mesh covers the domain box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FluidSettings {
    pub backend: FluidBackend,
    /// Cells along x, y, z.
    pub cells: [usize; 3],
    /// Per axis the last cell's width over the first's (blockMesh simpleGrading); 1 = uniform.
    /// Only the OpenFOAM back-end solves graded meshes.
    pub grading: [f64; 3],
    /// ρf0, kg/m³.
    pub density: f64,
    /// μs, Pa·s.
    pub viscosity: f64,
    /// μb, Pa·s.
    pub bulk_viscosity: f64,
    /// p0, the reference pressure at ρf0, Pa.
    pub pressure: f64,
    /// n of the Tait equation (7 for water).
    pub tait_exponent: f64,
    /// c0, m/s: B = ρ0 c0² / n.
    pub sound_speed: f64,
    /// Per axis, the low and the high face.
    pub faces: [[FluidFace; 2]; 3],
    /// The weakly-compressible solver's outlet treatment (OpenFOAM has its own patch types).
    pub outlet: OutletTreatment,
    pub cfl: f64,
    /// Fixed fluid Δt (None: the stability limit × cfl).
    pub dt: Option<f64>,
    /// The run stops above this Mach number.
    pub max_mach: f64,
    /// A mean pressure gradient imposed along periodic axes.
    pub mean_pressure_gradient: MeanPressureGradient,
    pub coupling: CouplingSettings,
}

/// `[fluid] mean_pressure_gradient`: what drives or holds a periodic liquid along its periodic
/// axes, where its periodic pressure cannot hold a mean gradient.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum MeanPressureGradient {
    None,
    /// G, Pa/m (zero along axes that are not periodic).
    Fixed(Vec3),
    /// G = ρ_mix g along the periodic axes, ρ_mix the mean density of liquid and particles:
    /// the weight of the whole suspension is carried, as a container's bottom would.
    MixtureWeight,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputSettings {
    /// Write VTK particle frames and the .pvd series.
    pub vtk: bool,
    /// A measured terminal velocity to report beside the computed one (m/s), e.g. Ten Cate's u∞.
    pub experiment_terminal_velocity: Option<f64>,
}

/// The whole case, validated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    pub name: String,
    /// The case file and the folder it is in (relative paths in the case resolve against it).
    pub case_file: PathBuf,
    pub domain_min: Vec3,
    pub domain_max: Vec3,
    pub gravity: Vec3,
    pub materials: Vec<Material>,
    /// Symmetric n × n table over material indices: `pairs[a * n + b]`.
    pub pairs: Vec<PairProps>,
    pub walls: Vec<Wall>,
    /// Per axis, the low and the high face, as the particles see them.
    pub particle_faces: [[ParticleFace; 2]; 3],
    pub particles: ParticleSet,
    /// Particles added during the run.
    pub inserts: Vec<InsertSource>,
    pub time: TimeSettings,
    pub dem: DemSettings,
    pub fluid: FluidSettings,
    pub output: OutputSettings,
    /// Seed of every random generator in the case (fills, velocities).
    pub seed: u64,
    /// Things worth telling the user that do not stop the run.
    pub warnings: Vec<String>,
}

impl Scene {
    /// Per axis, whether it is periodic (for both the liquid and the particles).
    pub fn periodic(&self) -> [bool; 3] {
        self.particle_faces.map(|f| f[0] == ParticleFace::Periodic)
    }

    pub fn pair(&self, a: usize, b: usize) -> PairProps {
        self.pairs[a * self.materials.len() + b]
    }
}
