//! Radiance RGBE (.hdr): flat scanlines written; flat, old-style and new-style RLE read.

#[allow(unused_imports)]
use super::*;

/// Splits a positive normal `x` into `m * 2^e` with `m` in `[0.5, 1)`.
pub(super) fn frexp(x: f64) -> (f64, i32) {
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i32 - 1022;
    let m = f64::from_bits((bits & !(0x7ff << 52)) | (1022 << 52));
    (m, e)
}

pub(super) fn rgbe_from_rgb(rgb: &[f32]) -> [u8; 4] {
    let c = |v: f32| {
        let v = f64::from(v);
        // Largest RGBE value: mantissa 255, exponent byte 255 = 255 * 2^119.
        if v.is_nan() || v <= 0.0 {
            0.0
        } else {
            v.min(255.0 * pow2(119))
        }
    };
    let (r, g, b) = (c(rgb[0]), c(rgb[1]), c(rgb[2]));
    let v = r.max(g).max(b);
    if v < 1e-32 {
        return [0, 0, 0, 0];
    }
    let (_, e) = frexp(v); // v = m * 2^e, m in [0.5, 1), e in [-106, 127]
                           // Exact power-of-two scale, so truncation is exact: the largest
                           // component maps to m * 256 in [128, 256).
    let scale = pow2(8 - e);
    [
        (r * scale) as u8,
        (g * scale) as u8,
        (b * scale) as u8,
        (e + 128) as u8,
    ]
}

pub(super) fn rgb_from_rgbe(p: [u8; 4]) -> [f32; 3] {
    if p[3] == 0 {
        return [0.0; 3];
    }
    let f = pow2(i32::from(p[3]) - 136);
    [
        (f64::from(p[0]) * f) as f32,
        (f64::from(p[1]) * f) as f32,
        (f64::from(p[2]) * f) as f32,
    ]
}

pub(super) fn encode_hdr(image: &Image) -> Vec<u8> {
    let header = format!(
        "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {} +X {}\n",
        image.height, image.width
    );
    let mut out = Vec::with_capacity(header.len() + image.data.len() / 3 * 4);
    out.extend_from_slice(header.as_bytes());
    for px in image.data.chunks_exact(3) {
        out.extend_from_slice(&rgbe_from_rgb(px));
    }
    out
}

pub(super) fn decode_hdr(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
    let bad = |what: String| malformed(path, format!("bad Radiance HDR header: {what}"));
    let mut sc = Scanner { bytes, pos: 0 };
    match sc.line() {
        Some(l) if l.starts_with(b"#?") => {}
        _ => return Err(bad("missing `#?RADIANCE` signature".into())),
    }
    loop {
        let l = sc
            .line()
            .ok_or_else(|| bad("no blank line ending the header".into()))?;
        if l.is_empty() {
            break;
        }
        let format = l.strip_prefix(b"FORMAT=").map(<[u8]>::trim_ascii);
        if let Some(fmt) = format.filter(|&f| f != b"32-bit_rle_rgbe") {
            return Err(bad(format!(
                "unsupported format `{}` (only 32-bit_rle_rgbe)",
                String::from_utf8_lossy(fmt)
            )));
        }
    }
    let res = sc
        .line()
        .ok_or_else(|| bad("missing resolution line".into()))?;
    let res = String::from_utf8_lossy(res).into_owned();
    let parts: Vec<&str> = res.split_ascii_whitespace().collect();
    let (top_down, left_right, height, width) = match parts.as_slice() {
        [ys @ ("-Y" | "+Y"), h, xs @ ("+X" | "-X"), w] => {
            let h: usize = h
                .parse()
                .map_err(|_| bad(format!("invalid height in `{res}`")))?;
            let w: usize = w
                .parse()
                .map_err(|_| bad(format!("invalid width in `{res}`")))?;
            (*ys == "-Y", *xs == "+X", h, w)
        }
        _ => {
            return Err(bad(format!(
                "unsupported resolution line `{res}` (expected `-Y h +X w` or a flip of it)"
            )));
        }
    };
    checked_len(path, width, height)?;
    let data = &bytes[sc.pos..];
    let mut reader = RgbeReader { data, pos: 0, path };
    let mut image = Image::try_new(path, width, height)?;
    let mut scanline = vec![[0u8; 4]; width];
    for row in 0..height {
        reader.scanline(&mut scanline, row)?;
        let y = if top_down { row } else { height - 1 - row };
        for (i, p) in scanline.iter().enumerate() {
            let x = if left_right { i } else { width - 1 - i };
            image.set(x, y, rgb_from_rgbe(*p));
        }
    }
    Ok(image)
}

