//! The preview model: what the page's WebGL2 renderer needs of a built scene, as JSON
//! (docs/studio.md, "The preview model"), plus the binary buffers of its meshes and images.
//!
//! It is made from the built scene, not from the description, so that every value is the one
//! `local` uses (colours resolved, transforms applied, spot cosines computed); `desc_path`
//! says where each part came from, for the page's edits.

use crate::session::Session;
use lumos_core::bsdf::{Bsdf, Material};
use lumos_core::light::Light;
use lumos_core::math::Vec3;
use lumos_core::scene::{ObjectKind, NO_LIGHT};
use lumos_core::shape::Shape;
use lumos_core::spectrum::{Spectral, Wavelengths};
use lumos_core::texture::{TexelFilter, Texture, TextureImage, Wrap};
use lumos_core::camera::Projection;
use lumos_core::Color;
use serde_json::{json, Value};
use std::sync::Arc;

/// Stand-in points per area light: an 8 × 8 stratified grid.
const AREA_POINTS: usize = 8;

fn v3(v: Vec3) -> Value {
    json!([v.x, v.y, v.z])
}

fn rgb(c: Color) -> Value {
    json!([c.r, c.g, c.b])
}

fn spectral(s: &Spectral) -> Value {
    rgb(s.rgb)
}

/// The model of `session`'s scene, and the images its textures refer to (by index).
pub fn preview(session: &Session) -> (Value, Vec<Arc<TextureImage>>) {
    let mut images: Vec<Arc<TextureImage>> = Vec::new();
    let scene = &session.loaded.scene;
    let origins = &session.origins;
    let config = &session.loaded.config;
    let texture = |t: &Texture, images: &mut Vec<Arc<TextureImage>>| -> Value {
        match t {
            Texture::Constant(s) => json!({"constant": spectral(s)}),
            Texture::Checker { even, odd, scale } => json!({"checker": {"even": spectral(even), "odd": spectral(odd), "scale": scale}}),
            Texture::Image(img) => {
                let index = images.iter().position(|i| Arc::ptr_eq(i, &img.image)).unwrap_or_else(|| {
                    images.push(img.image.clone());
                    images.len() - 1
                });
                let wrap = match img.wrap {
                    Wrap::Repeat => "repeat",
                    Wrap::Clamp => "clamp",
                };
                let filter = match img.filter {
                    TexelFilter::Bilinear => "bilinear",
                    TexelFilter::Nearest => "nearest",
                };
                json!({"image": index, "scale": img.scale, "wrap": wrap, "filter": filter})
            }
        }
    };
    let materials: Vec<Value> = scene
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let path = origins.materials.get(i).cloned();
            let desc_type = path.as_deref().and_then(|p| lookup(&session.desc, p)).and_then(|d| d.get("type")).and_then(Value::as_str).map(str::to_string);
            let mut v = material(m, &mut |t| texture(t, &mut images));
            v["desc_path"] = json!(path);
            v["desc_type"] = json!(desc_type);
            v
        })
        .collect();
    let mut meshes = Vec::new();
    let objects: Vec<Value> = scene
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let mut v = match o.kind {
                ObjectKind::Mesh(m) => {
                    let mesh = &scene.meshes[m as usize];
                    meshes.push(json!({"vertices": mesh.positions.len(), "triangles": mesh.indices.len(), "normals": !mesh.normals.is_empty(), "uvs": !mesh.uvs.is_empty()}));
                    json!({"kind": "mesh", "mesh": m})
                }
                ObjectKind::Shape(s) => match &scene.shapes[s as usize] {
                    Shape::Sphere(s) => json!({"kind": "sphere", "center": v3(s.center), "radius": s.radius}),
                    Shape::Quad(q) => json!({"kind": "quad", "origin": v3(q.origin), "edge_u": v3(q.edge_u), "edge_v": v3(q.edge_v), "normal": v3(q.normal())}),
                    Shape::Disc(d) => {
                        let f = d.frame();
                        json!({"kind": "disc", "center": v3(d.center), "normal": v3(f.n), "radius": d.radius, "tangent": v3(f.s), "bitangent": v3(f.t)})
                    }
                    Shape::Triangle { .. } => json!({"kind": "none"}),
                },
            };
            v["material"] = json!(o.material);
            v["desc_path"] = json!(origins.objects.get(i));
            v
        })
        .collect();
    let mut lights = Vec::new();
    for (i, l) in scene.lights.iter().enumerate() {
        let desc_path = origins.lights.get(i).cloned().or_else(|| {
            // An area light: a declared one's (`lights[N]`, whose object is `lights[N].shape`),
            // or the emissive object's path.
            let object = scene.objects.iter().position(|o| o.light != NO_LIGHT && o.light as usize == i).and_then(|k| origins.objects.get(k))?;
            Some(object.strip_suffix(".shape").filter(|p| p.starts_with("lights[")).unwrap_or(object).to_string())
        });
        let v = match l {
            Light::Ambient(_) => continue,
            Light::Directional(d) => json!({"type": "directional", "to_light": v3(d.to_light), "intensity": spectral(&d.intensity)}),
            Light::Point(p) => json!({
                "type": "point",
                "position": v3(p.position),
                "intensity": spectral(&p.intensity),
                "attenuation": p.attenuation,
                "range": p.range,
                "spot": p.spot.map(|s| json!({"axis": v3(s.axis), "cos_cutoff": s.cos_cutoff, "cos_falloff_start": s.cos_falloff_start, "exponent": s.exponent})),
                "profile": p.profile.as_ref().map(|profile| {
                    images.push(Arc::new(candela_table(|w| profile.candela(w))));
                    json!({"image": images.len() - 1})
                }),
            }),
            Light::Area(a) => {
                let mut points = Vec::new();
                let n = AREA_POINTS * AREA_POINTS;
                // The same number of points on every primitive would weigh a many-triangle
                // light by its triangles; pick primitives in proportion to area instead.
                for k in 0..n {
                    let u = [((k % AREA_POINTS) as f32 + 0.5) / AREA_POINTS as f32, ((k / AREA_POINTS) as f32 + 0.5) / AREA_POINTS as f32];
                    let shape = match &a.by_area {
                        Some(d) => &a.shapes[d.sample_discrete((k as f32 + 0.5) / n as f32).0],
                        None => &a.shapes[0],
                    };
                    let s = shape.sample_area(u, &scene.meshes);
                    let radiance = a.emission.eval(s.geometry.uv);
                    let weight = a.area / n as f32;
                    points.push(json!({"position": v3(s.geometry.p), "normal": v3(s.geometry.ng), "radiance_area": rgb(radiance * weight), "two_sided": a.two_sided}));
                }
                json!({"type": "area", "points": points})
            }
        };
        let mut v = v;
        v["desc_path"] = json!(desc_path);
        lights.push(v);
    }
    let cam = &scene.camera;
    let f = &cam.frame;
    let (kind, half_width, half_height) = match cam.projection {
        Projection::Perspective { half_width, half_height, .. } => ("perspective", half_width, half_height),
        Projection::Orthographic { half_width, half_height } => ("orthographic", half_width, half_height),
    };
    let dcam = &session.desc["camera"];
    let model = json!({
        "film": {
            "width": config.width, "height": config.height, "exposure": 0.0,
            "tonemap": config.tonemap.name(),
            "response": config.response.rgb_matrix().iter().flatten().copied().collect::<Vec<f32>>(),
        },
        "camera": {
            "type": kind, "position": v3(f.position), "forward": v3(f.forward), "right": v3(f.right), "up": v3(f.up),
            "half_width": half_width, "half_height": half_height,
            "look_at": dcam.get("look_at"), "fov": dcam.get("fov"), "height": dcam.get("height"), "up_hint": dcam.get("up"),
        },
        "background": rgb(background(session)),
        "ambient": spectral(&scene.ambient),
        "materials": materials,
        "textures": images.iter().map(|i| json!({"width": i.width(), "height": i.height()})).collect::<Vec<_>>(),
        "objects": objects,
        "meshes": meshes,
        "lights": lights,
        "integrator": config.integrator.name(),
        "spp": config.spp,
    });
    (model, images)
}

