//! OpenEXR through the `exr` crate: one RGB layer of f32 channels.

#[allow(unused_imports)]
use super::*;

pub(super) fn encode_exr(path: &Path, image: &Image) -> Result<Vec<u8>, ImageError> {
    use exr::prelude::{Encoding, SpecificChannels, Vec2, WritableImage};
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let [r, g, b] = image.get(x, y);
        (r, g, b)
    });
    let exr_image = exr::image::Image::from_encoded_channels(
        (image.width, image.height),
        Encoding::SMALL_LOSSLESS,
        channels,
    );
    let mut out = Cursor::new(Vec::new());
    exr_image
        .write()
        .to_buffered(&mut out)
        .map_err(|source| ImageError::Exr {
            path: path.to_path_buf(),
            op: Operation::Write,
            source,
        })?;
    Ok(out.into_inner())
}

pub(super) fn decode_exr(path: &Path, bytes: Vec<u8>) -> Result<Image, ImageError> {
    use exr::prelude::traits::*;
    use exr::prelude::Vec2; // builder extension traits (the full prelude shadows `Image`, `Result`)
    type Pixels = Result<Image, ImageError>;
    let read = move || {
        read()
            .no_deep_data()
            .largest_resolution_level()
            .rgb_channels(
                |size: Vec2<usize>, _| -> Pixels {
                    checked_len(path, size.width(), size.height())?;
                    Ok(Image::new(size.width(), size.height()))
                },
                |pixels: &mut Pixels, pos: Vec2<usize>, (r, g, b): (f32, f32, f32)| {
                    let (x, y) = (pos.x(), pos.y());
                    if let Some(img) = pixels.as_mut().ok().filter(|i| x < i.width && y < i.height)
                    {
                        img.set(x, y, [r, g, b]);
                    }
                },
            )
            .first_valid_layer()
            .all_attributes()
            .from_buffered(Cursor::new(bytes))
    };
    // The exr crate is not guaranteed panic-free on corrupt files; turn a
    // panic into an error rather than taking the renderer down.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(read))
        .map_err(|_| malformed(path, "the OpenEXR decoder failed on corrupt data"))?;
    let exr_image = result.map_err(|source| ImageError::Exr {
        path: path.to_path_buf(),
        op: Operation::Read,
        source,
    })?;
    exr_image.layer_data.channel_data.pixels
}

