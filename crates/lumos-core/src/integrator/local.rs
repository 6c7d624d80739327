//! `local`: direct illumination by the combined equation of the lighting notes, per channel:
//!   I = I_E + K_A·I_A + Σ_i [ K_D·max(N·L_i, 0)·I_i + K_S·max(V·R_i, 0)^n·I_i ]
//! with no shadows and no reflection or refraction (docs/scene-format.md, "Integrators").
//!
//! Punctual lights deliver irradiance π·I_i, so each adds π·I_i·f·cos θ_i with the Phong BRDF of
//! `bsdf::phong` — the equation above term for term. Area lights and emissive objects add
//! ∫ f·L_e·cos θ_i dω, estimated with `light_samples` stratified samples per light (area
//! sampling, solid angle for spheres), without visibility. `"render": {"integrator": "local"}`.

use super::direct::{direct_lighting, ShadingPoint};
use super::{Integrator, RadianceSample};
use crate::math::Ray;
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::spectrum::{Sampled, Wavelengths};

/// The local illumination integrator.
#[derive(Clone, Copy, Debug)]
pub struct Local {
    /// Samples per area light per shading point.
    pub light_samples: u32,
}

impl Default for Local {
    fn default() -> Self {
        Local { light_samples: super::DEFAULT_LIGHT_SAMPLES }
    }
}

impl Integrator for Local {
    fn li(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample) -> Sampled {
        sample.rays += 1;
        let Some(hit) = scene.intersect(ray) else {
            sample.features.escape(scene, ray.d);
            let sky = scene.escaped(ray.d, wl);
            sample.terms[0] += sky;
            return sky;
        };
        let material = scene.material(&hit);
        let sp = ShadingPoint::new(ray, &hit.geometry, material, wl);
        sample.features.hit(material, hit.geometry.uv, sp.frame.n);
        let emission = material.emitted(hit.geometry.uv, wl, hit.geometry.ng, sp.wo_world);
        let ambient = material.ambient(hit.geometry.uv, wl) * scene.ambient.emission(wl);
        let direct = direct_lighting(scene, &sp, sampler, self.light_samples, false, &mut sample.rays);
        sample.terms[0] += emission;
        sample.terms[1] += ambient;
        sample.terms[2] += direct.diffuse;
        sample.terms[3] += direct.specular;
        emission + ambient + direct.diffuse + direct.specular
    }
}
