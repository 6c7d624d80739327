//! The glTF 2.0 metallic-roughness material (`pbr`), with KHR_materials_transmission's rough
//! transmission: `{"type": "pbr", "base_color": [0.9, 0.6, 0.2], "metallic": 1, "roughness": 0.3}`.
//!
//! References: glTF 2.0 specification, Appendix B "BRDF implementation"; three.js
//! MeshStandardMaterial (`BRDF_GGX`, `BRDF_Lambert`); Walter et al. 2007 (rough dielectric);
//! PBR book 4th ed. §9.7 (DielectricBxDF), whose conventions the transmission lobe follows.
//!
//! With c the base colour, m metallic, t transmission, α = max(roughness², 10⁻³) and
//! h = normalize(wo + wi), the BSDF is
//!   f = (1−m)(1−t)·c/π                                           Lambert diffuse
//!     + D(h)·G2(wo, wi)/(4·cos θo·cos θi) · [m·F(c) + (1−m)(1−t)·F(0.04)]    GGX, Schlick
//!     + (1−m)·t·f_dielectric(wo, wi)                              rough glass (Walter 2007)
//! F(f0) = f0 + (1 − f0)(1 − wo·h)⁵ (Schlick). For t = 0 the two Schlick terms are the
//! specification's single F with F0 = mix(0.04, c, m) (Schlick is linear in F0). The diffuse term
//! is weighted by 1 − metallic but not by 1 − F, as in three.js's MeshStandardMaterial (the
//! specification's `fresnel_mix` would also weight it by 1 − F); `local`, `whitted` and `path` use
//! this one f, so they agree. A bright dielectric can therefore reflect up to F more than it
//! receives at grazing angles, exactly as in three.js.
//!
//! Transmission replaces the share t of the dielectric part (KHR_materials_transmission: the
//! transmitted lobe replaces the diffuse one) by a rough dielectric interface of index `ior`:
//! GGX reflection with the exact Fresnel F_r(wo·h), and refraction (tinted by c) through the
//! generalised half vector h ∝ η·wi + wo,
//!   f_t·|cos θi| = c·D(h)·G2·(1 − F_r)·|wi·h|·(wo·h) / ((wi·h + wo·h/η)²·cos θo·η²),
//! η = η_wi/η_wo. The 1/η² is the change of radiance across the boundary (transport of
//! radiance, not importance: the BSDF is not symmetric). Which side is inside comes from the
//! true (geometric) normal as for `dielectric` (docs/scene-format.md: normals of closed shapes point out):
//! `entering` = wo is on the side the true normal points to, so η = ior there and 1/ior inside.
//!
//! Sampling: one lobe is chosen in proportion to an estimate of its albedo (diffuse: cosine
//! hemisphere; GGX reflection and glass: visible normals, Heitz 2018, the glass lobe then
//! reflecting with probability F_r(wo·h)); `pdf` is the pdf of the whole mixture, so
//! `weight = eval/pdf` exactly and MIS with light sampling sees one pdf.

use super::microfacet::Ggx;
use super::{fresnel_dielectric, refract, BsdfSample, PhongTerms};
use crate::color::Color;
use crate::math::{Vec3, INV_PI};
use crate::spectrum::ior::Ior;
use crate::spectrum::{Sampled, Wavelengths};
use crate::sampling::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use crate::texture::Texture;

/// Reflectance at normal incidence of the dielectric part (glTF: ior 1.5 gives 0.04).
const DIELECTRIC_F0: f32 = 0.04;

