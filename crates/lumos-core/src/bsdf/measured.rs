//! `measured`: an isotropic BRDF measured over all pairs of directions and tabulated as in the
//! MERL BRDF database (Matusik, Pfister, Brand & McMillan 2003, "A Data-Driven Reflectance
//! Model"): f per colour channel over Rusinkiewicz's half/difference angles (Rusinkiewicz 1998,
//! "A New Change of Variables for Efficient BRDF Representation").
//!
//! `{"type": "measured", "file": "gold-metallic-paint.binary"}` (docs/measured-brdf.md); the
//! file is read by lumos-scene (`merl.rs`): this crate does no I/O and takes the table as data.
//!
//! Parameterisation, for local-frame `wo`, `wi` above the surface: h = normalize(wo + wi),
//! θ_h = ∠(h, n), φ_h its azimuth; the difference vector d is `wi` turned by −φ_h about n and then
//! by −θ_h about the binormal, so that h becomes n; θ_d, φ_d are d's polar angles. A table of
//! (n_h, n_d, n_p) bins (MERL: 90, 90, 180) holds bin i of θ_h at √(θ_h/90°)·n_h ∈ [i, i + 1)
//! (fine bins near the specular peak), θ_d in n_d even bins over [0°, 90°) and φ_d in n_p even
//! bins over [0°, 180°): reciprocity makes φ_d and φ_d + 180° the same, so φ_d is folded into
//! [0°, 180°) and is periodic there.
//!
//! Interpolation: trilinear in the bin coordinates (x_h = √(θ_h/90°)·n_h, θ_d/90°·n_d,
//! φ_d/180°·n_p), the samples at the bin centres (integer + ½), clamped to the first and last
//! centres in θ_h and θ_d and wrapping around in φ_d. So a constant table is exact and the
//! error of a smooth f is the trilinear error, (Δ²/8)·|∂²f/∂x²| per axis. f = 0 unless both
//! directions are above the surface. Units: f in sr⁻¹, as every lumos BRDF (`local` shows
//! π·f·cos θ_i·I_L under a light of intensity I_L).
//!
//! Spectral mode: the interpolated RGB value is upsampled at each lookup as image texels are
//! (the coefficient table of [`crate::spectrum::rgb2spec`], without the per-colour polish, which
//! is too costly per lookup), as a reflectance of the albedo-like π·f; where π·f exceeds 1 its
//! shape is that of π·f scaled to a largest channel of 1, times the scale (as
//! [`crate::spectrum::Spectral::value`] treats unbounded values).
//!
//! Sampling (`path`): a one-sample mixture of the cosine hemisphere (probability
//! [`DEFENSIVE`], so that the pdf is positive wherever f is) and a tabulated distribution of
//! the half vector conditioned on θ_o: for each of [`THETA_O_BINS`] even bins of θ_o, a
//! piecewise-constant density over the hemisphere of h on [`HALF_ROWS`] rows of θ_h (the sqrt
//! mapping) × [`HALF_COLUMNS`] columns of φ_h − φ_o over [0°, 180°] (mirrored to negative
//! angles: an isotropic f is symmetric there), uniform in solid angle inside each cell, whose
//! cell weights are ∫ f̄·cos θ_i·4(wo·h) dω_h at the bin's central θ_o (f̄ the mean of the
//! channels, by the cell's midpoint) — the density of h that importance-samples f̄·cos θ_i after
//! the reflection wi = 2(wo·h)h − wo. The pdf of wi is p(h)/(4 wo·h). A bin whose weights are all
//! zero samples the cosine lobe alone.

use super::BsdfSample;
use crate::color::Rgb;
use crate::math::{vec3, Vec3, PI};
use crate::sampling::{cosine_hemisphere_pdf, square_to_cosine_hemisphere, Distribution1d};
use crate::spectrum::rgb2spec::srgb;
use crate::spectrum::{Sampled, Wavelengths};
use rayon::prelude::*;
use std::f64::consts::FRAC_PI_2;

