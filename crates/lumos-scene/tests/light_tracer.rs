//! Light tracing (issue #17's first strategy, `lumos_core::integrator::LightTracer`): a point
//! light beside a planar mirror over a white Lambertian floor. The floor shows the direct term
//! I·cos θ/d² plus ρ times the term of the light's mirror image, point by point; `path` cannot
//! sample the mirrored light (L S D E) and shows the direct term alone.

mod common;

use lumos_core::integrator::{Integrator, LightTracer};
use lumos_core::render::render;
use lumos_scene::{load_str, Overrides};
use serde_json::json;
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
        "render": {"integrator": integrator, "spp": 65536, "max_depth": 2},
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

/// Light tracing: each pixel is the mean of its splats over 65 536 light paths per pixel of the
/// image (4.2 M paths), against the closed form averaged over each pixel's floor patch: the
/// spread of (measured − expected)/expected over the 64 pixels is 0.19 % (printed), its mean
/// −0.01 %. Bound per pixel 5 %, on the mean over the pixels 1 % (40 standard errors of that
/// mean: the bound is loose, the missing term is not). The mirrored term is 4 % to 30 % of the
/// value across the image, so a tracer without it fails both.
#[test]
fn a_lamp_beside_a_mirror_lights_the_floor_twice() {
    let loaded = load_str(&scene("path").to_string(), None, Path::new("."), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let settings = loaded.config.settings(false);
    let tracer = LightTracer { max_depth: Some(2) };
    let out = render(&loaded.scene, &tracer as &dyn Integrator, &settings, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(out.stats.nonfinite, 0);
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
    eprintln!("light tracer: mean relative error {mean:.4}, spread {spread:.4}");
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
