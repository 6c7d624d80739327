//! MERL BRDF files (the MERL/MIT BRDF database, Matusik et al. 2003) for the `measured`
//! material: `{"type": "measured", "file": "gold-metallic-paint.binary"}`, the file relative to
//! the scene file; or `{"type": "measured", "tabulate": {"type": "pbr", …}}`, a lumos material
//! tabulated as a MERL table would be (docs/measured-brdf.md).
//!
//! The format: three little-endian int32, the bins of θ_h, θ_d and φ_d (90, 90, 180); then the
//! red, green and blue blocks, each n_h·n_d·n_p little-endian float64 indexed
//! (i_h·n_d + i_d)·n_p + i_p (see [`lumos_core::bsdf::measured`] for what the bins mean). A value
//! times its channel's scale ([`SCALES`]) is f in sr⁻¹; negative values are missing
//! measurements, read as 0. [`read`] refuses any other header, any other file size, values that
//! are not finite, and values beyond [`MAX_BRDF`]; errors name the scene key and the file.
//! [`to_bytes`] writes the format (tests and `examples/merl_write.rs` make files with it).

use crate::build::Textures;
use crate::desc::{MaterialDesc, MaterialRef, MeasuredDesc, SceneDesc};
use crate::error::{Result, SceneError};
use crate::memory;
use crate::textures::MeasuredSource;
use lumos_core::bsdf::measured::MERL_DIMS;
use lumos_core::bsdf::{Bsdf, Material, Measured, MeasuredTable};
use lumos_core::math::vec3;
use lumos_core::spectrum::Wavelengths;
use lumos_core::Color;
use std::io::Read;
use std::path::Path;

/// The channel scales of the format: f = value × scale (red, green, blue).
pub const SCALES: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];
/// The largest f accepted, in sr⁻¹: far above any measurement (a MERL file's sharpest peaks
/// reach a few thousand), low enough that every product the renderer forms stays finite.
pub const MAX_BRDF: f64 = 1e10;
/// Bytes of the header.
pub const HEADER_BYTES: usize = 12;
/// Bytes of a MERL file: the header and 3 × 90·90·180 float64 values.
pub const FILE_BYTES: u64 = HEADER_BYTES as u64 + 3 * 90 * 90 * 180 * 8;
/// Bytes a table takes in memory (three f32 per bin), for the memory budget.
const TABLE_BYTES: u64 = 90 * 90 * 180 * 12;
/// The most materials a scene may tabulate: each takes about 0.3 s and 18 MB to make, from a few
/// bytes of JSON (more tables: write them as files, `examples/merl_write.rs`).
pub const MAX_TABULATED: usize = 8;
/// The names of the blocks, for messages.
const CHANNELS: [&str; 3] = ["red", "green", "blue"];

/// The bins a header declares; an error when it is short or not positive.
fn header(bytes: &[u8]) -> std::result::Result<[i64; 3], String> {
    if bytes.len() < HEADER_BYTES {
        return Err(format!("expected a {HEADER_BYTES}-byte header (three int32: the bins of θ_h, θ_d, φ_d), found {} bytes in all", bytes.len()));
    }
    let dims: [i64; 3] = std::array::from_fn(|i| i32::from_le_bytes([bytes[4 * i], bytes[4 * i + 1], bytes[4 * i + 2], bytes[4 * i + 3]]) as i64);
    Ok(dims)
}

/// The message for a header other than MERL's.
fn wrong_header(dims: [i64; 3]) -> String {
    format!("expected the MERL header 90 90 180 (the bins of θ_h, θ_d, φ_d), found {} {} {}", dims[0], dims[1], dims[2])
}

/// A MERL file's bytes as a table (the message of an error says what was expected).
pub fn parse(bytes: &[u8]) -> std::result::Result<MeasuredTable, String> {
    let dims = header(bytes)?;
    if dims != MERL_DIMS.map(|d| d as i64) {
        return Err(wrong_header(dims));
    }
    parse_any(bytes)
}

