//! Deliberate errors, for testing the tests: `lumos validate`'s own tests set the environment
//! variable `LUMOS_PERTURB` to one of [`Perturbation::NAMES`] to make one model wrong and check
//! that the matching cases fail (docs/validation.md). It is read once, here and nowhere else;
//! unset (or any other value), every model is as documented.

use std::sync::OnceLock;

/// A model made wrong on purpose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Perturbation {
    /// Every model as documented.
    None,
    /// Phong's lobe uses (V·R)^(n + 1).
    PhongExponent,
    /// The Lambertian term forgets cos θ.
    LambertCosine,
    /// Point and spot lights fall off as 1/d, not 1/d².
    InverseDistance,
}

impl Perturbation {
    /// The values `LUMOS_PERTURB` takes, with their perturbations.
    pub const NAMES: [(&'static str, Perturbation); 3] = [("phong-exponent", Perturbation::PhongExponent), ("lambert-cosine", Perturbation::LambertCosine), ("inverse-distance", Perturbation::InverseDistance)];

    /// Its name (`"none"` for [`Perturbation::None`]).
    pub fn name(self) -> &'static str {
        Perturbation::NAMES.iter().find(|(_, p)| *p == self).map_or("none", |(n, _)| n)
    }
}

/// The perturbation `LUMOS_PERTURB` asks for.
pub fn perturbation() -> Perturbation {
    static P: OnceLock<Perturbation> = OnceLock::new();
    *P.get_or_init(|| {
        let v = std::env::var("LUMOS_PERTURB").unwrap_or_default();
        Perturbation::NAMES.iter().find(|(n, _)| *n == v).map_or(Perturbation::None, |(_, p)| *p)
    })
}

/// Whether `p` is the perturbation in force.
#[inline]
pub fn is(p: Perturbation) -> bool {
    perturbation() == p
}