/// Parameters of the `pbr` material (the glTF 2.0 metallic-roughness model).
#[derive(Clone, Debug)]
pub struct Pbr {
    /// Base colour c: the diffuse albedo of dielectrics, F0 of metals, the transmission tint.
    pub base_color: Texture,
    /// Metallic factor m in [0, 1].
    pub metallic: f32,
    /// Perceptual roughness r in [0, 1]; α = max(r², [`super::microfacet::MIN_ALPHA`]).
    pub roughness: f32,
    /// glTF's metallic-roughness texture: its G channel multiplies `roughness`, B `metallic`.
    pub metallic_roughness: Option<Texture>,
    /// Transmission factor t in [0, 1]: the share of the dielectric part that is rough glass.
    pub transmission: f32,
    /// Index of refraction of the transmissive part (inside the true normal).
    pub ior: Ior,
}

/// The parameters at one surface point, for one side.
#[derive(Clone, Copy, Debug)]
pub(super) struct PbrPoint {
    base: Sampled,
    /// The base colour in RGB, for the lobe probabilities (the same in both modes).
    base_rgb: Color,
    /// One in every lane that carries light.
    one: Sampled,
    metallic: f32,
    transmission: f32,
    ggx: Ggx,
    /// η = η_wi/η_wo across the glass interface.
    eta: f32,
}

/// A `pbr` material's parameters looked up at one shading point ([`Pbr::point`]).
#[derive(Clone, Copy, Debug)]
pub struct LocalPbr(PbrPoint);

/// Probabilities of choosing each lobe in `sample` (they sum to 1, or are all 0).
#[derive(Clone, Copy, Debug)]
pub(super) struct PbrLobes {
    diffuse: f32,
    specular: f32,
    glass: f32,
}

/// Schlick's approximation F0 + (1 − F0)(1 − cos)⁵, per channel.
#[inline]
fn schlick(f0: Sampled, one: Sampled, cos: f32) -> Sampled {
    let w = (1.0 - cos).clamp(0.0, 1.0).powi(5);
    f0 + (one - f0) * w
}

/// [`schlick`] in RGB, for the lobe probabilities.
#[inline]
fn schlick_rgb(f0: Color, cos: f32) -> Color {
    let w = (1.0 - cos).clamp(0.0, 1.0).powi(5);
    f0 + (Color::WHITE - f0) * w
}

/// The generalised half vector of a refraction pair (facing +z), with wo·h and wi·h; `None` when
/// the pair cannot be a refraction through a facet seen from `wo` (Walter 2007, eq. 16).
#[inline]
fn refraction_half_vector(wo: Vec3, wi: Vec3, eta: f32) -> Option<(Vec3, f32, f32)> {
    let h = wi * eta + wo;
    if h.length_squared() <= 0.0 {
        return None;
    }
    let h = h.normalize();
    let h = if h.z < 0.0 { -h } else { h };
    let (cos_oh, cos_ih) = (wo.dot(h), wi.dot(h));
    // Refraction goes through the facet: wo in front of it, wi behind.
    (cos_oh > 0.0 && cos_ih < 0.0 && h.is_finite()).then_some((h, cos_oh, cos_ih))
}

impl Pbr {
    /// The parameters at `uv`; `entering` says that `wo` is on the true normal's side.
    pub(super) fn at(&self, uv: [f32; 2], w: &Wavelengths, entering: bool) -> PbrPoint {
        let (mut metallic, mut roughness) = (self.metallic, self.roughness);
        if let Some(t) = &self.metallic_roughness {
            let mr = t.eval(uv);
            roughness *= mr.g;
            metallic *= mr.b;
        }
        let ior = self.ior.at(w);
        // One lookup of the texture in RGB mode; spectral mode needs its spectrum as well.
        let base_rgb = self.base_color.eval(uv);
        PbrPoint {
            base: if w.spectral { self.base_color.reflectance(uv, w) } else { Sampled::from_rgb(base_rgb) },
            base_rgb,
            one: w.one(),
            metallic: metallic.clamp(0.0, 1.0),
            transmission: self.transmission,
            ggx: Ggx::from_roughness(roughness.clamp(0.0, 1.0)),
            eta: if entering { ior } else { 1.0 / ior },
        }
    }

