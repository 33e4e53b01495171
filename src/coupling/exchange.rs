//! The fluid-particle exchange (docs/physics.md eq. 3 and its reaction in eq. 2).
//!
//! Per particle:  f_fp,i = −V_i ∇p + V_i ∇·τ + D_i,  D_i = β_i (u_i − v_i) from the drag law,
//! written into `particles.external_force` (torque zero).
//! Per cell, with the void-fraction weights w_ic (a particle's reaction goes where its volume went):
//!   explicit:       force_density_c = −Σ_i w_ic f_fp,i / ΔV_c,   implicit_coefficient_c = 0
//!   semi-implicit:  force_density_c = −Σ_i w_ic [f_fp,i − β_i (u_c − v_i)] / ΔV_c
//!                   implicit_coefficient_c = K_c = Σ_i w_ic β_i / ΔV_c
//! and in both modes particle_velocity_c = v̄_c = Σ_i w_ic β_i v_i / Σ_i w_ic β_i (0 where Σ = 0).
//! The fluid solver adds  force_density_c + K_c (v̄_c − u_c)  to its momentum equation, with u_c
//! taken at the new time level. Evaluated at the old u_c this is exactly −Σ_i w_ic f_fp,i / ΔV_c,
//! so the momentum the particles receive (the full explicit f_fp,i, computed with the old u) and
//! the momentum the fluid loses agree to round-off; the only difference is the O(u_c^new − u_c^old)
//! of the implicit update, which is what buys the stability. The β_i (u_i − u_c) remainder — the
//! interpolated u at the particle differs from the cell value, and a particle's weights span
//! several cells — stays in the explicit part, so nothing is lost.

use super::drag::{DragInput, DragLaw};
use super::interpolate::{CellInterpolator, Stencil};
use super::void_fraction::{
    mesh_has_cells, nearest_cell, sphere_volume, wrap_point, VoidFraction, VoidFractionMethod, CELLS_PER_TASK,
    DEFAULT_EPS_MIN, PARTICLES_PER_TASK,
};
use super::{drag_law_by_name, CouplingError, Vec3};
use crate::cell_fields::{CellScalar, ExchangeFields, FluidFields};
use crate::dem::Particles;
use crate::mesh::RectilinearMesh;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// How the fluid fields are evaluated at a particle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FieldSampling {
    /// Trilinear between cell centres.
    #[default]
    Interpolated,
    /// The value of the cell holding the particle centre (the paper's rule).
    CellValue,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CouplerSettings {
    pub void_fraction: VoidFractionMethod,
    /// Lower clamp of ε (default 0.1).
    pub eps_min: f64,
    pub sampling: FieldSampling,
    /// Carry the drag implicitly on the fluid side through K_c and v̄_c.
    pub semi_implicit: bool,
    /// The mesh's periodic axes (x, y, z): the void fraction and the interpolation wrap across
    /// them (`void_fraction`, `interpolate`).
    #[serde(default)]
    pub periodic: [bool; 3],
}

impl Default for CouplerSettings {
    fn default() -> Self {
        CouplerSettings {
            void_fraction: VoidFractionMethod::default(),
            eps_min: DEFAULT_EPS_MIN,
            sampling: FieldSampling::default(),
            semi_implicit: false,
            periodic: [false; 3],
        }
    }
}

/// Diagnostics of one exchange.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExchangeReport {
    pub clamped_cells: usize,
    pub min_unclamped_eps: f64,
    /// Σ_i f_fp,i.
    pub total_force_on_particles: Vec3,
    /// Σ_c (force_density_c + K_c (v̄_c − u_c)) ΔV_c at the current u: −total_force_on_particles
    /// to round-off.
    pub total_force_on_fluid: Vec3,
}

pub struct Coupler {
    settings: CouplerSettings,
    law: Box<dyn DragLaw>,
    void_fraction: VoidFraction,
    interpolator: CellInterpolator,
    // Per particle, reused between steps.
    stencil: Vec<Stencil>,
    fluid_force: Vec<Vec3>,
    drag_force: Vec<Vec3>,
    drag_coefficient: Vec<f64>,
    fields: ExchangeFields,
}

