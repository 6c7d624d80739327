//! The scene description: plain data mirroring the JSON format one to one (docs/scene-format.md).
//!
//! Tagged enums are dispatched by hand ([`tagged`]) rather than by serde's internally tagged
//! enums, because those buffer their content and lose the JSON path of an error inside them;
//! this way `objects[3].radius` is reported, not just `objects[3]`.

// Descriptions are plain data read once; variant sizes do not matter.
#![allow(clippy::large_enum_variant)]

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::fmt;

/// Separates a nested JSON path from the message inside a serde error (see [`join_nested`]).
pub(crate) const PATH_MARK: char = '\u{1f}';

/// A whole scene file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDesc {
    /// Image size and filter.
    pub film: FilmDesc,
    /// The camera.
    pub camera: CameraDesc,
    /// Render settings.
    #[serde(default)]
    pub render: RenderDesc,
    /// Radiance of escaping rays.
    #[serde(default)]
    pub background: Option<BackgroundDesc>,
    /// Named materials.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDesc>,
    /// Lights.
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    /// Objects.
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
}

/// `film`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmDesc {
    /// Width in pixels.
    pub width: u64,
    /// Height in pixels.
    pub height: u64,
    /// Pixel filter.
    #[serde(default)]
    pub filter: FilterDesc,
    /// The colour space of the written image: linear sRGB (default) or CIE XYZ.
    #[serde(default)]
    pub color_space: ColorSpaceDesc,
    /// The display transform of 8-bit output (`clamp`, `reinhard`, `aces`, `agx`,
    /// `pbr-neutral`).
    #[serde(default)]
    pub tonemap: crate::image_io::Tonemap,
    /// The white balance: the white that renders neutral (docs/camera.md).
    #[serde(default)]
    pub white_balance: WhiteBalanceDesc,
    /// Spectral mode's sensor: the CIE 1931 observer or tabulated curves (docs/camera.md).
    #[serde(default)]
    pub sensor: SensorDesc,
}

/// `film.sensor`: `"cie1931"` (the default), a sensor file (`builtin:NAME` or a path relative to
/// the scene), or a sensor inline.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum SensorDesc {
    /// The CIE 1931 2° observer: the film is XYZ.
    #[default]
    Cie1931,
    /// A sensor file.
    File(String),
    /// A sensor given in the scene.
    Inline(SensorFile),
}

/// A sensor file (docs/camera.md): three spectral response curves at `wavelengths` (nm,
/// increasing; linear between them, 0 outside) and the matrix from their raw values,
/// ∫ L·s dλ / ∫ ȳ dλ, to CIE XYZ.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorFile {
    /// What the sensor is.
    #[serde(default)]
    pub name: Option<String>,
    /// Where the data come from.
    #[serde(default)]
    pub source: Option<String>,
    /// nm, increasing.
    pub wavelengths: Vec<f64>,
    /// The first curve.
    pub r: Vec<f64>,
    /// The second curve.
    pub g: Vec<f64>,
    /// The third curve.
    pub b: Vec<f64>,
    /// Raw (r, g, b) → XYZ, rows.
    pub to_xyz: [[f64; 3]; 3],
}

impl<'de> Deserialize<'de> for SensorDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SensorDesc;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"cie1931\", a sensor file (\"builtin:NAME\" or a path) or a sensor object")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<SensorDesc, E> {
                Ok(if v == "cie1931" { SensorDesc::Cie1931 } else { SensorDesc::File(v.to_string()) })
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<SensorDesc, A::Error> {
                let object = Map::<String, Value>::deserialize(de::value::MapAccessDeserializer::new(map))?;
                from_value_nested::<SensorFile, A::Error>(Value::Object(object)).map(SensorDesc::Inline)
            }
        }
        d.deserialize_any(V)
    }
}

/// `film.white_balance`: `"none"`, a CIE illuminant's name, or a colour temperature in kelvin.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum WhiteBalanceDesc {
    /// No white balance (the default).
    #[default]
    None,
    /// A CIE standard illuminant by name (`"A"`, `"D50"`, ...).
    Illuminant(String),
    /// A blackbody at this temperature.
    Kelvin(f64),
}

impl WhiteBalanceDesc {
    /// The value of a command-line argument: `none`, a number (kelvin), or a name.
    pub fn parse(text: &str) -> WhiteBalanceDesc {
        match text.trim().parse::<f64>() {
            Ok(k) => WhiteBalanceDesc::Kelvin(k),
            Err(_) if text == "none" => WhiteBalanceDesc::None,
            Err(_) => WhiteBalanceDesc::Illuminant(text.to_string()),
        }
    }
}

