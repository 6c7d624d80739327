//! glTF reading: node hierarchies, cameras and punctual lights land where the file puts them;
//! `.gltf` + `.bin` and `.glb` read the same; broken files give located errors.

#[path = "support/gltf_writer.rs"]
mod gltf_writer;

use gltf_writer::GltfWriter;
use lumos_core::math::{vec3, Vec3};
use lumos_scene::gltf::{read, GltfLightKind, GltfProjection};
use serde_json::json;
use std::path::PathBuf;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lumos-gltf-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

/// A triangle under a parent translated by (1, 2, 3) and a child rotated 90° about +z and scaled
/// by 2; a camera and three lights on nodes of their own.
fn hierarchy() -> GltfWriter {
    let mut w = GltfWriter::new();
    let mesh = w.mesh(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], Some(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]), Some(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]), &[0, 1, 2], None);
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let child = w.node(json!({"mesh": mesh, "rotation": [0.0, 0.0, s, s], "scale": [2.0, 2.0, 2.0]}), false);
    w.node(json!({"translation": [1.0, 2.0, 3.0], "children": [child]}), true);
    let camera = w.add("cameras", json!({"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.1}}));
    w.node(json!({"camera": camera, "translation": [0.0, 1.0, 5.0]}), true);
    let sun = w.light(json!({"type": "directional", "color": [1.0, 0.9, 0.8], "intensity": 3.0}));
    // Rotated −90° about +x: the node's −z points down (−y).
    w.node(json!({"extensions": {"KHR_lights_punctual": {"light": sun}}, "rotation": [-s, 0.0, 0.0, s]}), true);
    let bulb = w.light(json!({"type": "point", "intensity": 50.0, "range": 10.0}));
    w.node(json!({"extensions": {"KHR_lights_punctual": {"light": bulb}}, "translation": [0.0, 4.0, 0.0]}), true);
    let spot = w.light(json!({"type": "spot", "intensity": 20.0, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}}));
    w.node(json!({"extensions": {"KHR_lights_punctual": {"light": spot}}, "matrix": [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0, 1.0]}), true);
    w
}

#[test]
fn nodes_cameras_and_lights_are_placed_in_world_space() {
    let dir = temp_dir("hierarchy");
    let f = read(&hierarchy().write_gltf(&dir, "h"), "mesh").unwrap();
    assert_eq!(f.primitives.len(), 1);
    let m = &f.primitives[0].mesh;
    // Child: rotate (x → y, y → −x) then scale 2; parent: translate (1, 2, 3).
    assert!(close(m.positions[0], vec3(1.0, 2.0, 3.0)));
    assert!(close(m.positions[1], vec3(1.0, 4.0, 3.0)), "{:?}", m.positions[1]);
    assert!(close(m.positions[2], vec3(-1.0, 2.0, 3.0)), "{:?}", m.positions[2]);
    assert!(close(m.normals[0], vec3(0.0, 0.0, 1.0)), "rotation about z and uniform scale keep +z normals");
    assert_eq!(m.uvs[1], [1.0, 0.0]);
    assert_eq!(m.indices, vec![[0, 1, 2]], "no mirroring: the winding is kept");

    let cam = &f.cameras[0];
    assert!(close(cam.position, vec3(0.0, 1.0, 5.0)) && close(cam.forward, vec3(0.0, 0.0, -1.0)) && close(cam.up, vec3(0.0, 1.0, 0.0)));
    assert_eq!(cam.projection, GltfProjection::Perspective { yfov: 0.8, aspect: Some(1.5) });

    assert_eq!(f.lights.len(), 3);
    let sun = &f.lights[0];
    assert_eq!((sun.kind, sun.color, sun.intensity), (GltfLightKind::Directional, [1.0, 0.9, 0.8], 3.0));
    assert!(close(sun.direction, vec3(0.0, -1.0, 0.0)), "{:?}", sun.direction);
    let bulb = &f.lights[1];
    assert_eq!((bulb.kind, bulb.color, bulb.range), (GltfLightKind::Point, [1.0, 1.0, 1.0], Some(10.0)));
    assert!(close(bulb.position, vec3(0.0, 4.0, 0.0)));
    let spot = &f.lights[2];
    assert_eq!(spot.kind, GltfLightKind::Spot { inner: 0.2, outer: 0.5 });
    assert!(close(spot.position, vec3(2.0, 0.0, 0.0)) && close(spot.direction, vec3(0.0, 0.0, -1.0)));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn gltf_and_glb_read_the_same() {
    let dir = temp_dir("glb");
    let w = hierarchy();
    let a = read(&w.write_gltf(&dir, "same"), "mesh").unwrap();
    let b = read(&w.write_glb(&dir, "same"), "mesh").unwrap();
    assert_eq!(a.primitives.len(), b.primitives.len());
    for (p, q) in a.primitives.iter().zip(&b.primitives) {
        assert_eq!((&p.mesh.positions, &p.mesh.normals, &p.mesh.uvs, &p.mesh.indices), (&q.mesh.positions, &q.mesh.normals, &q.mesh.uvs, &q.mesh.indices));
    }
    assert_eq!(a.cameras, b.cameras);
    assert_eq!(a.lights, b.lights);
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_mirroring_transform_swaps_the_winding() {
    let dir = temp_dir("mirror");
    let mut w = GltfWriter::new();
    let mesh = w.mesh(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], None, None, &[0, 1, 2], None);
    w.node(json!({"mesh": mesh, "scale": [-1.0, 1.0, 1.0]}), true);
    let f = read(&w.write_glb(&dir, "m"), "mesh").unwrap();
    let m = &f.primitives[0].mesh;
    assert_eq!(m.indices, vec![[0, 2, 1]]);
    // The geometric normal from the new winding still faces +z, as the file's front face did.
    let n = (m.positions[2] - m.positions[0]).cross(m.positions[1] - m.positions[0]);
    assert!(n.z > 0.0, "{n:?}");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn materials_read_factors_textures_and_extensions() {
    let dir = temp_dir("material");
    let mut w = GltfWriter::new();
    w.add("images", json!({"uri": "wood.png"}));
    w.add("samplers", json!({"wrapS": 33071, "wrapT": 10497, "magFilter": 9728}));
    w.add("textures", json!({"source": 0, "sampler": 0}));
    let material = w.add(
        "materials",
        json!({
            "name": "varnish",
            "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.6, 0.7, 1.0], "metallicFactor": 0.25, "roughnessFactor": 0.75,
                "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.0], "scale": [2.0, 2.0]}}}},
            "emissiveFactor": [1.0, 0.5, 0.0],
            "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}, "KHR_materials_transmission": {"transmissionFactor": 0.5}, "KHR_materials_ior": {"ior": 1.33}},
            "doubleSided": true
        }),
    );
    let mesh = w.mesh(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], None, None, &[0, 1, 2], Some(material));
    w.node(json!({"mesh": mesh}), true);
    w.root["extensionsUsed"] = json!(["KHR_materials_emissive_strength", "KHR_materials_transmission", "KHR_materials_ior", "KHR_texture_transform"]);
    let f = read(&w.write_gltf(&dir, "mat"), "mesh").unwrap();
    let m = &f.materials[0];
    assert_eq!((m.name.as_str(), m.base_color, m.metallic, m.roughness), ("varnish", [0.5, 0.6, 0.7, 1.0], 0.25, 0.75));
    assert_eq!((m.emissive, m.transmission, m.ior, m.double_sided), ([4.0, 2.0, 0.0], 0.5, 1.33, true));
    let t = m.base_color_texture.as_ref().unwrap();
    assert_eq!(t.image, 0);
    assert_eq!(t.wrap, [lumos_scene::gltf::Wrap::Clamp, lumos_scene::gltf::Wrap::Repeat]);
    assert!(t.nearest);
    assert_eq!(t.transform.unwrap().offset, [0.5, 0.0]);
    assert_eq!(f.images[0], lumos_scene::gltf::ImageSource::File(dir.join("wood.png")));
    assert_eq!(f.primitives[0].material, Some(0));
    std::fs::remove_dir_all(dir).ok();
}

/// Each broken file gives an error naming the file and what is wrong, never a panic.
#[test]
fn broken_files_give_located_errors() {
    let dir = temp_dir("broken");
    let good = hierarchy();
    let gltf_text = |root: &serde_json::Value, name: &str| {
        let p = dir.join(format!("{name}.gltf"));
        std::fs::write(&p, serde_json::to_string(root).unwrap()).unwrap();
        p
    };
    good.write_gltf(&dir, "base");
    let base_root: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("base.gltf")).unwrap()).unwrap();
    let mut cases: Vec<(PathBuf, &str)> = Vec::new();
    let p = dir.join("syntax.gltf");
    std::fs::write(&p, "{\"asset\": {\"version\": \"2.0\"},\n \"nodes\": [}").unwrap();
    cases.push((p, "line 2"));
    let mut r = base_root.clone();
    r.as_object_mut().unwrap().remove("asset");
    cases.push((gltf_text(&r, "no-asset"), "asset"));
    let mut r = base_root.clone();
    r["accessors"][0]["count"] = json!(1000);
    cases.push((gltf_text(&r, "long-accessor"), "accessors[0]"));
    let mut r = base_root.clone();
    r["buffers"][0]["uri"] = json!("missing.bin");
    cases.push((gltf_text(&r, "missing-bin"), "missing.bin"));
    let mut r = base_root.clone();
    r["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99);
    cases.push((gltf_text(&r, "bad-reference"), "POSITION"));
    let mut w = GltfWriter::new();
    let mesh = w.mesh(&[0.0; 9], None, None, &[0, 1, 7], None);
    w.node(json!({"mesh": mesh}), true);
    cases.push((w.write_gltf(&dir, "bad-index"), "index 7 is out of range"));
    let glb = good.write_glb(&dir, "whole");
    let bytes = std::fs::read(&glb).unwrap();
    let p = dir.join("truncated.glb");
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    cases.push((p, "not a valid glTF"));
    cases.push((dir.join("absent.glb"), "cannot read"));
    for (path, expected) in cases {
        let e = read(&path, "objects[0].file").expect_err(&path.display().to_string()).to_string();
        assert!(e.contains(&path.display().to_string()) && e.contains(expected) && e.contains("objects[0].file"), "{}: {e}", path.display());
    }
    std::fs::remove_dir_all(dir).ok();
}

/// The scene made of a glTF file: the camera, the film's aspect and the lights in lumos units
/// (c·E/π for a directional light of E lux, c·I/π for a point or spot light of I candela;
/// docs/gltf.md), a valid lumos scene description.
#[test]
fn scene_conversion_keeps_the_camera_and_converts_light_units() {
    let dir = temp_dir("convert");
    let f = read(&hierarchy().write_glb(&dir, "c"), "mesh").unwrap();
    let mut notes = Vec::new();
    let scene = lumos_scene::gltf::scene_json(&f, "c.glb", &mut notes);
    let pi = std::f64::consts::PI;
    let near = |v: &serde_json::Value, x: f64| (v.as_f64().unwrap() - x).abs() < 1e-5;
    assert_eq!(scene["film"]["width"], 640);
    assert_eq!(scene["film"]["height"], 427, "640 / 1.5 rounded");
    assert!(near(&scene["camera"]["fov"], 0.8f64.to_degrees()));
    assert_eq!(scene["camera"]["position"], json!([0.0, 1.0, 5.0]));
    assert_eq!(scene["camera"]["look_at"], json!([0.0, 1.0, 4.0]));
    let lights = scene["lights"].as_array().unwrap();
    for (channel, c) in [1.0, 0.9, 0.8].into_iter().enumerate() {
        assert!(near(&lights[0]["intensity"][channel], 3.0 * c as f32 as f64 / pi), "{}", lights[0]);
    }
    assert!(near(&lights[0]["direction"][1], -1.0));
    assert!(near(&lights[1]["intensity"][0], 50.0 / pi) && lights[1]["type"] == "point");
    assert!(near(&lights[2]["cutoff"], 0.5f32.to_degrees() as f64) && near(&lights[2]["falloff_start"], 0.2f32.to_degrees() as f64));
    assert!(near(&lights[2]["intensity"][2], 20.0 / pi));
    assert_eq!(lights[1]["range"], 10.0, "the point light's range carries over");
    assert!(lights[0].get("range").is_none() && lights[2].get("range").is_none());
    assert!(notes.is_empty(), "{notes:?}");
    assert_eq!(scene["objects"][0]["file"], "c.glb");
    assert!(scene["objects"][0].get("material").is_none(), "the file's own materials");
    lumos_scene::from_value(scene).expect("a valid lumos scene description");
    std::fs::remove_dir_all(dir).ok();
}

/// Without a camera, one looks down −z at the bounding sphere's centre from r / sin(20°); without
/// lights, a key light is added.
#[test]
fn a_file_without_camera_or_lights_gets_a_framing_camera_and_a_key_light() {
    let dir = temp_dir("default-camera");
    let mut w = GltfWriter::new();
    let mesh = w.mesh(&[-1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0], None, None, &[0, 1, 2], None);
    w.node(json!({"mesh": mesh, "translation": [0.0, 0.0, -2.0]}), true);
    let f = read(&w.write_gltf(&dir, "d"), "mesh").unwrap();
    let mut notes = Vec::new();
    let scene = lumos_scene::gltf::scene_json(&f, "d.gltf", &mut notes);
    let distance = 2f64.sqrt() / 20f64.to_radians().sin();
    let z = scene["camera"]["position"][2].as_f64().unwrap();
    assert!((z - (-2.0 + distance)).abs() < 1e-4, "{z}");
    assert_eq!(scene["camera"]["look_at"], json!([0.0, 0.0, -2.0]));
    assert_eq!(scene["lights"].as_array().unwrap().len(), 1);
    assert_eq!(scene["lights"][0]["type"], "directional");
    assert_eq!(notes.len(), 2, "{notes:?}");
    std::fs::remove_dir_all(dir).ok();
}
