//! The GPU's `local` against the CPU's, on the closed-form scenes of the local integrator's own
//! tests and on a scene with every shape, light and material the GPU renders: every pixel
//! within 1e-4 relative (issue #21), on whatever adapter wgpu finds (Mesa's lavapipe on the
//! test machines: `make test` installs it).
//!
//! The two sides run the same formulas in f32, the GPU's in a different order in places (world
//! space instead of the shading frame), so pixels differ by rounding: about 10⁻⁷ relative,
//! times the Phong exponent where the lobe is steep. A pixel whose samples meet different
//! primitives on the two sides (a ray through an edge shared by two triangles) would differ by
//! far more; the watertight test on both sides makes that as rare as on the CPU alone, and the
//! count of such pixels is bounded too.

mod common;

use common::{assert_aovs_match, assert_close, cpu_render, gpu, load};
use lumos_core::render::RenderOutput;
use lumos_gpu::{check, GpuError, GpuIntegrator};
use lumos_scene::{load_str, LoadedScene, Overrides};
use serde_json::{json, Value};
use std::path::Path;

/// `local` as the scene configures it.
fn local(loaded: &LoadedScene) -> GpuIntegrator {
    GpuIntegrator::of(&loaded.config).expect("a `local` scene")
}

fn cpu(loaded: &LoadedScene) -> RenderOutput {
    cpu_render(loaded, false)
}

fn gpu_render(loaded: &LoadedScene) -> RenderOutput {
    common::gpu_render(loaded, false)
}

/// A room of every shape the GPU renders (a quad floor, a sphere, a disc, a box of triangles)
/// under directional, point and spot lights and an ambient light, in `diffuse` and `phong`
/// materials (both Phong lobes, several exponents) and a mirror (which `local` shows black: it
/// has no local terms).
fn showcase(camera: Value, spp: u64) -> Value {
    json!({
        "film": {"width": 64, "height": 48},
        "camera": camera,
        "render": {"integrator": "local", "spp": spp, "seed": 7},
        "background": [0.05, 0.1, 0.2],
        "materials": {
            "floor": {"type": "diffuse", "reflectance": [0.7, 0.6, 0.5]},
            "shiny": {"type": "phong", "kd": [0.2, 0.3, 0.6], "ks": [0.5, 0.5, 0.5], "shininess": 40, "ka": [0.1, 0.1, 0.1]},
            "soft": {"type": "phong", "kd": [0.6, 0.2, 0.2], "ks": [0.3, 0.3, 0.3], "shininess": 5, "normalized": true},
            "mirror": {"type": "mirror", "reflectance": [0.9, 0.9, 0.9]}
        },
        "lights": [
            {"type": "ambient", "intensity": [0.2, 0.2, 0.2]},
            {"type": "directional", "direction": [-0.3, -1, -0.2], "intensity": [0.8, 0.8, 0.7]},
            {"type": "point", "position": [1.5, 2, 1], "intensity": [3, 3, 3]},
            {"type": "spot", "position": [-1, 3, 0.5], "direction": [0.2, -1, -0.1], "cutoff": 35, "falloff_start": 20, "intensity": [6, 5, 4], "attenuation": [0.5, 0.2, 0.5]}
        ],
        "objects": [
            {"shape": "quad", "origin": [-3, 0, 3], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "floor"},
            {"shape": "sphere", "center": [0.6, 0.7, -0.3], "radius": 0.7, "material": "shiny"},
            {"shape": "disc", "center": [-1.2, 0.01, 0.8], "normal": [0, 1, 0], "radius": 0.5, "material": "mirror"},
            {"shape": "box", "min": [-1, 0, -1], "max": [1, 1, 1], "transform": {"rotate": {"axis": [0, 1, 0], "angle": 30}, "scale": 0.5, "translate": [-1.2, 0, -0.8]}, "material": "soft"}
        ]
    })
}

#[test]
fn local_matches_the_cpu_on_every_shape_light_and_material() {
    let perspective = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45});
    let loaded = load(&showcase(perspective, 4));
    let (c, g) = (cpu(&loaded), gpu_render(&loaded));
    // Not a blank image: the lights reach the floor.
    assert!(g.beauty.iter().any(|p| p.r > 0.3), "the image is lit");
    assert_close(&c, &g, 1e-4, 2);
}

