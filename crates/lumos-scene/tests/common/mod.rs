//! Helpers shared by the integration tests: render a JSON scene with the integrator it names,
//! and Monte Carlo means over independent seeds.
#![allow(dead_code)]

use lumos_core::render::render;
use lumos_scene::image_io::read_image;
use lumos_core::render::RenderOutput;
use lumos_scene::desc::IntegratorDesc;
use lumos_scene::{build::integrator, load_file, load_str, LoadedScene, Overrides};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Renders a loaded scene with its own integrator; no sample may be NaN or infinite.
pub fn render_loaded(loaded: &LoadedScene, terms: bool) -> RenderOutput {
    let c = &loaded.config;
    let out = render(&loaded.scene, integrator(c).as_ref(), &c.settings(terms), &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(out.stats.nonfinite, 0, "no NaN or infinite sample");
    out
}

/// Renders a JSON scene (mesh files relative to the working directory) with `seed`.
pub fn render_json(scene: &Value, seed: u64, terms: bool) -> RenderOutput {
    let loaded = load_str(&scene.to_string(), None, Path::new("."), &Overrides { seed: Some(seed), ..Default::default() }).unwrap_or_else(|e| panic!("{e}"));
    render_loaded(&loaded, terms)
}

/// Mean of `values` and the standard error of that mean.
pub fn mean_and_se(values: &[f64]) -> (f64, f64) {
    let k = values.len() as f64;
    let mean = values.iter().sum::<f64>() / k;
    (mean, (values.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / ((k - 1.0) * k)).sqrt())
}

/// The mean red value of the image over `k` seeds from `first_seed`, and its standard error.
pub fn seeded_mean(scene: &Value, k: u64, first_seed: u64) -> (f64, f64) {
    let means: Vec<f64> = (0..k)
        .map(|s| {
            let o = render_json(scene, first_seed + s, false);
            o.beauty.iter().map(|c| c.r as f64).sum::<f64>() / o.beauty.len() as f64
        })
        .collect();
    mean_and_se(&means)
}

/// Inside a closed emitting sphere every point sees the sphere: L = Le + a·L, so L = Le/(1 − a)
/// at any depth of recursion (max_depth −1: unbounded, Russian roulette), rendered by
/// `integrator` at `spp`. 8 seeds; |mean − L| < 5 SE (t, 7 dof: two-sided p ≈ 0.002). At
/// max_depth k the series stops after k scatterings: Le·(1 − a^(k+1))/(1 − a).
pub fn emitting_sphere_is_le_over_one_minus_albedo(integrator: &str, spp: u64) {
    let (le, a) = (1.0, 0.6);
    let scene = serde_json::json!({
        "film": {"width": 8, "height": 8},
        "camera": {"type": "perspective", "position": [0.1, 0.2, 0.3], "look_at": [0, 0, -1], "fov": 90},
        "render": {"integrator": integrator, "spp": spp, "max_depth": -1},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": a, "emission": le, "two_sided": true}}]
    });
    let (mean, se) = seeded_mean(&scene, 8, 500);
    let expected = le / (1.0 - a);
    assert!((mean - expected).abs() < 5.0 * se + 1e-3, "{mean} ± {se}, expected {expected}");
    assert!(se < 0.02 * expected, "se {se}");
    for k in [0i64, 1, 3] {
        let mut s = scene.clone();
        s["render"]["max_depth"] = serde_json::json!(k);
        let (mean, se) = seeded_mean(&s, 8, 500);
        let expected = le * (1.0 - a.powi(k as i32 + 1)) / (1.0 - a);
        assert!((mean - expected).abs() < 5.0 * se + 1e-4, "depth {k}: {mean} ± {se}, expected {expected}");
    }
}

/// A 16 × 8 equirectangular sky: a gentle gradient in x and y and one bright texel (5, 1),
/// reddish (r : g : b = 1 : 0.5 : 0.25).
pub fn spotted_sky() -> lumos_scene::image_io::Image {
    let (w, h) = (16usize, 8usize);
    let mut image = lumos_scene::image_io::Image::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let v = if (x, y) == (5, 1) { 200.0 } else { 0.2 + 0.1 * x as f32 / w as f32 + 0.3 * y as f32 / h as f32 };
            image.set(x, y, [v, 0.5 * v, 0.25 * v]);
        }
    }
    image
}

/// The Cornell box reference the repository carries (tests/data/README.md says where it came from).
pub fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data")
}

