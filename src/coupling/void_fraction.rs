//! Void fraction ε_c = 1 − Σ_i w_ic V_i / ΔV_c (docs/physics.md eq. 4) on a `RectilinearMesh`.
//!
//! Every method produces, per particle, a short list of (cell, weight) with weights summing to 1:
//! the share of its volume each cell receives. The list is kept because the momentum source uses
//! the same weights (a particle's reaction goes where its volume went). Volume that would fall
//! outside the mesh goes to the nearest cell inside (particles touch the walls), so
//! Σ_c (1 − ε_c) ΔV_c = Σ_i V_i before clamping.
//!
//! Along a periodic axis of the mesh (`VoidFraction::with_periodic`) nothing is outside: a
//! centre, a sample point or a kernel's cell beyond one face is taken at its image inside the
//! other (a particle straddling the face puts its volume on both sides), and a kernel wider
//! than the period wraps onto itself. A closed axis is computed as it always was.

use super::cell_index::{self, CellIndex};
use super::Vec3;
use crate::dem::periodic::{self, Axes};
use crate::mesh::RectilinearMesh;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Default lower clamp of ε: below this a cell is (nearly) all solid and the drag laws' ε^−n
/// terms blow up; 0.1 is well below random close packing (ε ≈ 0.36).
pub const DEFAULT_EPS_MIN: f64 = 0.1;
/// Largest accepted `samples_per_axis` (32³ points per particle is already far past useful).
pub const MAX_SAMPLES_PER_AXIS: usize = 32;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum VoidFractionMethod {
    /// The whole particle volume to the cell holding its centre (the paper's rule). Only for
    /// particles much smaller than a cell.
    Centre,
    /// The volume split over the cells the sphere overlaps, by a stratified samples³ lattice over
    /// the sphere's bounding cube, clipped to the sphere, each point of equal weight.
    Divided { samples_per_axis: usize },
    /// A Gaussian of standard deviation `bandwidth` particle diameters, evaluated at cell centres
    /// (times the cell volume), truncated at 3 bandwidths and normalised over the cells it reaches.
    /// For particles as large as or larger than a cell.
    Kernel { bandwidth: f64 },
}

impl VoidFractionMethod {
    pub fn divided() -> Self {
        VoidFractionMethod::Divided { samples_per_axis: 5 }
    }

    pub fn kernel() -> Self {
        VoidFractionMethod::Kernel { bandwidth: 2.0 }
    }
}

impl Default for VoidFractionMethod {
    /// Divided: safe for particles larger than a cell (the Ten Cate sphere), exact for small ones.
    fn default() -> Self {
        VoidFractionMethod::divided()
    }
}

/// The particle volume, zero for a non-physical radius (so that bad input cannot poison ε).
pub fn sphere_volume(radius: f64) -> f64 {
    if radius.is_finite() && radius > 0.0 {
        4.0 / 3.0 * PI * radius * radius * radius
    } else {
        0.0
    }
}

/// True when every axis has at least one cell, i.e. `mesh.dims()` and the lookups cannot fail.
pub fn mesh_has_cells(mesh: &RectilinearMesh) -> bool {
    mesh.faces.iter().all(|f| f.len() >= 2)
}

/// The cell along `axis` nearest to `x`: the holding cell inside, the end cell outside, cell 0
/// for NaN.
pub fn nearest_axis(mesh: &RectilinearMesh, axis: usize, x: f64) -> usize {
    let f = &mesh.faces[axis];
    let n = f.len() - 1;
    if x.is_nan() || x <= f[0] {
        0
    } else if x >= f[n] {
        n - 1
    } else {
        // The cell a uniform spacing puts x in, when it holds x (always on a uniform axis): the
        // faces are strictly increasing, so that is the cell the search finds.
        let guess = (((x - f[0]) / (f[n] - f[0]) * n as f64) as usize).min(n - 1);
        if f[guess] <= x && x < f[guess + 1] {
            return guess;
        }
        mesh.locate_axis(axis, x).unwrap_or(0).min(n - 1)
    }
}

pub fn nearest_cell(mesh: &RectilinearMesh, x: &Vec3) -> usize {
    mesh.index(
        nearest_axis(mesh, 0, x.x),
        nearest_axis(mesh, 1, x.y),
        nearest_axis(mesh, 2, x.z),
    )
}

