//! Wavefront OBJ meshes through `tobj` (format: Wavefront "Advanced Visualizer" manual, appendix
//! B1, as kept at paulbourke.net/dataformats/obj/): positions, normals (interpolated: smooth
//! shading; flat where a face has none), texture coordinates, polygons fan-triangulated, one
//! mesh per object/group and `usemtl` material, MTL materials mapped by [`crate::mtl`].
//!
//! `{"shape": "mesh", "file": "teapot.obj"}` uses the file's own materials; with `"material"`
//! the scene's material replaces them. `tobj` reports no positions, so the loader finds them
//! itself: a face with fewer than three vertices is refused while reading, and when `tobj` fails
//! (or yields a non-finite vertex) a second pass over the text names the line and column.

use crate::error::{Result, SceneError};
use crate::mesh_io::check_mesh;
use crate::mtl::Mtl;
use crate::textures::ImageCache;
use lumos_core::bsdf::Material;
use lumos_core::math::vec3;
use lumos_core::shape::Mesh;
use std::cell::RefCell;
use std::path::{Path, PathBuf};

pub use crate::mesh_io::{LoadedMeshes, MeshCache};

/// A position in a text file (1-based line and column) with what is wrong there.
type Located = (usize, usize, String);

/// A material library as read: its path and its text (`None` when it could not be read).
type Library = (PathBuf, Option<String>);

/// Loads an OBJ file and its MTL libraries; `json_path` names the key in the scene for errors.
pub fn load(file: &Path, json_path: &str, images: &mut ImageCache) -> Result<LoadedMeshes> {
    let name = file.display();
    let fail = |m: String| SceneError::at(json_path, m);
    let at = |(line, column, m): Located| fail(format!("{name}:{line}:{column}: {m}"));
    let text = std::fs::read(file).map_err(|e| fail(format!("cannot read `{name}`: {e}")))?;
    short_faces(&text).map_err(at)?;

    // Parse with tobj, keeping each material library's text for messages.
    let dir = file.parent().unwrap_or(Path::new("."));
    let libraries = RefCell::new(Vec::<Library>::new());
    let loader = |p: &Path| {
        let path = dir.join(p);
        let text = std::fs::read_to_string(&path).ok();
        let result = text
            .as_deref()
            .map_or(Err(tobj::LoadError::OpenFileFailed), |t| {
                // tobj panics on some malformed statements (a colour of two numbers), so they
                // are found first (and located below); lines go to it without leading
                // whitespace, which it slices by byte offsets from the line start.
                if locate_mtl_error(t).is_some() {
                    return Err(tobj::LoadError::MaterialParseError);
                }
                let text = t.lines().map(str::trim_start).collect::<Vec<_>>().join("\n");
                tobj::load_mtl_buf(&mut text.as_bytes())
            });
        libraries.borrow_mut().push((path, text));
        result
    };
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let parsed = tobj::load_obj_buf(&mut &text[..], &options, loader);
    let libraries = libraries.into_inner();
    let (models, materials) = parsed
        .map_err(|e| locate_obj_error(&text).map_or_else(|| fail(format!("{name}: {e}")), at))?;
    let materials = match materials {
        Ok(m) => m,
        Err(e) => match libraries.iter().find(|(_, t)| t.is_none()) {
            Some((missing, _)) => {
                eprintln!("warning: {name}: cannot read its material library `{}`; its meshes take the scene's `material` or the default", missing.display());
                Vec::new()
            }
            None => {
                let located = libraries.iter().find_map(|(p, t)| {
                    locate_mtl_error(t.as_deref()?)
                        .map(|(l, c, m)| format!("{}:{l}:{c}: {m}", p.display()))
                });
                return Err(fail(
                    located.unwrap_or_else(|| format!("{name}: its material library: {e}")),
                ));
            }
        },
    };
    let materials = materials
        .iter()
        .map(|m| own_material(m, &libraries, dir, images))
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(fail)?;

    // One mesh per object/group and material.
    let mut out = Vec::new();
    for model in models {
        let m = &model.mesh;
        if m.indices.is_empty() {
            continue;
        }
        let nv = m.positions.len() / 3;
        let positions = m
            .positions
            .chunks_exact(3)
            .map(|c| vec3(c[0], c[1], c[2]))
            .collect();
        let normals = if m.normals.len() == m.positions.len() {
            m.normals
                .chunks_exact(3)
                .map(|c| vec3(c[0], c[1], c[2]))
                .collect()
        } else {
            Vec::new()
        };
        let uvs = if m.texcoords.len() == 2 * nv {
            m.texcoords.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
        } else {
            Vec::new()
        };
        let indices = m
            .indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let mesh = Mesh {
            positions,
            normals,
            uvs,
            indices,
        };
        check_mesh(&mesh, file, &|t| {
            format!("object `{}`, triangle {t}", model.name)
        })
        .map_err(|e| locate_obj_error(&text).map_or_else(|| fail(e), at))?;
        out.push((mesh, m.material_id.and_then(|i| materials.get(i).cloned())));
    }
    if out.is_empty() {
        return Err(fail(format!("`{name}` contains no triangles")));
    }
    Ok(out)
}

