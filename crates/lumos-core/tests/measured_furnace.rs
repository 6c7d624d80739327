//! Furnace test of the `measured` material: the directional albedo E(θo) = ∫ f·cos θi dωi of
//! MERL tables (90 × 90 × 180 bins) tabulated from analytic BRDFs, computed twice:
//!   - Monte Carlo through `Material::sample` (the tabulated half-vector lobe mixed with the
//!     cosine lobe): the mean of `weight`, with its standard error;
//!   - deterministic quadrature of `Material::eval` over the half vector, independent of the
//!     library's sampling: with θh = (π/2)·u², φh = 2πv, dωh = sin θh·πu·2π du dv and
//!     dωi = 4(wo·h) dωh, so ∫ f·cos θi dωi = ∫∫ eval(wo, wi(h))·4(wo·h)·sin θh·2π²u du dv, by
//!     the midpoint rule on an n×n grid (fine near the specular peak, as the MERL bins are).
//!
//! The tables: Lambertian ρ = 0.8 (a constant table, E = 0.8 exactly at every angle), white
//! GGX metals (`pbr` metallic 1, base colour 1: F = 1, E < 1 from single scattering) of
//! roughness 0.2 and 0.6, and a `pbr` plastic. Every albedo of these energy-conserving data is
//! ≤ 1, and the tabulated albedo is the analytic one within the tabulation error (trilinear
//! interpolation overshoots a sharp peak a little: up to 0.4 %, 0.8 % at grazing views).
//! `cargo test --release -p lumos-core --test measured_furnace -- --nocapture` prints the table
//! of docs/measured-brdf.md.

#[path = "support/furnace.rs"]
mod furnace;

use lumos_core::bsdf::measured::MERL_DIMS;
use lumos_core::bsdf::{Bsdf, Material, Measured, MeasuredTable, Pbr, Phong};
use lumos_core::math::{vec3, Vec3};
use lumos_core::spectrum::Wavelengths;
use lumos_core::texture::Texture;
use lumos_core::Color;
use std::f64::consts::PI;
use std::sync::Arc;

const VIEW_DEGREES: [f32; 4] = [0.0, 30.0, 60.0, 80.0];
const SAMPLES: usize = 100_000;

fn material(bsdf: Bsdf) -> Material {
    Material { bsdf, emission: None, two_sided: false, normal_map: None }
}

fn pbr(base: f32, metallic: f32, roughness: f32) -> Material {
    material(Bsdf::Pbr(Pbr { base_color: Texture::constant(Color::grey(base)), metallic, roughness, metallic_roughness: None, transmission: 0.0, ior: 1.5.into() }))
}

fn lambert(rho: f32) -> Material {
    let t = |v: f32| Texture::constant(Color::grey(v));
    material(Bsdf::Phong(Phong { ka: t(0.0), kd: t(rho), ks: t(0.0), shininess: 1.0, kr: t(0.0), kt: t(0.0), ior: 1.5.into(), normalized: false }))
}

/// The MERL table of `analytic`'s BRDF at the bin centres, as a `measured` material.
fn measured_of(analytic: &Material) -> Material {
    let table = MeasuredTable::from_fn(MERL_DIMS, |wi, wo| {
        // Bins below the horizon hold the mirrored pair's value (as lumos-scene's `tabulate`).
        let (wi, wo) = (vec3(wi.x, wi.y, wi.z.abs()), vec3(wo.x, wo.y, wo.z.abs()));
        let f = analytic.eval([0.0; 2], &Wavelengths::RGB, wo, wi, true);
        if wi.z > 0.0 { Color::new(f.0[0], f.0[1], f.0[2]) * (1.0 / wi.z) } else { Color::BLACK }
    });
    material(Bsdf::Measured(Arc::new(Measured::new(table))))
}

/// Mean and standard error of `weight` (channel 0) over `SAMPLES` samples.
fn monte_carlo(m: &Material, wo: Vec3) -> (f64, f64) {
    furnace::monte_carlo(m, wo, 17, SAMPLES)
}

/// ∫ eval dωi on an n×n grid with θh = (π/2)·u² (module documentation).
fn quadrature(m: &Material, wo: Vec3, n: usize) -> f64 {
    furnace::half_vector_quadrature(m, wo, n, |u| {
        let (sin_h, cos_h) = (0.5 * PI * u * u).sin_cos();
        (sin_h, cos_h, sin_h * 2.0 * PI * PI * u)
    })
}

#[test]
fn measured_albedo_by_sampling_equals_quadrature_and_stays_below_one() {
    let cases = [("lambertian ρ 0.8", lambert(0.8)), ("white metal r 0.2", pbr(1.0, 1.0, 0.2)), ("white metal r 0.6", pbr(1.0, 1.0, 0.6)), ("plastic 0.5 r 0.3", pbr(0.5, 0.0, 0.3))];
    // 16 Monte Carlo comparisons at α = 0.01 with Šidák's correction: per-test 6.3·10⁻⁴,
    // two-sided |z| < 3.42; the bound used, 4 SE, adds the quadrature error (its change from
    // n = 300 to 600).
    println!("| table | {} |", VIEW_DEGREES.map(|d| format!("θo = {d}°")).join(" | "));
    println!("| --- |{}", " --- |".repeat(VIEW_DEGREES.len()));
    for (name, analytic) in &cases {
        let m = measured_of(analytic);
        let mut cells = Vec::new();
        for &deg in &VIEW_DEGREES {
            let t = deg.to_radians();
            let wo = vec3(t.sin(), 0.0, t.cos());
            let (mc, se) = monte_carlo(&m, wo);
            let (coarse, fine) = (quadrature(&m, wo, 300), quadrature(&m, wo, 600));
            let quad_error = (fine - coarse).abs();
            let exact = quadrature(analytic, wo, 600);
            eprintln!("{name}, θo {deg}°: Monte Carlo {mc:.5} ± {se:.5}, quadrature {fine:.5} (± {quad_error:.1e}), analytic {exact:.5}");
            assert!((mc - fine).abs() < 4.0 * se + quad_error + 1e-5, "{name}, θo {deg}°: Monte Carlo {mc} ± {se} vs quadrature {fine} (± {quad_error})");
            // The data conserve energy; the table keeps their albedo within its interpolation
            // error. Trilinear interpolation of a sharp convex lobe lies above it on the flanks:
            // the white metal of roughness 0.2 (α = 0.04) gains 0.4 % (0.8 % at θo = 80°, where
            // the bins next to the horizon hold the steep 1/cos θi rise of the microfacet BRDF),
            // so the bounds are 0.6 % up to 60° and 1.2 % at 80°, and the albedo stays under
            // 1 + 0.5 %.
            assert!(exact <= 1.0 + 1e-4, "{name}, θo {deg}°: analytic albedo {exact} > 1");
            assert!(fine <= 1.005, "{name}, θo {deg}°: albedo {fine} > 1.005");
            let tol = if deg < 70.0 { 0.006 } else { 0.012 };
            assert!((fine - exact).abs() < tol * exact, "{name}, θo {deg}°: tabulated albedo {fine} vs analytic {exact}");
            cells.push(format!("{fine:.4} ({exact:.4}) ± {se:.4}"));
        }
        if name.starts_with("lambertian") {
            // A constant table is exact: E = ρ = 0.8 within the quadrature error.
            let t = 30f32.to_radians();
            let e = quadrature(&m, vec3(t.sin(), 0.0, t.cos()), 600);
            assert!((e - 0.8).abs() < 1e-4, "lambertian albedo {e}");
        }
        println!("| {name} | {} |", cells.join(" | "));
    }
}
