//! The exceptions of the package: `lumos.SceneError` for scenes that cannot be loaded (the
//! CLI's message, with the JSON path and, for files, line and column as attributes) and
//! `lumos.RenderCancelled` for renders stopped through their `cancel` event.

use lumos_scene::image_io::ImageError;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    lumos,
    SceneError,
    PyValueError,
    "A scene that cannot be loaded or edited. str(e) is the message the CLI prints, e.g.\n\
     `scene.json:14:27: objects[3].radius: expected a number > 0, found -1`, or for a dict\n\
     `<dict>: objects[3].radius: ...`. Attributes: `path` (the JSON path, '' for the whole\n\
     scene), `file` (the file or label, or None), `line` and `column` (1-based, or None),\n\
     `message` (what was expected and found)."
);

pyo3::create_exception!(lumos, RenderCancelled, PyRuntimeError, "A render stopped because its `cancel` event was set.");

/// The `lumos.SceneError` for `e`, its parts as attributes.
pub fn scene_error(py: Python<'_>, e: &lumos_scene::SceneError) -> PyErr {
    let err = SceneError::new_err(e.to_string());
    let value = err.value(py);
    let (line, column) = e.position.map_or((None, None), |(l, c)| (Some(l), Some(c)));
    let attributes = [
        value.setattr("path", &e.path),
        value.setattr("file", e.file.as_ref().map(|f| f.display().to_string())),
        value.setattr("line", line),
        value.setattr("column", column),
        value.setattr("message", &e.message),
    ];
    match attributes.into_iter().find_map(Result::err) {
        Some(failure) => failure,
        None => err,
    }
}

/// An image error as the Python exception for its kind: a bad argument is a `ValueError`, a
/// file that cannot be read or written an `OSError` (`FileNotFoundError`, `PermissionError`).
pub fn image_error(e: ImageError) -> PyErr {
    let message = e.to_string();
    match &e {
        ImageError::UnsupportedExtension { .. } | ImageError::InvalidImage { .. } => PyValueError::new_err(message),
        ImageError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        ImageError::Io { source, .. } if source.kind() == std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}
