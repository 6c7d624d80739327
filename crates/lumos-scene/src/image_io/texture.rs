//! Images read as textures: `.png` and `.jpg`/`.jpeg` through the `image` crate (8 or 16 bits
//! per channel, sRGB-decoded for colours, or read as linear data for normal maps), `.exr`,
//! `.hdr` and `.pfm` as the linear values they store.

#[allow(unused_imports)]
use super::*;

/// How the integer codes of an 8- or 16-bit image become linear values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TexelEncoding {
    /// Colour: the codes are sRGB-encoded and decoded with the exact sRGB curve.
    Srgb,
    /// Data (normal maps): code / max code, no curve.
    Linear,
}

/// The file extensions [`read_texture`] accepts, lower case.
pub const TEXTURE_EXTENSIONS: [&str; 6] = ["png", "jpg", "jpeg", "exr", "hdr", "pfm"];

/// Reads a texture image (row-major, top row first). Float formats (`.exr`, `.hdr`, `.pfm`)
/// are linear and read unchanged whatever `encoding` says; `.png`, `.jpg` and `.jpeg` are
/// decoded as `encoding` says. Alpha is ignored; grey images are replicated to RGB.
pub fn read_texture(path: &Path, encoding: TexelEncoding) -> Result<Image, ImageError> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    let format = match ext.as_deref() {
        Some("png") => image::ImageFormat::Png,
        Some("jpg") | Some("jpeg") => image::ImageFormat::Jpeg,
        _ => return read_image(path),
    };
    let bytes = fs::read(path).map_err(|e| io_error(path, Operation::Read, e))?;
    decode_texture(&bytes, format, encoding, path)
}

/// Decodes an encoded PNG or JPEG image (`format`) held in memory as [`read_texture`] does;
/// `path` names it in errors (for an image inside another file, e.g. `scene.glb#image3`).
pub fn decode_texture(bytes: &[u8], format: image::ImageFormat, encoding: TexelEncoding, path: &Path) -> Result<Image, ImageError> {
    let error = |source: image::ImageError| match format {
        image::ImageFormat::Png => ImageError::Png { path: path.to_path_buf(), op: Operation::Read, source },
        _ => malformed(path, format!("JPEG error: {source}")),
    };
    // The size the header declares is checked before anything is decoded: the decoder's own
    // buffer (at most 8 bytes a pixel, RGBA16), the RGB copy (6) and the float image (12).
    let reader = || image::ImageReader::with_format(Cursor::new(bytes), format);
    let (w, h) = reader().into_dimensions().map_err(error)?;
    checked_len_with(path, w as usize, h as usize, 8 + 6 + FLOAT_BYTES_PER_PIXEL)?;
    let decoded = reader().decode().map_err(error)?;
    let (w, h) = (decoded.width() as usize, decoded.height() as usize);
    let curve = |x: f32| match encoding {
        TexelEncoding::Srgb => linear_from_srgb(x),
        TexelEncoding::Linear => x,
    };
    let sixteen_bit = matches!(decoded.color(), image::ColorType::L16 | image::ColorType::La16 | image::ColorType::Rgb16 | image::ColorType::Rgba16);
    let mut image = Image::try_new(path, w, h)?;
    if sixteen_bit {
        image.data.iter_mut().zip(decoded.to_rgb16().into_raw()).for_each(|(d, v)| *d = curve(f32::from(v) / 65535.0));
    } else {
        let lut: Vec<f32> = (0..=255u8).map(|b| curve(f32::from(b) / 255.0)).collect();
        image.data.iter_mut().zip(decoded.to_rgb8().into_raw()).for_each(|(d, b)| *d = lut[usize::from(b)]);
    }
    Ok(image)
}
