//! Velocity inlets and pressure outlets: the boundary faces that carry mass.
//!
//! An inlet face's momentum is set at every stage time to ρ0·U(t), U the superficial velocity of
//! its schedule, so the mass flux is fixed whatever ε or ρ is next to it (a bed resting on a
//! distributor does not cut the flow).
//!
//! An outlet face carries its momentum m_b, advanced with the Runge-Kutta stages like the interior
//! by the momentum equation over the half cell between the last cell centre and the face
//! (pressure difference over h/2, gravity on the mean of the two ε ρ, the normal momentum flux
//! one-sided, zero normal viscous stress on the face and the shear of the edges in its plane; no
//! exchange term: the outlet takes it as a wall does). At rest this is exactly the first step of
//! the discrete hydrostatic march, so a column at rest stays at rest.
//!
//! The face pressure p_b closes it. `OutletBc::Characteristic` sets the incoming acoustic Riemann
//! invariant from the boundary values and lets the outgoing one come from inside (the momentum
//! equation): with u_n the outward velocity and Z = ρ c at p_out,
//!     p_b − Z u_n = p_out − Z ū_n,   i.e.  p_b = p_out + Z (u_n − ū_n),
//! the impedance of an infinite duct, so a plane wave leaves without reflection. ū_n follows u_n
//! slowly, dū_n/dt = K (u_n − ū_n) with K = σ c / L (L the box length along the normal), which
//! brings the mean pressure back to p_out over L/(σ c) (the role of Poinsot & Lele's relaxation)
//! while sound, much faster, passes. The condition absorbs energy (p_b − p_out has the sign of the
//! velocity change), which keeps it stable in 3-D. `OutletBc::FixedPressure` holds p_b = p_out,
//! the plain condition, a pressure-release end that reflects a sound wave whole (inverted).
//!
//! The mass that crossed the open faces is integrated with the same Runge-Kutta combination as
//! the cells, so mass(t) − mass(0) − inflow(t) is zero to round-off.

use super::config::{OutletBc, WallBc, WcConfig};
use super::derived::{Cons, Derived};
use super::grid::Grid;
use super::tait::Tait;

/// What lives on the open faces besides the face momenta: the slow mean outward velocity ū_n of
/// each outlet face, and the mass that came in through all open faces (kg, out counted negative).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct OpenState {
    pub u_mean: Vec<f64>,
    pub mass_in: f64,
}

#[derive(Clone, Debug)]
struct Face {
    axis: usize,
    upper: bool,
    kind: Kind,
    /// Index of the face's first value in `OpenState::u_mean` (outlets).
    first: usize,
}

#[derive(Clone, Debug)]
enum Kind {
    Inlet(super::config::VelocitySchedule),
    Outlet { pressure: f64 },
}

#[derive(Clone, Debug, Default)]
pub(crate) struct OpenFaces {
    faces: Vec<Face>,
    outlet: Option<OutletBc>,
    rho0: f64,
    gravity: [f64; 3],
    /// Outlet faces in all: the length of `OpenState::u_mean`.
    pressures: usize,
}

/// The faces of one boundary plane: (face, adjacent cell, next interior face) padded indices.
fn plane(g: &Grid, axis: usize, upper: bool, mut each: impl FnMut(usize, usize, usize)) {
    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
    let sa = g.s[axis];
    let (face, cell, inner) = if upper {
        let n = g.n[axis];
        ((n + 1) * sa, n * sa, n * sa)
    } else {
        (sa, sa, 2 * sa)
    };
    for jc in 1..=g.n[c] {
        for jb in 1..=g.n[b] {
            let t = jb * g.s[b] + jc * g.s[c];
            each(face + t, cell + t, inner + t);
        }
    }
}

impl OpenFaces {
    pub fn new(cfg: &WcConfig, g: &Grid) -> Self {
        let mut out = OpenFaces {
            rho0: cfg.rho0,
            gravity: [cfg.gravity.x, cfg.gravity.y, cfg.gravity.z],
            ..Default::default()
        };
        for axis in 0..3 {
            for (side, w) in cfg.walls[axis].iter().enumerate() {
                let upper = side == 1;
                let kind = match *w {
                    WallBc::Inlet => {
                        let i = cfg.inlets.iter().find(|i| i.axis == axis && i.upper == upper);
                        Kind::Inlet(i.expect("validated: one schedule per inlet").velocity.clone())
                    }
                    WallBc::Outlet { pressure } => {
                        out.outlet = Some(cfg.outlet);
                        Kind::Outlet { pressure }
                    }
                    _ => continue,
                };
                let (first, len) = (out.pressures, g.n[(axis + 1) % 3] * g.n[(axis + 2) % 3]);
                if matches!(kind, Kind::Outlet { .. }) {
                    out.pressures += len;
                }
                out.faces.push(Face {
                    axis,
                    upper,
                    kind,
                    first,
                });
            }
        }
        out
    }

    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    /// The starting state: the liquid at rest at the outlets, nothing came in yet.
    pub fn initial(&self) -> OpenState {
        OpenState {
            u_mean: vec![0.0; self.pressures],
            mass_in: 0.0,
        }
    }

