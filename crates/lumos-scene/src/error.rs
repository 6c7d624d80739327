//! Scene errors: what was wrong, and where — file, line:column and JSON path.

use crate::locate::{locate, locate_key, parse_path};
use std::fmt;
use std::path::PathBuf;

/// A scene that cannot be loaded. Displays as `file:line:column: path: message`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError {
    /// The scene file, when the scene came from one.
    pub file: Option<PathBuf>,
    /// 1-based line and column in the file.
    pub position: Option<(usize, usize)>,
    /// JSON path of the offending value, e.g. `objects[3].radius` (empty for the whole file).
    pub path: String,
    /// What was expected, and what was found.
    pub message: String,
}

impl std::error::Error for SceneError {}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}", file.display())?;
            if let Some((l, c)) = self.position {
                write!(f, ":{l}:{c}")?;
            }
            write!(f, ": ")?;
        }
        if !self.path.is_empty() {
            write!(f, "{}: ", self.path)?;
        }
        write!(f, "{}", self.message)
    }
}

impl SceneError {
    /// An error at a JSON path, not yet located in a file.
    pub fn at(path: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError { file: None, position: None, path: path.into(), message: message.into() }
    }

    /// Adds the file name and, from its source text, the line and column of the path.
    pub fn locate_in(mut self, file: Option<PathBuf>, source: Option<&str>) -> SceneError {
        if self.file.is_none() {
            self.file = file;
        }
        if let (None, Some(src)) = (self.position, source) {
            let segments = parse_path(&self.path);
            // Unknown keys are best shown at the key itself.
            self.position = if self.message.starts_with("unknown field") {
                let key = self.message.split('`').nth(1).map(str::to_string);
                key.and_then(|k| {
                    let mut with_key = segments.clone();
                    with_key.push(crate::locate::PathSegment::Key(k));
                    locate_key(src, &with_key)
                })
                .or_else(|| locate(src, &segments))
            } else {
                locate(src, &segments)
            };
        }
        self
    }
}

/// Shorthand result type.
pub type Result<T> = std::result::Result<T, SceneError>;

/// A panic as one line for a report: its message and, where known, its place
/// (`message at file:line`). The CLI and the Python module print or raise it from their panic
/// hooks.
pub fn panic_line(payload: &(dyn std::any::Any + Send), location: Option<&std::panic::Location<'_>>) -> String {
    let message = payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned()).unwrap_or_else(|| "a panic".into());
    match location {
        Some(l) => format!("{message} at {}:{}", l.file(), l.line()),
        None => message,
    }
}
