//! Chi-square goodness-of-fit of every sampling routine against its pdf, table-driven (after
//! Mitsuba 3's and pbrt's BSDF tests): BSDF `sample` vs `pdf`, and area-light `sample` vs `pdf`.
//!
//! Directions are binned over (cos θ, φ); the expected count of a bin is N·∫pdf over it (24×24
//! midpoint rule inside each bin, 160×160 on the edge of the pdf's support); bins expecting fewer than 5 are merged into one. Each test
//! passes at significance α = 0.01 with Šidák's correction for the number of tests in the table:
//! p > 1 − (1 − α)^(1/tests). Every sample is also checked for `weight == eval/pdf` and
//! `pdf(sample) == sample.pdf`. The `pbr` table covers smooth-ish and rough, metal and
//! dielectric, glass entering and leaving (with total internal reflection), at several θo.
//! The `measured` table covers MERL tables (90 × 90 × 180 bins) tabulated from a Lambertian, `pbr`
//! plastics and metals of several roughnesses and one with missing (zeroed) grazing data.

use lumos_core::bsdf::measured::MERL_DIMS;
use lumos_core::bsdf::{Bsdf, Material, Measured, MeasuredTable, Pbr, Phong};
use lumos_core::light::AreaLight;
use lumos_core::math::{vec3, Ray, Vec3};
use lumos_core::sampler::Sampler;
use lumos_core::shape::{Disc, Mesh, Quad, Shape, Sphere};
use lumos_core::texture::Texture;
use lumos_core::Color;
use lumos_core::spectrum::Wavelengths;

const THETA_BINS: usize = 20;
const PHI_BINS: usize = 40;
const SAMPLES: usize = 200_000;
const ALPHA: f64 = 0.01;

/// ln Γ(x), Lanczos approximation (g = 7, n = 9), accurate to ~1e-15 for x > 0.
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [0.999_999_999_999_809_9, 676.520_368_121_885_1, -1_259.139_216_722_402_8, 771.323_428_777_653_1, -176.615_029_162_140_6, 12.507_343_278_686_905, -0.138_571_095_265_720_12, 9.984_369_578_019_572e-6, 1.505_632_735_149_311_6e-7];
    let x = x - 1.0;
    let t = x + 7.5;
    let s = C[0] + (1..9).map(|i| C[i] / (x + i as f64)).sum::<f64>();
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// Regularized upper incomplete gamma Q(a, x) (Numerical Recipes: series below a + 1, Lentz's
/// continued fraction above): the chi-square survival function is Q(dof/2, χ²/2).
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let ln_prefix = -x + a * x.ln() - ln_gamma(a);
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * ln_prefix.exp()
    } else {
        let tiny = 1e-300;
        let (mut b, mut c, mut d) = (x + 1.0 - a, 1.0 / tiny, 1.0 / (x + 1.0 - a));
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            d = if d.abs() < tiny { tiny } else { d };
            c = b + an / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        ln_prefix.exp() * h
    }
}

/// Unit direction of bin coordinates (cos θ, φ).
fn direction(cos_theta: f64, phi: f64) -> Vec3 {
    let s = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    vec3((s * phi.cos()) as f32, (s * phi.sin()) as f32, cos_theta as f32)
}

fn bin_of(w: Vec3) -> usize {
    let ct = ((w.z as f64 + 1.0) / 2.0 * THETA_BINS as f64).floor().clamp(0.0, THETA_BINS as f64 - 1.0) as usize;
    let mut phi = (w.y as f64).atan2(w.x as f64);
    if phi < 0.0 {
        phi += 2.0 * std::f64::consts::PI;
    }
    let pb = (phi / (2.0 * std::f64::consts::PI) * PHI_BINS as f64).floor().clamp(0.0, PHI_BINS as f64 - 1.0) as usize;
    ct * PHI_BINS + pb
}