/// Texels of a photometric profile's candela table (`candela` toward unit directions), for the
/// preview: W × H over (φ, θ), θ from +y, bottom row first (v = θ/π, u = φ/2π with
/// φ = atan2(z, x) in [0, 2π)), as in docs/studio.md.
fn candela_table(candela: impl Fn(Vec3) -> f32) -> TextureImage {
    const W: usize = 360;
    const H: usize = 180;
    let mut texels = Vec::with_capacity(W * H);
    for row in 0..H {
        let j = H - 1 - row;
        let theta = std::f32::consts::PI * (j as f32 + 0.5) / H as f32;
        for i in 0..W {
            let phi = 2.0 * std::f32::consts::PI * (i as f32 + 0.5) / W as f32;
            let w = Vec3 { x: theta.sin() * phi.cos(), y: theta.cos(), z: theta.sin() * phi.sin() };
            let c = candela(w).max(0.0);
            texels.push(Color::new(c, c, c));
        }
    }
    TextureImage::from_top_row_first(W, H, &texels).expect("finite, non-negative texels")
}

/// The radiance of escaping rays: the background colour, or an environment map's mean over
/// directions (the preview shows a constant).
fn background(session: &Session) -> Color {
    let scene = &session.loaded.scene;
    if scene.environment.is_none() {
        return scene.background.rgb;
    }
    // The mean over a Fibonacci sphere of directions.
    let n = 1024;
    let mut sum = Color::BLACK;
    for i in 0..n {
        let z = 1.0 - (2.0 * i as f32 + 1.0) / n as f32;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = i as f32 * 2.399_963;
        let d = Vec3 { x: r * phi.cos(), y: z, z: r * phi.sin() };
        sum += Wavelengths::RGB.to_film(scene.escaped(d, &Wavelengths::RGB), false);
    }
    sum * (1.0 / n as f32)
}

