//! PLY files (docs/mesh-formats.md): the same mesh written as ASCII, binary little endian and
//! binary big endian (with the property names and types varied) loads identically and renders
//! identically; polygons fan-triangulate; broken files give errors that say where.

mod common;

use common::render_loaded;
use lumos_core::math::vec3;
use lumos_scene::{load_str, mesh_io, Overrides};
use serde_json::json;
use std::path::PathBuf;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lumos-ply-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 3×3 grid of vertices over [-1, 1]² in y = bump, faces: two quads, one pentagon-free
/// triangle pair and a pentagon, with normals and texture coordinates.
struct Grid {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    faces: Vec<Vec<u32>>,
}

fn grid() -> Grid {
    let mut g = Grid { positions: Vec::new(), normals: Vec::new(), uvs: Vec::new(), faces: Vec::new() };
    for j in 0..3 {
        for i in 0..3 {
            let (x, z) = (i as f32 - 1.0, j as f32 - 1.0);
            g.positions.push([x, 0.1 * (x * x + z * z) - 0.3, z]);
            let n = vec3(-0.2 * x, 1.0, -0.2 * z).normalize();
            g.normals.push([n.x, n.y, n.z]);
            g.uvs.push([i as f32 / 3.0, j as f32 / 7.0]);
        }
    }
    // Triangles first: the binary fast path reads them, then hands the quads to the slow path.
    g.faces = vec![vec![3, 6, 7], vec![3, 7, 4], vec![0, 3, 4, 1], vec![1, 4, 5, 2], vec![4, 7, 8, 5]];
    g
}

/// How a variant writes the file.
struct Style {
    format: &'static str,
    double: bool,
    uv: (&'static str, &'static str),
    list: &'static str,
    indices: &'static str,
    /// A `flags` property after the index list (which keeps faces off the fast path).
    flags: bool,
}

fn put(out: &mut Vec<u8>, big: bool, v: f64, ty: &str) {
    macro_rules! b {
        ($x:expr) => {
            out.extend_from_slice(&if big { $x.to_be_bytes() } else { $x.to_le_bytes() })
        };
    }
    match ty {
        "float" => b!(v as f32),
        "double" => b!(v),
        "uchar" | "uint8" => out.push(v as u8),
        "int" | "int32" => b!(v as i32),
        "uint" | "uint32" => b!(v as u32),
        "ushort" => b!(v as u16),
        _ => unreachable!("{ty}"),
    }
}

fn write_ply(g: &Grid, s: &Style) -> Vec<u8> {
    let real = if s.double { "double" } else { "float" };
    let mut out = format!("ply\nformat {} 1.0\ncomment written by the lumos tests\nelement vertex {}\n", s.format, g.positions.len()).into_bytes();
    for p in ["x", "y", "z"] {
        out.extend(format!("property {real} {p}\n").bytes());
    }
    out.extend(format!("property uchar red\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float {}\nproperty float {}\n", s.uv.0, s.uv.1).bytes());
    let index_name = if s.indices.starts_with('u') { "vertex_index" } else { "vertex_indices" };
    out.extend(format!("element face {}\nproperty list {} {} {index_name}\n{}", g.faces.len(), s.list, s.indices, if s.flags { "property ushort flags\n" } else { "" }).bytes());
    out.extend(b"element edge 1\nproperty int vertex1\nproperty list uchar int more\nend_header\n");
    let big = s.format == "binary_big_endian";
    if s.format == "ascii" {
        for i in 0..g.positions.len() {
            let (p, n, t) = (g.positions[i], g.normals[i], g.uvs[i]);
            out.extend(format!("{} {} {} 255 {} {} {} {} {}\n", p[0], p[1], p[2], n[0], n[1], n[2], t[0], t[1]).bytes());
        }
        out.extend(b"\n");
        for f in &g.faces {
            out.extend(format!("{} {}{}\n", f.len(), f.iter().map(u32::to_string).collect::<Vec<_>>().join(" "), if s.flags { " 7" } else { "" }).bytes());
        }
        out.extend(b"0 2 4 5\n");
    } else {
        for i in 0..g.positions.len() {
            for c in g.positions[i] {
                put(&mut out, big, c as f64, real);
            }
            put(&mut out, big, 255.0, "uchar");
            for c in g.normals[i].into_iter().chain(g.uvs[i]) {
                put(&mut out, big, c as f64, "float");
            }
        }
        for f in &g.faces {
            put(&mut out, big, f.len() as f64, s.list);
            for &k in f {
                put(&mut out, big, k as f64, s.indices);
            }
            if s.flags {
                put(&mut out, big, 7.0, "ushort");
            }
        }
        put(&mut out, big, 0.0, "int");
        put(&mut out, big, 2.0, "uchar");
        put(&mut out, big, 4.0, "int");
        put(&mut out, big, 5.0, "int");
    }
    out
}

