//! The `path` integrator: furnaces with closed forms, agreement with `local` where the physics
//! is the same, and the Cornell box against Mitsuba 3's converged reference.
//!
//! Monte Carlo cases run K independent seeds and compare the mean with a Student t bound
//! (stated per test); the reference test uses a Šidák correction over its blocks.

mod common;

use common::{cornell_box_against, mean_and_se, reference_dir, render_loaded, seeded_mean};
use lumos_scene::image_io::read_image;
use lumos_scene::{load_file, Overrides};
use serde_json::{json, Value};

#[test]
fn lossless_spheres_vanish_in_a_white_furnace() {
    // Under a uniform background of radiance 1, a sphere that loses no energy is invisible: a
    // white Lambertian sphere, a perfect mirror, clear glass (Fresnel reflection + refraction,
    // the η² factors cancelling in and out), each filling an orthographic view. The normalized
    // Phong lobe conserves energy exactly only at normal incidence (at oblique incidence part of
    // the lobe falls below the horizon), so it is looked at straight on. 8 seeds, < 5 SE.
    let cases = [
        ("diffuse", json!({"type": "diffuse", "reflectance": 1}), 1.0),
        ("mirror", json!({"type": "mirror"}), 1.0),
        ("glass", json!({"type": "dielectric", "ior": 1.5}), 1.0),
        ("normalized phong kd + ks = 1", json!({"type": "phong", "kd": 0.4, "ks": 0.6, "shininess": 30, "normalized": true}), 0.02),
    ];
    for (name, material, view) in cases {
        let scene = json!({
            "film": {"width": 8, "height": 8},
            "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": view},
            "render": {"integrator": "path", "spp": 16, "max_depth": -1},
            "background": 1,
            "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": material}]
        });
        let (mean, se) = seeded_mean(&scene, 8, 500);
        assert!((mean - 1.0).abs() < 5.0 * se + 1e-4, "{name}: {mean} ± {se}");
    }
}

#[test]
fn inside_an_emitting_sphere_radiance_is_le_over_one_minus_albedo() {
    common::emitting_sphere_is_le_over_one_minus_albedo("path", 16);
}

#[test]
fn a_convex_object_under_a_uniform_background_reflects_albedo_times_background() {
    // A diffuse sphere (albedo a) under a uniform environment Le sees only the environment:
    // L = a·Le on the sphere, Le around it. Tests environment sampling with MIS.
    let (le, a) = (0.8, 0.5);
    let scene = json!({
        "film": {"width": 4, "height": 4},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 0.5},
        "render": {"integrator": "path", "spp": 32},
        "background": le,
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": a}}]
    });
    let (mean, se) = seeded_mean(&scene, 8, 500);
    assert!((mean - a * le).abs() < 5.0 * se + 1e-4, "{mean} ± {se}, expected {}", a * le);
    assert!(se < 0.01, "se {se}");
}

fn one_light_scene(light: Value, integrator_name: &str, spp: u64) -> Value {
    json!({
        "film": {"width": 32, "height": 24},
        "camera": {"type": "perspective", "position": [0, 0.5, 4], "look_at": [0, 0, 0], "fov": 40},
        "render": {"spp": spp, "integrator": integrator_name, "light_samples": 1},
        "lights": [light],
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "phong", "kd": [0.6, 0.4, 0.2], "ks": 0.3, "shininess": 20}}]
    })
}

