//! Scene features end to end, each against a value computed by hand: OBJ/MTL meshes, transforms,
//! checker textures, and the rules for shapes under transforms.

mod common;

use common::{render_json, render_loaded as render_with};
use lumos_core::render::RenderOutput;
use lumos_scene::{load_file, load_str, Overrides};
use serde_json::{json, Value};
use std::path::Path;

fn render_loaded(loaded: &lumos_scene::LoadedScene) -> RenderOutput {
    render_with(loaded, false)
}

fn render_value(scene: &Value) -> RenderOutput {
    render_json(scene, 0, false)
}

/// Orthographic view from above of whatever lies around the origin, lit by a directional light at 60° from +y.
fn top_view(objects: Value, size: u64) -> Value {
    json!({
        "film": {"width": size, "height": size},
        "camera": {"type": "orthographic", "position": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 2},
        "render": {"integrator": "local", "spp": 1},
        "lights": [{"type": "directional", "direction": [-60f64.to_radians().sin(), -60f64.to_radians().cos(), 0], "intensity": 2}],
        "objects": objects
    })
}

fn assert_all(out: &RenderOutput, expected: [f32; 3]) {
    for c in &out.beauty {
        for (g, e) in c.to_array().iter().zip(expected) {
            assert!((g - e).abs() <= 1e-5, "got {c:?}, expected {expected:?}");
        }
    }
}

#[test]
fn obj_mesh_with_its_own_mtl_material() {
    let dir = std::env::temp_dir().join(format!("lumos-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A 4×4 square in y = 0 as two triangles (a quad face, triangulated by the loader), Kd from the MTL.
    std::fs::write(dir.join("floor.mtl"), "newmtl tan\nKd 0.8 0.6 0.4\nKs 0 0 0\n").unwrap();
    std::fs::write(dir.join("floor.obj"), "mtllib floor.mtl\nv -2 0 2\nv 2 0 2\nv 2 0 -2\nv -2 0 -2\nvn 0 1 0\nusemtl tan\nf 1//1 2//1 3//1 4//1\n").unwrap();
    let scene = top_view(json!([{"shape": "mesh", "file": "floor.obj"}]), 8);
    std::fs::write(dir.join("scene.json"), scene.to_string()).unwrap();
    let out = render_loaded(&load_file(&dir.join("scene.json"), &Overrides::default()).unwrap_or_else(|e| panic!("{e}")));
    // K_D·cos 60°·I = K_D·0.5·2 = K_D.
    assert_all(&out, [0.8, 0.6, 0.4]);
    // With a `material`, the scene's material replaces the file's.
    let scene = top_view(json!([{"shape": "mesh", "file": "floor.obj", "material": {"type": "diffuse", "reflectance": 0.3}}]), 8);
    std::fs::write(dir.join("scene.json"), scene.to_string()).unwrap();
    assert_all(&render_loaded(&load_file(&dir.join("scene.json"), &Overrides::default()).unwrap()), [0.3; 3]);
}

#[test]
fn transforms_place_shapes_exactly() {
    // A unit quad in the xy plane, scaled ×4, rotated −90° about x (its normal +z turns to +y) and
    // translated down by 0.5: a floor covering the view.
    let t = json!({"scale": 4, "rotate": {"axis": [1, 0, 0], "angle": -90}, "translate": [0, -0.5, 0]});
    let quad = json!({"shape": "quad", "origin": [-0.5, -0.5, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0], "transform": t, "material": {"type": "diffuse", "reflectance": 0.5}});
    assert_all(&render_value(&top_view(json!([quad]), 8)), [0.5; 3]);
    // The same as a matrix (row-major): the placement is identical.
    let m = json!({"matrix": [[4, 0, 0, 0], [0, 0, 4, -0.5], [0, -4, 0, 0], [0, 0, 0, 1]]});
    let quad_m = json!({"shape": "quad", "origin": [-0.5, -0.5, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0], "transform": m, "material": {"type": "diffuse", "reflectance": 0.5}});
    assert_all(&render_value(&top_view(json!([quad_m]), 8)), [0.5; 3]);
    // A unit box scaled to a thin slab: its top face at y = 0.1 is lit like any floor.
    let slab = json!({"shape": "box", "min": [-1, -1, -1], "max": [1, 1, 1], "transform": {"scale": [3, 0.1, 3]}, "material": {"type": "diffuse", "reflectance": 0.25}});
    assert_all(&render_value(&top_view(json!([slab]), 8)), [0.25; 3]);
}

#[test]
fn spheres_and_discs_refuse_non_uniform_scale() {
    let s = json!([{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "transform": {"scale": [1, 2, 1]}, "material": {"type": "diffuse"}}]);
    let e = load_str(&top_view(s, 4).to_string(), None, Path::new("."), &Overrides::default()).err().unwrap();
    assert_eq!(e.path, "objects[0].transform");
    // A uniform scale of a sphere scales its radius: radius 0.5 ×4 covers the whole 2-unit view.
    let s = json!([{"shape": "sphere", "center": [0, -10, 0], "radius": 0.5, "transform": {"scale": 4, "translate": [0, 8, 0]}, "material": {"type": "diffuse"}}]);
    let loaded = load_str(&top_view(s, 4).to_string(), None, Path::new("."), &Overrides::default()).unwrap();
    match loaded.scene.shapes[0] {
        lumos_core::shape::Shape::Sphere(sp) => assert!((sp.radius - 2.0).abs() < 1e-6 && (sp.center.y - -32.0).abs() < 1e-5),
        _ => panic!("a sphere"),
    }
}

#[test]
fn checker_squares_alternate_with_the_parity_rule() {
    // A floor quad from (−1, 0, 1) with edges 2·x and −2·z: texture coordinate s = (x + 1)/2,
    // t = (1 − z)/2; scale 4 → squares 0.5 units wide. An 8×8 film: each pixel centre lies in one square.
    let floor = json!({"shape": "quad", "origin": [-1, 0, 1], "edge_u": [2, 0, 0], "edge_v": [0, 0, -2],
        "material": {"type": "diffuse", "reflectance": {"checker": {"even": 0.8, "odd": 0.2, "scale": 4}}}});
    let out = render_value(&top_view(json!([floor]), 8));
    for py in 0..8 {
        for px in 0..8 {
            // Pixel centre → world: x = (px + 0.5)/8·2 − 1, z = (py + 0.5)/8·2 − 1.
            let (x, z) = ((px as f64 + 0.5) / 4.0 - 1.0, (py as f64 + 0.5) / 4.0 - 1.0);
            let (s, t) = ((x + 1.0) / 2.0, (1.0 - z) / 2.0);
            let even = ((s * 4.0).floor() as i64 + (t * 4.0).floor() as i64) % 2 == 0;
            let expected = if even { 0.8 } else { 0.2 };
            let got = out.beauty[py * 8 + px].r;
            assert!((got - expected).abs() < 1e-5, "pixel ({px},{py}): {got} vs {expected}");
        }
    }
}