/// `x` wrapped into the mesh along its periodic `axes` (`[min, max)`); the others as they are.
pub fn wrap_point(mesh: &RectilinearMesh, x: &Vec3, axes: Axes) -> Vec3 {
    if !periodic::any(axes) {
        return *x;
    }
    periodic::wrap(x, &mesh.min(), &mesh.max(), axes)
}

#[derive(Clone, Debug)]
pub struct VoidFraction {
    method: VoidFractionMethod,
    eps_min: f64,
    /// Per cell, clamped at ε_min.
    eps: Vec<f64>,
    /// Per cell Σ_i w_ic V_i, before clamping.
    solid_volume: Vec<f64>,
    clamped_cells: usize,
    min_unclamped_eps: f64,
    /// Per particle: (cell, share of the particle's volume), shares summing to 1. One buffer per
    /// particle so that the lists can be filled in parallel and keep their capacity between steps.
    weights: Vec<Vec<(usize, f64)>>,
    /// The same weights by cell, in particle order (for the per-cell sums, here and in the
    /// exchange's sources), when `indexed`.
    by_cell: CellIndex,
    /// Whether `by_cell` is the last `compute`'s: built on more than one thread only, where
    /// the per-cell sums run in parallel; one thread adds particle by particle instead (the
    /// same bits, without the index's extra pass).
    indexed: bool,
    /// Per particle V_i (`sphere_volume` of its radius).
    volume: Vec<f64>,
    /// Divided: the sample points in units of the radius, inside the unit sphere.
    unit_samples: Vec<Vec3>,
    /// The mesh's periodic axes.
    periodic: Axes,
    /// The inputs of the last `compute`: called again with the same bits (a coupling interval
    /// asks for ε before the fluid step and again for the exchange after it, with the particles
    /// not moved in between), it keeps its results instead of redoing them.
    computed_for: Option<(RectilinearMesh, Vec<Vec3>, Vec<f64>)>,
}

impl VoidFraction {
    /// `eps_min` is clamped into [0, 1]; NaN means the default.
    pub fn new(method: VoidFractionMethod, eps_min: f64) -> Self {
        let eps_min = if eps_min.is_nan() {
            DEFAULT_EPS_MIN
        } else {
            eps_min.clamp(0.0, 1.0)
        };
        let unit_samples = match method {
            VoidFractionMethod::Divided { samples_per_axis } => unit_sphere_lattice(samples_per_axis),
            _ => Vec::new(),
        };
        VoidFraction {
            method,
            eps_min,
            eps: Vec::new(),
            solid_volume: Vec::new(),
            clamped_cells: 0,
            min_unclamped_eps: 1.0,
            weights: Vec::new(),
            by_cell: CellIndex::default(),
            indexed: false,
            volume: Vec::new(),
            unit_samples,
            periodic: [false; 3],
            computed_for: None,
        }
    }

    /// The same, with the mesh periodic along `axes` (see the module doc).
    pub fn with_periodic(mut self, axes: Axes) -> Self {
        self.periodic = axes;
        self.computed_for = None;
        self
    }

    pub fn periodic(&self) -> Axes {
        self.periodic
    }

    pub fn method(&self) -> VoidFractionMethod {
        self.method
    }

    pub fn eps_min(&self) -> f64 {
        self.eps_min
    }

    /// ε per cell, clamped at ε_min.
    pub fn eps(&self) -> &[f64] {
        &self.eps
    }

    /// Σ_i w_ic V_i per cell (m³), unclamped.
    pub fn solid_volume(&self) -> &[f64] {
        &self.solid_volume
    }

    /// How many cells the last `compute` clamped at ε_min.
    pub fn clamped_cells(&self) -> usize {
        self.clamped_cells
    }

    /// The smallest ε of the last `compute` before clamping (can be negative with `Centre`).
    pub fn min_unclamped_eps(&self) -> f64 {
        self.min_unclamped_eps
    }

    /// Particle i's (cell, share) list of the last `compute`.
    pub fn weights(&self, i: usize) -> &[(usize, f64)] {
        self.weights.get(i).map(|w| w.as_slice()).unwrap_or(&[])
    }

    /// Every particle's (cell, share) list of the last `compute`.
    pub fn all_weights(&self) -> &[Vec<(usize, f64)>] {
        &self.weights
    }

