//! The `lumos` binary end to end: built-in scenes, outputs, AOV files, and the table of broken
//! scenes, each of which must exit with status 2, name the file, line:column and JSON path, and
//! leave no output file.

mod common;

use common::{lumos, lumos_ok, read_pfm, temp_dir};
use std::path::Path;

#[test]
fn every_builtin_scene_loads_and_renders_at_one_spp_with_its_own_integrator() {
    let dir = temp_dir("builtins");
    let list = lumos(&["scenes"], &dir);
    let names = String::from_utf8(list.stdout).unwrap();
    assert!(names.lines().count() >= 9);
    for name in names.lines() {
        let out = format!("{name}.pfm");
        let r = lumos(&["render", name, "--spp", "1", "--width", "64", "--height", "48", "-o", &out, "--quiet"], &dir);
        assert!(r.status.success(), "{name}: {}", String::from_utf8_lossy(&r.stderr));
        let (w, h, px) = read_pfm(&dir.join(&out));
        assert_eq!((w, h), (64, 48));
        // Spectral mode's estimate of a colour outside the sRGB gamut (a prism's spectrum, or a
        // single wavelength at 1 spp) has negative components, and so may a saturated colour
        // after a white balance (the adaptation can move it out of the gamut): non-negative
        // only in RGB mode without one.
        let source = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes").join(format!("{name}.json"))).unwrap();
        let value = serde_json::from_str::<serde_json::Value>(&source).unwrap();
        let spectral = value["render"]["spectral"] == true || value["film"].get("white_balance").is_some();
        assert!(px.iter().all(|v| v.is_finite() && (spectral || *v >= 0.0)), "{name}: finite{} pixels", if spectral { "" } else { ", non-negative" });
        assert!(px.iter().any(|v| *v > 0.0), "{name}: not black");
    }
}

#[test]
fn default_render_writes_the_cornell_box() {
    let dir = temp_dir("default");
    let r = lumos_ok(&["render", "--spp", "1", "--width", "32", "--height", "32"], &dir);
    let png = dir.join("cornell-box.png");
    assert!(png.is_file());
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("path") && stderr.contains("samples/s") && stderr.contains("rays/s"), "{stderr}");
    assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().contains(".tmp")), "no temporary left behind");
}

#[test]
fn aov_files_sum_to_the_beauty_image() {
    let dir = temp_dir("aov");
    lumos_ok(&["render", "phong-terms", "--spp", "2", "--width", "48", "--height", "36", "-o", "t.pfm", "--aov", "emission,ambient,diffuse,specular", "--quiet"], &dir);
    let (_, _, beauty) = read_pfm(&dir.join("t.pfm"));
    let terms: Vec<Vec<f32>> = ["emission", "ambient", "diffuse", "specular"].iter().map(|t| read_pfm(&dir.join(format!("t.{t}.pfm"))).2).collect();
    for i in 0..beauty.len() {
        let sum: f32 = terms.iter().map(|t| t[i]).sum();
        assert!((sum - beauty[i]).abs() <= 1e-5 * beauty[i].max(1.0), "value {i}: {sum} vs {}", beauty[i]);
    }
    for (name, t) in ["ambient", "diffuse", "specular"].iter().zip(&terms[1..]) {
        assert!(t.iter().any(|v| *v > 0.0), "{name} term is present in phong-terms");
    }
}

#[test]
fn path_notes_once_that_it_ignores_ambient_lights() {
    let dir = temp_dir("ambient-note");
    let r = lumos_ok(&["render", "directional-ambient", "--integrator", "path", "--spp", "1", "--width", "16", "--height", "12", "-o", "x.png"], &dir);
    let e = String::from_utf8_lossy(&r.stderr);
    assert_eq!(e.matches("ignores ambient").count(), 1, "{e}");
    let r = lumos(&["render", "point-light", "--integrator", "path", "--spp", "1", "--width", "16", "--height", "12", "-o", "y.png"], &dir);
    assert!(!String::from_utf8_lossy(&r.stderr).contains("ambient"), "no note without ambient lights");
    let r = lumos_ok(&["render", "directional-ambient", "--integrator", "bdpt", "--spp", "1", "--width", "16", "--height", "12", "-o", "z.png"], &dir);
    assert!(String::from_utf8_lossy(&r.stderr).contains("`bdpt` ignores ambient"), "bdpt notes it too");
}

