//! MERL BRDF files (the `measured` material's reader, crates/lumos-scene/src/merl.rs): the writer
//! and the reader round-trip a table bit for bit; every malformed file and every malformed
//! `measured` description is refused with the JSON path of the key, the file and what was
//! expected, placed at its line and column in the scene file.

use lumos_core::bsdf::measured::MERL_DIMS;
use lumos_core::bsdf::{Bsdf, MeasuredTable};
use lumos_core::Color;
use lumos_scene::merl::{self, FILE_BYTES, HEADER_BYTES};
use lumos_scene::{load_file, load_str, Overrides};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lumos-merl-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A table with structure in every axis: f = (i_h + 1)·(1 + j/90)·(1 + k/180)/100 per channel
/// times (1, 2, 3), and one missing (negative) bin.
fn structured() -> MeasuredTable {
    let [nh, nd, np] = MERL_DIMS;
    let mut values = Vec::with_capacity(nh * nd * np);
    for i in 0..nh {
        for j in 0..nd {
            for k in 0..np {
                let v = (i as f32 + 1.0) * (1.0 + j as f32 / 90.0) * (1.0 + k as f32 / 180.0) / 100.0;
                values.push([v, 2.0 * v, 3.0 * v]);
            }
        }
    }
    MeasuredTable::new(MERL_DIMS, values).unwrap()
}

/// A scene whose material `m` is `material`, as a JSON file in `dir`.
fn scene_file(dir: &Path, material: Value) -> PathBuf {
    let scene = json!({
        "film": {"width": 4, "height": 4},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2},
        "materials": {"m": material},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": "m"}]
    });
    let file = dir.join("scene.json");
    std::fs::write(&file, serde_json::to_string_pretty(&scene).unwrap()).unwrap();
    file
}

