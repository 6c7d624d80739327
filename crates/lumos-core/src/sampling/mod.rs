//! Warps from the unit square to the domains the renderer samples, each with its pdf.
//!
//! Measures: `*_pdf` of a direction is per unit solid angle; of a point on a disc, per unit area.
//! References: PBR book 3rd ed. §13.6 (disc, hemisphere, cone), §14.2.2 (sphere solid angle).

use crate::math::{vec3, Vec3, INV_PI, PI};

/// Concentric map of the square onto the unit disc (Shirley & Chiu 1997); uniform in area.
#[inline]
pub fn square_to_disc_concentric(u: [f32; 2]) -> [f32; 2] {
    let (ox, oy) = (2.0 * u[0] - 1.0, 2.0 * u[1] - 1.0);
    if ox == 0.0 && oy == 0.0 {
        return [0.0, 0.0];
    }
    // θ = π/4 · oy/ox, or π/2 − π/4 · ox/oy: both from the sine and cosine of an angle in
    // [−π/4, π/4], where short polynomials are exact to the float. Which of the two is a
    // coin toss per sample, so it is chosen by selects, not a branch (a mispredicted branch
    // cost more than the whole map).
    // All ones when |ox| > |oy|: the bits of non-negative floats order as integers do.
    let wide = ((oy.abs().to_bits() as i32).wrapping_sub(ox.abs().to_bits() as i32) >> 31) as u32;
    let (r, other) = (select(wide, ox, oy), select(wide, oy, ox));
    let (s, c) = sin_cos_quarter((PI / 4.0) * (other / r));
    [r * select(wide, c, s), r * select(wide, s, c)]
}

/// `a` where `mask` is all ones, `b` where it is zero, by bit operations (no branch).
#[inline(always)]
fn select(mask: u32, a: f32, b: f32) -> f32 {
    f32::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
}

/// (sin x, cos x) for |x| ≤ π/4, by their Taylor polynomials to x⁹ and x¹⁰ (truncation error
/// below 2·10⁻⁹ and 3·10⁻¹⁰ there: under the float's rounding), without a libm call.
#[inline(always)]
pub fn sin_cos_quarter(x: f32) -> (f32, f32) {
    let x2 = x * x;
    let s = x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0)))));
    let c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0 + x2 * (-1.0 / 3_628_800.0)))));
    (s, c)
}

/// Cosine-weighted direction on the +z hemisphere; pdf = cos θ / π.
#[inline]
pub fn square_to_cosine_hemisphere(u: [f32; 2]) -> Vec3 {
    let [x, y] = square_to_disc_concentric(u);
    let z = (1.0 - x * x - y * y).max(0.0).sqrt();
    vec3(x, y, z)
}

/// Pdf of [`square_to_cosine_hemisphere`], per solid angle.
pub fn cosine_hemisphere_pdf(w: Vec3) -> f32 {
    w.z.max(0.0) * INV_PI
}

/// Uniform direction on the unit sphere; pdf = 1/(4π).
pub fn square_to_uniform_sphere(u: [f32; 2]) -> Vec3 {
    let z = 1.0 - 2.0 * u[0];
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    vec3(r * phi.cos(), r * phi.sin(), z)
}