/// The bins of a MERL file: θ_h, θ_d, φ_d.
pub const MERL_DIMS: [usize; 3] = [90, 90, 180];
/// Probability of sampling the cosine lobe of the mixture.
pub const DEFENSIVE: f32 = 0.1;
/// Even bins of θ_o over [0°, 90°) for the tabulated half-vector distributions.
pub const THETA_O_BINS: usize = 32;
/// Rows of θ_h of each distribution, bounded by θ_h = 90°·(r/rows)² (the MERL mapping).
pub const HALF_ROWS: usize = 64;
/// Columns of |φ_h − φ_o| over [0°, 180°] of each distribution.
pub const HALF_COLUMNS: usize = 32;

/// A tabulated isotropic BRDF: f in sr⁻¹ per linear sRGB channel at each bin (see the module
/// documentation), finite and ≥ 0 (missing measurements are 0).
#[derive(Clone, PartialEq)]
pub struct MeasuredTable {
    dims: [usize; 3],
    values: Vec<[f32; 3]>,
}

impl std::fmt::Debug for MeasuredTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "MeasuredTable {{ dims: {:?} }}", self.dims)
    }
}

/// (θ_h, θ_d, φ_d) of local-frame `wo`, `wi` (Rusinkiewicz 1998), φ_d in (−π, π]; `None` when
/// wo + wi has no direction.
#[inline]
pub fn half_difference(wo: Vec3, wi: Vec3) -> Option<[f32; 3]> {
    let h = (wo + wi).normalize();
    if !h.is_finite() {
        return None;
    }
    // Angles from atan2 of sine and cosine: acos loses the small θ_h of the specular peak.
    let sin_h = (h.x * h.x + h.y * h.y).sqrt();
    let theta_h = sin_h.atan2(h.z);
    let (cos_p, sin_p) = if sin_h > 0.0 { (h.x / sin_h, h.y / sin_h) } else { (1.0, 0.0) };
    // d = R_y(−θ_h)·R_z(−φ_h)·wi: h turned onto the normal.
    let (x1, y1) = (wi.x * cos_p + wi.y * sin_p, wi.y * cos_p - wi.x * sin_p);
    let (dx, dy, dz) = (x1 * h.z - wi.z * sin_h, y1, x1 * sin_h + wi.z * h.z);
    Some([theta_h, (dx * dx + dy * dy).sqrt().atan2(dz), dy.atan2(dx)])
}

/// The pair (wi, wo) with half vector at θ_h in the x–z plane (φ_h = 0) and difference angles
/// θ_d, φ_d: the inverse of [`half_difference`], in f64 (for tabulating).
pub fn from_half_difference(theta_h: f64, theta_d: f64, phi_d: f64) -> ([f64; 3], [f64; 3]) {
    let d = [theta_d.sin() * phi_d.cos(), theta_d.sin() * phi_d.sin(), theta_d.cos()];
    let (ct, st) = (theta_h.cos(), theta_h.sin());
    let wi = [d[0] * ct + d[2] * st, d[1], d[2] * ct - d[0] * st];
    let h = [st, 0.0, ct];
    let c = wi[0] * h[0] + wi[2] * h[2];
    let wo = [2.0 * c * h[0] - wi[0], -wi[1], 2.0 * c * h[2] - wi[2]];
    (wi, wo)
}

impl MeasuredTable {
    /// A table of `dims` = (n_h, n_d, n_p) bins with `values` indexed (i_h·n_d + i_d)·n_p + i_p;
    /// `None` unless every dimension is ≥ 1, the count matches and every value is finite and ≥ 0.
    pub fn new(dims: [usize; 3], values: Vec<[f32; 3]>) -> Option<MeasuredTable> {
        let n = dims.iter().try_fold(1usize, |a, &d| if d == 0 { None } else { a.checked_mul(d) })?;
        let valid = values.len() == n && values.iter().flatten().all(|v| v.is_finite() && *v >= 0.0);
        valid.then_some(MeasuredTable { dims, values })
    }

