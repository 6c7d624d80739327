//! What the GPU test binaries share: one device per binary, renders on both back ends, and the
//! per-pixel comparison.

#![allow(dead_code)]

use lumos_core::render::{render, RenderOutput};
use lumos_gpu::{Gpu, GpuIntegrator};
use lumos_scene::build::integrator;
use lumos_scene::{load_str, LoadedScene, Overrides};
use serde_json::Value;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

/// One device for the whole test binary (creating one compiles the shaders).
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| Gpu::new().unwrap_or_else(|e| panic!("{e}")))
}

/// A second device running `path` as a wavefront (`PathKernel::Wavefront`), in waves of at
/// most 2¹⁴ paths so that a test's image takes several.
pub fn wavefront_gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| {
        let mut gpu = Gpu::new().unwrap_or_else(|e| panic!("{e}"));
        gpu.set_path_kernel(lumos_gpu::PathKernel::Wavefront);
        gpu.set_samples_per_dispatch(1 << 14);
        gpu
    })
}

/// `scene` loaded, with `overrides`.
pub fn load_with(scene: &Value, overrides: &Overrides) -> LoadedScene {
    load_str(&scene.to_string(), None, Path::new("."), overrides).unwrap_or_else(|e| panic!("{e}"))
}

/// `scene` loaded as it is.
pub fn load(scene: &Value) -> LoadedScene {
    load_with(scene, &Overrides::default())
}

/// The CPU's render of `loaded` with its own integrator; `aovs`: with the AOVs.
pub fn cpu_render(loaded: &LoadedScene, aovs: bool) -> RenderOutput {
    let c = &loaded.config;
    render(&loaded.scene, integrator(c).as_ref(), &c.settings(aovs), &|_, _| {}, &AtomicBool::new(false)).unwrap()
}

/// The GPU's render of `loaded` with the integrator it names; `aovs`: with the AOVs.
pub fn gpu_render(loaded: &LoadedScene, aovs: bool) -> RenderOutput {
    let c = &loaded.config;
    let integrator = GpuIntegrator::of(c).unwrap_or_else(|e| panic!("{e}"));
    gpu().render(&loaded.scene, integrator, &c.settings(aovs)).unwrap_or_else(|e| panic!("{e}"))
}

/// Every channel of every pixel within `rel` relative (and 10⁻⁶ absolute, for black), but for
/// at most `edge_pixels` pixels.
pub fn assert_close(a: &RenderOutput, b: &RenderOutput, rel: f32, edge_pixels: usize) {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let mut off = Vec::new();
    for (i, (p, q)) in a.beauty.iter().zip(&b.beauty).enumerate() {
        for (x, y) in [(p.r, q.r), (p.g, q.g), (p.b, q.b)] {
            // (A NaN on either side fails too.)
            let close = (x - y).abs() <= rel * x.abs().max(y.abs()) + 1e-6;
            if !close {
                off.push((i % a.width, i / a.width, x, y));
                break;
            }
        }
    }
    assert!(off.len() <= edge_pixels, "{} pixels differ (first: {:?})", off.len(), &off[..off.len().min(5)]);
}

/// Layer `k` of `out`'s AOVs as an image of its own.
pub fn layer(out: &RenderOutput, k: usize) -> RenderOutput {
    RenderOutput { width: out.width, height: out.height, beauty: out.terms.as_ref().expect("AOVs")[k].clone(), terms: None, stats: out.stats }
}

/// Each AOV layer of `gpu` within 1e-4 of `cpu`'s but for `edge_pixels` pixels, and the terms
/// summing to `gpu`'s image.
pub fn assert_aovs_match(cpu: &RenderOutput, gpu: &RenderOutput, edge_pixels: usize) {
    let gt = gpu.terms.as_ref().expect("GPU AOVs");
    assert_eq!(gt.len(), lumos_core::integrator::AOV_NAMES.len());
    for (k, name) in lumos_core::integrator::AOV_NAMES.iter().enumerate() {
        eprintln!("{name}");
        assert_close(&layer(cpu, k), &layer(gpu, k), 1e-4, edge_pixels);
    }
    for (i, p) in gpu.beauty.iter().enumerate() {
        let sum = (0..5).fold(lumos_core::Color::BLACK, |s, k| s + gt[k][i]);
        assert!((sum - *p).map(f32::abs).max_channel() <= 1e-5 * p.max_channel().max(1.0), "pixel {i}: terms {sum:?}, image {p:?}");
    }
}