/// Maps one MTL material, naming its library, line and statement when a value is wrong.
fn own_material(
    m: &tobj::Material,
    libraries: &[Library],
    obj_dir: &Path,
    images: &mut ImageCache,
) -> std::result::Result<Material, String> {
    // The library that defines it (the last one does when several do, as in tobj).
    let source = libraries
        .iter()
        .rev()
        .find_map(|(p, t)| Some((p, t.as_deref()?, newmtl_line(t.as_deref()?, &m.name)?)));
    let dir = source.and_then(|(p, _, _)| p.parent()).unwrap_or(obj_dir);
    let mtl = Mtl::from_tobj(m, dir)
        .map_err(|e| match source {
            Some((path, text, start)) => {
                let line = statement_line(text, start, e.key).unwrap_or(start);
                format!(
                    "{}:{line}: material `{}`: `{}`: {}",
                    path.display(),
                    m.name,
                    e.key,
                    e.message
                )
            }
            None => format!("material `{}`: `{}`: {}", m.name, e.key, e.message),
        })?;
    mtl.material(images).map_err(|e| format!("material `{}`: {e}", m.name))
}

/// The 1-based line of `newmtl name`.
fn newmtl_line(text: &str, name: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            l.trim()
                .strip_prefix("newmtl")
                .is_some_and(|rest| rest.trim() == name)
        })
        .map(|i| i + 1)
}

/// The line of the last `key` statement in the material that starts at line `start`.
fn statement_line(text: &str, start: usize, key: &str) -> Option<usize> {
    let block = text
        .lines()
        .enumerate()
        .skip(start)
        .take_while(|(_, l)| l.split_whitespace().next() != Some("newmtl"));
    block
        .filter(|(_, l)| l.split_whitespace().next() == Some(key))
        .map(|(i, _)| i + 1)
        .last()
}

/// Whitespace-separated words of `line` with their 1-based byte columns.
fn words(line: &str) -> impl Iterator<Item = (usize, &str)> {
    line.split_whitespace()
        .map(move |w| (w.as_ptr() as usize - line.as_ptr() as usize + 1, w))
}