    /// The table of `f(wi, wo)` (f in sr⁻¹, local-frame directions) at every bin centre
    /// ([`MeasuredTable::bin_centre`]); values that are negative or not finite become 0, as
    /// missing data. How tests and built-in scenes make tables from analytic BRDFs.
    pub fn from_fn(dims: [usize; 3], f: impl Fn(Vec3, Vec3) -> Rgb + Sync) -> MeasuredTable {
        let [nh, nd, np] = dims.map(|d| d.max(1));
        let dims = [nh, nd, np];
        let mut values = vec![[0.0f32; 3]; nh * nd * np];
        values.par_chunks_mut(nd * np).enumerate().for_each(|(i, row)| {
            for (k, v) in row.iter_mut().enumerate() {
                let [th, td, pd] = bin_centre(dims, i, k / np, k % np);
                let (wi, wo) = from_half_difference(th, td, pd);
                let to = |w: [f64; 3]| vec3(w[0] as f32, w[1] as f32, w[2] as f32);
                let c = f(to(wi), to(wo)).to_array();
                *v = c.map(|x| if x.is_finite() && x > 0.0 { x } else { 0.0 });
            }
        });
        MeasuredTable { dims, values }
    }

    /// The bins (n_h, n_d, n_p).
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The values, indexed (i_h·n_d + i_d)·n_p + i_p.
    pub fn values(&self) -> &[[f32; 3]] {
        &self.values
    }

    /// The angles (θ_h, θ_d, φ_d) in radians at the centre of bin (i, j, k).
    pub fn bin_centre(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        bin_centre(self.dims, i, j, k)
    }

    /// f at angles (θ_h, θ_d, φ_d), trilinear between bin centres (module documentation).
    #[inline]
    pub fn lookup(&self, angles: [f32; 3]) -> Rgb {
        let [nh, nd, np] = self.dims;
        let scale = std::f32::consts::FRAC_2_PI;
        let xh = ((angles[0] * scale).max(0.0).sqrt() * nh as f32 - 0.5).clamp(0.0, (nh - 1) as f32);
        let xd = (angles[1] * scale * nd as f32 - 0.5).clamp(0.0, (nd - 1) as f32);
        // φ_d and φ_d + π are the same: fold into [0, π), periodic.
        let phi = if angles[2] < 0.0 { angles[2] + PI } else { angles[2] };
        let xp = phi * (1.0 / PI) * np as f32 - 0.5;
        let clamped = |x: f32, n: usize| {
            let i = (x as usize).min(n - 1);
            (i, (i + 1).min(n - 1), x - i as f32)
        };
        let (h0, h1, th) = clamped(xh, nh);
        let (d0, d1, td) = clamped(xd, nd);
        let p_floor = xp.floor();
        let p0 = (p_floor as i64).rem_euclid(np as i64) as usize;
        let (p1, tp) = ((p0 + 1) % np, (xp - p_floor).clamp(0.0, 1.0));
        let mut acc = [0.0f32; 3];
        for (ih, wh) in [(h0, 1.0 - th), (h1, th)] {
            for (id, wd) in [(d0, 1.0 - td), (d1, td)] {
                for (ip, wp) in [(p0, 1.0 - tp), (p1, tp)] {
                    let w = wh * wd * wp;
                    if w > 0.0 {
                        let v = self.values[(ih * nd + id) * np + ip];
                        for c in 0..3 {
                            acc[c] += v[c] * w;
                        }
                    }
                }
            }
        }
        Rgb::from_array(acc)
    }
}

