//! The GPU's `path` against closed forms, against the CPU's `path`, and against Mitsuba 3's
//! converged Cornell box (issue #21), on whatever adapter wgpu finds (lavapipe on the test
//! machines, where a sample costs about 20 times the CPU's: the images are kept small).

mod common;

use common::gpu;
use lumos_core::render::{render, RenderOutput};
use lumos_gpu::GpuIntegrator;
use lumos_scene::build::{integrator, path_max_depth};
use lumos_scene::image_io::read_image;
use lumos_scene::{load_file, load_str, LoadedScene, Overrides};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn load(scene: &Value, seed: u64) -> LoadedScene {
    load_str(&scene.to_string(), None, Path::new("."), &Overrides { seed: Some(seed), ..Default::default() }).unwrap_or_else(|e| panic!("{e}"))
}

/// The GPU's render of `loaded` with the integrator it names (`local` or `path`); no sample may
/// be NaN or infinite.
fn gpu_render(loaded: &LoadedScene) -> RenderOutput {
    let c = &loaded.config;
    let integrator = GpuIntegrator::of(c).unwrap_or_else(|e| panic!("{e}"));
    let out = gpu().render(&loaded.scene, integrator, &c.settings(false)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.stats.nonfinite, 0, "no NaN or infinite sample");
    out
}

fn cpu_render(loaded: &LoadedScene) -> RenderOutput {
    let c = &loaded.config;
    render(&loaded.scene, integrator(c).as_ref(), &c.settings(false), &|_, _| {}, &AtomicBool::new(false)).unwrap()
}

fn mean_red(o: &RenderOutput) -> f64 {
    o.beauty.iter().map(|c| c.r as f64).sum::<f64>() / o.beauty.len() as f64
}

/// Mean of `values` and its standard error.
fn mean_and_se(values: &[f64]) -> (f64, f64) {
    let k = values.len() as f64;
    let mean = values.iter().sum::<f64>() / k;
    (mean, (values.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / ((k - 1.0) * k)).sqrt())
}

/// Inside a closed emitting sphere every point sees the sphere: L = Le + a·L, so L = Le/(1 − a)
/// (max_depth −1: unbounded, ended by Russian roulette). 8 seeds; |mean − L| < 5 SE (t with 7
/// dof: two-sided p ≈ 0.002).
#[test]
fn emitting_sphere_is_le_over_one_minus_albedo() {
    let (le, a) = (1.0, 0.6);
    let scene = json!({
        "film": {"width": 8, "height": 8},
        "camera": {"type": "perspective", "position": [0.1, 0.2, 0.3], "look_at": [0, 0, -1], "fov": 90},
        "render": {"integrator": "path", "spp": 64, "max_depth": -1},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": a, "emission": le, "two_sided": true}}]
    });
    let means: Vec<f64> = (0..8).map(|s| mean_red(&gpu_render(&load(&scene, 500 + s)))).collect();
    let (mean, se) = mean_and_se(&means);
    let expected = le / (1.0 - a);
    assert!((mean - expected).abs() < 5.0 * se + 1e-3, "{mean} ± {se}, expected {expected}");
    assert!(se < 0.02 * expected, "se {se}");
}

/// The closed form with a measured BRDF: the sphere's inside a Lambertian of albedo a tabulated
/// as a MERL table (a constant table, exact), sampled by its tabulated half-vector lobe and the
/// cosine lobe: L = Le/(1 − a) only if each sample's weight f·cos/pdf matches the density it
/// was drawn from. 8 seeds, 5 SE.
#[test]
fn emitting_sphere_of_a_measured_lambertian_is_le_over_one_minus_albedo() {
    let (le, a) = (1.0, 0.6);
    let scene = json!({
        "film": {"width": 8, "height": 8},
        "camera": {"type": "perspective", "position": [0.1, 0.2, 0.3], "look_at": [0, 0, -1], "fov": 90},
        "render": {"integrator": "path", "spp": 64, "max_depth": -1},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "measured", "tabulate": {"type": "diffuse", "reflectance": a}, "emission": le, "two_sided": true}}]
    });
    let means: Vec<f64> = (0..8).map(|s| mean_red(&gpu_render(&load(&scene, 700 + s)))).collect();
    let (mean, se) = mean_and_se(&means);
    let expected = le / (1.0 - a);
    assert!((mean - expected).abs() < 5.0 * se + 1e-3, "{mean} ± {se}, expected {expected}");
    assert!(se < 0.02 * expected, "se {se}");
}

