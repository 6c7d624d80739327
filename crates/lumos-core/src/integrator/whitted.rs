//! `whitted`: Whitted ray tracing (Whitted 1980) — `local` plus shadows and recursive perfect
//! reflection and refraction (docs/scene-format.md, "Integrators"). `"render": {"integrator": "whitted", "max_depth": 5}`.
//!
//! At each hit: I_E + K_A·I_A (never shadowed) + the lights' diffuse and specular terms, each
//! light sample counted only if its shadow ray is unoccluded (area lights: `light_samples`
//! stratified points, hence soft shadows), plus
//!   - `phong`: kr·L(reflected) + kt·L(refracted with `ior`, no Fresnel — the classic model;
//!     under total internal reflection the kt share is reflected instead),
//!   - `mirror`: reflectance·L(reflected),
//!   - `dielectric`: F·L(reflected) + (1 − F)·tint·L(refracted)·(η_wo/η_refracted)², F the exact
//!     unpolarized Fresnel reflectance, TIR reflecting everything; the (η_wo/η_refracted)² factor
//!     is the change of radiance across the boundary (PBR book 3rd ed. §8.2.3), so a ray that
//!     enters and leaves glass gets back exactly its factor.
//!
//! Inside and outside come from the true orientation of the surface (normals point out).
//! Both branches are always traced; recursion stops at `max_depth` bounces or when a branch's
//! weight drops below 10⁻⁴.

use super::direct::{direct_lighting, ShadingPoint};
use super::{Integrator, RadianceSample, HERO};
use crate::bsdf::{fresnel_dielectric, refract, Bsdf};
use crate::math::{offset_ray_origin, Ray, Vec3};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::spectrum::{Sampled, Wavelengths};

/// Branches whose weight on the pixel falls below this are not traced.
const MIN_WEIGHT: f32 = 1e-4;
/// Bounce limit for `max_depth = -1` (unbounded), where perfect mirrors could recurse forever.
pub const UNBOUNDED_DEPTH: u32 = 256;

/// The Whitted integrator.
#[derive(Clone, Copy, Debug)]
pub struct Whitted {
    /// Maximum number of reflection/refraction bounces.
    pub max_depth: u32,
    /// Samples per area light per shading point.
    pub light_samples: u32,
}

impl Default for Whitted {
    fn default() -> Self {
        Whitted { max_depth: 5, light_samples: super::DEFAULT_LIGHT_SAMPLES }
    }
}

impl Integrator for Whitted {
    fn li(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample) -> Sampled {
        let mut own = RadianceSample { features: sample.features, ..RadianceSample::default() };
        self.trace(ray, scene, sampler, wl, 0, wl.one(), false, &mut own);
        sample.rays += own.rays;
        sample.features = own.features;
        let mut total = Sampled::BLACK;
        for (acc, t) in sample.terms.iter_mut().zip(own.terms) {
            *acc += t;
            total += t;
        }
        total
    }
}

impl Whitted {
    /// Adds `weight` × the radiance along `ray` to the terms of `out` (which also counts the
    /// rays): what the camera ray's own hit gives to the first four terms, everything found by
    /// secondary rays (depth > 0) to `indirect`. `hero_only`: a dispersive interface has already
    /// let only the hero wavelength go on.
    #[allow(clippy::too_many_arguments)]
    fn trace(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, depth: u32, weight: Sampled, hero_only: bool, out: &mut RadianceSample) {
        out.rays += 1;
        let Some(hit) = scene.intersect(ray) else {
            out.features.escape(scene, ray.d);
            out.terms[if depth == 0 { 0 } else { 4 }] += weight * scene.escaped(ray.d, wl);
            return;
        };
        let material = scene.material(&hit);
        let g = &hit.geometry;
        let sp = ShadingPoint::new(ray, g, material, wl);
        // Depth first: past a mirror or glass, the first branch traced (reflection) gives them.
        out.features.hit(material, g.uv, sp.frame.n);
        let emission = material.emitted(g.uv, wl, g.ng, sp.wo_world);
        let ambient = material.ambient(g.uv, wl) * scene.ambient.emission(wl);
        let direct = direct_lighting(scene, &sp, sampler, self.light_samples, true, &mut out.rays);
        if depth == 0 {
            out.terms[0] += emission;
            out.terms[1] += ambient;
            out.terms[2] += direct.diffuse;
            out.terms[3] += direct.specular;
        } else {
            out.terms[4] += weight * (emission + ambient + direct.diffuse + direct.specular);
        }
        if depth >= self.max_depth {
            return;
        }
        // The hero rule (docs/spectral.md): past a dispersive interface only λ₀ goes on, with
        // N times its weight.
        let (weight, hero_only) = if wl.spectral && !hero_only && material.is_dispersive() { (weight * HERO, true) } else { (weight, hero_only) };
        let n = sp.frame.n;
        let reflected = sp.wo_world.reflect(n);
        let branch = |dir: Vec3, factor: Sampled, sampler: &mut Sampler, out: &mut RadianceSample| {
            let w = weight * factor;
            if w.max_lane() < MIN_WEIGHT || !dir.is_finite() {
                return;
            }
            let next = Ray::new(offset_ray_origin(g.p, g.p_error, g.ng, dir), dir);
            self.trace(&next, scene, sampler, wl, depth + 1, w, hero_only, out);
        };
        match &material.bsdf {
            Bsdf::Phong(p) => {
                let kr = p.kr.reflectance(g.uv, wl);
                let kt = p.kt.reflectance(g.uv, wl);
                if !kr.is_black() {
                    branch(reflected, kr, sampler, out);
                }
                if !kt.is_black() {
                    match refraction(&sp, p.ior.at(wl)) {
                        Some((dir, _)) => branch(dir, kt, sampler, out),
                        None => branch(reflected, kt, sampler, out),
                    }
                }
            }
            Bsdf::Mirror { reflectance } => branch(reflected, reflectance.reflectance(g.uv, wl), sampler, out),
            Bsdf::Dielectric { ior, tint } => {
                let cos_o = sp.wo_world.dot(n).max(0.0);
                let ior = ior.at(wl);
                let eta = if sp.entering { ior } else { 1.0 / ior };
                let f = fresnel_dielectric(cos_o, eta);
                branch(reflected, wl.grey(f), sampler, out);
                if f < 1.0 {
                    if let Some((dir, radiance_scale)) = refraction(&sp, ior) {
                        branch(dir, tint.reflectance(g.uv, wl) * ((1.0 - f) * radiance_scale), sampler, out);
                    }
                }
            }
            // A smooth conductor is a mirror with the conductor Fresnel reflectance.
            Bsdf::Conductor(c) if c.ggx.is_none() => {
                if let Some(s) = c.sample(wl, sp.wo, [0.5; 2]) {
                    branch(reflected, s.weight, sampler, out);
                }
            }
            // `pbr`, rough conductors and measured BRDFs are lit by the lights only, as
            // three.js's MeshStandardMaterial without an environment map: no recursive rays.
            Bsdf::Pbr(_) | Bsdf::Conductor(_) | Bsdf::Measured(_) | Bsdf::Black => {}
        }
    }
}

/// The refracted direction at a hit and the radiance factor (η_wo/η_t)² of crossing the
/// boundary; `None` under total internal reflection.
fn refraction(sp: &ShadingPoint, ior: f32) -> Option<(Vec3, f32)> {
    let eta = if sp.entering { ior } else { 1.0 / ior };
    let dir = refract(sp.wo_world, sp.frame.n, eta)?;
    Some((dir.normalize(), 1.0 / (eta * eta)))
}