/// The angles at the centre of bin (i, j, k) of a table of `dims` bins.
fn bin_centre(dims: [usize; 3], i: usize, j: usize, k: usize) -> [f64; 3] {
    let [nh, nd, np] = dims.map(|d| d as f64);
    let u = (i as f64 + 0.5) / nh;
    [FRAC_PI_2 * u * u, FRAC_PI_2 * (j as f64 + 0.5) / nd, std::f64::consts::PI * (k as f64 + 0.5) / np]
}

/// The half-vector distribution of one θ_o bin.
#[derive(Clone, Debug)]
struct HalfDistribution {
    rows: Distribution1d,
    columns: Vec<Option<Distribution1d>>,
}

/// The `measured` BSDF: a table and the sampling distributions built from it once.
pub struct Measured {
    table: MeasuredTable,
    /// Per θ_o bin; `None` where the table gives no weight (the cosine lobe alone).
    half: Vec<Option<HalfDistribution>>,
    /// 1 − cos θ_h at the row edges θ_h = 90°·(r/rows)², r = 0..=rows.
    edges: [f32; HALF_ROWS + 1],
    /// The solid angle of one cell of each row (of one sign of φ_h − φ_o).
    cell: [f32; HALF_ROWS],
}

impl std::fmt::Debug for Measured {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Measured {{ dims: {:?} }}", self.table.dims)
    }
}

/// θ_o's bin and φ_o of `wo` (wo.z > 0).
#[inline]
fn outgoing_bin(wo: Vec3) -> (usize, f32) {
    let sin_o = (wo.x * wo.x + wo.y * wo.y).sqrt();
    let theta_o = sin_o.atan2(wo.z);
    let bin = ((theta_o * std::f32::consts::FRAC_2_PI * THETA_O_BINS as f32) as usize).min(THETA_O_BINS - 1);
    (bin, wo.y.atan2(wo.x))
}

impl Measured {
    /// The BSDF of `table`, with its sampling distributions (built in parallel, a few tens of
    /// milliseconds for a MERL table).
    pub fn new(table: MeasuredTable) -> Measured {
        let mut edges = [0.0f32; HALF_ROWS + 1];
        let mut edges64 = [0.0f64; HALF_ROWS + 1];
        for (r, (e, e64)) in edges.iter_mut().zip(edges64.iter_mut()).enumerate() {
            let u = r as f64 / HALF_ROWS as f64;
            // 1 − cos θ = 2 sin²(θ/2), exact near θ = 0.
            *e64 = 2.0 * (0.5 * FRAC_PI_2 * u * u).sin().powi(2);
            *e = *e64 as f32;
        }
        let dphi = std::f64::consts::PI / HALF_COLUMNS as f64;
        let cell = std::array::from_fn(|r| ((edges64[r + 1] - edges64[r]) * dphi) as f32);
        let mut m = Measured { table, half: Vec::new(), edges, cell };
        m.half = (0..THETA_O_BINS).into_par_iter().map(|b| m.half_distribution(b, &edges64)).collect();
        m
    }

    /// The table.
    pub fn table(&self) -> &MeasuredTable {
        &self.table
    }

    /// The sampling distributions, for a back end that samples as this one does (the GPU's):
    /// per θ_o bin ([`THETA_O_BINS`] of them), `None` where the bin samples the cosine lobe
    /// alone, else the distribution of the rows of θ_h and per row that of its columns of
    /// |φ_h − φ_o| (`None` for a row of no weight).
    pub fn half_distributions(&self) -> impl Iterator<Item = Option<(&Distribution1d, &[Option<Distribution1d>])>> {
        self.half.iter().map(|d| d.as_ref().map(|d| (&d.rows, d.columns.as_slice())))
    }

    /// 1 − cos θ_h at the rows' edges θ_h = 90°·(r/[`HALF_ROWS`])², r = 0..=[`HALF_ROWS`], and
    /// the solid angle of one cell of each row (of one sign of φ_h − φ_o).
    pub fn rows(&self) -> (&[f32; HALF_ROWS + 1], &[f32; HALF_ROWS]) {
        (&self.edges, &self.cell)
    }

