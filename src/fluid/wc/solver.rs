//! `WcSolver`: the state, the SSP-RK3 sub-stepping loop and the `FluidSolver` interface.
//!
//! SSP-RK3 rather than Heun: central fluxes without artificial dissipation put the acoustic and
//! advective eigenvalues on the imaginary axis, where Heun (RK2) amplifies every mode slightly
//! (|G|² = 1 + z⁴/4) while SSP-RK3 is stable up to |z| = √3, and its convex Euler stages keep
//! the implicit drag stable and the mass sum exact.

use super::boundary::Boundary;
use super::config::{WallBc, WcConfig};
use super::derived::{derive, Cons, Derived, Stats};
use super::exchange::FaceExchange;
use super::fluxes::Kernel;
use super::grid::Grid;
use super::hydrostatic::hydrostatic_q;
use super::open::OpenFaces;
use super::outputs::CellOutputs;
use super::tait::Tait;
use super::viscous::{stresses, Viscosity};
use crate::fluid::{ExchangeFields, FluidError, FluidSolver, StepReport};
use crate::mesh::{RectilinearMesh, Vec3};

/// (a, b) of W = a U0 + b (U + Δt L(U)) per stage, and the stage time as a fraction of Δt.
const STAGES: [(f64, f64, f64); 3] = [(0.0, 1.0, 0.0), (0.75, 0.25, 1.0), (1.0 / 3.0, 2.0 / 3.0, 0.5)];

pub struct WcSolver {
    mesh: RectilinearMesh,
    cfg: WcConfig,
    tait: Tait,
    pub(super) grid: Grid,
    bnd: Boundary,
    open: OpenFaces,
    visc: Viscosity,
    periodic: [bool; 3],
    /// Per axis, whether the low and high boundary faces have a momentum equation (outputs.rs).
    live_ends: [[bool; 2]; 3],
    first_face: [usize; 3],
    /// Runge-Kutta buffers; bufs[0] is the current state between sub-steps.
    pub(super) bufs: [Cons; 3],
    pub(super) der: Derived,
    pub(super) ex: FaceExchange,
    /// ε (padded) at the start and at the end of the next advance.
    pub(super) eps: [Vec<f64>; 2],
    pub(super) out: CellOutputs,
    pub(super) time: f64,
    pub(super) steps: u64,
    pub(super) seen_mach: f64,
    pub(super) seen_drho: f64,
    pub(super) last: Stats,
    /// The statistics of `refresh(0, 0.0)` while `der` holds that refresh's fields, i.e. while
    /// bufs[0] and eps[0] are unchanged since it ran: the first refresh of the next advance
    /// (the same state at the same ε) is then skipped. Not stored in snapshots.
    pub(super) current: Option<Stats>,
    /// Bad input from a setter without a Result, reported by the next advance.
    pub(super) pending: Option<FluidError>,
}

impl WcSolver {
    pub fn new(mesh: RectilinearMesh, cfg: WcConfig) -> Result<Self, FluidError> {
        cfg.validate()?;
        let grid = Grid::from_mesh(&mesh)?;
        let tait = Tait::new(cfg.rho0, cfg.p0, cfg.n, cfg.sound_speed);
        let periodic = [cfg.periodic(0), cfg.periodic(1), cfg.periodic(2)];
        let open = OpenFaces::new(&cfg, &grid);
        let mut bufs = [
            Cons::new(&grid, cfg.rho0),
            Cons::new(&grid, cfg.rho0),
            Cons::new(&grid, cfg.rho0),
        ];
        for b in &mut bufs {
            b.open = open.initial();
        }
        let mut s = WcSolver {
            tait,
            bnd: Boundary::new(&cfg),
            open,
            visc: Viscosity {
                mu: cfg.mu_s,
                lambda: cfg.mu_b - 2.0 / 3.0 * cfg.mu_s,
            },
            periodic,
            live_ends: cfg
                .walls
                .map(|a| a.map(|w| matches!(w, WallBc::Periodic | WallBc::Outlet { .. }))),
            first_face: periodic.map(|p| if p { 1 } else { 2 }),
            bufs,
            der: Derived::new(&grid),
            ex: FaceExchange::new(&grid),
            eps: [vec![1.0; grid.len], vec![1.0; grid.len]],
            out: CellOutputs::new(&grid),
            time: 0.0,
            steps: 0,
            seen_mach: 0.0,
            seen_drho: 0.0,
            last: Stats::default(),
            current: None,
            pending: None,
            mesh,
            cfg,
            grid,
        };
        let g = s.cfg.mean_pressure_gradient;
        if g != Vec3::zeros() {
            s.ex.set_drive(&s.grid, [-g.x, -g.y, -g.z]);
        }
        s.sync()?;
        if let Some(dt) = s.cfg.dt {
            s.check_fixed_dt(dt, &s.last)?;
        }
        Ok(s)
    }

