//! `[fluid]` and `[fluid.coupling]`: the back-end, the liquid, its mesh and the exchange options.

use super::ctx::Ctx;
use super::model::{
    CouplingSettings, FluidBackend, FluidFace, FluidSettings, Interpolation, MeanPressureGradient, OutletTreatment,
    VoidFractionSpec,
};
use super::raw::{
    RawBackend, RawDt, RawExchange, RawFluid, RawInterpolation, RawInterval, RawMeanGradient, RawOutlet,
    RawVoidFraction,
};
use super::validate::{finite, positive, Res};
use crate::mesh::{RectilinearMesh, Vec3};

/// Drag laws the coupling knows by name (src/coupling/drag).
pub const DRAG_LAWS: [&str; 7] = [
    "di_felice",
    "schiller_naumann",
    "gidaspow",
    "beetstra",
    "wen_yu",
    "koch_hill",
    "rong",
];
pub const DEFAULT_MIN_VOID_FRACTION: f64 = 0.1;
pub const DEFAULT_SAMPLES: usize = 5;
pub const DEFAULT_BANDWIDTH: f64 = 2.0;

fn range(ctx: &Ctx, key: &str, v: f64, lo: f64, hi: f64, what: &str) -> Res<f64> {
    finite(ctx, key, v)?;
    if v < lo || v > hi {
        return Err(ctx
            .err(key, format!("is outside the plausible range [{lo:e}, {hi:e}]"))
            .hint(what.to_string()));
    }
    Ok(v)
}

/// σ of the characteristic outlet (Poinsot & Lele 1992; Rudy & Strikwerda 1980 found about 0.27
/// best): large enough to hold the mean pressure, small enough that sound passes.
pub const DEFAULT_OUTLET_RELAXATION: f64 = 0.25;