#[test]
fn threads_flag_gives_identical_images() {
    let dir = temp_dir("threads");
    for t in ["1", "2"] {
        let r = lumos(&["render", "area-light", "--spp", "2", "--width", "40", "--height", "30", "--threads", t, "-o", &format!("t{t}.pfm"), "--quiet"], &dir);
        assert!(r.status.success());
    }
    assert_eq!(std::fs::read(dir.join("t1.pfm")).unwrap(), std::fs::read(dir.join("t2.pfm")).unwrap());
}

/// A valid scene, and the table of its broken variants (shared with the Python tests).
const GOOD: &str = include_str!("../../../tests/scenes/good.json");
const BROKEN: &str = include_str!("../../../tests/scenes/broken.json");

#[test]
fn broken_scenes_are_refused_with_located_messages_and_no_output() {
    let dir = temp_dir("broken");
    std::fs::write(dir.join("good.json"), GOOD).unwrap();
    let ok = lumos(&["render", "good.json", "-o", "good.png", "--quiet"], &dir);
    assert!(ok.status.success(), "the unbroken scene renders: {}", String::from_utf8_lossy(&ok.stderr));
    let table: serde_json::Value = serde_json::from_str(BROKEN).unwrap();
    let text = |v: &serde_json::Value| v.as_str().unwrap().to_string();
    let cases = table["cases"].as_array().unwrap();
    assert!(cases.len() >= 20, "the whole table");
    for row in cases {
        let (case, from, to, path) = (text(&row["case"]), text(&row["from"]), text(&row["to"]), text(&row["path"]));
        let expected: Vec<String> = row["expected"].as_array().unwrap().iter().map(text).collect();
        assert!(GOOD.contains(&from), "{case}: pattern present");
        std::fs::write(dir.join("bad.json"), GOOD.replacen(&from, &to, 1)).unwrap();
        for cmd in [&["render", "bad.json", "-o", "bad.png"][..], &["check", "bad.json"][..]] {
            let r = lumos(cmd, &dir);
            let stderr = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(2), "{case}: exit status 2; stderr: {stderr}");
            for e in &expected {
                assert!(stderr.contains(e.as_str()), "{case}: expected `{e}` in: {stderr}");
            }
            assert!(stderr.contains(&format!(": {path}: ")) || path.is_empty(), "{case}: the JSON path `{path}` in: {stderr}");
            assert!(!stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"), "{case}: no panic");
            assert!(!dir.join("bad.png").exists(), "{case}: no output file");
        }
    }
}

#[test]
fn unwritable_output_fails_without_a_file() {
    let dir = temp_dir("unwritable");
    let r = lumos(&["render", "point-light", "--spp", "1", "--width", "8", "--height", "8", "-o", "missing-dir/x.png"], &dir);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("missing-dir/x.png"));
    let r = lumos(&["render", "point-light", "-o", "x.tga"], &dir);
    assert_eq!(r.status.code(), Some(2));
    assert!(!dir.join("x.tga").exists());
}