/// The repository's scenes folder (for the images the texture scenes use).
pub fn scenes_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// Every kind of texture on every shape, rendered with `integrator`: checkerboards on K_A and
/// K_D of a quad floor, which also has a normal map; an image (bilinear, repeated, mirrored by a
/// negative scale) on a sphere's K_D; an image (nearest, clamped) on a disc; a smooth mesh (vertex
/// normals and uvs) with a checker K_D, a textured K_S and a normal map; a mirror and a see-through
/// Phong with checkered reflectance and K_T; point, spot and area lights.
pub fn textured_scene(integrator: &str, spp: u64) -> Value {
    let image = |name: &str| scenes_dir().join("textures").join(name).to_string_lossy().into_owned();
    // A bumped square of 2 × 2 quads, its normals tilted outward, its uvs twice around.
    let (mut positions, mut normals, mut uvs) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..3 {
        for i in 0..3 {
            let (x, z) = (i as f64 - 1.0, j as f64 - 1.0);
            positions.extend([x * 0.5, 0.2 * (1.0 - x * x) * (1.0 - z * z), z * 0.5]);
            let n = [0.4 * x, 1.0, 0.4 * z];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            normals.extend(n.map(|c| c / len));
            uvs.extend([i as f64, j as f64]);
        }
    }
    let mut indices = Vec::new();
    for j in 0..2 {
        for i in 0..2 {
            let k = j * 3 + i;
            indices.extend([k, k + 3, k + 1, k + 1, k + 3, k + 4]);
        }
    }
    serde_json::json!({
        "film": {"width": 64, "height": 48},
        "camera": {"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.4, 0], "fov": 45},
        "render": {"integrator": integrator, "spp": spp, "seed": 3, "max_depth": 4, "light_samples": 4},
        "background": [0.05, 0.1, 0.2],
        "materials": {
            "floor": {"type": "phong", "ka": {"checker": {"even": 0.8, "odd": 0.2, "scale": 6}}, "kd": {"checker": {"even": [0.8, 0.7, 0.6], "odd": [0.2, 0.3, 0.4], "scale": 6}},
                      "ks": 0.2, "shininess": 30, "normal_map": {"image": image("bumps.png"), "scale": 3}},
            "ball": {"type": "phong", "kd": {"image": image("arrow.png"), "scale": [-2, -1]}, "ks": 0.3, "shininess": 50},
            "badge": {"type": "diffuse", "reflectance": {"image": image("arrow.png"), "wrap": "clamp", "filter": "nearest", "scale": 1.5}},
            "bump": {"type": "phong", "kd": {"checker": {"even": [0.9, 0.2, 0.1], "odd": [0.1, 0.2, 0.9], "scale": 2}}, "ks": {"image": image("arrow.png")}, "shininess": 20,
                     "normal_map": {"image": image("bumps.png")}},
            "mirror": {"type": "mirror", "reflectance": {"checker": {"even": 0.9, "odd": 0.5, "scale": 4}}},
            "clear": {"type": "phong", "kd": 0.05, "kt": {"checker": {"even": [0.8, 0.8, 0.6], "odd": [0.3, 0.6, 0.8], "scale": 3}}, "ior": 1.2}
        },
        "lights": [
            {"type": "ambient", "intensity": 0.1},
            {"type": "point", "position": [1.5, 2, 1], "intensity": 2.5},
            {"type": "spot", "position": [-1, 3, 0.5], "direction": [0.2, -1, -0.1], "cutoff": 35, "falloff_start": 20, "intensity": [4, 4, 3]},
            {"type": "area", "shape": {"shape": "quad", "origin": [-0.5, 2.8, -1.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}, "radiance": 2}
        ],
        "objects": [
            {"shape": "quad", "origin": [-3, 0, 3], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "floor"},
            {"shape": "sphere", "center": [0.9, 0.6, -0.4], "radius": 0.6, "material": "ball"},
            {"shape": "disc", "center": [-1.5, 0.6, -1.2], "normal": [0.3, 0.2, 1], "radius": 0.5, "material": "badge"},
            {"shape": "mesh", "positions": positions, "normals": normals, "uvs": uvs, "indices": indices, "transform": {"translate": [-0.2, 0.01, 1.0]}, "material": "bump"},
            {"shape": "quad", "origin": [1.6, 0, 0.4], "edge_u": [0, 0, 1], "edge_v": [0, 1, 0], "material": "mirror"},
            {"shape": "sphere", "center": [-1.6, 0.4, 0.6], "radius": 0.4, "material": "clear"}
        ]
    })
}

/// [`textured_scene`] rendered with `integrator` on both sides: every pixel within 10⁻³ of the
/// CPU's and all but 8 within 10⁻⁴, the AOVs too. A normal map tilts the normal through
/// normalisations whose rounding the Phong lobe amplifies: a few pixels of the bumped mesh differ
/// by up to 2·10⁻⁴ (measured: 3 of 3072; in the normal layer, whose components pass through zero,
/// 12).
pub fn assert_textured_scene_matches_the_cpu(integrator: &str) {
    let loaded = load(&textured_scene(integrator, 2));
    let (c, g) = (cpu_render(&loaded, true), gpu_render(&loaded, true));
    assert_close(&c, &g, 1e-3, 0);
    assert_close(&c, &g, 1e-4, 8);
    assert_aovs_match(&c, &g, 16);
}

/// The microfacet materials rendered with `integrator`: `pbr` (spheres of a rough dielectric, a
/// metal with a checkered base colour and rough glass, a box whose metallic-roughness map is an
/// image) and conductors (rough gold, smooth copper) under point, spot and area lights. The
/// mapped material is on a box, whose uvs (barycentrics) are exact on both sides (a sphere's
/// come from atan2, whose last bits differ).
pub fn microfacet_scene(integrator: &str, spp: u64) -> Value {
    let bumps = scenes_dir().join("textures/bumps.png").to_string_lossy().into_owned();
    let sphere = |x: f64, z: f64, material: &str| serde_json::json!({"shape": "sphere", "center": [x, 0.45, z], "radius": 0.45, "material": material});
    serde_json::json!({
        "film": {"width": 64, "height": 40},
        "camera": {"type": "perspective", "position": [0, 2.2, 5], "look_at": [0, 0.4, 0], "fov": 42},
        "render": {"integrator": integrator, "spp": spp, "seed": 9, "max_depth": 5, "light_samples": 4},
        "background": [0.1, 0.1, 0.12],
        "materials": {
            "floor": {"type": "diffuse", "reflectance": {"checker": {"even": 0.7, "odd": 0.3, "scale": 4}}},
            "plastic": {"type": "pbr", "base_color": [0.8, 0.2, 0.1], "roughness": 0.4},
            "metal": {"type": "pbr", "base_color": {"checker": {"even": [0.95, 0.8, 0.4], "odd": [0.6, 0.6, 0.65], "scale": 6}}, "metallic": 1, "roughness": 0.3},
            "mapped": {"type": "pbr", "base_color": [0.3, 0.6, 0.9], "metallic": 1, "roughness": 1, "metallic_roughness": {"image": bumps, "scale": 2}},
            "frosted": {"type": "pbr", "base_color": [0.95, 0.95, 1.0], "roughness": 0.25, "transmission": 1, "ior": 1.5},
            "gold": {"type": "conductor", "metal": "Au", "roughness": 0.25},
            "copper": {"type": "conductor", "metal": "Cu"}
        },
        "lights": [
            {"type": "ambient", "intensity": 0.1},
            {"type": "point", "position": [1.5, 2.5, 2], "intensity": 4},
            {"type": "spot", "position": [-2, 3, 1], "direction": [0.5, -1, -0.3], "cutoff": 40, "intensity": [5, 4, 3]},
            {"type": "area", "shape": {"shape": "quad", "origin": [-0.5, 2.8, -1.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}, "radiance": 3}
        ],
        "objects": [
            {"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": "floor"},
            sphere(-2.0, 0.0, "plastic"), sphere(-1.0, -0.5, "metal"),
            {"shape": "box", "min": [-0.4, 0, -0.4], "max": [0.4, 0.8, 0.4], "transform": {"rotate": {"axis": [0, 1, 0], "angle": 25}}, "material": "mapped"},
            sphere(1.0, 0.6, "frosted"), sphere(2.0, 0.0, "gold"), sphere(0.4, -1.2, "copper")
        ]
    })
}

/// Writes a `width` × `height` PFM environment map (rows top first in `texel(x, y)`) to a file of
/// its own under the system's temporary folder and returns its path.
pub fn environment_map(name: &str, width: usize, height: usize, texel: impl Fn(usize, usize) -> [f32; 3]) -> String {
    let path = std::env::temp_dir().join(format!("lumos-gpu-{}-{name}.pfm", std::process::id()));
    let mut bytes = format!("PF\n{width} {height}\n-1.0\n").into_bytes();
    // PFM stores the bottom row first.
    for y in (0..height).rev() {
        for x in 0..width {
            bytes.extend(texel(x, y).iter().flat_map(|c| c.to_le_bytes()));
        }
    }
    std::fs::write(&path, bytes).expect("a temporary file");
    path.to_string_lossy().into_owned()
}

/// A sky of a bright sun-like patch, a blue gradient and a darker ground, turned 30° about up.
pub fn sky_map() -> String {
    environment_map("sky", 32, 16, |x, y| {
        if (x, y) == (5, 4) || (x, y) == (6, 4) {
            [40.0, 35.0, 30.0]
        } else if y < 8 {
            [0.3 + 0.02 * y as f32, 0.5, 0.9 - 0.01 * x as f32]
        } else {
            [0.2, 0.15, 0.1]
        }
    })
}

/// Textured emitters rendered with `integrator`: a checkered two-sided quad lamp, an image on an
/// emissive sphere, an emissive box with a checkered emission, over a Phong floor.
pub fn emitters_scene(integrator: &str) -> Value {
    let arrow = scenes_dir().join("textures/arrow.png").to_string_lossy().into_owned();
    serde_json::json!({
        "film": {"width": 48, "height": 36},
        "camera": {"type": "perspective", "position": [0, 2.5, 5], "look_at": [0, 0.8, 0], "fov": 50},
        "render": {"integrator": integrator, "spp": 2, "max_depth": 4, "light_samples": 4},
        "materials": {"floor": {"type": "phong", "kd": 0.7, "ks": 0.2, "shininess": 10}},
        "objects": [
            {"shape": "quad", "origin": [-3, 0, 3], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "floor"},
            {"shape": "quad", "origin": [-1.5, 2.0, -1], "edge_u": [1.2, 0, 0], "edge_v": [0, 0.3, 0.8], "material": {"type": "emitter", "radiance": {"checker": {"even": [4, 3, 2], "odd": [0.5, 1, 2], "scale": 3}}, "two_sided": true}},
            {"shape": "sphere", "center": [1.0, 1.2, -0.5], "radius": 0.4, "material": {"type": "emitter", "radiance": {"image": arrow, "scale": [2, 1]}}},
            {"shape": "box", "min": [-0.3, 0, 0.5], "max": [0.3, 0.6, 1.1], "material": {"type": "diffuse", "reflectance": 0.2, "emission": {"checker": {"even": 1.5, "odd": 0.1, "scale": 2}}}}
        ]
    })
}

/// Measured BRDFs (materials tabulated as MERL tables: a Lambertian floor, a GGX-over-Lambert
/// paint, a rough satin and a GGX metal, so a specular peak, a broad lobe and a flat table)
/// under a point, a spot and a quad light, with `integrator` and `spp`.
pub fn measured_scene(integrator: &str, spp: u64) -> Value {
    let tabulate = |m: Value| serde_json::json!({"type": "measured", "tabulate": m});
    let sphere = |x: f64, z: f64, material: &str| serde_json::json!({"shape": "sphere", "center": [x, 0.45, z], "radius": 0.45, "material": material});
    serde_json::json!({
        "film": {"width": 48, "height": 30},
        "camera": {"type": "perspective", "position": [0, 2.0, 4.5], "look_at": [0, 0.4, 0], "fov": 40},
        "render": {"integrator": integrator, "spp": spp, "seed": 5, "max_depth": 5, "light_samples": 4},
        "background": [0.1, 0.1, 0.12],
        "materials": {
            "floor": tabulate(serde_json::json!({"type": "diffuse", "reflectance": 0.6})),
            "paint": tabulate(serde_json::json!({"type": "pbr", "base_color": [0.75, 0.06, 0.04], "roughness": 0.25})),
            "satin": tabulate(serde_json::json!({"type": "pbr", "base_color": [0.08, 0.2, 0.6], "roughness": 0.6})),
            "gold": tabulate(serde_json::json!({"type": "pbr", "base_color": [1.0, 0.78, 0.34], "metallic": 1, "roughness": 0.3}))
        },
        "lights": [
            {"type": "point", "position": [1.5, 2.5, 2], "intensity": 4},
            {"type": "spot", "position": [-2, 3, 1], "direction": [0.5, -1, -0.3], "cutoff": 40, "intensity": [5, 4, 3]},
            {"type": "area", "shape": {"shape": "quad", "origin": [-0.5, 2.8, -1.0], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}, "radiance": 3}
        ],
        "objects": [
            {"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": "floor"},
            sphere(-1.5, 0.0, "paint"), sphere(-0.5, -0.5, "satin"), sphere(0.6, 0.0, "gold")
        ]
    })
}
