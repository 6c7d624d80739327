//! Materials: the surface scattering models and their emission.
//!
//! Conventions (docs/GLOSSARY.md): directions are in the local shading frame (+z = shading
//! normal turned toward the viewer), `wo` points to the viewer, `wi` to the light; evaluation
//! returns f·|cos θ_i|.

mod conductor;
mod fresnel;
pub mod measured;
pub mod microfacet;
mod pbr;
pub mod normal_map;
mod phong;
mod scatter;

pub use conductor::{fresnel_conductor, k_for_reflectance, Conductor};
pub use fresnel::{fresnel_dielectric, refract};
pub use measured::{Measured, MeasuredTable};
pub use pbr::{LocalPbr, Pbr};
pub use phong::{Phong, PhongTerms};
pub use scatter::BsdfSample;

use crate::math::Vec3;
use std::sync::Arc;
use crate::spectrum::ior::Ior;
use crate::spectrum::{Sampled, Wavelengths};
use crate::shape::SurfaceGeometry;
use crate::texture::Texture;

/// The scattering part of a material.
#[derive(Clone, Debug)]
pub enum Bsdf {
    /// The Phong model (also `diffuse`, which is Phong with kd only).
    Phong(Phong),
    /// Perfect specular reflection tinted by `reflectance` (scatters in `whitted` and `path`).
    Mirror {
        /// Reflectance.
        reflectance: Texture,
    },
    /// Smooth dielectric with exact Fresnel (scatters in `whitted` and `path`).
    Dielectric {
        /// Index of refraction inside.
        ior: Ior,
        /// Transmittance tint.
        tint: Texture,
    },
    /// The glTF 2.0 metallic-roughness model with rough transmission (scatters everywhere).
    Pbr(Pbr),
    /// A metal with the exact conductor Fresnel equations, smooth or rough (GGX).
    Conductor(Conductor),
    /// A measured isotropic BRDF (MERL tables; scatters everywhere). Shared: a table is 17 MB.
    Measured(Arc<Measured>),
    /// A black surface (used by `emitter` and area lights).
    Black,
}

/// A material: a BSDF plus optional emission and normal map.
#[derive(Clone, Debug)]
pub struct Material {
    /// How the surface scatters light.
    pub bsdf: Bsdf,
    /// Emitted radiance, if any.
    pub emission: Option<Texture>,
    /// Emit to both sides (otherwise only where the geometric normal points).
    pub two_sided: bool,
    /// A tangent-space normal map (linear texels c, normal 2c − 1; see [`normal_map`]), applied
    /// to the shading normal before any BSDF sees it.
    pub normal_map: Option<Texture>,
}

/// [`Material::shading_normal`] with a normal map, out of line: most materials have none, and
/// the common path stays small.
#[inline(never)]
fn mapped_normal(g: &SurfaceGeometry, map: &Texture) -> Vec3 {
    normal_map::perturb(g, map.eval(g.uv))
}

impl Material {
    /// Radiance emitted at `uv` toward `wo` (world space) from a surface with true normal `ng`.
    #[inline]
    pub fn emitted(&self, uv: [f32; 2], w: &Wavelengths, ng: Vec3, wo: Vec3) -> Sampled {
        match &self.emission {
            Some(e) if self.two_sided || ng.dot(wo) > 0.0 => e.emission(uv, w),
            _ => Sampled::BLACK,
        }
    }

    /// True when scattering depends on wavelength through the direction (a dispersive
    /// index of refraction): spectral mode then lets only the hero wavelength go on.
    pub fn is_dispersive(&self) -> bool {
        match &self.bsdf {
            Bsdf::Phong(p) => p.ior.is_dispersive() && !p.kt.is_black(),
            Bsdf::Dielectric { ior, .. } => ior.is_dispersive(),
            Bsdf::Pbr(p) => p.ior.is_dispersive() && p.transmission > 0.0,
            _ => false,
        }
    }

    /// True when some parameter varies with texture coordinates.
    pub fn uses_uv(&self) -> bool {
        let varies = Texture::varies;
        let bsdf = match &self.bsdf {
            Bsdf::Phong(p) => [&p.ka, &p.kd, &p.ks, &p.kr, &p.kt].into_iter().any(varies),
            Bsdf::Mirror { reflectance } => varies(reflectance),
            Bsdf::Dielectric { tint, .. } => varies(tint),
            Bsdf::Pbr(p) => p.uses_uv(),
            Bsdf::Conductor(_) | Bsdf::Measured(_) | Bsdf::Black => false,
        };
        bsdf || self.emission.as_ref().is_some_and(varies) || self.normal_map.is_some()
    }

    /// The shading normal at `g`: its own, or the normal map's perturbation of it (on the same
    /// side as `g.ns`, unit length).
    #[inline(always)]
    pub fn shading_normal(&self, g: &SurfaceGeometry) -> Vec3 {
        match &self.normal_map {
            None => g.ns,
            Some(map) => mapped_normal(g, map),
        }
    }

