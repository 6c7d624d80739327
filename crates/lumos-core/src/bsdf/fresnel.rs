//! Fresnel reflectance of a smooth dielectric boundary (exact, unpolarized) and Snell refraction.
//!
//! Directions point away from the surface (`wi` toward where light comes from); `n` is the unit
//! normal on the side of `wi`; `eta` = η_t / η_i, the ratio of the index on the far side to the
//! index on `wi`'s side. PBR book 3rd ed. §8.2.1 (FrDielectric) and §8.2.3 (Refract).

use crate::math::Vec3;

/// Unpolarized Fresnel reflectance for cos θ_i ≥ 0 on the incident side; 1 under total internal reflection.
///   r_s = (cos θ_i − η cos θ_t) / (cos θ_i + η cos θ_t),  r_p = (η cos θ_i − cos θ_t) / (η cos θ_i + cos θ_t),
///   F = (r_s² + r_p²) / 2, with sin θ_t = sin θ_i / η.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The refracted direction of `wi` through a boundary with normal `n` (on `wi`'s side) and
/// relative index `eta`; `None` under total internal reflection.
pub fn refract(wi: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = wi.dot(n);
    let sin2_t = (1.0 - cos_i * cos_i).max(0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(-wi / eta + n * (cos_i / eta - cos_t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vec3;

    /// The textbook form with explicit indices, as an independent reference.
    fn reference(theta_i: f64, n1: f64, n2: f64) -> f64 {
        let sin_t = n1 / n2 * theta_i.sin();
        if sin_t >= 1.0 {
            return 1.0;
        }
        let (ci, ct) = (theta_i.cos(), sin_t.asin().cos());
        let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
        let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
        (rs * rs + rp * rp) / 2.0
    }

    #[test]
    fn normal_incidence_glass_reflects_four_percent() {
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        assert!((fresnel_dielectric(1.0, 1.0 / 1.5) - 0.04).abs() < 1e-6, "the same from inside");
    }

    #[test]
    fn fresnel_curve_matches_the_formula_both_ways() {
        for n in [1.33f64, 1.5] {
            for deg in (0..90).step_by(5) {
                let t = (deg as f64).to_radians();
                let out_in = fresnel_dielectric(t.cos() as f32, n as f32) as f64;
                let in_out = fresnel_dielectric(t.cos() as f32, (1.0 / n) as f32) as f64;
                assert!((out_in - reference(t, 1.0, n)).abs() < 1e-5, "n={n} {deg}° entering");
                assert!((in_out - reference(t, n, 1.0)).abs() < 1e-5, "n={n} {deg}° leaving");
            }
        }
        // Brewster's angle: r_p vanishes, F = r_s²/2.
        let tb = 1.5f64.atan();
        let rs = reference(tb, 1.0, 1.5) * 2.0;
        assert!((fresnel_dielectric(tb.cos() as f32, 1.5) as f64 - rs / 2.0).abs() < 1e-5);
    }

    #[test]
    fn total_internal_reflection_past_the_critical_angle() {
        for n in [1.33f32, 1.5] {
            let critical = (1.0 / n).asin();
            let just_below = (critical - 1e-3).cos();
            let just_above = (critical + 1e-3).cos();
            assert!(fresnel_dielectric(just_below, 1.0 / n) < 1.0);
            assert_eq!(fresnel_dielectric(just_above, 1.0 / n), 1.0);
            let w = vec3((critical + 1e-3).sin(), 0.0, (critical + 1e-3).cos());
            assert!(refract(w, vec3(0.0, 0.0, 1.0), 1.0 / n).is_none());
            let w = vec3((critical - 1e-3).sin(), 0.0, (critical - 1e-3).cos());
            assert!(refract(w, vec3(0.0, 0.0, 1.0), 1.0 / n).is_some());
        }
    }

    #[test]
    fn refraction_obeys_snell() {
        let n = vec3(0.0, 0.0, 1.0);
        let ti = 40f32.to_radians();
        let wi = vec3(ti.sin(), 0.0, ti.cos());
        let wt = refract(wi, n, 1.5).unwrap();
        assert!((wt.length() - 1.0).abs() < 1e-6);
        assert!(wt.z < 0.0 && wt.x < 0.0, "goes through, on the other side of the normal");
        assert!((wt.x.abs() * 1.5 - ti.sin()).abs() < 1e-6, "sin θ_t = sin θ_i / η");
    }
}
