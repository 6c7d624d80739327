//! Image textures: a grid of linear-RGB texels looked up with bilinear or nearest filtering and
//! repeat or clamp wrapping (PBR book 4th ed. §10.4.3, "Image Texture Evaluation").
//!
//! `{"image": "wood.png", "scale": [4, 4], "wrap": "repeat", "filter": "bilinear"}`.
//!
//! Conventions: (u, v) = (0, 0) is the bottom-left corner of the image and v grows upward, so
//! v = 0 is the image's bottom row (OBJ, Blender and pbrt-v4; glTF's v points down, so a glTF
//! importer flips it). Texel (i, j), j counted from the bottom row, has its centre at
//! ((i + 0.5)/w, (j + 0.5)/h). The lookup point is (u·su, v·sv); bilinear filtering blends the
//! four texels whose centres surround it, nearest filtering takes the texel it falls in.

use crate::color::Color;
use std::fmt;
use std::sync::Arc;

/// How texture coordinates outside [0, 1) are mapped back onto the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// The image tiles the plane: u ≡ u + 1 (texel indices modulo the size).
    #[default]
    Repeat,
    /// The edge texels extend outward.
    Clamp,
}

/// How a texture point between texel centres is given a value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TexelFilter {
    /// Bilinear interpolation of the four nearest texel centres.
    #[default]
    Bilinear,
    /// The value of the texel the point falls in.
    Nearest,
}

/// Linear-RGB texels, decoded once per file and shared between textures through an `Arc`.
#[derive(Clone, PartialEq)]
pub struct TextureImage {
    width: usize,
    height: usize,
    /// Row-major, bottom row first (so row j is the one whose centre has v = (j + 0.5)/h).
    texels: Vec<Color>,
    max: Color,
}

impl fmt::Debug for TextureImage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "TextureImage({}×{}, max {:?})", self.width, self.height, self.max)
    }
}

impl TextureImage {
    /// An image from texels stored row-major with the **top** row first, as image files store
    /// them; `None` unless there are `width·height ≥ 1` texels, all finite and non-negative.
    pub fn from_top_row_first(width: usize, height: usize, texels: &[Color]) -> Option<TextureImage> {
        if width == 0 || height == 0 || width.checked_mul(height) != Some(texels.len()) {
            return None;
        }
        TextureImage::bottom_row_first(width, height, texels.chunks_exact(width).rev().flatten().copied().collect())
    }

    /// The image of `width·height` texels stored bottom row first; `None` unless all are
    /// finite and non-negative.
    fn bottom_row_first(width: usize, height: usize, texels: Vec<Color>) -> Option<TextureImage> {
        if !texels.iter().all(|c| c.is_finite() && c.r >= 0.0 && c.g >= 0.0 && c.b >= 0.0) {
            return None;
        }
        let max = texels.iter().fold(Color::BLACK, |m, c| Color::new(m.r.max(c.r), m.g.max(c.g), m.b.max(c.b)));
        Some(TextureImage { width, height, texels, max })
    }

    /// Width in texels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Texel (i, j), j counted from the bottom row.
    #[inline]
    pub fn texel(&self, i: usize, j: usize) -> Color {
        self.texels[j * self.width + i]
    }

    /// The largest value of each channel over all texels.
    pub fn max_value(&self) -> Color {
        self.max
    }

    /// The image with `f` applied to every texel; `None` when a result is not finite and
    /// non-negative.
    pub fn map(&self, f: impl Fn(Color) -> Color) -> Option<TextureImage> {
        TextureImage::bottom_row_first(self.width, self.height, self.texels.iter().map(|&c| f(c)).collect())
    }
}

/// An image placed on a surface: the shared texels plus the lookup settings.
#[derive(Clone, Debug)]
pub struct ImageTexture {
    /// The texels.
    pub image: Arc<TextureImage>,
    /// Repetitions per unit of (u, v): the image is looked up at (u·su, v·sv).
    pub scale: [f32; 2],
    /// Wrapping outside [0, 1).
    pub wrap: Wrap,
    /// Filtering between texel centres.
    pub filter: TexelFilter,
}

