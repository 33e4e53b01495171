//! `[[particles.list]]`: particles written out one by one in the case file.

use super::ctx::Ctx;
use super::materials::material_index;
use super::model::{Material, ParticleSet};
use super::origin::{Origin, Origins};
use super::raw::RawListParticle;
use super::validate::{diameter, opt_vec3, vec3, Res};

pub fn add_list(
    ctx: &Ctx,
    raw: &[RawListParticle],
    materials: &[Material],
    smallest_side: f64,
    out: &mut ParticleSet,
    origins: &mut Origins,
) -> Res<()> {
    for (i, p) in raw.iter().enumerate() {
        let k = |field: &str| format!("particles.list[{i}].{field}");
        let m = material_index(ctx, materials, &k("material"), &p.material)?;
        let d = diameter(ctx, &k("diameter"), p.diameter, smallest_side)?;
        let x = vec3(ctx, &k("position"), p.position)?;
        let v = opt_vec3(ctx, &k("velocity"), p.velocity)?;
        let w = opt_vec3(ctx, &k("spin"), p.spin)?;
        out.push(x, v, w, d, m as u16);
        origins.of.push(Origin::List { index: i });
    }
    Ok(())
}
