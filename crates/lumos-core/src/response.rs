//! Reception at the camera (docs/camera.md): how the radiance a camera sample carries becomes
//! the film's value. Three steps, all linear, applied to every sample before its filter weight
//! (so that every layer, partial film and merge holds exposed, balanced values):
//!
//! 1. the sensor: in spectral mode the CIE 1931 observer (XYZ, the default) or three tabulated
//!    response curves and their 3×3 matrix to XYZ ([`Sensor`]); in RGB mode the lanes are
//!    linear sRGB and go to XYZ through the sRGB matrix;
//! 2. the white balance: a von Kries transform in the Bradford cone space from a chosen white
//!    to the film's D65 white ([`bradford`]), so that a white surface lit by that white
//!    renders neutral;
//! 3. the exposure: a scale ([`Response::scale`]: `2^stops`, or the camera equation's
//!    π/4 · t/N² · S/K), then the output colour space (linear sRGB, or XYZ itself).
//!
//! With the defaults (CIE observer, no white balance, scale 1) a sample is converted exactly as
//! [`Wavelengths::to_film`] converts it, bit for bit.

use crate::color::Rgb;
use crate::spectrum::{cie_y_integral, Sampled, Wavelengths, DENSE, LAMBDA_MIN, N};
use std::sync::Arc;

/// A 3×3 matrix, rows.
pub type Mat3 = [[f64; 3]; 3];

/// The identity.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The Bradford cone response matrix (Lam 1985, as in CIECAM97s and ICC profiles): XYZ → ρ, γ, β.
pub const BRADFORD: Mat3 = [[0.8951, 0.2664, -0.1614], [-0.7502, 1.7135, 0.0367], [0.0389, -0.0685, 1.0296]];

/// Linear sRGB → XYZ, in f64: the decimal numbers of [`crate::spectrum::srgb_to_xyz`] (read
/// in f64, not through f32, so that balanced images keep their bits).
const SRGB_TO_XYZ: Mat3 = [[0.412_456_4, 0.357_576_1, 0.180_437_5], [0.212_672_9, 0.715_152_2, 0.072_175], [0.019_333_9, 0.119_192, 0.950_304_1]];

/// XYZ → linear sRGB, in f64: the numbers of [`crate::spectrum::xyz_to_srgb`].
const XYZ_TO_SRGB: Mat3 = [[3.240_454_2, -1.537_138_5, -0.498_531_4], [-0.969_266, 1.876_010_8, 0.041_556], [0.055_643_4, -0.204_025_9, 1.057_225_2]];

/// The product `a · b`.
pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|r| std::array::from_fn(|c| (0..3).map(|k| a[r][k] * b[k][c]).sum()))
}

/// `m · v`.
pub fn mat_apply(m: &Mat3, v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// The inverse of `m` (`None` when it is singular or not finite).
pub fn mat_inverse(m: &Mat3) -> Option<Mat3> {
    let c = |r: usize, k: usize| m[(r + 1) % 3][(k + 1) % 3] * m[(r + 2) % 3][(k + 2) % 3] - m[(r + 1) % 3][(k + 2) % 3] * m[(r + 2) % 3][(k + 1) % 3];
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    if !det.is_finite() || det.abs() <= 1e-12 * scale * scale * scale {
        return None;
    }
    Some(std::array::from_fn(|r| std::array::from_fn(|k| c(k, r) / det)))
}

/// The film's white: the XYZ that linear sRGB (1, 1, 1) stands for (D65 at luminance 1).
pub fn film_white() -> [f64; 3] {
    mat_apply(&SRGB_TO_XYZ, [1.0; 3])
}

/// The Bradford chromatic adaptation from the white `from` (XYZ) to the white `to`: M⁻¹ ·
/// diag(M·to / M·from) · M. It maps `from` to `to` exactly.
pub fn bradford(from: [f64; 3], to: [f64; 3]) -> Mat3 {
    let (s, d) = (mat_apply(&BRADFORD, from), mat_apply(&BRADFORD, to));
    let gain = [[d[0] / s[0], 0.0, 0.0], [0.0, d[1] / s[1], 0.0], [0.0, 0.0, d[2] / s[2]]];
    let inverse = mat_inverse(&BRADFORD).expect("the Bradford matrix is invertible");
    mat_mul(&inverse, &mat_mul(&gain, &BRADFORD))
}

/// A sensor's three spectral response curves at 1 nm over 360–830 nm (the dense grid of
/// [`crate::spectrum::Dense`]), in the units its matrix to XYZ expects: a sample's raw value is
/// ∫ L(λ)·s_k(λ) dλ / ∫ ȳ(λ) dλ (so the CIE observer itself would be the curves x̄, ȳ, z̄ with
/// the identity matrix).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensor {
    /// What it is (a sensor file's `name`).
    pub name: Option<String>,
    /// (s₁, s₂, s₃) per nm from 360 nm.
    pub curves: Box<[[f32; 3]; DENSE]>,
    /// Raw (s₁, s₂, s₃) → XYZ.
    pub to_xyz: Mat3,
}