    /// The last `compute`'s weights by cell (each cell's entries in particle order), if it
    /// built them (on more than one thread).
    pub fn by_cell(&self) -> Option<&CellIndex> {
        self.indexed.then_some(&self.by_cell)
    }

    /// Per particle V_i of the last `compute`.
    pub fn particle_volume(&self) -> &[f64] {
        &self.volume
    }

    /// Recompute weights and ε. A mesh without cells leaves everything empty. Allocates only when
    /// the particle or cell count grows (or a particle reaches more cells than before).
    pub fn compute(&mut self, mesh: &RectilinearMesh, position: &[Vec3], radius: &[f64]) {
        let n = position.len().min(radius.len());
        let (position, radius) = (&position[..n], &radius[..n]);
        if let Some((m, x, r)) = &self.computed_for {
            if m == mesh && x.as_slice() == position && r.as_slice() == radius {
                return;
            }
        }
        // Set again at the end: a panic half-way must not leave a stale match.
        let mut inputs = self
            .computed_for
            .take()
            .unwrap_or_else(|| (mesh.clone(), Vec::new(), Vec::new()));
        if !mesh_has_cells(mesh) {
            self.eps.clear();
            self.solid_volume.clear();
            self.weights.iter_mut().for_each(|w| w.clear());
            self.by_cell.rebuild(0, &[]);
            self.indexed = false;
            self.volume.clear();
            self.clamped_cells = 0;
            self.min_unclamped_eps = 1.0;
            return;
        }
        self.weights.resize_with(n, Vec::new);
        self.volume.resize(n, 0.0);
        let method = self.method;
        let samples = &self.unit_samples;
        let axes = self.periodic;
        let wraps = periodic::any(axes);
        let one = |i: usize, w: &mut Vec<(usize, f64)>| {
            w.clear();
            let r = if radius[i].is_finite() { radius[i].max(0.0) } else { 0.0 };
            if wraps {
                let x = wrap_point(mesh, &position[i], axes);
                match method {
                    VoidFractionMethod::Centre => w.push((nearest_cell(mesh, &x), 1.0)),
                    VoidFractionMethod::Divided { .. } => divided_periodic(mesh, &x, r, samples, axes, w),
                    VoidFractionMethod::Kernel { bandwidth } => kernel_periodic(mesh, &x, r, bandwidth, axes, w),
                }
                return;
            }
            match method {
                VoidFractionMethod::Centre => w.push((nearest_cell(mesh, &position[i]), 1.0)),
                VoidFractionMethod::Divided { .. } => divided(mesh, &position[i], r, samples, w),
                VoidFractionMethod::Kernel { bandwidth } => kernel(mesh, &position[i], r, bandwidth, w),
            }
        };
        let cells = mesh.n_cells();
        self.solid_volume.clear();
        self.solid_volume.resize(cells, 0.0);
        self.indexed = rayon::current_num_threads() > 1;
        if self.indexed {
            // Block by block of the by-cell index, each counting its entries per cell while its
            // weights are in cache; then the cells' sums in parallel.
            let counts = self.by_cell.zeroed_counts(cells, n);
            self.weights
                .par_chunks_mut(cell_index::BLOCK)
                .zip(self.volume.par_chunks_mut(cell_index::BLOCK))
                .zip(counts.par_chunks_mut(cells))
                .enumerate()
                .for_each(|(b, ((ws, vs), count))| {
                    for (k, (w, v)) in ws.iter_mut().zip(vs.iter_mut()).enumerate() {
                        let i = b * cell_index::BLOCK + k;
                        *v = sphere_volume(radius[i]);
                        one(i, w);
                        for &(c, _) in w.iter() {
                            count[c] += 1;
                        }
                    }
                });
            self.by_cell.finish(cells, &self.weights);
            let (by_cell, volume) = (&self.by_cell, &self.volume);
            self.solid_volume
                .par_iter_mut()
                .enumerate()
                .with_max_len(CELLS_PER_TASK)
                .for_each(|(c, s)| *s = cell_solid_volume(by_cell.cell(c), volume));
        } else {
            for (i, (w, v)) in self.weights.iter_mut().zip(self.volume.iter_mut()).enumerate() {
                *v = sphere_volume(radius[i]);
                one(i, w);
            }
            // `solid_volume_reference`, with the volumes already at hand.
            for (w, &v) in self.weights.iter().zip(&self.volume) {
                for &(c, share) in w {
                    self.solid_volume[c] += share * v;
                }
            }
        }
        self.eps.clear();
        self.eps.resize(cells, 1.0);
        self.clamped_cells = 0;
        self.min_unclamped_eps = f64::INFINITY;
        for c in 0..cells {
            let dv = mesh.volume(c);
            let raw = if dv > 0.0 && dv.is_finite() {
                1.0 - self.solid_volume[c] / dv
            } else if self.solid_volume[c] > 0.0 {
                f64::NEG_INFINITY
            } else {
                1.0
            };
            self.min_unclamped_eps = self.min_unclamped_eps.min(raw);
            if raw < self.eps_min || raw.is_nan() {
                self.eps[c] = self.eps_min;
                self.clamped_cells += 1;
            } else {
                self.eps[c] = raw;
            }
        }
        inputs.0.clone_from(mesh);
        inputs.1.clear();
        inputs.1.extend_from_slice(position);
        inputs.2.clear();
        inputs.2.extend_from_slice(radius);
        self.computed_for = Some(inputs);
    }
}

