//! Writes the seed inputs of the fuzz targets (`lumos_scene::fuzzing`) into `DIR/<target>/`:
//! the built-in and test scenes, small OBJ + MTL, PLY (ASCII, binary little- and big-endian),
//! glTF (`.gltf` + buffer and `.glb`), Mitsuba XML files, images of every format read and small
//! MERL BRDF files.
//!
//! ```text
//! cargo run -p lumos-scene --example fuzz_seeds -- fuzz/seeds
//! ```
//! fuzz/README.md says how the committed corpora were grown and minimised from these.

#[path = "../tests/support/gltf_writer.rs"]
mod gltf_writer;

use lumos_scene::image_io::{write_image, Image};
use serde_json::json;
use std::fs;
use std::path::{Path, PathBuf};

fn put(dir: &Path, target: &str, name: &str, bytes: &[u8]) {
    let d = dir.join(target);
    fs::create_dir_all(&d).unwrap();
    fs::write(d.join(name), bytes).unwrap();
}

/// `a \0 b`: the two-file input of the obj_mtl and gltf targets.
fn pair(a: &[u8], b: &[u8]) -> Vec<u8> {
    [a, &[0], b].concat()
}

const CUBE_OBJ: &str = "mtllib m.mtl\n# a unit cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 -1\nvn 0 0 1\ng cube\nusemtl red\nf 1/1/1 4/4/1 3/3/1 2/2/1\nf 5/1/2 6/2/2 7/3/2 8/4/2\nusemtl glass\nf 1 2 6 5\nf 2 3 7 6\nf -1 -2 -6 -5\nf 4 1 5 8\n";
const CUBE_MTL: &str = "newmtl red\nKa 0.1 0 0\nKd 0.8 0.1 0.1\nKs 0.5 0.5 0.5\nNs 32\nillum 2\n\nnewmtl glass\nKd 0 0 0\nKs 1 1 1\nNi 1.5\nd 0.2\nillum 7\nKe 0.1 0.1 0.1\nmap_Kd missing.png\n";

fn ply_header(format: &str, vertices: usize, faces: usize, normals: bool) -> String {
    let mut h = format!("ply\nformat {format} 1.0\ncomment a tetrahedron\nelement vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\n");
    if normals {
        h.push_str("property float nx\nproperty float ny\nproperty float nz\nproperty float u\nproperty float v\n");
    }
    h.push_str(&format!("element face {faces}\nproperty list uchar int vertex_indices\nend_header\n"));
    h
}

fn ply_seeds(dir: &Path) {
    let v: [[f32; 8]; 4] = [[0., 0., 0., 0., 0., 1., 0., 0.], [1., 0., 0., 0., 0., 1., 1., 0.], [0., 1., 0., 0., 0., 1., 0., 1.], [0., 0., 1., 1., 0., 0., 1., 1.]];
    let faces: [&[i32]; 4] = [&[0, 2, 1], &[0, 1, 3], &[0, 3, 2], &[1, 2, 3, 0]];
    for normals in [false, true] {
        let n = if normals { 8 } else { 3 };
        let mut ascii = ply_header("ascii", 4, 4, normals);
        for p in &v {
            ascii.push_str(&p[..n].iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" "));
            ascii.push('\n');
        }
        for f in &faces {
            ascii.push_str(&format!("{} {}\n", f.len(), f.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" ")));
        }
        put(dir, "ply", &format!("ascii{}.ply", n), ascii.as_bytes());
        for (format, big) in [("binary_little_endian", false), ("binary_big_endian", true)] {
            let mut b = ply_header(format, 4, 4, normals).into_bytes();
            for p in &v {
                for x in &p[..n] {
                    b.extend(if big { x.to_be_bytes() } else { x.to_le_bytes() });
                }
            }
            for f in &faces {
                b.push(f.len() as u8);
                for i in *f {
                    b.extend(if big { i.to_be_bytes() } else { i.to_le_bytes() });
                }
            }
            put(dir, "ply", &format!("{format}{n}.ply"), &b);
        }
    }
}