impl PartialEq for ImageTexture {
    /// Equal when they share the same texels (the same decoded file) and settings.
    fn eq(&self, other: &ImageTexture) -> bool {
        Arc::ptr_eq(&self.image, &other.image) && self.scale == other.scale && self.wrap == other.wrap && self.filter == other.filter
    }
}

/// Keeps a continuous texel coordinate where i64 arithmetic cannot overflow (far beyond any
/// image size, so nothing representable in f32 changes meaning), NaN mapped to 0.
#[inline(always)]
fn bounded(x: f32) -> f32 {
    if x.is_nan() { 0.0 } else { x.clamp(-1.0e9, 1.0e9) }
}

impl ImageTexture {
    /// Maps a texel index onto the image according to the wrap mode.
    #[inline(always)]
    fn wrap_index(&self, i: i64, n: usize) -> usize {
        match self.wrap {
            Wrap::Repeat => i.rem_euclid(n as i64) as usize,
            Wrap::Clamp => i.clamp(0, n as i64 - 1) as usize,
        }
    }

    /// The filtered value at texture coordinates `uv`.
    #[inline]
    pub fn eval(&self, uv: [f32; 2]) -> Color {
        let img = &*self.image;
        let (w, h) = (img.width, img.height);
        // Continuous texel coordinates: texel i covers [i, i + 1), its centre at i + 0.5.
        let x = bounded(uv[0] * self.scale[0] * w as f32);
        let y = bounded(uv[1] * self.scale[1] * h as f32);
        match self.filter {
            TexelFilter::Nearest => img.texel(self.wrap_index(super::fast_floor(x), w), self.wrap_index(super::fast_floor(y), h)),
            TexelFilter::Bilinear => {
                let (x, y) = (x - 0.5, y - 0.5);
                let (x0, y0) = (super::fast_floor(x), super::fast_floor(y));
                let (fx, fy) = (x - x0 as f32, y - y0 as f32);
                let (i0, i1) = (self.wrap_index(x0, w), self.wrap_index(x0 + 1, w));
                let (j0, j1) = (self.wrap_index(y0, h), self.wrap_index(y0 + 1, h));
                let bottom = img.texel(i0, j0) * (1.0 - fx) + img.texel(i1, j0) * fx;
                let top = img.texel(i0, j1) * (1.0 - fx) + img.texel(i1, j1) * fx;
                bottom * (1.0 - fy) + top * fy
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4×2 image (powers of two, so texel centres are exact in f32): top row 0..3, bottom 4..7
    /// as grey levels 0.1·k.
    fn grid(wrap: Wrap, filter: TexelFilter) -> ImageTexture {
        let texels: Vec<Color> = (0..8).map(|k| Color::new(0.1 * k as f32, 1.0, 0.5)).collect();
        let image = Arc::new(TextureImage::from_top_row_first(4, 2, &texels).unwrap());
        ImageTexture { image, scale: [1.0, 1.0], wrap, filter }
    }

    fn centre(i: usize, j: usize) -> [f32; 2] {
        [(i as f32 + 0.5) / 4.0, (j as f32 + 0.5) / 2.0]
    }

    #[test]
    fn v_zero_is_the_bottom_row() {
        let t = grid(Wrap::Repeat, TexelFilter::Nearest);
        // Bottom row (j = 0) is the file's second row: 0.4 .. 0.7.
        assert_eq!(t.eval([0.1, 0.1]).r, 0.1 * 4.0);
        assert_eq!(t.eval([0.1, 0.9]).r, 0.0);
        assert_eq!(t.eval([0.9, 0.9]).r, 0.1 * 3.0);
    }

    #[test]
    fn bilinear_is_exact_at_texel_centres() {
        let t = grid(Wrap::Repeat, TexelFilter::Bilinear);
        for j in 0..2 {
            for i in 0..4 {
                assert_eq!(t.eval(centre(i, j)), t.image.texel(i, j), "texel ({i}, {j})");
            }
        }
    }

    #[test]
    fn bilinear_midpoints_are_averages() {
        let t = grid(Wrap::Clamp, TexelFilter::Bilinear);
        let img = &t.image;
        // Between texels (1, 0) and (2, 0): u = 0.5, v = 0.25.
        let mid = t.eval([0.5, 0.25]);
        assert!((mid.r - 0.5 * (img.texel(1, 0).r + img.texel(2, 0).r)).abs() < 1e-6);
        // The centre of the four texels (1..2, 0..1): u = 0.5, v = 0.5.
        let four = t.eval([0.5, 0.5]);
        let avg = (img.texel(1, 0).r + img.texel(2, 0).r + img.texel(1, 1).r + img.texel(2, 1).r) / 4.0;
        assert!((four.r - avg).abs() < 1e-6, "{} vs {avg}", four.r);
        assert!((four.g - 1.0).abs() < 1e-6 && (four.b - 0.5).abs() < 1e-6);
    }

    #[test]
    fn repeat_wraps_and_clamp_holds_the_edge() {
        let t = grid(Wrap::Repeat, TexelFilter::Bilinear);
        for (a, b) in [([1.25, 0.3], [0.25, 0.3]), ([-0.75, 0.3], [0.25, 0.3]), ([0.3, 1.2], [0.3, 0.2]), ([0.4, -0.9], [0.4, 0.1])] {
            let (ca, cb) = (t.eval(a), t.eval(b));
            assert!((ca.r - cb.r).abs() < 1e-5, "{a:?} ≢ {b:?}: {} vs {}", ca.r, cb.r);
        }
        // Repeat: halfway between the last and the first column blends them.
        let edge = t.eval([1.0, 0.25]);
        assert!((edge.r - 0.5 * (t.image.texel(3, 0).r + t.image.texel(0, 0).r)).abs() < 1e-6);
        let c = grid(Wrap::Clamp, TexelFilter::Bilinear);
        assert_eq!(c.eval([1.7, 0.25]), c.image.texel(3, 0));
        assert_eq!(c.eval([-3.0, 0.25]), c.image.texel(0, 0));
        assert_eq!(c.eval([0.0, 0.0]), c.image.texel(0, 0));
        assert_eq!(c.eval([1.0, 1.0]), c.image.texel(3, 1));
        let n = grid(Wrap::Clamp, TexelFilter::Nearest);
        assert_eq!(n.eval([1.0, 1.0]), n.image.texel(3, 1));
        assert_eq!(n.eval([-0.1, 0.6]), n.image.texel(0, 1));
    }

    #[test]
    fn scale_repeats_the_image() {
        let mut t = grid(Wrap::Repeat, TexelFilter::Nearest);
        t.scale = [2.0, 3.0];
        // u·2 = 1.1 ≡ 0.1, v·3 = 1.2 ≡ 0.2.
        assert_eq!(t.eval([0.55, 0.4]), grid(Wrap::Repeat, TexelFilter::Nearest).eval([0.1, 0.2]));
    }

    #[test]
    fn absurd_coordinates_do_not_panic() {
        for filter in [TexelFilter::Bilinear, TexelFilter::Nearest] {
            for wrap in [Wrap::Repeat, Wrap::Clamp] {
                let t = grid(wrap, filter);
                for uv in [[f32::NAN, 0.5], [f32::INFINITY, f32::NEG_INFINITY], [1e30, -1e30]] {
                    assert!(t.eval(uv).is_finite());
                }
            }
        }
    }

    #[test]
    fn rejects_bad_sizes_and_values() {
        assert!(TextureImage::from_top_row_first(0, 1, &[]).is_none());
        assert!(TextureImage::from_top_row_first(2, 1, &[Color::WHITE]).is_none());
        assert!(TextureImage::from_top_row_first(1, 1, &[Color::new(-1.0, 0.0, 0.0)]).is_none());
        assert!(TextureImage::from_top_row_first(1, 1, &[Color::new(f32::NAN, 0.0, 0.0)]).is_none());
        let img = TextureImage::from_top_row_first(2, 1, &[Color::new(0.2, 3.0, 0.0), Color::new(0.7, 0.1, 0.0)]).unwrap();
        assert_eq!(img.max_value(), Color::new(0.7, 3.0, 0.0));
    }
}
