//! The scene the studio has open: its description (the JSON the page edits and saves), the
//! scene built from it, and where its parts came from.
//!
//! Opening reads the scene as `lumos render` does (built-in names, JSON, Mitsuba XML, glTF; OBJ
//! and PLY files become a scene of one mesh with a camera and a light fitted to it), with the
//! same located errors. Editing prepares the edited description again and builds it into the
//! scene already built, keeping the BVH when the geometry is unchanged (the edit path of the
//! Python package). A failed open or edit leaves the session as it was.

use lumos_scene::mesh_io::MeshCache;
use lumos_scene::{builtin, from_value, prepare, LoadedScene, Origins, Overrides, Prepared, SceneError};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use crate::lock;
use std::sync::Mutex;

/// An open scene.
pub struct Session {
    /// What the page calls the scene: a file name or `<built-in NAME>`.
    pub label: String,
    /// The description (docs/scene-format.md), as the page edits and saves it.
    pub desc: Value,
    /// The folder whose files `/files/` serves (the scene file's); `None` for a built-in.
    pub folder: Option<PathBuf>,
    /// Where relative file names in `desc` resolve.
    pub base_dir: PathBuf,
    /// The built scene and its render settings.
    pub loaded: LoadedScene,
    /// Where its parts came from in `desc`.
    pub origins: Origins,
    /// Mesh files read so far (edits do not read them again); behind its own lock, so that an
    /// edit is validated while a render still reads the scene.
    cache: Mutex<MeshCache>,
}

/// An edit validated and prepared, ready to be built into the session.
pub struct Edit {
    desc: Value,
    prepared: Prepared,
}

/// Film size of a scene made around a lone mesh file.
const MESH_FILM: (u32, u32) = (640, 480);

impl Session {
    /// A built-in scene by name.
    pub fn builtin(name: &str) -> Result<Session, SceneError> {
        let source = builtin::get(name).ok_or_else(|| SceneError::at("", format!("`{name}` is not a built-in scene (see `lumos scenes`)")))?;
        let label = format!("<built-in {name}>");
        Session::from_json_text(source, &label, Path::new("."), None)
    }

    /// A scene file of any format lumos reads (by extension).
    pub fn file(path: &Path) -> Result<Session, SceneError> {
        let label = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
        let base_dir = path.parent().filter(|p| !p.as_os_str().is_empty()).map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
        let located = |e: SceneError| if e.file.is_none() { SceneError { file: Some(path.to_path_buf()), ..e } } else { e };
        match ext.as_str() {
            "obj" | "ply" => Session::around_mesh(path, &label, &base_dir),
            _ => match lumos_scene::import::import(path).map_err(located)? {
                Some(imported) => {
                    let mut cache = lumos_scene::imported_mesh_cache(&imported)?;
                    let desc = imported.scene.clone();
                    let parsed = from_value(desc.clone()).map_err(|e| imported.locate(e))?;
                    let prepared = prepare(&parsed, &imported.base_dir, &Overrides::default(), Some(&mut cache)).map_err(|e| imported.locate(e))?;
                    let mut session = Session::built(label, desc, Some(base_dir), imported.base_dir.clone(), prepared, cache);
                    session.loaded.notes.extend(imported.notes.iter().cloned());
                    Ok(session)
                }
                None => {
                    let text = std::fs::read_to_string(path).map_err(|e| SceneError { file: Some(path.to_path_buf()), position: None, path: String::new(), message: format!("cannot read the scene file: {e}") })?;
                    Session::from_json_text(&text, &label, &base_dir, Some(path))
                }
            },
        }
    }

    /// A session of a prepared description (the BVH built here).
    fn built(label: String, desc: Value, folder: Option<PathBuf>, base_dir: PathBuf, prepared: Prepared, cache: MeshCache) -> Session {
        let origins = prepared.origins.clone();
        Session { label, desc, folder, base_dir, loaded: prepared.build(), origins, cache: Mutex::new(cache) }
    }

