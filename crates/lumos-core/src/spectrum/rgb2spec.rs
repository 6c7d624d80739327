//! RGB → spectrum: the sigmoid-polynomial model of Jakob & Hanika 2019 ("A Low-Dimensional
//! Function Space for Efficient Spectral Upsampling").
//!
//! A reflectance colour c in [0, 1]³ becomes s(λ) = S(c₀x² + c₁x + c₂), x = (λ − 360)/470,
//! S(t) = ½ + t / (2√(1 + t²)): smooth, and in (0, 1) for every λ. The coefficients come from a
//! table over c, fitted once by [`super::fit`] (`cargo run --release -p lumos-core --example
//! rgb2spec_fit`), committed as `srgb.coeff`, and interpolated trilinearly here. An emitted
//! colour c becomes 2·max(c)·s(λ; c/(2·max(c)))·D65(λ) (D65 at luminance 1), so that white
//! light is D65 and every in-gamut colour renders as itself.

use super::{Sampled, Wavelengths, LAMBDA_MAX, LAMBDA_MIN};
use crate::color::Rgb;
use std::sync::OnceLock;

/// The sigmoid S(t) = ½ + t / (2√(1 + t²)), with S(±∞) = 1 or 0.
#[inline]
pub fn sigmoid(t: f32) -> f32 {
    if t.is_infinite() {
        return if t > 0.0 { 1.0 } else { 0.0 };
    }
    0.5 + t / (2.0 * (1.0 + t * t).sqrt())
}

/// The coefficients (c₀, c₁, c₂) of a sigmoid-polynomial spectrum, in x = (λ − 360)/470.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SigmoidPoly(pub [f32; 3]);

impl SigmoidPoly {
    /// The constant spectrum `v` (in [0, 1]).
    pub fn constant(v: f32) -> SigmoidPoly {
        let v = v.clamp(0.0, 1.0);
        let t = if v <= 0.0 {
            f32::NEG_INFINITY
        } else if v >= 1.0 {
            f32::INFINITY
        } else {
            (v - 0.5) / (v * (1.0 - v)).sqrt()
        };
        SigmoidPoly([0.0, 0.0, t])
    }
    /// The value at `lambda` nm.
    #[inline]
    pub fn eval(&self, lambda: f32) -> f32 {
        let x = (lambda - LAMBDA_MIN) / (LAMBDA_MAX - LAMBDA_MIN);
        let [a, b, c] = self.0;
        if c.is_infinite() {
            return sigmoid(c);
        }
        sigmoid((a * x + b) * x + c)
    }
    /// The values at four wavelengths (one branch, then four lanes the compiler vectorises).
    #[inline]
    pub fn sample(&self, w: &Wavelengths) -> Sampled {
        let [a, b, c] = self.0;
        if c.is_infinite() {
            return Sampled::splat(sigmoid(c));
        }
        let mut out = [0.0f32; 4];
        for (o, x) in out.iter_mut().zip(w.x) {
            let t = (a * x + b) * x + c;
            *o = 0.5 + t / (2.0 * (1.0 + t * t).sqrt());
        }
        Sampled(out)
    }
}

/// A coefficient table: `res` steps in each of x = c_next/c_max, y = c_after/c_max (linear) and
/// z = c_max (at `scale`), for each of the three channels being the largest.
pub struct Table {
    res: usize,
    scale: Vec<f32>,
    /// [max channel][z][y][x][3], as f32 LE: the committed table is read in place from the
    /// binary (4 MB that a spectral render would otherwise decode and copy twice at its start,
    /// most of it never looked up), a fitted one owns its bytes.
    data: std::borrow::Cow<'static, [u8]>,
}

/// The magic number at the start of a table file: "L2SP".
const MAGIC: &[u8; 4] = b"L2SP";