/// The check made on every load, before tobj reads the file: a face needs three vertices (tobj
/// would drop it silently), and a face index that could take tobj's own range check past
/// `usize` (a negative index, or one of 19 digits or more: tobj computes `count + index` and
/// `index * 3` unchecked) must name an element defined before it. Indices of other forms are
/// left to tobj, which refuses those out of range (and [`locate_obj_error`] places them), so
/// the common file costs one byte scan of its faces.
fn short_faces(text: &[u8]) -> std::result::Result<(), Located> {
    let (mut nv, mut nvt, mut nvn) = (0usize, 0usize, 0usize);
    for (i, raw) in text.split(|&b| b == b'\n').enumerate() {
        let start = raw.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(raw.len());
        let line = &raw[start..];
        let ws = |b: &u8| b.is_ascii_whitespace();
        match line {
            [b'v', w, ..] if ws(w) => nv += 1,
            [b'v', b't', w, ..] if ws(w) => nvt += 1,
            [b'v', b'n', w, ..] if ws(w) => nvn += 1,
            [b'f', w, ..] if ws(w) => {
                // The face's words (up to a comment), and whether an index is negative or 19
                // digits long (only a word that long can hold one).
                let body = line[1..].split(|&b| b == b'#').next().unwrap_or_default();
                let (mut n, mut risky) = (0usize, body.contains(&b'-'));
                for word in body.split(u8::is_ascii_whitespace).filter(|w| !w.is_empty()) {
                    n += 1;
                    risky |= word.len() >= 19 && word.split(|&b| b == b'/').any(|c| c.len() >= 19);
                }
                if n < 3 {
                    return Err((i + 1, 1, format!("a face needs at least 3 vertices, found {n}")));
                }
                if risky {
                    if let Some((column, message)) = std::str::from_utf8(raw).ok().and_then(|l| face_error(l, [nv, nvt, nvn])) {
                        return Err((i + 1, column, message));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// The first index of face statement `line` that names no element defined so far (`counts`:
/// vertices, texture coordinates, normals), with its column.
fn face_error(line: &str, counts: [usize; 3]) -> Option<(usize, String)> {
    for (column, w) in words(line).skip(1).take_while(|(_, w)| !w.starts_with('#')) {
        let kinds = [("vertex", "vertices"), ("texture coordinate", "texture coordinates"), ("normal", "normals")];
        for (k, (part, (n, (what, plural)))) in w.split('/').zip(counts.into_iter().zip(kinds)).enumerate() {
            if part.is_empty() && k > 0 {
                continue;
            }
            let in_range = part.parse::<i64>().is_ok_and(|x| x != 0 && x.unsigned_abs() as usize <= n);
            if !in_range {
                return Some((column, format!("face {what} index `{part}` is out of range (expected 1..={n} or -{n}..=-1: {n} {plural} so far)")));
            }
        }
    }
    None
}

/// The first `count` numbers after the keyword; `finite` refuses NaN and infinities.
fn numbers(
    line: &str,
    count: usize,
    what: &str,
    finite: bool,
) -> std::result::Result<(), (usize, String)> {
    let mut found = 0;
    for (column, w) in words(line).skip(1).take(count) {
        match w.parse::<f32>() {
            Ok(x) if finite && !x.is_finite() => {
                return Err((column, format!("{what}: `{w}` is not a finite number")))
            }
            Ok(_) => found += 1,
            Err(_) => return Err((column, format!("{what}: expected a number, found `{w}`"))),
        }
    }
    if found < count {
        return Err((
            line.trim_end().len() + 1,
            format!("{what}: expected {count} numbers, found {found}"),
        ));
    }
    Ok(())
}

/// The first malformed statement of an OBJ file, for when `tobj` failed without saying where.
fn locate_obj_error(text: &[u8]) -> Option<Located> {
    let (mut nv, mut nvt, mut nvn) = (0usize, 0usize, 0usize);
    for (i, raw) in text.split(|&b| b == b'\n').enumerate() {
        let Ok(line) = std::str::from_utf8(raw) else {
            return Some((i + 1, 1, "the line is not UTF-8 text".into()));
        };
        let located = |(column, m): (usize, String)| Some((i + 1, column, m));
        match line.split_whitespace().next() {
            Some("v") => {
                if let Err(e) = numbers(line, 3, "vertex", true) {
                    return located(e);
                };
                nv += 1;
            }
            Some("vt") => {
                if let Err(e) = numbers(line, 2, "texture coordinate", true) {
                    return located(e);
                };
                nvt += 1;
            }
            Some("vn") => {
                if let Err(e) = numbers(line, 3, "normal", true) {
                    return located(e);
                };
                nvn += 1;
            }
            Some("f") => {
                if let Some(e) = face_error(line, [nv, nvt, nvn]) {
                    return located(e);
                }
            }
            _ => {}
        }
    }
    None
}

/// The first malformed statement of an MTL file.
fn locate_mtl_error(text: &str) -> Option<Located> {
    for (i, line) in text.lines().enumerate() {
        let located = |(column, m): (usize, String)| Some((i + 1, column, m));
        let Some(key) = line.split_whitespace().next() else {
            continue;
        };
        match key {
            "Ka" | "Kd" | "Ks" | "Ke" | "Ns" | "Ni" | "d" => {
                if let Err(e) = numbers(line, if key.starts_with('K') { 3 } else { 1 }, key, false)
                {
                    return located(e);
                }
            }
            "illum"
                if words(line)
                    .nth(1)
                    .is_none_or(|(_, w)| w.parse::<u8>().is_err()) =>
            {
                return Some((
                    i + 1,
                    key.len() + 1,
                    "illum: expected an illumination model 0–10".into(),
                ));
            }
            "newmtl" | "map_Ka" | "map_Kd" | "map_Ks" | "map_Bump" | "map_bump" | "bump"
            | "map_Ns" | "map_d"
                if words(line).nth(1).is_none() =>
            {
                return Some((i + 1, key.len() + 1, format!("{key}: expected a name")));
            }
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_are_located_at_line_and_column() {
        let cases: [(&str, (usize, usize)); 6] = [
            ("v 0 0 0\nv 1 0 zero\n", (2, 7)),
            ("v 0 0 0\nv 1 0\n", (2, 6)),
            ("v 0 0 0\nv 1 0 0\nv nan 0 0\n", (3, 3)),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", (4, 7)),
            ("v 0 0 0\nvt 0 0\nf 1/2 1/1 1/1\n", (3, 3)),
            ("v 0 0 0\nf -2 1 1\n", (2, 3)),
        ];
        for (text, (line, column)) in cases {
            let (l, c, m) =
                locate_obj_error(text.as_bytes()).unwrap_or_else(|| panic!("{text:?} passed"));
            assert_eq!((l, c), (line, column), "{text:?}: {m}");
        }
        assert_eq!(
            locate_obj_error(
                b"v 0 0 0\nvt 0 0\nvn 0 0 1\nv 1 0 0\nv 0 1 0\nf 1/1/1 -1 2//1\n# f x\n"
            ),
            None
        );
        assert_eq!(short_faces(b"v 0 0 0\nf 1 2 # three\n").unwrap_err().0, 2);
        assert_eq!(
            locate_mtl_error("newmtl a\nKd 1 x 1\n").map(|(l, c, _)| (l, c)),
            Some((2, 6))
        );
        assert_eq!(
            locate_mtl_error("newmtl a\nillum two\n").map(|(l, _, _)| l),
            Some(2)
        );
    }

    #[test]
    fn statements_are_found_in_their_material() {
        let text = "newmtl a\nillum 2\nnewmtl b\nKd 1 1 1\nillum 3\nillum 12\nnewmtl c\nillum 1\n";
        let start = newmtl_line(text, "b").unwrap();
        assert_eq!(
            (
                start,
                statement_line(text, start, "illum"),
                statement_line(text, start, "Ks")
            ),
            (3, Some(6), None)
        );
    }
}
