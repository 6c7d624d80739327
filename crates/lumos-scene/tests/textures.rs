//! Image textures and normal maps end to end (docs/textures.md), against closed forms: texel
//! values decoded from files written here, the `local` equation K_D·max(N·L, 0)·I on textured
//! and normal-mapped quads, a checkerboard image against the `checker` texture, and an emissive
//! image texture lighting a floor in `path` as two uniform emitters do.

mod common;

use common::{render_json, render_loaded};
use lumos_core::bsdf::Bsdf;
use lumos_core::render::RenderOutput;
use lumos_core::texture::Texture;
use lumos_scene::image_io::{read_texture, write_image, Image, TexelEncoding};
use lumos_scene::textures::ImageCache;
use lumos_scene::{load_str, LoadedScene, Overrides};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A fresh directory for one test's files, removed when the test ends.
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("lumos-textures-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// Writes an 8-bit RGB PNG from bytes, top row first.
fn write_png(path: &Path, width: u32, height: u32, bytes: &[u8]) {
    image::RgbImage::from_raw(width, height, bytes.to_vec()).unwrap().save_with_format(path, image::ImageFormat::Png).unwrap();
}

fn load(scene: &Value, dir: &Path) -> LoadedScene {
    load_str(&scene.to_string(), None, dir, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn render_in(scene: &Value, dir: &Path) -> RenderOutput {
    render_loaded(&load(scene, dir), false)
}

fn load_err(scene: &Value, dir: &Path) -> String {
    match load_str(&scene.to_string(), None, dir, &Overrides::default()) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

/// The exact sRGB decoding curve, in f64.
fn srgb_decode(byte: u8) -> f64 {
    let x = byte as f64 / 255.0;
    if x <= 0.04045 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) }
}

/// A quad in the plane y = 0 from (−1, 0, 1) with edge_u = 2·x (image right) and edge_v = −2·z
/// (image up), seen from above by an orthographic camera whose image up is −z: the texture
/// appears on the film as in the file. A directional light shines from `to_light` with intensity 3.
fn quad_scene(material: Value, to_light: [f64; 3], size: u64, integrator: &str) -> Value {
    json!({
        "film": {"width": size, "height": size},
        "camera": {"type": "orthographic", "position": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 2},
        "render": {"integrator": integrator, "spp": 1},
        "lights": [{"type": "directional", "direction": [-to_light[0], -to_light[1], -to_light[2]], "intensity": 3}],
        "objects": [{"shape": "quad", "origin": [-1, 0, 1], "edge_u": [2, 0, 0], "edge_v": [0, 0, -2], "material": material}]
    })
}

#[test]
fn srgb_png_and_linear_data_decode_to_the_expected_values() {
    let dir = scratch("decode");
    let file = dir.join("t.png");
    // Top row: 0, 128 (grey) | bottom row: 255, 64.
    write_png(&file, 2, 2, &[0, 0, 0, 128, 128, 128, 255, 255, 255, 64, 64, 64]);
    let img = read_texture(&file, TexelEncoding::Srgb).unwrap();
    assert_eq!((img.width, img.height), (2, 2));
    // sRGB: ((c/255 + 0.055)/1.055)^2.4 = 0.2158605 for 128, 0.0512695 for 64.
    let expected = [0.0, 0.2158605, 1.0, 0.0512695];
    for (k, e) in expected.iter().enumerate() {
        let got = img.get(k % 2, k / 2);
        assert!(got.iter().all(|g| (g - e).abs() < 1e-7), "texel {k}: {got:?} vs {e}");
    }
    let data = read_texture(&file, TexelEncoding::Linear).unwrap();
    assert_eq!(data.get(1, 0), [128.0 / 255.0; 3]);
    assert_eq!(data.get(1, 1), [64.0 / 255.0; 3]);
}

#[test]
fn jpeg_is_decoded_as_srgb() {
    let dir = scratch("jpeg");
    let file = dir.join("grey.jpg");
    let grey = image::RgbImage::from_pixel(16, 16, image::Rgb([128, 128, 128]));
    grey.save_with_format(&file, image::ImageFormat::Jpeg).unwrap();
    let img = read_texture(&file, TexelEncoding::Srgb).unwrap();
    assert_eq!((img.width, img.height), (16, 16));
    // A flat JPEG decodes to within a code or two of its value: sRGB(127..129) ⊂ 0.2158 ± 0.004.
    for v in &img.data {
        assert!((v - 0.2158605).abs() < 0.004, "{v}");
    }
}

#[test]
fn textured_quad_shows_each_texel_times_cos_theta_times_intensity() {
    // A 2×2 image, nearest filtering: the film's quadrants show its texels, upright (the file's
    // top-left texel at the film's top-left). L at 60° from the normal, I = 3:
    // radiance = K_D·cos 60°·3 = 1.5·K_D per channel.
    let dir = scratch("quadrants");
    let bytes = [200, 30, 30, 30, 200, 30, 30, 30, 200, 255, 128, 64];
    write_png(&dir.join("q.png"), 2, 2, &bytes);
    let to_light = [60f64.to_radians().sin(), 60f64.to_radians().cos(), 0.0];
    let material = json!({"type": "diffuse", "reflectance": {"image": "q.png", "filter": "nearest"}});
    let out = render_in(&quad_scene(material, to_light, 8, "local"), &dir);
    for py in 0..8 {
        for px in 0..8 {
            let texel = (py / 4) * 2 + px / 4;
            let got = out.beauty[py * 8 + px].to_array();
            for c in 0..3 {
                let expected = srgb_decode(bytes[3 * texel + c]) * 60f64.to_radians().cos() * 3.0;
                assert!((got[c] as f64 - expected).abs() < 1e-5, "pixel ({px},{py}) channel {c}: {} vs {expected}", got[c]);
            }
        }
    }
}

#[test]
fn bilinear_filtering_blends_between_texel_centres() {
    // A 2×1 image (black | white) with clamp: along s the value ramps from 0 at the first texel
    // centre (s = 1/4) to 1 at the second (s = 3/4), clamped outside. Linear data (EXR) and a
    // light straight above (radiance = K_D·3).
    let dir = scratch("bilinear");
    let mut img = Image::new(2, 1);
    img.set(1, 0, [1.0, 1.0, 1.0]);
    write_image(&dir.join("ramp.exr"), &img, 0.0).unwrap();
    let material = json!({"type": "diffuse", "reflectance": {"image": "ramp.exr", "wrap": "clamp"}});
    let out = render_in(&quad_scene(material, [0.0, 1.0, 0.0], 16, "local"), &dir);
    // One jittered sample per pixel: the value lies between the ramp's values at the pixel's edges.
    let ramp = |s: f64| 3.0 * ((s - 0.25) / 0.5).clamp(0.0, 1.0);
    for px in 0..16 {
        let (lo, hi) = (ramp(px as f64 / 16.0), ramp((px + 1) as f64 / 16.0));
        for py in 0..16 {
            let got = out.beauty[py * 16 + px].r as f64;
            assert!(got >= lo - 1e-5 && got <= hi + 1e-5, "pixel ({px},{py}): {got} not in [{lo}, {hi}]");
        }
    }
    // Pixels wholly before the first centre or after the last hold the edge texels.
    assert!(out.beauty[3].r == 0.0 && (out.beauty[12].r - 3.0).abs() < 1e-6);
}

#[test]
fn checkerboard_image_renders_as_the_checker_texture() {
    // A 4×4 image holding the checker's parity rule texel by texel (texel (i, j), j from the
    // bottom, is `even` where i + j is even), nearest filtering: every pixel centre of an 8×8
    // film lies inside one texel and sees the checker's colour there, bit for bit.
    let dir = scratch("checker");
    let (even, odd) = ([0.8f32, 0.7, 0.6], [0.1f32, 0.2, 0.3]);
    let mut img = Image::new(4, 4);
    for row in 0..4 {
        for i in 0..4 {
            let j = 3 - row;
            img.set(i, row, if (i + j) % 2 == 0 { even } else { odd });
        }
    }
    write_image(&dir.join("checker.exr"), &img, 0.0).unwrap();
    let light = [0.3, 0.9, 0.1];
    let image = render_in(&quad_scene(json!({"type": "diffuse", "reflectance": {"image": "checker.exr", "filter": "nearest"}}), light, 8, "local"), &dir);
    let checker = json!({"checker": {"even": even.map(f64::from), "odd": odd.map(f64::from), "scale": 4}});
    let reference = render_in(&quad_scene(json!({"type": "diffuse", "reflectance": checker}), light, 8, "local"), &dir);
    assert_eq!(image.beauty, reference.beauty);
    assert!(image.beauty.iter().any(|c| c.r > 0.3) && image.beauty.iter().any(|c| c.r < 0.3));
}

#[test]
fn one_file_is_decoded_once_and_shared() {
    let dir = scratch("shared");
    write_png(&dir.join("a.png"), 1, 1, &[10, 20, 30]);
    let scene = json!({
        "film": {"width": 2, "height": 2},
        "camera": {"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40},
        "materials": {
            "m1": {"type": "diffuse", "reflectance": {"image": "a.png"}},
            "m2": {"type": "phong", "kd": {"image": "a.png", "scale": 3}, "ks": {"image": "a.png"}}
        },
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "m1"}]
    });
    let loaded = load(&scene, &dir);
    let images: Vec<_> = loaded
        .scene
        .materials
        .iter()
        .flat_map(|m| match &m.bsdf {
            Bsdf::Phong(p) => vec![p.kd.clone(), p.ks.clone()],
            _ => vec![],
        })
        .filter_map(|t| if let Texture::Image(i) = t { Some(i.image) } else { None })
        .collect();
    assert_eq!(images.len(), 3);
    assert!(images.iter().all(|i| Arc::ptr_eq(i, &images[0])));
    // Colour and data decodings of one file are two entries.
    let mut cache = ImageCache::default();
    let a = cache.load(&dir.join("a.png"), TexelEncoding::Srgb, "x").unwrap();
    let b = cache.load(&dir.join("a.png"), TexelEncoding::Srgb, "x").unwrap();
    let c = cache.load(&dir.join("a.png"), TexelEncoding::Linear, "x").unwrap();
    assert!(Arc::ptr_eq(&a, &b) && !Arc::ptr_eq(&a, &c));
    assert_eq!(cache.len(), 2);
    assert_eq!(c.texel(0, 0).r, 10.0 / 255.0);
}

#[test]
fn flat_normal_map_leaves_the_image_bit_identical() {
    // (0.5, 0.5, 1) encodes the unperturbed normal; as a constant and as an image, on a sphere
    // (∂p/∂u from φ), a disc and a quad, in `path` with reflections between them.
    let dir = scratch("flat");
    let mut img = Image::new(2, 2);
    for k in 0..4 {
        img.set(k % 2, k / 2, [0.5, 0.5, 1.0]);
    }
    write_image(&dir.join("flat.exr"), &img, 0.0).unwrap();
    let scene = |normal_map: Option<Value>| {
        let mut m = json!({"type": "phong", "kd": [0.6, 0.5, 0.4], "ks": 0.3, "shininess": 20});
        if let Some(n) = normal_map {
            m["normal_map"] = n;
        }
        json!({
            "film": {"width": 24, "height": 24},
            "camera": {"type": "perspective", "position": [0, 1, 4], "look_at": [0, 0.5, 0], "fov": 45},
            "render": {"integrator": "path", "spp": 4, "max_depth": 3},
            "background": 0.2,
            "materials": {"m": m},
            "lights": [{"type": "point", "position": [2, 3, 2], "intensity": 6}],
            "objects": [
                {"shape": "sphere", "center": [0, 0.7, 0], "radius": 0.7, "material": "m"},
                {"shape": "disc", "center": [1.2, 0.3, 0], "normal": [0, 0.5, 1], "radius": 0.4, "material": "m"},
                {"shape": "quad", "origin": [-3, 0, 3], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "m"}
            ]
        })
    };
    let plain = render_json(&scene(None), 0, false);
    for map in [json!([0.5, 0.5, 1.0]), json!({"image": "flat.exr"})] {
        let mapped = render_in(&scene(Some(map.clone())), &dir);
        assert_eq!(plain.beauty, mapped.beauty, "normal_map {map}");
    }
}

#[test]
fn tilted_normal_map_gives_kd_times_the_tilted_cosine() {
    // m = 2c − 1 tilts N = +y by α = 40° toward T = ∂p/∂u = +x (red) or toward B = ∂p/∂v = −z
    // (green). The light comes from 70° on the same side, so N'·L = cos(70° − 40°) where the
    // unperturbed N·L would be cos 70°: radiance = K_D·cos 30°·3 (`local`, no ambient).
    let (alpha, beta) = (40f64.to_radians(), 70f64.to_radians());
    let kd = 0.6;
    let c = |x: f64| 0.5 + 0.5 * x;
    let cases = [
        (json!([c(alpha.sin()), 0.5, c(alpha.cos())]), [beta.sin(), beta.cos(), 0.0]),
        (json!([0.5, c(alpha.sin()), c(alpha.cos())]), [0.0, beta.cos(), -beta.sin()]),
    ];
    for (map, to_light) in cases {
        let material = json!({"type": "phong", "kd": kd, "normal_map": map});
        let out = render_json(&quad_scene(material, to_light, 4, "local"), 0, false);
        let expected = kd * (beta - alpha).cos() * 3.0;
        for p in &out.beauty {
            assert!((p.r as f64 - expected).abs() < 1e-5, "normal_map {map}: {} vs {expected}", p.r);
        }
        // The same light without the map sees cos 70°.
        let plain = render_json(&quad_scene(json!({"type": "phong", "kd": kd}), to_light, 4, "local"), 0, false);
        assert!((plain.beauty[0].r as f64 - kd * beta.cos() * 3.0).abs() < 1e-5);
    }
}

#[test]
fn emissive_image_lights_like_the_emitters_it_is_made_of() {
    // A ceiling quad whose emission is a 2×1 image (E1 | E2, nearest) against two half quads of
    // uniform emission E1 and E2: `path` (light sampling at the sampled point's uv, selection by
    // power from the image's maximum) must give the same floor in expectation. The mean image
    // over K = 8 seeds of each; the difference within 5 standard errors (false failure < 6·10⁻⁷).
    let dir = scratch("emission");
    let mut img = Image::new(2, 1);
    img.set(0, 0, [4.0, 4.0, 4.0]);
    img.set(1, 0, [1.0, 1.0, 1.0]);
    write_image(&dir.join("e.exr"), &img, 0.0).unwrap();
    let base = |ceiling: Value| {
        let mut objects = vec![json!({"shape": "quad", "origin": [-2, 0, 2], "edge_u": [4, 0, 0], "edge_v": [0, 0, -4], "material": {"type": "diffuse", "reflectance": 0.7}})];
        objects.extend(ceiling.as_array().unwrap().iter().cloned());
        json!({
            "film": {"width": 12, "height": 12},
            "camera": {"type": "perspective", "position": [0, 0.5, 3], "look_at": [0, 0, 0], "fov": 50},
            "render": {"integrator": "path", "spp": 16, "max_depth": 2},
            "objects": objects
        })
    };
    // Ceiling at y = 1 facing down: origin (−1, 1, −1), edge_u = +2x, edge_v = +2z (u × v = −y).
    let textured = base(json!([{"shape": "quad", "origin": [-1, 1, -1], "edge_u": [2, 0, 0], "edge_v": [0, 0, 2],
        "material": {"type": "emitter", "radiance": {"image": "e.exr", "filter": "nearest"}}}]));
    let split = base(json!([
        {"shape": "quad", "origin": [-1, 1, -1], "edge_u": [1, 0, 0], "edge_v": [0, 0, 2], "material": {"type": "emitter", "radiance": 4}},
        {"shape": "quad", "origin": [0, 1, -1], "edge_u": [1, 0, 0], "edge_v": [0, 0, 2], "material": {"type": "emitter", "radiance": 1}}
    ]));
    let mean = |scene: &Value| {
        let means: Vec<f64> = (0..8)
            .map(|seed| {
                let loaded = load_str(&scene.to_string(), None, &dir, &Overrides { seed: Some(seed), ..Default::default() }).unwrap();
                let out = render_loaded(&loaded, false);
                out.beauty.iter().map(|c| c.r as f64).sum::<f64>() / out.beauty.len() as f64
            })
            .collect();
        common::mean_and_se(&means)
    };
    let ((a, sa), (b, sb)) = (mean(&textured), mean(&split));
    let tol = 5.0 * (sa * sa + sb * sb).sqrt();
    assert!((a - b).abs() <= tol, "textured {a} ± {sa} vs split {b} ± {sb}");
    assert!(a > 0.05, "the floor is lit: {a}");
}

#[test]
fn bad_texture_files_and_keys_are_errors_naming_the_place() {
    let dir = scratch("errors");
    std::fs::write(dir.join("junk.png"), b"not a png at all").unwrap();
    std::fs::write(dir.join("t.tga"), b"x").unwrap();
    let scene = |kd: Value| {
        json!({
            "film": {"width": 2, "height": 2},
            "camera": {"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40},
            "materials": {"m": {"type": "phong", "kd": kd}},
            "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "m"}]
        })
    };
    let cases = [
        (json!({"image": "missing.png"}), vec!["materials.m.kd.image", "missing.png", "does not exist"]),
        (json!({"image": "junk.png"}), vec!["materials.m.kd.image", "junk.png", "PNG"]),
        (json!({"image": "t.tga"}), vec!["materials.m.kd.image", "t.tga", "unsupported texture format", ".jpg"]),
        (json!({"image": "junk.png", "wrap": "mirror"}), vec!["materials.m.kd.wrap", "`repeat`", "`clamp`"]),
        (json!({"image": "junk.png", "filter": "cubic"}), vec!["materials.m.kd.filter", "`bilinear`", "`nearest`"]),
        (json!({"image": "junk.png", "scale": [1, 0]}), vec!["materials.m.kd.scale", "non-zero"]),
        (json!({"checker": {"even": 1, "odd": 0}, "wrap": "clamp"}), vec!["materials.m.kd", "apply to image textures"]),
    ];
    for (kd, needles) in cases {
        let e = load_err(&scene(kd.clone()), &dir);
        for n in needles {
            assert!(e.contains(n), "{kd}: `{e}` should mention `{n}`");
        }
    }
    // With a scene file, the error carries its line and column.
    let text = "{\n  \"film\": {\"width\": 2, \"height\": 2},\n  \"camera\": {\"type\": \"perspective\", \"position\": [0, 0, 5], \"look_at\": [0, 0, 0], \"fov\": 40},\n  \"materials\": {\"m\": {\"type\": \"diffuse\", \"normal_map\": {\"image\": \"gone.png\"}}},\n  \"objects\": []\n}";
    let e = load_str(text, Some(Path::new("s.json")), &dir, &Overrides::default()).err().unwrap().to_string();
    assert!(e.starts_with("s.json:4:") && e.contains("materials.m.normal_map.image") && e.contains("gone.png"), "{e}");
}

#[test]
fn a_rebuild_through_the_edit_cache_reuses_the_decoded_images() {
    // Python's parameter edits prepare the scene again with a MeshCache: the image is decoded
    // once and the second build shares its texels; a changed file is decoded again.
    let dir = scratch("rebuild");
    let file = dir.join("a.png");
    write_png(&file, 1, 1, &[10, 20, 30]);
    let scene = json!({
        "film": {"width": 2, "height": 2},
        "camera": {"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40},
        "materials": {"m": {"type": "diffuse", "reflectance": {"image": "a.png"}}},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "m"}]
    });
    let desc = lumos_scene::parse(&scene.to_string(), None).unwrap();
    let mut cache = lumos_scene::obj::MeshCache::default();
    let kd = |cache: &mut lumos_scene::obj::MeshCache| {
        let loaded = lumos_scene::prepare(&desc, &dir, &Overrides::default(), Some(cache)).unwrap().build();
        match &loaded.scene.materials[0].bsdf {
            Bsdf::Phong(p) => match &p.kd {
                Texture::Image(i) => i.image.clone(),
                other => panic!("{other:?}"),
            },
            other => panic!("{other:?}"),
        }
    };
    let (a, b) = (kd(&mut cache), kd(&mut cache));
    assert!(Arc::ptr_eq(&a, &b));
    assert_eq!(cache.images.len(), 1);
    write_png(&file, 2, 1, &[200, 20, 30, 0, 0, 0]);
    let c = kd(&mut cache);
    assert_eq!(c.width(), 2);
}
