//! Mitsuba 3 XML import: the Cornell box written as Mitsuba XML (generated here from the numbers
//! of scenes/cornell-box.json) renders as the JSON scene does; unit conversions, `$` defaults and
//! transform order checked on the imported value; a table of broken files, each with its
//! file:line:column and no panic.

mod common;

use common::render_loaded;
use lumos_scene::import::{mitsuba, Imported};
use lumos_scene::{load_file, load_str, Overrides};
use serde_json::Value;
use std::f64::consts::PI;
use std::fmt::Write;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lumos-mitsuba-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn import(text: &str) -> Imported {
    mitsuba::import(Path::new("test.xml"), text).unwrap_or_else(|e| panic!("{e}"))
}

/// A scene around `body` with a 200×100 film and a camera on +z.
fn scene(body: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="60"/>
        <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="200"/><integer name="height" value="100"/></film>
    </sensor>
{body}
</scene>"#
    )
}

fn close(a: &Value, b: &[f64]) {
    let a: Vec<f64> = a.as_array().unwrap_or_else(|| panic!("{a} is not an array")).iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= 1e-12 * (1.0 + y.abs()), "{a:?} vs {b:?}");
    }
}

fn v3(v: &Value) -> [f64; 3] {
    std::array::from_fn(|i| v[i].as_f64().unwrap())
}

/// Row-major numbers of a 4×4 matrix as Mitsuba's `<matrix value>`.
fn matrix_text(m: [[f64; 4]; 4]) -> String {
    m.iter().flatten().map(|v| format!("{v}")).collect::<Vec<_>>().join(" ")
}

/// The Cornell box of scenes/cornell-box.json as Mitsuba XML: quads as rectangles whose
/// `to_world` maps [-1,1]² onto them (the floor by rotate + translate, the others by a matrix
/// with columns u/2, v/2, û×v̂ and the centre), boxes as cubes with the same matrix, the light as
/// a rectangle with an area emitter, `max_depth` = lumos's + 1.
fn cornell_xml(json: &Value) -> String {
    let mut x = String::from("<?xml version=\"1.0\"?>\n<scene version=\"3.0.0\">\n    <default name=\"spp\" value=\"64\"/>\n");
    let cam = &json["camera"];
    let r = &json["render"];
    let lumos_depth = r["max_depth"].as_i64().unwrap();
    writeln!(x, "    <integrator type=\"path\"><integer name=\"max_depth\" value=\"{}\"/></integrator>", lumos_depth + 1).unwrap();
    let (p, t, u) = (v3(&cam["position"]), v3(&cam["look_at"]), v3(&cam["up"]));
    writeln!(
        x,
        "    <sensor type=\"perspective\">\n        <float name=\"fov\" value=\"{}\"/>\n        <string name=\"fov_axis\" value=\"y\"/>\n        <transform name=\"to_world\"><lookat origin=\"{}, {}, {}\" target=\"{}, {}, {}\" up=\"{}, {}, {}\"/></transform>",
        cam["fov"], p[0], p[1], p[2], t[0], t[1], t[2], u[0], u[1], u[2]
    )
    .unwrap();
    writeln!(x, "        <sampler type=\"independent\"><integer name=\"sample_count\" value=\"$spp\"/></sampler>").unwrap();
    writeln!(
        x,
        "        <film type=\"hdrfilm\"><integer name=\"width\" value=\"{}\"/><integer name=\"height\" value=\"{}\"/><rfilter type=\"box\"/></film>\n    </sensor>",
        json["film"]["width"], json["film"]["height"]
    )
    .unwrap();
    let materials = json["materials"].as_object().unwrap();
    for (name, m) in materials {
        if m.get("emission").is_none() {
            let c = v3(&m["reflectance"]);
            writeln!(x, "    <bsdf type=\"twosided\" id=\"{name}\"><bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"{}, {}, {}\"/></bsdf></bsdf>", c[0], c[1], c[2]).unwrap();
        }
    }
    for o in json["objects"].as_array().unwrap() {
        let name = o["name"].as_str().unwrap();
        let mat = o["material"].as_str().unwrap();
        let to_world = match o["shape"].as_str().unwrap() {
            "quad" if name == "floor" => "<rotate x=\"1\" angle=\"-90\"/><translate y=\"-1\"/>".to_string(),
            "quad" => {
                let (org, eu, ev) = (v3(&o["origin"]), v3(&o["edge_u"]), v3(&o["edge_v"]));
                let n = [eu[1] * ev[2] - eu[2] * ev[1], eu[2] * ev[0] - eu[0] * ev[2], eu[0] * ev[1] - eu[1] * ev[0]];
                let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                let m: [[f64; 4]; 4] = std::array::from_fn(|i| if i == 3 { [0.0, 0.0, 0.0, 1.0] } else { [eu[i] / 2.0, ev[i] / 2.0, n[i] / l, org[i] + eu[i] / 2.0 + ev[i] / 2.0] });
                format!("<matrix value=\"{}\"/>", matrix_text(m))
            }
            "box" => {
                let m: Vec<Vec<f64>> = serde_json::from_value(o["transform"]["matrix"].clone()).unwrap();
                format!("<matrix value=\"{}\"/>", matrix_text(std::array::from_fn(|i| std::array::from_fn(|j| m[i][j]))))
            }
            s => panic!("unexpected shape {s}"),
        };
        let ty = if o["shape"] == "box" { "cube" } else { "rectangle" };
        let m = &materials[mat];
        let inner = match m.get("emission") {
            Some(e) => {
                let (c, e) = (v3(&m["reflectance"]), v3(e));
                format!(
                    "<bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"{}, {}, {}\"/></bsdf><emitter type=\"area\"><rgb name=\"radiance\" value=\"{} {} {}\"/></emitter>",
                    c[0], c[1], c[2], e[0], e[1], e[2]
                )
            }
            None => format!("<ref id=\"{mat}\"/>"),
        };
        writeln!(x, "    <shape type=\"{ty}\" id=\"{name}\">\n        <transform name=\"to_world\">{to_world}</transform>\n        {inner}\n    </shape>").unwrap();
    }
    x.push_str("</scene>\n");
    x
}