impl Sensor {
    /// The curves at `lambda` nm (linear between the nm samples; 0 outside 360–830 nm).
    #[inline]
    pub fn eval(&self, lambda: f32) -> [f32; 3] {
        let x = lambda - LAMBDA_MIN;
        if !(0.0..=(DENSE - 1) as f32).contains(&x) {
            return [0.0; 3];
        }
        let i = (x as usize).min(DENSE - 2);
        let f = x - i as f32;
        let (a, b) = (self.curves[i], self.curves[i + 1]);
        std::array::from_fn(|k| a[k] + f * (b[k] - a[k]))
    }
}

/// How the camera turns a sample's radiance into the film's value (see the module).
#[derive(Clone, Debug, PartialEq)]
pub struct Response {
    /// The exposure: every value is multiplied by it (1: the radiance itself).
    pub scale: f64,
    /// The white balance's white (XYZ, luminance 1 for the film's luminance to be kept), or
    /// `None`.
    pub white: Option<[f64; 3]>,
    /// The film holds CIE XYZ rather than linear sRGB.
    pub xyz: bool,
    /// Spectral mode's sensor (`None`: the CIE 1931 observer).
    pub sensor: Option<Arc<Sensor>>,
    /// RGB mode: film = this · (r, g, b).
    rgb: [[f32; 3]; 3],
    /// Spectral mode: film = this · (X, Y, Z), or · the sensor's curves weighted by the lanes
    /// over their pdfs (the raw values' 1/(N·∫ȳ) is in the matrix).
    spectral: [[f32; 3]; 3],
    /// The defaults: the conversion of [`Wavelengths::to_film`], untouched.
    plain: bool,
}

impl Default for Response {
    fn default() -> Response {
        Response::new(1.0, None, false, None)
    }
}

impl Response {
    /// The response with exposure `scale`, white balance toward D65 from `white` (XYZ; `None`:
    /// none), XYZ output if `xyz`, and `sensor` in spectral mode (`None`: CIE 1931).
    pub fn new(scale: f64, white: Option<[f64; 3]>, xyz: bool, sensor: Option<Arc<Sensor>>) -> Response {
        let adapt = white.map_or(IDENTITY, |w| bradford(w, film_white()));
        let output = if xyz { IDENTITY } else { XYZ_TO_SRGB };
        let scaled = |m: Mat3| -> [[f32; 3]; 3] { m.map(|row| row.map(|v| (v * scale) as f32)) };
        // Without a white balance, RGB mode's film is the lanes themselves (scaled), not their
        // round trip through XYZ.
        let rgb = scaled(match (white, xyz) {
            (None, false) => IDENTITY,
            _ => mat_mul(&output, &mat_mul(&adapt, &SRGB_TO_XYZ)),
        });
        // A sensor's raw value is Σ L·s/pdf over the lanes, times 1/(N·∫ȳ): that factor once, here.
        let sensor_matrix = sensor.as_ref().map_or(IDENTITY, |s| s.to_xyz.map(|row| row.map(|v| v / (N as f64 * f64::from(cie_y_integral())))));
        let spectral = scaled(mat_mul(&output, &mat_mul(&adapt, &sensor_matrix)));
        let plain = scale == 1.0 && white.is_none() && sensor.is_none();
        Response { scale, white, xyz, sensor, rgb, spectral, plain }
    }

    /// The defaults, made once.
    pub fn plain() -> &'static Response {
        static PLAIN: std::sync::OnceLock<Response> = std::sync::OnceLock::new();
        PLAIN.get_or_init(Response::default)
    }

    /// The same response with the film in XYZ (`true`) or linear sRGB.
    pub fn with_xyz(&self, xyz: bool) -> Response {
        Response::new(self.scale, self.white, xyz, self.sensor.clone())
    }

    /// True for the defaults (scale 1, no white balance, the CIE observer).
    pub fn is_plain(&self) -> bool {
        self.plain
    }

    /// The RGB-mode matrix (film = M · linear sRGB), exposure included (for the studio's preview
    /// and the GPU's shaders, which apply it themselves).
    pub fn rgb_matrix(&self) -> [[f32; 3]; 3] {
        self.rgb
    }

    /// The film value of radiance `s` at the wavelengths `wl`.
    #[inline]
    pub fn film(&self, wl: &Wavelengths, s: Sampled) -> Rgb {
        if self.plain {
            return wl.to_film(s, self.xyz);
        }
        if !wl.spectral {
            return apply(&self.rgb, [s.0[0], s.0[1], s.0[2]]);
        }
        let raw = match &self.sensor {
            None => wl.to_xyz(s),
            Some(sensor) => {
                let mut raw = [0.0f32; 3];
                for i in 0..N {
                    if wl.pdf[i] > 0.0 {
                        let c = sensor.eval(wl.lambda[i]);
                        let w = s.0[i] / wl.pdf[i];
                        (0..3).for_each(|j| raw[j] += w * c[j]);
                    }
                }
                raw
            }
        };
        apply(&self.spectral, raw)
    }
}