impl Coupler {
    pub fn new(settings: CouplerSettings, law: Box<dyn DragLaw>) -> Self {
        Coupler {
            void_fraction: VoidFraction::new(settings.void_fraction, settings.eps_min).with_periodic(settings.periodic),
            settings,
            law,
            interpolator: CellInterpolator::default().with_periodic(settings.periodic),
            stencil: Vec::new(),
            fluid_force: Vec::new(),
            drag_force: Vec::new(),
            drag_coefficient: Vec::new(),
            fields: ExchangeFields::default(),
        }
    }

    /// A coupler with the drag law given by its case-file name.
    pub fn with_law_name(settings: CouplerSettings, law: &str) -> Result<Self, CouplingError> {
        Ok(Coupler::new(settings, drag_law_by_name(law)?))
    }

    pub fn settings(&self) -> &CouplerSettings {
        &self.settings
    }

    pub fn law(&self) -> &dyn DragLaw {
        &*self.law
    }

    pub fn fields(&self) -> &ExchangeFields {
        &self.fields
    }

    pub fn void_fraction(&self) -> &VoidFraction {
        &self.void_fraction
    }

    /// f_fp,i of the last exchange.
    pub fn fluid_force(&self) -> &[Vec3] {
        &self.fluid_force
    }

    /// D_i of the last exchange.
    pub fn drag_force(&self) -> &[Vec3] {
        &self.drag_force
    }

    /// β_i of the last exchange.
    pub fn drag_coefficient(&self) -> &[f64] {
        &self.drag_coefficient
    }

    /// Only the void fraction (e.g. for the fluid solver's first step, before any forces).
    pub fn update_void_fraction(&mut self, mesh: &RectilinearMesh, particles: &Particles) -> Result<(), CouplingError> {
        check_particles(particles)?;
        if !mesh_has_cells(mesh) {
            return Err(CouplingError::EmptyMesh);
        }
        self.void_fraction.compute(mesh, &particles.position, &particles.radius);
        Ok(())
    }

    /// One coupling exchange: void fraction, forces on particles (into `external_force`, torque
    /// zero) and the fluid's source fields. On error nothing of the particles is changed.
    pub fn exchange(
        &mut self,
        mesh: &RectilinearMesh,
        particles: &mut Particles,
        fluid: &FluidFields,
    ) -> Result<ExchangeReport, CouplingError> {
        check_particles(particles)?;
        if !mesh_has_cells(mesh) {
            return Err(CouplingError::EmptyMesh);
        }
        let cells = mesh.n_cells();
        check_fields(fluid, cells)?;
        let n = particles.len();

        self.void_fraction.compute(mesh, &particles.position, &particles.radius);
        self.interpolator.rebuild(mesh);
        self.stencil.resize(n, Stencil::single(0));
        self.fluid_force.resize(n, Vec3::zeros());
        self.drag_force.resize(n, Vec3::zeros());
        self.drag_coefficient.resize(n, 0.0);

        // Per particle, in parallel: each writes only its own slots, so the result does not depend
        // on the thread count. Small tasks, so that a thread that comes late still finds work.
        let sampling = self.settings.sampling;
        let interp = &self.interpolator;
        let eps_field = self.void_fraction.eps();
        let law = &*self.law;
        let pos = &particles.position;
        let vel = &particles.velocity;
        let rad = &particles.radius;
        let axes = self.settings.periodic;
        self.stencil
            .par_iter_mut()
            .zip(self.fluid_force.par_iter_mut())
            .zip(self.drag_force.par_iter_mut())
            .zip(self.drag_coefficient.par_iter_mut())
            .zip(particles.external_force.par_iter_mut())
            .enumerate()
            .with_max_len(PARTICLES_PER_TASK)
            .for_each(|(i, ((((st, f), dr), beta), external))| {
                // The cell holding the centre only where it is read (`sample` with CellValue).
                let cell = match sampling {
                    FieldSampling::Interpolated => 0,
                    FieldSampling::CellValue => nearest_cell(mesh, &wrap_point(mesh, &pos[i], axes)),
                };
                *st = match sampling {
                    FieldSampling::Interpolated => interp.stencil(mesh, &pos[i]),
                    FieldSampling::CellValue => Stencil::single(cell),
                };
                let (u, grad_p, div_tau, eps) =
                    st.vectors3_scalar(fluid.velocity, fluid.grad_p, fluid.div_tau, eps_field);
                let r = if rad[i].is_finite() { rad[i].max(0.0) } else { 0.0 };
                let out = law.drag(&DragInput {
                    diameter: 2.0 * r,
                    rho_f: sample(&fluid.density, st, cell, sampling),
                    mu: sample(&fluid.viscosity, st, cell, sampling),
                    eps,
                    slip: u - vel[i],
                });
                let v = sphere_volume(rad[i]);
                *dr = out.force;
                *beta = out.coefficient;
                *f = (div_tau - grad_p) * v + out.force;
                *external = *f;
            });
        particles.external_torque.fill(Vec3::zeros());

        self.scatter(mesh, particles, fluid.velocity);

        let mut report = ExchangeReport {
            clamped_cells: self.void_fraction.clamped_cells(),
            min_unclamped_eps: self.void_fraction.min_unclamped_eps(),
            ..Default::default()
        };
        for f in &self.fluid_force {
            report.total_force_on_particles += f;
        }
        for c in 0..cells {
            let implicit = (self.fields.particle_velocity[c] - fluid.velocity[c]) * self.fields.implicit_coefficient[c];
            report.total_force_on_fluid += (self.fields.force_density[c] + implicit) * mesh.volume(c);
        }
        Ok(report)
    }