fn cornell_json() -> Value {
    serde_json::from_str(lumos_scene::builtin::get("cornell-box").unwrap()).unwrap()
}

#[test]
fn cornell_box_xml_imports_to_the_json_scenes_numbers() {
    let json = cornell_json();
    let imported = import(&cornell_xml(&json));
    let s = &imported.scene;
    assert_eq!(s["render"]["max_depth"], json["render"]["max_depth"]);
    assert_eq!(s["render"]["spp"], 64, "$spp from <default>");
    assert_eq!(s["film"], json["film"]);
    close(&s["camera"]["position"], &[0.0, 0.0, 3.9]);
    close(&s["camera"]["look_at"], &[0.0, 0.0, 2.9]);
    assert!((s["camera"]["fov"].as_f64().unwrap() - 39.3077).abs() < 1e-12);
    let objects = s["objects"].as_array().unwrap();
    assert_eq!(objects.len(), json["objects"].as_array().unwrap().len());
    for (a, b) in objects.iter().zip(json["objects"].as_array().unwrap()) {
        assert_eq!(a["name"], b["name"]);
        for key in ["origin", "edge_u", "edge_v"] {
            if let Some(want) = b.get(key) {
                let want = v3(want);
                let got = v3(&a[key]);
                assert!((0..3).all(|i| (got[i] - want[i]).abs() < 1e-12), "{}.{key}: {got:?} vs {want:?}", b["name"]);
            }
        }
    }
    assert_eq!(s["objects"][5]["material"]["emission"], json["materials"]["light"]["emission"]);
}

/// Same geometry up to float rounding, same materials, same seed: the two renders take the same
/// random numbers, so pixels agree exactly except where a rounding difference moves a path across
/// an edge. We hold ≥ 99.5% of pixels equal to 1e-5 and the image means equal to 0.1% (a changed
/// path moves a pixel by at most a few sample contributions out of 128 × 128 × 16). Observed:
/// every pixel equal.
#[test]
fn cornell_box_xml_renders_as_the_json_scene() {
    let json = cornell_json();
    let dir = temp_dir("cornell");
    let xml = dir.join("cornell-box.xml");
    std::fs::write(&xml, cornell_xml(&json)).unwrap();
    let o = Overrides { width: Some(128), height: Some(128), spp: Some(16), ..Default::default() };
    let from_xml = render_loaded(&load_file(&xml, &o).unwrap_or_else(|e| panic!("{e}")), false);
    let from_json = render_loaded(&load_str(&json.to_string(), None, Path::new("."), &o).unwrap(), false);
    let (a, b) = (&from_xml.beauty, &from_json.beauty);
    let equal = a.iter().zip(b).filter(|(x, y)| (x.r - y.r).abs() <= 1e-5 && (x.g - y.g).abs() <= 1e-5 && (x.b - y.b).abs() <= 1e-5).count();
    assert!(equal as f64 >= 0.995 * a.len() as f64, "{equal} of {} pixels equal", a.len());
    let mean = |img: &[lumos_core::Color]| img.iter().map(|c| (c.r + c.g + c.b) as f64).sum::<f64>() / img.len() as f64;
    let (ma, mb) = (mean(a), mean(b));
    assert!((ma - mb).abs() <= 1e-3 * mb, "means {ma} vs {mb}");
    // The red wall is on the left, as in the JSON scene: left-column pixels are red.
    let row = 64 * 128;
    let left = a[row + 3];
    assert!(left.r > 2.0 * left.g, "left wall red: {left:?}");
}