/// Particles per rayon task of the per-particle loops of the coupling.
pub(crate) const PARTICLES_PER_TASK: usize = 256;
/// Cells per rayon task of the per-cell sums.
pub(crate) const CELLS_PER_TASK: usize = 128;

/// Σ_i w_ic V_i over a cell's entries in particle order from 0: the bits of a serial scatter
/// over the particles (`solid_volume_reference`).
fn cell_solid_volume(entries: &[(usize, f64)], volume: &[f64]) -> f64 {
    let mut s = 0.0;
    for &(i, share) in entries {
        s += share * volume[i];
    }
    s
}

/// The plain per-cell solid volume: every particle's shares added to its cells, particle by
/// particle, the order the by-cell sums of `compute` keep.
pub fn solid_volume_reference(cells: usize, weights: &[Vec<(usize, f64)>], radius: &[f64]) -> Vec<f64> {
    let mut solid = vec![0.0; cells];
    for (i, w) in weights.iter().enumerate() {
        let v = sphere_volume(radius[i]);
        for &(c, share) in w {
            solid[c] += share * v;
        }
    }
    solid
}

/// Stratified lattice of s³ points at the centres of the sub-cubes of [−1, 1]³, kept if inside
/// the unit sphere. For s ≥ 2 at least the innermost 8 (or for odd s, the centre) are inside.
fn unit_sphere_lattice(samples_per_axis: usize) -> Vec<Vec3> {
    let s = samples_per_axis.clamp(1, MAX_SAMPLES_PER_AXIS);
    let h = 2.0 / s as f64;
    let mut out = Vec::with_capacity(s * s * s);
    for k in 0..s {
        for j in 0..s {
            for i in 0..s {
                let p = Vec3::new(
                    -1.0 + (i as f64 + 0.5) * h,
                    -1.0 + (j as f64 + 0.5) * h,
                    -1.0 + (k as f64 + 0.5) * h,
                );
                if p.norm_squared() <= 1.0 {
                    out.push(p);
                }
            }
        }
    }
    if out.is_empty() {
        out.push(Vec3::zeros());
    }
    out
}

fn add_share(w: &mut Vec<(usize, f64)>, cell: usize, share: f64) {
    match w.iter_mut().find(|(c, _)| *c == cell) {
        Some(entry) => entry.1 += share,
        None => w.push((cell, share)),
    }
}

fn divided(mesh: &RectilinearMesh, x: &Vec3, r: f64, samples: &[Vec3], w: &mut Vec<(usize, f64)>) {
    // Fast path: the bounding box of the sphere lies in one cell (small particles).
    let lo = nearest_cell(mesh, &(x - Vec3::repeat(r)));
    let hi = nearest_cell(mesh, &(x + Vec3::repeat(r)));
    if lo == hi || samples.is_empty() {
        w.push((lo, 1.0));
        return;
    }
    for s in samples {
        let q = x + s * r;
        // A point exactly on an interior face (a particle centred on a face, odd samples_per_axis)
        // is split half and half, so that a symmetric placement gives a symmetric ε.
        let split = |a: usize| {
            let i = nearest_axis(mesh, a, q[a]);
            if i > 0 && q[a] == mesh.faces[a][i] {
                [(i - 1, 0.5), (i, 0.5)]
            } else {
                [(i, 1.0), (i, 0.0)]
            }
        };
        let (sx, sy, sz) = (split(0), split(1), split(2));
        for (k, wz) in sz {
            for (j, wy) in sy {
                for (i, wx) in sx {
                    let share = wx * wy * wz;
                    if share > 0.0 {
                        add_share(w, mesh.index(i, j, k), share);
                    }
                }
            }
        }
    }
    // Equal weights: the count per cell over the number of points (so the shares sum to 1).
    let inv = 1.0 / samples.len() as f64;
    w.iter_mut().for_each(|e| e.1 *= inv);
}

