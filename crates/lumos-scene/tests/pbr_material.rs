//! The `pbr` material (glTF 2.0 metallic-roughness) in the three integrators: the units of a
//! light on a flat quad against the BRDF written out here, the ambient term, the
//! metallic-roughness texture, agreement of `local`, `whitted` and `path` under one light, and a
//! white furnace with `path`.
//!
//! Deterministic cases (directional light, orthographic camera: every pixel sees the same
//! geometry) are exact up to float rounding (10⁻⁵ relative). Monte Carlo cases run K = 8
//! independent seeds and allow 5 standard errors (t with 7 dof: two-sided p ≈ 0.002).

mod common;

use common::{render_json, seeded_mean};
use serde_json::{json, Value};

const PI: f64 = std::f64::consts::PI;

/// A floor quad (y = 0, normal +y) seen from straight above by an orthographic camera.
fn floor_scene(material: Value, lights: Value, integrator: &str) -> Value {
    json!({
        "film": {"width": 4, "height": 4},
        "camera": {"type": "orthographic", "position": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 1},
        "render": {"integrator": integrator, "spp": 1},
        "lights": lights,
        "objects": [{"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": material}]
    })
}

/// The glTF BRDF times cos θi for a viewer on the normal (wo = n) and light at θi, in f64:
/// (1−m)·c/π·cos θi + D(h)·G2·F/(4 cos θo), h halfway (θh = θi/2), F Schlick at wo·h.
fn brdf_cos(c: f64, m: f64, roughness: f64, theta_i: f64) -> f64 {
    let a2 = (roughness * roughness).powi(2);
    let th = theta_i / 2.0;
    let d = a2 / (PI * ((th.cos().powi(2)) * (a2 - 1.0) + 1.0).powi(2));
    let lambda_i = 0.5 * ((1.0 + a2 * theta_i.tan().powi(2)).sqrt() - 1.0);
    let g2 = 1.0 / (1.0 + lambda_i);
    let f0 = 0.04 * (1.0 - m) + c * m;
    let f = f0 + (1.0 - f0) * (1.0 - th.cos()).powi(5);
    (1.0 - m) * c / PI * theta_i.cos() + d * g2 * f / 4.0
}

#[test]
fn a_directional_light_shows_pi_i_times_the_brdf_in_every_integrator() {
    // Light at 60° from the normal, intensity I = 2: irradiance π·I·cos θi (docs/scene-format.md "Units"),
    // so the radiance is π·I·f·cos θi. For the Lambert share that is (1−m)·c·cos θi·I.
    let (c, m, r, intensity) = (0.6, 0.3, 0.4, 2.0);
    let t = 60f64.to_radians();
    let light = json!([{"type": "directional", "direction": [-t.sin(), -t.cos(), 0], "intensity": intensity}]);
    let material = json!({"type": "pbr", "base_color": c, "metallic": m, "roughness": r});
    let expected = PI * intensity * brdf_cos(c, m, r, t);
    for integrator in ["local", "whitted", "path"] {
        let out = render_json(&floor_scene(material.clone(), light.clone(), integrator), 0, false);
        for p in &out.beauty {
            assert!((p.r as f64 - expected).abs() < 1e-5 * expected, "{integrator}: {} vs {expected}", p.r);
        }
    }
}

#[test]
fn the_ambient_term_is_the_diffuse_colour() {
    // K_A = c·(1 − m)·(1 − t): the ambient light reaches the diffuse colour only, as in three.js.
    let lights = json!([{"type": "ambient", "intensity": 0.5}]);
    for (m, t) in [(0.0, 0.0), (0.25, 0.0), (0.0, 0.6), (1.0, 0.0)] {
        let material = json!({"type": "pbr", "base_color": [0.8, 0.4, 0.2], "metallic": m, "transmission": t});
        let out = render_json(&floor_scene(material, lights.clone(), "local"), 0, false);
        let k = (1.0 - m) * (1.0 - t) * 0.5;
        let p = out.beauty[0];
        for (got, c) in [(p.r, 0.8), (p.g, 0.4), (p.b, 0.2)] {
            assert!((got as f64 - c * k).abs() < 1e-6, "m {m} t {t}: {p:?}");
        }
    }
}

fn sphere_scene(material: &Value, light: &Value, integrator: &str, spp: u64) -> Value {
    json!({
        "film": {"width": 32, "height": 24},
        "camera": {"type": "perspective", "position": [0, 0.5, 4], "look_at": [0, 0, 0], "fov": 40},
        "render": {"spp": spp, "integrator": integrator, "light_samples": 1},
        "lights": [light],
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": material}]
    })
}

fn materials() -> Vec<Value> {
    vec![
        json!({"type": "pbr"}),
        json!({"type": "pbr", "base_color": [0.9, 0.6, 0.2], "metallic": 1, "roughness": 0.3}),
        json!({"type": "pbr", "base_color": [0.2, 0.3, 0.8], "metallic": 0.5, "roughness": 0.8}),
        json!({"type": "pbr", "base_color": 0.9, "metallic": 1, "roughness": 0}),
    ]
}

