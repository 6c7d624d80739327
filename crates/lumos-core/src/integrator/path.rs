//! `path`: an unbiased Monte Carlo solution of the rendering equation (Kajiya 1986) by path
//! tracing with next-event estimation and multiple importance sampling (Veach 1997; PBR book
//! 3rd ed. §14.5). `"render": {"integrator": "path", "max_depth": 8}`.
//!
//! At every non-delta hit one light is chosen in proportion to power (the background counts as a
//! light) and sampled with a shadow ray; the BSDF is sampled to continue the path. Light found
//! by BSDF sampling (emitters, background) and light sampled directly are combined with the
//! power heuristic; delta lights (point, spot, directional) and delta BSDF lobes take all of their
//! own strategy. Punctual lights deliver irradiance π·I (docs/scene-format.md "Units"). `max_depth` counts
//! scattering events: 0 shows emitters only, 1 direct lighting; Mitsuba's `max_depth` counts path
//! segments, one more. After three bounces Russian roulette ends paths whose throughput β has
//! fallen below 1/3 with probability 1 − 3·max(β), at most 0.95, unbiasedly. Ambient lights are ignored.

use super::direct::{shadow_ray, ShadingPoint, ShadowTarget};
use super::{Integrator, RadianceSample, HERO};
use crate::light::Light;
use crate::math::{offset_ray_origin, Ray, Vec3, PI};
use crate::sampler::Sampler;
use crate::sampling::square_to_uniform_sphere;
use crate::scene::{Scene, NO_LIGHT};
use crate::shape::SurfaceGeometry;
use crate::spectrum::{Sampled, Wavelengths};

/// Bounces after which Russian roulette starts.
pub(crate) const ROULETTE_DEPTH: u32 = 3;

/// Russian roulette spares a path whose throughput's largest channel is at least this, and
/// ends one below it with probability 1 − max(β)/this (at most 0.95). With 1 (pbrt's and
/// Mitsuba's rule) the Cornell box's white walls (ρ ≈ 0.89) lose a third of their paths by the
/// fourth bounce, and the noise of the deep bounces dominated the image: 1/3 costs 19 % more
/// rays there and takes a third off the MSE, +29 % in efficiency (docs/benchmarks.md, issue #20).
pub(crate) const ROULETTE_THROUGHPUT: f32 = 1.0 / 3.0;

/// The path tracer.
#[derive(Clone, Copy, Debug)]
pub struct Path {
    /// Maximum number of scattering events (`None`: unbounded, ended by Russian roulette).
    pub max_depth: Option<u32>,
}

impl Default for Path {
    fn default() -> Self {
        Path { max_depth: Some(8) }
    }
}

/// Power heuristic with β = 2 for a sample of pdf `a` against a competing strategy of pdf `b`.
#[inline]
pub(super) fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 { a2 / (a2 + b2) } else { 0.0 }
}

/// Where the previous bounce left from, for MIS when the path meets light.
struct Previous {
    p: Vec3,
    pdf: f32,
    delta: bool,
}

impl Integrator for Path {
    fn packet<'a>(&self, scene: &'a Scene) -> Option<super::PathPacket<'a>> {
        super::PathPacket::new(self, scene)
    }

    fn li(&self, camera_ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample) -> Sampled {
        let mut radiance = Sampled::BLACK;
        let mut beta = wl.one();
        let mut hero_only = false;
        let mut ray = *camera_ray;
        let mut previous: Option<Previous> = None;
        let mut depth = 0u32;
        loop {
            sample.rays += 1;
            let Some(hit) = scene.intersect(&ray) else {
                sample.features.escape(scene, ray.d);
                // The sky, weighted against its sampling by next-event estimation.
                if scene.has_sky() {
                    let w = match &previous {
                        Some(pr) if !pr.delta => power_heuristic(pr.pdf, environment_pdf(scene, ray.d)),
                        _ => 1.0,
                    };
                    add(&mut radiance, sample, depth, beta * scene.escaped(ray.d, wl) * w);
                }
                break;
            };
            let g = &hit.geometry;
            let material = scene.material(&hit);
            let sp = ShadingPoint::new(&ray, g, material, wl);
            sample.features.hit(material, g.uv, sp.frame.n);
            let emitted = material.emitted(g.uv, wl, g.ng, sp.wo_world);
            if !emitted.is_black() {
                let w = match &previous {
                    Some(pr) if !pr.delta => power_heuristic(pr.pdf, emitter_pdf(scene, hit.primitive, pr.p, g)),
                    _ => 1.0,
                };
                add(&mut radiance, sample, depth, beta * emitted * w);
            }
            if self.max_depth.is_some_and(|d| depth >= d) {
                break;
            }
            // The hero rule (docs/spectral.md): past a dispersive interface only λ₀ goes on.
            if wl.spectral && !hero_only && material.is_dispersive() {
                beta *= HERO;
                hero_only = true;
            }
            // Next-event estimation (the dimensions are drawn whether used or not).
            let (u_light, u_select, u_point) = (sampler.next_1d(), sampler.next_1d(), sampler.next_2d());
            if !material.is_delta() {
                let direct = sample_light(scene, &sp, u_light, u_select, u_point, &mut sample.rays);
                add(&mut radiance, sample, depth + 1, beta * direct);
            }
            // Continue the path by sampling the BSDF.
            let (u_lobe, u_dir) = (sampler.next_1d(), sampler.next_2d());
            let Some(s) = material.sample(g.uv, wl, sp.wo, sp.entering, u_lobe, u_dir) else { break };
            beta *= s.weight;
            let wi = sp.frame.to_world(s.wi);
            if beta.is_black() || !beta.is_finite() || !wi.is_finite() {
                break;
            }
            previous = Some(Previous { p: g.p, pdf: s.pdf, delta: s.delta });
            ray = Ray::new(offset_ray_origin(g.p, g.p_error, g.ng, wi), wi);
            depth += 1;
            if depth >= ROULETTE_DEPTH {
                let q = (1.0 - beta.max_lane() / ROULETTE_THROUGHPUT).clamp(0.0, 0.95);
                if sampler.next_1d() < q {
                    break;
                }
                beta = beta / (1.0 - q);
            }
        }
        radiance
    }
}

