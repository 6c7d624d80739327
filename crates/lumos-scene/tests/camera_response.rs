//! Reception at the camera (issue #22): `camera.exposure` (stops, and the camera equation
//! pixel = L · π/4 · t/N² · S/K), `film.white_balance` (Bradford, to D65), in RGB and spectral
//! mode (docs/camera.md).

mod common;

use common::render_json;
use lumos_scene::build::EXPOSURE_K;
use serde_json::{json, Value};
use std::f64::consts::{FRAC_PI_4, PI};

/// An orthographic view filled by an emitter of radiance `radiance`, with `exposure`.
fn emitter_scene(radiance: f64, exposure: Value) -> Value {
    json!({
        "film": {"width": 8, "height": 6},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2, "exposure": exposure},
        "render": {"integrator": "local", "spp": 1},
        "objects": [{"shape": "quad", "origin": [-10, -10, 0], "edge_u": [20, 0, 0], "edge_v": [0, 20, 0], "material": {"type": "emitter", "radiance": radiance}}]
    })
}

/// Every pixel's red channel (the image is grey), checked to be one value.
fn uniform_value(scene: &Value) -> f64 {
    let out = render_json(scene, 0, false);
    let v = out.beauty[0].r;
    assert!(out.beauty.iter().all(|p| p.r == v && p.g == v && p.b == v), "not uniform: {:?}", &out.beauty[..3]);
    v as f64
}

/// The camera equation on a uniform emitter filling the view: pixel = L·π/4·t/N²·S/K to f32
/// rounding, at several settings; and `stops` doubles the value per stop.
#[test]
fn the_camera_equation_on_a_uniform_emitter() {
    let l = 1234.5;
    for (iso, t, n) in [(100.0, 0.01, 16.0), (400.0, 1.0 / 60.0, 2.8), (3200.0, 0.5, 1.4), (50.0, 30.0, 22.0)] {
        let v = uniform_value(&emitter_scene(l, json!({"iso": iso, "shutter": t, "f_number": n})));
        let expected = l * FRAC_PI_4 * t / (n * n) * iso / EXPOSURE_K;
        assert!((v - expected).abs() <= 2e-6 * expected, "ISO {iso}, {t} s, f/{n}: {v} vs {expected}");
    }
    let base = uniform_value(&emitter_scene(0.75, json!({"stops": 0})));
    assert_eq!(base, 0.75);
    for stops in [-3i32, -1, 1, 2, 5] {
        let v = uniform_value(&emitter_scene(0.75, json!({"stops": stops})));
        assert!((v - 0.75 * 2f64.powi(stops)).abs() <= 1e-6 * v, "{stops} stops: {v}");
    }
    // The calibration: the luminance a reflected-light meter (K_m = 12.5) reads at an EV is
    // middle grey at that EV's settings (ISO 100, f/8, 2^-EV·64 s for EV 10).
    let (iso, n, ev) = (100.0, 8.0, 10.0);
    let t = n * n / 2f64.powf(ev);
    let metered = 2f64.powf(ev) * 12.5 / iso;
    let v = uniform_value(&emitter_scene(metered, json!({"iso": iso, "shutter": t, "f_number": n})));
    assert!((v - 0.18).abs() < 1e-6, "metered grey renders as {v}");
}

