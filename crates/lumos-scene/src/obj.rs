//! Wavefront OBJ meshes through `tobj`: positions, normals, texture coordinates, polygons
//! triangulated, one mesh per object/group with its MTL material mapped to `phong`
//! (Ka → ka, Kd → kd, Ks → ks, Ns → shininess, Ke → emission; the full MTL `illum` table comes
//! with issue #7).

use crate::error::{Result, SceneError};
use crate::textures::ImageCache;
use lumos_core::bsdf::{Bsdf, Material, Phong};
use lumos_core::math::vec3;
use lumos_core::shape::Mesh;
use lumos_core::texture::Texture;
use lumos_core::Color;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// What [`load`] returns: each OBJ object/group as a mesh, with its MTL material if it has one.
pub type LoadedMeshes = Vec<(Mesh, Option<Material>)>;

/// Mesh files read before, kept so that a scene built again after a parameter edit does not
/// read and parse them again. A file whose size or modification time changed is read again.
/// It holds a copy of every mesh it loaded (untransformed), so it costs that memory; it also
/// holds the scene's decoded texture images ([`ImageCache`]).
#[derive(Default)]
pub struct MeshCache {
    files: HashMap<PathBuf, (Option<SystemTime>, u64, LoadedMeshes)>,
    /// Texture images decoded before.
    pub images: ImageCache,
}

impl MeshCache {
    /// [`load`], from the cache when `file` is unchanged since it was read.
    pub fn load(&mut self, file: &Path, json_path: &str) -> Result<LoadedMeshes> {
        let stamp = std::fs::metadata(file).ok().map(|m| (m.modified().ok(), m.len()));
        if let (Some((modified, len)), Some((m, l, meshes))) = (stamp, self.files.get(file)) {
            if (modified, len) == (*m, *l) {
                return Ok(meshes.clone());
            }
        }
        let meshes = load(file, json_path)?;
        if let Some((modified, len)) = stamp {
            self.files.insert(file.to_path_buf(), (modified, len, meshes.clone()));
        }
        Ok(meshes)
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

fn rgb(c: Option<[f32; 3]>, default: f32) -> Texture {
    Texture::Constant(c.map_or(Color::grey(default), Color::from_array))
}

fn mtl_material(m: &tobj::Material) -> Material {
    let ke = m.unknown_param.get("Ke").and_then(|s| {
        let v: Vec<f32> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        (v.len() == 3).then(|| Color::new(v[0], v[1], v[2]))
    });
    Material {
        bsdf: Bsdf::Phong(Phong {
            ka: rgb(m.ambient, 0.0),
            kd: rgb(m.diffuse, 0.5),
            ks: rgb(m.specular, 0.0),
            shininess: m.shininess.unwrap_or(1.0).max(0.0),
            kr: Texture::Constant(Color::BLACK),
            kt: Texture::Constant(Color::BLACK),
            ior: m.optical_density.unwrap_or(1.5),
            normalized: false,
        }),
        emission: ke.filter(|c| !c.is_black()).map(Texture::Constant),
        two_sided: false,
        normal_map: None,
    }
}

/// Loads `file`; `json_path` names the key in the scene for error messages.
pub fn load(file: &Path, json_path: &str) -> Result<LoadedMeshes> {
    if !file.is_file() {
        return Err(SceneError::at(json_path, format!("mesh file `{}` does not exist", file.display())));
    }
    match file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("obj") => {}
        Some("ply") | Some("gltf") | Some("glb") => return Err(SceneError::at(json_path, format!("`{}`: PLY and glTF meshes are not implemented yet (issue #7); use .obj", file.display()))),
        _ => return Err(SceneError::at(json_path, format!("`{}`: unsupported mesh format (expected .obj)", file.display()))),
    }
    let options = tobj::LoadOptions { single_index: true, triangulate: true, ignore_points: true, ignore_lines: true };
    let (models, materials) = tobj::load_obj(file, &options).map_err(|e| SceneError::at(json_path, format!("cannot load `{}`: {e}", file.display())))?;
    let materials = materials.unwrap_or_default();
    let mut out = Vec::new();
    for model in models {
        let m = &model.mesh;
        let nv = m.positions.len() / 3;
        if m.indices.is_empty() {
            continue;
        }
        if m.indices.iter().any(|&i| i as usize >= nv) {
            return Err(SceneError::at(json_path, format!("`{}`: object `{}` has a face index out of range", file.display(), model.name)));
        }
        let positions: Vec<_> = m.positions.chunks(3).map(|c| vec3(c[0], c[1], c[2])).collect();
        if positions.iter().any(|p| !p.is_finite()) {
            return Err(SceneError::at(json_path, format!("`{}`: object `{}` has a non-finite vertex", file.display(), model.name)));
        }
        let normals = if m.normals.len() == m.positions.len() { m.normals.chunks(3).map(|c| vec3(c[0], c[1], c[2])).collect() } else { Vec::new() };
        let uvs = if m.texcoords.len() == 2 * nv { m.texcoords.chunks(2).map(|c| [c[0], c[1]]).collect() } else { Vec::new() };
        let indices = m.indices.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        let own = m.material_id.and_then(|i| materials.get(i)).map(mtl_material);
        out.push((Mesh { positions, normals, uvs, indices }, own));
    }
    if out.is_empty() {
        return Err(SceneError::at(json_path, format!("`{}` contains no triangles", file.display())));
    }
    Ok(out)
}