    /// The per-cell sums, cell by cell in parallel over the void fraction's by-cell weights
    /// (particle order in each cell): the bits of `scatter_reference`, which one thread (or a
    /// void fraction without the index) runs itself.
    fn scatter(&mut self, mesh: &RectilinearMesh, particles: &Particles, u_cell: &[Vec3]) {
        let cells = mesh.n_cells();
        let semi = self.settings.semi_implicit;
        let f = &mut self.fields;
        let index = match self.void_fraction.by_cell() {
            Some(index) if rayon::current_num_threads() > 1 && index.cells() == cells => index,
            _ => {
                (f.force_density, f.implicit_coefficient, f.particle_velocity) = scatter_reference(
                    mesh,
                    self.void_fraction.all_weights(),
                    particles,
                    &self.fluid_force,
                    &self.drag_coefficient,
                    u_cell,
                    semi,
                );
                return;
            }
        };
        for field in [&mut f.force_density, &mut f.particle_velocity] {
            field.clear();
            field.resize(cells, Vec3::zeros());
        }
        f.implicit_coefficient.clear();
        f.implicit_coefficient.resize(cells, 0.0);
        let sources = Sources {
            semi,
            fluid_force: &self.fluid_force,
            beta: &self.drag_coefficient,
            velocity: &particles.velocity,
        };
        f.force_density
            .par_iter_mut()
            .zip(f.implicit_coefficient.par_iter_mut())
            .zip(f.particle_velocity.par_iter_mut())
            .enumerate()
            .with_max_len(CELLS_PER_TASK)
            .for_each(|(c, ((fd, k), vbar))| {
                (*fd, *k, *vbar) = sources.cell(mesh, c, index.cell(c), u_cell[c]);
            });
    }
}

/// The per-particle inputs of the cells' sources.
struct Sources<'a> {
    semi: bool,
    fluid_force: &'a [Vec3],
    beta: &'a [f64],
    velocity: &'a [Vec3],
}

