//! The isotropic GGX (Trowbridge-Reitz) microfacet distribution: normal distribution D,
//! Smith's Λ, G1 and the height-correlated G2, and sampling of the visible normals.
//!
//! References: Walter et al. 2007, "Microfacet Models for Refraction through Rough Surfaces"
//! (D, G1); Heitz 2014, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs"
//! (Λ, height-correlated G2 = 1/(1 + Λ(wo) + Λ(wi))); Heitz 2018, "Sampling the GGX Distribution
//! of Visible Normals" (JCGT 7(4)) for [`Ggx::sample_visible`]. Used by `bsdf/pbr.rs`:
//! `{"type": "pbr", "roughness": 0.3}` has α = 0.3².
//!
//! All vectors are in the local frame (+z the macro-surface normal); `h` is a unit microfacet
//! normal with h.z ≥ 0. The formulas are written with the components of `h` and `w`, not with
//! cos²θ (1 − cos²θ cancels catastrophically for the tiny α of near-mirror surfaces):
//!   D(h)  = 1 / (π α² (h.x²/α² + h.y²/α² + h.z²)²)                 per unit solid angle of h
//!   Λ(w)  = (√(1 + α² tan²θ) − 1) / 2,  α² tan²θ = α²(w.x² + w.y²)/w.z²
//!   G1(w) = 1 / (1 + Λ(w)),  G2(wo, wi) = 1 / (1 + Λ(wo) + Λ(wi))
//!   D_wo(h) = G1(wo)·max(0, wo·h)·D(h) / |wo.z|            the visible normals' pdf

use crate::math::{vec3, Vec3, PI};

/// The smallest α used (roughness ≈ 0.032): below it D's peak 1/(πα²) exceeds 3·10⁵ and the
/// f32 arithmetic of the half vector no longer resolves the lobe. Roughness 0 is clamped here.
pub const MIN_ALPHA: f32 = 1e-3;

/// An isotropic GGX distribution of microfacet normals with roughness parameter α.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ggx {
    /// α (the glTF convention: roughness²), at least [`MIN_ALPHA`].
    pub alpha: f32,
}

impl Ggx {
    /// The distribution for glTF `roughness` r: α = max(r², [`MIN_ALPHA`]).
    pub fn from_roughness(roughness: f32) -> Ggx {
        Ggx { alpha: (roughness * roughness).max(MIN_ALPHA) }
    }

    /// D(h): the density of microfacet normals per unit solid angle (normalised so that
    /// ∫ D(h) cos θ_h dω_h = 1); 0 below the surface.
    #[inline]
    pub fn d(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let a2 = self.alpha * self.alpha;
        let t = (h.x * h.x + h.y * h.y) / a2 + h.z * h.z;
        1.0 / (PI * a2 * t * t)
    }

    /// Smith's Λ(w) for GGX (depends on |tan θ| only, so on either side of the surface).
    #[inline]
    pub fn lambda(&self, w: Vec3) -> f32 {
        let z2 = w.z * w.z;
        if z2 == 0.0 {
            return f32::INFINITY;
        }
        let a2_tan2 = self.alpha * self.alpha * (w.x * w.x + w.y * w.y) / z2;
        0.5 * ((1.0 + a2_tan2).sqrt() - 1.0)
    }

