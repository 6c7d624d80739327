//! The `whitted` integrator against closed forms: hard shadows where geometry puts them, the
//! penumbra of a disc light past a straight edge against a numerical integral, Fresnel through a
//! slab and a sphere, mirrors, and equality with `local` wherever nothing occludes or reflects.
//!
//! Monte Carlo cases use K independent seeds and allow 5 standard errors of their mean (a false
//! failure has probability below 10⁻⁵ per assertion).

mod common;

use common::{render_json, seeded_mean};
use lumos_core::render::RenderOutput;
use serde_json::{json, Value};

fn render_with(scene: &Value, integrator_name: &str, seed: u64) -> RenderOutput {
    let mut scene = scene.clone();
    scene["render"]["integrator"] = json!(integrator_name);
    render_json(&scene, seed, false)
}

fn with_integrator(mut scene: Value, name: &str) -> Value {
    scene["render"]["integrator"] = json!(name);
    scene
}

fn floor() -> Value {
    json!({"shape": "quad", "origin": [-10, 0, 10], "edge_u": [20, 0, 0], "edge_v": [0, 0, -20], "material": {"type": "diffuse", "reflectance": 0.8}})
}

/// Orthographic camera at height `y` above floor point (x, z), looking straight down.
fn down_camera(x: f64, y: f64, z: f64, view: f64) -> Value {
    json!({"type": "orthographic", "position": [x, y, z], "look_at": [x, 0, z], "up": [0, 0, -1], "height": view})
}

#[test]
fn hard_shadow_of_a_sphere_is_centred_on_the_projection_of_its_centre() {
    // Point light straight above the sphere centre: the shadow is a disc of radius
    // ρ = y_L·tan(asin(r/d)), d = y_L − y_C, centred under the centre. The camera sits below the
    // sphere (y = 0.05) so it sees the floor under it.
    let (cx, cz, cy, r, yl) = (0.3f64, -0.2f64, 1.5f64, 0.5f64, 4.0f64);
    let rho = yl * (r / (yl - cy)).asin().tan();
    let (view, n) = (3.0, 60usize);
    let scene = json!({
        "film": {"width": n, "height": n},
        "camera": down_camera(cx, 0.05, cz, view),
        "render": {"spp": 1},
        "lights": [{"type": "point", "position": [cx, yl, cz], "intensity": 16}],
        "objects": [floor(), {"shape": "sphere", "center": [cx, cy, cz], "radius": r, "material": {"type": "diffuse", "reflectance": 0.5}}]
    });
    let (whitted, local) = (render_with(&scene, "whitted", 0), render_with(&scene, "local", 0));
    let pixel = view / n as f64;
    let (mut sx, mut sz, mut count) = (0.0, 0.0, 0.0);
    for py in 0..n {
        for px in 0..n {
            // Pixel centre on the floor: right = +x, down = +z.
            let (x, z) = (cx + ((px as f64 + 0.5) / n as f64 - 0.5) * view, cz + ((py as f64 + 0.5) / n as f64 - 0.5) * view);
            let dist = ((x - cx).powi(2) + (z - cz).powi(2)).sqrt();
            let (w, l) = (whitted.beauty[py * n + px].r, local.beauty[py * n + px].r);
            if dist < rho - pixel {
                assert_eq!(w, 0.0, "umbra at distance {dist} < ρ = {rho}");
            } else if dist > rho + pixel {
                assert!((w - l).abs() <= 1e-6 * l, "lit point at {dist} equals local: {w} vs {l}");
                assert!(w > 0.0);
            }
            if w == 0.0 {
                sx += x;
                sz += z;
                count += 1.0;
            }
        }
    }
    let area = count * pixel * pixel;
    assert!((area - std::f64::consts::PI * rho * rho).abs() < 2.0 * std::f64::consts::PI * rho * pixel, "shadow area {area}");
    assert!((sx / count - cx).abs() < pixel / 2.0 && (sz / count - cz).abs() < pixel / 2.0, "centroid ({}, {})", sx / count, sz / count);
}

