//! `[time]`: the end time, output intervals, and the rules for Δt.
//!
//! `dt = "auto"` gives Δt = dt_fraction × the smallest Rayleigh time of the particles
//! (dt_fraction in (0, 0.5], default 0.2). A fixed dt above DT_STABILITY_FRACTION × T_R is
//! refused, above DT_WARN_FRACTION × T_R it is a warning.

use super::ctx::Ctx;
use super::derived::{resolve_dt, RayleighMin};
use super::model::{Material, TimeSettings, TimeStep};
use super::raw::{RawDt, RawTime};
use super::validate::{num, positive, Res};
use crate::dem::time_step::{DT_AUTO_FRACTION, DT_STABILITY_FRACTION, DT_WARN_FRACTION};

/// Validates the numbers of `[time]` (the Rayleigh-time rules come later, in `check_dt`).
pub fn build_time(ctx: &Ctx, raw: &RawTime, warnings: &mut Vec<String>) -> Res<TimeSettings> {
    let end = positive(ctx, "time.end", raw.end, "the simulated end time in s")?;
    let dt = match raw.dt {
        RawDt::Fixed(dt) => {
            positive(ctx, "time.dt", dt, "a time step in s, or dt = \"auto\"")?;
            if raw.dt_fraction.is_some() {
                warnings.push("time.dt_fraction is ignored because time.dt is a fixed number".to_string());
            }
            TimeStep::Fixed(dt)
        }
        RawDt::Auto => {
            let fraction = raw.dt_fraction.unwrap_or(DT_AUTO_FRACTION);
            positive(
                ctx,
                "time.dt_fraction",
                fraction,
                "a fraction of the Rayleigh time in (0, 0.5], typically 0.2",
            )?;
            if fraction > DT_STABILITY_FRACTION {
                return Err(ctx
                    .err(
                        "time.dt_fraction",
                        format!("must be at most {DT_STABILITY_FRACTION}: larger steps are not stable"),
                    )
                    .hint("use a fraction in (0, 0.5]; 0.2 is the usual choice"));
            }
            TimeStep::Auto { fraction }
        }
    };
    let output_interval = positive(
        ctx,
        "time.output_interval",
        raw.output_interval,
        "the time between output frames in s",
    )?;
    let checkpoint_interval = match raw.checkpoint_interval {
        Some(c) => Some(positive(
            ctx,
            "time.checkpoint_interval",
            c,
            "the time between checkpoints in s",
        )?),
        None => None,
    };
    Ok(TimeSettings {
        end,
        dt,
        output_interval,
        checkpoint_interval,
    })
}

/// Checks Δt against the smallest Rayleigh time and the other intervals.
pub fn check_dt(
    ctx: &Ctx,
    time: &TimeSettings,
    rayleigh: &RayleighMin,
    materials: &[Material],
    warnings: &mut Vec<String>,
) -> Res<f64> {
    let dt = resolve_dt(time.dt, Some(rayleigh));
    let tr = rayleigh.time;
    let source = format!(
        "smallest Rayleigh time T_R = {} s, {} ({}, d = {} m)",
        num(tr),
        rayleigh.source(),
        materials.get(rayleigh.material).map_or("?", |m| m.name.as_str()),
        num(rayleigh.diameter)
    );
    if let TimeStep::Fixed(_) = time.dt {
        if dt > DT_STABILITY_FRACTION * tr {
            return Err(ctx
                .err(
                    "time.dt",
                    format!(
                        "Δt = {:.2} T_R is above the stability limit {DT_STABILITY_FRACTION} T_R = {} s ({source})",
                        dt / tr,
                        num(DT_STABILITY_FRACTION * tr)
                    ),
                )
                .hint(format!(
                    "use dt = \"auto\" ({DT_AUTO_FRACTION} T_R = {} s) or a fixed dt <= {} s",
                    num(DT_AUTO_FRACTION * tr),
                    num(DT_STABILITY_FRACTION * tr)
                )));
        }
    }
    if dt > DT_WARN_FRACTION * tr {
        warnings.push(format!(
            "Δt = {} s is {:.2} T_R, above {DT_WARN_FRACTION} T_R ({source}): stable, but contacts are poorly resolved; {DT_AUTO_FRACTION} T_R is usual",
            num(dt),
            dt / tr
        ));
    }
    if time.end < dt {
        return Err(ctx
            .err(
                "time.end",
                format!("the end time is shorter than one time step (Δt = {} s)", num(dt)),
            )
            .hint("time.end is the simulated time in s; make it at least Δt"));
    }
    if time.output_interval < dt {
        warnings.push(format!(
            "time.output_interval = {} s is shorter than Δt = {} s: every step is written",
            num(time.output_interval),
            num(dt)
        ));
    }
    if let Some(c) = time.checkpoint_interval {
        if c < dt {
            warnings.push(format!(
                "time.checkpoint_interval = {} s is shorter than Δt = {} s",
                num(c),
                num(dt)
            ));
        }
    }
    Ok(dt)
}