/// [`parse`] for a header of any bins up to MERL's (1..=90, 1..=90, 1..=180): coarse tables
/// for tests and for fuzzing the reader past its header. Scenes read MERL's bins only.
pub fn parse_any(bytes: &[u8]) -> std::result::Result<MeasuredTable, String> {
    let dims = header(bytes)?;
    if dims.iter().zip(MERL_DIMS).any(|(&d, m)| d < 1 || d > m as i64) {
        return Err(format!("expected bins of θ_h, θ_d, φ_d in 1..=90, 1..=90, 1..=180, found {} {} {}", dims[0], dims[1], dims[2]));
    }
    let dims = dims.map(|d| d as usize);
    let n = dims[0] * dims[1] * dims[2];
    let expected = HEADER_BYTES + 3 * n * 8;
    if bytes.len() != expected {
        return Err(format!("expected {expected} bytes (a {HEADER_BYTES}-byte header and 3 × {n} float64 values), found {} bytes", bytes.len()));
    }
    let mut values = lumos_core::alloc::try_filled(n, [0.0f32; 3]).map_err(|e| e.to_string())?;
    for (c, scale) in SCALES.iter().enumerate() {
        let block = &bytes[HEADER_BYTES + c * n * 8..HEADER_BYTES + (c + 1) * n * 8];
        for (i, (raw, v)) in block.chunks_exact(8).zip(values.iter_mut()).enumerate() {
            let x = f64::from_le_bytes(raw.try_into().expect("8-byte chunks"));
            let at = || format!("value {i} of the {} block (θ_h bin {}, θ_d bin {}, φ_d bin {})", CHANNELS[c], i / (dims[1] * dims[2]), i / dims[2] % dims[1], i % dims[2]);
            if !x.is_finite() {
                return Err(format!("expected finite values, found {x} at {}", at()));
            }
            let f = x * scale;
            if f > MAX_BRDF {
                return Err(format!("expected f ≤ {MAX_BRDF:e} sr⁻¹, found {x:e} × {} at {}", ["1/1500", "1.15/1500", "1.66/1500"][c], at()));
            }
            // Negative: a missing measurement.
            v[c] = if f > 0.0 { f as f32 } else { 0.0 };
        }
    }
    MeasuredTable::new(dims, values).ok_or_else(|| "the table is not valid".to_string())
}

/// A table in the MERL format (any bins; scenes read 90 × 90 × 180): f / scale per channel.
pub fn to_bytes(table: &MeasuredTable) -> Vec<u8> {
    let values = table.values();
    let mut out = Vec::with_capacity(HEADER_BYTES + 24 * values.len());
    for d in table.dims() {
        out.extend_from_slice(&(d as i32).to_le_bytes());
    }
    for (c, scale) in SCALES.iter().enumerate() {
        for v in values {
            out.extend_from_slice(&(v[c] as f64 / scale).to_le_bytes());
        }
    }
    out
}

/// Reads the MERL file `file` for the scene key `json_path`: its size and header are checked
/// before it is read, its memory against the budget.
pub fn read(file: &Path, json_path: &str) -> Result<MeasuredTable> {
    let fail = |m: String| SceneError::at(json_path, format!("`{}`: {m}", file.display()));
    if !file.is_file() {
        return Err(SceneError::at(json_path, format!("measured BRDF file `{}` does not exist", file.display())));
    }
    let mut f = std::fs::File::open(file).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    let len = f.metadata().map_err(|e| fail(format!("cannot read the file: {e}")))?.len();
    // A wrong header says more than a wrong size: read it first.
    let mut head = Vec::with_capacity(HEADER_BYTES);
    f.by_ref().take(HEADER_BYTES as u64).read_to_end(&mut head).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    let dims = header(&head).map_err(fail)?;
    if dims != MERL_DIMS.map(|d| d as i64) {
        return Err(fail(wrong_header(dims)));
    }
    if len != FILE_BYTES {
        return Err(fail(format!("expected {FILE_BYTES} bytes (a {HEADER_BYTES}-byte header and 3 × 1458000 float64 values), found {len} bytes")));
    }
    memory::check(json_path, FILE_BYTES + TABLE_BYTES, || format!("`{}`", file.display()), "its MERL table")?;
    // The rest from the same handle, after the header already read.
    let mut bytes = head;
    bytes.reserve_exact(FILE_BYTES as usize - HEADER_BYTES);
    f.read_to_end(&mut bytes).map_err(|e| fail(format!("cannot read the file: {e}")))?;
    parse(&bytes).map_err(fail)
}

/// The MERL table (90 × 90 × 180) of a material's BRDF, f = eval / cos θ_i at every bin centre.
/// A bin whose centre pair has a direction below the surface (never looked up, but a neighbour
/// of bins that are) holds f of the pair mirrored above it (z → |z|): a continuous extension,
/// so that interpolation next to the horizon does not fade toward 0 (a constant BRDF gives a
/// constant table).
pub fn tabulate(m: &Material) -> MeasuredTable {
    MeasuredTable::from_fn(MERL_DIMS, |wi, wo| {
        let (wi, wo) = (vec3(wi.x, wi.y, wi.z.abs()), vec3(wo.x, wo.y, wo.z.abs()));
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Color::BLACK;
        }
        let f = m.eval([0.0; 2], &Wavelengths::RGB, wo, wi, true);
        Color::new(f.0[0], f.0[1], f.0[2]) * (1.0 / wi.z)
    })
}