#[test]
fn clamp_bounds_every_sample() {
    // The caustic scene's fireflies exceed 1 by far; clamped at 0.5 no pixel of `path` (a mean of
    // clamped samples) can exceed 0.5. bdpt's splats are clamped one by one (a pixel sums those
    // landing in it): its brightest pixel, the caustic, falls from above 10 by more than 5×.
    let dir = temp_dir("clamp");
    lumos_ok(&["render", "caustic", "--integrator", "path", "--spp", "4", "--width", "64", "--height", "48", "--clamp", "0.5", "-o", "c.pfm", "--quiet"], &dir);
    let (_, _, px) = read_pfm(&dir.join("c.pfm"));
    assert!(px.iter().all(|v| *v <= 0.5 + 1e-6));
    assert!(px.iter().any(|v| *v > 0.25));
    let brightest = |clamp: &[&str]| {
        let args = [&["render", "caustic", "--spp", "16", "--width", "64", "--height", "48", "-o", "b.pfm", "--quiet"][..], clamp].concat();
        lumos_ok(&args, &dir);
        read_pfm(&dir.join("b.pfm")).2.iter().cloned().fold(0.0f32, f32::max)
    };
    let (raw, clamped) = (brightest(&[]), brightest(&["--clamp", "0.5"]));
    assert!(raw > 10.0 && clamped < 0.2 * raw, "bdpt's brightest pixel {raw}, clamped {clamped}");
    assert_eq!(lumos(&["render", "caustic", "--clamp", "-1"], &dir).status.code(), Some(2));
}

#[test]
fn the_scenes_in_the_docs_are_valid() {
    // Every complete scene (a ```json block with a film) in the README and the format reference.
    let dir = temp_dir("docs");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut checked = 0;
    for doc in ["README.md", "docs/scene-format.md"] {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        for (i, block) in text.split("```json").skip(1).enumerate() {
            let json = block.split("```").next().unwrap();
            if !json.trim_start().starts_with('{') || !json.contains("\"film\"") {
                continue;
            }
            let file = dir.join(format!("doc{checked}.json"));
            std::fs::write(&file, json).unwrap();
            let r = lumos(&["check", file.to_str().unwrap()], &dir);
            assert!(r.status.success(), "{doc} block {i}: {}", String::from_utf8_lossy(&r.stderr));
            checked += 1;
        }
    }
    assert!(checked >= 2, "found {checked} scenes");
}

