//! Camera sensors for spectral mode (`film.sensor`, docs/camera.md "Sensor response"): three
//! tabulated spectral response curves and the 3×3 matrix from their raw values to CIE XYZ,
//! read from a JSON sensor file, inline in the scene, or built in (`builtin:NAME`).

use crate::desc::{SensorDesc, SensorFile};
use crate::error::SceneError;
use lumos_core::response::{mat_inverse, Sensor};
use lumos_core::spectrum::{DENSE, LAMBDA_MAX, LAMBDA_MIN};
use std::path::Path;
use std::sync::Arc;

/// The sensors shipped with lumos, named `builtin:NAME` (tests/data/sensors/ORIGIN.md says where
/// each comes from).
pub const BUILTIN: &[(&str, &str)] = &[("canon-eos-5d-mark-ii", include_str!("../../../tests/data/sensors/canon-eos-5d-mark-ii.json"))];

/// The sensor `desc` names (`None`: the CIE 1931 observer); errors carry `json_path`.
pub fn sensor_of(desc: &SensorDesc, base_dir: &Path, json_path: &str) -> Result<Option<Arc<Sensor>>, SceneError> {
    let fail = |m: String| SceneError::at(json_path, m);
    let (file, where_) = match desc {
        SensorDesc::Cie1931 => return Ok(None),
        SensorDesc::Inline(file) => return curves(file, "").map(|s| Some(Arc::new(s))).map_err(|(key, m)| SceneError::at(format!("{json_path}{key}"), m)),
        SensorDesc::File(name) => match name.strip_prefix("builtin:") {
            Some(b) => match BUILTIN.iter().find(|(n, _)| *n == b) {
                Some((_, text)) => (read(text, Path::new(name)).map_err(fail)?, name.clone()),
                None => return Err(fail(format!("unknown built-in sensor `{b}`; expected \"cie1931\" or one of {}", BUILTIN.iter().map(|(n, _)| format!("builtin:{n}")).collect::<Vec<_>>().join(", ")))),
            },
            None => {
                let path = base_dir.join(name);
                let text = std::fs::read_to_string(&path).map_err(|e| fail(format!("cannot read the sensor file `{}`: {e}", path.display())))?;
                (read(&text, &path).map_err(fail)?, path.display().to_string())
            }
        },
    };
    curves(&file, "").map(|s| Some(Arc::new(s))).map_err(|(key, m)| fail(format!("`{where_}`: {}{m}", if key.is_empty() { String::new() } else { format!("{}: ", key.trim_start_matches('.')) })))
}

/// A sensor file's text, parsed (errors: the file, line:column, the key).
fn read(text: &str, path: &Path) -> Result<SensorFile, String> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| format!("{}:{}:{}: invalid JSON: {e}", path.display(), e.line(), e.column()))?;
    serde_path_to_error::deserialize::<_, SensorFile>(value).map_err(|e| {
        let key = e.path().to_string();
        let at = crate::locate::locate(text, &crate::locate::parse_path(&key)).map_or(String::new(), |(l, c)| format!(":{l}:{c}"));
        format!("{}{at}: {key}: {}", path.display(), e.inner())
    })
}

/// The curves of a parsed sensor at lumos's 1 nm grid, checked: (the key, what is wrong).
fn curves(f: &SensorFile, prefix: &str) -> Result<Sensor, (String, String)> {
    let key = |k: &str| format!("{prefix}.{k}");
    let n = f.wavelengths.len();
    if n < 2 {
        return Err((key("wavelengths"), format!("expected at least 2 wavelengths, found {n}")));
    }
    for (i, w) in f.wavelengths.windows(2).enumerate() {
        if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]) {
            return Err((format!("{}[{}]", key("wavelengths"), i + 1), format!("expected wavelengths in nm, finite and increasing, found {} after {}", w[1], w[0])));
        }
    }
    if f.wavelengths[n - 1] < LAMBDA_MIN as f64 || f.wavelengths[0] > LAMBDA_MAX as f64 {
        return Err((key("wavelengths"), format!("expected wavelengths overlapping {LAMBDA_MIN}–{LAMBDA_MAX} nm, found {}–{}", f.wavelengths[0], f.wavelengths[n - 1])));
    }
    for (name, c) in [("r", &f.r), ("g", &f.g), ("b", &f.b)] {
        if c.len() != n {
            return Err((key(name), format!("expected {n} values (one per wavelength), found {}", c.len())));
        }
        if let Some(i) = c.iter().position(|v| !(v.is_finite() && *v >= 0.0 && *v < 1e12)) {
            return Err((format!("{}[{i}]", key(name)), format!("expected a response >= 0, found {}", c[i])));
        }
        if c.iter().all(|v| *v == 0.0) {
            return Err((key(name), "expected a curve that is not zero everywhere".into()));
        }
    }
    let m = f.to_xyz;
    if m.iter().flatten().any(|v| !v.is_finite()) || mat_inverse(&m).is_none() {
        return Err((key("to_xyz"), format!("expected an invertible 3×3 matrix of finite numbers, found {m:?}")));
    }
    let at = |c: &[f64], l: f64| -> f32 {
        let w = &f.wavelengths;
        if l < w[0] || l > w[n - 1] {
            return 0.0;
        }
        let i = w.partition_point(|&x| x <= l).clamp(1, n - 1);
        let t = (l - w[i - 1]) / (w[i] - w[i - 1]);
        (c[i - 1] + t * (c[i] - c[i - 1])) as f32
    };
    let mut table = Box::new([[0.0f32; 3]; DENSE]);
    for (i, row) in table.iter_mut().enumerate() {
        let l = LAMBDA_MIN as f64 + i as f64;
        *row = [at(&f.r, l), at(&f.g, l), at(&f.b, l)];
    }
    Ok(Sensor { name: f.name.clone(), curves: table, to_xyz: m })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped sensor reads and is checked; its matrix maps D65's raw values to D65's XYZ
    /// (the fit's white condition, tools/sensor_fit.py).
    #[test]
    fn the_builtin_sensor_reads_and_keeps_d65_white() {
        let s = sensor_of(&SensorDesc::File("builtin:canon-eos-5d-mark-ii".into()), Path::new("."), "film.sensor").unwrap().unwrap();
        let d65 = lumos_core::spectrum::d65();
        let y: f64 = (0..DENSE).map(|i| lumos_core::spectrum::cmf(LAMBDA_MIN + i as f32)[1] as f64).sum();
        let raw: [f64; 3] = std::array::from_fn(|k| (0..DENSE).map(|i| d65.eval(LAMBDA_MIN + i as f32) as f64 * s.curves[i][k] as f64).sum::<f64>() / y);
        let xyz = lumos_core::response::mat_apply(&s.to_xyz, raw);
        let want = d65.xyz();
        for k in 0..3 {
            assert!((xyz[k] - want[k] as f64).abs() < 2e-3 * want[k] as f64, "{xyz:?} vs {want:?}");
        }
    }
}
