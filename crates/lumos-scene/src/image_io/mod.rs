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
//! Textures ([`read_texture`]) may also be `.jpg`/`.jpeg`, and 8-bit data (normal maps) may be
//! read without the sRGB curve.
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

    /// A zero-filled image whose size was read from a file: the error names `path` when its
    /// memory cannot be allocated (the readers check the size against the budget first; this
    /// makes a misestimate an error too).
    fn try_new(path: &Path, width: usize, height: usize) -> Result<Image, ImageError> {
        let len = width.checked_mul(height).and_then(|n| n.checked_mul(3)).ok_or_else(|| malformed(path, format!("image size {width}x{height} overflows")))?;
        let data = lumos_core::alloc::try_filled(len, 0.0).map_err(|e| malformed(path, format!("a {width}x{height} image: {e}")))?;
        Ok(Image { width, height, data })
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

pub(crate) fn malformed(path: &Path, reason: impl Into<String>) -> ImageError {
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
    encode_srgb(f64::from(x)) as f32
}

/// The sRGB encoding curve in f64 (shared by [`srgb_from_linear`] and [`png_byte`]).
fn encode_srgb(x: f64) -> f64 {
    if x < 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// The sRGB decoding curve in f64 (shared by [`linear_from_srgb`] and [`PngQuantizer`]).
fn decode_srgb(x: f64) -> f64 {
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// The inverse of [`srgb_from_linear`]: `x / 12.92` up to `0.04045`,
/// otherwise `((x + 0.055) / 1.055)^2.4`. Not clamped.
pub fn linear_from_srgb(x: f32) -> f32 {
    decode_srgb(f64::from(x)) as f32
}

/// [`png_byte`] for a whole image: the 255 linear values at which the 8-bit code steps up,
/// computed once, so each pixel value costs a binary search instead of a power function.
pub struct PngQuantizer {
    scale: f64,
    thresholds: [f64; 255],
}

impl PngQuantizer {
    /// The quantizer for `exposure` stops.
    pub fn new(exposure: f32) -> PngQuantizer {
        // Code b is reached where round(255·srgb(v)) = b begins: srgb(v) = (b − ½)/255.
        let thresholds = std::array::from_fn(|i| decode_srgb((i as f64 + 0.5) / 255.0));
        PngQuantizer { scale: f64::from(exposure).exp2(), thresholds }
    }

    /// The 8-bit sRGB code of a linear value (0 for NaN), as [`png_byte`] gives it.
    #[inline]
    pub fn byte(&self, linear: f32) -> u8 {
        let v = f64::from(linear) * self.scale;
        self.thresholds.partition_point(|&t| t <= v) as u8
    }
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
    (encode_srgb(v) * 255.0).round().clamp(0.0, 255.0) as u8
}

// ---------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------

/// How an image is shown in 8-bit output: its exposure in stops, then its display transform
/// (PNG only; EXR, PFM and HDR store the linear values unchanged). A bare `f32` is an exposure
/// with the default `clamp`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Display {
    /// Stops: the values are multiplied by 2^exposure.
    pub exposure: f32,
    /// The display transform after the exposure, before the sRGB encoding.
    pub tonemap: Tonemap,
}

impl From<f32> for Display {
    fn from(exposure: f32) -> Display {
        Display { exposure, tonemap: Tonemap::Clamp }
    }
}

/// Writes `image` to `path`, in the format given by its extension.
///
/// `display` (the exposure in stops, the tone mapper) applies only to PNG (see [`png_byte`]
/// and [`Tonemap`]); EXR, PFM and HDR store the linear values unchanged. The write is atomic: the
/// file is written to a temporary file in the same directory, synced and
/// renamed over the target; on error the temporary is removed and the target
/// is untouched. Zero-size images and images whose `data` length is not
/// `width * height * 3` are refused.
pub fn write_image(path: &Path, image: &Image, display: impl Into<Display>) -> Result<(), ImageError> {
    let format = ImageFormat::detect(path, Operation::Write)?;
    check_size(path, image)?;
    let bytes = match format {
        ImageFormat::Pfm => encode_pfm(image),
        ImageFormat::Hdr => encode_hdr(image),
        ImageFormat::Exr => encode_exr(path, image)?,
        ImageFormat::Png => encode_png(path, image, display.into())?,
    };
    write_atomically(path, &bytes)
}

/// The bytes of the PNG file [`write_image`] writes for `image` with `display` (to show an
/// image in a notebook without a file). Errors name the file `<memory>.png`.
pub fn png_bytes(image: &Image, display: impl Into<Display>) -> Result<Vec<u8>, ImageError> {
    let path = Path::new("<memory>.png");
    check_size(path, image)?;
    encode_png(path, image, display.into())
}

/// The bytes of the OpenEXR file [`write_image`] writes for `image` (to send a render over
/// HTTP). Errors name the file `<memory>.exr`.
pub fn exr_bytes(image: &Image) -> Result<Vec<u8>, ImageError> {
    let path = Path::new("<memory>.exr");
    check_size(path, image)?;
    encode_exr(path, image)
}

/// Refuses zero-size images and images whose `data` length is not `width * height * 3`.
fn check_size(path: &Path, image: &Image) -> Result<(), ImageError> {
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
    Ok(())
}

/// Reads a `.pfm`, `.exr`, `.hdr` or `.png` file (chosen by extension).
/// PNG is sRGB-decoded to linear. The result is top row first.
pub fn read_image(path: &Path) -> Result<Image, ImageError> {
    // An extension no reader knows is refused before the file is looked for.
    ImageFormat::detect(path, Operation::Read)?;
    let bytes = fs::read(path).map_err(|e| io_error(path, Operation::Read, e))?;
    decode_image(path, bytes)
}

/// The image in `bytes`, of the format `path`'s extension names (as [`read_image`] reads the
/// file at `path`; for data embedded in a program). Errors name `path`.
pub fn decode_image(path: &Path, bytes: Vec<u8>) -> Result<Image, ImageError> {
    let format = ImageFormat::detect(path, Operation::Read)?;
    match format {
        ImageFormat::Pfm => decode_pfm(path, &bytes),
        ImageFormat::Hdr => decode_hdr(path, &bytes),
        ImageFormat::Exr => decode_exr(path, bytes),
        // Colour PNGs hold sRGB codes: the texture decoder with its sRGB curve.
        ImageFormat::Png => decode_texture(&bytes, image::ImageFormat::Png, TexelEncoding::Srgb, path),
    }
}

// ---------------------------------------------------------------------------
// Atomic write
// ---------------------------------------------------------------------------

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` through a new temporary file in the same directory, synced and
/// renamed over `path`: a reader never sees a half-written file, and a failure leaves none.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ImageError> {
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

/// Checks reader-side dimensions and returns the number of f32 values: a size that is zero,
/// beyond [`MAX_PIXELS`], or whose float image would not fit the memory budget
/// ([`crate::memory`]) is refused before anything is allocated for it.
fn checked_len(path: &Path, width: usize, height: usize) -> Result<usize, ImageError> {
    checked_len_with(path, width, height, FLOAT_BYTES_PER_PIXEL)
}

/// Bytes per pixel of a decoded [`Image`].
const FLOAT_BYTES_PER_PIXEL: u64 = 12;

/// [`checked_len`] for a decoder that needs `bytes_per_pixel` in all while it decodes.
fn checked_len_with(path: &Path, width: usize, height: usize, bytes_per_pixel: u64) -> Result<usize, ImageError> {
    if width == 0 || height == 0 {
        return Err(malformed(path, format!("zero image size {width}x{height}")));
    }
    let n = match width.checked_mul(height) {
        Some(n) if n <= MAX_PIXELS => n,
        _ => {
            return Err(malformed(
                path,
                format!("image size {width}x{height} is too large (at most {MAX_PIXELS} pixels)"),
            ))
        }
    };
    let bytes = n as u64 * bytes_per_pixel;
    if let Some(message) = crate::memory::refusal(bytes, || format!("a {width}x{height} image"), "its pixels") {
        return Err(malformed(path, message));
    }
    Ok(n * 3)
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

mod hdr;
mod openexr;
pub(crate) use openexr::check_exr_header;
mod pfm;
mod png;
mod texture;
#[cfg(test)]
mod tests;
mod tonemap;

use self::hdr::*;
use self::openexr::*;
use self::pfm::*;
use self::png::*;
pub use self::texture::{decode_texture, read_texture, TexelEncoding, TEXTURE_EXTENSIONS};
pub use self::png::srgb8;
pub use self::tonemap::Tonemap;