/// "Sunny 16": in direct sun (luminance 1.6·10⁹ cd/m² over its 0.2666°-radius disc, here a
/// directional light of that solid angle's illuminance, 45° high), an 18 % grey card lying on
/// the ground shot at ISO 100, 1/100 s, f/16 renders as the camera equation says, and within a
/// stop of middle grey (0.18); the rule's exposure is that of a meter reading EV 14.6, a
/// little under what the card meters at (EV 15.1), so the card comes out 0.46 stop bright.
#[test]
fn sunny_16_gives_middle_grey() {
    let sun_radiance = 1.6e9;
    let solid_angle = 2.0 * PI * (1.0 - 0.2666f64.to_radians().cos());
    let illuminance = sun_radiance * solid_angle; // lux at normal incidence, ≈ 1.09·10⁵
    assert!((illuminance - 1.09e5).abs() < 1e3, "{illuminance}");
    // lumos's intensity I: a white Lambertian surface facing it shows radiance I = E/π.
    let intensity = illuminance / PI;
    let scene = json!({
        "film": {"width": 4, "height": 4},
        "camera": {"type": "perspective", "position": [0, 3, 0.001], "look_at": [0, 0, 0], "fov": 10,
                   "exposure": {"iso": 100, "shutter": 0.01, "f_number": 16}},
        "render": {"integrator": "local", "spp": 1},
        "lights": [{"type": "directional", "direction": [0, -1, -1], "intensity": intensity}],
        "objects": [{"shape": "quad", "origin": [-5, 0, 5], "edge_u": [10, 0, 0], "edge_v": [0, 0, -10], "material": {"type": "phong", "kd": 0.18}}]
    });
    let out = render_json(&scene, 0, false);
    let card = 0.18 * intensity * (PI / 4.0).cos(); // kd · I · cos 45°
    let expected = card * FRAC_PI_4 * 0.01 / 256.0 * 100.0 / EXPOSURE_K;
    for p in &out.beauty {
        assert!((p.g as f64 - expected).abs() < 1e-4 * expected, "{p:?} vs {expected}");
    }
    let stops = (expected / 0.18).log2();
    assert!(stops.abs() < 1.0, "sunny 16 gives {expected} ({stops:+.2} stops from middle grey)");
}

/// A white Lambertian card lit only by a blackbody at 2856 K (CIE illuminant A: Planck's law
/// with c₂ = 1.435·10⁷ nm·K at 2848 K is the same curve), `white_balance`, and the render's mode.
fn card_under_a(white_balance: Value, spectral: bool, spp: u64) -> [f64; 3] {
    let scene = json!({
        "film": {"width": 32, "height": 32, "white_balance": white_balance},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2},
        "render": {"integrator": "local", "spp": spp, "spectral": spectral},
        "lights": [{"type": "directional", "direction": [0, 0, -1], "intensity": {"blackbody": 2856}}],
        "objects": [{"shape": "quad", "origin": [-10, -10, 0], "edge_u": [20, 0, 0], "edge_v": [0, 20, 0], "material": {"type": "phong", "kd": 1}}]
    });
    let out = render_json(&scene, 0, false);
    let n = out.beauty.len() as f64;
    [0, 1, 2].map(|c| out.beauty.iter().map(|p| p.to_array()[c] as f64).sum::<f64>() / n)
}

/// White balance: the white card under illuminant A renders R = G = B within 1 % with
/// `white_balance: "A"` (and with `2856`, the blackbody itself), in RGB mode and in spectral
/// mode, and orange without (R/B > 4). Spectral mode's estimate: 32² pixels × 64 samples × 4
/// wavelengths, stratified; its error on the image mean is well under 0.1 %.
#[test]
fn white_balance_neutralises_illuminant_a() {
    for spectral in [false, true] {
        let spp = if spectral { 64 } else { 1 };
        let raw = card_under_a(json!("none"), spectral, spp);
        assert!(raw[0] / raw[2] > 4.0, "spectral {spectral}: unbalanced A should be orange: {raw:?}");
        for wb in [json!("A"), json!(2856)] {
            let c = card_under_a(wb.clone(), spectral, spp);
            let mean = (c[0] + c[1] + c[2]) / 3.0;
            assert!(c.iter().all(|v| (v - mean).abs() < 0.01 * mean), "spectral {spectral}, white_balance {wb}: {c:?}");
            // Adaptation keeps the luminance of the white (both whites have Y = 1).
            let luminance = |c: [f64; 3]| 0.2126729 * c[0] + 0.7151522 * c[1] + 0.072175 * c[2];
            assert!((luminance(c) - luminance(raw)).abs() < 1e-3 * luminance(raw), "{c:?} vs {raw:?}");
        }
    }
}

