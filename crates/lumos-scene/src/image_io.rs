//! Reading and writing linear-RGB float images.
//!
//! Supported formats, chosen by the (case-insensitive) file extension:
//!
//! * `.exr` — OpenEXR, a single RGB layer with 32-bit float channels
//!   (ZIP-compressed scanlines), via the `exr` crate. Values are stored
//!   unchanged, so a round trip is bit-exact.
//! * `.pfm` — Portable Float Map: an ASCII header `PF\n{w} {h}\n-1.0\n`
//!   followed by little-endian `f32` RGB triples, bottom row first, as the
//!   format requires. Values are stored unchanged (bit-exact round trip). The
//!   reader also accepts big-endian files (positive scale), greyscale `Pf`
//!   files (replicated to RGB) and arbitrary whitespace in the header.
//! * `.hdr` — Radiance RGBE (`#?RADIANCE`, `FORMAT=32-bit_rle_rgbe`,
//!   `-Y h +X w`). Written as flat scanlines; the reader handles flat,
//!   old-style RLE and new-style RLE scanlines. Precision is that of RGBE: a
//!   shared 8-bit exponent with 8-bit mantissas, so each component is within
//!   `max(r, g, b) / 128` of the original. NaN and negative values are stored
//!   as 0.
//! * `.png` — 8-bit sRGB, via the `image` crate. Only here does the writer's
//!   exposure apply: `value * 2^exposure`, NaN → 0, clamp to `[0, 1]`, the
//!   exact sRGB transfer curve, round to 8 bits (see [`png_byte`]). The reader
//!   decodes sRGB back to linear (8- and 16-bit files).
//!
//! Images are row-major, top row first, 3 `f32` per pixel ([`Image`]).
//!
//! **Atomic writes.** [`write_image`] first encodes the whole file in memory,
//! then writes it to a temporary file in the target's directory
//! (`.{name}.tmp-{pid}-{n}`), flushes and syncs it, and renames it over the
//! target. On any error the temporary file is removed and the target is left
//! untouched: a reader never sees a half-written image.
//!
//! Malformed input (truncated files, wrong sizes, absurd or overflowing
//! dimensions, zero sizes) is reported as an [`ImageError`] that names the
//! file and what went wrong; it never panics.

use std::fmt;
use std::fs;
use std::io::{self, Cursor, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Largest number of pixels the readers accept (16384 x 16384), so that a
/// corrupt header cannot make us allocate an absurd amount of memory.
const MAX_PIXELS: usize = 1 << 28;

/// A linear-RGB float image, row-major, top row first, 3 f32 per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height * 3` values: pixel `(x, y)` is at `3 * (y * width + x)`.
    pub data: Vec<f32>,
}

impl Image {
    /// A zero-filled (black) image.
    ///
    /// Panics if `width * height * 3` overflows `usize`.
    pub fn new(width: usize, height: usize) -> Image {
        let len = width
            .checked_mul(height)
            .and_then(|n| n.checked_mul(3))
            .expect("image size overflows usize");
        Image {
            width,
            height,
            data: vec![0.0; len],
        }
    }

    /// The RGB value of pixel `(x, y)` (`y = 0` is the top row).
    ///
    /// Panics if the pixel is outside the image.
    pub fn get(&self, x: usize, y: usize) -> [f32; 3] {
        let i = self.index(x, y);
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }

    /// Sets pixel `(x, y)` (`y = 0` is the top row) to `rgb`.
    ///
    /// Panics if the pixel is outside the image.
    pub fn set(&mut self, x: usize, y: usize, rgb: [f32; 3]) {
        let i = self.index(x, y);
        self.data[i..i + 3].copy_from_slice(&rgb);
    }

    fn index(&self, x: usize, y: usize) -> usize {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside {}x{} image",
            self.width,
            self.height
        );
        3 * (y * self.width + x)
    }
}

/// What was being done to a file when an [`ImageError`] happened.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operation {
    /// Reading an image.
    Read,
    /// Writing an image.
    Write,
    /// Working out the format from the file name ([`ImageFormat::from_path`]).
    Identify,
}

impl fmt::Display for Operation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Operation::Read => "read",
            Operation::Write => "write",
            Operation::Identify => "identify the format of",
        })
    }
}

