//! White furnace of the `pbr` material (glTF 2.0 metallic-roughness BRDF): the directional
//! albedo E(θo) = ∫ f·cos θi dωi of a white metal (base colour 1, metallic 1, so F = 1) for
//! roughness 0.05 … 1 and several view angles, computed twice:
//!   - Monte Carlo through `Material::sample` (visible-normal sampling, Heitz 2018): the mean of
//!     `weight`, with its standard error;
//!   - deterministic quadrature of `Material::eval` over the half vector: with the map
//!     tan²θh = α²·u/(1 − u), φ = 2πv from the unit square, whose density is D(h)·cos θh,
//!     ∫ f·cos θi dωi = ∫∫ eval(wo, wi(h))·4(wo·h) / (D(h)·cos θh) du dv (dωi = 4(wo·h)·dωh),
//!     by the midpoint rule on an n×n grid (D written out here, independent of the library).
//!
//! The single-scattering microfacet model loses the light that scatters more than once between
//! facets (Heitz et al. 2016; Kulla & Conty 2017), so E < 1 and it falls with roughness and at
//! grazing views. `cargo test --release -p lumos-core --test pbr_furnace -- --nocapture` prints
//! the table of docs/pbr.md.

#[path = "support/furnace.rs"]
mod furnace;

use lumos_core::bsdf::{Bsdf, Material, Pbr};
use lumos_core::math::{vec3, Vec3};
use lumos_core::texture::Texture;
use lumos_core::Color;

const ROUGHNESS: [f32; 6] = [0.05, 0.1, 0.25, 0.5, 0.75, 1.0];
const VIEW_DEGREES: [f32; 4] = [0.0, 30.0, 60.0, 80.0];
const SAMPLES: usize = 40_000;

fn white_metal(roughness: f32) -> Material {
    Material { bsdf: Bsdf::Pbr(Pbr { base_color: Texture::constant(Color::WHITE), metallic: 1.0, roughness, metallic_roughness: None, transmission: 0.0, ior: 1.5.into() }), emission: None, two_sided: false, normal_map: None }
}

/// Mean and standard error of `weight` over `SAMPLES` samples (a failed sample counts 0).
fn monte_carlo(m: &Material, wo: Vec3) -> (f64, f64) {
    furnace::monte_carlo(m, wo, 9, SAMPLES)
}

/// ∫ eval dωi on an n×n grid with tan²θh = α²·u/(1 − u), of density D(h)·cos θh (module
/// documentation).
fn quadrature(m: &Material, wo: Vec3, alpha: f64, n: usize) -> f64 {
    furnace::half_vector_quadrature(m, wo, n, |u| {
        let tan2 = alpha * alpha * u / (1.0 - u);
        let cos_h = 1.0 / (1.0 + tan2).sqrt();
        let sin_h = (1.0 - cos_h * cos_h).sqrt();
        // D(h) = 1/(π α² cos⁴θh (1 + tan²θh/α²)²).
        let d = 1.0 / (std::f64::consts::PI * alpha * alpha * cos_h.powi(4) * (1.0 + tan2 / (alpha * alpha)).powi(2));
        (sin_h, cos_h, 1.0 / (d * cos_h))
    })
}

#[test]
fn white_metal_loses_only_the_multiple_scattering_energy() {
    // 24 Monte Carlo comparisons at α = 0.01 with Šidák's correction: per-test 4.2·10⁻⁴, two-sided
    // |z| < 3.53; the bound used, 4 SE, adds the quadrature error (its change from n = 200 to 400).
    let mut table = vec![vec![0.0f64; VIEW_DEGREES.len()]; ROUGHNESS.len()];
    for (ri, &r) in ROUGHNESS.iter().enumerate() {
        let m = white_metal(r);
        let alpha = (r as f64 * r as f64).max(lumos_core::bsdf::microfacet::MIN_ALPHA as f64);
        for (vi, &deg) in VIEW_DEGREES.iter().enumerate() {
            let t = deg.to_radians();
            let wo = vec3(t.sin(), 0.0, t.cos());
            let (mc, se) = monte_carlo(&m, wo);
            let (coarse, fine) = (quadrature(&m, wo, alpha, 200), quadrature(&m, wo, alpha, 400));
            let quad_error = (fine - coarse).abs();
            assert!((mc - fine).abs() < 4.0 * se + quad_error + 1e-5, "r {r}, θo {deg}°: Monte Carlo {mc} ± {se} vs quadrature {fine} (± {quad_error})");
            assert!(fine <= 1.0 + 1e-4, "r {r}, θo {deg}°: albedo {fine} > 1");
            table[ri][vi] = fine;
        }
    }
    // Smooth metal reflects (almost) everything; the loss grows with roughness at every angle.
    for (vi, &deg) in VIEW_DEGREES.iter().enumerate() {
        assert!(table[0][vi] > 0.99, "θo {deg}°: r 0.05 albedo {}", table[0][vi]);
        for ri in 1..ROUGHNESS.len() {
            assert!(table[ri][vi] < table[ri - 1][vi] + 1e-4, "θo {deg}°: albedo rises from r {} to r {}", ROUGHNESS[ri - 1], ROUGHNESS[ri]);
        }
    }
    // The size of the loss: a few per cent at r = 0.5 (α = 0.25), and at r = 1 (α = 1) over 30 %
    // at every angle. There D = 1/π is constant, so at normal incidence only the facets within
    // 45° of the normal reflect above the horizon: E(0°) = G·∫_{θh<45°} D cos θh dωh < sin²45° = 1/2.
    assert!((0.9..0.99).contains(&table[3][0]), "r 0.5 normal incidence: {}", table[3][0]);
    assert!(table[5].iter().all(|e| *e < 0.7), "r 1: {:?}", table[5]);
    assert!(table[5][0] < 0.5, "r 1 normal incidence: {}", table[5][0]);
    let header: Vec<String> = VIEW_DEGREES.iter().map(|d| format!("θo = {d}°")).collect();
    println!("| roughness | {} |", header.join(" | "));
    println!("| --- |{}", " --- |".repeat(VIEW_DEGREES.len()));
    for (ri, r) in ROUGHNESS.iter().enumerate() {
        let cells: Vec<String> = table[ri].iter().map(|e| format!("{e:.4}")).collect();
        println!("| {r} | {} |", cells.join(" | "));
    }
}