#[test]
fn local_matches_the_cpu_through_an_orthographic_camera() {
    let ortho = json!({"type": "orthographic", "position": [0, 8, 0.01], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 6});
    let loaded = load(&showcase(ortho, 2));
    assert_close(&cpu(&loaded), &gpu_render(&loaded), 1e-4, 2);
}

/// Area lights in `local`: a quad, a disc, a sphere (sampled by the cone it subtends) and an
/// emissive box (twelve triangles, chosen by area), 16 stratified samples each per shading
/// point, the CPU's numbers: every pixel within 1e-4 relative of the CPU's.
#[test]
fn local_with_area_lights_matches_the_cpu() {
    let scene = json!({
        "film": {"width": 48, "height": 36},
        "camera": {"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45},
        "render": {"integrator": "local", "spp": 2, "seed": 11, "light_samples": 16},
        "materials": {
            "floor": {"type": "diffuse", "reflectance": [0.7, 0.6, 0.5]},
            "shiny": {"type": "phong", "kd": [0.2, 0.3, 0.6], "ks": [0.5, 0.5, 0.5], "shininess": 30}
        },
        "lights": [
            {"type": "area", "shape": {"shape": "quad", "origin": [-1.5, 2.5, -0.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}, "radiance": [3, 3, 3]},
            {"type": "area", "shape": {"shape": "disc", "center": [1.5, 2, 0.5], "normal": [0, -1, 0], "radius": 0.4}, "radiance": [2, 1.5, 1]},
            {"type": "area", "shape": {"shape": "sphere", "center": [0.5, 2.2, -1.5], "radius": 0.3}, "radiance": [4, 4, 5]}
        ],
        "objects": [
            {"shape": "quad", "origin": [-3, 0, 3], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "floor"},
            {"shape": "sphere", "center": [0.6, 0.7, -0.3], "radius": 0.7, "material": "shiny"},
            {"shape": "box", "min": [-1.6, 0.1, 0.6], "max": [-1.2, 0.5, 1.0], "material": {"type": "emitter", "radiance": [1, 2, 1]}}
        ]
    });
    let loaded = load(&scene);
    let (c, g) = (cpu(&loaded), gpu_render(&loaded));
    assert!(g.beauty.iter().any(|p| p.r > 0.2), "the lights reach the floor");
    assert_close(&c, &g, 1e-4, 2);
}

/// The closed form itself: a white Lambertian floor under a directional light at 60° from the
/// normal shows I·cos 60° everywhere (docs/scene-format.md, "Units": irradiance π·I).
#[test]
fn lambert_floor_under_a_directional_light_is_i_cos_theta() {
    let scene = json!({
        "film": {"width": 16, "height": 16},
        "camera": {"type": "orthographic", "position": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 4},
        "render": {"integrator": "local", "spp": 1},
        "lights": [{"type": "directional", "direction": [0, -0.5, -0.8660254], "intensity": 2}],
        "objects": [{"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "diffuse", "reflectance": 1}}]
    });
    let g = gpu_render(&load(&scene));
    for p in &g.beauty {
        assert!((p.r - 2.0 * 0.5).abs() < 1e-5, "{p:?}");
    }
}

/// The same seed gives the same image, run after run.
#[test]
fn gpu_renders_are_deterministic() {
    let perspective = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45});
    let loaded = load(&showcase(perspective, 3));
    let (a, b) = (gpu_render(&loaded), gpu_render(&loaded));
    assert!(a.beauty == b.beauty, "two renders of one seed differ");
}

/// What the GPU does not render yet is refused, with what is missing named.
#[test]
fn unsupported_scenes_are_refused_with_their_reason() {
    let perspective = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45});
    let base = showcase(perspective, 1);
    let cases: Vec<(Value, &str)> = vec![
        ({ let mut s = base.clone(); s["render"]["spectral"] = json!(true); s }, "spectral mode"),
    ];
    for (scene, reason) in cases {
        let loaded = load(&scene);
        match check(&loaded.scene, local(&loaded), &loaded.config.settings(false)) {
            Err(GpuError::Unsupported(what)) => assert!(what.contains(reason), "{what:?} should name {reason:?}"),
            other => panic!("expected a refusal naming {reason:?}, got {other:?}"),
        }
    }
}