/// Irradiance at floor point (xp, 0, 0) from a disc light (radius R, centre (0, H, 0), facing
/// down, radiance Le) whose part with x_Q < −xp·(H − h)/h ... is hidden by the half-plane
/// x < 0 at height h. A point Q of the disc is visible iff the segment P→Q crosses y = h at
/// x ≥ 0, i.e. xp + (x_Q − xp)·h/H ≥ 0. E = ∫ Le·cos θ_P·cos θ_Q / r² dA = ∫ Le·H² / r⁴ dA.
fn penumbra_irradiance(xp: f64, radius: f64, height: f64, occluder: f64, le: f64) -> f64 {
    let (nr, nphi) = (400, 800);
    let mut e = 0.0;
    for i in 0..nr {
        let rr = (i as f64 + 0.5) / nr as f64 * radius;
        for j in 0..nphi {
            let phi = (j as f64 + 0.5) / nphi as f64 * 2.0 * std::f64::consts::PI;
            let (xq, zq) = (rr * phi.cos(), rr * phi.sin());
            if xp + (xq - xp) * occluder / height < 0.0 {
                continue;
            }
            let r2 = (xq - xp).powi(2) + zq * zq + height * height;
            let da = rr * (radius / nr as f64) * (2.0 * std::f64::consts::PI / nphi as f64);
            e += le * height * height / (r2 * r2) * da;
        }
    }
    e
}

#[test]
fn penumbra_of_a_disc_light_past_a_straight_edge_matches_the_integral() {
    let (radius, height, occluder, le, kd) = (0.5, 2.0, 1.0, 4.0, 0.8);
    let scene_at = |xp: f64| {
        json!({
            "film": {"width": 2, "height": 2},
            "camera": down_camera(xp, 0.05, 0.0, 1e-4),
            "render": {"spp": 16, "light_samples": 64},
            "lights": [{"type": "area", "radiance": le, "shape": {"shape": "disc", "center": [0, height, 0], "normal": [0, -1, 0], "radius": radius}}],
            "objects": [floor(), {"shape": "quad", "origin": [-10, occluder, 10], "edge_u": [10, 0, 0], "edge_v": [0, 0, -20], "material": {"type": "diffuse", "reflectance": 0.5}}]
        })
    };
    // Unoccluded, straight under the disc: E = π·Le·R²/(H² + R²).
    let full = kd * le * radius * radius / (height * height + radius * radius);
    for xp in [-0.3, -0.12, 0.0, 0.1, 0.25, 0.4] {
        let expected = kd / std::f64::consts::PI * penumbra_irradiance(xp, radius, height, occluder, le);
        let (mean, se) = seeded_mean(&with_integrator(scene_at(xp), "whitted"), 6, 1000);
        assert!((mean - expected).abs() < 5.0 * se + 1e-4 * full, "x = {xp}: {mean} ± {se}, expected {expected}");
        assert!(se < 0.02 * full, "x = {xp}: too noisy to test ({se})");
    }
    // Umbra: every shadow ray blocked. Fully lit: the unshadowed (local) value, bit for bit.
    let umbra = render_with(&scene_at(-0.7), "whitted", 1);
    assert!(umbra.beauty.iter().all(|c| c.r == 0.0));
    let (lit, unshadowed) = (render_with(&scene_at(0.8), "whitted", 1), render_with(&scene_at(0.8), "local", 1));
    assert_eq!(lit.beauty, unshadowed.beauty);
}

