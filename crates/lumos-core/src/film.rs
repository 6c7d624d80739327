//! The film: pixel filtering and the accumulation of samples into an image with layers
//! (the beauty image and the per-term AOVs).
//!
//! `"film": {"width": 640, "height": 480, "filter": "gaussian"}`. The box filter puts each sample
//! in the pixel it was drawn in with weight 1; the Gaussian (radius 1.5 px, σ = 0.5 px, as pbrt's
//! default, minus its value at the radius) splats it onto the pixels within its radius, and each
//! pixel is the weighted mean. Tiles carry a border for the splats; they are merged in tile order
//! so that the image does not depend on thread scheduling.
//!
//! Light tracing (the t = 1 strategies of bidirectional path tracing) reaches pixels from the
//! light side: its contributions are [`Splat`]s, each landing in the pixel it projects to (a box
//! filter, as pbrt's splats), summed into a separate buffer and added to the developed image
//! times a scale (1/spp: every camera sample may splat anywhere, so a pixel's splats estimate
//! its value per sample of the whole image). The render applies them in a fixed order too.

use crate::alloc::{try_filled, try_with_capacity, OutOfMemory};
use crate::color::Color;

/// Reconstruction filter.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Filter {
    /// Weight 1 within the pixel the sample was drawn in.
    #[default]
    Box,
    /// Truncated Gaussian of radius 1.5 pixels and standard deviation 0.5 pixels.
    Gaussian,
}

const GAUSSIAN_RADIUS: f32 = 1.5;
const GAUSSIAN_SIGMA: f32 = 0.5;

impl Filter {
    /// Radius in pixels beyond the sample's own pixel that a splat may reach.
    pub fn border(&self) -> usize {
        match self {
            Filter::Box => 0,
            Filter::Gaussian => GAUSSIAN_RADIUS.ceil() as usize,
        }
    }

    /// Weight at offset (dx, dy) pixels from the sample.
    #[inline]
    pub fn weight(&self, dx: f32, dy: f32) -> f32 {
        match self {
            Filter::Box => 1.0,
            Filter::Gaussian => {
                let g = |d: f32| {
                    let edge = (-GAUSSIAN_RADIUS * GAUSSIAN_RADIUS / (2.0 * GAUSSIAN_SIGMA * GAUSSIAN_SIGMA)).exp();
                    if d.abs() >= GAUSSIAN_RADIUS { 0.0 } else { ((-d * d / (2.0 * GAUSSIAN_SIGMA * GAUSSIAN_SIGMA)).exp() - edge).max(0.0) }
                };
                g(dx) * g(dy)
            }
        }
    }
}

/// A rectangle of pixels `[x0, x1) × [y0, y1)` being rendered, with accumulators for
/// `layers` colour layers over the rectangle grown by the filter border.
#[derive(Clone, Debug)]
pub struct Tile {
    /// Left edge (inclusive).
    pub x0: usize,
    /// Top edge (inclusive).
    pub y0: usize,
    /// Right edge (exclusive).
    pub x1: usize,
    /// Bottom edge (exclusive).
    pub y1: usize,
    border: usize,
    layers: usize,
    stride: usize,
    sums: Vec<Color>,
    weights: Vec<f32>,
}

impl Tile {
    /// An empty tile, or the error when its memory cannot be allocated.
    pub fn new(x0: usize, y0: usize, x1: usize, y1: usize, filter: Filter, layers: usize) -> Result<Tile, OutOfMemory> {
        let border = filter.border();
        let stride = x1 - x0 + 2 * border;
        let rows = y1 - y0 + 2 * border;
        Ok(Tile { x0, y0, x1, y1, border, layers, stride, sums: try_filled(stride * rows * layers, Color::BLACK)?, weights: try_filled(stride * rows, 0.0)? })
    }

