//! Importers: foreign scene files turned into a lumos JSON scene value (exactly the docs/scene-format.md
//! schema), which then goes through the normal validation and build ([`crate::from_value`],
//! [`crate::build()`]). One module per format, chosen by file extension: `.xml` → Mitsuba 3
//! ([`mitsuba`]); `.gltf` and `.glb` → glTF 2.0 ([`crate::gltf::scene_json`]: the file's camera
//! and lights, and one `mesh` object naming the file, whose geometry and materials load as a
//! mesh file's). `lumos convert` writes the value out as a JSON file.
//!
//! ```no_run
//! let imported = lumos_scene::import::import(std::path::Path::new("cbox.xml")).unwrap().expect("an importable extension");
//! let desc = lumos_scene::from_value(imported.scene.clone()).map_err(|e| imported.locate(e)).unwrap();
//! ```

pub mod mitsuba;
pub mod xml;

use crate::error::{Result, SceneError};
use serde_json::Value;
use std::path::{Component, Path, PathBuf};

/// A foreign scene read into lumos's JSON schema.
///
/// A glTF file is its own mesh object (`objects[0].file`); what the importer read of it is kept
/// in `gltf`, so that building the scene does not read the file a second time.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The scene, a JSON value in the docs/scene-format.md schema.
    pub scene: Value,
    /// Directory that relative file names in `scene` (meshes, images) resolve against.
    pub base_dir: PathBuf,
    /// The file it was read from.
    pub source: Option<PathBuf>,
    /// Where parts of the value came from: a JSON path prefix (`objects[3]`, `camera`) and the
    /// 1-based line and column of the element in the source file.
    pub locations: Vec<(String, (usize, usize))>,
    /// What the conversion did approximately or added (for the user, e.g. on stderr).
    pub notes: Vec<String>,
    /// A glTF source as read: the file (as `objects[0].file` names it, from `base_dir`) and
    /// its contents.
    pub gltf: Option<(PathBuf, crate::gltf::GltfFile)>,
}

impl Imported {
    /// Places an error about the value (a JSON path) at the source element it came from: the
    /// longest recorded prefix of its path; the JSON path stays in the message.
    pub fn locate(&self, e: SceneError) -> SceneError {
        locate_at_origin(e, self.source.as_deref(), &self.locations)
    }
}

