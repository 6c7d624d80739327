//! Photometric lights with real manufacturer files: flux against the lumens photometric tools
//! report, the frame and the candela interpolation in renders, and errors.

mod common;

use lumos_scene::photometric::read_profile;
use lumos_scene::{load_str, Overrides};
use serde_json::json;
use std::path::Path;

fn data() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/photometric"))
}

/// Real IES files of RAB Lighting (tests/data/photometric/ORIGIN.md) with the luminaire lumens
/// Photometric Toolbox reports for each: our exact integral of the interpolated candela
/// distribution agrees within 0.5 %.
#[test]
fn flux_of_real_files_matches_published_lumens() {
    for (file, kind, lumens) in [
        ("rab-1.ies", "roadway, quadrilateral (0–90)", 9217.18),
        ("rab-2.ies", "roadway, bilateral (0–180), uneven γ steps", 5834.2),
        ("rab-3.ies", "indoor, asymmetric (0–360)", 13359.57),
        ("rab-4.ies", "indoor, bilateral (0–180), Latin-1 text", 5821.76),
        ("rab-5.ies", "indoor, quadrilateral (0–90)", 753.8),
        ("rab-6.ies", "indoor, asymmetric (0–360)", 9230.16),
        ("rab-7.ies", "downlight, axial (one plane)", 531.98),
        ("rab-8.ies", "wall pack, bilateral (0–180), 199 γ angles", 828.32),
    ] {
        let p = read_profile(file, data(), "lights[0].profile").unwrap_or_else(|e| panic!("{file}: {e}"));
        let flux = p.flux_lm();
        eprintln!("{file} ({kind}): {flux:.2} lm, published {lumens}");
        assert!((flux / lumens - 1.0).abs() < 0.005, "{file} ({kind}): {flux:.2} lm, published {lumens}");
    }
}

/// Real EULUMDAT files of LEDVANCE floodlights (ORIGIN.md): the luminaire flux they publish is
/// the lamp flux × the light output ratio (LORL) of the header; the integral of their
/// intensities (cd/klm × lamp klm) agrees within 0.5 %.
#[test]
fn flux_of_real_eulumdat_files_matches_their_light_output_ratio() {
    for (file, kind, lamp_lm, lorl) in [
        ("ledvance-fl-max-lum-900w-asym.ldt", "floodlight, asymmetric 50°×110° (Isym 0)", 123000.0, 99.8),
        ("ledvance-fl-max-lum-600w-sym60.ldt", "floodlight, symmetric 60° (Isym 0)", 80500.0, 99.9),
    ] {
        let p = read_profile(file, data(), "lights[0].profile").unwrap_or_else(|e| panic!("{file}: {e}"));
        let (flux, published) = (p.flux_lm(), lamp_lm * lorl / 100.0);
        eprintln!("{file} ({kind}): {flux:.1} lm, published {published}");
        assert!((flux / published - 1.0).abs() < 0.005, "{file} ({kind}): {flux:.1} lm, published {published}");
    }
}

/// A real type B file is refused with its file, line and reason.
#[test]
fn a_real_type_b_file_is_refused_with_its_line() {
    let e = read_profile("rab-flood-type-b.ies", data(), "lights[1].profile").unwrap_err();
    let text = e.to_string();
    assert_eq!(e.path, "lights[1].profile");
    assert!(text.contains("rab-flood-type-b.ies:29:1: type B photometry is not supported"), "{text}");
    let missing = read_profile("nowhere.ies", data(), "lights[0].profile").unwrap_err().to_string();
    assert!(missing.starts_with("lights[0].profile: cannot read the profile") && missing.contains("nowhere.ies"), "{missing}");
    let unknown = read_profile("builtin:nothing", data(), "lights[0].profile").unwrap_err().to_string();
    assert!(unknown.contains("unknown built-in profile `nothing`; expected one of builtin:downlight"), "{unknown}");
}

/// An IES type C file with horizontal angles 0–360 (no symmetry to expand) read independently
/// of lumos's reader: (C angles, γ angles, candela[C][γ] × multiplier × ballast factor).
fn read_full_ies(text: &str) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let after_tilt = &text[text.find("TILT=NONE").unwrap() + 9..];
    let v: Vec<f64> = after_tilt.split_whitespace().map(|t| t.parse().unwrap()).collect();
    let (multiplier, nv, nh, ballast) = (v[2], v[3] as usize, v[4] as usize, v[10]);
    assert_eq!(v[5], 1.0, "type C");
    let body = &v[13..];
    let gamma = body[..nv].to_vec();
    let c = body[nv..nv + nh].to_vec();
    assert_eq!((c[0], c[nh - 1]), (0.0, 360.0), "a full-circle file");
    let cd = (0..nh).map(|i| body[nv + nh + i * nv..nv + nh + (i + 1) * nv].iter().map(|x| x * multiplier * ballast).collect()).collect();
    (c, gamma, cd)
}

/// The contract's interpolation, written out: linear in γ and in C between the file's angles,
/// zero outside the γ range.
fn bilinear(c: &[f64], gamma: &[f64], cd: &[Vec<f64>], cc: f64, g: f64) -> f64 {
    if g > *gamma.last().unwrap() {
        return 0.0;
    }
    let span = |xs: &[f64], x: f64| {
        let i = (0..xs.len() - 1).find(|&i| x <= xs[i + 1]).unwrap();
        (i, (x - xs[i]) / (xs[i + 1] - xs[i]))
    };
    let (i, t) = span(c, cc);
    let (j, u) = span(gamma, g);
    let at = |i: usize| cd[i][j] * (1.0 - u) + cd[i][j + 1] * u;
    at(i) * (1.0 - t) + at(i + 1) * t
}

