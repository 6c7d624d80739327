//! lumos-scene: the JSON scene format of docs/scene-format.md — its data model ([`desc`]), validation and
//! building into a [`lumos_core::scene::Scene`] ([`build`]), mesh loading ([`mesh_io`]: [`obj`] with
//! [`mtl`], [`ply`], [`gltf`]), measured BRDF files ([`merl`]), the built-in scenes ([`builtin`]), image files ([`image_io`]), image
//! textures ([`textures`]) and importers of other scene formats ([`import`]: Mitsuba 3 XML, glTF).
//! Every error names where it happened:
//! `file:line:column`, the JSON path, and what was expected ([`SceneError`]).

pub mod build;
pub mod fuzzing;
pub mod builtin;
pub mod desc;
mod error;
pub mod image_io;
pub mod gltf;
pub mod import;
pub mod locate;
pub mod memory;
pub mod merl;
pub mod mesh_io;
pub mod mtl;
pub mod obj;
pub mod partial;
pub mod textures;
pub mod ply;
pub mod photometric;
pub mod polar_plot;
pub mod report;
pub mod sensor;

pub use build::{build, prepare, LoadedScene, Origins, Overrides, Prepared, RenderConfig};
pub use desc::SceneDesc;
pub use error::{panic_line, Result, SceneError};

use mesh_io::MeshCache;
use std::path::{Path, PathBuf};

/// Parses a scene from JSON text (syntax errors carry line and column; schema errors a JSON
/// path, located back in `source`).
pub fn parse(source: &str, file: Option<&Path>) -> Result<SceneDesc> {
    from_value(parse_json(source, file)?).map_err(|e| e.locate_in(file.map(Path::to_path_buf), Some(source)))
}

/// JSON text as a value; a syntax error carries its line and column.
pub fn parse_json(source: &str, file: Option<&Path>) -> Result<serde_json::Value> {
    serde_json::from_str(source).map_err(|e| SceneError {
        file: file.map(Path::to_path_buf),
        position: Some((e.line(), e.column())),
        path: String::new(),
        message: format!("invalid JSON: {}", strip_position(&e.to_string())),
    })
}

/// The text of scene file `path`; an error names the file.
pub(crate) fn read_scene_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| SceneError { file: Some(path.to_path_buf()), position: None, path: String::new(), message: format!("cannot read the scene file: {e}") })
}

/// The directory the relative file names of the file at `path` resolve against.
pub(crate) fn base_dir(path: &Path) -> PathBuf {
    path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Reads a scene description from a JSON value (e.g. a Python dict).
pub fn from_value(value: serde_json::Value) -> Result<SceneDesc> {
    serde_path_to_error::deserialize::<_, SceneDesc>(value).map_err(|e| {
        let (path, message) = desc::join_nested(&e.path().to_string(), &e.inner().to_string());
        SceneError::at(path, message)
    })
}

fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

/// Loads and builds a scene file: JSON, or any format an importer reads (by extension: `.xml` is
/// Mitsuba 3), whose errors name the source file, line and column.
pub fn load_file(path: &Path, overrides: &Overrides) -> Result<LoadedScene> {
    if let Some(imported) = import::import(path)? {
        return load_imported(&imported, overrides);
    }
    let source = read_scene_text(path)?;
    load_str(&source, Some(path), &base_dir(path), overrides)
}

/// Parses and builds a scene from JSON text; mesh files resolve against `base_dir`.
pub fn load_str(source: &str, file: Option<&Path>, base_dir: &Path, overrides: &Overrides) -> Result<LoadedScene> {
    let desc = parse(source, file)?;
    build(&desc, base_dir, overrides).map_err(|e| e.locate_in(file.map(Path::to_path_buf), Some(source)))
}

/// Validates and builds an imported scene; errors are placed at the source element the failing
/// part came from ([`import::Imported::locate`]).
pub fn load_imported(imported: &import::Imported, overrides: &Overrides) -> Result<LoadedScene> {
    let desc = from_value(imported.scene.clone()).map_err(|e| imported.locate(e))?;
    let mut cache = imported_mesh_cache(imported)?;
    let mut loaded = prepare(&desc, &imported.base_dir, overrides, Some(&mut cache)).map(Prepared::build).map_err(|e| imported.locate(e))?;
    loaded.notes.extend(imported.notes.iter().cloned());
    Ok(loaded)
}

/// A mesh cache holding what the importer already read (a glTF file's meshes, as
/// `objects[0].file` names it), so that building the imported scene reads no file twice;
/// empty for other imports. Errors are placed at the source element.
pub fn imported_mesh_cache(imported: &import::Imported) -> Result<MeshCache> {
    let mut cache = MeshCache::default();
    if let Some((file, gltf)) = &imported.gltf {
        let meshes = gltf::meshes_of(gltf, file, "objects[0].file", &mut cache.images).map_err(|e| imported.locate(e))?;
        cache.insert(file, meshes);
    }
    Ok(cache)
}
