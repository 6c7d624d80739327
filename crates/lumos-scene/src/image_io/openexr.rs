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
    check_exr_header(path, &bytes)?;
    type Pixels = Result<Image, ImageError>;
    let read = move || {
        read()
            .no_deep_data()
            .largest_resolution_level()
            .rgb_channels(
                |size: Vec2<usize>, _| -> Pixels {
                    checked_len(path, size.width(), size.height())?;
                    Image::try_new(path, size.width(), size.height())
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


/// Refuses, before any block is decoded, an OpenEXR file whose header declares more than the
/// memory budget holds: the layer's pixels, or one block (the decoder allocates a block's
/// decompressed size as its header implies, whatever the file holds). Sizes are computed with
/// checked arithmetic, so an absurd header cannot overflow them.
pub(crate) fn check_exr_header(path: &Path, bytes: &[u8]) -> Result<(), ImageError> {
    use exr::meta::{BlockDescription, MetaData};
    let Ok(meta) = std::panic::catch_unwind(|| MetaData::read_from_buffered(Cursor::new(bytes), false)) else {
        return Err(malformed(path, "the OpenEXR decoder failed on a corrupt header"));
    };
    // An unreadable header is the decoder's to report, with its own words.
    let Ok(meta) = meta else { return Ok(()) };
    for header in meta.headers.iter().filter(|h| !h.deep) {
        let (w, h) = (header.layer_size.width(), header.layer_size.height());
        checked_len(path, w, h)?;
        let bytes_per_pixel = header.channels.list.iter().map(|c| c.sample_type.bytes_per_sample() as u64).sum::<u64>();
        let block_pixels = match header.blocks {
            BlockDescription::Tiles(t) => (t.tile_size.width() as u64).checked_mul(t.tile_size.height() as u64),
            BlockDescription::ScanLines => (header.compression.scan_lines_per_block() as u64).checked_mul(w as u64),
        };
        let block = block_pixels.and_then(|p| p.checked_mul(bytes_per_pixel)).unwrap_or(u64::MAX);
        let pixels = (w as u64 * h as u64).saturating_mul(bytes_per_pixel.max(FLOAT_BYTES_PER_PIXEL));
        // The decompressed block and its compressed source, then the whole layer.
        let what = || format!("a {w}x{h} image");
        if let Some(message) = crate::memory::refusal(block.saturating_mul(2), || format!("{} with blocks of {block} bytes", what()), "one block").or_else(|| crate::memory::refusal(pixels, what, "its pixels")) {
            return Err(malformed(path, message));
        }
    }
    Ok(())
}
