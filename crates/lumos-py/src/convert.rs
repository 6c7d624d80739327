//! Python values and the scene's JSON.
//!
//! A dict scene becomes the `serde_json::Value` its JSON text would parse to, so that it meets
//! the loader of scene files unchanged: dicts (string keys), lists and tuples, str, int, float,
//! bool and None map one to one, and numpy scalars and arrays go through their `tolist()`. A
//! number JSON cannot hold (NaN, ±inf, an int beyond f64) or any other object is refused with the
//! JSON path of the value. Going the other way, JSON text is read into a dict by Python's `json`
//! module with [`parse_float`] and [`parse_int`], which give exactly the numbers serde_json reads
//! (the CLI's), so a scene file loaded from Python renders as the CLI renders it.

use crate::errors::{guard, scene_error};
use lumos_scene::SceneError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};
use std::path::Path;

/// Deepest nesting accepted (serde_json's own limit for JSON text).
const MAX_DEPTH: usize = 128;

/// Where a value sits in the description, as a chain up to the root.
enum At<'a> {
    Root,
    Key(&'a At<'a>, &'a str),
    Index(&'a At<'a>, usize),
}

impl At<'_> {
    /// The JSON path in the form errors use: `lights[0].intensity`.
    fn path(&self) -> String {
        match self {
            At::Root => String::new(),
            At::Key(parent, key) => match parent.path() {
                p if p.is_empty() => key.to_string(),
                p => format!("{p}.{key}"),
            },
            At::Index(parent, i) => format!("{}[{i}]", parent.path()),
        }
    }

    fn depth(&self) -> usize {
        match self {
            At::Root => 0,
            At::Key(p, _) | At::Index(p, _) => 1 + p.depth(),
        }
    }
}

/// Why a Python value could not become JSON.
pub enum ConvertError {
    /// Not a JSON value: reported as a scene error at its path.
    Scene(SceneError),
    /// Python raised while the value was read (a failing `tolist()`, say).
    Python(PyErr),
}

impl ConvertError {
    /// The Python exception, a `SceneError` labelled `label` for values that are not JSON.
    pub fn into_py_err(self, py: Python<'_>, label: &str) -> PyErr {
        match self {
            ConvertError::Scene(e) => scene_error(py, &e.locate_in(Some(label.into()), None)),
            ConvertError::Python(e) => e,
        }
    }
}

impl From<PyErr> for ConvertError {
    fn from(e: PyErr) -> Self {
        ConvertError::Python(e)
    }
}

fn refuse(at: &At<'_>, message: String) -> ConvertError {
    ConvertError::Scene(SceneError::at(at.path(), message))
}

/// A finite float as a JSON number.
fn float(v: f64, at: &At<'_>) -> Result<Value, ConvertError> {
    Number::from_f64(v).map(Value::Number).ok_or_else(|| refuse(at, format!("expected a finite number, found {v}")))
}

/// Converts a Python object to the JSON value its text would parse to.
pub fn to_value(obj: &Bound<'_, PyAny>) -> Result<Value, ConvertError> {
    value_at(obj, &At::Root)
}

