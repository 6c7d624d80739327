//! The `bdpt` integrator (bidirectional path tracing): the light `path` cannot find — a lamp
//! beside a mirror lights the floor twice, point by point, and a lamp inside a glass ball
//! inside a diffuse room conserves its power — and agreement with `path` and `local` wherever
//! those converge (the furnaces, Le/(1 − a), every light type, the Cornell box against Mitsuba
//! 3). Each strategy alone gives the same image; renders are the same bit for bit on any number
//! of threads.
//!
//! Monte Carlo cases run K independent seeds and compare means with a Student t bound (stated
//! per test).

mod common;

use common::{cornell_box_against, render_json, render_loaded, seeded_mean};
use lumos_core::integrator::{Bdpt, Integrator};
use lumos_core::render::{render, RenderOutput};
use lumos_scene::desc::IntegratorDesc;
use lumos_scene::{load_str, LoadedScene, Overrides};
use serde_json::{json, Value};
use std::path::Path;
use std::sync::atomic::AtomicBool;

const N: usize = 8;
const RHO: f64 = 0.5;

/// The light at (0, 1, 0), intensity 1; the mirror is the plane x = 1 (facing −x, reflectance
/// 0.5, 3 high, 10 deep); a camera 4 above looks straight down at the floor over [−1, 1]².
fn scene(integrator: &str) -> serde_json::Value {
    json!({
        "film": {"width": N, "height": N},
        "camera": {"type": "perspective", "position": [0, 4, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov": 2.0 * 14f64},
        "render": {"integrator": integrator, "spp": 64, "max_depth": 2},
        "objects": [
            {"shape": "quad", "origin": [-10, 0, 10], "edge_u": [20, 0, 0], "edge_v": [0, 0, -20], "material": {"type": "diffuse", "reflectance": 1}},
            {"shape": "quad", "origin": [1, 0, 5], "edge_u": [0, 0, -10], "edge_v": [0, 3, 0], "material": {"type": "mirror", "reflectance": RHO}}
        ],
        "lights": [{"type": "point", "position": [0, 1, 0], "intensity": 1}]
    })
}

/// I·cos θ/d² at floor point (x, 0, z) from a light at (lx, 1, 0).
fn term(x: f64, z: f64, lx: f64) -> f64 {
    let d2 = (x - lx).powi(2) + 1.0 + z * z;
    1.0 / d2 / d2.sqrt()
}

/// The floor point seen at film position (i + a, j + b) in pixels.
fn floor_point(loaded: &lumos_scene::LoadedScene, i: f32, j: f32) -> (f64, f64) {
    let r = loaded.scene.camera.generate_ray([i / N as f32, j / N as f32], [0.5, 0.5]);
    let t = -r.o.y / r.d.y;
    ((r.o.x + t * r.d.x) as f64, (r.o.z + t * r.d.z) as f64)
}

/// The mean of `f` over the floor seen by pixel (i, j) (the box filter's pixel value), on an
/// 8 × 8 grid of film positions in the pixel.
fn pixel_mean(loaded: &lumos_scene::LoadedScene, i: usize, j: usize, f: impl Fn(f64, f64) -> f64) -> f64 {
    let mut sum = 0.0;
    for a in 0..8 {
        for b in 0..8 {
            let (x, z) = floor_point(loaded, i as f32 + (a as f32 + 0.5) / 8.0, j as f32 + (b as f32 + 0.5) / 8.0);
            sum += f(x, z);
        }
    }
    sum / 64.0
}

/// `bdpt`: light tracing (t = 1) and joins of light and camera vertices find the mirrored
/// light. 8 × 8 pixels at 4096 spp against the closed form averaged over each pixel's floor
/// patch: the spread of (measured − expected)/expected over the 64 pixels is 1.2 % (printed;
/// Russian roulette from the light paths' first bounce ends half of those off the mirror), its
/// mean under 0.1 %. Bound per pixel 5 % (4 spreads), on the mean over the pixels 1 % (6
/// standard errors of that mean: the bound is loose, the missing term is not). The mirrored
/// term is 4 % to 30 % of the value across the image, so a tracer without it fails both.
#[test]
fn a_lamp_beside_a_mirror_lights_the_floor_twice() {
    let mut desc = scene("bdpt");
    desc["render"]["spp"] = json!(4096);
    let loaded = load_str(&desc.to_string(), None, Path::new("."), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let out = render_loaded(&loaded, false);
    let mut errors = Vec::new();
    for j in 0..N {
        for i in 0..N {
            let expected = pixel_mean(&loaded, i, j, |x, z| term(x, z, 0.0) + RHO * term(x, z, 2.0));
            let got = out.beauty[j * N + i].r as f64;
            let e = got / expected - 1.0;
            assert!(e.abs() < 0.05, "pixel ({i}, {j}): {got}, expected {expected} (direct {})", pixel_mean(&loaded, i, j, |x, z| term(x, z, 0.0)));
            errors.push(e);
        }
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let spread = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (errors.len() - 1) as f64).sqrt();
    eprintln!("bdpt, lamp beside a mirror: mean relative error {mean:.4}, spread {spread:.4}");
    assert!(mean.abs() < 0.01, "mean relative error {mean}");
}

/// `path` shows the direct term only: next-event estimation cannot connect through the mirror,
/// and BSDF sampling cannot hit a point light. With one light and a diffuse floor a sample's
/// value depends only on its film point, so the only error is the stratified estimate of the
/// pixel mean over a pixel a quarter metre wide: ±1.5 % at 16 spp, under 0.2 % at 1024; bound 1 %.
#[test]
fn path_shows_the_direct_term_alone() {
    let mut s = scene("path");
    s["render"]["spp"] = json!(1024);
    let loaded = load_str(&s.to_string(), None, Path::new("."), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let out = common::render_loaded(&loaded, false);
    for j in 0..N {
        for i in 0..N {
            let direct = pixel_mean(&loaded, i, j, |x, z| term(x, z, 0.0));
            let got = out.beauty[j * N + i].r as f64;
            assert!((got / direct - 1.0).abs() < 0.01, "pixel ({i}, {j}): {got}, direct {direct}");
        }
    }
}

/// `scene` with its integrator set to `integrator`.
fn with_integrator(scene: &Value, integrator: &str) -> Value {
    let mut s = scene.clone();
    s["render"]["integrator"] = json!(integrator);
    s
}

#[test]
fn lossless_spheres_vanish_in_a_white_furnace() {
    // As for `path` (path_integrator.rs): under a uniform background of radiance 1 a sphere
    // that loses no energy is invisible. Here the sky is also a light that light paths leave,
    // through the sphere (glass: the adjoint's η² on the light side) to an orthographic camera,
    // which only the camera side can reach. 8 seeds, < 5 SE.
    let cases = [
        ("diffuse", json!({"type": "diffuse", "reflectance": 1}), 1.0),
        ("mirror", json!({"type": "mirror"}), 1.0),
        ("glass", json!({"type": "dielectric", "ior": 1.5}), 1.0),
        ("rough glass", json!({"type": "pbr", "base_color": 1, "roughness": 0.4, "transmission": 1}), 0.02),
    ];
    for (name, material, view) in cases {
        let scene = json!({
            "film": {"width": 8, "height": 8},
            "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": view},
            "render": {"integrator": "bdpt", "spp": 16, "max_depth": -1},
            "background": 1,
            "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": material}]
        });
        let (mean, se) = seeded_mean(&scene, 8, 500);
        // Rough glass loses the energy of GGX's missing multiple scattering (at roughness 0.4
        // seen head-on, about 1 %; pbr_furnace.rs measures it): bound 3 %.
        let tolerance = if name == "rough glass" { 0.03 } else { 1e-4 };
        assert!((mean - 1.0).abs() < 5.0 * se + tolerance, "{name}: {mean} ± {se}");
    }
}

#[test]
fn inside_an_emitting_sphere_radiance_is_le_over_one_minus_albedo() {
    // Russian roulette on both subpaths ends the unbounded paths.
    common::emitting_sphere_is_le_over_one_minus_albedo("bdpt", 8);
}

#[test]
fn a_convex_object_under_a_uniform_background_reflects_albedo_times_background() {
    // L = a·Le on a diffuse sphere under a uniform sky Le: the sky reached from the camera side
    // (s = 0), sampled (s = 1) and leaving as light paths (s ≥ 2). 8 seeds, < 5 SE.
    let (le, a) = (0.8, 0.5);
    let scene = json!({
        "film": {"width": 4, "height": 4},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 0.5},
        "render": {"integrator": "bdpt", "spp": 32},
        "background": le,
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": a}}]
    });
    let (mean, se) = seeded_mean(&scene, 8, 500);
    assert!((mean - a * le).abs() < 5.0 * se + 1e-4, "{mean} ± {se}, expected {}", a * le);
}