/// The error loading the scene file, as text.
fn load_error(file: &Path) -> String {
    match load_file(file, &Overrides::default()) {
        Ok(_) => panic!("{} loaded", file.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn tables_round_trip_bit_for_bit_and_negatives_are_missing_data() {
    let table = structured();
    let mut bytes = merl::to_bytes(&table);
    assert_eq!(bytes.len() as u64, FILE_BYTES, "12 + 3·90·90·180·8 bytes");
    assert_eq!(&bytes[..12], &[90, 0, 0, 0, 90, 0, 0, 0, 180, 0, 0, 0], "three int32 LE");
    // The first red value is f / (1/1500); the first green f / (1.15/1500).
    let first = f64::from_le_bytes(bytes[12..20].try_into().unwrap());
    assert!((first - 0.01f32 as f64 * 1500.0).abs() < 1e-9, "{first}");
    let g = 12 + 90 * 90 * 180 * 8;
    let green = f64::from_le_bytes(bytes[g..g + 8].try_into().unwrap());
    assert!((green - 0.02f32 as f64 * 1500.0 / 1.15).abs() < 1e-9, "{green}");
    assert_eq!(merl::parse(&bytes).unwrap(), table, "the reader gives back the written table");
    // A negative value is a missing measurement: 0, not an error.
    bytes[12 + 8 * 77..12 + 8 * 78].copy_from_slice(&(-1.0f64).to_le_bytes());
    let read = merl::parse(&bytes).unwrap();
    assert_eq!(read.values()[77], [0.0, table.values()[77][1], table.values()[77][2]]);
    assert_eq!(read.values()[78], table.values()[78]);
    // Through a file, as a scene reads it.
    let dir = temp_dir("round-trip");
    let file = dir.join("t.binary");
    std::fs::write(&file, merl::to_bytes(&table)).unwrap();
    assert_eq!(merl::read(&file, "m").unwrap(), table);
    // And into a material: the file relative to the scene file.
    let loaded = load_file(&scene_file(&dir, json!({"type": "measured", "file": "t.binary"})), &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let Bsdf::Measured(m) = &loaded.scene.materials[0].bsdf else { panic!("a measured BSDF") };
    assert_eq!(m.table(), &table);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn coarse_tables_round_trip_through_parse_any_only() {
    let table = MeasuredTable::from_fn([3, 4, 5], |wi, _| Color::grey(wi.z.max(0.0)));
    let bytes = merl::to_bytes(&table);
    assert_eq!(bytes.len(), HEADER_BYTES + 3 * 60 * 8);
    assert_eq!(merl::parse_any(&bytes).unwrap(), table);
    assert!(merl::parse(&bytes).unwrap_err().contains("expected the MERL header 90 90 180 (the bins of θ_h, θ_d, φ_d), found 3 4 5"));
    let header = |d: [i32; 3]| d.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>();
    for dims in [[0, 4, 5], [3, -1, 5], [91, 1, 1], [1, 1, 181]] {
        assert!(merl::parse_any(&header(dims)).unwrap_err().starts_with("expected bins of θ_h, θ_d, φ_d in 1..=90, 1..=90, 1..=180"), "{dims:?}");
    }
}

#[test]
fn malformed_files_are_refused_with_the_key_the_file_and_what_was_expected() {
    let dir = temp_dir("malformed");
    let good = merl::to_bytes(&structured());
    let with_value = |channel: usize, index: usize, v: f64| {
        let mut b = good.clone();
        let at = 12 + (channel * 90 * 90 * 180 + index) * 8;
        b[at..at + 8].copy_from_slice(&v.to_le_bytes());
        b
    };
    let mut wrong_dims = good.clone();
    wrong_dims[8..12].copy_from_slice(&360i32.to_le_bytes());
    let cases: Vec<(&str, Option<Vec<u8>>, &str)> = vec![
        ("missing", None, "measured BRDF file `"),
        ("empty", Some(Vec::new()), "expected a 12-byte header (three int32: the bins of θ_h, θ_d, φ_d), found 0 bytes in all"),
        ("short header", Some(good[..7].to_vec()), "expected a 12-byte header (three int32: the bins of θ_h, θ_d, φ_d), found 7 bytes in all"),
        ("wrong dims", Some(wrong_dims), "expected the MERL header 90 90 180 (the bins of θ_h, θ_d, φ_d), found 90 90 360"),
        ("truncated", Some(good[..12 + 8000].to_vec()), "expected 34992012 bytes (a 12-byte header and 3 × 1458000 float64 values), found 8012 bytes"),
        ("one byte more", Some([good.as_slice(), &[0]].concat()), "expected 34992012 bytes (a 12-byte header and 3 × 1458000 float64 values), found 34992013 bytes"),
        ("NaN", Some(with_value(1, 90 * 180 + 5, f64::NAN)), "expected finite values, found NaN at value 16205 of the green block (θ_h bin 1, θ_d bin 0, φ_d bin 5)"),
        ("infinity", Some(with_value(2, 181, f64::INFINITY)), "expected finite values, found inf at value 181 of the blue block (θ_h bin 0, θ_d bin 1, φ_d bin 1)"),
        ("too bright", Some(with_value(0, 3, 1e300)), "expected f ≤ 1e10 sr⁻¹, found 1e300 × 1/1500 at value 3 of the red block (θ_h bin 0, θ_d bin 0, φ_d bin 3)"),
    ];
    for (name, bytes, expected) in cases {
        let file = dir.join(format!("{}.binary", name.replace(' ', "-")));
        if let Some(b) = &bytes {
            std::fs::write(&file, b).unwrap();
        }
        let scene = scene_file(&dir, json!({"type": "measured", "file": file.file_name().unwrap().to_str().unwrap()}));
        let e = load_error(&scene);
        // file:line:column: JSON path: `the MERL file`: what was expected.
        let where_ = format!("{}:", scene.display());
        assert!(e.starts_with(&where_), "{name}: {e}");
        assert!(e.contains(": materials.m.file: "), "{name}: {e}");
        assert!(e.contains(&format!("{}", file.display())), "{name}: the message names the file: {e}");
        assert!(e.contains(expected), "{name}: {e}\n  expected it to say: {expected}");
        if bytes.is_none() {
            assert!(e.ends_with("does not exist"), "{e}");
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn malformed_descriptions_are_refused_with_their_path() {
    let cases = [
        (json!({"type": "measured"}), "materials.m: a measured material needs `file` (a MERL .binary file) or `tabulate` (a material to tabulate)"),
        (json!({"type": "measured", "file": "a.binary", "tabulate": {"type": "diffuse"}}), "materials.m: expected either `file` or `tabulate`, not both"),
        (json!({"type": "measured", "file": "a.binary", "roughness": 0.2}), "materials.m.roughness: unknown field `roughness`, expected one of `file`, `tabulate`, `emission`, `two_sided`"),
        (json!({"type": "measured", "tabulate": {"type": "mirror"}}), "materials.m.tabulate: expected a BRDF to tabulate: `diffuse`, `phong` without `kr` and `kt`, `pbr` without `transmission`, or a rough `conductor`"),
        (json!({"type": "measured", "tabulate": {"type": "conductor", "metal": "Au"}}), "materials.m.tabulate: expected a BRDF to tabulate"),
        (json!({"type": "measured", "tabulate": {"type": "pbr", "transmission": 0.5}}), "materials.m.tabulate: expected a BRDF to tabulate"),
        (json!({"type": "measured", "tabulate": {"type": "phong", "kd": 0.5, "kr": 0.2}}), "materials.m.tabulate: expected a BRDF to tabulate"),
        (json!({"type": "measured", "tabulate": {"type": "diffuse", "reflectance": {"checker": {"even": 1, "odd": 0}}}}), "materials.m.tabulate: expected constant parameters: a tabulated BRDF has no texture coordinates"),
        (json!({"type": "measured", "tabulate": {"type": "pbr", "emission": 1}}), "materials.m.tabulate: expected a material without `emission` or `normal_map`"),
        (json!({"type": "measured", "tabulate": {"type": "measured", "file": "a.binary"}}), "materials.m.tabulate.type: a measured material cannot be tabulated again"),
        (json!({"type": "measured", "tabulate": {"type": "pbr", "roughness": 2}}), "materials.m.tabulate.roughness: expected a number in [0, 1], found 2"),
        (json!({"type": "measured", "tabulate": {"type": "pbr", "shininess": 2}}), "materials.m.tabulate.shininess: unknown field `shininess`"),
        (json!({"type": "measured", "tabulate": {"type": "wood"}}), "materials.m.tabulate.type: unknown type `wood`"),
        (json!({"type": "measured", "file": 3}), "materials.m.file: invalid type: integer `3`, expected a string"),
    ];
    let dir = temp_dir("descriptions");
    for (material, expected) in cases {
        let e = load_error(&scene_file(&dir, material.clone()));
        assert!(e.contains(expected), "{material}: {e}\n  expected: {expected}");
        // Placed in the file: scene.json:line:column.
        let rest = e.split("scene.json:").nth(1).unwrap_or_else(|| panic!("{e}"));
        let mut lc = rest.split(':').take(2).map(|s| s.parse::<usize>());
        assert!(lc.next().is_some_and(|l| l.is_ok()) && lc.next().is_some_and(|c| c.is_ok()), "{e}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_missing_file_is_named_by_the_material_key_without_a_scene_file() {
    // From JSON text (Python, built-ins), relative to the base directory given.
    let scene = json!({
        "film": {"width": 2, "height": 2},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "measured", "file": "nowhere/x.binary"}}]
    });
    let e = load_str(&scene.to_string(), None, Path::new("/base"), &Overrides::default()).err().unwrap().to_string();
    assert_eq!(e, "objects[0].material.file: measured BRDF file `/base/nowhere/x.binary` does not exist");
}

#[test]
fn the_builtin_scene_renders_the_same_from_the_files_its_tables_write() {
    // examples/merl_write.rs: each tabulated material of the built-in `measured` scene written
    // as a MERL file and read back: the image is the same, bit for bit.
    let dir = temp_dir("builtin");
    let scene: Value = serde_json::from_str(lumos_scene::builtin::get("measured").unwrap()).unwrap();
    let with_files = merl::write_tabulated(&scene, &dir).unwrap_or_else(|e| panic!("{e}"));
    let files: Vec<&str> = with_files["materials"].as_object().unwrap().values().filter_map(|m| m.get("file")?.as_str()).collect();
    assert_eq!(files.len(), 4, "{files:?}");
    for f in &files {
        assert_eq!(std::fs::metadata(dir.join(f)).unwrap().len(), FILE_BYTES);
    }
    let small = Overrides { width: Some(48), height: Some(24), spp: Some(2), ..Default::default() };
    let render = |s: &Value| {
        let loaded = load_str(&s.to_string(), None, &dir, &small).unwrap_or_else(|e| panic!("{e}"));
        let c = &loaded.config;
        let out = lumos_core::render::render(&loaded.scene, lumos_scene::build::integrator(c).as_ref(), &c.settings(false), &|_, _| {}, &std::sync::atomic::AtomicBool::new(false)).unwrap();
        out.beauty.iter().map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<_>>()
    };
    assert_eq!(render(&scene), render(&with_files));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn lumos_convert_rebases_the_file_of_a_measured_material() {
    // `lumos convert` writes a scene elsewhere with its file names relative to the new place.
    let dir = temp_dir("convert");
    std::fs::create_dir_all(dir.join("out")).unwrap();
    std::fs::write(dir.join("t.binary"), merl::to_bytes(&structured())).unwrap();
    let scene = scene_file(&dir, json!({"type": "measured", "file": "t.binary"}));
    let value = lumos_scene::import::convert(&scene, &dir.join("out")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(value["materials"]["m"]["file"], "../t.binary");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_scene_tabulates_at_most_eight_materials() {
    // A few bytes of JSON per table must not cost seconds: the ninth is refused, named or inline.
    let tab = json!({"type": "measured", "tabulate": {"type": "diffuse"}});
    let mut scene = json!({
        "film": {"width": 2, "height": 2},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 2},
        "materials": {},
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": tab.clone()}]
    });
    for i in 0..8 {
        scene["materials"][format!("m{i}")] = tab.clone();
    }
    let e = load_str(&scene.to_string(), None, Path::new("."), &Overrides::default()).err().unwrap().to_string();
    assert!(e.starts_with("objects[0].material.tabulate: a scene tabulates at most 8 materials"), "{e}");
    scene["objects"][0]["material"] = json!("m0");
    assert!(load_str(&scene.to_string(), None, Path::new("."), &Overrides::default()).is_ok(), "eight are fine");
}