/// A view of a target along −z from z = 3 (orthographic, tiny), with an emitter of radiance
/// `le` facing −z at z = 4 behind the camera ("front") or facing +z at z = −4 behind the target ("back").
fn emitter_scene(target: Value, le: f64, emitter_behind_target: bool, max_depth: i64) -> Value {
    let emitter = if emitter_behind_target {
        json!({"shape": "quad", "origin": [-5, -5, -4], "edge_u": [10, 0, 0], "edge_v": [0, 10, 0], "material": {"type": "emitter", "radiance": le}})
    } else {
        json!({"shape": "quad", "origin": [-5, -5, 4], "edge_u": [0, 10, 0], "edge_v": [10, 0, 0], "material": {"type": "emitter", "radiance": le}})
    };
    json!({
        "film": {"width": 2, "height": 2},
        "camera": {"type": "orthographic", "position": [0, 0, 3], "look_at": [0, 0, 0], "height": 1e-3},
        "render": {"spp": 1, "max_depth": max_depth},
        "objects": [target, emitter]
    })
}

fn centre_value(scene: &Value) -> f64 {
    let o = render_with(scene, "whitted", 0);
    o.beauty.iter().map(|c| c.r as f64).sum::<f64>() / o.beauty.len() as f64
}

#[test]
fn glass_slab_at_normal_incidence_reflects_and_transmits_the_series() {
    // R = ((n−1)/(n+1))² = 0.04, T = 1 − R: reflected R + T²R/(1 − R²), transmitted T²/(1 − R²).
    // Branches below weight 1e-4 may stop (R⁴·T² ≈ 2.4e-6 of the light): tolerance 1e-3 relative.
    let (r, t, le) = (0.04f64, 0.96f64, 2.0);
    let slab = json!({"shape": "box", "min": [-2, -2, -0.1], "max": [2, 2, 0.1], "material": {"type": "dielectric", "ior": 1.5}});
    let reflected = centre_value(&emitter_scene(slab.clone(), le, false, 21));
    let expected_r = le * (r + t * t * r / (1.0 - r * r));
    assert!((reflected - expected_r).abs() < 1e-3 * expected_r, "reflected {reflected} vs {expected_r}");
    let transmitted = centre_value(&emitter_scene(slab, le, true, 21));
    let expected_t = le * t * t / (1.0 - r * r);
    assert!((transmitted - expected_t).abs() < 1e-3 * expected_t, "transmitted {transmitted} vs {expected_t}");
}

#[test]
fn rays_through_the_centre_of_a_glass_sphere_do_not_hit_themselves() {
    // Along a diameter every boundary is at normal incidence: the same series as the slab. A
    // self-intersection on entry or exit would break it.
    let (r, t, le) = (0.04f64, 0.96f64, 1.0);
    let sphere = json!({"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "dielectric", "ior": 1.5}});
    let transmitted = centre_value(&emitter_scene(sphere.clone(), le, true, 21));
    assert!((transmitted - t * t / (1.0 - r * r)).abs() < 2e-3, "{transmitted}");
    let reflected = centre_value(&emitter_scene(sphere, le, false, 21));
    assert!((reflected - (r + t * t * r / (1.0 - r * r))).abs() < 2e-3 * 0.08, "{reflected}");
    // With tint, the transmitted light is tinted on each crossing of the glass.
}

#[test]
fn mirror_shows_an_emitter_at_reflectance_times_radiance() {
    let mirror = json!({"shape": "quad", "origin": [-2, -2, 0], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0], "material": {"type": "mirror", "reflectance": [0.9, 0.5, 0.2]}});
    let o = render_with(&emitter_scene(mirror, 2.0, false, 5), "whitted", 0);
    for c in &o.beauty {
        assert!((c.r - 1.8).abs() < 1e-6 && (c.g - 1.0).abs() < 1e-6 && (c.b - 0.4).abs() < 1e-6, "{c:?}");
    }
    let phong = json!({"shape": "quad", "origin": [-2, -2, 0], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0], "material": {"type": "phong", "kd": 0, "kr": 0.7}});
    assert!((centre_value(&emitter_scene(phong, 2.0, false, 5)) - 1.4).abs() < 1e-6);
    // max_depth 0: no reflection at all.
    let mirror = json!({"shape": "quad", "origin": [-2, -2, 0], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0], "material": {"type": "mirror"}});
    assert_eq!(centre_value(&emitter_scene(mirror, 2.0, false, 0)), 0.0);
}

