//! The film: pixel filtering and the accumulation of samples into an image with layers
//! (the beauty image and the per-term AOVs).
//!
//! `"film": {"width": 640, "height": 480, "filter": "mitchell"}`. A pixel's value is the
//! radiance filtered about its centre. The filters (box, triangle, Gaussian, Mitchell–Netravali,
//! Lanczos) are sampled, not splatted (*filter importance sampling*, as pbrt-v4): each camera
//! sample lands in one pixel only, at an offset from its centre drawn in proportion to |f|, and
//! carries the weight f/p (1 for a filter that is never negative, ±c for one with negative lobes;
//! [`FilterTable`]). A pixel is its samples' weighted mean Σw·v / Σw: for weights of 1 the plain
//! mean (unbiased); for signed ones a ratio, as pbrt-v4's and Mitsuba's films, which is exact
//! wherever the radiance is uniform (the unbiased Σw·v / n would turn a flat wall's sign noise
//! into grain: variance (c² − 1)/n relative). The same whatever the tiles, and no sample needs
//! a neighbour's pixel.
//!
//! **Exact, order-free sums.** Every accumulator is an integer in fixed point: a sample's
//! weighted colour is rounded to a multiple of 2⁻²⁴ ([`COLOR_ONE`]), its filter weight to a
//! multiple of 2⁻³² ([`WEIGHT_ONE`]), and integers add associatively. So the film of a render is
//! the same bit for bit whatever the order its samples, tiles and sample ranges are added in:
//! merging the films of samples 0..k and k..n ([`Film::add_film`]) gives the film of 0..n, on
//! any number of threads or machines. The rounding is finer than an `f32` sum's at any value
//! from 2⁻⁸ up; the sums saturate at ±2³⁹ (5.5·10¹¹) per pixel and channel instead of wrapping.
//! The image is developed from the integers in `f64` and rounded once to `f32`.
//!
//! **Variance.** A film can also keep, per pixel, the sums of w·v² (v: the image's channels;
//! `i128` at 2⁻⁴⁰, [`SQUARE_ONE`]) and of w², from which [`Film::error_estimate`] estimates the
//! image's mean squared error (`--target-rmse`).
//!
//! **Splats.** Light tracing (the t = 1 strategies of bidirectional path tracing) reaches pixels
//! from the light side: its contributions are [`Splat`]s, each landing in the pixel it projects
//! to (a box filter, as pbrt's splats), summed into a separate buffer and added to the developed
//! image divided by the number of sample indices the film holds (every camera sample may splat
//! anywhere, so a pixel's splats estimate its value per sample of the whole image).

use crate::alloc::{try_filled, try_with_capacity, OutOfMemory};
use crate::color::Color;
use crate::sampling::Distribution1d;
use std::ops::Range;
use std::sync::OnceLock;

/// Reconstruction filter: separable, f(x, y) = f₁(x)·f₁(y), with offsets in pixels from the
/// pixel's centre.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Filter {
    /// f₁ = 1 on [−½, ½]: the pixel's own square.
    #[default]
    Box,
    /// The tent 1 − |x| on [−1, 1].
    Triangle,
    /// A Gaussian of σ = 0.5 truncated at radius 1.5, its value there subtracted (pbrt's).
    Gaussian,
    /// Mitchell & Netravali's cubic with B = C = ⅓ on [−2, 2] (negative lobes).
    Mitchell,
    /// Lanczos: sinc(x)·sinc(x/τ) with τ = 3 on [−3, 3] (negative lobes).
    Lanczos,
}

const GAUSSIAN_SIGMA: f64 = 0.5;

/// Bins per pixel of a filter's tabulation.
const FILTER_BINS_PER_PIXEL: usize = 64;

impl Filter {
    /// Every filter, in the order of their names.
    pub const ALL: [Filter; 5] = [Filter::Box, Filter::Triangle, Filter::Gaussian, Filter::Mitchell, Filter::Lanczos];

    /// The name scene files use.
    pub fn name(&self) -> &'static str {
        match self {
            Filter::Box => "box",
            Filter::Triangle => "triangle",
            Filter::Gaussian => "gaussian",
            Filter::Mitchell => "mitchell",
            Filter::Lanczos => "lanczos",
        }
    }

    /// The filter of `name`.
    pub fn from_name(name: &str) -> Option<Filter> {
        Filter::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Half the width of the filter's support, in pixels.
    pub fn radius(&self) -> f64 {
        match self {
            Filter::Box => 0.5,
            Filter::Triangle => 1.0,
            Filter::Gaussian => 1.5,
            Filter::Mitchell => 2.0,
            Filter::Lanczos => 3.0,
        }
    }

    /// f₁(x), not normalised (0 outside the radius).
    pub fn profile(&self, x: f64) -> f64 {
        let x = x.abs();
        if x > self.radius() {
            return 0.0;
        }
        match self {
            Filter::Box => 1.0,
            Filter::Triangle => 1.0 - x,
            Filter::Gaussian => {
                let g = |d: f64| (-d * d / (2.0 * GAUSSIAN_SIGMA * GAUSSIAN_SIGMA)).exp();
                g(x) - g(1.5)
            }
            Filter::Mitchell => {
                // Mitchell & Netravali 1988, with B = C = 1/3, over |x| < 2.
                let (b, c) = (1.0 / 3.0, 1.0 / 3.0);
                let v = if x < 1.0 {
                    (12.0 - 9.0 * b - 6.0 * c) * x * x * x + (-18.0 + 12.0 * b + 6.0 * c) * x * x + (6.0 - 2.0 * b)
                } else {
                    (-b - 6.0 * c) * x * x * x + (6.0 * b + 30.0 * c) * x * x + (-12.0 * b - 48.0 * c) * x + (8.0 * b + 24.0 * c)
                };
                v / 6.0
            }
            Filter::Lanczos => {
                let sinc = |t: f64| if t.abs() < 1e-9 { 1.0 } else { (std::f64::consts::PI * t).sin() / (std::f64::consts::PI * t) };
                sinc(x) * sinc(x / 3.0)
            }
        }
    }

    /// Whether f₁ is negative somewhere (Mitchell, Lanczos): samples then weigh ±c.
    pub fn has_negative_lobes(&self) -> bool {
        matches!(self, Filter::Mitchell | Filter::Lanczos)
    }

    /// The filter's tabulation, built once per process.
    pub fn table(&self) -> &'static FilterTable {
        static TABLES: [OnceLock<FilterTable>; 5] = [OnceLock::new(), OnceLock::new(), OnceLock::new(), OnceLock::new(), OnceLock::new()];
        let i = Filter::ALL.iter().position(|f| f == self).expect("listed");
        TABLES[i].get_or_init(|| FilterTable::new(*self))
    }
}