/// The p-value of the observed histogram against the pdf integrated over the bins.
fn chi2_p_value(observed: &[f64], pdf: impl Fn(Vec3) -> f64) -> (f64, f64, usize) {
    let (d_cos, d_phi) = (2.0 / THETA_BINS as f64, 2.0 * std::f64::consts::PI / PHI_BINS as f64);
    // Mean of the pdf over bin b on a sub×sub grid, and whether the grid saw both zero and
    // non-zero values (the bin straddles the edge of the pdf's support).
    let integrate = |b: usize, sub: usize| {
        let (ct, pb) = (b / PHI_BINS, b % PHI_BINS);
        let (mut sum, mut zero, mut nonzero) = (0.0, false, false);
        for i in 0..sub {
            for j in 0..sub {
                let c = -1.0 + (ct as f64 + (i as f64 + 0.5) / sub as f64) * d_cos;
                let phi = (pb as f64 + (j as f64 + 0.5) / sub as f64) * d_phi;
                let v = pdf(direction(c, phi));
                sum += v;
                if v > 0.0 { nonzero = true } else { zero = true }
            }
        }
        (sum / (sub * sub) as f64, zero && nonzero)
    };
    let mut expected = vec![0.0; THETA_BINS * PHI_BINS];
    for (b, e) in expected.iter_mut().enumerate() {
        let (mut mean, edge) = integrate(b, 24);
        // Bins on the support's edge, or holding samples the coarse grid saw no pdf for, are
        // integrated finely (this changes accuracy, not the statistic).
        if edge || (mean == 0.0 && observed[b] > 0.0) {
            mean = integrate(b, 160).0;
        }
        // dω = d(cos θ)·dφ.
        *e = mean * d_cos * d_phi * SAMPLES as f64;
    }
    let (mut chi2, mut dof, mut pooled_o, mut pooled_e) = (0.0, 0usize, 0.0, 0.0);
    for (o, e) in observed.iter().zip(&expected) {
        if *e < 5.0 {
            pooled_o += o;
            pooled_e += e;
        } else {
            chi2 += (o - e).powi(2) / e;
            dof += 1;
        }
    }
    if pooled_e > 0.0 {
        chi2 += (pooled_o - pooled_e).powi(2) / pooled_e;
        dof += 1;
    } else if pooled_o > 0.0 {
        // Samples where the pdf says there can be none.
        return (0.0, f64::INFINITY, dof);
    }
    let dof = dof.saturating_sub(1).max(1);
    (gamma_q(dof as f64 / 2.0, chi2 / 2.0), chi2, dof)
}

fn phong(kd: f32, ks: f32, n: f32, normalized: bool) -> Material {
    let t = |v: f32| Texture::constant(Color::grey(v));
    Material { bsdf: Bsdf::Phong(Phong { ka: t(0.0), kd: t(kd), ks: t(ks), shininess: n, kr: t(0.0), kt: t(0.0), ior: 1.5.into(), normalized }), emission: None, two_sided: false, normal_map: None }
}

/// The BSDF table: (name, material, outgoing direction's θ in degrees).
fn bsdf_cases() -> Vec<(&'static str, Material, f32)> {
    vec![
        ("diffuse", phong(0.7, 0.0, 1.0, false), 30.0),
        ("phong n=1", phong(0.0, 0.5, 1.0, false), 40.0),
        ("phong n=20", phong(0.0, 0.5, 20.0, false), 20.0),
        ("phong n=200 grazing", phong(0.0, 0.5, 200.0, false), 75.0),
        ("phong kd+ks n=10", phong(0.4, 0.4, 10.0, false), 50.0),
        ("normalized phong n=50", phong(0.3, 0.6, 50.0, true), 10.0),
        ("normalized phong n=5", phong(0.5, 0.5, 5.0, true), 60.0),
    ]
}

/// The `pbr` table: (name, material, outgoing θ in degrees, `wo` outside the true normal).
fn pbr_cases() -> Vec<(&'static str, Material, f32, bool)> {
    let pbr = |base: [f32; 3], metallic: f32, roughness: f32, transmission: f32| Material {
        bsdf: Bsdf::Pbr(Pbr { base_color: Texture::constant(Color::from_array(base)), metallic, roughness, metallic_roughness: None, transmission, ior: 1.5.into() }),
        emission: None,
        two_sided: false,
        normal_map: None,
    };
    vec![
        ("pbr plastic r=0.5", pbr([0.8, 0.8, 0.8], 0.0, 0.5, 0.0), 30.0, true),
        ("pbr plastic r=0.3 grazing", pbr([0.2, 0.5, 0.8], 0.0, 0.3, 0.0), 80.0, true),
        ("pbr metal r=0.3", pbr([0.9, 0.6, 0.3], 1.0, 0.3, 0.0), 50.0, true),
        ("pbr metal r=1", pbr([1.0, 1.0, 1.0], 1.0, 1.0, 0.0), 70.0, true),
        ("pbr metal r=0.2 oblique", pbr([0.95, 0.95, 0.95], 1.0, 0.2, 0.0), 45.0, true),
        ("pbr metal r=0.35 normal", pbr([0.95, 0.95, 0.95], 1.0, 0.35, 0.0), 0.0, true),
        ("pbr half metal r=0.4", pbr([0.7, 0.7, 0.7], 0.5, 0.4, 0.0), 10.0, true),
        ("pbr glass r=0.4 entering", pbr([1.0, 1.0, 1.0], 0.0, 0.4, 1.0), 40.0, true),
        ("pbr glass r=0.6 leaving", pbr([0.9, 0.9, 0.9], 0.0, 0.6, 1.0), 30.0, false),
        ("pbr glass r=0.3 leaving past critical", pbr([1.0, 1.0, 1.0], 0.0, 0.3, 1.0), 60.0, false),
        ("pbr part glass r=0.5", pbr([0.6, 0.8, 0.6], 0.2, 0.5, 0.5), 65.0, true),
    ]
}

