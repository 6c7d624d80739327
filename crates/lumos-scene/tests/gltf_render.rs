//! glTF files render as the equivalent hand-written lumos scene: a node hierarchy, a camera,
//! one light of each `KHR_lights_punctual` type and a textured metallic-roughness material, as
//! `.gltf` + `.bin` + `.png` and as one `.glb` with the image inside; and `lumos convert`'s
//! JSON of the file renders the same.

mod common;
#[path = "support/gltf_writer.rs"]
mod gltf_writer;

use common::render_loaded;
use gltf_writer::GltfWriter;
use lumos_scene::desc::IntegratorDesc;
use lumos_scene::{load_file, load_str, Overrides};
use serde_json::json;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lumos-gltf-render-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 2×2 PNG, top row red and green, bottom row blue and white.
fn png_bytes() -> Vec<u8> {
    let image = image::RgbImage::from_raw(2, 2, vec![200, 30, 30, 30, 200, 30, 30, 30, 200, 220, 220, 220]).unwrap();
    let mut out = std::io::Cursor::new(Vec::new());
    image.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

const YFOV: f64 = 0.7;

/// The floor: a unit square in its node's xz-plane, under a child node scaled (2, 1, 2) and a
/// parent translated by (0, −1, 0); the camera at (0, 0.5, 6) looking down −z; a directional
/// light shining down (node rotated −90° about x), a point light and a spot light pointing down.
fn scene(embed_image: bool) -> GltfWriter {
    let mut w = GltfWriter::new();
    let s = std::f32::consts::FRAC_1_SQRT_2;
    if embed_image {
        let bytes = png_bytes();
        let view = {
            while !w.bin.len().is_multiple_of(4) {
                w.bin.push(0);
            }
            let offset = w.bin.len();
            w.bin.extend_from_slice(&bytes);
            w.add("bufferViews", json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}))
        };
        w.add("images", json!({"bufferView": view, "mimeType": "image/png"}));
    } else {
        w.add("images", json!({"uri": "tex.png"}));
    }
    w.add("textures", json!({"source": 0}));
    let material = w.add("materials", json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0, "roughnessFactor": 0.8}}));
    let positions = [-1.0, 0.0, -1.0, 1.0, 0.0, -1.0, 1.0, 0.0, 1.0, -1.0, 0.0, 1.0];
    let normals = [0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let uvs = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0];
    let mesh = w.mesh(&positions, Some(&normals), Some(&uvs), &[0, 3, 2, 0, 2, 1], Some(material));
    let child = w.node(json!({"mesh": mesh, "scale": [2.0, 1.0, 2.0]}), false);
    w.node(json!({"translation": [0.0, -1.0, 0.0], "children": [child]}), true);
    let camera = w.add("cameras", json!({"type": "perspective", "perspective": {"yfov": YFOV, "aspectRatio": 1.5, "znear": 0.1}}));
    w.node(json!({"camera": camera, "translation": [0.0, 0.5, 6.0]}), true);
    let down = json!([-s, 0.0, 0.0, s]);
    let sun = w.light(json!({"type": "directional", "color": [1.0, 0.9, 0.8], "intensity": 2.0}));
    w.node(json!({"extensions": {"KHR_lights_punctual": {"light": sun}}, "rotation": down}), true);
    let bulb = w.light(json!({"type": "point", "color": [0.8, 0.9, 1.0], "intensity": 10.0}));
    w.node(json!({"extensions": {"KHR_lights_punctual": {"light": bulb}}, "translation": [1.0, 1.0, 0.0]}), true);
    let spot = w.light(json!({"type": "spot", "intensity": 15.0, "spot": {"innerConeAngle": 0.3, "outerConeAngle": 0.6}}));
    w.node(json!({"extensions": {"KHR_lights_punctual": {"light": spot}}, "translation": [-1.0, 1.0, 0.0], "rotation": down}), true);
    w
}

/// The same scene written by hand in lumos's format: the floor in world space with v turned up
/// (lumos's v = 0 is the image's bottom row), the lights in lumos units (glTF's lux and candela
/// divided by π: docs/gltf.md), the cones in degrees.
fn equivalent(dir: &Path) -> serde_json::Value {
    std::fs::write(dir.join("tex.png"), png_bytes()).unwrap();
    json!({
        "film": {"width": 48, "height": 32},
        "camera": {"type": "perspective", "position": [0, 0.5, 6], "look_at": [0, 0.5, 5], "up": [0, 1, 0], "fov": YFOV.to_degrees()},
        "render": {"integrator": "local", "spp": 4, "seed": 0},
        "materials": {"floor": {"type": "pbr", "base_color": {"image": "tex.png"}, "metallic": 0, "roughness": 0.8}},
        "lights": [
            {"type": "directional", "direction": [0, -1, 0], "intensity": [2.0 / PI, 1.8 / PI, 1.6 / PI]},
            {"type": "point", "position": [1, 1, 0], "intensity": [8.0 / PI, 9.0 / PI, 10.0 / PI]},
            {"type": "spot", "position": [-1, 1, 0], "direction": [0, -1, 0], "intensity": 15.0 / PI, "cutoff": 0.6f64.to_degrees(), "falloff_start": 0.3f64.to_degrees()}
        ],
        "objects": [{"shape": "mesh", "material": "floor",
            "positions": [-2, -1, -2, 2, -1, -2, 2, -1, 2, -2, -1, 2],
            "normals": [0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0],
            "uvs": [0, 1, 1, 1, 1, 0, 0, 0],
            "indices": [0, 3, 2, 0, 2, 1]}]
    })
}