/// The pixel filters (sampled: the sampler's first pair through the filter's table, each
/// sample weighted by sign): every pixel within 1e-4 relative of the CPU's, with each filter.
#[test]
fn pixel_filters_match_the_cpu() {
    let perspective = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45});
    for filter in ["triangle", "gaussian", "mitchell", "lanczos"] {
        let mut scene = showcase(perspective.clone(), 4);
        scene["film"]["filter"] = json!(filter);
        let loaded = load(&scene);
        eprintln!("{filter}");
        assert_close(&cpu(&loaded), &gpu_render(&loaded), 1e-4, 2);
    }
}

/// The camera's response (an exposure in stops with the photographic settings, and a white
/// balance from illuminant A): every pixel within 1e-4 relative of the CPU's, which applies it
/// per sample (the GPU to the means), the AOVs too.
#[test]
fn exposure_and_white_balance_match_the_cpu() {
    let camera = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45, "exposure": {"iso": 400, "shutter": 0.25, "f_number": 2.8}});
    let mut scene = showcase(camera, 2);
    scene["film"]["white_balance"] = json!("A");
    let loaded = load(&scene);
    let (c, g) = (cpu_render(&loaded, true), common::gpu_render(&loaded, true));
    assert_close(&c, &g, 1e-4, 2);
    assert_aovs_match(&c, &g, 2);
    let plain = cpu(&load(&showcase(json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45}), 2)));
    // π/4 · 0.25/2.8² · 400/K = 0.184; the balance keeps the luminance of greys, near enough
    // that of these colours.
    let y = |o: &RenderOutput| o.beauty.iter().map(|p| 0.2126 * p.r + 0.7152 * p.g + 0.0722 * p.b).sum::<f32>();
    let ratio = y(&g) / y(&plain);
    assert!((ratio - 0.184).abs() < 0.02, "the exposure scales the luminance by {ratio}");
}

/// `--clamp` under a camera response (an exposure and a white balance): the limit applies to
/// the film's value, after the response, on both sides (the GPU compares the largest channel
/// of M·L, M the response's matrix, where the CPU compares that of its film value): every
/// pixel within 1e-4 relative of the CPU's, the AOVs too, with a limit that clamps a good part
/// of the image.
#[test]
fn clamping_under_a_camera_response_matches_the_cpu() {
    let camera = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45, "exposure": {"stops": 2}});
    let mut scene = showcase(camera, 2);
    scene["film"]["white_balance"] = json!(4000);
    let loaded = load(&scene);
    let c = &loaded.config;
    let integrator = lumos_scene::build::integrator(c);
    let render = |clamp: Option<f32>| {
        let mut settings = c.settings(true);
        settings.clamp = clamp;
        let cpu = lumos_core::render::render(&loaded.scene, integrator.as_ref(), &settings, &|_, _| {}, &std::sync::atomic::AtomicBool::new(false)).unwrap();
        let gpu = common::gpu().render(&loaded.scene, local(&loaded), &settings).unwrap_or_else(|e| panic!("{e}"));
        (cpu, gpu)
    };
    let (free, _) = render(None);
    let (c, g) = render(Some(1.0));
    assert_close(&c, &g, 1e-4, 2);
    assert_aovs_match(&c, &g, 2);
    let clamped = free.beauty.iter().filter(|p| p.r.max(p.g).max(p.b) > 1.0 + 1e-3).count();
    assert!(clamped * 10 > free.beauty.len(), "{clamped} of {} pixels brighter than the limit", free.beauty.len());
    assert!(g.beauty.iter().all(|p| p.r.max(p.g).max(p.b) <= 1.0 + 1e-4), "a GPU pixel above the limit");
}

/// A film in XYZ (`film.color_space: "xyz"`): the GPU's means go through the same map as the
/// CPU's samples, every pixel within 1e-4 relative; and it is XYZ, not sRGB: the luminance
/// channel Y is the sRGB image's 0.2126 R + 0.7152 G + 0.0722 B.
#[test]
fn an_xyz_film_matches_the_cpu() {
    let camera = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45});
    let mut scene = showcase(camera.clone(), 2);
    scene["film"]["color_space"] = json!("xyz");
    let loaded = load(&scene);
    let (c, g) = (cpu_render(&loaded, true), common::gpu_render(&loaded, true));
    assert_close(&c, &g, 1e-4, 2);
    assert_aovs_match(&c, &g, 2);
    let srgb = common::gpu_render(&load(&showcase(camera, 2)), false);
    let (mut y, mut luminance) = (0.0f64, 0.0f64);
    for (x, s) in g.beauty.iter().zip(&srgb.beauty) {
        y += f64::from(x.g);
        luminance += f64::from(0.2126 * s.r + 0.7152 * s.g + 0.0722 * s.b);
    }
    assert!((y / luminance - 1.0).abs() < 1e-3, "Y sums to {y}, the sRGB image's luminance to {luminance}");
    let differs = g.beauty.iter().zip(&srgb.beauty).any(|(x, s)| (x.r - s.r).abs() > 1e-3 * s.r.abs().max(0.1));
    assert!(differs, "the XYZ film is not the sRGB one");
}

