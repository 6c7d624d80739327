//! Mitsuba 3 scene XML (Mitsuba 3 documentation, "File format" and the plugin reference) read
//! into a lumos JSON scene value: the subset that covers Mitsuba's Cornell box and common research
//! scenes. docs/mitsuba.md lists what is supported, the mapping and the unit conversions.
//!
//! ```xml
//! <scene version="3.0.0">
//!     <default name="spp" value="64"/>
//!     <integrator type="path"><integer name="max_depth" value="9"/></integrator>
//!     <sensor type="perspective">
//!         <float name="fov" value="39.3"/>
//!         <transform name="to_world"><lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/></transform>
//!         <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
//!         <film type="hdrfilm"><integer name="width" value="256"/><integer name="height" value="256"/></film>
//!     </sensor>
//!     <shape type="sphere"><float name="radius" value="0.5"/><bsdf type="diffuse"/></shape>
//!     <emitter type="point"><point name="position" x="0" y="2" z="2"/><rgb name="intensity" value="10"/></emitter>
//! </scene>
//! ```
//!
//! Conventions: Mitsuba's camera looks along +z of its `to_world` with +x to the image's left
//! (so `lookat` matches lumos's `look_at`); `fov` is horizontal unless `fov_axis` says otherwise;
//! Mitsuba's `max_depth` counts the camera segment (lumos's = Mitsuba's − 1); a Mitsuba point
//! light's intensity I (W/sr) gives irradiance I/d², a lumos one π·I/d², so lumos I = I/π (the
//! same for spot lights and for a directional light's irradiance E).

#[path = "mitsuba/bsdf.rs"]
mod bsdf;
#[path = "mitsuba/props.rs"]
mod props;

pub use bsdf::{conductor_f0, dielectric_f0};

use super::xml::{self, Element, Lines};
use super::Imported;
use crate::error::Result;
use props::{apply_normal, apply_point, apply_vector, cross, det3, dot, normalize, similarity_scale, Ctx, Matrix, Plugin};
use serde_json::{json, Map, Value};
use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::Path;

/// The scene being written, with the XML offset each part came from.
#[derive(Default)]
struct Out {
    film: Option<Value>,
    camera: Option<Value>,
    render: Map<String, Value>,
    background: Option<Value>,
    materials: Map<String, Value>,
    lights: Vec<Value>,
    objects: Vec<Value>,
    locations: Vec<(String, usize)>,
}