impl<'de> Deserialize<'de> for WhiteBalanceDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = WhiteBalanceDesc;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"none\", a CIE illuminant's name (such as \"A\" or \"D50\") or a colour temperature in kelvin")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<WhiteBalanceDesc, E> {
                Ok(if v == "none" { WhiteBalanceDesc::None } else { WhiteBalanceDesc::Illuminant(v.to_string()) })
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<WhiteBalanceDesc, E> {
                Ok(WhiteBalanceDesc::Kelvin(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<WhiteBalanceDesc, E> {
                Ok(WhiteBalanceDesc::Kelvin(v as f64))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<WhiteBalanceDesc, E> {
                Ok(WhiteBalanceDesc::Kelvin(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

/// `camera.exposure`: `{"stops": s}`, or the photographic `{"iso": S, "shutter": t,
/// "f_number": N}` (docs/camera.md).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExposureDesc {
    /// Stops: the image is multiplied by 2^stops.
    pub stops: Option<f64>,
    /// ISO speed S.
    pub iso: Option<f64>,
    /// Exposure time t, seconds.
    pub shutter: Option<f64>,
    /// Relative aperture N.
    pub f_number: Option<f64>,
}

/// `film.color_space`.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ColorSpaceDesc {
    /// Linear sRGB primaries, D65 white.
    #[default]
    Srgb,
    /// CIE 1931 XYZ.
    Xyz,
}

/// `film.filter`.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FilterDesc {
    /// Box filter.
    #[default]
    Box,
    /// Tent of radius 1.
    Triangle,
    /// Gaussian filter.
    Gaussian,
    /// Mitchell–Netravali, B = C = 1/3.
    Mitchell,
    /// Lanczos, τ = 3.
    Lanczos,
}

/// `render`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    /// Integrator name.
    pub integrator: Option<IntegratorDesc>,
    /// Samples per pixel.
    pub spp: Option<u64>,
    /// Maximum recursion / scattering depth.
    pub max_depth: Option<i64>,
    /// Sampler seed.
    pub seed: Option<u64>,
    /// Samples per area light per shading point.
    pub light_samples: Option<u64>,
    /// Spectral rendering (docs/spectral.md).
    pub spectral: Option<bool>,
    /// How the samples' numbers are drawn (docs/integrators.md "Samples").
    pub sampler: Option<SamplerDesc>,
}

/// `render.sampler`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SamplerDesc {
    /// Owen-scrambled Sobol points for the pixel and the first two bounces (the default).
    Sobol,
    /// Jittered strata over the pixel and the first dimensions.
    Stratified,
    /// Independent uniform numbers.
    Independent,
}

impl SamplerDesc {
    /// The core's sampler.
    pub fn kind(self) -> lumos_core::sampler::SamplerKind {
        use lumos_core::sampler::SamplerKind;
        match self {
            SamplerDesc::Sobol => SamplerKind::Sobol,
            SamplerDesc::Stratified => SamplerKind::Stratified,
            SamplerDesc::Independent => SamplerKind::Independent,
        }
    }
}

/// `render.integrator`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorDesc {
    /// Direct illumination by the local equation.
    Local,
    /// Whitted ray tracing.
    Whitted,
    /// Path tracing.
    Path,
    /// Bidirectional path tracing.
    Bdpt,
}

impl IntegratorDesc {
    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorDesc::Local => "local",
            IntegratorDesc::Whitted => "whitted",
            IntegratorDesc::Path => "path",
            IntegratorDesc::Bdpt => "bdpt",
        }
    }
}

/// `camera`.
#[derive(Debug, Clone)]
pub enum CameraDesc {
    /// `"type": "perspective"`.
    Perspective(PerspectiveDesc),
    /// `"type": "orthographic"`.
    Orthographic(OrthographicDesc),
}

/// A perspective camera.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerspectiveDesc {
    /// Eye.
    pub position: [f64; 3],
    /// Target.
    pub look_at: [f64; 3],
    /// Up vector.
    pub up: Option<[f64; 3]>,
    /// Full vertical field of view, degrees.
    pub fov: f64,
    /// Thin-lens radius.
    pub aperture_radius: Option<f64>,
    /// Distance in focus.
    pub focus_distance: Option<f64>,
    /// The exposure (docs/camera.md).
    pub exposure: Option<ExposureDesc>,
}

/// An orthographic camera.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrthographicDesc {
    /// Eye.
    pub position: [f64; 3],
    /// Target.
    pub look_at: [f64; 3],
    /// Up vector.
    pub up: Option<[f64; 3]>,
    /// Visible height in scene units.
    pub height: f64,
    /// The exposure (docs/camera.md).
    pub exposure: Option<ExposureDesc>,
}

