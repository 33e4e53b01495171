//! The case file exactly as written: the serde schema of `case.toml`.
//!
//! Every struct denies unknown fields so that a misspelt key is an error rather than a silently
//! ignored setting. Nothing is validated here beyond types; `build` turns these into the model.

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;

pub type RawVec3 = [f64; 3];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCase {
    pub name: Option<String>,
    pub seed: Option<u64>,
    pub domain: RawDomain,
    #[serde(default)]
    pub faces: RawFaces,
    #[serde(default)]
    pub walls: Vec<RawWall>,
    pub materials: Vec<RawMaterial>,
    #[serde(default)]
    pub interactions: Vec<RawInteraction>,
    #[serde(default)]
    pub particles: RawParticles,
    pub time: RawTime,
    #[serde(default)]
    pub dem: RawDem,
    #[serde(default)]
    pub fluid: RawFluid,
    #[serde(default)]
    pub output: RawOutput,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDomain {
    pub min: RawVec3,
    pub max: RawVec3,
    pub gravity: Option<RawVec3>,
    pub box_walls: Option<Vec<BoxFace>>,
    pub wall_material: Option<String>,
}

/// One face of the domain box.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
pub enum BoxFace {
    #[serde(rename = "x-")]
    XMinus,
    #[serde(rename = "x+")]
    XPlus,
    #[serde(rename = "y-")]
    YMinus,
    #[serde(rename = "y+")]
    YPlus,
    #[serde(rename = "z-")]
    ZMinus,
    #[serde(rename = "z+")]
    ZPlus,
}

impl BoxFace {
    pub const ALL: [BoxFace; 6] = [
        BoxFace::XMinus,
        BoxFace::XPlus,
        BoxFace::YMinus,
        BoxFace::YPlus,
        BoxFace::ZMinus,
        BoxFace::ZPlus,
    ];

    pub fn name(self) -> &'static str {
        match self {
            BoxFace::XMinus => "x-",
            BoxFace::XPlus => "x+",
            BoxFace::YMinus => "y-",
            BoxFace::YPlus => "y+",
            BoxFace::ZMinus => "z-",
            BoxFace::ZPlus => "z+",
        }
    }

    /// The axis (0, 1, 2) and whether this is the upper face of it.
    pub fn axis(self) -> (usize, bool) {
        match self {
            BoxFace::XMinus => (0, false),
            BoxFace::XPlus => (0, true),
            BoxFace::YMinus => (1, false),
            BoxFace::YPlus => (1, true),
            BoxFace::ZMinus => (2, false),
            BoxFace::ZPlus => (2, true),
        }
    }
}

/// `[faces.x_min]` … `[faces.z_max]` (TOML bare keys cannot hold a `+`): what the liquid and the particles see at each box face.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFaces {
    pub x_min: Option<RawFace>,
    pub x_max: Option<RawFace>,
    pub y_min: Option<RawFace>,
    pub y_max: Option<RawFace>,
    pub z_min: Option<RawFace>,
    pub z_max: Option<RawFace>,
}

