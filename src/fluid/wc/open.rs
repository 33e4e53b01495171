//! Velocity inlets and pressure outlets: the boundary faces that carry mass.
//!
//! An inlet face's momentum is set at every stage time to ρ0·U(t), U the superficial velocity of
//! its schedule, so the mass flux is fixed whatever ε or ρ is next to it (a bed resting on a
//! distributor does not cut the flow).
//!
//! An outlet face carries two unknowns, its momentum m_b and its pressure p_b, advanced with the
//! Runge-Kutta stages like the interior:
//! - m_b by the momentum equation over the half cell between the last cell centre and the face
//!   (pressure difference over h/2, gravity on the mean of the two ε ρ, the normal momentum flux
//!   one-sided; no viscous or exchange term: the outlet takes those as a wall does). At rest this
//!   is exactly the first step of the discrete hydrostatic march, so a column at rest stays at rest.
//! - p_b by the characteristic (LODI) form of the 1-D equations normal to the face (Thompson 1987,
//!   Poinsot & Lele 1992): with P' = ∂p/∂n − ε ρ g_n and u_n the outward velocity,
//!     L_out = (u_n + c) (P' + ρ c ∂u_n/∂n),   ∂p_b/∂t = −½ (L_out + L_in) − u_n ε ρ g_n,
//!   L_out from one-sided differences inside, and the incoming L_in = K (p_b − p_out),
//!   K = σ c (1 − M²)/L: the outgoing wave leaves, the mean pressure relaxes to p_out over
//!   L/(σ c). `OutletBc::FixedPressure` holds p_b = p_out instead, the plain condition, which
//!   reflects a sound wave whole (inverted).
//!
//! The mass that crossed the open faces is integrated with the same Runge-Kutta combination as
//! the cells, so mass(t) − mass(0) − inflow(t) is zero to round-off.

use super::config::{OutletBc, WallBc, WcConfig};
use super::derived::{Cons, Derived};
use super::grid::Grid;
use super::tait::Tait;

/// What lives on the open faces besides the face momenta: one pressure per outlet face, and
/// the mass that came in through all open faces (kg, out counted negative).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct OpenState {
    pub pb: Vec<f64>,
    pub mass_in: f64,
}

#[derive(Clone, Debug)]
struct Face {
    axis: usize,
    upper: bool,
    kind: Kind,
    /// Index of the face's first pressure in `OpenState::pb` (outlets).
    first: usize,
    /// Mesh faces in the plane.
    len: usize,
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
    /// Outlet pressures in all: the length of `OpenState::pb`.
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
                    len,
                });
            }
        }
        out
    }

    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    /// The starting state: every outlet face at its outlet pressure, nothing came in yet.
    pub fn initial(&self) -> OpenState {
        let mut pb = vec![0.0; self.pressures];
        for f in &self.faces {
            if let Kind::Outlet { pressure } = f.kind {
                pb[f.first..f.first + f.len].iter_mut().for_each(|p| *p = pressure);
            }
        }
        OpenState { pb, mass_in: 0.0 }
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
    pub fn after_derive(&self, g: &Grid, c: &Cons, d: &mut Derived) {
        for f in &self.faces {
            let (m, u) = (&c.m[f.axis], &mut d.u[f.axis]);
            plane(g, f.axis, f.upper, |face, cell, _| u[face] = m[face] / c.q[cell]);
            if matches!(f.kind, Kind::Outlet { .. }) {
                let sa = g.s[f.axis];
                let mut k = f.first;
                let p = &mut d.p;
                plane(g, f.axis, f.upper, |face, cell, _| {
                    let ghost = if f.upper { face } else { face - sa };
                    p[ghost] = 2.0 * c.open.pb[k] - p[cell];
                    k += 1;
                });
            }
        }
    }

    /// The open faces' part of one Runge-Kutta stage W = a U0 + b (U + h L(U)): outlet momenta and
    /// pressures, and the mass that came in. `inp` is U, refreshed into `d`.
    #[allow(clippy::too_many_arguments)]
    pub fn update(&self, g: &Grid, tait: &Tait, start: &Cons, inp: &Cons, d: &Derived, h: f64, a: f64, b: f64, out: &mut Cons) {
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
            let outlet = self.outlet.expect("an outlet sets it");
            let (half, ih) = (0.5 * g.h[axis], g.ih[axis]);
            let length = g.n[axis] as f64 * g.h[axis];
            let gn = sg * self.gravity[axis];
            let mut k = f.first;
            let (m0, mo) = (&start.m[axis], &mut out.m[axis]);
            let (pb0, pbo) = (&start.open.pb, &mut out.open.pb);
            plane(g, axis, f.upper, |face, cell, inner| {
                let (q_n, p_n, rho_n) = (inp.q[cell], d.p[cell], d.rho[cell]);
                let pb = inp.open.pb[k];
                let rho_b = tait.density(pb).unwrap_or(rho_n);
                let c = tait.sound_speed_sq(rho_b).sqrt();
                let q_bar = 0.5 * (q_n / rho_n * rho_b + q_n);
                let (ub, ui) = (m[face] / q_n, d.u[axis][inner]);
                // Outward normal velocities and derivatives.
                let (un, un_in) = (sg * ub, sg * ui);
                let dp = pb - p_n;
                let p_prime = dp / half - gn * q_bar;
                let l_out = (un + c) * (p_prime + rho_b * c * (un - un_in) * ih);
                let dpb = match outlet {
                    OutletBc::Characteristic { relaxation } => {
                        let mach = (un / c).min(1.0);
                        let l_in = relaxation * c * (1.0 - mach * mach) / length * (pb - pressure);
                        -0.5 * (l_out + l_in) - un * gn * q_bar
                    }
                    OutletBc::FixedPressure => 0.0,
                };
                // Momentum flux at the cell centre (the kernel's product of means) and on the face.
                let f_n = 0.25 * (m[face] + m[inner]) * (ub + ui);
                let f_b = m[face] * ub;
                let dm = -sg * (dp + f_b - f_n) / half + q_bar * self.gravity[axis];
                mo[face] = a * m0[face] + b * (m[face] + h * dm);
                pbo[k] = a * pb0[k] + b * (pb + h * dpb);
                k += 1;
            });
        }
        out.open.mass_in = a * start.open.mass_in + b * (inp.open.mass_in + h * inflow);
    }
}
