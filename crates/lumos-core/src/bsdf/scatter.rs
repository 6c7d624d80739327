//! Scattering for Monte Carlo transport (`path`): `eval`, `pdf` and `sample` of every material,
//! in the local shading frame (+z the shading normal turned toward `wo`).
//!
//! Contract (Nori/Mitsuba style): `eval` returns f·|cos θ_i| of the non-delta lobes; `pdf` is per
//! unit solid angle over those lobes, including the probability of choosing them; `sample`
//! returns a direction with `weight` = f·|cos θ_i| / pdf, and for a delta lobe (mirror, glass,
//! `kr`, `kt`) the discrete probability as `pdf` and `delta` set. `None`: the path ends.
//!
//! `phong` chooses its lobe in proportion to the mean of kd, ks, kr and kt: diffuse (cosine
//! sampling), the Phong lobe (cos^n α around the mirror direction R, pdf (n+1)/(2π)·cos^n α),
//! mirror (`kr`) or refraction (`kt`). The two non-delta lobes form one mixture, so `weight`
//! divides by the mixture pdf. Refraction scales radiance by 1/η² (PBR book 3rd ed. §8.2.3).
//!
//! `measured` (bsdf/measured.rs) mixes a cosine lobe with a tabulated half-vector lobe.
//!
//! `pbr` (bsdf/pbr.rs) is one mixture of non-delta lobes, transmission included. `entering`
//! tells every method which side of the true normal `wo` is on (only transmission depends on it).

use super::{fresnel_dielectric, refract, Bsdf, Material, Phong};
use crate::math::{vec3, Frame, Vec3, INV_PI, PI};
use crate::sampling::{cosine_hemisphere_pdf, square_to_cosine_hemisphere};
use crate::spectrum::{Sampled, Wavelengths};

/// A sampled incident direction.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Incident direction (local frame).
    pub wi: Vec3,
    /// f·|cos θ_i| / pdf.
    pub weight: Sampled,
    /// Pdf per solid angle (non-delta) or the discrete probability of the delta lobe.
    pub pdf: f32,
    /// A delta lobe was sampled (no MIS with light sampling).
    pub delta: bool,
}

impl BsdfSample {
    /// A sample of a non-delta lobe at `wi` with pdf `pdf` and value `f` (f·|cos θ_i|, computed
    /// only for a usable pdf); `None` unless the pdf is positive and finite and f/pdf finite.
    #[inline]
    pub(crate) fn glossy(wi: Vec3, pdf: f32, f: impl FnOnce() -> Sampled) -> Option<BsdfSample> {
        if !(pdf > 0.0) || !pdf.is_finite() {
            return None;
        }
        let weight = f() / pdf;
        weight.is_finite().then_some(BsdfSample { wi, weight, pdf, delta: false })
    }
}

/// Mirror direction of `wo` about +z.
#[inline]
fn reflect_z(wo: Vec3) -> Vec3 {
    vec3(-wo.x, -wo.y, wo.z)
}

struct Lobes {
    diffuse: f32,
    specular: f32,
    mirror: f32,
    transmit: f32,
}

impl Phong {
    /// True when only the diffuse lobe can scatter (the `diffuse` material): ks, kr and kt are
    /// constant black.
    #[inline]
    pub(crate) fn is_lambertian(&self) -> bool {
        let black = |t: &crate::texture::Texture| matches!(t, crate::texture::Texture::Constant(c) if c.is_black());
        black(&self.ks) && black(&self.kr) && black(&self.kt)
    }

    fn lobes(&self, uv: [f32; 2]) -> Lobes {
        if self.is_lambertian() {
            // Lambertian: the common case, without three texture lookups.
            let on = !self.kd.is_black();
            return Lobes { diffuse: if on { 1.0 } else { 0.0 }, specular: 0.0, mirror: 0.0, transmit: 0.0 };
        }
        let (d, s, r, t) = (self.kd.eval(uv).average(), self.ks.eval(uv).average(), self.kr.eval(uv).average(), self.kt.eval(uv).average());
        let total = d + s + r + t;
        if total <= 0.0 {
            return Lobes { diffuse: 0.0, specular: 0.0, mirror: 0.0, transmit: 0.0 };
        }
        Lobes { diffuse: d / total, specular: s / total, mirror: r / total, transmit: t / total }
    }

