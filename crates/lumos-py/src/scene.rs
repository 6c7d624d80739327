//! `NativeScene`: a built scene with the description it was built from.
//!
//! Loading converts the description (a dict) to JSON ([`crate::convert`]) and runs the loader of
//! scene files on it (`lumos_scene::prepare`); editing runs it again on the edited description
//! and builds the result into the scene already built (`Prepared::rebuild_into`), which keeps
//! the BVH unless the geometry changed. A failed edit leaves the scene as it was.

use crate::convert::{to_value, ImportedScene};
use crate::errors::{guard, scene_error};
use lumos_scene::obj::MeshCache;
use lumos_scene::{from_value, prepare, LoadedScene, Overrides, SceneDesc, SceneError};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// A built scene and the description it was built from.
#[pyclass(module = "lumos._lumos")]
pub struct NativeScene {
    /// The validated description (render settings are derived from it at each render).
    pub desc: SceneDesc,
    /// The built scene and its render settings.
    pub loaded: LoadedScene,
    /// Where mesh and environment files are looked up.
    pub base_dir: PathBuf,
    /// What errors call the scene: a file name, `<dict>`, `<built-in cornell-box>`.
    label: String,
    /// Mesh files read so far, so that edits don't read them again.
    cache: MeshCache,
    /// The description's identity in render ids (`lumos_scene::partial::scene_key`).
    pub scene_key: String,
}

/// Where the parts of an imported scene came from in its source file: (JSON path prefix,
/// (line, column)), as `Imported::locations` holds them.
type Origins = [(String, (usize, usize))];

/// A scene error from `label`'s description, located in `source` (the file's text) unless its
/// path is one of `unlocated` (values the caller replaced, which the text does not show); for an
/// imported file (no JSON text), at the element of `origins` its path came from.
fn located(e: SceneError, label: &str, source: Option<&str>, unlocated: &[String], origins: &Origins) -> SceneError {
    if !origins.is_empty() && !unlocated.contains(&e.path) {
        return lumos_scene::import::locate_at_origin(e, Some(Path::new(label)), origins);
    }
    let source = source.filter(|_| !unlocated.contains(&e.path));
    e.locate_in(Some(label.into()), source)
}

/// Converts, validates and collects a description: everything but building the BVH.
#[allow(clippy::too_many_arguments)]
fn prepare_desc(py: Python<'_>, desc: &Bound<'_, PyAny>, label: &str, base_dir: &Path, source: Option<&str>, unlocated: &[String], origins: &Origins, cache: &mut MeshCache) -> PyResult<(SceneDesc, lumos_scene::Prepared, String)> {
    let value = to_value(desc).map_err(|e| e.into_py_err(py, label))?;
    let key = lumos_scene::partial::scene_key(&value);
    let fail = |e: SceneError| scene_error(py, &located(e, label, source, unlocated, origins));
    let desc = from_value(value).map_err(fail)?;
    // Mesh files are read and transformed here: without the GIL.
    let prepared = py.detach(|| prepare(&desc, base_dir, &Overrides::default(), Some(cache))).map_err(fail)?;
    Ok((desc, prepared, key))
}

impl NativeScene {
    /// The scene's name in partial films: its file's stem, or its label.
    pub fn info_label(&self) -> String {
        // `<built-in cornell-box>` → cornell-box, `<dict>` → dict.
        let label = self.label.trim_start_matches('<').trim_start_matches("built-in ").trim_end_matches('>');
        Path::new(label).file_stem().map_or_else(|| label.to_string(), |s| s.to_string_lossy().into_owned())
    }
}

#[pymethods]
impl NativeScene {
    /// Loads a description (a dict in the JSON schema). `label` names the scene in errors,
    /// `base_dir` resolves relative file names, `source` is the JSON text the dict came from
    /// (errors are then located in it), except for the JSON paths in `unlocated`; `imported` is
    /// the importer's reading of a foreign file (from `import_scene`): errors are placed at its
    /// source elements, and what it read (a glTF file's meshes) is not read again.
    #[new]
    #[pyo3(signature = (desc, label, base_dir, source = None, unlocated = Vec::new(), imported = None))]
    fn new(py: Python<'_>, desc: &Bound<'_, PyAny>, label: String, base_dir: PathBuf, source: Option<String>, unlocated: Vec<String>, imported: Option<PyRef<'_, ImportedScene>>) -> PyResult<NativeScene> {
        guard(|| {
            let imported = imported.as_ref().map(|i| &i.imported);
            let origins = imported.map_or(&[][..], |i| &i.locations[..]);
            let mut cache = match imported {
                Some(i) => lumos_scene::imported_mesh_cache(i).map_err(|e| scene_error(py, &e))?,
                None => MeshCache::default(),
            };
            let (desc, prepared, scene_key) = prepare_desc(py, desc, &label, &base_dir, source.as_deref(), &unlocated, origins, &mut cache)?;
            let loaded = py.detach(|| prepared.build());
            Ok(NativeScene { desc, loaded, base_dir, label, cache, scene_key })
        })
    }

    /// Replaces the description with an edited one and rebuilds what it changed: the BVH only
    /// when the geometry changed. Returns True when the BVH was kept. On an error the scene is
    /// unchanged.
    fn update(slf: &Bound<'_, Self>, desc: &Bound<'_, PyAny>) -> PyResult<bool> {
        let py = slf.py();
        let mut this = slf.try_borrow_mut().map_err(|_| PyRuntimeError::new_err("this scene is rendering in another thread; edit it when the render has finished"))?;
        let this = &mut *this;
        guard(|| {
            let (desc, prepared, key) = prepare_desc(py, desc, &this.label, &this.base_dir, None, &[], &[], &mut this.cache)?;
            let loaded = &mut this.loaded;
            let kept = py.detach(|| prepared.rebuild_into(loaded));
            this.desc = desc;
            this.scene_key = key;
            Ok(kept)
        })
    }

    /// The JSON text of `lumos check --json` for this scene (lumos_scene::report::describe).
    fn describe(&self) -> String {
        lumos_scene::report::describe(&self.label, &self.loaded).to_string()
    }

    /// Facts about the built scene: film size, render settings, counts.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.loaded.config;
        let s = &self.loaded.scene;
        let d = PyDict::new(py);
        d.set_item("width", c.width)?;
        d.set_item("height", c.height)?;
        d.set_item("spp", c.spp)?;
        d.set_item("seed", c.seed)?;
        d.set_item("integrator", c.integrator.name())?;
        d.set_item("spectral", c.spectral)?;
        d.set_item("max_depth", c.max_depth)?;
        d.set_item("tonemap", c.tonemap.name())?;
        d.set_item("primitives", s.primitive_count())?;
        d.set_item("lights", s.lights.len())?;
        d.set_item("bvh_nodes", s.bvh_node_count())?;
        d.set_item("ambient", !s.ambient.is_black())?;
        d.set_item("label", &self.label)?;
        d.set_item("base_dir", &self.base_dir)?;
        Ok(d)
    }
}
