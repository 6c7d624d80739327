//! glTF's `EXT_lights_ies`: profiles by `uri` and in a `bufferView`, instanced on rotated nodes,
//! import as `photometric` lights (nadir = the node's −z, C = 0° = the node's +x, candela × the
//! instance's multiplier × colour / π, as `KHR_lights_punctual` candela) and render as the
//! equivalent hand-written lumos scene.

mod common;
#[path = "support/gltf_writer.rs"]
mod gltf_writer;

use gltf_writer::GltfWriter;
use lumos_scene::{load_file, load_str, Overrides};
use serde_json::json;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/photometric")).join(name)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lumos-gltf-ies-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Quaternion (x, y, z, w) of a rotation by `angle` about unit `axis`.
fn quat(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let s = (angle / 2.0).sin();
    [axis[0] * s, axis[1] * s, axis[2] * s, (angle / 2.0).cos()]
}

fn mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]
}

/// A floor (y = 0, 8 × 8), an orthographic camera looking down, the RAB high bay by `uri` at
/// (0.4, 2.5, 0) turned 30° about y (after aiming −z down), and the RAB downlight embedded in a
/// bufferView at (−1.5, 2, 0.5), tinted and scaled. Returns the turn.
fn scene(w: &mut GltfWriter) -> f64 {
    let positions = [-4.0, 0.0, -4.0, 4.0, 0.0, -4.0, 4.0, 0.0, 4.0, -4.0, 0.0, 4.0];
    let normals = [0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let material = w.add("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}}));
    let mesh = w.mesh(&positions, Some(&normals), None, &[0, 3, 2, 0, 2, 1], Some(material));
    w.node(json!({"mesh": mesh}), true);
    let camera = w.add("cameras", json!({"type": "orthographic", "orthographic": {"xmag": 4.0, "ymag": 4.0, "znear": 0.1, "zfar": 100.0}}));
    let down = quat([1.0, 0.0, 0.0], -std::f64::consts::FRAC_PI_2);
    w.node(json!({"camera": camera, "translation": [0.0, 6.0, 0.0], "rotation": down}), true);
    let text = std::fs::read(data("rab-7.ies")).unwrap();
    while !w.bin.len().is_multiple_of(4) {
        w.bin.push(0);
    }
    let offset = w.bin.len();
    w.bin.extend_from_slice(&text);
    let view = w.add("bufferViews", json!({"buffer": 0, "byteOffset": offset, "byteLength": text.len()}));
    w.root["extensions"] = json!({"EXT_lights_ies": {"lights": [{"uri": "high%20bay.ies"}, {"bufferView": view, "mimeType": "application/x-ies-lm-63"}]}});
    w.root["extensionsUsed"] = json!(["EXT_lights_ies"]);
    let theta = 30f64.to_radians();
    let turned = mul(quat([0.0, 1.0, 0.0], theta), down);
    w.node(json!({"translation": [0.4, 2.5, 0.0], "rotation": turned, "extensions": {"EXT_lights_ies": {"light": 0}}}), true);
    w.node(json!({"translation": [-1.5, 2.0, 0.5], "rotation": down, "extensions": {"EXT_lights_ies": {"light": 1, "multiplier": 2.0, "color": [1.0, 0.5, 0.25]}}}), true);
    theta
}

#[test]
fn ext_lights_ies_imports_as_photometric_lights_and_renders_as_their_lumos_scene() {
    let dir = temp_dir("render");
    std::fs::copy(data("rab-3.ies"), dir.join("high bay.ies")).unwrap();
    let mut w = GltfWriter::new();
    let theta = scene(&mut w);
    let file = w.write_gltf(&dir, "room");
    let imported = lumos_scene::import::import(&file).unwrap().unwrap();
    let lights = imported.scene["lights"].as_array().unwrap();
    assert_eq!(lights.len(), 2, "{lights:?}");
    let close = |v: &serde_json::Value, e: [f64; 3]| (0..3).all(|k| (v[k].as_f64().unwrap() - e[k]).abs() < 1e-6);
    let pi = std::f64::consts::PI;
    // The high bay: nadir down; the node's +x turned 30° about y is (cos 30°, 0, −sin 30°).
    assert_eq!(lights[0]["profile"], "high bay.ies");
    assert!(close(&lights[0]["direction"], [0.0, -1.0, 0.0]), "{}", lights[0]["direction"]);
    assert!(close(&lights[0]["c0"], [theta.cos(), 0.0, -theta.sin()]), "{}", lights[0]["c0"]);
    assert!(close(&lights[0]["intensity"], [1.0 / pi; 3]));
    // The embedded downlight: its text inline, multiplier × colour / π.
    assert_eq!(lights[1]["profile"]["ies"].as_str().unwrap(), std::fs::read_to_string(data("rab-7.ies")).unwrap());
    assert!(close(&lights[1]["intensity"], [2.0 / pi, 1.0 / pi, 0.5 / pi]));
    // The same scene by hand: a quad floor of the same material, the camera, the two lights.
    let hand = json!({
        "film": {"width": 48, "height": 48},
        "camera": {"type": "orthographic", "position": [0, 6, 0], "look_at": [0, 5, 0], "up": [0, 0, -1], "height": 8},
        "render": {"integrator": "local", "spp": 4},
        "objects": [{"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "pbr", "base_color": 1, "metallic": 0, "roughness": 1}}],
        "lights": [
            {"type": "photometric", "position": [0.4, 2.5, 0], "c0": [theta.cos(), 0, -theta.sin()], "profile": "high bay.ies", "intensity": 1.0 / pi},
            {"type": "photometric", "position": [-1.5, 2, 0.5], "profile": "rab-7.ies", "intensity": [2.0 / pi, 1.0 / pi, 0.5 / pi]}
        ]
    });
    std::fs::copy(data("rab-7.ies"), dir.join("rab-7.ies")).unwrap();
    let overrides = Overrides { width: Some(48), height: Some(48), spp: Some(4), integrator: Some(lumos_scene::desc::IntegratorDesc::Local), ..Default::default() };
    let from_gltf = common::render_loaded(&load_file(&file, &overrides).unwrap_or_else(|e| panic!("{e}")), false);
    let by_hand = common::render_loaded(&load_str(&hand.to_string(), None, &dir, &overrides).unwrap_or_else(|e| panic!("{e}")), false);
    let (mut worst, mut peak) = (0.0f32, 0.0f32);
    for (a, b) in from_gltf.beauty.iter().zip(&by_hand.beauty) {
        for (x, y) in [(a.r, b.r), (a.g, b.g), (a.b, b.b)] {
            worst = worst.max((x - y).abs());
            peak = peak.max(y);
        }
    }
    // The same material on two triangles and on a quad: equal to rounding.
    assert!(peak > 0.1, "the floor is lit");
    assert!(worst <= 1e-4 * peak, "largest difference {worst} (peak {peak})");
}

#[test]
fn malformed_ext_lights_ies_is_refused_with_its_place() {
    let dir = temp_dir("errors");
    for (edit, expected) in [
        (json!({"lights": [{"bufferView": 0}]}), "needs `mimeType` \"application/x-ies-lm-63\""),
        (json!({"lights": [{}]}), "expected exactly one of `uri` or `bufferView`"),
        (json!({"lights": [{"bufferView": 99, "mimeType": "application/x-ies-lm-63"}]}), "bufferView: expected the index"),
        (json!({"lights": "none"}), "expected `lights`, an array"),
    ] {
        let mut w = GltfWriter::new();
        w.floats(&[0.0, 0.0, 0.0], "VEC3");
        w.root["extensions"] = json!({"EXT_lights_ies": edit});
        let file = w.write_gltf(&dir, "bad");
        let e = lumos_scene::import::import(&file).unwrap_err().to_string();
        assert!(e.contains("bad.gltf") && e.contains(expected), "{e}");
    }
    let mut w = GltfWriter::new();
    w.root["extensions"] = json!({"EXT_lights_ies": {"lights": [{"uri": "x.ies"}]}});
    w.node(json!({"extensions": {"EXT_lights_ies": {"light": 3}}}), true);
    let e = lumos_scene::import::import(&w.write_gltf(&dir, "bad-node")).unwrap_err().to_string();
    assert!(e.contains("nodes[0].extensions.EXT_lights_ies.light: expected the index of one of the file's 1 light profiles"), "{e}");
    // A profile file that is missing is reported when the scene is built, at the light.
    let mut w = GltfWriter::new();
    let mesh = w.mesh(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0], None, None, &[0, 2, 1], None);
    w.node(json!({"mesh": mesh}), true);
    w.root["extensions"] = json!({"EXT_lights_ies": {"lights": [{"uri": "missing.ies"}]}});
    w.node(json!({"extensions": {"EXT_lights_ies": {"light": 0, "multiplier": 1.5}}}), true);
    let e = load_file(&w.write_gltf(&dir, "missing"), &Overrides::default()).err().expect("a missing profile").to_string();
    assert!(e.contains("lights[0].profile") && e.contains("missing.ies"), "{e}");
}