    /// The ambient reflectance: the diffuse colour c·(1 − m)·(1 − t), as three.js applies its
    /// ambient light to the diffuse colour only.
    pub fn ambient(&self, uv: [f32; 2], w: &Wavelengths) -> Sampled {
        let p = self.at(uv, w, true);
        p.base * ((1.0 - p.metallic) * (1.0 - p.transmission))
    }

    /// True when some parameter varies with texture coordinates.
    pub fn uses_uv(&self) -> bool {
        self.base_color.varies() || self.metallic_roughness.as_ref().is_some_and(Texture::varies)
    }

    /// f·|cos θi| split into the Lambert term (`diffuse`) and everything else (`specular`:
    /// GGX reflection and the glass lobe), for local-frame `wo` (wo.z > 0) and `wi`. Out of
    /// line: inlined into the light loop it slowed the Phong materials' path there.
    #[inline(never)]
    pub fn eval_terms(&self, uv: [f32; 2], w: &Wavelengths, wo: Vec3, wi: Vec3, entering: bool) -> PhongTerms {
        self.at(uv, w, entering).eval_terms(wo, wi)
    }

    /// The material's parameters at a shading point, for [`Pbr::eval_terms_at`].
    #[inline]
    pub fn point(&self, uv: [f32; 2], w: &Wavelengths, entering: bool) -> LocalPbr {
        LocalPbr(self.at(uv, w, entering))
    }

    /// [`Pbr::eval_terms`] with the textures looked up once for every light of a shading point.
    #[inline]
    pub fn eval_terms_at(point: &LocalPbr, wo: Vec3, wi: Vec3) -> PhongTerms {
        point.0.eval_terms(wo, wi)
    }
}

impl PbrPoint {
    /// Weight of the Lambert and Schlick-GGX lobes: (1 − m)(1 − t).
    #[inline]
    fn opaque_dielectric(&self) -> f32 {
        (1.0 - self.metallic) * (1.0 - self.transmission)
    }

    /// Weight of the glass lobe: (1 − m)·t.
    #[inline]
    fn glass(&self) -> f32 {
        (1.0 - self.metallic) * self.transmission
    }

    /// f·|cos θi|, Lambert part and the rest.
    pub(super) fn eval_terms(&self, wo: Vec3, wi: Vec3) -> PhongTerms {
        if wo.z <= 0.0 || wi.z == 0.0 {
            return PhongTerms::default();
        }
        if wi.z > 0.0 {
            let diffuse = self.base * (self.opaque_dielectric() * INV_PI * wi.z);
            let h = (wo + wi).normalize();
            if !h.is_finite() {
                return PhongTerms { diffuse, specular: Sampled::BLACK };
            }
            let cos_oh = wo.dot(h);
            // m·F(c) + (1−m)(1−t)·F(0.04), plus the glass lobe's exact Fresnel reflection.
            let mut fresnel = schlick(self.base, self.one, cos_oh) * self.metallic + schlick(self.one * DIELECTRIC_F0, self.one, cos_oh) * self.opaque_dielectric();
            if self.glass() > 0.0 {
                fresnel += self.one * (self.glass() * fresnel_dielectric(cos_oh, self.eta));
            }
            // D·G2·F/(4 cos θo cos θi) · cos θi.
            let lobe = self.ggx.d(h) * self.ggx.g2(wo, wi) / (4.0 * wo.z);
            return PhongTerms { diffuse, specular: fresnel * lobe };
        }
        let glass = self.glass();
        if glass <= 0.0 {
            return PhongTerms::default();
        }
        let Some((h, cos_oh, cos_ih)) = refraction_half_vector(wo, wi, self.eta) else { return PhongTerms::default() };
        let transmitted = 1.0 - fresnel_dielectric(cos_oh, self.eta);
        let denom = (cos_ih + cos_oh / self.eta).powi(2);
        let ft = self.ggx.d(h) * self.ggx.g2(wo, wi) * transmitted * (-cos_ih) * cos_oh / (denom * wo.z * self.eta * self.eta);
        PhongTerms { diffuse: Sampled::BLACK, specular: self.base * (glass * ft) }
    }