pub(super) struct RgbeReader<'a> {
    data: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl RgbeReader<'_> {
    fn truncated(&self, row: usize) -> ImageError {
        malformed(self.path, format!("pixel data truncated in scanline {row}"))
    }

    fn byte(&mut self, row: usize) -> Result<u8, ImageError> {
        let b = *self.data.get(self.pos).ok_or_else(|| self.truncated(row))?;
        self.pos += 1;
        Ok(b)
    }

    fn pixel(&mut self, row: usize) -> Result<[u8; 4], ImageError> {
        let p = self
            .data
            .get(self.pos..self.pos + 4)
            .ok_or_else(|| self.truncated(row))?;
        self.pos += 4;
        Ok([p[0], p[1], p[2], p[3]])
    }

    fn scanline(&mut self, out: &mut [[u8; 4]], row: usize) -> Result<(), ImageError> {
        let width = out.len();
        let first = self.pixel(row)?;
        let new_rle =
            (8..=0x7fff).contains(&width) && first[0] == 2 && first[1] == 2 && first[2] & 0x80 == 0;
        if !new_rle {
            return self.flat_scanline(out, first, row);
        }
        let encoded = (usize::from(first[2]) << 8) | usize::from(first[3]);
        if encoded != width {
            return Err(malformed(
                self.path,
                format!("RLE scanline {row} has width {encoded}, expected {width}"),
            ));
        }
        for channel in 0..4 {
            let mut x = 0;
            while x < width {
                let count = self.byte(row)?;
                let (n, run) = if count > 128 {
                    (usize::from(count - 128), true)
                } else {
                    (usize::from(count), false)
                };
                if n == 0 || x + n > width {
                    return Err(malformed(
                        self.path,
                        format!("bad RLE run in scanline {row}"),
                    ));
                }
                if run {
                    let v = self.byte(row)?;
                    out[x..x + n].iter_mut().for_each(|p| p[channel] = v);
                } else {
                    for p in &mut out[x..x + n] {
                        p[channel] = self.byte(row)?;
                    }
                }
                x += n;
            }
        }
        Ok(())
    }

    /// Flat pixels, possibly with old-style RLE (`1,1,1,n` repeats the
    /// previous pixel `n << shift` times; consecutive repeats shift by 8).
    fn flat_scanline(
        &mut self,
        out: &mut [[u8; 4]],
        first: [u8; 4],
        row: usize,
    ) -> Result<(), ImageError> {
        let width = out.len();
        let mut x = 0;
        let mut shift = 0u32;
        let mut next = Some(first);
        while x < width {
            let p = match next.take() {
                Some(p) => p,
                None => self.pixel(row)?,
            };
            if p[0] == 1 && p[1] == 1 && p[2] == 1 {
                let repeat = (usize::from(p[3])).checked_shl(shift).unwrap_or(usize::MAX);
                if x == 0 || shift > 16 || repeat > width - x {
                    return Err(malformed(
                        self.path,
                        format!("bad old-style RLE run in scanline {row}"),
                    ));
                }
                let prev = out[x - 1];
                out[x..x + repeat].fill(prev);
                x += repeat;
                shift += 8;
            } else {
                out[x] = p;
                x += 1;
                shift = 0;
            }
        }
        Ok(())
    }
}

