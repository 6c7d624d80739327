//! Broken input files, end to end: each case writes a scene and the files it reads (meshes in
//! every format, textures, glTF, Mitsuba XML), and `lumos render` and `lumos check` must exit
//! with status 2, a message that names the file (and line where the format has lines) and what
//! was expected, no panic or backtrace, and no output file. Degenerate triangles are the
//! exception: they render, and every pixel is finite. Also: the memory limit, and the one-line
//! report of an internal error.

mod common;
#[path = "../../lumos-scene/tests/support/gltf_writer.rs"]
mod gltf_writer;

use common::{lumos, read_pfm, temp_dir};

const CAMERA: &str = r#""camera": {"type": "perspective", "position": [0.3, 0.3, 3], "look_at": [0.3, 0.3, 0], "fov": 40}"#;

/// A scene of one object (`object`, JSON) lit by a point light.
fn scene(object: &str) -> String {
    format!(r#"{{"film": {{"width": 16, "height": 16}}, {CAMERA}, "render": {{"spp": 2}}, "lights": [{{"type": "point", "position": [1, 2, 3], "intensity": 5}}], "objects": [{object}]}}"#)
}

/// A scene lit by a photometric light with `profile`.
fn lamp(profile: &str) -> String {
    format!(r#"{{"film": {{"width": 16, "height": 16}}, {CAMERA}, "render": {{"spp": 2}}, "lights": [{{"type": "photometric", "position": [0, 2, 0], "profile": "{profile}"}}], "objects": [{{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {{"type": "diffuse"}}}}]}}"#)
}

/// An IES file: a 1995 header, TILT=NONE, then `body` (the numbers from line 4 on).
fn ies(body: &str) -> Vec<u8> {
    format!("IESNA:LM-63-1995\r\n[TEST] lumos\r\nTILT=NONE\r\n{body}").into_bytes()
}

fn mesh(file: &str) -> String {
    scene(&format!(r#"{{"shape": "mesh", "file": "{file}", "material": {{"type": "diffuse"}}}}"#))
}

fn textured(file: &str) -> String {
    scene(&format!(r#"{{"shape": "quad", "origin": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0], "material": {{"type": "diffuse", "reflectance": {{"image": "{file}"}}}}}}"#))
}

fn f32s(values: &[f32], big: bool) -> Vec<u8> {
    values.iter().flat_map(|v| if big { v.to_be_bytes() } else { v.to_le_bytes() }).collect()
}

/// A binary PLY of one triangle per three vertices, `indices` as int lists.
fn ply_binary(big: bool, positions: &[f32], indices: &[[i32; 3]], declared_vertices: usize) -> Vec<u8> {
    let format = if big { "binary_big_endian" } else { "binary_little_endian" };
    let mut b = format!("ply\nformat {format} 1.0\nelement vertex {declared_vertices}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n", indices.len()).into_bytes();
    b.extend(f32s(positions, big));
    for t in indices {
        b.push(3);
        for i in t {
            b.extend(if big { i.to_be_bytes() } else { i.to_le_bytes() });
        }
    }
    b
}

fn ply_ascii(body: &str) -> Vec<u8> {
    format!("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n{body}").into_bytes()
}

/// A glTF file (JSON) with one triangle primitive over the buffer `b.bin` holding `positions`
/// (f32) then `indices` (u32); `count` is the position accessor's count.
fn gltf(count: usize, indices: &[u32]) -> String {
    let index_offset = 36;
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
            "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}}],
            "buffers": [{{"uri": "b.bin", "byteLength": {}}}],
            "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 36}}, {{"buffer": 0, "byteOffset": {index_offset}, "byteLength": {}}}],
            "accessors": [{{"bufferView": 0, "componentType": 5126, "count": {count}, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}},
                          {{"bufferView": 1, "componentType": 5125, "count": {}, "type": "SCALAR"}}]}}"#,
        index_offset + 4 * indices.len(),
        4 * indices.len(),
        indices.len()
    )
}

fn gltf_bin(positions: &[f32], indices: &[u32]) -> Vec<u8> {
    let mut b = f32s(positions, false);
    b.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    b
}

/// The GLB container of `json` and `bin` (the glTF test writer's, written in `dir` and read back).
fn glb(dir: &std::path::Path, json: &str, bin: &[u8]) -> Vec<u8> {
    let writer = gltf_writer::GltfWriter { root: serde_json::from_str(json).unwrap(), bin: bin.to_vec() };
    std::fs::read(writer.write_glb(dir, "valid")).unwrap()
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

/// A PNG whose header declares `width`×`height` RGB pixels and that holds no pixel data (an
/// empty zlib stream).
fn png_header_only(width: u32, height: u32) -> Vec<u8> {
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        out.extend((data.len() as u32).to_be_bytes());
        let body = [kind, data].concat();
        out.extend(&body);
        out.extend(crc32(&body).to_be_bytes());
    };
    let ihdr = [&width.to_be_bytes()[..], &height.to_be_bytes()[..], &[8, 2, 0, 0, 0]].concat();
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
    chunk(b"IEND", &[]);
    out
}

/// A valid 8×8 OpenEXR file, rendered by lumos.
fn exr(dir: &std::path::Path) -> Vec<u8> {
    let r = lumos(&["render", "point-light", "--width", "8", "--height", "8", "--spp", "1", "-o", "valid.exr", "--quiet"], dir);
    assert!(r.status.success());
    std::fs::read(dir.join("valid.exr")).unwrap()
}

/// `exr` with its data and display windows declaring `size`×`size` pixels.
fn exr_declaring(mut bytes: Vec<u8>, size: i32) -> Vec<u8> {
    for name in [&b"dataWindow\0box2i\0"[..], &b"displayWindow\0box2i\0"[..]] {
        let at = bytes.windows(name.len()).position(|w| w == name).expect("the window attribute") + name.len() + 4;
        bytes[at + 8..at + 12].copy_from_slice(&(size - 1).to_le_bytes());
        bytes[at + 12..at + 16].copy_from_slice(&(size - 1).to_le_bytes());
    }
    bytes
}

const TRIANGLE: [f32; 9] = [0., 0., 0., 1., 0., 0., 0., 1., 0.];

struct Case {
    name: &'static str,
    /// The scene file's text (written as scene.json, or scene.xml when it starts with `<`).
    scene: String,
    files: Vec<(&'static str, Vec<u8>)>,
    /// Every one must be in the message.
    expected: Vec<&'static str>,
}

fn case(name: &'static str, scene: String, files: Vec<(&'static str, Vec<u8>)>, expected: &[&'static str]) -> Case {
    Case { name, scene, files, expected: expected.to_vec() }
}

fn cases(dir: &std::path::Path) -> Vec<Case> {
    let nan = f32::NAN;
    let valid_exr = exr(dir);
    let valid_glb = glb(dir, &gltf(3, &[0, 1, 2]), &gltf_bin(&TRIANGLE, &[0, 1, 2]));
    let mitsuba = |body: &str| format!("<scene version=\"3.0.0\">\n<sensor type=\"perspective\"><film type=\"hdrfilm\"><integer name=\"width\" value=\"8\"/><integer name=\"height\" value=\"8\"/></film></sensor>\n{body}\n</scene>\n");
    vec![
        // Non-finite coordinates, in every mesh format.
        case("OBJ NaN coordinate", mesh("m.obj"), vec![("m.obj", b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n".to_vec())], &["objects[0].file", "m.obj:2:", "finite"]),
        case("OBJ infinite coordinate", mesh("m.obj"), vec![("m.obj", b"v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n".to_vec())], &["m.obj:3:", "finite"]),
        case("PLY ASCII NaN coordinate", mesh("m.ply"), vec![("m.ply", ply_ascii("0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"))], &["m.ply:11:", "finite"]),
        case("PLY binary NaN coordinate", mesh("m.ply"), vec![("m.ply", ply_binary(false, &[0., 0., 0., 1., 0., nan, 0., 1., 0.], &[[0, 1, 2]], 3))], &["m.ply", "vertex` 1", "finite"]),
        case("PLY big-endian infinite coordinate", mesh("m.ply"), vec![("m.ply", ply_binary(true, &[0., 0., 0., 1., 0., 0., f32::INFINITY, 1., 0.], &[[0, 1, 2]], 3))], &["m.ply", "vertex` 2", "finite"]),
        case("glTF NaN coordinate", mesh("m.gltf"), vec![("m.gltf", gltf(3, &[0, 1, 2]).into_bytes()), ("b.bin", gltf_bin(&[0., 0., 0., 1., 0., 0., 0., nan, 0.], &[0, 1, 2]))], &["m.gltf", "finite"]),
        case("inline infinite coordinate", scene(r#"{"shape": "mesh", "positions": [0, 0, 0, 1, 0, 0, 0, 1e999, 0], "indices": [0, 1, 2], "material": {"type": "diffuse"}}"#), vec![], &["scene.json:1:", "number out of range"]),
        // Face indices out of range, in every mesh format.
        case("OBJ index out of range", mesh("m.obj"), vec![("m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec())], &["m.obj:4:", "9"]),
        case("PLY ASCII index out of range", mesh("m.ply"), vec![("m.ply", ply_ascii("0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"))], &["m.ply:13:", "index 7 is out of range"]),
        case("PLY binary index out of range", mesh("m.ply"), vec![("m.ply", ply_binary(false, &TRIANGLE, &[[0, 1, 7]], 3))], &["m.ply", "index 7 is out of range"]),
        case("PLY binary negative index", mesh("m.ply"), vec![("m.ply", ply_binary(true, &TRIANGLE, &[[0, -1, 2]], 3))], &["m.ply", "index -1 is out of range"]),
        case("glTF index out of range", mesh("m.gltf"), vec![("m.gltf", gltf(3, &[0, 1, 7]).into_bytes()), ("b.bin", gltf_bin(&TRIANGLE, &[0, 1, 7]))], &["m.gltf", "7"]),
        case("inline index out of range", scene(r#"{"shape": "mesh", "positions": [0, 0, 0, 1, 0, 0, 0, 1, 0], "indices": [0, 1, 5], "material": {"type": "diffuse"}}"#), vec![], &["scene.json:1:", "objects[0].indices", "5"]),
        // Textures that declare absurd sizes, truncated files.
        case("PNG of 0×0 pixels", textured("t.png"), vec![("t.png", png_header_only(0, 0))], &["objects[0].material.reflectance", "t.png"]),
        case("PNG of 10⁵×10⁵ pixels", textured("t.png"), vec![("t.png", png_header_only(100_000, 100_000))], &["objects[0].material.reflectance", "t.png", "100000x100000"]),
        case("EXR of 10⁵×10⁵ pixels", textured("t.exr"), vec![("t.exr", exr_declaring(valid_exr.clone(), 100_000))], &["objects[0].material.reflectance", "t.exr"]),
        case("EXR of 0×0 pixels", textured("t.exr"), vec![("t.exr", exr_declaring(valid_exr.clone(), 0))], &["objects[0].material.reflectance", "t.exr"]),
        case("HDR of 10⁵×10⁵ pixels", textured("t.hdr"), vec![("t.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 100000\n".to_vec())], &["t.hdr", "100000x100000"]),
        case("PFM of 10⁵×10⁵ pixels", textured("t.pfm"), vec![("t.pfm", b"PF\n100000 100000\n-1\n".to_vec())], &["t.pfm", "100000x100000"]),
        case("truncated EXR", textured("t.exr"), vec![("t.exr", valid_exr[..valid_exr.len() / 2].to_vec())], &["objects[0].material.reflectance", "t.exr"]),
        case("truncated GLB", mesh("m.glb"), vec![("m.glb", valid_glb[..valid_glb.len() - 20].to_vec())], &["objects[0].file", "m.glb"]),
        case("truncated binary PLY", mesh("m.ply"), vec![("m.ply", ply_binary(false, &TRIANGLE[..6], &[], 3))], &["m.ply", "truncated"]),
        case("glTF accessor past its buffer", mesh("m.gltf"), vec![("m.gltf", gltf(100, &[0, 1, 2]).into_bytes()), ("b.bin", gltf_bin(&TRIANGLE, &[0, 1, 2]))], &["m.gltf", "accessors[0]"]),
        // Mitsuba XML.
        case("Mitsuba unknown plugin", mitsuba("<shape type=\"sphere\"><bsdf type=\"hair\"/></shape>"), vec![], &["scene.xml:3:", "hair"]),
        case("Mitsuba reference cycle", mitsuba("<bsdf type=\"twosided\" id=\"a\"><ref id=\"b\"/></bsdf>\n<bsdf type=\"twosided\" id=\"b\"><ref id=\"a\"/></bsdf>\n<shape type=\"sphere\"><ref id=\"a\"/></shape>"), vec![], &["scene.xml:", "a"]),
        // Photometric profiles (issue #16): missing, truncated, inconsistent, negative, NaN.
        case("missing profile", lamp("nowhere.ies"), vec![], &["scene.json:1:", "lights[0].profile", "cannot read the profile", "nowhere.ies"]),
        case("truncated IES table", lamp("l.ies"), vec![("l.ies", ies("1 1000 1 3 1 1 2 0 0 0\r\n1 1 0\r\n0 45 90\r\n0\r\n100 50\r\n"))], &["lights[0].profile", "l.ies:8:1", "the file ends before a candela value"]),
        case("IES angles not increasing", lamp("l.ies"), vec![("l.ies", ies("1 1000 1 3 1 1 2 0 0 0\r\n1 1 0\r\n0 90 45\r\n0\r\n100 50 0\r\n"))], &["l.ies:6:1", "increasing order"]),
        case("IES negative candela", lamp("l.ies"), vec![("l.ies", ies("1 1000 1 2 1 1 2 0 0 0\r\n1 1 0\r\n0 90\r\n0\r\n100 -3\r\n"))], &["l.ies:8:1", "candela values >= 0"]),
        case("IES NaN candela", lamp("l.ies"), vec![("l.ies", ies("1 1000 1 2 1 1 2 0 0 0\r\n1 1 0\r\n0 90\r\n0\r\nNaN 3\r\n"))], &["l.ies:8:1", "a finite number"]),
        case("IES count of planes too large", lamp("l.ies"), vec![("l.ies", ies("1 1000 1 2 2 1 2 0 0 0\r\n1 1 0\r\n0 90\r\n0 90\r\n1 1 1\r\n"))], &["l.ies:8:1", "the file ends before a candela value"]),
        case("IES TILT=INCLUDE", lamp("l.ies"), vec![("l.ies", b"IESNA:LM-63-2002\nTILT=INCLUDE\n1\n".to_vec())], &["l.ies:2:1", "TILT=INCLUDE"]),
        case("EULUMDAT bad symmetry", lamp("l.ldt"), vec![("l.ldt", b"maker\n1\n9\n".to_vec())], &["l.ldt:3:1", "Isym"]),
        // The film of issue #14.
        case("65536² film", format!(r#"{{"film": {{"width": 65536, "height": 65536}}, {CAMERA}}}"#), vec![], &["scene.json:1:", "film.width", "65536×65536 film needs", "GiB", "available"]),
    ]
}

#[test]
fn broken_files_are_refused_with_located_messages_and_no_output() {
    let dir = temp_dir("broken-files");
    let all = cases(&dir);
    assert!(all.len() >= 25);
    for c in all {
        if std::env::var_os("LUMOS_SHOW_MESSAGES").is_some() {
            eprintln!("{}", c.name);
        }
        let _ = std::fs::remove_dir_all(dir.join("case"));
        let d = dir.join("case");
        std::fs::create_dir_all(&d).unwrap();
        let scene_file = if c.scene.starts_with('<') { "scene.xml" } else { "scene.json" };
        std::fs::write(d.join(scene_file), &c.scene).unwrap();
        for (name, bytes) in &c.files {
            std::fs::write(d.join(name), bytes).unwrap();
        }
        for cmd in [&["render", scene_file, "-o", "out.png"][..], &["check", scene_file][..]] {
            let r = lumos(cmd, &d);
            let stderr = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(2), "{}: exit status 2; stderr: {stderr}", c.name);
            assert!(stderr.starts_with(&format!("error: {scene_file}")), "{}: the message starts at the scene file: {stderr}", c.name);
            for e in &c.expected {
                assert!(stderr.contains(e), "{}: expected `{e}` in: {stderr}", c.name);
            }
            assert_eq!(stderr.lines().count(), 1, "{}: one line: {stderr}", c.name);
            if std::env::var_os("LUMOS_SHOW_MESSAGES").is_some() && cmd[0] == "check" {
                eprint!("    {stderr}");
            }
            assert!(!stderr.contains("panicked") && !stderr.contains("internal error"), "{}: no panic: {stderr}", c.name);
            assert!(!d.join("out.png").exists(), "{}: no output file", c.name);
        }
    }
}

#[test]
fn degenerate_triangles_render_finite_pixels() {
    // Zero-area triangles (a repeated vertex, three collinear points) beside a good one, in an
    // OBJ, a binary PLY and an inline mesh, under every integrator: the image is finite
    // everywhere, and the good triangle shows.
    let dir = temp_dir("degenerate");
    let positions = [0., 0., 0., 1., 0., 0., 0., 1., 0., 0.5, 0.5, 0., 2., 2., 0.];
    std::fs::write(dir.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0.5 0.5 0\nv 2 2 0\nf 1 2 3\nf 1 1 2\nf 2 4 3\nf 1 4 5\n").unwrap();
    std::fs::write(dir.join("m.ply"), ply_binary(false, &positions, &[[0, 1, 2], [0, 0, 1], [1, 3, 2], [0, 3, 4]], 5)).unwrap();
    let inline = r#"{"shape": "mesh", "positions": [0, 0, 0, 1, 0, 0, 0, 1, 0, 0.5, 0.5, 0, 2, 2, 0], "indices": [0, 1, 2, 0, 0, 1, 1, 3, 2, 0, 3, 4], "material": {"type": "phong", "kd": 0.5, "ks": 0.5, "shininess": 10}}"#;
    for (name, text) in [("obj.json", mesh("m.obj")), ("ply.json", mesh("m.ply")), ("inline.json", scene(inline))] {
        std::fs::write(dir.join(name), text).unwrap();
        for integrator in ["local", "whitted", "path"] {
            let r = lumos(&["render", name, "--integrator", integrator, "-o", "d.pfm", "--quiet"], &dir);
            assert!(r.status.success(), "{name} {integrator}: {}", String::from_utf8_lossy(&r.stderr));
            let (_, _, px) = read_pfm(&dir.join("d.pfm"));
            assert!(px.iter().all(|v| v.is_finite()), "{name} {integrator}: finite pixels");
            assert!(px.iter().any(|v| *v > 0.01), "{name} {integrator}: the good triangle is lit");
        }
    }
}

#[test]
fn max_memory_refuses_what_it_cannot_hold() {
    let dir = temp_dir("max-memory");
    // 1000×1000 at 16 spp: a few tens of MiB of image buffers. Under 8 MiB it is refused before
    // anything renders, with both figures; with the per-term layers it needs more still.
    let r = lumos(&["render", "point-light", "--width", "1000", "--height", "1000", "--max-memory", "8M", "-o", "x.png"], &dir);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--width: a 1000×1000 film needs ") && stderr.contains("MiB for its image buffers; the memory limit (--max-memory) is 8.0 MiB"), "{stderr}");
    assert!(!dir.join("x.png").exists());
    let r = lumos(&["check", "point-light", "--max-memory", "8M"], &dir);
    assert_eq!(r.status.code(), Some(2));
    // 600×600: about 70 bytes a pixel (25 MiB) fit in 40 MiB; with the five term layers, about
    // 250 (86 MiB) do not.
    let plain = lumos(&["render", "point-light", "--width", "600", "--height", "600", "--spp", "1", "--max-memory", "40M", "-o", "y.png", "--quiet"], &dir);
    assert!(plain.status.success(), "{}", String::from_utf8_lossy(&plain.stderr));
    let terms = lumos(&["render", "point-light", "--width", "600", "--height", "600", "--spp", "1", "--max-memory", "40M", "--aov", "diffuse", "-o", "z.png"], &dir);
    let stderr = String::from_utf8_lossy(&terms.stderr);
    assert_eq!(terms.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("with its per-term layers"), "{stderr}");
    // A texture larger than the limit is refused at its key, naming its size.
    std::fs::write(dir.join("t.png"), png_header_only(4000, 4000)).unwrap();
    std::fs::write(dir.join("tex.json"), textured("t.png")).unwrap();
    let r = lumos(&["check", "tex.json", "--max-memory", "64M"], &dir);
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("objects[0].material.reflectance") && stderr.contains("a 4000x4000 image needs") && stderr.contains("64 MiB"), "{stderr}");
    assert_eq!(lumos(&["render", "point-light", "--max-memory", "lots"], &dir).status.code(), Some(2));
}

#[test]
fn an_internal_error_is_one_line_and_exit_70() {
    let dir = temp_dir("panic");
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_lumos")).arg("scenes").env("LUMOS_TEST_PANIC", "1").current_dir(&dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(70), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("internal error: LUMOS_TEST_PANIC is set at ") && stderr.trim_end().ends_with("(please report)"), "{stderr}");
}