/// Per-quadrant means over `renders` of `value` of each pixel, each with its standard error.
fn quadrant_stats(renders: &[RenderOutput], value: impl Fn(&lumos_core::color::Color) -> f64) -> Vec<(f64, f64)> {
    (0..4)
        .map(|q| {
            let means: Vec<f64> = renders
                .iter()
                .map(|o| {
                    let (w, h) = (o.width, o.height);
                    let inside = |i: usize| ((i % w >= w / 2) as usize) + 2 * ((i / w >= h / 2) as usize) == q;
                    let values: Vec<f64> = o.beauty.iter().enumerate().filter(|(i, _)| inside(*i)).map(|(_, c)| value(c)).collect();
                    values.iter().sum::<f64>() / values.len() as f64
                })
                .collect();
            common::mean_and_se(&means)
        })
        .collect()
}

/// Per-quadrant means of the red channel of `k` renders of `scene` (seeds from 700), each with
/// its standard error.
fn quadrant_means(scene: &Value, k: u64) -> Vec<(f64, f64)> {
    let renders: Vec<RenderOutput> = (0..k).map(|s| render_json(scene, 700 + s, false)).collect();
    quadrant_stats(&renders, |c| c.r as f64)
}

/// The scene of path_integrator.rs's comparison with `local`: one light, one Phong sphere,
/// nothing to interreflect; `camera` replaces the pinhole.
fn one_light_scene(light: Value, integrator: &str, spp: u64, camera: Option<Value>) -> Value {
    json!({
        "film": {"width": 32, "height": 24},
        "camera": camera.unwrap_or(json!({"type": "perspective", "position": [0, 0.5, 4], "look_at": [0, 0, 0], "fov": 40})),
        "render": {"spp": spp, "integrator": integrator, "light_samples": 4},
        "lights": [light],
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "phong", "kd": [0.6, 0.4, 0.2], "ks": 0.3, "shininess": 20}}]
    })
}