/// A filter as it is sampled: f₁ tabulated over [−r, r] in bins of 1/64 pixel, each bin's value
/// its mean of f₁ (by Simpson's rule), drawn with probability ∝ |value| and uniformly within the
/// bin. The filter applied is this tabulation: a sample's weight f/p is then exactly
/// sign(x)·sign(y)·c, with c = (Σ|v| / Σv)², which is 1 for filters that are never negative;
/// the expected weight is 1: the filter, normalised, integrates to 1.
#[derive(Clone, Debug)]
pub struct FilterTable {
    /// The radius r.
    pub radius: f32,
    /// The bins' |value| as a distribution.
    pub bins: Distribution1d,
    /// Which bins are negative.
    pub negative: Vec<bool>,
    /// The weight of a sample where f > 0 (−c where f < 0).
    pub weight: f32,
}

impl FilterTable {
    fn new(filter: Filter) -> FilterTable {
        let r = filter.radius();
        let n = (2.0 * r * FILTER_BINS_PER_PIXEL as f64).round() as usize;
        let h = 2.0 * r / n as f64;
        let values: Vec<f64> = (0..n)
            .map(|i| {
                let a = -r + i as f64 * h;
                (filter.profile(a) + 4.0 * filter.profile(a + h / 2.0) + filter.profile(a + h)) / 6.0
            })
            .collect();
        let (abs, signed) = values.iter().fold((0.0f64, 0.0f64), |(a, s), v| (a + v.abs(), s + v));
        let weights: Vec<f32> = values.iter().map(|v| v.abs() as f32).collect();
        let negative: Vec<bool> = values.iter().map(|v| *v < 0.0).collect();
        let weight = if negative.iter().any(|&b| b) { ((abs / signed) * (abs / signed)) as f32 } else { 1.0 };
        FilterTable { radius: r as f32, bins: Distribution1d::new(&weights).expect("a filter has weight"), negative, weight }
    }

    /// The offset from the pixel's centre (in pixels) for u ∈ [0, 1) on one axis, and whether f₁
    /// is negative there.
    #[inline]
    pub fn sample(&self, u: f32) -> (f32, bool) {
        let (i, _, t) = self.bins.sample(u);
        let n = self.negative.len() as f32;
        ((2.0 * (i as f32 + t) / n - 1.0) * self.radius, self.negative[i])
    }

    /// The film position of a sample of pixel (x, y) whose first two numbers are `u`, and its
    /// weight.
    #[inline]
    pub fn position(&self, x: usize, y: usize, u: [f32; 2]) -> ([f32; 2], f32) {
        let (dx, nx) = self.sample(u[0]);
        let (dy, ny) = self.sample(u[1]);
        let w = if nx != ny { -self.weight } else { self.weight };
        ([x as f32 + 0.5 + dx, y as f32 + 0.5 + dy], w)
    }
}

/// One unit of colour in the fixed-point sums (2²⁴).
pub const COLOR_ONE: f64 = (1u64 << 24) as f64;
/// One unit of filter weight in the fixed-point sums (2³²).
pub const WEIGHT_ONE: f64 = (1u64 << 32) as f64;
/// One unit of squared colour in the variance sums (2⁴⁰).
pub const SQUARE_ONE: f64 = (1u64 << 40) as f64;

/// A colour in fixed point (units of 1/[`COLOR_ONE`]).
pub type FixedColor = [i64; 3];

/// `v` rounded to the nearest integer (halves away from zero), saturating.
#[inline(always)]
fn round_i64(v: f64) -> i64 {
    (v + 0.5f64.copysign(v)) as i64
}

#[inline(always)]
fn round_i128(v: f64) -> i128 {
    (v + 0.5f64.copysign(v)) as i128
}

/// A pixel's value from its sums: Σw·v / Σw, plus its splats divided by the `n` sample indices
/// the film holds.
#[inline]
fn develop(w: i64, s: FixedColor, splats: Option<FixedColor>, n: u64) -> [f64; 3] {
    let mut v = if w != 0 { s.map(|c| c as f64 / COLOR_ONE * (WEIGHT_ONE / w as f64)) } else { [0.0; 3] };
    if let Some(t) = splats.filter(|_| n > 0) {
        for (v, t) in v.iter_mut().zip(t) {
            *v += t as f64 / COLOR_ONE / n as f64;
        }
    }
    v
}

#[inline(always)]
fn add3(a: &mut FixedColor, b: &FixedColor) {
    for (x, y) in a.iter_mut().zip(b) {
        *x = x.saturating_add(*y);
    }
}

/// The fixed-point accumulators of a rectangle of pixels: per pixel one weighted colour sum per
/// layer and the weight sum, and optionally the variance sums of layer 0.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Accumulators {
    /// Colour layers.
    pub layers: usize,
    /// Σ w·v per pixel and layer (pixel-major).
    pub sums: Vec<FixedColor>,
    /// Σ w per pixel.
    pub weights: Vec<i64>,
    /// Σ w·v² of layer 0 per pixel and channel (empty without variance).
    pub squares: Vec<[i128; 3]>,
    /// Σ w² per pixel (empty without variance).
    pub weights2: Vec<i64>,
}

