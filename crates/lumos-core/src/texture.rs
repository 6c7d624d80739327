//! Textures for colour parameters: constants, the procedural checkerboard and images.
//!
//! `{"checker": {"even": [1,1,1], "odd": [0.1,0.1,0.1], "scale": 8}}`: the colour is `even`
//! where floor(u·su) + floor(v·sv) is even, `odd` elsewhere (u, v the shape's texture coordinates).
//! `{"image": "wood.png", "scale": [su, sv]}`: see [`image`] (v = 0 is the image's bottom row).
//!
//! A texture is `Clone`, not `Copy` (an image shares its texels through an `Arc`); the
//! integrators evaluate it by reference, so no sample clones one.

pub mod image;

pub use image::{ImageTexture, TexelFilter, TextureImage, Wrap};

use crate::color::Color;

/// A colour-valued function of texture coordinates.
#[derive(Clone, Debug, PartialEq)]
pub enum Texture {
    /// The same colour everywhere.
    Constant(Color),
    /// A checkerboard.
    Checker {
        /// Colour of even squares.
        even: Color,
        /// Colour of odd squares.
        odd: Color,
        /// Squares per unit of (u, v).
        scale: [f32; 2],
    },
    /// An image (linear texels, filtered and wrapped).
    Image(ImageTexture),
}

/// ⌊x⌋ as an integer without a libm call (x86-64 has no SSE4.1 `roundss` in its baseline).
#[inline(always)]
pub(super) fn fast_floor(x: f32) -> i64 {
    let i = x as i64;
    if (i as f32) > x { i - 1 } else { i }
}

/// An image texture's lookup, out of line so that [`Texture::eval`] stays small enough to
/// inline into the shading code for the constants and checkers most materials have.
#[inline(never)]
fn image_eval(t: &ImageTexture, uv: [f32; 2]) -> Color {
    t.eval(uv)
}

impl Texture {
    /// The colour at texture coordinates `uv`.
    #[inline(always)]
    pub fn eval(&self, uv: [f32; 2]) -> Color {
        match self {
            Texture::Constant(c) => *c,
            Texture::Checker { even, odd, scale } => {
                let i = fast_floor(uv[0] * scale[0]) + fast_floor(uv[1] * scale[1]);
                if i & 1 == 0 { *even } else { *odd }
            }
            Texture::Image(t) => image_eval(t, uv),
        }
    }

    /// True when the texture is black everywhere.
    pub fn is_black(&self) -> bool {
        match self {
            Texture::Constant(c) => c.is_black(),
            Texture::Checker { even, odd, .. } => even.is_black() && odd.is_black(),
            Texture::Image(t) => t.image.max_value().is_black(),
        }
    }

    /// True when the value depends on the texture coordinates.
    pub fn varies(&self) -> bool {
        !matches!(self, Texture::Constant(_))
    }

    /// The largest value of any channel anywhere (for power estimates).
    pub fn max_value(&self) -> Color {
        match self {
            Texture::Constant(c) => *c,
            Texture::Checker { even, odd, .. } => Color::new(even.r.max(odd.r), even.g.max(odd.g), even.b.max(odd.b)),
            Texture::Image(t) => t.image.max_value(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checker_parity() {
        let t = Texture::Checker { even: Color::WHITE, odd: Color::BLACK, scale: [4.0, 4.0] };
        assert_eq!(t.eval([0.1, 0.1]), Color::WHITE);
        assert_eq!(t.eval([0.3, 0.1]), Color::BLACK);
        assert_eq!(t.eval([0.3, 0.3]), Color::WHITE);
        assert_eq!(t.eval([-0.1, 0.1]), Color::BLACK);
    }
}
