//! Spectral mode (docs/spectral.md) against closed forms: furnaces, emitters of known colour,
//! blackbodies on the Planckian locus, the Fresnel series of a BK7 slab, determinism.
//!
//! Images are flat, so each test compares the mean over N independent pixels with the closed
//! form; SE = the pixels' standard deviation / √N. A bound of 5 SE is a two-sided p ≈ 6·10⁻⁷
//! (normal: N ≥ 1024) per channel; where the contract states a tolerance (0.5 %, 0.001 in xy),
//! the test allows that tolerance plus 5 SE, and also asserts that 5 SE is well below it, so
//! that the tolerance is what is tested.

mod common;

use lumos_core::render::RenderOutput;
use lumos_core::spectrum::{cmf, d65, ior::Ior, planck, tables, xyz_to_srgb, DENSE};
use lumos_core::Color;
use lumos_scene::{load_str, Overrides};
use serde_json::{json, Value};
use std::path::Path;

fn render(scene: &Value, spectral: bool, threads: Option<usize>) -> RenderOutput {
    let overrides = Overrides { spectral: Some(spectral), ..Default::default() };
    let loaded = load_str(&scene.to_string(), None, Path::new("."), &overrides).unwrap_or_else(|e| panic!("{e}"));
    match threads {
        None => common::render_loaded(&loaded, false),
        Some(n) => rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap().install(|| common::render_loaded(&loaded, false)),
    }
}

/// Per-channel mean over the pixels and its standard error.
fn mean_se(out: &RenderOutput) -> ([f64; 3], [f64; 3]) {
    let n = out.beauty.len() as f64;
    let mut mean = [0.0; 3];
    let mut se = [0.0; 3];
    for k in 0..3 {
        let v: Vec<f64> = out.beauty.iter().map(|c| c.to_array()[k] as f64).collect();
        mean[k] = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean[k]).powi(2)).sum::<f64>() / (n - 1.0);
        se[k] = (var / n).sqrt();
    }
    (mean, se)
}

/// An orthographic view of an emitting quad filling the frame.
fn emitter_scene(radiance: Value, color_space: &str) -> Value {
    json!({
        "film": {"width": 32, "height": 32, "color_space": color_space},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 1},
        "render": {"integrator": "path", "spp": 64, "max_depth": 0},
        "objects": [{"shape": "quad", "origin": [-2, -2, 0], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0], "material": {"type": "emitter", "radiance": radiance}}]
    })
}

#[test]
fn white_lambertian_furnace_renders_one() {
    // A white diffuse sphere under a uniform white sky: every path carries 1 at every λ.
    for integrator in ["path", "whitted", "local"] {
        let scene = json!({
            "film": {"width": 64, "height": 64},
            "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 1},
            "render": {"integrator": integrator, "spp": 128, "max_depth": -1},
            "background": 1,
            "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": 1}}]
        });
        if integrator != "path" {
            // `local` and `whitted` light by lights only: the sphere is black; look at the sky.
            let mut s = scene.clone();
            s["objects"] = json!([]);
            let (m, se) = mean_se(&render(&s, true, None));
            for k in 0..3 {
                assert!((m[k] - 1.0).abs() < 0.005 + 5.0 * se[k], "{integrator} sky channel {k}: {} ± {}", m[k], se[k]);
            }
            continue;
        }
        let (m, se) = mean_se(&render(&scene, true, None));
        for k in 0..3 {
            assert!(5.0 * se[k] < 0.003, "noise {}", se[k]);
            assert!((m[k] - 1.0).abs() < 0.005 + 5.0 * se[k], "channel {k}: {} ± {}", m[k], se[k]);
        }
    }
}

#[test]
fn an_emitter_of_colour_c_renders_c() {
    for c in [[1.0, 1.0, 1.0], [0.8, 0.2, 0.1], [0.1, 0.5, 0.9], [3.0, 2.0, 0.5], [0.05, 0.9, 0.02]] {
        let (m, se) = mean_se(&render(&emitter_scene(json!(c), "srgb"), true, None));
        let big = c.iter().cloned().fold(0.0, f64::max);
        for k in 0..3 {
            assert!(5.0 * se[k] < 0.003 * big, "noise {} for {c:?}", se[k]);
            assert!((m[k] - c[k]).abs() <= 0.005 * big + 5.0 * se[k], "{c:?} channel {k}: {} ± {}", m[k], se[k]);
        }
        // RGB mode shows the colour exactly.
        let (rgb, _) = mean_se(&render(&emitter_scene(json!(c), "srgb"), false, None));
        for k in 0..3 {
            assert!((rgb[k] - c[k]).abs() < 1e-6 * big, "{rgb:?}");
        }
    }
}

