//! glTF 2.0 files (`.gltf` with its buffers, or `.glb`), read with the `gltf` crate into plain
//! data in world space: the triangles of every mesh instance of the default scene (node
//! transforms applied), the materials (metallic-roughness, `KHR_materials_emissive_strength`,
//! `KHR_materials_transmission`, `KHR_materials_ior`, `KHR_texture_transform`), the cameras
//! and the `KHR_lights_punctual` lights and `EXT_lights_ies` profiles, each placed by its node.
//! Reference: the glTF 2.0
//! specification (Khronos, 2021), §3.5 (nodes and transforms), §3.7 (meshes), §3.9 (materials),
//! and the extensions' specifications.
//!
//! Conventions (all in glTF's own terms; [`crate::import`] maps them to lumos): positions in
//! metres, a camera and a light look down their node's −z with +y up, texture coordinates have
//! v pointing down the image (row 0 at v = 0), colours are linear, light intensities are
//! photometric (lux for directional lights, candela for point and spot lights).

use crate::error::{Result, SceneError};
use crate::image_io::{decode_texture, TexelEncoding};
use crate::textures::ImageCache;
use lumos_core::bsdf::{Bsdf, Material, Pbr};
use lumos_core::math::{vec3, Vec3};
use lumos_core::shape::Mesh;
use lumos_core::texture::{ImageTexture, TexelFilter, Texture, TextureImage};
use lumos_core::Color;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A column-major 4×4 matrix, as glTF stores them (`m[column][row]`).
pub type Matrix = [[f32; 4]; 4];

/// The identity matrix.
pub const IDENTITY: Matrix = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

/// `a · b` for column-major matrices.
pub fn multiply(a: &Matrix, b: &Matrix) -> Matrix {
    let mut m = [[0.0; 4]; 4];
    for (c, column) in m.iter_mut().enumerate() {
        for (r, value) in column.iter_mut().enumerate() {
            *value = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    m
}

fn transform_point(m: &Matrix, p: [f32; 3]) -> Vec3 {
    let e = |r: usize| m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r];
    vec3(e(0), e(1), e(2))
}

fn transform_vector(m: &Matrix, v: [f32; 3]) -> Vec3 {
    let e = |r: usize| m[0][r] * v[0] + m[1][r] * v[1] + m[2][r] * v[2];
    vec3(e(0), e(1), e(2))
}

/// The upper 3×3 block's determinant.
fn determinant3(m: &Matrix) -> f32 {
    m[0][0] * (m[1][1] * m[2][2] - m[2][1] * m[1][2]) - m[1][0] * (m[0][1] * m[2][2] - m[2][1] * m[0][2]) + m[2][0] * (m[0][1] * m[1][2] - m[1][1] * m[0][2])
}

/// The inverse transpose of the upper 3×3 block (for normals), as rows; `None` if singular.
fn normal_matrix(m: &Matrix) -> Option<[[f32; 3]; 3]> {
    let det = determinant3(m);
    if det.abs() <= 1e-30 || !det.is_finite() {
        return None;
    }
    // Row r of the inverse transpose is the cofactor row r / det (a[i][j] = row i, column j).
    let a = |r: usize, c: usize| m[c][r];
    let cof = |r: usize, c: usize| {
        let (r1, r2) = ((r + 1) % 3, (r + 2) % 3);
        let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
        a(r1, c1) * a(r2, c2) - a(r1, c2) * a(r2, c1)
    };
    Some([0, 1, 2].map(|r| [0, 1, 2].map(|c| cof(r, c) / det)))
}

/// The texture transform of `KHR_texture_transform`: uv' = T(offset) · R(rotation) · S(scale) · uv.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Translation.
    pub offset: [f32; 2],
    /// Rotation in radians (counter-clockwise in uv space as the extension defines it).
    pub rotation: f32,
    /// Scale.
    pub scale: [f32; 2],
}

impl UvTransform {
    /// No transform.
    pub const IDENTITY: UvTransform = UvTransform { offset: [0.0, 0.0], rotation: 0.0, scale: [1.0, 1.0] };

    /// The transformed coordinates.
    pub fn apply(&self, [u, v]: [f32; 2]) -> [f32; 2] {
        let (s, c) = self.rotation.sin_cos();
        let (x, y) = (u * self.scale[0], v * self.scale[1]);
        // The extension's rotation matrix: [cos, sin; −sin, cos].
        [c * x + s * y + self.offset[0], -s * x + c * y + self.offset[1]]
    }
}

/// How a texture repeats outside [0, 1]: lumos's wrap modes (glTF's mirrored repeat, which
/// lumos does not have, becomes `Repeat`).
pub use lumos_core::texture::Wrap;

/// A material's use of a texture.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`GltfFile::images`].
    pub image: usize,
    /// Which set of texture coordinates (`TEXCOORD_n`) it reads.
    pub tex_coord: u32,
    /// Its `KHR_texture_transform`, if any.
    pub transform: Option<UvTransform>,
    /// Wrapping in u (glTF's s) and v (t).
    pub wrap: [Wrap; 2],
    /// Whether the sampler asks for nearest-texel magnification.
    pub nearest: bool,
}

/// Where an image's bytes are.
#[derive(Clone, Debug, PartialEq)]
pub enum ImageSource {
    /// A file beside the glTF file.
    File(PathBuf),
    /// Encoded bytes inside the file (a buffer view or a data URI), with their MIME type.
    Embedded {
        /// The encoded image (PNG or JPEG).
        bytes: Vec<u8>,
        /// `image/png` or `image/jpeg`.
        mime: String,
    },
}

/// A metallic-roughness material with the extensions lumos reads.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfMaterial {
    /// Its name (or `material<index>`).
    pub name: String,
    /// Base colour factor, RGBA (alpha is read but lumos renders every surface opaque).
    pub base_color: [f32; 4],
    /// Base colour texture (sRGB), multiplied by the factor.
    pub base_color_texture: Option<TextureRef>,
    /// Metalness factor.
    pub metallic: f32,
    /// Perceptual roughness factor.
    pub roughness: f32,
    /// Metallic-roughness texture (linear; G = roughness, B = metalness), multiplied by the factors.
    pub metallic_roughness_texture: Option<TextureRef>,
    /// Tangent-space normal texture and its scale.
    pub normal_texture: Option<(TextureRef, f32)>,
    /// Emissive factor × `KHR_materials_emissive_strength`.
    pub emissive: [f32; 3],
    /// Emissive texture (sRGB), multiplied by `emissive`.
    pub emissive_texture: Option<TextureRef>,
    /// `KHR_materials_transmission` factor (0 without the extension).
    pub transmission: f32,
    /// `KHR_materials_ior` (1.5 without the extension).
    pub ior: f32,
    /// `doubleSided`.
    pub double_sided: bool,
}