/// `background`: a colour, or an equirectangular environment image.
#[derive(Debug, Clone, PartialEq)]
pub enum BackgroundDesc {
    /// A uniform colour.
    Color(ColorDesc),
    /// `{"image": "sky.exr", "rotate": deg}`.
    Image(EnvironmentDesc),
}

/// An environment image.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDesc {
    /// Image file, relative to the scene file (.exr, .hdr, .pfm linear; .png sRGB).
    pub image: String,
    /// Rotation about +y, degrees.
    pub rotate: Option<f64>,
}

/// A colour: a grey number, `[r, g, b]`, or a spectral value (docs/spectral.md).
#[derive(Debug, Clone, PartialEq)]
pub enum ColorDesc {
    /// A grey number or `[r, g, b]` (linear sRGB).
    Rgb([f64; 3]),
    /// `{"blackbody": T}`, `{"illuminant": name}` or `{"spectrum": [[λ, v], ...]}`, with `scale`.
    Spectrum(SpectrumDesc),
}

/// A spectral value; exactly one of `blackbody`, `illuminant`, `spectrum`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpectrumDesc {
    /// Planck's law at this temperature (kelvin), normalised to luminance 1.
    pub blackbody: Option<f64>,
    /// A CIE standard illuminant, normalised to luminance 1.
    pub illuminant: Option<String>,
    /// `(λ nm, value)` points, linear between them, 0 outside.
    pub spectrum: Option<Vec<[f64; 2]>>,
    /// A factor (1).
    pub scale: Option<f64>,
}

/// An index of refraction: a number, a catalogue name, or a dispersion formula.
#[derive(Debug, Clone, PartialEq)]
pub enum IorDesc {
    /// A constant index.
    Number(f64),
    /// `"BK7"`, `"fused-silica"`, `"SF11"`, `"diamond"`, `"water"`.
    Named(String),
    /// `{"sellmeier": [B1, B2, B3, C1, C2, C3]}` (λ and √Cᵢ in µm).
    Sellmeier([f64; 6]),
    /// `{"cauchy": [A, B]}` (n = A + B/λ², λ in µm).
    Cauchy([f64; 2]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IorObject {
    sellmeier: Option<[f64; 6]>,
    cauchy: Option<[f64; 2]>,
}

impl<'de> Deserialize<'de> for IorDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::Number(n) => Ok(IorDesc::Number(n.as_f64().unwrap_or(f64::NAN))),
            Value::String(s) => Ok(IorDesc::Named(s)),
            v @ Value::Object(_) => match from_value_nested::<IorObject, D::Error>(v)? {
                IorObject { sellmeier: Some(s), cauchy: None } => Ok(IorDesc::Sellmeier(s)),
                IorObject { sellmeier: None, cauchy: Some(c) } => Ok(IorDesc::Cauchy(c)),
                _ => Err(de::Error::custom("expected exactly one of `sellmeier` or `cauchy`")),
            },
            v => Err(de::Error::custom(format!("expected an index of refraction: a number, a glass name, {{\"sellmeier\": [B1, B2, B3, C1, C2, C3]}} or {{\"cauchy\": [A, B]}}, found {}", kind(&v)))),
        }
    }
}

/// True when a JSON object is a spectral value rather than a texture or an environment.
pub(crate) fn is_spectrum_object(map: &Map<String, Value>) -> bool {
    ["blackbody", "illuminant", "spectrum"].iter().any(|k| map.contains_key(*k))
}

/// A colour-valued parameter: a colour or a texture.
#[derive(Debug, Clone, PartialEq)]
pub enum TextureDesc {
    /// A constant colour.
    Color(ColorDesc),
    /// `{"checker": {...}}`.
    Checker(CheckerDesc),
    /// `{"image": "file.png", "scale": [su, sv], "wrap": "repeat", "filter": "bilinear"}`.
    Image(ImageTextureDesc),
}

/// An image texture (docs/textures.md).
#[derive(Debug, Clone, PartialEq)]
pub struct ImageTextureDesc {
    /// Image file, relative to the scene file (.png/.jpg sRGB, .exr/.hdr/.pfm linear).
    pub image: String,
    /// Repetitions per unit of texture coordinates (default 1; negative mirrors).
    pub scale: Option<ScaleDesc>,
    /// Wrapping outside [0, 1) (default `repeat`; a lumos extension).
    pub wrap: Option<WrapDesc>,
    /// Filtering between texel centres (default `bilinear`; a lumos extension).
    pub filter: Option<TexelFilterDesc>,
}

