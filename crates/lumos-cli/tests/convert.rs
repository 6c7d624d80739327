//! `lumos render scene.xml` and `lumos convert IN OUT.json`: a Mitsuba scene renders from the
//! command line with its own camera and lights (and `--width`/`--height` overrides); its JSON
//! conversion, with mesh paths rewritten relative to the output, renders bit for bit the same;
//! JSON input is normalised the same way; the input is never overwritten; a broken input leaves
//! no output.

mod common;

use common::{lumos, lumos_ok, read_pfm, temp_dir};
use std::path::{Path, PathBuf};

/// A Mitsuba scene with a mesh file in a subdirectory, a sphere, a rectangle light and a point light.
const XML: &str = r#"<scene version="3.0.0">
    <default name="spp" value="8"/>
    <integrator type="path"><integer name="max_depth" value="4"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 1, 4" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="80"/><integer name="height" value="60"/><rfilter type="box"/></film>
    </sensor>
    <bsdf type="twosided" id="grey"><bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.5"/></bsdf></bsdf>
    <shape type="obj"><string name="filename" value="meshes/floor.obj"/><ref id="grey"/></shape>
    <shape type="sphere"><point name="center" x="0" y="0.5" z="0"/><float name="radius" value="0.5"/>
        <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.7, 0.2, 0.1"/></bsdf></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate y="2"/></transform>
        <emitter type="area"><rgb name="radiance" value="10"/></emitter>
    </shape>
    <emitter type="point"><point name="position" x="2" y="2" z="2"/><rgb name="intensity" value="20"/></emitter>
</scene>
"#;

const FLOOR_OBJ: &str = "v -3 0 -3\nv 3 0 -3\nv 3 0 3\nv -3 0 3\nf 1 3 2\nf 1 4 3\n";

fn write_scene(dir: &Path) -> PathBuf {
    let input = dir.join("in");
    std::fs::create_dir_all(input.join("meshes")).unwrap();
    std::fs::write(input.join("meshes/floor.obj"), FLOOR_OBJ).unwrap();
    std::fs::write(input.join("scene.xml"), XML).unwrap();
    input.join("scene.xml")
}

#[test]
fn xml_renders_with_its_camera_and_its_conversion_renders_the_same() {
    let dir = temp_dir("roundtrip");
    write_scene(&dir);
    std::fs::create_dir_all(dir.join("out/sub")).unwrap();
    lumos_ok(&["convert", "in/scene.xml", "out/sub/scene.json"], &dir);
    let text = std::fs::read_to_string(dir.join("out/sub/scene.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["objects"][0]["file"], "../../in/meshes/floor.obj", "mesh paths relative to the output");
    assert_eq!(json["render"]["max_depth"], 3);
    assert!(text.contains("\n  \"camera\""), "pretty-printed");
    lumos_ok(&["render", "in/scene.xml", "-o", "xml.pfm", "--quiet"], &dir);
    lumos_ok(&["render", "out/sub/scene.json", "-o", "json.pfm", "--quiet"], &dir);
    let (w, h, a) = read_pfm(&dir.join("xml.pfm"));
    assert_eq!((w, h), (80, 60), "the file's film");
    let (_, _, b) = read_pfm(&dir.join("json.pfm"));
    assert_eq!(a, b, "the converted scene renders bit for bit as the XML one");
    assert!(a.iter().any(|v| *v > 0.0));
    lumos_ok(&["render", "in/scene.xml", "-o", "small.pfm", "--width", "40", "--height", "30", "--spp", "1", "--quiet"], &dir);
    assert_eq!(read_pfm(&dir.join("small.pfm")).0, 40, "--width overrides the file's film");
    let check = lumos_ok(&["check", "in/scene.xml"], &dir);
    assert!(String::from_utf8_lossy(&check.stdout).contains("8 spp"), "{}", String::from_utf8_lossy(&check.stdout));
}

#[test]
fn json_input_is_normalised_and_renders_the_same() {
    let dir = temp_dir("json");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.json");
    std::fs::copy(&scene, dir.join("cornell.json")).unwrap();
    std::fs::create_dir_all(dir.join("out")).unwrap();
    lumos_ok(&["convert", "cornell.json", "out/cornell.json", "--quiet"], &dir);
    let before: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("cornell.json")).unwrap()).unwrap();
    let after: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("out/cornell.json")).unwrap()).unwrap();
    assert_eq!(before, after, "a scene without files comes out as the same value");
    let args = ["--spp", "2", "--width", "32", "--height", "32", "--quiet"];
    lumos_ok(&[&["render", "cornell.json", "-o", "a.pfm"][..], &args].concat(), &dir);
    lumos_ok(&[&["render", "out/cornell.json", "-o", "b.pfm"][..], &args].concat(), &dir);
    assert_eq!(read_pfm(&dir.join("a.pfm")).2, read_pfm(&dir.join("b.pfm")).2);
}

#[test]
fn convert_never_overwrites_its_input() {
    let dir = temp_dir("overwrite");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.json");
    std::fs::copy(&scene, dir.join("c.json")).unwrap();
    let before = std::fs::read(dir.join("c.json")).unwrap();
    for out in ["c.json", "./c.json"] {
        let r = lumos(&["convert", "c.json", out], &dir);
        assert_eq!(r.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&r.stderr).contains("refusing to overwrite the input"), "{}", String::from_utf8_lossy(&r.stderr));
    }
    assert_eq!(std::fs::read(dir.join("c.json")).unwrap(), before);
    let r = lumos(&["convert", "c.json", "c.png"], &dir);
    assert_eq!(r.status.code(), Some(2), "the output must be .json");
}

#[test]
fn a_broken_input_fails_with_its_location_and_writes_nothing() {
    let dir = temp_dir("broken");
    std::fs::write(dir.join("bad.xml"), "<scene>\n  <sensor type=\"perspective\"/>\n  <shape type=\"sphere\"><float name=\"radius\" value=\"x\"/></shape>\n</scene>\n").unwrap();
    let r = lumos(&["convert", "bad.xml", "out.json"], &dir);
    assert_eq!(r.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(stderr.contains("bad.xml:3:45:") && stderr.contains("`x` is not a finite number"), "{stderr}");
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["bad.xml"], "no output and no temporary file");
    let r = lumos(&["render", "bad.xml", "-o", "x.png"], &dir);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("bad.xml:3:45:"));
}