impl Sources<'_> {
    /// Cell c's (force_density, K, v̄) from its (particle, share) entries, summed in their order.
    fn cell(&self, mesh: &RectilinearMesh, c: usize, entries: &[(usize, f64)], u: Vec3) -> (Vec3, f64, Vec3) {
        let (mut fd, mut beta_sum, mut beta_velocity_sum) = (Vec3::zeros(), 0.0, Vec3::zeros());
        for &(i, w) in entries {
            let beta = self.beta[i];
            let v = self.velocity[i];
            let explicit = if self.semi {
                self.fluid_force[i] - (u - v) * beta
            } else {
                self.fluid_force[i]
            };
            fd += explicit * w;
            beta_sum += w * beta;
            beta_velocity_sum += v * (w * beta);
        }
        let dv = mesh.volume(c);
        let inv = if dv > 0.0 && dv.is_finite() { 1.0 / dv } else { 0.0 };
        fd *= -inv;
        let (mut k, mut vbar) = (0.0, Vec3::zeros());
        if beta_sum > 0.0 {
            vbar = beta_velocity_sum / beta_sum;
            if self.semi {
                k = beta_sum * inv;
            }
        }
        (fd, k, vbar)
    }
}

/// The plain form of the sources (`Coupler::scatter`): every particle's terms added to its cells
/// particle by particle, then each cell finished. Returns (force_density, K, v̄).
pub fn scatter_reference(
    mesh: &RectilinearMesh,
    weights: &[Vec<(usize, f64)>],
    particles: &Particles,
    fluid_force: &[Vec3],
    beta_i: &[f64],
    u_cell: &[Vec3],
    semi: bool,
) -> (Vec<Vec3>, Vec<f64>, Vec<Vec3>) {
    let cells = mesh.n_cells();
    let mut fd = vec![Vec3::zeros(); cells];
    let mut beta_sum = vec![0.0; cells];
    let mut beta_velocity_sum = vec![Vec3::zeros(); cells];
    for i in 0..particles.len() {
        let beta = beta_i[i];
        let v = particles.velocity[i];
        for &(c, w) in &weights[i] {
            let explicit = if semi {
                fluid_force[i] - (u_cell[c] - v) * beta
            } else {
                fluid_force[i]
            };
            fd[c] += explicit * w;
            beta_sum[c] += w * beta;
            beta_velocity_sum[c] += v * (w * beta);
        }
    }
    let mut k = vec![0.0; cells];
    let mut vbar = vec![Vec3::zeros(); cells];
    for c in 0..cells {
        let dv = mesh.volume(c);
        let inv = if dv > 0.0 && dv.is_finite() { 1.0 / dv } else { 0.0 };
        fd[c] *= -inv;
        if beta_sum[c] > 0.0 {
            vbar[c] = beta_velocity_sum[c] / beta_sum[c];
            if semi {
                k[c] = beta_sum[c] * inv;
            }
        }
    }
    (fd, k, vbar)
}

fn check_particles(p: &Particles) -> Result<(), CouplingError> {
    let n = p.position.len();
    let ok = [
        p.velocity.len(),
        p.radius.len(),
        p.external_force.len(),
        p.external_torque.len(),
    ]
    .iter()
    .all(|&l| l == n);
    if ok {
        Ok(())
    } else {
        Err(CouplingError::ParticleArrays)
    }
}

fn check_fields(f: &FluidFields, cells: usize) -> Result<(), CouplingError> {
    let vectors = [
        ("velocity", f.velocity.len()),
        ("grad_p", f.grad_p.len()),
        ("div_tau", f.div_tau.len()),
    ];
    for (name, got) in vectors {
        if got != cells {
            return Err(CouplingError::FieldLength {
                name,
                got,
                expected: cells,
            });
        }
    }
    for (name, s) in [("density", &f.density), ("viscosity", &f.viscosity)] {
        if let Some(got) = s.wrong_len(cells) {
            return Err(CouplingError::FieldLength {
                name,
                got,
                expected: cells,
            });
        }
    }
    Ok(())
}