    pub fn config(&self) -> &WcConfig {
        &self.cfg
    }

    pub fn tait(&self) -> &Tait {
        &self.tait
    }

    /// Initial state at rest in exact discrete hydrostatic balance with the configured gravity
    /// (which must point along a mesh axis), p = p0 at the top face of the box.
    pub fn set_hydrostatic(&mut self) -> Result<(), FluidError> {
        // A periodic axis holds no hydrostatic stratification (its pressure is periodic): the
        // liquid starts at uniform pressure along it, its weight balanced by the mean gradient
        // (`mean_pressure_gradient`) or not at all.
        let g = [0, 1, 2].map(|a| if self.periodic[a] { 0.0 } else { self.cfg.gravity[a] });
        hydrostatic_q(
            &self.grid,
            &self.tait,
            g,
            self.tait.p0,
            &self.eps[0],
            &mut self.bufs[0].q,
        )?;
        for m in &mut self.bufs[0].m {
            m.iter_mut().for_each(|v| *v = 0.0);
        }
        self.sync()
    }

    /// Initial density per cell (kg/m³), keeping the face velocities.
    pub fn set_density(&mut self, rho: &[f64]) -> Result<(), FluidError> {
        self.check_cells("density", rho, |r| r > 0.0)?;
        let u = self.der.u.clone();
        let eps = &self.eps[0];
        let q = &mut self.bufs[0].q;
        self.grid.for_cells(|c, f| q[f] = eps[f] * rho[c]);
        self.set_momentum(&u)
    }

    /// Initial void fraction (0 < ε ≤ 1) before the first advance: unlike `set_void_fraction` it
    /// keeps ρ (and u), i.e. it removes fluid mass where particles sit instead of compressing it.
    pub fn set_initial_void_fraction(&mut self, eps: &[f64]) -> Result<(), FluidError> {
        self.check_cells("void fraction", eps, |e| e > 0.0 && e <= 1.0)?;
        let u = self.der.u.clone();
        let (q, rho) = (&mut self.bufs[0].q, &self.der.rho);
        let [e0, e1] = &mut self.eps;
        self.grid.for_cells(|c, f| {
            e0[f] = eps[c];
            e1[f] = eps[c];
            q[f] = eps[c] * rho[f];
        });
        self.set_momentum(&u)
    }

    /// Initial velocity from cell-centred values: each face takes the mean of its two cells (wall
    /// faces stay at zero normal velocity).
    pub fn set_velocity(&mut self, vel: &[Vec3]) -> Result<(), FluidError> {
        let n = self.grid.n_cells();
        if vel.len() != n || !vel.iter().all(|v| v.iter().all(|x| x.is_finite())) {
            return Err(FluidError::InvalidInput(format!(
                "velocity needs {n} finite values, got {} values",
                vel.len()
            )));
        }
        let g = &self.grid;
        let compact = [1, g.n[0], g.n[0] * g.n[1]];
        let mut u = self.der.u.clone();
        g.for_cells(|c, f| {
            let ijk = [c % g.n[0], (c / g.n[0]) % g.n[1], c / (g.n[0] * g.n[1])];
            for a in 0..3 {
                let left = if ijk[a] > 0 {
                    Some(c - compact[a])
                } else if self.periodic[a] {
                    Some(c + (g.n[a] - 1) * compact[a])
                } else {
                    None
                };
                u[a][f] = left.map_or(0.0, |l| 0.5 * (vel[l][a] + vel[c][a]));
            }
        });
        self.set_momentum(&u)
    }

