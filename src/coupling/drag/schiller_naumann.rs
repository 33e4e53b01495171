//! Schiller & Naumann (1933): the single-sphere law, C_D = 24/Re (1 + 0.15 Re^0.687) for
//! Re < 1000 and 0.44 above, Re = ρ d |slip| / μ. It has no voidage correction (ε is ignored):
//! it is meant for dilute suspensions and single spheres such as the Ten Cate case.

use super::{sanitise, DragInput, DragLaw, DragOutput};

#[derive(Clone, Copy, Debug, Default)]
pub struct SchillerNaumann;

/// C_D·Re of Schiller-Naumann, finite at Re = 0 (24), so callers can form β without dividing
/// by Re.
pub fn schiller_naumann_cd_re(re: f64) -> f64 {
    if re < 1000.0 {
        24.0 * (1.0 + 0.15 * re.max(0.0).powf(0.687))
    } else {
        0.44 * re
    }
}

/// C_D of Schiller-Naumann (infinite at Re = 0).
pub fn schiller_naumann_cd(re: f64) -> f64 {
    schiller_naumann_cd_re(re) / re
}

impl DragLaw for SchillerNaumann {
    fn name(&self) -> &'static str {
        "schiller_naumann"
    }

    fn drag(&self, q: &DragInput) -> DragOutput {
        let Some((d, rho, mu, _eps, speed)) = sanitise(q) else {
            return DragOutput::zero();
        };
        let re = rho * d * speed / mu;
        // ½ C_D ρ (π d²/4) |slip| = (π/8) μ d · C_D Re.
        let beta = std::f64::consts::PI / 8.0 * mu * d * schiller_naumann_cd_re(re);
        DragOutput::from_coefficient(beta, q.slip)
    }
}