/// `divided` on a mesh periodic along `axes`, for a centre `x` inside it (wrapped): each sample
/// point is wrapped, and one exactly on a periodic face is split between the cells on its two
/// sides as on an interior face.
fn divided_periodic(mesh: &RectilinearMesh, x: &Vec3, r: f64, samples: &[Vec3], axes: Axes, w: &mut Vec<(usize, f64)>) {
    let at = |q: &Vec3| nearest_cell(mesh, &wrap_point(mesh, q, axes));
    let lo = at(&(x - Vec3::repeat(r)));
    let hi = at(&(x + Vec3::repeat(r)));
    if lo == hi || samples.is_empty() {
        w.push((lo, 1.0));
        return;
    }
    for s in samples {
        let q = wrap_point(mesh, &(x + s * r), axes);
        let split = |a: usize| {
            let i = nearest_axis(mesh, a, q[a]);
            let last = mesh.faces[a].len() - 2;
            if i > 0 && q[a] == mesh.faces[a][i] {
                [(i - 1, 0.5), (i, 0.5)]
            } else if axes[a] && i == 0 && last > 0 && q[a] == mesh.faces[a][0] {
                [(last, 0.5), (0, 0.5)]
            } else {
                [(i, 1.0), (i, 0.0)]
            }
        };
        let (sx, sy, sz) = (split(0), split(1), split(2));
        for (k, wz) in sz {
            for (j, wy) in sy {
                for (i, wx) in sx {
                    let share = wx * wy * wz;
                    if share > 0.0 {
                        add_share(w, mesh.index(i, j, k), share);
                    }
                }
            }
        }
    }
    let inv = 1.0 / samples.len() as f64;
    w.iter_mut().for_each(|e| e.1 *= inv);
}

/// Along one axis, the cells a kernel at `x` reaches (within `reach`, by the nearest faces as
/// `kernel` bounds them): (cell, centre − x, width), along a periodic axis at every image of
/// the cell within reach.
fn kernel_axis(mesh: &RectilinearMesh, a: usize, x: f64, reach: f64, wraps: bool, out: &mut Vec<(usize, f64, f64)>) {
    out.clear();
    let f = &mesh.faces[a];
    let n = f.len() - 1;
    let period = f[n] - f[0];
    let images = if wraps && period > 0.0 {
        let m = |y: f64| ((y - f[0]) / period).floor();
        (m(x - reach) as i64, m(x + reach) as i64)
    } else {
        (0, 0)
    };
    for m in images.0..=images.1 {
        let shift = m as f64 * period;
        let (lo, hi) = (
            nearest_axis(mesh, a, x - reach - shift),
            nearest_axis(mesh, a, x + reach - shift),
        );
        for i in lo..=hi {
            out.push((i, 0.5 * (f[i] + f[i + 1]) + shift - x, f[i + 1] - f[i]));
        }
    }
}

