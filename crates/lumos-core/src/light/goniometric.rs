//! Goniometric profiles: the measured intensity distribution of a luminaire (IES LM-63 or
//! EULUMDAT data, read by lumos-scene) in type C photometry, and the frame that places it.
//!
//! `{"type": "photometric", "position": [0, 3, 0], "direction": [0, -1, 0], "profile": "lamp.ies"}`
//!
//! Type C angles: γ from the nadir n (γ = 0 straight along `direction`), C around it from the
//! C = 0° half-plane c0. The direction of (C, γ) is
//! cos γ · n + sin γ · (cos C · c0 + sin C · (c0 × n)).
//! Between the table's angles the candela value is linear in γ and linear in C; outside the
//! γ range it is 0. A [`Point`](super::Point) light with a profile emits
//! I_L(ω) = intensity × candela(C, γ) (docs/photometric.md).

use crate::math::{vec3, Vec3};

/// A candela distribution in type C photometry, with its file's symmetries already expanded:
/// `candela[i][j]` is the intensity at C-plane `c[i]` and vertical angle `gamma[j]` (degrees),
/// with the file's multipliers applied.
#[derive(Clone, Debug, PartialEq)]
pub struct Photometry {
    /// C-plane angles in degrees, increasing, from 0 to 360 (one plane at 0: axial symmetry).
    pub c: Vec<f64>,
    /// γ angles in degrees from the nadir, increasing, within [0, 180].
    pub gamma: Vec<f64>,
    /// Candela per (C, γ): `c.len()` rows of `gamma.len()` values.
    pub candela: Vec<Vec<f64>>,
}

/// Linear interpolation position of `x` in increasing `xs`: (index, fraction toward the next).
fn locate(xs: &[f64], x: f64) -> (usize, f64) {
    if xs.len() == 1 || x <= xs[0] {
        return (0, 0.0);
    }
    let i = xs.partition_point(|&v| v <= x).min(xs.len() - 1);
    let (a, b) = (xs[i - 1], xs[i]);
    (i - 1, if b > a { ((x - a) / (b - a)).clamp(0.0, 1.0) } else { 0.0 })
}

impl Photometry {
    /// Candela toward (C, γ) in degrees: linear in γ and in C; 0 outside the γ range.
    pub fn candela(&self, c_deg: f64, gamma_deg: f64) -> f64 {
        let (g0, g1) = (self.gamma[0], *self.gamma.last().expect("at least one γ angle"));
        if !(g0..=g1).contains(&gamma_deg) {
            return 0.0;
        }
        let (j, fg) = locate(&self.gamma, gamma_deg);
        let row = |i: usize| {
            let r = &self.candela[i];
            if j + 1 < r.len() { r[j] * (1.0 - fg) + r[j + 1] * fg } else { r[j] }
        };
        if self.c.len() == 1 {
            return row(0);
        }
        let (i, fc) = locate(&self.c, c_deg.rem_euclid(360.0));
        if i + 1 < self.c.len() { row(i) * (1.0 - fc) + row(i + 1) * fc } else { row(i) }
    }

    /// The greatest candela value of the table.
    pub fn peak(&self) -> f64 {
        self.candela.iter().flatten().fold(0.0, |m, &v| m.max(v))
    }