    /// f·|cos θi| summed over the lobes.
    pub(super) fn eval(&self, wo: Vec3, wi: Vec3) -> Sampled {
        let t = self.eval_terms(wo, wi);
        t.diffuse + t.specular
    }

    /// The lobe probabilities for `wo`: the albedo estimates (1−m)(1−t)·mean(c) for Lambert,
    /// the Schlick weights at cos θo for GGX reflection, (1−m)·t for glass, normalised.
    pub(super) fn lobes(&self, wo: Vec3) -> PbrLobes {
        let cos = wo.z.clamp(0.0, 1.0);
        let diffuse = self.opaque_dielectric() * self.base_rgb.average();
        let specular = self.metallic * schlick_rgb(self.base_rgb, cos).average() + self.opaque_dielectric() * schlick_rgb(Color::grey(DIELECTRIC_F0), cos).average();
        // A black metal seen head-on has a zero estimate but not a zero lobe: keep it sampled.
        let specular = if self.metallic + self.opaque_dielectric() > 0.0 { specular.max(1e-3) } else { specular };
        let glass = self.glass();
        let total = diffuse + specular + glass;
        if !(total > 0.0) {
            return PbrLobes { diffuse: 0.0, specular: 0.0, glass: 0.0 };
        }
        PbrLobes { diffuse: diffuse / total, specular: specular / total, glass: glass / total }
    }

    /// Pdf per unit solid angle of `sample` returning `wi` (the whole mixture).
    pub(super) fn pdf(&self, lobes: &PbrLobes, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z == 0.0 {
            return 0.0;
        }
        if wi.z > 0.0 {
            let mut pdf = lobes.diffuse * cosine_hemisphere_pdf(wi);
            let h = (wo + wi).normalize();
            if h.is_finite() && lobes.specular + lobes.glass > 0.0 {
                let cos_oh = wo.dot(h);
                // dω_h/dω_i = 1/(4 wo·h) for reflection.
                let reflect = self.ggx.visible_pdf(wo, h) / (4.0 * cos_oh);
                let chosen = lobes.specular + if lobes.glass > 0.0 { lobes.glass * fresnel_dielectric(cos_oh, self.eta) } else { 0.0 };
                pdf += chosen * reflect;
            }
            return pdf;
        }
        if lobes.glass <= 0.0 {
            return 0.0;
        }
        let Some((h, cos_oh, cos_ih)) = refraction_half_vector(wo, wi, self.eta) else { return 0.0 };
        // dω_h/dω_i = |wi·h| / (wi·h + wo·h/η)² for refraction (Walter 2007, eq. 17).
        let jacobian = -cos_ih / (cos_ih + cos_oh / self.eta).powi(2);
        lobes.glass * (1.0 - fresnel_dielectric(cos_oh, self.eta)) * self.ggx.visible_pdf(wo, h) * jacobian
    }

