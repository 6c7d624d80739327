//! `local`: direct illumination by the combined equation of the lighting notes, per channel:
//!   I = I_E + K_A·I_A + Σ_i [ K_D·max(N·L_i, 0)·I_i + K_S·max(V·R_i, 0)^n·I_i ]
//! with no shadows and no reflection or refraction (SCENE.md, "Integrators").
//!
//! Punctual lights deliver irradiance π·I_i, so each adds π·I_i·f·cos θ_i with the Phong BRDF of
//! `bsdf::phong` — the equation above term for term. Area lights and emissive objects add
//! ∫ f·L_e·cos θ_i dω, estimated with `light_samples` samples per light (area sampling, solid
//! angle for spheres), without visibility. `"render": {"integrator": "local"}`.

use super::{Integrator, RadianceSample};
use crate::color::Color;
use crate::light::Light;
use crate::math::{Frame, Ray, Vec3, PI};
use crate::sampler::Sampler;
use crate::scene::Scene;

/// The local illumination integrator.
#[derive(Clone, Copy, Debug)]
pub struct Local {
    /// Samples per area light per shading point.
    pub light_samples: u32,
}

impl Default for Local {
    fn default() -> Self {
        Local { light_samples: 1 }
    }
}

impl Integrator for Local {
    fn li(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, sample: &mut RadianceSample) -> Color {
        sample.rays += 1;
        let Some(hit) = scene.intersect(ray) else {
            sample.terms[0] += scene.background;
            return scene.background;
        };
        let g = &hit.geometry;
        let material = scene.material(&hit);
        let wo_world = -ray.d.normalize();
        // Two-sided shading: the shading normal turned toward the viewer.
        let frame = Frame::from_normal(g.ns.face_forward(wo_world));
        let wo = frame.to_local(wo_world);
        let emission = material.emitted(g.uv, g.ng, wo_world);
        let ambient = material.ambient(g.uv) * scene.ambient;
        let (mut diffuse, mut specular) = (Color::BLACK, Color::BLACK);
        let mut add = |wi_world: Vec3, weight: Color| {
            let t = material.local_terms(g.uv, wo, frame.to_local(wi_world));
            diffuse += t.diffuse * weight;
            specular += t.specular * weight;
        };
        for light in &scene.lights {
            match light {
                Light::Ambient(_) => {}
                Light::Directional(d) => add(d.to_light, d.intensity * PI),
                Light::Point(p) => {
                    let to = p.position - g.p;
                    let dist = to.length();
                    if dist > 0.0 {
                        let wi = to / dist;
                        add(wi, p.intensity_at(dist, -wi) * PI);
                    }
                }
                Light::Area(a) => {
                    let n = self.light_samples.max(1);
                    for _ in 0..n {
                        let u_select = sampler.next_1d();
                        let u = sampler.next_2d();
                        if let Some(s) = a.sample(g.p, u_select, u, &scene.shapes, &scene.meshes) {
                            let wi = (s.geometry.p - g.p).normalize();
                            add(wi, s.radiance / (s.pdf * n as f32));
                        }
                    }
                }
            }
        }
        sample.terms[0] += emission;
        sample.terms[1] += ambient;
        sample.terms[2] += diffuse;
        sample.terms[3] += specular;
        emission + ambient + diffuse + specular
    }
}
