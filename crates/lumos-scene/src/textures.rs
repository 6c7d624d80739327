//! Image textures of a scene (docs/textures.md): `{"image": "wood.png", "scale": [su, sv],
//! "wrap": "repeat", "filter": "bilinear"}` for any colour, `"normal_map": {"image": "n.png"}`.
//!
//! Each file is decoded once per encoding (sRGB colour or linear data) and shared by every
//! texture that names it through an `Arc`; the cache lives in a [`crate::obj::MeshCache`] when
//! one is given, so a scene built again after a parameter edit does not decode its images again.
//! The same cache keeps the `measured` materials' BSDFs (a MERL file is 35 MB to read, a
//! tabulated material 0.3 s to tabulate), built once per file or description.

use crate::error::{Result, SceneError};
use crate::image_io::{read_texture, Image, TexelEncoding, TEXTURE_EXTENSIONS};
use lumos_core::bsdf::Measured;
use lumos_core::texture::TextureImage;
use lumos_core::Color;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::SystemTime;

/// A file's modification time and size: a cached reading of it is reused while both stay.
pub(crate) type Stamp = (Option<SystemTime>, u64);

/// The [`Stamp`] of `file` now; `None` when it cannot be read.
pub(crate) fn stamp(file: &Path) -> Option<Stamp> {
    std::fs::metadata(file).ok().map(|m| (m.modified().ok(), m.len()))
}

/// Where a `measured` BSDF's table came from.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) enum MeasuredSource {
    /// A MERL file.
    File(PathBuf),
    /// A tabulated material, by its description (constant parameters: it alone fixes the table).
    Tabulated(String),
}

/// Decoded texture images by file and encoding, and built measured BSDFs by source. A file
/// whose size or modification time changed is read again.
#[derive(Default)]
pub struct ImageCache {
    files: HashMap<(PathBuf, TexelEncoding), (Option<Stamp>, Arc<TextureImage>)>,
    measured: HashMap<MeasuredSource, (Option<Stamp>, Arc<Measured>)>,
}

impl ImageCache {
    /// The texels of `file` decoded with `encoding`; `json_path` names the key for errors.
    pub fn load(&mut self, file: &Path, encoding: TexelEncoding, json_path: &str) -> Result<Arc<TextureImage>> {
        let stamp = stamp(file);
        let key = (file.to_path_buf(), encoding);
        if let Some((s, image)) = self.files.get(&key) {
            if stamp.is_some() && *s == stamp {
                return Ok(image.clone());
            }
        }
        let image = Arc::new(decode(file, encoding, json_path)?);
        self.files.insert(key, (stamp, image.clone()));
        Ok(image)
    }

    /// The measured BSDF of `source`, built by `build` unless held from before (a file while
    /// its stamp is unchanged).
    pub(crate) fn measured(&mut self, source: MeasuredSource, build: impl FnOnce() -> Result<Measured>) -> Result<Arc<Measured>> {
        let stamp = match &source {
            MeasuredSource::File(file) => stamp(file),
            MeasuredSource::Tabulated(_) => None,
        };
        if let Some((s, bsdf)) = self.measured.get(&source) {
            if matches!(source, MeasuredSource::Tabulated(_)) || (stamp.is_some() && *s == stamp) {
                return Ok(bsdf.clone());
            }
        }
        let bsdf = Arc::new(build()?);
        self.measured.insert(source, (stamp, bsdf.clone()));
        Ok(bsdf)
    }

    /// Number of decoded images held.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// True when no image is held.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
}

fn decode(file: &Path, encoding: TexelEncoding, json_path: &str) -> Result<TextureImage> {
    let ext = file.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !ext.as_deref().is_some_and(|e| TEXTURE_EXTENSIONS.contains(&e)) {
        let found = ext.map_or_else(|| "no file extension".to_string(), |e| format!("extension `.{e}`"));
        return Err(SceneError::at(json_path, format!("`{}`: unsupported texture format ({found}; expected .png, .jpg, .jpeg, .exr, .hdr or .pfm)", file.display())));
    }
    if !file.is_file() {
        return Err(SceneError::at(json_path, format!("texture image `{}` does not exist", file.display())));
    }
    let image = read_texture(file, encoding).map_err(|e| SceneError::at(json_path, e.to_string()))?;
    texture_image(&image).ok_or_else(|| SceneError::at(json_path, format!("`{}`: expected finite, non-negative texel values", file.display())))
}

/// The texels of a decoded image; `None` unless they are finite and non-negative.
pub fn texture_image(image: &Image) -> Option<TextureImage> {
    let texels: Vec<Color> = image.data.chunks_exact(3).map(|c| Color::new(c[0], c[1], c[2])).collect();
    TextureImage::from_top_row_first(image.width, image.height, &texels)
}

/// `image` with every texel multiplied by `tint` (a copy; the same texels when `tint` is white).
/// For formats whose textures are products of a colour and an image (MTL `Kd` · `map_Kd`,
/// glTF factors): lumos textures have no factor of their own.
pub fn tinted(image: &Arc<TextureImage>, tint: Color) -> Arc<TextureImage> {
    if tint == Color::WHITE {
        return image.clone();
    }
    // A finite, non-negative tint keeps the texels valid; anything else keeps the image as it is.
    image.map(|c| c * tint).map_or_else(|| image.clone(), Arc::new)
}