/// A `pbr` material (no transmission).
fn pbr_brdf(base: [f32; 3], metallic: f32, roughness: f32) -> Material {
    Material { bsdf: Bsdf::Pbr(Pbr { base_color: Texture::constant(Color::from_array(base)), metallic, roughness, metallic_roughness: None, transmission: 0.0, ior: 1.5.into() }), emission: None, two_sided: false, normal_map: None }
}

/// A `measured` material whose MERL table holds `analytic`'s BRDF at the bin centres, zero where
/// θ_d > `missing_above` degrees (missing data).
fn measured_of(analytic: &Material, missing_above: f32) -> Material {
    let table = MeasuredTable::from_fn(MERL_DIMS, |wi, wo| {
        let h = (wi + wo).normalize();
        if wi.dot(h).acos().to_degrees() > missing_above {
            return Color::BLACK;
        }
        // Bins below the horizon hold the mirrored pair's value (as lumos-scene's `tabulate`).
        let (wi, wo) = (vec3(wi.x, wi.y, wi.z.abs()), vec3(wo.x, wo.y, wo.z.abs()));
        let f = analytic.eval([0.0; 2], &Wavelengths::RGB, wo, wi, true);
        Color::new(f.0[0], f.0[1], f.0[2]) * (1.0 / wi.z)
    });
    Material { bsdf: Bsdf::Measured(std::sync::Arc::new(Measured::new(table))), emission: None, two_sided: false, normal_map: None }
}

/// The `measured` table: (name, material, outgoing θ in degrees).
fn measured_cases() -> Vec<(&'static str, Material, f32)> {
    let lambert = phong(0.8, 0.0, 1.0, false);
    vec![
        ("measured lambertian", measured_of(&lambert, 90.0), 35.0),
        ("measured plastic r=0.3", measured_of(&pbr_brdf([0.6, 0.2, 0.1], 0.0, 0.3), 90.0), 45.0),
        ("measured plastic r=0.3 grazing", measured_of(&pbr_brdf([0.6, 0.2, 0.1], 0.0, 0.3), 90.0), 82.0),
        ("measured metal r=0.15", measured_of(&pbr_brdf([0.9, 0.7, 0.4], 1.0, 0.15), 90.0), 30.0),
        ("measured metal r=0.5 normal", measured_of(&pbr_brdf([0.95, 0.95, 0.95], 1.0, 0.5), 90.0), 0.0),
        ("measured metal r=0.3 missing θd > 70°", measured_of(&pbr_brdf([0.9, 0.9, 0.9], 1.0, 0.3), 70.0), 60.0),
    ]
}

/// Chi-square test of `m.sample` against `m.pdf` for `wo` at θ, plus `weight == eval/pdf` and
/// `pdf(sample) == sample.pdf` on every sample.
fn check_sampling(name: &str, m: &Material, theta: f32, entering: bool, alpha: f64) {
    let t = theta.to_radians();
    let wo = vec3(t.sin(), 0.0, t.cos());
    let mut counts = vec![0.0; THETA_BINS * PHI_BINS];
    let mut s = Sampler::new(42, 0, 0, 0, 1);
    for _ in 0..SAMPLES {
        let (ul, u) = (s.next_1d(), s.next_2d());
        let Some(bs) = m.sample([0.0; 2], &Wavelengths::RGB, wo, entering, ul, u) else { continue };
        assert!(!bs.delta, "{name}");
        counts[bin_of(bs.wi)] += 1.0;
        let pdf = m.pdf([0.0; 2], &Wavelengths::RGB, wo, bs.wi, entering);
        assert!((pdf - bs.pdf).abs() <= 1e-3 * pdf, "{name}: pdf(sample) {pdf} vs {}", bs.pdf);
        let expected_weight = m.eval([0.0; 2], &Wavelengths::RGB, wo, bs.wi, entering) / pdf;
        assert!((expected_weight - bs.weight).map(f32::abs).max_lane() <= 1e-3 * expected_weight.max_lane().max(1e-6), "{name}: weight");
        let (f, p) = m.eval_pdf([0.0; 2], &Wavelengths::RGB, wo, bs.wi, entering);
        assert!((f - expected_weight * pdf).map(f32::abs).max_lane() <= 1e-5 * f.max_lane().max(1e-6) && (p - pdf).abs() <= 1e-6 * pdf, "{name}: eval_pdf");
    }
    let (p, chi2, dof) = chi2_p_value(&counts, |w| m.pdf([0.0; 2], &Wavelengths::RGB, wo, w, entering) as f64);
    eprintln!("{name}: χ² = {chi2:.1} with {dof} dof, p = {p:.3}");
    assert!(p > alpha, "{name}: χ² = {chi2:.1} with {dof} dof, p = {p:.2e} < {alpha:.2e}");
}