impl GltfMaterial {
    /// The texture coordinates all of its textures are read with (lumos meshes have one set):
    /// the set and transform of its base colour texture (else of its emissive, metallic-roughness
    /// or normal texture), and whether every texture agrees with them.
    pub fn uv_choice(&self) -> (u32, UvTransform, bool) {
        let all = [self.base_color_texture.as_ref(), self.emissive_texture.as_ref(), self.metallic_roughness_texture.as_ref(), self.normal_texture.as_ref().map(|n| &n.0)];
        let leading = all.iter().flatten().next();
        let (set, transform) = leading.map_or((0, UvTransform::IDENTITY), |r| (r.tex_coord, r.transform.unwrap_or(UvTransform::IDENTITY)));
        let agree = all.iter().flatten().all(|r| r.tex_coord == set && r.transform.unwrap_or(UvTransform::IDENTITY) == transform);
        (set, transform, agree)
    }

    /// The material of a primitive without one (glTF §3.9.6: the default material).
    pub fn default_material() -> GltfMaterial {
        GltfMaterial {
            name: "default".into(),
            base_color: [1.0; 4],
            base_color_texture: None,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            emissive: [0.0; 3],
            emissive_texture: None,
            transmission: 0.0,
            ior: 1.5,
            double_sided: false,
        }
    }
}

/// The triangles of one primitive of one mesh instance, in world space.
#[derive(Clone, Debug)]
pub struct GltfPrimitive {
    /// `mesh name/primitive index` (for messages and object names).
    pub name: String,
    /// Positions, normals (if the primitive has them), `TEXCOORD_0` and `TEXCOORD_1` if present
    /// (glTF orientation, v down), and triangles, winding as the file means it (swapped where the
    /// node's transform mirrors).
    pub mesh: Mesh,
    /// `TEXCOORD_1`, if present (same length as the positions).
    pub uvs1: Vec<[f32; 2]>,
    /// Index into [`GltfFile::materials`], or `None` for the default material.
    pub material: Option<usize>,
}

/// A camera placed by its node.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfCamera {
    /// Its name.
    pub name: String,
    /// Camera position.
    pub position: Vec3,
    /// Unit view direction (the node's −z).
    pub forward: Vec3,
    /// Unit up direction (the node's +y).
    pub up: Vec3,
    /// The projection.
    pub projection: GltfProjection,
}

/// A camera's projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GltfProjection {
    /// Vertical field of view in radians, and the aspect ratio (width / height) if the file gives one.
    Perspective {
        /// Vertical field of view (radians).
        yfov: f32,
        /// Width / height.
        aspect: Option<f32>,
    },
    /// Half the visible width and height.
    Orthographic {
        /// Half width.
        xmag: f32,
        /// Half height.
        ymag: f32,
    },
}

/// A `KHR_lights_punctual` light placed by its node.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfLight {
    /// Its name.
    pub name: String,
    /// Which kind, with the spot cone angles (radians).
    pub kind: GltfLightKind,
    /// Linear RGB colour.
    pub color: [f32; 3],
    /// Photometric intensity: lux (directional) or candela (point, spot).
    pub intensity: f32,
    /// Range, if given.
    pub range: Option<f32>,
    /// Position (ignored for directional lights).
    pub position: Vec3,
    /// Unit direction the light shines in (the node's −z; ignored for point lights).
    pub direction: Vec3,
}

/// Where an `EXT_lights_ies` profile's IES text is.
#[derive(Clone, Debug, PartialEq)]
pub enum IesSource {
    /// A file: its `uri`, percent-escapes decoded, relative to the glTF file's folder.
    Uri(String),
    /// Text embedded in the file (a `bufferView` or a `data:` URI).
    Text(String),
}

/// An `EXT_lights_ies` light profile instance placed by its node.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfIesLight {
    /// Its name (the node's, else `ies<node index>`).
    pub name: String,
    /// The profile.
    pub profile: IesSource,
    /// Its `multiplier` (1).
    pub multiplier: f32,
    /// Its `color` (linear RGB, clamped to [0, 1]; white).
    pub color: [f32; 3],
    /// Position.
    pub position: Vec3,
    /// The profile's nadir (γ = 0): the node's −z.
    pub direction: Vec3,
    /// The C = 0° half-plane: the node's +x.
    pub c0: Vec3,
}

/// The light kinds of `KHR_lights_punctual`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GltfLightKind {
    /// At infinity, shining along `direction`.
    Directional,
    /// Shining in all directions from `position`.
    Point,
    /// A cone: full intensity inside `inner`, none outside `outer` (half-angles, radians).
    Spot {
        /// Inner cone half-angle.
        inner: f32,
        /// Outer cone half-angle.
        outer: f32,
    },
}

/// What a glTF file holds, in world space.
#[derive(Clone, Debug, Default)]
pub struct GltfFile {
    /// Every triangle primitive of every mesh instance of the scene.
    pub primitives: Vec<GltfPrimitive>,
    /// The materials, by glTF index.
    pub materials: Vec<GltfMaterial>,
    /// The images, by glTF index.
    pub images: Vec<ImageSource>,
    /// The cameras, in node order.
    pub cameras: Vec<GltfCamera>,
    /// The lights, in node order.
    pub lights: Vec<GltfLight>,
    /// The profiles of the `EXT_lights_ies` extension, by index.
    pub ies_profiles: Vec<IesSource>,
    /// The `EXT_lights_ies` lights, in node order.
    pub ies_lights: Vec<GltfIesLight>,
}

fn error(file: &Path, json_path: &str, message: impl std::fmt::Display) -> SceneError {
    SceneError::at(json_path, format!("`{}`: {message}", file.display()))
}

/// Decodes a `data:` URI's base64 payload.
fn data_uri(uri: &str) -> Option<Vec<u8>> {
    use base64::Engine;
    let rest = uri.strip_prefix("data:")?;
    let (_, payload) = rest.split_once(";base64,")?;
    base64::engine::general_purpose::STANDARD.decode(payload).ok()
}

