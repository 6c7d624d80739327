//! The packet kernel of `path` (eight samples at a time, lumos_core's
//! `integrator::packet`) gives the image of the scalar loop bit for bit: on the Cornell box,
//! on every scene of scenes/ it admits, on scenes made to reach its edge cases (a textured floor;
//! box (triangles), sphere, quad, two-sided quad and two-sided disc lamps, some lanes' lights
//! sampled over the lanes and some lane by lane; a pure emitter; unbounded
//! depth), at sample counts whose packets span pixels or leave lanes idle, over sample ranges,
//! under every sampler, in RGB and in spectral mode.
// One range per render, passed as a slice of ranges like the split ones.
#![allow(clippy::single_range_in_vec_init)]

use lumos_core::integrator::{Integrator, RadianceSample};
use lumos_core::math::Ray;
use lumos_core::render::{film_for, render_samples, RenderSettings};
use lumos_core::sampler::{Sampler, SamplerKind};
use lumos_core::scene::Scene;
use lumos_core::spectrum::{Sampled, Wavelengths};
use lumos_scene::build::integrator;
use lumos_scene::{load_file, load_str, LoadedScene, Overrides};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// An integrator's `li` alone: its packet kernel hidden, so that the render takes the scalar loop.
struct Scalar<'a>(&'a dyn Integrator);

impl Integrator for Scalar<'_> {
    fn li(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample) -> Sampled {
        self.0.li(ray, scene, sampler, wl, sample)
    }
}

/// The film's image bits of samples `ranges` (one after another) rendered by `integrator`.
fn image_bits(loaded: &LoadedScene, integrator: &dyn Integrator, settings: &RenderSettings, ranges: &[std::ops::Range<u32>]) -> Vec<u32> {
    let mut film = film_for(settings, integrator, false).unwrap();
    for r in ranges {
        render_samples(&mut film, &loaded.scene, integrator, settings, r.clone(), &|_, _| {}, &AtomicBool::new(false)).unwrap();
    }
    film.layer(0).unwrap().iter().flat_map(|c| c.to_array()).map(f32::to_bits).collect()
}

/// Asserts that the packet kernel takes `loaded` and renders it as the scalar loop does.
fn same_both_ways(name: &str, loaded: &LoadedScene, ranges: &[std::ops::Range<u32>]) {
    let path = integrator(&loaded.config);
    assert!(path.packet(&loaded.scene).is_some(), "{name}: the packet kernel admits it");
    let settings = loaded.config.settings(false);
    let packets = image_bits(loaded, path.as_ref(), &settings, ranges);
    let scalar = image_bits(loaded, &Scalar(path.as_ref()), &settings, ranges);
    let differ = packets.iter().zip(&scalar).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{name}: {differ} of {} channels differ", scalar.len());
    assert!(scalar.iter().any(|&b| f32::from_bits(b) > 0.0), "{name}: the image is not black");
}

fn small(spp: u32, sampler: Option<SamplerKind>, spectral: bool) -> Overrides {
    Overrides { width: Some(24), height: Some(20), spp: Some(spp as u64), seed: Some(5), integrator: Some(lumos_scene::desc::IntegratorDesc::Path), spectral: Some(spectral), sampler, ..Default::default() }
}

#[test]
fn the_cornell_box_is_the_same_bit_for_bit_under_every_sampler_and_sample_count() {
    let file = root().join("tests/data/cornell-box.json");
    for spectral in [false, true] {
        let mode = if spectral { "spectral" } else { "RGB" };
        for kind in [SamplerKind::Sobol, SamplerKind::Stratified, SamplerKind::Independent] {
            // 13: a packet of eight and one of five; 1: seven idle lanes.
            for spp in [13, 1] {
                let loaded = load_file(&file, &small(spp, Some(kind), spectral)).unwrap();
                same_both_ways(&format!("cornell-box, {mode}, {} at {spp} spp", kind.name()), &loaded, &[0..spp]);
            }
        }
        // Sample ranges that split packets, then samples past the spp.
        let loaded = load_file(&file, &small(16, None, spectral)).unwrap();
        same_both_ways(&format!("cornell-box, {mode}, in ranges"), &loaded, &[0..3, 3..11, 11..16, 16..21]);
    }
}

#[test]
fn every_admitted_gallery_scene_is_the_same_bit_for_bit() {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(root().join("scenes")).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "json")).collect();
    scenes.sort();
    let mut admitted = 0;
    for scene in &scenes {
        for spectral in [false, true] {
            let loaded = load_file(scene, &small(9, None, spectral)).unwrap_or_else(|e| panic!("{e}"));
            if integrator(&loaded.config).packet(&loaded.scene).is_some() {
                same_both_ways(&format!("{}{}", scene.display(), if spectral { ", spectral" } else { "" }), &loaded, &[0..9]);
                admitted += 1;
            }
        }
    }
    assert!(admitted >= 1, "some gallery scene is one the kernel admits");
}