/// Uniform direction in the cone of directions within `acos(cos_max)` of +z;
/// pdf = 1 / (2π (1 − cos_max)).
pub fn square_to_uniform_cone(u: [f32; 2], cos_max: f32) -> Vec3 {
    let cos_theta = (1.0 - u[0]) + u[0] * cos_max;
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    vec3(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

/// Pdf of [`square_to_uniform_cone`], per solid angle.
pub fn uniform_cone_pdf(cos_max: f32) -> f32 {
    1.0 / (2.0 * PI * (1.0 - cos_max))
}

/// Uniform barycentric coordinates (b0, b1) on a triangle (Heitz 2019's low-distortion map).
pub fn square_to_triangle(u: [f32; 2]) -> [f32; 2] {
    let (b0, b1);
    if u[0] < u[1] {
        b0 = u[0] / 2.0;
        b1 = u[1] - b0;
    } else {
        b1 = u[1] / 2.0;
        b0 = u[0] - b1;
    }
    [b0, b1]
}

/// A discrete distribution over `n` items with weights, sampled by CDF inversion.
#[derive(Clone, Debug)]
pub struct Distribution1d {
    cdf: Vec<f32>,
    total: f32,
}

impl Distribution1d {
    /// Builds from non-negative weights; `None` when they sum to zero or contain a non-finite value.
    pub fn new(weights: &[f32]) -> Option<Distribution1d> {
        let mut cdf = Vec::with_capacity(weights.len());
        let mut acc = 0.0f64;
        for &w in weights {
            if !(w.is_finite() && w >= 0.0) {
                return None;
            }
            acc += w as f64;
            cdf.push(acc as f32);
        }
        (acc > 0.0).then_some(Distribution1d { cdf, total: acc as f32 })
    }
    /// The running sums of the weights (the last is [`Distribution1d::total`]).
    pub fn cdf(&self) -> &[f32] {
        &self.cdf
    }

    /// Sum of the weights.
    pub fn total(&self) -> f32 {
        self.total
    }
    /// Number of items.
    pub fn len(&self) -> usize {
        self.cdf.len()
    }
    /// True when there are no items (never, for a built distribution).
    pub fn is_empty(&self) -> bool {
        self.cdf.is_empty()
    }
    /// The item whose CDF interval holds `u`·total: (index, `u`·total, the interval's start).
    #[inline]
    fn locate(&self, u: f32) -> (usize, f32, f32) {
        let target = u * self.total;
        let i = self.cdf.partition_point(|&c| c <= target).min(self.cdf.len() - 1);
        (i, target, self.start(i))
    }
    /// Where item `i`'s CDF interval starts.
    #[inline]
    fn start(&self, i: usize) -> f32 {
        if i == 0 { 0.0 } else { self.cdf[i - 1] }
    }
    /// Picks an item for `u` in [0,1); returns (index, probability, `u` remapped to [0,1) within the item).
    pub fn sample(&self, u: f32) -> (usize, f32, f32) {
        let (i, target, lo) = self.locate(u);
        let w = self.cdf[i] - lo;
        let remapped = if w > 0.0 { ((target - lo) / w).clamp(0.0, 1.0 - f32::EPSILON / 2.0) } else { 0.0 };
        (i, w / self.total, remapped)
    }
    /// An index chosen with probability ∝ weight, and that probability: [`Distribution1d::sample`]
    /// without the remapped number (no division).
    #[inline]
    pub fn sample_discrete(&self, u: f32) -> (usize, f32) {
        let (i, _, lo) = self.locate(u);
        (i, (self.cdf[i] - lo) / self.total)
    }
    /// Probability of item `i`.
    pub fn probability(&self, i: usize) -> f32 {
        (self.cdf[i] - self.start(i)) / self.total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polynomial sine and cosine agree with libm's to a few float ulps over [−π/4, π/4].
    #[test]
    fn quarter_sin_cos_matches_libm() {
        for i in 0..=20_000 {
            let x = (i as f32 / 10_000.0 - 1.0) * (PI / 4.0);
            let (s, c) = sin_cos_quarter(x);
            let (ds, dc) = ((x as f64).sin(), (x as f64).cos());
            assert!((s as f64 - ds).abs() <= 2.0 * f32::EPSILON as f64 * ds.abs().max(1e-30) + 1e-12, "sin {x}: {s} vs {ds}");
            assert!((c as f64 - dc).abs() <= 2.0 * f32::EPSILON as f64, "cos {x}: {c} vs {dc}");
        }
    }

    #[test]
    fn warps_land_in_their_domains() {
        for i in 0..64 {
            for j in 0..64 {
                let u = [(i as f32 + 0.5) / 64.0, (j as f32 + 0.5) / 64.0];
                let [x, y] = square_to_disc_concentric(u);
                assert!(x * x + y * y <= 1.0 + 1e-6);
                let w = square_to_cosine_hemisphere(u);
                assert!(w.z >= 0.0 && (w.length() - 1.0).abs() < 1e-5);
                assert!((square_to_uniform_sphere(u).length() - 1.0).abs() < 1e-5);
                assert!(square_to_uniform_cone(u, 0.9).z >= 0.9 - 1e-6);
                let [b0, b1] = square_to_triangle(u);
                assert!(b0 >= 0.0 && b1 >= 0.0 && b0 + b1 <= 1.0 + 1e-6);
            }
        }
    }

    #[test]
    fn distribution_probabilities_match_weights() {
        let d = Distribution1d::new(&[1.0, 0.0, 3.0]).unwrap();
        assert_eq!(d.sample(0.1).0, 0);
        assert_eq!(d.sample(0.5).0, 2);
        assert!((d.probability(2) - 0.75).abs() < 1e-7);
        assert_eq!(d.probability(1), 0.0);
        assert!(Distribution1d::new(&[0.0]).is_none());
    }
}