/// A white Lambertian floor under the asymmetric RAB ARBAY2 high bay (rab-3.ies, C 0–360), its
/// C = 0° plane turned 45° about the nadir, seen from straight above by an orthographic camera:
/// every pixel shows I_L(ω)·cos θ / d² (the contract's units), with I_L interpolated by the
/// independent reader above — in `local`, `whitted` and `path` (one light, no other surface:
/// next-event estimation alone, so every sample is the same function of its film point).
/// Each expected pixel is the mean of the closed form over an 8 × 8 grid in the pixel (the box
/// filter's average); 64 stratified samples per pixel estimate the same mean. Bound: 0.5 % of
/// the value + 0.2 % of the peak, the sampling error of a pixel over which I·cos θ/d² varies.
#[test]
fn a_floor_under_an_asymmetric_luminaire_shows_i_cos_over_d2_point_by_point() {
    let (c, gamma, cd) = read_full_ies(&std::fs::read_to_string(data().join("rab-3.ies")).unwrap());
    let (h, half, n) = (2.5f64, 4.0f64, 48usize);
    let light = [0.3f64, h, -0.2];
    let c0 = [1.0f64, 0.0, 1.0];
    // The frame of the contract: n = −y, c0 ⟂ n normalised, C = 90° along c0 × n.
    let s2 = std::f64::consts::FRAC_1_SQRT_2;
    let (c0u, c90) = ([s2, 0.0, s2], [s2, 0.0, -s2]); // (1,0,1)/√2 × (0,−1,0) = (1,0,−1)/√2
    let expected_at = |x: f64, z: f64| {
        let d = [x - light[0], -h, z - light[2]];
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let w = [d[0] / dist, d[1] / dist, d[2] / dist];
        let g = (-w[1]).acos().to_degrees();
        let cc = (w[0] * c90[0] + w[2] * c90[2]).atan2(w[0] * c0u[0] + w[2] * c0u[2]).to_degrees().rem_euclid(360.0);
        bilinear(&c, &gamma, &cd, cc, g) * (h / dist) / (dist * dist)
    };
    let peak = 4895.584 * 1.0043784 / (h * h);
    for integrator in ["local", "whitted", "path"] {
        let scene = json!({
            "film": {"width": n, "height": n},
            "camera": {"type": "orthographic", "position": [0, 5, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 2.0 * half},
            "render": {"integrator": integrator, "spp": 64, "max_depth": 3},
            "objects": [{"shape": "quad", "origin": [-10, 0, 10], "edge_u": [20, 0, 0], "edge_v": [0, 0, -20], "material": {"type": "diffuse", "reflectance": 1}}],
            "lights": [{"type": "photometric", "position": light, "c0": c0, "profile": "rab-3.ies"}],
        });
        let loaded = load_str(&scene.to_string(), None, data(), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
        let out = common::render_loaded(&loaded, false);
        let mut worst = 0.0f64;
        for py in 0..n {
            for px in 0..n {
                // Film x runs along +x, film y (down the image) along +z.
                let mut mean = 0.0;
                for a in 0..8 {
                    for b in 0..8 {
                        let x = -half + 2.0 * half * (px as f64 + (a as f64 + 0.5) / 8.0) / n as f64;
                        let z = -half + 2.0 * half * (py as f64 + (b as f64 + 0.5) / 8.0) / n as f64;
                        mean += expected_at(x, z) / 64.0;
                    }
                }
                let got = out.beauty[py * n + px].r as f64;
                let err = (got - mean).abs();
                worst = worst.max(err / (0.005 * mean + 0.002 * peak));
                assert!(err <= 0.005 * mean + 0.002 * peak, "{integrator}: pixel ({px}, {py}): {got}, expected {mean}");
            }
        }
        eprintln!("{integrator}: worst error {:.2} of the bound", worst);
    }
}

/// Spectral mode: the profile's colour is its `intensity`'s. A white floor under the downlight
/// with a 3000 K blackbody intensity has the image mean of the RGB render (where the blackbody
/// becomes its sRGB colour), channel by channel, within 2 %: over 8 seeds the spectral means
/// spread by 0.14 %, 0.04 % and 0.40 % (red, green, blue; blue, the dimmest, is the noisiest)
/// and sit within 0.14 % of the RGB means, so 2 % is 5 standard deviations of the worst channel.
#[test]
fn spectral_mode_takes_the_colour_of_intensity() {
    let mean = |spectral: bool| {
        let scene = json!({
            "film": {"width": 32, "height": 32},
            "camera": {"type": "orthographic", "position": [0, 5, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 6},
            "render": {"integrator": "local", "spp": 16, "spectral": spectral},
            "objects": [{"shape": "quad", "origin": [-10, 0, 10], "edge_u": [20, 0, 0], "edge_v": [0, 0, -20], "material": {"type": "diffuse", "reflectance": 1}}],
            "lights": [{"type": "photometric", "position": [0, 2, 0], "profile": "builtin:downlight", "intensity": {"blackbody": 3000}}],
        });
        let loaded = load_str(&scene.to_string(), None, data(), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
        let out = common::render_loaded(&loaded, false);
        let n = out.beauty.len() as f64;
        [out.beauty.iter().map(|c| c.r as f64).sum::<f64>() / n, out.beauty.iter().map(|c| c.g as f64).sum::<f64>() / n, out.beauty.iter().map(|c| c.b as f64).sum::<f64>() / n]
    };
    let (rgb, spectral) = (mean(false), mean(true));
    assert!(rgb[0] > 1.5 * rgb[2], "3000 K is warm: {rgb:?}");
    for k in 0..3 {
        assert!((spectral[k] / rgb[k] - 1.0).abs() < 0.02, "channel {k}: spectral {spectral:?}, RGB {rgb:?}");
    }
}