/// `kernel` on a mesh periodic along `axes`, for a centre `x` inside it: the Gaussian at every
/// image of every cell within reach (axis by axis, as `kernel`'s product form), the shares of
/// a cell reached through several images summed, normalised over the cells reached.
fn kernel_periodic(mesh: &RectilinearMesh, x: &Vec3, r: f64, bandwidth: f64, axes: Axes, w: &mut Vec<(usize, f64)>) {
    let sigma = bandwidth * 2.0 * r;
    let centre_cell = nearest_cell(mesh, x);
    if !(sigma > 0.0 && sigma.is_finite() && x.iter().all(|v| v.is_finite())) {
        w.push((centre_cell, 1.0));
        return;
    }
    let reach = 3.0 * sigma;
    let inv_two_var = 1.0 / (2.0 * sigma * sigma);
    let mut along: [Vec<(usize, f64, f64)>; 3] = Default::default();
    for a in 0..3 {
        kernel_axis(mesh, a, x[a], reach, axes[a], &mut along[a]);
    }
    let e: [Vec<f64>; 3] = [0, 1, 2].map(|a| {
        along[a]
            .iter()
            .map(|&(_, d, _)| (-(d * d) * inv_two_var).exp())
            .collect()
    });
    let reach2 = reach * reach;
    let mut total = 0.0;
    for (tk, &(k, dz, wz)) in along[2].iter().enumerate() {
        for (tj, &(j, dy, wy)) in along[1].iter().enumerate() {
            let eyz = e[1][tj] * e[2][tk];
            for (ti, &(i, dx, wx)) in along[0].iter().enumerate() {
                if dx * dx + dy * dy + dz * dz <= reach2 {
                    let g = e[0][ti] * eyz * (wx * wy * wz);
                    if g > 0.0 && g.is_finite() {
                        w.push((mesh.index(i, j, k), g));
                        total += g;
                    }
                }
            }
        }
    }
    if !(total > 0.0 && total.is_finite()) {
        w.clear();
        w.push((centre_cell, 1.0));
        return;
    }
    let dims = mesh.dims();
    if (0..3).any(|a| along[a].len() > dims[a]) {
        // Some cell was reached through two images: one entry per cell, in cell order.
        w.sort_by_key(|e| e.0);
        w.dedup_by(|b, a| {
            let same = a.0 == b.0;
            if same {
                a.1 += b.1;
            }
            same
        });
    }
    let inv = 1.0 / total;
    w.iter_mut().for_each(|e| e.1 *= inv);
}

fn kernel(mesh: &RectilinearMesh, x: &Vec3, r: f64, bandwidth: f64, w: &mut Vec<(usize, f64)>) {
    let sigma = bandwidth * 2.0 * r;
    if !(sigma > 0.0 && sigma.is_finite() && x.iter().all(|v| v.is_finite())) {
        w.push((nearest_cell(mesh, x), 1.0));
        return;
    }
    let reach = 3.0 * sigma;
    let lo = [0, 1, 2].map(|a| nearest_axis(mesh, a, x[a] - reach));
    let hi = [0, 1, 2].map(|a| nearest_axis(mesh, a, x[a] + reach));
    let inv_two_var = 1.0 / (2.0 * sigma * sigma);
    let mut total = 0.0;
    let span = [0, 1, 2].map(|a| hi[a] - lo[a] + 1);
    if span.iter().all(|&m| m <= KERNEL_AXIS_SMALL) {
        // The same sums on arrays sized for the usual few cells per axis (no wide zeroing).
        total = kernel_axes::<KERNEL_AXIS_SMALL>(mesh, x, lo, span, reach, inv_two_var, w);
    } else if span.iter().all(|&m| m <= KERNEL_AXIS_CAP) {
        total = kernel_axes::<KERNEL_AXIS_CAP>(mesh, x, lo, span, reach, inv_two_var, w);
    } else {
        kernel_per_cell(mesh, x, lo, hi, reach, inv_two_var, w, &mut total);
    }
    if !(total > 0.0 && total.is_finite()) {
        // No cell centre within reach (bandwidth far below the cell size): fall back to Centre.
        w.clear();
        w.push((nearest_cell(mesh, x), 1.0));
        return;
    }
    let inv = 1.0 / total;
    w.iter_mut().for_each(|e| e.1 *= inv);
}

/// Cells per axis up to which `kernel` evaluates the Gaussian axis by axis (larger reaches, a
/// kernel much wider than the cells, take the per-cell loop).
const KERNEL_AXIS_CAP: usize = 24;
/// The axis-by-axis arrays' size for kernels reaching few cells per axis.
const KERNEL_AXIS_SMALL: usize = 8;

