//! 8-bit sRGB PNG through the `image` crate; exposure, the display transform and the sRGB
//! curve on write.

#[allow(unused_imports)]
use super::*;

pub(super) fn encode_png(path: &Path, image: &Image, display: Display) -> Result<Vec<u8>, ImageError> {
    use image::ImageEncoder;
    let (Ok(w), Ok(h)) = (u32::try_from(image.width), u32::try_from(image.height)) else {
        return Err(invalid(path, "image is too large for PNG"));
    };
    let bytes = srgb8(image, display);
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



/// The 8-bit sRGB values a PNG of `image` holds with `display` (the exposure, the display
/// transform, the sRGB encoding, rounded), three per pixel, top row first.
pub fn srgb8(image: &Image, display: impl Into<Display>) -> Vec<u8> {
    let display = display.into();
    match display.tonemap {
        // Clamping is per channel: the quantizer's thresholds, no power function per value.
        Tonemap::Clamp => {
            let quantizer = PngQuantizer::new(display.exposure);
            image.data.iter().map(|&v| quantizer.byte(v)).collect()
        }
        t => {
            let scale = f64::from(display.exposure).exp2();
            image.data.chunks_exact(3).flat_map(|c| t.apply([0, 1, 2].map(|k| f64::from(c[k]) * scale)).map(|v| (encode_srgb(v) * 255.0).round() as u8)).collect()
        }
    }
}
