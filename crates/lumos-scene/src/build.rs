//! From the description to the runtime scene: validation of every value (with its JSON path),
//! transforms applied, materials resolved, meshes loaded, the camera fitted to the film.

use crate::desc::*;
use crate::error::{Result, SceneError};
use crate::image_io::{read_image, TexelEncoding};
use crate::memory;
use crate::mesh_io::{self, MeshCache};
use crate::textures::ImageCache;
use lumos_core::bsdf::{Bsdf, Conductor, Material, Pbr, Phong};
use lumos_core::camera::{Camera, CameraFrame, Projection};
use lumos_core::film::Filter;
use lumos_core::integrator::{Bdpt, Integrator, Local, Path as PathTracer, Whitted, UNBOUNDED_DEPTH};
use lumos_core::light::{Directional, Environment, Light, Point, Profile, Spot};
use lumos_core::math::{vec3, Transform, Vec3};
use lumos_core::scene::{Scene, SceneBuilder};
use lumos_core::shape::{Disc, Mesh, Quad, Shape, Sphere};
use lumos_core::spectrum::ior::{self, Dispersion, Ior};
use lumos_core::spectrum::{Dense, Spectral};
use lumos_core::texture::{ImageTexture, TexelFilter, Texture, Wrap};
use lumos_core::Color;
use std::collections::BTreeMap;
use std::path::Path;

/// Largest accepted film edge, in pixels.
const MAX_FILM: u64 = 1 << 16;

/// Settings given on the command line (or from Python) that replace the scene's.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// Film width.
    pub width: Option<u64>,
    /// Film height.
    pub height: Option<u64>,
    /// Samples per pixel.
    pub spp: Option<u64>,
    /// Seed.
    pub seed: Option<u64>,
    /// Maximum depth.
    pub max_depth: Option<i64>,
    /// Integrator.
    pub integrator: Option<IntegratorDesc>,
    /// Spectral mode.
    pub spectral: Option<bool>,
    /// Sampler.
    pub sampler: Option<lumos_core::sampler::SamplerKind>,
    /// White balance (`--white-balance`).
    pub white_balance: Option<WhiteBalanceDesc>,
}

/// The validated render settings of a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderConfig {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixel filter.
    pub filter: Filter,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed.
    pub seed: u64,
    /// Integrator.
    pub integrator: IntegratorDesc,
    /// Maximum depth (`None`: the integrator's default).
    pub max_depth: Option<i64>,
    /// Samples per area light per shading point.
    pub light_samples: u32,
    /// Where the film size came from, for messages: `film.width` or `--width`.
    pub film_key: &'static str,
    /// Spectral mode (`render.spectral`, `--spectral`).
    pub spectral: bool,
    /// Reception at the camera: `camera.exposure`, `film.white_balance`, and CIE XYZ
    /// (`film.color_space: "xyz"`) rather than linear sRGB (docs/camera.md).
    pub response: lumos_core::response::Response,
    /// Sampler (`render.sampler`, `--sampler`).
    pub sampler: lumos_core::sampler::SamplerKind,
    /// The display transform of 8-bit output (`film.tonemap`).
    pub tonemap: crate::image_io::Tonemap,
}

/// Bytes per primitive the BVH build takes at its peak: bounds and build records (about 100)
/// beside the finished hierarchy and triangle blocks (about 60; docs/benchmarks.md measures 61).
const BUILD_BYTES_PER_PRIMITIVE: u64 = 160;

/// Bytes per pixel of writing an image out: the float RGB image and its encoded file (at most
/// as large for every format lumos writes).
const OUTPUT_BYTES_PER_PIXEL: u64 = 24;

impl RenderConfig {
    /// The pixel-loop settings of this configuration; `terms` also accumulates the per-term images.
    pub fn settings(&self, terms: bool) -> lumos_core::render::RenderSettings {
        lumos_core::render::RenderSettings { width: self.width, height: self.height, filter: self.filter, spp: self.spp, seed: self.seed, terms, clamp: None, spectral: self.spectral, response: self.response.clone(), sampler: self.sampler }
    }

    /// The bytes a render of this configuration takes for its image buffers (with the per-term
    /// layers when `terms`, the variance sums when `variance`), writing the image out included;
    /// the scene is not counted.
    pub fn film_bytes(&self, terms: bool, variance: bool) -> u64 {
        let pixels = (self.width as u64).saturating_mul(self.height as u64);
        let splats = if self.integrator == IntegratorDesc::Bdpt {
            // Light tracing's splat buffer, one colour per pixel and layer, and the splats of a
            // batch of tiles: one per light vertex, about as many as the depth allows up to 8.
            let layers = if terms { 1 + lumos_core::integrator::AOV_NAMES.len() } else { 1 };
            let per_sample = self.max_depth.map_or(8, |d| if d < 0 { 8 } else { d.min(8) as u64 + 1 });
            pixels.saturating_mul(lumos_core::film::Film::splat_bytes_per_pixel(layers)).saturating_add(lumos_core::render::splat_batch_bytes(&self.settings(terms), per_sample))
        } else {
            0
        };
        lumos_core::render::memory_needed(&self.settings(terms), variance).saturating_add(pixels.saturating_mul(OUTPUT_BYTES_PER_PIXEL)).saturating_add(splats)
    }

    /// Refuses a render whose image buffers ([`RenderConfig::film_bytes`]) exceed the memory
    /// budget ([`crate::memory`]), naming the film size and both figures.
    pub fn check_memory(&self, terms: bool, variance: bool) -> Result<()> {
        let what = || format!("a {}×{} film{}", self.width, self.height, if terms { " with its per-term layers" } else { "" });
        memory::check(self.film_key, self.film_bytes(terms, variance), what, "its image buffers")
    }
}

/// A scene ready to render.
pub struct LoadedScene {
    /// The runtime scene.
    pub scene: Scene,
    /// Its render settings.
    pub config: RenderConfig,
    /// What an importer converted approximately or added (the CLI prints them).
    pub notes: Vec<String>,
}

/// Default samples per pixel when the scene says nothing.
pub const DEFAULT_SPP: u64 = 16;

fn err<T>(path: impl Into<String>, message: impl Into<String>) -> Result<T> {
    Err(SceneError::at(path, message))
}

fn finite(v: f64, path: &str) -> Result<f32> {
    let f = v as f32;
    if f.is_finite() { Ok(f) } else { err(path, format!("expected a finite number, found {v}")) }
}

fn vector(a: [f64; 3], path: &str) -> Result<Vec3> {
    Ok(vec3(finite(a[0], path)?, finite(a[1], path)?, finite(a[2], path)?))
}

fn nonzero(a: [f64; 3], path: &str) -> Result<Vec3> {
    let v = vector(a, path)?;
    if v.length_squared() > 0.0 { Ok(v) } else { err(path, "expected a non-zero vector") }
}

