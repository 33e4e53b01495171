//! The modified Tait equation of state, docs/physics.md eq. (9): (p + B)/(p0 + B) = (ρ/ρ0)^n.
//!
//! B is chosen so that the sound speed at ρ0 is the configured c0 whatever p0 is:
//! c² = dp/dρ = n (p0 + B)/ρ0 (ρ/ρ0)^(n−1), so c(ρ0) = c0 requires p0 + B = ρ0 c0²/n, i.e.
//! B = ρ0 c0²/n − p0. With gauge pressure (p0 = 0) this is the textbook B = ρ0 c0²/n; with an
//! absolute p0 and a lowered c0 the textbook B would give c(ρ0) = √(c0² + n p0/ρ0) instead.

use super::lanes::Real;

/// The equation of state, with the power evaluated by `powi` when n is an integer (much faster
/// than `powf` in the hot loop, same value to round-off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tait {
    pub rho0: f64,
    pub p0: f64,
    pub n: f64,
    pub b: f64,
    /// p0 + B = ρ0 c0²/n.
    k: f64,
    n_int: Option<i32>,
}

impl Tait {
    pub fn new(rho0: f64, p0: f64, n: f64, c0: f64) -> Self {
        let k = rho0 * c0 * c0 / n;
        let n_int = (n.fract() == 0.0 && n.abs() < 1000.0).then_some(n as i32);
        Tait {
            rho0,
            p0,
            n,
            b: k - p0,
            k,
            n_int,
        }
    }

    #[inline(always)]
    fn pow_n<T: Real>(&self, x: T) -> T {
        match self.n_int {
            // The usual exponent, straight-line: the loop below with its bit tests and branches
            // costs a tenth of pass 1. The same multiplications in the same order
            // (1·x is exact): x · x² · x⁴.
            Some(7) => {
                let x2 = x * x;
                x * x2 * (x2 * x2)
            }
            Some(i) if i > 0 => {
                // Square-and-multiply inline: powi is an out-of-line libcall here. The first
                // multiply is by 1.0, exact, so the value is the same as without it.
                let (mut acc, mut base, mut e) = (T::splat(1.0), x, i);
                while e > 0 {
                    if e & 1 == 1 {
                        acc = acc * base;
                    }
                    base = base * base;
                    e >>= 1;
                }
                acc
            }
            Some(i) => x.map(|x| x.powi(i)),
            None => x.map(|x| x.powf(self.n)),
        }
    }

    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        self.pressure_lanes(rho)
    }

    /// `pressure` for one or four lanes (bit-identical per lane).
    #[inline(always)]
    pub(crate) fn pressure_lanes<T: Real>(&self, rho: T) -> T {
        T::splat(self.k) * self.pow_n(rho / T::splat(self.rho0)) - T::splat(self.b)
    }

    /// c² = dp/dρ = n (p + B)/ρ.
    #[inline(always)]
    pub fn sound_speed_sq(&self, rho: f64) -> f64 {
        self.n * (self.pressure(rho) + self.b) / rho
    }

    /// c² from a (ρ, p) pair already on the curve: saves the power.
    #[inline(always)]
    pub fn sound_speed_sq_at(&self, rho: f64, p: f64) -> f64 {
        self.n * (p + self.b) / rho
    }

    #[inline(always)]
    pub fn sound_speed(&self, rho: f64) -> f64 {
        self.sound_speed_sq(rho).sqrt()
    }

    /// ρ(p); None below the cavitation limit p ≤ −B, where (9) has no solution.
    pub fn density(&self, p: f64) -> Option<f64> {
        let x = (p + self.b) / self.k;
        (x > 0.0 && x.is_finite()).then(|| self.rho0 * x.powf(1.0 / self.n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_state_and_round_trip() {
        for (p0, c0, n) in [
            (0.0, 20.0, 7.0),
            (1.0e5, 20.0, 7.0),
            (1.0e5, 1480.0, 7.0),
            (0.0, 10.0, 1.4),
        ] {
            let t = Tait::new(1000.0, p0, n, c0);
            // p(ρ0) = p0 and c(ρ0) = c0 to round-off.
            assert!((t.pressure(1000.0) - p0).abs() <= 1e-12 * (p0.abs() + t.b.abs()));
            assert!((t.sound_speed(1000.0) - c0).abs() < 1e-12 * c0);
            for r in [990.0, 999.9, 1000.0, 1003.0, 1020.0] {
                let back = t.density(t.pressure(r)).unwrap();
                assert!((back - r).abs() < 1e-12 * r, "round trip {r} -> {back}");
                // c² = dp/dρ against a central difference.
                let d = 1e-4;
                let fd = (t.pressure(r + d) - t.pressure(r - d)) / (2.0 * d);
                assert!((fd - t.sound_speed_sq(r)).abs() < 1e-6 * fd);
            }
            assert!(t.density(-t.b - 1.0).is_none());
        }
    }
}
