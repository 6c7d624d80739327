//! Mesh files: `{"shape": "mesh", "file": "bunny.ply"}`. Dispatches by extension to the Wavefront
//! OBJ + MTL loader ([`crate::obj`], through `tobj`) and the Stanford PLY loader ([`crate::ply`],
//! the header through `ply-rs-bw`) and glTF 2.0 ([`crate::gltf`]: every mesh instance of the
//! file's scene, with its materials). Formats and the MTL → lumos material mapping:
//! docs/mesh-formats.md; glTF: docs/gltf.md.
//!
//! Errors name the key of the scene (`objects[2].file`) and, in their message, the mesh file and
//! where in it: `bunny.obj:12:7` for text, the element and byte offset for binary PLY.

use crate::error::{Result, SceneError};
use crate::textures::{stamp, ImageCache, Stamp};
use lumos_core::bsdf::Material;
use lumos_core::shape::Mesh;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What [`load`] returns: each OBJ object/group (or the one PLY mesh) as a mesh, with the file's
/// own material if it has one.
pub type LoadedMeshes = Vec<(Mesh, Option<Material>)>;

/// Loads `file` by its extension (`.obj`, `.ply`, `.gltf`, `.glb`); `json_path` names the key in
/// the scene for error messages; texture images the file's materials use are decoded through
/// `images`.
pub fn load(file: &Path, json_path: &str, images: &mut ImageCache) -> Result<LoadedMeshes> {
    if !file.is_file() {
        return Err(SceneError::at(
            json_path,
            format!("mesh file `{}` does not exist", file.display()),
        ));
    }
    match file
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("obj") => crate::obj::load(file, json_path, images),
        Some("ply") => crate::ply::load(file, json_path).map(|mesh| vec![(mesh, None)]),
        Some("gltf") | Some("glb") => crate::gltf::load_meshes(file, json_path, images),
        _ => Err(SceneError::at(
            json_path,
            format!(
                "`{}`: unsupported mesh format (expected .obj, .ply, .gltf or .glb)",
                file.display()
            ),
        )),
    }
}

/// Checks what every loader promises: finite positions, indices in range, normals and texture
/// coordinates either absent or one per vertex. `what(i)` names triangle `i` for messages.
pub(crate) fn check_mesh(
    mesh: &Mesh,
    file: &Path,
    what: &dyn Fn(usize) -> String,
) -> std::result::Result<(), String> {
    let nv = mesh.positions.len();
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(format!(
            "{}: vertex {i} is not finite ({:?})",
            file.display(),
            mesh.positions[i]
        ));
    }
    if let Some(t) = mesh
        .indices
        .iter()
        .position(|t| t.iter().any(|&k| k as usize >= nv))
    {
        return Err(format!(
            "{}: {}: index out of range {:?} (the mesh has {nv} vertices)",
            file.display(),
            what(t),
            mesh.indices[t]
        ));
    }
    debug_assert!(mesh.normals.is_empty() || mesh.normals.len() == nv);
    debug_assert!(mesh.uvs.is_empty() || mesh.uvs.len() == nv);
    Ok(())
}

/// Mesh files read before, kept so that a scene built again after a parameter edit does not
/// read and parse them again. A file whose size or modification time changed is read again.
/// It holds a copy of every mesh it loaded (untransformed), so it costs that memory; it also
/// holds the scene's decoded texture images ([`ImageCache`]).
#[derive(Default)]
pub struct MeshCache {
    files: HashMap<PathBuf, (Stamp, LoadedMeshes)>,
    /// Texture images decoded before.
    pub images: ImageCache,
}

impl MeshCache {
    /// [`load`], from the cache when `file` is unchanged since it was read.
    pub fn load(&mut self, file: &Path, json_path: &str) -> Result<LoadedMeshes> {
        let stamp = stamp(file);
        if let (Some(now), Some((then, meshes))) = (stamp, self.files.get(file)) {
            if now == *then {
                return Ok(meshes.clone());
            }
        }
        let meshes = load(file, json_path, &mut self.images)?;
        if let Some(now) = stamp {
            self.files.insert(file.to_path_buf(), (now, meshes.clone()));
        }
        Ok(meshes)
    }

    /// Holds `meshes` as `file`'s (read elsewhere, e.g. by an importer), stamped with the file's
    /// current size and modification time.
    pub fn insert(&mut self, file: &Path, meshes: LoadedMeshes) {
        if let Some(now) = stamp(file) {
            self.files.insert(file.to_path_buf(), (now, meshes));
        }
    }

    /// Number of files held.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// True when no file is held.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
}