fn gltf_seeds(dir: &Path, scratch: &Path) {
    let mut w = gltf_writer::GltfWriter::new();
    let positions = [0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.];
    let normals = [0., 0., 1., 0., 0., 1., 0., 0., 1., 1., 0., 0.];
    let uvs = [0., 0., 1., 0., 0., 1., 1., 1.];
    let material = w.add("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.1, 1], "metallicFactor": 0.5, "roughnessFactor": 0.3}, "emissiveFactor": [0.1, 0.1, 0.1]}));
    let mesh = w.mesh(&positions, Some(&normals), Some(&uvs), &[0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3], Some(material));
    w.node(json!({"mesh": mesh, "translation": [0, 0, -1], "rotation": [0, 0.38268343, 0, 0.9238795], "scale": [1, 2, 1]}), true);
    let camera = w.add("cameras", json!({"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1, "aspectRatio": 1.5}}));
    w.node(json!({"camera": camera, "translation": [0, 0.5, 4]}), true);
    let light = w.light(json!({"type": "spot", "color": [1, 0.9, 0.8], "intensity": 20, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}}));
    w.node(json!({"extensions": {"KHR_lights_punctual": {"light": light}}, "translation": [1, 3, 1]}), true);
    let point = w.light(json!({"type": "point", "intensity": 5, "range": 10}));
    w.node(json!({"extensions": {"KHR_lights_punctual": {"light": point}}, "translation": [-1, 2, 1]}), true);
    let gltf = w.write_gltf(scratch, "b");
    put(dir, "gltf", "tetra-gltf", &pair(&fs::read(&gltf).unwrap(), &fs::read(scratch.join("b.bin")).unwrap()));
    put(dir, "gltf", "tetra.glb", &fs::read(w.write_glb(scratch, "t")).unwrap());
    // A data-URI buffer and an embedded PNG texture.
    let mut t = gltf_writer::GltfWriter::new();
    let mesh = t.mesh(&positions, None, Some(&uvs), &[0, 1, 2], Some(0));
    t.node(json!({"mesh": mesh}), true);
    let png = png_bytes(2, 2);
    let mut bin = t.bin.clone();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let view = bin.len();
    bin.extend_from_slice(&png);
    t.bin = bin;
    t.add("bufferViews", json!({"buffer": 0, "byteOffset": view, "byteLength": png.len()}));
    t.add("images", json!({"bufferView": t.root["bufferViews"].as_array().unwrap().len() - 1, "mimeType": "image/png"}));
    t.add("textures", json!({"source": 0}));
    t.add("materials", json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "normalTexture": {"index": 0, "scale": 0.5}}));
    put(dir, "gltf", "textured.glb", &fs::read(t.write_glb(scratch, "x")).unwrap());
}

fn png_bytes(w: u32, h: u32) -> Vec<u8> {
    let img = image::RgbImage::from_fn(w, h, |x, y| image::Rgb([(x * 120) as u8, (y * 90) as u8, 200]));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn image_seeds(dir: &Path, scratch: &Path, root: &Path) {
    let mut img = Image::new(6, 4);
    for y in 0..4 {
        for x in 0..6 {
            img.set(x, y, [x as f32 * 0.3, y as f32 * 0.5, 1.5]);
        }
    }
    for ext in ["exr", "hdr", "pfm", "png"] {
        let path = scratch.join(format!("i.{ext}"));
        write_image(&path, &img, 0.0).unwrap();
        put(dir, "image", &format!("gradient.{ext}"), &fs::read(&path).unwrap());
    }
    let grey = image::GrayImage::from_fn(5, 3, |x, y| image::Luma([(x * 40 + y * 10) as u8]));
    let mut jpeg = std::io::Cursor::new(Vec::new());
    image::DynamicImage::ImageLuma8(grey.clone()).to_rgb8().write_to(&mut jpeg, image::ImageFormat::Jpeg).unwrap();
    put(dir, "image", "gradient.jpg", &jpeg.into_inner());
    let mut grey_png = std::io::Cursor::new(Vec::new());
    grey.write_to(&mut grey_png, image::ImageFormat::Png).unwrap();
    put(dir, "image", "grey.png", &grey_png.into_inner());
    for name in ["arrow.png", "bumps.png"] {
        put(dir, "image", name, &fs::read(root.join("scenes/textures").join(name)).unwrap());
    }
}

/// A small scene with every spectral form of the format (docs/spectral.md).
const SPECTRAL_JSON: &str = r#"{
  "film": {"width": 8, "height": 6, "color_space": "xyz"},
  "camera": {"type": "perspective", "position": [0, 1, 5], "look_at": [0, 1, 0], "fov": 40},
  "render": {"integrator": "path", "spp": 2, "spectral": true},
  "background": {"illuminant": "D50", "scale": 0.2},
  "materials": {
    "prism": {"type": "dielectric", "ior": {"sellmeier": [1.04, 0.23, 1.01, 0.006, 0.02, 103.6]}},
    "water": {"type": "phong", "kd": {"spectrum": [[400, 0.1], [550, 0.6], [700, 0.2]], "scale": 0.9}, "kt": 0.5, "ior": {"cauchy": [1.32, 0.003]}},
    "metal": {"type": "conductor", "eta": {"spectrum": [[400, 1.5], [700, 0.2]]}, "k": {"spectrum": [[400, 1.9], [700, 3.5]]}, "roughness": 0.3},
    "gold": {"type": "conductor", "metal": "Au"}
  },
  "lights": [{"type": "point", "position": [2, 4, 2], "intensity": {"blackbody": 2700, "scale": 10}}],
  "objects": [
    {"shape": "sphere", "center": [-1, 1, 0], "radius": 0.5, "material": "prism"},
    {"shape": "sphere", "center": [0, 1, 0], "radius": 0.5, "material": "water"},
    {"shape": "sphere", "center": [1, 1, 0], "radius": 0.5, "material": "metal"},
    {"shape": "quad", "origin": [-2, 0, 2], "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": "gold"}
  ]
}"#;

const MITSUBA: [(&str, &str); 4] = [
    (
        "spectral.xml",
        r#"<scene version="3.0.0">
    <sensor type="perspective"><float name="fov" value="40"/>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film></sensor>
    <emitter type="constant"><spectrum name="radiance" value="400:0.5, 550:1, 700:0.8"/></emitter>
    <emitter type="point"><point name="position" x="0" y="3" z="0"/><spectrum name="intensity" type="blackbody"><float name="temperature" value="3200"/></spectrum></emitter>
    <shape type="sphere"><bsdf type="roughconductor"><string name="material" value="Cu"/><float name="alpha" value="0.1"/></bsdf></shape>
    <shape type="sphere"><point name="center" x="1" y="0" z="0"/><bsdf type="conductor"><spectrum name="eta" value="400:1.2, 700:0.3"/><spectrum name="k" value="400:2, 700:4"/></bsdf></shape>
</scene>"#,
    ),
    (
        "cbox.xml",
        r#"<?xml version="1.0"?>
<scene version="3.0.0">
    <default name="spp" value="16"/>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="39.3"/><string name="fov_axis" value="y"/>
        <transform name="to_world"><lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film>
    </sensor>
    <bsdf type="twosided" id="white"><bsdf type="diffuse"><rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/></bsdf></bsdf>
    <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.57, 0.04, 0.04"/></bsdf>
    <shape type="rectangle" id="floor"><transform name="to_world"><rotate x="1" angle="-90"/><translate y="-1"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><rotate y="1" angle="90"/><translate x="-1"/></transform><ref id="red"/></shape>
    <shape type="cube"><transform name="to_world"><scale value="0.3"/><rotate y="1" angle="20"/><translate x="0.3" y="-0.7"/></transform><ref id="white"/></shape>
    <shape type="sphere"><point name="center" x="-0.4" y="-0.6" z="0.2"/><float name="radius" value="0.3"/><bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale x="0.2" y="0.2"/><rotate x="1" angle="90"/><translate y="0.99"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf><emitter type="area"><rgb name="radiance" value="18.4, 15.6, 8.0"/></emitter></shape>
</scene>
"#,
    ),
    (
        "lights.xml",
        r#"<scene version="3.0.0">
    <sensor type="thinlens"><float name="aperture_radius" value="0.05"/><float name="focus_distance" value="4"/><float name="fov" value="45"/><string name="fov_axis" value="x"/>
        <transform name="to_world"><matrix value="1 0 0 0 0 1 0 1 0 0 1 5 0 0 0 1"/></transform>
        <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="12"/><rfilter type="gaussian"/></film></sensor>
    <integrator type="direct"/>
    <emitter type="point"><point name="position" value="1, 3, 2"/><rgb name="intensity" value="10"/></emitter>
    <emitter type="spot"><transform name="to_world"><lookat origin="0, 4, 0" target="0, 0, 0"/></transform><float name="cutoff_angle" value="30"/><float name="beam_width" value="20"/><rgb name="intensity" value="20"/></emitter>
    <emitter type="directional"><vector name="direction" value="0, -1, -1"/><rgb name="irradiance" value="2"/></emitter>
    <emitter type="constant"><rgb name="radiance" value="0.1"/></emitter>
    <shape type="disk"><transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform><bsdf type="roughconductor"><float name="alpha" value="0.2"/></bsdf></shape>
    <shape type="sphere"><float name="radius" value="0.7"/><bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.2, 0.3, 0.8"/></bsdf></shape>
    <shape type="sphere"><point name="center" value="1.5, 0.5, 0"/><float name="radius" value="0.5"/><bsdf type="roughplastic"><float name="alpha" value="0.1"/></bsdf></shape>
    <shape type="sphere"><point name="center" value="-1.5, 0.5, 0"/><float name="radius" value="0.5"/><bsdf type="conductor"/></shape>
</scene>
"#,
    ),
    (
        "checker.xml",
        r#"<scene version="3.0.0">
    <default name="res" value="8"/>
    <sensor type="orthographic"><transform name="to_world"><scale x="2" y="2"/><lookat origin="0, 5, 0" target="0, 0, 0" up="0, 0, 1"/></transform>
        <film type="hdrfilm"><integer name="width" value="$res"/><integer name="height" value="$res"/></film></sensor>
    <integrator type="path"><integer name="max_depth" value="-1"/></integrator>
    <emitter type="envmap"><string name="filename" value="missing.exr"/></emitter>
    <shape type="rectangle"><bsdf type="diffuse"><texture type="checkerboard" name="reflectance"><rgb name="color0" value="0.1"/><rgb name="color1" value="0.9"/></texture></bsdf></shape>
    <shape type="obj"><string name="filename" value="missing.obj"/></shape>
</scene>
"#,
    ),
];

fn main() {
    let dir = PathBuf::from(std::env::args().nth(1).expect("usage: fuzz_seeds DIR"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scratch = std::env::temp_dir().join(format!("lumos-fuzz-seeds-{}", std::process::id()));
    fs::create_dir_all(&scratch).unwrap();
    for name in lumos_scene::builtin::names() {
        put(&dir, "scene_json", &format!("{name}.json"), lumos_scene::builtin::get(name).unwrap().as_bytes());
    }
    put(&dir, "scene_json", "spectral.json", SPECTRAL_JSON.as_bytes());
    for folder in ["tests/scenes", "tests/data"] {
        for e in fs::read_dir(root.join(folder)).unwrap().flatten() {
            if e.path().extension().is_some_and(|x| x == "json") {
                put(&dir, "scene_json", &e.file_name().to_string_lossy(), &fs::read(e.path()).unwrap());
            }
        }
    }
    put(&dir, "obj_mtl", "cube", &pair(CUBE_OBJ.as_bytes(), CUBE_MTL.as_bytes()));
    put(&dir, "obj_mtl", "triangle", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
    ply_seeds(&dir);
    gltf_seeds(&dir, &scratch);
    for (name, text) in MITSUBA {
        put(&dir, "mitsuba_xml", name, text.as_bytes());
    }
    image_seeds(&dir, &scratch, &root);
    merl_seeds(&dir);
    fs::remove_dir_all(&scratch).unwrap();
}

/// MERL BRDF files, all small (a file with MERL's bins is 35 MB): a header alone, short and
/// wrong headers, MERL's header over a truncated body, and whole tables of a few bins (which
/// `merl::parse_any` reads) with plain, missing (negative), NaN and too large values.
fn merl_seeds(dir: &Path) {
    use lumos_core::bsdf::MeasuredTable;
    let header = |d: [i32; 3]| d.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>();
    put(dir, "merl", "empty", b"");
    put(dir, "merl", "short-header", &header([90, 90, 180])[..7]);
    put(dir, "merl", "merl-header-only", &header([90, 90, 180]));
    put(dir, "merl", "merl-header-truncated", &[header([90, 90, 180]), vec![0x40; 64]].concat());
    put(dir, "merl", "phi-bins-360", &[header([90, 90, 360]), vec![0; 48]].concat());
    put(dir, "merl", "zero-bins", &header([0, 90, 180]));
    let lobe = MeasuredTable::from_fn([3, 2, 4], |wi, wo| lumos_core::Color::new(0.2, 0.1, 0.05) * (1.0 + 10.0 * ((wi + wo).normalize().z.max(0.0)).powi(20)));
    let bytes = lumos_scene::merl::to_bytes(&lobe);
    put(dir, "merl", "lobe-3x2x4", &bytes);
    let with = |i: usize, v: f64| {
        let mut b = bytes.clone();
        b[12 + 8 * i..20 + 8 * i].copy_from_slice(&v.to_le_bytes());
        b
    };
    put(dir, "merl", "lobe-missing-values", &with(5, -1.0));
    put(dir, "merl", "lobe-nan", &with(30, f64::NAN));
    put(dir, "merl", "lobe-too-large", &with(60, 1e300));
    put(dir, "merl", "one-bin", &lumos_scene::merl::to_bytes(&MeasuredTable::from_fn([1, 1, 1], |_, _| lumos_core::Color::grey(0.3))));
}