/// `lumos check --json`: the scene as one JSON object with each light's type, power and, for
/// photometric lights, the flux of the profile × `intensity` (the RAB downlight: 531.8 lm by
/// the exact integral, 531.98 lm by Photometric Toolbox); a broken scene is `{"ok": false}`
/// with exit status 2.
#[test]
fn check_json_describes_the_scene_and_its_lights() {
    let dir = temp_dir("check-json");
    let scene = r#"{"film": {"width": 40, "height": 30}, "camera": {"type": "perspective", "position": [0, 1, 4], "look_at": [0, 0, 0], "fov": 40},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse"}}],
        "lights": [{"type": "photometric", "position": [0, 3, 0], "profile": "builtin:downlight", "intensity": 2},
                   {"type": "point", "position": [1, 2, 0], "intensity": 3}, {"type": "ambient", "intensity": 0.1}]}"#;
    std::fs::write(dir.join("s.json"), scene).unwrap();
    let r = lumos_ok(&["check", "--json", "s.json"], &dir);
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["ok"], true);
    assert_eq!((v["film"]["width"].as_u64(), v["film"]["height"].as_u64()), (Some(40), Some(30)));
    assert_eq!((v["film"]["exposure"].as_f64(), v["film"]["stops"].as_f64(), v["film"]["sensor"].as_str(), v["film"]["tonemap"].as_str()), (Some(1.0), Some(0.0), Some("cie1931"), Some("clamp")));
    assert!(v["film"]["white"].is_null());
    // The camera's settings as the report gives them: sunny 16 is 2^-14.1 of the radiance.
    let exposed = scene.replace(r#""fov": 40}"#, r#""fov": 40, "exposure": {"iso": 100, "shutter": 0.01, "f_number": 16}}"#).replace(r#""height": 30}"#, r#""height": 30, "white_balance": "A", "sensor": "builtin:canon-eos-5d-mark-ii"}"#);
    std::fs::write(dir.join("e.json"), exposed).unwrap();
    let e: serde_json::Value = serde_json::from_slice(&lumos_ok(&["check", "--json", "e.json"], &dir).stdout).unwrap();
    let k = lumos_scene::build::EXPOSURE_K;
    assert!((e["film"]["exposure"].as_f64().unwrap() - std::f64::consts::FRAC_PI_4 * 0.01 / 256.0 * 100.0 / k).abs() < 1e-12, "{e}");
    assert!((e["film"]["stops"].as_f64().unwrap() + 14.12).abs() < 0.01, "{e}");
    assert_eq!(e["film"]["sensor"], "Canon EOS 5D Mark II");
    assert!((e["film"]["white"][1].as_f64().unwrap() - 1.0).abs() < 1e-6 && e["film"]["white"][0].as_f64().unwrap() > 1.05, "{e}");
    assert_eq!((v["primitives"].as_u64(), v["light_count"].as_u64()), (Some(1), Some(3)));
    let lights = v["lights"].as_array().unwrap();
    let types: Vec<&str> = lights.iter().map(|l| l["type"].as_str().unwrap()).collect();
    assert_eq!(types, ["photometric", "point", "ambient"]);
    let flux = lights[0]["flux_lm"].as_f64().unwrap();
    assert!((flux / (2.0 * 531.98) - 1.0).abs() < 0.005, "{flux}");
    // Power in lumos units: π × ∫ I dω (a point light of intensity I: π·4π·I).
    let pi = std::f64::consts::PI;
    assert!((lights[0]["power"].as_f64().unwrap() / (pi * flux) - 1.0).abs() < 1e-5);
    assert!((lights[1]["power"].as_f64().unwrap() / (pi * 4.0 * pi * 3.0) - 1.0).abs() < 1e-5);
    assert!(lights[1].get("flux_lm").is_none());
    let plain = String::from_utf8(lumos_ok(&["check", "s.json"], &dir).stdout).unwrap();
    assert!(plain.contains(&format!("photometric flux {flux:.1} lm")), "{plain}");
    std::fs::write(dir.join("bad.json"), scene.replace("builtin:downlight", "no.ies")).unwrap();
    let r = lumos(&["check", "--json", "bad.json"], &dir);
    assert_eq!(r.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["ok"], false);
    assert!(v["error"].as_str().unwrap().contains("lights[0].profile"), "{v}");
}

/// `lumos plot`: a PNG of the requested size whose pixels hold the red C0 curve; a profile that
/// does not read exits 2 and writes nothing.
#[test]
fn plot_writes_the_polar_diagram() {
    let dir = temp_dir("plot");
    let r = lumos_ok(&["plot", "builtin:wallpack", "-o", "w.pfm", "--size", "200"], &dir);
    assert!(String::from_utf8_lossy(&r.stderr).contains("flux 828.3 lm"), "{}", String::from_utf8_lossy(&r.stderr));
    let (w, h, px) = read_pfm(&dir.join("w.pfm"));
    assert_eq!((w, h), (200, 200));
    let red = px.chunks(3).filter(|c| c[0] > 0.6 && c[1] < 0.2 && c[2] < 0.2).count();
    assert!(red > 100, "{red} red pixels");
    let r = lumos(&["plot", "missing.ies", "-o", "m.png"], &dir);
    assert_eq!(r.status.code(), Some(2));
    assert!(!dir.join("m.png").exists());
}

