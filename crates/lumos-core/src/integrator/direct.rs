//! Direct illumination shared by `local` and `whitted`: the diffuse and specular terms of the
//! combined equation summed over all lights, optionally with shadow rays.
//!
//! Punctual lights add π·I_i·f·cos θ_i (irradiance π·I, docs/scene-format.md "Units"); area lights add
//! L_e·f·cos θ_i / pdf averaged over `light_samples` stratified points (the same sample
//! sequence with and without shadows, so `whitted` equals `local` wherever nothing occludes).
//! Shadow rays leave the surface outside its error bound and stop short of the light by a
//! relative 10⁻⁴ (pbrt's ShadowEpsilon), so neither end can shadow itself.

use crate::bsdf::{LocalLobes, Material, PhongTerms};
use crate::light::Light;
use crate::math::{offset_ray_origin, Frame, Ray, Vec3, PI};
use crate::sampler::Sampler;
use crate::scene::Scene;
use crate::shape::SurfaceGeometry;
use crate::spectrum::{Sampled, Wavelengths};

/// Fraction of a shadow ray's length left unexamined at the light's end.
pub(crate) const SHADOW_EPSILON: f32 = 1e-4;

/// A surface point ready to be shaded.
pub struct ShadingPoint<'a> {
    /// Geometry of the hit.
    pub geometry: &'a SurfaceGeometry,
    /// Its material.
    pub material: &'a Material,
    /// Shading frame, +z the shading normal turned toward the viewer.
    pub frame: Frame,
    /// Direction to the viewer, world space.
    pub wo_world: Vec3,
    /// Direction to the viewer, local frame.
    pub wo: Vec3,
    /// The viewer is on the side the true normal points to (outside, for dielectrics).
    pub entering: bool,
    /// The camera sample's wavelengths.
    pub wl: &'a Wavelengths,
}

impl<'a> ShadingPoint<'a> {
    /// The shading point for a ray that hit `geometry`: the material's shading normal (normal
    /// mapped if it has a map), turned to face the viewer (two-sided shading).
    #[inline(always)]
    pub fn new(ray: &Ray, geometry: &'a SurfaceGeometry, material: &'a Material, wl: &'a Wavelengths) -> ShadingPoint<'a> {
        let wo_world = -ray.d.normalize();
        let frame = Frame::from_normal(material.shading_normal(geometry).face_forward(wo_world));
        ShadingPoint { geometry, material, frame, wo_world, wo: frame.to_local(wo_world), entering: wo_world.dot(geometry.ng) > 0.0, wl }
    }
}

/// Where a shadow ray ends.
#[derive(Clone, Copy)]
pub enum ShadowTarget<'a> {
    /// A directional light: the ray goes to infinity.
    Infinity,
    /// A punctual light's position.
    Point(Vec3),
    /// A point sampled on a light's surface (the end is pulled off that surface too).
    Surface(&'a SurfaceGeometry),
}

/// The shadow ray from surface point `g` in direction `wi` to `target`.
#[inline(always)]
pub fn shadow_ray(g: &SurfaceGeometry, wi: Vec3, target: ShadowTarget) -> Ray {
    let origin = offset_ray_origin(g.p, g.p_error, g.ng, wi);
    let end = match target {
        ShadowTarget::Infinity => return Ray::new(origin, wi),
        ShadowTarget::Point(p) => p,
        ShadowTarget::Surface(lg) => offset_ray_origin(lg.p, lg.p_error, lg.ng, origin - lg.p),
    };
    Ray { o: origin, d: end - origin, t_max: 1.0 - SHADOW_EPSILON }
}

/// Adds one light sample arriving from `wi` with `weight` (π·I or L_e/pdf) to `total`. With
/// `shadows`, the sample counts only if a shadow ray reaches `target`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn add_light_sample(scene: &Scene, sp: &ShadingPoint, lobes: &LocalLobes, wi: Vec3, weight: Sampled, target: ShadowTarget, shadows: bool, total: &mut PhongTerms, rays: &mut u64) {
    let g = sp.geometry;
    let t = sp.material.local_terms_at(lobes, g.uv, sp.wl, sp.wo, sp.frame.to_local(wi), sp.entering);
    if t.diffuse.is_black() && t.specular.is_black() {
        return;
    }
    if shadows {
        *rays += 1;
        if scene.occluded(&shadow_ray(g, wi, target)) {
            return;
        }
    }
    total.diffuse += t.diffuse * weight;
    total.specular += t.specular * weight;
}

/// The diffuse and specular radiance from all lights at `sp`; with `shadows`, each light sample
/// counts only if a shadow ray reaches it. `rays` counts the shadow rays traced.
pub fn direct_lighting(scene: &Scene, sp: &ShadingPoint, sampler: &mut Sampler, light_samples: u32, shadows: bool, rays: &mut u64) -> PhongTerms {
    let g = sp.geometry;
    let mut total = PhongTerms::default();
    if !sp.material.has_local_terms() {
        return total;
    }
    // The textures once for all the lights (the same values as per light).
    let lobes = sp.material.local_lobes(g.uv, sp.wl, sp.entering);
    for light in &scene.lights {
        match light {
            Light::Ambient(_) => {}
            Light::Directional(d) => add_light_sample(scene, sp, &lobes, d.to_light, d.intensity.emission(sp.wl) * PI, ShadowTarget::Infinity, shadows, &mut total, rays),
            Light::Point(p) => {
                if let Some((wi, intensity)) = p.arriving(g.p, sp.wl) {
                    add_light_sample(scene, sp, &lobes, wi, intensity * PI, ShadowTarget::Point(p.position), shadows, &mut total, rays);
                }
            }
            Light::Area(a) => {
                let n = light_samples.max(1);
                let strata = sampler.strata(n);
                for k in 0..n {
                    let u = strata.get(k, sampler);
                    let u_select = sampler.next_1d();
                    if let Some(s) = a.sample(g.p, u_select, u, &scene.meshes, sp.wl) {
                        let wi = (s.geometry.p - g.p).normalize();
                        if wi.is_finite() {
                            add_light_sample(scene, sp, &lobes, wi, s.radiance / (s.pdf * n as f32), ShadowTarget::Surface(&s.geometry), shadows, &mut total, rays);
                        }
                    }
                }
            }
        }
    }
    total
}