    /// Luminous flux in lumens: ∫ candela dω over the sphere, of the interpolated distribution.
    ///
    /// Integrated exactly in γ for each C: between two table angles the candela is linear in γ,
    /// so ∫ (a + b·γ) sin γ dγ has a closed form; in C the interpolation is linear too, so the
    /// integral over C of each γ-integral is the trapezoid rule over the C planes (exact).
    pub fn flux_lm(&self) -> f64 {
        let g: Vec<f64> = self.gamma.iter().map(|d| d.to_radians()).collect();
        // ∫ from g[j] to g[j+1] of the linear interpolant of (v0, v1) times sin γ.
        let segment = |j: usize, v0: f64, v1: f64| {
            let (a, b) = (g[j], g[j + 1]);
            let h = b - a;
            // ∫ sin = cos a − cos b; ∫ (γ − a)/h · sin γ = [sin γ − (γ − a) cos γ]/h from a to b.
            let m1 = ((b.sin() - a.sin()) - h * b.cos()) / h;
            let m0 = a.cos() - b.cos();
            v0 * (m0 - m1) + v1 * m1
        };
        let plane = |row: &[f64]| -> f64 { (0..g.len().saturating_sub(1)).map(|j| segment(j, row[j], row[j + 1])).sum() };
        if self.c.len() == 1 {
            return 2.0 * std::f64::consts::PI * plane(&self.candela[0]);
        }
        let mut total = 0.0;
        for i in 0..self.c.len() - 1 {
            let dc = (self.c[i + 1] - self.c[i]).to_radians();
            total += 0.5 * dc * (plane(&self.candela[i]) + plane(&self.candela[i + 1]));
        }
        total
    }
}

/// A profile placed in the scene: the photometry and its frame.
#[derive(Clone, Debug)]
pub struct Profile {
    /// The candela distribution.
    pub photometry: Photometry,
    /// Unit nadir n (γ = 0).
    pub nadir: Vec3,
    /// Unit direction of the C = 0° half-plane, perpendicular to n.
    pub c0: Vec3,
    /// c0 × n, the C = 90° half-plane.
    pub c90: Vec3,
    /// [`Photometry::flux_lm`], computed once (light selection and reports use it).
    pub flux_lm: f64,
}

impl Profile {
    /// Places `photometry` with nadir `direction` and C = 0° toward `c0` (made perpendicular to
    /// the nadir; the default [1, 0, 0], or [0, 0, 1] when the nadir is parallel to x). `None`
    /// when `direction` is zero or `c0` is parallel to it.
    pub fn new(photometry: Photometry, direction: Vec3, c0: Option<Vec3>) -> Option<Profile> {
        if direction.length_squared() == 0.0 || !direction.length_squared().is_finite() {
            return None;
        }
        let n = direction.normalize();
        let c0 = c0.unwrap_or_else(|| if n.x.abs() > 1.0 - 1e-6 { vec3(0.0, 0.0, 1.0) } else { vec3(1.0, 0.0, 0.0) });
        let perp = c0 - n * c0.dot(n);
        if perp.length_squared() < 1e-12 * c0.length_squared().max(f32::MIN_POSITIVE) {
            return None;
        }
        let c0 = perp.normalize();
        let flux_lm = photometry.flux_lm();
        Some(Profile { photometry, nadir: n, c0, c90: c0.cross(n), flux_lm })
    }

    /// The (C, γ) angles in degrees of unit direction `w` leaving the light.
    pub fn angles(&self, w: Vec3) -> (f64, f64) {
        let gamma = (w.dot(self.nadir).clamp(-1.0, 1.0) as f64).acos().to_degrees();
        let c = (w.dot(self.c90) as f64).atan2(w.dot(self.c0) as f64).to_degrees();
        (c.rem_euclid(360.0), gamma)
    }

