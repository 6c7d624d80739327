//! The `local` integrator against closed forms (docs/scene-format.md, "Integrators": `local`).
//!
//! Deterministic cases (directional lights seen by an orthographic camera, where every pixel sees
//! the same geometry) are exact up to float rounding. Where a value varies across a pixel, the
//! expected pixel is the mean of the closed form over the pixel footprint (a 32×32 grid), and the
//! tolerance is 5 standard errors of a jittered pixel estimate: 5·σ_pixel/√spp (one-sided
//! probability of a false failure below 3·10⁻⁷ per pixel, even without the gain of stratification).
//! Monte Carlo cases (area lights) use K independent seeds and 5 standard errors of their mean.

mod common;

use common::{render_json as render_value, seeded_mean};
use lumos_core::render::RenderOutput;
use lumos_core::Color;
use serde_json::{json, Value};

const PI: f64 = std::f64::consts::PI;

/// A floor quad (y = 0, normal +y, 8×8 around the origin) seen from straight above by an
/// orthographic camera whose view is `view` units wide, with `lights` and the floor `material`.
fn floor_scene(material: Value, lights: Value, view: f64, size: u64, spp: u64) -> Value {
    json!({
        "film": {"width": size, "height": size},
        "camera": {"type": "orthographic", "position": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": view},
        "render": {"integrator": "local", "spp": spp},
        "lights": lights,
        "objects": [{"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": material}]
    })
}

/// World (x, z) on the floor of the point at film position (fx, fy) ∈ [0,1]² for [`floor_scene`]:
/// image right is +x, image down is +z (up vector −z).
fn floor_point(fx: f64, fy: f64, view: f64) -> (f64, f64) {
    ((fx - 0.5) * view, (fy - 0.5) * view)
}

/// Checks every pixel against the mean of `f(x, z)` over its footprint, within 5σ/√spp.
fn check_pixels(out: &RenderOutput, view: f64, spp: u64, f: impl Fn(f64, f64) -> f64) {
    let n = 32;
    for y in 0..out.height {
        for x in 0..out.width {
            let vals: Vec<f64> = (0..n * n)
                .map(|k| {
                    let fx = (x as f64 + ((k % n) as f64 + 0.5) / n as f64) / out.width as f64;
                    let fy = (y as f64 + ((k / n) as f64 + 0.5) / n as f64) / out.height as f64;
                    let (wx, wz) = floor_point(fx, fy, view);
                    f(wx, wz)
                })
                .collect();
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / vals.len() as f64;
            let tol = 5.0 * (var / spp as f64).sqrt() + 1e-5 * mean.abs() + 1e-6;
            let got = out.beauty[y * out.width + x].r as f64;
            assert!((got - mean).abs() <= tol, "pixel ({x},{y}): got {got}, expected {mean} ± {tol}");
        }
    }
}

fn assert_all(out: &RenderOutput, expected: Color) {
    for (i, c) in out.beauty.iter().enumerate() {
        for (g, e) in [(c.r, expected.r), (c.g, expected.g), (c.b, expected.b)] {
            assert!((g - e).abs() <= 1e-5 * e.abs().max(1e-3), "pixel {i}: got {c:?}, expected {expected:?}");
        }
    }
}

#[test]
fn directional_light_on_a_flat_quad_gives_ambient_plus_lambert() {
    // K_A·I_A + K_D·cos θ·I with θ = 30°, per channel.
    let theta = 30f64.to_radians();
    let lights = json!([
        {"type": "ambient", "intensity": 0.5},
        {"type": "directional", "direction": [-theta.sin(), -theta.cos(), 0], "intensity": [1.5, 1.0, 0.5]}
    ]);
    let material = json!({"type": "phong", "ka": [0.3, 0.2, 0.1], "kd": [0.6, 0.5, 0.4]});
    let out = render_value(&floor_scene(material, lights, 1.0, 8, 4), 0, false);
    let c = theta.cos();
    let e = |ka: f64, kd: f64, i: f64| (ka * 0.5 + kd * c * i) as f32;
    assert_all(&out, Color::new(e(0.3, 0.6, 1.5), e(0.2, 0.5, 1.0), e(0.1, 0.4, 0.5)));
}

#[test]
fn point_light_falls_off_with_cosine_over_distance_squared() {
    // K_D·I·cos θ/d² at every floor point, the light at (0.3, 1, −0.2).
    let (lx, ly, lz, i, kd) = (0.3, 1.0, -0.2, 2.0, 0.8);
    let lights = json!([{"type": "point", "position": [lx, ly, lz], "intensity": i}]);
    let (view, spp) = (4.0, 64);
    let out = render_value(&floor_scene(json!({"type": "diffuse", "reflectance": kd}), lights, view, 16, spp), 1, false);
    check_pixels(&out, view, spp, |x, z| {
        let d2 = (x - lx).powi(2) + ly * ly + (z - lz).powi(2);
        kd * i * (ly / d2.sqrt()) / d2
    });
}

#[test]
fn point_light_attenuation_divides_by_the_polynomial() {
    let (ly, i, kd) = (2.0, 3.0, 0.5);
    let att = [1.0, 0.5, 0.25];
    let lights = json!([{"type": "point", "position": [0, ly, 0], "intensity": i, "attenuation": att}]);
    let (view, spp) = (3.0, 64);
    let out = render_value(&floor_scene(json!({"type": "diffuse", "reflectance": kd}), lights, view, 12, spp), 2, false);
    check_pixels(&out, view, spp, |x, z| {
        let d = (x * x + ly * ly + z * z).sqrt();
        kd * i * (ly / d) / (att[0] + att[1] * d + att[2] * d * d)
    });
}

#[test]
fn spot_light_follows_the_spot_factor_across_the_cone() {
    // smoothstep(cos 30°, cos 20°, cos α)·cos α (exponent 1) · K_D·I·cos θ/d², α = θ below the light.
    let (h, i, kd) = (2.0, 4.0, 0.9);
    let lights = json!([{"type": "spot", "position": [0, h, 0], "target": [0, 0, 0], "intensity": i, "cutoff": 30, "falloff_start": 20, "exponent": 1}]);
    let (view, spp) = (3.0, 64);
    let out = render_value(&floor_scene(json!({"type": "diffuse", "reflectance": kd}), lights, view, 24, spp), 3, false);
    let (c0, c1) = (30f64.to_radians().cos(), 20f64.to_radians().cos());
    check_pixels(&out, view, spp, |x, z| {
        let d2 = x * x + z * z + h * h;
        let cos_a = h / d2.sqrt();
        let t = ((cos_a - c0) / (c1 - c0)).clamp(0.0, 1.0);
        let spot = if cos_a < c0 { 0.0 } else { t * t * (3.0 - 2.0 * t) * cos_a };
        kd * i * spot * cos_a / d2
    });
}

#[test]
fn phong_highlight_is_ks_times_v_dot_r_to_the_n() {
    // Viewer straight above (V = N), light at θ from the normal: V·R = cos θ.
    let theta = 20f64.to_radians();
    let lights = json!([{"type": "directional", "direction": [-theta.sin(), -theta.cos(), 0], "intensity": 1.5}]);
    for (normalized, factor) in [(false, 1.0), (true, (20.0 + 2.0) / 2.0 * theta.cos())] {
        let material = json!({"type": "phong", "kd": 0, "ks": 0.5, "shininess": 20, "normalized": normalized});
        let out = render_value(&floor_scene(material, lights.clone(), 1.0, 4, 1), 0, false);
        assert_all(&out, Color::grey((0.5 * theta.cos().powi(20) * 1.5 * factor) as f32));
    }
}

#[test]
fn no_specular_where_n_dot_l_is_not_positive() {
    // N = +y, V = (0.9, 0.436, 0), L = (−0.99, −0.1, 0) (just below the horizon): V·R ≈ 0.85 > 0,
    // but N·L < 0, so only the ambient term remains.
    let v = [0.9f64, 0.436, 0.0];
    let scene = json!({
        "film": {"width": 4, "height": 4},
        "camera": {"type": "orthographic", "position": [v[0] * 10.0, v[1] * 10.0, 0], "look_at": [0, 0, 0], "height": 0.5},
        "render": {"integrator": "local", "spp": 1},
        "lights": [{"type": "ambient", "intensity": 0.5}, {"type": "directional", "direction": [0.99, 0.1, 0], "intensity": 2}],
        "objects": [{"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "phong", "ka": 0.2, "kd": 0.5, "ks": 1, "shininess": 1}}]
    });
    assert_all(&render_value(&scene, 0, false), Color::grey(0.1));
}

#[test]
fn emission_adds_on_the_front_only() {
    let lights = json!([{"type": "ambient", "intensity": 0.5}, {"type": "directional", "direction": [0, -1, 0], "intensity": 1}]);
    let material = json!({"type": "phong", "ka": 0.2, "kd": 0.5, "emission": [0.25, 0.5, 0.75]});
    let out = render_value(&floor_scene(material.clone(), lights.clone(), 1.0, 4, 1), 0, false);
    assert_all(&out, Color::new(0.1 + 0.5 + 0.25, 0.1 + 0.5 + 0.5, 0.1 + 0.5 + 0.75));
    // From below: the back of a one-sided emitter, shaded two-sided (N turned down, away from the
    // light): ambient only.
    let mut below = floor_scene(material, lights, 1.0, 4, 1);
    below["camera"] = json!({"type": "orthographic", "position": [0, -10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 1});
    assert_all(&render_value(&below, 0, false), Color::grey(0.1));
}

/// Form factor from a differential area to a parallel a×b rectangle with one corner straight
/// above it at height c (Howell's catalogue, configuration B-3).
fn form_factor_corner(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI)
}

#[test]
fn rectangle_light_irradiance_matches_the_form_factor() {
    // A 1.2×0.8 rectangle light (radiance Le, facing down) at height c over a Lambertian floor:
    // L = K_D·Le·F, F the point-to-rectangle form factor. Checked under the centre (four corner
    // rectangles) and under a corner (one rectangle).
    let (w, l, c, le, kd) = (1.2, 0.8, 0.7, 2.0, 0.8);
    for (px, pz, f) in [(0.0, 0.0, 4.0 * form_factor_corner(w / 2.0, l / 2.0, c)), (-w / 2.0, l / 2.0, form_factor_corner(w, l, c))] {
        let scene = json!({
            "film": {"width": 2, "height": 2},
            "camera": {"type": "orthographic", "position": [px, 0.3, pz], "look_at": [px, 0, pz], "up": [0, 0, -1], "height": 1e-4},
            "render": {"integrator": "local", "spp": 64, "light_samples": 16},
            "lights": [{"type": "area", "radiance": le, "shape": {"shape": "quad", "origin": [-w / 2.0, c, -l / 2.0], "edge_u": [w, 0, 0], "edge_v": [0, 0, l]}}],
            "objects": [{"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "diffuse", "reflectance": kd}}]
        });
        let (mean, se) = seeded_mean(&scene, 8, 100);
        let expected = kd * le * f;
        assert!((mean - expected).abs() < 5.0 * se + 1e-4 * expected, "got {mean} ± {se}, expected {expected}");
        assert!(se < 0.01 * expected, "estimator too noisy for a meaningful test: se {se}");
    }
}

#[test]
fn sphere_light_is_sampled_by_solid_angle() {
    // A spherical emitter of radius r at height h over a point, fully above the horizon: the
    // irradiance is π·Le·(r/h)² (a sphere is a Lambertian emitter), so L = K_D·Le·(r/h)².
    let (r, h, le, kd): (f64, f64, f64, f64) = (0.3, 1.5, 3.0, 0.7);
    let scene = json!({
        "film": {"width": 2, "height": 2},
        "camera": {"type": "orthographic", "position": [0, 0.2, 3], "look_at": [0, 0, 0], "height": 1e-4},
        "render": {"integrator": "local", "spp": 64, "light_samples": 4},
        "lights": [{"type": "area", "radiance": le, "shape": {"shape": "sphere", "center": [0, h, 0], "radius": r}}],
        "objects": [{"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "diffuse", "reflectance": kd}}]
    });
    let (mean, se) = seeded_mean(&scene, 8, 200);
    let expected = kd * le * (r / h).powi(2);
    assert!((mean - expected).abs() < 5.0 * se + 1e-4 * expected, "got {mean} ± {se}, expected {expected}");
}

fn lit_scene(lights: Value) -> Value {
    json!({
        "film": {"width": 24, "height": 16, "filter": "gaussian"},
        "camera": {"type": "perspective", "position": [0, 2, 5], "look_at": [0, 0.5, 0], "fov": 45},
        "render": {"integrator": "local", "spp": 4},
        "lights": lights,
        "materials": {"m": {"type": "phong", "ka": 0.2, "kd": [0.6, 0.3, 0.2], "ks": 0.4, "shininess": 16, "emission": 0.05}},
        "objects": [
            {"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "diffuse", "reflectance": {"checker": {"even": 0.8, "odd": 0.2, "scale": 8}}}},
            {"shape": "sphere", "center": [0, 0.7, 0], "radius": 0.7, "material": "m"},
            {"shape": "box", "min": [1, 0, -1], "max": [2, 1, 0], "material": "m"}
        ]
    })
}

#[test]
fn lights_add_linearly() {
    // image(A + B) = image(A) + image(B) − the light-independent part (emission, no ambient here).
    let a = json!([{"type": "area", "radiance": 4, "shape": {"shape": "disc", "center": [0, 3, 0], "normal": [0, -1, 0], "radius": 0.5}}]);
    let b = json!([{"type": "point", "position": [2, 3, 2], "intensity": 5}, {"type": "spot", "position": [-2, 3, 1], "direction": [1, -1, -0.5], "intensity": 6, "cutoff": 35, "falloff_start": 25}, {"type": "directional", "direction": [1, -2, -1], "intensity": 0.3}]);
    let both = json!([a[0], b[0], b[1], b[2]]);
    let (ia, ib, iab, i0) = (render_value(&lit_scene(a), 5, false), render_value(&lit_scene(b), 5, false), render_value(&lit_scene(both), 5, false), render_value(&lit_scene(json!([])), 5, false));
    for i in 0..iab.beauty.len() {
        let sum = ia.beauty[i] + ib.beauty[i] - i0.beauty[i];
        let got = iab.beauty[i];
        assert!((sum - got).max_channel().abs() <= 1e-5 * got.max_channel().max(1.0), "pixel {i}: {got:?} vs {sum:?}");
        assert!((got - sum).map(f32::abs).max_channel() <= 1e-5 * got.max_channel().max(1.0));
    }
}

#[test]
fn terms_sum_to_the_beauty_image() {
    let lights = json!([{"type": "ambient", "intensity": 0.3}, {"type": "point", "position": [2, 3, 2], "intensity": 5}, {"type": "area", "radiance": 4, "shape": {"shape": "quad", "origin": [-0.5, 3, -0.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}}]);
    let out = render_value(&lit_scene(lights), 9, true);
    // The terms (the denoiser's features follow them in the AOVs).
    let terms = &out.terms.as_ref().unwrap()[..lumos_core::integrator::TERM_NAMES.len()];
    let mut nonzero = [false; 5];
    for i in 0..out.beauty.len() {
        let sum = terms.iter().fold(Color::BLACK, |a, t| a + t[i]);
        assert!((sum - out.beauty[i]).map(f32::abs).max_channel() <= 1e-5 * out.beauty[i].max_channel().max(1.0), "pixel {i}");
        for (k, t) in terms.iter().enumerate() {
            nonzero[k] |= t[i].max_channel() > 0.0;
        }
    }
    assert_eq!(nonzero, [true, true, true, true, false], "every local term contributes somewhere; `indirect` is zero for local");
}

#[test]
fn image_is_identical_for_any_thread_count() {
    let lights = json!([{"type": "point", "position": [2, 3, 2], "intensity": 5}, {"type": "area", "radiance": 4, "shape": {"shape": "sphere", "center": [0, 3, 0], "radius": 0.4}}]);
    let scene = lit_scene(lights);
    let run = |threads| rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| render_value(&scene, 11, true));
    let (one, two) = (run(1), run(2));
    let bits = |o: &RenderOutput| o.beauty.iter().flat_map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&one), bits(&two));
    assert_eq!(one.terms.as_ref().unwrap()[2], two.terms.as_ref().unwrap()[2]);
}