impl Accumulators {
    /// Zeroed accumulators for `pixels` pixels, or the error when their memory is not there.
    pub fn new(pixels: usize, layers: usize, variance: bool) -> Result<Accumulators, OutOfMemory> {
        let n = if variance { pixels } else { 0 };
        Ok(Accumulators {
            layers,
            sums: try_filled(pixels.checked_mul(layers).ok_or(OutOfMemory { bytes: u64::MAX })?, [0; 3])?,
            weights: try_filled(pixels, 0)?,
            squares: try_filled(n, [0; 3])?,
            weights2: try_filled(n, 0)?,
        })
    }

    /// Bytes per pixel of accumulators with `layers` layers.
    pub fn bytes_per_pixel(layers: usize, variance: bool) -> u64 {
        let base = layers * std::mem::size_of::<FixedColor>() + std::mem::size_of::<i64>();
        (base + if variance { std::mem::size_of::<[i128; 3]>() + std::mem::size_of::<i64>() } else { 0 }) as u64
    }

    /// Adds one sample's `values` (one per layer) with filter weight `w` to pixel `i`.
    #[inline]
    fn add(&mut self, i: usize, w: f32, values: &[Color]) {
        let w = w as f64;
        // A box filter's weight is 1: its fixed point is a constant.
        let fixed_w = if w == 1.0 { WEIGHT_ONE as i64 } else { round_i64(w * WEIGHT_ONE) };
        self.weights[i] = self.weights[i].saturating_add(fixed_w);
        let scale = w * COLOR_ONE;
        let fixed = |v: &Color| v.to_array().map(|c| round_i64(c as f64 * scale));
        if let (1, [v, ..]) = (self.layers, values) {
            // The image alone (the common case): no slice of layers to walk.
            add3(&mut self.sums[i], &fixed(v));
        } else {
            for (sum, v) in self.sums[i * self.layers..(i + 1) * self.layers].iter_mut().zip(values) {
                add3(sum, &fixed(v));
            }
        }
        if !self.squares.is_empty() {
            let scale = w * SQUARE_ONE;
            for (s, c) in self.squares[i].iter_mut().zip(values[0].to_array()) {
                *s = s.saturating_add(round_i128(c as f64 * c as f64 * scale));
            }
            self.weights2[i] = self.weights2[i].saturating_add(round_i64(w * w * WEIGHT_ONE));
        }
    }

    /// Adds pixel `src` of `other` (same layers) to pixel `dst`.
    #[inline]
    fn add_pixel(&mut self, dst: usize, other: &Accumulators, src: usize) {
        self.weights[dst] = self.weights[dst].saturating_add(other.weights[src]);
        let l = self.layers;
        for (a, b) in self.sums[dst * l..(dst + 1) * l].iter_mut().zip(&other.sums[src * l..(src + 1) * l]) {
            add3(a, b);
        }
        if !self.squares.is_empty() && !other.squares.is_empty() {
            for (a, b) in self.squares[dst].iter_mut().zip(other.squares[src]) {
                *a = a.saturating_add(b);
            }
            self.weights2[dst] = self.weights2[dst].saturating_add(other.weights2[src]);
        }
    }
}

/// A rectangle of pixels `[x0, x1) × [y0, y1)` being rendered, with its accumulators.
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
    acc: Accumulators,
}

impl Tile {
    /// An empty tile, or the error when its memory cannot be allocated.
    pub fn new(x0: usize, y0: usize, x1: usize, y1: usize, layers: usize, variance: bool) -> Result<Tile, OutOfMemory> {
        Ok(Tile { x0, y0, x1, y1, acc: Accumulators::new((x1 - x0) * (y1 - y0), layers, variance)? })
    }

    /// Adds a sample of pixel (x, y) with filter weight `weight` ([`FilterTable::position`];
    /// 1 for the box) carrying one colour per layer.
    #[inline]
    pub fn add_sample(&mut self, x: usize, y: usize, weight: f32, values: &[Color]) {
        self.acc.add((y - self.y0) * (self.x1 - self.x0) + (x - self.x0), weight, values);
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

/// A set of sample indices, as sorted, disjoint, non-adjacent ranges.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SampleSet {
    ranges: Vec<Range<u32>>,
}

impl SampleSet {
    /// The set of `range`.
    pub fn of(range: Range<u32>) -> SampleSet {
        let mut s = SampleSet::default();
        s.insert(range).expect("an empty set overlaps nothing");
        s
    }

    /// The ranges, sorted.
    pub fn ranges(&self) -> &[Range<u32>] {
        &self.ranges
    }

    /// Number of indices.
    pub fn count(&self) -> u64 {
        self.ranges.iter().map(|r| u64::from(r.end - r.start)).sum()
    }

    /// Whether the set is exactly `0..n`: every sample of an n-spp render.
    pub fn is_whole(&self, n: u32) -> bool {
        matches!(self.ranges.as_slice(), [r] if r.start == 0 && r.end == n)
    }

    /// Whether no index is in the set.
    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty()
    }

    /// Adds `range`; a range that overlaps the set is refused (returned: the indices both hold).
    pub fn insert(&mut self, range: Range<u32>) -> Result<(), Range<u32>> {
        if range.is_empty() {
            return Ok(());
        }
        if let Some(r) = self.ranges.iter().find(|r| r.start < range.end && range.start < r.end) {
            return Err(r.start.max(range.start)..r.end.min(range.end));
        }
        let at = self.ranges.partition_point(|r| r.end <= range.start);
        self.ranges.insert(at, range);
        // Join neighbours that touch.
        let mut joined: Vec<Range<u32>> = Vec::with_capacity(self.ranges.len());
        for r in self.ranges.drain(..) {
            match joined.last_mut() {
                Some(last) if last.end == r.start => last.end = r.end,
                _ => joined.push(r),
            }
        }
        self.ranges = joined;
        Ok(())
    }

    /// The first indices of `0..n` not in the set: the ranges a render must still take.
    pub fn missing(&self, n: u32) -> Vec<Range<u32>> {
        let mut out = Vec::new();
        let mut at = 0;
        for r in &self.ranges {
            if r.start >= n {
                break;
            }
            if r.start > at {
                out.push(at..r.start);
            }
            at = at.max(r.end);
        }
        if at < n {
            out.push(at..n);
        }
        out
    }
}