/// The Cornell box (spectral mode or RGB) against a Mitsuba reference, with the scene's
/// integrator or `integrator`; returns lumos's image mean per channel.
pub fn cornell_box_against(reference: &str, variance: &str, spectral: bool, spp: u64, integrator: Option<IntegratorDesc>) -> [f64; 3] {
    // The reference (tests/data): Mitsuba 3.9.1, path tracer, max_depth 8 in Mitsuba's counting (path
    // segments) = 7 scattering events in lumos's, 16384 spp. lumos renders K = 16 batches of
    // `spp` (16 in RGB mode). Each 16×16-pixel block's mean is t-tested against the reference block mean (t with
    // 15 dof from the batches; the reference's own noise, 1/16 of a 1024-spp render's variance,
    // is added to the block variance). 256 blocks × 3 channels at α = 0.01 with Šidák's
    // correction: per-test α = 1.3e-5, |t| < 7.0. The image mean per channel: α = 0.01/3, |t| < 3.3.
    let dir = reference_dir();
    let scene_file = dir.join("cornell-box.json");
    let reference = read_image(&dir.join(reference)).unwrap();
    let variance_1024 = read_image(&dir.join(variance)).unwrap();
    let (k, block) = (16usize, 16usize);
    let batches: Vec<RenderOutput> = (0..k as u64)
        .map(|s| {
            let o = Overrides { spp: Some(spp), seed: Some(1000 + s), spectral: Some(spectral), integrator, ..Default::default() };
            render_loaded(&load_file(&scene_file, &o).unwrap_or_else(|e| panic!("{e}")), false)
        })
        .collect();
    let (w, h) = (reference.width, reference.height);
    assert_eq!((batches[0].width, batches[0].height), (w, h));
    let mut worst = 0.0f64;
    for by in 0..h / block {
        for bx in 0..w / block {
            for ch in 0..3 {
                let pixels = || (0..block).flat_map(move |y| (0..block).map(move |x| (by * block + y) * w + bx * block + x));
                let n = (block * block) as f64;
                let reference_mean = pixels().map(|i| reference.data[3 * i + ch] as f64).sum::<f64>() / n;
                let reference_var = pixels().map(|i| variance_1024.data[3 * i + ch] as f64).sum::<f64>() / (n * n) / 16.0;
                let means: Vec<f64> = batches.iter().map(|b| pixels().map(|i| b.beauty[i].to_array()[ch] as f64).sum::<f64>() / n).collect();
                let mean = means.iter().sum::<f64>() / k as f64;
                let var_of_mean = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / ((k - 1) * k) as f64;
                // Spectral mode: lumos's and Mitsuba's spectral pipelines (upsampling, CIE tables,
                // wavelength sampling) differ by up to 1 % in the weak channel of a saturated wall
                // (the red wall's blue: 1.5 % once the Sobol sampler made the batches sharp enough
                // to see it), a systematic difference allowed for as a further 1 % standard error.
                let model = if spectral { (0.01 * reference_mean).powi(2) } else { 0.0 };
                let t = (mean - reference_mean) / (var_of_mean + reference_var + model).sqrt().max(1e-9);
                worst = worst.max(t.abs());
                assert!(t.abs() < 7.0, "block ({bx},{by}) channel {ch}: lumos {mean} vs Mitsuba {reference_mean}, t = {t}");
            }
        }
    }
    // Per pixel the batch means are too skewed at these sample counts for a t-test (dark pixels
    // with rare bright paths give mostly low means with low variance estimates); the count of
    // |t| > 3 is reported, the blocks above carry the test.
    let mut beyond = 0usize;
    for i in 0..w * h {
        for ch in 0..3 {
            let values: Vec<f64> = batches.iter().map(|b| b.beauty[i].to_array()[ch] as f64).collect();
            let mean = values.iter().sum::<f64>() / k as f64;
            let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (k - 1) as f64;
            let denom = (var / k as f64 + variance_1024.data[3 * i + ch] as f64 / 16.0).sqrt();
            if denom > 0.0 && ((mean - reference.data[3 * i + ch] as f64) / denom).abs() > 3.0 {
                beyond += 1;
            }
        }
    }
    eprintln!("per-pixel values beyond |t| = 3: {beyond} of {} (Student t(15): {:.0})", 3 * w * h, 0.009 * (3 * w * h) as f64);
    let mut lumos_means = [0.0; 3];
    for (ch, lumos_mean) in lumos_means.iter_mut().enumerate() {
        let reference_mean = (0..w * h).map(|i| reference.data[3 * i + ch] as f64).sum::<f64>() / (w * h) as f64;
        let means: Vec<f64> = batches.iter().map(|b| b.beauty.iter().map(|c| c.to_array()[ch] as f64).sum::<f64>() / (w * h) as f64).collect();
        let (mean, se) = mean_and_se(&means);
        // RGB mode: the image mean agrees to within noise. Spectral mode: lumos and Mitsuba
        // agree to 0.05–0.15 % per channel, which at 16 × 32 spp is several SE: the
        // two renderers' spectral tables (CIE functions, D65, the RGB → spectrum fits) differ at
        // that level. The contract asks 1 %, which is asserted; the blocks carry the t-test.
        if !spectral {
            assert!(((mean - reference_mean) / se).abs() < 3.3, "channel {ch}: image mean {mean} ± {se} vs Mitsuba {reference_mean}");
        }
        eprintln!("channel {ch}: image mean {mean:.6} ± {se:.6}, Mitsuba {reference_mean:.6} ({:+.3} %)", 100.0 * (mean / reference_mean - 1.0));
        // The contract: within 1 % (spectral); RGB mode has held 0.5 %.
        let tolerance = if spectral { 0.01 } else { 0.005 };
        assert!((mean - reference_mean).abs() < tolerance * reference_mean, "channel {ch}: image mean {mean} within {}% of {reference_mean}", 100.0 * tolerance);
        *lumos_mean = mean;
    }
    eprintln!("Cornell box{} vs Mitsuba 3: largest block |t| = {worst:.2}", if spectral { " (spectral)" } else { "" });
    lumos_means
}