#[test]
fn local_whitted_and_path_agree_under_one_light() {
    // One light, one convex sphere, a black background: all light is direct. Next-event
    // estimation of a punctual light is exact in `path`, and nothing on a lone sphere shadows a
    // lit point in `whitted`, so the images agree up to rounding.
    for material in materials() {
        for light in [json!({"type": "directional", "direction": [-1, -2, -1], "intensity": 1.5}), json!({"type": "point", "position": [2, 3, 2], "intensity": 8})] {
            let local = render_json(&sphere_scene(&material, &light, "local", 2), 3, false);
            // (The near-mirror shows a point light as a highlight smaller than a pixel.)
            let lit = local.beauty.iter().filter(|c| c.max_channel() > 0.02).count();
            assert!(lit > 40 || material["roughness"] == 0, "{material} under {light} lights the sphere: {lit} pixels");
            for other in ["whitted", "path"] {
                let o = render_json(&sphere_scene(&material, &light, other, 2), 3, false);
                for (a, b) in local.beauty.iter().zip(&o.beauty) {
                    assert!((*a - *b).map(f32::abs).max_channel() <= 1e-5 * a.max_channel().max(1.0), "{material}, {light}, {other}: {a:?} vs {b:?}");
                }
            }
        }
    }
    // An area light: `local` and `path` (MIS of light and BSDF sampling) estimate the same
    // integral; the means agree within 5 standard errors of their difference. (Not the near-mirror:
    // light sampling alone, as in `local`, almost never finds its lobe, and its rare huge samples
    // make the standard error meaningless; `path` finds the light by BSDF sampling there.)
    let light = json!({"type": "area", "radiance": 6, "shape": {"shape": "quad", "origin": [0.5, 2.5, 0.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}});
    for material in &materials()[..3] {
        let (ml, sl) = seeded_mean(&sphere_scene(material, &light, "local", 8), 8, 500);
        let (mp, sp) = seeded_mean(&sphere_scene(material, &light, "path", 8), 8, 500);
        assert!((ml - mp).abs() < 5.0 * (sl * sl + sp * sp).sqrt(), "{material}: local {ml} ± {sl} vs path {mp} ± {sp}");
    }
}

#[test]
fn a_white_furnace_never_brightens_pbr_spheres() {
    // Under a uniform background of radiance 1 a sphere of albedo ≤ 1 shows at most 1; the
    // single-scattering microfacet lobes lose some energy (docs/pbr.md), so a rough metal and rough
    // glass show a little less. Mean over the sphere's disc (filling the orthographic view).
    let cases = [
        ("white metal r=0.5", json!({"type": "pbr", "base_color": 1, "metallic": 1, "roughness": 0.5}), 0.85),
        ("clear rough glass", json!({"type": "pbr", "base_color": 1, "transmission": 1, "roughness": 0.3}), 0.85),
        ("smooth metal", json!({"type": "pbr", "base_color": 1, "metallic": 1, "roughness": 0}), 0.99),
    ];
    for (name, material, lower) in cases {
        let scene = json!({
            "film": {"width": 8, "height": 8},
            "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 1.2},
            "render": {"integrator": "path", "spp": 16, "max_depth": -1},
            "background": 1,
            "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": material}]
        });
        let (mean, se) = seeded_mean(&scene, 8, 700);
        eprintln!("{name}: {mean:.4} ± {se:.4}");
        assert!(mean < 1.0 + 5.0 * se + 1e-4, "{name}: {mean} ± {se} brightens");
        assert!(mean > lower, "{name}: {mean} ± {se} below {lower}");
    }
}

#[test]
fn the_metallic_roughness_texture_scales_the_factors() {
    // glTF: G multiplies roughness, B multiplies metallic. Each textured material renders exactly
    // as the plain one with the products as factors.
    let t = 50f64.to_radians();
    let light = json!([{"type": "directional", "direction": [-t.sin(), -t.cos(), 0], "intensity": 1.5}]);
    let pairs = [
        (json!({"type": "pbr", "base_color": 0.6, "metallic": 1, "roughness": 0.4, "metallic_roughness": [0.7, 1, 0]}), json!({"type": "pbr", "base_color": 0.6, "metallic": 0, "roughness": 0.4})),
        (json!({"type": "pbr", "base_color": 0.6, "metallic": 1, "roughness": 0.8, "metallic_roughness": [0, 0.5, 1]}), json!({"type": "pbr", "base_color": 0.6, "metallic": 1, "roughness": 0.4})),
        (json!({"type": "pbr", "base_color": 0.6, "metallic": 0.8, "roughness": 0.6, "metallic_roughness": {"checker": {"even": [0, 0.5, 0.5], "odd": [0, 0.5, 0.5]}}}), json!({"type": "pbr", "base_color": 0.6, "metallic": 0.4, "roughness": 0.3})),
    ];
    for (textured, plain) in pairs {
        let a = render_json(&floor_scene(textured.clone(), light.clone(), "local"), 0, false);
        let b = render_json(&floor_scene(plain, light.clone(), "local"), 0, false);
        for (x, y) in a.beauty.iter().zip(&b.beauty) {
            assert!((*x - *y).map(f32::abs).max_channel() <= 1e-6 * y.max_channel().max(1.0), "{textured}: {x:?} vs {y:?}");
        }
        assert!(a.beauty[0].r > 0.01);
    }
}