/// Reads Mitsuba XML `text` (from `file`, whose directory resolves relative file names).
pub fn import(file: &Path, text: &str) -> Result<Imported> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines = Lines::new(file, text);
    let root = xml::parse(text, &lines)?;
    if root.name != "scene" {
        return Err(lines.error(root.offset, format!("expected a Mitsuba `<scene>` root element, found `<{}>`", root.name)));
    }
    let mut ctx = Ctx { lines: &lines, defaults: HashMap::new(), named: HashMap::new(), nesting: Default::default() };
    // `<default>` values and ids first, so that order in the file does not matter.
    for c in &root.children {
        if c.name == "default" {
            let (name, at) = ctx.required(c, "name")?;
            let value = c.attr("value").map(|a| a.value.clone()).ok_or_else(|| ctx.err(c.offset, "`<default>` is missing its `value` attribute"))?;
            if ctx.defaults.insert(name.clone(), value).is_some() {
                return Err(ctx.err(at, format!("`<default name=\"{name}\">` given twice")));
            }
        }
    }
    for c in &root.children {
        if let Some((id, at)) = ctx.attr(c, "id")? {
            if ctx.named.insert(id.clone(), c).is_some() {
                return Err(ctx.err(at, format!("id `{id}` is used twice")));
            }
        }
    }
    let mut out = Out::default();
    let mut sensor = None;
    for c in &root.children {
        match c.name.as_str() {
            "default" => {}
            "integrator" => integrator(&ctx, c, &mut out)?,
            "sensor" => {
                if sensor.replace(c).is_some() {
                    return Err(ctx.err(c.offset, "a second <sensor>: lumos renders one camera"));
                }
            }
            "shape" => shape(&ctx, c, &mut out)?,
            "emitter" => emitter(&ctx, c, &mut out)?,
            "bsdf" => {
                let (id, _) = ctx.attr(c, "id")?.ok_or_else(|| ctx.err(c.offset, "a top-level <bsdf> needs an `id` (shapes refer to it with <ref id=\"...\"/>)"))?;
                let m = bsdf::material(&ctx, c)?;
                out.locations.push((format!("materials.{id}"), c.offset));
                out.materials.insert(id, m);
            }
            "texture" => {
                ctx.attr(c, "id")?.ok_or_else(|| ctx.err(c.offset, "a top-level <texture> needs an `id` (parameters refer to it with <ref name=\"...\" id=\"...\"/>)"))?;
                bsdf::texture(&ctx, c)?;
            }
            other => return Err(ctx.err(c.offset, format!("unsupported element `<{other}>` in <scene> (supported: default, integrator, sensor, shape, emitter, bsdf, texture)"))),
        }
    }
    let sensor = sensor.ok_or_else(|| ctx.err(root.offset, "the scene has no <sensor>: lumos needs a camera"))?;
    sensor_camera(&ctx, sensor, &mut out)?;
    if !out.render.contains_key("integrator") {
        // Mitsuba's default integrator: `path` with unbounded depth.
        out.render.insert("integrator".into(), json!("path"));
        out.render.insert("max_depth".into(), json!(-1));
    }
    let mut scene = Map::new();
    scene.insert("film".into(), out.film.take().expect("the sensor sets the film"));
    scene.insert("camera".into(), out.camera.take().expect("the sensor sets the camera"));
    scene.insert("render".into(), Value::Object(std::mem::take(&mut out.render)));
    scene.insert("background".into(), out.background.take().unwrap_or(json!(0.0)));
    scene.insert("materials".into(), Value::Object(std::mem::take(&mut out.materials)));
    scene.insert("lights".into(), Value::Array(std::mem::take(&mut out.lights)));
    scene.insert("objects".into(), Value::Array(std::mem::take(&mut out.objects)));
    let locations = out.locations.iter().map(|(path, offset)| (path.clone(), lines.position(*offset))).collect();
    let base_dir = crate::base_dir(file);
    Ok(Imported { scene: Value::Object(scene), base_dir, source: Some(file.to_path_buf()), locations, notes: Vec::new(), gltf: None })
}

fn integrator(ctx: &Ctx<'_>, el: &Element, out: &mut Out) -> Result<()> {
    let p = Plugin::new(ctx, el)?;
    if out.render.contains_key("integrator") {
        return Err(ctx.err(el.offset, "a second <integrator>"));
    }
    match p.ty.as_str() {
        "path" | "volpath" | "ptracer" => {
            let depth = p.int(ctx, "max_depth")?.unwrap_or(-1);
            let lumos_depth = match depth {
                -1 => -1,
                d if d >= 1 => d - 1,
                d => return Err(ctx.err(p.prop("max_depth").map_or(el.offset, |e| e.offset), format!("expected `max_depth` >= 1 or -1 (unbounded), found {d}"))),
            };
            if p.bool(ctx, "hide_emitters")? == Some(true) {
                return Err(ctx.err(el.offset, "`hide_emitters` is not supported"));
            }
            // Mitsuba's particle tracer renders the image a path tracer does, from the lights:
            // lumos's bidirectional tracer is the one that joins light paths to the camera.
            out.render.insert("integrator".into(), json!(if p.ty == "ptracer" { "bdpt" } else { "path" }));
            out.render.insert("max_depth".into(), json!(lumos_depth));
            p.finish(ctx, &["rr_depth", "samples_per_pass"])?;
        }
        "direct" => {
            // Direct light with shadows and no recursion: lumos's whitted at depth 0.
            out.render.insert("integrator".into(), json!("whitted"));
            out.render.insert("max_depth".into(), json!(0));
            if let Some(n) = p.int(ctx, "emitter_samples")? {
                out.render.insert("light_samples".into(), json!(n.max(1)));
            }
            p.finish(ctx, &["bsdf_samples"])?;
        }
        other => return Err(ctx.err(el.offset, format!("unsupported integrator plugin `{other}`: expected path, volpath, ptracer or direct"))),
    }
    out.locations.push(("render".into(), el.offset));
    Ok(())
}