/// `wrap` of an image texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WrapDesc {
    /// The image tiles the plane.
    Repeat,
    /// The edge texels extend outward.
    Clamp,
}

/// `filter` of an image texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TexelFilterDesc {
    /// Bilinear interpolation between texel centres.
    Bilinear,
    /// The texel the point falls in.
    Nearest,
}

/// `{"checker": {"even": c1, "odd": c2, "scale": s}}`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckerDesc {
    /// Colour of even squares.
    pub even: ColorDesc,
    /// Colour of odd squares.
    pub odd: ColorDesc,
    /// Squares per unit of texture coordinates.
    #[serde(default)]
    pub scale: Option<ScaleDesc>,
}

/// A uniform or per-axis scale.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleDesc(pub Vec<f64>);

/// A material reference: a name in `materials` or an inline material.
#[derive(Debug, Clone)]
pub enum MaterialRef {
    /// A name.
    Name(String),
    /// An inline material.
    Inline(Box<MaterialDesc>),
}

/// A material.
#[derive(Debug, Clone)]
pub enum MaterialDesc {
    /// `phong`.
    Phong(PhongDesc),
    /// `diffuse`.
    Diffuse(DiffuseDesc),
    /// `mirror`.
    Mirror(MirrorDesc),
    /// `dielectric`.
    Dielectric(DielectricDesc),
    /// `emitter`.
    Emitter(EmitterDesc),
    /// `pbr`.
    Pbr(PbrDesc),
    /// `conductor`.
    Conductor(ConductorDesc),
    /// `measured`.
    Measured(MeasuredDesc),
}

/// `measured`: a measured isotropic BRDF, a MERL file or a material tabulated as one
/// (docs/measured-brdf.md).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasuredDesc {
    /// A MERL BRDF file (`.binary`), relative to the scene file.
    pub file: Option<String>,
    /// A material whose BRDF is tabulated as a MERL table instead of a file.
    pub tabulate: Option<Box<MaterialDesc>>,
    /// Emitted radiance (0).
    pub emission: Option<TextureDesc>,
    /// Emit on both sides.
    pub two_sided: Option<bool>,
}

/// `conductor`: a metal by name, or its complex index η + i·k (docs/spectral.md).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConductorDesc {
    /// A measured metal: "Au", "Ag", "Cu", "Al", "Cr".
    pub metal: Option<String>,
    /// η: a number, a colour or a spectrum.
    pub eta: Option<ColorDesc>,
    /// k: a number, a colour or a spectrum.
    pub k: Option<ColorDesc>,
    /// Perceptual roughness in [0, 1] (0: smooth); α = roughness².
    pub roughness: Option<f64>,
    /// Emitted radiance (0).
    pub emission: Option<TextureDesc>,
    /// Emit on both sides.
    pub two_sided: Option<bool>,
}

/// `phong`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhongDesc {
    /// K_A.
    pub ka: Option<TextureDesc>,
    /// K_D.
    pub kd: Option<TextureDesc>,
    /// K_S.
    pub ks: Option<TextureDesc>,
    /// n.
    pub shininess: Option<f64>,
    /// Emitted radiance.
    pub emission: Option<TextureDesc>,
    /// Mirror weight.
    pub kr: Option<TextureDesc>,
    /// Refraction weight.
    pub kt: Option<TextureDesc>,
    /// Index of refraction for `kt`.
    pub ior: Option<IorDesc>,
    /// Energy-conserving lobe.
    pub normalized: Option<bool>,
    /// Emit on both sides.
    pub two_sided: Option<bool>,
    /// Tangent-space normal map (linear texels; docs/textures.md).
    pub normal_map: Option<TextureDesc>,
}

/// `diffuse`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiffuseDesc {
    /// Albedo.
    pub reflectance: Option<TextureDesc>,
    /// Emitted radiance.
    pub emission: Option<TextureDesc>,
    /// Emit on both sides.
    pub two_sided: Option<bool>,
    /// Tangent-space normal map (linear texels; docs/textures.md).
    pub normal_map: Option<TextureDesc>,
}

/// `mirror`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MirrorDesc {
    /// Reflectance.
    pub reflectance: Option<TextureDesc>,
    /// Emitted radiance.
    pub emission: Option<TextureDesc>,
    /// Emit on both sides.
    pub two_sided: Option<bool>,
}

/// `dielectric`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DielectricDesc {
    /// Index of refraction.
    pub ior: Option<IorDesc>,
    /// Transmittance.
    pub tint: Option<TextureDesc>,
    /// Emitted radiance.
    pub emission: Option<TextureDesc>,
    /// Emit on both sides.
    pub two_sided: Option<bool>,
}

