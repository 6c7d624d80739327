//! The denoiser's features (the `albedo` and `normal` AOVs, as Intel Open Image Denoise takes
//! them): the albedo and facing shading normal of the first surface that is not a delta, for
//! every integrator; through a mirror, the mirror's reflectance times what it shows; the sky's
//! radiance (clamped to 1) and a zero normal where the camera sees it.

mod common;

use common::render_json;
use lumos_core::integrator::{AOV_NAMES, TERM_NAMES};
use serde_json::{json, Value};

const INTEGRATORS: [&str; 4] = ["local", "whitted", "path", "bdpt"];

/// A wall of `material` facing the camera (normal +z) filling the view, under a point light;
/// the sky is `background`.
fn wall(material: Value, background: Value, integrator: &str) -> Value {
    json!({
        "film": {"width": 16, "height": 12},
        "camera": {"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 30},
        "render": {"integrator": integrator, "spp": 4},
        "background": background,
        "lights": [{"type": "point", "position": [0, 0, 3], "intensity": 2}],
        "objects": [{"shape": "quad", "origin": [-3, -3, 0], "edge_u": [6, 0, 0], "edge_v": [0, 6, 0], "material": material}],
    })
}

fn layer(out: &lumos_core::render::RenderOutput, name: &str) -> Vec<[f32; 3]> {
    let i = AOV_NAMES.iter().position(|n| *n == name).unwrap();
    out.terms.as_ref().expect("the AOVs")[i].iter().map(|c| [c.r, c.g, c.b]).collect()
}

fn assert_all(px: &[[f32; 3]], expected: [f32; 3], what: &str) {
    for p in px {
        assert!((0..3).all(|c| (p[c] - expected[c]).abs() < 1e-5), "{what}: {p:?}, expected {expected:?}");
    }
}

#[test]
fn the_albedo_and_normal_are_the_first_surfaces() {
    for integrator in INTEGRATORS {
        let out = render_json(&wall(json!({"type": "diffuse", "reflectance": [0.6, 0.3, 0.2]}), json!(0), integrator), 1, true);
        assert_all(&layer(&out, "albedo"), [0.6, 0.3, 0.2], integrator);
        assert_all(&layer(&out, "normal"), [0.0, 0.0, 1.0], integrator);
        // Phong: K_D + K_S (clamped to 1).
        let out = render_json(&wall(json!({"type": "phong", "kd": [0.5, 0.2, 0.9], "ks": 0.3, "shininess": 10}), json!(0), integrator), 1, true);
        assert_all(&layer(&out, "albedo"), [0.8, 0.5, 1.0], integrator);
        // The terms still sum to the image: the features are beside them.
        let image: Vec<f32> = out.beauty.iter().flat_map(|c| [c.r, c.g, c.b]).collect();
        let sum: Vec<f32> = (0..image.len()).map(|k| TERM_NAMES.iter().map(|t| layer(&out, t)[k / 3][k % 3]).sum()).collect();
        assert!(image.iter().zip(&sum).all(|(a, b)| (a - b).abs() <= 1e-5 * a.abs().max(1.0)), "{integrator}: terms ≠ image");
    }
}

#[test]
fn the_sky_gives_its_clamped_radiance_and_no_normal() {
    for integrator in INTEGRATORS {
        // The camera looks away from the wall.
        let mut scene = wall(json!({"type": "diffuse"}), json!([0.25, 2.0, 0.5]), integrator);
        scene["camera"]["look_at"] = json!([0, 0, 8]);
        let out = render_json(&scene, 1, true);
        assert_all(&layer(&out, "albedo"), [0.25, 1.0, 0.5], integrator);
        assert_all(&layer(&out, "normal"), [0.0, 0.0, 0.0], integrator);
    }
}

#[test]
fn a_mirror_shows_its_reflectance_times_what_it_reflects() {
    // The camera looks at a mirror (normal +z) that reflects a red wall behind the camera.
    for integrator in INTEGRATORS {
        let mut scene = wall(json!({"type": "mirror", "reflectance": 0.8}), json!(0), integrator);
        scene["objects"].as_array_mut().unwrap().push(json!({"shape": "quad", "origin": [-20, -20, 10], "edge_u": [40, 0, 0], "edge_v": [0, 40, 0], "material": {"type": "diffuse", "reflectance": [0.5, 0.1, 0.1]}}));
        let out = render_json(&scene, 1, true);
        if integrator == "local" {
            // `local` does not follow the mirror: nothing to show.
            assert_all(&layer(&out, "albedo"), [0.0; 3], integrator);
        } else {
            assert_all(&layer(&out, "albedo"), [0.4, 0.08, 0.08], integrator);
            // The red wall's normal, facing the way the reflected ray comes from (−z).
            assert_all(&layer(&out, "normal"), [0.0, 0.0, -1.0], integrator);
        }
    }
}