fn positive(v: f64, path: &str) -> Result<f32> {
    let f = finite(v, path)?;
    if f > 0.0 { Ok(f) } else { err(path, format!("expected a number > 0, found {v}")) }
}

fn non_negative(v: f64, path: &str) -> Result<f32> {
    let f = finite(v, path)?;
    if f >= 0.0 { Ok(f) } else { err(path, format!("expected a number >= 0, found {v}")) }
}

fn unit_interval(v: f64, path: &str) -> Result<f32> {
    let f = finite(v, path)?;
    if (0.0..=1.0).contains(&f) { Ok(f) } else { err(path, format!("expected a number in [0, 1], found {v}")) }
}

/// An index of refraction (1.5 when absent); dispersion formulas must give n in [1, 10] over
/// 360–830 nm.
fn ior(d: &Option<IorDesc>, path: &str) -> Result<Ior> {
    let formula = match d {
        None => return Ok(Ior::constant(1.5)),
        Some(IorDesc::Number(v)) => return Ok(Ior::constant(positive(*v, path)?)),
        Some(IorDesc::Named(name)) => {
            return Ior::named(name).ok_or_else(|| SceneError::at(path, format!("expected a glass name ({}), a number or a formula, found {name:?}", ior::CATALOGUE.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "))));
        }
        Some(IorDesc::Sellmeier(c)) => {
            for (i, v) in c.iter().enumerate() {
                finite(*v, &format!("{path}.sellmeier[{i}]"))?;
            }
            Dispersion::Sellmeier { b: [c[0], c[1], c[2], 0.0], c: [c[3], c[4], c[5], 0.0] }
        }
        Some(IorDesc::Cauchy([a, b])) => {
            finite(*a, &format!("{path}.cauchy[0]"))?;
            finite(*b, &format!("{path}.cauchy[1]"))?;
            Dispersion::Cauchy { a: *a, b: *b }
        }
    };
    for l in (360..=830).step_by(10) {
        let n = formula.n(l as f64);
        if !(1.0..=10.0).contains(&n) {
            return err(path, format!("expected a formula giving an index in [1, 10] over 360–830 nm; it gives {n} at {l} nm"));
        }
    }
    Ok(Ior::dispersive(formula))
}

/// η and k for both modes from measured spectra: spectral mode uses the spectra; RGB mode, per
/// channel, η at the channel's dominant wavelength (610, 550, 465 nm) and the k that gives the
/// normal-incidence reflectance the spectral result has as a colour under D65.
fn conductor_rgb_fit(eta: Dense, k: Dense) -> (Spectral, Spectral) {
    let reflectance = Dense::from_fn(|l| lumos_core::bsdf::fresnel_conductor(1.0, eta.eval(l as f32), k.eval(l as f32)) as f64);
    let r = reflectance.reflectance_rgb().to_array();
    let n = [610.0, 550.0, 465.0].map(|l| eta.eval(l));
    let kk: Vec<f32> = (0..3).map(|c| lumos_core::bsdf::k_for_reflectance(n[c], r[c])).collect();
    let mut e = Spectral::from_spectrum(eta, false);
    let mut kd = Spectral::from_spectrum(k, false);
    e.rgb = Color::from_array(n);
    kd.rgb = Color::new(kk[0], kk[1], kk[2]);
    (e, kd)
}

/// A colour parameter: an RGB colour, or a spectral value (docs/spectral.md) — an emission
/// (`emission`: radiance, intensity, background) or a reflectance, which decides the colour RGB
/// mode sees for a spectrum and how spectral mode upsamples a colour.
fn spectral(c: &ColorDesc, path: &str, emission: bool) -> Result<Spectral> {
    let s = match c {
        ColorDesc::Rgb([r, g, b]) => return Ok(Spectral::rgb(Color::new(non_negative(*r, path)?, non_negative(*g, path)?, non_negative(*b, path)?))),
        ColorDesc::Spectrum(s) => s,
    };
    let scale = s.scale.map_or(Ok(1.0), |k| non_negative(k, &format!("{path}.scale")))?;
    let dense = match (s.blackbody, &s.illuminant, &s.spectrum) {
        (Some(t), None, None) => {
            let t = finite(t, &format!("{path}.blackbody"))?;
            if !(t > 0.0 && t <= 1e6) {
                return err(format!("{path}.blackbody"), format!("expected a temperature in (0, 1000000] kelvin, found {t}"));
            }
            Dense::blackbody(t as f64).normalized()
        }
        (None, Some(name), None) => match lumos_core::spectrum::illuminant(name) {
            Some(d) => d,
            None => return err(format!("{path}.illuminant"), format!("expected one of {}, found {name:?}", lumos_core::spectrum::ILLUMINANTS.join(", "))),
        },
        (None, None, Some(points)) => {
            let p = format!("{path}.spectrum");
            if points.is_empty() {
                return err(p, "expected at least one [λ nm, value] point");
            }
            let mut last = 0.0f64;
            for (i, [l, v]) in points.iter().enumerate() {
                let at = format!("{p}[{i}]");
                if !(l.is_finite() && *l > 0.0) {
                    return err(at, format!("expected a wavelength in nm > 0, found {l}"));
                }
                if *l <= last {
                    return err(at, format!("expected wavelengths in increasing order, found {l} after {last}"));
                }
                if !(v.is_finite() && *v >= 0.0) {
                    return err(at, format!("expected a value >= 0, found {v}"));
                }
                last = *l;
            }
            Dense::piecewise(&points.iter().map(|[l, v]| (*l, *v)).collect::<Vec<_>>())
        }
        _ => return err(path, "expected exactly one of `blackbody`, `illuminant` or `spectrum`"),
    };
    Ok(Spectral::from_spectrum(dense.scaled(scale), emission))
}

fn scale2(s: &Option<ScaleDesc>, default: f32, path: &str) -> Result<[f32; 2]> {
    scale2_with(s, default, path, |v| positive(v, path))
}

fn nonzero_scale2(s: &Option<ScaleDesc>, path: &str) -> Result<[f32; 2]> {
    scale2_with(s, 1.0, path, |v| {
        let f = finite(v, path)?;
        if f != 0.0 { Ok(f) } else { err(path, "expected a non-zero scale") }
    })
}

/// A scale given as one number or [su, sv] (`default` on both axes when absent), each number
/// checked by `each`.
fn scale2_with(s: &Option<ScaleDesc>, default: f32, path: &str, each: impl Fn(f64) -> Result<f32>) -> Result<[f32; 2]> {
    match s.as_ref().map(|s| s.0.as_slice()) {
        None => Ok([default; 2]),
        Some([s]) => each(*s).map(|s| [s; 2]),
        Some([a, b]) => Ok([each(*a)?, each(*b)?]),
        Some(v) => err(path, format!("expected a number or [su, sv], found {} numbers", v.len())),
    }
}

/// Builds textures: resolves image files against `base_dir` and decodes each once (`images`).
pub struct Textures<'a> {
    /// Directory the scene's file names are relative to.
    pub base_dir: &'a Path,
    /// Images decoded before.
    pub images: &'a mut ImageCache,
}

impl Textures<'_> {
    /// The texture of a colour parameter at JSON path `path`; images are decoded as `encoding`
    /// (sRGB for colours, linear for normal maps).
    pub fn texture(&mut self, t: &TextureDesc, path: &str, encoding: TexelEncoding) -> Result<Texture> {
        self.texture_of(t, path, encoding, false)
    }

    /// [`Textures::texture`] for an emission (`emission`) or a reflectance.
    pub fn texture_of(&mut self, t: &TextureDesc, path: &str, encoding: TexelEncoding, emission: bool) -> Result<Texture> {
        match t {
            TextureDesc::Color(c) => Ok(Texture::Constant(spectral(c, path, emission)?)),
            TextureDesc::Checker(c) => Ok(Texture::Checker {
                even: spectral(&c.even, &format!("{path}.checker.even"), emission)?,
                odd: spectral(&c.odd, &format!("{path}.checker.odd"), emission)?,
                scale: scale2(&c.scale, 2.0, &format!("{path}.checker.scale"))?,
            }),
            TextureDesc::Image(d) => {
                let scale = nonzero_scale2(&d.scale, &format!("{path}.scale"))?;
                let image = self.images.load(&self.base_dir.join(&d.image), encoding, &format!("{path}.image"))?;
                Ok(Texture::Image(ImageTexture {
                    image,
                    scale,
                    wrap: match d.wrap {
                        None | Some(WrapDesc::Repeat) => Wrap::Repeat,
                        Some(WrapDesc::Clamp) => Wrap::Clamp,
                    },
                    filter: match d.filter {
                        None | Some(TexelFilterDesc::Bilinear) => TexelFilter::Bilinear,
                        Some(TexelFilterDesc::Nearest) => TexelFilter::Nearest,
                    },
                }))
            }
        }
    }

    fn color_or(&mut self, t: &Option<TextureDesc>, default: f32, path: &str) -> Result<Texture> {
        t.as_ref().map_or(Ok(Texture::constant(Color::grey(default))), |t| self.texture(t, path, TexelEncoding::Srgb))
    }

    fn optional(&mut self, t: &Option<TextureDesc>, path: &str, encoding: TexelEncoding) -> Result<Option<Texture>> {
        t.as_ref().map(|t| self.texture(t, path, encoding)).transpose()
    }

    /// Builds a material from its description at JSON path `path`.
    pub fn material(&mut self, m: &MaterialDesc, path: &str) -> Result<Material> {
        let p = |k: &str| format!("{path}.{k}");
        let black = || Texture::constant(Color::BLACK);
        // The parts every material has: emission, two_sided and (where the type takes one) a
        // normal map, read as linear data.
        let common = |tx: &mut Self, emission: &Option<TextureDesc>, two_sided: Option<bool>, normal_map: Option<&Option<TextureDesc>>| -> Result<(Option<Texture>, bool, Option<Texture>)> {
            let normal_map = match normal_map {
                Some(n) => tx.optional(n, &p("normal_map"), TexelEncoding::Linear)?,
                None => None,
            };
            let emission = emission.as_ref().map(|t| tx.texture_of(t, &p("emission"), TexelEncoding::Srgb, true)).transpose()?;
            Ok((emission, two_sided.unwrap_or(false), normal_map))
        };
        let (bsdf, (emission, two_sided, normal_map)) = match m {
            MaterialDesc::Phong(d) => {
                let bsdf = Bsdf::Phong(Phong {
                    ka: self.color_or(&d.ka, 0.0, &p("ka"))?,
                    kd: self.color_or(&d.kd, 0.5, &p("kd"))?,
                    ks: self.color_or(&d.ks, 0.0, &p("ks"))?,
                    shininess: d.shininess.map_or(Ok(1.0), |n| non_negative(n, &p("shininess")))?,
                    kr: self.color_or(&d.kr, 0.0, &p("kr"))?,
                    kt: self.color_or(&d.kt, 0.0, &p("kt"))?,
                    ior: ior(&d.ior, &p("ior"))?,
                    normalized: d.normalized.unwrap_or(false),
                });
                (bsdf, common(self, &d.emission, d.two_sided, Some(&d.normal_map))?)
            }
            MaterialDesc::Diffuse(d) => {
                let kd = self.color_or(&d.reflectance, 0.5, &p("reflectance"))?;
                let bsdf = Bsdf::Phong(Phong { ka: black(), kd, ks: black(), shininess: 1.0, kr: black(), kt: black(), ior: 1.5.into(), normalized: false });
                (bsdf, common(self, &d.emission, d.two_sided, Some(&d.normal_map))?)
            }
            MaterialDesc::Mirror(d) => (Bsdf::Mirror { reflectance: self.color_or(&d.reflectance, 1.0, &p("reflectance"))? }, common(self, &d.emission, d.two_sided, None)?),
            MaterialDesc::Dielectric(d) => {
                let bsdf = Bsdf::Dielectric { ior: ior(&d.ior, &p("ior"))?, tint: self.color_or(&d.tint, 1.0, &p("tint"))? };
                (bsdf, common(self, &d.emission, d.two_sided, None)?)
            }
            MaterialDesc::Emitter(d) => {
                let radiance = self.texture_of(&d.radiance, &p("radiance"), TexelEncoding::Srgb, true)?;
                (Bsdf::Black, (Some(radiance), d.two_sided.unwrap_or(false), None))
            }
            MaterialDesc::Pbr(d) => {
                let factor = |v: Option<f64>, default: f32, key: &str| v.map_or(Ok(default), |v| unit_interval(v, &p(key)));
                let bsdf = Bsdf::Pbr(Pbr {
                    base_color: self.color_or(&d.base_color, 0.8, &p("base_color"))?,
                    metallic: factor(d.metallic, 0.0, "metallic")?,
                    roughness: factor(d.roughness, 0.5, "roughness")?,
                    // glTF's metallic-roughness texture holds data, not colours: linear texels.
                    metallic_roughness: self.optional(&d.metallic_roughness, &p("metallic_roughness"), TexelEncoding::Linear)?,
                    transmission: factor(d.transmission, 0.0, "transmission")?,
                    ior: ior(&d.ior, &p("ior"))?,
                });
                (bsdf, common(self, &d.emission, d.two_sided, Some(&d.normal_map))?)
            }
            MaterialDesc::Conductor(d) => (self.conductor(d, path)?, common(self, &d.emission, d.two_sided, None)?),
            MaterialDesc::Measured(d) => (crate::merl::measured(self, d, path)?, common(self, &d.emission, d.two_sided, None)?),
        };
        Ok(Material { bsdf, emission, two_sided, normal_map })
    }

    fn conductor(&mut self, d: &ConductorDesc, path: &str) -> Result<Bsdf> {
        let p = |k: &str| format!("{path}.{k}");
        let roughness = d.roughness.map_or(Ok(0.0), |v| unit_interval(v, &p("roughness")))?;
        let ggx = (roughness > 0.0).then(|| lumos_core::bsdf::microfacet::Ggx::from_roughness(roughness));
        let (eta, k) = match (&d.metal, &d.eta, &d.k) {
            (Some(name), None, None) => match lumos_core::spectrum::metal(name) {
                Some((eta, k)) => conductor_rgb_fit(eta, k),
                None => return err(p("metal"), format!("expected one of {}, found {name:?}", lumos_core::spectrum::METALS.join(", "))),
            },
            (None, Some(eta), Some(k)) => match (eta, k) {
                (ColorDesc::Spectrum(_), ColorDesc::Spectrum(_)) => {
                    let (e, kk) = (spectral(eta, &p("eta"), false)?, spectral(k, &p("k"), false)?);
                    let (Some(e), Some(kk)) = (e.spectrum(), kk.spectrum()) else { unreachable!("spectral values carry their spectrum") };
                    conductor_rgb_fit(e.clone(), kk.clone())
                }
                (ColorDesc::Rgb(_), ColorDesc::Rgb(_)) => {
                    let e = spectral(eta, &p("eta"), false)?;
                    if e.rgb.min_channel() <= 0.0 {
                        return err(p("eta"), "expected η > 0 in every channel");
                    }
                    (e, spectral(k, &p("k"), false)?)
                }
                _ => return err(path, "expected `eta` and `k` both as spectra or both as numbers/colours"),
            },
            (None, None, None) => return err(path, "a conductor needs `metal` or both `eta` and `k`"),
            _ => return err(path, "expected either `metal` or both `eta` and `k`"),
        };
        Ok(Bsdf::Conductor(Conductor { eta, k, ggx }))
    }
}

/// Builds a material from its description; image files resolve against `base_dir` and are
/// decoded once through `images`.
pub fn material(m: &MaterialDesc, path: &str, base_dir: &Path, images: &mut ImageCache) -> Result<Material> {
    Textures { base_dir, images }.material(m, path)
}

fn transform(t: &Option<TransformDesc>, path: &str) -> Result<Transform> {
    let Some(t) = t else { return Ok(Transform::IDENTITY) };
    let p = |k: &str| format!("{path}.{k}");
    if let Some(m) = t.matrix {
        if t.scale.is_some() || t.rotate.is_some() || t.translate.is_some() {
            return err(path, "use either `matrix` or `scale`/`rotate`/`translate`, not both");
        }
        if m.iter().flatten().any(|v| !v.is_finite()) {
            return err(p("matrix"), "expected finite numbers");
        }
        return Transform::from_matrix(m).ok_or_else(|| SceneError::at(p("matrix"), "expected an invertible affine matrix (last row 0 0 0 1)"));
    }
    let mut out = Transform::IDENTITY;
    if let Some(s) = &t.scale {
        let s3 = match s.0.as_slice() {
            [s] => [*s; 3],
            [a, b, c] => [*a, *b, *c],
            v => return err(p("scale"), format!("expected a number or [sx, sy, sz], found {} numbers", v.len())),
        };
        for v in s3 {
            finite(v, &p("scale"))?;
        }
        out = Transform::scale(s3).ok_or_else(|| SceneError::at(p("scale"), "expected non-zero scale factors"))?;
    }
    if let Some(r) = &t.rotate {
        vector(r.axis, &p("rotate.axis"))?;
        finite(r.angle, &p("rotate.angle"))?;
        out = Transform::rotate(r.axis, r.angle).ok_or_else(|| SceneError::at(p("rotate.axis"), "expected a non-zero axis"))? * out;
    }
    if let Some(tr) = t.translate {
        vector(tr, &p("translate"))?;
        out = Transform::translate(tr) * out;
    }
    Ok(out)
}

fn similarity(t: &Transform, path: &str, shape: &str) -> Result<f32> {
    t.similarity_scale().map(|s| s as f32).ok_or_else(|| {
        SceneError::at(format!("{path}.transform"), format!("a {shape} can only be rotated, translated and uniformly scaled (use a mesh for an ellipse)"))
    })
}

/// Box with four vertices per face (per-face texture coordinates), wound counter-clockwise seen from outside.
fn box_mesh(min: Vec3, max: Vec3) -> Mesh {
    let c = |i: usize| vec3(if i & 1 != 0 { max.x } else { min.x }, if i & 2 != 0 { max.y } else { min.y }, if i & 4 != 0 { max.z } else { min.z });
    // Faces as corner indices (bit 0 = x, 1 = y, 2 = z), counter-clockwise from outside.
    const FACES: [[usize; 4]; 6] = [[1, 3, 7, 5], [0, 4, 6, 2], [2, 6, 7, 3], [0, 1, 5, 4], [4, 5, 7, 6], [0, 2, 3, 1]];
    let mut mesh = Mesh::default();
    for f in FACES {
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(f.iter().map(|&i| c(i)));
        mesh.uvs.extend([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        mesh.indices.push([base, base + 1, base + 2]);
        mesh.indices.push([base, base + 2, base + 3]);
    }
    mesh
}

fn transform_mesh(mut mesh: Mesh, t: &Transform) -> Mesh {
    for p in &mut mesh.positions {
        *p = t.point(*p);
    }
    for n in &mut mesh.normals {
        *n = t.normal(*n).normalize();
    }
    if t.swaps_handedness() {
        for tri in &mut mesh.indices {
            tri.swap(1, 2);
        }
    }
    mesh
}

fn inline_mesh(d: &MeshDesc, path: &str) -> Result<Mesh> {
    let p = |k: &str| format!("{path}.{k}");
    let (Some(pos), Some(idx)) = (&d.positions, &d.indices) else {
        return err(path, "a mesh needs `file`, or `positions` and `indices`");
    };
    if pos.len() % 3 != 0 || pos.is_empty() {
        return err(p("positions"), format!("expected a non-empty flat list of x, y, z triples, found {} numbers", pos.len()));
    }
    if idx.len() % 3 != 0 || idx.is_empty() {
        return err(p("indices"), format!("expected a non-empty flat list of vertex index triples, found {} numbers", idx.len()));
    }
    let nv = pos.len() / 3;
    let to_vecs = |v: &[f64], key: &str| -> Result<Vec<Vec3>> { v.chunks(3).map(|c| vector([c[0], c[1], c[2]], &p(key))).collect() };
    let positions = to_vecs(pos, "positions")?;
    if let Some(bad) = idx.iter().find(|&&i| i as usize >= nv) {
        return err(p("indices"), format!("index {bad} is out of range: the mesh has {nv} vertices"));
    }
    let indices = idx.chunks(3).map(|c| [c[0] as u32, c[1] as u32, c[2] as u32]).collect();
    let normals = match &d.normals {
        Some(n) if n.len() != pos.len() => return err(p("normals"), format!("expected {} numbers (one normal per vertex), found {}", pos.len(), n.len())),
        Some(n) => to_vecs(n, "normals")?,
        None => Vec::new(),
    };
    let uvs = match &d.uvs {
        Some(u) if u.len() != 2 * nv => return err(p("uvs"), format!("expected {} numbers (one uv pair per vertex), found {}", 2 * nv, u.len())),
        Some(u) => u.chunks(2).map(|c| Ok([finite(c[0], &p("uvs"))?, finite(c[1], &p("uvs"))?])).collect::<Result<_>>()?,
        None => Vec::new(),
    };
    Ok(Mesh { positions, normals, uvs, indices })
}

struct Builder<'a> {
    sb: SceneBuilder,
    named: BTreeMap<&'a str, u32>,
    base_dir: &'a Path,
    /// Meshes read before, when the scene is built again after an edit.
    cache: Option<&'a mut MeshCache>,
    /// Images decoded in this build, when there is no `cache`.
    images: ImageCache,
    /// Where each material, object and light came from in the description.
    origins: Origins,
}

/// Where the parts of a built scene come from in its description: JSON paths, by index of
/// the scene's materials, objects and (non-area) lights (`materials.red`,
/// `objects[2].material`, `objects[3]`, `lights[0]`, `lights[1].shape` for an area light's
/// object). The studio edits the description through them.
#[derive(Clone, Debug, Default)]
pub struct Origins {
    /// One per material of the scene, in order.
    pub materials: Vec<String>,
    /// One per object (a mesh file with several parts gives several, with the same path).
    pub objects: Vec<String>,
    /// One per light added as such (ambient, directional, point, spot, photometric); the area
    /// lights of emissive objects follow them in the scene, and come from their objects.
    pub lights: Vec<String>,
}

impl<'a> Builder<'a> {
    /// The texture builder, with the edit cache's images when there is one.
    fn textures(&mut self) -> Textures<'_> {
        let images = match self.cache.as_deref_mut() {
            Some(c) => &mut c.images,
            None => &mut self.images,
        };
        Textures { base_dir: self.base_dir, images }
    }

    fn material_ref(&mut self, m: &Option<MaterialRef>, path: &str) -> Result<Option<u32>> {
        match m {
            None => Ok(None),
            Some(MaterialRef::Name(n)) => match self.named.get(n.as_str()) {
                Some(&i) => Ok(Some(i)),
                None => {
                    let known: Vec<&str> = self.named.keys().copied().collect();
                    err(format!("{path}.material"), format!("unknown material `{n}`; defined materials: {}", if known.is_empty() { "none".to_string() } else { known.join(", ") }))
                }
            },
            Some(MaterialRef::Inline(d)) => {
                let m = self.textures().material(d, &format!("{path}.material"))?;
                Ok(Some(self.add_material(m, format!("{path}.material"))))
            }
        }
    }

    /// Adds a mesh object, refusing one that would take the scene past 2³² − 1 primitives
    /// (an error at `path`); `origin` is the object's path in the description.
    fn add_mesh(&mut self, mesh: Mesh, material: u32, path: &str, origin: &str) -> Result<()> {
        let total = u64::from(self.sb.primitive_count()) + mesh.indices.len() as u64;
        if total > u64::from(u32::MAX) {
            return err(path, format!("{} triangles take the scene to {total} primitives; lumos holds at most 2³² − 1", mesh.indices.len()));
        }
        self.sb.add_mesh(mesh, material);
        self.origins.objects.push(origin.to_string());
        Ok(())
    }

    /// Adds an object of one shape, from the description's `path`.
    fn add_shape(&mut self, shape: Shape, material: u32, path: &str) {
        self.sb.add_shape(shape, material);
        self.origins.objects.push(path.to_string());
    }

    /// Adds a material, from the description's `path`.
    fn add_material(&mut self, m: Material, path: String) -> u32 {
        self.origins.materials.push(path);
        self.sb.add_material(m)
    }

    fn object(&mut self, o: &ObjectDesc, path: &str, forced_material: Option<u32>) -> Result<()> {
        let t = transform(&o.transform, &format!("{path}.transform"))?;
        let material = match forced_material {
            Some(m) => Some(m),
            None => self.material_ref(&o.material, path)?,
        };
        let p = |k: &str| format!("{path}.{k}");
        let need = |m: Option<u32>| m.ok_or_else(|| SceneError::at(path, "missing `material`: a material name or an inline material object"));
        match &o.shape {
            ShapeDesc::Sphere(s) => {
                let scale = similarity(&t, path, "sphere")?;
                let sphere = Sphere { center: t.point(vector(s.center, &p("center"))?), radius: positive(s.radius, &p("radius"))? * scale };
                self.add_shape(Shape::Sphere(sphere), need(material)?, path);
            }
            ShapeDesc::Quad(q) => {
                let (o, u, v) = (vector(q.origin, &p("origin"))?, vector(q.edge_u, &p("edge_u"))?, vector(q.edge_v, &p("edge_v"))?);
                let quad = Quad::new(t.point(o), t.vector(u), t.vector(v)).ok_or_else(|| SceneError::at(p("edge_v"), "expected edges that span a parallelogram (non-zero, not parallel)"))?;
                self.add_shape(Shape::Quad(Box::new(quad)), need(material)?, path);
            }
            ShapeDesc::Disc(d) => {
                let scale = similarity(&t, path, "disc")?;
                let (c, n, r) = (vector(d.center, &p("center"))?, nonzero(d.normal, &p("normal"))?, positive(d.radius, &p("radius"))?);
                let disc = Disc::new(t.point(c), t.normal(n), r * scale).ok_or_else(|| SceneError::at(p("normal"), "expected a non-zero normal"))?;
                self.add_shape(Shape::Disc(Box::new(disc)), need(material)?, path);
            }
            ShapeDesc::Box(b) => {
                let (lo, hi) = (vector(b.min, &p("min"))?, vector(b.max, &p("max"))?);
                if !(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z) {
                    return err(p("max"), "expected every component of `max` to be greater than `min`'s");
                }
                self.add_mesh(transform_mesh(box_mesh(lo, hi), &t), need(material)?, path, path)?;
            }
            ShapeDesc::Mesh(m) => match &m.file {
                Some(file) => {
                    if m.positions.is_some() || m.indices.is_some() || m.normals.is_some() || m.uvs.is_some() {
                        return err(path, "a mesh has either `file` or inline `positions`/`indices`, not both");
                    }
                    let file = self.base_dir.join(file);
                    let meshes = match self.cache.as_deref_mut() {
                        Some(cache) => cache.load(&file, &p("file"))?,
                        None => mesh_io::load(&file, &p("file"), &mut self.images)?,
                    };
                    for (mesh, own) in meshes {
                        let mat = match (material, own) {
                            (Some(m), _) => m,
                            (None, Some(own)) => self.add_material(own, p("file")),
                            (None, None) => self.add_material(material_default(), p("file")),
                        };
                        self.add_mesh(transform_mesh(mesh, &t), mat, &p("file"), path)?;
                    }
                }
                None => self.add_mesh(transform_mesh(inline_mesh(m, path)?, &t), need(material)?, path, path)?,
            },
        }
        Ok(())
    }

    fn light(&mut self, l: &LightDesc, path: &str) -> Result<()> {
        let p = |k: &str| format!("{path}.{k}");
        let light = match l {
            LightDesc::Ambient(a) => Light::Ambient(spectral(&a.intensity, &p("intensity"), true)?),
            LightDesc::Directional(d) => Light::Directional(Directional { to_light: -nonzero(d.direction, &p("direction"))?.normalize(), intensity: spectral(&d.intensity, &p("intensity"), true)? }),
            LightDesc::Point(d) => Light::Point(Point { position: vector(d.position, &p("position"))?, intensity: spectral(&d.intensity, &p("intensity"), true)?, attenuation: attenuation(d.attenuation, &p("attenuation"))?, spot: None, range: d.range.map(|r| positive(r, &p("range"))).transpose()?, profile: None }),
            LightDesc::Spot(d) => {
                let position = vector(d.position, &p("position"))?;
                let axis = match (d.direction, d.target) {
                    (Some(dir), None) => nonzero(dir, &p("direction"))?,
                    (None, Some(t)) => {
                        let a = vector(t, &p("target"))? - position;
                        if a.length_squared() == 0.0 {
                            return err(p("target"), "expected a target different from `position`");
                        }
                        a
                    }
                    _ => return err(path, "a spot light needs exactly one of `direction` or `target`"),
                };
                let cutoff = finite(d.cutoff, &p("cutoff"))?;
                if !(cutoff > 0.0 && cutoff < 180.0) {
                    return err(p("cutoff"), format!("expected an angle in (0, 180) degrees, found {}", d.cutoff));
                }
                let falloff = d.falloff_start.map_or(Ok(cutoff), |v| non_negative(v, &p("falloff_start")))?;
                if falloff > cutoff {
                    return err(p("falloff_start"), format!("expected an angle <= cutoff ({cutoff}), found {falloff}"));
                }
                let spot = Spot { axis: axis.normalize(), cos_cutoff: cutoff.to_radians().cos(), cos_falloff_start: falloff.to_radians().cos(), exponent: d.exponent.map_or(Ok(0.0), |e| non_negative(e, &p("exponent")))? };
                Light::Point(Point { position, intensity: spectral(&d.intensity, &p("intensity"), true)?, attenuation: attenuation(d.attenuation, &p("attenuation"))?, spot: Some(spot), range: d.range.map(|r| positive(r, &p("range"))).transpose()?, profile: None })
            }
            LightDesc::Photometric(d) => {
                let direction = d.direction.map_or(Ok(vec3(0.0, -1.0, 0.0)), |v| nonzero(v, &p("direction")))?;
                let c0 = d.c0.map(|v| nonzero(v, &p("c0"))).transpose()?;
                let photometry = crate::photometric::profile_of(&d.profile, self.base_dir, &p("profile"))?;
                let profile = Profile::new(photometry, direction, c0).ok_or_else(|| SceneError::at(p("c0"), "expected `c0` not parallel to `direction` (it names the C = 0° half-plane around the nadir)"))?;
                let intensity = d.intensity.as_ref().map_or(Ok(Spectral::rgb(Color::grey(1.0))), |c| spectral(c, &p("intensity"), true))?;
                Light::Point(Point {
                    position: vector(d.position, &p("position"))?,
                    intensity,
                    attenuation: attenuation(d.attenuation, &p("attenuation"))?,
                    spot: None,
                    range: d.range.map(|r| positive(r, &p("range"))).transpose()?,
                    profile: Some(std::sync::Arc::new(profile)),
                })
            }
            LightDesc::Area(a) => {
                if a.shape.material.is_some() {
                    return err(p("shape.material"), "an area light's shape has no material; its emission is the light's `radiance`");
                }
                if matches!(a.shape.shape, ShapeDesc::Box(_) | ShapeDesc::Mesh(_)) {
                    return err(p("shape.shape"), "an area light's shape is a `quad`, `disc` or `sphere` (give a mesh an emissive material instead)");
                }
                let radiance = self.textures().texture_of(&a.radiance, &p("radiance"), TexelEncoding::Srgb, true)?;
                let m = Material { bsdf: Bsdf::Black, emission: Some(radiance), two_sided: a.two_sided.unwrap_or(false), normal_map: None };
                let id = self.add_material(m, path.to_string());
                return self.object(&a.shape, &p("shape"), Some(id));
            }
        };
        self.sb.add_light(light);
        self.origins.lights.push(path.to_string());
        Ok(())
    }
}

fn material_default() -> Material {
    let desc = MaterialDesc::Diffuse(DiffuseDesc { reflectance: None, emission: None, two_sided: None, normal_map: None });
    material(&desc, "", Path::new("."), &mut ImageCache::default()).expect("the default material is valid")
}

fn attenuation(a: Option<[f64; 3]>, path: &str) -> Result<[f32; 3]> {
    let Some(a) = a else { return Ok([0.0, 0.0, 1.0]) };
    let v = [non_negative(a[0], path)?, non_negative(a[1], path)?, non_negative(a[2], path)?];
    if v == [0.0; 3] { err(path, "expected [kc, kl, kq] not all zero") } else { Ok(v) }
}

fn camera(c: &CameraDesc, width: usize, height: usize) -> Result<Camera> {
    let aspect = width as f32 / height as f32;
    let (position, look_at, up) = match c {
        CameraDesc::Perspective(p) => (p.position, p.look_at, p.up),
        CameraDesc::Orthographic(o) => (o.position, o.look_at, o.up),
    };
    let (pos, at) = (vector(position, "camera.position")?, vector(look_at, "camera.look_at")?);
    let up_v = up.map_or(Ok(vec3(0.0, 1.0, 0.0)), |u| nonzero(u, "camera.up"))?;
    if pos == at {
        return err("camera.look_at", "expected a point different from `position`");
    }
    let frame = CameraFrame::look_at(pos, at, up_v).ok_or_else(|| SceneError::at(if up.is_some() { "camera.up" } else { "camera" }, "expected `up` not parallel to the view direction (look_at − position)"))?;
    let projection = match c {
        CameraDesc::Perspective(p) => {
            let fov = finite(p.fov, "camera.fov")?;
            if !(fov > 0.0 && fov < 180.0) {
                return err("camera.fov", format!("expected a vertical field of view in (0, 180) degrees, found {}", p.fov));
            }
            let half_height = (fov.to_radians() / 2.0).tan();
            Projection::Perspective {
                half_width: half_height * aspect,
                half_height,
                aperture_radius: p.aperture_radius.map_or(Ok(0.0), |a| non_negative(a, "camera.aperture_radius"))?,
                focus_distance: p.focus_distance.map_or(Ok((at - pos).length()), |f| positive(f, "camera.focus_distance"))?,
            }
        }
        CameraDesc::Orthographic(o) => {
            let h = positive(o.height, "camera.height")? / 2.0;
            Projection::Orthographic { half_width: h * aspect, half_height: h }
        }
    };
    Ok(Camera { frame, projection })
}

/// The calibration K of `camera.exposure`'s camera equation, pixel = L · π/4 · t/N² · S/K
/// (docs/camera.md): the reflected-light meter constant 12.5 cd·s/m² (ISO 2720) scaled so that
/// the luminance a meter reads renders as middle grey, 0.18: K = 12.5 · π / (4 · 0.18).
pub const EXPOSURE_K: f64 = 12.5 * std::f64::consts::PI / (4.0 * 0.18);

/// The largest exposure `camera.exposure.stops` takes, either way.
const MAX_STOPS: f64 = 64.0;

/// The factor `camera.exposure` multiplies the image by: 2^stops, or π/4 · t/N² · S/K.
fn exposure_scale(c: &CameraDesc) -> Result<f64> {
    let e = match c {
        CameraDesc::Perspective(p) => &p.exposure,
        CameraDesc::Orthographic(o) => &o.exposure,
    };
    let Some(e) = e else { return Ok(1.0) };
    let positive_f64 = |v: f64, key: &str, what: &str| -> Result<f64> {
        if v.is_finite() && v > 0.0 && v < 1e12 { Ok(v) } else { err(format!("camera.exposure.{key}"), format!("expected {what}, found {v}")) }
    };
    let scale = match (e.stops, e.iso, e.shutter, e.f_number) {
        (Some(s), None, None, None) => {
            if !(s.is_finite() && s.abs() <= MAX_STOPS) {
                return err("camera.exposure.stops", format!("expected a number of stops in [-{MAX_STOPS}, {MAX_STOPS}], found {s}"));
            }
            s.exp2()
        }
        (None, Some(iso), Some(t), Some(n)) => {
            let iso = positive_f64(iso, "iso", "an ISO speed > 0")?;
            let t = positive_f64(t, "shutter", "an exposure time in seconds > 0")?;
            let n = positive_f64(n, "f_number", "an f-number > 0")?;
            std::f64::consts::FRAC_PI_4 * t / (n * n) * iso / EXPOSURE_K
        }
        (Some(_), ..) => return err("camera.exposure", "expected either `stops` or `iso`, `shutter` and `f_number`, not both"),
        _ => {
            let missing: Vec<&str> = [("iso", e.iso), ("shutter", e.shutter), ("f_number", e.f_number)].iter().filter(|(_, v)| v.is_none()).map(|(k, _)| *k).collect();
            return err("camera.exposure", format!("expected `stops`, or all of `iso`, `shutter` and `f_number` (missing `{}`)", missing.join("`, `")));
        }
    };
    if !(scale.is_finite() && scale > 0.0 && scale < 1e30 && (scale as f32) > 0.0) {
        return err("camera.exposure", format!("the exposure multiplies the image by {scale:e}, beyond what the film holds"));
    }
    Ok(scale)
}

/// The colour temperatures `film.white_balance` takes, kelvin.
const WHITE_BALANCE_KELVIN: std::ops::RangeInclusive<f64> = 1000.0..=40000.0;

/// The white (CIE XYZ, luminance 1) that `film.white_balance` makes neutral, or `None`.
fn white_point(w: &WhiteBalanceDesc, key: &str) -> Result<Option<[f64; 3]>> {
    let spectrum = match w {
        WhiteBalanceDesc::None => return Ok(None),
        WhiteBalanceDesc::Illuminant(name) => lumos_core::spectrum::illuminant(name).ok_or_else(|| {
            SceneError::at(key, format!("unknown illuminant {name:?}; expected \"none\", a temperature in kelvin, or one of {}", lumos_core::spectrum::ILLUMINANTS.join(", ")))
        })?,
        WhiteBalanceDesc::Kelvin(k) => {
            if !WHITE_BALANCE_KELVIN.contains(k) {
                return err(key, format!("expected a colour temperature in {}..={} kelvin, found {k}", WHITE_BALANCE_KELVIN.start(), WHITE_BALANCE_KELVIN.end()));
            }
            Dense::blackbody(*k).normalized()
        }
    };
    Ok(Some(spectrum.xyz().map(f64::from)))
}

fn film_size(v: u64, path: &str) -> Result<usize> {
    if v == 0 || v > MAX_FILM {
        err(path, format!("expected a number of pixels in 1..={MAX_FILM}, found {v}"))
    } else {
        Ok(v as usize)
    }
}

fn environment(e: &EnvironmentDesc, base_dir: &Path) -> Result<Environment> {
    let file = base_dir.join(&e.image);
    if !file.is_file() {
        return err("background.image", format!("environment image `{}` does not exist", file.display()));
    }
    let image = read_image(&file).map_err(|x| SceneError::at("background.image", x.to_string()))?;
    let rotate = e.rotate.map_or(Ok(0.0), |r| finite(r, "background.rotate"))?;
    let pixels = image.data.chunks(3).map(|c| Color::new(c[0], c[1], c[2])).collect();
    Environment::new(image.width, image.height, pixels, rotate)
        .ok_or_else(|| SceneError::at("background.image", format!("`{}`: expected finite, non-negative radiance that is not black everywhere", file.display())))
}

/// Validates the render settings of `desc` with `overrides` applied.
pub fn render_config(desc: &SceneDesc, base_dir: &Path, o: &Overrides) -> Result<RenderConfig> {
    let r = &desc.render;
    let width = film_size(o.width.unwrap_or(desc.film.width), if o.width.is_some() { "--width" } else { "film.width" })?;
    let height = film_size(o.height.unwrap_or(desc.film.height), if o.height.is_some() { "--height" } else { "film.height" })?;
    let spp = o.spp.or(r.spp).unwrap_or(DEFAULT_SPP);
    if spp == 0 || spp > 1 << 24 {
        return err(if o.spp.is_some() { "--spp" } else { "render.spp" }, format!("expected samples per pixel in 1..={}, found {spp}", 1 << 24));
    }
    let max_depth = o.max_depth.or(r.max_depth);
    if let Some(d) = max_depth {
        if d < -1 {
            return err(if o.max_depth.is_some() { "--max-depth" } else { "render.max_depth" }, format!("expected a depth >= 0, or -1 for unbounded, found {d}"));
        }
    }
    let light_samples = r.light_samples.unwrap_or(lumos_core::integrator::DEFAULT_LIGHT_SAMPLES as u64);
    if light_samples == 0 || light_samples > 1 << 16 {
        return err("render.light_samples", format!("expected a number in 1..=65536, found {light_samples}"));
    }
    let config = RenderConfig {
        width,
        height,
        filter: match desc.film.filter {
            FilterDesc::Box => Filter::Box,
            FilterDesc::Triangle => Filter::Triangle,
            FilterDesc::Gaussian => Filter::Gaussian,
            FilterDesc::Mitchell => Filter::Mitchell,
            FilterDesc::Lanczos => Filter::Lanczos,
        },
        spp: spp as u32,
        seed: o.seed.or(r.seed).unwrap_or(0),
        integrator: o.integrator.or(r.integrator).unwrap_or(IntegratorDesc::Path),
        max_depth,
        light_samples: light_samples as u32,
        film_key: if o.width.is_some() { "--width" } else if o.height.is_some() { "--height" } else { "film.width" },
        spectral: o.spectral.or(r.spectral).unwrap_or(false),
        response: lumos_core::response::Response::new(exposure_scale(&desc.camera)?, white_point(o.white_balance.as_ref().unwrap_or(&desc.film.white_balance), if o.white_balance.is_some() { "--white-balance" } else { "film.white_balance" })?, desc.film.color_space == ColorSpaceDesc::Xyz, crate::sensor::sensor_of(&desc.film.sensor, base_dir, "film.sensor")?),
        tonemap: desc.film.tonemap,
        sampler: o.sampler.or(r.sampler.map(|s| s.kind())).unwrap_or_default(),
    };
    config.check_memory(false, false)?;
    Ok(config)
}

/// The integrator a render configuration asks for.
pub fn integrator(config: &RenderConfig) -> Box<dyn Integrator> {
    let light_samples = config.light_samples;
    match config.integrator {
        IntegratorDesc::Local => Box::new(Local { light_samples }),
        IntegratorDesc::Whitted => Box::new(Whitted { max_depth: whitted_max_depth(config), light_samples }),
        IntegratorDesc::Path => Box::new(PathTracer { max_depth: path_max_depth(config) }),
        IntegratorDesc::Bdpt => Box::new(Bdpt { max_depth: scattering_depth(config.max_depth, Bdpt::default().max_depth), strategy: None }),
    }
}

/// The scattering events `path` allows for `config` (`None`: unbounded), as [`integrator`]
/// builds it: for a back end of its own (the GPU's).
pub fn path_max_depth(config: &RenderConfig) -> Option<u32> {
    scattering_depth(config.max_depth, PathTracer::default().max_depth)
}

/// The bounces `whitted` allows for `config`, as [`integrator`] builds it (−1, unbounded, is
/// [`UNBOUNDED_DEPTH`]).
pub fn whitted_max_depth(config: &RenderConfig) -> u32 {
    match config.max_depth {
        None => Whitted::default().max_depth,
        Some(-1) => UNBOUNDED_DEPTH,
        Some(d) => (d as u64).min(UNBOUNDED_DEPTH as u64) as u32,
    }
}

/// `max_depth` of `path` and `bdpt` (scattering events): the default when absent, `None`
/// (unbounded) for −1.
fn scattering_depth(max_depth: Option<i64>, default: Option<u32>) -> Option<u32> {
    match max_depth {
        None => default,
        Some(-1) => None,
        Some(d) => Some(d as u32),
    }
}

/// A validated description with every part collected, before the BVH is built: what
/// [`prepare`] returns. [`Prepared::build`] builds it; [`Prepared::rebuild_into`] builds it into
/// a scene already built, keeping that scene's BVH when the geometry is the same (a parameter
/// edit: lights, materials, camera, background, render settings).
pub struct Prepared {
    builder: SceneBuilder,
    camera: Camera,
    config: RenderConfig,
    /// Where the scene's parts come from in the description.
    pub origins: Origins,
}

impl Prepared {
    /// The bounding sphere the built scene will have (no BVH is built for it).
    pub fn bounding_sphere(&self) -> (lumos_core::math::Vec3, f32) {
        self.builder.bounding_sphere()
    }

    /// Builds the scene (the BVH included).
    pub fn build(self) -> LoadedScene {
        LoadedScene { scene: self.builder.build(self.camera), config: self.config, notes: Vec::new() }
    }

    /// Makes `loaded` the scene [`Prepared::build`] would give, keeping its BVH when every
    /// primitive is unchanged ([`SceneBuilder::rebuild_into`]); returns whether it was kept.
    pub fn rebuild_into(self, loaded: &mut LoadedScene) -> bool {
        loaded.config = self.config;
        self.builder.rebuild_into(self.camera, &mut loaded.scene)
    }
}

/// Validates a description and collects its parts (meshes loaded, transforms applied) without
/// building the BVH; `base_dir` resolves mesh files, read through `cache` when one is given
/// (so that preparing an edited description again does not read them again).
pub fn prepare(desc: &SceneDesc, base_dir: &Path, overrides: &Overrides, cache: Option<&mut MeshCache>) -> Result<Prepared> {
    let config = render_config(desc, base_dir, overrides)?;
    let camera = camera(&desc.camera, config.width, config.height)?;
    crate::merl::limit_tabulated(desc)?;
    let mut b = Builder { sb: SceneBuilder::new(), named: BTreeMap::new(), base_dir, cache, images: ImageCache::default(), origins: Origins::default() };
    for (name, m) in &desc.materials {
        let m = b.textures().material(m, &format!("materials.{name}"))?;
        let id = b.add_material(m, format!("materials.{name}"));
        b.named.insert(name.as_str(), id);
    }
    match &desc.background {
        None => {}
        Some(BackgroundDesc::Color(c)) => b.sb.set_background(spectral(c, "background", true)?),
        Some(BackgroundDesc::Image(e)) => b.sb.set_environment(environment(e, base_dir)?),
    }
    for (i, l) in desc.lights.iter().enumerate() {
        b.light(l, &format!("lights[{i}]"))?;
    }
    for (i, o) in desc.objects.iter().enumerate() {
        b.object(o, &format!("objects[{i}]"), None)?;
    }
    let primitives = u64::from(b.sb.primitive_count());
    memory::check("objects", primitives * BUILD_BYTES_PER_PRIMITIVE, || format!("a scene of {primitives} primitives"), "its BVH")?;
    Ok(Prepared { builder: b.sb, camera, config, origins: b.origins })
}

/// Builds the runtime scene from a description; `base_dir` resolves mesh files.
pub fn build(desc: &SceneDesc, base_dir: &Path, overrides: &Overrides) -> Result<LoadedScene> {
    prepare(desc, base_dir, overrides, None).map(Prepared::build)
}
