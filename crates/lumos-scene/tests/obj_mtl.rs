//! OBJ + MTL files (docs/mesh-formats.md): for every MTL illumination model, a generated OBJ+MTL
//! renders as the hand-written lumos scene with the equivalent material from the mapping table,
//! and broken files give errors that name the file, line and column.

mod common;

use common::render_loaded;
use lumos_scene::{load_str, mesh_io, Overrides};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lumos-obj-mtl-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

// A 2×2 square in z = 0 facing +z, its vertex normals tilted apart (smooth shading shows them).
const POSITIONS: [[f32; 3]; 4] = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
const NORMALS: [[f32; 3]; 4] = [[-0.3, -0.3, 1.0], [0.3, -0.3, 1.0], [0.3, 0.3, 1.0], [-0.3, 0.3, 1.0]];

fn obj_text(normals: bool) -> String {
    let mut s = String::from("mtllib square.mtl\no square\n");
    for p in POSITIONS {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    if normals {
        for n in NORMALS {
            s += &format!("vn {} {} {}\n", n[0], n[1], n[2]);
        }
    }
    s += "usemtl m\n";
    s += if normals { "f 1//1 2//2 3//3 4//4\n" } else { "f 1 2 3 4\n" };
    s
}

/// The scene around the square: a red sphere behind it (seen through kt and dielectrics), a
/// green one in front (seen in kr), a point light, an ambient light and a grey-blue background.
fn scene(square: Value) -> Value {
    json!({
        "film": {"width": 24, "height": 24},
        "camera": {"type": "perspective", "position": [0.6, 0.8, 4], "look_at": [0, 0, 0], "fov": 45},
        "render": {"integrator": "whitted", "spp": 1, "max_depth": 5},
        "background": [0.2, 0.3, 0.4],
        "lights": [{"type": "point", "position": [2, 3, 3], "intensity": 12}, {"type": "ambient", "intensity": 0.5}],
        "objects": [
            square,
            {"shape": "sphere", "center": [0, 0, -2.5], "radius": 1, "material": {"type": "diffuse", "reflectance": [0.8, 0.1, 0.1]}},
            {"shape": "sphere", "center": [1.5, 1.5, 3], "radius": 0.5, "material": {"type": "diffuse", "reflectance": [0.1, 0.8, 0.1]}}
        ]
    })
}

fn render(scene: &Value, dir: &Path) -> Vec<[f32; 3]> {
    let loaded = load_str(&scene.to_string(), None, dir, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    render_loaded(&loaded, false).beauty.iter().map(|c| c.to_array()).collect()
}

fn max_difference(a: &[[f32; 3]], b: &[[f32; 3]]) -> f32 {
    a.iter().zip(b).flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs() / y[k].abs().max(1.0))).fold(0.0, f32::max)
}

const KA: f32 = 0.2;
const KD: [f32; 3] = [0.6, 0.4, 0.2];
const KS: f32 = 0.3;
const NS: f32 = 20.0;
const NI: f32 = 1.4;
const TF: [f32; 3] = [0.9, 0.8, 0.7];

/// The material the mapping table gives illum `illum` with dissolve `d`, written by hand.
fn equivalent(illum: u8, d: f32) -> Value {
    let kd = KD.map(|x| x * d);
    match illum {
        0 => json!({"type": "phong", "kd": 0, "emission": kd, "two_sided": true, "kt": 1.0 - d, "ior": 1}),
        1 | 10 => json!({"type": "phong", "ka": KA * d, "kd": kd, "kt": 1.0 - d, "ior": 1}),
        2 => json!({"type": "phong", "ka": KA * d, "kd": kd, "ks": KS * d, "shininess": NS, "kt": 1.0 - d, "ior": 1}),
        3 | 5 | 8 => json!({"type": "phong", "ka": KA * d, "kd": kd, "ks": KS * d, "shininess": NS, "kr": KS * d, "kt": 1.0 - d, "ior": 1}),
        4 | 9 => json!({"type": "phong", "ka": KA * d, "kd": kd, "ks": KS, "shininess": NS, "kr": KS, "kt": 1.0 - d, "ior": NI}),
        6 => json!({"type": "phong", "ka": KA, "kd": KD, "ks": KS, "shininess": NS, "kr": KS, "kt": TF.map(|t| (1.0 - KS) * t), "ior": NI}),
        7 => json!({"type": "dielectric", "ior": NI, "tint": TF}),
        _ => unreachable!(),
    }
}

