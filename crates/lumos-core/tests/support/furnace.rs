//! What the furnace tests share: the directional albedo ∫ f·cos θi dωi of a material for a
//! view `wo`, by Monte Carlo through `Material::sample` and by quadrature of `Material::eval`
//! over the half vector (dωi = 4(wo·h) dωh), each test choosing how the unit square maps to
//! the half vector.

#![allow(dead_code)]

use lumos_core::bsdf::Material;
use lumos_core::math::{vec3, Vec3};
use lumos_core::sampler::Sampler;
use lumos_core::spectrum::Wavelengths;

/// Mean and standard error of `weight` (channel 0) over `samples` samples drawn with `seed` (a
/// failed sample counts 0).
pub fn monte_carlo(m: &Material, wo: Vec3, seed: u64, samples: usize) -> (f64, f64) {
    let mut s = Sampler::new(seed, 0, 0, 0, 1);
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for _ in 0..samples {
        let (ul, u) = (s.next_1d(), s.next_2d());
        let w = m.sample([0.0; 2], &Wavelengths::RGB, wo, true, ul, u).map_or(0.0, |b| b.weight.0[0] as f64);
        sum += w;
        sum2 += w * w;
    }
    let n = samples as f64;
    let mean = sum / n;
    (mean, ((sum2 / n - mean * mean).max(0.0) / (n - 1.0)).sqrt())
}

/// ∫ eval dωi by the midpoint rule on an n×n grid of (u, v): `map(u)` gives (sin θh, cos θh, the
/// measure dωh / (du dv)), φh = 2πv.
pub fn half_vector_quadrature(m: &Material, wo: Vec3, n: usize, map: impl Fn(f64) -> (f64, f64, f64)) -> f64 {
    let mut sum = 0.0;
    for i in 0..n {
        let (sin_h, cos_h, measure) = map((i as f64 + 0.5) / n as f64);
        for j in 0..n {
            let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / n as f64;
            let h = [sin_h * phi.cos(), sin_h * phi.sin(), cos_h];
            let cos_oh = wo.x as f64 * h[0] + wo.y as f64 * h[1] + wo.z as f64 * h[2];
            if cos_oh <= 0.0 {
                continue;
            }
            let wi = vec3((2.0 * cos_oh * h[0] - wo.x as f64) as f32, (2.0 * cos_oh * h[1] - wo.y as f64) as f32, (2.0 * cos_oh * h[2] - wo.z as f64) as f32);
            if wi.z <= 0.0 {
                continue;
            }
            sum += m.eval([0.0; 2], &Wavelengths::RGB, wo, wi, true).0[0] as f64 * 4.0 * cos_oh * measure;
        }
    }
    sum / (n * n) as f64
}