/// Resolves a relative URI (percent-escapes decoded) against the glTF file's folder.
fn uri_path(base: &Path, uri: &str) -> PathBuf {
    let mut decoded = Vec::with_capacity(uri.len());
    let bytes = uri.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let Ok(b) = u8::from_str_radix(&uri[i + 1..i + 3], 16) {
                decoded.push(b);
                i += 3;
                continue;
            }
        }
        decoded.push(bytes[i]);
        i += 1;
    }
    base.join(String::from_utf8_lossy(&decoded).as_ref())
}

/// Checks what the `gltf` crate's validation would index without checking (gltf-json 1.4.1
/// reads each primitive's POSITION accessor before it validates the index, and panics on a bad
/// one): every POSITION names an existing accessor.
fn check_positions(root: &gltf::json::Root) -> std::result::Result<(), String> {
    let accessors = root.accessors.len();
    let positions = gltf::json::validation::Checked::Valid(gltf::json::mesh::Semantic::Positions);
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            if let Some(position) = primitive.attributes.get(&positions) {
                if position.value() >= accessors {
                    return Err(format!("meshes[{m}].primitives[{p}].attributes.POSITION: {} is not an accessor index (the file has {accessors})", position.value()));
                }
            }
        }
    }
    Ok(())
}

/// Reads `file` (`.gltf` or `.glb`); `json_path` names the scene key that refers to it in messages.
pub fn read(file: &Path, json_path: &str) -> Result<GltfFile> {
    let bytes = std::fs::read(file).map_err(|e| error(file, json_path, format!("cannot read the file: {e}")))?;
    let invalid = |e: &dyn std::fmt::Display| error(file, json_path, format!("not a valid glTF 2.0 file: {e}"));
    // The gltf crate subtracts the header's size from the length the header declares unchecked.
    if bytes.starts_with(b"glTF") {
        match bytes.get(8..12) {
            Some(l) if u32::from_le_bytes([l[0], l[1], l[2], l[3]]) >= 12 => {}
            Some(l) => return Err(invalid(&format!("the GLB header declares a length of {} bytes, less than the header's own 12", u32::from_le_bytes([l[0], l[1], l[2], l[3]])))),
            None => return Err(invalid(&"the GLB header is truncated (12 bytes expected)")),
        }
    }
    // Parsed once; validated after the check its validation needs.
    let gltf::Gltf { document, blob } = gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| invalid(&e))?;
    check_positions(document.as_json()).map_err(|e| invalid(&e))?;
    let gltf = gltf::Gltf { document: gltf::Document::from_json(document.into_json()).map_err(|e| invalid(&e))?, blob };
    let base = crate::base_dir(file);
    // Buffers: the GLB's binary chunk, data URIs or files.
    let mut buffers = Vec::new();
    for buffer in gltf.document.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| error(file, json_path, format!("buffers[{}] refers to a binary chunk the file does not have", buffer.index())))?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => data_uri(uri).ok_or_else(|| error(file, json_path, format!("buffers[{}]: a data URI that is not base64", buffer.index())))?,
            gltf::buffer::Source::Uri(uri) => {
                let path = uri_path(&base, uri);
                std::fs::read(&path).map_err(|e| error(file, json_path, format!("buffers[{}]: cannot read `{}`: {e}", buffer.index(), path.display())))?
            }
        };
        if data.len() < buffer.length() {
            return Err(error(file, json_path, format!("buffers[{}] holds {} bytes, fewer than its byteLength {}", buffer.index(), data.len(), buffer.length())));
        }
        buffers.push(data);
    }
    // Views must lie inside their buffers and accessors inside their views (the readers and the
    // image slices would panic otherwise); the sums are checked, so absurd sizes cannot wrap.
    for view in gltf.document.views() {
        if view.offset().checked_add(view.length()).is_none_or(|end| end > buffers[view.buffer().index()].len()) {
            return Err(error(file, json_path, format!("bufferViews[{}] reaches past the end of its buffer", view.index())));
        }
    }
    for accessor in gltf.document.accessors() {
        let Some(view) = accessor.view() else { continue };
        let element = accessor.size();
        let stride = view.stride().unwrap_or(element);
        // glTF requires count ≥ 1 and a stride of at least one element; the gltf crate's reader
        // assumes both (it computes count − 1, and asserts the stride).
        if accessor.count() == 0 {
            return Err(error(file, json_path, format!("accessors[{}] has count 0 (glTF requires at least 1)", accessor.index())));
        }
        if stride < element {
            return Err(error(file, json_path, format!("accessors[{}]: its bufferView's byteStride {stride} is less than its element size {element}", accessor.index())));
        }
        let needed = stride.checked_mul(accessor.count() - 1).and_then(|b| b.checked_add(accessor.offset())).and_then(|b| b.checked_add(element));
        if needed.is_none_or(|n| n > view.length()) {
            return Err(error(file, json_path, format!("accessors[{}] reaches past the end of its buffer", accessor.index())));
        }
        if accessor.sparse().is_some() {
            return Err(error(file, json_path, format!("accessors[{}] is sparse, which lumos does not read", accessor.index())));
        }
    }
    // gltf's Image::source unwraps both: an image needs a `uri` or a `bufferView` with its
    // `mimeType` (glTF 2.0 §5.17).
    for (i, image) in gltf.document.as_json().images.iter().enumerate() {
        if image.buffer_view.is_some() && image.mime_type.is_none() {
            return Err(error(file, json_path, format!("images[{i}] names a bufferView but no mimeType")));
        }
        if image.buffer_view.is_none() && image.uri.is_none() {
            return Err(error(file, json_path, format!("images[{i}] has neither a uri nor a bufferView")));
        }
    }
    let images = gltf
        .document
        .images()
        .map(|image| match image.source() {
            gltf::image::Source::View { view, mime_type } => {
                let data = &buffers[view.buffer().index()][view.offset()..view.offset() + view.length()];
                Ok(ImageSource::Embedded { bytes: data.to_vec(), mime: mime_type.to_string() })
            }
            gltf::image::Source::Uri { uri, mime_type } if uri.starts_with("data:") => {
                let bytes = data_uri(uri).ok_or_else(|| error(file, json_path, format!("images[{}]: a data URI that is not base64", image.index())))?;
                let mime = mime_type.map(str::to_string).or_else(|| uri.strip_prefix("data:").and_then(|r| r.split_once(';')).map(|(m, _)| m.to_string())).unwrap_or_default();
                Ok(ImageSource::Embedded { bytes, mime })
            }
            gltf::image::Source::Uri { uri, .. } => Ok(ImageSource::File(uri_path(&base, uri))),
        })
        .collect::<Result<Vec<_>>>()?;
    let materials = gltf.document.materials().map(material).collect();
    let ies_profiles = ies_profiles(&gltf.document, &buffers).map_err(|m| error(file, json_path, m))?;
    let mut out = GltfFile { images, materials, ies_profiles, ..Default::default() };
    let scene = gltf.document.default_scene().or_else(|| gltf.document.scenes().next());
    if let Some(scene) = scene {
        for node in scene.nodes() {
            visit(file, json_path, &node, &IDENTITY, &buffers, &mut out, 0)?;
        }
    }
    Ok(out)
}