/// (x, y, Y) of Planck's law at `kelvin` with the CIE 1931 CMFs at 1 nm, in f64: the closed
/// form the blackbody test holds the renderer to (luminance normalised away: Y = 1 expected).
fn planck_xy(kelvin: f64) -> (f64, f64) {
    let mut xyz = [0.0f64; 3];
    for i in 0..DENSE {
        let b = planck(360.0 + i as f64, kelvin);
        xyz[0] += b * tables::CIE_X[i] as f64;
        xyz[1] += b * tables::CIE_Y[i] as f64;
        xyz[2] += b * tables::CIE_Z[i] as f64;
    }
    let s = xyz[0] + xyz[1] + xyz[2];
    (xyz[0] / s, xyz[1] / s)
}

#[test]
fn blackbodies_lie_on_the_planckian_locus_with_unit_luminance() {
    // Published check values of the closed form (CIE 015:2018 Table T.3 / Wyszecki & Stiles):
    // 6504 K (D65's CCT) is near (0.3135, 0.3237) on the locus; 2856 K ≈ (0.4476, 0.4074).
    let (x, y) = planck_xy(2856.0);
    assert!((x - 0.4476).abs() < 5e-4 && (y - 0.4074).abs() < 5e-4, "2856 K: ({x}, {y})");
    for t in [2000.0, 4000.0, 6500.0, 10000.0] {
        let out = render(&emitter_scene(json!({"blackbody": t}), "xyz"), true, None);
        let (m, se) = mean_se(&out);
        let s = m[0] + m[1] + m[2];
        let (x, y) = (m[0] / s, m[1] / s);
        let (ex, ey) = planck_xy(t);
        assert!(5.0 * se[1] < 0.002, "noise {}", se[1]);
        assert!((x - ex).abs() < 0.001 && (y - ey).abs() < 0.001, "{t} K: ({x}, {y}) vs ({ex}, {ey})");
        assert!((m[1] - 1.0).abs() < 0.005 + 5.0 * se[1], "{t} K: Y {} ± {}", m[1], se[1]);
        // RGB mode: the same colour, converted through XYZ once.
        let (rgb, _) = mean_se(&render(&emitter_scene(json!({"blackbody": t}), "xyz"), false, None));
        let s2 = rgb[0] + rgb[1] + rgb[2];
        assert!((rgb[0] / s2 - ex).abs() < 0.001 && (rgb[1] / s2 - ey).abs() < 0.001 && (rgb[1] - 1.0).abs() < 0.002, "RGB mode {t} K: {rgb:?}");
    }
}

#[test]
fn bk7_slab_reflects_the_spectral_fresnel_series() {
    // A BK7 slab seen head-on (orthographic camera) with a white emitter behind the camera
    // facing the slab: the pixel is the slab's reflectance R + T²R/(1 − R²) (R(λ) =
    // ((n − 1)/(n + 1))², T = 1 − R), integrated against D65 and the CMFs. `whitted` traces
    // both branches at every interface (noise from the wavelengths alone); `path` chooses one
    // (Fresnel-weighted), so it gets more samples and a looser noise bound.
    let mut scene = json!({
        "film": {"width": 32, "height": 32},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 1},
        "render": {"integrator": "whitted", "spp": 64, "max_depth": 64},
        "materials": {"bk7": {"type": "dielectric", "ior": "BK7"}},
        "objects": [
            {"shape": "box", "min": [-3, -3, -0.5], "max": [3, 3, 0], "material": "bk7"},
            {"shape": "quad", "origin": [-5, -5, 6], "edge_u": [0, 10, 0], "edge_v": [10, 0, 0], "material": {"type": "emitter", "radiance": 1}}
        ]
    });
    let d = Ior::named("BK7").unwrap().dispersion.unwrap();
    let mut xyz = [0.0f64; 3];
    let mut y_norm = 0.0;
    for i in 0..DENSE {
        let l = 360.0 + i as f64;
        let n = d.n(l);
        let r = ((n - 1.0) / (n + 1.0)).powi(2);
        let slab = r + (1.0 - r).powi(2) * r / (1.0 - r * r);
        let c = cmf(l as f32);
        let e = d65().eval(l as f32) as f64;
        for k in 0..3 {
            xyz[k] += slab * e * c[k] as f64;
        }
        y_norm += c[1] as f64;
    }
    let expected = xyz_to_srgb(xyz.map(|v| (v / y_norm) as f32));
    for (integrator, spp, noise) in [("whitted", 64, 0.01), ("path", 1024, 0.05)] {
        scene["render"]["integrator"] = json!(integrator);
        scene["render"]["spp"] = json!(spp);
        let (m, se) = mean_se(&render(&scene, true, None));
        for k in 0..3 {
            let e = expected.to_array()[k] as f64;
            assert!((m[k] - e).abs() < 0.005 * e + 5.0 * se[k], "{integrator} channel {k}: {} ± {} vs {e}", m[k], se[k]);
            assert!(5.0 * se[k] < noise * e, "{integrator} noise {} vs {e}", se[k]);
        }
    }
}