/// Several scenes (names and a glob) in one process: each to its own output, the same image as
/// its own render; a broken scene among them is reported and the others still render (exit 2).
#[test]
fn a_batch_renders_every_scene_to_its_own_output() {
    let dir = temp_dir("batch");
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    std::fs::create_dir_all(dir.join("frames")).unwrap();
    for (i, name) in ["point-light", "spotlight"].iter().enumerate() {
        std::fs::copy(scenes.join(format!("{name}.json")), dir.join(format!("frames/f{i}.json"))).unwrap();
    }
    let size = ["--spp", "2", "--width", "40", "--height", "30", "--quiet"];
    lumos_ok(&[&["render", "frames/*.json", "phong-terms", "-o", "out/{name}.pfm"][..], &size].concat(), &dir);
    for (out, scene) in [("f0", "frames/f0.json"), ("f1", "frames/f1.json"), ("phong-terms", "phong-terms")] {
        lumos_ok(&[&["render", scene, "-o", "single.pfm"][..], &size].concat(), &dir);
        assert_eq!(read_pfm(&dir.join(format!("out/{out}.pfm"))), read_pfm(&dir.join("single.pfm")), "{scene}");
    }
    // A folder as -o: <name>.png in it.
    lumos_ok(&[&["render", "point-light", "spotlight", "-o", "pngs"][..], &size].concat(), &dir);
    assert!(dir.join("pngs/point-light.png").is_file() && dir.join("pngs/spotlight.png").is_file());
    // A broken frame: named, the others rendered, exit 2.
    std::fs::write(dir.join("frames/f2.json"), "{\"film\": 1}").unwrap();
    let r = lumos(&[&["render", "frames/*.json", "-o", "again/{name}.pfm"][..], &size].concat(), &dir);
    assert_eq!(r.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("f2.json:1:10"), "{stderr}");
    assert!(dir.join("again/f0.pfm").is_file() && dir.join("again/f1.pfm").is_file() && !dir.join("again/f2.pfm").exists());
    // Refused before anything renders: a pattern that matches nothing, two scenes to one file.
    for args in [&["render", "none*.json"][..], &["render", "point-light", "point-light", "-o", "x"][..], &["render", "point-light", "spotlight", "-o", "one.png"][..]] {
        let r = lumos(args, &dir);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
    }
    assert!(!dir.join("x").exists() && !dir.join("one.png").exists());
}

/// `--device gpu`: a scene it renders gives the CPU's image (within float rounding), and one it
/// does not is refused with its reason, exit status 1 and no output.
#[test]
fn gpu_device_renders_local_and_refuses_the_rest_with_reasons() {
    let dir = temp_dir("gpu");
    let args = ["render", "phong-grid", "--spp", "2", "--width", "40", "--height", "30", "--quiet"];
    lumos_ok(&[&args[..], &["--device", "gpu", "-o", "gpu.pfm"]].concat(), &dir);
    lumos_ok(&[&args[..], &["-o", "cpu.pfm"]].concat(), &dir);
    let (_, _, gpu) = read_pfm(&dir.join("gpu.pfm"));
    let (_, _, cpu) = read_pfm(&dir.join("cpu.pfm"));
    let worst = gpu.iter().zip(&cpu).map(|(a, b)| (a - b).abs() / a.abs().max(b.abs()).max(1e-3)).fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "GPU and CPU differ by {worst} relative");
    let r = lumos(&["render", "caustic", "--device", "gpu", "--spp", "1", "-o", "c.png"], &dir);
    assert_eq!(r.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("cannot render this yet") && stderr.contains("`bdpt` integrator"), "{stderr}");
    assert!(!dir.join("c.png").exists(), "no output for a refused render");
    // The AOVs are written as on the CPU: the terms sum to the image.
    lumos_ok(&[&args[..], &["--device", "gpu", "--aov", "emission,ambient,diffuse,specular", "-o", "t.pfm"]].concat(), &dir);
    let (_, _, beauty) = read_pfm(&dir.join("t.pfm"));
    let terms: Vec<Vec<f32>> = ["emission", "ambient", "diffuse", "specular"].iter().map(|t| read_pfm(&dir.join(format!("t.{t}.pfm"))).2).collect();
    for (i, b) in beauty.iter().enumerate() {
        let sum: f32 = terms.iter().map(|t| t[i]).sum();
        assert!((sum - b).abs() <= 1e-5 * b.abs().max(1.0), "value {i}: terms {sum}, image {b}");
    }
}

