//! Punctual lights: directional, point and spot, with the classic intensity I_L.
//!
//! `{"type": "spot", "position": [0,4,0], "direction": [0,-1,0], "cutoff": 30, "falloff_start": 20}`
//! A light of intensity I delivers irradiance π·I at normal incidence (docs/scene-format.md, "Units"), so a
//! white Lambertian surface facing it shows radiance I (directional) or I/d² (point).
//! Spot factor at angle α from the axis: 0 outside the cutoff, else
//! smoothstep(cos cutoff, cos falloff_start, cos α) · (cos α)^exponent.

use std::sync::Arc;

use super::goniometric::Profile;
use crate::math::Vec3;
use crate::spectrum::{Sampled, Spectral, Wavelengths};

/// A light travelling in one direction from infinitely far away.
#[derive(Clone, Debug)]
pub struct Directional {
    /// Unit direction toward the light (the opposite of the way it travels).
    pub to_light: Vec3,
    /// Intensity I_L.
    pub intensity: Spectral,
}

/// A point light, optionally a spot.
#[derive(Clone, Debug)]
pub struct Point {
    /// Position.
    pub position: Vec3,
    /// Intensity I_L.
    pub intensity: Spectral,
    /// (kc, kl, kq): the intensity is divided by kc + kl·d + kq·d².
    pub attenuation: [f32; 3],
    /// The cone of a spot light, if any.
    pub spot: Option<Spot>,
    /// A distance beyond which the light is zero, reached smoothly: the intensity is also
    /// multiplied by clamp(1 − (d/range)⁴, 0, 1)² (glTF's `KHR_lights_punctual` window; a lumos
    /// extension, docs/gltf.md). `None`: no limit.
    pub range: Option<f32>,
    /// A measured goniometric profile (the `photometric` light): the intensity is also multiplied
    /// by the profile's candela toward each direction.
    pub profile: Option<Arc<Profile>>,
}

/// glTF's range window clamp(1 − (d/r)⁴, 0, 1)².
#[inline]
pub fn range_window(d: f32, range: f32) -> f32 {
    let x = d / range;
    let x2 = x * x;
    let w = (1.0 - x2 * x2).clamp(0.0, 1.0);
    w * w
}

/// The cone of a spot light.
#[derive(Clone, Copy, Debug)]
pub struct Spot {
    /// Unit axis, the way the light shines.
    pub axis: Vec3,
    /// cos of the outer half-angle.
    pub cos_cutoff: f32,
    /// cos of the inner half-angle (≥ cos_cutoff).
    pub cos_falloff_start: f32,
    /// Exponent of the (cos α)^e factor.
    pub exponent: f32,
}

/// Hermite smoothstep; a step at `e0` when the edges coincide.
#[inline]
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    if e1 <= e0 {
        return if x >= e0 { 1.0 } else { 0.0 };
    }
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl Spot {
    /// The spot factor for a unit direction `w` leaving the light.
    #[inline]
    pub fn factor(&self, w: Vec3) -> f32 {
        let cos_a = self.axis.dot(w);
        if cos_a < self.cos_cutoff {
            return 0.0;
        }
        let edge = smoothstep(self.cos_cutoff, self.cos_falloff_start, cos_a);
        if self.exponent == 0.0 { edge } else { edge * cos_a.max(0.0).powf(self.exponent) }
    }
}

impl Point {
    /// The unit direction from `p` to the light and the intensity arriving at `p`; `None` at the
    /// light's own position.
    #[inline(always)]
    pub fn arriving(&self, p: Vec3, w: &Wavelengths) -> Option<(Vec3, Sampled)> {
        let to = self.position - p;
        let dist = to.length();
        (dist > 0.0).then(|| {
            let wi = to / dist;
            (wi, self.intensity_at(dist, -wi, w))
        })
    }

    /// Intensity arriving at distance `d` in unit direction `w` from the light.
    #[inline(always)]
    pub fn intensity_at(&self, d: f32, dir: Vec3, w: &Wavelengths) -> Sampled {
        // A plain point light (no cone, profile or range, 1/d²): the general expression's
        // factors are then exactly 1, 1 and d², so this is its value bit for bit.
        let plain = self.spot.is_none() && self.profile.is_none() && self.range.is_none() && self.attenuation == [0.0, 0.0, 1.0];
        if plain && d.is_finite() && !crate::perturb::is(crate::perturb::Perturbation::InverseDistance) {
            return self.intensity.emission(w) * (1.0 / (d * d));
        }
        self.intensity_general(d, dir, w)
    }

