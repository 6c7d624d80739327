//! PFM (Portable Float Map): little-endian f32 RGB, bottom row first; the reader also takes big-endian and greyscale files.

#[allow(unused_imports)]
use super::*;

// ---------------------------------------------------------------------------
// PFM
// ---------------------------------------------------------------------------

pub(super) fn encode_pfm(image: &Image) -> Vec<u8> {
    let header = format!("PF\n{} {}\n-1.0\n", image.width, image.height);
    let mut out = Vec::with_capacity(header.len() + image.data.len() * 4);
    out.extend_from_slice(header.as_bytes());
    for row in image.data.chunks_exact(image.width * 3).rev() {
        for v in row {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

pub(super) fn decode_pfm(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
    let bad = |what: &str| malformed(path, format!("bad PFM header: {what}"));
    let mut sc = Scanner { bytes, pos: 0 };
    let channels = match sc.token() {
        Some(b"PF") => 3,
        Some(b"Pf") => 1,
        _ => return Err(bad("expected `PF` or `Pf` magic")),
    };
    let mut number = |what: &str| sc.text().ok_or_else(|| bad(&format!("missing {what}")));
    let w = number("width")?;
    let width: usize = w
        .parse()
        .map_err(|_| bad(&format!("invalid width `{w}`")))?;
    let h = number("height")?;
    let height: usize = h
        .parse()
        .map_err(|_| bad(&format!("invalid height `{h}`")))?;
    let s = number("scale")?;
    let scale: f32 = s
        .parse()
        .map_err(|_| bad(&format!("invalid scale `{s}`")))?;
    if scale == 0.0 || !scale.is_finite() {
        return Err(bad(&format!(
            "scale must be a non-zero finite number, got `{s}`"
        )));
    }
    let little_endian = scale < 0.0;
    let header_end = sc.pos;
    let len = checked_len(path, width, height)?;
    let samples = len / 3 * channels;
    let data_bytes = samples * 4; // samples <= 3 * MAX_PIXELS: no overflow
                                  // The data is exactly the last `data_bytes` bytes; between the scale and
                                  // the data there must be whitespace (normally a single newline).
    let data_start = bytes
        .len()
        .checked_sub(data_bytes)
        .filter(|&s| s > header_end);
    let data_start = match data_start {
        Some(s) if bytes[header_end..s].iter().all(|&b| is_space(b)) => s,
        _ => {
            return Err(malformed(
                path,
                format!(
                    "{width}x{height} PFM needs {data_bytes} bytes of pixel data after the \
                     header, but the file has {} (truncated or wrong size)",
                    bytes.len().saturating_sub(header_end + 1)
                ),
            ));
        }
    };
    let mut image = Image::try_new(path, width, height)?;
    let mut values = bytes[data_start..].chunks_exact(4).map(|c| {
        let c = [c[0], c[1], c[2], c[3]];
        if little_endian {
            f32::from_le_bytes(c)
        } else {
            f32::from_be_bytes(c)
        }
    });
    for row in image.data.chunks_exact_mut(width * 3).rev() {
        for px in row.chunks_exact_mut(3) {
            if channels == 3 {
                for v in px.iter_mut() {
                    *v = values.next().unwrap_or(0.0);
                }
            } else {
                px.fill(values.next().unwrap_or(0.0));
            }
        }
    }
    Ok(image)
}

