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

pub(super) fn decode_png(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
    let err = |source| ImageError::Png {
        path: path.to_path_buf(),
        op: Operation::Read,
        source,
    };
    let decoded =
        image::load_from_memory_with_format(bytes, image::ImageFormat::Png).map_err(err)?;
    let (w, h) = (decoded.width() as usize, decoded.height() as usize);
    checked_len(path, w, h)?;
    let sixteen_bit = matches!(
        decoded.color(),
        image::ColorType::L16
            | image::ColorType::La16
            | image::ColorType::Rgb16
            | image::ColorType::Rgba16
    );
    let data = if sixteen_bit {
        decoded
            .to_rgb16()
            .into_raw()
            .iter()
            .map(|&v| linear_from_srgb(f32::from(v) / 65535.0))
            .collect()
    } else {
        let lut: Vec<f32> = (0..=255u8)
            .map(|b| linear_from_srgb(f32::from(b) / 255.0))
            .collect();
        decoded
            .to_rgb8()
            .into_raw()
            .iter()
            .map(|&b| lut[usize::from(b)])
            .collect()
    };
    Ok(Image {
        width: w,
        height: h,
        data,
    })
}