fn overrides() -> Overrides {
    Overrides { width: Some(48), height: Some(32), spp: Some(4), seed: Some(0), integrator: Some(IntegratorDesc::Local), ..Default::default() }
}

fn assert_same_image(a: &[lumos_core::Color], b: &[lumos_core::Color], what: &str) {
    assert_eq!(a.len(), b.len());
    let mut lit = 0;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        for (p, q) in [(x.r, y.r), (x.g, y.g), (x.b, y.b)] {
            // Transforms, unit conversions and light directions are rounded differently.
            assert!((p - q).abs() <= 1e-4 * p.abs().max(q.abs()) + 1e-6, "{what}: pixel {i}: {x:?} vs {y:?}");
        }
        lit += (x.r + x.g + x.b > 0.01) as usize;
    }
    assert!(lit > a.len() / 8, "{what}: the floor is lit ({lit} of {} pixels)", a.len());
}

#[test]
fn gltf_and_glb_render_as_the_equivalent_lumos_scene() {
    let dir = temp_dir("equivalent");
    let reference = {
        let loaded = load_str(&equivalent(&dir).to_string(), None, &dir, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
        render_loaded(&loaded, false).beauty
    };
    // Three texels of different colours must all show: the texture is read upright and unmirrored.
    let distinct: std::collections::BTreeSet<_> = reference.iter().filter(|c| c.r + c.g + c.b > 0.05).map(|c| [c.r > c.g && c.r > c.b, c.g > c.r && c.g > c.b, c.b > c.r && c.b > c.g]).collect();
    assert!(distinct.len() >= 3, "{distinct:?}");
    for (name, path) in [("gltf", scene(false).write_gltf(&dir, "floor")), ("glb", scene(true).write_glb(&dir, "floor"))] {
        let loaded = load_file(&path, &overrides()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_same_image(&render_loaded(&loaded, false).beauty, &reference, name);
    }
    std::fs::remove_dir_all(dir).ok();
}

/// `lumos convert`'s value of a glTF file (the file named as its mesh, relative to the output
/// folder) loads and renders like the file itself.
#[test]
fn converted_gltf_renders_as_the_file() {
    let dir = temp_dir("convert");
    let path = scene(true).write_glb(&dir, "floor");
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let value = lumos_scene::import::convert(&path, &out).unwrap();
    assert_eq!(value["objects"][0]["file"], "../floor.glb");
    let converted = load_str(&value.to_string(), None, &out, &overrides()).unwrap_or_else(|e| panic!("{e}"));
    let direct = load_file(&path, &overrides()).unwrap();
    assert_eq!(render_loaded(&converted, false).beauty, render_loaded(&direct, false).beauty);
    std::fs::remove_dir_all(dir).ok();
}

/// A glTF file named as a mesh of a JSON scene: with `material`, that material; without, the
/// file's own.
#[test]
fn a_gltf_mesh_in_a_json_scene_uses_its_own_materials_unless_given_one() {
    let dir = temp_dir("mesh");
    scene(true).write_glb(&dir, "floor");
    let mut json = equivalent(&dir);
    json["objects"] = json!([{"shape": "mesh", "file": "floor.glb"}]);
    let own = render_loaded(&load_str(&json.to_string(), None, &dir, &Overrides::default()).unwrap(), false).beauty;
    let reference = render_loaded(&load_str(&equivalent(&dir).to_string(), None, &dir, &Overrides::default()).unwrap(), false).beauty;
    assert_same_image(&own, &reference, "own material");
    json["objects"][0]["material"] = json!({"type": "diffuse", "reflectance": 0.5});
    let grey = render_loaded(&load_str(&json.to_string(), None, &dir, &Overrides::default()).unwrap(), false).beauty;
    // Grey under the lights' mild tints: no channel more than 1.5 times another (the texels differ
    // by more than 6 times).
    let lit: Vec<_> = grey.iter().filter(|c| c.r + c.g + c.b > 0.01).collect();
    assert!(lit.len() > grey.len() / 8 && lit.iter().all(|c| c.r.max(c.g).max(c.b) < 1.5 * c.r.min(c.g).min(c.b)), "the scene's grey material replaces the file's");
    std::fs::remove_dir_all(dir).ok();
}

/// A point light's `range` (from glTF) multiplies its light by (1 − (d/range)⁴)², zero beyond:
/// the quad 1 below a light of range 2 gets (15/16)² of the light without a range, and none
/// with range 0.5.
#[test]
fn a_range_windows_the_light() {
    let dir = temp_dir("range");
    let quad = |range: Option<f64>| {
        let mut light = json!({"type": "point", "position": [0, 1, 0], "intensity": 2});
        if let Some(r) = range {
            light["range"] = json!(r);
        }
        json!({
            "film": {"width": 1, "height": 1},
            "camera": {"type": "orthographic", "position": [0, 2, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 0.01},
            "render": {"integrator": "local", "spp": 1},
            "lights": [light],
            "objects": [{"shape": "quad", "origin": [-1, 0, 1], "edge_u": [2, 0, 0], "edge_v": [0, 0, -2], "material": {"type": "diffuse", "reflectance": 1}}]
        })
    };
    let centre = |range| render_loaded(&load_str(&quad(range).to_string(), None, &dir, &Overrides::default()).unwrap_or_else(|e| panic!("{e}")), false).beauty[0].r;
    let free = centre(None);
    assert!((free - 2.0).abs() < 1e-3, "I/d² = 2 ({free})");
    assert!((centre(Some(2.0)) - free * (15.0f32 / 16.0).powi(2)).abs() < 1e-5);
    assert_eq!(centre(Some(0.5)), 0.0);
    std::fs::remove_dir_all(dir).ok();
}
