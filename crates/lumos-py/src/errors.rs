//! The exceptions of the package: `lumos.SceneError` for scenes that cannot be loaded (the
//! CLI's message, with the JSON path and, for files, line and column as attributes) and
//! `lumos.RenderCancelled` for renders stopped through their `cancel` event, and
//! `lumos.InternalError` for a panic (a bug: no input should cause one), which [`guard`] turns
//! into an exception with the panic's one-line message instead of a printed backtrace.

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

pyo3::create_exception!(
    lumos,
    InternalError,
    PyRuntimeError,
    "A bug in lumos: the native code panicked. str(e) is `internal error: <what> at <file:line>\n\
     (please report)`; the scene or call that caused it is worth reporting."
);

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, Once};

/// How many calls run inside [`guard`] now. While any does, panics (on any thread: a render's
/// rayon workers are not the caller's thread) are recorded for the exception instead of printed.
static GUARDS: AtomicUsize = AtomicUsize::new(0);

/// The first panic message recorded inside a guard, with its place.
static PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Installs (once) the panic hook: inside a guard it records the message quietly; elsewhere the
/// previous hook (Python's or another extension's) runs as before.
fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if GUARDS.load(Ordering::SeqCst) == 0 {
                return previous(info);
            }
            PANIC.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert_with(|| lumos_scene::panic_line(info.payload(), info.location()));
        }));
    });
}

/// Runs `f` with this thread's panics recorded quietly (see [`guard`]); the caught panic, if any.
pub fn catch_quietly<T>(f: impl FnOnce() -> T) -> Result<T, PyErr> {
    install_hook();
    GUARDS.fetch_add(1, Ordering::SeqCst);
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    GUARDS.fetch_sub(1, Ordering::SeqCst);
    result.map_err(|_| {
        let message = PANIC.lock().unwrap_or_else(|e| e.into_inner()).take().unwrap_or_else(|| "a panic".into());
        InternalError::new_err(format!("internal error: {message} (please report)"))
    })
}

/// Runs an entry point: a panic in it becomes `lumos.InternalError`, never a backtrace.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_quietly(f).and_then(|r| r)
}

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