impl std::fmt::Display for SampleSet {
    /// `0..16,32..48` (empty: `-`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.ranges.is_empty() {
            return write!(f, "-");
        }
        let parts: Vec<String> = self.ranges.iter().map(|r| format!("{}..{}", r.start, r.end)).collect();
        write!(f, "{}", parts.join(","))
    }
}

impl std::str::FromStr for SampleSet {
    type Err = String;

    /// The [`Display`](std::fmt::Display) form back.
    fn from_str(s: &str) -> Result<SampleSet, String> {
        let mut set = SampleSet::default();
        if s == "-" {
            return Ok(set);
        }
        for part in s.split(',') {
            let r = parse_range(part)?;
            set.insert(r.clone()).map_err(|o| format!("the ranges overlap at {}..{}", o.start, o.end))?;
        }
        Ok(set)
    }
}

/// `A..B` with A < B.
pub fn parse_range(s: &str) -> Result<Range<u32>, String> {
    let (a, b) = s.trim().split_once("..").ok_or_else(|| format!("`{s}` is not a range A..B"))?;
    let number = |t: &str| t.trim().parse::<u32>().map_err(|_| format!("`{s}`: `{t}` is not a sample index (0 to {})", u32::MAX));
    let (a, b) = (number(a)?, number(b)?);
    if a >= b {
        return Err(format!("`{s}`: the range is empty (A..B takes A up to B − 1, so A < B)"));
    }
    Ok(a..b)
}

/// Why two films cannot be added.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FilmMismatch(pub String);

impl std::fmt::Display for FilmMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FilmMismatch {}

/// A rectangle of pixels `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Window {
    /// Left edge (inclusive).
    pub x0: usize,
    /// Top edge (inclusive).
    pub y0: usize,
    /// Right edge (exclusive).
    pub x1: usize,
    /// Bottom edge (exclusive).
    pub y1: usize,
}

impl Window {
    /// The whole of a `width` × `height` image.
    pub fn full(width: usize, height: usize) -> Window {
        Window { x0: 0, y0: 0, x1: width, y1: height }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.x1 - self.x0
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.y1 - self.y0
    }

    /// Pixels.
    pub fn pixels(&self) -> usize {
        self.width() * self.height()
    }

    /// Whether `other` lies inside.
    pub fn contains(&self, other: &Window) -> bool {
        self.x0 <= other.x0 && self.y0 <= other.y0 && other.x1 <= self.x1 && other.y1 <= self.y1
    }

    /// The smallest window holding both.
    pub fn hull(&self, other: &Window) -> Window {
        Window { x0: self.x0.min(other.x0), y0: self.y0.min(other.y0), x1: self.x1.max(other.x1), y1: self.y1.max(other.y1) }
    }

    /// Their union when it is a rectangle made of the two side by side (not overlapping).
    pub fn join(&self, other: &Window) -> Option<Window> {
        let stacked = self.x0 == other.x0 && self.x1 == other.x1 && (self.y1 == other.y0 || other.y1 == self.y0);
        let beside = self.y0 == other.y0 && self.y1 == other.y1 && (self.x1 == other.x0 || other.x1 == self.x0);
        (stacked || beside).then(|| self.hull(other))
    }

}

impl std::fmt::Display for Window {
    /// `x0,y0,x1,y1`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.y0, self.x1, self.y1)
    }
}

impl std::str::FromStr for Window {
    type Err = String;

    /// `x0,y0,x1,y1` with x0 < x1 and y0 < y1.
    fn from_str(s: &str) -> Result<Window, String> {
        let v: Vec<usize> = s.split(',').map(|t| t.trim().parse::<usize>()).collect::<Result<_, _>>().map_err(|_| format!("`{s}` is not a window x0,y0,x1,y1 of pixel numbers"))?;
        match v[..] {
            [x0, y0, x1, y1] if x0 < x1 && y0 < y1 => Ok(Window { x0, y0, x1, y1 }),
            [_, _, _, _] => Err(format!("`{s}`: the window is empty (x0,y0,x1,y1 with x0 < x1 and y0 < y1)")),
            _ => Err(format!("`{s}` is not a window x0,y0,x1,y1 (four numbers)")),
        }
    }
}

/// The accumulation buffer of a render's samples `samples` (out of `spp`) of the pixels of
/// `region`: the whole image, or a tile of it (a cluster's task for a film too large for one
/// worker). Its accumulators cover `window`: the region, or for a film of splats the whole
/// image, which light tracing reaches.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width of the image in pixels.
    pub width: usize,
    /// Height of the image in pixels.
    pub height: usize,
    /// Reconstruction filter.
    pub filter: Filter,
    /// Samples per pixel of the whole render: the sampler's stratification count.
    pub spp: u32,
    /// The sample indices accumulated, of every pixel of `region`.
    pub samples: SampleSet,
    /// The pixels whose samples the film holds.
    pub region: Window,
    /// The pixels the accumulators cover (row-major within it).
    pub window: Window,
    /// The accumulators of the pixels of `window`, row-major.
    pub acc: Accumulators,
    /// Fixed-point sums of [`Splat`]s per pixel and layer (empty for an integrator that does not
    /// splat; a splatting film covers the whole image).
    pub splats: Vec<FixedColor>,
}

impl Film {
    /// An empty film of the whole image with `layers` colour layers, the variance sums when
    /// `variance`, a splat buffer when `splats`; or the error when its memory cannot be
    /// allocated.
    pub fn new(width: usize, height: usize, filter: Filter, layers: usize, spp: u32, variance: bool, splats: bool) -> Result<Film, OutOfMemory> {
        Film::new_in(width, height, filter, layers, spp, variance, splats, Window::full(width, height))
    }

