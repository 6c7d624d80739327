//! `conductor`: a metal with complex index η + i·k, reflecting by the exact conductor Fresnel
//! equations (unpolarised light, PBR book 4th ed. §9.5): smooth (a mirror whose reflectance
//! varies with angle and λ), or rough (GGX with α = roughness², the microfacet model of `pbr`:
//! f = D(h)·G2·F(wo·h) / (4 cos θo cos θi)).
//!
//! `{"type": "conductor", "metal": "Au", "roughness": 0.2}` takes η(λ), k(λ) from the measured
//! tables of [`crate::spectrum::tables`]; `eta` and `k` may instead be numbers, colours or
//! spectra. RGB mode uses per-channel (η, k) whose normal-incidence reflectance is the colour,
//! under D65, of the spectral reflectance (docs/spectral.md).

use super::microfacet::Ggx;
use super::BsdfSample;
use crate::color::Color;
use crate::math::{vec3, Vec3};
use crate::spectrum::{Sampled, Spectral, Wavelengths, N};

/// Parameters of the `conductor` material.
#[derive(Clone, Debug)]
pub struct Conductor {
    /// Real part of the index, η(λ) (RGB mode: per channel).
    pub eta: Spectral,
    /// Extinction coefficient k(λ).
    pub k: Spectral,
    /// `None`: smooth (a delta reflection); otherwise the GGX distribution.
    pub ggx: Option<Ggx>,
}

/// A complex number, for the conductor Fresnel equations.
#[derive(Clone, Copy, Debug)]
struct Complex {
    re: f32,
    im: f32,
}

impl Complex {
    fn new(re: f32, im: f32) -> Complex {
        Complex { re, im }
    }
    fn add(self, o: Complex) -> Complex {
        Complex::new(self.re + o.re, self.im + o.im)
    }
    fn sub(self, o: Complex) -> Complex {
        Complex::new(self.re - o.re, self.im - o.im)
    }
    fn mul(self, o: Complex) -> Complex {
        Complex::new(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)
    }
    fn div(self, o: Complex) -> Complex {
        let d = o.re * o.re + o.im * o.im;
        Complex::new((self.re * o.re + self.im * o.im) / d, (self.im * o.re - self.re * o.im) / d)
    }
    fn norm(self) -> f32 {
        self.re * self.re + self.im * self.im
    }
    /// The principal square root.
    fn sqrt(self) -> Complex {
        let m = self.norm().sqrt();
        let re = (0.5 * (m + self.re)).max(0.0).sqrt();
        let im = (0.5 * (m - self.re)).max(0.0).sqrt();
        Complex::new(re, if self.im < 0.0 { -im } else { im })
    }
}

/// The exact Fresnel reflectance of unpolarised light arriving at `cos_i` (≥ 0) on a conductor of
/// relative complex index η + i·k.
pub fn fresnel_conductor(cos_i: f32, eta: f32, k: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let n = Complex::new(eta, k);
    let sin2_i = 1.0 - cos_i * cos_i;
    // sin²θt = sin²θi / n², cos θt = √(1 − sin²θt).
    let sin2_t = Complex::new(sin2_i, 0.0).div(n.mul(n));
    let cos_t = Complex::new(1.0, 0.0).sub(sin2_t).sqrt();
    let ci = Complex::new(cos_i, 0.0);
    let r_parl = n.mul(ci).sub(cos_t).div(n.mul(ci).add(cos_t));
    let r_perp = ci.sub(n.mul(cos_t)).div(ci.add(n.mul(cos_t)));
    0.5 * (r_parl.norm() + r_perp.norm())
}

/// k for index `n` whose normal-incidence reflectance is `r` (0 when `r` is reachable only with
/// less than the dielectric reflectance of `n`).
pub fn k_for_reflectance(n: f32, r: f32) -> f32 {
    let r = r.clamp(0.0, 0.9999);
    let k2 = (r * (n + 1.0) * (n + 1.0) - (n - 1.0) * (n - 1.0)) / (1.0 - r);
    k2.max(0.0).sqrt()
}

impl Conductor {
    /// F(cos) at every lane.
    #[inline]
    fn fresnel(&self, cos: f32, w: &Wavelengths) -> Sampled {
        let (eta, k) = (self.eta.value(w), self.k.value(w));
        let lanes = if w.spectral { N } else { 3 };
        let mut f = [0.0; N];
        for (i, f) in f.iter_mut().enumerate().take(lanes) {
            *f = fresnel_conductor(cos, eta.0[i], k.0[i]);
        }
        Sampled(f)
    }

    /// f·cos θi of the rough lobe for local-frame `wo`, `wi` (0 for a smooth conductor).
    pub fn eval(&self, w: &Wavelengths, wo: Vec3, wi: Vec3) -> Sampled {
        let Some(ggx) = &self.ggx else { return Sampled::BLACK };
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Sampled::BLACK;
        }
        let h = (wo + wi).normalize();
        if !h.is_finite() {
            return Sampled::BLACK;
        }
        self.fresnel(wo.dot(h), w) * (ggx.d(h) * ggx.g2(wo, wi) / (4.0 * wo.z))
    }

    /// Pdf per solid angle of [`Conductor::sample`] returning `wi` (visible normals).
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let Some(ggx) = &self.ggx else { return 0.0 };
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let h = (wo + wi).normalize();
        if !h.is_finite() {
            return 0.0;
        }
        ggx.visible_pdf(wo, h) / (4.0 * wo.dot(h))
    }

    /// Samples `wi` for `wo` (wo.z > 0).
    pub fn sample(&self, w: &Wavelengths, wo: Vec3, u: [f32; 2]) -> Option<BsdfSample> {
        let Some(ggx) = &self.ggx else {
            let wi = vec3(-wo.x, -wo.y, wo.z);
            return Some(BsdfSample { wi, weight: self.fresnel(wo.z, w), pdf: 1.0, delta: true });
        };
        let h = ggx.sample_visible(wo, u);
        let wi = wo.reflect(h);
        if wi.z <= 0.0 || !wi.is_finite() {
            return None;
        }
        BsdfSample::glossy(wi, self.pdf(wo, wi), || self.eval(w, wo, wi))
    }

    /// The normal-incidence reflectance in RGB mode (for power estimates and tests).
    pub fn normal_reflectance_rgb(&self) -> Color {
        let (e, k) = (self.eta.rgb, self.k.rgb);
        Color::new(fresnel_conductor(1.0, e.r, k.r), fresnel_conductor(1.0, e.g, k.g), fresnel_conductor(1.0, e.b, k.b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_matches_its_closed_forms() {
        // Normal incidence: ((n − 1)² + k²) / ((n + 1)² + k²).
        for (n, k) in [(0.2f32, 3.0f32), (1.5, 0.0), (2.9, 3.1), (0.05, 4.2)] {
            let want = ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
            assert!((fresnel_conductor(1.0, n, k) - want).abs() < 1e-5, "n {n} k {k}");
        }
        // k = 0 is a dielectric: the exact dielectric Fresnel at 60°.
        let d = super::super::fresnel_dielectric(0.5, 1.5);
        assert!((fresnel_conductor(0.5, 1.5, 0.0) - d).abs() < 1e-5);
        // Grazing incidence reflects everything.
        assert!((fresnel_conductor(0.0, 0.2, 3.0) - 1.0).abs() < 1e-5);
        // Back from a chosen reflectance.
        let k = k_for_reflectance(0.3, 0.9);
        assert!((fresnel_conductor(1.0, 0.3, k) - 0.9).abs() < 1e-5);
    }
}