/// Vertical field of view (degrees) from Mitsuba's `fov` along `axis`, for a film of `aspect` = w/h.
pub fn vertical_fov(fov: f64, axis: &str, aspect: f64) -> Option<f64> {
    let t = (fov.to_radians() / 2.0).tan();
    let ty = match axis {
        "x" => t / aspect,
        "y" => t,
        "diagonal" => t / (aspect * aspect + 1.0).sqrt(),
        "smaller" if aspect >= 1.0 => t,
        "smaller" => t / aspect,
        "larger" if aspect >= 1.0 => t / aspect,
        "larger" => t,
        _ => return None,
    };
    Some(2.0 * ty.atan().to_degrees())
}

fn sensor_camera(ctx: &Ctx<'_>, el: &Element, out: &mut Out) -> Result<()> {
    let p = Plugin::new(ctx, el)?;
    if p.ty != "perspective" && p.ty != "thinlens" {
        return Err(ctx.err(el.offset, format!("unsupported sensor plugin `{}`: expected perspective or thinlens", p.ty)));
    }
    let (mut width, mut height) = (768, 576);
    for c in &p.children {
        match c.name.as_str() {
            "film" => (width, height) = film(ctx, c, out)?,
            "sampler" => sampler(ctx, c, out)?,
            other => return Err(ctx.err(c.offset, format!("unexpected `<{other}>` in a <sensor> (expected <film> and <sampler>)"))),
        }
    }
    if out.film.is_none() {
        // Mitsuba's default film; its default reconstruction filter is a Gaussian.
        out.film = Some(json!({ "width": width, "height": height, "filter": "gaussian" }));
    }
    if !out.render.contains_key("spp") {
        out.render.insert("spp".into(), json!(4));
    }
    let m = p.transform(ctx, "to_world")?;
    let position = apply_point(&m, [0.0; 3]);
    let (left, up, forward) = (apply_vector(&m, [1.0, 0.0, 0.0]), apply_vector(&m, [0.0, 1.0, 0.0]), apply_vector(&m, [0.0, 0.0, 1.0]));
    let (Some(forward), Some(up)) = (normalize(forward), normalize(up)) else {
        return Err(ctx.err(el.offset, "the sensor's `to_world` is degenerate"));
    };
    if dot(left, cross(up, forward)) < 0.0 {
        return Err(ctx.err(el.offset, "the sensor's `to_world` mirrors the image (a negative scale): not supported"));
    }
    let aspect = width as f64 / height as f64;
    let fov = match (p.float(ctx, "fov")?, p.string(ctx, "focal_length")?) {
        (Some(_), Some((_, at))) => return Err(ctx.err(at, "give either `fov` or `focal_length`, not both")),
        (Some(f), None) => {
            let axis = p.string(ctx, "fov_axis")?;
            let (axis, at) = axis.unwrap_or(("x".into(), el.offset));
            vertical_fov(f, &axis.to_ascii_lowercase(), aspect).ok_or_else(|| ctx.err(at, format!("unknown `fov_axis` `{axis}`: expected x, y, diagonal, smaller or larger")))?
        }
        (None, focal) => {
            let (text, at) = focal.unwrap_or(("50mm".into(), el.offset));
            let mm: f64 = text.trim().trim_end_matches("mm").trim().parse().ok().filter(|v: &f64| *v > 0.0).ok_or_else(|| ctx.err(at, format!("expected a focal length such as \"50mm\", found `{text}`")))?;
            // A 35 mm film's diagonal (Mitsuba's convention).
            let diagonal = 2.0 * (36f64.hypot(24.0) / (2.0 * mm)).atan().to_degrees();
            vertical_fov(diagonal, "diagonal", aspect).expect("a known axis")
        }
    };
    let look_at: [f64; 3] = std::array::from_fn(|i| position[i] + forward[i]);
    let mut camera = json!({ "type": "perspective", "position": position, "look_at": look_at, "up": up, "fov": fov });
    if p.ty == "thinlens" {
        let radius = p.float(ctx, "aperture_radius")?.ok_or_else(|| ctx.err(el.offset, "the `thinlens` sensor needs an `aperture_radius`"))?;
        // Mitsuba's default focus distance is the far clip plane's (10⁴).
        let far = p.float(ctx, "far_clip")?.unwrap_or(1e4);
        camera["aperture_radius"] = json!(radius);
        camera["focus_distance"] = json!(p.float(ctx, "focus_distance")?.unwrap_or(far));
    }
    // `focus_distance` of a pinhole `perspective` camera changes nothing.
    let ignored: &[&str] = if p.ty == "perspective" { &["near_clip", "far_clip", "shutter_open", "shutter_close", "focus_distance"] } else { &["near_clip", "far_clip", "shutter_open", "shutter_close"] };
    p.finish(ctx, ignored)?;
    out.camera = Some(camera);
    out.locations.push(("camera".into(), el.offset));
    Ok(())
}

