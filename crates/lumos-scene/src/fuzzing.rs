//! The fuzz targets' bodies: one function per input format, taking arbitrary bytes through the
//! same path a user's file takes (written to a scratch file, then read, validated, built and
//! rendered tiny). Errors are the expected outcome for most inputs; a panic, an abort, an
//! out-of-memory or a hang is a finding. `fuzz/` (cargo-fuzz, nightly) calls these; the test
//! `tests/fuzz_corpora.rs` replays every committed corpus input through them on stable.
//!
//! Multi-file inputs are split at the first NUL byte: `obj_mtl` is `OBJ \0 MTL` (the OBJ's
//! `mtllib m.mtl` names the second part), `gltf` is `JSON \0 BIN` (a `.gltf` whose buffer `b.bin`
//! is the second part) unless it starts with the GLB magic `glTF`, then it is a whole `.glb`.
//! `image` picks the format by the file's magic bytes. `merl` is one MERL BRDF file.
//!
//! Every target runs under a memory limit of [`FUZZ_MEMORY_LIMIT`] ([`crate::memory`]), so a
//! size that gets past the checks shows as an allocation beyond libFuzzer's `-malloc_limit_mb`.

use crate::build::{integrator, LoadedScene};
use crate::image_io::{read_image, read_texture, TexelEncoding};
use crate::{import, memory, Overrides};
use lumos_core::render::{render, RenderSettings};
use std::cell::OnceCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// The memory budget of a fuzz run, in bytes.
pub const FUZZ_MEMORY_LIMIT: u64 = 256 << 20;

/// A fuzz target's body.
pub type Target = fn(&[u8]);

/// Every target: its name (the folder of its corpus under `fuzz/corpus/`) and its body.
pub const TARGETS: [(&str, Target); 8] = [("scene_json", scene_json), ("obj_mtl", obj_mtl), ("ply", ply), ("gltf", gltf), ("mitsuba_xml", mitsuba_xml), ("image", image), ("photometric", photometric), ("merl", merl)];

thread_local! {
    static SCRATCH: OnceCell<PathBuf> = const { OnceCell::new() };
}

/// This thread's scratch directory, in the temporary directory (`TMPDIR`).
fn scratch() -> PathBuf {
    SCRATCH.with(|s| {
        s.get_or_init(|| {
            let dir = std::env::temp_dir().join(format!("lumos-fuzz-{}-{:?}", std::process::id(), std::thread::current().id()).replace(['(', ')'], ""));
            std::fs::create_dir_all(&dir).expect("a scratch directory for the fuzz inputs");
            dir
        })
        .clone()
    })
}

/// Writes `parts` (file name, bytes) into the scratch directory, removing what an earlier input
/// left there; returns the directory.
fn files(parts: &[(&str, &[u8])]) -> PathBuf {
    let dir = scratch();
    if let Ok(entries) = std::fs::read_dir(&dir) {
        for e in entries.flatten() {
            let _ = std::fs::remove_file(e.path());
        }
    }
    for (name, bytes) in parts {
        std::fs::write(dir.join(name), bytes).expect("writing a fuzz input to the scratch directory");
    }
    dir
}

/// `data` split at its first NUL byte (the second part empty when there is none).
fn split(data: &[u8]) -> (&[u8], &[u8]) {
    match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[]),
    }
}

/// A 4×4-pixel, 1-spp render of a loaded scene with every per-term layer, depth at most 4 and at
/// most 4 light samples: the whole shading path at a cost that bounds the time of one input.
fn tiny_render(loaded: &LoadedScene) {
    let mut config = loaded.config.clone();
    config.max_depth = Some(config.max_depth.map_or(4, |d| if d < 0 { 4 } else { d.min(4) }));
    config.light_samples = config.light_samples.min(4);
    let settings = RenderSettings { width: 4, height: 4, spp: 1, ..config.settings(true) };
    let out = render(&loaded.scene, integrator(&config).as_ref(), &settings, &|_, _| {}, &AtomicBool::new(false)).expect("a 4×4 film always fits");
    assert_eq!(out.beauty.len(), 16);
}

/// A JSON scene file with `objects` that reads the mesh file `file`: how a mesh file is used.
fn mesh_scene(file: &str) -> String {
    format!(
        r#"{{"film": {{"width": 4, "height": 4}}, "camera": {{"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40}},
            "lights": [{{"type": "point", "position": [1, 2, 3], "intensity": 5}}], "objects": [{{"shape": "mesh", "file": "{file}"}}]}}"#
    )
}

/// Loads the scene file `file` (JSON or importable) as `lumos render` does, then renders it tiny.
fn load_and_render(file: &Path) {
    memory::set_limit(Some(FUZZ_MEMORY_LIMIT));
    if let Ok(loaded) = crate::load_file(file, &Overrides::default()) {
        tiny_render(&loaded);
    }
}

/// A JSON scene: parsed, validated, built, rendered tiny.
pub fn scene_json(data: &[u8]) {
    let dir = files(&[("scene.json", data)]);
    load_and_render(&dir.join("scene.json"));
}

/// An OBJ file and its MTL library (`OBJ \0 MTL`), as a mesh of a scene.
pub fn obj_mtl(data: &[u8]) {
    let (obj, mtl) = split(data);
    let scene = mesh_scene("m.obj");
    let dir = files(&[("m.obj", obj), ("m.mtl", mtl), ("scene.json", scene.as_bytes())]);
    load_and_render(&dir.join("scene.json"));
}

/// A PLY file (ASCII or binary of either byte order), as a mesh of a scene.
pub fn ply(data: &[u8]) {
    let scene = mesh_scene("m.ply");
    let dir = files(&[("m.ply", data), ("scene.json", scene.as_bytes())]);
    load_and_render(&dir.join("scene.json"));
}

