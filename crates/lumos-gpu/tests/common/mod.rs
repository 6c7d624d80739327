//! What the GPU test binaries share: one device per binary, renders on both back ends, and the
//! per-pixel comparison.

#![allow(dead_code)]

use lumos_core::render::{render, RenderOutput};
use lumos_gpu::{Gpu, GpuIntegrator};
use lumos_scene::build::integrator;
use lumos_scene::{load_str, LoadedScene, Overrides};
use serde_json::Value;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

/// One device for the whole test binary (creating one compiles the shaders).
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| Gpu::new().unwrap_or_else(|e| panic!("{e}")))
}

/// `scene` loaded, with `overrides`.
pub fn load_with(scene: &Value, overrides: &Overrides) -> LoadedScene {
    load_str(&scene.to_string(), None, Path::new("."), overrides).unwrap_or_else(|e| panic!("{e}"))
}

/// `scene` loaded as it is.
pub fn load(scene: &Value) -> LoadedScene {
    load_with(scene, &Overrides::default())
}

/// The CPU's render of `loaded` with its own integrator; `aovs`: with the AOVs.
pub fn cpu_render(loaded: &LoadedScene, aovs: bool) -> RenderOutput {
    let c = &loaded.config;
    render(&loaded.scene, integrator(c).as_ref(), &c.settings(aovs), &|_, _| {}, &AtomicBool::new(false)).unwrap()
}

/// The GPU's render of `loaded` with the integrator it names; `aovs`: with the AOVs.
pub fn gpu_render(loaded: &LoadedScene, aovs: bool) -> RenderOutput {
    let c = &loaded.config;
    let integrator = GpuIntegrator::of(c).unwrap_or_else(|e| panic!("{e}"));
    gpu().render(&loaded.scene, integrator, &c.settings(aovs)).unwrap_or_else(|e| panic!("{e}"))
}

/// Every channel of every pixel within `rel` relative (and 10⁻⁶ absolute, for black), but for
/// at most `edge_pixels` pixels.
pub fn assert_close(a: &RenderOutput, b: &RenderOutput, rel: f32, edge_pixels: usize) {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let mut off = Vec::new();
    for (i, (p, q)) in a.beauty.iter().zip(&b.beauty).enumerate() {
        for (x, y) in [(p.r, q.r), (p.g, q.g), (p.b, q.b)] {
            // (A NaN on either side fails too.)
            let close = (x - y).abs() <= rel * x.abs().max(y.abs()) + 1e-6;
            if !close {
                off.push((i % a.width, i / a.width, x, y));
                break;
            }
        }
    }
    assert!(off.len() <= edge_pixels, "{} pixels differ (first: {:?})", off.len(), &off[..off.len().min(5)]);
}

/// Layer `k` of `out`'s AOVs as an image of its own.
pub fn layer(out: &RenderOutput, k: usize) -> RenderOutput {
    RenderOutput { width: out.width, height: out.height, beauty: out.terms.as_ref().expect("AOVs")[k].clone(), terms: None, stats: out.stats }
}

/// Each AOV layer of `gpu` within 1e-4 of `cpu`'s but for `edge_pixels` pixels, and the terms
/// summing to `gpu`'s image.
pub fn assert_aovs_match(cpu: &RenderOutput, gpu: &RenderOutput, edge_pixels: usize) {
    let gt = gpu.terms.as_ref().expect("GPU AOVs");
    assert_eq!(gt.len(), lumos_core::integrator::AOV_NAMES.len());
    for (k, name) in lumos_core::integrator::AOV_NAMES.iter().enumerate() {
        eprintln!("{name}");
        assert_close(&layer(cpu, k), &layer(gpu, k), 1e-4, edge_pixels);
    }
    for (i, p) in gpu.beauty.iter().enumerate() {
        let sum = (0..5).fold(lumos_core::Color::BLACK, |s, k| s + gt[k][i]);
        assert!((sum - *p).map(f32::abs).max_channel() <= 1e-5 * p.max_channel().max(1.0), "pixel {i}: terms {sum:?}, image {p:?}");
    }
}