    /// Initial velocity from a function of position, sampled at the face centres of each component.
    pub fn set_velocity_with(&mut self, field: impl Fn(Vec3) -> Vec3) -> Result<(), FluidError> {
        let (g, min) = (&self.grid, self.mesh.min());
        let mut u = self.der.u.clone();
        g.for_cells(|_, f| {
            let [i, j, k] = g.ijk_of(f);
            let centre = Vec3::new(
                min.x + (i as f64 + 0.5) * g.h[0],
                min.y + (j as f64 + 0.5) * g.h[1],
                min.z + (k as f64 + 0.5) * g.h[2],
            );
            for a in 0..3 {
                let mut x = centre;
                x[a] -= 0.5 * g.h[a];
                u[a][f] = field(x)[a];
            }
        });
        if !u.iter().all(|c| c.iter().all(|v| v.is_finite())) {
            return Err(FluidError::InvalidInput(
                "velocity field returned non-finite values".into(),
            ));
        }
        self.set_momentum(&u)
    }

    /// The normal velocity on mesh face (i, j, k) of `axis` (index along `axis` 0..=n, the other
    /// two cell indices), as of the end of the last advance.
    pub fn face_velocity(&self, axis: usize, ijk: [usize; 3]) -> Option<f64> {
        let n = self.grid.n;
        let ok = (0..3).all(|a| if a == axis { ijk[a] <= n[a] } else { ijk[a] < n[a] });
        (axis < 3 && ok).then(|| self.der.u[axis][self.grid.cell(ijk[0], ijk[1], ijk[2])])
    }