    /// A scene from JSON text; errors are located in it (`file`, or `label` for a built-in):
    /// syntax at its line and column, the rest at the JSON path found in the text.
    fn from_json_text(text: &str, label: &str, base_dir: &Path, file: Option<&Path>) -> Result<Session, SceneError> {
        let name = file.map_or_else(|| PathBuf::from(label), Path::to_path_buf);
        let located = |e: SceneError| e.locate_in(Some(name.clone()), Some(text));
        let desc = lumos_scene::parse_json(text, Some(&name))?;
        let parsed = from_value(desc.clone()).map_err(located)?;
        let mut cache = MeshCache::default();
        let prepared = prepare(&parsed, base_dir, &Overrides::default(), Some(&mut cache)).map_err(located)?;
        Ok(Session::built(label.to_string(), desc, file.map(|_| base_dir.to_path_buf()), base_dir.to_path_buf(), prepared, cache))
    }

    /// A scene of one mesh file (its own materials, or a grey Phong), seen from the front of
    /// its bounding sphere, lit by a point light above the camera and an ambient light.
    fn around_mesh(path: &Path, label: &str, base_dir: &Path) -> Result<Session, SceneError> {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let mut desc = json!({
            "film": {"width": MESH_FILM.0, "height": MESH_FILM.1},
            "camera": {"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40},
            "render": {"integrator": "local", "spp": 16},
            "objects": [{"shape": "mesh", "file": name}],
        });
        let mut cache = MeshCache::default();
        let located = |e: SceneError| if e.file.is_none() { SceneError { file: Some(path.to_path_buf()), ..e } } else { e };
        // The mesh's bounds from a first preparation (no BVH built for it).
        let (c, r) = prepare(&from_value(desc.clone())?, base_dir, &Overrides::default(), Some(&mut cache)).map_err(located)?.bounding_sphere();
        let r = if r > 0.0 && r.is_finite() { f64::from(r) } else { 1.0 };
        let (cx, cy, cz) = (f64::from(c.x), f64::from(c.y), f64::from(c.z));
        // fov 40°: the sphere fills the height from 1/sin(20°) ≈ 2.9 radii away.
        let eye = [cx, cy + 0.3 * r, cz + 3.2 * r];
        desc["camera"] = json!({"type": "perspective", "position": eye, "look_at": [cx, cy, cz], "fov": 40});
        desc["lights"] = json!([
            {"type": "point", "position": [cx + 1.5 * r, cy + 2.5 * r, cz + 2.5 * r], "intensity": 2.0 * r * r * 10.0},
            {"type": "ambient", "intensity": 0.05},
        ]);
        let prepared = prepare(&from_value(desc.clone())?, base_dir, &Overrides::default(), Some(&mut cache)).map_err(located)?;
        Ok(Session::built(label.to_string(), desc, Some(base_dir.to_path_buf()), base_dir.to_path_buf(), prepared, cache))
    }

    /// Validates and prepares an edited description (meshes read through the cache) without
    /// changing the session: an error (a JSON path and what was expected) leaves everything,
    /// a running render included, as it was.
    pub fn prepare_edit(&self, desc: Value) -> Result<Edit, SceneError> {
        let parsed = from_value(desc.clone())?;
        let mut cache = lock(&self.cache);
        let prepared = prepare(&parsed, &self.base_dir, &Overrides::default(), Some(&mut cache))?;
        Ok(Edit { desc, prepared })
    }

    /// Builds a prepared edit into the scene, keeping the BVH when the geometry is unchanged
    /// (returns whether it was kept).
    pub fn apply(&mut self, edit: Edit) -> bool {
        self.origins = edit.prepared.origins.clone();
        let kept = edit.prepared.rebuild_into(&mut self.loaded);
        self.desc = edit.desc;
        kept
    }
}