/// An error reading or writing an image file. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file name has no extension, or one that is not supported.
    #[error(
        "cannot {op} {}: {} (expected .exr, .pfm, .png or .hdr)",
        .path.display(),
        describe_extension(.extension)
    )]
    UnsupportedExtension {
        /// The file.
        path: PathBuf,
        /// What was being attempted.
        op: Operation,
        /// The extension found (without the dot), `None` if there was none.
        extension: Option<String>,
    },
    /// An I/O error (missing directory, permission denied, ...).
    #[error("cannot {op} {}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being attempted.
        op: Operation,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
    /// The file's contents are not a valid image of its format (bad header,
    /// truncated data, wrong size, ...).
    #[error("cannot read {}: {reason}", .path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The image handed to [`write_image`] cannot be written (zero size,
    /// data length not `width * height * 3`, too large for the format).
    #[error("cannot write {}: {reason}", .path.display())]
    InvalidImage {
        /// The file.
        path: PathBuf,
        /// What is wrong with the image.
        reason: String,
    },
    /// The OpenEXR library reported an error.
    #[error("cannot {op} {}: OpenEXR error: {source}", .path.display())]
    Exr {
        /// The file.
        path: PathBuf,
        /// What was being attempted.
        op: Operation,
        /// The underlying error.
        #[source]
        source: exr::error::Error,
    },
    /// The PNG codec reported an error.
    #[error("cannot {op} {}: PNG error: {source}", .path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// What was being attempted.
        op: Operation,
        /// The underlying error.
        #[source]
        source: image::ImageError,
    },
}

fn describe_extension(extension: &Option<String>) -> String {
    match extension {
        Some(ext) => format!("unsupported extension `.{ext}`"),
        None => "no file extension".to_string(),
    }
}

