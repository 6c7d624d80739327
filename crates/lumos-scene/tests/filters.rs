//! The pixel filters in renders (issue #22): sampled, not splatted, each sample landing in one
//! pixel with its weight. A uniform emitter gives a uniform image; a sharp edge gives the
//! filter's step response; the image is the same whatever the number of threads.

mod common;

use common::{mean_and_se, render_json};
use lumos_core::film::Filter;
use serde_json::{json, Value};

/// An orthographic view of `width` × `height` pixels, one scene unit each, onto an emitting quad
/// of radiance 1 over x < `edge` (pixel columns from x = 0 at the left) before a black
/// background, rendered by `local` with `filter` at `spp`.
fn edge_scene(filter: Filter, width: u64, height: u64, edge: f64, spp: u64) -> Value {
    let (w, h) = (width as f64, height as f64);
    json!({
        "film": {"width": width, "height": height, "filter": filter.name()},
        "camera": {"type": "orthographic", "position": [w / 2.0, h / 2.0, 5], "look_at": [w / 2.0, h / 2.0, 0], "height": h},
        "render": {"integrator": "local", "spp": spp},
        "objects": [{"shape": "quad", "origin": [-10, -10, 0], "edge_u": [edge + 10.0, 0, 0], "edge_v": [0, h + 20.0, 0], "material": {"type": "emitter", "radiance": 1}}]
    })
}

/// A uniform emitter filling the view renders uniform with every filter: a pixel is its
/// samples' weighted mean, so the weights (1, or Mitchell's and Lanczos's ±c) cancel. (At 64
/// spp no pixel's signed weights sum to zero; at 16, 3 pixels in 4096 do with Lanczos, and
/// render black: docs/scene-format.md.)
#[test]
fn a_uniform_emitter_gives_a_uniform_image_with_every_filter() {
    let (width, height, spp) = (24u64, 16u64, 64u64);
    for filter in Filter::ALL {
        let out = render_json(&edge_scene(filter, width, height, 100.0, spp), 1, false);
        let off = out.beauty.iter().find(|p| (p.r - 1.0).abs() > 1e-6 || (p.b - 1.0).abs() > 1e-6);
        assert!(off.is_none(), "{filter:?}: {off:?}");
    }
}

/// The step response: a pixel whose centre lies t pixels inside an edge sees ∫ f₁ over
/// (−∞, t] of the normalised filter (the rows' factor integrates to 1). Each column's mean over
/// its 16 rows (independent estimates) against it, within 5 standard errors of the rows' spread
/// plus 2·10⁻³ (the filter's 1/64-pixel tabulation); the edge 0.3 pixel into a column so that
/// the response is not sampled at its symmetric points only.
#[test]
fn a_sharp_edge_gives_the_filters_step_response() {
    let (width, height, spp, edge) = (16u64, 16u64, 256u64, 8.3);
    for filter in Filter::ALL {
        let out = render_json(&edge_scene(filter, width, height, edge, spp), 2, false);
        let r = filter.radius();
        let integral = |a: f64, b: f64| {
            let n = 4000;
            let h = (b - a) / n as f64;
            (0..n).map(|i| a + i as f64 * h).map(|x| (filter.profile(x) + 4.0 * filter.profile(x + h / 2.0) + filter.profile(x + h)) * h / 6.0).sum::<f64>()
        };
        let total = integral(-r, r);
        for x in 0..width as usize {
            let t = edge - (x as f64 + 0.5);
            let expected = if t >= r { 1.0 } else if t <= -r { 0.0 } else { integral(-r, t) / total };
            let column: Vec<f64> = (0..height as usize).map(|y| out.beauty[y * width as usize + x].r as f64).collect();
            let (mean, se) = mean_and_se(&column);
            assert!((mean - expected).abs() < 5.0 * se + 2e-3, "{filter:?}, column {x} (t = {t:.2}): {mean} ± {se}, expected {expected}");
        }
    }
}

/// The same image bit for bit on one thread and on two, with each filter.
#[test]
fn filtered_images_do_not_depend_on_the_thread_count() {
    for filter in [Filter::Triangle, Filter::Mitchell, Filter::Lanczos] {
        let scene = edge_scene(filter, 20, 12, 9.6, 8);
        let run = |threads| rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| render_json(&scene, 5, true));
        let (one, two) = (run(1), run(2));
        assert_eq!(one.beauty, two.beauty, "{filter:?}");
        assert_eq!(one.terms, two.terms, "{filter:?}");
    }
}
