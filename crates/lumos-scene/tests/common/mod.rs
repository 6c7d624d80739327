//! Helpers shared by the integration tests: render a JSON scene with the integrator it names,
//! and Monte Carlo means over independent seeds.
#![allow(dead_code)]

use lumos_core::render::{render, RenderOutput};
use lumos_scene::{build::integrator, load_str, LoadedScene, Overrides};
use serde_json::Value;
use std::path::Path;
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