/// A card under D65 is already neutral; balancing it for D65 leaves it so, and balancing it for
/// A turns it blue (the correction of A's orange).
#[test]
fn white_balance_for_another_light_shifts_the_colour() {
    let scene = |wb: &str| {
        json!({
            "film": {"width": 4, "height": 4, "white_balance": wb},
            "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2},
            "render": {"integrator": "local", "spp": 1},
            "objects": [{"shape": "quad", "origin": [-10, -10, 0], "edge_u": [20, 0, 0], "edge_v": [0, 20, 0], "material": {"type": "emitter", "radiance": 1}}]
        })
    };
    let d65 = render_json(&scene("D65"), 0, false).beauty[0];
    assert!(d65.to_array().iter().all(|v| (v - 1.0).abs() < 2e-3), "{d65:?}");
    let a = render_json(&scene("A"), 0, false).beauty[0];
    assert!(a.b > 2.0 * a.r, "{a:?}");
}

/// Bad exposure and white-balance values are refused, naming the key.
#[test]
fn bad_values_name_their_key() {
    let load = |film: Value, exposure: Value| {
        let scene = json!({
            "film": film,
            "camera": {"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40, "exposure": exposure},
        });
        lumos_scene::load_str(&scene.to_string(), None, std::path::Path::new("."), &Default::default()).map(|_| ()).unwrap_err().to_string()
    };
    let film = json!({"width": 4, "height": 4});
    for (exposure, path, what) in [
        (json!({"iso": 100, "shutter": 0.01}), "camera.exposure", "f_number"),
        (json!({"stops": 1, "iso": 100}), "camera.exposure", "not both"),
        (json!({"iso": -100, "shutter": 0.01, "f_number": 2}), "camera.exposure.iso", "ISO"),
        (json!({"iso": 100, "shutter": 0, "f_number": 2}), "camera.exposure.shutter", "> 0"),
        (json!({"stops": 1000}), "camera.exposure.stops", "[-64, 64]"),
        (json!({"stop": 1}), "camera.exposure", "unknown field `stop`"),
    ] {
        let e = load(film.clone(), exposure.clone());
        assert!(e.contains(path) && e.contains(what), "{exposure}: {e}");
    }
    for (wb, what) in [(json!("D66"), "D65"), (json!(100), "1000..=40000"), (json!([1, 2]), "kelvin")] {
        let e = load(json!({"width": 4, "height": 4, "white_balance": wb}), json!({"stops": 0}));
        assert!(e.contains("film.white_balance") && e.contains(what), "{wb}: {e}");
    }
}

/// The built-in `white-balance` room (white walls under an illuminant-A panel). With its
/// coloured objects made white, the upper back wall (a 24×6-pixel mean at 16 spp) renders
/// R = G = B within 0.1 % balanced for A (in RGB mode every channel follows the same paths, so
/// the noise cancels), and R/B > 3 with `--white-balance none`. As built, the objects' colour
/// bleeding (light reflected by the red and yellow boxes, warm under tungsten) leaves the wall
/// within 6 % of neutral.
#[test]
fn the_white_balance_scene_is_neutral_when_balanced() {
    let wall = |white_objects: bool, white_balance: Option<lumos_scene::desc::WhiteBalanceDesc>| {
        let mut scene: serde_json::Value = serde_json::from_str(lumos_scene::builtin::get("white-balance").unwrap()).unwrap();
        if white_objects {
            for m in ["grey", "red", "green", "blue", "yellow"] {
                scene["materials"][m] = json!({"type": "diffuse", "reflectance": 0.8});
            }
        }
        let overrides = lumos_scene::Overrides { width: Some(48), height: Some(36), spp: Some(16), white_balance, ..Default::default() };
        let loaded = lumos_scene::load_str(&scene.to_string(), None, std::path::Path::new("."), &overrides).unwrap();
        let out = common::render_loaded(&loaded, false);
        let mut sum = [0.0f64; 3];
        for y in 6..12 {
            for x in 12..36 {
                let p = out.beauty[y * 48 + x];
                (0..3).for_each(|c| sum[c] += p.to_array()[c] as f64);
            }
        }
        sum
    };
    let neutral = |c: [f64; 3], tol: f64| {
        let mean = (c[0] + c[1] + c[2]) / 3.0;
        c.iter().all(|v| (v - mean).abs() < tol * mean)
    };
    let c = wall(true, None);
    assert!(neutral(c, 1e-3), "balanced, white objects: {c:?}");
    let raw = wall(true, Some(lumos_scene::desc::WhiteBalanceDesc::None));
    assert!(raw[0] / raw[2] > 3.0, "unbalanced: {raw:?}");
    let built = wall(false, None);
    assert!(neutral(built, 0.06), "balanced, as built: {built:?}");
}

/// Four coloured Lambertian patches and a white one under a white (D65) emitter filling the
/// view, in spectral mode, seen through `sensor`; the mean colour of each patch (8×8 pixels).
fn patches_through(sensor: Value, spp: u64) -> Vec<[f64; 3]> {
    let colours = [[0.8, 0.8, 0.8], [0.7, 0.15, 0.1], [0.15, 0.6, 0.2], [0.1, 0.2, 0.7], [0.8, 0.7, 0.1]];
    let objects: Vec<Value> = colours
        .iter()
        .enumerate()
        .map(|(i, c)| json!({"shape": "quad", "origin": [i as f64 * 2.0 - 5.0, -1, 0], "edge_u": [2, 0, 0], "edge_v": [0, 2, 0], "material": {"type": "diffuse", "reflectance": c}}))
        .collect();
    let scene = json!({
        "film": {"width": 40, "height": 8, "sensor": sensor},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2},
        "render": {"integrator": "local", "spp": spp, "spectral": true},
        "lights": [{"type": "directional", "direction": [0, 0, -1], "intensity": 1}],
        "objects": objects
    });
    let out = render_json(&scene, 0, false);
    (0..colours.len())
        .map(|p| {
            let mut s = [0.0f64; 3];
            for y in 0..8 {
                for x in p * 8..p * 8 + 8 {
                    (0..3).for_each(|c| s[c] += out.beauty[y * 40 + x].to_array()[c] as f64 / 64.0);
                }
            }
            s
        })
        .collect()
}