impl RawFaces {
    /// Per axis, the low and the high face's table.
    pub fn by_axis(&self) -> [[Option<&RawFace>; 2]; 3] {
        [
            [self.x_min.as_ref(), self.x_max.as_ref()],
            [self.y_min.as_ref(), self.y_max.as_ref()],
            [self.z_min.as_ref(), self.z_max.as_ref()],
        ]
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFace {
    pub fluid: Option<RawFaceFluid>,
    pub particles: Option<RawFaceParticles>,
    /// velocity_inlet: the superficial velocity, m/s.
    pub velocity: Option<RawVec3>,
    /// velocity_inlet: rows [t, ux, uy, uz] instead of one velocity.
    pub schedule: Option<Vec<[f64; 4]>>,
    /// Between schedule rows: "linear" (a ramp) or "step" (held until the next row).
    pub between: Option<RawBetween>,
    /// pressure_outlet: the pressure on the face, Pa.
    pub pressure: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawFaceFluid {
    Wall,
    Slip,
    VelocityInlet,
    PressureOutlet,
    Periodic,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawFaceParticles {
    Wall,
    Open,
    Periodic,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawBetween {
    Linear,
    Step,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawWall {
    pub name: Option<String>,
    pub point: RawVec3,
    pub normal: RawVec3,
    pub material: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    pub name: String,
    pub density: f64,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub restitution: f64,
    pub friction: f64,
    pub rolling_friction: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInteraction {
    pub materials: [String; 2],
    pub restitution: Option<f64>,
    pub friction: Option<f64>,
    pub rolling_friction: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawParticles {
    #[serde(default)]
    pub list: Vec<RawListParticle>,
    #[serde(default)]
    pub file: Vec<RawFile>,
    #[serde(default)]
    pub lattice: Vec<RawLattice>,
    #[serde(default)]
    pub fill: Vec<RawFill>,
    #[serde(default)]
    pub insert: Vec<RawInsert>,
}

/// `[[particles.insert]]`: particles added during the run (docs/case-file.md).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawInsert {
    pub material: String,
    pub diameter: DiameterSpec,
    pub region_min: RawVec3,
    pub region_max: RawVec3,
    pub rate: Option<f64>,
    pub count: Option<u64>,
    pub start: Option<f64>,
    pub end: Option<f64>,
    pub velocity: Option<RawVec3>,
    pub seed: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawListParticle {
    pub material: String,
    pub diameter: f64,
    pub position: RawVec3,
    pub velocity: Option<RawVec3>,
    pub spin: Option<RawVec3>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFile {
    pub path: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLattice {
    pub material: String,
    pub diameter: f64,
    pub origin: RawVec3,
    pub spacing: Spacing,
    pub count: [u64; 3],
    pub velocity: Option<RawVec3>,
    pub random_velocity: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFill {
    pub region_min: RawVec3,
    pub region_max: RawVec3,
    pub seed: Option<u64>,
    pub species: Vec<RawSpecies>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpecies {
    pub material: String,
    pub count: u64,
    pub diameter: DiameterSpec,
    pub velocity: Option<RawVec3>,
}

/// `diameter = 0.001` or `diameter = { distribution = "...", ... }`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum DiameterSpec {
    Fixed(f64),
    Distribution(Distribution),
}

/// Size distributions; all in metres. Normal and lognormal are truncated to `[min, max]`.
#[derive(Clone, Debug, PartialEq, Deserialize, serde::Serialize)]
#[serde(tag = "distribution", rename_all = "lowercase", deny_unknown_fields)]
pub enum Distribution {
    Uniform {
        min: f64,
        max: f64,
    },
    Normal {
        mean: f64,
        std: f64,
        min: f64,
        max: f64,
    },
    Lognormal {
        median: f64,
        sigma: f64,
        min: f64,
        max: f64,
    },
}

/// Lattice spacing: one number for all axes or one per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spacing(pub RawVec3);

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTime {
    pub end: f64,
    #[serde(default)]
    pub dt: RawDt,
    pub dt_fraction: Option<f64>,
    pub output_interval: f64,
    pub checkpoint_interval: Option<f64>,
}

/// `dt = "auto"` or `dt = 1e-5`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum RawDt {
    #[default]
    Auto,
    Fixed(f64),
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDem {
    pub damping: Option<RawDamping>,
    pub skin: Option<f64>,
    pub max_overlap: Option<f64>,
    pub sort_interval: Option<u64>,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RawDamping {
    Exact,
    Liggghts,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFluid {
    pub backend: Option<RawBackend>,
    pub cells: Option<[i64; 3]>,
    pub grading: Option<[f64; 3]>,
    pub density: Option<f64>,
    pub viscosity: Option<f64>,
    pub bulk_viscosity: Option<f64>,
    pub pressure: Option<f64>,
    pub tait_exponent: Option<f64>,
    pub sound_speed: Option<f64>,
    pub walls: Option<RawFluidWall>,
    pub cfl: Option<f64>,
    pub dt: Option<RawDt>,
    pub max_mach: Option<f64>,
    /// How the weakly-compressible solver treats its pressure outlets.
    pub outlet: Option<RawOutlet>,
    /// σ of the characteristic outlet's pressure relaxation.
    pub outlet_relaxation: Option<f64>,
    /// Along periodic axes: [gx, gy, gz] Pa/m, or "mixture_weight".
    pub mean_pressure_gradient: Option<RawMeanGradient>,
    #[serde(default)]
    pub coupling: RawCoupling,
}

#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum RawMeanGradient {
    Vector([f64; 3]),
    Named(String),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawFluidWall {
    NoSlip,
    FreeSlip,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawOutlet {
    Characteristic,
    FixedPressure,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCoupling {
    pub drag: Option<String>,
    pub void_fraction: Option<RawVoidFraction>,
    pub samples: Option<i64>,
    pub bandwidth: Option<f64>,
    pub min_void_fraction: Option<f64>,
    pub interpolation: Option<RawInterpolation>,
    pub exchange: Option<RawExchange>,
    pub interval: Option<RawInterval>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawVoidFraction {
    Centre,
    Divided,
    Kernel,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawInterpolation {
    Trilinear,
    Cell,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawExchange {
    Explicit,
    SemiImplicit,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RawBackend {
    None,
    Wc,
    Openfoam,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    pub vtk: Option<bool>,
    pub experiment_terminal_velocity: Option<f64>,
}

// Hand-written visitors for the "number or something else" keys: serde's untagged enums would
// replace the precise error ("invalid type: string, expected ...") with "did not match any variant".

impl<'de> Deserialize<'de> for DiameterSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = DiameterSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a diameter in m, or a table { distribution = \"uniform\" | \"normal\" | \"lognormal\", ... }",
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(DiameterSpec::Fixed(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(DiameterSpec::Fixed(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(DiameterSpec::Fixed(v as f64))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                let dist = Distribution::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(DiameterSpec::Distribution(dist))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for Spacing {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Spacing;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a spacing in m, or [ax, ay, az]")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(Spacing([v; 3]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(Spacing([v as f64; 3]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(Spacing([v as f64; 3]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
                let a = RawVec3::deserialize(de::value::SeqAccessDeserializer::new(seq))?;
                Ok(Spacing(a))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for RawDt {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawDt;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"auto\" or a time step in s")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                if v == "auto" {
                    Ok(RawDt::Auto)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(RawDt::Fixed(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(RawDt::Fixed(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(RawDt::Fixed(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

/// `[fluid.coupling] interval`: `"auto"` or a whole number of DEM steps per fluid step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RawInterval {
    Auto,
    Steps(i64),
}

impl<'de> Deserialize<'de> for RawInterval {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawInterval;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"auto\" or a whole number of DEM steps per fluid step")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                if v == "auto" {
                    Ok(RawInterval::Auto)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(RawInterval::Steps(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(RawInterval::Steps(v.min(i64::MAX as u64) as i64))
            }
        }
        d.deserialize_any(V)
    }
}