fn film(ctx: &Ctx<'_>, el: &Element, out: &mut Out) -> Result<(u64, u64)> {
    let p = Plugin::new(ctx, el)?;
    if p.ty != "hdrfilm" {
        return Err(ctx.err(el.offset, format!("unsupported film plugin `{}`: expected hdrfilm", p.ty)));
    }
    let size = |name: &str, default: i64| -> Result<u64> {
        let v = p.int(ctx, name)?.unwrap_or(default);
        u64::try_from(v).ok().filter(|&v| v > 0).ok_or_else(|| ctx.err(p.prop(name).map_or(el.offset, |e| e.offset), format!("expected a positive `{name}`, found {v}")))
    };
    let (width, height) = (size("width", 768)?, size("height", 576)?);
    let mut filter = "gaussian";
    for c in &p.children {
        let f = match c.name.as_str() {
            "rfilter" => Plugin::new(ctx, c)?,
            other => return Err(ctx.err(c.offset, format!("unexpected `<{other}>` in a <film> (expected <rfilter>)"))),
        };
        filter = match f.ty.as_str() {
            "box" => "box",
            // Mitsuba's filters with their default parameters are lumos's (docs/mitsuba.md).
            "tent" | "gaussian" | "mitchell" | "lanczos" => {
                let (name, defaults): (&str, &[(&str, f64)]) = match f.ty.as_str() {
                    "tent" => ("triangle", &[("radius", 1.0)]),
                    "gaussian" => ("gaussian", &[("stddev", 0.5)]),
                    "mitchell" => ("mitchell", &[("B", 1.0 / 3.0), ("C", 1.0 / 3.0)]),
                    _ => ("lanczos", &[("lobes", 3.0)]),
                };
                for (key, default) in defaults {
                    if f.float(ctx, key)?.is_some_and(|v| (v - default).abs() > 1e-6) {
                        return Err(ctx.err(c.offset, format!("a `{}` rfilter with `{key}` other than Mitsuba's default {default:.4} is not supported", f.ty)));
                    }
                }
                name
            }
            other => return Err(ctx.err(c.offset, format!("unsupported rfilter plugin `{other}`: expected box, tent, gaussian, mitchell or lanczos"))),
        };
        f.finish(ctx, &[])?;
    }
    p.finish(ctx, &["pixel_format", "component_format", "file_format", "banner", "sample_border", "compensate"])?;
    out.film = Some(json!({ "width": width, "height": height, "filter": filter }));
    out.locations.push(("film".into(), el.offset));
    Ok((width, height))
}