    /// [`PbrPoint::eval`] and [`PbrPoint::pdf`] together, the half vector, its cosine, the
    /// Fresnel reflectance and the GGX density found once for both (the same values, bit for
    /// bit, as the two computed apart).
    pub(super) fn eval_pdf(&self, lobes: &PbrLobes, wo: Vec3, wi: Vec3) -> (Sampled, f32) {
        if wo.z <= 0.0 || wi.z == 0.0 {
            return (Sampled::BLACK, 0.0);
        }
        if wi.z > 0.0 {
            let diffuse = self.base * (self.opaque_dielectric() * INV_PI * wi.z);
            let mut pdf = lobes.diffuse * cosine_hemisphere_pdf(wi);
            let h = (wo + wi).normalize();
            if !h.is_finite() {
                return (diffuse, pdf);
            }
            let cos_oh = wo.dot(h);
            let reflectance = if self.glass() > 0.0 || lobes.glass > 0.0 { fresnel_dielectric(cos_oh, self.eta) } else { 0.0 };
            let mut fresnel = schlick(self.base, self.one, cos_oh) * self.metallic + schlick(self.one * DIELECTRIC_F0, self.one, cos_oh) * self.opaque_dielectric();
            if self.glass() > 0.0 {
                fresnel += self.one * (self.glass() * reflectance);
            }
            let lobe = self.ggx.d(h) * self.ggx.g2(wo, wi) / (4.0 * wo.z);
            if lobes.specular + lobes.glass > 0.0 {
                let reflect = self.ggx.visible_pdf(wo, h) / (4.0 * cos_oh);
                let chosen = lobes.specular + if lobes.glass > 0.0 { lobes.glass * reflectance } else { 0.0 };
                pdf += chosen * reflect;
            }
            return (diffuse + fresnel * lobe, pdf);
        }
        let glass = self.glass();
        if glass <= 0.0 && lobes.glass <= 0.0 {
            return (Sampled::BLACK, 0.0);
        }
        let Some((h, cos_oh, cos_ih)) = refraction_half_vector(wo, wi, self.eta) else { return (Sampled::BLACK, 0.0) };
        let transmitted = 1.0 - fresnel_dielectric(cos_oh, self.eta);
        let f = if glass <= 0.0 {
            Sampled::BLACK
        } else {
            let denom = (cos_ih + cos_oh / self.eta).powi(2);
            let ft = self.ggx.d(h) * self.ggx.g2(wo, wi) * transmitted * (-cos_ih) * cos_oh / (denom * wo.z * self.eta * self.eta);
            self.base * (glass * ft)
        };
        let pdf = if lobes.glass <= 0.0 {
            0.0
        } else {
            let jacobian = -cos_ih / (cos_ih + cos_oh / self.eta).powi(2);
            lobes.glass * transmitted * self.ggx.visible_pdf(wo, h) * jacobian
        };
        (f, pdf)
    }