#[test]
fn spectral_images_do_not_depend_on_the_thread_count() {
    let mut scene: Value = serde_json::from_str(lumos_scene::builtin::get("cornell-box").unwrap()).unwrap();
    scene["film"] = json!({"width": 40, "height": 40});
    scene["render"]["spp"] = json!(4);
    let bits = |o: &RenderOutput| o.beauty.iter().flat_map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<_>>();
    let one = render(&scene, true, Some(1));
    let two = render(&scene, true, Some(2));
    assert_eq!(bits(&one), bits(&two));
    // …and spectral mode is a different estimate from RGB mode.
    assert_ne!(bits(&one), bits(&render(&scene, false, Some(2))));
    let _ = Color::BLACK;
}

/// 2D refraction of unit `d` at a surface of unit normal `n` facing the incoming side, index
/// ratio `eta` = n₁/n₂ (Snell's law in vector form).
fn refract2(d: [f64; 2], n: [f64; 2], eta: f64) -> [f64; 2] {
    let ci = -(d[0] * n[0] + d[1] * n[1]);
    let t = eta * ci - (1.0 - eta * eta * (1.0 - ci * ci)).sqrt();
    [eta * d[0] + t * n[0], eta * d[1] + t * n[1]]
}

#[test]
fn the_prism_deviates_blue_more_than_red_by_snells_law() {
    // A 60° SF11 prism, apex up, in the xy-plane; a far slit (1000 units away, 1.1° wide)
    // sends parallel light along d at 33.2° above +x onto the left face (minimum deviation at
    // n_d). A camera behind the right face looks back along the exit ray: its film is the screen
    // on which the colours land, and where the slit's image sits on it is the exit direction.
    // Narrowband slits at 486.1 nm (F) and 656.3 nm (C) land at film angles whose difference is
    // δ(F) − δ(C) from Snell's law at both faces (a ray trace in f64 below); within 2 %.
    let sf11 = Ior::named("SF11").unwrap().dispersion.unwrap();
    let (s30, c30) = (0.5f64, 3f64.sqrt() / 2.0);
    let a = 33.2f64.to_radians();
    let d = [a.cos(), a.sin()];
    let deviation = |lambda: f64| {
        let n = sf11.n(lambda);
        let inside = refract2(d, [-c30, s30], 1.0 / n);
        let out = refract2(inside, [-c30, -s30], n);
        // δ: the angle from the incoming direction to the outgoing one (clockwise, degrees).
        (d[1].atan2(d[0]) - out[1].atan2(out[0])).to_degrees()
    };
    let exit_d = {
        let n = sf11.n(587.56);
        refract2(refract2(d, [-c30, s30], 1.0 / n), [-c30, -s30], n)
    };
    let (ml, mr) = ([-0.25, 0.25 * 3f64.sqrt()], [0.25, 0.25 * 3f64.sqrt()]);
    let slit_center = [ml[0] - 1000.0 * d[0], ml[1] - 1000.0 * d[1]];
    let p = [-d[1], d[0]];
    // Close to the face, which it sees at a grazing 63°: farther away, off-axis rays would reach
    // the face near the apex and the slit's image would be vignetted.
    let eye = [mr[0] + exit_d[0], mr[1] + exit_d[1]];
    let (fov, rows) = (10.0f64, 128usize);
    let centroid_angle = |lambda: f64| {
        let scene = json!({
            "film": {"width": 16, "height": rows, "color_space": "xyz"},
            "camera": {"type": "perspective", "position": [eye[0], eye[1], 0], "look_at": [mr[0], mr[1], 0], "up": [exit_d[1], -exit_d[0], 0], "fov": fov},
            "render": {"integrator": "path", "spp": 256, "max_depth": 6},
            "objects": [
                {"shape": "mesh", "material": {"type": "dielectric", "ior": "SF11"},
                 "positions": [-0.5, 0, -0.6, 0.5, 0, -0.6, 0, 0.8660254, -0.6, -0.5, 0, 0.6, 0.5, 0, 0.6, 0, 0.8660254, 0.6],
                 "indices": [3, 4, 5, 0, 2, 1, 0, 1, 4, 0, 4, 3, 0, 3, 5, 0, 5, 2, 1, 2, 5, 1, 5, 4]},
                {"shape": "quad", "origin": [slit_center[0] - 10.0 * p[0], slit_center[1] - 10.0 * p[1], -200], "edge_u": [20.0 * p[0], 20.0 * p[1], 0], "edge_v": [0, 0, 400],
                 "material": {"type": "emitter", "radiance": {"spectrum": [[lambda - 3.0, 0], [lambda, 1], [lambda + 3.0, 0]], "scale": 100}}}
            ]
        });
        let out = render(&scene, true, None);
        // Film rows top first; `up` is the xy-plane direction perpendicular to the view, so a
        // row's angle from the axis is the exit direction's angle from the n_d exit ray.
        let (mut sum, mut weighted) = (0.0f64, 0.0f64);
        for (r, row) in out.beauty.chunks(16).enumerate() {
            let y: f64 = row.iter().map(|c| c.g as f64).sum();
            let ndc = 1.0 - 2.0 * (r as f64 + 0.5) / rows as f64;
            sum += y;
            weighted += y * (ndc * (fov / 2.0).to_radians().tan()).atan().to_degrees();
        }
        assert!(sum > 0.0, "the slit is seen through the prism at {lambda} nm");
        weighted / sum
    };
    let (f, c) = (centroid_angle(486.1), centroid_angle(656.3));
    let expected = deviation(486.1) - deviation(656.3);
    assert!(expected > 3.0, "SF11 disperses F and C by {expected}°");
    let measured = (f - c).abs();
    eprintln!("prism: F and C land {measured:.3}° apart on the film; Snell's law: {expected:.3}°");
    assert!((measured - expected).abs() < 0.02 * expected, "film angles {f}° and {c}°: {measured}° apart, Snell's law gives {expected}°");
}

