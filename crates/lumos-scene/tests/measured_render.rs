//! The `measured` material against the analytic BRDFs its MERL tables were written from (a
//! Lambertian, `pbr` plastic and metal lobes), each table written as a file by the writer and
//! read back by the reader:
//!   - `eval` equals the analytic BRDF within the trilinear interpolation error, bounded at each
//!     direction from the analytic BRDF's own second differences over one bin;
//!   - `local` (and `whitted`) images equal the analytic material's pixel by pixel: the same
//!     camera samples see the same directions, so only the interpolation differs;
//!   - `path` images (MIS of the tabulated sampling with light sampling) equal the closed form
//!     of a Lambertian in a white furnace and the analytic material's image in the mean, in RGB
//!     and in spectral mode.
//!
//! Monte Carlo comparisons are of means over N ≥ 1000 pixels: SE = their standard deviation / √N,
//! and 5 SE (two-sided p ≈ 6·10⁻⁷ under a normal law) is added to the stated tolerance.

mod common;

use lumos_core::bsdf::measured::{from_half_difference, half_difference};
use lumos_core::bsdf::{Bsdf, Material};
use lumos_core::math::{vec3, Vec3};
use lumos_core::render::RenderOutput;
use lumos_core::sampler::Sampler;
use lumos_core::spectrum::Wavelengths;
use lumos_scene::{load_str, merl, LoadedScene, Overrides};
use serde_json::{json, Value};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// The analytic materials: (file name, material).
fn analytic() -> Vec<(&'static str, Value)> {
    vec![
        ("lambert", json!({"type": "diffuse", "reflectance": [0.7, 0.5, 0.3]})),
        ("plastic", json!({"type": "pbr", "base_color": [0.6, 0.2, 0.1], "roughness": 0.3})),
        ("metal", json!({"type": "pbr", "base_color": [0.9, 0.7, 0.4], "metallic": 1, "roughness": 0.5})),
    ]
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lumos-measured-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The built material of a description.
fn material(m: &Value) -> Material {
    let scene = json!({
        "film": {"width": 2, "height": 2},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 1},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": m}]
    });
    load_str(&scene.to_string(), None, Path::new("."), &Overrides::default()).unwrap_or_else(|e| panic!("{e}")).scene.materials[0].clone()
}

/// Writes the MERL file `dir/<name>.binary` of `m`'s BRDF; returns its name.
fn write_merl(dir: &Path, name: &str, m: &Value) -> String {
    let file = format!("{name}.binary");
    std::fs::write(dir.join(&file), merl::to_bytes(&merl::tabulate(&material(m)))).unwrap();
    file
}

/// f(wo, wi) of a material in RGB (eval / cos θi).
fn brdf(m: &Material, wo: Vec3, wi: Vec3) -> [f64; 3] {
    let f = m.eval([0.0; 2], &Wavelengths::RGB, wo, wi, true);
    [0, 1, 2].map(|c| f.0[c] as f64 / wi.z as f64)
}

/// The bin coordinates (x_h, x_d, x_p) of a MERL table at angles (θ_h, θ_d, φ_d), centres at
/// integers, and back.
fn coords(a: [f64; 3]) -> [f64; 3] {
    let phi = if a[2] < 0.0 { a[2] + PI } else { a[2] };
    [(a[0] / (PI / 2.0)).sqrt() * 90.0 - 0.5, a[1] / (PI / 2.0) * 90.0 - 0.5, phi / PI * 180.0 - 0.5]
}
fn angles(x: [f64; 3]) -> [f64; 3] {
    let u = (x[0] + 0.5) / 90.0;
    [PI / 2.0 * u * u, PI / 2.0 * (x[1] + 0.5) / 90.0, PI * (x[2] + 0.5) / 180.0]
}