    /// Pdf of the Phong lobe around R for `wi`.
    fn lobe_pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let cos_a = reflect_z(wo).dot(wi);
        if cos_a <= 0.0 { 0.0 } else { (self.shininess + 1.0) * 0.5 * INV_PI * cos_a.powf(self.shininess) }
    }

    fn mixture_pdf(&self, lobes: &Lobes, wo: Vec3, wi: Vec3) -> f32 {
        let mut pdf = 0.0;
        if lobes.diffuse > 0.0 {
            pdf += lobes.diffuse * cosine_hemisphere_pdf(wi);
        }
        if lobes.specular > 0.0 {
            pdf += lobes.specular * self.lobe_pdf(wo, wi);
        }
        pdf
    }

    fn eval_sum(&self, uv: [f32; 2], w: &Wavelengths, wo: Vec3, wi: Vec3) -> Sampled {
        let t = self.eval_terms(uv, w, wo, wi);
        t.diffuse + t.specular
    }
}

impl Material {
    /// True when every lobe is a delta (light sampling is useless there).
    pub fn is_delta(&self) -> bool {
        match &self.bsdf {
            Bsdf::Phong(p) => p.kd.is_black() && p.ks.is_black(),
            Bsdf::Mirror { .. } | Bsdf::Dielectric { .. } => true,
            Bsdf::Pbr(_) => false,
            Bsdf::Conductor(c) => c.ggx.is_none(),
            Bsdf::Measured(_) => false,
            Bsdf::Black => true,
        }
    }

    /// The relative index of refraction η a refraction from `wo`'s side sees (ior entering,
    /// 1/ior leaving; 1 for materials that do not refract): radiance crossing is scaled by
    /// 1/η², importance is not (PBR book 3rd ed. §16.1.3), which light paths undo.
    pub fn refraction_eta(&self, w: &Wavelengths, entering: bool) -> f32 {
        let ior = match &self.bsdf {
            Bsdf::Phong(p) => p.ior.at(w),
            Bsdf::Dielectric { ior, .. } => ior.at(w),
            Bsdf::Pbr(p) => p.ior.at(w),
            _ => return 1.0,
        };
        if entering { ior } else { 1.0 / ior }
    }

    /// f·|cos θ_i| of the non-delta lobes.
    pub fn eval(&self, uv: [f32; 2], w: &Wavelengths, wo: Vec3, wi: Vec3, entering: bool) -> Sampled {
        match &self.bsdf {
            Bsdf::Phong(p) => p.eval_sum(uv, w, wo, wi),
            Bsdf::Pbr(p) => p.at(uv, w, entering).eval(wo, wi),
            Bsdf::Conductor(c) => c.eval(w, wo, wi),
            Bsdf::Measured(m) => m.eval(w, wo, wi),
            _ => Sampled::BLACK,
        }
    }

    /// [`Material::eval`] and [`Material::pdf`] together (one lobe choice, one texture lookup).
    pub fn eval_pdf(&self, uv: [f32; 2], w: &Wavelengths, wo: Vec3, wi: Vec3, entering: bool) -> (Sampled, f32) {
        match &self.bsdf {
            Bsdf::Phong(p) if p.is_lambertian() => {
                if wi.z <= 0.0 || wo.z <= 0.0 {
                    return (Sampled::BLACK, 0.0);
                }
                let kd = p.kd.reflectance(uv, w);
                if kd.is_black() {
                    return (Sampled::BLACK, 0.0);
                }
                (kd * (INV_PI * wi.z), cosine_hemisphere_pdf(wi))
            }
            Bsdf::Pbr(p) => {
                let p = p.at(uv, w, entering);
                p.eval_pdf(&p.lobes(wo), wo, wi)
            }
            _ => (self.eval(uv, w, wo, wi, entering), self.pdf(uv, w, wo, wi, entering)),
        }
    }