#[test]
fn an_environment_map_lights_a_floor_with_its_cosine_weighted_integral() {
    // A Lambertian floor (kd) under an equirectangular map L(u, v) with a bright spot: the floor
    // shows kd/π·E, E = ∫ L cos θ dω over the upper hemisphere. With texels constant in (φ, θ),
    // E = Σ L_texel·Δφ·(sin²θ₁ − sin²θ₀)/2 exactly over the rows above the horizon (h even).
    let image = common::spotted_sky();
    let (w, h) = (image.width, image.height);
    let dir = std::env::temp_dir().join(format!("lumos-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    lumos_scene::image_io::write_image(&dir.join("sky.pfm"), &image, 0.0).unwrap();
    let kd = 0.7;
    let scene = json!({
        "film": {"width": 4, "height": 4},
        "camera": {"type": "orthographic", "position": [0, 5, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 0.5},
        "render": {"integrator": "path", "spp": 64, "max_depth": 1},
        "background": {"image": "sky.pfm", "rotate": 40},
        "objects": [{"shape": "quad", "origin": [-2, 0, 2], "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": {"type": "diffuse", "reflectance": kd}}]
    });
    std::fs::write(dir.join("scene.json"), scene.to_string()).unwrap();
    let mut e = 0.0f64;
    let pi = std::f64::consts::PI;
    for y in 0..h / 2 {
        let (t0, t1) = (pi * y as f64 / h as f64, pi * (y + 1) as f64 / h as f64);
        for x in 0..w {
            e += image.get(x, y)[0] as f64 * (2.0 * pi / w as f64) * (t1.sin().powi(2) - t0.sin().powi(2)) / 2.0;
        }
    }
    let expected = kd * e / pi;
    let k = 8;
    let means: Vec<f64> = (0..k)
        .map(|s| {
            let o = Overrides { seed: Some(40 + s), ..Default::default() };
            let out = render_loaded(&load_file(&dir.join("scene.json"), &o).unwrap_or_else(|e| panic!("{e}")), false);
            out.beauty.iter().map(|c| c.r as f64).sum::<f64>() / out.beauty.len() as f64
        })
        .collect();
    let (mean, se) = mean_and_se(&means);
    assert!((mean - expected).abs() < 5.0 * se + 1e-4 * expected, "{mean} ± {se}, expected {expected}");
    assert!(se < 0.02 * expected, "importance sampling keeps the noise low: se {se}");
}

#[test]
fn path_equals_local_under_one_light_with_nothing_to_interreflect() {
    // One light, one convex object, black background: the only light is direct. Next-event
    // estimation of a single punctual light is exact, so those images agree up to rounding.
    for light in [
        json!({"type": "point", "position": [2, 3, 2], "intensity": 8}),
        json!({"type": "directional", "direction": [-1, -2, -1], "intensity": 1.5}),
        json!({"type": "spot", "position": [1, 3, 2], "target": [0, 0, 0], "intensity": 9, "cutoff": 25, "falloff_start": 15, "exponent": 1}),
    ] {
        let (l, p) = (common::render_json(&one_light_scene(light.clone(), "local", 2), 3, false), common::render_json(&one_light_scene(light.clone(), "path", 2), 3, false));
        for (a, b) in l.beauty.iter().zip(&p.beauty) {
            assert!((*a - *b).map(f32::abs).max_channel() <= 1e-5 * a.max_channel().max(1.0), "{light}: {a:?} vs {b:?}");
        }
        assert!(l.beauty.iter().any(|c| c.r > 0.05), "{light} lights the sphere");
    }
    // An area light: both estimate the same integral (path with MIS), so the image means agree
    // within 5 standard errors of their difference (8 seeds each).
    let light = json!({"type": "area", "radiance": 6, "shape": {"shape": "quad", "origin": [0.5, 2.5, 0.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}});
    let (ml, sl) = seeded_mean(&one_light_scene(light.clone(), "local", 8), 8, 500);
    let (mp, spath) = seeded_mean(&one_light_scene(light, "path", 8), 8, 500);
    assert!((ml - mp).abs() < 5.0 * (sl * sl + spath * spath).sqrt(), "local {ml} ± {sl} vs path {mp} ± {spath}");
}

#[test]
fn cornell_box_matches_mitsuba_3() {
    cornell_box_against("cornell-box-mitsuba.pfm", "cornell-box-mitsuba-var1024.pfm", false, 16, None);
}

/// Batches of the spectral test: sampling λ adds variance and skew (a pixel's estimate now also
/// depends on which wavelengths it drew), so the batches need more samples than RGB's 16 for
/// their block means to be near enough normal for the t-test.
const SPECTRAL_SPP: u64 = 32;

/// Spectral mode against Mitsuba 3's `llvm_ad_spectral` (the same test, α and bounds as the RGB
/// one; batches of [`SPECTRAL_SPP`]; the reference made by `bench/mitsuba_cornell.py --spectral
/// --make-reference 16`), and by how much spectral and RGB Cornell boxes differ (the
/// inter-reflections multiply spectra).
#[test]
fn cornell_box_in_spectral_mode_matches_mitsuba_3_spectral() {
    let means = cornell_box_against("cornell-box-mitsuba-spectral.pfm", "cornell-box-mitsuba-spectral-var1024.pfm", true, SPECTRAL_SPP, None);
    let dir = reference_dir();
    let channel_means = |f: &str| {
        let r = read_image(&dir.join(f)).unwrap();
        let n = (r.width * r.height) as f64;
        [0, 1, 2].map(|ch| (0..r.width * r.height).map(|i| r.data[3 * i + ch] as f64).sum::<f64>() / n)
    };
    let (rgb, spectral) = (channel_means("cornell-box-mitsuba.pfm"), channel_means("cornell-box-mitsuba-spectral.pfm"));
    for ch in 0..3 {
        eprintln!("channel {ch}: spectral/RGB image mean, Mitsuba {:.4}, lumos {:.4}", spectral[ch] / rgb[ch], means[ch] / rgb[ch]);
    }
}