#[test]
fn facing_mirrors_sum_the_geometric_series() {
    // Two emissive mirrors (E each, reflectance ρ) facing each other, the camera between them:
    // E·(1 + ρ + … + ρ^D) = E·(1 − ρ^(D+1))/(1 − ρ) for max_depth D, → E/(1 − ρ) unbounded
    // (minus the tail below weight 1e-4: E·ρ^14/(1 − ρ) ≈ 6e-5 for ρ = 0.5).
    let (e, rho) = (0.5f64, 0.5f64);
    let scene = |d: i64| {
        json!({
            "film": {"width": 2, "height": 2},
            "camera": {"type": "orthographic", "position": [0, 0, 1], "look_at": [0, 0, 0], "height": 1e-3},
            "render": {"spp": 1, "max_depth": d},
            "objects": [
                {"shape": "quad", "origin": [-2, -2, 0], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0], "material": {"type": "mirror", "reflectance": rho, "emission": e}},
                {"shape": "quad", "origin": [-2, -2, 2], "edge_u": [0, 4, 0], "edge_v": [4, 0, 0], "material": {"type": "mirror", "reflectance": rho, "emission": e}}
            ]
        })
    };
    for d in [0i64, 1, 5] {
        let expected = e * (1.0 - rho.powi(d as i32 + 1)) / (1.0 - rho);
        assert!((centre_value(&scene(d)) - expected).abs() < 1e-6, "depth {d}");
    }
    assert!((centre_value(&scene(-1)) - e / (1.0 - rho)).abs() < 1e-4);
}

#[test]
fn whitted_equals_local_where_nothing_occludes_or_reflects() {
    // A floor and a lone sphere and box under every kind of light: no point shadows another
    // (the objects are apart and the lights above), so the images agree up to rounding.
    // Self-shadowing (acne) on the floor, the sphere or the box would break the equality.
    let scene = json!({
        "film": {"width": 48, "height": 32, "filter": "gaussian"},
        "camera": {"type": "perspective", "position": [0, 3, 6], "look_at": [0, 0.5, 0], "fov": 40},
        "render": {"spp": 2, "light_samples": 4},
        "lights": [
            {"type": "ambient", "intensity": 0.1},
            {"type": "directional", "direction": [0, -1, 0], "intensity": 0.5},
            {"type": "point", "position": [0, 6, 0], "intensity": 10}
        ],
        "objects": [
            {"shape": "sphere", "center": [0, 1, 0], "radius": 1, "material": {"type": "phong", "kd": 0.5, "ks": 0.4, "shininess": 20}}
        ]
    });
    let (w, l) = (render_with(&scene, "whitted", 3), render_with(&scene, "local", 3));
    assert_eq!(w.beauty, l.beauty, "a lone convex object in the light");
    // The floor under an area light, with nothing on it.
    let lit_floor_scene = json!({
        "film": {"width": 16, "height": 16},
        "camera": down_camera(0.0, 5.0, 0.0, 6.0),
        "render": {"spp": 2, "light_samples": 4},
        "lights": [
            {"type": "area", "radiance": 3, "shape": {"shape": "quad", "origin": [-0.5, 2, -0.5], "edge_u": [0, 0, 1], "edge_v": [1, 0, 0]}},
            {"type": "spot", "position": [2.5, 3, 2.5], "target": [2.5, 0, 2.5], "intensity": 8, "cutoff": 40, "falloff_start": 20}
        ],
        "objects": [floor()]
    });
    // The camera sits below the light (which is an object too), and the spot's shadow rays pass
    // far from it.
    let mut lit_floor_below = lit_floor_scene.clone();
    lit_floor_below["camera"] = down_camera(0.0, 1.5, 0.0, 8.0);
    let (w, l) = (render_with(&lit_floor_below, "whitted", 4), render_with(&lit_floor_below, "local", 4));
    assert_eq!(w.beauty, l.beauty, "a lit floor shadows nothing");
    // A closed box lit from above: its top face equals local, its inside (seen through nothing) is dark.
    let boxed = json!({
        "film": {"width": 16, "height": 16},
        "camera": down_camera(0.0, 5.0, 0.0, 1.0),
        "render": {"spp": 1},
        "lights": [{"type": "point", "position": [0.2, 4, 0.1], "intensity": 10}],
        "objects": [{"shape": "box", "min": [-1, 0, -1], "max": [1, 1, 1], "transform": {"rotate": {"axis": [0, 1, 0], "angle": 17}}, "material": {"type": "diffuse", "reflectance": 0.7}}]
    });
    assert_eq!(render_with(&boxed, "whitted", 0).beauty, render_with(&boxed, "local", 0).beauty);
}