/// Long renders on the GPU, as on the CPU: the device adds each pass to the film in its fixed
/// point, so a render stopped after some samples (`--samples`) and resumed (`--resume`), or
/// two partial films merged (`lumos merge`), give the uninterrupted render's file byte for
/// byte; a film started on the CPU finishes on the GPU (the same numbers, within float
/// rounding); `--time` and `--target-rmse` stop as they say, and `--checkpoint` keeps a film.
#[test]
fn gpu_long_renders_resume_and_merge_byte_for_byte() {
    let dir = temp_dir("gpu-long");
    let args = ["render", "cornell-box", "--spp", "8", "--width", "32", "--height", "24", "--device", "gpu", "--quiet"];
    lumos_ok(&[&args[..], &["-o", "whole.pfm"]].concat(), &dir);
    lumos_ok(&[&args[..], &["--samples", "0..3", "-o", "a.exr"]].concat(), &dir);
    lumos_ok(&[&args[..], &["--resume", "a.exr", "-o", "resumed.pfm"]].concat(), &dir);
    lumos_ok(&[&args[..], &["--samples", "3..8", "-o", "b.exr"]].concat(), &dir);
    lumos_ok(&["merge", "merged.pfm", "a.exr", "b.exr", "--quiet"], &dir);
    let whole = std::fs::read(dir.join("whole.pfm")).unwrap();
    assert_eq!(whole, std::fs::read(dir.join("resumed.pfm")).unwrap(), "resumed on the GPU");
    assert_eq!(whole, std::fs::read(dir.join("merged.pfm")).unwrap(), "merged GPU films");
    // Started on the CPU, finished on the GPU.
    let cpu: Vec<&str> = args.iter().copied().filter(|a| *a != "--device" && *a != "gpu").collect();
    lumos_ok(&[&cpu[..], &["--samples", "0..3", "-o", "c.exr"]].concat(), &dir);
    lumos_ok(&[&args[..], &["--resume", "c.exr", "-o", "mixed.pfm"]].concat(), &dir);
    let (_, _, a) = read_pfm(&dir.join("whole.pfm"));
    let (_, _, b) = read_pfm(&dir.join("mixed.pfm"));
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs() / x.abs().max(y.abs()).max(1e-3)).fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "a CPU start finished on the GPU differs by {worst} relative");
    // Budgets: a second of a render too long to finish; an error target a few passes reach.
    let budget = ["render", "cornell-box", "--spp", "100000", "--width", "16", "--height", "12", "--device", "gpu"];
    let r = lumos(&[&budget[..], &["--time", "1", "--checkpoint", "k.exr", "-o", "t.pfm"]].concat(), &dir);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success() && stderr.contains("stopped: time budget spent") && stderr.contains("estimated RMSE"), "{stderr}");
    assert!(dir.join("t.pfm").is_file() && dir.join("k.exr").is_file());
    let r = lumos(&[&budget[..], &["--target-rmse", "0.2", "-o", "r.pfm"]].concat(), &dir);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success() && stderr.contains("stopped: target RMSE reached"), "{stderr}");
}

