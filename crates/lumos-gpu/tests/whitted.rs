//! The GPU's `whitted` against the CPU's and against closed forms (issue #21): shadows from
//! every kind of light, the recursive mirror, Phong and glass branches, the AOVs. The two sides
//! draw the same numbers (area lights' stratified samples in the same order, the tree walked
//! depth first on both), so pixels agree to rounding, as `local`'s do.

mod common;

use common::{assert_aovs_match, assert_close, cpu_render, gpu, gpu_render, load};
use lumos_gpu::{check, GpuError, GpuIntegrator, WHITTED_MAX_DEPTH};
use serde_json::{json, Value};

/// A room under ambient, directional, point, spot and quad area lights, with a diffuse floor, a
/// reflective Phong sphere (K_R), a glass sphere, a mirror disc and a see-through Phong box
/// (K_T, refracted without Fresnel), so that every light casts shadows and every branch of the
/// tree is taken. The box floats 0.02 above the floor: coplanar faces would leave it to each
/// side's rounding which of the two a ray meets.
fn room(spp: u64, max_depth: i64) -> Value {
    json!({
        "film": {"width": 64, "height": 48},
        "camera": {"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45},
        "render": {"integrator": "whitted", "spp": spp, "seed": 5, "max_depth": max_depth, "light_samples": 4},
        "background": [0.05, 0.1, 0.2],
        "materials": {
            "floor": {"type": "diffuse", "reflectance": [0.7, 0.6, 0.5]},
            "shiny": {"type": "phong", "kd": [0.2, 0.3, 0.6], "ks": 0.4, "shininess": 40, "ka": 0.1, "kr": 0.5},
            "clear": {"type": "phong", "kd": [0.1, 0.3, 0.1], "ka": 0.05, "kt": [0.6, 0.8, 0.6], "ior": 1.3},
            "glass": {"type": "dielectric", "ior": 1.5, "tint": [0.95, 0.9, 1.0]},
            "mirror": {"type": "mirror", "reflectance": [0.9, 0.9, 0.9]}
        },
        "lights": [
            {"type": "ambient", "intensity": 0.15},
            {"type": "directional", "direction": [-0.3, -1, -0.2], "intensity": [0.5, 0.5, 0.45]},
            {"type": "point", "position": [1.5, 2, 1], "intensity": 2.5},
            {"type": "spot", "position": [-1, 3, 0.5], "direction": [0.2, -1, -0.1], "cutoff": 35, "falloff_start": 20, "intensity": [5, 4, 3]},
            {"type": "area", "shape": {"shape": "quad", "origin": [-0.5, 2.8, -1.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}, "radiance": 2}
        ],
        "objects": [
            {"shape": "quad", "origin": [-3, 0, 3], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "floor"},
            {"shape": "sphere", "center": [0.9, 0.6, -0.4], "radius": 0.6, "material": "shiny"},
            {"shape": "sphere", "center": [-0.3, 0.45, 0.9], "radius": 0.45, "material": "glass"},
            {"shape": "disc", "center": [-1.6, 0.01, 0.3], "normal": [0, 1, 0], "radius": 0.5, "material": "mirror"},
            {"shape": "box", "min": [-1, 0, -1], "max": [1, 1, 1], "transform": {"rotate": {"axis": [0, 1, 0], "angle": 30}, "scale": 0.45, "translate": [-1.2, 0.02, -1.0]}, "material": "clear"}
        ]
    })
}

/// Every pixel within 1e-4 relative of the CPU's, but for at most two whose rays could meet
/// different primitives at an edge (measured: none).
#[test]
fn whitted_matches_the_cpu_on_every_light_and_branch() {
    let loaded = load(&room(2, 5));
    let (c, g) = (cpu_render(&loaded, false), gpu_render(&loaded, false));
    assert!(g.beauty.iter().any(|p| p.r > 0.3), "the image is lit");
    assert_eq!(g.stats.nonfinite, 0);
    assert_close(&c, &g, 1e-4, 2);
}

#[test]
fn whitted_aovs_match_the_cpu() {
    let loaded = load(&room(1, 5));
    let (c, g) = (cpu_render(&loaded, true), gpu_render(&loaded, true));
    assert_aovs_match(&c, &g, 2);
    let indirect = &g.terms.as_ref().expect("AOVs")[4];
    assert!(indirect.iter().any(|p| p.max_channel() > 0.05), "the mirror, glass and K_R branches reach the indirect term");
}

/// Shadows, in closed form: a white Lambertian floor under a directional light at 60° from the
/// normal and an ambient light, with a square blocker above it. Lit pixels are I·cos 60° + I_A,
/// shadowed ones I_A exactly (the blocker's own pixels are not looked at: it is seen edge on).
#[test]
fn directional_shadow_is_ambient_only() {
    let scene = json!({
        "film": {"width": 32, "height": 32},
        "camera": {"type": "orthographic", "position": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 4},
        "render": {"integrator": "whitted", "spp": 1},
        "lights": [{"type": "directional", "direction": [0, -0.5, -0.8660254], "intensity": 2}, {"type": "ambient", "intensity": 0.25}],
        "objects": [
            {"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "phong", "kd": 1, "ka": 1}},
            {"shape": "quad", "origin": [-0.5, 1, 1], "edge_u": [1, 0, 0], "edge_v": [0, 0, -1], "material": {"type": "phong", "kd": 0, "ka": 0}}
        ]
    });
    let g = gpu_render(&load(&scene), false);
    let (lit, shadow) = (2.0 * 0.5 + 0.25, 0.25);
    let (mut n_lit, mut n_shadow) = (0, 0);
    for p in &g.beauty {
        if (p.r - lit).abs() < 1e-5 {
            n_lit += 1;
        } else if (p.r - shadow).abs() < 1e-6 {
            n_shadow += 1;
        } else {
            assert!(p.r < 1e-6, "a pixel neither lit, shadowed nor the blocker: {p:?}");
        }
    }
    // The shadow falls h·tan 60° = 1.73 toward −z of the blocker: a 1 × 1 square, 8 × 8 pixel
    // centres (8 pixels per unit) and at most a row more along its edges; the blocker covers 64.
    assert!((64..=72).contains(&n_shadow) && n_lit + n_shadow == 32 * 32 - 64, "lit {n_lit}, shadowed {n_shadow}");
}

/// A mirror of reflectance r in front of an emitter of radiance L_e shows r·L_e, and nothing at
/// max_depth 0 (the tree stops at the camera's hit).
#[test]
fn mirror_shows_r_times_the_emitter() {
    let scene = |depth: i64| {
        json!({
            "film": {"width": 8, "height": 8},
            "camera": {"type": "perspective", "position": [0, 0, 1], "look_at": [0, 0, 0], "fov": 20},
            "render": {"integrator": "whitted", "spp": 1, "max_depth": depth},
            "objects": [
                {"shape": "quad", "origin": [-2, -2, 0], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0], "material": {"type": "mirror", "reflectance": [0.8, 0.5, 0.25]}},
                {"shape": "quad", "origin": [-3, -3, 2], "edge_u": [0, 6, 0], "edge_v": [6, 0, 0], "material": {"type": "emitter", "radiance": 2}}
            ]
        })
    };
    for p in &gpu_render(&load(&scene(1)), false).beauty {
        assert!((p.r - 1.6).abs() < 1e-5 && (p.g - 1.0).abs() < 1e-5 && (p.b - 0.5).abs() < 1e-5, "{p:?}");
    }
    assert!(gpu_render(&load(&scene(0)), false).beauty.iter().all(|p| p.max_channel() == 0.0));
}

/// Deeper trees than the shader's stack holds are refused, with the reason.
#[test]
fn whitted_deeper_than_the_stack_is_refused() {
    let loaded = load(&room(1, WHITTED_MAX_DEPTH as i64 + 1));
    let integrator = GpuIntegrator::of(&loaded.config).unwrap();
    assert!(matches!(check(&loaded.scene, integrator, &loaded.config.settings(false)), Err(GpuError::Unsupported(why)) if why.contains("deeper")));
    let loaded = load(&room(1, WHITTED_MAX_DEPTH as i64));
    assert!(gpu().render(&loaded.scene, GpuIntegrator::of(&loaded.config).unwrap(), &loaded.config.settings(false)).is_ok());
}

/// The textured scene of the `local` tests under `whitted`: textured mirrors and K_T, normal maps
/// and smooth meshes met by reflected and refracted rays; every pixel within 1e-4 of the CPU's.
#[test]
fn whitted_with_textures_matches_the_cpu() {
    common::assert_textured_scene_matches_the_cpu("whitted");
}

/// The microfacet materials under `whitted`: the smooth conductor reflects (with the conductor
/// Fresnel), `pbr` and the rough conductor are lit by the lights only; every pixel within 1e-4.
#[test]
fn whitted_with_pbr_and_conductors_matches_the_cpu() {
    let loaded = load(&common::microfacet_scene("whitted", 2));
    let (c, g) = (cpu_render(&loaded, true), gpu_render(&loaded, true));
    assert_close(&c, &g, 1e-4, 2);
    assert_aovs_match(&c, &g, 2);
}