#[test]
fn eval_equals_the_analytic_brdf_within_the_interpolation_error() {
    // Linear interpolation between nodes a bin apart errs by at most max|g''|/8 on each axis (g
    // the BRDF as a function of the bin coordinate); g'' is estimated by the second difference
    // at the two nodes around the point, and the bound is the sum over the three axes × 1.5
    // (for the variation of g'' inside the cell and the mixed terms) + 10⁻⁵·f for f32 rounding.
    // A half-bin slip of the indexing errs by |g'|/2, far above it. Directions: 2000 random
    // pairs with θ ≤ 75° (the grazing bins are tested by the renders).
    let dir = temp_dir("eval");
    let mut s = Sampler::new(4, 0, 0, 0, 1);
    for (name, desc) in analytic() {
        let exact = material(&desc);
        let file = write_merl(&dir, name, &desc);
        let read = material(&json!({"type": "measured", "file": dir.join(file).to_str().unwrap()}));
        let Bsdf::Measured(m) = &read.bsdf else { panic!() };
        let g = |x: [f64; 3]| {
            let [th, td, pd] = angles(x);
            let (wi, wo) = from_half_difference(th.abs(), td, pd);
            let v = |w: [f64; 3]| vec3(w[0] as f32, w[1] as f32, w[2] as f32);
            brdf(&exact, v(wo), v(wi))
        };
        let (mut worst_rel, mut worst_bound) = (0.0f64, 0.0f64);
        for _ in 0..2000 {
            let dir_at = |u: [f32; 2]| {
                let (t, p) = ((u[0] * 75.0).to_radians(), u[1] * 2.0 * std::f32::consts::PI);
                vec3(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
            };
            let (wo, wi) = (dir_at(s.next_2d()), dir_at(s.next_2d()));
            let got = m.brdf(wo, wi).to_array();
            let want = brdf(&exact, wo, wi);
            let x = coords(half_difference(wo, wi).unwrap().map(|v| v as f64));
            for c in 0..3 {
                let mut bound = 0.0;
                for axis in 0..3 {
                    let node = x[axis].floor();
                    let second = |n: f64| {
                        let at = |d: f64| {
                            let mut y = x;
                            y[axis] = n + d;
                            g(y)[c]
                        };
                        (at(1.0) - 2.0 * at(0.0) + at(-1.0)).abs()
                    };
                    bound += second(node).max(second(node + 1.0)) / 8.0;
                }
                let bound = 1.5 * bound + 1e-5 * want[c] + 1e-7;
                let err = (got[c] as f64 - want[c]).abs();
                assert!(err <= bound, "{name} channel {c}, wo {wo:?} wi {wi:?}: measured {} vs analytic {} (bound {bound})", got[c], want[c]);
                worst_rel = worst_rel.max(err / want[c].max(1e-3));
                worst_bound = worst_bound.max(bound / want[c].max(1e-3));
            }
        }
        eprintln!("{name}: largest relative error {worst_rel:.2e} (largest bound {worst_bound:.2e})");
        if name == "lambert" {
            assert!(worst_rel < 1e-5, "a constant table is exact: {worst_rel}");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// A unit sphere seen head-on by an orthographic camera (view 2.2 wide), lit by `lights` over
/// `background`.
fn sphere_scene(material: &Value, integrator: &str, spp: u64, lights: Value, background: f64, max_depth: i64) -> Value {
    json!({
        "film": {"width": 64, "height": 64},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2.2},
        "render": {"integrator": integrator, "spp": spp, "max_depth": max_depth, "light_samples": 4},
        "background": background,
        "lights": lights,
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": material}]
    })
}

fn load(scene: &Value, base: &Path, spectral: bool) -> LoadedScene {
    let overrides = Overrides { spectral: Some(spectral), ..Default::default() };
    load_str(&scene.to_string(), None, base, &overrides).unwrap_or_else(|e| panic!("{e}"))
}

fn render(scene: &Value, base: &Path, spectral: bool) -> RenderOutput {
    common::render_loaded(&load(scene, base, spectral), false)
}

/// Pixels whose centre lies within 0.95 of the sphere's centre in the image (no silhouette).
fn inside(out: &RenderOutput) -> Vec<usize> {
    (0..out.beauty.len())
        .filter(|&i| {
            let (x, y) = ((i % out.width) as f64 + 0.5, (i / out.width) as f64 + 0.5);
            let (px, py) = ((x / out.width as f64 - 0.5) * 2.2, (y / out.height as f64 - 0.5) * 2.2);
            px * px + py * py < 0.95 * 0.95
        })
        .collect()
}

/// Mean and SE of channel `c` over `pixels`.
fn mean_se(out: &RenderOutput, pixels: &[usize], c: usize) -> (f64, f64) {
    let v: Vec<f64> = pixels.iter().map(|&i| out.beauty[i].to_array()[c] as f64).collect();
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / ((n - 1.0) * n)).sqrt())
}

#[test]
fn local_and_whitted_images_equal_the_analytic_material_pixel_by_pixel() {
    // One point light, nothing to occlude: `local` and `whitted` see the same directions at the
    // same camera samples for both materials, so the images differ only by the interpolation.
    // Lambertian: exact up to float rounding (10⁻⁵). Lobes: each pixel within 3 % of the
    // analytic one (+ 0.1 % of the brightest pixel, for the silhouette where the view is
    // grazing), the image mean within 0.5 %.
    let dir = temp_dir("local");
    let light = json!([{"type": "point", "position": [2, 3, 4], "intensity": 8}]);
    for (name, desc) in analytic() {
        let file = write_merl(&dir, name, &desc);
        let measured = json!({"type": "measured", "file": file});
        let a = render(&sphere_scene(&desc, "local", 4, light.clone(), 0.0, 5), &dir, false);
        let b = render(&sphere_scene(&measured, "local", 4, light.clone(), 0.0, 5), &dir, false);
        let w = render(&sphere_scene(&measured, "whitted", 4, light.clone(), 0.0, 5), &dir, false);
        assert_eq!(b.beauty, w.beauty, "{name}: whitted equals local where nothing occludes");
        let peak = a.beauty.iter().map(|c| c.max_channel()).fold(0.0f32, f32::max) as f64;
        let (mut worst, mut sum_a, mut sum_b) = (0.0f64, [0.0f64; 3], [0.0f64; 3]);
        for (pa, pb) in a.beauty.iter().zip(&b.beauty) {
            for c in 0..3 {
                let (x, y) = (pa.to_array()[c] as f64, pb.to_array()[c] as f64);
                let tol = if name == "lambert" { 1e-5 * x + 1e-7 } else { 0.03 * x + 1e-3 * peak };
                assert!((x - y).abs() <= tol, "{name} channel {c}: analytic {x} vs measured {y}");
                worst = worst.max((x - y).abs() / x.max(1e-2 * peak));
                sum_a[c] += x;
                sum_b[c] += y;
            }
        }
        for c in 0..3 {
            assert!((sum_a[c] - sum_b[c]).abs() <= 0.005 * sum_a[c], "{name} channel {c}: image sums {} vs {}", sum_a[c], sum_b[c]);
        }
        eprintln!("{name}: local, largest relative pixel difference {worst:.2e}, image means {:?} vs {:?}", sum_a.map(|s| s / 4096.0), sum_b.map(|s| s / 4096.0));
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_lambertian_table_in_a_white_furnace_shows_its_albedo() {
    // Under a uniform white background, one bounce: L = ∫ ρ/π·cos θi dωi = ρ at every pixel,
    // with the background sampled uniformly and the BSDF by its tabulated lobe, MIS-weighted.
    // RGB mode: ρ within 5 SE; spectral mode: within 0.5 % (the upsampling's round trip) + 5 SE.
    let dir = temp_dir("furnace");
    let (name, desc) = analytic().swap_remove(0);
    let file = write_merl(&dir, name, &desc);
    let scene = sphere_scene(&json!({"type": "measured", "file": file}), "path", 16, json!([]), 1.0, 1);
    for spectral in [false, true] {
        let out = render(&scene, &dir, spectral);
        let pixels = inside(&out);
        assert!(pixels.len() > 2000, "{} pixels", pixels.len());
        for (c, rho) in [0.7, 0.5, 0.3].into_iter().enumerate() {
            let (m, se) = mean_se(&out, &pixels, c);
            let tol = if spectral { 0.005 * rho } else { 0.0 } + 5.0 * se;
            eprintln!("furnace, spectral {spectral}, channel {c}: {m:.5} ± {se:.5} (ρ {rho})");
            assert!((m - rho).abs() <= tol, "spectral {spectral}, channel {c}: {m} ± {se} vs ρ = {rho}");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn path_images_equal_the_analytic_material_in_the_mean() {
    // The sphere on a floor under a quad light and a dim sky, seen from above the floor by an
    // orthographic camera, three bounces: NEE with MIS against the tabulated sampling, and
    // indirect light off the floor. The mean over the sphere's pixels, over K = 8 seeds: the
    // measured material's is the analytic one's within 0.3 % (the furnace test,
    // crates/lumos-core/tests/measured_furnace.rs, finds the tabulated albedo of lobes this rough
    // within 0.05 % of the analytic one up to θo = 60° and 0.3 % at 80°) + 5 SE of the
    // difference (SE across the seeds); in spectral mode the measured image is its RGB image
    // within 1 % (twice the upsampling's round-trip error) + 5 SE.
    let dir = temp_dir("path");
    for (name, desc) in analytic() {
        let file = write_merl(&dir, name, &desc);
        let scene = |m: &Value| {
            let mut s = sphere_scene(m, "path", 16, json!([]), 0.2, 3);
            s["objects"].as_array_mut().unwrap().extend([
                json!({"shape": "quad", "origin": [-4, -1, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "diffuse", "reflectance": 0.5}}),
                json!({"shape": "quad", "origin": [-1, 4, -1], "edge_u": [2, 0, 0], "edge_v": [0, 0, 2], "material": {"type": "emitter", "radiance": 4}}),
            ]);
            s["camera"]["position"] = json!([0, 2.5, 4]);
            s
        };
        let measured = json!({"type": "measured", "file": file});
        // Per-seed means of the sphere's pixels, per channel.
        let seeded = |m: &Value, spectral: bool| -> Vec<[f64; 3]> {
            (0..8u64)
                .map(|seed| {
                    let mut sc = scene(m);
                    sc["render"]["seed"] = json!(seed);
                    let out = render(&sc, &dir, spectral);
                    let pixels = inside(&out);
                    [0, 1, 2].map(|c| mean_se(&out, &pixels, c).0)
                })
                .collect()
        };
        let (a, b, s) = (seeded(&desc, false), seeded(&measured, false), seeded(&measured, true));
        for c in 0..3 {
            let stats = |v: &[[f64; 3]]| common::mean_and_se(&v.iter().map(|x| x[c]).collect::<Vec<_>>());
            let ((ma, sa), (mb, sb), (ms, ss)) = (stats(&a), stats(&b), stats(&s));
            eprintln!("{name} channel {c}: analytic {ma:.5} ± {sa:.5}, measured {mb:.5} ± {sb:.5}, measured spectral {ms:.5} ± {ss:.5}");
            assert!((ma - mb).abs() <= 0.003 * ma + 5.0 * (sa * sa + sb * sb).sqrt(), "{name} channel {c}: analytic {ma} ± {sa} vs measured {mb} ± {sb}");
            assert!((ms - mb).abs() <= 0.01 * mb + 5.0 * (ss * ss + sb * sb).sqrt(), "{name} channel {c}: RGB {mb} ± {sb} vs spectral {ms} ± {ss}");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}