    /// The pressure on an outlet face with outward velocity `un` and mean `u_mean`.
    fn face_pressure(&self, tait: &Tait, pressure: f64, un: f64, u_mean: f64) -> f64 {
        match self.outlet {
            Some(OutletBc::Characteristic { .. }) => {
                let rho = tait.density(pressure).unwrap_or(tait.rho0);
                pressure + rho * tait.sound_speed_sq(rho).sqrt() * (un - u_mean)
            }
            _ => pressure,
        }
    }

    /// Inlet face momenta at time t (before the ghosts and pass 1 read them).
    pub fn set_inlets(&self, g: &Grid, t: f64, c: &mut Cons) {
        for f in &self.faces {
            if let Kind::Inlet(sched) = &f.kind {
                let m = self.rho0 * sched.at(t);
                let ma = &mut c.m[f.axis];
                plane(g, f.axis, f.upper, |face, _, _| ma[face] = m);
            }
        }
    }

    /// After pass 1 and the cell ghosts: the open faces' velocities (pass 1 leaves the top z plane
    /// out) and, on outlets, the ghost pressure that puts p_b on the face.
    pub fn after_derive(&self, g: &Grid, tait: &Tait, c: &Cons, d: &mut Derived) {
        for f in &self.faces {
            let (m, u) = (&c.m[f.axis], &mut d.u[f.axis]);
            plane(g, f.axis, f.upper, |face, cell, _| u[face] = m[face] / c.q[cell]);
            if let Kind::Outlet { pressure } = f.kind {
                let (sa, sg) = (g.s[f.axis], if f.upper { 1.0 } else { -1.0 });
                let mut k = f.first;
                let (p, u) = (&mut d.p, &d.u[f.axis]);
                plane(g, f.axis, f.upper, |face, cell, _| {
                    let ghost = if f.upper { face } else { face - sa };
                    let pb = self.face_pressure(tait, pressure, sg * u[face], c.open.u_mean[k]);
                    p[ghost] = 2.0 * pb - p[cell];
                    k += 1;
                });
            }
        }
    }

    /// The open faces' part of one Runge-Kutta stage W = a U0 + b (U + h L(U)): outlet momenta and
    /// pressures, and the mass that came in. `inp` is U, refreshed into `d`.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &self,
        g: &Grid,
        tait: &Tait,
        start: &Cons,
        inp: &Cons,
        d: &Derived,
        h: f64,
        a: f64,
        b: f64,
        out: &mut Cons,
    ) {
        let mut inflow = 0.0;
        for f in &self.faces {
            let (axis, sg) = (f.axis, if f.upper { 1.0 } else { -1.0 });
            let area = g.cell_volume() * g.ih[axis];
            let m = &inp.m[axis];
            let mut flux = 0.0;
            plane(g, axis, f.upper, |face, _, _| flux += m[face]);
            inflow -= sg * flux * area;
            // Inlet momenta are not advanced: `set_inlets` sets them at each stage time.
            let Kind::Outlet { pressure } = f.kind else {
                continue;
            };
            let relax = match self.outlet {
                Some(OutletBc::Characteristic { relaxation }) => {
                    let rho = tait.density(pressure).unwrap_or(tait.rho0);
                    relaxation * tait.sound_speed_sq(rho).sqrt() / (g.n[axis] as f64 * g.h[axis])
                }
                _ => 0.0,
            };
            let half = 0.5 * g.h[axis];
            let sa = g.s[axis];
            let mut k = f.first;
            let (m0, mo) = (&start.m[axis], &mut out.m[axis]);
            let (um0, umo) = (&start.open.u_mean, &mut out.open.u_mean);
            plane(g, axis, f.upper, |face, cell, inner| {
                let (q_n, p_n, rho_n) = (inp.q[cell], d.p[cell], d.rho[cell]);
                let ghost = if f.upper { face } else { face - sa };
                let pb = 0.5 * (d.p[ghost] + p_n);
                let rho_b = tait.density(pb).unwrap_or(rho_n);
                let q_bar = 0.5 * (q_n / rho_n * rho_b + q_n);
                let (ub, ui) = (m[face] / q_n, d.u[axis][inner]);
                // Momentum flux at the cell centre (the kernel's product of means) and on the face.
                let f_n = 0.25 * (m[face] + m[inner]) * (ub + ui);
                let f_b = m[face] * ub;
                // The viscous stress: no normal viscous stress on the face (its traction is the
                // outlet pressure), the shear of the edges in the face's plane.
                let mut visc = -sg * d.tau_d[axis][cell] / half;
                for b in (0..3).filter(|&b| b != axis) {
                    let t = &d.tau_o[3 - axis - b];
                    visc += (t[face + g.s[b]] - t[face]) * g.ih[b];
                }
                let dm = -sg * (pb - p_n + f_b - f_n) / half + q_bar * self.gravity[axis] + visc;
                mo[face] = a * m0[face] + b * (m[face] + h * dm);
                let um = inp.open.u_mean[k];
                umo[k] = a * um0[k] + b * (um + h * relax * (sg * ub - um));
                k += 1;
            });
        }
        out.open.mass_in = a * start.open.mass_in + b * (inp.open.mass_in + h * inflow);
    }
}