#[test]
fn bsdf_sampling_matches_pdf() {
    let cases = bsdf_cases();
    let alpha = 1.0 - (1.0 - ALPHA).powf(1.0 / cases.len() as f64);
    for (name, m, theta) in cases {
        check_sampling(name, &m, theta, true, alpha);
    }
}

#[test]
fn pbr_sampling_matches_pdf() {
    let cases = pbr_cases();
    let alpha = 1.0 - (1.0 - ALPHA).powf(1.0 / cases.len() as f64);
    for (name, m, theta, entering) in cases {
        check_sampling(name, &m, theta, entering, alpha);
    }
}

#[test]
fn measured_sampling_matches_pdf() {
    let cases = measured_cases();
    let alpha = 1.0 - (1.0 - ALPHA).powf(1.0 / cases.len() as f64);
    for (name, m, theta) in cases {
        check_sampling(name, &m, theta, true, alpha);
    }
}

#[test]
fn the_test_rejects_a_subtly_wrong_pbr_pdf() {
    // The same VNDF samples judged against a pdf that forgets G1(wo) (the classic slip) fail.
    let m = pbr_cases().swap_remove(3).1;
    let Bsdf::Pbr(p) = &m.bsdf else { unreachable!() };
    let ggx = lumos_core::bsdf::microfacet::Ggx::from_roughness(p.roughness);
    let t = 70f32.to_radians();
    let wo = vec3(t.sin(), 0.0, t.cos());
    let mut counts = vec![0.0; THETA_BINS * PHI_BINS];
    let mut s = Sampler::new(5, 0, 0, 0, 1);
    for _ in 0..SAMPLES {
        let (ul, u) = (s.next_1d(), s.next_2d());
        if let Some(bs) = m.sample([0.0; 2], &Wavelengths::RGB, wo, true, ul, u) {
            counts[bin_of(bs.wi)] += 1.0;
        }
    }
    let wrong = |w: Vec3| -> f64 {
        let h = (wo + w).normalize();
        if w.z <= 0.0 || !h.is_finite() {
            return 0.0;
        }
        // D(h)·cos θh / (4 wo·h): normalised, but the distribution of normals, not the visible ones.
        (ggx.d(h) * h.z / (4.0 * wo.dot(h))) as f64
    };
    let (p, _, _) = chi2_p_value(&counts, wrong);
    assert!(p < 1e-10, "p = {p}");
}

fn light_of(shapes: Vec<Shape>, meshes: &[Mesh]) -> AreaLight {
    AreaLight::new(shapes, meshes, Texture::constant(Color::WHITE), true).unwrap()
}