#[test]
fn light_units_are_converted() {
    let s = import(&scene(
        r#"<emitter type="point"><point name="position" x="1" y="2" z="3"/><rgb name="intensity" value="10, 20, 30"/></emitter>
           <emitter type="directional"><vector name="direction" x="0" y="-2" z="0"/><spectrum name="irradiance" value="3"/></emitter>
           <emitter type="spot"><transform name="to_world"><lookat origin="0, 4, 0" target="0, 0, 0" up="0, 0, 1"/></transform><rgb name="intensity" value="5"/></emitter>
           <emitter type="spot"><float name="cutoff_angle" value="40"/><float name="beam_width" value="10"/></emitter>"#,
    ))
    .scene;
    let l = &s["lights"];
    close(&l[0]["intensity"], &[10.0 / PI, 20.0 / PI, 30.0 / PI]);
    close(&l[0]["position"], &[1.0, 2.0, 3.0]);
    close(&l[1]["intensity"], &[3.0 / PI; 3]);
    close(&l[1]["direction"], &[0.0, -1.0, 0.0]);
    close(&l[2]["position"], &[0.0, 4.0, 0.0]);
    close(&l[2]["direction"], &[0.0, -1.0, 0.0]);
    close(&l[2]["intensity"], &[5.0 / PI; 3]);
    assert_eq!((l[2]["cutoff"].as_f64(), l[2]["falloff_start"].as_f64()), (Some(20.0), Some(15.0)), "Mitsuba's defaults: 20°, beam 3/4 of it");
    assert_eq!((l[3]["cutoff"].as_f64(), l[3]["falloff_start"].as_f64()), (Some(40.0), Some(10.0)));
    close(&l[3]["direction"], &[0.0, 0.0, 1.0]);
}