    /// An empty film of the pixels of `region` (inside the image; the whole image when
    /// `splats`: light tracing reaches every pixel). The variance sums are kept only for a
    /// filter without negative lobes (signed weights would make them meaningless: such a
    /// film's error is estimated from two halves of its samples instead).
    #[allow(clippy::too_many_arguments)]
    pub fn new_in(width: usize, height: usize, filter: Filter, layers: usize, spp: u32, variance: bool, splats: bool, region: Window) -> Result<Film, OutOfMemory> {
        assert!(Window::full(width, height).contains(&region), "the region {region} lies outside the {width}×{height} image");
        let window = if splats { Window::full(width, height) } else { region };
        let variance = variance && !filter.has_negative_lobes();
        let pixels = window.width().checked_mul(window.height()).ok_or(OutOfMemory { bytes: u64::MAX })?;
        let splats = if splats { try_filled(pixels.checked_mul(layers).ok_or(OutOfMemory { bytes: u64::MAX })?, [0; 3])? } else { Vec::new() };
        Ok(Film { width, height, filter, spp, samples: SampleSet::default(), region, window, acc: Accumulators::new(pixels, layers, variance)?, splats })
    }

    /// Colour layers.
    pub fn layers(&self) -> usize {
        self.acc.layers
    }

    /// Whether the film keeps the variance sums.
    pub fn has_variance(&self) -> bool {
        !self.acc.squares.is_empty()
    }

    /// Whether it holds the whole image's pixels.
    pub fn is_full(&self) -> bool {
        self.region == Window::full(self.width, self.height)
    }

    /// Bytes of the splat buffer of one pixel.
    pub fn splat_bytes_per_pixel(layers: usize) -> u64 {
        (layers * std::mem::size_of::<FixedColor>()) as u64
    }

    /// Bytes of the accumulators of one pixel.
    pub fn bytes_per_pixel(layers: usize, variance: bool) -> u64 {
        Accumulators::bytes_per_pixel(layers, variance)
    }

    /// The index of image pixel (x, y) in the accumulators, if the window holds it.
    #[inline]
    fn index(&self, x: isize, y: isize) -> Option<usize> {
        let w = &self.window;
        let inside = x >= w.x0 as isize && y >= w.y0 as isize && x < w.x1 as isize && y < w.y1 as isize;
        inside.then(|| (y as usize - w.y0) * w.width() + (x as usize - w.x0))
    }

    /// Adds splats (those outside the image or its layers are dropped).
    pub fn add_splats(&mut self, splats: &[Splat]) {
        if self.splats.is_empty() {
            return;
        }
        let layers = self.layers();
        for s in splats {
            let (p, l) = (s.pixel as usize, s.layer as usize);
            let Some(i) = self.index((p % self.width) as isize, (p / self.width) as isize).filter(|_| p < self.width * self.height && l < layers) else { continue };
            add3(&mut self.splats[i * layers + l], &s.value.to_array().map(|c| round_i64(c as f64 * COLOR_ONE)));
        }
    }