/// `film.sensor`: a sensor whose curves are the CIE functions themselves, tabulated at 5 nm, with
/// the identity matrix, renders what the CIE observer renders (the same samples: within the
/// 5 nm tabulation's 0.5 %); the shipped Canon EOS 5D Mark II keeps white white (its matrix's
/// white condition; within 1 %, measured 0.05 % at 64 spp over 64 pixels) and, not being colorimetric, renders the coloured patches
/// differently from the observer, by more than 1 % in some channel and less than 25 % in every one.
#[test]
fn sensors_replace_the_cie_observer() {
    let cie = patches_through(json!("cie1931"), 64);
    let grid: Vec<f64> = (0..=94).map(|i| 360.0 + 5.0 * i as f64).collect();
    let curve = |k: usize| grid.iter().map(|&l| (lumos_core::spectrum::cmf(l as f32)[k] as f64).max(0.0)).collect::<Vec<_>>();
    let tabulated = json!({"wavelengths": grid, "r": curve(0), "g": curve(1), "b": curve(2), "to_xyz": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]});
    for (a, b) in patches_through(tabulated, 64).iter().zip(&cie) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 5e-3 * b[k].max(0.05), "{a:?} vs {b:?}");
        }
    }
    let canon = patches_through(json!("builtin:canon-eos-5d-mark-ii"), 64);
    let white = canon[0];
    let mean = (white[0] + white[1] + white[2]) / 3.0;
    assert!(white.iter().all(|v| (v - mean).abs() < 0.01 * mean) && (mean - 0.8).abs() < 0.01, "white through the Canon: {white:?}");
    let mut largest = 0.0f64;
    for (a, b) in canon.iter().zip(&cie).skip(1) {
        for k in 0..3 {
            let d = (a[k] - b[k]).abs() / b.iter().cloned().fold(0.0, f64::max);
            assert!(d < 0.25, "{a:?} vs {b:?}");
            largest = largest.max(d);
        }
    }
    assert!(largest > 0.01, "the Canon's colours differ from the observer's: {canon:?} vs {cie:?}");
}