fn sampler(ctx: &Ctx<'_>, el: &Element, out: &mut Out) -> Result<()> {
    let p = Plugin::new(ctx, el)?;
    if !["independent", "stratified", "multijitter", "orthogonal", "ldsampler"].contains(&p.ty.as_str()) {
        return Err(ctx.err(el.offset, format!("unsupported sampler plugin `{}`: expected independent, stratified, multijitter, orthogonal or ldsampler", p.ty)));
    }
    let spp = p.int(ctx, "sample_count")?.unwrap_or(4);
    if spp < 1 {
        return Err(ctx.err(p.prop("sample_count").map_or(el.offset, |e| e.offset), format!("expected a positive `sample_count`, found {spp}")));
    }
    out.render.insert("spp".into(), json!(spp));
    if let Some(seed) = p.int(ctx, "seed")? {
        out.render.insert("seed".into(), json!(seed.max(0)));
    }
    p.finish(ctx, &["jitter", "strength"])
}

/// Lumos quad corners of Mitsuba's rectangle [-1, 1]² (z = 0, normal +z) under `m`, with the
/// normal turned as Mitsuba turns it (the inverse transpose; `flip` reverses it).
fn rectangle(m: &Matrix, flip: bool) -> Value {
    let origin = apply_point(m, [-1.0, -1.0, 0.0]);
    let (mut u, mut v) = (apply_vector(m, [2.0, 0.0, 0.0]), apply_vector(m, [0.0, 2.0, 0.0]));
    if (det3(m) < 0.0) != flip {
        std::mem::swap(&mut u, &mut v);
    }
    json!({ "shape": "quad", "origin": origin, "edge_u": u, "edge_v": v })
}

fn matrix_value(m: &Matrix) -> Value {
    json!({ "matrix": m })
}