fn malformed(path: &Path, reason: impl Into<String>) -> ImageError {
    ImageError::Malformed {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn invalid(path: &Path, reason: impl Into<String>) -> ImageError {
    ImageError::InvalidImage {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn io_error(path: &Path, op: Operation, source: io::Error) -> ImageError {
    ImageError::Io {
        path: path.to_path_buf(),
        op,
        source,
    }
}

/// An image file format, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// OpenEXR (`.exr`), 32-bit float RGB.
    Exr,
    /// Portable Float Map (`.pfm`), 32-bit float RGB, bottom row first.
    Pfm,
    /// PNG (`.png`), 8-bit sRGB.
    Png,
    /// Radiance RGBE (`.hdr`).
    Hdr,
}

impl ImageFormat {
    /// The format for `path`'s extension (case-insensitive: `.EXR` works).
    pub fn from_path(path: &Path) -> Result<ImageFormat, ImageError> {
        Self::detect(path, Operation::Identify)
    }

    fn detect(path: &Path, op: Operation) -> Result<ImageFormat, ImageError> {
        let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
        let format = match ext.as_deref().map(str::to_ascii_lowercase).as_deref() {
            Some("exr") => Some(ImageFormat::Exr),
            Some("pfm") => Some(ImageFormat::Pfm),
            Some("png") => Some(ImageFormat::Png),
            Some("hdr") => Some(ImageFormat::Hdr),
            _ => None,
        };
        format.ok_or_else(|| ImageError::UnsupportedExtension {
            path: path.to_path_buf(),
            op,
            extension: ext,
        })
    }
}

// ---------------------------------------------------------------------------
// sRGB
// ---------------------------------------------------------------------------

/// The exact piecewise sRGB encoding curve: `12.92 x` below `0.0031308`,
/// otherwise `1.055 x^(1/2.4) - 0.055`. Not clamped.
pub fn srgb_from_linear(x: f32) -> f32 {
    let x = f64::from(x);
    let s = if x < 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    s as f32
}

/// The inverse of [`srgb_from_linear`]: `x / 12.92` up to `0.04045`,
/// otherwise `((x + 0.055) / 1.055)^2.4`. Not clamped.
pub fn linear_from_srgb(x: f32) -> f32 {
    let x = f64::from(x);
    let l = if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    };
    l as f32
}

/// The 8-bit value the PNG writer stores for a linear value: `linear *
/// 2^exposure`, NaN → 0, clamped to `[0, 1]`, sRGB-encoded, rounded.
pub fn png_byte(linear: f32, exposure: f32) -> u8 {
    let v = f64::from(linear) * f64::from(exposure).exp2();
    if v.is_nan() || v <= 0.0 {
        return 0;
    }
    if v >= 1.0 {
        return 255;
    }
    let s = if v < 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round().clamp(0.0, 255.0) as u8
}

// ---------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------

/// Writes `image` to `path`, in the format given by its extension.
///
/// `exposure` is in stops and applies only to PNG (see [`png_byte`]); EXR,
/// PFM and HDR store the linear values unchanged. The write is atomic: the
/// file is written to a temporary file in the same directory, synced and
/// renamed over the target; on error the temporary is removed and the target
/// is untouched. Zero-size images and images whose `data` length is not
/// `width * height * 3` are refused.
pub fn write_image(path: &Path, image: &Image, exposure: f32) -> Result<(), ImageError> {
    let format = ImageFormat::detect(path, Operation::Write)?;
    if image.width == 0 || image.height == 0 {
        return Err(invalid(
            path,
            format!("image has zero size ({}x{})", image.width, image.height),
        ));
    }
    let expected = image
        .width
        .checked_mul(image.height)
        .and_then(|n| n.checked_mul(3));
    if expected != Some(image.data.len()) {
        return Err(invalid(
            path,
            format!(
                "image data has {} values, but a {}x{} RGB image needs {}",
                image.data.len(),
                image.width,
                image.height,
                expected.map_or_else(|| "more than usize::MAX".to_string(), |n| n.to_string())
            ),
        ));
    }
    let bytes = match format {
        ImageFormat::Pfm => encode_pfm(image),
        ImageFormat::Hdr => encode_hdr(image),
        ImageFormat::Exr => encode_exr(path, image)?,
        ImageFormat::Png => encode_png(path, image, exposure)?,
    };
    write_atomically(path, &bytes)
}

/// Reads a `.pfm`, `.exr`, `.hdr` or `.png` file (chosen by extension).
/// PNG is sRGB-decoded to linear. The result is top row first.
pub fn read_image(path: &Path) -> Result<Image, ImageError> {
    let format = ImageFormat::detect(path, Operation::Read)?;
    let bytes = fs::read(path).map_err(|e| io_error(path, Operation::Read, e))?;
    match format {
        ImageFormat::Pfm => decode_pfm(path, &bytes),
        ImageFormat::Hdr => decode_hdr(path, &bytes),
        ImageFormat::Exr => decode_exr(path, bytes),
        ImageFormat::Png => decode_png(path, &bytes),
    }
}

// ---------------------------------------------------------------------------
// Atomic write
// ---------------------------------------------------------------------------

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ImageError> {
    let err = |e| io_error(path, Operation::Write, e);
    let name = path.file_name().ok_or_else(|| {
        err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "path has no file name",
        ))
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let (temp, mut file) = loop {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let temp = dir.join(format!(
            ".{}.tmp-{}-{n}",
            name.to_string_lossy(),
            std::process::id()
        ));
        match fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
        {
            Ok(file) => break (temp, file),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists && n < 1_000_000 => continue,
            Err(e) => return Err(err(e)),
        }
    };
    let result = file
        .write_all(bytes)
        .and_then(|()| file.flush())
        .and_then(|()| file.sync_all())
        .and_then(|()| {
            drop(file);
            fs::rename(&temp, path)
        });
    if let Err(e) = result {
        let _ = fs::remove_file(&temp);
        return Err(err(e));
    }
    // Make the rename itself durable where the platform allows it.
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Shared helpers
// ---------------------------------------------------------------------------

/// Checks reader-side dimensions and returns the number of f32 values.
fn checked_len(path: &Path, width: usize, height: usize) -> Result<usize, ImageError> {
    if width == 0 || height == 0 {
        return Err(malformed(path, format!("zero image size {width}x{height}")));
    }
    match width.checked_mul(height) {
        Some(n) if n <= MAX_PIXELS => Ok(n * 3),
        _ => Err(malformed(
            path,
            format!("image size {width}x{height} is too large (at most {MAX_PIXELS} pixels)"),
        )),
    }
}

fn is_space(b: u8) -> bool {
    b.is_ascii_whitespace() || b == 0x0b
}

/// Walks through a file's ASCII header.
struct Scanner<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Scanner<'a> {
    /// The next whitespace-separated token (at most 64 bytes).
    fn token(&mut self) -> Option<&'a [u8]> {
        let bytes = self.bytes;
        while self.pos < bytes.len() && is_space(bytes[self.pos]) {
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < bytes.len() && !is_space(bytes[self.pos]) && self.pos - start < 64 {
            self.pos += 1;
        }
        (self.pos > start).then(|| &bytes[start..self.pos])
    }

    /// The next token as text, if it is UTF-8.
    fn text(&mut self) -> Option<&'a str> {
        self.token().and_then(|t| std::str::from_utf8(t).ok())
    }

    /// The next line without its `\n` (or `\r\n`); `None` at end of file.
    fn line(&mut self) -> Option<&'a [u8]> {
        let bytes = self.bytes;
        if self.pos >= bytes.len() {
            return None;
        }
        let start = self.pos;
        while self.pos < bytes.len() && bytes[self.pos] != b'\n' {
            self.pos += 1;
        }
        let l = &bytes[start..self.pos];
        self.pos = (self.pos + 1).min(bytes.len());
        Some(l.strip_suffix(b"\r").unwrap_or(l))
    }
}

/// `2^e` for `e` in the normal `f64` exponent range, exactly.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

