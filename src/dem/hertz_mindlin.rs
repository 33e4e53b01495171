//! The Hertz-Mindlin contact force (docs/physics.md §3), shared by particle-particle and
//! particle-wall contacts (a wall is a sphere of infinite radius and mass).

use super::{ContactLaw, Vec3};

/// Force on sphere i at one contact: the normal part along `n` and the tangential vector.
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactForce {
    pub normal: f64,
    pub tangential: Vec3,
}

/// `n`: unit normal from the partner to sphere i; `v_rel`: velocity of i's surface at the contact
/// point minus the partner's; `spring`: the Mindlin tangential spring δt (contact history),
/// updated in place; `delta` > 0 the overlap.
#[inline(always)]
pub fn contact_force(
    law: &ContactLaw,
    r_eff: f64,
    m_eff: f64,
    delta: f64,
    n: &Vec3,
    v_rel: &Vec3,
    spring: &mut Vec3,
    dt: f64,
) -> ContactForce {
    let sqrt_rd = (r_eff * delta).sqrt();
    let s_n = 2.0 * law.e_star * sqrt_rd;
    let v_n = v_rel.dot(n);
    // −2√(5/6)β √(S m*): S_t = (4G*/E*) S_n, so the tangential one is a fixed multiple.
    let damp_n = law.damping * (s_n * m_eff).sqrt();
    // 4/3 E* √R* δ^{3/2} = 2/3 S_n δ.
    let mut f_n = (2.0 / 3.0) * s_n * delta - damp_n * v_n;
    if !law.allow_tension && f_n < 0.0 {
        f_n = 0.0;
    }

    let v_t = v_rel - v_n * n;
    // Keep the spring in the current tangent plane as the normal turns, with its length.
    let old2 = spring.norm_squared();
    let mut xi = *spring;
    if old2 > 0.0 {
        xi -= xi.dot(n) * n;
        let new2 = xi.norm_squared();
        if new2 > 0.0 {
            xi *= (old2 / new2).sqrt();
        }
    }
    xi += v_t * dt;

    let s_t = 8.0 * law.g_star * sqrt_rd;
    let limit = law.friction * f_n.abs();
    let f_spring = -s_t * xi;
    let spring2 = f_spring.norm_squared();
    let f_t = if spring2 > limit * limit {
        // Gross sliding: the spring is cut back to the Coulomb limit (no damping while it slides).
        let f = f_spring * (limit / spring2.sqrt());
        xi = -f / s_t;
        f
    } else {
        let f = f_spring - damp_n * law.tangential_damping_ratio * v_t;
        let f2 = f.norm_squared();
        if f2 > limit * limit {
            f * (limit / f2.sqrt())
        } else {
            f
        }
    };
    *spring = xi;
    ContactForce {
        normal: f_n,
        tangential: f_t,
    }
}

/// Constant directional torque rolling resistance on sphere i, −μr R* |F_n| ω̂_rel, capped so
/// that one step cannot reverse the relative spin (which would make it chatter).
#[inline(always)]
pub fn rolling_torque(law: &ContactLaw, r_eff: f64, f_n: f64, w_rel: &Vec3, inv_inertia_sum: f64, dt: f64) -> Vec3 {
    let w = w_rel.norm();
    if law.rolling_friction == 0.0 || w == 0.0 {
        return Vec3::zeros();
    }
    let t = (law.rolling_friction * r_eff * f_n.abs()).min(w / (dt * inv_inertia_sum));
    -t / w * w_rel
}

/// Elastic energy stored in the normal Hertz spring at overlap δ: 8/15 E* √R* δ^{5/2}.
pub fn normal_elastic_energy(law: &ContactLaw, r_eff: f64, delta: f64) -> f64 {
    8.0 / 15.0 * law.e_star * r_eff.sqrt() * delta.powf(2.5)
}