/// Photometric data: the bytes as an IES LM-63 file and as a EULUMDAT file (text, lossily
/// decoded as a user's file is), each parsed and, when it parses, evaluated (candela in a few
/// directions, the flux).
pub fn photometric(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let path = Path::new("lamp");
    for p in [crate::photometric::parse_ies(&text, path), crate::photometric::parse_ldt(&text, path)].into_iter().flatten() {
        for (c, g) in [(0.0, 0.0), (45.0, 30.0), (200.0, 95.0), (359.9, 180.0)] {
            assert!(p.candela(c, g) >= 0.0, "candela is never negative");
        }
        let flux = p.flux_lm();
        assert!(flux >= 0.0 || flux.is_nan(), "flux is never negative");
    }
}

/// A MERL BRDF file: the file of a scene's `measured` material (loaded, rendered tiny when it
/// loads); and, since a file with MERL's bins is 35 MB, far beyond a fuzz input, the same bytes
/// through [`crate::merl::parse_any`] (any bins up to MERL's, the same checks of size and
/// values): a table that parses becomes the BSDF, evaluated, its pdf taken and sampled at a few
/// directions; every value must be finite and ≥ 0.
pub fn merl(data: &[u8]) {
    use lumos_core::bsdf::Measured;
    use lumos_core::math::vec3;
    use lumos_core::spectrum::Wavelengths;
    memory::set_limit(Some(FUZZ_MEMORY_LIMIT));
    let scene = r#"{"film": {"width": 4, "height": 4}, "camera": {"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40},
        "lights": [{"type": "point", "position": [1, 2, 3], "intensity": 5}], "materials": {"m": {"type": "measured", "file": "m.binary"}},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "m"}]}"#;
    let dir = files(&[("m.binary", data), ("scene.json", scene.as_bytes())]);
    load_and_render(&dir.join("scene.json"));
    let Ok(table) = crate::merl::parse_any(data) else { return };
    let m = Measured::new(table);
    let (wl, spectral) = (Wavelengths::RGB, Wavelengths::sample(0.37));
    let dirs = [vec3(0.0, 0.0, 1.0), vec3(0.6, 0.0, 0.8), vec3(-0.28, 0.96, 0.0), vec3(0.0, 0.8, -0.6), vec3(0.0999, -0.0, 0.995)];
    for wo in dirs {
        for wi in dirs {
            for w in [&wl, &spectral] {
                let f = m.eval(w, wo, wi);
                assert!(f.0.iter().all(|v| v.is_finite() && *v >= 0.0), "eval {f:?}");
            }
            let pdf = m.pdf(wo, wi);
            assert!(pdf.is_finite() && pdf >= 0.0, "pdf {pdf}");
        }
        for k in 0..8 {
            let u = [(k as f32 + 0.5) / 8.0, ((k * 5) % 8) as f32 / 8.0];
            if let Some(s) = m.sample(&wl, wo, (k as f32 * 0.3).fract(), u) {
                assert!(s.weight.is_finite() && s.pdf.is_finite() && s.pdf > 0.0 && s.wi.z > 0.0, "sample {s:?}");
            }
        }
    }
}

/// A glTF file: a `.glb` when it starts with `glTF`, else `JSON \0 BIN` as a `.gltf` and its
/// buffer `b.bin`; imported as a scene, and read as a mesh of a JSON scene.
pub fn gltf(data: &[u8]) {
    let name = if data.starts_with(b"glTF") { "m.glb" } else { "m.gltf" };
    let scene = mesh_scene(name);
    let dir = if name == "m.glb" {
        files(&[(name, data), ("scene.json", scene.as_bytes())])
    } else {
        let (json, bin) = split(data);
        files(&[(name, json), ("b.bin", bin), ("scene.json", scene.as_bytes())])
    };
    load_and_render(&dir.join(name));
    load_and_render(&dir.join("scene.json"));
}

/// A Mitsuba 3 XML scene: imported, validated, built, rendered tiny.
pub fn mitsuba_xml(data: &[u8]) {
    let dir = files(&[("scene.xml", data)]);
    let file = dir.join("scene.xml");
    assert!(import::is_importable(&file));
    load_and_render(&file);
}

/// An image file (PNG, JPEG, OpenEXR, Radiance HDR or PFM, by its magic bytes): read as an
/// image, as a texture in both encodings, and as a scene's environment map.
pub fn image(data: &[u8]) {
    let ext = if data.starts_with(b"\x89PNG") {
        "png"
    } else if data.starts_with(b"\xff\xd8") {
        "jpg"
    } else if data.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        "exr"
    } else if data.starts_with(b"#?") {
        "hdr"
    } else if data.starts_with(b"PF") || data.starts_with(b"Pf") {
        "pfm"
    } else {
        return;
    };
    memory::set_limit(Some(FUZZ_MEMORY_LIMIT));
    let name = format!("i.{ext}");
    let scene = format!(
        r#"{{"film": {{"width": 4, "height": 4}}, "camera": {{"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40}},
            "background": {{"image": "{name}"}}, "materials": {{"t": {{"type": "phong", "kd": {{"image": "{name}"}}, "ks": 0.2, "shininess": 8, "normal_map": {{"image": "{name}"}}}}}},
            "objects": [{{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "t"}}]}}"#
    );
    let dir = files(&[(&name, data), ("scene.json", scene.as_bytes())]);
    let file = dir.join(&name);
    if ext != "jpg" {
        let _ = read_image(&file);
    }
    for encoding in [TexelEncoding::Srgb, TexelEncoding::Linear] {
        let _ = read_texture(&file, encoding);
    }
    load_and_render(&dir.join("scene.json"));
}