/// `pbr`: the glTF 2.0 metallic-roughness material (docs/pbr.md).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PbrDesc {
    /// Base colour (0.8).
    pub base_color: Option<TextureDesc>,
    /// Metallic factor in [0, 1] (0).
    pub metallic: Option<f64>,
    /// Perceptual roughness in [0, 1] (0.5); α = roughness².
    pub roughness: Option<f64>,
    /// lumos extension: glTF's metallic-roughness texture (G multiplies roughness, B metallic).
    pub metallic_roughness: Option<TextureDesc>,
    /// Emitted radiance (0).
    pub emission: Option<TextureDesc>,
    /// Transmission factor in [0, 1] (0).
    pub transmission: Option<f64>,
    /// Index of refraction of the transmissive part (1.5).
    pub ior: Option<IorDesc>,
    /// Tangent-space normal map (linear texels, docs/textures.md).
    pub normal_map: Option<TextureDesc>,
    /// Emit on both sides.
    pub two_sided: Option<bool>,
}

/// `emitter`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmitterDesc {
    /// Emitted radiance.
    pub radiance: TextureDesc,
    /// Emit on both sides.
    pub two_sided: Option<bool>,
}

/// An object: a shape with material, transform and name.
#[derive(Debug, Clone)]
pub struct ObjectDesc {
    /// The geometry.
    pub shape: ShapeDesc,
    /// Material (absent only for area-light shapes and file meshes).
    pub material: Option<MaterialRef>,
    /// Transform.
    pub transform: Option<TransformDesc>,
    /// Name, for messages and APIs.
    pub name: Option<String>,
}

/// The shape of an object.
#[derive(Debug, Clone)]
pub enum ShapeDesc {
    /// `sphere`.
    Sphere(SphereDesc),
    /// `quad`.
    Quad(QuadDesc),
    /// `disc`.
    Disc(DiscDesc),
    /// `box`.
    Box(BoxDesc),
    /// `mesh`.
    Mesh(MeshDesc),
}

/// `sphere`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereDesc {
    /// Centre.
    pub center: [f64; 3],
    /// Radius.
    pub radius: f64,
}

/// `quad`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadDesc {
    /// Corner.
    pub origin: [f64; 3],
    /// First edge.
    pub edge_u: [f64; 3],
    /// Second edge.
    pub edge_v: [f64; 3],
}

/// `disc`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscDesc {
    /// Centre.
    pub center: [f64; 3],
    /// Normal.
    pub normal: [f64; 3],
    /// Radius.
    pub radius: f64,
}

/// `box`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxDesc {
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
}

/// `mesh`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDesc {
    /// Mesh file, relative to the scene file.
    pub file: Option<String>,
    /// Flat xyz positions.
    pub positions: Option<Vec<f64>>,
    /// Flat triangle indices.
    pub indices: Option<Vec<u64>>,
    /// Flat xyz normals.
    pub normals: Option<Vec<f64>>,
    /// Flat uv pairs.
    pub uvs: Option<Vec<f64>>,
}

/// `transform`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformDesc {
    /// Row-major 4×4 matrix.
    pub matrix: Option<[[f64; 4]; 4]>,
    /// Scale.
    pub scale: Option<ScaleDesc>,
    /// Rotation.
    pub rotate: Option<RotateDesc>,
    /// Translation.
    pub translate: Option<[f64; 3]>,
}

/// `transform.rotate`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotateDesc {
    /// Axis.
    pub axis: [f64; 3],
    /// Angle in degrees.
    pub angle: f64,
}

/// A light.
#[derive(Debug, Clone)]
pub enum LightDesc {
    /// `ambient`.
    Ambient(AmbientDesc),
    /// `directional`.
    Directional(DirectionalDesc),
    /// `point`.
    Point(PointDesc),
    /// `spot`.
    Spot(SpotDesc),
    /// `photometric`.
    Photometric(PhotometricDesc),
    /// `area`.
    Area(AreaDesc),
}

/// `ambient`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmbientDesc {
    /// I_A.
    pub intensity: ColorDesc,
}

/// `directional`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionalDesc {
    /// The way the light travels.
    pub direction: [f64; 3],
    /// I_L.
    pub intensity: ColorDesc,
}

/// `point`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointDesc {
    /// Position.
    pub position: [f64; 3],
    /// I_L.
    pub intensity: ColorDesc,
    /// (kc, kl, kq).
    pub attenuation: Option<[f64; 3]>,
    /// lumos extension (glTF's `range`): zero from this distance on, smoothly (docs/gltf.md).
    pub range: Option<f64>,
}