/// Places an error about an imported value at its source: `file` when it names none, and the
/// position of the longest prefix of its JSON path among `locations` (see [`Imported::locations`]).
pub fn locate_at_origin(mut e: SceneError, file: Option<&Path>, locations: &[(String, (usize, usize))]) -> SceneError {
    if e.file.is_none() {
        e.file = file.map(Path::to_path_buf);
    }
    if e.position.is_none() {
        let is_prefix = |p: &str| e.path == p || e.path.strip_prefix(p).is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['));
        e.position = locations.iter().filter(|(p, _)| is_prefix(p)).max_by_key(|(p, _)| p.len()).map(|(_, pos)| *pos);
    }
    e
}

/// True when `path` names a format an importer reads (by extension, case-insensitive).
pub fn is_importable(path: &Path) -> bool {
    matches!(extension(path).as_deref(), Some("xml" | "gltf" | "glb"))
}

fn extension(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

/// Reads `path` with the importer its extension names; `Ok(None)` for any other extension
/// (`.json` included: the caller reads those itself).
pub fn import(path: &Path) -> Result<Option<Imported>> {
    if !is_importable(path) {
        return Ok(None);
    }
    if matches!(extension(path).as_deref(), Some("gltf" | "glb")) {
        let file = crate::gltf::read(path, "").map_err(|e| e.locate_in(Some(path.to_path_buf()), None))?;
        let name = path.file_name().map_or_else(|| path.to_string_lossy().into_owned(), |n| n.to_string_lossy().into_owned());
        let mut notes = Vec::new();
        let scene = crate::gltf::scene_json(&file, &name, &mut notes);
        let base_dir = crate::base_dir(path);
        let gltf = Some((base_dir.join(&name), file));
        return Ok(Some(Imported { scene, base_dir, source: Some(path.to_path_buf()), locations: Vec::new(), notes, gltf }));
    }
    mitsuba::import(path, &crate::read_scene_text(path)?).map(Some)
}

/// Reads any supported scene file (`.json`, or a format an importer reads) as a validated lumos
/// JSON scene value whose file names (meshes, images) are relative to `out_dir`: what
/// `lumos convert` writes. Errors name the input file, line and column.
pub fn convert(input: &Path, out_dir: &Path) -> Result<Value> {
    let (mut value, base_dir) = match import(input)? {
        Some(imported) => {
            crate::from_value(imported.scene.clone()).map_err(|e| imported.locate(e))?;
            (imported.scene, imported.base_dir)
        }
        None => {
            if extension(input).as_deref() != Some("json") {
                return Err(SceneError { file: Some(input.to_path_buf()), position: None, path: String::new(), message: "unsupported scene format: expected .json, .xml (Mitsuba 3), .gltf or .glb (glTF 2.0)".into() });
            }
            let text = crate::read_scene_text(input)?;
            let value = crate::parse_json(&text, Some(input))?;
            crate::from_value(value.clone()).map_err(|e| e.locate_in(Some(input.to_path_buf()), Some(&text)))?;
            (value, crate::base_dir(input))
        }
    };
    rebase_files(&mut value, &base_dir, out_dir);
    Ok(value)
}

/// `path` made absolute and lexically normalised (`.` and `..` folded), without touching the
/// file system beyond the current directory.
fn absolute(path: &Path) -> PathBuf {
    let joined = if path.is_absolute() { path.to_path_buf() } else { std::env::current_dir().unwrap_or_default().join(path) };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// `target` relative to directory `dir` (both made absolute), or `target` absolute when they
/// share no root (another drive).
pub fn relative_to(target: &Path, dir: &Path) -> PathBuf {
    let (t, d) = (absolute(target), absolute(dir));
    let (tc, dc): (Vec<_>, Vec<_>) = (t.components().collect(), d.components().collect());
    let common = tc.iter().zip(&dc).take_while(|(a, b)| a == b).count();
    if common == 0 || !matches!(tc.first(), Some(Component::RootDir | Component::Prefix(_))) || tc.first() != dc.first() {
        return t;
    }
    let mut out = PathBuf::new();
    for _ in common..dc.len() {
        out.push("..");
    }
    for c in &tc[common..] {
        out.push(c.as_os_str());
    }
    if out.as_os_str().is_empty() {
        out.push(".");
    }
    out
}

/// Rewrites every file name in `scene` (mesh and measured-BRDF `file`s, texture and background
/// `image`s, photometric `profile`s other than `builtin:` ones), relative to `from_dir`, to be
/// relative to `to_dir` (absolute where it cannot be).
pub fn rebase_files(scene: &mut Value, from_dir: &Path, to_dir: &Path) {
    fn walk(v: &mut Value, key: Option<&str>, from: &Path, to: &Path) {
        match v {
            Value::String(s) if matches!(key, Some("file" | "image")) || (key == Some("profile") && !s.starts_with("builtin:")) => {
                let p = Path::new(s.as_str());
                let full = if p.is_absolute() { p.to_path_buf() } else { from.join(p) };
                *s = relative_to(&full, to).to_string_lossy().replace('\\', "/");
            }
            Value::Object(map) => {
                for (k, x) in map.iter_mut() {
                    walk(x, Some(k.as_str()), from, to);
                }
            }
            Value::Array(items) => {
                for x in items {
                    walk(x, None, from, to);
                }
            }
            _ => {}
        }
    }
    walk(scene, None, from_dir, to_dir);
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn relative_paths() {
        assert_eq!(relative_to(Path::new("/a/b/m.obj"), Path::new("/a/c")), PathBuf::from("../b/m.obj"));
        assert_eq!(relative_to(Path::new("/a/b/m.obj"), Path::new("/a/b")), PathBuf::from("m.obj"));
        assert_eq!(relative_to(Path::new("/a/./b/../m.obj"), Path::new("/a/x/y")), PathBuf::from("../../m.obj"));
    }

    #[test]
    fn only_file_names_are_rebased() {
        let mut v = json!({ "objects": [{ "shape": "mesh", "file": "m/a.obj", "name": "file" }], "background": { "image": "sky.exr" }, "materials": { "w": { "type": "diffuse", "reflectance": { "image": "t.png" } } } });
        rebase_files(&mut v, Path::new("/s/in"), Path::new("/s/out"));
        assert_eq!(v["objects"][0]["file"], "../in/m/a.obj");
        assert_eq!(v["objects"][0]["name"], "file");
        assert_eq!(v["background"]["image"], "../in/sky.exr");
        assert_eq!(v["materials"]["w"]["reflectance"]["image"], "../in/t.png");
    }
}