fn mtl_text(illum: u8, d: f32) -> String {
    format!("newmtl m\nKa {KA} {KA} {KA}\nKd {} {} {}\nKs {KS} {KS} {KS}\nNs {NS}\nNi {NI}\nTf {} {} {}\nd {d}\nillum {illum}\n", KD[0], KD[1], KD[2], TF[0], TF[1], TF[2])
}

fn inline_square(material: Value, normals: bool) -> Value {
    let mut m = json!({"shape": "mesh", "positions": POSITIONS.concat(), "indices": [0, 1, 2, 0, 2, 3], "material": material});
    if normals {
        m["normals"] = json!(NORMALS.concat());
    }
    m
}

#[test]
fn every_illum_model_renders_as_its_equivalent_lumos_material() {
    let dir = temp_dir("illum");
    std::fs::write(dir.join("square.obj"), obj_text(true)).unwrap();
    for d in [1.0, 0.6] {
        for illum in 0..=10u8 {
            std::fs::write(dir.join("square.mtl"), mtl_text(illum, d)).unwrap();
            let from_file = render(&scene(json!({"shape": "mesh", "file": "square.obj"})), &dir);
            let by_hand = render(&scene(inline_square(equivalent(illum, d), true)), &dir);
            // The same triangles and materials up to the f32 rounding of products like Kd·d.
            let diff = max_difference(&from_file, &by_hand);
            assert!(diff <= 2e-5, "illum {illum}, d {d}: largest relative difference {diff}");
            if illum == 0 && d == 1.0 {
                // Constant colour Kd whatever the lights: the centre pixel sees the square.
                let centre = from_file[12 * 24 + 12];
                assert!((0..3).all(|k| (centre[k] - KD[k]).abs() < 1e-6), "illum 0 shows Kd: {centre:?}");
            }
        }
    }
    // The models differ from one another (the scene shows kr, kt and the dielectric).
    std::fs::write(dir.join("square.mtl"), mtl_text(2, 1.0)).unwrap();
    let two = render(&scene(json!({"shape": "mesh", "file": "square.obj"})), &dir);
    for illum in [3, 6, 7] {
        std::fs::write(dir.join("square.mtl"), mtl_text(illum, 1.0)).unwrap();
        let other = render(&scene(json!({"shape": "mesh", "file": "square.obj"})), &dir);
        assert!(max_difference(&other, &two) > 0.05, "illum {illum} looks like illum 2");
    }
}

#[test]
fn ke_emits_and_normals_interpolate_or_shade_flat() {
    let dir = temp_dir("ke");
    // Ke adds emission to the illum-2 material.
    std::fs::write(dir.join("square.obj"), obj_text(true)).unwrap();
    std::fs::write(dir.join("square.mtl"), format!("{}Ke 0.5 0.25 0.125\n", mtl_text(2, 1.0))).unwrap();
    let mut m = equivalent(2, 1.0);
    m["emission"] = json!([0.5, 0.25, 0.125]);
    let diff = max_difference(&render(&scene(json!({"shape": "mesh", "file": "square.obj"})), &dir), &render(&scene(inline_square(m, true)), &dir));
    assert!(diff <= 2e-5, "Ke: {diff}");
    // Without `vn` the square is shaded flat, as an inline mesh without normals is.
    std::fs::write(dir.join("square.obj"), obj_text(false)).unwrap();
    std::fs::write(dir.join("square.mtl"), mtl_text(2, 1.0)).unwrap();
    let flat = render(&scene(json!({"shape": "mesh", "file": "square.obj"})), &dir);
    assert!(max_difference(&flat, &render(&scene(inline_square(equivalent(2, 1.0), false)), &dir)) <= 2e-5);
    assert!(max_difference(&flat, &render(&scene(inline_square(equivalent(2, 1.0), true)), &dir)) > 0.01, "the tilted normals change the shading");
}