/// `spot`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotDesc {
    /// Position.
    pub position: [f64; 3],
    /// I_L.
    pub intensity: ColorDesc,
    /// (kc, kl, kq).
    pub attenuation: Option<[f64; 3]>,
    /// lumos extension (glTF's `range`): zero from this distance on, smoothly (docs/gltf.md).
    pub range: Option<f64>,
    /// Axis direction.
    pub direction: Option<[f64; 3]>,
    /// A point on the axis.
    pub target: Option<[f64; 3]>,
    /// Outer half-angle, degrees.
    pub cutoff: f64,
    /// Inner half-angle, degrees.
    pub falloff_start: Option<f64>,
    /// Exponent of (cos α)^e.
    pub exponent: Option<f64>,
}

/// `photometric`: a point light with a measured profile (docs/photometric.md).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhotometricDesc {
    /// Position.
    pub position: [f64; 3],
    /// The nadir, γ = 0 ([0, -1, 0]).
    pub direction: Option<[f64; 3]>,
    /// The C = 0° half-plane ([1, 0, 0]; [0, 0, 1] when `direction` is parallel to x).
    pub c0: Option<[f64; 3]>,
    /// An IES LM-63 (`.ies`) or EULUMDAT (`.ldt`) file, relative to the scene file, a profile
    /// shipped with lumos (`builtin:NAME`), or a file's text inline (`{"ies": "..."}`).
    pub profile: ProfileDesc,
    /// A factor on the candela values (1); its colour is the light's colour.
    pub intensity: Option<ColorDesc>,
    /// (kc, kl, kq).
    pub attenuation: Option<[f64; 3]>,
    /// lumos extension (glTF's `range`): zero from this distance on, smoothly (docs/gltf.md).
    pub range: Option<f64>,
}

/// The `profile` of a `photometric` light.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileDesc {
    /// A file name (relative to the scene) or `builtin:NAME`.
    File(String),
    /// A file's text: `{"ies": "IESNA:LM-63-2002 ..."}` or `{"ldt": "..."}` (glTF's embedded
    /// `EXT_lights_ies` profiles import as this).
    Inline(InlineProfile),
}

/// A profile's text inline; exactly one of the two.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InlineProfile {
    /// IES LM-63 text.
    pub ies: Option<String>,
    /// EULUMDAT text.
    pub ldt: Option<String>,
}

impl<'de> Deserialize<'de> for ProfileDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ProfileDesc;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a profile: a file name (.ies or .ldt), \"builtin:NAME\", or {\"ies\": text} / {\"ldt\": text}")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ProfileDesc, E> {
                Ok(ProfileDesc::File(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<ProfileDesc, A::Error> {
                InlineProfile::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(ProfileDesc::Inline)
            }
        }
        d.deserialize_any(V)
    }
}

/// `area`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaDesc {
    /// The emitting shape (quad, disc or sphere) without material.
    pub shape: ObjectDesc,
    /// Emitted radiance.
    pub radiance: TextureDesc,
    /// Emit on both sides.
    pub two_sided: Option<bool>,
}

/// Joins a nested error's path to the path where its value sits.
pub(crate) fn join_nested(outer: &str, message: &str) -> (String, String) {
    let outer = if outer == "." { "" } else { outer };
    if let Some(rest) = message.strip_prefix(PATH_MARK) {
        if let Some((inner, msg)) = rest.split_once(PATH_MARK) {
            let joined = match (outer.is_empty(), inner.is_empty() || inner == ".") {
                (_, true) => outer.to_string(),
                (true, false) => inner.to_string(),
                (false, false) if inner.starts_with('[') => format!("{outer}{inner}"),
                _ => format!("{outer}.{inner}"),
            };
            return (joined, plain_types(msg));
        }
    }
    (outer.to_string(), plain_types(message))
}

/// serde names Rust types ("expected f64"); users of a JSON format expect JSON words.
fn plain_types(msg: &str) -> String {
    msg.replace("expected f64", "expected a number")
        .replace("expected u64", "expected a non-negative integer")
        .replace("expected i64", "expected an integer")
        .replace("expected a boolean", "expected true or false")
}

/// Deserializes `T` from a JSON value, carrying the JSON path of a failure inside the message so
/// that an enclosing deserializer can prefix it.
pub(crate) fn from_value_nested<T: serde::de::DeserializeOwned, E: de::Error>(value: Value) -> Result<T, E> {
    serde_path_to_error::deserialize::<_, T>(value).map_err(|e| {
        let (path, msg) = join_nested(&e.path().to_string(), &e.inner().to_string());
        E::custom(format!("{PATH_MARK}{path}{PATH_MARK}{msg}"))
    })
}