/// A material as the preview shades it.
fn material(m: &Material, texture: &mut impl FnMut(&Texture) -> Value) -> Value {
    let emission = m.emission.as_ref().map(&mut *texture);
    let mut v = match &m.bsdf {
        Bsdf::Phong(p) => json!({"model": "phong", "ka": texture(&p.ka), "kd": texture(&p.kd), "ks": texture(&p.ks), "shininess": p.shininess, "normalized": p.normalized}),
        Bsdf::Pbr(p) => json!({
            "model": "pbr",
            "base_color": texture(&p.base_color),
            "metallic": p.metallic,
            "roughness": p.roughness,
            "transmission": p.transmission,
            "ior": p.ior.at(&Wavelengths::RGB),
            "metallic_roughness": p.metallic_roughness.as_ref().map(&mut *texture),
        }),
        Bsdf::Conductor(c) => match &c.ggx {
            Some(g) => json!({"model": "conductor", "eta": spectral(&c.eta), "k": spectral(&c.k), "alpha": g.alpha}),
            None => json!({"model": "none"}),
        },
        _ => json!({"model": "none"}),
    };
    v["emission"] = json!(emission);
    v["two_sided"] = json!(m.two_sided);
    v["normal_map"] = json!(m.normal_map.as_ref().map(&mut *texture));
    v
}

/// The value at a JSON path of the form `a.b[2].c` in `root`.
pub fn lookup<'a>(root: &'a Value, path: &str) -> Option<&'a Value> {
    let mut v = root;
    for part in path.split('.') {
        let (key, rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            v = v.get(key)?;
        }
        for index in rest.split('[').filter(|s| !s.is_empty()) {
            v = v.get(index.strip_suffix(']')?.parse::<usize>().ok()?)?;
        }
    }
    Some(v)
}

/// Mesh `index`'s buffers (docs/studio.md): counts, flags, positions, normals, uvs, indices.
pub fn mesh_bytes(session: &Session, index: usize) -> Option<Vec<u8>> {
    let mesh = session.loaded.scene.meshes.get(index)?;
    let (n, m) = (mesh.positions.len(), mesh.indices.len());
    let has_n = mesh.normals.len() == n && n > 0;
    let has_uv = mesh.uvs.len() == n && n > 0;
    let mut out = Vec::with_capacity(12 + n * 32 + m * 12);
    let flags = u32::from(has_n) | (u32::from(has_uv) << 1);
    for x in [n as u32, m as u32, flags] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    let mut put = |x: f32| out.extend_from_slice(&x.to_le_bytes());
    for p in &mesh.positions {
        put(p.x);
        put(p.y);
        put(p.z);
    }
    if has_n {
        for p in &mesh.normals {
            put(p.x);
            put(p.y);
            put(p.z);
        }
    }
    if has_uv {
        for uv in &mesh.uvs {
            put(uv[0]);
            put(uv[1]);
        }
    }
    for t in &mesh.indices {
        for &i in t {
            out.extend_from_slice(&i.to_le_bytes());
        }
    }
    Some(out)
}

/// An image's texels (docs/studio.md): width, height, then RGBA f32, bottom row first.
pub fn texture_bytes(image: &TextureImage) -> Vec<u8> {
    let (w, h) = (image.width(), image.height());
    let mut out = Vec::with_capacity(8 + w * h * 16);
    out.extend_from_slice(&(w as u32).to_le_bytes());
    out.extend_from_slice(&(h as u32).to_le_bytes());
    for j in 0..h {
        for i in 0..w {
            let c = image.texel(i, j);
            for x in [c.r, c.g, c.b, 1.0] {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::preview;
    use crate::session::Session;
    use serde_json::json;

    /// The model's film carries the scene's display transform (`film.tonemap`) and the camera's
    /// response as its RGB matrix, row-major: the identity by default, 2^stops times it for
    /// `camera.exposure: {"stops": s}`.
    #[test]
    fn the_film_carries_the_tonemap_and_the_response_matrix() {
        let mut session = Session::builtin("point-light").expect("a built-in scene");
        let film = preview(&session).0["film"].clone();
        assert_eq!(film["tonemap"], "clamp");
        assert_eq!(film["response"], json!([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]));
        assert_eq!(film["exposure"], 0.0);
        let mut desc = session.desc.clone();
        desc["camera"]["exposure"] = json!({"stops": 1});
        desc["film"]["tonemap"] = json!("agx");
        let edit = session.prepare_edit(desc).expect("a valid edit");
        session.apply(edit);
        let film = preview(&session).0["film"].clone();
        assert_eq!(film["tonemap"], "agx");
        assert_eq!(film["response"], json!([2.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0]));
        assert_eq!(film["exposure"], 0.0, "the exposure is in the response, not the display");
        // A white balance is a full matrix: the one the renderer applies, row by row.
        let mut desc = session.desc.clone();
        desc["film"]["white_balance"] = json!("A");
        session.apply(session.prepare_edit(desc).expect("a valid edit"));
        let m = session.loaded.config.response.rgb_matrix();
        let film = preview(&session).0["film"].clone();
        assert_eq!(film["response"], json!(m.iter().flatten().collect::<Vec<_>>()));
        assert!(m[0][1] != 0.0 && (m[2][2] / m[0][0]) > 1.5, "A → D65 boosts blue over red: {m:?}");
    }
}