/// A fluid property at a particle, as `sampling` evaluates the vector fields.
fn sample(s: &CellScalar, st: &Stencil, cell: usize, sampling: FieldSampling) -> f64 {
    match (s, sampling) {
        (CellScalar::Uniform(v), _) => *v,
        (CellScalar::PerCell(f), FieldSampling::Interpolated) => st.scalar(f),
        (CellScalar::PerCell(f), FieldSampling::CellValue) => f.get(cell).copied().unwrap_or(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupling::void_fraction::solid_volume_reference;

    fn scene(n: usize) -> (RectilinearMesh, Particles, FluidFields<'static>) {
        let axis = |m: usize, h: f64| (0..=m).map(|i| h * (i as f64).powf(1.05)).collect::<Vec<f64>>();
        let mesh = RectilinearMesh {
            faces: [axis(6, 2.5e-3), axis(5, 2.7e-3), axis(9, 2.4e-3)],
        };
        let hi = mesh.max();
        let mut p = Particles::default();
        // A fixed low-discrepancy sequence: reproducible without a random generator.
        let frac = |k: usize, a: f64| (k as f64 * a).fract();
        for k in 0..n {
            let x = Vec3::new(frac(k, 0.754877), frac(k, 0.569840), frac(k, 0.438965)).component_mul(&hi);
            let v = Vec3::new(frac(k, 0.31) - 0.5, frac(k, 0.17) - 0.5, frac(k, 0.23) - 0.5) * 0.01;
            p.push(x, v, Vec3::zeros(), 4e-4 + 2e-4 * frac(k, 0.61), 2500.0, 0);
        }
        let cells = mesh.n_cells();
        let field = |s: f64| -> &'static [Vec3] {
            Box::leak(
                (0..cells)
                    .map(|c| Vec3::new((c as f64 * s).sin(), (c as f64 * s).cos(), 0.3) * 0.02)
                    .collect::<Vec<_>>()
                    .into_boxed_slice(),
            )
        };
        let fluid = FluidFields {
            velocity: field(0.7),
            grad_p: field(1.3),
            div_tau: field(2.9),
            density: CellScalar::Uniform(1000.0),
            viscosity: CellScalar::Uniform(1e-3),
        };
        (mesh, p, fluid)
    }

    /// The by-cell sums (solid volume, sources) are the bits of the plain particle-by-particle
    /// scatter, and the whole exchange the same bits on 1, 2 and 3 threads.
    #[test]
    fn the_cell_sums_are_the_serial_scatter_on_any_thread_count() {
        let (mesh, particles, fluid) = scene(5000);
        for semi in [false, true] {
            for method in [VoidFractionMethod::kernel(), VoidFractionMethod::divided()] {
                let settings = CouplerSettings {
                    void_fraction: method,
                    semi_implicit: semi,
                    ..Default::default()
                };
                let mut first: Option<(ExchangeFields, Vec<Vec3>, Vec<f64>)> = None;
                for threads in [1, 2, 3] {
                    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                    let mut c = Coupler::with_law_name(settings, "di_felice").unwrap();
                    let mut p = particles.clone();
                    pool.install(|| c.exchange(&mesh, &mut p, &fluid)).unwrap();
                    let vf = c.void_fraction();
                    let weights: Vec<Vec<(usize, f64)>> = (0..p.len()).map(|i| vf.weights(i).to_vec()).collect();
                    assert_eq!(
                        vf.solid_volume(),
                        solid_volume_reference(mesh.n_cells(), &weights, &p.radius).as_slice()
                    );
                    let (fd, k, vbar) = scatter_reference(
                        &mesh,
                        &weights,
                        &p,
                        c.fluid_force(),
                        c.drag_coefficient(),
                        fluid.velocity,
                        semi,
                    );
                    assert_eq!(c.fields().force_density, fd);
                    assert_eq!(c.fields().implicit_coefficient, k);
                    assert_eq!(c.fields().particle_velocity, vbar);
                    assert_eq!(p.external_force.as_slice(), c.fluid_force());
                    let now = (c.fields().clone(), p.external_force.clone(), vf.eps().to_vec());
                    match &first {
                        None => first = Some(now),
                        Some(f) => {
                            assert_eq!(f.0.force_density, now.0.force_density, "{threads} threads");
                            assert_eq!(f.0.implicit_coefficient, now.0.implicit_coefficient);
                            assert_eq!(f.0.particle_velocity, now.0.particle_velocity);
                            assert_eq!(f.1, now.1);
                            assert_eq!(f.2, now.2);
                        }
                    }
                }
            }
        }
    }
}