/// The top-level `EXT_lights_ies.lights`: each a `uri` (a file or a data URI) or a `bufferView`
/// with `mimeType` "application/x-ies-lm-63".
fn ies_profiles(document: &gltf::Document, buffers: &[Vec<u8>]) -> std::result::Result<Vec<IesSource>, String> {
    let Some(ext) = document.extension_value("EXT_lights_ies") else { return Ok(Vec::new()) };
    let Some(lights) = ext.get("lights").and_then(|l| l.as_array()) else { return Err("extensions.EXT_lights_ies: expected `lights`, an array of light profiles".into()) };
    let views: Vec<gltf::buffer::View> = document.views().collect();
    lights
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let at = format!("extensions.EXT_lights_ies.lights[{i}]");
            match (l.get("uri").and_then(|u| u.as_str()), l.get("bufferView")) {
                (Some(uri), None) if uri.starts_with("data:") => data_uri(uri).map(|b| IesSource::Text(crate::photometric::profile_text(b))).ok_or_else(|| format!("{at}.uri: a data URI that is not base64")),
                (Some(uri), None) => Ok(IesSource::Uri(uri_path(Path::new(""), uri).to_string_lossy().into_owned())),
                (None, Some(v)) => {
                    let view = v.as_u64().and_then(|v| views.get(v as usize)).ok_or_else(|| format!("{at}.bufferView: expected the index of one of the file's {} buffer views", views.len()))?;
                    if l.get("mimeType").and_then(|m| m.as_str()) != Some("application/x-ies-lm-63") {
                        return Err(format!("{at}: a profile in a bufferView needs `mimeType` \"application/x-ies-lm-63\""));
                    }
                    Ok(IesSource::Text(crate::photometric::profile_text(buffers[view.buffer().index()][view.offset()..view.offset() + view.length()].to_vec())))
                }
                _ => Err(format!("{at}: expected exactly one of `uri` or `bufferView`")),
            }
        })
        .collect()
}

/// A node's `EXT_lights_ies` instance: (profile index, multiplier, colour), validated.
fn ies_instance(node: &gltf::Node, profiles: usize) -> std::result::Result<Option<(usize, f32, [f32; 3])>, String> {
    let Some(ext) = node.extension_value("EXT_lights_ies") else { return Ok(None) };
    let at = format!("nodes[{}].extensions.EXT_lights_ies", node.index());
    let light = ext.get("light").and_then(|l| l.as_u64()).filter(|&l| (l as usize) < profiles).ok_or_else(|| format!("{at}.light: expected the index of one of the file's {profiles} light profiles"))? as usize;
    let multiplier = match ext.get("multiplier") {
        None => 1.0,
        Some(m) => m.as_f64().filter(|m| m.is_finite() && *m >= 0.0).ok_or_else(|| format!("{at}.multiplier: expected a number >= 0"))? as f32,
    };
    let color = match ext.get("color") {
        None => [1.0; 3],
        Some(c) => {
            let v: Vec<f64> = c.as_array().map(|a| a.iter().filter_map(|x| x.as_f64()).filter(|x| x.is_finite()).collect()).unwrap_or_default();
            if v.len() != 3 || c.as_array().map_or(0, Vec::len) != 3 {
                return Err(format!("{at}.color: expected [r, g, b], three numbers"));
            }
            [v[0].clamp(0.0, 1.0) as f32, v[1].clamp(0.0, 1.0) as f32, v[2].clamp(0.0, 1.0) as f32]
        }
    };
    Ok(Some((light, multiplier, color)))
}

/// The wrapping of a sampler, in u and v.
fn wraps(sampler: &gltf::texture::Sampler) -> [Wrap; 2] {
    let wrap = |w: gltf::texture::WrappingMode| if w == gltf::texture::WrappingMode::ClampToEdge { Wrap::Clamp } else { Wrap::Repeat };
    [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())]
}

fn texture_ref(info: &gltf::texture::Info) -> TextureRef {
    let texture = info.texture();
    let image = texture.source().index();
    let sampler = texture.sampler();
    let transform = info.texture_transform().map(|t| UvTransform { offset: t.offset(), rotation: t.rotation(), scale: t.scale() });
    let tex_coord = info.texture_transform().and_then(|t| t.tex_coord()).unwrap_or(info.tex_coord());
    TextureRef { image, tex_coord, transform, wrap: wraps(&sampler), nearest: sampler.mag_filter() == Some(gltf::texture::MagFilter::Nearest) }
}

fn material(m: gltf::Material) -> GltfMaterial {
    let pbr = m.pbr_metallic_roughness();
    let strength = m.emissive_strength().unwrap_or(1.0);
    let transmission = m.transmission();
    GltfMaterial {
        name: m.name().map_or_else(|| format!("material{}", m.index().unwrap_or(0)), str::to_string),
        base_color: pbr.base_color_factor(),
        base_color_texture: pbr.base_color_texture().as_ref().map(texture_ref),
        metallic: pbr.metallic_factor(),
        roughness: pbr.roughness_factor(),
        metallic_roughness_texture: pbr.metallic_roughness_texture().as_ref().map(texture_ref),
        normal_texture: m.normal_texture().map(|n| {
            let texture = n.texture();
            (TextureRef { image: texture.source().index(), tex_coord: n.tex_coord(), transform: None, wrap: wraps(&texture.sampler()), nearest: false }, n.scale())
        }),
        emissive: m.emissive_factor().map(|e| e * strength),
        emissive_texture: m.emissive_texture().as_ref().map(texture_ref),
        transmission: transmission.as_ref().map_or(0.0, |t| t.transmission_factor()),
        ior: m.ior().unwrap_or(1.5),
        double_sided: m.double_sided(),
    }
}