    /// Candela toward unit direction `w` leaving the light.
    #[inline]
    pub fn candela(&self, w: Vec3) -> f32 {
        let (c, gamma) = self.angles(w);
        self.photometry.candela(c, gamma) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;


    /// I(C, γ) = 100 + C (degrees) on planes every 90°, constant in γ over 0–90°.
    fn ramp() -> Photometry {
        let c = vec![0.0, 90.0, 180.0, 270.0, 360.0];
        Photometry { candela: c.iter().map(|&c| vec![100.0 + c; 3]).collect(), c, gamma: vec![0.0, 45.0, 90.0] }
    }

    #[test]
    fn the_frame_follows_the_contract() {
        // Nadir −y, c0 = x: C = 90° is c0 × n = x × (−y) = −z.
        let p = Profile::new(ramp(), vec3(0.0, -1.0, 0.0), None).unwrap();
        assert_eq!(p.c90, vec3(0.0, 0.0, -1.0));
        let at = |c: f32, g: f32| {
            let (c, g) = (c.to_radians(), g.to_radians());
            p.nadir * g.cos() + (p.c0 * c.cos() + p.c90 * c.sin()) * g.sin()
        };
        for (c, g) in [(0.0, 30.0), (45.0, 60.0), (135.0, 10.0), (200.0, 80.0), (300.0, 45.0)] {
            let (cc, gg) = p.angles(at(c, g));
            assert!((cc - c as f64).abs() < 1e-3 && (gg - g as f64).abs() < 1e-3, "({c}, {g}) read back as ({cc}, {gg})");
            assert!((p.candela(at(c, g)) - (100.0 + c)).abs() < 1e-2, "C {c}: {}", p.candela(at(c, g)));
        }
        // Above the horizon (γ > 90°) nothing.
        assert_eq!(p.candela(vec3(0.0, 1.0, 0.0)), 0.0);
        // A nadir along x takes c0 = z by default; a c0 along the nadir is refused.
        assert_eq!(Profile::new(ramp(), vec3(2.0, 0.0, 0.0), None).unwrap().c0, vec3(0.0, 0.0, 1.0));
        assert!(Profile::new(ramp(), vec3(0.0, 1.0, 0.0), Some(vec3(0.0, -3.0, 0.0))).is_none());
        // c0 is made perpendicular to the nadir.
        let tilted = Profile::new(ramp(), vec3(0.0, -1.0, 0.0), Some(vec3(1.0, 1.0, 0.0))).unwrap();
        assert!((tilted.c0 - vec3(1.0, 0.0, 0.0)).length() < 1e-6);
    }

    /// The exact flux against a brute-force midpoint quadrature of the interpolated distribution.
    #[test]
    fn flux_is_the_integral_of_the_interpolant() {
        let c = vec![0.0, 30.0, 120.0, 360.0];
        let gamma = vec![0.0, 10.0, 35.0, 90.0, 140.0];
        let candela: Vec<Vec<f64>> = c.iter().enumerate().map(|(i, _)| gamma.iter().enumerate().map(|(j, _)| ((i * 7 + j * 3) % 5) as f64 * 100.0).collect()).collect();
        let p = Photometry { c, gamma, candela };
        // 0.1° cells in γ: the table angles (and the step to 0 past 140°) fall on cell edges.
        let (ng, nc) = (1800usize, 1000usize);
        let (dg, dc) = (std::f64::consts::PI / ng as f64, 2.0 * std::f64::consts::PI / nc as f64);
        let mut brute = 0.0;
        for a in 0..ng {
            let g = (a as f64 + 0.5) * dg;
            for b in 0..nc {
                brute += p.candela(((b as f64 + 0.5) * dc).to_degrees(), g.to_degrees()) * g.sin() * dg * dc;
            }
        }
        let exact = p.flux_lm();
        assert!((exact / brute - 1.0).abs() < 2e-4, "exact {exact}, quadrature {brute}");
        // Isotropic: 4π·I; a cosine lobe over the lower hemisphere, sampled every degree: π·I0
        // up to the interpolation error of cos between samples (< 1e-4 relative).
        let iso = Photometry { c: vec![0.0], gamma: vec![0.0, 180.0], candela: vec![vec![10.0, 10.0]] };
        assert!((iso.flux_lm() / (40.0 * std::f64::consts::PI) - 1.0).abs() < 1e-12);
        let gamma: Vec<f64> = (0..=90).map(f64::from).collect();
        let cos = Photometry { c: vec![0.0], candela: vec![gamma.iter().map(|g| g.to_radians().cos()).collect()], gamma };
        assert!((cos.flux_lm() / std::f64::consts::PI - 1.0).abs() < 1e-4, "{}", cos.flux_lm());
    }
}