/// `kernel`'s Gaussian axis by axis, for at most CAP cells per axis from `lo`: pushes the cells'
/// unnormalised weights and returns their sum. The Gaussian is a product over the axes: 3 × span
/// exponentials per particle instead of one per cell (span³), and no index arithmetic per cell.
/// The distances, the truncation test and the volumes are the same bits as
/// `mesh.centre`/`mesh.volume` give, and d2 is (dx² + dy²) + dz² as the per-cell loop adds it.
fn kernel_axes<const CAP: usize>(
    mesh: &RectilinearMesh,
    x: &Vec3,
    lo: [usize; 3],
    span: [usize; 3],
    reach: f64,
    inv_two_var: f64,
    w: &mut Vec<(usize, f64)>,
) -> f64 {
    let mut sq = [[0.0; CAP]; 3];
    let mut e = [[0.0; CAP]; 3];
    let mut width = [[0.0; CAP]; 3];
    for a in 0..3 {
        let f = &mesh.faces[a];
        for t in 0..span[a] {
            let i = lo[a] + t;
            let d = 0.5 * (f[i] + f[i + 1]) - x[a];
            sq[a][t] = d * d;
            e[a][t] = (-sq[a][t] * inv_two_var).exp();
            width[a][t] = f[i + 1] - f[i];
        }
    }
    let dims = mesh.dims();
    let reach2 = reach * reach;
    let mut total = 0.0;
    for tk in 0..span[2] {
        for tj in 0..span[1] {
            // Rounding is monotonic and dx² ≥ 0, so (dx² + dy²) + dz² ≥ dy² + dz²: a row whose
            // dy² + dz² is past reach has no cell within it.
            if sq[1][tj] + sq[2][tk] > reach2 {
                continue;
            }
            let eyz = e[1][tj] * e[2][tk];
            let row = ((lo[2] + tk) * dims[1] + lo[1] + tj) * dims[0] + lo[0];
            for ti in 0..span[0] {
                let d2 = sq[0][ti] + sq[1][tj] + sq[2][tk];
                if d2 <= reach2 {
                    let g = e[0][ti] * eyz * (width[0][ti] * width[1][tj] * width[2][tk]);
                    if g > 0.0 && g.is_finite() {
                        w.push((row + ti, g));
                        total += g;
                    }
                }
            }
        }
    }
    total
}