/// Why `m` cannot be tabulated (`None`: it can): a tabulated material is a BRDF with constant
/// parameters, no delta lobe, no transmission, no emission or normal map.
fn not_tabulable(m: &Material) -> Option<&'static str> {
    if m.emission.is_some() || m.normal_map.is_some() {
        return Some("expected a material without `emission` or `normal_map` (give those to the `measured` material)");
    }
    if m.uses_uv() {
        return Some("expected constant parameters: a tabulated BRDF has no texture coordinates");
    }
    match &m.bsdf {
        Bsdf::Phong(p) if p.kr.is_black() && p.kt.is_black() => None,
        Bsdf::Pbr(p) if p.transmission == 0.0 => None,
        Bsdf::Conductor(c) if c.ggx.is_some() => None,
        _ => Some("expected a BRDF to tabulate: `diffuse`, `phong` without `kr` and `kt`, `pbr` without `transmission`, or a rough `conductor`"),
    }
}

/// Refuses a scene that tabulates more than [`MAX_TABULATED`] materials (named or inline), at
/// the first one past the limit: a small input must not cost seconds and gigabytes.
pub(crate) fn limit_tabulated(desc: &SceneDesc) -> Result<()> {
    let tabulated = |m: &MaterialDesc| matches!(m, MaterialDesc::Measured(MeasuredDesc { tabulate: Some(_), .. }));
    let named = desc.materials.iter().filter(|(_, m)| tabulated(m)).map(|(name, _)| format!("materials.{name}"));
    let inline = desc.objects.iter().enumerate().filter_map(|(i, o)| match &o.material {
        Some(MaterialRef::Inline(m)) if tabulated(m) => Some(format!("objects[{i}].material")),
        _ => None,
    });
    match named.chain(inline).nth(MAX_TABULATED) {
        Some(path) => Err(SceneError::at(format!("{path}.tabulate"), format!("a scene tabulates at most {MAX_TABULATED} materials (each takes about 0.3 s and 18 MB to make); write MERL files for more (examples/merl_write.rs)"))),
        None => Ok(()),
    }
}

/// The `measured` BSDF of description `d` at JSON path `path`: its file read, or its
/// `tabulate` material built and tabulated.
pub(crate) fn measured(tx: &mut Textures, d: &MeasuredDesc, path: &str) -> Result<Bsdf> {
    let bsdf = match (&d.file, &d.tabulate) {
        (Some(file), None) => {
            let file = tx.base_dir.join(file);
            let at = format!("{path}.file");
            tx.images.measured(MeasuredSource::File(file.clone()), || Ok(Measured::new(read(&file, &at)?)))?
        }
        (None, Some(inner)) => {
            let at = format!("{path}.tabulate");
            if matches!(**inner, MaterialDesc::Measured(_)) {
                return Err(SceneError::at(format!("{at}.type"), "a measured material cannot be tabulated again"));
            }
            let m = tx.material(inner, &at)?;
            if let Some(why) = not_tabulable(&m) {
                return Err(SceneError::at(at, why));
            }
            tx.images.measured(MeasuredSource::Tabulated(format!("{inner:?}")), || {
                memory::check(&at, TABLE_BYTES, || "a tabulated material".to_string(), "its MERL table")?;
                Ok(Measured::new(tabulate(&m)))
            })?
        }
        (Some(_), Some(_)) => return Err(SceneError::at(path, "expected either `file` or `tabulate`, not both")),
        (None, None) => return Err(SceneError::at(path, "a measured material needs `file` (a MERL .binary file) or `tabulate` (a material to tabulate)")),
    };
    Ok(Bsdf::Measured(bsdf))
}

/// `scene` (a JSON scene value) with each named `measured` material that has `tabulate` written
/// to the MERL file `dir/<name>.binary` (spaces as `-`) and referring to it by `file` instead,
/// files relative to `dir`: how `examples/merl_write.rs` turns the built-in `measured` scene
/// into files and a scene that reads them.
pub fn write_tabulated(scene: &serde_json::Value, dir: &Path) -> Result<serde_json::Value> {
    let mut out = scene.clone();
    let Some(materials) = out.get_mut("materials").and_then(serde_json::Value::as_object_mut) else { return Ok(out) };
    for (name, m) in materials.iter_mut() {
        if m.get("type").and_then(serde_json::Value::as_str) != Some("measured") || m.get("tabulate").is_none() {
            continue;
        }
        let path = format!("materials.{name}");
        let desc: MaterialDesc = serde_json::from_value(m.clone()).map_err(|e| SceneError::at(&path, e.to_string()))?;
        let material = crate::build::material(&desc, &path, dir, &mut crate::textures::ImageCache::default())?;
        let Bsdf::Measured(measured) = &material.bsdf else { unreachable!("a measured description builds a measured BSDF") };
        let file = format!("{}.binary", name.replace(' ', "-"));
        crate::image_io::write_atomically(&dir.join(&file), &to_bytes(measured.table())).map_err(|e| SceneError::at(&path, e.to_string()))?;
        let object = m.as_object_mut().expect("a material object");
        object.remove("tabulate");
        object.insert("file".into(), file.into());
    }
    Ok(out)
}