    /// Adds a sample at film position (`px`, `py`) in pixels (inside pixel (x, y)) carrying one colour per layer.
    #[inline]
    pub fn add_sample(&mut self, filter: Filter, x: usize, y: usize, px: f32, py: f32, values: &[Color]) {
        if filter == Filter::Box {
            let i = (y - self.y0) * self.stride + (x - self.x0);
            self.weights[i] += 1.0;
            for (sum, v) in self.sums[i * self.layers..(i + 1) * self.layers].iter_mut().zip(values) {
                *sum += *v;
            }
            return;
        }
        let b = self.border as isize;
        for dy in -b..=b {
            for dx in -b..=b {
                let (tx, ty) = (x as isize + dx, y as isize + dy);
                let w = filter.weight(tx as f32 + 0.5 - px, ty as f32 + 0.5 - py);
                if w == 0.0 {
                    continue;
                }
                let lx = (tx - self.x0 as isize + b) as usize;
                let ly = (ty - self.y0 as isize + b) as usize;
                let i = ly * self.stride + lx;
                self.weights[i] += w;
                for (l, v) in values.iter().enumerate().take(self.layers) {
                    self.sums[i * self.layers + l] += *v * w;
                }
            }
        }
    }
}

/// A contribution from the light side: `value` added to layer `layer` of pixel `pixel`
/// (row-major index).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Splat {
    /// Row-major pixel index.
    pub pixel: u32,
    /// Layer (0: the image; 1.. the terms).
    pub layer: u8,
    /// The colour added.
    pub value: Color,
}

/// The full-resolution accumulation buffer.
#[derive(Clone, Debug)]
pub struct Film {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Reconstruction filter.
    pub filter: Filter,
    layers: usize,
    sums: Vec<Color>,
    weights: Vec<f32>,
    /// Sums of [`Splat`]s per pixel and layer (empty until [`Film::enable_splats`]).
    splats: Vec<Color>,
    splat_scale: f32,
}

impl Film {
    /// An empty film with `layers` colour layers, or the error when its memory cannot be
    /// allocated.
    pub fn new(width: usize, height: usize, filter: Filter, layers: usize) -> Result<Film, OutOfMemory> {
        let pixels = width.checked_mul(height).ok_or(OutOfMemory { bytes: u64::MAX })?;
        let sums = try_filled(pixels.checked_mul(layers).ok_or(OutOfMemory { bytes: u64::MAX })?, Color::BLACK)?;
        Ok(Film { width, height, filter, layers, sums, weights: try_filled(pixels, 0.0)?, splats: Vec::new(), splat_scale: 0.0 })
    }

    /// Bytes of the splat buffer of one pixel.
    pub fn splat_bytes_per_pixel(layers: usize) -> u64 {
        (layers * std::mem::size_of::<Color>()) as u64
    }

    /// Allocates the splat buffer; splats are added to the developed layers times `scale`.
    pub fn enable_splats(&mut self, scale: f32) -> Result<(), OutOfMemory> {
        self.splats = try_filled(self.width * self.height * self.layers, Color::BLACK)?;
        self.splat_scale = scale;
        Ok(())
    }

    /// Adds splats in the order given (those outside the image or its layers are dropped).
    pub fn add_splats(&mut self, splats: &[Splat]) {
        if self.splats.is_empty() {
            return;
        }
        for s in splats {
            let (p, l) = (s.pixel as usize, s.layer as usize);
            if p < self.width * self.height && l < self.layers {
                self.splats[p * self.layers + l] += s.value;
            }
        }
    }

    /// Bytes of the accumulators of one pixel: a colour per layer and one weight.
    pub fn bytes_per_pixel(layers: usize) -> u64 {
        (layers * std::mem::size_of::<Color>() + std::mem::size_of::<f32>()) as u64
    }

