//! The wc solver's state for a checkpoint: what the next `advance` reads, bit for bit, so that a
//! restored run continues exactly as the uninterrupted one.
//!
//! Saved: the conserved state between sub-steps (q = ερ and the face momenta, ghosts included, the
//! outlets' mean velocities and the mass that came in through open faces), ε
//! at both ends of the next advance, the exchange terms it holds, the cell outputs the coupling
//! reads, the derived ρ, p, u the accessors report, and the counters. Not saved: the other two
//! Runge-Kutta buffers and the viscous stresses, which every stage rewrites before reading, and
//! the configuration, which comes from the case file (the checkpoint's case fingerprint guards it).

use super::derived::Stats;
use super::solver::WcSolver;
use crate::fluid::FluidError;
use crate::mesh::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Serialize)]
struct StateRef<'a> {
    cells: [usize; 3],
    q: &'a [f64],
    m: &'a [Vec<f64>; 3],
    open_u_mean: &'a [f64],
    open_mass_in: f64,
    eps: &'a [Vec<f64>; 2],
    ex_force: &'a [Vec<f64>; 3],
    ex_k: &'a [Vec<f64>; 3],
    ex_s: &'a [Vec<f64>; 3],
    ex_has_drag: bool,
    rho: &'a [f64],
    p: &'a [f64],
    u: &'a [Vec<f64>; 3],
    out_velocity: &'a [Vec3],
    out_pressure: &'a [f64],
    out_grad_p: &'a [Vec3],
    out_div_tau: &'a [Vec3],
    time: f64,
    steps: u64,
    seen_mach: f64,
    seen_drho: f64,
    last: Stats,
    pending: Option<String>,
}

#[derive(Deserialize)]
struct State {
    cells: [usize; 3],
    q: Vec<f64>,
    m: [Vec<f64>; 3],
    open_u_mean: Vec<f64>,
    open_mass_in: f64,
    eps: [Vec<f64>; 2],
    ex_force: [Vec<f64>; 3],
    ex_k: [Vec<f64>; 3],
    ex_s: [Vec<f64>; 3],
    ex_has_drag: bool,
    rho: Vec<f64>,
    p: Vec<f64>,
    u: [Vec<f64>; 3],
    out_velocity: Vec<Vec3>,
    out_pressure: Vec<f64>,
    out_grad_p: Vec<Vec3>,
    out_div_tau: Vec<Vec3>,
    time: f64,
    steps: u64,
    seen_mach: f64,
    seen_drho: f64,
    last: Stats,
    pending: Option<String>,
}

impl WcSolver {
    pub fn save_state(&self) -> Result<Vec<u8>, FluidError> {
        let s = StateRef {
            cells: self.grid.n,
            q: &self.bufs[0].q,
            m: &self.bufs[0].m,
            open_u_mean: &self.bufs[0].open.u_mean,
            open_mass_in: self.bufs[0].open.mass_in,
            eps: &self.eps,
            ex_force: &self.ex.force,
            ex_k: &self.ex.k,
            ex_s: &self.ex.s,
            ex_has_drag: self.ex.has_drag,
            rho: &self.der.rho,
            p: &self.der.p,
            u: &self.der.u,
            out_velocity: &self.out.velocity,
            out_pressure: &self.out.pressure,
            out_grad_p: &self.out.grad_p,
            out_div_tau: &self.out.div_tau,
            time: self.time,
            steps: self.steps,
            seen_mach: self.seen_mach,
            seen_drho: self.seen_drho,
            last: self.last,
            pending: self.pending.as_ref().map(|e| e.to_string()),
        };
        postcard::to_allocvec(&s).map_err(|e| FluidError::State(format!("cannot encode the wc state: {e}")))
    }

    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<(), FluidError> {
        let s: State =
            postcard::from_bytes(bytes).map_err(|e| FluidError::State(format!("cannot decode the wc state: {e}")))?;
        if s.cells != self.grid.n {
            return Err(FluidError::State(format!(
                "it has {:?} cells, the case {:?}",
                s.cells, self.grid.n
            )));
        }
        let (len, cells) = (self.grid.len, self.grid.n_cells());
        let padded = [&s.q, &s.rho, &s.p]
            .into_iter()
            .chain(&s.m)
            .chain(&s.eps)
            .chain(&s.ex_force)
            .chain(&s.ex_k)
            .chain(&s.ex_s)
            .chain(&s.u)
            .all(|v| v.len() == len);
        let compact = s.out_pressure.len() == cells
            && [&s.out_velocity, &s.out_grad_p, &s.out_div_tau]
                .iter()
                .all(|v| v.len() == cells);
        if !(padded && compact && s.open_u_mean.len() == self.bufs[0].open.u_mean.len()) {
            return Err(FluidError::State("its field lengths do not match the mesh".into()));
        }
        self.bufs[0].q = s.q;
        self.bufs[0].m = s.m;
        self.bufs[0].open.u_mean = s.open_u_mean;
        self.bufs[0].open.mass_in = s.open_mass_in;
        self.eps = s.eps;
        self.ex.force = s.ex_force;
        self.ex.k = s.ex_k;
        self.ex.s = s.ex_s;
        self.ex.has_drag = s.ex_has_drag;
        self.der.rho = s.rho;
        self.der.p = s.p;
        self.der.u = s.u;
        self.out.velocity = s.out_velocity;
        self.out.pressure = s.out_pressure;
        self.out.grad_p = s.out_grad_p;
        self.out.div_tau = s.out_div_tau;
        self.time = s.time;
        self.steps = s.steps;
        self.seen_mach = s.seen_mach;
        self.seen_drho = s.seen_drho;
        self.last = s.last;
        // The snapshot holds ρ, p and u but not every derived field: refresh at the next advance.
        self.current = None;
        self.pending = s.pending.map(FluidError::InvalidInput);
        Ok(())
    }
}