// ---------------------------------------------------------------------------
// PFM
// ---------------------------------------------------------------------------

fn encode_pfm(image: &Image) -> Vec<u8> {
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

fn decode_pfm(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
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
    let mut image = Image::new(width, height);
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

// ---------------------------------------------------------------------------
// Radiance HDR (RGBE)
// ---------------------------------------------------------------------------

/// Splits a positive normal `x` into `m * 2^e` with `m` in `[0.5, 1)`.
fn frexp(x: f64) -> (f64, i32) {
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i32 - 1022;
    let m = f64::from_bits((bits & !(0x7ff << 52)) | (1022 << 52));
    (m, e)
}

fn rgbe_from_rgb(rgb: &[f32]) -> [u8; 4] {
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

fn rgb_from_rgbe(p: [u8; 4]) -> [f32; 3] {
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

fn encode_hdr(image: &Image) -> Vec<u8> {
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

fn decode_hdr(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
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
    let mut image = Image::new(width, height);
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

struct RgbeReader<'a> {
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

// ---------------------------------------------------------------------------
// OpenEXR
// ---------------------------------------------------------------------------

fn encode_exr(path: &Path, image: &Image) -> Result<Vec<u8>, ImageError> {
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

fn decode_exr(path: &Path, bytes: Vec<u8>) -> Result<Image, ImageError> {
    use exr::prelude::traits::*;
    use exr::prelude::Vec2; // builder extension traits (the full prelude shadows `Image`, `Result`)
                            // Pixels is `Err((w, h))` when the header's size is beyond MAX_PIXELS, so
                            // that a corrupt header cannot force a huge allocation.
    type Pixels = Result<Image, (usize, usize)>;
    let read = move || {
        read()
            .no_deep_data()
            .largest_resolution_level()
            .rgb_channels(
                |size: Vec2<usize>, _| -> Pixels {
                    match size.width().checked_mul(size.height()) {
                        Some(n) if n <= MAX_PIXELS && n > 0 => {
                            Ok(Image::new(size.width(), size.height()))
                        }
                        _ => Err((size.width(), size.height())),
                    }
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
    exr_image.layer_data.channel_data.pixels.map_err(|(w, h)| {
        malformed(
            path,
            format!("image size {w}x{h} is zero or too large (at most {MAX_PIXELS} pixels)"),
        )
    })
}

// ---------------------------------------------------------------------------
// PNG
// ---------------------------------------------------------------------------

fn encode_png(path: &Path, image: &Image, exposure: f32) -> Result<Vec<u8>, ImageError> {
    use image::ImageEncoder;
    let (Ok(w), Ok(h)) = (u32::try_from(image.width), u32::try_from(image.height)) else {
        return Err(invalid(path, "image is too large for PNG"));
    };
    let bytes: Vec<u8> = image.data.iter().map(|&v| png_byte(v, exposure)).collect();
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

fn decode_png(path: &Path, bytes: &[u8]) -> Result<Image, ImageError> {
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

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory for one test.
    fn test_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("lumos-image-io-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A 7x5 gradient with values from 0 up to 50, distinct per channel.
    fn gradient() -> Image {
        let (w, h) = (7, 5);
        let mut img = Image::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let t = (y * w + x) as f32 / (w * h - 1) as f32;
                img.set(x, y, [50.0 * t * t, 0.3 * t + 0.001, 0.5 * (1.0 - t)]);
            }
        }
        img
    }

    fn names_in(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn image_get_set() {
        let mut img = Image::new(3, 2);
        assert_eq!(img.data.len(), 18);
        assert_eq!(img.get(2, 1), [0.0; 3]);
        img.set(2, 1, [1.0, 2.0, 3.0]);
        assert_eq!(img.get(2, 1), [1.0, 2.0, 3.0]);
        assert_eq!(&img.data[15..18], &[1.0, 2.0, 3.0]);
    }

    #[test]
    fn format_from_path_is_case_insensitive() {
        assert_eq!(
            ImageFormat::from_path(Path::new("a.EXR")).unwrap(),
            ImageFormat::Exr
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("d/a.Pfm")).unwrap(),
            ImageFormat::Pfm
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("a.png")).unwrap(),
            ImageFormat::Png
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("a.hdr")).unwrap(),
            ImageFormat::Hdr
        );
        let e = ImageFormat::from_path(Path::new("a.tga"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("a.tga") && e.contains("`.tga`"), "{e}");
        let e = ImageFormat::from_path(Path::new("noext"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("noext") && e.contains("no file extension"),
            "{e}"
        );
    }

    #[test]
    fn pfm_round_trip_is_bit_exact() {
        let dir = test_dir("pfm-rt");
        let path = dir.join("g.pfm");
        let img = gradient();
        write_image(&path, &img, 3.0).unwrap(); // exposure ignored
        let back = read_image(&path).unwrap();
        assert_eq!(back.width, 7);
        assert_eq!(back.height, 5);
        let bits = |i: &Image| i.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&img));
        let bytes = fs::read(&path).unwrap();
        assert!(bytes.starts_with(b"PF\n7 5\n-1.0\n"));
        assert_eq!(bytes.len(), b"PF\n7 5\n-1.0\n".len() + 7 * 5 * 12);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn exr_round_trip_is_bit_exact() {
        let dir = test_dir("exr-rt");
        let path = dir.join("g.exr");
        let img = gradient();
        write_image(&path, &img, -2.0).unwrap(); // exposure ignored
        let back = read_image(&path).unwrap();
        assert_eq!((back.width, back.height), (7, 5));
        let bits = |i: &Image| i.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&img));
        assert_eq!(&fs::read(&path).unwrap()[..4], &[0x76, 0x2f, 0x31, 0x01]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn hdr_round_trip_within_rgbe_precision() {
        let dir = test_dir("hdr-rt");
        let path = dir.join("g.HDR");
        let img = gradient();
        write_image(&path, &img, 1.0).unwrap(); // exposure ignored
        let bytes = fs::read(&path).unwrap();
        let header = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 5 +X 7\n";
        assert!(bytes.starts_with(header));
        assert_eq!(bytes.len(), header.len() + 7 * 5 * 4);
        let back = read_image(&path).unwrap();
        assert_eq!((back.width, back.height), (7, 5));
        for (a, b) in img.data.chunks(3).zip(back.data.chunks(3)) {
            let max = a[0].max(a[1]).max(a[2]);
            for (&va, &vb) in a.iter().zip(b) {
                // Truncating RGBE: never above the original, and within one
                // mantissa step (< max/128) of it.
                assert!(
                    vb <= va && va - vb < max / 128.0,
                    "{va} -> {vb} (max {max})"
                );
                if va > 1e-3 && va == max {
                    assert!((va - vb) / va < 1.0 / 128.0, "{va} -> {vb}");
                }
            }
        }
        // Known encodings: 1.0 = 0.5 * 2^1 -> (128, e=129); 50 -> exact.
        assert_eq!(rgbe_from_rgb(&[1.0, 0.5, 0.0]), [128, 64, 0, 129]);
        assert_eq!(rgb_from_rgbe([128, 64, 0, 129]), [1.0, 0.5, 0.0]);
        assert_eq!(
            rgb_from_rgbe(rgbe_from_rgb(&[50.0, 0.0, 0.0])),
            [50.0, 0.0, 0.0]
        );
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn hdr_clamps_nan_negative_and_huge() {
        assert_eq!(rgbe_from_rgb(&[f32::NAN, -1.0, 0.0]), [0, 0, 0, 0]);
        assert_eq!(rgbe_from_rgb(&[1.0, -3.0, f32::NAN]), [128, 0, 0, 129]);
        let max = rgbe_from_rgb(&[f32::INFINITY, f32::MAX, 1e30]);
        assert_eq!(max[..2], [255, 255]);
        assert_eq!(max[3], 255);
        assert!(rgb_from_rgbe(max)[0].is_finite());
    }

    #[test]
    fn hdr_reads_new_style_rle() {
        let dir = test_dir("hdr-rle");
        let path = dir.join("rle.hdr");
        let mut bytes =
            b"#?RADIANCE\n# a comment\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=1\n\n-Y 2 +X 8\n".to_vec();
        for row in 0..2u8 {
            bytes.extend_from_slice(&[2, 2, 0, 8]);
            // R: literal run of 8 values.
            bytes.push(8);
            bytes.extend((0..8).map(|i| 128 + i * 10 + row));
            // G: run of 5 zeros, literal of 3.
            bytes.extend_from_slice(&[128 + 5, 0, 3, 64, 65, 66]);
            // B: run of 8.
            bytes.extend_from_slice(&[128 + 8, 32]);
            // E: run of 8 with exponent 129 (values = byte / 128).
            bytes.extend_from_slice(&[128 + 8, 129]);
        }
        fs::write(&path, &bytes).unwrap();
        let img = read_image(&path).unwrap();
        assert_eq!((img.width, img.height), (8, 2));
        assert_eq!(img.get(0, 0), [1.0, 0.0, 0.25]);
        assert_eq!(img.get(7, 0), [198.0 / 128.0, 66.0 / 128.0, 0.25]);
        assert_eq!(img.get(5, 1), [179.0 / 128.0, 64.0 / 128.0, 0.25]);

        // A truncated RLE file is an error, not a panic.
        fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        let e = read_image(&path).unwrap_err().to_string();
        assert!(e.contains("rle.hdr") && e.contains("truncated"), "{e}");
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn hdr_reads_bottom_up_and_old_rle() {
        let dir = test_dir("hdr-old");
        let path = dir.join("old.hdr");
        let mut bytes = b"#?RGBE\n\n+Y 2 +X 3\n".to_vec();
        // Stored first = bottom row: one pixel then old-style repeat x2.
        bytes.extend_from_slice(&[128, 0, 0, 129, 1, 1, 1, 2]);
        // Top row: three flat pixels.
        bytes.extend_from_slice(&[0, 128, 0, 129, 0, 0, 128, 129, 0, 0, 0, 0]);
        fs::write(&path, &bytes).unwrap();
        let img = read_image(&path).unwrap();
        assert_eq!(img.get(0, 0), [0.0, 1.0, 0.0]);
        assert_eq!(img.get(1, 0), [0.0, 0.0, 1.0]);
        assert_eq!(img.get(2, 0), [0.0, 0.0, 0.0]);
        for x in 0..3 {
            assert_eq!(img.get(x, 1), [1.0, 0.0, 0.0]);
        }
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn png_round_trip_stores_png_bytes() {
        let dir = test_dir("png-rt");
        let path = dir.join("g.png");
        let mut img = gradient();
        img.set(0, 0, [f32::NAN, -1.0, f32::INFINITY]);
        let exposure = -1.5;
        write_image(&path, &img, exposure).unwrap();
        let stored = image::open(&path).unwrap();
        assert_eq!(stored.color(), image::ColorType::Rgb8);
        let stored = stored.to_rgb8().into_raw();
        let expected: Vec<u8> = img.data.iter().map(|&v| png_byte(v, exposure)).collect();
        assert_eq!(stored, expected);
        assert_eq!(&stored[..3], &[0, 0, 255]);
        let back = read_image(&path).unwrap();
        assert_eq!((back.width, back.height), (7, 5));
        let decoded: Vec<f32> = stored
            .iter()
            .map(|&b| linear_from_srgb(f32::from(b) / 255.0))
            .collect();
        assert_eq!(back.data, decoded);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn srgb_curve_known_points() {
        let joint = 0.0031308f32;
        assert!((srgb_from_linear(joint) - 0.04045).abs() < 1e-6);
        let below = 12.92 * f64::from(joint);
        let above = 1.055 * f64::from(joint).powf(1.0 / 2.4) - 0.055;
        assert!((below - above).abs() < 1e-6, "{below} vs {above}");
        assert!((srgb_from_linear(0.5) - 0.735357).abs() < 1e-6);
        assert_eq!(srgb_from_linear(1.0), 1.0);
        assert_eq!(srgb_from_linear(0.0), 0.0);
        assert_eq!(linear_from_srgb(1.0), 1.0);
        assert!((linear_from_srgb(0.04045) - 0.0031308).abs() < 1e-6);
        assert!((linear_from_srgb(0.735357) - 0.5).abs() < 1e-6);
        for i in 0..=100 {
            let x = i as f32 / 100.0;
            assert!(
                (linear_from_srgb(srgb_from_linear(x)) - x).abs() < 1e-6,
                "{x}"
            );
        }
    }

    #[test]
    fn png_byte_known_values() {
        assert_eq!(png_byte(0.5, 0.0), 188);
        assert_eq!(png_byte(0.25, 1.0), 188);
        assert_eq!(png_byte(1.0, -1.0), 188);
        assert_eq!(png_byte(2.0, 0.0), 255);
        assert_eq!(png_byte(1.0, 0.0), 255);
        assert_eq!(png_byte(0.0, 0.0), 0);
        assert_eq!(png_byte(-1.0, 0.0), 0);
        assert_eq!(png_byte(f32::NAN, 0.0), 0);
        assert_eq!(png_byte(f32::INFINITY, 0.0), 255);
        assert_eq!(png_byte(0.001, 0.0), 3); // linear segment: 12.92 * 0.001 * 255 = 3.29
    }

    #[test]
    fn pfm_is_stored_bottom_row_first() {
        let dir = test_dir("pfm-order");
        let path = dir.join("rb.pfm");
        let mut img = Image::new(2, 2);
        for x in 0..2 {
            img.set(x, 0, [1.0, 0.0, 0.0]); // top: red
            img.set(x, 1, [0.0, 0.0, 1.0]); // bottom: blue
        }
        write_image(&path, &img, 0.0).unwrap();
        let bytes = fs::read(&path).unwrap();
        let header = b"PF\n2 2\n-1.0\n";
        assert_eq!(&bytes[..header.len()], header);
        let f = |i: usize| {
            let o = header.len() + 4 * i;
            f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap())
        };
        assert_eq!(
            [f(0), f(1), f(2)],
            [0.0, 0.0, 1.0],
            "first stored pixel is blue"
        );
        assert_eq!(
            [f(6), f(7), f(8)],
            [1.0, 0.0, 0.0],
            "last row stored is red"
        );
        assert_eq!(read_image(&path).unwrap(), img);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn pfm_reader_variants() {
        let dir = test_dir("pfm-variants");
        // Big-endian, odd whitespace and CRLF in the header.
        let path = dir.join("be.pfm");
        let mut bytes = b"PF \t\n 2   1\r\n  1.0\r\n".to_vec();
        for v in [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0] {
            bytes.extend_from_slice(&v.to_be_bytes());
        }
        fs::write(&path, &bytes).unwrap();
        let img = read_image(&path).unwrap();
        assert_eq!(img.data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        // Greyscale, two rows, bottom first.
        let path = dir.join("grey.pfm");
        let mut bytes = b"Pf\n1 2\n-1\n".to_vec();
        bytes.extend_from_slice(&0.25f32.to_le_bytes()); // bottom
        bytes.extend_from_slice(&0.75f32.to_le_bytes()); // top
        fs::write(&path, &bytes).unwrap();
        let img = read_image(&path).unwrap();
        assert_eq!(img.get(0, 0), [0.75; 3]);
        assert_eq!(img.get(0, 1), [0.25; 3]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn bad_files_give_errors_not_panics() {
        let dir = test_dir("bad");
        let cases: &[(&str, &[u8], &str)] = &[
            ("trunc.pfm", b"PF\n2 2\n-1.0\n\0\0\0\0\0\0\0\0", "truncated"),
            ("garbage.pfm", b"\x89\x12garbage\xff\xfe", "bad PFM header"),
            ("empty.pfm", b"", "bad PFM header"),
            ("noscale.pfm", b"PF\n2 2\n", "missing scale"),
            ("zero.pfm", b"PF\n0 2\n-1.0\n", "zero image size"),
            (
                "zeroscale.pfm",
                b"PF\n1 1\n0.0\n\0\0\0\0\0\0\0\0\0\0\0\0",
                "scale",
            ),
            (
                "huge.pfm",
                b"PF\n18446744073709551615 18446744073709551615\n-1.0\n",
                "too large",
            ),
            (
                "long.pfm",
                b"PF\n1 1\n-1.0\n\0\0\0\0\0\0\0\0\0\0\0\0xx",
                "wrong size",
            ),
            ("neg.pfm", b"PF\n-1 2\n-1.0\n", "invalid width"),
            ("garbage.hdr", b"not an hdr file", "signature"),
            ("nores.hdr", b"#?RADIANCE\n\n", "resolution"),
            (
                "xyze.hdr",
                b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n\0\0\0\0",
                "xyze",
            ),
            (
                "trunc.hdr",
                b"#?RADIANCE\n\n-Y 2 +X 2\n\x80\x80\x80\x81",
                "truncated",
            ),
            (
                "huge.hdr",
                b"#?RADIANCE\n\n-Y 99999999 +X 99999999\n",
                "too large",
            ),
            ("zero.hdr", b"#?RADIANCE\n\n-Y 0 +X 4\n", "zero image size"),
            (
                "garbage.exr",
                b"\x76\x2f\x31\x01garbage garbage garbage",
                "OpenEXR",
            ),
            ("empty.exr", b"", "OpenEXR"),
            ("garbage.png", b"\x89PNG\r\n\x1a\nnope", "PNG"),
        ];
        for (name, bytes, needle) in cases {
            let path = dir.join(name);
            fs::write(&path, bytes).unwrap();
            let e = read_image(&path).expect_err(name).to_string();
            assert!(e.contains(name) && e.contains(needle), "{name}: {e}");
        }
        // Truncating a valid EXR anywhere is an error, not a panic.
        let exr = dir.join("ok.exr");
        write_image(&exr, &gradient(), 0.0).unwrap();
        let full = fs::read(&exr).unwrap();
        for cut in [8, full.len() / 2, full.len() - 1] {
            let path = dir.join("cut.exr");
            fs::write(&path, &full[..cut]).unwrap();
            assert!(read_image(&path).is_err(), "cut at {cut}");
        }
        let e = read_image(&dir.join("missing.pfm"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("cannot read ") && e.contains("missing.pfm"),
            "{e}"
        );
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn write_refuses_bad_images() {
        let dir = test_dir("bad-images");
        let path = dir.join("x.pfm");
        let e = write_image(&path, &Image::new(0, 3), 0.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.pfm") && e.contains("zero size"), "{e}");
        let img = Image {
            width: 2,
            height: 2,
            data: vec![0.0; 11],
        };
        let e = write_image(&path, &img, 0.0).unwrap_err().to_string();
        assert!(e.contains("x.pfm") && e.contains("11 values"), "{e}");
        let img = Image {
            width: usize::MAX,
            height: 3,
            data: vec![],
        };
        assert!(write_image(&path, &img, 0.0).is_err());
        assert!(names_in(&dir).is_empty());
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn atomic_write_into_missing_directory_fails_naming_path() {
        let dir = test_dir("missing-dir");
        let path = dir.join("no/such/dir/out.exr");
        let e = write_image(&path, &gradient(), 0.0).unwrap_err();
        assert!(matches!(e, ImageError::Io { .. }), "{e:?}");
        let msg = e.to_string();
        assert!(
            msg.starts_with("cannot write ") && msg.contains("no/such/dir/out.exr"),
            "{msg}"
        );
        assert!(names_in(&dir).is_empty());
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn atomic_write_leaves_no_temporary_and_replaces_target() {
        let dir = test_dir("no-temp");
        for name in ["a.exr", "a.pfm", "a.png", "a.hdr"] {
            let path = dir.join(name);
            fs::write(&path, b"old contents").unwrap();
            write_image(&path, &gradient(), 0.0).unwrap();
            assert_ne!(fs::read(&path).unwrap(), b"old contents");
            assert_eq!(read_image(&path).unwrap().width, 7);
        }
        assert_eq!(names_in(&dir), vec!["a.exr", "a.hdr", "a.pfm", "a.png"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn failed_write_keeps_target_untouched() {
        let dir = test_dir("untouched");
        let path = dir.join("keep.pfm");
        fs::write(&path, b"precious").unwrap();
        let bad = Image {
            width: 2,
            height: 2,
            data: vec![0.0; 3],
        };
        assert!(write_image(&path, &bad, 0.0).is_err());
        assert_eq!(fs::read(&path).unwrap(), b"precious");
        // The target is a directory: the rename fails, the temporary goes.
        let target = dir.join("sub.pfm");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("inner"), b"x").unwrap();
        let e = write_image(&target, &gradient(), 0.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("sub.pfm"), "{e}");
        assert_eq!(names_in(&dir), vec!["keep.pfm", "sub.pfm"]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn unsupported_extension_fails_and_creates_nothing() {
        let dir = test_dir("bad-ext");
        let path = dir.join("out.tga");
        let e = write_image(&path, &gradient(), 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "cannot write {}: unsupported extension `.tga` (expected .exr, .pfm, .png or .hdr)",
                path.display()
            )
        );
        let e = write_image(&dir.join("out"), &gradient(), 0.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no file extension"), "{e}");
        assert!(names_in(&dir).is_empty());
        let e = read_image(&dir.join("in.jpg")).unwrap_err().to_string();
        assert!(e.starts_with("cannot read ") && e.contains("`.jpg`"), "{e}");
        fs::remove_dir_all(dir).unwrap();
    }

    /// The Mitsuba reference render shipped in the project's shared/ folder.
    fn mitsuba_reference() -> Option<PathBuf> {
        let rel = Path::new("shared/reference/cornell-box-mitsuba.pfm");
        let mut candidates = Vec::new();
        if let Some(dir) = std::env::var_os("LUMOS_REFERENCE_DIR") {
            candidates.push(PathBuf::from(dir).join("cornell-box-mitsuba.pfm"));
        }
        candidates.extend(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .ancestors()
                .map(|a| a.join(rel)),
        );
        candidates.push(Path::new("/work").join(rel));
        candidates.into_iter().find(|p| p.is_file())
    }

    #[test]
    fn reads_mitsuba_reference_pfm() {
        let Some(path) = mitsuba_reference() else {
            eprintln!("note: cornell-box-mitsuba.pfm not found; skipping reference PFM test");
            return;
        };
        let img = read_image(&path).unwrap();
        assert_eq!((img.width, img.height), (256, 256));
        assert_eq!(img.data.len(), 256 * 256 * 3);
        assert!(img.data.iter().all(|v| v.is_finite() && *v >= 0.0));
        let mean = img.data.iter().map(|&v| f64::from(v)).sum::<f64>() / img.data.len() as f64;
        assert!(mean > 0.0, "reference image is black");
        // Round trip through our own writer is bit-exact.
        let dir = test_dir("mitsuba");
        let copy = dir.join("copy.pfm");
        write_image(&copy, &img, 0.0).unwrap();
        assert_eq!(read_image(&copy).unwrap(), img);
        fs::remove_dir_all(dir).unwrap();
    }
}
