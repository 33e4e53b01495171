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
    /// A velocity inlet: the face's mass flux is ρ0 times the superficial velocity of its
    /// `WcConfig::inlets` schedule, whatever ε and ρ are next to it; tangential velocity zero.
    Inlet,
    /// A pressure outlet at `pressure` (Pa), treated as `WcConfig::outlet` says.
    Outlet { pressure: f64 },
}

/// An inlet's superficial velocity along +axis (m/s) in time: (t, U) rows, t increasing; the
/// first row holds before it, the last after it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VelocitySchedule {
    pub rows: Vec<(f64, f64)>,
    /// Linear between rows (a ramp), or each row held until the next (steps).
    pub linear: bool,
}

impl VelocitySchedule {
    pub fn constant(u: f64) -> Self {
        VelocitySchedule {
            rows: vec![(0.0, u)],
            linear: true,
        }
    }

    pub fn at(&self, t: f64) -> f64 {
        let r = &self.rows;
        let next = r.partition_point(|&(ti, _)| ti <= t);
        match next {
            0 => r[0].1,
            n if n == r.len() => r[n - 1].1,
            n if self.linear => {
                let ((t0, u0), (t1, u1)) = (r[n - 1], r[n]);
                u0 + (u1 - u0) * (t - t0) / (t1 - t0)
            }
            n => r[n - 1].1,
        }
    }
}

/// The velocity schedule of the inlet on face `upper` of `axis`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InletBc {
    pub axis: usize,
    pub upper: bool,
    pub velocity: VelocitySchedule,
}

/// How pressure outlets behave for sound.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum OutletBc {
    /// Characteristic (Poinsot & Lele 1992): the outgoing wave leaves, the incoming one is
    /// K (p − p_out) with K = σ c (1 − M²)/L, which holds the mean pressure without reflecting sound.
    Characteristic { relaxation: f64 },
    /// The face pressure held at p_out: a pressure-release end, sound reflects inverted.
    FixedPressure,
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
    /// One schedule per `WallBc::Inlet` face.
    pub inlets: Vec<InletBc>,
    pub outlet: OutletBc,
    /// The run stops with an error when |u|/c exceeds this.
    pub max_mach: f64,
    /// G, Pa/m: a mean pressure gradient imposed along periodic axes, where the periodic
    /// pressure cannot hold one. The pressure is p' + G·x with p' periodic: the liquid's
    /// momentum gets −G, and `pressure_gradient` reports ∇p' + G (what the particles feel).
    pub mean_pressure_gradient: Vec3,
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
            inlets: Vec::new(),
            outlet: OutletBc::Characteristic { relaxation: 0.25 },
            max_mach: 0.3,
            mean_pressure_gradient: Vec3::zeros(),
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
        for a in 0..3 {
            let g = self.mean_pressure_gradient[a];
            if !g.is_finite() || (g != 0.0 && !self.periodic(a)) {
                return bad(format!(
                    "mean_pressure_gradient {:?}: a mean gradient is imposed only along periodic axes ({} is not)",
                    self.mean_pressure_gradient.as_slice(),
                    ["x", "y", "z"][a]
                ));
            }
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
            for (side, s) in sides.iter().enumerate() {
                let schedules = self
                    .inlets
                    .iter()
                    .filter(|i| i.axis == a && i.upper == (side == 1))
                    .count();
                let inlet = *s == WallBc::Inlet;
                if schedules != inlet as usize {
                    return bad(format!(
                        "{} axis face {side}: {schedules} inlet schedules for a face that is {}an inlet",
                        AXIS[a],
                        if inlet { "" } else { "not " }
                    ));
                }
                if let WallBc::Outlet { pressure } = s {
                    if !pressure.is_finite() {
                        return bad(format!("{} outlet pressure {pressure} must be finite", AXIS[a]));
                    }
                }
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
        for i in &self.inlets {
            let ok = !i.velocity.rows.is_empty()
                && i.velocity.rows.iter().all(|r| r.0.is_finite() && r.1.is_finite())
                && i.velocity.rows.windows(2).all(|w| w[0].0 < w[1].0);
            if !ok {
                return bad(format!(
                    "the inlet schedule {:?} needs finite rows with increasing times",
                    i.velocity.rows
                ));
            }
        }
        if let OutletBc::Characteristic { relaxation } = self.outlet {
            if !(relaxation.is_finite() && relaxation >= 0.0) {
                return bad(format!("outlet relaxation σ = {relaxation} must be finite and >= 0"));
            }
        }
        Ok(())
    }

    pub(crate) fn periodic(&self, axis: usize) -> bool {
        self.walls[axis][0] == WallBc::Periodic
    }
}

#[cfg(test)]
mod tests {
    use super::VelocitySchedule;

    /// The inlet schedule: the first row before it, the last after it, a ramp or steps between.
    #[test]
    fn an_inlet_schedule_ramps_or_steps_between_its_rows() {
        let rows = vec![(1.0, 0.002), (3.0, 0.006)];
        let ramp = VelocitySchedule {
            rows: rows.clone(),
            linear: true,
        };
        let steps = VelocitySchedule { rows, linear: false };
        for s in [&ramp, &steps] {
            assert_eq!(s.at(0.0), 0.002);
            assert_eq!(s.at(1.0), 0.002);
            assert_eq!(s.at(3.0), 0.006);
            assert_eq!(s.at(9.0), 0.006);
        }
        assert!((ramp.at(2.0) - 0.004).abs() < 1e-15);
        assert!((ramp.at(2.5) - 0.005).abs() < 1e-15);
        assert_eq!(steps.at(2.999), 0.002);
        assert_eq!(VelocitySchedule::constant(0.01).at(5.0), 0.01);
    }
}