/// Bad sensors are refused, naming the key or the file and what was expected.
#[test]
fn bad_sensors_are_located_errors() {
    let dir = std::env::temp_dir().join(format!("lumos-sensor-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("broken.json"), "{\n \"wavelengths\": [400, 500],\n \"r\": [1, 1],\n \"g\": [1, 1],\n \"b\": [1, 1],\n \"to_xyz\": [[1, 0, 0], [0, 1, 0]]\n}\n").unwrap();
    let load = |sensor: Value| {
        let scene = json!({"film": {"width": 4, "height": 4, "sensor": sensor}, "camera": {"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40}});
        lumos_scene::load_str(&scene.to_string(), None, &dir, &Default::default()).map(|_| ()).unwrap_err().to_string()
    };
    let ok = |n: usize, v: f64| vec![v; n];
    for (sensor, want) in [
        (json!("builtin:nikon"), vec!["film.sensor", "builtin:canon-eos-5d-mark-ii"]),
        (json!("nowhere.json"), vec!["film.sensor", "cannot read the sensor file", "nowhere.json"]),
        (json!("broken.json"), vec!["film.sensor", "broken.json:6:", "to_xyz"]),
        (json!({"wavelengths": [400, 500, 600], "r": ok(3, 1.0), "g": ok(2, 1.0), "b": ok(3, 1.0), "to_xyz": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}), vec!["film.sensor.g", "3 values"]),
        (json!({"wavelengths": [400, 500, 450], "r": ok(3, 1.0), "g": ok(3, 1.0), "b": ok(3, 1.0), "to_xyz": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}), vec!["film.sensor.wavelengths[2]", "increasing"]),
        (json!({"wavelengths": [400, 500], "r": [1, -1], "g": ok(2, 1.0), "b": ok(2, 1.0), "to_xyz": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}), vec!["film.sensor.r[1]", ">= 0"]),
        (json!({"wavelengths": [400, 500], "r": ok(2, 1.0), "g": ok(2, 1.0), "b": ok(2, 1.0), "to_xyz": [[1, 0, 0], [2, 0, 0], [0, 0, 1]]}), vec!["film.sensor.to_xyz", "invertible"]),
        (json!({"wavelengths": [400, 500], "r": ok(2, 1.0), "g": ok(2, 1.0), "b": ok(2, 1.0)}), vec!["film.sensor", "missing field `to_xyz`"]),
    ] {
        let e = load(sensor.clone());
        assert!(want.iter().all(|w| e.contains(w)), "{sensor}: {e}");
    }
}

/// A render's identity (which partial films may merge) changes with `--white-balance`, which
/// changes every sample but not the scene's text; without one it is what it was.
#[test]
fn the_white_balance_override_changes_the_render_id() {
    let text = lumos_scene::builtin::get("white-balance").unwrap();
    let key = lumos_scene::partial::scene_key(&serde_json::from_str(text).unwrap());
    let id = |white_balance: Option<lumos_scene::desc::WhiteBalanceDesc>| {
        let overrides = lumos_scene::Overrides { white_balance, ..Default::default() };
        let loaded = lumos_scene::load_str(text, None, std::path::Path::new("."), &overrides).unwrap();
        lumos_scene::partial::render_id(&key, &loaded.config, None)
    };
    use lumos_scene::desc::WhiteBalanceDesc::{Illuminant, None as Unbalanced};
    assert_eq!(id(None), id(Some(Illuminant("A".into()))), "the scene's own balance");
    assert_ne!(id(None), id(Some(Unbalanced)));
    assert_ne!(id(Some(Illuminant("D50".into()))), id(Some(Illuminant("A".into()))));
}