#[test]
fn bdpt_equals_local_under_every_light_type() {
    // With one light and one convex object the only light is direct: `local` computes it (exact
    // for punctual lights), and `bdpt` weighs next-event estimation (s = 1) against light
    // tracing (t = 1) and, for the area light, hitting it (s = 0). Each quadrant's mean over 8
    // seeds must agree with local's within 5 standard errors of their difference (plus 1e-4
    // relative for local's own rounding); 4 quadrants × 7 cases.
    let thin_lens = json!({"type": "perspective", "position": [0, 0.5, 4], "look_at": [0, 0, 0], "fov": 40, "aperture_radius": 0.15, "focus_distance": 3.2});
    let cases = [
        (json!({"type": "point", "position": [2, 3, 2], "intensity": 8}), None),
        (json!({"type": "point", "position": [2, 3, 2], "intensity": 8, "attenuation": [0.5, 0.2, 0.5]}), None),
        (json!({"type": "directional", "direction": [-1, -2, -1], "intensity": 1.5}), None),
        (json!({"type": "spot", "position": [1, 3, 2], "target": [0, 0, 0], "intensity": 9, "cutoff": 25, "falloff_start": 15, "exponent": 1}), None),
        (json!({"type": "photometric", "position": [0.5, 3, 1.5], "direction": [0, -1, 0], "profile": "builtin:asymmetric", "intensity": 0.004}), None),
        (json!({"type": "area", "radiance": 6, "shape": {"shape": "quad", "origin": [0.5, 2.5, 0.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}}), None),
        (json!({"type": "point", "position": [2, 3, 2], "intensity": 8}), Some(thin_lens)),
    ];
    for (light, camera) in cases {
        let local = quadrant_means(&one_light_scene(light.clone(), "local", 4, camera.clone()), 4);
        let bdpt = quadrant_means(&one_light_scene(light.clone(), "bdpt", 8, camera.clone()), 8);
        for (q, ((ml, sl), (mb, sb))) in local.iter().zip(&bdpt).enumerate() {
            assert!((ml - mb).abs() < 5.0 * (sl * sl + sb * sb).sqrt() + 1e-4 * ml, "{light} quadrant {q}: local {ml} ± {sl} vs bdpt {mb} ± {sb}");
        }
        assert!(local.iter().any(|(m, _)| *m > 0.01), "{light} lights the sphere");
    }
}

#[test]
fn an_environment_map_lights_a_floor_as_path_does() {
    // A floor under an equirectangular sky with a bright spot: bdpt (the sky sampled, hit and
    // leaving as light paths through the entry disc) against path, which
    // path_integrator.rs checks against the closed form. Image means over 8 seeds each, within
    // 5 SE of their difference.
    let image = common::spotted_sky();
    let dir = std::env::temp_dir().join(format!("lumos-bdpt-env-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    lumos_scene::image_io::write_image(&dir.join("sky.pfm"), &image, 0.0).unwrap();
    let scene = |integrator: &str| {
        json!({
            "film": {"width": 8, "height": 8},
            "camera": {"type": "perspective", "position": [0, 3, 3], "look_at": [0, 0, 0], "fov": 50},
            "render": {"integrator": integrator, "spp": 32, "max_depth": 2},
            "background": {"image": "sky.pfm", "rotate": 40},
            "objects": [
                {"shape": "quad", "origin": [-2, 0, 2], "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": {"type": "diffuse", "reflectance": 0.7}},
                {"shape": "sphere", "center": [0, 0.5, 0], "radius": 0.5, "material": {"type": "diffuse", "reflectance": 0.5}}
            ]
        })
    };
    let mean_of = |integrator: &str| {
        let means: Vec<f64> = (0..8)
            .map(|s| {
                let text = scene(integrator).to_string();
                let loaded = load_str(&text, None, &dir, &Overrides { seed: Some(60 + s), ..Default::default() }).unwrap_or_else(|e| panic!("{e}"));
                let out = render_loaded(&loaded, false);
                out.beauty.iter().map(|c| c.r as f64).sum::<f64>() / out.beauty.len() as f64
            })
            .collect();
        common::mean_and_se(&means)
    };
    let ((mp, sp), (mb, sb)) = (mean_of("path"), mean_of("bdpt"));
    assert!((mp - mb).abs() < 5.0 * (sp * sp + sb * sb).sqrt(), "path {mp} ± {sp} vs bdpt {mb} ± {sb}");
}

#[test]
fn cornell_box_matches_mitsuba_3() {
    // The block-level t-test and the image mean of path_integrator.rs (Šidák-corrected over
    // 256 blocks × 3 channels at α = 0.01), with bdpt: 16 batches of 16 spp.
    cornell_box_against("cornell-box-mitsuba.pfm", "cornell-box-mitsuba-var1024.pfm", false, 16, Some(IntegratorDesc::Bdpt));
}

/// A lamp (point light, intensity I) at the centre of a clear glass ball (radius 0.5), at the
/// centre of a closed diffuse sphere of albedo ρ and radius R, the camera between them looking
/// at the wall. Whatever the glass does it absorbs nothing, so all the power Φ = 4π·πI (lumos's
/// units) leaving the lamp is absorbed by the wall: the wall's irradiance E satisfies
/// (1 − ρ)·E·4πR² = Φ, and by symmetry its radiance is uniform, ρE/π = ρI/((1 − ρ)R²).
/// Next-event estimation cannot see the lamp through the glass: only light paths carry it.
fn lamp_in_glass(glass: bool) -> Value {
    let mut objects = vec![json!({"shape": "sphere", "center": [0, 0, 0], "radius": 2, "material": {"type": "diffuse", "reflectance": 0.5}})];
    if glass {
        objects.push(json!({"shape": "sphere", "center": [0, 0, 0], "radius": 0.5, "material": {"type": "dielectric", "ior": 1.5}}));
    }
    json!({
        "film": {"width": 8, "height": 8},
        "camera": {"type": "perspective", "position": [0, 0, 0.9], "look_at": [0, 0, 2], "fov": 60},
        "render": {"integrator": "bdpt", "spp": 256, "max_depth": -1},
        "lights": [{"type": "point", "position": [0, 0, 0], "intensity": 1}],
        "objects": objects
    })
}

#[test]
fn a_lamp_in_a_glass_ball_in_a_closed_room_conserves_its_power() {
    // 8 seeds; < 5 SE (t, 7 dof) from ρI/((1 − ρ)R²) = 0.25, with and without the ball; the
    // standard error must stay under 2 % (the estimate is not just noise).
    let expected = 0.5 * 1.0 / (0.5 * 4.0);
    for glass in [false, true] {
        let (mean, se) = seeded_mean(&lamp_in_glass(glass), 8, 900);
        eprintln!("lamp in a closed room (glass ball: {glass}): {mean:.5} ± {se:.5}, expected {expected}");
        assert!((mean - expected).abs() < 5.0 * se, "glass {glass}: {mean} ± {se}, expected {expected}");
        assert!(se < 0.02 * expected, "se {se}");
    }
    // `path` finds none of the lamp's light through the glass (L S S D… E): the wall is black.
    let (mean, _) = seeded_mean(&with_integrator(&lamp_in_glass(true), "path"), 2, 900);
    assert!(mean < 1e-6, "path through glass: {mean}");
}

/// A small scene with an area light (which every strategy can reach), a diffuse floor and a
/// glossy sphere, seen through a pinhole.
fn strategy_scene() -> Value {
    json!({
        "film": {"width": 8, "height": 6},
        "camera": {"type": "perspective", "position": [0, 1.2, 3.5], "look_at": [0, 0.4, 0], "fov": 45},
        "render": {"integrator": "bdpt", "spp": 1024},
        "objects": [
            {"shape": "quad", "origin": [-2, 0, 2], "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": {"type": "diffuse", "reflectance": 0.7}},
            {"shape": "sphere", "center": [0.2, 0.5, 0], "radius": 0.5, "material": {"type": "phong", "kd": 0.4, "ks": 0.4, "shininess": 10}},
            {"shape": "quad", "origin": [-0.8, 1.8, 0.6], "edge_u": [0, 0, -0.8], "edge_v": [0.8, 0, 0], "material": {"type": "emitter", "radiance": 8}}
        ]
    })
}

/// Renders `loaded` with `integrator` (its settings, seed `seed`).
fn render_with(loaded: &LoadedScene, integrator: &dyn Integrator, seed: u64) -> RenderOutput {
    let settings = lumos_core::render::RenderSettings { seed, ..loaded.config.settings(false) };
    let out = render(&loaded.scene, integrator, &settings, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(out.stats.nonfinite, 0);
    out
}

#[test]
fn each_strategy_alone_makes_the_same_image() {
    // The paths of n vertices (n − 2 scattering events) are made by the n strategies s + t = n,
    // t ≥ 1; each alone, unweighted, is an unbiased estimate of their light. For n = 3 and 4,
    // every strategy's mean over the left and right halves of the image (8 seeds) agrees with
    // next-event estimation's (s = 1, the least noisy here) within 5 standard errors of their
    // difference (t, 7 dof), and the weighted sum of all (the difference of renders at depths
    // n − 2 and n − 3) agrees too.
    let loaded = load_str(&strategy_scene().to_string(), None, Path::new("."), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let halves = |o: &RenderOutput| -> [f64; 2] {
        let w = o.width;
        let mut sums = [0.0; 2];
        for (i, c) in o.beauty.iter().enumerate() {
            sums[(i % w >= w / 2) as usize] += c.r as f64;
        }
        sums.map(|s| s / (o.beauty.len() / 2) as f64)
    };
    let stats = |integrator: &Bdpt| -> [(f64, f64); 2] {
        let renders: Vec<[f64; 2]> = (0..8).map(|s| halves(&render_with(&loaded, integrator, 300 + s))).collect();
        [0, 1].map(|h| common::mean_and_se(&renders.iter().map(|r| r[h]).collect::<Vec<_>>()))
    };
    let agree = |what: &str, (m, s): (f64, f64), (mr, sr): (f64, f64)| {
        eprintln!("{what}: {m:.5} ± {s:.5}, next-event estimation {mr:.5} ± {sr:.5}");
        assert!((m - mr).abs() < 5.0 * (s * s + sr * sr).sqrt(), "{what}: {m} ± {s} vs {mr} ± {sr}");
    };
    for n in [3usize, 4] {
        let depth = n as u32 - 2;
        let nee = stats(&Bdpt { max_depth: Some(depth), strategy: Some((1, n - 1)) });
        for t in 1..=n {
            let s_count = n - t;
            let alone = stats(&Bdpt { max_depth: Some(depth), strategy: Some((s_count, t)) });
            for h in 0..2 {
                agree(&format!("n = {n}, (s, t) = ({s_count}, {t}), half {h}"), alone[h], nee[h]);
                assert!(alone[h].0 > 0.0, "the strategy finds light");
            }
        }
        let (all, shorter) = (stats(&Bdpt { max_depth: Some(depth), strategy: None }), stats(&Bdpt { max_depth: Some(depth - 1), strategy: None }));
        for h in 0..2 {
            let difference = (all[h].0 - shorter[h].0, (all[h].1.powi(2) + shorter[h].1.powi(2)).sqrt());
            agree(&format!("n = {n}, all strategies weighted, half {h}"), difference, nee[h]);
        }
    }
}

#[test]
fn renders_are_identical_on_any_number_of_threads() {
    // Splats from every tile land anywhere; the batches apply them in tile order, so the image
    // is the same bit for bit on 1 and 3 threads (the caustic scene at a small size).
    let mut desc: Value = serde_json::from_str(lumos_scene::builtin::get("caustic").unwrap()).unwrap();
    desc["film"] = json!({"width": 40, "height": 30});
    desc["render"]["spp"] = json!(16);
    desc["render"]["integrator"] = json!("bdpt");
    let loaded = load_str(&desc.to_string(), None, Path::new("."), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let bits = |threads: usize| -> Vec<[u32; 3]> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| render_loaded(&loaded, false)).beauty.iter().map(|c| c.to_array().map(f32::to_bits)).collect()
    };
    let one = bits(1);
    assert_eq!(one, bits(3));
    assert!(one.iter().all(|c| c.iter().all(|b| f32::from_bits(*b).is_finite())));
}

#[test]
fn spectral_glass_with_dispersion_vanishes_in_a_white_furnace() {
    // Spectral mode, dispersive glass: the hero wavelength alone goes on past the glass on
    // either subpath (weighted once by the wavelength count), and the lossless sphere is still
    // invisible under a white sky. 8 seeds, < 5 SE (+0.5 %: the RGB → spectrum round trip of
    // a white sky).
    let scene = json!({
        "film": {"width": 8, "height": 8},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 1.0},
        "render": {"integrator": "bdpt", "spp": 16, "max_depth": -1, "spectral": true},
        "background": 1,
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "dielectric", "ior": "SF11"}}]
    });
    let (mean, se) = seeded_mean(&scene, 8, 40);
    let (sky, _) = seeded_mean(&json!({"film": scene["film"], "camera": scene["camera"], "render": scene["render"], "background": 1}), 2, 40);
    assert!((mean - sky).abs() < 5.0 * se + 0.005 * sky, "{mean} ± {se}, the sky alone {sky}");
}