/// Measured BRDFs in `local` (the Rusinkiewicz angles, the table's trilinear lookup, all of it
/// the `diffuse` term): every pixel within 1e-4 relative of the CPU's, the AOVs too.
#[test]
fn measured_brdfs_match_the_cpu() {
    let loaded = load(&common::measured_scene("local", 2));
    let (c, g) = (cpu_render(&loaded, true), common::gpu_render(&loaded, true));
    assert!(g.beauty.iter().any(|p| p.r > 0.3), "the image is lit");
    assert_close(&c, &g, 1e-4, 2);
    assert_aovs_match(&c, &g, 2);
}

/// The AOVs: the terms of the local equation and the denoiser's features, each layer within
/// 1e-4 of the CPU's (the features pixel by pixel too), and the terms summing to the image.
#[test]
fn local_aovs_match_the_cpu() {
    let perspective = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45});
    let loaded = load(&showcase(perspective, 2));
    let (cpu, gpu) = (cpu_render(&loaded, true), common::gpu_render(&loaded, true));
    assert_aovs_match(&cpu, &gpu, 2);
    let gt = gpu.terms.as_ref().expect("GPU AOVs");
    assert!(gt[5].iter().any(|a| a.r > 0.1) && gt[6].iter().any(|n| n.g > 0.5), "albedo and normal are drawn");
}

/// Every built-in scene either renders on the GPU with its own integrator (`local`, `whitted`
/// and `path` so far) or is refused with its reason; none fails otherwise.
#[test]
fn every_built_in_scene_renders_or_is_refused_with_its_reason() {
    let (mut rendered, mut refused) = (Vec::new(), Vec::new());
    for name in lumos_scene::builtin::names() {
        let source = lumos_scene::builtin::get(name).expect("listed");
        let overrides = Overrides { width: Some(24), height: Some(16), spp: Some(1), ..Default::default() };
        let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
        let loaded = load_str(source, None, &scenes, &overrides).unwrap_or_else(|e| panic!("{name}: {e}"));
        let c = &loaded.config;
        let integrator = match GpuIntegrator::of(c) {
            Ok(i) => i,
            Err(GpuError::Unsupported(why)) => {
                refused.push((name, why));
                continue;
            }
            Err(e) => panic!("{name}: {e}"),
        };
        match gpu().render(&loaded.scene, integrator, &c.settings(false)) {
            Ok(out) => {
                assert!(out.beauty.iter().all(|c| c.r.is_finite() && c.g.is_finite() && c.b.is_finite()), "{name}: a pixel is not finite");
                rendered.push(name);
            }
            Err(GpuError::Unsupported(why)) => {
                assert!(!why.is_empty(), "{name}: a refusal names its reason");
                refused.push((name, why));
            }
            Err(e) => panic!("{name}: {e}"),
        }
    }
    eprintln!("on the GPU: {rendered:?}; refused: {refused:?}");
    // The built-in scenes made for what the GPU has render.
    for name in ["phong-grid", "phong-terms", "lambert-spheres", "point-light", "spotlight", "directional-ambient", "ambient-only", "cornell-box", "color-bleeding", "veach-mis", "furnace", "area-light", "shadows", "soft-shadows", "whitted", "refraction", "mirrors", "pbr-spheres", "photometric", "measured"] {
        assert!(rendered.contains(&name), "{name} should render on the GPU (rendered: {rendered:?}; refused: {refused:?})");
    }
}