    /// Samples `wi` for `wo` (wo.z > 0); `u_lobe` picks the lobe (and, rescaled, reflection or
    /// refraction in the glass lobe), `u` the direction. `None` for a direction with no pdf.
    pub(super) fn sample(&self, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        let lobes = self.lobes(wo);
        let wi = if u_lobe < lobes.diffuse {
            square_to_cosine_hemisphere(u)
        } else {
            let h = self.ggx.sample_visible(wo, u);
            let cos_oh = wo.dot(h);
            let reflected = wo.reflect(h);
            // The glass lobe refracts with probability 1 − F_r(wo·h) (u_lobe rescaled decides).
            let x = (u_lobe - lobes.diffuse - lobes.specular) / lobes.glass.max(f32::MIN_POSITIVE);
            if u_lobe < lobes.diffuse + lobes.specular || x < fresnel_dielectric(cos_oh, self.eta) {
                // A reflection off a steep facet can leave below the surface: no such path.
                if reflected.z <= 0.0 {
                    return None;
                }
                reflected
            } else {
                let wt = refract(wo, h, self.eta)?.normalize();
                if wt.z >= 0.0 {
                    return None;
                }
                wt
            }
        };
        if wi.z == 0.0 || !wi.is_finite() {
            return None;
        }
        let (f, pdf) = self.eval_pdf(&lobes, wo, wi);
        BsdfSample::glossy(wi, pdf, || f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vec3;

    fn pbr(base: Color, metallic: f32, roughness: f32, transmission: f32) -> Pbr {
        Pbr { base_color: base.into(), metallic, roughness, metallic_roughness: None, transmission, ior: 1.5.into() }
    }

    fn at(theta_deg: f64, phi_deg: f64) -> Vec3 {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        vec3((t.sin() * p.cos()) as f32, (t.sin() * p.sin()) as f32, t.cos() as f32)
    }

    fn assert_close(got: f32, want: f64, what: &str) {
        assert!(((got as f64 - want) / want).abs() < 1e-5, "{what}: {got} vs {want}");
    }

    #[test]
    fn brdf_at_hand_computed_angles() {
        // All with roughness 0.5: α = 0.25, α² = 0.0625.
        //
        // 1. Dielectric (m = 0), c = 0.8, wo = wi = +z: h = +z, D = 1/(πα²) = 5.092958,
        //    Λ = 0 so G2 = 1, F = F0 = 0.04 (wo·h = 1).
        //    f·cos θi = c/π + D·G2·F/4 = 0.2546479 + 0.0509296 = 0.3055775.
        let m = pbr(Color::grey(0.8), 0.0, 0.5, 0.0).at([0.0; 2], &Wavelengths::RGB, true);
        let z = vec3(0.0, 0.0, 1.0);
        assert_close(m.eval(z, z).0[0], 0.305_577_490_7, "normal incidence");
        //
        // 2. Metal (m = 1), c = (0.9, 0.6, 0.3), wo at θ 30° (φ 0), wi at θ 60° (φ 180°):
        //    h = normalize(wo + wi) at θh = 15°, wo·h = cos 45° = 0.7071068.
        //    D = 1/(πα² cos⁴θh (1 + tan²θh/α²)²) = 1.267138 (tan²15° = 0.0717968);
        //    Λ(wo) = (√(1 + α²/3) − 1)/2 = 0.005181486, Λ(wi) = (√(1 + 3α²) − 1)/2 = 0.04486237,
        //    G2 = 1/(1 + Λo + Λi) = 0.9523412; (1 − wo·h)⁵ = 0.002155493, so
        //    F = c + (1 − c)·0.002155493 = (0.9002155, 0.6008622, 0.3015088);
        //    f·cos θi = D·G2·F/(4 cos 30°) = (0.3135973, 0.2093152, 0.1050330).
        let m = pbr(Color::new(0.9, 0.6, 0.3), 1.0, 0.5, 0.0).at([0.0; 2], &Wavelengths::RGB, true);
        let f = m.eval(at(30.0, 0.0), at(60.0, 180.0));
        assert_close(f.0[0], 0.313_597_324_7, "metal r");
        assert_close(f.0[1], 0.209_315_177_6, "metal g");
        assert_close(f.0[2], 0.105_033_030_4, "metal b");
        //
        // 3. Glass (m = 0, t = 1), c = 0.8, ior 1.5 entering (η = 1.5), wo at θ 30° (φ 0), wi
        //    at θ 160° (φ 180°, near Snell's 160.53°): h ∝ η·wi + wo, facing +z, is
        //    (0.02396715, 0, 0.9997127); wo·h = 0.8777602, wi·h = −0.9476199.
        //    D = 5.006314; Λ(wo) = 0.005181486, Λ(wi) = 0.002065645 (tan²20°·α²), G2 = 0.9928050;
        //    exact Fresnel F_r(0.8777602, 1.5) = 0.04123760; (wi·h + wo·h/η)² = 0.1313674.
        //    f·|cos θi| = c·D·G2·(1 − F_r)·|wi·h|·(wo·h) / ((wi·h + wo·h/η)²·cos θo·η²)
        //               = 0.8 · 15.48468 = 12.38774.
        let m = pbr(Color::grey(0.8), 0.0, 0.5, 1.0).at([0.0; 2], &Wavelengths::RGB, true);
        assert_close(m.eval(at(30.0, 0.0), at(160.0, 180.0)).0[0], 12.387_743_98, "glass");
        // Pairs on the same side of a glass-only surface reflect by the exact Fresnel only:
        // at normal incidence F_r = 0.04, so f·cos θi = D·G2·0.04/4 as in case 1.
        assert_close(m.eval(z, z).0[0], 0.050_929_58, "glass reflection");
    }

    #[test]
    fn transmission_is_reciprocal_up_to_eta_squared() {
        // For radiance the BTDF carries 1/η² (η = η_wi/η_wo), and the rest of Walter's form is
        // symmetric once (wi·h + wo·h/η)² is swapped with η²·(that): so f(wo, wi) seen from
        // outside (η = 1.5) times η² equals f(wi, wo) seen from inside (PBR book 4th ed. §9.5.2).
        let glass = pbr(Color::WHITE, 0.0, 0.4, 1.0);
        let (outside, inside) = (glass.at([0.0; 2], &Wavelengths::RGB, true), glass.at([0.0; 2], &Wavelengths::RGB, false));
        for (a, b) in [((30.0, 0.0), (160.0, 180.0)), ((55.0, 10.0), (145.0, 200.0)), ((5.0, 0.0), (170.0, 90.0))] {
            let (wo, wi) = (at(a.0, a.1), at(b.0, b.1));
            let f_out = outside.eval(wo, wi).0[0] / wi.z.abs();
            // From inside, wi becomes the viewer: flip the frame so that it lies on +z.
            let flip = |w: Vec3| vec3(w.x, w.y, -w.z);
            let f_in = inside.eval(flip(wi), flip(wo)).0[0] / wo.z.abs();
            assert!((f_out * 1.5 * 1.5 - f_in).abs() < 1e-4 * f_in.max(1e-3), "{a:?} {b:?}: {f_out} vs {f_in}");
        }
    }

    #[test]
    fn metallic_roughness_texture_multiplies_the_factors() {
        let mut m = pbr(Color::grey(0.5), 1.0, 1.0, 0.0);
        m.metallic_roughness = Some(Color::new(7.0, 0.5, 0.25).into());
        let p = m.at([0.0; 2], &Wavelengths::RGB, true);
        assert!((p.metallic - 0.25).abs() < 1e-7);
        assert!((p.ggx.alpha - 0.25).abs() < 1e-7, "roughness 0.5 → α 0.25");
        assert!(!m.uses_uv(), "constant everywhere");
        m.metallic_roughness = Some(Texture::Checker { even: Color::WHITE.into(), odd: Color::BLACK.into(), scale: [2.0, 2.0] });
        assert!(m.uses_uv());
        let q = pbr(Color::grey(0.5), 0.0, 0.0, 0.0).at([0.0; 2], &Wavelengths::RGB, true);
        assert_eq!(q.ggx.alpha, crate::bsdf::microfacet::MIN_ALPHA, "roughness 0 is clamped");
    }

    #[test]
    fn smooth_surfaces_stay_finite() {
        // Roughness 0 (α = 10⁻³): exact mirror configurations, grazing views and samples stay
        // finite and keep weight = eval/pdf.
        for (metallic, transmission) in [(1.0, 0.0), (0.0, 0.0), (0.0, 1.0)] {
            let m = pbr(Color::grey(0.9), metallic, 0.0, transmission);
            for entering in [true, false] {
                let p = m.at([0.0; 2], &Wavelengths::RGB, entering);
                for theta in [0.0, 10.0, 45.0, 80.0, 89.9] {
                    let wo = at(theta, 30.0);
                    let mirror = vec3(-wo.x, -wo.y, wo.z);
                    assert!(p.eval(wo, mirror).is_finite() && p.pdf(&p.lobes(wo), wo, mirror).is_finite());
                    for k in 0..64 {
                        let u = [(k as f32 + 0.5) / 64.0, ((k * 37) % 64) as f32 / 64.0];
                        if let Some(s) = p.sample(wo, (k as f32 * 0.618).fract(), u) {
                            assert!(s.weight.is_finite() && s.pdf.is_finite() && s.pdf > 0.0, "θ {theta}: {s:?}");
                            let expected = p.eval(wo, s.wi) / s.pdf;
                            assert!((expected - s.weight).map(f32::abs).max_lane() <= 1e-4 * expected.max_lane(), "θ {theta}: weight");
                        }
                    }
                }
            }
        }
    }
}