    /// Pdf per solid angle with which [`Material::sample`] returns `wi` through a non-delta lobe.
    pub fn pdf(&self, uv: [f32; 2], w: &Wavelengths, wo: Vec3, wi: Vec3, entering: bool) -> f32 {
        match &self.bsdf {
            Bsdf::Phong(p) if wi.z > 0.0 && wo.z > 0.0 => p.mixture_pdf(&p.lobes(uv), wo, wi),
            Bsdf::Pbr(p) => {
                let p = p.at(uv, w, entering);
                p.pdf(&p.lobes(wo), wo, wi)
            }
            Bsdf::Conductor(c) => c.pdf(wo, wi),
            Bsdf::Measured(m) => m.pdf(wo, wi),
            _ => 0.0,
        }
    }

    /// Samples an incident direction for outgoing `wo`; `entering` tells a dielectric (and
    /// `pbr`'s transmission) whether `wo` is outside (the true normal's side). `u_lobe` picks the lobe, `u` the direction.
    #[inline]
    pub fn sample(&self, uv: [f32; 2], w: &Wavelengths, wo: Vec3, entering: bool, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        match &self.bsdf {
            Bsdf::Phong(p) if p.is_lambertian() => {
                // f·cos θ / pdf = (kd/π·cos θ) / (cos θ/π) = kd.
                let kd = p.kd.reflectance(uv, w);
                let wi = square_to_cosine_hemisphere(u);
                let pdf = cosine_hemisphere_pdf(wi);
                (pdf > 0.0 && !kd.is_black()).then_some(BsdfSample { wi, weight: kd, pdf, delta: false })
            }
            Bsdf::Phong(p) => {
                let lobes = p.lobes(uv);
                let mut x = u_lobe;
                if x < lobes.diffuse + lobes.specular {
                    let wi = if x < lobes.diffuse {
                        square_to_cosine_hemisphere(u)
                    } else {
                        // cos α = u^(1/(n+1)) around R.
                        let cos_a = u[0].powf(1.0 / (p.shininess + 1.0));
                        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
                        let phi = 2.0 * PI * u[1];
                        Frame::from_normal(reflect_z(wo)).to_world(vec3(sin_a * phi.cos(), sin_a * phi.sin(), cos_a))
                    };
                    if wi.z <= 0.0 {
                        return None;
                    }
                    let pdf = p.mixture_pdf(&lobes, wo, wi);
                    let f = p.eval_sum(uv, w, wo, wi);
                    return (pdf > 0.0).then(|| BsdfSample { wi, weight: f / pdf, pdf, delta: false });
                }
                x -= lobes.diffuse + lobes.specular;
                if x < lobes.mirror {
                    return Some(BsdfSample { wi: reflect_z(wo), weight: p.kr.reflectance(uv, w) / lobes.mirror, pdf: lobes.mirror, delta: true });
                }
                if lobes.transmit <= 0.0 {
                    return None;
                }
                let kt = p.kt.reflectance(uv, w) / lobes.transmit;
                let ior = p.ior.at(w);
                let eta = if entering { ior } else { 1.0 / ior };
                Some(match refract(wo, vec3(0.0, 0.0, 1.0), eta) {
                    Some(wt) => BsdfSample { wi: wt.normalize(), weight: kt / (eta * eta), pdf: lobes.transmit, delta: true },
                    // Total internal reflection sends the kt share back, as `whitted` does.
                    None => BsdfSample { wi: reflect_z(wo), weight: kt, pdf: lobes.transmit, delta: true },
                })
            }
            Bsdf::Mirror { reflectance } => Some(BsdfSample { wi: reflect_z(wo), weight: reflectance.reflectance(uv, w), pdf: 1.0, delta: true }),
            Bsdf::Dielectric { ior, tint } => {
                let ior = ior.at(w);
                let eta = if entering { ior } else { 1.0 / ior };
                let f = fresnel_dielectric(wo.z, eta);
                if u_lobe < f {
                    return Some(BsdfSample { wi: reflect_z(wo), weight: w.one(), pdf: f, delta: true });
                }
                let wt = refract(wo, vec3(0.0, 0.0, 1.0), eta)?;
                Some(BsdfSample { wi: wt.normalize(), weight: tint.reflectance(uv, w) / (eta * eta), pdf: 1.0 - f, delta: true })
            }
            Bsdf::Pbr(p) => p.at(uv, w, entering).sample(wo, u_lobe, u),
            Bsdf::Conductor(c) => c.sample(w, wo, u),
            Bsdf::Measured(m) => m.sample(w, wo, u_lobe, u),
            Bsdf::Black => None,
        }
    }
}
