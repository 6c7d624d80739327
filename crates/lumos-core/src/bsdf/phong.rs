//! The Phong model of the lighting notes: `{"type": "phong", "ka": 0.1, "kd": [0.6,0.1,0.1], "ks": 0.3, "shininess": 32}`.
//!
//! Under a light of intensity I arriving from L, the notes' combined equation gives the reflected
//! radiance K_D·max(N·L, 0)·I + K_S·max(V·R, 0)^n·I, specular only where N·L > 0. The BRDF that
//! reproduces it under a light delivering irradiance π·I (docs/scene-format.md, "Units") is
//!   f = K_D/π + K_S·(V·R)^n / (π·cos θ_i)                       (classic)
//!   f = K_D/π + K_S·(n+2)/(2π)·(V·R)^n                          (`normalized`: energy conserving)
//! `kr` (mirror) and `kt` (refraction) lobes are used by `whitted` and `path`.

use crate::math::{Vec3, INV_PI};
use crate::spectrum::ior::Ior;
use crate::spectrum::{Sampled, Wavelengths};
use crate::texture::Texture;

/// Phong material parameters.
#[derive(Clone, Debug)]
pub struct Phong {
    /// Ambient reflectance K_A.
    pub ka: Texture,
    /// Diffuse reflectance K_D.
    pub kd: Texture,
    /// Specular reflectance K_S.
    pub ks: Texture,
    /// Phong exponent n.
    pub shininess: f32,
    /// Weight of perfect mirror reflection.
    pub kr: Texture,
    /// Weight of refraction.
    pub kt: Texture,
    /// Index of refraction for `kt`.
    pub ior: Ior,
    /// Use the energy-conserving modified Phong lobe.
    pub normalized: bool,
}

/// f·cos θ_i split into the diffuse and specular terms of the combined equation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhongTerms {
    /// K_D/π · cos θ_i.
    pub diffuse: Sampled,
    /// The specular lobe times cos θ_i.
    pub specular: Sampled,
}

impl Phong {
    /// f·cos θ_i for local-frame directions (+z the shading normal, `wo` toward the viewer,
    /// `wi` toward the light), both terms zero unless both directions are above the surface.
    #[inline(always)]
    pub fn eval_terms(&self, uv: [f32; 2], w: &Wavelengths, wo: Vec3, wi: Vec3) -> PhongTerms {
        self.eval_terms_with(|| self.kd.reflectance(uv, w), || self.ks.reflectance(uv, w), wo, wi)
    }

    /// [`Phong::eval_terms`] with K_D and K_S looked up once for every light of a shading
    /// point ([`Phong::reflectances`]).
    #[inline(always)]
    pub fn eval_terms_at(&self, kd_ks: [Sampled; 2], wo: Vec3, wi: Vec3) -> PhongTerms {
        self.eval_terms_with(|| kd_ks[0], || kd_ks[1], wo, wi)
    }

    /// K_D and K_S at `uv`.
    #[inline(always)]
    pub fn reflectances(&self, uv: [f32; 2], w: &Wavelengths) -> [Sampled; 2] {
        [self.kd.reflectance(uv, w), self.ks.reflectance(uv, w)]
    }

    /// The terms, K_D and K_S given by `kd` and `ks` (called only where needed).
    #[inline(always)]
    fn eval_terms_with(&self, kd: impl FnOnce() -> Sampled, ks: impl FnOnce() -> Sampled, wo: Vec3, wi: Vec3) -> PhongTerms {
        let cos_i = wi.z;
        if cos_i <= 0.0 || wo.z <= 0.0 {
            return PhongTerms::default();
        }
        use crate::perturb::{is, Perturbation};
        let cosine = if is(Perturbation::LambertCosine) { 1.0 } else { cos_i };
        let diffuse = kd() * (INV_PI * cosine);
        // R = reflection of L about N; in the local frame that negates x and y.
        let v_dot_r = wo.x * -wi.x + wo.y * -wi.y + wo.z * wi.z;
        let ks = if v_dot_r > 0.0 { ks() } else { Sampled::BLACK };
        let specular = if ks.is_black() {
            Sampled::BLACK
        } else {
            let n = if is(Perturbation::PhongExponent) { self.shininess + 1.0 } else { self.shininess };
            let lobe = v_dot_r.powf(n);
            if self.normalized {
                ks * ((self.shininess + 2.0) * 0.5 * INV_PI * lobe * cos_i)
            } else {
                ks * (INV_PI * lobe)
            }
        };
        PhongTerms { diffuse, specular }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Color;
    use crate::math::vec3;

    fn material(normalized: bool) -> Phong {
        Phong {
            ka: Color::BLACK.into(),
            kd: Color::grey(0.6).into(),
            ks: Color::grey(0.3).into(),
            shininess: 8.0,
            kr: Color::BLACK.into(),
            kt: Color::BLACK.into(),
            ior: 1.5.into(),
            normalized,
        }
    }

    #[test]
    fn classic_terms_reproduce_the_combined_equation() {
        // θ_i = 60°, viewer at 45° on the other side of the normal in the same plane:
        // V·R = cos(60° − 45°). Radiance under irradiance π·I: kd·cos60·I + ks·(V·R)^8·I.
        let wi = vec3(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
        let wo = vec3(-45f32.to_radians().sin(), 0.0, 45f32.to_radians().cos());
        let t = material(false).eval_terms([0.0; 2], &Wavelengths::RGB, wo, wi);
        let pi = std::f32::consts::PI;
        assert!((t.diffuse.0[0] * pi - 0.6 * 0.5).abs() < 1e-6);
        assert!((t.specular.0[0] * pi - 0.3 * 15f32.to_radians().cos().powf(8.0)).abs() < 1e-6);
        let n = material(true).eval_terms([0.0; 2], &Wavelengths::RGB, wo, wi);
        assert!((n.specular.0[0] * pi - 0.3 * 5.0 * 15f32.to_radians().cos().powf(8.0) * 0.5).abs() < 1e-6);
    }

    #[test]
    fn no_light_from_below() {
        let t = material(false).eval_terms([0.0; 2], &Wavelengths::RGB, vec3(0.0, 0.0, 1.0), vec3(0.0, 0.6, -0.8));
        assert_eq!(t, PhongTerms::default());
    }
}
