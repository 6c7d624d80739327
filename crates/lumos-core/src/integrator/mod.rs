//! Integrators: estimators of the radiance arriving along a camera ray.
//!
//! Contract: `li` returns the radiance along `ray` and, for the terms of the local equation,
//! adds each term to `sample.terms` so that the terms sum to the returned radiance.

mod bdpt;
pub mod direct;
mod local;
mod packet;
mod path;
mod whitted;

pub use bdpt::{Bdpt, UNBOUNDED_VERTICES};
pub use local::Local;
pub use packet::PathPacket;
pub use path::Path;
pub use whitted::{Whitted, UNBOUNDED_DEPTH};

use crate::response::Response;
use crate::film::Splat;
use crate::math::Ray;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::spectrum::{Sampled, Wavelengths};

/// Names of the per-term images (AOVs), in the order of [`RadianceSample::terms`]: the terms of
/// the local equation at the first hit (emission includes the background), and `indirect`, the
/// light reaching the first hit by reflection and refraction (zero for `local`).
pub const TERM_NAMES: [&str; 5] = ["emission", "ambient", "diffuse", "specular", "indirect"];

/// The denoiser's features ([`Features`]), kept beside the terms.
pub const FEATURE_NAMES: [&str; 2] = ["albedo", "normal"];

/// Every per-pixel layer a render can keep besides the image, in the order of
/// [`crate::render::RenderOutput::terms`]: the terms, then the features.
pub const AOV_NAMES: [&str; 7] = ["emission", "ambient", "diffuse", "specular", "indirect", "albedo", "normal"];
const _: () = assert!(AOV_NAMES.len() == TERM_NAMES.len() + FEATURE_NAMES.len());

/// What a denoiser (Intel Open Image Denoise) takes beside the noisy image, per camera sample:
/// the albedo and the shading normal (world space, facing the camera) of the first surface
/// whose material is not a delta (mirrors, smooth glass and metals are looked through, their
/// albedos multiplied in). A path that escapes before any such surface gives the sky's radiance
/// clamped to [0, 1] (times those albedos) and a zero normal; one that ends on a delta surface
/// gives zeros (`local`, which does not follow mirrors).
#[derive(Clone, Copy, Debug)]
pub struct Features {
    /// The albedo, linear RGB in [0, 1].
    pub albedo: crate::Color,
    /// The shading normal (unit, or zero).
    pub normal: crate::math::Vec3,
    /// The product of the delta surfaces' albedos met so far.
    tint: crate::Color,
    done: bool,
}

impl Default for Features {
    fn default() -> Self {
        Features { albedo: crate::Color::BLACK, normal: crate::math::Vec3::ZERO, tint: crate::Color::grey(1.0), done: false }
    }
}

impl Features {
    /// Features that are not wanted: nothing is recorded (no texture is looked up for them).
    pub fn skipped() -> Features {
        Features { done: true, ..Features::default() }
    }

    /// The camera path reached a surface of `material` at `uv` with shading normal `n` (facing
    /// the viewer): recorded unless a surface was already, or passed through if a delta.
    #[inline]
    pub fn hit(&mut self, material: &crate::bsdf::Material, uv: [f32; 2], n: crate::math::Vec3) {
        if self.done {
            return;
        }
        let albedo = material.albedo(uv);
        // A pure emitter (`Black`, a delta of no lobe) ends the path: it is recorded.
        if material.is_delta() && !matches!(material.bsdf, crate::bsdf::Bsdf::Black) {
            self.tint *= albedo;
        } else {
            self.albedo = self.tint * albedo;
            self.normal = n;
            self.done = true;
        }
    }

    /// The camera path escaped in direction `d`, toward `scene`'s sky.
    #[inline]
    pub fn escape(&mut self, scene: &crate::scene::Scene, d: crate::math::Vec3) {
        if !self.done {
            let rgb = &Wavelengths::RGB;
            self.albedo = self.tint * rgb.to_film(scene.escaped(d, rgb), false).saturate();
            self.done = true;
        }
    }
}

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
    /// The denoiser's features of its camera path.
    pub features: Features,
}

/// Where a camera sample's contributions from the light side go (light tracing: they land in
/// the pixel their path projects to, not in the sample's own): film colour per pixel, and per
/// term when the terms are kept. The render applies them in a fixed order ([`crate::render`]).
pub struct Splats<'a> {
    width: usize,
    height: usize,
    response: &'a Response,
    terms: bool,
    clamp: Option<f32>,
    list: &'a mut Vec<Splat>,
}

impl<'a> Splats<'a> {
    /// A sink for a `width` × `height` film whose values `response` makes; `terms`: keep terms.
    pub fn new(width: usize, height: usize, response: &'a Response, terms: bool, list: &'a mut Vec<Splat>) -> Splats<'a> {
        Splats { width, height, response, terms, clamp: None, list }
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
        let mut value = self.response.film(wl, value);
        if let Some(limit) = self.clamp {
            let m = value.max_channel();
            if m > limit {
                value *= limit / m;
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

    /// A kernel that renders eight samples at once (a tile's, pixel by pixel) with the same
    /// numbers as [`Integrator::li`], where the integrator has one for `scene` (`path` on the
    /// scenes [`PathPacket::new`] admits); used in RGB and spectral mode without terms. The
    /// default has none.
    fn packet<'a>(&self, _scene: &'a Scene) -> Option<PathPacket<'a>> {
        None
    }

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