/// Same as [`from_value_nested`] but for a member `key` of the current object.
fn member<T: serde::de::DeserializeOwned, E: de::Error>(map: &mut Map<String, Value>, key: &str) -> Result<Option<T>, E> {
    match map.remove(key) {
        None => Ok(None),
        Some(v) => from_value_nested::<T, E>(v).map(Some).map_err(|e: E| {
            let (path, msg) = join_nested(key, &e.to_string());
            E::custom(format!("{PATH_MARK}{path}{PATH_MARK}{msg}"))
        }),
    }
}

/// Reads an object with a type tag: removes `tag` and hands the rest to `dispatch`.
fn tagged<'de, D: Deserializer<'de>, T>(d: D, tag: &str, variants: &'static [&'static str], dispatch: impl FnOnce(&str, &mut Map<String, Value>) -> Result<T, D::Error>) -> Result<T, D::Error> {
    let value = Value::deserialize(d)?;
    let Value::Object(mut map) = value else {
        return Err(de::Error::custom(format!("expected an object with a `{tag}` key, found {}", kind(&value))));
    };
    let name = match map.remove(tag) {
        Some(Value::String(s)) => s,
        Some(other) => return Err(de::Error::custom(format!("{PATH_MARK}{tag}{PATH_MARK}expected a string naming one of {}, found {}", list(variants), kind(&other)))),
        None => return Err(de::Error::custom(format!("missing `{tag}`: expected one of {}", list(variants)))),
    };
    if !variants.contains(&name.as_str()) {
        return Err(de::Error::custom(format!("{PATH_MARK}{tag}{PATH_MARK}unknown {tag} `{name}`, expected one of {}", list(variants))));
    }
    dispatch(&name, &mut map)
}

fn rest<T: serde::de::DeserializeOwned, E: de::Error>(map: &mut Map<String, Value>) -> Result<T, E> {
    from_value_nested(Value::Object(std::mem::take(map)))
}

fn list(variants: &[&str]) -> String {
    variants.iter().map(|v| format!("`{v}`")).collect::<Vec<_>>().join(", ")
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

impl<'de> Deserialize<'de> for CameraDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        tagged(d, "type", &["perspective", "orthographic"], |name, map| match name {
            "perspective" => rest(map).map(CameraDesc::Perspective),
            _ => rest(map).map(CameraDesc::Orthographic),
        })
    }
}

impl<'de> Deserialize<'de> for MaterialDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        tagged(d, "type", &["phong", "diffuse", "mirror", "dielectric", "emitter", "pbr", "conductor", "measured"], |name, map| match name {
            "conductor" => rest(map).map(MaterialDesc::Conductor),
            "measured" => rest(map).map(MaterialDesc::Measured),
            "phong" => rest(map).map(MaterialDesc::Phong),
            "diffuse" => rest(map).map(MaterialDesc::Diffuse),
            "mirror" => rest(map).map(MaterialDesc::Mirror),
            "dielectric" => rest(map).map(MaterialDesc::Dielectric),
            "emitter" => rest(map).map(MaterialDesc::Emitter),
            _ => rest(map).map(MaterialDesc::Pbr),
        })
    }
}

impl<'de> Deserialize<'de> for MaterialRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(s) => Ok(MaterialRef::Name(s)),
            v @ Value::Object(_) => MaterialDesc::deserialize(v).map(|m| MaterialRef::Inline(Box::new(m))).map_err(|e| de::Error::custom(e.to_string())),
            v => Err(de::Error::custom(format!("expected a material name or an inline material object, found {}", kind(&v)))),
        }
    }
}

impl<'de> Deserialize<'de> for ObjectDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        tagged(d, "shape", &["sphere", "quad", "disc", "box", "mesh"], |name, map| {
            let material = member(map, "material")?;
            let transform = member(map, "transform")?;
            let name_key = member(map, "name")?;
            let shape = match name {
                "sphere" => ShapeDesc::Sphere(rest(map)?),
                "quad" => ShapeDesc::Quad(rest(map)?),
                "disc" => ShapeDesc::Disc(rest(map)?),
                "box" => ShapeDesc::Box(rest(map)?),
                _ => ShapeDesc::Mesh(rest(map)?),
            };
            Ok(ObjectDesc { shape, material, transform, name: name_key })
        })
    }
}

