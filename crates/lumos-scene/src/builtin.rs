//! The built-in scenes: JSON files under `scenes/` embedded in the binary, among them the
//! figures of the lighting notes and the Cornell box.

/// (name, JSON text) of every built-in scene, in the order `lumos scenes` lists them.
pub const SCENES: &[(&str, &str)] = &[
    ("cornell-box", include_str!("../../../scenes/cornell-box.json")),
    ("ambient-only", include_str!("../../../scenes/ambient-only.json")),
    ("directional-ambient", include_str!("../../../scenes/directional-ambient.json")),
    ("point-light", include_str!("../../../scenes/point-light.json")),
    ("spotlight", include_str!("../../../scenes/spotlight.json")),
    ("lambert-spheres", include_str!("../../../scenes/lambert-spheres.json")),
    ("phong-grid", include_str!("../../../scenes/phong-grid.json")),
    ("phong-terms", include_str!("../../../scenes/phong-terms.json")),
    ("area-light", include_str!("../../../scenes/area-light.json")),
    ("shadows", include_str!("../../../scenes/shadows.json")),
    ("soft-shadows", include_str!("../../../scenes/soft-shadows.json")),
    ("whitted", include_str!("../../../scenes/whitted.json")),
    ("refraction", include_str!("../../../scenes/refraction.json")),
    ("mirrors", include_str!("../../../scenes/mirrors.json")),
    ("color-bleeding", include_str!("../../../scenes/color-bleeding.json")),
    ("caustic", include_str!("../../../scenes/caustic.json")),
    ("mirrored-lamp", include_str!("../../../scenes/mirrored-lamp.json")),
    ("pool", include_str!("../../../scenes/pool.json")),
    ("veach-mis", include_str!("../../../scenes/veach-mis.json")),
    ("furnace", include_str!("../../../scenes/furnace.json")),
    ("pbr-spheres", include_str!("../../../scenes/pbr-spheres.json")),
    ("measured", include_str!("../../../scenes/measured.json")),
    ("prism", include_str!("../../../scenes/prism.json")),
    ("dispersion", include_str!("../../../scenes/dispersion.json")),
    ("metals", include_str!("../../../scenes/metals.json")),
    ("photometric", include_str!("../../../scenes/photometric.json")),
    ("exposure-bracket", include_str!("../../../scenes/exposure-bracket.json")),
    ("white-balance", include_str!("../../../scenes/white-balance.json")),
];

/// The JSON text of built-in scene `name`.
pub fn get(name: &str) -> Option<&'static str> {
    SCENES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// The names of the built-in scenes.
pub fn names() -> impl Iterator<Item = &'static str> {
    SCENES.iter().map(|(n, _)| *n)
}