fn value_at(obj: &Bound<'_, PyAny>, at: &At<'_>) -> Result<Value, ConvertError> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return float(f.value(), at);
    }
    if obj.is_instance_of::<PyInt>() {
        // As serde_json reads integers: u64 or i64 when they fit, otherwise a float.
        if let Ok(v) = obj.extract::<u64>() {
            return Ok(Value::from(v));
        }
        if let Ok(v) = obj.extract::<i64>() {
            return Ok(Value::from(v));
        }
        return match obj.extract::<f64>() {
            Ok(v) => float(v, at),
            Err(_) => Err(refuse(at, "expected a number, found an integer out of range".into())),
        };
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if at.depth() >= MAX_DEPTH {
        return Err(refuse(at, format!("nested more than {MAX_DEPTH} levels deep (does it contain itself?)")));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = Map::new();
        for (k, v) in d.iter() {
            let Ok(key) = k.cast::<PyString>() else {
                return Err(refuse(at, format!("expected string keys, found the {} key {}", k.get_type().name()?, k.repr()?)));
            };
            let key = key.to_cow()?;
            let value = value_at(&v, &At::Key(at, &key))?;
            map.insert(key.into_owned(), value);
        }
        return Ok(Value::Object(map));
    }
    if let Ok(l) = obj.cast::<PyList>() {
        return l.iter().enumerate().map(|(i, v)| value_at(&v, &At::Index(at, i))).collect::<Result<_, _>>().map(Value::Array);
    }
    if let Ok(t) = obj.cast::<PyTuple>() {
        return t.iter().enumerate().map(|(i, v)| value_at(&v, &At::Index(at, i))).collect::<Result<_, _>>().map(Value::Array);
    }
    // numpy scalars and arrays (and anything else that says what it is as plain lists).
    if obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.is(obj) {
            return value_at(&plain, at);
        }
    }
    Err(refuse(at, format!("expected a JSON value (dict, list, str, number, bool or None), found {}", obj.get_type().name()?)))
}

/// Validates JSON text as a scene (syntax and schema) with errors located in it and labelled
/// `label`; raises `lumos.SceneError`.
#[pyfunction]
pub fn check_json(py: Python<'_>, text: &str, label: &str) -> PyResult<()> {
    guard(|| lumos_scene::parse(text, Some(Path::new(label))).map(|_| ()).map_err(|e| scene_error(py, &e)))
}

/// A scene file of a foreign format as the importer read it: its lumos JSON, the source
/// position of its parts, and what it read of the file (a glTF file's meshes), which
/// `NativeScene` builds from without reading the file again.
#[pyclass(frozen, module = "lumos._lumos")]
pub struct ImportedScene {
    pub(crate) imported: lumos_scene::import::Imported,
}

#[pymethods]
impl ImportedScene {
    /// The scene as lumos JSON text.
    fn scene_json(&self) -> String {
        self.imported.scene.to_string()
    }
}

/// Reads a scene file of a foreign format (by extension: `.xml` is Mitsuba 3, `.gltf`/`.glb`);
/// None for `.json` and other extensions. Errors raise `lumos.SceneError` with the file, line
/// and column.
#[pyfunction]
pub fn import_scene(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Option<ImportedScene>> {
    guard(|| {
        let imported = py.detach(|| lumos_scene::import::import(&path)).map_err(|e| scene_error(py, &e))?;
        Ok(imported.map(|imported| ImportedScene { imported }))
    })
}

/// The float serde_json (and so the CLI) reads from the JSON number text `s` (a `parse_float`
/// for `json.loads`).
#[pyfunction]
pub fn parse_float(s: &str) -> PyResult<f64> {
    serde_json::from_str::<f64>(s).map_err(|e| PyValueError::new_err(format!("invalid JSON number `{s}`: {e}")))
}

/// The number serde_json reads from the JSON integer text `s` (a `parse_int` for `json.loads`):
/// an int when it fits 64 bits, otherwise a float, and `-0` as the float -0.0.
#[pyfunction]
pub fn parse_int<'py>(py: Python<'py>, s: &str) -> PyResult<Bound<'py, PyAny>> {
    let invalid = |e: serde_json::Error| PyValueError::new_err(format!("invalid JSON number `{s}`: {e}"));
    let Value::Number(n) = serde_json::from_str::<Value>(s).map_err(invalid)? else {
        return Err(PyValueError::new_err(format!("invalid JSON number `{s}`")));
    };
    if let Some(v) = n.as_u64() {
        Ok(v.into_pyobject(py)?.into_any())
    } else if let Some(v) = n.as_i64() {
        Ok(v.into_pyobject(py)?.into_any())
    } else {
        Ok(n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any())
    }
}