    /// The distribution of θ_o bin `b`, built at the bin's central θ_o.
    fn half_distribution(&self, b: usize, edges: &[f64; HALF_ROWS + 1]) -> Option<HalfDistribution> {
        let theta_o = (b as f64 + 0.5) / THETA_O_BINS as f64 * FRAC_PI_2;
        let dphi = std::f64::consts::PI / HALF_COLUMNS as f64;
        // Each cell's weight at its midpoint in solid angle (2 × 2 points per cell gave the
        // same variance in the furnace test at four times the cost).
        let azimuths: [(f64, f64); HALF_COLUMNS] = std::array::from_fn(|c| ((c as f64 + 0.5) * dphi).sin_cos());
        let mut columns = Vec::with_capacity(HALF_ROWS);
        let mut row_weights = [0.0f32; HALF_ROWS];
        for r in 0..HALF_ROWS {
            let s = 0.5 * (edges[r] + edges[r + 1]);
            let (cos_h, sin_h) = (1.0 - s, (s * (2.0 - s)).max(0.0).sqrt());
            let area = (edges[r + 1] - edges[r]) * dphi;
            let weights = azimuths.map(|(sin_p, cos_p)| (self.half_vector_weight(theta_o, [sin_h, cos_h], [sin_p, cos_p]) * area) as f32);
            if weights.iter().any(|w| !w.is_finite()) {
                return None;
            }
            let d = Distribution1d::new(&weights);
            row_weights[r] = d.as_ref().map_or(0.0, Distribution1d::total);
            columns.push(d);
        }
        Some(HalfDistribution { rows: Distribution1d::new(&row_weights)?, columns })
    }

    /// f̄·cos θ_i·4(wo·h) for wo at `theta_o` (φ_o = 0) reflected about h at (sin, cos) of θ_h
    /// and of φ_h (0 below the horizon): the Rusinkiewicz angles in closed form, since
    /// wi·h = wo·h = cos θ_d and, with h turned onto the normal, d = (cos θ_o·sin θ_h −
    /// sin θ_o·cos φ_h·cos θ_h, sin θ_o·sin φ_h, ·).
    fn half_vector_weight(&self, theta_o: f64, [sin_h, cos_h]: [f64; 2], [sin_p, cos_p]: [f64; 2]) -> f64 {
        let (sin_o, cos_o) = theta_o.sin_cos();
        let cos_oh = sin_o * sin_h * cos_p + cos_o * cos_h;
        let wi_z = 2.0 * cos_oh * cos_h - cos_o;
        if cos_oh <= 0.0 || wi_z <= 0.0 {
            return 0.0;
        }
        let theta_h = sin_h.atan2(cos_h);
        let theta_d = cos_oh.min(1.0).acos();
        let phi_d = (sin_o * sin_p).atan2(cos_o * sin_h - sin_o * cos_p * cos_h);
        let f = self.table.lookup([theta_h as f32, theta_d as f32, phi_d as f32]).average() as f64;
        f * wi_z * 4.0 * cos_oh
    }

    /// f(wo, wi) in RGB, for local-frame directions; 0 unless both are above the surface.
    #[inline]
    pub fn brdf(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if !(wo.z > 0.0 && wi.z > 0.0) {
            return Rgb::BLACK;
        }
        match half_difference(wo, wi) {
            Some(angles) => self.table.lookup(angles),
            None => Rgb::BLACK,
        }
    }

    /// f·cos θ_i at wavelengths `w` (spectral mode: upsampled, see the module documentation).
    #[inline]
    pub fn eval(&self, w: &Wavelengths, wo: Vec3, wi: Vec3) -> Sampled {
        let f = self.brdf(wo, wi);
        if f.is_black() {
            return Sampled::BLACK;
        }
        if !w.spectral {
            return Sampled::from_rgb(f * wi.z);
        }
        let albedo = f * PI;
        let m = albedo.max_channel().max(1.0);
        srgb().lookup(albedo * (1.0 / m)).sample(w) * (m * wi.z / PI)
    }