    /// The ambient reflectance K_A at `uv`: Phong's `ka`, `pbr`'s diffuse colour, else zero.
    #[inline]
    pub fn ambient(&self, uv: [f32; 2], w: &Wavelengths) -> Sampled {
        match &self.bsdf {
            Bsdf::Phong(p) => p.ka.reflectance(uv, w),
            Bsdf::Pbr(p) => p.ambient(uv, w),
            _ => Sampled::BLACK,
        }
    }

    /// The surface's reflectance colour for a denoiser's albedo feature (linear RGB, each
    /// channel at most 1): Phong's K_D + K_S, `pbr`'s base colour, a mirror's reflectance, a
    /// dielectric's tint, a conductor's reflectance at normal incidence, a measured BRDF's
    /// π·f at normal incidence; for `Black` (a pure emitter: a lamp) its emission, so that the
    /// denoiser sees the lamp's edge in the features as in the image.
    pub fn albedo(&self, uv: [f32; 2]) -> crate::Color {
        use crate::Color;
        let c = match &self.bsdf {
            Bsdf::Phong(p) => p.kd.eval(uv) + p.ks.eval(uv),
            Bsdf::Mirror { reflectance } => reflectance.eval(uv),
            Bsdf::Dielectric { tint, .. } => tint.eval(uv),
            Bsdf::Pbr(p) => p.base_color.eval(uv),
            Bsdf::Conductor(c) => {
                let (eta, k) = (c.eta.rgb, c.k.rgb);
                Color::new(fresnel_conductor(1.0, eta.r, k.r), fresnel_conductor(1.0, eta.g, k.g), fresnel_conductor(1.0, eta.b, k.b))
            }
            Bsdf::Measured(m) => {
                let z = Vec3 { x: 0.0, y: 0.0, z: 1.0 };
                let f = m.eval(&Wavelengths::RGB, z, z).0;
                Color::new(f[0], f[1], f[2]) * crate::math::PI
            }
            Bsdf::Black => self.emission.as_ref().map_or(Color::BLACK, |e| e.eval(uv)),
        };
        c.saturate()
    }

    /// Whether [`Material::local_terms`] can be non-zero (mirrors, glass and black surfaces
    /// have no diffuse or specular term to light).
    #[inline(always)]
    pub fn has_local_terms(&self) -> bool {
        matches!(self.bsdf, Bsdf::Phong(_) | Bsdf::Pbr(_) | Bsdf::Conductor(Conductor { ggx: Some(_), .. }) | Bsdf::Measured(_))
    }

    /// The diffuse and specular terms of f·cos θ_i for the local illumination model; specular
    /// and refractive materials scatter nothing here (docs/scene-format.md: `local`). `pbr` gives its whole
    /// f·|cos θ_i| (Lambert as `diffuse`, the rest as `specular`); `entering` (wo on the true
    /// normal's side) picks the side of its transmission; `lobes` are [`Material::local_lobes`]
    /// of this point.
    #[inline(always)]
    pub fn local_terms_at(&self, lobes: &LocalLobes, uv: [f32; 2], w: &Wavelengths, wo: Vec3, wi: Vec3, entering: bool) -> PhongTerms {
        match (&self.bsdf, lobes) {
            (Bsdf::Phong(p), LocalLobes::Phong(kd_ks)) => p.eval_terms_at(*kd_ks, wo, wi),
            (Bsdf::Pbr(_), LocalLobes::Pbr(point)) => Pbr::eval_terms_at(point, wo, wi),
            _ => self.local_terms(uv, w, wo, wi, entering),
        }
    }

    /// What [`Material::local_terms_at`] needs of the textures at a shading point, looked up
    /// once for all the lights there.
    #[inline(always)]
    pub fn local_lobes(&self, uv: [f32; 2], w: &Wavelengths, entering: bool) -> LocalLobes {
        match &self.bsdf {
            Bsdf::Phong(p) => LocalLobes::Phong(p.reflectances(uv, w)),
            Bsdf::Pbr(p) => LocalLobes::Pbr(p.point(uv, w, entering)),
            _ => LocalLobes::Other,
        }
    }

    /// [`Material::local_terms_at`] with the textures looked up for this one direction.
    #[inline(always)]
    pub fn local_terms(&self, uv: [f32; 2], w: &Wavelengths, wo: Vec3, wi: Vec3, entering: bool) -> PhongTerms {
        match &self.bsdf {
            Bsdf::Phong(p) => p.eval_terms(uv, w, wo, wi),
            Bsdf::Pbr(p) => p.eval_terms(uv, w, wo, wi, entering),
            Bsdf::Conductor(c) => PhongTerms { diffuse: Sampled::BLACK, specular: c.eval(w, wo, wi) },
            // A measurement does not split into terms: all of it counts as `diffuse`.
            Bsdf::Measured(m) => PhongTerms { diffuse: m.eval(w, wo, wi), specular: Sampled::BLACK },
            _ => PhongTerms::default(),
        }
    }
}
/// A material's textures at one shading point ([`Material::local_lobes`]).
#[derive(Clone, Copy, Debug)]
pub enum LocalLobes {
    /// K_D and K_S.
    Phong([Sampled; 2]),
    /// The `pbr` parameters.
    Pbr(LocalPbr),
    /// Looked up per light.
    Other,
}