    /// An empty tile of this film, or the error when its memory cannot be allocated.
    pub fn tile(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> Result<Tile, OutOfMemory> {
        Tile::new(x0, y0, x1, y1, self.layers(), self.has_variance())
    }

    /// Adds a finished tile (what falls outside the window is dropped).
    pub fn add_tile(&mut self, tile: &Tile) {
        let stride = tile.x1 - tile.x0;
        for y in tile.y0..tile.y1 {
            for x in tile.x0..tile.x1 {
                if let Some(dst) = self.index(x as isize, y as isize) {
                    self.acc.add_pixel(dst, &tile.acc, (y - tile.y0) * stride + (x - tile.x0));
                }
            }
        }
    }

    /// Adds sums accumulated elsewhere in this film's fixed point (the GPU's film) to pixel `i`
    /// of the window (row-major): Σw in units of 1/[`WEIGHT_ONE`], and Σw·v per layer in units
    /// of 1/[`COLOR_ONE`] (`sums`: one per layer).
    pub fn add_sums(&mut self, i: usize, weight: i64, sums: &[FixedColor]) {
        assert_eq!(sums.len(), self.layers(), "one sum per layer");
        self.acc.weights[i] = self.acc.weights[i].saturating_add(weight);
        let l = self.layers();
        for (a, b) in self.acc.sums[i * l..(i + 1) * l].iter_mut().zip(sums) {
            add3(a, b);
        }
    }

    /// Drops the variance sums (a film resumed by a renderer that does not keep them: its error
    /// is estimated from two halves of its samples instead).
    pub fn drop_variance(&mut self) {
        self.acc.squares = Vec::new();
        self.acc.weights2 = Vec::new();
    }

    /// The film's accumulators over `window` (which holds its own), the new pixels zero.
    fn widened(&self, window: Window) -> Result<Film, OutOfMemory> {
        let mut wide = Film { window, acc: Accumulators::new(window.pixels(), self.layers(), self.has_variance())?, ..self.clone_empty() };
        for y in self.window.y0..self.window.y1 {
            for x in self.window.x0..self.window.x1 {
                let (src, dst) = (self.index(x as isize, y as isize).expect("inside"), wide.index(x as isize, y as isize).expect("inside"));
                wide.acc.add_pixel(dst, &self.acc, src);
            }
        }
        Ok(wide)
    }

    /// This film's settings with no accumulators.
    fn clone_empty(&self) -> Film {
        Film { samples: self.samples.clone(), acc: Accumulators { layers: self.layers(), ..Accumulators::default() }, splats: self.splats.clone(), ..*self }
    }

    /// Adds the samples of `other`, a film of the same render (size, filter, layers, spp,
    /// splats): of the same region and other sample indices, or of the same sample indices and
    /// a region beside this one's, the two making a rectangle (tiles). The variance is kept
    /// only when both have it.
    pub fn add_film(&mut self, other: &Film) -> Result<(), FilmMismatch> {
        let mismatch = |what: &str, a: String, b: String| Err(FilmMismatch(format!("the films differ in {what}: {a} and {b}")));
        if (self.width, self.height) != (other.width, other.height) {
            return mismatch("size", format!("{}×{}", self.width, self.height), format!("{}×{}", other.width, other.height));
        }
        if self.filter != other.filter {
            return mismatch("filter", format!("{:?}", self.filter), format!("{:?}", other.filter));
        }
        if self.layers() != other.layers() {
            return mismatch("layers", self.layers().to_string(), other.layers().to_string());
        }
        if self.spp != other.spp {
            return mismatch("samples per pixel", self.spp.to_string(), other.spp.to_string());
        }
        if self.splats.is_empty() != other.splats.is_empty() {
            return mismatch("splats (light tracing)", (!self.splats.is_empty()).to_string(), (!other.splats.is_empty()).to_string());
        }
        let (mut samples, mut region) = (self.samples.clone(), self.region);
        if self.region == other.region {
            for r in other.samples.ranges() {
                samples.insert(r.clone()).map_err(|o| FilmMismatch(format!("both films hold samples {}..{}", o.start, o.end)))?;
            }
        } else if self.samples != other.samples {
            return Err(FilmMismatch(format!("films of different tiles ({} and {}) merge only when they hold the same samples, not {} and {}", self.region, other.region, self.samples, other.samples)));
        } else {
            region = self.region.join(&other.region).ok_or_else(|| FilmMismatch(format!("the tiles {} and {} do not lie side by side making a rectangle (merge a tile's neighbours first)", self.region, other.region)))?;
        }
        if !self.window.contains(&other.window) {
            *self = self.widened(self.window.hull(&other.window)).map_err(|e| FilmMismatch(e.to_string()))?;
        }
        self.samples = samples;
        self.region = region;
        if !other.has_variance() {
            self.acc.squares = Vec::new();
            self.acc.weights2 = Vec::new();
        }
        for y in other.window.y0..other.window.y1 {
            for x in other.window.x0..other.window.x1 {
                let (src, dst) = (other.index(x as isize, y as isize).expect("inside"), self.index(x as isize, y as isize).expect("inside"));
                self.acc.add_pixel(dst, &other.acc, src);
            }
        }
        for (a, b) in self.splats.iter_mut().zip(&other.splats) {
            add3(a, b);
        }
        Ok(())
    }

    /// Accumulator `i`'s developed value of `layer`, in `f64`.
    #[inline]
    fn developed(&self, i: usize, layer: usize) -> [f64; 3] {
        let k = i * self.layers() + layer;
        develop(self.acc.weights[i], self.acc.sums[k], self.splats.get(k).copied(), self.samples.count())
    }

    /// The estimated mean squared error of the image (layer 0) from two halves of its samples:
    /// `half` holds some of this film's sample indices (a long render's even passes) and the
    /// rest are the other half. Per pixel and channel, the images A and B of the halves (of n_A
    /// and n_B samples) give Var(mean) ≈ (A − B)²·n_A·n_B/(n_A + n_B)², an estimate that sees
    /// every contribution, light tracing's splats included (bdpt). `None` unless both halves
    /// hold samples and `half` is of this film's window.
    pub fn halves_error_estimate(&self, half: &Film) -> Option<f64> {
        let (n, na) = (self.samples.count(), half.samples.count());
        if na == 0 || na >= n || half.window != self.window || half.layers() != self.layers() {
            return None;
        }
        let nb = n - na;
        let l = self.layers();
        let mut total = 0.0;
        for i in 0..self.window.pixels() {
            let (w, wa) = (self.acc.weights[i], half.acc.weights[i]);
            let (s, sa) = (self.acc.sums[i * l], half.acc.sums[i * l]);
            let a = develop(wa, sa, half.splats.get(i * l).copied(), na);
            let minus = |x: FixedColor, y: FixedColor| [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
            let t = self.splats.get(i * l).map(|t| minus(*t, half.splats[i * l]));
            let b = develop(w - wa, minus(s, sa), t, nb);
            total += a.iter().zip(b).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        }
        Some(total * (na as f64 * nb as f64) / (n as f64 * n as f64) / (3 * self.window.pixels()).max(1) as f64)
    }

    /// The developed layer `layer` over the window (the image for a whole film): each pixel's
    /// weighted mean (plus its splats per sample), row-major, top row first (or the error when
    /// its memory cannot be allocated).
    pub fn layer(&self, layer: usize) -> Result<Vec<Color>, OutOfMemory> {
        let mut out = try_with_capacity(self.window.pixels())?;
        out.extend((0..self.window.pixels()).map(|i| {
            let [r, g, b] = self.developed(i, layer);
            Color::new(r as f32, g as f32, b as f32)
        }));
        Ok(out)
    }

    /// The estimated mean squared error of the image (layer 0, over the window's pixels and
    /// channels) from the per-pixel variance: Var(mean) = s²·Σw²/(Σw)², with s² the weighted
    /// sample variance made unbiased for n_eff = (Σw)²/Σw² samples. `None` without the variance
    /// sums, or while some pixel has fewer than two samples' worth of weight. It assumes
    /// independent samples (stratification makes the real error somewhat lower) and sees no
    /// splats.
    pub fn error_estimate(&self) -> Option<f64> {
        if !self.has_variance() {
            return None;
        }
        let mut total = 0.0;
        for i in 0..self.window.pixels() {
            let (w, w2) = (self.acc.weights[i] as f64 / WEIGHT_ONE, self.acc.weights2[i] as f64 / WEIGHT_ONE);
            if w <= 0.0 || w * w <= w2 * (1.0 + 1e-9) {
                return None;
            }
            let n_eff = w * w / w2;
            let s = self.acc.sums[i * self.layers()];
            for (c, sq) in s.iter().zip(self.acc.squares[i]) {
                let mean = *c as f64 / COLOR_ONE / w;
                let var = (sq as f64 / SQUARE_ONE / w - mean * mean).max(0.0) * n_eff / (n_eff - 1.0);
                total += var / n_eff;
            }
        }
        Some(total / (3 * self.window.pixels()).max(1) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn film(width: usize, height: usize, filter: Filter, layers: usize) -> Film {
        Film::new(width, height, filter, layers, 4, false, false).unwrap()
    }

    #[test]
    fn box_filter_averages_within_the_pixel() {
        let mut film = film(2, 1, Filter::Box, 1);
        let mut t = film.tile(0, 0, 2, 1).unwrap();
        t.add_sample(0, 0, 1.0, &[Color::grey(1.0)]);
        t.add_sample(0, 0, 1.0, &[Color::grey(3.0)]);
        t.add_sample(1, 0, 1.0, &[Color::grey(5.0)]);
        film.add_tile(&t);
        let l = film.layer(0).unwrap();
        assert_eq!((l[0].r, l[1].r), (2.0, 5.0));
    }

    /// Splats add to their pixel's mean divided by the film's sample count, whatever the
    /// filter; outside ones drop.
    #[test]
    fn splats_add_to_the_mean_per_sample() {
        let mut film = Film::new(2, 2, Filter::Gaussian, 2, 4, false, true).unwrap();
        film.samples = SampleSet::of(0..4);
        let mut t = film.tile(0, 0, 2, 2).unwrap();
        for (x, y) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            t.add_sample(x, y, 1.0, &[Color::grey(1.0), Color::grey(0.5)]);
        }
        film.add_tile(&t);
        let s = |pixel, layer, v| Splat { pixel, layer, value: Color::grey(v) };
        film.add_splats(&[s(3, 0, 2.0), s(3, 0, 6.0), s(1, 1, 4.0), s(4, 0, 100.0), s(0, 2, 100.0)]);
        let (image, term) = (film.layer(0).unwrap(), film.layer(1).unwrap());
        assert!((image[3].r - 3.0).abs() < 1e-6 && (image[0].r - 1.0).abs() < 1e-6, "{image:?}");
        assert!((term[1].r - 1.5).abs() < 1e-6 && (term[3].r - 0.5).abs() < 1e-6, "{term:?}");
    }

    /// The filters' profiles at their published values: each normalised to integrate to 1
    /// (box, tent and Mitchell–Netravali integrate to exactly 1 as defined; Simpson's rule on
    /// 6000 intervals), Mitchell's k(0) = (6 − 2B)/6 = 8/9, k(1) = 1/18, k(2) = 0, Lanczos 1 at 0
    /// and 0 at the integers, the Gaussian e^(−x²/2σ²) less its value at the radius.
    /// ∫ f₁ over its support by Simpson's rule on 6000 intervals.
    fn integral(f: Filter) -> f64 {
        let (r, n) = (f.radius(), 6000);
        let h = 2.0 * r / n as f64;
        (0..n).map(|i| -r + i as f64 * h).map(|a| (f.profile(a) + 4.0 * f.profile(a + h / 2.0) + f.profile(a + h)) * h / 6.0).sum::<f64>()
    }

    #[test]
    fn filter_profiles_match_their_definitions() {
        for f in [Filter::Box, Filter::Triangle, Filter::Mitchell] {
            assert!((integral(f) - 1.0).abs() < 1e-9, "{f:?}: {}", integral(f));
        }
        let m = |x| Filter::Mitchell.profile(x);
        assert!((m(0.0) - 8.0 / 9.0).abs() < 1e-12 && (m(1.0) - 1.0 / 18.0).abs() < 1e-12 && m(2.0).abs() < 1e-12 && m(1.5) < 0.0);
        let l = |x| Filter::Lanczos.profile(x);
        assert!((l(0.0) - 1.0).abs() < 1e-12 && l(1.0).abs() < 1e-12 && l(2.0).abs() < 1e-12 && l(1.5) < 0.0 && l(3.5) == 0.0);
        assert!((Filter::Gaussian.profile(0.7) - ((-0.98f64).exp() - (-4.5f64).exp())).abs() < 1e-12);
        assert_eq!(Filter::Gaussian.profile(1.5), 0.0);
        for f in Filter::ALL {
            assert_eq!(Filter::from_name(f.name()), Some(f));
        }
    }

    /// Sampling draws the normalised filter: over 2·10⁵ evenly spaced numbers u, the offsets'
    /// histogram in bins of 1/8 pixel, each offset counted with its sign and weight, is the
    /// filter's integral over the bin (to 10⁻⁴: the tabulation's bins are 1/64 pixel); the
    /// expected weight is 1 (the filter integrates to 1); positive filters weigh every sample 1.
    #[test]
    fn filter_sampling_draws_the_normalised_filter() {
        for f in Filter::ALL.into_iter().filter(|f| *f != Filter::Box) {
            let t = f.table();
            let r = f.radius();
            let total = integral(f);
            let bins = (16.0 * r) as usize;
            let mut histogram = vec![0.0f64; bins];
            let n = 200_000;
            // One axis: a 1D sample's weight is its sign times √c.
            let w1 = (t.weight as f64).sqrt();
            let mut mean = 0.0;
            for k in 0..n {
                let (x, negative) = t.sample((k as f32 + 0.5) / n as f32);
                assert!(x.abs() <= t.radius, "{f:?}: {x}");
                let w = if negative { -w1 } else { w1 };
                mean += w / n as f64;
                histogram[(((x as f64 + r) * 8.0) as usize).min(bins - 1)] += w / n as f64;
            }
            assert!((mean - 1.0).abs() < 1e-4, "{f:?}: expected weight {mean}");
            for (b, v) in histogram.iter().enumerate() {
                let a = -r + b as f64 / 8.0;
                let m = 64;
                let exact: f64 = (0..m).map(|i| f.profile(a + (i as f64 + 0.5) / (8.0 * m as f64)) / (8.0 * m as f64)).sum::<f64>() / total;
                assert!((v - exact).abs() < 1e-4, "{f:?} bin {b}: {v} vs {exact}");
            }
            if matches!(f, Filter::Triangle | Filter::Gaussian) {
                assert_eq!(t.weight, 1.0);
                assert!(t.negative.iter().all(|n| !n));
            } else {
                assert!(t.weight > 1.0 && t.negative.iter().any(|&n| n), "{f:?} has negative lobes");
            }
        }
    }

    /// Sums in any grouping give the same film bit for bit (f32 sums would not: 1e8 + 1 − 1e8).
    #[test]
    fn fixed_point_sums_do_not_depend_on_the_grouping() {
        let values = [1.0e4f32, 0.3, -1.0e4, 0.7, 2.5e-3, 1.0 / 3.0, 17.0];
        // Filter weights, signed ones too (Lanczos's).
        let weights = [1.0f32, 0.5, -0.25, 1.0, 2.0, -1.0, 0.75];
        let one = |range: Range<usize>| {
            let mut f = Film::new(3, 1, Filter::Gaussian, 1, 7, true, false).unwrap();
            let mut t = f.tile(0, 0, 3, 1).unwrap();
            for k in range.clone() {
                t.add_sample(1, 0, weights[k], &[Color::grey(values[k])]);
            }
            f.add_tile(&t);
            f.samples = SampleSet::of(range.start as u32..range.end as u32);
            f
        };
        let whole = one(0..7);
        for k in 1..7 {
            let mut a = one(0..k);
            a.add_film(&one(k..7)).unwrap();
            assert_eq!(a, whole, "split at {k}");
            let mut b = one(k..7);
            b.add_film(&one(0..k)).unwrap();
            assert_eq!(b, whole, "split at {k}, reversed");
        }
        assert_eq!(whole.add_film_err(&whole), "both films hold samples 0..7");
    }

    impl Film {
        fn add_film_err(&self, other: &Film) -> String {
            self.clone().add_film(other).unwrap_err().0
        }
    }

    /// Two halves whose images differ by d everywhere estimate the MSE as d²·n_A·n_B/n²; the
    /// splats count too.
    #[test]
    fn halves_estimate_the_error_from_their_difference() {
        let half_with = |v: f32, samples: Range<u32>| {
            let mut f = Film::new(2, 2, Filter::Box, 1, 8, false, true).unwrap();
            let mut t = f.tile(0, 0, 2, 2).unwrap();
            for (x, y) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                for _ in samples.clone() {
                    t.add_sample(x, y, 1.0, &[Color::grey(v)]);
                }
            }
            f.add_tile(&t);
            f.add_splats(&[Splat { pixel: 0, layer: 0, value: Color::grey(v * 3.0) }]);
            f.samples = SampleSet::of(samples);
            f
        };
        let a = half_with(1.0, 0..2);
        let mut whole = a.clone();
        whole.add_film(&half_with(0.5, 2..8)).unwrap();
        // Pixel 0 also gets its splats (3 and 1.5 per sample: 1.5 and 0.25 per sample held).
        let (d0, d) = ((1.0 + 1.5) - (0.5 + 0.25), 0.5f64);
        // Three channels of four pixels, times n_A·n_B/n² = 2·6/8².
        let expected = 3.0 * (d0 * d0 + 3.0 * d * d) / 12.0 * (2.0 * 6.0) / 64.0;
        let e = whole.halves_error_estimate(&a).unwrap();
        assert!((e / expected - 1.0).abs() < 1e-9, "{e} vs {expected}");
        assert_eq!(whole.halves_error_estimate(&whole), None, "the other half is empty");
    }

    #[test]
    fn films_of_other_renders_are_refused() {
        let a = Film::new(2, 2, Filter::Box, 1, 4, false, false).unwrap();
        let other = |f: Film| a.add_film_err(&f);
        assert!(other(Film::new(3, 2, Filter::Box, 1, 4, false, false).unwrap()).contains("size: 2×2 and 3×2"));
        assert!(other(Film::new(2, 2, Filter::Gaussian, 1, 4, false, false).unwrap()).contains("filter"));
        assert!(other(Film::new(2, 2, Filter::Box, 8, 4, false, false).unwrap()).contains("layers"));
        assert!(other(Film::new(2, 2, Filter::Box, 1, 8, false, false).unwrap()).contains("samples per pixel: 4 and 8"));
        assert!(other(Film::new(2, 2, Filter::Box, 1, 4, false, true).unwrap()).contains("splats"));
    }

    #[test]
    fn sample_sets_join_and_refuse_overlaps() {
        let mut s = SampleSet::default();
        s.insert(8..16).unwrap();
        s.insert(0..4).unwrap();
        assert_eq!(s.to_string(), "0..4,8..16");
        assert_eq!(s.missing(20), vec![4..8, 16..20]);
        assert_eq!(s.insert(2..10), Err(2..4));
        s.insert(4..8).unwrap();
        assert_eq!((s.to_string(), s.count()), ("0..16".to_string(), 16));
        assert!(s.is_whole(16) && !s.is_whole(17) && !SampleSet::of(1..16).is_whole(16));
        assert_eq!("0..4,8..16".parse::<SampleSet>().unwrap().ranges(), &[0..4, 8..16]);
        assert!("0..4,2..6".parse::<SampleSet>().is_err());
        assert!(parse_range("5..5").unwrap_err().contains("empty"));
        assert!(parse_range("a..5").unwrap_err().contains("not a sample index"));
        assert_eq!(parse_range(" 3..9 "), Ok(3..9));
        assert_eq!("-".parse::<SampleSet>(), Ok(SampleSet::default()));
        assert_eq!(SampleSet::default().missing(3).len(), 1);
        assert_eq!(SampleSet::default().missing(3)[0], 0..3);
    }

    /// The variance estimate of n samples of a uniform variable on [0, 1) is 1/(12 n) per
    /// pixel: here for values spread evenly (sample variance of the grid k/n, exactly
    /// (n+1)/(12 n) after the n/(n−1) correction), with box weights.
    #[test]
    fn error_estimate_is_the_variance_of_the_mean() {
        let n = 16;
        let mut film = Film::new(2, 1, Filter::Box, 1, n, true, false).unwrap();
        let mut t = film.tile(0, 0, 2, 1).unwrap();
        for x in 0..2 {
            for k in 0..n {
                t.add_sample(x, 0, 1.0, &[Color::grey(k as f32 / n as f32)]);
            }
        }
        assert_eq!(film.error_estimate(), None, "no samples yet");
        film.add_tile(&t);
        let expected = (n as f64 + 1.0) / (12.0 * n as f64) / n as f64;
        let e = film.error_estimate().unwrap();
        assert!((e / expected - 1.0).abs() < 1e-6, "{e} vs {expected}");
        assert_eq!(Film::new(2, 1, Filter::Box, 1, n, false, false).unwrap().error_estimate(), None);
    }
}