pub fn build_fluid(
    ctx: &Ctx,
    raw: &RawFluid,
    faces: [[FluidFace; 2]; 3],
    smallest_diameter: f64,
    domain_size: [f64; 3],
    warnings: &mut Vec<String>,
) -> Res<FluidSettings> {
    let backend = match raw.backend {
        None | Some(RawBackend::None) => FluidBackend::None,
        Some(RawBackend::Wc) => FluidBackend::Wc,
        Some(RawBackend::Openfoam) => FluidBackend::OpenFoam,
    };
    let wet = backend != FluidBackend::None;
    let cells =
        match raw.cells {
            Some(c) => {
                for (k, &n) in c.iter().enumerate() {
                    if !(1..=4096).contains(&n) {
                        return Err(ctx
                            .err(&format!("fluid.cells[{k}]"), "must be a whole number from 1 to 4096")
                            .hint("cells of about 2-3 particle diameters, e.g. [8, 8, 24]"));
                    }
                }
                [c[0] as usize, c[1] as usize, c[2] as usize]
            }
            None if wet => return Err(ctx
                .err(
                    "fluid.cells",
                    format!("is required with backend = \"{}\"", backend.name()),
                )
                .hint(
                    "the fluid mesh over the domain box, e.g. cells = [8, 8, 24] for cells of 2-3 particle diameters",
                )),
            None => [1, 1, 1],
        };
    let grading = match raw.grading {
        Some(g) => {
            for (k, &v) in g.iter().enumerate() {
                range(
                    ctx,
                    &format!("fluid.grading[{k}]"),
                    v,
                    1.0e-3,
                    1.0e3,
                    "blockMesh simpleGrading: the last cell's width over the first's along the axis, e.g. grading = [1, 1, 4] for cells growing 4× upward; 1 is uniform",
                )?;
            }
            // A warning, not an error: `--fluid openfoam` runs such a case; the wc back-end
            // refuses it when it is built (assemble.rs `wc_solver`).
            if backend == FluidBackend::Wc && g.iter().any(|&v| v != 1.0) {
                warnings.push(format!(
                    "fluid.grading = {g:?} makes a graded mesh, which only the OpenFOAM back-end solves: run this case with --fluid openfoam (or set backend = \"openfoam\")"
                ));
            }
            g
        }
        None => [1.0; 3],
    };
    let density = range(
        ctx,
        "fluid.density",
        raw.density.unwrap_or(1000.0),
        1.0,
        1.0e5,
        "kg/m³: water 1000",
    )?;
    let viscosity = range(
        ctx,
        "fluid.viscosity",
        raw.viscosity.unwrap_or(1.0e-3),
        1.0e-7,
        1.0e4,
        "dynamic viscosity in Pa·s: water 1.0e-3",
    )?;
    let bulk_viscosity = match raw.bulk_viscosity {
        Some(v) => range(
            ctx,
            "fluid.bulk_viscosity",
            v,
            0.0,
            1.0e4,
            "bulk viscosity in Pa·s, usually 0",
        )?,
        None => 0.0,
    };
    let pressure = finite(ctx, "fluid.pressure", raw.pressure.unwrap_or(0.0))?;
    let tait_exponent = range(
        ctx,
        "fluid.tait_exponent",
        raw.tait_exponent.unwrap_or(7.0),
        1.0,
        20.0,
        "n of the Tait equation: 7 for water",
    )?;
    let sound_speed = match raw.sound_speed {
        Some(c) => positive(ctx, "fluid.sound_speed", c, "c0 in m/s: about 10× the largest flow speed (Mach 0.1), 1480 for real water")?,
        None if backend == FluidBackend::Wc => {
            return Err(ctx.err("fluid.sound_speed", "is required with backend = \"wc\"").hint(
                "c0 in m/s of the weakly-compressible liquid: about 10× the largest flow speed keeps Mach ≤ 0.1 (1480 is real water, and costs 100× more steps)",
            ))
        }
        None => 1480.0,
    };
    let relaxation = match raw.outlet_relaxation {
        Some(s) => range(
            ctx,
            "fluid.outlet_relaxation",
            s,
            0.0,
            10.0,
            "σ of the characteristic outlet's pressure relaxation, e.g. 0.25 (0: no relaxation, the mean pressure may drift)",
        )?,
        None => DEFAULT_OUTLET_RELAXATION,
    };
    let outlet = match raw.outlet {
        None | Some(RawOutlet::Characteristic) => OutletTreatment::Characteristic { relaxation },
        Some(RawOutlet::FixedPressure) => OutletTreatment::FixedPressure,
    };
    let cfl = range(
        ctx,
        "fluid.cfl",
        raw.cfl.unwrap_or(0.5),
        1.0e-3,
        1.0,
        "the acoustic Courant number of the explicit solver, in (0, 1], e.g. 0.5",
    )?;
    let dt = match raw.dt {
        None | Some(RawDt::Auto) => None,
        Some(RawDt::Fixed(v)) => Some(positive(ctx, "fluid.dt", v, "the fluid time step in s, or \"auto\"")?),
    };
    let max_mach = range(
        ctx,
        "fluid.max_mach",
        raw.max_mach.unwrap_or(0.3),
        1.0e-3,
        1.0,
        "the run stops above this Mach number, e.g. 0.3",
    )?;

    let periodic = [0, 1, 2].map(|a| faces[a][0] == FluidFace::Periodic);
    let mean_pressure_gradient = match &raw.mean_pressure_gradient {
        None => MeanPressureGradient::None,
        Some(RawMeanGradient::Named(n)) if n == "mixture_weight" => {
            if !periodic.iter().any(|&p| p) {
                return Err(ctx
                    .err("fluid.mean_pressure_gradient", "\"mixture_weight\" needs a periodic axis")
                    .hint("make the faces along gravity periodic ([faces.z_min] and [faces.z_max] fluid = \"periodic\"), or leave the key out: walls carry the weight"));
            }
            MeanPressureGradient::MixtureWeight
        }
        Some(RawMeanGradient::Named(n)) => {
            return Err(ctx
                .err("fluid.mean_pressure_gradient", format!("unknown value \"{n}\""))
                .hint("\"mixture_weight\", or a vector [gx, gy, gz] in Pa/m along the periodic axes"))
        }
        Some(RawMeanGradient::Vector(v)) => {
            for a in 0..3 {
                let key = format!("fluid.mean_pressure_gradient[{a}]");
                finite(ctx, &key, v[a])?;
                if v[a] != 0.0 && !periodic[a] {
                    return Err(ctx
                        .err(
                            &key,
                            format!(
                                "the {} axis is not periodic: its walls or open faces set the pressure there",
                                ["x", "y", "z"][a]
                            ),
                        )
                        .hint("give a mean gradient only along periodic axes (0 elsewhere)"));
                }
            }
            MeanPressureGradient::Fixed(Vec3::new(v[0], v[1], v[2]))
        }
    };
    let c = &raw.coupling;
    let drag = c.drag.clone().unwrap_or_else(|| "di_felice".into());
    if !DRAG_LAWS.contains(&drag.as_str()) {
        return Err(ctx
            .err("fluid.coupling.drag", format!("unknown drag law \"{drag}\""))
            .hint(format!("one of {}", DRAG_LAWS.map(|d| format!("\"{d}\"")).join(", "))));
    }
    let samples = match c.samples {
        Some(s) if !(1..=16).contains(&s) => {
            return Err(ctx
                .err("fluid.coupling.samples", "must be a whole number from 1 to 16")
                .hint("sub-sample points per axis of each sphere for the divided void fraction, e.g. 5"))
        }
        Some(s) => s as usize,
        None => DEFAULT_SAMPLES,
    };
    let bandwidth = match c.bandwidth {
        Some(b) => positive(
            ctx,
            "fluid.coupling.bandwidth",
            b,
            "the kernel width in particle diameters, e.g. 2",
        )?,
        None => DEFAULT_BANDWIDTH,
    };
    let void_fraction = match c.void_fraction {
        Some(RawVoidFraction::Centre) => VoidFractionSpec::Centre,
        None | Some(RawVoidFraction::Divided) => VoidFractionSpec::Divided { samples },
        Some(RawVoidFraction::Kernel) => VoidFractionSpec::Kernel { bandwidth },
    };
    let min_void_fraction = match c.min_void_fraction {
        Some(e) => {
            finite(ctx, "fluid.coupling.min_void_fraction", e)?;
            if !(e > 0.0 && e < 1.0) {
                return Err(ctx
                    .err("fluid.coupling.min_void_fraction", "must be in (0, 1)")
                    .hint("the lower clamp on ε, e.g. 0.1"));
            }
            e
        }
        None => DEFAULT_MIN_VOID_FRACTION,
    };
    let interval = match c.interval {
        None | Some(RawInterval::Auto) => None,
        Some(RawInterval::Steps(k)) if (1..=1_000_000).contains(&k) => Some(k as u32),
        Some(RawInterval::Steps(_)) => {
            return Err(ctx
                .err(
                    "fluid.coupling.interval",
                    "must be \"auto\" or a whole number from 1 to 1000000",
                )
                .hint("DEM steps per fluid step, e.g. 10"))
        }
    };
    if wet {
        let size = Vec3::new(domain_size[0], domain_size[1], domain_size[2]);
        let mesh = RectilinearMesh::graded(Vec3::zeros(), size, cells, grading);
        let cell = (0..3)
            .flat_map(|a| (0..cells[a]).map(move |i| (a, i)))
            .map(|(a, i)| mesh.width(a, i))
            .fold(f64::INFINITY, f64::min);
        if void_fraction == VoidFractionSpec::Centre && cell < 2.0 * smallest_diameter {
            warnings.push(format!(
                "fluid cells of {cell:.3e} m are smaller than 2 particle diameters ({:.3e} m) with void_fraction = \"centre\": ε can fall to the clamp and the drag jump; use \"divided\" or \"kernel\"",
                2.0 * smallest_diameter
            ));
        }
    }
    Ok(FluidSettings {
        backend,
        cells,
        grading,
        density,
        viscosity,
        bulk_viscosity,
        pressure,
        tait_exponent,
        sound_speed,
        faces,
        outlet,
        cfl,
        dt,
        max_mach,
        mean_pressure_gradient,
        coupling: CouplingSettings {
            drag,
            void_fraction,
            min_void_fraction,
            interpolation: match c.interpolation {
                None | Some(RawInterpolation::Trilinear) => Interpolation::Trilinear,
                Some(RawInterpolation::Cell) => Interpolation::Cell,
            },
            semi_implicit: c.exchange == Some(RawExchange::SemiImplicit),
            interval,
        },
    })
}
