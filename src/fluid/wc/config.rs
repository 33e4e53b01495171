//! The solver's configuration and its validation.

use serde::{Deserialize, Serialize};

use crate::fluid::FluidError;
use crate::mesh::Vec3;

/// Boundary condition on one face of the box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallBc {
    /// Wall with a tangential velocity (a moving lid); the wall-normal component must be zero
    /// because the box does not change shape.
    NoSlip { velocity: Vec3 },
    /// Zero normal velocity, zero tangential stress.
    FreeSlip,
    /// Periodic: both faces of the axis must be periodic.
    Periodic,
}

impl WallBc {
    pub const STILL: WallBc = WallBc::NoSlip {
        velocity: Vec3::new(0.0, 0.0, 0.0),
    };
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WcConfig {
    /// Reference density ρ0, kg/m³.
    pub rho0: f64,
    /// Reference pressure p0 at ρ0, Pa.
    pub p0: f64,
    /// Tait exponent (7 for water).
    pub n: f64,
    /// Sound speed c0 at ρ0, m/s.
    pub sound_speed: f64,
    /// Shear viscosity μs, Pa·s.
    pub mu_s: f64,
    /// Bulk viscosity μb, Pa·s.
    pub mu_b: f64,
    pub gravity: Vec3,
    /// Acoustic Courant number.
    pub cfl: f64,
    /// Fixed sub-step, or None for the stable Δt.
    pub dt: Option<f64>,
    /// Per axis (x, y, z), the low and the high face.
    pub walls: [[WallBc; 2]; 3],
    /// The run stops with an error when |u|/c exceeds this.
    pub max_mach: f64,
}

impl Default for WcConfig {
    /// Water at rest in a closed box, gauge pressure, c0 lowered for weak compressibility.
    fn default() -> Self {
        WcConfig {
            rho0: 1000.0,
            p0: 0.0,
            n: 7.0,
            sound_speed: 20.0,
            mu_s: 1.0e-3,
            mu_b: 0.0,
            gravity: Vec3::new(0.0, 0.0, -9.81),
            cfl: 0.5,
            dt: None,
            walls: [[WallBc::STILL; 2]; 3],
            max_mach: 0.3,
        }
    }
}

impl WcConfig {
    pub(crate) fn validate(&self) -> Result<(), FluidError> {
        let bad = |msg: String| Err(FluidError::InvalidConfig(msg));
        let positive = [
            ("rho0", self.rho0),
            ("n", self.n),
            ("sound_speed", self.sound_speed),
            ("cfl", self.cfl),
            ("max_mach", self.max_mach),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} = {v} must be finite and > 0"));
            }
        }
        for (name, v) in [("mu_s", self.mu_s), ("mu_b", self.mu_b), ("p0", self.p0.abs())] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} = {v} must be finite and >= 0 (p0: finite)"));
            }
        }
        if self.cfl > 1.0 {
            return bad(format!(
                "cfl = {} must be ≤ 1 (≤ 0.5 keeps SSP-RK3 stable in 3-D)",
                self.cfl
            ));
        }
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return bad(format!("gravity {:?} must be finite", self.gravity));
        }
        if let Some(dt) = self.dt {
            if !(dt.is_finite() && dt > 0.0) {
                return bad(format!("dt = {dt} must be finite and > 0, or \"auto\""));
            }
        }
        const AXIS: [&str; 3] = ["x", "y", "z"];
        for (a, sides) in self.walls.iter().enumerate() {
            let periodic = sides.map(|s| s == WallBc::Periodic);
            if periodic[0] != periodic[1] {
                return bad(format!("{} axis: periodic must be set on both faces", AXIS[a]));
            }
            for s in sides {
                if let WallBc::NoSlip { velocity } = s {
                    if !velocity.iter().all(|v| v.is_finite()) {
                        return bad(format!("{} wall velocity {velocity:?} must be finite", AXIS[a]));
                    }
                    if velocity[a] != 0.0 {
                        return bad(format!(
                            "{} wall velocity {velocity:?} has a wall-normal component; only tangential motion is allowed",
                            AXIS[a]
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    pub(crate) fn periodic(&self, axis: usize) -> bool {
        self.walls[axis][0] == WallBc::Periodic
    }
}