#[test]
fn bdpt_equals_path_on_every_material() {
    // Spheres of a rough conductor, a rough metallic pbr, a measured table (tabulated from a
    // glossy pbr), glossy Phong and a normal-mapped diffuse on a diffuse floor, under an area
    // light, a point light and a dim sky: nothing here needs a delta light seen by way of a
    // delta surface, so `path` converges and `bdpt` must agree with it. Quadrant means over 8
    // seeds within 5 standard errors of their difference.
    let dir = std::env::temp_dir().join(format!("lumos-bdpt-materials-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut bumps = lumos_scene::image_io::Image::new(8, 8);
    for y in 0..8 {
        for x in 0..8 {
            let t = (x as f32 * 0.8).sin() * 0.3;
            bumps.set(x, y, [0.5 + t, 0.5, 0.9]);
        }
    }
    lumos_scene::image_io::write_image(&dir.join("bumps.pfm"), &bumps, 0.0).unwrap();
    let scene = |integrator: &str| {
        json!({
            "film": {"width": 24, "height": 16},
            "camera": {"type": "perspective", "position": [0, 1.6, 4.5], "look_at": [0, 0.5, 0], "fov": 40},
            "render": {"integrator": integrator, "spp": 64, "max_depth": 4},
            "background": 0.1,
            "lights": [
                {"type": "point", "position": [-1.5, 2.5, 1.5], "intensity": 2},
                {"type": "area", "radiance": 4, "shape": {"shape": "quad", "origin": [0.5, 2.5, 0.5], "edge_u": [0, 0, -1], "edge_v": [1, 0, 0]}}
            ],
            "objects": [
                {"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "diffuse", "reflectance": 0.5}},
                {"shape": "sphere", "center": [-1.6, 0.4, 0], "radius": 0.4, "material": {"type": "conductor", "metal": "Au", "roughness": 0.3}},
                {"shape": "sphere", "center": [-0.8, 0.4, 0], "radius": 0.4, "material": {"type": "pbr", "base_color": [0.9, 0.6, 0.3], "metallic": 1, "roughness": 0.4}},
                {"shape": "sphere", "center": [0, 0.4, 0], "radius": 0.4, "material": {"type": "measured", "tabulate": {"type": "pbr", "base_color": [0.7, 0.1, 0.1], "roughness": 0.3}}},
                {"shape": "sphere", "center": [0.8, 0.4, 0], "radius": 0.4, "material": {"type": "phong", "kd": 0.4, "ks": 0.4, "shininess": 30}},
                {"shape": "sphere", "center": [1.6, 0.4, 0], "radius": 0.4, "material": {"type": "diffuse", "reflectance": 0.7, "normal_map": {"image": "bumps.pfm"}}}
            ]
        })
    };
    let means = |integrator: &str| -> Vec<(f64, f64)> {
        let renders: Vec<RenderOutput> = (0..8)
            .map(|s| {
                let loaded = load_str(&scene(integrator).to_string(), None, &dir, &Overrides { seed: Some(80 + s), ..Default::default() }).unwrap_or_else(|e| panic!("{e}"));
                render_loaded(&loaded, false)
            })
            .collect();
        quadrant_stats(&renders, |c| (c.r + c.g + c.b) as f64)
    };
    let (path, bdpt) = (means("path"), means("bdpt"));
    for (q, ((mp, sp), (mb, sb))) in path.iter().zip(&bdpt).enumerate() {
        eprintln!("quadrant {q}: path {mp:.5} ± {sp:.5}, bdpt {mb:.5} ± {sb:.5}");
        assert!((mp - mb).abs() < 5.0 * (sp * sp + sb * sb).sqrt(), "quadrant {q}: path {mp} ± {sp} vs bdpt {mb} ± {sb}");
    }
}

#[test]
fn the_terms_sum_to_the_image_and_splats_are_indirect() {
    // AOVs: the lamp seen directly is `emission`, everything else (light tracing's splats
    // included) `indirect`; the terms sum to the image (float rounding: 1e-4 relative).
    let mut desc = strategy_scene();
    desc["film"] = json!({"width": 16, "height": 12});
    desc["render"]["spp"] = json!(16);
    let loaded = load_str(&desc.to_string(), None, Path::new("."), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let out = render_loaded(&loaded, true);
    // The terms (the denoiser's features follow them in the AOVs).
    let terms = &out.terms.as_ref().expect("terms kept")[..lumos_core::integrator::TERM_NAMES.len()];
    let names = lumos_core::integrator::TERM_NAMES;
    let (emission, indirect) = (names.iter().position(|n| *n == "emission").unwrap(), names.iter().position(|n| *n == "indirect").unwrap());
    let mut lit = 0;
    for (i, c) in out.beauty.iter().enumerate() {
        let sum = terms.iter().fold(lumos_core::color::Color::BLACK, |a, t| a + t[i]);
        assert!((sum - *c).map(f32::abs).max_channel() <= 1e-4 * c.max_channel().max(1e-3), "pixel {i}: terms {sum:?} vs image {c:?}");
        for (k, t) in terms.iter().enumerate() {
            assert!(k == emission || k == indirect || t[i].max_channel() == 0.0, "pixel {i}: term {} is {:?}", names[k], t[i]);
        }
        lit += (terms[indirect][i].max_channel() > 0.0) as usize;
    }
    assert!(lit > out.beauty.len() / 2, "the floor is lit: {lit} pixels");
    // At least one of a pixel's 16 samples sees the lamp (radiance 8) directly.
    assert!(terms[emission].iter().any(|c| c.max_channel() >= 0.5), "the lamp is seen");
}