#[test]
fn edge_cases_are_the_same_bit_for_bit() {
    let scene = serde_json::json!({
        "film": {"width": 24, "height": 20},
        "camera": {"type": "perspective", "position": [0, 1, 4], "look_at": [0, 0.5, 0], "fov": 50},
        "render": {"integrator": "path", "spp": 11, "max_depth": -1},
        "materials": {
            "floor": {"type": "diffuse", "reflectance": {"checker": {"even": [0.8, 0.8, 0.8], "odd": [0.2, 0.3, 0.6], "scale": 6}}},
            "lamp": {"type": "diffuse", "reflectance": 0.5, "emission": [4, 3, 2]},
            "both": {"type": "diffuse", "reflectance": 0.0, "emission": 2, "two_sided": true},
            "white": {"type": "diffuse", "reflectance": 0.9}
        },
        "objects": [
            {"shape": "quad", "origin": [-2, 0, 2], "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": "floor"},
            {"shape": "sphere", "center": [0.6, 0.4, 0], "radius": 0.4, "material": "white"},
            {"shape": "sphere", "center": [-1, 1.6, -0.5], "radius": 0.2, "material": "lamp"},
            {"shape": "disc", "center": [1, 2, -1], "normal": [0.3, -1, 0.2], "radius": 0.3, "material": "both"},
            {"shape": "box", "min": [1.2, 0, -1.6], "max": [1.5, 0.3, -1.3], "material": "lamp"},
            {"shape": "quad", "origin": [-1.5, 2.2, 0.5], "edge_u": [0.6, 0, 0], "edge_v": [0, 0, -0.6], "material": "lamp"},
            {"shape": "quad", "origin": [1.2, 1.2, -1.8], "edge_u": [0.5, 0, 0], "edge_v": [0, 0.5, 0.1], "material": "both"},
            {"shape": "box", "min": [-0.9, 0, -0.3], "max": [-0.3, 0.7, 0.3], "material": "white"}
        ]
    });
    for spectral in [false, true] {
        let mode = if spectral { "spectral" } else { "RGB" };
        let overrides = Overrides { spectral: Some(spectral), ..Default::default() };
        let loaded = load_str(&scene.to_string(), None, Path::new("."), &overrides).unwrap_or_else(|e| panic!("{e}"));
        same_both_ways(&format!("edge cases, {mode}, unbounded depth"), &loaded, &[0..11]);
        for depth in [0, 1, 2, 4] {
            let overrides = Overrides { max_depth: Some(depth), spectral: Some(spectral), ..Default::default() };
            let loaded = load_str(&scene.to_string(), None, Path::new("."), &overrides).unwrap();
            same_both_ways(&format!("edge cases, {mode}, max depth {depth}"), &loaded, &[0..11]);
        }
    }
}

#[test]
fn scenes_beyond_the_kernel_take_the_scalar_loop() {
    let base = |material: serde_json::Value, extra: serde_json::Value| {
        let mut scene = serde_json::json!({
            "film": {"width": 8, "height": 8},
            "camera": {"type": "perspective", "position": [0, 1, 4], "look_at": [0, 0.5, 0], "fov": 50},
            "render": {"integrator": "path", "spp": 4},
            "objects": [
                {"shape": "quad", "origin": [-2, 0, 2], "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": material},
                {"shape": "quad", "origin": [-0.5, 2, 0.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, -1], "material": {"type": "diffuse", "reflectance": 0, "emission": 5}}
            ]
        });
        for (k, v) in extra.as_object().unwrap() {
            scene[k] = v.clone();
        }
        let loaded = load_str(&scene.to_string(), None, Path::new("."), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
        integrator(&loaded.config).packet(&loaded.scene).is_some()
    };
    let diffuse = serde_json::json!({"type": "diffuse", "reflectance": 0.5});
    assert!(base(diffuse.clone(), serde_json::json!({})), "a diffuse room under an area light is admitted");
    assert!(!base(serde_json::json!({"type": "mirror"}), serde_json::json!({})), "a mirror is not");
    assert!(!base(serde_json::json!({"type": "phong", "kd": 0.5, "ks": 0.3, "shininess": 20}), serde_json::json!({})), "a Phong lobe is not");
    assert!(!base(diffuse.clone(), serde_json::json!({"background": [0.1, 0.1, 0.1]})), "a sky is not");
    assert!(!base(diffuse, serde_json::json!({"lights": [{"type": "point", "position": [0, 1, 0], "intensity": 1}]})), "a point light is not");
}