    /// Cell densities ρ (mesh order).
    pub fn density(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.grid.n_cells()];
        self.grid.for_cells(|c, f| out[c] = self.der.rho[f]);
        out
    }

    fn check_cells(&self, what: &str, v: &[f64], ok: impl Fn(f64) -> bool) -> Result<(), FluidError> {
        let n = self.grid.n_cells();
        if v.len() != n {
            return Err(FluidError::InvalidInput(format!(
                "{what} has {} values, the mesh has {n} cells",
                v.len()
            )));
        }
        match v.iter().position(|&x| !(x.is_finite() && ok(x))) {
            Some(c) => {
                let ijk = self.mesh.ijk(c);
                Err(FluidError::InvalidInput(format!(
                    "{what} {} in cell ({}, {}, {}) is out of range",
                    v[c], ijk[0], ijk[1], ijk[2]
                )))
            }
            None => Ok(()),
        }
    }

    /// m = (ε ρ)_f u on every face with a momentum equation, from face velocities `u`.
    fn set_momentum(&mut self, u: &[Vec<f64>; 3]) -> Result<(), FluidError> {
        let g = &self.grid;
        let c = &mut self.bufs[0];
        self.bnd.fill_cells(g, &mut c.q);
        let first = self.first_face;
        g.for_cells(|_, f| {
            let pad = g.ijk_of(f).map(|x| x + 1);
            for a in 0..3 {
                c.m[a][f] = if pad[a] >= first[a] {
                    0.5 * (c.q[f - g.s[a]] + c.q[f]) * u[a][f]
                } else {
                    0.0
                };
            }
        });
        self.sync()
    }

    /// The cell outputs of the current derived fields; the pressure gradient with the imposed
    /// mean one, which the periodic pressure field does not hold.
    fn update_outputs(&mut self) {
        self.out.update(&self.grid, self.live_ends, &self.der);
        let g = self.cfg.mean_pressure_gradient;
        if g != Vec3::zeros() {
            self.out.grad_p.iter_mut().for_each(|x| *x += g);
        }
    }

    /// Derived fields and cell outputs for the current state.
    fn sync(&mut self) -> Result<(), FluidError> {
        let st = self.refresh(0, 0.0, self.time);
        self.current = None;
        self.check(&st, self.time)?;
        self.last = st;
        self.current = Some(st);
        self.update_outputs();
        Ok(())
    }

    /// Inlets, ghosts, pass 1 and pass 2 for buffer `buf` at time `time`, ε(θ).
    fn refresh(&mut self, buf: usize, theta: f64, time: f64) -> Stats {
        let WcSolver {
            grid,
            bnd,
            open,
            tait,
            visc,
            bufs,
            der,
            eps,
            ..
        } = self;
        let c = &mut bufs[buf];
        // At θ = 1 exactly ε1 (ε0 + 1·(ε1 − ε0) is ε1 only while ε1/ε0 is within [1/2, 2], where
        // the difference is exact), so that the end of an advance is the same state as the start
        // of the next (see `current`).
        let (eps, theta) = if theta == 1.0 {
            ([&eps[1], &eps[1]], 0.0)
        } else {
            ([&eps[0], &eps[1]], theta)
        };
        open.set_inlets(grid, time, c);
        bnd.fill_cells(grid, &mut c.q);
        for m in &mut c.m {
            bnd.fill_periodic(grid, m);
        }
        let s1 = derive(grid, tait, c, [eps[0], eps[1]], theta, der);
        if s1.bad_rho != usize::MAX {
            return s1;
        }
        bnd.fill_cells(grid, &mut der.p);
        open.after_derive(grid, tait, c, der);
        bnd.fill_periodic(grid, &mut der.div_m);
        for (a, u) in der.u.iter_mut().enumerate() {
            bnd.fill_velocity(grid, a, u);
        }
        // Mach number and wave speeds only where they are used: the state at the start of a
        // sub-step sets its Δt and is what the Mach limit judges; the stages in between are not
        // states of the flow (finiteness is still checked at every stage).
        let s2 = stresses(grid, tait, *visc, &c.q, der, buf == 0);
        for t in &mut der.tau_d {
            bnd.fill_periodic(grid, t);
        }
        let mut st = Stats::merge(s1, s2);
        st.max_drho = s1.max_drho;
        st
    }

    fn check(&self, st: &Stats, time: f64) -> Result<(), FluidError> {
        let cell = |i: usize| self.grid.ijk_of(i);
        let min = self.mesh.min();
        let centre = |i: usize| {
            let ijk = cell(i);
            [0, 1, 2].map(|a| min[a] + (ijk[a] as f64 + 0.5) * self.grid.h[a])
        };
        if st.bad_rho != usize::MAX {
            return Err(FluidError::NonFinite {
                quantity: "density ρ = ερ/ε",
                cell: cell(st.bad_rho),
                position: centre(st.bad_rho),
                time,
            });
        }
        if st.bad_u != usize::MAX {
            return Err(FluidError::NonFinite {
                quantity: "velocity",
                cell: cell(st.bad_u),
                position: centre(st.bad_u),
                time,
            });
        }
        if st.max_mach > self.cfg.max_mach {
            return Err(FluidError::MachLimit {
                mach: st.max_mach,
                limit: self.cfg.max_mach,
                cell: cell(st.mach_cell),
                position: centre(st.mach_cell),
                time,
            });
        }
        Ok(())
    }

    /// (acoustic, viscous) stable Δt for a state.
    fn limits(&self, st: &Stats) -> (f64, f64) {
        let h = self.grid.h_min();
        let acoustic = self.cfg.cfl * h / (st.max_c + st.max_u);
        let mu_eff = self.cfg.mu_b + 4.0 / 3.0 * self.cfg.mu_s;
        let viscous = if mu_eff > 0.0 {
            st.min_q * h * h / (6.0 * mu_eff)
        } else {
            f64::INFINITY
        };
        (acoustic, viscous)
    }

    fn check_fixed_dt(&self, dt: f64, st: &Stats) -> Result<(), FluidError> {
        let (acoustic, viscous) = self.limits(st);
        if dt > acoustic {
            return Err(FluidError::DtAboveLimit {
                dt,
                limit: acoustic,
                limit_name: "acoustic",
                formula: "CFL·Δx/(c+|u|)",
            });
        }
        if dt > viscous {
            return Err(FluidError::DtAboveLimit {
                dt,
                limit: viscous,
                limit_name: "viscous",
                formula: "ερ·Δx²/(6 (μb + 4/3 μs))",
            });
        }
        Ok(())
    }

    fn note(&mut self, st: &Stats, rep: &mut StepReport) {
        rep.max_mach = rep.max_mach.max(st.max_mach);
        rep.max_density_variation = rep.max_density_variation.max(st.max_drho);
        self.seen_mach = self.seen_mach.max(st.max_mach);
        self.seen_drho = self.seen_drho.max(st.max_drho);
    }

    /// Pass 3 of stage `stage` (0, 1, 2) with sub-step h.
    fn update(&mut self, stage: usize, h: f64) {
        let (a, b, _) = STAGES[stage];
        let [b0, b1, b2] = &mut self.bufs;
        let (inp, out): (&Cons, &mut Cons) = match stage {
            0 => (&*b0, b1),
            1 => (&*b1, b2),
            _ => (&*b2, b1),
        };
        let gr = self.cfg.gravity;
        Kernel {
            g: &self.grid,
            start: b0,
            inp,
            d: &self.der,
            ex: &self.ex,
            gravity: [gr.x, gr.y, gr.z],
            first_face: self.first_face,
            dt: h,
            a,
            b,
        }
        .run(out);
        if !self.open.is_empty() {
            self.open
                .update(&self.grid, &self.tait, b0, inp, &self.der, h, a, b, out);
        }
    }

    /// One SSP-RK3 sub-step from t; stage 0's derived fields are already current.
    fn rk3(&mut self, t: f64, h: f64, t0: f64, span: f64, rep: &mut StepReport) -> Result<(), FluidError> {
        self.update(0, h);
        for stage in 1..3 {
            let ts = t + STAGES[stage].2 * h;
            let st = self.refresh(stage, (ts - t0) / span, ts);
            self.check(&st, ts)?;
            self.note(&st, rep);
            self.update(stage, h);
        }
        self.bufs.swap(0, 1);
        Ok(())
    }
}

