//! Diameters of a fill species: one value or a truncated distribution, sampled with explicit
//! uniform draws (Box-Muller for the normal) so the sequence is fixed by the seed alone.

use super::ctx::Ctx;
use super::raw::{DiameterSpec, Distribution};
use super::seeds::unit;
use super::validate::{positive, Res};
use rand_pcg::Pcg64;
use std::f64::consts::PI;

/// A truncation window must hold at least this much of the distribution, so rejection sampling
/// needs on average at most 100 draws per diameter.
const MIN_WINDOW_PROBABILITY: f64 = 0.01;
/// Rejection draws per diameter before giving up (never reached with the window check above).
const MAX_DRAWS: usize = 100_000;

/// Checks the spec; `key` is `particles.fill[i].species[j].diameter`.
pub fn validate(ctx: &Ctx, key: &str, spec: &DiameterSpec, smallest_side: f64) -> Res<()> {
    let (min, max) = match spec {
        DiameterSpec::Fixed(d) => return super::validate::diameter(ctx, key, *d, smallest_side).map(|_| ()),
        DiameterSpec::Distribution(Distribution::Uniform { min, max }) => (*min, *max),
        DiameterSpec::Distribution(Distribution::Normal { mean, std, min, max }) => {
            positive(ctx, &format!("{key}.mean"), *mean, "the mean diameter in m")?;
            positive(
                ctx,
                &format!("{key}.std"),
                *std,
                "the standard deviation in m; use a fixed diameter for no spread",
            )?;
            (*min, *max)
        }
        DiameterSpec::Distribution(Distribution::Lognormal {
            median,
            sigma,
            min,
            max,
        }) => {
            positive(ctx, &format!("{key}.median"), *median, "the median diameter in m")?;
            positive(
                ctx,
                &format!("{key}.sigma"),
                *sigma,
                "the standard deviation of ln d (dimensionless, e.g. 0.1)",
            )?;
            (*min, *max)
        }
    };
    super::validate::diameter(ctx, &format!("{key}.min"), min, smallest_side)?;
    super::validate::diameter(ctx, &format!("{key}.max"), max, smallest_side)?;
    if min >= max {
        return Err(ctx
            .err(&format!("{key}.max"), format!("max must be greater than min ({min} m)"))
            .hint("for equal spheres write diameter = <number>"));
    }
    if let DiameterSpec::Distribution(dist) = spec {
        let p = window_probability(dist);
        if p < MIN_WINDOW_PROBABILITY {
            return Err(ctx
                .err(
                    key,
                    format!(
                        "the window [min, max] holds only {:.2} % of the distribution",
                        100.0 * p
                    ),
                )
                .hint("widen [min, max] or move it around the mean/median"));
        }
    }
    Ok(())
}

/// Smallest and largest diameter the spec can produce.
pub fn bounds(spec: &DiameterSpec) -> (f64, f64) {
    match spec {
        DiameterSpec::Fixed(d) => (*d, *d),
        DiameterSpec::Distribution(
            Distribution::Uniform { min, max }
            | Distribution::Normal { min, max, .. }
            | Distribution::Lognormal { min, max, .. },
        ) => (*min, *max),
    }
}

/// One diameter; `None` only if rejection sampling ran out of draws (the spec was validated).
pub fn sample(spec: &DiameterSpec, rng: &mut Pcg64) -> Option<f64> {
    match spec {
        DiameterSpec::Fixed(d) => Some(*d),
        DiameterSpec::Distribution(Distribution::Uniform { min, max }) => Some(min + unit(rng) * (max - min)),
        DiameterSpec::Distribution(Distribution::Normal { mean, std, min, max }) => {
            truncated(rng, *min, *max, |rng| mean + std * standard_normal(rng))
        }
        DiameterSpec::Distribution(Distribution::Lognormal {
            median,
            sigma,
            min,
            max,
        }) => truncated(rng, *min, *max, |rng| median * (sigma * standard_normal(rng)).exp()),
    }
}

fn truncated(rng: &mut Pcg64, min: f64, max: f64, mut draw: impl FnMut(&mut Pcg64) -> f64) -> Option<f64> {
    (0..MAX_DRAWS).map(|_| draw(rng)).find(|d| (min..=max).contains(d))
}

/// Box-Muller, cosine branch only (one normal per two uniforms keeps the stream simple).
fn standard_normal(rng: &mut Pcg64) -> f64 {
    let u1 = 1.0 - unit(rng); // (0, 1]: ln never sees 0
    let u2 = unit(rng);
    (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
}

fn window_probability(dist: &Distribution) -> f64 {
    match *dist {
        Distribution::Uniform { .. } => 1.0,
        Distribution::Normal { mean, std, min, max } => normal_cdf((max - mean) / std) - normal_cdf((min - mean) / std),
        Distribution::Lognormal {
            median,
            sigma,
            min,
            max,
        } => normal_cdf((max / median).ln() / sigma) - normal_cdf((min / median).ln() / sigma),
    }
}

fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

/// Complementary error function, Numerical Recipes' Chebyshev fit (|error| < 1.2e-7): ample
/// for deciding whether a truncation window is too narrow.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806
                        + t * (0.27886807
                            + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::seeds::rng;

    #[test]
    fn normal_cdf_known_values() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.0) - 0.841344746).abs() < 1e-6);
        assert!((normal_cdf(-2.0) - 0.022750132).abs() < 1e-6);
    }

    #[test]
    fn samples_stay_in_the_window_with_the_right_mean() {
        let spec = DiameterSpec::Distribution(Distribution::Normal {
            mean: 1e-3,
            std: 1e-4,
            min: 8e-4,
            max: 1.2e-3,
        });
        let mut r = rng(5);
        let xs: Vec<f64> = (0..20_000).map(|_| sample(&spec, &mut r).unwrap()).collect();
        assert!(xs.iter().all(|&d| (8e-4..=1.2e-3).contains(&d)));
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        assert!((mean - 1e-3).abs() < 5e-6, "mean {mean}");
    }

    #[test]
    fn lognormal_median_is_the_median() {
        let spec = DiameterSpec::Distribution(Distribution::Lognormal {
            median: 1e-3,
            sigma: 0.1,
            min: 5e-4,
            max: 2e-3,
        });
        let mut r = rng(9);
        let mut xs: Vec<f64> = (0..20_001).map(|_| sample(&spec, &mut r).unwrap()).collect();
        xs.sort_by(f64::total_cmp);
        assert!((xs[10_000] / 1e-3 - 1.0).abs() < 0.01);
    }

    #[test]
    fn uniform_covers_the_range() {
        let spec = DiameterSpec::Distribution(Distribution::Uniform { min: 1.0, max: 2.0 });
        let mut r = rng(1);
        let xs: Vec<f64> = (0..1000).map(|_| sample(&spec, &mut r).unwrap()).collect();
        assert!(xs.iter().all(|&d| (1.0..2.0).contains(&d)));
        assert!(xs.iter().any(|&d| d < 1.1) && xs.iter().any(|&d| d > 1.9));
    }
}