    /// Pdf per solid angle with which [`Measured::sample`] returns `wi`.
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if !(wo.z > 0.0 && wi.z > 0.0) {
            return 0.0;
        }
        let (bin, phi_o) = outgoing_bin(wo);
        let Some(d) = &self.half[bin] else { return cosine_hemisphere_pdf(wi) };
        DEFENSIVE * cosine_hemisphere_pdf(wi) + (1.0 - DEFENSIVE) * self.half_pdf(d, wo, phi_o, wi)
    }

    /// The pdf of the tabulated lobe returning `wi`: p(h)/(4 wo·h).
    fn half_pdf(&self, d: &HalfDistribution, wo: Vec3, phi_o: f32, wi: Vec3) -> f32 {
        let h = (wo + wi).normalize();
        let cos_oh = wo.dot(h);
        if !h.is_finite() || !(cos_oh > 0.0) {
            return 0.0;
        }
        let sin_h = (h.x * h.x + h.y * h.y).sqrt();
        let theta_h = sin_h.atan2(h.z);
        let r = (((theta_h * std::f32::consts::FRAC_2_PI).max(0.0).sqrt() * HALF_ROWS as f32) as usize).min(HALF_ROWS - 1);
        let Some(columns) = &d.columns[r] else { return 0.0 };
        let mut dphi = h.y.atan2(h.x) - phi_o;
        if dphi > PI {
            dphi -= 2.0 * PI;
        } else if dphi < -PI {
            dphi += 2.0 * PI;
        }
        let c = ((dphi.abs() * (1.0 / PI) * HALF_COLUMNS as f32) as usize).min(HALF_COLUMNS - 1);
        // Each sign of φ_h − φ_o has half the cell's probability.
        let p_h = d.rows.probability(r) * columns.probability(c) / (2.0 * self.cell[r]);
        p_h / (4.0 * cos_oh)
    }

    /// A half vector of the tabulated lobe: row, then sign and column, uniform in solid angle
    /// within the cell.
    fn sample_half(&self, d: &HalfDistribution, phi_o: f32, u: [f32; 2]) -> Option<Vec3> {
        let (r, _, v) = d.rows.sample(u[0]);
        let columns = d.columns[r].as_ref()?;
        let s = self.edges[r] + v * (self.edges[r + 1] - self.edges[r]);
        let (cos_h, sin_h) = (1.0 - s, (s * (2.0 - s)).max(0.0).sqrt());
        let (sign, u1) = if u[1] < 0.5 { (1.0, 2.0 * u[1]) } else { (-1.0, 2.0 * u[1] - 1.0) };
        let (c, _, t) = columns.sample(u1.min(1.0 - f32::EPSILON / 2.0));
        let phi = phi_o + sign * (c as f32 + t) * (PI / HALF_COLUMNS as f32);
        Some(vec3(sin_h * phi.cos(), sin_h * phi.sin(), cos_h))
    }

    /// Samples `wi` for `wo` (wo.z > 0): the cosine lobe when `u_lobe` < [`DEFENSIVE`] (or where
    /// the bin has no tabulated lobe), else a tabulated half vector and the reflection about it.
    /// The returned pdf is [`Measured::pdf`] of the direction, so `weight` = eval/pdf exactly.
    pub fn sample(&self, w: &Wavelengths, wo: Vec3, u_lobe: f32, u: [f32; 2]) -> Option<BsdfSample> {
        if !(wo.z > 0.0) {
            return None;
        }
        let (bin, phi_o) = outgoing_bin(wo);
        let wi = match &self.half[bin] {
            Some(d) if u_lobe >= DEFENSIVE => wo.reflect(self.sample_half(d, phi_o, u)?),
            _ => square_to_cosine_hemisphere(u),
        };
        if !(wi.z > 0.0) || !wi.is_finite() {
            return None;
        }
        BsdfSample::glossy(wi, self.pdf(wo, wi), || self.eval(w, wo, wi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(theta_deg: f32, phi_deg: f32) -> Vec3 {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        vec3(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
    }

    #[test]
    fn half_difference_angles_invert() {
        // Forward of the inverse gives the angles back (φ_h = 0 there), at bin centres too.
        for (th, td, pd) in [(0.3f64, 0.5f64, 1.0f64), (0.01, 1.2, 2.5), (1.0, 0.2, -2.0), (0.0001, 0.7, 0.3)] {
            let (wi, wo) = from_half_difference(th, td, pd);
            let v = |w: [f64; 3]| vec3(w[0] as f32, w[1] as f32, w[2] as f32);
            let [a, b, c] = half_difference(v(wo), v(wi)).unwrap();
            assert!((a as f64 - th).abs() < 1e-5 && (b as f64 - td).abs() < 1e-5 && (c as f64 - pd).abs() < 1e-4, "{th} {td} {pd}: {a} {b} {c}");
        }
        // The mirror pair: θ_h = 0, θ_d = θ_o.
        let [th, td, _] = half_difference(at(40.0, 30.0), at(40.0, 210.0)).unwrap();
        assert!(th.abs() < 1e-6 && (td - 40f32.to_radians()).abs() < 1e-5);
        // Swapping wo and wi (reciprocity) turns φ_d by π, which the table folds away.
        let (wo, wi) = (at(20.0, 10.0), at(65.0, 150.0));
        let (p, q) = (half_difference(wo, wi).unwrap(), half_difference(wi, wo).unwrap());
        assert!((p[0] - q[0]).abs() < 1e-6 && (p[1] - q[1]).abs() < 1e-6);
        assert!(((p[2] - q[2]).abs() - PI).abs() < 1e-5, "{p:?} {q:?}");
    }

    #[test]
    fn lookup_is_exact_at_bin_centres_and_linear_between() {
        // f = a + b·x_h + c·x_d + d·x_p (linear in the bin coordinates; x_p away from the wrap)
        // is reproduced exactly by trilinear interpolation.
        let dims = [6, 5, 8];
        let lin = |x: [f64; 3]| (1.0 + 0.5 * x[0] + 0.25 * x[1] + 0.125 * x[2]) as f32;
        let coords = |a: [f64; 3]| [(a[0] / FRAC_PI_2).sqrt() * 6.0 - 0.5, a[1] / FRAC_PI_2 * 5.0 - 0.5, a[2] / std::f64::consts::PI * 8.0 - 0.5];
        let mut values = Vec::new();
        for i in 0..6 {
            for j in 0..5 {
                for k in 0..8 {
                    let v = lin(coords(bin_centre(dims, i, j, k)));
                    values.push([v, 2.0 * v, 0.0]);
                }
            }
        }
        let t = MeasuredTable::new(dims, values).unwrap();
        for (xh, xd, xp) in [(0.0, 0.0, 0.0), (2.3, 1.7, 3.4), (4.9, 3.99, 6.5), (1.0, 4.0, 0.25)] {
            let a = [FRAC_PI_2 * ((xh + 0.5) / 6.0f64).powi(2), FRAC_PI_2 * (xd + 0.5) / 5.0, std::f64::consts::PI * (xp + 0.5) / 8.0];
            let got = t.lookup(a.map(|v| v as f32));
            let want = lin([xh, xd, xp]);
            assert!((got.r - want).abs() < 1e-5 && (got.g - 2.0 * want).abs() < 2e-5, "{xh} {xd} {xp}: {got:?} vs {want}");
        }
        // φ_d wraps: halfway between the last and the first centre is their mean.
        let wrap = t.lookup([0.0, 0.0, 0.0]);
        let (first, last) = (t.values[0][0], t.values[7][0]);
        assert!((wrap.r - 0.5 * (first + last)).abs() < 1e-5);
        assert!(MeasuredTable::new([2, 2, 2], vec![[0.0; 3]; 7]).is_none());
        assert!(MeasuredTable::new([2, 2, 0], vec![]).is_none());
        assert!(MeasuredTable::new([1, 1, 1], vec![[f32::NAN, 0.0, 0.0]]).is_none());
        assert!(MeasuredTable::new([1, 1, 1], vec![[-1.0, 0.0, 0.0]]).is_none());
    }

    #[test]
    fn lambertian_table_is_exact_and_zero_below_the_horizon() {
        let m = Measured::new(MeasuredTable::from_fn([9, 9, 18], |_, _| Rgb::new(0.2, 0.1, 0.05)));
        let (wo, wi) = (at(30.0, 0.0), at(70.0, 100.0));
        let f = m.eval(&Wavelengths::RGB, wo, wi);
        assert!((f.0[0] - 0.2 * wi.z).abs() < 1e-7 && (f.0[2] - 0.05 * wi.z).abs() < 1e-7 && f.0[3] == 0.0);
        assert_eq!(m.eval(&Wavelengths::RGB, wo, vec3(0.0, 0.6, -0.8)), Sampled::BLACK);
        assert_eq!(m.pdf(wo, vec3(0.0, 0.6, -0.8)), 0.0);
        assert!(m.sample(&Wavelengths::RGB, vec3(0.0, 0.6, -0.8), 0.5, [0.5; 2]).is_none());
    }

    #[test]
    fn half_vector_weights_in_closed_form_equal_the_general_lookup() {
        let m = Measured::new(MeasuredTable::from_fn([30, 30, 60], |wi, wo| {
            let h = (wi + wo).normalize();
            Rgb::new(0.1 + h.z.powi(40), 0.2 * wi.z.abs(), 0.05 + wo.x.abs())
        }));
        for (theta_o, theta_h, phi_h) in [(0.3f64, 0.1f64, 0.4f64), (1.2, 0.5, 2.9), (0.05, 0.02, 1.5), (1.5, 0.7, 0.1)] {
            let wo = [theta_o.sin(), 0.0, theta_o.cos()];
            let h = [theta_h.sin() * phi_h.cos(), theta_h.sin() * phi_h.sin(), theta_h.cos()];
            let c = wo[0] * h[0] + wo[2] * h[2];
            let wi = vec3((2.0 * c * h[0] - wo[0]) as f32, (2.0 * c * h[1]) as f32, (2.0 * c * h[2] - wo[2]) as f32);
            let want = if wi.z > 0.0 { m.brdf(vec3(wo[0] as f32, 0.0, wo[2] as f32), wi).average() as f64 * wi.z as f64 * 4.0 * c } else { 0.0 };
            let got = m.half_vector_weight(theta_o, [theta_h.sin(), theta_h.cos()], [phi_h.sin(), phi_h.cos()]);
            assert!((got - want).abs() <= 1e-4 * want.abs() + 1e-7, "{theta_o} {theta_h} {phi_h}: {got} vs {want}");
        }
    }

    #[test]
    fn a_black_table_samples_the_cosine_lobe() {
        let m = Measured::new(MeasuredTable::from_fn([3, 3, 6], |_, _| Rgb::BLACK));
        let wo = at(20.0, 0.0);
        assert!(m.half.iter().all(Option::is_none));
        let wi = at(50.0, 40.0);
        assert!((m.pdf(wo, wi) - wi.z / PI).abs() < 1e-7);
        let s = m.sample(&Wavelengths::RGB, wo, 0.9, [0.3, 0.7]).unwrap();
        assert!(s.weight.is_black() && (s.pdf - s.wi.z / PI).abs() < 1e-6);
    }
}