/// `kernel`'s sum cell by cell.
#[allow(clippy::too_many_arguments)]
fn kernel_per_cell(
    mesh: &RectilinearMesh,
    x: &Vec3,
    lo: [usize; 3],
    hi: [usize; 3],
    reach: f64,
    inv_two_var: f64,
    w: &mut Vec<(usize, f64)>,
    total: &mut f64,
) {
    for k in lo[2]..=hi[2] {
        for j in lo[1]..=hi[1] {
            for i in lo[0]..=hi[0] {
                let c = mesh.index(i, j, k);
                let d2 = (mesh.centre(c) - x).norm_squared();
                if d2 <= reach * reach {
                    // The kernel is a density: times the cell volume, so graded meshes are fair.
                    let g = (-d2 * inv_two_var).exp() * mesh.volume(c);
                    if g > 0.0 && g.is_finite() {
                        w.push((c, g));
                        *total += g;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The axis-by-axis Gaussian gives the per-cell loop's cells in the same order and the same
    /// weights to 1e-14 relative (only the exponentials' rounding differs), on a graded mesh.
    #[test]
    fn axis_by_axis_kernel_equals_the_per_cell_loop() {
        let axis = |n: usize, h: f64| (0..=n).map(|i| h * (i as f64).powf(1.1)).collect::<Vec<f64>>();
        let mesh = RectilinearMesh {
            faces: [axis(12, 1e-3), axis(10, 1.2e-3), axis(14, 0.9e-3)],
        };
        for (x, r) in [
            (Vec3::new(4.1e-3, 5.3e-3, 6.7e-3), 0.6e-3),
            (Vec3::new(0.2e-3, 0.1e-3, 9e-3), 0.9e-3),
        ] {
            let mut fast = Vec::new();
            kernel(&mesh, &x, r, 1.0, &mut fast);
            let sigma = 2.0 * r;
            let reach = 3.0 * sigma;
            let lo = [0, 1, 2].map(|a| nearest_axis(&mesh, a, x[a] - reach));
            let hi = [0, 1, 2].map(|a| nearest_axis(&mesh, a, x[a] + reach));
            let (mut slow, mut total) = (Vec::new(), 0.0);
            kernel_per_cell(
                &mesh,
                &x,
                lo,
                hi,
                reach,
                1.0 / (2.0 * sigma * sigma),
                &mut slow,
                &mut total,
            );
            assert!(fast.len() > 8 && fast.len() == slow.len());
            for (&(cf, wf), &(cs, ws)) in fast.iter().zip(&slow) {
                assert_eq!(cf, cs);
                assert!(
                    (wf - ws / total).abs() <= 1e-14 * wf.max(ws / total),
                    "cell {cf}: {wf} vs {}",
                    ws / total
                );
            }
        }
    }

    /// The guessed cell of `nearest_axis` is the search's (faces included), and the small
    /// axis-by-axis arrays give the wide ones' bits.
    #[test]
    fn the_fast_look_ups_and_small_arrays_give_the_same_bits() {
        let graded = |n: usize, h: f64| (0..=n).map(|i| h * (i as f64).powf(1.3)).collect::<Vec<f64>>();
        for mesh in [
            RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.02, 0.02, 0.06), [8, 8, 24]),
            RectilinearMesh {
                faces: [graded(12, 1e-3), graded(7, 2e-3), graded(20, 0.5e-3)],
            },
        ] {
            for a in 0..3 {
                let f = &mesh.faces[a];
                let n = f.len() - 1;
                let search = |x: f64| {
                    if x <= f[0] {
                        0
                    } else if x >= f[n] {
                        n - 1
                    } else {
                        f.partition_point(|&v| v <= x).saturating_sub(1).min(n - 1)
                    }
                };
                for k in 0..=4000 {
                    let x = f[0] - 1e-3 + (f[n] - f[0] + 2e-3) * k as f64 / 4000.0;
                    assert_eq!(nearest_axis(&mesh, a, x), search(x), "axis {a}, x {x}");
                }
                for &x in f {
                    assert_eq!(nearest_axis(&mesh, a, x), search(x));
                }
            }
            let mut compared = 0;
            for k in 0..200 {
                let t = |s: f64| (k as f64 * s).fract();
                let x = Vec3::new(t(0.7548), t(0.5698), t(0.4389)).component_mul(&mesh.max());
                let r = 0.3e-3 + 0.4e-3 * t(0.31);
                let sigma = 2.0 * r;
                let reach = 3.0 * sigma;
                let lo = [0, 1, 2].map(|a| nearest_axis(&mesh, a, x[a] - reach));
                let hi = [0, 1, 2].map(|a| nearest_axis(&mesh, a, x[a] + reach));
                let span = [0, 1, 2].map(|a| hi[a] - lo[a] + 1);
                if span.iter().any(|&m| m > KERNEL_AXIS_SMALL) {
                    continue;
                }
                let inv_two_var = 1.0 / (2.0 * sigma * sigma);
                let (mut small, mut wide) = (Vec::new(), Vec::new());
                let ts = kernel_axes::<KERNEL_AXIS_SMALL>(&mesh, &x, lo, span, reach, inv_two_var, &mut small);
                let tw = kernel_axes::<KERNEL_AXIS_CAP>(&mesh, &x, lo, span, reach, inv_two_var, &mut wide);
                compared += usize::from(!small.is_empty());
                assert_eq!((ts, &small), (tw, &wide));
            }
            assert!(compared > 100, "{compared} kernels compared");
        }
    }

    /// A second `compute` with the same inputs keeps the results; one moved particle (by one
    /// ulp of its x) or a changed radius gives what a fresh `VoidFraction` computes.
    #[test]
    fn compute_is_redone_whenever_an_input_changed() {
        let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::repeat(0.01), [5, 5, 5]);
        let mut x: Vec<Vec3> = (0..20).map(|i| Vec3::new(1e-3 + 4e-4 * i as f64, 5e-3, 3e-3)).collect();
        let mut r = vec![0.8e-3; 20];
        let mut vf = VoidFraction::new(VoidFractionMethod::kernel(), DEFAULT_EPS_MIN);
        vf.compute(&mesh, &x, &r);
        let first = vf.eps().to_vec();
        vf.compute(&mesh, &x, &r);
        assert_eq!(vf.eps(), first.as_slice());
        let fresh = |x: &[Vec3], r: &[f64]| {
            let mut f = VoidFraction::new(VoidFractionMethod::kernel(), DEFAULT_EPS_MIN);
            f.compute(&mesh, x, r);
            f.eps().to_vec()
        };
        x[7].x = f64::from_bits(x[7].x.to_bits() + 1);
        x[3].z += 2e-3;
        vf.compute(&mesh, &x, &r);
        assert_eq!(vf.eps(), fresh(&x, &r).as_slice());
        assert_ne!(vf.eps(), first.as_slice());
        r[0] = 1.0e-3;
        vf.compute(&mesh, &x, &r);
        assert_eq!(vf.eps(), fresh(&x, &r).as_slice());
    }
}
