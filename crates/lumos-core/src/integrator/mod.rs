//! Integrators: estimators of the radiance arriving along a camera ray.
//!
//! Contract: `li` returns the radiance along `ray` and, for the terms of the local equation,
//! adds each term to `sample.terms` so that the terms sum to the returned radiance.

mod local;

pub use local::Local;

use crate::color::Color;
use crate::math::Ray;
use crate::sampler::Sampler;
use crate::scene::Scene;

/// Names of the per-term images (AOVs), in the order of [`RadianceSample::terms`].
pub const TERM_NAMES: [&str; 4] = ["emission", "ambient", "diffuse", "specular"];

/// What one camera sample produced besides its radiance.
#[derive(Clone, Copy, Debug, Default)]
pub struct RadianceSample {
    /// Emission (incl. background), ambient, diffuse and specular terms.
    pub terms: [Color; 4],
    /// Rays traced for this sample.
    pub rays: u64,
}

/// A radiance estimator.
pub trait Integrator: Send + Sync {
    /// The radiance arriving at the camera along `ray`.
    fn li(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, sample: &mut RadianceSample) -> Color;
}