    /// An empty tile of this film, or the error when its memory cannot be allocated.
    pub fn tile(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> Result<Tile, OutOfMemory> {
        Tile::new(x0, y0, x1, y1, self.filter, self.layers)
    }

    /// Adds a finished tile (splats outside the image are dropped).
    pub fn merge(&mut self, tile: &Tile) {
        let b = tile.border as isize;
        let rows = (tile.y1 - tile.y0) as isize + 2 * b;
        for ly in 0..rows {
            let y = tile.y0 as isize + ly - b;
            if y < 0 || y >= self.height as isize {
                continue;
            }
            for lx in 0..tile.stride as isize {
                let x = tile.x0 as isize + lx - b;
                if x < 0 || x >= self.width as isize {
                    continue;
                }
                let src = ly as usize * tile.stride + lx as usize;
                let dst = y as usize * self.width + x as usize;
                self.weights[dst] += tile.weights[src];
                for l in 0..self.layers {
                    self.sums[dst * self.layers + l] += tile.sums[src * self.layers + l];
                }
            }
        }
    }

    /// The developed layer `layer`: each pixel's weighted mean, row-major, top row first (or
    /// the error when its memory cannot be allocated).
    pub fn layer(&self, layer: usize) -> Result<Vec<Color>, OutOfMemory> {
        let mut out = try_with_capacity(self.width * self.height)?;
        out.extend((0..self.width * self.height).map(|i| {
            let w = self.weights[i];
            let mean = if w > 0.0 { self.sums[i * self.layers + layer] / w } else { Color::BLACK };
            if self.splats.is_empty() { mean } else { mean + self.splats[i * self.layers + layer] * self.splat_scale }
        }));
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_filter_averages_within_the_pixel() {
        let mut film = Film::new(2, 1, Filter::Box, 1).unwrap();
        let mut t = film.tile(0, 0, 2, 1).unwrap();
        t.add_sample(Filter::Box, 0, 0, 0.2, 0.5, &[Color::grey(1.0)]);
        t.add_sample(Filter::Box, 0, 0, 0.8, 0.5, &[Color::grey(3.0)]);
        t.add_sample(Filter::Box, 1, 0, 1.5, 0.5, &[Color::grey(5.0)]);
        film.merge(&t);
        let l = film.layer(0).unwrap();
        assert_eq!((l[0].r, l[1].r), (2.0, 5.0));
    }

    /// Splats add to their pixel's mean times the scale, whatever the filter; outside ones drop.
    #[test]
    fn splats_add_to_the_mean_times_their_scale() {
        let mut film = Film::new(2, 2, Filter::Gaussian, 2).unwrap();
        film.enable_splats(0.25).unwrap();
        let mut t = film.tile(0, 0, 2, 2).unwrap();
        for (x, y) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            t.add_sample(Filter::Gaussian, x, y, x as f32 + 0.5, y as f32 + 0.5, &[Color::grey(1.0), Color::grey(0.5)]);
        }
        film.merge(&t);
        let s = |pixel, layer, v| Splat { pixel, layer, value: Color::grey(v) };
        film.add_splats(&[s(3, 0, 2.0), s(3, 0, 6.0), s(1, 1, 4.0), s(4, 0, 100.0), s(0, 2, 100.0)]);
        let (image, term) = (film.layer(0).unwrap(), film.layer(1).unwrap());
        assert!((image[3].r - 3.0).abs() < 1e-6 && (image[0].r - 1.0).abs() < 1e-6, "{image:?}");
        assert!((term[1].r - 1.5).abs() < 1e-6 && (term[3].r - 0.5).abs() < 1e-6, "{term:?}");
    }

    #[test]
    fn gaussian_preserves_a_constant_image() {
        let mut film = Film::new(4, 4, Filter::Gaussian, 1).unwrap();
        for (x0, x1) in [(0, 2), (2, 4)] {
            let mut t = film.tile(x0, 0, x1, 4).unwrap();
            for y in 0..4 {
                for x in x0..x1 {
                    t.add_sample(Filter::Gaussian, x, y, x as f32 + 0.3, y as f32 + 0.6, &[Color::grey(0.7)]);
                }
            }
            film.merge(&t);
        }
        assert!(film.layer(0).unwrap().iter().all(|c| (c.r - 0.7).abs() < 1e-6));
        assert_eq!(Filter::Gaussian.weight(1.5, 0.0), 0.0);
    }
}
