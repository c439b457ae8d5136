//! Materials and the table of material-pair contact coefficients.
//!
//! Owns: per-material bulk properties and the dense pair table the contact
//! pass reads (Hertz-Mindlin coefficients and rolling friction of every pair,
//! walls included: a wall's material is an ordinary row of the table).
//! Must not: read scene files (the scene builder fills it) or change during a
//! run.

use crate::particles::MaterialId;
use hoogoven_core::contact::{
    HertzMindlinParams, NormalForceLimit, PairConstants, damping_ratio_from_restitution,
    effective_shear_modulus, effective_youngs_modulus, youngs_modulus,
};

/// Bulk properties of one material.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    pub name: String,
    /// [kg/m^3]
    pub density: f64,
    /// [Pa]
    pub shear_modulus: f64,
    /// [-]
    pub poisson: f64,
}

impl Material {
    /// Young's modulus [Pa].
    pub fn youngs_modulus(&self) -> f64 {
        youngs_modulus(self.shear_modulus, self.poisson)
    }
}

/// Interaction coefficients of one pair of materials.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Interaction {
    /// Coefficient of restitution [-].
    pub restitution: f64,
    /// Static (sliding) friction [-].
    pub static_friction: f64,
    /// Rolling friction [-].
    pub rolling_friction: f64,
}

/// What the contact pass needs of one material pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairParams {
    pub hm: HertzMindlinParams,
    /// Rolling friction coefficient mu_r [-].
    pub mu_r: f64,
}

/// Dense `n x n` table of pair coefficients.
#[derive(Clone, Debug)]
pub struct MaterialTable {
    pub materials: Vec<Material>,
    pairs: Vec<PairParams>,
    /// The contact kernel's constants of every pair, same layout as `pairs`.
    constants: Vec<PairConstants>,
    interactions: Vec<Interaction>,
}

impl MaterialTable {
    /// Builds the table; `interaction(a, b)` gives the coefficients of each
    /// unordered pair (called for a <= b).
    pub fn new(
        materials: Vec<Material>,
        limit: NormalForceLimit,
        mut interaction: impl FnMut(usize, usize) -> Interaction,
    ) -> Self {
        let n = materials.len();
        let mut pairs = Vec::with_capacity(n * n);
        let mut interactions = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
                let it = interaction(lo, hi);
                let (ma, mb) = (&materials[a], &materials[b]);
                let (ea, eb) = (ma.youngs_modulus(), mb.youngs_modulus());
                pairs.push(PairParams {
                    hm: HertzMindlinParams {
                        e_star: effective_youngs_modulus(ea, ma.poisson, eb, mb.poisson),
                        g_star: effective_shear_modulus(ea, ma.poisson, eb, mb.poisson),
                        beta: damping_ratio_from_restitution(it.restitution),
                        mu_s: it.static_friction,
                        limit,
                    },
                    mu_r: it.rolling_friction,
                });
                interactions.push(it);
            }
        }
        let constants = pairs
            .iter()
            .map(|p| PairConstants::new(&p.hm, p.mu_r))
            .collect();
        MaterialTable {
            materials,
            pairs,
            constants,
            interactions,
        }
    }

    pub fn len(&self) -> usize {
        self.materials.len()
    }

    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// Coefficients of the pair (a, b) [symmetric].
    #[inline]
    pub fn pair(&self, a: MaterialId, b: MaterialId) -> &PairParams {
        &self.pairs[a.0 as usize * self.materials.len() + b.0 as usize]
    }

    /// The contact kernel's constants of the pair (a, b) [symmetric].
    #[inline]
    pub fn constants(&self, a: MaterialId, b: MaterialId) -> &PairConstants {
        &self.constants[a.0 as usize * self.materials.len() + b.0 as usize]
    }

    /// Scene-level coefficients of the pair (a, b).
    pub fn interaction(&self, a: MaterialId, b: MaterialId) -> &Interaction {
        &self.interactions[a.0 as usize * self.materials.len() + b.0 as usize]
    }

    pub fn material(&self, m: MaterialId) -> &Material {
        &self.materials[m.0 as usize]
    }

    /// Largest rolling friction coefficient of any pair (zero: rolling off).
    pub fn max_rolling_friction(&self) -> f64 {
        self.pairs.iter().map(|p| p.mu_r).fold(0.0, f64::max)
    }
}