#[test]
fn spectral_aovs_sum_to_the_image() {
    // The film conversion is linear, so the per-term images of a spectral render still sum to
    // its image (up to float rounding), for `whitted` with its five terms.
    let mut scene: Value = serde_json::from_str(lumos_scene::builtin::get("whitted").unwrap()).unwrap();
    scene["film"] = json!({"width": 32, "height": 24});
    scene["render"]["spp"] = json!(2);
    let loaded = load_str(&scene.to_string(), None, Path::new("."), &Overrides { spectral: Some(true), ..Default::default() }).unwrap();
    let out = common::render_loaded(&loaded, true);
    // The terms (the denoiser's features follow them in the AOVs).
    let terms = &out.terms.as_ref().unwrap()[..lumos_core::integrator::TERM_NAMES.len()];
    let mut worst = 0.0f32;
    for (i, c) in out.beauty.iter().enumerate() {
        let sum = terms.iter().fold(Color::BLACK, |a, t| a + t[i]);
        worst = worst.max((sum - *c).map(f32::abs).max_channel() / c.max_channel().max(1.0));
    }
    assert!(worst < 1e-4, "terms differ from the image by {worst}");
    assert!(terms[2].iter().any(|c| c.max_channel() > 0.0), "the diffuse term is lit");
}

#[test]
fn single_scattering_and_grey_scenes_render_the_same_in_both_modes() {
    // White lights are D65 in spectral mode, and a colour reflected once under D65 is that
    // colour (the upsampling's round trip); grey reflectances are flat spectra. So `local` and
    // `whitted` (one diffuse or specular scattering of the lights) on coloured scenes, and every
    // integrator on scenes of greys and whites, give the same image in both modes up to the noise
    // of sampling λ: the image mean per channel within 0.5 % + 5 SE (SE of the per-pixel
    // difference, 48×36 pixels). (Coloured scenes under `path` differ: inter-reflections
    // multiply spectra; see the Cornell box test.)
    let cases = [("shadows", &["local", "whitted"][..]), ("spotlight", &["local", "whitted"]), ("lambert-spheres", &["local", "whitted", "path"]), ("furnace", &["path"])];
    for (name, integrators) in cases {
        for &integrator in integrators {
            let mut scene: Value = serde_json::from_str(lumos_scene::builtin::get(name).unwrap()).unwrap();
            scene["film"] = json!({"width": 48, "height": 36});
            scene["render"]["integrator"] = json!(integrator);
            scene["render"]["spp"] = json!(64);
            let (rgb, spectral) = (render(&scene, false, None), render(&scene, true, None));
            let n = rgb.beauty.len() as f64;
            for k in 0..3 {
                let d: Vec<f64> = rgb.beauty.iter().zip(&spectral.beauty).map(|(a, b)| b.to_array()[k] as f64 - a.to_array()[k] as f64).collect();
                let mean_d = d.iter().sum::<f64>() / n;
                let se = (d.iter().map(|x| (x - mean_d).powi(2)).sum::<f64>() / ((n - 1.0) * n)).sqrt();
                let m = rgb.beauty.iter().map(|c| c.to_array()[k] as f64).sum::<f64>() / n;
                assert!(mean_d.abs() < 0.005 * m + 5.0 * se, "{name} {integrator} channel {k}: spectral − RGB = {mean_d} (± {se}) of {m}");
            }
        }
    }
}
