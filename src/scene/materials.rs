//! Materials and the pair table (per-pair overrides + the mixing rule).
//!
//! Mixing rule: a pair of two different materials without an `[[interactions]]` entry (or with an
//! entry that leaves a value out) takes the geometric mean √(a·b) of the two materials' values.
//! A material paired with itself uses its own values.

use super::ctx::Ctx;
use super::model::{Material, PairProps};
use super::raw::{RawInteraction, RawMaterial};
use super::validate::{finite, non_negative, positive, Res};

/// Plausible densities, kg/m³: aerogel-like foams to osmium (22 600) with a margin.
const DENSITY_RANGE: (f64, f64) = (1.0, 1.0e5);
/// Plausible Young's moduli, Pa: soft gels (kPa) to diamond (1.2e12) with a margin.
const MODULUS_RANGE: (f64, f64) = (1.0e3, 1.0e13);

/// The resolved pair table, and which pair values came from an `[[interactions]]` entry.
pub struct PairTable {
    pub props: Vec<PairProps>,
    /// `explicit[a * n + b]`: the pair is a material with itself or has an `[[interactions]]`
    /// entry (values that entry leaves out still use the mixing rule).
    pub explicit: Vec<bool>,
}

pub fn build_materials(ctx: &Ctx, raw: &[RawMaterial]) -> Res<Vec<Material>> {
    if raw.is_empty() {
        return Err(ctx
            .err("materials", "no materials are defined")
            .hint("add at least one [[materials]] table with name, density, youngs_modulus, poisson_ratio, restitution, friction"));
    }
    if raw.len() > u16::MAX as usize {
        return Err(ctx
            .err("materials", format!("{} materials are defined", raw.len()))
            .hint(format!("at most {} are supported", u16::MAX)));
    }
    let mut out: Vec<Material> = Vec::with_capacity(raw.len());
    for (i, m) in raw.iter().enumerate() {
        let k = |field: &str| format!("materials[{i}].{field}");
        if m.name.trim().is_empty() {
            return Err(ctx
                .err(&k("name"), "the material name is empty")
                .hint("give it a name such as \"glass\""));
        }
        if let Some(j) = out.iter().position(|o| o.name == m.name) {
            return Err(ctx
                .err(
                    &k("name"),
                    format!("duplicate material name, already defined as materials[{j}]"),
                )
                .hint("material names must be unique; rename one of them"));
        }
        let density = positive(ctx, &k("density"), m.density, "a density in kg/m3, e.g. 2500 for glass")?;
        if !(DENSITY_RANGE.0..=DENSITY_RANGE.1).contains(&density) {
            return Err(ctx
                .err(
                    &k("density"),
                    format!(
                        "the density is outside the plausible range [{:e}, {:e}] kg/m3",
                        DENSITY_RANGE.0, DENSITY_RANGE.1
                    ),
                )
                .hint("density is in kg/m3: glass 2500, steel 7800, water 1000"));
        }
        let e = positive(ctx, &k("youngs_modulus"), m.youngs_modulus, "E is in Pa: 5 MPa = 5.0e6")?;
        if !(MODULUS_RANGE.0..=MODULUS_RANGE.1).contains(&e) {
            return Err(ctx
                .err(
                    &k("youngs_modulus"),
                    format!(
                        "Young's modulus is outside the plausible range [{:e}, {:e}] Pa",
                        MODULUS_RANGE.0, MODULUS_RANGE.1
                    ),
                )
                .hint("E is in Pa: 5 MPa = 5.0e6, glass 6.3e10, steel 2.1e11"));
        }
        let nu = finite(ctx, &k("poisson_ratio"), m.poisson_ratio)?;
        if !(nu > -1.0 && nu < 0.5) {
            return Err(ctx.err(&k("poisson_ratio"), "the Poisson ratio must be in (-1, 0.5)").hint(
                "0.5 is an incompressible solid, for which Hertz contact has no shear modulus (glass: 0.22, steel: 0.3)",
            ));
        }
        let restitution = restitution(ctx, &k("restitution"), m.restitution)?;
        let friction = non_negative(
            ctx,
            &k("friction"),
            m.friction,
            "the sliding friction coefficient must be >= 0 (glass on glass: about 0.3-0.5)",
        )?;
        let rolling_friction = match m.rolling_friction {
            Some(v) => non_negative(
                ctx,
                &k("rolling_friction"),
                v,
                "the rolling friction coefficient must be >= 0; 0 turns rolling resistance off",
            )?,
            None => 0.0,
        };
        out.push(Material {
            name: m.name.clone(),
            density,
            youngs_modulus: e,
            poisson_ratio: nu,
            restitution,
            friction,
            rolling_friction,
        });
    }
    Ok(out)
}