/// `--white-balance` replaces the scene's `film.white_balance`: the scene balanced for A turns
/// an illuminant-A emitter white; `--white-balance none` shows it orange; a bad value is an
/// error naming the flag, and no file is written.
#[test]
fn white_balance_flag_replaces_the_scenes() {
    let dir = temp_dir("white-balance");
    let scene = r#"{"film": {"width": 2, "height": 2, "white_balance": "A"}, "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2},
        "render": {"integrator": "local", "spp": 1}, "objects": [{"shape": "quad", "origin": [-5, -5, 0], "edge_u": [10, 0, 0], "edge_v": [0, 10, 0], "material": {"type": "emitter", "radiance": {"illuminant": "A"}}}]}"#;
    std::fs::write(dir.join("a.json"), scene).unwrap();
    lumos_ok(&["render", "a.json", "-o", "b.pfm", "--quiet"], &dir);
    let b = read_pfm(&dir.join("b.pfm")).2;
    assert!(b[..3].iter().all(|v| (v - 1.0).abs() < 1e-3), "{b:?}");
    lumos_ok(&["render", "a.json", "--white-balance", "none", "-o", "n.pfm", "--quiet"], &dir);
    let n = read_pfm(&dir.join("n.pfm")).2;
    assert!(n[0] > 5.0 * n[2], "{n:?}");
    lumos_ok(&["render", "a.json", "--white-balance", "2856", "-o", "k.pfm", "--quiet"], &dir);
    let k = read_pfm(&dir.join("k.pfm")).2;
    assert!(k[..3].iter().all(|v| (v - 1.0).abs() < 2e-3), "{k:?}");
    let r = lumos(&["render", "a.json", "--white-balance", "tungsten", "-o", "x.pfm"], &dir);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success() && err.contains("--white-balance") && err.contains("\"tungsten\"") && err.contains("D65"), "{err}");
    assert!(!dir.join("x.pfm").exists());
}

/// `--tonemap` and `film.tonemap`: a PNG of an emitter of radiance 3 (one stop of exposure
/// more: 6) shows each transform's value of it (read back through the sRGB decoding, within
/// an 8-bit step); the scene's `film.tonemap` is the default; the float output keeps the
/// radiance.
#[test]
fn tonemaps_shape_png_output_only() {
    use lumos_scene::image_io::{read_image, Tonemap};
    let dir = temp_dir("tonemap");
    let scene = r#"{"film": {"width": 4, "height": 4, "tonemap": "aces"}, "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2},
        "render": {"integrator": "local", "spp": 1}, "objects": [{"shape": "quad", "origin": [-5, -5, 0], "edge_u": [10, 0, 0], "edge_v": [0, 10, 0], "material": {"type": "emitter", "radiance": [3, 1.5, 0.3]}}]}"#;
    std::fs::write(dir.join("e.json"), scene).unwrap();
    let step = 1.0 / 255.0;
    let shown = |png: &str| read_image(&dir.join(png)).unwrap().data[..3].to_vec();
    let close = |got: &[f32], want: [f64; 3], what: &str| {
        // Compared in sRGB code values, where the 8-bit step is uniform.
        let srgb = |v: f64| lumos_scene::image_io::srgb_from_linear(v as f32) as f64;
        for k in 0..3 {
            assert!((srgb(got[k] as f64) - srgb(want[k])).abs() <= step, "{what}: {got:?}, expected {want:?}");
        }
    };
    for t in Tonemap::ALL {
        lumos_ok(&["render", "e.json", "--tonemap", t.name(), "--exposure", "1", "-o", "t.png", "--quiet"], &dir);
        close(&shown("t.png"), t.apply([6.0, 3.0, 0.6]), t.name());
    }
    lumos_ok(&["render", "e.json", "-o", "d.png", "--quiet"], &dir);
    close(&shown("d.png"), Tonemap::Aces.apply([3.0, 1.5, 0.3]), "the scene's aces");
    assert_ne!(Tonemap::Aces.apply([3.0, 1.5, 0.3]), Tonemap::Clamp.apply([3.0, 1.5, 0.3]));
    lumos_ok(&["render", "e.json", "--tonemap", "agx", "-o", "f.pfm", "--quiet"], &dir);
    assert_eq!(&read_pfm(&dir.join("f.pfm")).2[..3], &[3.0, 1.5, 0.3]);
    let r = lumos(&["render", "e.json", "--tonemap", "filmic", "-o", "x.png"], &dir);
    assert_eq!(r.status.code(), Some(2), "an unknown tone mapper is a usage error");
}