impl Table {
    /// From its parts (`data` in [max channel][z][y][x][coefficient] order).
    pub fn new(res: usize, scale: Vec<f32>, data: Vec<f32>) -> Table {
        assert_eq!(scale.len(), res);
        assert_eq!(data.len(), 3 * res * res * res * 3);
        Table { res, scale, data: data.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>().into() }
    }
    /// The file form: "L2SP", res (u32 LE), the z scale, the coefficients (f32 LE).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(8 + 4 * self.scale.len() + self.data.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(self.res as u32).to_le_bytes());
        for v in &self.scale {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&self.data);
        out
    }
    /// Reads [`Table::to_bytes`]; `None` when malformed.
    pub fn from_bytes(bytes: &[u8]) -> Option<Table> {
        let (res, scale, data) = Table::parts(bytes)?;
        Some(Table { res, scale, data: data.to_vec().into() })
    }

    /// [`Table::from_bytes`] of bytes that live for the whole run (the committed table, in the
    /// binary), which the table then reads in place.
    pub fn from_static_bytes(bytes: &'static [u8]) -> Option<Table> {
        let (res, scale, data) = Table::parts(bytes)?;
        Some(Table { res, scale, data: data.into() })
    }

    /// The resolution, the decoded z scale and the coefficients' bytes of a table file.
    fn parts(bytes: &[u8]) -> Option<(usize, Vec<f32>, &[u8])> {
        if bytes.len() < 8 || &bytes[..4] != MAGIC {
            return None;
        }
        let res = u32::from_le_bytes(bytes[4..8].try_into().ok()?) as usize;
        let n = res + 9 * res * res * res;
        if res < 2 || bytes.len() != 8 + 4 * n {
            return None;
        }
        let (scale, data) = bytes[8..].split_at(4 * res);
        Some((res, scale.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect(), data))
    }

    /// Coefficient `i` of the [max channel][z][y][x][3] array.
    #[inline(always)]
    fn coefficient(&self, i: usize) -> f32 {
        let b = &self.data[4 * i..4 * i + 4];
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
    /// Grid resolution.
    pub fn res(&self) -> usize {
        self.res
    }
    /// The sigmoid polynomial of reflectance `c` (clamped to [0, 1]).
    pub fn lookup(&self, c: Rgb) -> SigmoidPoly {
        let c = [c.r, c.g, c.b].map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) });
        if c[0] == c[1] && c[1] == c[2] {
            return SigmoidPoly::constant(c[0]);
        }
        let m = if c[0] >= c[1] && c[0] >= c[2] { 0 } else if c[1] >= c[2] { 1 } else { 2 };
        let z = c[m];
        let r1 = (self.res - 1) as f32;
        let x = c[(m + 1) % 3] / z * r1;
        let y = c[(m + 2) % 3] / z * r1;
        let xi = (x as usize).min(self.res - 2);
        let yi = (y as usize).min(self.res - 2);
        let zi = self.scale.partition_point(|&s| s <= z).saturating_sub(1).min(self.res - 2);
        let (dx, dy) = (x - xi as f32, y - yi as f32);
        let dz = ((z - self.scale[zi]) / (self.scale[zi + 1] - self.scale[zi])).clamp(0.0, 1.0);
        let res = self.res;
        let at = |zz: usize, yy: usize, xx: usize, k: usize| self.coefficient((((m * res + zz) * res + yy) * res + xx) * 3 + k);
        let mut out = [0.0f32; 3];
        for (k, o) in out.iter_mut().enumerate() {
            let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
            let plane = |zz: usize| lerp(lerp(at(zz, yi, xi, k), at(zz, yi, xi + 1, k), dx), lerp(at(zz, yi + 1, xi, k), at(zz, yi + 1, xi + 1, k), dx), dy);
            // The coefficients grow like 1/√z toward black: interpolate c·√z, which varies slowly.
            let (w0, w1) = (self.scale[zi].sqrt(), self.scale[zi + 1].sqrt());
            *o = lerp(plane(zi) * w0, plane(zi + 1) * w1, dz) / z.sqrt();
        }
        SigmoidPoly(out)
    }
}

/// The committed sRGB table (fitted by `examples/rgb2spec_fit.rs`).
pub fn srgb() -> &'static Table {
    static T: OnceLock<Table> = OnceLock::new();
    T.get_or_init(|| Table::from_static_bytes(include_bytes!("srgb.coeff")).expect("the committed sRGB coefficient table is well formed"))
}

/// A reflectance colour upsampled: a bounded smooth spectrum (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reflectance(pub SigmoidPoly);

impl Reflectance {
    /// The spectrum of reflectance colour `c`: the table's coefficients, polished by a few
    /// Gauss–Newton steps of the fit (for colours known when the scene is built; texels use
    /// [`Table::lookup`] alone).
    pub fn new(c: Rgb) -> Reflectance {
        Reflectance(polish(c, srgb().lookup(c)))
    }
}