/// Nodes nest at most this deep (a guard against cycles, which validation also rejects).
const MAX_NODE_DEPTH: usize = 256;

fn visit(file: &Path, json_path: &str, node: &gltf::Node, parent: &Matrix, buffers: &[Vec<u8>], out: &mut GltfFile, depth: usize) -> Result<()> {
    if depth > MAX_NODE_DEPTH {
        return Err(error(file, json_path, format!("nodes nest deeper than {MAX_NODE_DEPTH} levels (a cycle?)")));
    }
    let world = multiply(parent, &node.transform().matrix());
    if world.iter().flatten().any(|x| !x.is_finite()) {
        return Err(error(file, json_path, format!("nodes[{}] has a non-finite transform", node.index())));
    }
    let name = |prefix: &str| node.name().map_or_else(|| format!("{prefix}{}", node.index()), str::to_string);
    let origin = transform_point(&world, [0.0; 3]);
    let axis = |v: [f32; 3]| transform_vector(&world, v).normalize();
    if let Some(mesh) = node.mesh() {
        for primitive in mesh.primitives() {
            if let Some(p) = read_primitive(file, json_path, &mesh, &primitive, &world, buffers)? {
                out.primitives.push(p);
            }
        }
    }
    if let Some(camera) = node.camera() {
        let projection = match camera.projection() {
            gltf::camera::Projection::Perspective(p) => GltfProjection::Perspective { yfov: p.yfov(), aspect: p.aspect_ratio() },
            gltf::camera::Projection::Orthographic(o) => GltfProjection::Orthographic { xmag: o.xmag(), ymag: o.ymag() },
        };
        out.cameras.push(GltfCamera { name: camera.name().map_or_else(|| name("camera"), str::to_string), position: origin, forward: axis([0.0, 0.0, -1.0]), up: axis([0.0, 1.0, 0.0]), projection });
    }
    if let Some(light) = node.light() {
        let kind = match light.kind() {
            gltf::khr_lights_punctual::Kind::Directional => GltfLightKind::Directional,
            gltf::khr_lights_punctual::Kind::Point => GltfLightKind::Point,
            gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => GltfLightKind::Spot { inner: inner_cone_angle, outer: outer_cone_angle },
        };
        out.lights.push(GltfLight { name: light.name().map_or_else(|| name("light"), str::to_string), kind, color: light.color(), intensity: light.intensity(), range: light.range(), position: origin, direction: axis([0.0, 0.0, -1.0]) });
    }
    if let Some((light, multiplier, color)) = ies_instance(node, out.ies_profiles.len()).map_err(|m| error(file, json_path, m))? {
        out.ies_lights.push(GltfIesLight { name: name("ies"), profile: out.ies_profiles[light].clone(), multiplier, color, position: origin, direction: axis([0.0, 0.0, -1.0]), c0: axis([1.0, 0.0, 0.0]) });
    }
    for child in node.children() {
        visit(file, json_path, &child, &world, buffers, out, depth + 1)?;
    }
    Ok(())
}

fn read_primitive(file: &Path, json_path: &str, mesh: &gltf::Mesh, primitive: &gltf::Primitive, world: &Matrix, buffers: &[Vec<u8>]) -> Result<Option<GltfPrimitive>> {
    use gltf::mesh::Mode;
    let name = format!("{}/{}", mesh.name().map_or_else(|| format!("mesh{}", mesh.index()), str::to_string), primitive.index());
    let here = format!("meshes[{}].primitives[{}]", mesh.index(), primitive.index());
    let mode = primitive.mode();
    if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
        // Points and lines have no area: nothing to render.
        return Ok(None);
    }
    check_accessor_types(primitive).map_err(|m| error(file, json_path, format!("{here}: {m}")))?;
    let reader = primitive.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<[f32; 3]> = reader.read_positions().ok_or_else(|| error(file, json_path, format!("{here} has no POSITION attribute")))?.collect();
    let n = positions.len();
    let normals: Vec<[f32; 3]> = reader.read_normals().map(|r| r.collect()).unwrap_or_default();
    let uvs: Vec<[f32; 2]> = reader.read_tex_coords(0).map(|r| r.into_f32().collect()).unwrap_or_default();
    let uvs1: Vec<[f32; 2]> = reader.read_tex_coords(1).map(|r| r.into_f32().collect()).unwrap_or_default();
    let corners: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if let Some(&bad) = corners.iter().find(|&&i| i as usize >= n) {
        return Err(error(file, json_path, format!("{here}: index {bad} is out of range ({n} vertices)")));
    }
    let mut triangles: Vec<[u32; 3]> = match mode {
        Mode::Triangles => corners.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        // Strips alternate winding (glTF §3.7.2.1); fans share the first vertex.
        Mode::TriangleStrip => (2..corners.len()).map(|i| if i % 2 == 0 { [corners[i - 2], corners[i - 1], corners[i]] } else { [corners[i - 1], corners[i - 2], corners[i]] }).collect(),
        _ => (2..corners.len()).map(|i| [corners[0], corners[i - 1], corners[i]]).collect(),
    };
    // Degenerate triangles (repeated indices, as strips use for restarts) cover nothing.
    triangles.retain(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    if triangles.is_empty() {
        return Ok(None);
    }
    let mirrored = determinant3(world) < 0.0;
    if mirrored {
        // A mirroring transform flips the winding (glTF §3.7.4): keep front faces in front.
        for t in &mut triangles {
            t.swap(1, 2);
        }
    }
    let positions: Vec<Vec3> = positions.iter().map(|&p| transform_point(world, p)).collect();
    if positions.iter().any(|p| !p.is_finite()) {
        return Err(error(file, json_path, format!("{here} has a non-finite vertex position")));
    }
    let normals = match (normals.len() == n, normal_matrix(world)) {
        (true, Some(nm)) => normals.iter().map(|v| vec3(nm[0][0] * v[0] + nm[0][1] * v[1] + nm[0][2] * v[2], nm[1][0] * v[0] + nm[1][1] * v[1] + nm[1][2] * v[2], nm[2][0] * v[0] + nm[2][1] * v[1] + nm[2][2] * v[2]).normalize()).collect(),
        _ => Vec::new(),
    };
    let normals = if normals.iter().all(|v: &Vec3| v.is_finite()) { normals } else { Vec::new() };
    let uvs = if uvs.len() == n && uvs.iter().flatten().all(|x| x.is_finite()) { uvs } else { Vec::new() };
    let uvs1 = if uvs1.len() == n && uvs1.iter().flatten().all(|x| x.is_finite()) { uvs1 } else { Vec::new() };
    Ok(Some(GltfPrimitive { name, mesh: Mesh { positions, normals, uvs, indices: triangles }, uvs1, material: primitive.material().index() }))
}

