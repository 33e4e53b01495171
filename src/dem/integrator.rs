//! Velocity Verlet for translation and rotation (spheres: isotropic inertia, no gyroscopic term):
//! kick ½Δt → drift Δt → forces → kick ½Δt, second order and symplectic for conservative
//! forces. The step engine fuses these with its other passes (`step`); the arithmetic is here.

use super::Vec3;

/// The velocity change of half a step under force `f` on a body of inverse mass `inv_m`:
/// f ½Δt/m (and likewise the spin's under a torque, with 1/I).
#[inline(always)]
pub fn half_kick(f: Vec3, half_dt: f64, inv_m: f64) -> Vec3 {
    f * (half_dt * inv_m)
}

/// The first half kick of `v0` by `dv`, and the velocity predicted at the end of the step,
/// v + dv once more: the velocity-dependent contact forces take it, which makes the damped
/// impact second-order accurate in Δt.
#[inline(always)]
pub fn kick_and_predict(v0: Vec3, dv: Vec3) -> (Vec3, Vec3) {
    let v = v0 + dv;
    (v, v + dv)
}

/// The drift of `x0` at velocity `v` over Δt.
#[inline(always)]
pub fn drift(x0: Vec3, v: Vec3, dt: f64) -> Vec3 {
    x0 + v * dt
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body under a constant force: one step of kick, drift, kick is exact for it
    /// (x = x0 + v0 Δt + ½ a Δt², v = v0 + a Δt).
    #[test]
    fn a_constant_force_is_integrated_exactly() {
        let (m, dt) = (2.0, 0.1);
        let f = Vec3::new(0.0, 0.0, -4.0);
        let (x0, v0) = (Vec3::new(1.0, 0.0, 3.0), Vec3::new(0.5, 0.0, 0.0));
        let dv = half_kick(f, 0.5 * dt, 1.0 / m);
        let (v_half, v_pred) = kick_and_predict(v0, dv);
        let x = drift(x0, v_half, dt);
        let v = v_half + half_kick(f, 0.5 * dt, 1.0 / m);
        let a = f / m;
        assert!((x - (x0 + v0 * dt + a * (0.5 * dt * dt))).norm() < 1e-15);
        assert!((v - (v0 + a * dt)).norm() < 1e-15);
        assert_eq!(v_pred, v);
    }
}