fn shape(ctx: &Ctx<'_>, el: &Element, out: &mut Out) -> Result<()> {
    let p = Plugin::new(ctx, el)?;
    let m = p.transform(ctx, "to_world")?;
    let flip = p.bool(ctx, "flip_normals")?.unwrap_or(false);
    let mut object = match p.ty.as_str() {
        "rectangle" => rectangle(&m, flip),
        "disk" => {
            let s = similarity_scale(&m, &[0, 1]).ok_or_else(|| ctx.err(el.offset, "a disk's `to_world` must keep it round (equal, orthogonal x and y scales)"))?;
            let n = apply_normal(&m, [0.0, 0.0, if flip { -1.0 } else { 1.0 }]).ok_or_else(|| ctx.err(el.offset, "the disk's `to_world` is degenerate"))?;
            json!({ "shape": "disc", "center": apply_point(&m, [0.0; 3]), "normal": n, "radius": s })
        }
        "sphere" => {
            let center = p.point(ctx, "center")?.unwrap_or([0.0; 3]);
            let radius = p.float(ctx, "radius")?.unwrap_or(1.0);
            let s = similarity_scale(&m, &[0, 1, 2]).ok_or_else(|| ctx.err(el.offset, "a sphere's `to_world` may only rotate, translate and scale uniformly (lumos has no ellipsoids)"))?;
            if flip {
                return Err(ctx.err(el.offset, "`flip_normals` on a sphere is not supported"));
            }
            json!({ "shape": "sphere", "center": apply_point(&m, center), "radius": radius * s })
        }
        "cube" | "obj" | "ply" => {
            if flip {
                return Err(ctx.err(el.offset, format!("`flip_normals` on a `{}` is not supported", p.ty)));
            }
            let mut o = if p.ty == "cube" {
                json!({ "shape": "box", "min": [-1.0, -1.0, -1.0], "max": [1.0, 1.0, 1.0] })
            } else {
                let (file, _) = p.string(ctx, "filename")?.ok_or_else(|| ctx.err(el.offset, format!("the `{}` shape needs a `filename` <string>", p.ty)))?;
                // `face_normals` asks for flat shading; lumos meshes use the file's normals (docs/mitsuba.md).
                p.bool(ctx, "face_normals")?;
                json!({ "shape": "mesh", "file": file })
            };
            if m != props::IDENTITY {
                o["transform"] = matrix_value(&m);
            }
            o
        }
        other => return Err(ctx.err(el.offset, format!("unsupported shape plugin `{other}`: expected rectangle, cube, sphere, disk, obj or ply"))),
    };
    // The material: a nested <bsdf>, a <ref> to a named one, or Mitsuba's default (diffuse 0.5);
    // an area emitter inside adds its radiance as the material's emission.
    let mut material: Option<Value> = None;
    let mut emission: Option<Value> = None;
    let bsdf_prop = p.prop("bsdf").into_iter();
    for c in p.children.iter().copied().chain(bsdf_prop) {
        match c.name.as_str() {
            "bsdf" | "ref" => {
                if material.is_some() {
                    return Err(ctx.err(c.offset, "a second BSDF in one shape"));
                }
                material = Some(if c.name == "ref" {
                    let (id, at) = ctx.required(c, "id")?;
                    match ctx.named.get(&id) {
                        Some(b) if b.name == "bsdf" => json!(id),
                        Some(b) => return Err(ctx.err(at, format!("`{id}` is a <{}>, expected a <bsdf>", b.name))),
                        None => return Err(ctx.err(at, format!("unknown reference `{id}`: no bsdf with this id"))),
                    }
                } else {
                    bsdf::material(ctx, c)?
                });
            }
            "emitter" => {
                let e = Plugin::new(ctx, c)?;
                if e.ty != "area" {
                    return Err(ctx.err(c.offset, format!("an emitter inside a shape must be `area`, found `{}`", e.ty)));
                }
                if emission.is_some() {
                    return Err(ctx.err(c.offset, "a second emitter in one shape"));
                }
                emission = Some(bsdf::color_param(ctx, &e, "radiance", None)?.ok_or_else(|| ctx.err(c.offset, "the `area` emitter needs a `radiance`"))?);
                e.finish(ctx, &[])?;
            }
            other => return Err(ctx.err(c.offset, format!("unexpected `<{other}>` in a <shape> (expected <bsdf>, <ref> or <emitter type=\"area\">)"))),
        }
    }
    let material = match (material, emission) {
        (m, None) => m.unwrap_or_else(|| json!({ "type": "diffuse" })),
        (m, Some(e)) => {
            let mut inline = match m {
                Some(Value::String(id)) => bsdf::material(ctx, ctx.named[&id])?,
                Some(v) => v,
                None => json!({ "type": "diffuse" }),
            };
            inline["emission"] = e;
            inline
        }
    };
    object["material"] = material;
    if let Some(id) = &p.id {
        object["name"] = json!(id);
    }
    p.finish(ctx, &["face_normals", "flip_tex_coords"])?;
    out.locations.push((format!("objects[{}]", out.objects.len()), el.offset));
    out.objects.push(object);
    Ok(())
}

fn over_pi(c: [f64; 3]) -> [f64; 3] {
    c.map(|v| v / PI)
}

/// A colour value (RGB or spectral) divided by π.
fn value_over_pi(v: Option<Value>) -> Value {
    match v {
        None => json!(over_pi([1.0; 3])),
        Some(Value::Array(a)) => Value::Array(a.into_iter().map(|x| json!(x.as_f64().unwrap_or(f64::NAN) / PI)).collect()),
        Some(Value::Number(n)) => json!(n.as_f64().unwrap_or(f64::NAN) / PI),
        Some(Value::Object(mut m)) => {
            let k = m.get("scale").and_then(Value::as_f64).unwrap_or(1.0);
            m.insert("scale".into(), json!(k / PI));
            Value::Object(m)
        }
        Some(other) => other,
    }
}

