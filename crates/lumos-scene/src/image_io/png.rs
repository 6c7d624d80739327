//! 8-bit sRGB PNG through the `image` crate; exposure and the sRGB curve on write.

#[allow(unused_imports)]
use super::*;

pub(super) fn encode_png(path: &Path, image: &Image, exposure: f32) -> Result<Vec<u8>, ImageError> {
    use image::ImageEncoder;
    let (Ok(w), Ok(h)) = (u32::try_from(image.width), u32::try_from(image.height)) else {
        return Err(invalid(path, "image is too large for PNG"));
    };
    let quantizer = PngQuantizer::new(exposure);
    let bytes: Vec<u8> = image.data.iter().map(|&v| quantizer.byte(v)).collect();
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(&bytes, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|source| ImageError::Png {
            path: path.to_path_buf(),
            op: Operation::Write,
            source,
        })?;
    Ok(out)
}