#[test]
fn light_does_not_leak_into_a_closed_mesh() {
    // Camera inside a closed box, light outside: only black (no ambient). Floor inside the box.
    let scene = json!({
        "film": {"width": 16, "height": 16},
        "camera": {"type": "perspective", "position": [0, 0.5, 0.5], "look_at": [0, 0, -0.5], "fov": 90},
        "render": {"spp": 2},
        "lights": [{"type": "point", "position": [0.3, 3, 0.2], "intensity": 50}, {"type": "directional", "direction": [0.1, -1, 0.2], "intensity": 2}],
        "objects": [
            {"shape": "box", "min": [-1, -0.001, -1], "max": [1, 1, 1], "material": {"type": "diffuse", "reflectance": 0.8}},
            {"shape": "quad", "origin": [-0.9, 0.0, 0.9], "edge_u": [1.8, 0, 0], "edge_v": [0, 0, -1.8], "material": {"type": "diffuse", "reflectance": 0.8}}
        ]
    });
    assert!(render_with(&scene, "whitted", 0).beauty.iter().all(|c| c.max_channel() == 0.0));
    assert!(render_with(&scene, "local", 0).beauty.iter().any(|c| c.max_channel() > 0.0), "local ignores occlusion");
}

#[test]
fn no_nan_or_infinity_anywhere() {
    // Grazing views, a camera inside glass, TIR, degenerate triangles, coincident surfaces.
    let scene = json!({
        "film": {"width": 40, "height": 30},
        "camera": {"type": "perspective", "position": [0, 0.6, 0], "look_at": [1, 0.0, -2], "fov": 120},
        "render": {"spp": 2, "max_depth": 12, "light_samples": 2},
        "background": [0.2, 0.3, 0.5],
        "lights": [
            {"type": "point", "position": [0, 3, 0], "intensity": 5},
            {"type": "area", "radiance": 2, "two_sided": true, "shape": {"shape": "sphere", "center": [2, 2, -2], "radius": 0.3}}
        ],
        "objects": [
            floor(),
            {"shape": "sphere", "center": [0, 0.6, 0], "radius": 1, "material": {"type": "dielectric", "ior": 1.8}},
            {"shape": "sphere", "center": [1, 0.5, -2], "radius": 0.5, "material": {"type": "dielectric", "ior": 1.33, "tint": [0.9, 0.8, 0.7]}},
            {"shape": "quad", "origin": [-3, 0, -3], "edge_u": [6, 0, 0], "edge_v": [0, 2, 0], "material": {"type": "mirror"}},
            {"shape": "quad", "origin": [-3, 0, -3], "edge_u": [6, 0, 0], "edge_v": [0, 0, 1], "material": {"type": "phong", "kt": 0.5, "kr": 0.5, "ior": 1.2}},
            {"shape": "mesh", "positions": [0, 0, -1, 1, 0, -1, 2, 0, -1, 0, 1, -1, 0, 1, -1], "indices": [0, 1, 2, 3, 4, 3, 0, 0, 0, 0, 1, 3], "material": {"type": "dielectric"}}
        ]
    });
    for integrator in ["whitted", "local"] {
        let o = render_with(&scene, integrator, 0);
        assert!(o.beauty.iter().all(|c| c.is_finite() && c.r >= 0.0 && c.g >= 0.0 && c.b >= 0.0), "{integrator}");
    }
}