impl FluidSolver for WcSolver {
    fn mesh(&self) -> &RectilinearMesh {
        &self.mesh
    }

    fn set_initial_void_fraction(&mut self, eps: &[f64]) -> Result<(), FluidError> {
        // The inherent method (path resolution prefers it over this trait method).
        WcSolver::set_initial_void_fraction(self, eps)
    }

    fn set_void_fraction(&mut self, eps: &[f64]) {
        match self.check_cells("void fraction", eps, |e| e > 0.0 && e <= 1.0) {
            Ok(()) => {
                let e1 = &mut self.eps[1];
                self.grid.for_cells(|c, f| e1[f] = eps[c]);
            }
            Err(e) => self.pending = Some(e),
        }
    }

    fn set_exchange(&mut self, ex: &ExchangeFields) {
        if let Err(e) = self.ex.set(&self.grid, self.periodic, ex) {
            self.pending = Some(e);
        }
    }

    fn advance(&mut self, dt: f64) -> Result<StepReport, FluidError> {
        if let Some(e) = self.pending.take() {
            return Err(e);
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(FluidError::InvalidInput(format!(
                "advance dt = {dt} must be finite and > 0"
            )));
        }
        let (t0, t_end) = (self.time, self.time + dt);
        let mut rep = StepReport::default();
        let mut t = t0;
        let mut reuse = self.current.take();
        loop {
            // The first sub-step starts from the state the last advance (or `sync`) refreshed.
            let st = match reuse.take() {
                Some(st) => st,
                None => self.refresh(0, (t - t0) / dt, t),
            };
            self.check(&st, t)?;
            self.note(&st, &mut rep);
            let h_max = match self.cfg.dt {
                Some(fixed) => {
                    self.check_fixed_dt(fixed, &st)?;
                    fixed
                }
                None => {
                    let (a, v) = self.limits(&st);
                    a.min(v)
                }
            };
            let remaining = t_end - t;
            // Equal sub-steps over what is left, none above h_max (no sliver at the end).
            let n_left = (remaining / h_max * (1.0 - 1e-12)).ceil().max(1.0);
            let h = remaining / n_left;
            self.rk3(t, h, t0, dt, &mut rep)?;
            rep.sub_steps += 1;
            self.steps += 1;
            if n_left <= 1.0 {
                break;
            }
            t += h;
        }
        self.time = t_end;
        let st = self.refresh(0, 1.0, t_end);
        self.check(&st, t_end)?;
        self.note(&st, &mut rep);
        self.last = st;
        let [e0, e1] = &mut self.eps;
        e0.copy_from_slice(e1);
        self.current = Some(st);
        self.update_outputs();
        Ok(rep)
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn stable_dt(&self) -> f64 {
        let (a, v) = self.limits(&self.last);
        a.min(v)
    }

    fn acoustic_crossing_time(&self) -> Option<f64> {
        Some(self.grid.h_min() / (self.last.max_c + self.last.max_u))
    }

    fn velocity(&self) -> &[Vec3] {
        &self.out.velocity
    }

    fn pressure(&self) -> &[f64] {
        &self.out.pressure
    }

    fn rest_pressure(&self) -> Option<Vec<f64>> {
        super::rest::rest_pressure(&self.grid, &self.tait, &self.cfg).ok()
    }

    fn pressure_gradient(&self) -> &[Vec3] {
        &self.out.grad_p
    }

    fn viscous_stress_divergence(&self) -> &[Vec3] {
        &self.out.div_tau
    }

    fn total_mass(&self) -> f64 {
        let q = &self.bufs[0].q;
        let mut sum = 0.0;
        self.grid.for_cells(|_, f| sum += q[f]);
        sum * self.grid.cell_volume()
    }

    fn inflow_mass(&self) -> f64 {
        self.bufs[0].open.mass_in
    }

    fn total_momentum(&self) -> Vec3 {
        // Faces 1..=n per axis: wall faces hold zero, and a periodic axis's face n+1 is face 1.
        let m = &self.bufs[0].m;
        let mut sum = Vec3::zeros();
        self.grid.for_cells(|_, f| sum += Vec3::new(m[0][f], m[1][f], m[2][f]));
        sum * self.grid.cell_volume()
    }

    fn fluid_steps(&self) -> u64 {
        self.steps
    }

    fn max_mach(&self) -> f64 {
        self.seen_mach
    }

    fn max_density_variation(&self) -> f64 {
        self.seen_drho
    }

    fn save_state(&self) -> Result<Vec<u8>, FluidError> {
        WcSolver::save_state(self)
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), FluidError> {
        WcSolver::restore_state(self, bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Vec3 as V;

    /// Skipping the first refresh of an advance (`current`) gives the same bits as doing it,
    /// with ε changing between advances: the end of one advance is the start of the next.
    #[test]
    fn the_reused_refresh_gives_the_same_state_as_a_fresh_one() {
        let run = |reuse: bool| {
            let mesh = RectilinearMesh::uniform(V::zeros(), V::new(0.01, 0.01, 0.02), [4, 4, 8]);
            let mut s = WcSolver::new(mesh, WcConfig::default()).unwrap();
            let n = 4 * 4 * 8;
            // A gentle change per advance, as particles moving a little between exchanges.
            let eps = |t: f64| {
                (0..n)
                    .map(|c| 0.6 + 0.3 * (0.7 * c as f64).sin().abs() + 0.002 * (c as f64 + t).sin())
                    .collect::<Vec<f64>>()
            };
            s.set_initial_void_fraction(&eps(0.0)).unwrap();
            s.set_hydrostatic().unwrap();
            for step in 1..=6 {
                if !reuse {
                    s.current = None;
                }
                s.set_void_fraction(&eps(step as f64));
                s.advance(2e-4).unwrap();
            }
            let mut bits: Vec<u64> = s
                .velocity()
                .iter()
                .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                .collect();
            bits.extend(s.pressure().iter().map(|p| p.to_bits()));
            (bits, s.fluid_steps())
        };
        let (with, steps) = run(true);
        assert!(steps >= 12, "{steps} sub-steps: the advances should take several");
        assert_eq!(with, run(false).0);
    }
}