/// Pdf per solid angle with which next-event estimation from `reference` picks the point `g`
/// of emitting primitive `primitive` (its light's selection probability times the light's pdf).
#[inline]
pub(super) fn emitter_pdf(scene: &Scene, primitive: u32, reference: Vec3, g: &SurfaceGeometry) -> f32 {
    let light = scene.object(primitive).light;
    match (light, &scene.light_selection) {
        (NO_LIGHT, _) | (_, None) => 0.0,
        (l, Some(sel)) => match &scene.lights[l as usize] {
            Light::Area(a) => sel.probability(l as usize) * a.pdf(reference, &scene.shape(primitive), g),
            _ => 0.0,
        },
    }
}

/// Adds a contribution: at depth 0 (seen directly) to the emission term, else to `indirect`.
#[inline]
fn add(radiance: &mut Sampled, sample: &mut RadianceSample, depth: u32, c: Sampled) {
    *radiance += c;
    sample.terms[if depth == 0 { 0 } else { 4 }] += c;
}

/// Pdf per solid angle of next-event estimation choosing the sky and sampling direction `d`:
/// an environment map by its importance, a uniform background uniformly over the sphere.
fn environment_pdf(scene: &Scene, d: Vec3) -> f32 {
    let Some(sel) = &scene.light_selection else { return 0.0 };
    let p = sel.probability(scene.lights.len());
    match &scene.environment {
        Some(env) => p * env.pdf(d),
        None => p / (4.0 * PI),
    }
}

/// One light sample, MIS-weighted against BSDF sampling where both can find the light:
/// f·cos θ·L / pdf, or 0 when the light is hidden.
fn sample_light(scene: &Scene, sp: &ShadingPoint, u_light: f32, u_select: f32, u_point: [f32; 2], rays: &mut u64) -> Sampled {
    let Some(selection) = &scene.light_selection else { return Sampled::BLACK };
    let wl = sp.wl;
    let (index, p_select) = selection.sample_discrete(u_light);
    let g = sp.geometry;
    // (direction, radiance × π-or-1 / pdf, pdf for MIS or None for a delta light, shadow ray end)
    let light_point;
    let (wi, li, pdf, target): (Vec3, Sampled, Option<f32>, ShadowTarget) = if index == scene.lights.len() {
        match &scene.environment {
            Some(env) => {
                let Some(e) = env.sample(u_point, wl) else { return Sampled::BLACK };
                let pdf = p_select * e.pdf;
                (e.direction, e.radiance / pdf, Some(pdf), ShadowTarget::Infinity)
            }
            None => {
                let wi = square_to_uniform_sphere(u_point);
                let pdf = p_select / (4.0 * PI);
                (wi, scene.background.emission(wl) / pdf, Some(pdf), ShadowTarget::Infinity)
            }
        }
    } else {
        match &scene.lights[index] {
            Light::Ambient(_) => return Sampled::BLACK,
            Light::Directional(d) => (d.to_light, d.intensity.emission(wl) * (PI / p_select), None, ShadowTarget::Infinity),
            Light::Point(p) => {
                let Some((wi, intensity)) = p.arriving(g.p, wl) else { return Sampled::BLACK };
                (wi, intensity * (PI / p_select), None, ShadowTarget::Point(p.position))
            }
            Light::Area(a) => {
                let Some(s) = a.sample(g.p, u_select, u_point, &scene.meshes, wl) else { return Sampled::BLACK };
                let pdf = s.pdf * p_select;
                light_point = s.geometry;
                ((s.geometry.p - g.p).normalize(), s.radiance / pdf, Some(pdf), ShadowTarget::Surface(&light_point))
            }
        }
    };
    let wi_local = sp.frame.to_local(wi);
    let (f, bsdf_pdf) = sp.material.eval_pdf(g.uv, wl, sp.wo, wi_local, sp.entering);
    if f.is_black() || !wi.is_finite() {
        return Sampled::BLACK;
    }
    *rays += 1;
    if scene.occluded(&shadow_ray(g, wi, target)) {
        return Sampled::BLACK;
    }
    let w = pdf.map_or(1.0, |p| power_heuristic(p, bsdf_pdf));
    f * li * w
}