impl<'de> Deserialize<'de> for LightDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        tagged(d, "type", &["ambient", "directional", "point", "spot", "photometric", "area"], |name, map| match name {
            "ambient" => rest(map).map(LightDesc::Ambient),
            "directional" => rest(map).map(LightDesc::Directional),
            "point" => rest(map).map(LightDesc::Point),
            "spot" => rest(map).map(LightDesc::Spot),
            "photometric" => rest(map).map(LightDesc::Photometric),
            _ => rest(map).map(LightDesc::Area),
        })
    }
}

struct ColorVisitor;

impl<'de> Visitor<'de> for ColorVisitor {
    type Value = ColorDesc;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a colour: a number, an [r, g, b] array of three numbers, or a spectrum ({\"blackbody\": T}, {\"illuminant\": name}, {\"spectrum\": [[λ, v], ...]})")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<ColorDesc, E> {
        Ok(ColorDesc::Rgb([v; 3]))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<ColorDesc, E> {
        Ok(ColorDesc::Rgb([v as f64; 3]))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<ColorDesc, E> {
        Ok(ColorDesc::Rgb([v as f64; 3]))
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<ColorDesc, A::Error> {
        SpectrumDesc::deserialize(de::value::MapAccessDeserializer::new(map)).map(ColorDesc::Spectrum)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<ColorDesc, A::Error> {
        let mut c = [0.0; 3];
        let mut n = 0;
        while let Some(v) = seq.next_element::<f64>()? {
            if n < 3 {
                c[n] = v;
            }
            n += 1;
        }
        if n != 3 {
            return Err(de::Error::custom(format!("expected a colour [r, g, b] of 3 numbers, found an array of {n}")));
        }
        Ok(ColorDesc::Rgb(c))
    }
}

impl<'de> Deserialize<'de> for ColorDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ColorVisitor)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TextureObject {
    checker: Option<CheckerDesc>,
    image: Option<String>,
    scale: Option<ScaleDesc>,
    wrap: Option<WrapDesc>,
    filter: Option<TexelFilterDesc>,
}

impl<'de> Deserialize<'de> for TextureDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = TextureDesc;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a colour (a number or [r, g, b]) or a texture ({\"checker\": ...} or {\"image\": ...})")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<TextureDesc, E> {
                ColorVisitor.visit_f64(v).map(TextureDesc::Color)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<TextureDesc, E> {
                ColorVisitor.visit_u64(v).map(TextureDesc::Color)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<TextureDesc, E> {
                ColorVisitor.visit_i64(v).map(TextureDesc::Color)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<TextureDesc, A::Error> {
                ColorVisitor.visit_seq(seq).map(TextureDesc::Color)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<TextureDesc, A::Error> {
                let object = Map::<String, Value>::deserialize(de::value::MapAccessDeserializer::new(map))?;
                if is_spectrum_object(&object) {
                    return from_value_nested::<SpectrumDesc, A::Error>(Value::Object(object)).map(|s| TextureDesc::Color(ColorDesc::Spectrum(s)));
                }
                let t = from_value_nested::<TextureObject, A::Error>(Value::Object(object))?;
                match (t.checker, t.image) {
                    (Some(_), None) if t.wrap.is_some() || t.filter.is_some() => Err(de::Error::custom("`wrap` and `filter` apply to image textures, not to a checker")),
                    (Some(c), None) if t.scale.is_none() => Ok(TextureDesc::Checker(c)),
                    (Some(_), None) => Err(de::Error::custom("`scale` of a checker goes inside `checker`")),
                    (None, Some(image)) => Ok(TextureDesc::Image(ImageTextureDesc { image, scale: t.scale, wrap: t.wrap, filter: t.filter })),
                    _ => Err(de::Error::custom("expected exactly one of `checker` or `image` in a texture")),
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for BackgroundDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::Object(m) if is_spectrum_object(&m) => from_value_nested::<ColorDesc, D::Error>(Value::Object(m)).map(BackgroundDesc::Color),
            v @ Value::Object(_) => from_value_nested::<EnvironmentDesc, D::Error>(v).map(BackgroundDesc::Image),
            v => from_value_nested::<ColorDesc, D::Error>(v).map(BackgroundDesc::Color),
        }
    }
}

impl<'de> Deserialize<'de> for ScaleDesc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::Number(n) => Ok(ScaleDesc(vec![n.as_f64().unwrap_or(f64::NAN)])),
            Value::Array(a) => a.iter().map(|v| v.as_f64().ok_or_else(|| de::Error::custom("expected a number or an array of numbers"))).collect::<Result<_, _>>().map(ScaleDesc),
            v => Err(de::Error::custom(format!("expected a number or an array of numbers, found {}", kind(&v)))),
        }
    }
}