/// `m · v` in f32.
#[inline]
fn apply(m: &[[f32; 3]; 3], v: [f32; 3]) -> Rgb {
    Rgb::new(m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2], m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2], m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::illuminant;

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol * y.abs().max(1e-9))
    }

    /// The Bradford transform maps its source white to its destination white exactly, and its
    /// published A → D65 matrix (Lindbloom's table, 4 decimals) is what it computes.
    #[test]
    fn bradford_maps_white_to_white_and_matches_published_matrix() {
        let a = [1.09850, 1.0, 0.35585];
        let d65 = [0.95047, 1.0, 1.08883];
        let m = bradford(a, d65);
        assert!(close(mat_apply(&m, a), d65, 1e-12));
        let published = [[0.8446965, -0.1179225, 0.3948108], [-0.1366303, 1.1041226, 0.1291718], [0.0798489, -0.1348999, 3.1924009]];
        for (r, p) in m.iter().zip(&published) {
            for (v, q) in r.iter().zip(p) {
                assert!((v - q).abs() < 1e-4, "{m:?}");
            }
        }
    }

    /// RGB mode: with no white balance and scale 2^3, every value is 8× what it was; with a white
    /// balance from illuminant A, A's own sRGB colour becomes neutral.
    #[test]
    fn rgb_mode_scales_and_balances() {
        let wl = Wavelengths::RGB;
        let c = Sampled([0.3, 0.7, 0.2, 0.0]);
        let r = Response::new(8.0, None, false, None).film(&wl, c);
        for (v, w) in r.to_array().iter().zip([0.3f32, 0.7, 0.2]) {
            assert!((v - 8.0 * w).abs() < 1e-5, "{r:?}");
        }
        let a = illuminant("A").unwrap();
        let white = a.xyz().map(f64::from);
        let rgb = a.emission_rgb();
        let out = Response::new(1.0, Some(white), false, None).film(&wl, Sampled::from_rgb(rgb));
        let y = out.g;
        assert!(out.to_array().iter().all(|v| (v - y).abs() < 1e-4 * y), "{out:?}");
        assert!((rgb.r / rgb.b) > 5.0, "A is orange unbalanced: {rgb:?}");
    }

    /// The defaults convert exactly as `Wavelengths::to_film` does, in both modes.
    #[test]
    fn plain_response_is_to_film() {
        let r = Response::default();
        assert!(r.is_plain());
        let s = Sampled([0.3, 1.7, 0.2, 0.9]);
        let wl = Wavelengths::sample(0.37);
        assert_eq!(r.film(&wl, s), wl.to_film(s, false));
        assert_eq!(r.with_xyz(true).film(&wl, s), wl.to_film(s, true));
        assert_eq!(r.film(&Wavelengths::RGB, s), Wavelengths::RGB.to_film(s, false));
    }

    /// A sensor whose curves are the CIE functions and whose matrix is the identity renders
    /// what the CIE observer renders (the same estimator, so the same numbers up to rounding).
    #[test]
    fn a_cie_sensor_is_the_observer() {
        let curves = Box::new(std::array::from_fn(|i| crate::spectrum::cmf(LAMBDA_MIN + i as f32)));
        let sensor = Arc::new(Sensor { name: None, curves, to_xyz: IDENTITY });
        let r = Response::new(1.0, None, false, Some(sensor));
        for u in [0.05f32, 0.4, 0.77] {
            let wl = Wavelengths::sample(u);
            let s = Sampled([0.5, 1.5, 0.25, 2.0]);
            let (a, b) = (r.film(&wl, s), wl.to_film(s, false));
            for (x, y) in a.to_array().iter().zip(b.to_array()) {
                assert!((x - y).abs() < 1e-5 * y.abs().max(1.0), "{a:?} {b:?}");
            }
        }
    }
}
