//! What `lumos check --json` prints and Python's `Scene.describe()` returns: one JSON object
//! describing a loaded scene — film, settings, counts and each light's type, radiant power (in
//! lumos units, as light selection weighs it) and, for photometric lights, luminous flux.

use crate::LoadedScene;
use lumos_core::light::{Light, Point};
use serde_json::{json, Value};

/// The luminous flux of a photometric light (lm): its profile's ∫ candela dω times the
/// luminance of its `intensity` (1 for white, and for a blackbody or illuminant without
/// `scale`: lumos normalises those to luminance 1). `None` for other lights.
pub fn photometric_flux(light: &Light) -> Option<f64> {
    match light {
        Light::Point(Point { profile: Some(p), intensity, .. }) => Some(p.flux_lm * intensity.rgb.luminance() as f64),
        _ => None,
    }
}

/// The description of `loaded`, named `name`: `{"ok": true, "scene", "film": {"width",
/// "height", "exposure" (the factor `camera.exposure` multiplies the image by), "stops" (its
/// log2), "white" (the white balance's XYZ, or null), "sensor" (a sensor's name, "cie1931", or
/// "custom"), "tonemap"}, "spp", "integrator", "spectral", "primitives", "bvh_nodes", "light_count",
/// "lights": [{"type", "power", "flux_lm"?}]}`.
pub fn describe(name: &str, loaded: &LoadedScene) -> Value {
    let (c, s) = (&loaded.config, &loaded.scene);
    let lights: Vec<Value> = s
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let mut v = json!({"type": l.type_name(), "power": s.light_power(i)});
            if let Some(flux) = photometric_flux(l) {
                v["flux_lm"] = flux.into();
            }
            v
        })
        .collect();
    json!({
        "ok": true,
        "scene": name,
        "film": {
            "width": c.width, "height": c.height,
            "exposure": c.response.scale, "stops": c.response.scale.log2(), "white": c.response.white,
            "sensor": match &loaded_sensor_name(loaded) { Some(n) => n.as_str(), None => "cie1931" },
            "tonemap": c.tonemap.name(),
        },
        "spp": c.spp,
        "integrator": c.integrator.name(),
        "spectral": c.spectral,
        "primitives": s.primitive_count(),
        "bvh_nodes": s.bvh_node_count(),
        "light_count": s.lights.len(),
        "lights": lights,
    })
}

/// What the scene's sensor is called: its file's `name`, or "custom"; `None` for the observer.
fn loaded_sensor_name(loaded: &LoadedScene) -> Option<String> {
    loaded.config.response.sensor.as_ref().map(|s| s.name.clone().unwrap_or_else(|| "custom".into()))
}
