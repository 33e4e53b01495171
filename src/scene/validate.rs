//! Small numeric checks shared by every section; each names the key and says what is allowed.

use super::ctx::Ctx;
use super::error::CaseError;
use super::model::Vec3;

pub type Res<T> = Result<T, CaseError>;

/// TOML accepts `inf` and `nan`; no physical input here can be either.
pub fn finite(ctx: &Ctx, key: &str, v: f64) -> Res<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ctx
            .err(key, "is not a finite number")
            .hint("write a finite number in SI units"))
    }
}

/// A finite number > 0. `what` completes "must be > 0; <what>", e.g. "a length in m".
pub fn positive(ctx: &Ctx, key: &str, v: f64, what: &str) -> Res<f64> {
    finite(ctx, key, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(key, "must be > 0").hint(what.to_string()))
    }
}

/// A finite number ≥ 0.
pub fn non_negative(ctx: &Ctx, key: &str, v: f64, what: &str) -> Res<f64> {
    finite(ctx, key, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ctx.err(key, "must be >= 0").hint(what.to_string()))
    }
}

/// Three finite components; the error names the component, e.g. `domain.min[2]`.
pub fn vec3(ctx: &Ctx, key: &str, a: [f64; 3]) -> Res<Vec3> {
    for (i, &x) in a.iter().enumerate() {
        finite(ctx, &format!("{key}[{i}]"), x)?;
    }
    Ok(Vec3::new(a[0], a[1], a[2]))
}

pub fn opt_vec3(ctx: &Ctx, key: &str, a: Option<[f64; 3]>) -> Res<Vec3> {
    a.map_or(Ok(Vec3::zeros()), |a| vec3(ctx, key, a))
}

/// A particle diameter: > 0 and no larger than the smallest side of the box.
pub fn diameter(ctx: &Ctx, key: &str, d: f64, smallest_side: f64) -> Res<f64> {
    positive(ctx, key, d, "a particle diameter in m, e.g. 0.001 for 1 mm")?;
    if d > smallest_side {
        return Err(ctx
            .err(
                key,
                format!(
                    "the diameter is larger than the smallest side of the domain box ({} m)",
                    smallest_side
                ),
            )
            .hint("diameters are in m: 1 mm = 0.001"));
    }
    Ok(d)
}

/// Formats a number for messages: short, and in the same notation users write.
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{x:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{x:.3e}");
        // 1.000e-5 -> 1e-5
        match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') {
                    m.trim_end_matches('0').trim_end_matches('.')
                } else {
                    m
                };
                format!("{m}e{e}")
            }
            None => s,
        }
    }
}

/// A position for messages: `(x, y, z)` in m.
pub fn pos(p: &Vec3) -> String {
    format!("({}, {}, {})", num(p.x), num(p.y), num(p.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(1e-5), "1e-5");
        assert_eq!(num(1.2239e-5), "1.224e-5");
        assert_eq!(num(0.001), "0.001");
        assert_eq!(num(0.0011), "0.0011");
        assert_eq!(num(2500.0), "2500");
        assert_eq!(num(0.25), "0.25");
        assert_eq!(num(5e6), "5e6");
        assert_eq!(num(-9.81), "-9.81");
        assert_eq!(num(0.0), "0");
    }
}
