//! Light tracing (issue #17, a step toward `bdpt`; not yet a scene-format integrator): paths
//! start at the lights and every non-delta vertex connects to the camera — the t = 1 strategy
//! of bidirectional path tracing (Veach 1997 §10.2; PBR book 3rd ed. §16.3), which finds the
//! light that `path` cannot: lamps seen in mirrors (L S+ D E).
//!
//! Each camera sample traces one light path and splats its camera connections where they land
//! on the film (`Splats`, scaled by 1/spp: PBR book §16.1.1 for the importance W_e); the camera
//! ray itself contributes only what it sees directly (emitters, the sky), which a light path
//! cannot reach through a pinhole. The light is chosen in proportion to power as `path` does
//! (the sky included: its rays enter through a disc bounding the scene). At a vertex with
//! incident direction ω_l and the camera in direction ω_c, the splat is
//! β · f(ω_c, ω_l) · |cos θ_c| · W_e / p(ω_c), with p the lens point's pdf per solid angle.
//! A point light's attenuation and range window apply to the first segment. `max_depth` counts
//! scattering events as `path` does.
//!
//! Not yet: the adjoint of refraction (light crossing a dielectric carries importance, which
//! is not scaled by 1/η² as radiance is: PBR book §16.1.3); paths through refracting surfaces
//! are stopped until that lands with `bdpt`. An orthographic camera has no importance: light
//! paths cannot reach it.

use super::direct::{shadow_ray, ShadingPoint, ShadowTarget};
use super::{Integrator, RadianceSample, Splats};
use crate::light::{range_window, sky_ray_origin, Light};
use crate::math::{offset_ray_origin, Frame, Ray, PI};
use crate::sampler::Sampler;
use crate::sampling::square_to_uniform_sphere;
use crate::scene::Scene;
use crate::spectrum::{Sampled, Wavelengths};

/// Bounces after which Russian roulette starts.
const ROULETTE_DEPTH: u32 = 3;

/// The light tracer.
#[derive(Clone, Copy, Debug)]
pub struct LightTracer {
    /// Maximum number of scattering events (`None`: unbounded, ended by Russian roulette).
    pub max_depth: Option<u32>,
}

impl Integrator for LightTracer {
    fn li(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample) -> Sampled {
        let mut list = Vec::new();
        let mut none = Splats::new(0, 0, false, false, &mut list);
        self.li_splat(ray, scene, sampler, wl, sample, &mut none)
    }

    fn splats(&self) -> bool {
        true
    }

    fn li_splat(&self, camera_ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample, splats: &mut Splats) -> Sampled {
        // What the camera sees directly.
        sample.rays += 1;
        let seen = match scene.intersect(camera_ray) {
            Some(hit) => {
                let g = &hit.geometry;
                scene.material(&hit).emitted(g.uv, wl, g.ng, -camera_ray.d.normalize())
            }
            None => scene.escaped(camera_ray.d, wl),
        };
        sample.terms[0] += seen;
        self.trace_light(scene, sampler, wl, sample, splats);
        seen
    }
}

impl LightTracer {
    /// One light path, its camera connections splatted.
    fn trace_light(&self, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample, splats: &mut Splats) {
        let Some(selection) = &scene.light_selection else { return };
        let (u_light, u_select, u_pos, u_dir) = (sampler.next_1d(), sampler.next_1d(), sampler.next_2d(), sampler.next_2d());
        let (index, p_select) = selection.sample_discrete(u_light);
        let (centre, radius) = scene.bounding_sphere();
        // The emitted ray, its throughput, and the point light it left (for its distance terms).
        let (mut ray, mut beta, point) = if index == scene.lights.len() {
            // The sky: a direction it arrives from, entering through the disc facing it.
            let (d, value, pdf_dir) = match &scene.environment {
                Some(env) => match env.sample(u_dir, wl) {
                    Some(e) => (e.direction, e.radiance, e.pdf),
                    None => return,
                },
                None => (square_to_uniform_sphere(u_dir), scene.background.emission(wl), 1.0 / (4.0 * PI)),
            };
            let (origin, pdf_pos) = sky_ray_origin(centre, radius, d, u_pos);
            (Ray::new(origin, -d), value / (pdf_pos * pdf_dir * p_select), None)
        } else {
            let light = &scene.lights[index];
            let Some(e) = light.sample_emission(centre, radius, u_select, u_pos, u_dir, &scene.meshes, wl) else { return };
            let origin = match e.normal {
                // Off the emitting surface, on the side the ray leaves.
                Some(n) => e.origin + n * (1e-4 * radius.max(1.0)),
                None => e.origin,
            };
            let point = if let Light::Point(p) = light { Some(p) } else { None };
            (Ray::new(origin, e.direction), e.throughput() / p_select, point)
        };
        let mut depth = 0u32;
        loop {
            sample.rays += 1;
            let Some(hit) = scene.intersect(&ray) else { break };
            let g = &hit.geometry;
            if depth == 0 {
                if let Some(p) = point {
                    // A point light's attenuation and range at the first hit, relative to 1/d².
                    let d = (g.p - p.position).length();
                    let [kc, kl, kq] = p.attenuation;
                    let window = p.range.map_or(1.0, |r| range_window(d, r));
                    beta = beta * (window * d * d / (kc + kl * d + kq * d * d));
                }
            }
            depth += 1;
            if self.max_depth.is_some_and(|m| depth > m) {
                break;
            }
            let material = scene.material(&hit);
            let sp = ShadingPoint::new(&ray, g, material, wl);
            let (u_lens, u_lobe, u_bsdf) = (sampler.next_2d(), sampler.next_1d(), sampler.next_2d());
            if !material.is_delta() {
                if let Some(c) = scene.camera.sample_importance(g.p, u_lens) {
                    let to_camera = c.wi;
                    // The BSDF with the camera as the viewer and the light path's direction as the light.
                    let frame = Frame::from_normal(material.shading_normal(g).face_forward(to_camera));
                    let (wo, wi) = (frame.to_local(to_camera), frame.to_local(sp.wo_world));
                    let f_cos_light = material.eval(g.uv, wl, wo, wi, to_camera.dot(g.ng) > 0.0);
                    if !f_cos_light.is_black() && wi.z.abs() > 0.0 {
                        sample.rays += 1;
                        if !scene.occluded(&shadow_ray(g, to_camera, ShadowTarget::Point(c.lens_point))) {
                            let value = beta * f_cos_light * (wo.z.abs() / wi.z.abs() * c.importance / c.pdf);
                            splats.add_film(c.film, wl, value, 4);
                        }
                    }
                }
            }
            let Some(s) = material.sample(g.uv, wl, sp.wo, sp.entering, u_lobe, u_bsdf) else { break };
            let wi = sp.frame.to_world(s.wi);
            // Refraction's adjoint is not there yet (module documentation): stop at a crossing.
            if wi.dot(g.ng) * sp.wo_world.dot(g.ng) < 0.0 {
                break;
            }
            beta *= s.weight;
            if beta.is_black() || !beta.is_finite() || !wi.is_finite() {
                break;
            }
            ray = Ray::new(offset_ray_origin(g.p, g.p_error, g.ng, wi), wi);
            if depth >= ROULETTE_DEPTH {
                let q = (1.0 - beta.max_lane()).clamp(0.0, 0.95);
                if sampler.next_1d() < q {
                    break;
                }
                beta = beta / (1.0 - q);
            }
        }
    }
}