/// Refuses accessors whose component type or shape glTF does not allow for their use (the
/// gltf crate's readers assume the allowed ones, and its validation does not check them).
fn check_accessor_types(primitive: &gltf::Primitive) -> std::result::Result<(), String> {
    use gltf::accessor::{DataType as D, Dimensions as Dim};
    use gltf::mesh::Semantic;
    let refuse = |what: String, a: &gltf::Accessor, expected: &str| Err(format!("{what} is accessors[{}] of {:?} {:?}; glTF requires {expected}", a.index(), a.data_type(), a.dimensions()));
    for (semantic, a) in primitive.attributes() {
        let (ok, expected) = match semantic {
            Semantic::Positions | Semantic::Normals => (a.data_type() == D::F32 && a.dimensions() == Dim::Vec3, "F32 Vec3"),
            Semantic::TexCoords(_) => (matches!(a.data_type(), D::U8 | D::U16 | D::F32) && a.dimensions() == Dim::Vec2, "U8, U16 or F32 Vec2"),
            _ => (true, ""),
        };
        if !ok {
            return refuse(format!("attribute {}", semantic.to_string()), &a, expected);
        }
    }
    match primitive.indices() {
        Some(a) if !(matches!(a.data_type(), D::U8 | D::U16 | D::U32) && a.dimensions() == Dim::Scalar) => refuse("the index list".into(), &a, "U8, U16 or U32 Scalar"),
        _ => Ok(()),
    }
}

/// Film width when the file gives no resolution (glTF has none) and the user no `--width`.
pub const DEFAULT_WIDTH: u32 = 640;
/// Vertical field of view of the camera made for a file without one (degrees).
pub const DEFAULT_FOV: f32 = 40.0;

/// The lumos scene of a glTF file, as a JSON value in the docs/scene-format.md format: the film (640
/// pixels wide, the height from the camera's aspect ratio, 4:3 without one), the file's first
/// camera (or one looking down −z at the whole scene, framing its bounding sphere in a 40° field
/// of view, as glTF viewers do), its punctual lights in lumos units, and one `mesh` object
/// naming the file itself (`file_name`, relative to the scene), so that its geometry and
/// materials load as a mesh file's do. Without lights or emissive materials, a directional key
/// light from the camera's upper left (intensity 1) lights the scene; `notes` tells the user
/// what was converted approximately.
///
/// Units (docs/gltf.md): a glTF directional light of E lux and colour c becomes lumos
/// `intensity` c·E/π, a point or spot light of I candela c·I/π — the glTF viewer convention
/// shows a white Lambertian surface under E lux with radiance E/π, and a lumos light of
/// intensity I shows radiance I (docs/scene-format.md, "Units"). Spot cones: `cutoff` = outer cone angle,
/// `falloff_start` = inner cone angle; `range` → lumos's `range` (the same window).
pub fn scene_json(file: &GltfFile, file_name: &str, notes: &mut Vec<String>) -> serde_json::Value {
    use serde_json::json;
    let deg = |r: f32| r.to_degrees();
    // The view (position, look-at point, up), the film and the projection's keys.
    let (position, look_at, up, aspect, projection) = match file.cameras.first() {
        Some(c) => match c.projection {
            GltfProjection::Perspective { yfov, aspect } => (c.position, c.position + c.forward, c.up, aspect.filter(|a| a.is_finite() && *a > 0.0), json!({"type": "perspective", "fov": deg(yfov)})),
            GltfProjection::Orthographic { xmag, ymag } => (c.position, c.position + c.forward, c.up, (ymag > 0.0 && xmag > 0.0).then(|| xmag / ymag), json!({"type": "orthographic", "height": 2.0 * ymag.abs()})),
        },
        None => {
            let bounds = file.primitives.iter().flat_map(|p| p.mesh.positions.iter()).fold(lumos_core::accel::Aabb::EMPTY, |b, &p| b.grow(p));
            let (center, radius) = if bounds.min.x <= bounds.max.x { ((bounds.min + bounds.max) * 0.5, ((bounds.max - bounds.min).length() * 0.5).max(1e-3)) } else { (Vec3::ZERO, 1.0) };
            let distance = radius / (DEFAULT_FOV.to_radians() * 0.5).sin();
            notes.push(format!("the file has no camera: one looks down -z at the whole scene from {distance:.3} away"));
            (center + vec3(0.0, 0.0, distance), center, vec3(0.0, 1.0, 0.0), None, json!({"type": "perspective", "fov": DEFAULT_FOV}))
        }
    };
    let mut camera = projection;
    camera["position"] = json!(position.to_array());
    camera["look_at"] = json!(look_at.to_array());
    camera["up"] = json!(up.to_array());
    let film = film_of(aspect.unwrap_or(4.0 / 3.0));
    let mut lights = Vec::new();
    for l in &file.lights {
        let intensity = l.color.map(|c| c * l.intensity / std::f32::consts::PI);
        lights.push(match l.kind {
            GltfLightKind::Directional => json!({"type": "directional", "direction": l.direction.to_array(), "intensity": intensity}),
            GltfLightKind::Point => json!({"type": "point", "position": l.position.to_array(), "intensity": intensity}),
            GltfLightKind::Spot { inner, outer } => {
                let cutoff = deg(outer).clamp(0.0, 90.0);
                json!({"type": "spot", "position": l.position.to_array(), "direction": l.direction.to_array(), "intensity": intensity, "cutoff": cutoff, "falloff_start": deg(inner).clamp(0.0, cutoff)})
            }
        });
        // glTF's range (a cut-off with its recommended smooth window), for point and spot lights.
        if let (Some(range), false) = (l.range.filter(|r| r.is_finite() && *r > 0.0), l.kind == GltfLightKind::Directional) {
            lights.last_mut().expect("just pushed")["range"] = json!(range);
        }
    }
    // EXT_lights_ies: candela as for KHR_lights_punctual's point lights (c·I/π), the profile's
    // nadir along the node's −z and its C = 0° plane along the node's +x.
    for l in &file.ies_lights {
        let profile = match &l.profile {
            IesSource::Uri(uri) => json!(uri),
            IesSource::Text(text) => json!({"ies": text}),
        };
        let intensity = l.color.map(|c| c * l.multiplier / std::f32::consts::PI);
        lights.push(json!({"type": "photometric", "position": l.position.to_array(), "direction": l.direction.to_array(), "c0": l.c0.to_array(), "profile": profile, "intensity": intensity}));
    }
    for m in &file.materials {
        if !m.uv_choice().2 {
            notes.push(format!("material `{}`: its textures read different texture coordinates or transforms; all read the base colour's", m.name));
        }
    }
    let emissive = file.materials.iter().any(|m| m.emissive.iter().any(|&e| e > 0.0));
    if lights.is_empty() && !emissive {
        // A key light over the viewer's left shoulder.
        let forward = (look_at - position).normalize();
        let right = forward.cross(up).normalize();
        let direction = (forward - up.normalize() * 0.6 + right * 0.4).normalize();
        let direction = if direction.is_finite() { direction } else { vec3(0.0, -1.0, 0.0) };
        lights.push(json!({"type": "directional", "direction": direction.to_array(), "intensity": 1.0}));
        notes.push("the file has no lights: a directional key light of intensity 1 from the upper left lights it".into());
    }
    json!({
        "film": film,
        "camera": camera,
        "render": {"integrator": "path", "spp": 64, "max_depth": 8},
        "background": [0.0, 0.0, 0.0],
        "lights": lights,
        "objects": [{"name": file_name, "shape": "mesh", "file": file_name}],
    })
}