    /// The masking function G1(w) = 1 / (1 + Λ(w)), in [0, 1].
    #[inline]
    pub fn g1(&self, w: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(w))
    }

    /// The height-correlated masking-shadowing function G2(wo, wi) = 1 / (1 + Λ(wo) + Λ(wi)).
    #[inline]
    pub fn g2(&self, wo: Vec3, wi: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
    }

    /// D_wo(h) = G1(wo)·max(0, wo·h)·D(h)/wo.z: the pdf per unit solid angle of `h` drawn by
    /// [`Ggx::sample_visible`] for `wo` (wo.z > 0).
    #[inline]
    pub fn visible_pdf(&self, wo: Vec3, h: Vec3) -> f32 {
        let cos = wo.dot(h);
        if cos <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        self.g1(wo) * cos * self.d(h) / wo.z
    }

    /// A microfacet normal drawn from the normals visible from `wo` (wo.z > 0), with pdf
    /// [`Ggx::visible_pdf`] (Heitz 2018, listing 1).
    pub fn sample_visible(&self, wo: Vec3, u: [f32; 2]) -> Vec3 {
        let a = self.alpha;
        // Stretch the view direction to the hemisphere configuration (α = 1).
        let vh = vec3(a * wo.x, a * wo.y, wo.z).normalize();
        // An orthonormal basis around it (any tangent when it is the pole).
        let len2 = vh.x * vh.x + vh.y * vh.y;
        let t1 = if len2 > 0.0 { vec3(-vh.y, vh.x, 0.0) / len2.sqrt() } else { vec3(1.0, 0.0, 0.0) };
        let t2 = vh.cross(t1);
        // A uniform point on the projected hemisphere: a disc whose far half is squashed.
        let r = u[0].sqrt();
        let phi = 2.0 * PI * u[1];
        let p1 = r * phi.cos();
        let s = 0.5 * (1.0 + vh.z);
        let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
        // Lift it onto the hemisphere, then unstretch the normal.
        let nh = t1 * p1 + t2 * p2 + vh * (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
        vec3(a * nh.x, a * nh.y, nh.z.max(0.0)).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit direction at (cos θ, φ).
    fn dir(cos_theta: f64, phi: f64) -> Vec3 {
        let s = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        vec3((s * phi.cos()) as f32, (s * phi.sin()) as f32, cos_theta as f32)
    }

    /// ∫ g dω over the upper hemisphere by the midpoint rule in (u, φ) with cos θ = 1 − u^k
    /// (k > 1 crowds the points toward the pole, where a sharp D lives).
    fn hemisphere_integral(n: usize, k: f64, g: impl Fn(Vec3) -> f64) -> f64 {
        let mut sum = 0.0;
        for i in 0..n {
            let u = (i as f64 + 0.5) / n as f64;
            let cos_theta = 1.0 - u.powf(k);
            let jacobian = k * u.powf(k - 1.0); // d(cos θ)/du
            for j in 0..n {
                let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / n as f64;
                sum += g(dir(cos_theta, phi)) * jacobian;
            }
        }
        sum * 2.0 * std::f64::consts::PI / (n * n) as f64
    }

    #[test]
    fn d_is_normalised_over_projected_area() {
        // ∫ D(h) cos θ_h dω_h = 1 for every α (the microsurface projects onto the macrosurface).
        for alpha in [0.02f32, 0.1, 0.3, 0.7, 1.0] {
            let ggx = Ggx { alpha };
            let k = if alpha < 0.05 { 6.0 } else { 2.0 };
            let integral = hemisphere_integral(800, k, |h| ggx.d(h) as f64 * h.z as f64);
            assert!((integral - 1.0).abs() < 2e-3, "α = {alpha}: ∫ D cos = {integral}");
        }
    }

    #[test]
    fn visible_normal_pdf_integrates_to_one() {
        // ∫ D_wo(h) dω_h = 1: the projected area of the visible microfacets equals that of the
        // macrosurface, G1(wo)·∫ max(0, wo·h) D(h) dω = wo.z.
        for alpha in [0.05f32, 0.3, 1.0] {
            let ggx = Ggx { alpha };
            for theta in [0.0f32, 40.0, 80.0] {
                let t = theta.to_radians();
                let wo = vec3(t.sin(), 0.0, t.cos());
                let k = if alpha < 0.1 { 5.0 } else { 2.0 };
                let integral = hemisphere_integral(800, k, |h| ggx.visible_pdf(wo, h) as f64);
                assert!((integral - 1.0).abs() < 3e-3, "α = {alpha}, θo = {theta}: ∫ D_wo = {integral}");
            }
        }
    }

    #[test]
    fn masking_is_a_fraction_and_the_closed_forms_hold() {
        let ggx = Ggx { alpha: 0.5 };
        for deg in 0..90 {
            let t = (deg as f32).to_radians();
            let w = vec3(t.sin(), 0.0, t.cos());
            let g1 = ggx.g1(w);
            assert!((0.0..=1.0).contains(&g1), "G1 = {g1} at {deg}°");
            // Λ = (√(1 + α² tan²θ) − 1)/2 written with θ directly.
            let lambda = 0.5 * ((1.0 + 0.25 * t.tan().powi(2)).sqrt() - 1.0);
            assert!((ggx.lambda(w) - lambda).abs() < 1e-5 * (1.0 + lambda), "Λ at {deg}°");
            // Height-correlated G2 lies between the uncorrelated product and the smaller G1.
            let wi = vec3(-0.3f32.sin(), 0.0, 0.3f32.cos());
            let g2 = ggx.g2(w, wi);
            assert!(g2 >= g1 * ggx.g1(wi) - 1e-6 && g2 <= g1.min(ggx.g1(wi)) + 1e-6);
        }
        assert_eq!(ggx.g1(vec3(0.0, 0.0, 1.0)), 1.0, "no masking at normal incidence");
        // D at the pole is 1/(πα²).
        assert!((ggx.d(vec3(0.0, 0.0, 1.0)) - 1.0 / (PI * 0.25)).abs() < 1e-5);
    }

    #[test]
    fn sampled_visible_normals_face_the_viewer_and_follow_their_pdf() {
        // E[h.z / D_wo(h)] over sampled h = ∫ h.z dω over the support of D_wo (h.z > 0 and
        // wo·h > 0): a sampler that missed part of the support or mis-weighted it fails this.
        // 200 000 samples; |mean − quadrature| < 4 SE (+ the quadrature's own error).
        let ggx = Ggx { alpha: 0.6 };
        let t = 50f32.to_radians();
        let wo = vec3(t.sin(), 0.0, t.cos());
        let n = 200_000;
        let mut sum = 0.0f64;
        let mut sum2 = 0.0f64;
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for _ in 0..n {
            let h = ggx.sample_visible(wo, [next(), next()]);
            assert!(h.z >= 0.0 && wo.dot(h) >= -1e-6, "{h:?}");
            assert!((h.length() - 1.0).abs() < 1e-5);
            let v = h.z as f64 / ggx.visible_pdf(wo, h) as f64;
            sum += v;
            sum2 += v * v;
        }
        let mean = sum / n as f64;
        let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
        let expected = hemisphere_integral(600, 1.0, |h| if wo.dot(h) > 0.0 { h.z as f64 } else { 0.0 });
        assert!((mean - expected).abs() < 4.0 * se + 2e-3, "{mean} ± {se} vs {expected}");
    }
}