/// Measured BRDFs under `path` (the tabulated half-vector sampling, MIS with the lights): the
/// GPU's image mean equals the CPU's within 5 standard errors of their difference, 8 seeds each
/// (two-sided p ≈ 2·10⁻⁴).
#[test]
fn measured_brdfs_under_path_agree_with_the_cpu() {
    let mut scene = common::measured_scene("path", 8);
    scene["film"] = json!({"width": 32, "height": 20});
    assert_mean_agrees_with_the_cpu(&scene);
}

/// The wavefront (kernels over queues of paths, sorted by material) against the megakernel:
/// each path draws the same numbers and adds its light in the same order, so the images are the
/// same but for float rounding (the kernels are compiled apart, and the dispatches sum different
/// runs of samples), which can tip a branch in a rare path: every pixel within 10⁻⁴ relative
/// but 1 %. On the Cornell box, on every material and texture kind with area, point and spot
/// lights, and under an environment map (with the Lanczos filter's signed weights); the AOVs
/// too.
#[test]
fn wavefront_gives_the_megakernels_image() {
    let mut scenes = vec![common::textured_scene("path", 4), common::microfacet_scene("path", 4), common::measured_scene("path", 4)];
    scenes.push(json!({
        "film": {"width": 32, "height": 20, "filter": "lanczos"},
        "camera": {"type": "perspective", "position": [0, 1.2, 3.5], "look_at": [0, 0.5, 0], "fov": 45},
        "render": {"integrator": "path", "spp": 8, "max_depth": 5},
        "background": {"image": common::sky_map(), "rotate": 30},
        "objects": [
            {"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "diffuse", "reflectance": 0.5}},
            {"shape": "sphere", "center": [0, 0.5, 0], "radius": 0.5, "material": {"type": "pbr", "base_color": [0.9, 0.9, 0.9], "metallic": 1, "roughness": 0.3}}
        ]
    }));
    let mut loaded: Vec<LoadedScene> = scenes.iter().map(|s| load(s, 3)).collect();
    loaded.push(cornell(48, 16, 2));
    for (k, scene) in loaded.iter().enumerate() {
        let c = &scene.config;
        let integrator = GpuIntegrator::Path { max_depth: path_max_depth(c) };
        let mega = gpu().render(&scene.scene, integrator, &c.settings(true)).unwrap();
        let wave = common::wavefront_gpu().render(&scene.scene, integrator, &c.settings(true)).unwrap();
        assert!(wave.beauty.iter().any(|p| p.max_channel() > 0.05), "scene {k}: the image is lit");
        let allowed = mega.beauty.len() / 100;
        common::assert_close(&mega, &wave, 1e-4, allowed);
        for layer in 0..lumos_core::integrator::AOV_NAMES.len() {
            common::assert_close(&common::layer(&mega, layer), &common::layer(&wave, layer), 1e-4, allowed);
        }
    }
}

/// The wavefront with unbounded depth (its queue looked at every few bounces until Russian
/// roulette has ended every path): inside an emitting sphere L = Le/(1 − a). 8 seeds, 5 SE.
#[test]
fn wavefront_with_unbounded_depth_is_le_over_one_minus_albedo() {
    let (le, a) = (1.0, 0.8);
    let scene = json!({
        "film": {"width": 8, "height": 8},
        "camera": {"type": "perspective", "position": [0.1, 0.2, 0.3], "look_at": [0, 0, -1], "fov": 90},
        "render": {"integrator": "path", "spp": 64, "max_depth": -1},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": a, "emission": le, "two_sided": true}}]
    });
    let means: Vec<f64> = (0..8)
        .map(|s| {
            let loaded = load(&scene, 900 + s);
            let c = &loaded.config;
            mean_red(&common::wavefront_gpu().render(&loaded.scene, GpuIntegrator::Path { max_depth: None }, &c.settings(false)).unwrap())
        })
        .collect();
    let (mean, se) = mean_and_se(&means);
    let expected = le / (1.0 - a);
    assert!((mean - expected).abs() < 5.0 * se + 1e-3, "{mean} ± {se}, expected {expected}");
    assert!(se < 0.02 * expected, "se {se}");
}

/// A white furnace: under a uniform sky of radiance 1, a diffuse sphere of reflectance 1, a
/// perfect mirror sphere and a clear glass sphere vanish (every pixel's expectation is 1). 8
/// seeds, 5 SE.
#[test]
fn lossless_spheres_vanish_in_a_white_furnace() {
    let scene = json!({
        "film": {"width": 24, "height": 8},
        "camera": {"type": "perspective", "position": [0, 0, 8], "look_at": [0, 0, 0], "fov": 30},
        "render": {"integrator": "path", "spp": 16, "max_depth": -1},
        "background": 1,
        "objects": [
            {"shape": "sphere", "center": [-2.2, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": 1}},
            {"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "mirror", "reflectance": 1}},
            {"shape": "sphere", "center": [2.2, 0, 0], "radius": 1, "material": {"type": "dielectric", "ior": 1.5}}
        ]
    });
    let means: Vec<f64> = (0..8).map(|s| mean_red(&gpu_render(&load(&scene, 40 + s)))).collect();
    let (mean, se) = mean_and_se(&means);
    assert!((mean - 1.0).abs() < 5.0 * se + 1e-4, "{mean} ± {se}");
}

/// One bounce of `path` under a point light is `local`'s direct term: the same image (path's
/// light sample of a delta light is exact), on the GPU as on the CPU.
#[test]
fn path_at_depth_one_is_local_under_a_point_light() {
    let scene = |integrator: &str| {
        json!({
            "film": {"width": 32, "height": 24},
            "camera": {"type": "perspective", "position": [0, 2, 5], "look_at": [0, 0.5, 0], "fov": 40},
            "render": {"integrator": integrator, "spp": 1, "max_depth": 1},
            "lights": [{"type": "point", "position": [1, 3, 2], "intensity": 9}],
            "objects": [
                {"shape": "quad", "origin": [-3, 0, 3], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": {"type": "diffuse", "reflectance": 0.7}},
                {"shape": "sphere", "center": [0, 0.8, 0], "radius": 0.8, "material": {"type": "diffuse", "reflectance": [0.2, 0.5, 0.8]}}
            ]
        })
    };
    let (l, p) = (gpu_render(&load(&scene("local"), 3)), gpu_render(&load(&scene("path"), 3)));
    let mut lit = 0;
    for (a, b) in l.beauty.iter().zip(&p.beauty) {
        // One sample per pixel: path's shadow rays leave a pixel black (the sphere's shadow on
        // the floor, which local does not draw) or the same as local.
        if b.r > 0.0 {
            assert!((a.r - b.r).abs() <= 1e-5 * a.r.max(1.0) && (a.b - b.b).abs() <= 1e-5 * a.b.max(1.0), "{a:?} vs {b:?}");
            lit += 1;
        }
    }
    assert!(lit > l.beauty.len() / 2, "most pixels are lit ({lit})");
}

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data")
}

fn cornell(width: u64, spp: u64, seed: u64) -> LoadedScene {
    let o = Overrides { width: Some(width), height: Some(width), spp: Some(spp), seed: Some(seed), ..Default::default() };
    load_file(&reference_dir().join("cornell-box.json"), &o).unwrap_or_else(|e| panic!("{e}"))
}

/// The GPU draws the CPU's numbers (the Sobol sampler's, dimension for dimension), so the same
/// seed gives nearly the same Cornell box: pixels differ only where a path's float rounding
/// differs enough to change a branch (a roulette draw against its threshold, a hit at an edge),
/// and the image means agree to 10⁻³.
#[test]
fn path_follows_the_cpu_sample_for_sample_on_the_cornell_box() {
    let loaded = cornell(48, 16, 9);
    let (c, g) = (cpu_render(&loaded), gpu_render(&loaded));
    let mut differ = 0;
    for (a, b) in c.beauty.iter().zip(&g.beauty) {
        if (a.r - b.r).abs() > 1e-3 * a.r.abs().max(b.r.abs()).max(1e-2) {
            differ += 1;
        }
    }
    assert!(differ <= c.beauty.len() / 50, "{differ} of {} pixels differ", c.beauty.len());
    for ch in 0..3 {
        let mean = |o: &RenderOutput| o.beauty.iter().map(|p| p.to_array()[ch] as f64).sum::<f64>() / o.beauty.len() as f64;
        let (mc, mg) = (mean(&c), mean(&g));
        assert!((mc - mg).abs() < 1e-3 * mc, "channel {ch}: CPU {mc}, GPU {mg}");
    }
}

/// The GPU's Cornell box against Mitsuba 3's converged one (tests/data: 16384 spp at 256²), at
/// 128² (each pixel the mean of 2×2 reference pixels: the box filter's footprint). K = 8
/// batches of 8 spp. Each 16×16 block's mean is t-tested against the reference block (t with 7
/// dof; the reference's own noise, 1/16 of a 1024-spp render's variance, added): 64 blocks × 3
/// channels at α = 0.01 with Šidák's correction, |t| < 8.72. The image mean per channel within
/// 0.5 % of the reference, and within 4.35 SE (α = 0.01 over 3 channels, 7 dof).
#[test]
fn cornell_box_matches_mitsuba_3() {
    let (size, k, block) = (128usize, 8usize, 16usize);
    let reference = read_image(&reference_dir().join("cornell-box-mitsuba.pfm")).unwrap();
    let variance_1024 = read_image(&reference_dir().join("cornell-box-mitsuba-var1024.pfm")).unwrap();
    assert_eq!((reference.width, reference.height), (2 * size, 2 * size));
    let batches: Vec<RenderOutput> = (0..k as u64).map(|s| gpu_render(&cornell(size as u64, 8, 2000 + s))).collect();
    let w = reference.width;
    let mut worst = 0.0f64;
    for by in 0..size / block {
        for bx in 0..size / block {
            for ch in 0..3 {
                let small = || (0..block).flat_map(move |y| (0..block).map(move |x| (by * block + y) * size + bx * block + x));
                let large = || (0..2 * block).flat_map(move |y| (0..2 * block).map(move |x| (2 * by * block + y) * w + 2 * bx * block + x));
                let n = (4 * block * block) as f64;
                let reference_mean = large().map(|i| reference.data[3 * i + ch] as f64).sum::<f64>() / n;
                let reference_var = large().map(|i| variance_1024.data[3 * i + ch] as f64).sum::<f64>() / (n * n) / 16.0;
                let means: Vec<f64> = batches.iter().map(|b| small().map(|i| b.beauty[i].to_array()[ch] as f64).sum::<f64>() / (block * block) as f64).collect();
                let (mean, se) = mean_and_se(&means);
                let t = (mean - reference_mean) / (se * se + reference_var).sqrt().max(1e-9);
                worst = worst.max(t.abs());
                assert!(t.abs() < 8.72, "block ({bx},{by}) channel {ch}: GPU {mean} vs Mitsuba {reference_mean}, t = {t}");
            }
        }
    }
    for ch in 0..3 {
        let reference_mean = (0..w * w).map(|i| reference.data[3 * i + ch] as f64).sum::<f64>() / (w * w) as f64;
        let means: Vec<f64> = batches.iter().map(|b| b.beauty.iter().map(|c| c.to_array()[ch] as f64).sum::<f64>() / (size * size) as f64).collect();
        let (mean, se) = mean_and_se(&means);
        eprintln!("channel {ch}: GPU image mean {mean:.6} ± {se:.6}, Mitsuba {reference_mean:.6} ({:+.3} %)", 100.0 * (mean / reference_mean - 1.0));
        assert!((mean - reference_mean).abs() < 0.005 * reference_mean, "channel {ch}: {mean} not within 0.5 % of {reference_mean}");
        assert!(((mean - reference_mean) / se).abs() < 4.35, "channel {ch}: {mean} ± {se} vs {reference_mean}");
    }
    eprintln!("GPU Cornell box vs Mitsuba 3: largest block |t| = {worst:.2}");
}

/// The same seed gives the same path-traced image, run after run.
#[test]
fn path_renders_are_deterministic() {
    let loaded = cornell(32, 4, 5);
    assert!(gpu_render(&loaded).beauty == gpu_render(&loaded).beauty, "two renders of one seed differ");
}

/// The GPU's image mean (red) equals the CPU's within 5 standard errors of their difference, 8
/// seeds each (t with 14 dof: two-sided p ≈ 2·10⁻⁴), and the GPU's standard error is below 5 %
/// of its mean.
fn assert_mean_agrees_with_the_cpu(scene: &Value) {
    let seeds = |render: &dyn Fn(&LoadedScene) -> RenderOutput, first: u64| -> (f64, f64) {
        let means: Vec<f64> = (0..8).map(|s| mean_red(&render(&load(scene, first + s)))).collect();
        mean_and_se(&means)
    };
    let (mc, sc) = seeds(&cpu_render, 100);
    let (mg, sg) = seeds(&gpu_render, 200);
    assert!((mc - mg).abs() < 5.0 * (sc * sc + sg * sg).sqrt(), "CPU {mc} ± {sc}, GPU {mg} ± {sg}");
    assert!(sg < 0.05 * mg, "GPU se {sg} of {mg}");
}

/// Glossy and textured-free `phong` (all four lobes: diffuse, specular, mirror, refraction),
/// glass and spherical and quad lights of several sizes: the GPU's image mean equals the CPU's
/// within 5 standard errors of their difference (8 seeds each; the two sample the specular
/// lobe in frames of their own, so their paths part, but not their expectations).
#[test]
fn phong_lobes_glass_and_sphere_lights_agree_with_the_cpu() {
    let scene = json!({
        "film": {"width": 32, "height": 24},
        "camera": {"type": "perspective", "position": [0, 2, 6], "look_at": [0, 0.6, 0], "fov": 45},
        "render": {"integrator": "path", "spp": 8, "max_depth": 6},
        "background": [0.02, 0.03, 0.05],
        "materials": {
            "plate": {"type": "phong", "kd": [0.3, 0.3, 0.3], "ks": [0.5, 0.5, 0.5], "shininess": 60},
            "mixed": {"type": "phong", "kd": [0.2, 0.4, 0.2], "ks": [0.2, 0.2, 0.2], "shininess": 10, "kr": [0.2, 0.2, 0.2], "kt": [0.3, 0.3, 0.3], "ior": 1.3},
            "glass": {"type": "dielectric", "ior": 1.5, "tint": [0.9, 0.95, 1.0]}
        },
        "lights": [{"type": "spot", "position": [-2, 3, 1], "direction": [0.5, -1, -0.2], "cutoff": 40, "intensity": 4}],
        "objects": [
            {"shape": "quad", "origin": [-4, 0, 3], "edge_u": [8, 0, 0], "edge_v": [0, 0, -6], "material": "plate"},
            {"shape": "sphere", "center": [-0.9, 0.6, 0], "radius": 0.6, "material": "mixed"},
            {"shape": "sphere", "center": [0.8, 0.6, 0.3], "radius": 0.6, "material": "glass"},
            {"shape": "sphere", "center": [1.5, 2.2, -1], "radius": 0.15, "material": {"type": "emitter", "radiance": [30, 25, 20]}},
            {"shape": "quad", "origin": [-1, 3, -1], "edge_u": [0.8, 0, 0], "edge_v": [0, 0, 0.8], "material": {"type": "emitter", "radiance": [5, 5, 6]}}
        ]
    });
    assert_mean_agrees_with_the_cpu(&scene);
}

/// `path`'s AOVs on the GPU: emission (what is seen directly) and indirect sum to the image, the
/// local terms are zero, and every layer's mean follows the CPU's (the same numbers) to 10⁻³.
#[test]
fn path_aovs_follow_the_cpu() {
    let loaded = cornell(32, 8, 4);
    let c = &loaded.config;
    let cpu = render(&loaded.scene, integrator(c).as_ref(), &c.settings(true), &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let gpu = gpu().render(&loaded.scene, GpuIntegrator::Path { max_depth: path_max_depth(c) }, &c.settings(true)).unwrap();
    let (ct, gt) = (cpu.terms.unwrap(), gpu.terms.unwrap());
    for (i, p) in gpu.beauty.iter().enumerate() {
        let sum = gt[0][i] + gt[4][i];
        assert!((sum - *p).map(f32::abs).max_channel() <= 1e-5 * p.max_channel().max(1.0), "pixel {i}: emission + indirect {sum:?}, image {p:?}");
        assert!(gt[1][i].max_channel() == 0.0 && gt[2][i].max_channel() == 0.0 && gt[3][i].max_channel() == 0.0);
    }
    for (k, name) in lumos_core::integrator::AOV_NAMES.iter().enumerate() {
        let mean = |layer: &[lumos_core::Color]| layer.iter().map(|p| (p.r + p.g + p.b) as f64).sum::<f64>() / layer.len() as f64;
        let (mc, mg) = (mean(&ct[k]), mean(&gt[k]));
        assert!((mc - mg).abs() <= 1e-3 * mc.abs().max(1e-3), "{name}: CPU {mc}, GPU {mg}");
    }
}

/// Textures, normal maps and smooth meshes under `path` (the scene of the `local` tests, with a
/// textured mirror and K_T): the GPU's image mean equals the CPU's within 5 standard errors of
/// their difference, 8 seeds each (t with 14 dof: two-sided p ≈ 2·10⁻⁴).
#[test]
fn textures_under_path_agree_with_the_cpu() {
    let mut scene = common::textured_scene("path", 8);
    scene["film"] = json!({"width": 32, "height": 24});
    assert_mean_agrees_with_the_cpu(&scene);
}

/// The microfacet materials under `path` (GGX sampling of visible normals, rough transmission,
/// the conductor Fresnel, MIS with the lights): the GPU's image mean equals the CPU's within 5
/// standard errors of their difference, 8 seeds each (two-sided p ≈ 2·10⁻⁴).
#[test]
fn pbr_and_conductors_under_path_agree_with_the_cpu() {
    let mut scene = common::microfacet_scene("path", 8);
    scene["film"] = json!({"width": 32, "height": 20});
    assert_mean_agrees_with_the_cpu(&scene);
}

/// Lit by an environment map (importance-sampled as a light, MIS with BSDF sampling): a diffuse
/// and a glossy sphere on a floor; the GPU's image mean equals the CPU's within 5 standard
/// errors, 8 seeds each (two-sided p ≈ 2·10⁻⁴).
#[test]
fn environment_lighting_agrees_with_the_cpu() {
    let scene = json!({
        "film": {"width": 32, "height": 20},
        "camera": {"type": "perspective", "position": [0, 1.2, 3.5], "look_at": [0, 0.5, 0], "fov": 45},
        "render": {"integrator": "path", "spp": 8, "max_depth": 5},
        "background": {"image": common::sky_map(), "rotate": 30},
        "materials": {
            "floor": {"type": "diffuse", "reflectance": 0.5},
            "matte": {"type": "diffuse", "reflectance": [0.8, 0.6, 0.4]},
            "gloss": {"type": "pbr", "base_color": [0.9, 0.9, 0.9], "metallic": 1, "roughness": 0.3}
        },
        "objects": [
            {"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": "floor"},
            {"shape": "sphere", "center": [-0.6, 0.5, 0], "radius": 0.5, "material": "matte"},
            {"shape": "sphere", "center": [0.6, 0.5, 0], "radius": 0.5, "material": "gloss"}
        ]
    });
    assert_mean_agrees_with_the_cpu(&scene);
}

/// A white diffuse sphere under a uniform environment map of radiance 1 (a white furnace lit by
/// an image, importance-sampled): it vanishes, the image 1 within 5 standard errors.
#[test]
fn white_sphere_vanishes_under_a_uniform_environment_map() {
    let scene = json!({
        "film": {"width": 16, "height": 16},
        "camera": {"type": "perspective", "position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 40},
        "render": {"integrator": "path", "spp": 64, "max_depth": -1},
        "background": {"image": common::environment_map("uniform", 8, 4, |_, _| [1.0, 1.0, 1.0])},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 0.8, "material": {"type": "diffuse", "reflectance": 1}}]
    });
    let loaded = load(&scene, 1);
    let out = gpu_render(&loaded);
    // The pixels are independent estimates of 1: their mean within 5 of its standard errors
    // (estimated from their spread).
    let pixels: Vec<f64> = out.beauty.iter().map(|c| c.r as f64).collect();
    let (mean, se) = mean_and_se(&pixels);
    assert!((mean - 1.0).abs() < 5.0 * se && se < 0.01, "mean {mean} ± {se}");
}

/// Textured emitters under `path` (their texture at every sampled point and at every hit, MIS
/// between the two): the GPU's image mean equals the CPU's within 5 standard errors, 8 seeds
/// each (two-sided p ≈ 2·10⁻⁴).
#[test]
fn textured_emitters_under_path_agree_with_the_cpu() {
    let mut scene = common::emitters_scene("path");
    scene["film"] = json!({"width": 32, "height": 24});
    scene["render"]["spp"] = json!(8);
    assert_mean_agrees_with_the_cpu(&scene);
}