    /// [`Point::intensity_at`] of any point light.
    #[inline(never)]
    fn intensity_general(&self, d: f32, dir: Vec3, w: &Wavelengths) -> Sampled {
        let (window, polynomial) = self.falloff(d);
        self.intensity.emission(w) * (self.angular(dir) * window / polynomial)
    }

    /// The factors of distance alone at distance `d`: the range window and the attenuation
    /// polynomial kc + kl·d + kq·d² it divides (d² by default).
    #[inline]
    pub fn falloff(&self, d: f32) -> (f32, f32) {
        let [kc, kl, kq] = self.attenuation;
        let d2 = if crate::perturb::is(crate::perturb::Perturbation::InverseDistance) { d } else { d * d };
        (self.range.map_or(1.0, |r| range_window(d, r)), kc + kl * d + kq * d2)
    }

    /// The factor of direction alone on the intensity toward unit `dir`: the spot factor times
    /// the profile's candela (1 for a plain point light).
    #[inline]
    pub fn angular(&self, dir: Vec3) -> f32 {
        let spot = self.spot.map_or(1.0, |s| s.factor(dir));
        spot * self.profile.as_ref().map_or(1.0, |p| p.candela(dir))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Color;
    use crate::math::vec3;

    #[test]
    fn spot_factor_follows_its_formula_across_the_cone() {
        let s = Spot { axis: vec3(0.0, -1.0, 0.0), cos_cutoff: 30f32.to_radians().cos(), cos_falloff_start: 20f32.to_radians().cos(), exponent: 2.0 };
        for deg in 0..40 {
            let a = (deg as f32).to_radians();
            let w = vec3(a.sin(), -a.cos(), 0.0);
            let expected = if deg > 30 {
                0.0
            } else if deg <= 20 {
                a.cos().powi(2)
            } else {
                let t = (a.cos() - s.cos_cutoff) / (s.cos_falloff_start - s.cos_cutoff);
                t * t * (3.0 - 2.0 * t) * a.cos().powi(2)
            };
            assert!((s.factor(w) - expected).abs() < 1e-5, "{deg}°: {} vs {expected}", s.factor(w));
        }
    }

    #[test]
    fn attenuation_divides() {
        let p = Point { position: Vec3::ZERO, intensity: Color::grey(8.0).into(), attenuation: [1.0, 0.5, 0.25], spot: None, range: None, profile: None };
        assert_eq!(p.intensity_at(2.0, vec3(1.0, 0.0, 0.0), &Wavelengths::RGB).0[0], 8.0 / 3.0);
    }

    /// A plain point light's short path gives the general expression's bits, from distances that
    /// underflow d² to ones that overflow it, in RGB and spectral mode.
    #[test]
    fn plain_point_lights_give_the_general_value() {
        let p = Point { position: Vec3::ZERO, intensity: Color::new(8.0, 3.0, 0.5).into(), attenuation: [0.0, 0.0, 1.0], spot: None, range: None, profile: None };
        let spectral = Wavelengths::sample(0.37);
        let w = vec3(0.0, 1.0, 0.0);
        let mut d = 1e-30f32;
        while d < 1e30 {
            for wl in [&Wavelengths::RGB, &spectral] {
                let (short, general) = (p.intensity_at(d, w, wl), p.intensity_general(d, w, wl));
                assert_eq!(short.0.map(f32::to_bits), general.0.map(f32::to_bits), "d = {d}");
            }
            d *= 1.37;
        }
        assert_eq!(p.intensity_at(2.0, w, &Wavelengths::RGB).0[0], 2.0);
    }

    /// The range window: (1 − (d/r)⁴)² inside the range (r = 2), zero from the range on.
    #[test]
    fn range_window_reaches_zero_at_the_range() {
        let p = Point { position: Vec3::ZERO, intensity: Color::grey(8.0).into(), attenuation: [0.0, 0.0, 1.0], spot: None, range: Some(2.0), profile: None };
        let w = vec3(1.0, 0.0, 0.0);
        // d = 1: 8/1² · (1 − (1/2)⁴)² = 8 · (15/16)².
        assert!((p.intensity_at(1.0, w, &Wavelengths::RGB).0[0] - 8.0 * (15.0f32 / 16.0).powi(2)).abs() < 1e-5);
        assert_eq!(p.intensity_at(2.0, w, &Wavelengths::RGB).0[0], 0.0);
        assert_eq!(p.intensity_at(3.0, w, &Wavelengths::RGB).0[0], 0.0);
        assert_eq!(Point { range: None, ..p.clone() }.intensity_at(3.0, w, &Wavelengths::RGB).0[0], 8.0 / 9.0);
    }
}
