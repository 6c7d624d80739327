//! Integrators: estimators of the radiance arriving along a camera ray.
//!
//! Contract: `li` returns the radiance along `ray` and, for the terms of the local equation,
//! adds each term to `sample.terms` so that the terms sum to the returned radiance.

mod bdpt;
pub mod direct;
mod local;
mod path;
mod whitted;

pub use bdpt::{Bdpt, UNBOUNDED_VERTICES};
pub use local::Local;
pub use path::Path;
pub use whitted::{Whitted, UNBOUNDED_DEPTH};

use crate::film::Splat;
use crate::math::Ray;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::spectrum::{Sampled, Wavelengths};

/// Names of the per-term images (AOVs), in the order of [`RadianceSample::terms`]: the terms of
/// the local equation at the first hit (emission includes the background), and `indirect`, the
/// light reaching the first hit by reflection and refraction (zero for `local`).
pub const TERM_NAMES: [&str; 5] = ["emission", "ambient", "diffuse", "specular", "indirect"];

/// Default number of samples per area light per shading point (`render.light_samples`): enough
/// for a smooth penumbra at 16 spp.
pub const DEFAULT_LIGHT_SAMPLES: u32 = 16;

/// The throughput factor of the hero rule (docs/spectral.md): past a dispersive interface only
/// λ₀ goes on, weighted by the number of wavelengths so that the estimate stays unbiased.
pub(crate) const HERO: Sampled = Sampled([crate::spectrum::N as f32, 0.0, 0.0, 0.0]);

/// What one camera sample produced besides its radiance.
#[derive(Clone, Copy, Debug, Default)]
pub struct RadianceSample {
    /// The terms of [`TERM_NAMES`], summing to the radiance.
    pub terms: [Sampled; 5],
    /// Rays traced for this sample.
    pub rays: u64,
}

/// Where a camera sample's contributions from the light side go (light tracing: they land in
/// the pixel their path projects to, not in the sample's own): film colour per pixel, and per
/// term when the terms are kept. The render applies them in a fixed order ([`crate::render`]).
pub struct Splats<'a> {
    width: usize,
    height: usize,
    xyz: bool,
    terms: bool,
    clamp: Option<f32>,
    list: &'a mut Vec<Splat>,
}

impl<'a> Splats<'a> {
    /// A sink for a `width` × `height` film; `xyz`: the film is CIE XYZ; `terms`: keep terms.
    pub fn new(width: usize, height: usize, xyz: bool, terms: bool, list: &'a mut Vec<Splat>) -> Splats<'a> {
        Splats { width, height, xyz, terms, clamp: None, list }
    }

    /// Scales down every splat whose largest channel exceeds `clamp` to it, as the render does
    /// camera samples (`--clamp`).
    pub fn with_clamp(self, clamp: Option<f32>) -> Splats<'a> {
        Splats { clamp, ..self }
    }

    /// [`Splats::add`] at film point `film` (in [0,1]², y down).
    pub fn add_film(&mut self, film: [f32; 2], wl: &Wavelengths, value: Sampled, term: usize) {
        self.add([film[0] * self.width as f32, film[1] * self.height as f32], wl, value, term);
    }

    /// Adds `value` (at wavelengths `wl`) at raster position `raster` (pixels, y down), to the
    /// image and, when terms are kept, to term `term` ([`TERM_NAMES`] index). Positions outside
    /// the film and non-finite values are dropped.
    pub fn add(&mut self, raster: [f32; 2], wl: &Wavelengths, value: Sampled, term: usize) {
        let [x, y] = raster;
        if !(x >= 0.0 && y >= 0.0 && (x as usize) < self.width && (y as usize) < self.height && value.is_finite()) {
            return;
        }
        let pixel = (y as usize * self.width + x as usize) as u32;
        let mut value = wl.to_film(value, self.xyz);
        if let Some(limit) = self.clamp {
            let m = value.max_channel();
            if m > limit {
                value = value * (limit / m);
            }
        }
        self.list.push(Splat { pixel, layer: 0, value });
        if self.terms {
            self.list.push(Splat { pixel, layer: 1 + term as u8, value });
        }
    }
}

/// A radiance estimator.
pub trait Integrator: Send + Sync {
    /// The radiance arriving at the camera along `ray`, at the camera sample's wavelengths `wl`
    /// (r, g, b in RGB mode).
    fn li(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample) -> Sampled;

    /// True when the integrator also contributes from the light side ([`Integrator::li_splat`]):
    /// the render then keeps a splat buffer.
    fn splats(&self) -> bool {
        false
    }

    /// [`Integrator::li`], with light-side contributions added to `splats`. The default has none.
    fn li_splat(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample, _splats: &mut Splats) -> Sampled {
        self.li(ray, scene, sampler, wl, sample)
    }
}