/// `p` refined toward reflectance `c` (kept when refining does not lower the colour error).
pub fn polish(c: Rgb, p: SigmoidPoly) -> SigmoidPoly {
    let c = [c.r, c.g, c.b].map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) as f64 });
    if p.0[2].is_infinite() || (c[0] == c[1] && c[1] == c[2]) {
        return p;
    }
    let f = super::fit::Fitter::shared();
    let start = p.0.map(|v| v as f64);
    let better = f.iterate(c, start, 4);
    if f.error(c, better) < f.error(c, start) { SigmoidPoly(better.map(|v| v as f32)) } else { p }
}

/// An emitted colour upsampled: `scale` · s(λ) · D65(λ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Illuminant {
    /// 2·max(c).
    pub scale: f32,
    /// The sigmoid polynomial of c / (2·max(c)).
    pub poly: SigmoidPoly,
}

impl Illuminant {
    /// The spectrum of emitted colour `c` (negative channels clamped to 0).
    pub fn new(c: Rgb) -> Illuminant {
        let c = c.map(|v| if v > 0.0 { v } else { 0.0 });
        let m = c.max_channel();
        if !(m > 0.0) || !m.is_finite() {
            return Illuminant { scale: if m.is_finite() { 0.0 } else { m }, poly: SigmoidPoly::constant(0.5) };
        }
        Illuminant { scale: 2.0 * m, poly: srgb().lookup(c * (1.0 / (2.0 * m))) }
    }
    /// [`Illuminant::new`] with the shape polished as [`Reflectance::new`] polishes (for colours
    /// known when the scene is built; texels use `new`).
    pub fn polished(c: Rgb) -> Illuminant {
        let e = Illuminant::new(c);
        if !(e.scale > 0.0) || !e.scale.is_finite() {
            return e;
        }
        let shape = c.map(|v| if v > 0.0 { v } else { 0.0 }) * (1.0 / e.scale);
        Illuminant { poly: polish(shape, e.poly), ..e }
    }
    /// The values at four wavelengths.
    #[inline]
    pub fn sample(&self, w: &Wavelengths) -> Sampled {
        self.poly.sample(w) * Sampled(w.d65) * self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::{d65, Dense};

    fn dense_of(p: SigmoidPoly) -> Dense {
        Dense::from_fn(|l| p.eval(l as f32) as f64)
    }

    /// 8-bit sRGB code → linear.
    fn decode(v: u32) -> f32 {
        let c = v as f32 / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    }

    /// Every 5th 8-bit code value per channel (and 255): 52³ colours upsampled and integrated
    /// back under D65 give their linear RGB within 0.5 % of the colour's largest channel; every
    /// spectrum stays in [0, 1].
    #[test]
    fn reflectance_round_trip_over_8_bit_srgb() {
        let codes: Vec<u32> = (0..=255).step_by(5).chain([255]).collect();
        let mut worst = (0.0f32, Rgb::BLACK, Rgb::BLACK);
        for &r in &codes {
            for &g in &codes {
                for &b in &codes {
                    let c = Rgb::new(decode(r), decode(g), decode(b));
                    let s = dense_of(Reflectance::new(c).0);
                    assert!(s.min_value() >= 0.0 && s.max_value() <= 1.0, "{c:?} leaves [0, 1]");
                    let back = s.reflectance_rgb();
                    let m = c.max_channel().max(1e-6);
                    let err = (back - c).map(f32::abs).max_channel() / m;
                    if err > worst.0 {
                        worst = (err, c, back);
                    }
                }
            }
        }
        eprintln!("round trip: worst relative error {} at {:?}", worst.0, worst.1);
        assert!(worst.0 <= 0.005, "worst relative error {} at {:?} → {:?}", worst.0, worst.1, worst.2);
    }

    #[test]
    fn emitters_keep_their_colour() {
        for c in [Rgb::new(1.0, 1.0, 1.0), Rgb::new(3.0, 1.0, 0.25), Rgb::new(0.0, 0.5, 2.0), Rgb::new(10.0, 10.0, 10.0)] {
            let e = Illuminant::new(c);
            let s = Dense::from_fn(|l| (e.scale * e.poly.eval(l as f32) * d65().eval(l as f32)) as f64);
            let back = s.emission_rgb();
            let err = (back - c).map(f32::abs).max_channel() / c.max_channel();
            assert!(err < 0.005, "{c:?} → {back:?}");
        }
    }

    #[test]
    fn table_bytes_round_trip() {
        let t = srgb();
        let again = Table::from_bytes(&t.to_bytes()).unwrap();
        assert_eq!(again.res, t.res);
        assert_eq!(again.data, t.data);
        assert!(Table::from_bytes(b"L2SP\x02\0\0\0").is_none());
    }
}