/// Progress rises band by band to the total; a raised cancel flag stops the render.
#[test]
fn progress_reaches_the_total_and_cancel_stops() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Mutex;
    let perspective = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45});
    let mut scene = showcase(perspective, 2);
    scene["film"] = json!({"width": 40, "height": 100});
    let loaded = load(&scene);
    let settings = loaded.config.settings(false);
    let seen = Mutex::new(Vec::new());
    gpu().render_with(&loaded.scene, local(&loaded), &settings, &|done, total| seen.lock().unwrap().push((done, total)), &AtomicBool::new(false)).unwrap();
    let seen = seen.into_inner().unwrap();
    let total = 40 * 100 * 2;
    assert_eq!(seen.len(), 4, "one report per band of 32 rows: {seen:?}");
    assert!(seen.windows(2).all(|w| w[0].0 < w[1].0) && seen.iter().all(|&(_, t)| t == total), "{seen:?}");
    assert_eq!(seen.last().unwrap().0, total);
    let r = gpu().render_with(&loaded.scene, local(&loaded), &settings, &|_, _| {}, &AtomicBool::new(true));
    assert!(matches!(r, Err(GpuError::Cancelled)), "{:?}", r.map(|o| o.width));
}

/// Textures (checkerboards and images, both filters and wraps), normal maps and smooth meshes
/// with their own uvs: every pixel within 1e-4 of the CPU's `local`, the AOVs too.
#[test]
fn textures_normal_maps_and_smooth_meshes_match_the_cpu() {
    common::assert_textured_scene_matches_the_cpu("local");
}

/// `pbr` (dielectric, metal, a metallic-roughness map, rough glass lit through) and rough and
/// smooth conductors in `local`: every pixel within 1e-4 of the CPU's, the AOVs too.
#[test]
fn pbr_and_conductors_match_the_cpu() {
    let loaded = load(&common::microfacet_scene("local", 2));
    let (c, g) = (cpu_render(&loaded, true), common::gpu_render(&loaded, true));
    assert!(g.beauty.iter().any(|p| p.max_channel() > 0.3), "the spheres are lit");
    assert_close(&c, &g, 1e-4, 2);
    assert_aovs_match(&c, &g, 2);
}

/// Photometric lights (the built-in profiles: a rotationally symmetric downlight, an asymmetric
/// one and a wall pack aimed sideways): every pixel within 1e-4 of the CPU's `local`, which
/// looks the candela up in f64 (the GPU in f32: its angles differ in the last bits).
#[test]
fn photometric_lights_match_the_cpu() {
    let scene = json!({
        "film": {"width": 48, "height": 36},
        "camera": {"type": "perspective", "position": [0, 1.5, 3.8], "look_at": [0, 1.0, -2], "fov": 70},
        "render": {"integrator": "local", "spp": 1},
        "materials": {"white": {"type": "phong", "kd": 0.75, "ks": 0.2, "shininess": 20}},
        "lights": [
            {"type": "photometric", "position": [-1.5, 2.9, -1.2], "profile": "builtin:downlight", "intensity": 0.01},
            {"type": "photometric", "position": [0.6, 2.9, -2.2], "profile": "builtin:asymmetric", "intensity": 0.001},
            {"type": "photometric", "position": [2.8, 2.0, -2.4], "direction": [-1, -0.3, 0], "c0": [0, 1, 0], "profile": "builtin:wallpack", "intensity": 0.02}
        ],
        "objects": [
            {"shape": "quad", "origin": [-3, 0, 4], "edge_u": [6, 0, 0], "edge_v": [0, 0, -8], "material": "white"},
            {"shape": "quad", "origin": [-3, 0, -4], "edge_u": [6, 0, 0], "edge_v": [0, 3, 0], "material": "white"},
            {"shape": "quad", "origin": [-3, 0, 4], "edge_u": [0, 0, -8], "edge_v": [0, 3, 0], "material": "white"},
            {"shape": "sphere", "center": [0.3, 0.5, -1.5], "radius": 0.5, "material": "white"}
        ]
    });
    let loaded = load(&scene);
    let (c, g) = (cpu(&loaded), gpu_render(&loaded));
    assert!(g.beauty.iter().any(|p| p.r > 0.2), "the lights reach the room");
    assert_close(&c, &g, 1e-4, 2);
}

/// An environment map seen directly (and through nothing else: `local` does not light by it):
/// every pixel within 1e-4 of the CPU's, the sphere in front lit by a point light.
#[test]
fn environment_map_seen_directly_matches_the_cpu() {
    let scene = json!({
        "film": {"width": 48, "height": 24},
        "camera": {"type": "perspective", "position": [0, 0.5, 0], "look_at": [0, 0.6, -1], "fov": 120},
        "render": {"integrator": "local", "spp": 2},
        "background": {"image": common::sky_map(), "rotate": 30},
        "lights": [{"type": "point", "position": [1, 2, 0], "intensity": 2}],
        "objects": [{"shape": "sphere", "center": [0, 0.3, -2], "radius": 0.5, "material": {"type": "diffuse", "reflectance": 0.6}}]
    });
    let loaded = load(&scene);
    let (c, g) = (cpu_render(&loaded, true), common::gpu_render(&loaded, true));
    assert!(g.beauty.iter().any(|p| p.b > 0.5), "the sky is seen");
    assert_close(&c, &g, 1e-4, 2);
    assert_aovs_match(&c, &g, 2);
}