/// A point light of Mitsuba intensity I (W/sr) over a white diffuse floor at distance d gives
/// radiance (1/π)·I/d² (irradiance I/d², Lambert BRDF 1/π): the converted scene shows that value
/// at the spot under the light. I = 8π, d = 2: radiance 2.
#[test]
fn converted_point_light_gives_mitsubas_radiance() {
    let xml = r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="0.2"/>
        <transform name="to_world"><lookat origin="0, 10, 0" target="0, 0, 0" up="0, 0, -1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
        <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/><rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle"><transform name="to_world"><scale value="50"/><rotate x="1" angle="-90"/></transform><bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf></shape>
    <emitter type="point"><point name="position" x="0" y="2" z="0"/><spectrum name="intensity" value="25.132741228718345"/></emitter>
</scene>"#;
    let imported = import(xml);
    let loaded = lumos_scene::load_imported(&imported, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let out = render_loaded(&loaded, false);
    // Across 0.2° of view (r ≤ 0.025 on the floor) cos θ/d² changes by < 0.03%.
    for c in &out.beauty {
        assert!((c.r - 2.0).abs() < 2e-3, "{c:?}");
    }
}

#[test]
fn fov_axis_converts_to_the_vertical_fov() {
    let aspect = 2.0;
    let t = (30f64).to_radians().tan();
    let cases = [("x", t / aspect), ("y", t), ("diagonal", t / 5f64.sqrt()), ("smaller", t), ("larger", t / aspect)];
    for (axis, half_tan) in cases {
        let body = format!(
            r#"<sensor type="perspective"><float name="fov" value="60"/><string name="fov_axis" value="{axis}"/>
               <film type="hdrfilm"><integer name="width" value="200"/><integer name="height" value="100"/></film></sensor>"#
        );
        let s = import(&format!("<scene>{body}</scene>")).scene;
        let want = 2.0 * half_tan.atan().to_degrees();
        assert!((s["camera"]["fov"].as_f64().unwrap() - want).abs() < 1e-9, "{axis}: {} vs {want}", s["camera"]["fov"]);
    }
    let thin = import(r#"<scene><sensor type="thinlens"><float name="aperture_radius" value="0.1"/><float name="focus_distance" value="3"/><string name="fov_axis" value="Y"/><float name="fov" value="30"/></sensor></scene>"#).scene;
    assert_eq!((thin["camera"]["aperture_radius"].as_f64(), thin["camera"]["focus_distance"].as_f64()), (Some(0.1), Some(3.0)));
    assert!((thin["camera"]["fov"].as_f64().unwrap() - 30.0).abs() < 1e-12, "fov_axis is case-insensitive");
    // The default axis is x: a 60° horizontal view on a 2:1 film is 2·atan(tan 30°/2) ≈ 32.2° high.
    let s = import(&scene("")).scene;
    assert!((s["camera"]["fov"].as_f64().unwrap() - 32.204_227_3).abs() < 1e-6, "{}", s["camera"]["fov"]);
    assert_eq!(s["film"]["filter"], "gaussian", "Mitsuba's default reconstruction filter");
    assert_eq!(s["render"]["spp"], 4, "Mitsuba's default sample count");
    assert_eq!(s["render"]["max_depth"], -1, "Mitsuba's default integrator: path, unbounded");
}

#[test]
fn defaults_substitute_into_attributes() {
    let s = import(&scene(
        r#"<default name="r" value="0.25"/><default name="red" value="0.7"/><default name="kind" value="sphere"/>
           <shape type="$kind"><float name="radius" value="$r"/><bsdf type="diffuse"><rgb name="reflectance" value="$red, 0.1, 0.1"/></bsdf></shape>"#,
    ))
    .scene;
    assert_eq!(s["objects"][0]["radius"], 0.25);
    close(&s["objects"][0]["material"]["reflectance"], &[0.7, 0.1, 0.1]);
}

#[test]
fn transforms_compose_in_the_order_written() {
    let sphere = |t: &str| import(&scene(&format!(r#"<shape type="sphere"><transform name="to_world">{t}</transform></shape>"#))).scene["objects"][0].clone();
    // translate then scale: the scale applies to the translated sphere.
    let a = sphere(r#"<translate x="1"/><scale value="2"/>"#);
    close(&a["center"], &[2.0, 0.0, 0.0]);
    assert_eq!(a["radius"], 2.0);
    let b = sphere(r#"<scale value="2"/><translate x="1"/>"#);
    close(&b["center"], &[1.0, 0.0, 0.0]);
    // rotate 90° about +z, then translate: (1, 0, 0) → (0, 1, 0) → (0, 1, 5).
    let c = import(&scene(r#"<shape type="sphere"><point name="center" x="1" y="0" z="0"/><float name="radius" value="0.5"/><transform name="to_world"><rotate z="1" angle="90"/><translate z="5"/></transform></shape>"#)).scene;
    let got = v3(&c["objects"][0]["center"]);
    assert!((got[0]).abs() < 1e-12 && (got[1] - 1.0).abs() < 1e-12 && (got[2] - 5.0).abs() < 1e-12, "{got:?}");
    // A matrix is row-major: the translation is the last column.
    let d = sphere(r#"<matrix value="1 0 0 7  0 1 0 8  0 0 1 9  0 0 0 1"/>"#);
    close(&d["center"], &[7.0, 8.0, 9.0]);
}

#[test]
fn shapes_map_to_lumos_shapes() {
    let s = import(&scene(
        r#"<shape type="rectangle"><transform name="to_world"><scale x="2" y="3"/><translate z="1"/></transform></shape>
           <shape type="rectangle"><boolean name="flip_normals" value="true"/></shape>
           <shape type="disk"><transform name="to_world"><scale value="0.5"/><rotate x="1" angle="90"/></transform></shape>
           <shape type="cube"><transform name="to_world"><translate x="1"/></transform></shape>
           <shape type="obj"><string name="filename" value="meshes/bunny.obj"/><boolean name="face_normals" value="true"/></shape>"#,
    ))
    .scene;
    let o = &s["objects"];
    close(&o[0]["origin"], &[-2.0, -3.0, 1.0]);
    close(&o[0]["edge_u"], &[4.0, 0.0, 0.0]);
    close(&o[0]["edge_v"], &[0.0, 6.0, 0.0]);
    // flip_normals: the edges swap, so edge_u × edge_v points along −z.
    close(&o[1]["edge_u"], &[0.0, 2.0, 0.0]);
    close(&o[1]["edge_v"], &[2.0, 0.0, 0.0]);
    assert_eq!(o[2]["radius"], 0.5);
    let n = v3(&o[2]["normal"]);
    assert!(n[0].abs() < 1e-12 && (n[1] + 1.0).abs() < 1e-12 && n[2].abs() < 1e-12, "+z rotated 90° about +x is −y: {n:?}");
    assert_eq!(o[3]["shape"], "box");
    assert_eq!(o[3]["transform"]["matrix"][0][3], 1.0);
    assert_eq!(o[4]["file"], "meshes/bunny.obj");
    assert_eq!(o[4]["material"]["type"], "diffuse", "Mitsuba's default BSDF");
}

#[test]
fn bsdfs_map_to_the_nearest_lumos_material() {
    let s = import(&scene(
        r#"<bsdf type="dielectric" id="glass"><string name="int_ior" value="water"/><float name="ext_ior" value="1.0"/></bsdf>
           <bsdf type="conductor" id="gold"><string name="material" value="Au"/></bsdf>
           <bsdf type="conductor" id="mirror"/>
           <bsdf type="conductor" id="custom"><rgb name="eta" value="2"/><rgb name="k" value="0"/></bsdf>
           <bsdf type="plastic" id="plastic"><rgb name="diffuse_reflectance" value="0.2, 0.3, 0.4"/><float name="int_ior" value="1.5"/></bsdf>
           <bsdf type="roughconductor" id="rough"><float name="alpha" value="0.25"/><string name="material" value="none"/></bsdf>
           <bsdf type="roughconductor" id="rough_gold"><float name="alpha" value="0.25"/><string name="material" value="Cu"/></bsdf>
           <bsdf type="conductor" id="dim_gold"><string name="material" value="Au"/><rgb name="specular_reflectance" value="0.5"/></bsdf>
           <bsdf type="roughplastic" id="rp"><float name="alpha" value="0.09"/></bsdf>
           <bsdf type="diffuse" id="checker"><texture type="checkerboard" name="reflectance"><rgb name="color0" value="1"/><rgb name="color1" value="0"/></texture></bsdf>
           <texture type="bitmap" id="wood"><string name="filename" value="wood.png"/></texture>
           <bsdf type="twosided" id="tex"><bsdf type="diffuse"><ref name="reflectance" id="wood"/></bsdf></bsdf>"#,
    ))
    .scene;
    let m = &s["materials"];
    assert_eq!(m["glass"]["type"], "dielectric");
    assert!((m["glass"]["ior"].as_f64().unwrap() - 1.333).abs() < 1e-12);
    // A metal lumos measures becomes its `conductor`, η and k given stay η and k; Mitsuba's
    // `none` (a perfect reflector) stays a mirror.
    assert_eq!(m["gold"], serde_json::json!({"type": "conductor", "metal": "Au"}));
    close(&m["mirror"]["reflectance"], &[1.0; 3]);
    assert_eq!(m["custom"], serde_json::json!({"type": "conductor", "eta": [2.0, 2.0, 2.0], "k": [0.0, 0.0, 0.0]}));
    assert_eq!(m["rough_gold"], serde_json::json!({"type": "conductor", "metal": "Cu", "roughness": 0.5}));
    // A scaled reflectance keeps the mirror approximation: F0 of Mitsuba's RGB gold × the scale.
    let gold = mitsuba::conductor_f0([0.1431189557, 0.3749570432, 1.4424785571], [3.9831604247, 2.3857207478, 1.6032152899]);
    close(&m["dim_gold"]["reflectance"], &gold.map(|f| f * 0.5));
    assert_eq!(m["plastic"]["type"], "phong");
    close(&m["plastic"]["kd"], &[0.2, 0.3, 0.4]);
    // n = 1.5 / 1.00028.
    let n: f64 = 1.5 / 1.00028;
    close(&m["plastic"]["kr"], &[((n - 1.0) / (n + 1.0)).powi(2); 3]);
    assert_eq!(m["rough"]["type"], "pbr");
    assert_eq!(m["rough"]["roughness"], 0.5);
    assert_eq!(m["rough"]["metallic"], 1.0);
    assert!((m["rp"]["roughness"].as_f64().unwrap() - 0.3).abs() < 1e-12);
    assert_eq!(m["rp"]["metallic"], 0.0);
    assert_eq!(m["checker"]["reflectance"]["checker"]["scale"], serde_json::json!([2.0, 2.0]));
    assert_eq!(m["checker"]["reflectance"]["checker"]["even"], serde_json::json!([1.0, 1.0, 1.0]));
    assert_eq!(m["tex"]["reflectance"]["image"], "wood.png");
}

/// Mitsuba's envmap looks up u = atan2(x, −z)/2π in the frame of its `to_world` (a rotation β
/// about +y); lumos looks up u = (atan2(z, x) − rotate)/2π. The converted `rotate` makes them
/// agree for every direction.
#[test]
fn envmap_orientation_matches_mitsuba() {
    for beta in [0.0, 30.0, -75.0, 180.0] {
        let s = import(&scene(&format!(r#"<emitter type="envmap"><string name="filename" value="sky.exr"/><transform name="to_world"><rotate y="1" angle="{beta}"/></transform></emitter>"#))).scene;
        assert_eq!(s["background"]["image"], "sky.exr");
        let rotate = s["background"]["rotate"].as_f64().unwrap().to_radians();
        let b = f64::to_radians(beta);
        for k in 0..16 {
            let psi = k as f64 * 0.4 - 3.0;
            let d = [psi.cos(), 0.3, psi.sin()];
            // Into the map's frame: R_y(−β) d.
            let local = [b.cos() * d[0] - b.sin() * d[2], d[1], b.sin() * d[0] + b.cos() * d[2]];
            let u_mitsuba = (local[0].atan2(-local[2]) / (2.0 * PI)).rem_euclid(1.0);
            let u_lumos = ((d[2].atan2(d[0]) - rotate) / (2.0 * PI)).rem_euclid(1.0);
            let diff = (u_mitsuba - u_lumos).abs();
            assert!(diff.min(1.0 - diff) < 1e-9, "β = {beta}, ψ = {psi}: {u_mitsuba} vs {u_lumos}");
        }
    }
}

#[test]
fn integrator_depths_and_environment() {
    let s = import(&scene(r#"<integrator type="path"><integer name="max_depth" value="3"/><integer name="rr_depth" value="5"/></integrator><emitter type="constant"><rgb name="radiance" value="0.5, 0.6, 0.7"/></emitter>"#)).scene;
    assert_eq!(s["render"]["max_depth"], 2, "Mitsuba counts the camera segment");
    close(&s["background"], &[0.5, 0.6, 0.7]);
    let s = import(&scene(r#"<integrator type="path"><integer name="max_depth" value="-1"/></integrator>"#)).scene;
    assert_eq!(s["render"]["max_depth"], -1);
    let s = import(&format!("\u{feff}{}", scene(r#"<integrator type="direct"/>"#))).scene;
    assert_eq!((s["render"]["integrator"].as_str(), s["render"]["max_depth"].as_i64()), (Some("whitted"), Some(0)));
    // The particle tracer renders the image from the lights: lumos's bdpt, depth counted alike.
    // Mitsuba's filters with their defaults are lumos's own.
    for (mitsuba, lumos) in [("tent", "triangle"), ("gaussian", "gaussian"), ("mitchell", "mitchell"), ("lanczos", "lanczos")] {
        let xml = scene("").replace("</film>", &format!("<rfilter type=\"{mitsuba}\"/></film>"));
        assert_eq!(import(&xml).scene["film"]["filter"], lumos, "{mitsuba}");
    }
    let s = import(&scene(r#"<integrator type="ptracer"><integer name="max_depth" value="5"/><integer name="samples_per_pass" value="4"/></integrator>"#)).scene;
    assert_eq!((s["render"]["integrator"].as_str(), s["render"]["max_depth"].as_i64()), (Some("bdpt"), Some(4)));
}

/// Each broken file must fail with `file:line:column` and a message saying what was wrong.
#[test]
fn broken_files_name_the_place_and_the_problem() {
    let dir = temp_dir("broken");
    let head = "<scene version=\"3.0.0\">\n<sensor type=\"perspective\"/>\n";
    let cases: &[(&str, String, &str, &str)] = &[
        ("unclosed tag at the end", format!("{head}<shape type=\"sphere\">\n"), ":3:1:", "never closed"),
        ("mismatched closing tag", format!("{head}<shape type=\"sphere\">\n</scene>\n"), ":4:", "malformed XML"),
        ("unknown shape plugin", format!("{head}  <shape type=\"torus\"/>\n</scene>"), ":3:3:", "unsupported shape plugin `torus`"),
        ("unknown bsdf plugin", format!("{head}<shape type=\"sphere\">\n  <bsdf type=\"hair\"/>\n</shape></scene>"), ":4:3:", "unsupported bsdf plugin `hair`"),
        ("unknown emitter plugin", format!("{head}<emitter type=\"sky\"/></scene>"), ":3:1:", "unsupported emitter plugin `sky`"),
        ("unknown element", format!("{head}<medium type=\"homogeneous\"/></scene>"), ":3:1:", "unsupported element `<medium>`"),
        ("missing type", format!("{head}<shape/></scene>"), ":3:1:", "missing its `type` attribute"),
        ("missing name", format!("{head}<shape type=\"sphere\"><float value=\"1\"/></shape></scene>"), ":3:22:", "missing its `name` attribute"),
        ("bad number", format!("{head}<shape type=\"sphere\">\n <float name=\"radius\" value=\"one\"/></shape></scene>"), ":4:23:", "`one` is not a finite number"),
        ("bad colour", format!("{head}<shape type=\"sphere\"><bsdf type=\"diffuse\">\n<rgb name=\"reflectance\" value=\"1, 2\"/></bsdf></shape></scene>"), ":4:25:", "expected a colour"),
        ("unknown ref id", format!("{head}<shape type=\"sphere\">\n  <ref id=\"nope\"/></shape></scene>"), ":4:8:", "unknown reference `nope`"),
        ("unknown $key", format!("{head}<shape type=\"sphere\">\n  <float name=\"radius\" value=\"$size\"/></shape></scene>"), ":4:24:", "unknown parameter `$size`"),
        ("unsupported parameter", format!("{head}<shape type=\"sphere\">\n  <float name=\"bumpiness\" value=\"1\"/></shape></scene>"), ":4:3:", "unsupported parameter `bumpiness` of the `sphere` shape"),
        ("wrong property type", format!("{head}<shape type=\"sphere\">\n  <string name=\"radius\" value=\"1\"/></shape></scene>"), ":4:3:", "must be a <float>"),
        ("spectrum file", format!("{head}<emitter type=\"constant\"><spectrum name=\"radiance\" filename=\"sky.spd\"/></emitter></scene>"), ":3:", "spectra from files"),
        ("spectrum plugin", format!("{head}<emitter type=\"constant\"><spectrum name=\"radiance\" type=\"d65\"/></emitter></scene>"), ":3:", "spectrum plugin `d65`"),
        ("ref cycle", format!("{head}<bsdf type=\"twosided\" id=\"a\"><ref id=\"b\"/></bsdf>\n<bsdf type=\"twosided\" id=\"b\"><ref id=\"a\"/></bsdf></scene>"), ":", "a <ref> cycle"),
        ("filter parameter", "<scene version=\"3.0.0\">\n<sensor type=\"perspective\"><film type=\"hdrfilm\">\n<rfilter type=\"mitchell\"><float name=\"B\" value=\"0.5\"/></rfilter></film></sensor></scene>".to_string(), ":3:1:", "a `mitchell` rfilter with `B` other than Mitsuba's default"),
        ("max_depth 0", format!("{head}<integrator type=\"path\"><integer name=\"max_depth\" value=\"0\"/></integrator></scene>"), ":3:", "max_depth"),
        ("not a scene", "<sceme/>".to_string(), ":1:1:", "expected a Mitsuba `<scene>`"),
        ("no sensor", "<scene>\n</scene>".to_string(), ":1:1:", "no <sensor>"),
        ("empty file", String::new(), ":1:1:", "no root element"),
        ("text in an element", format!("{head}<shape type=\"sphere\">radius 2</shape></scene>"), ":3:", "unexpected text"),
        ("missing mesh file (found by the loader)", format!("{head}<shape type=\"obj\">\n<string name=\"filename\" value=\"missing.obj\"/></shape></scene>"), ":3:1:", "objects[0].file: mesh file"),
        ("bad value found by the loader", format!("{head}  <shape type=\"sphere\"><float name=\"radius\" value=\"-1\"/></shape></scene>"), ":3:3:", "objects[0].radius: expected a number > 0"),
    ];
    for (what, text, position, message) in cases {
        let file = dir.join("broken.xml");
        std::fs::write(&file, text).unwrap();
        let e = match load_file(&file, &Overrides::default()) {
            Ok(_) => panic!("{what}: loaded"),
            Err(e) => e.to_string(),
        };
        assert!(e.starts_with(&file.display().to_string()), "{what}: names the file: {e}");
        assert!(e.contains(position), "{what}: position {position} in: {e}");
        assert!(e.contains(message), "{what}: `{message}` in: {e}");
    }
}

/// Every prefix of the Cornell box file is refused with a located error, never a panic.
#[test]
fn truncated_files_fail_cleanly() {
    let xml = cornell_xml(&cornell_json());
    for cut in (0..xml.len() - 12).step_by(5) {
        match mitsuba::import(Path::new("cut.xml"), &xml[..cut]) {
            Ok(_) => panic!("a file cut at byte {cut} imported"),
            Err(e) => assert!(e.position.is_some() && e.to_string().starts_with("cut.xml:"), "cut at {cut}: {e}"),
        }
    }
}

/// `roughconductor` and `roughplastic` become `pbr` materials: the scene loads and renders once
/// lumos has `pbr`.
#[test]
fn rough_materials_load_as_pbr() {
    let imported = import(&scene(
        r#"<shape type="sphere"><bsdf type="roughconductor"><string name="material" value="Au"/><float name="alpha" value="0.2"/></bsdf></shape>
           <shape type="sphere"><point name="center" x="2" y="0" z="0"/><bsdf type="roughplastic"><rgb name="diffuse_reflectance" value="0.2, 0.4, 0.6"/></bsdf></shape>
           <emitter type="constant"><rgb name="radiance" value="1"/></emitter>"#,
    ));
    let loaded = lumos_scene::load_imported(&imported, &Overrides { width: Some(20), height: Some(10), spp: Some(2), ..Default::default() }).unwrap_or_else(|e| panic!("{e}"));
    let out = render_loaded(&loaded, false);
    assert!(out.beauty.iter().any(|c| c.r > 0.0));
}

/// The header of Mitsuba's own Cornell box (`cbox.xml` of the Mitsuba 3 test scenes): `$` in a
/// plugin type, `fov_axis` smaller, clip planes and focus distance, a tent filter, pixel formats,
/// OBJ walls with `<ref>`s and an emitting OBJ light.
#[test]
fn mitsubas_own_cornell_box_layout_loads() {
    let dir = temp_dir("cbox");
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(dir.join("meshes/cbox_floor.obj"), "v -1 -1 1\nv 1 -1 1\nv 1 -1 -1\nv -1 -1 -1\nf 1 2 3\nf 1 3 4\n").unwrap();
    std::fs::write(dir.join("meshes/cbox_luminaire.obj"), "v -0.2 0.99 -0.2\nv 0.2 0.99 -0.2\nv 0.2 0.99 0.2\nv -0.2 0.99 0.2\nf 1 2 3\nf 1 3 4\n").unwrap();
    let xml = r#"<scene version="3.0.0">
    <default name="spp" value="128"/>
    <default name="res" value="64"/>
    <default name="max_depth" value="6"/>
    <default name="integrator" value="path"/>
    <integrator type='$integrator'><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective" id="sensor">
        <string name="fov_axis" value="smaller"/>
        <float name="near_clip" value="0.001"/>
        <float name="far_clip" value="100.0"/>
        <float name="focus_distance" value="1000"/>
        <float name="fov" value="39.3077"/>
        <transform name="to_world"><lookat origin="0,  0,  4" target="0,  0,  0" up="0,  1,  0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="tent"/>
            <string name="pixel_format" value="rgb"/>
            <string name="component_format" value="float32"/>
        </film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/></bsdf>
    <shape type="obj" id="light">
        <string name="filename" value="meshes/cbox_luminaire.obj"/>
        <transform name="to_world"><translate x="0" y="-0.01" z="0"/></transform>
        <ref id="white"/>
        <emitter type="area"><rgb name="radiance" value="18.387, 13.9873, 6.75357"/></emitter>
    </shape>
    <shape type="obj" id="floor"><string name="filename" value="meshes/cbox_floor.obj"/><ref id="white"/></shape>
</scene>"#;
    std::fs::write(dir.join("cbox.xml"), xml).unwrap();
    let imported = lumos_scene::import::import(&dir.join("cbox.xml")).unwrap().unwrap();
    let s = &imported.scene;
    assert_eq!(s["render"]["max_depth"], 5);
    assert_eq!(s["render"]["spp"], 128);
    assert_eq!(s["film"]["filter"], "triangle");
    assert_eq!(s["objects"][1]["material"], "white");
    assert_eq!(s["objects"][0]["material"]["emission"], serde_json::json!([18.387, 13.9873, 6.75357]));
    assert_eq!(s["objects"][0]["material"]["reflectance"], serde_json::json!([0.885809, 0.698859, 0.666422]));
    let loaded = load_file(&dir.join("cbox.xml"), &Overrides { spp: Some(1), ..Default::default() }).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(loaded.config.width, 64);
    assert_eq!(loaded.scene.lights.len(), 1, "the emitting OBJ is an area light");
}

/// A floor seen from above under a constant environment, its mesh and texture given by `shape`
/// (files written to `dir`): the scene must load and render a lit floor.
fn renders_a_floor(dir: &Path, shape: &str) {
    let xml = format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective"><float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 4, 0" target="0, 0, 0" up="0, 0, -1"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
    {shape}
    <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
</scene>"#
    );
    std::fs::write(dir.join("scene.xml"), xml).unwrap();
    let loaded = load_file(&dir.join("scene.xml"), &Overrides { spp: Some(2), ..Default::default() }).unwrap_or_else(|e| panic!("{e}"));
    let out = render_loaded(&loaded, false);
    let centre = out.beauty[4 * 8 + 4];
    assert!(centre.r > 0.05 && centre.r < 1.0, "the floor is lit and not the sky: {centre:?}");
}

/// `ply` shapes become `mesh` files: they load once lumos reads PLY.
#[test]
fn ply_meshes_load() {
    let dir = temp_dir("ply");
    let ply = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n-3 0 -3\n3 0 -3\n3 0 3\n-3 0 3\n3 0 2 1\n3 0 3 2\n";
    std::fs::write(dir.join("floor.ply"), ply).unwrap();
    renders_a_floor(&dir, r#"<shape type="ply"><string name="filename" value="floor.ply"/></shape>"#);
}

/// `bitmap` textures become `{"image": file}`: they load once lumos has image textures.
#[test]
fn bitmap_textures_load() {
    let dir = temp_dir("bitmap");
    let image = lumos_scene::image_io::Image { width: 2, height: 2, data: vec![0.5; 12] };
    lumos_scene::image_io::write_image(&dir.join("grey.png"), &image, 0.0).unwrap();
    renders_a_floor(
        &dir,
        r#"<shape type="rectangle"><transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
             <bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="grey.png"/></texture></bsdf></shape>"#,
    );
}

/// The floor helper itself, with a plain rectangle (so the two ignored tests test only their feature).
#[test]
fn a_plain_floor_renders() {
    renders_a_floor(&temp_dir("plain"), r#"<shape type="rectangle"><transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform></shape>"#);
}

/// Mitsuba's spectra import as lumos spectral values: sampled `λ:value` pairs as `spectrum`, a
/// `blackbody` (Planck's law in W·m⁻²·sr⁻¹·nm⁻¹, which Mitsuba evaluates unnormalised) as lumos's
/// unit-luminance blackbody scaled back by that radiance's luminance, and punctual intensities
/// divided by π (lumos's classic intensity units) in either form.
#[test]
fn spectra_import_as_spectral_values() {
    let s = import(&scene(
        r#"<emitter type="constant"><spectrum name="radiance" value="400:1, 550:0.5, 700:2"/></emitter>
           <emitter type="point"><point name="position" x="0" y="2" z="0"/><spectrum name="intensity" type="blackbody"><float name="temperature" value="3000"/></spectrum></emitter>
           <shape type="sphere"><bsdf type="diffuse"><spectrum name="reflectance" value="400:0.2, 700:0.8"/></bsdf></shape>"#,
    ))
    .scene;
    assert_eq!(s["background"], serde_json::json!({"spectrum": [[400.0, 1.0], [550.0, 0.5], [700.0, 2.0]]}));
    assert_eq!(s["objects"][0]["material"]["reflectance"], serde_json::json!({"spectrum": [[400.0, 0.2], [700.0, 0.8]]}));
    let i = &s["lights"][0]["intensity"];
    assert_eq!(i["blackbody"], 3000.0);
    // Y of Planck's law at 3000 K over 360–830 nm, relative to ∫ȳ: computed here in f64.
    let y: f64 = (0..471).map(|k| lumos_core::spectrum::planck(360.0 + k as f64, 3000.0) * lumos_core::spectrum::tables::CIE_Y[k] as f64).sum::<f64>() / lumos_core::spectrum::tables::CIE_Y.iter().map(|&v| v as f64).sum::<f64>();
    let got = i["scale"].as_f64().unwrap() * std::f64::consts::PI;
    assert!((got - y).abs() < 1e-4 * y, "scale·π {got} vs Y {y}");
    // The scene loads and renders with these values.
    let imported = import(&scene(r#"<emitter type="constant"><spectrum name="radiance" value="400:1, 700:2"/></emitter><shape type="sphere"/>"#));
    lumos_scene::load_imported(&imported, &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
}