/// A film `DEFAULT_WIDTH` wide with the given aspect ratio (width / height).
fn film_of(aspect: f32) -> serde_json::Value {
    let height = ((DEFAULT_WIDTH as f32 / aspect).round() as u32).clamp(1, 16 * DEFAULT_WIDTH);
    serde_json::json!({"width": DEFAULT_WIDTH, "height": height})
}

/// The texels of a glTF image decoded with `encoding` (files through `images`, the cache every
/// texture file goes through; embedded PNG or JPEG bytes decoded here).
fn decode_image(file: &Path, json_path: &str, index: usize, source: &ImageSource, encoding: TexelEncoding, images: &mut ImageCache) -> Result<Arc<TextureImage>> {
    match source {
        ImageSource::File(path) => images.load(path, encoding, json_path),
        ImageSource::Embedded { bytes, mime } => {
            let name = PathBuf::from(format!("{}#images[{index}]", file.display()));
            let format = match mime.as_str() {
                "image/png" => image::ImageFormat::Png,
                "image/jpeg" => image::ImageFormat::Jpeg,
                _ if bytes.starts_with(b"\x89PNG") => image::ImageFormat::Png,
                _ if bytes.starts_with(&[0xFF, 0xD8]) => image::ImageFormat::Jpeg,
                other => return Err(error(file, json_path, format!("images[{index}]: unsupported image type `{other}` (expected image/png or image/jpeg)"))),
            };
            let decoded = decode_texture(bytes, format, encoding, &name).map_err(|e| error(file, json_path, e))?;
            crate::textures::texture_image(&decoded).map(Arc::new).ok_or_else(|| error(file, json_path, format!("images[{index}]: no texels")))
        }
    }
}

/// A texture of `reference`'s image multiplied by `factor` (glTF multiplies every texture by
/// its factor; the product is baked into a copy of the texels unless the factor is 1), and a
/// constant `factor` without a texture.
#[allow(clippy::too_many_arguments)]
fn factor_texture(file: &Path, json_path: &str, gltf: &GltfFile, reference: Option<&TextureRef>, factor: [f32; 3], encoding: TexelEncoding, images: &mut ImageCache, decoded: &mut HashMap<(usize, TexelEncoding), Arc<TextureImage>>) -> Result<Texture> {
    let Some(r) = reference else { return Ok(Texture::constant(Color::new(factor[0], factor[1], factor[2]))) };
    let source = gltf.images.get(r.image).ok_or_else(|| error(file, json_path, format!("a texture names images[{}], which does not exist", r.image)))?;
    let image = match decoded.get(&(r.image, encoding)) {
        Some(i) => i.clone(),
        None => {
            let i = decode_image(file, json_path, r.image, source, encoding, images)?;
            decoded.insert((r.image, encoding), i.clone());
            i
        }
    };
    // A factor outside [0, ∞) leaves the image as it is (glTF factors are in [0, 1]).
    let image = crate::textures::tinted(&image, Color::new(factor[0], factor[1], factor[2]));
    let wrap = r.wrap[0];
    let filter = if r.nearest { TexelFilter::Nearest } else { TexelFilter::Bilinear };
    Ok(Texture::Image(ImageTexture { image, scale: [1.0, 1.0], wrap, filter }))
}