#[test]
fn obj_groups_and_usemtl_make_one_mesh_each_with_polygons_triangulated() {
    let dir = temp_dir("groups");
    std::fs::write(dir.join("two.mtl"), "newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\nillum 1\n").unwrap();
    let obj = "mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0.5 1.5 0\nv 0 1 0\ng first\nusemtl a\nf 1 2 3 4 5\ng second\nusemtl b\nf 1 2 3\nusemtl a\nf 3 4 5\n";
    std::fs::write(dir.join("two.obj"), obj).unwrap();
    let meshes = mesh_io::load(&dir.join("two.obj"), "objects[0].file", &mut lumos_scene::textures::ImageCache::default()).unwrap_or_else(|e| panic!("{e}"));
    let triangles: Vec<usize> = meshes.iter().map(|(m, _)| m.indices.len()).collect();
    assert_eq!(triangles, [3, 1, 1], "a pentagon fans into 3 triangles; group `second` splits at its second usemtl");
    assert_eq!(meshes[0].0.indices, [[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    let kd = |i: usize| match meshes[i].1.clone().unwrap().bsdf {
        lumos_core::bsdf::Bsdf::Phong(p) => p.kd.eval([0.0, 0.0]).to_array(),
        _ => panic!(),
    };
    assert_eq!([kd(0), kd(1), kd(2)], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]);
}

/// Broken OBJ and MTL files: each error names the file and where in it, and nothing panics.
#[test]
fn broken_obj_and_mtl_files_name_the_file_line_and_column() {
    let dir = temp_dir("broken");
    let good_mtl = "newmtl m\nKd 0.5 0.5 0.5\n";
    let v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let cases: Vec<(&str, String, &str, &str)> = vec![
        ("not a number", "v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n".to_string(), good_mtl, "bad.obj:2:5: vertex: expected a number, found `x`"),
        ("NaN vertex", "v 0 0 0\nv 1 0 0\nv 0 NaN 0\nf 1 2 3\n".to_string(), good_mtl, "bad.obj:3:5: vertex: `NaN` is not a finite number"),
        ("index out of range", format!("{v3}f 1 2 7\n"), good_mtl, "bad.obj:4:7: face vertex index `7` is out of range"),
        ("normal index out of range", format!("{v3}vn 0 0 1\nf 1//1 2//1 3//2\n"), good_mtl, "bad.obj:5:13: face normal index `2` is out of range"),
        ("face of two vertices", format!("{v3}f 1 2\n"), good_mtl, "bad.obj:4:1: a face needs at least 3 vertices, found 2"),
        ("too few coordinates", format!("v 0 0\n{v3}f 1 2 3\n"), good_mtl, "bad.obj:1:6: vertex: expected 3 numbers, found 2"),
        ("no faces", v3.to_string(), good_mtl, "contains no triangles"),
        ("bad MTL colour", format!("mtllib bad.mtl\n{v3}usemtl m\nf 1 2 3\n"), "newmtl m\nKd 0.5 red 0.5\n", "bad.mtl:2:8: Kd: expected a number, found `red`"),
        ("bad illum", format!("mtllib bad.mtl\n{v3}usemtl m\nf 1 2 3\n"), "newmtl m\nKd 0.5 0.5 0.5\nillum 12\n", "bad.mtl:3: material `m`: `illum`: expected an illumination model 0–10, found 12"),
        ("dissolve out of range", format!("mtllib bad.mtl\n{v3}usemtl m\nf 1 2 3\n"), "newmtl m\n\nd 2\n", "bad.mtl:3: material `m`: `d`: expected a dissolve in [0, 1]"),
        ("spectral Tf", format!("mtllib bad.mtl\n{v3}usemtl m\nf 1 2 3\n"), "newmtl m\nTf spectral glass.rfl\n", "bad.mtl:2: material `m`: `Tf`"),
    ];
    for (what, obj, mtl, expected) in cases {
        std::fs::write(dir.join("bad.obj"), obj).unwrap();
        std::fs::write(dir.join("bad.mtl"), mtl).unwrap();
        let e = mesh_io::load(&dir.join("bad.obj"), "objects[0].file", &mut lumos_scene::textures::ImageCache::default()).expect_err(what);
        assert_eq!(e.path, "objects[0].file", "{what}");
        assert!(e.message.contains(expected), "{what}: `{}` should contain `{expected}`", e.message);
    }
    // Through a scene file, the error also names the scene and its key.
    std::fs::write(dir.join("bad.obj"), format!("{v3}f 1 2 9\n")).unwrap();
    let mut scene = scene(json!({"shape": "mesh", "file": "bad.obj"}));
    scene["objects"] = json!([scene["objects"][0]]);
    let scene = serde_json::to_string_pretty(&scene).unwrap();
    let e = load_str(&scene, Some(&dir.join("scene.json")), &dir, &Overrides::default()).err().expect("an error").to_string();
    assert!(e.contains("scene.json:") && e.contains("objects[0].file") && e.contains("bad.obj:4:7:"), "{e}");
    // A missing material library is a warning; the meshes take the default material.
    std::fs::write(dir.join("bad.obj"), format!("mtllib missing.mtl\n{v3}usemtl m\nf 1 2 3\n")).unwrap();
    let meshes = mesh_io::load(&dir.join("bad.obj"), "objects[0].file", &mut lumos_scene::textures::ImageCache::default()).unwrap();
    assert!(meshes[0].1.is_none());
    // A .gltf goes to the glTF reader, which names what is wrong with an empty object.
    std::fs::write(dir.join("m.gltf"), "{}").unwrap();
    assert!(mesh_io::load(&dir.join("m.gltf"), "f", &mut lumos_scene::textures::ImageCache::default()).unwrap_err().message.contains("not a valid glTF 2.0 file"));
}

/// `map_Kd` is an image texture read with the OBJ's texture coordinates and multiplied by Kd:
/// with Kd 1 it renders as the inline mesh with `kd: {"image": ...}`, and Kd 0.5 halves the
/// diffuse light exactly.
#[test]
fn map_kd_is_an_image_texture_times_kd() {
    let dir = temp_dir("map-kd");
    let texels = vec![200u8, 30, 30, 30, 200, 30, 30, 30, 200, 220, 220, 220];
    image::RgbImage::from_raw(2, 2, texels).unwrap().save_with_format(dir.join("tex.png"), image::ImageFormat::Png).unwrap();
    let uvs = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut obj = String::from("mtllib square.mtl\no square\n");
    for (p, t) in POSITIONS.iter().zip(uvs) {
        obj += &format!("v {} {} {}\nvt {} {}\n", p[0], p[1], p[2], t[0], t[1]);
    }
    obj += "usemtl m\nf 1/1 2/2 3/3 4/4\n";
    std::fs::write(dir.join("square.obj"), obj).unwrap();
    let lit = |kd: f32| {
        std::fs::write(dir.join("square.mtl"), format!("newmtl m\nKd {kd} {kd} {kd}\nmap_Kd tex.png\nillum 1\n")).unwrap();
        let mut s = scene(json!({"shape": "mesh", "file": "square.obj"}));
        s["lights"] = json!([{"type": "point", "position": [2, 3, 3], "intensity": 12}]);
        s["render"]["integrator"] = json!("local");
        render(&s, &dir)
    };
    let mut inline = inline_square(json!({"type": "phong", "kd": {"image": "tex.png"}}), false);
    inline["uvs"] = json!(uvs.concat());
    let mut reference = scene(inline);
    reference["lights"] = json!([{"type": "point", "position": [2, 3, 3], "intensity": 12}]);
    reference["render"]["integrator"] = json!("local");
    let (full, half) = (lit(1.0), lit(0.5));
    assert!(max_difference(&full, &render(&reference, &dir)) < 2e-5);
    let texture_colours: std::collections::BTreeSet<_> = full.iter().filter(|c| c[0] + c[1] + c[2] > 0.05).map(|c| (0..3).max_by(|&a, &b| c[a].total_cmp(&c[b])).unwrap()).collect();
    assert_eq!(texture_colours.len(), 3, "the red, green and blue texels all show");
    // The square's pixels (the spheres' are unchanged) halve, up to the film's fixed-point
    // rounding (half a unit of 2⁻²⁴ per sample mean, in each render).
    let square: Vec<usize> = (0..full.len()).filter(|&i| full[i] != half[i]).collect();
    assert!(square.len() > full.len() / 4, "{} pixels changed", square.len());
    for &i in &square {
        for k in 0..3 {
            assert!((half[i][k] - 0.5 * full[i][k]).abs() <= 1e-6 * full[i][k] + 1.0 / (1 << 24) as f32, "pixel {i}: {:?} vs {:?}", half[i], full[i]);
        }
    }
    std::fs::remove_dir_all(dir).ok();
}