fn restitution(ctx: &Ctx, key: &str, e: f64) -> Res<f64> {
    finite(ctx, key, e)?;
    if e > 0.0 && e <= 1.0 {
        Ok(e)
    } else {
        Err(ctx.err(key, "the coefficient of restitution must be in (0, 1]").hint(
            "1 is a perfectly elastic bounce, small values are very dissipative (glass: about 0.9); 0 is not supported",
        ))
    }
}

/// The index of a material by name, or an error listing the defined names.
pub fn material_index(ctx: &Ctx, materials: &[Material], key: &str, name: &str) -> Res<usize> {
    materials.iter().position(|m| m.name == name).ok_or_else(|| {
        ctx.err(key, format!("unknown material \"{name}\""))
            .hint(format!("defined materials: {}", defined(materials)))
    })
}

pub fn defined(materials: &[Material]) -> String {
    materials
        .iter()
        .map(|m| format!("\"{}\"", m.name))
        .collect::<Vec<_>>()
        .join(", ")
}

fn geometric_mean(a: f64, b: f64) -> f64 {
    (a * b).sqrt()
}

/// The mixing rule for a pair without overrides.
pub fn mixed(a: &Material, b: &Material) -> PairProps {
    PairProps {
        restitution: geometric_mean(a.restitution, b.restitution),
        friction: geometric_mean(a.friction, b.friction),
        rolling_friction: geometric_mean(a.rolling_friction, b.rolling_friction),
    }
}

pub fn build_pairs(ctx: &Ctx, materials: &[Material], raw: &[RawInteraction]) -> Res<PairTable> {
    let n = materials.len();
    let mut props = Vec::with_capacity(n * n);
    for a in materials {
        for b in materials {
            props.push(if a.name == b.name {
                PairProps {
                    restitution: a.restitution,
                    friction: a.friction,
                    rolling_friction: a.rolling_friction,
                }
            } else {
                mixed(a, b)
            });
        }
    }
    let mut explicit: Vec<bool> = (0..n * n).map(|i| i / n == i % n).collect();
    let mut seen: Vec<Option<usize>> = vec![None; n * n];
    for (i, it) in raw.iter().enumerate() {
        let k = |field: &str| format!("interactions[{i}].{field}");
        let a = material_index(
            ctx,
            materials,
            &format!("interactions[{i}].materials[0]"),
            &it.materials[0],
        )?;
        let b = material_index(
            ctx,
            materials,
            &format!("interactions[{i}].materials[1]"),
            &it.materials[1],
        )?;
        if let Some(j) = seen[a * n + b] {
            return Err(ctx
                .err(&k("materials"), format!("the pair is already set by interactions[{j}]"))
                .hint("give each pair of materials at most one [[interactions]] entry"));
        }
        seen[a * n + b] = Some(i);
        seen[b * n + a] = Some(i);
        let mut p = props[a * n + b];
        if let Some(e) = it.restitution {
            p.restitution = restitution(ctx, &k("restitution"), e)?;
        }
        if let Some(f) = it.friction {
            p.friction = non_negative(ctx, &k("friction"), f, "the sliding friction coefficient must be >= 0")?;
        }
        if let Some(f) = it.rolling_friction {
            p.rolling_friction = non_negative(
                ctx,
                &k("rolling_friction"),
                f,
                "the rolling friction coefficient must be >= 0",
            )?;
        }
        for idx in [a * n + b, b * n + a] {
            props[idx] = p;
            explicit[idx] = true;
        }
    }
    Ok(PairTable { props, explicit })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(name: &str, e: f64, mu: f64) -> Material {
        Material {
            name: name.into(),
            density: 2500.0,
            youngs_modulus: 5e6,
            poisson_ratio: 0.3,
            restitution: e,
            friction: mu,
            rolling_friction: 0.0,
        }
    }

    #[test]
    fn mixing_is_the_geometric_mean() {
        let p = mixed(&mat("a", 0.9, 0.4), &mat("b", 0.4, 0.1));
        assert!((p.restitution - 0.6).abs() < 1e-15);
        assert!((p.friction - 0.2).abs() < 1e-15);
        assert_eq!(p.rolling_friction, 0.0);
    }
}