#[test]
fn light_sampling_matches_pdf() {
    // Lights around a reference point at the origin, large in its view so the bins resolve them.
    let tri_mesh = Mesh { positions: vec![vec3(-1.0, -1.0, 0.8), vec3(1.5, -0.5, 0.6), vec3(0.0, 1.2, 1.1), vec3(-1.5, 1.0, 0.4)], indices: vec![[0, 1, 2], [0, 2, 3]], ..Default::default() };
    let meshes = vec![tri_mesh];
    let cases: Vec<(&str, Vec<Shape>)> = vec![
        ("quad", vec![Shape::Quad(Box::new(Quad::new(vec3(-1.0, -0.5, 1.0), vec3(2.0, 0.0, 0.3), vec3(0.0, 1.5, 0.0)).unwrap()))]),
        ("disc", vec![Shape::Disc(Box::new(Disc::new(vec3(0.3, 0.2, 0.8), vec3(0.2, 0.1, -1.0), 0.9).unwrap()))]),
        ("sphere outside", vec![Shape::Sphere(Sphere { center: vec3(0.5, 0.3, 1.5), radius: 0.8 })]),
        ("sphere inside", vec![Shape::Sphere(Sphere { center: vec3(0.1, -0.2, 0.3), radius: 1.0 })]),
        ("two triangles", vec![Shape::Triangle { mesh: 0, index: 0 }, Shape::Triangle { mesh: 0, index: 1 }]),
    ];
    let alpha = 1.0 - (1.0 - ALPHA).powf(1.0 / cases.len() as f64);
    let reference = Vec3::ZERO;
    for (name, shapes) in cases {
        let light = light_of(shapes.clone(), &meshes);
        let mut counts = vec![0.0; THETA_BINS * PHI_BINS];
        let mut s = Sampler::new(7, 0, 0, 0, 1);
        for _ in 0..SAMPLES {
            let (us, u) = (s.next_1d(), s.next_2d());
            let Some(ls) = light.sample(reference, us, u, &meshes, &Wavelengths::RGB) else { continue };
            let wi = (ls.geometry.p - reference).normalize();
            counts[bin_of(wi)] += 1.0;
        }
        // The pdf of a direction: where it meets the light (nearest surface), per solid angle.
        let pdf = |w: Vec3| -> f64 {
            let ray = Ray::new(reference, w);
            let hit = shapes.iter().filter_map(|sh| sh.intersect(&ray, &meshes).map(|(t, params)| (t, sh, params))).min_by(|a, b| a.0.total_cmp(&b.0));
            match hit {
                Some((t, sh, params)) => light.pdf(reference, sh, &sh.geometry(&ray, t, params, &meshes, false)) as f64,
                None => 0.0,
            }
        };
        let (p, chi2, dof) = chi2_p_value(&counts, pdf);
        assert!(p > alpha, "{name}: χ² = {chi2:.1} with {dof} dof, p = {p:.2e} < {alpha:.2e}");
    }
}

#[test]
fn the_test_rejects_a_wrong_pdf() {
    // Cosine-weighted samples judged against the uniform-hemisphere pdf must fail.
    let m = phong(0.7, 0.0, 1.0, false);
    let wo = vec3(0.0, 0.0, 1.0);
    let mut counts = vec![0.0; THETA_BINS * PHI_BINS];
    let mut s = Sampler::new(3, 0, 0, 0, 1);
    for _ in 0..SAMPLES {
        let (ul, u) = (s.next_1d(), s.next_2d());
        if let Some(bs) = m.sample([0.0; 2], &Wavelengths::RGB, wo, true, ul, u) {
            counts[bin_of(bs.wi)] += 1.0;
        }
    }
    let (p, _, _) = chi2_p_value(&counts, |w| if w.z > 0.0 { 1.0 / (2.0 * std::f64::consts::PI) } else { 0.0 });
    assert!(p < 1e-10, "p = {p}");
}

#[test]
fn chi2_survival_function_is_right() {
    // Known values: Q(1/2, 3.84/2) ≈ 0.05 (χ² with 1 dof), Q(5, 18.307/2) ≈ 0.05 (10 dof).
    assert!((gamma_q(0.5, 3.841_459 / 2.0) - 0.05).abs() < 1e-5);
    assert!((gamma_q(5.0, 18.307_04 / 2.0) - 0.05).abs() < 1e-5);
    assert!((gamma_q(50.0, 124.342 / 2.0) - 0.05).abs() < 1e-4);
}

#[test]
fn environment_sampling_matches_pdf() {
    use lumos_core::light::Environment;
    // A small map with a hot spot, a gradient and a black row; bins are coarser than texels.
    let (w, h) = (10usize, 6usize);
    let pixels: Vec<Color> = (0..w * h).map(|i| if i == 2 * w + 3 { Color::grey(30.0) } else if i / w == 4 { Color::BLACK } else { Color::grey(0.2 + (i % w) as f32 * 0.1) }).collect();
    let env = Environment::new(w, h, pixels, 25.0).unwrap();
    let mut counts = vec![0.0; THETA_BINS * PHI_BINS];
    let mut s = Sampler::new(11, 0, 0, 0, 1);
    for _ in 0..SAMPLES {
        if let Some(e) = env.sample(s.next_2d(), &Wavelengths::RGB) {
            counts[bin_of(e.direction)] += 1.0;
        }
    }
    let (p, chi2, dof) = chi2_p_value(&counts, |d| env.pdf(d) as f64);
    assert!(p > ALPHA, "χ² = {chi2:.1} with {dof} dof, p = {p:.2e}");
}