/// A thin-lens camera (the lens point drawn first from the stream, as on the CPU): every pixel
/// of the defocused showcase within 1e-4 of the CPU's.
#[test]
fn thin_lens_matches_the_cpu() {
    let lens = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45, "aperture_radius": 0.15, "focus_distance": 5.4});
    let loaded = load(&showcase(lens, 4));
    let (c, g) = (cpu(&loaded), gpu_render(&loaded));
    assert_close(&c, &g, 1e-4, 2);
}

/// Textured emitters (a checkered quad lamp, an image on an emissive sphere, an emissive
/// textured mesh) seen directly and lighting the room through their sampled points' textures:
/// every pixel within 1e-4 of the CPU's `local`, the AOVs too.
#[test]
fn textured_emitters_match_the_cpu() {
    let scene = common::emitters_scene("local");
    let loaded = load(&scene);
    let (c, g) = (cpu_render(&loaded, true), common::gpu_render(&loaded, true));
    assert!(g.beauty.iter().any(|p| p.r > 0.2), "the lamps light the floor");
    assert_close(&c, &g, 1e-4, 2);
    assert_aovs_match(&c, &g, 2);
}

/// The stratified and independent samplers (`render.sampler`): the CPU's numbers, so every
/// pixel of `local` with area lights (whose stratified light samples draw them) within 1e-4 of
/// the CPU's, at a square and a non-square spp.
#[test]
fn stratified_and_independent_samplers_match_the_cpu() {
    for (sampler, spp) in [("stratified", 4), ("stratified", 6), ("independent", 3)] {
        let scene = json!({
            "film": {"width": 32, "height": 24},
            "camera": {"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45, "aperture_radius": 0.05, "focus_distance": 5.4},
            "render": {"integrator": "local", "spp": spp, "seed": 2, "light_samples": 3, "sampler": sampler},
            "lights": [{"type": "area", "shape": {"shape": "quad", "origin": [-1, 2.5, -0.5], "edge_u": [2, 0, 0], "edge_v": [0, 0, 1]}, "radiance": 3}],
            "objects": [
                {"shape": "quad", "origin": [-3, 0, 3], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": {"type": "phong", "kd": 0.7, "ks": 0.3, "shininess": 20}},
                {"shape": "sphere", "center": [0.3, 0.6, 0], "radius": 0.6, "material": {"type": "diffuse", "reflectance": [0.2, 0.5, 0.8]}}
            ]
        });
        let loaded = load(&scene);
        eprintln!("{sampler}, {spp} spp");
        assert_close(&cpu(&loaded), &gpu_render(&loaded), 1e-4, 2);
    }
}

/// A render split into many dispatches of a few sample indices each (the film adds them up)
/// gives the image of one dispatch per band, to float rounding, and reports progress after each.
#[test]
fn samples_split_over_dispatches_add_up_to_the_same_image() {
    use std::sync::Mutex;
    let perspective = json!({"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45});
    let loaded = load(&showcase(perspective, 6));
    let settings = loaded.config.settings(false);
    let mut split = lumos_gpu::Gpu::new().unwrap();
    // 64 × 48 pixels in bands of 32 and 16 rows: two sample indices per dispatch in the first
    // (three dispatches), four in the second (two).
    split.set_samples_per_dispatch(2 * 64 * 32);
    let seen = Mutex::new(Vec::new());
    let a = split.render_with(&loaded.scene, local(&loaded), &settings, &|done, _| seen.lock().unwrap().push(done), &std::sync::atomic::AtomicBool::new(false)).unwrap();
    let b = gpu_render(&loaded);
    let seen = seen.into_inner().unwrap();
    assert_eq!(seen.len(), 3 + 2, "{seen:?}");
    assert!(seen.windows(2).all(|w| w[0] < w[1]) && *seen.last().unwrap() == 64 * 48 * 6, "{seen:?}");
    assert_eq!(a.stats.samples, b.stats.samples);
    assert_close(&a, &b, 1e-5, 0);
}