fn emitter(ctx: &Ctx<'_>, el: &Element, out: &mut Out) -> Result<()> {
    let p = Plugin::new(ctx, el)?;
    let m = p.transform(ctx, "to_world")?;
    let light = match p.ty.as_str() {
        "point" => {
            let position = match p.point(ctx, "position")? {
                Some(_) if m != props::IDENTITY => return Err(ctx.err(el.offset, "give either `position` or `to_world`, not both")),
                Some(pos) => pos,
                None => apply_point(&m, [0.0; 3]),
            };
            json!({ "type": "point", "position": position, "intensity": value_over_pi(p.color(ctx, "intensity")?) })
        }
        "spot" => {
            let cutoff = p.float(ctx, "cutoff_angle")?.unwrap_or(20.0);
            let beam = p.float(ctx, "beam_width")?.unwrap_or(cutoff * 0.75);
            if !(cutoff > 0.0 && cutoff < 180.0 && (0.0..=cutoff).contains(&beam)) {
                return Err(ctx.err(el.offset, format!("expected 0 < cutoff_angle < 180 and 0 <= beam_width <= cutoff_angle, found {cutoff} and {beam}")));
            }
            let direction = normalize(apply_vector(&m, [0.0, 0.0, 1.0])).ok_or_else(|| ctx.err(el.offset, "the spot light's `to_world` is degenerate"))?;
            json!({ "type": "spot", "position": apply_point(&m, [0.0; 3]), "direction": direction, "intensity": value_over_pi(p.color(ctx, "intensity")?), "cutoff": cutoff, "falloff_start": beam })
        }
        "directional" => {
            let direction = match p.point(ctx, "direction")? {
                Some(_) if m != props::IDENTITY => return Err(ctx.err(el.offset, "give either `direction` or `to_world`, not both")),
                Some(d) => d,
                None => apply_vector(&m, [0.0, 0.0, 1.0]),
            };
            let direction = normalize(direction).ok_or_else(|| ctx.err(el.offset, "expected a non-zero `direction`"))?;
            json!({ "type": "directional", "direction": direction, "intensity": value_over_pi(p.color(ctx, "irradiance")?) })
        }
        "constant" | "envmap" => {
            if out.background.is_some() {
                return Err(ctx.err(el.offset, "a second environment emitter (`constant` or `envmap`)"));
            }
            let background = if p.ty == "constant" {
                p.color(ctx, "radiance")?.unwrap_or(json!([1.0, 1.0, 1.0]))
            } else {
                let (file, _) = p.string(ctx, "filename")?.ok_or_else(|| ctx.err(el.offset, "the `envmap` emitter needs a `filename` <string>"))?;
                if p.float(ctx, "scale")?.is_some_and(|s| s != 1.0) {
                    return Err(ctx.err(p.prop("scale").map_or(el.offset, |e| e.offset), "an envmap `scale` other than 1 is not supported (scale the image instead)"));
                }
                json!({ "image": file, "rotate": envmap_rotation(&m).ok_or_else(|| ctx.err(el.offset, "an envmap's `to_world` may only rotate about +y in lumos"))? })
            };
            p.finish(ctx, &[])?;
            out.background = Some(background);
            out.locations.push(("background".into(), el.offset));
            return Ok(());
        }
        "area" => return Err(ctx.err(el.offset, "an `area` emitter belongs inside the <shape> that emits")),
        other => return Err(ctx.err(el.offset, format!("unsupported emitter plugin `{other}`: expected area, point, spot, directional, constant or envmap"))),
    };
    p.finish(ctx, &[])?;
    out.locations.push((format!("lights[{}]", out.lights.len()), el.offset));
    out.lights.push(light);
    Ok(())
}

/// The lumos `rotate` (degrees about +y) that shows an envmap as Mitsuba does under `m` (a
/// rotation by β about +y): Mitsuba looks up u = atan2(x, −z)/2π of the direction taken to the
/// map's frame, lumos u = (atan2(z, x) − rotate)/2π, and atan2(x, −z) = atan2(z, x) + 90°, so
/// rotate = −90° − β.
pub fn envmap_rotation(m: &Matrix) -> Option<f64> {
    let y = apply_vector(m, [0.0, 1.0, 0.0]);
    let scale = similarity_scale(m, &[0, 1, 2])?;
    let is_y = (y[0].abs() + y[2].abs()) <= 1e-6 * scale && y[1] > 0.0 && det3(m) > 0.0;
    is_y.then(|| -90.0 - m[0][2].atan2(m[0][0]).to_degrees())
}