const STYLES: [Style; 5] = [
    Style { format: "ascii", double: false, uv: ("u", "v"), list: "uchar", indices: "int", flags: true },
    Style { format: "binary_little_endian", double: false, uv: ("s", "t"), list: "uchar", indices: "int", flags: true },
    Style { format: "binary_big_endian", double: true, uv: ("texture_u", "texture_v"), list: "uint8", indices: "uint32", flags: false },
    Style { format: "binary_little_endian", double: true, uv: ("texture_s", "texture_t"), list: "int", indices: "uint", flags: false },
    Style { format: "binary_little_endian", double: false, uv: ("u", "v"), list: "uchar", indices: "int", flags: false },
];

#[test]
fn ascii_and_binary_encodings_load_and_render_identically() {
    let dir = temp_dir("same");
    let g = grid();
    // Quads fan into (0, 1, 2), (0, 2, 3).
    let expected: Vec<[u32; 3]> = vec![[3, 6, 7], [3, 7, 4], [0, 3, 4], [0, 4, 1], [1, 4, 5], [1, 5, 2], [4, 7, 8], [4, 8, 5]];
    let mut images = Vec::new();
    for (k, style) in STYLES.iter().enumerate() {
        let file = dir.join(format!("grid{k}.ply"));
        std::fs::write(&file, write_ply(&g, style)).unwrap();
        let meshes = mesh_io::load(&file, "objects[0].file", &mut lumos_scene::textures::ImageCache::default()).unwrap_or_else(|e| panic!("{}: {e}", style.format));
        assert_eq!(meshes.len(), 1);
        let (mesh, own) = &meshes[0];
        assert!(own.is_none(), "PLY carries no material");
        assert_eq!(mesh.positions.iter().map(|p| p.to_array()).collect::<Vec<_>>(), g.positions, "{}", style.format);
        assert_eq!(mesh.normals.iter().map(|p| p.to_array()).collect::<Vec<_>>(), g.normals, "{}", style.format);
        assert_eq!(mesh.uvs, g.uvs, "{}", style.format);
        assert_eq!(mesh.indices, expected, "{}", style.format);
        let scene = json!({
            "film": {"width": 16, "height": 16},
            "camera": {"type": "perspective", "position": [0, 3, 3], "look_at": [0, 0, 0], "fov": 50},
            "render": {"integrator": "whitted", "spp": 1},
            "lights": [{"type": "point", "position": [1, 4, 2], "intensity": 10}],
            "objects": [{"shape": "mesh", "file": format!("grid{k}.ply"), "material": {"type": "phong", "kd": {"checker": {"even": 0.9, "odd": 0.2, "scale": 6}}, "ks": 0.3, "shininess": 10}}]
        });
        let loaded = load_str(&scene.to_string(), None, &dir, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
        images.push(render_loaded(&loaded, false).beauty.iter().map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<_>>());
    }
    assert!(images.iter().all(|i| *i == images[0]), "every encoding renders bit for bit the same");
    assert!(images[0].iter().any(|p| p[0] != 0), "the mesh is in view");
}

/// Broken PLY files: each error names the file and the place (line:column in ASCII, byte
/// offset in binary) with the element and property, and nothing panics.
#[test]
fn broken_ply_files_say_where() {
    let dir = temp_dir("broken");
    let g = grid();
    let ascii = String::from_utf8(write_ply(&g, &STYLES[0])).unwrap();
    let binary = write_ply(&g, &STYLES[1]);
    let header_end = binary.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    // The ASCII header has 20 lines: vertex 0 is on line 21, face 0 on line 31 (after a blank line).
    let vertex_line = |i: usize| ascii.lines().nth(20 + i).unwrap().to_string();
    let replace_line = |n: usize, with: &str| ascii.lines().enumerate().map(|(i, l)| if i + 1 == n { with.to_string() } else { l.to_string() }).collect::<Vec<_>>().join("\n") + "\n";
    assert_eq!(vertex_line(0).split(' ').count(), 9);
    let mut huge = std::str::from_utf8(&binary[..header_end]).unwrap().replace("element vertex 9", "element vertex 4000000000").into_bytes();
    huge.extend_from_slice(&binary[header_end..]);
    let mut nan = binary.clone();
    nan[header_end + 4..header_end + 8].copy_from_slice(&f32::NAN.to_le_bytes());
    let at_nan = format!(": byte offset {}: element `vertex` 0, property `y`: `NaN` is not a finite coordinate", header_end + 4);
    // Faces on the fast path (no flags): vertices are 33 bytes, triangles 13; face 1's second index is at 297 + 13 + 5.
    let mut fast = write_ply(&g, &STYLES[4]);
    let fast_end = fast.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    fast[fast_end + 315..fast_end + 319].copy_from_slice(&99i32.to_le_bytes());
    let at_fast = format!(": byte offset {}: element `face` 1, property `vertex_indices`: vertex index 99 is out of range", fast_end + 315);
    let mut negative = fast.clone();
    negative[fast_end + 315..fast_end + 319].copy_from_slice(&(-1i32).to_le_bytes());
    let at_negative = format!(": byte offset {}: element `face` 1, property `vertex_indices`: vertex index -1 is out of range", fast_end + 315);
    let at_end = format!(": byte offset {}: element `vertex` 1, property `y`: the file ends", header_end + 37);
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated binary", binary[..binary.len() - 30].to_vec(), "element `face` 4, property `vertex_indices`: the file ends"),
        ("truncated in the vertices", binary[..header_end + 40].to_vec(), &at_end),
        ("bad header", ascii.replace("format ascii 1.0", "format binary_middle_endian 1.0").into_bytes(), "bad.ply:2: invalid PLY header"),
        ("unknown type", ascii.replace("property float nx", "property float16 nx").into_bytes(), "bad.ply:9: invalid PLY header"),
        ("no end_header", ascii.as_bytes()[..ascii.find("end_header").unwrap()].to_vec(), "bad.ply: the header has no `end_header` line"),
        ("not PLY", b"solid cube\nfacet normal 0 0 1\n".to_vec(), "bad.ply:1: not a PLY file"),
        ("missing vertex element", ascii.replace("element vertex 9", "element point 9").into_bytes(), "bad.ply: the header has no `vertex` element"),
        ("missing face element", ascii.replace("element face 5", "element polygon 5").into_bytes(), "no `face` element"),
        ("missing y", ascii.replace("property float y\n", "property float w\n").into_bytes(), "element `vertex` has no property `y`"),
        ("x as a list", ascii.replace("property float x\n", "property list uchar float x\n").into_bytes(), "property `x` is a list"),
        ("index out of range", replace_line(32, "4 1 4 9 2 7").into_bytes(), "bad.ply:32:7: element `face` 1, property `vertex_indices`: vertex index 9 is out of range (the header declares 9 vertices)"),
        ("negative index", replace_line(32, "4 1 -4 5 2 7").into_bytes(), "bad.ply:32:5: element `face` 1, property `vertex_indices`: vertex index -4 is out of range"),
        ("non-numeric value", replace_line(22, "0 -0.3 abc 255 0 1 0 0 0").into_bytes(), "bad.ply:22:8: element `vertex` 1, property `z`: expected a number, found `abc`"),
        ("NaN coordinate", replace_line(23, "1 nan -1 255 0 1 0 0 0").into_bytes(), "bad.ply:23:3: element `vertex` 2, property `y`: `NaN` is not a finite coordinate"),
        ("NaN in binary", nan, &at_nan),
        ("index out of range in binary", fast, &at_fast),
        ("negative index in binary", negative, &at_negative),
        ("face of two vertices", replace_line(33, "2 3 6 7").into_bytes(), "bad.ply:33:1: element `face` 2, property `vertex_indices`: a face needs at least 3 vertices, found 2"),
        ("short line", replace_line(24, "1 0 1").into_bytes(), "bad.ply:24:5: element `vertex` 3, property `red`: the line ends"),
        ("too few lines", ascii.lines().take(28).collect::<Vec<_>>().join("\n").into_bytes(), "element `vertex` 8: the file ends (truncated: the header declares 9 `vertex` elements)"),
        ("more vertices than u32 indices reach", ascii.replace("element vertex 9", "element vertex 5000000000").into_bytes(), "bad.ply: 5000000000 vertices; lumos meshes hold at most 2³² − 1"),
        ("huge count", huge, "the file ends (truncated: the header declares 4000000000 `vertex` elements)"),
    ];
    for (what, bytes, expected) in cases {
        let file = dir.join("bad.ply");
        std::fs::write(&file, &bytes).unwrap();
        let e = mesh_io::load(&file, "objects[0].file", &mut lumos_scene::textures::ImageCache::default()).expect_err(what);
        assert_eq!(e.path, "objects[0].file", "{what}");
        assert!(e.message.contains(expected), "{what}: `{}` should contain `{expected}`", e.message);
        assert!(e.message.contains("bad.ply"), "{what}: `{}` names the file", e.message);
    }
}
