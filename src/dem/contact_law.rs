//! Per material pair constants of the Hertz-Mindlin law, computed once per run.

use super::effective::{effective_modulus, effective_shear_modulus};
use super::material::{DampingModel, Material, PairProps};
use super::restitution;
use serde::{Deserialize, Serialize};

/// Everything the contact kernel needs that does not depend on the two spheres' sizes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactLaw {
    /// E*, Pa: 1/E* = (1−ν1²)/E1 + (1−ν2²)/E2.
    pub e_star: f64,
    /// G*, Pa: 1/G* = 2(2−ν1)(1+ν1)/E1 + 2(2−ν2)(1+ν2)/E2.
    pub g_star: f64,
    /// −2√(5/6) β: damping force = damping · √(S m*) · v.
    pub damping: f64,
    /// √(S_t/S_n) = √(4G*/E*): the tangential damping is this times the normal one.
    pub tangential_damping_ratio: f64,
    pub friction: f64,
    pub rolling_friction: f64,
    /// Whether the normal force may pull (LIGGGHTS) or is clamped at zero (exact model).
    pub allow_tension: bool,
}

impl ContactLaw {
    pub fn new(a: &Material, b: &Material, props: PairProps, model: DampingModel) -> Self {
        Self::with_beta(a, b, props, model, damping_beta(model, props.restitution))
    }

    fn with_beta(a: &Material, b: &Material, props: PairProps, model: DampingModel, beta: f64) -> Self {
        let (ea, na, eb, nb) = (a.youngs_modulus, a.poisson_ratio, b.youngs_modulus, b.poisson_ratio);
        let e_star = effective_modulus(ea, na, eb, nb);
        let g_star = effective_shear_modulus(ea, na, eb, nb);
        Self::from_moduli_beta(e_star, g_star, props, model, beta)
    }

    pub fn from_moduli(e_star: f64, g_star: f64, props: PairProps, model: DampingModel) -> Self {
        Self::from_moduli_beta(e_star, g_star, props, model, damping_beta(model, props.restitution))
    }

    fn from_moduli_beta(e_star: f64, g_star: f64, props: PairProps, model: DampingModel, beta: f64) -> Self {
        ContactLaw {
            e_star,
            g_star,
            damping: -2.0 * (5.0f64 / 6.0).sqrt() * beta,
            tangential_damping_ratio: (4.0 * g_star / e_star).sqrt(),
            friction: props.friction,
            rolling_friction: props.rolling_friction,
            allow_tension: model == DampingModel::Liggghts,
        }
    }
}

/// β of the chosen damping model for restitution e.
pub fn damping_beta(model: DampingModel, e: f64) -> f64 {
    match model {
        DampingModel::Exact => restitution::exact_beta(e),
        DampingModel::Liggghts => restitution::liggghts_beta(e),
    }
}

/// The laws for every pair of materials (particles and walls share the material indices).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ContactTable {
    n: usize,
    laws: Vec<ContactLaw>,
}

impl ContactTable {
    pub fn new(materials: &[Material], pairs: &[PairProps], model: DampingModel) -> Self {
        let n = materials.len();
        // The bisection for β costs tens of ms: do it once per distinct restitution.
        let mut betas: Vec<(f64, f64)> = Vec::new();
        let mut laws = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                let props = pairs[a * n + b];
                let e = props.restitution;
                let beta = match betas.iter().find(|(ek, _)| *ek == e) {
                    Some(&(_, beta)) => beta,
                    None => {
                        let beta = damping_beta(model, e);
                        betas.push((e, beta));
                        beta
                    }
                };
                laws.push(ContactLaw::with_beta(&materials[a], &materials[b], props, model, beta));
            }
        }
        ContactTable { n, laws }
    }

    pub fn uniform(law: ContactLaw) -> Self {
        ContactTable { n: 1, laws: vec![law] }
    }

    /// The law when there is a single material (every pair uses it).
    #[inline(always)]
    pub fn single(&self) -> Option<&ContactLaw> {
        if self.n == 1 {
            self.laws.first()
        } else {
            None
        }
    }

    /// The number of materials (particles' and walls').
    pub fn materials(&self) -> usize {
        self.n
    }

    /// Whether some pair of materials has rolling resistance.
    pub fn any_rolling_friction(&self) -> bool {
        self.laws.iter().any(|l| l.rolling_friction > 0.0)
    }

    #[inline(always)]
    pub fn get(&self, a: u16, b: u16) -> &ContactLaw {
        &self.laws[a as usize * self.n + b as usize]
    }
}