/// The lumos material of a glTF material: `pbr` with base colour = factor × texture,
/// metallic and roughness factors with the metallic-roughness texture, emission = emissive
/// factor × strength × texture, transmission and ior, a normal map (its scale baked into the
/// texels), `two_sided` from `doubleSided` (which in lumos concerns emission only: every surface
/// is shaded on both sides).
pub fn lumos_material(file: &Path, json_path: &str, gltf: &GltfFile, m: &GltfMaterial, images: &mut ImageCache, decoded: &mut HashMap<(usize, TexelEncoding), Arc<TextureImage>>) -> Result<Material> {
    let rgb = |c: &[f32]| [c[0], c[1], c[2]];
    let base_color = factor_texture(file, json_path, gltf, m.base_color_texture.as_ref(), rgb(&m.base_color), TexelEncoding::Srgb, images, decoded)?;
    let metallic_roughness = match &m.metallic_roughness_texture {
        Some(r) => Some(factor_texture(file, json_path, gltf, Some(r), [1.0; 3], TexelEncoding::Linear, images, decoded)?),
        None => None,
    };
    let emission = if m.emissive.iter().all(|&e| e <= 0.0) { None } else { Some(factor_texture(file, json_path, gltf, m.emissive_texture.as_ref(), m.emissive, TexelEncoding::Srgb, images, decoded)?) };
    let normal_map = match &m.normal_texture {
        Some((r, scale)) => {
            let texture = factor_texture(file, json_path, gltf, Some(r), [1.0; 3], TexelEncoding::Linear, images, decoded)?;
            Some(if (*scale - 1.0).abs() < 1e-6 { texture } else { scaled_normal_map(texture, *scale) })
        }
        None => None,
    };
    let clamp01 = |x: f32| if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 };
    let pbr = Pbr { base_color, metallic: clamp01(m.metallic), roughness: clamp01(m.roughness), metallic_roughness, transmission: clamp01(m.transmission), ior: if m.ior.is_finite() && m.ior > 0.0 { m.ior.into() } else { 1.5.into() } };
    Ok(Material { bsdf: Bsdf::Pbr(pbr), emission, two_sided: m.double_sided, normal_map })
}

/// glTF's normal-texture scale: the tangent-space normal's x and y multiplied by `scale`, then
/// normalised (glTF §3.9.3), baked into the texels.
fn scaled_normal_map(texture: Texture, scale: f32) -> Texture {
    let Texture::Image(t) = texture else { return texture };
    let scaled = t.image.map(|c| {
        let n = vec3((2.0 * c.r - 1.0) * scale, (2.0 * c.g - 1.0) * scale, 2.0 * c.b - 1.0);
        let n = if n.length_squared() > 0.0 { n.normalize() } else { vec3(0.0, 0.0, 1.0) };
        Color::new(0.5 * n.x + 0.5, 0.5 * n.y + 0.5, 0.5 * n.z + 0.5)
    });
    match scaled {
        Some(image) => Texture::Image(ImageTexture { image: Arc::new(image), ..t }),
        None => Texture::Image(t),
    }
}

/// The meshes of a glTF file with their materials, in world space, as a `mesh` file's: each
/// primitive a mesh, its texture coordinates those its base colour texture reads (`TEXCOORD_0`,
/// or `TEXCOORD_1` where the texture says so), with that texture's `KHR_texture_transform`
/// applied and v turned up (lumos's v = 0 is an image's bottom row, glTF's its top row: v' =
/// 1 − v). Textures of one material that read other coordinates or transforms are read
/// through the base colour's (a limitation [`scene_json`] reports).
pub fn load_meshes(file: &Path, json_path: &str, images: &mut ImageCache) -> Result<crate::obj::LoadedMeshes> {
    meshes_of(&read(file, json_path)?, file, json_path, images)
}

/// [`load_meshes`] of a file already [`read`].
pub fn meshes_of(gltf: &GltfFile, file: &Path, json_path: &str, images: &mut ImageCache) -> Result<crate::obj::LoadedMeshes> {
    let mut decoded = HashMap::new();
    let mut materials: Vec<Option<Material>> = vec![None; gltf.materials.len()];
    let default = GltfMaterial::default_material();
    let mut default_material = None;
    let mut out = Vec::with_capacity(gltf.primitives.len());
    for p in &gltf.primitives {
        let m = p.material.map_or(&default, |i| &gltf.materials[i]);
        let slot = match p.material {
            Some(i) => &mut materials[i],
            None => &mut default_material,
        };
        if slot.is_none() {
            *slot = Some(lumos_material(file, json_path, gltf, m, images, &mut decoded)?);
        }
        let material = slot.clone();
        let (set, transform, _) = m.uv_choice();
        let source = if set == 1 { &p.uvs1 } else { &p.mesh.uvs };
        let mut mesh = p.mesh.clone();
        mesh.uvs = source.iter().map(|&uv| {
            let [u, v] = transform.apply(uv);
            [u, 1.0 - v]
        }).collect();
        out.push((mesh, material));
    }
    if out.is_empty() {
        return Err(error(file, json_path, "the file's scene holds no triangles"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrices_compose_parent_first() {
        // Parent translates by (1, 0, 0); child scales by 2: a child point (1, 0, 0) lands at (3, 0, 0).
        let mut t = IDENTITY;
        t[3][0] = 1.0;
        let mut s = IDENTITY;
        for (i, column) in s.iter_mut().take(3).enumerate() {
            column[i] = 2.0;
        }
        let m = multiply(&t, &s);
        assert_eq!(transform_point(&m, [1.0, 0.0, 0.0]), vec3(3.0, 0.0, 0.0));
        assert_eq!(transform_vector(&m, [1.0, 0.0, 0.0]), vec3(2.0, 0.0, 0.0));
    }

    #[test]
    fn normals_use_the_inverse_transpose() {
        // Scaling x by 2 tilts a 45° normal toward +y: n' ∝ (1/2, 1, 0).
        let mut s = IDENTITY;
        s[0][0] = 2.0;
        let nm = normal_matrix(&s).unwrap();
        let n = [1.0f32, 1.0, 0.0];
        let out = [0, 1, 2].map(|r| nm[r][0] * n[0] + nm[r][1] * n[1] + nm[r][2] * n[2]);
        assert!((out[0] - 0.5).abs() < 1e-6 && (out[1] - 1.0).abs() < 1e-6 && out[2].abs() < 1e-6, "{out:?}");
    }

    #[test]
    fn texture_transform_follows_the_extension() {
        // KHR_texture_transform: rotation by π/2 maps (1, 0) to (0, −1) before the offset.
        let t = UvTransform { offset: [0.5, 0.25], rotation: std::f32::consts::FRAC_PI_2, scale: [2.0, 1.0] };
        let [u, v] = t.apply([1.0, 0.0]);
        assert!((u - 0.5).abs() < 1e-6 && (v - (0.25 - 2.0)).abs() < 1e-6, "{u} {v}");
    }

    #[test]
    fn data_uris_decode() {
        assert_eq!(data_uri("data:application/octet-stream;base64,AAECAw==").unwrap(), vec![0, 1, 2, 3]);
        assert!(data_uri("data:application/octet-stream,plain").is_none());
        assert_eq!(uri_path(Path::new("/a"), "my%20file.bin"), PathBuf::from("/a/my file.bin"));
    }
}
