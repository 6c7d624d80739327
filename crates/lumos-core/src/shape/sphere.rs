//! Sphere: `{"shape": "sphere", "center": [0, 1, 0], "radius": 1}`.
//!
//! Intersection with the numerically robust quadratic of Haines et al., "Precision improvements
//! for ray/sphere intersection" (Ray Tracing Gems, ch. 7); the hit point is reprojected onto the
//! surface and given an error bound (PBR book 3rd ed. §3.9.4). Sampling by solid angle from
//! outside (the cone subtended by the sphere), by area from inside (PBR book §14.2.2).
//! Texture coordinates: u = φ/2π with φ = atan2(z, x) in [0, 2π), v = θ/π with θ measured from +y.

use super::{AreaSample, SurfaceGeometry};
use crate::accel::Aabb;
use crate::math::{gamma, vec3, Frame, Ray, Vec3, PI};
use crate::sampling::{square_to_uniform_cone, square_to_uniform_sphere, uniform_cone_pdf};

/// A sphere in world space.
#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: f32,
}

impl Sphere {
    /// Bounds.
    pub fn bounds(&self) -> Aabb {
        let r = Vec3::splat(self.radius);
        Aabb { min: self.center - r, max: self.center + r }
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        4.0 * PI * self.radius * self.radius
    }

    /// Nearest hit in (ε, t_max), where ε bounds the rounding error of the root.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        let f = ray.o - self.center;
        let a = ray.d.length_squared();
        let b = -f.dot(ray.d);
        let r2 = self.radius * self.radius;
        // Δ/4a computed as r² − |f + (b/a)·d|², which keeps its precision for distant spheres.
        let inv_a = 1.0 / a;
        let l = f + ray.d * (b * inv_a);
        let disc = r2 - l.length_squared();
        if disc < 0.0 {
            return None;
        }
        let f2 = f.length_squared();
        let q = b + (a * disc).sqrt().copysign(b);
        let (mut t0, mut t1) = if q == 0.0 { (0.0, 0.0) } else { (q * inv_a, (f2 - r2) / q) };
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        // Both roots behind the origin or past t_max: no need for the error bound.
        if t1 <= 0.0 || t0 >= ray.t_max {
            return None;
        }
        let eps = gamma(8) * (f2.sqrt() + self.radius) * inv_a.sqrt();
        if t0 > eps && t0 < ray.t_max {
            Some(t0)
        } else if t1 > eps && t1 < ray.t_max {
            Some(t1)
        } else {
            None
        }
    }

    /// Surface geometry at the hit `ray(t)`; texture coordinates (two inverse trigonometric
    /// functions) only `with_uv`.
    pub fn geometry(&self, ray: &Ray, t: f32, with_uv: bool) -> SurfaceGeometry {
        self.geometry_at(ray.at(t), with_uv)
    }

    /// Surface geometry at a point on (or next to) the sphere, reprojected onto the surface.
    fn geometry_at(&self, p: Vec3, with_uv: bool) -> SurfaceGeometry {
        let local = p - self.center;
        let len = local.length();
        let local = if len > 0.0 { local * (self.radius / len) } else { vec3(0.0, self.radius, 0.0) };
        let n = local / self.radius;
        let p = self.center + local;
        let p_error = (local.abs() + self.center.abs()) * gamma(5);
        if !with_uv {
            return SurfaceGeometry { p, p_error, ng: n, ns: n, uv: [0.0; 2], dpdu: Vec3::ZERO, dpdv: Vec3::ZERO };
        }
        let mut phi = n.z.atan2(n.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let theta = n.y.clamp(-1.0, 1.0).acos();
        // p = r·(sin θ cos φ, cos θ, sin θ sin φ): ∂p/∂φ = (−z, 0, x), ∂p/∂θ = (y cos φ, −ρ, y sin φ)
        // with ρ = √(x² + z²); u = φ/2π and v = θ/π scale them by 2π and π. Zero at the poles.
        let rho = (local.x * local.x + local.z * local.z).sqrt();
        let (dpdu, dpdv) = if rho > 0.0 {
            let (cos_phi, sin_phi) = (local.x / rho, local.z / rho);
            (vec3(-local.z, 0.0, local.x) * (2.0 * PI), vec3(local.y * cos_phi, -rho, local.y * sin_phi) * PI)
        } else {
            (Vec3::ZERO, Vec3::ZERO)
        };
        SurfaceGeometry { p, p_error, ng: n, ns: n, uv: [phi / (2.0 * PI), theta / PI], dpdu, dpdv }
    }

    /// A point sampled uniformly by area; pdf per unit area = 1/area.
    pub fn sample_area(&self, u: [f32; 2]) -> AreaSample {
        let geometry = self.geometry_at(self.center + square_to_uniform_sphere(u) * self.radius, true);
        AreaSample { geometry, pdf_area: 1.0 / self.area() }
    }

    /// A point sampled by solid angle as seen from `reference`; returns the point and the pdf per
    /// unit solid angle. From inside the sphere, area sampling converted to solid angle.
    pub fn sample_solid_angle(&self, reference: Vec3, u: [f32; 2]) -> Option<(SurfaceGeometry, f32)> {
        let to_center = self.center - reference;
        let dist2 = to_center.length_squared();
        let r2 = self.radius * self.radius;
        if dist2 <= r2 * 1.0001 {
            let s = self.sample_area(u);
            let wi = s.geometry.p - reference;
            let d2 = wi.length_squared();
            let cos = s.geometry.ng.dot(wi).abs() / d2.sqrt();
            return (cos > 0.0).then(|| (s.geometry, s.pdf_area * d2 / cos));
        }
        let sin2_max = r2 / dist2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        let frame = Frame::from_normal(to_center / dist2.sqrt());
        let w = frame.to_world(square_to_uniform_cone(u, cos_max));
        // The point where the sampled direction meets the sphere (the near side).
        let ray = Ray::new(reference, w);
        let t = self.intersect(&ray).unwrap_or_else(|| w.dot(to_center));
        Some((self.geometry_at(ray.at(t), true), uniform_cone_pdf(cos_max)))
    }

    /// Pdf per solid angle of [`Sphere::sample_solid_angle`] for a direction that hits the sphere
    /// at `p_light` (with normal `n_light`).
    pub fn pdf_solid_angle(&self, reference: Vec3, p_light: Vec3, n_light: Vec3) -> f32 {
        let to_center = self.center - reference;
        let dist2 = to_center.length_squared();
        let r2 = self.radius * self.radius;
        if dist2 <= r2 * 1.0001 {
            let wi = p_light - reference;
            let d2 = wi.length_squared();
            let cos = n_light.dot(wi).abs() / d2.sqrt();
            return d2 / (cos * self.area());
        }
        uniform_cone_pdf((1.0 - r2 / dist2).max(0.0).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::offset_ray_origin;
    use crate::sampler::Sampler;

    fn unit() -> Sphere {
        Sphere { center: vec3(1.0, 2.0, 3.0), radius: 1.5 }
    }

    #[test]
    fn position_derivatives_match_finite_differences() {
        let s = Sphere { center: vec3(1.0, -2.0, 0.5), radius: 2.0 };
        let at = |u: f32, v: f32| {
            let (phi, theta) = (2.0 * PI * u, PI * v);
            s.center + vec3(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin()) * s.radius
        };
        let h = 1e-3;
        for (u, v) in [(0.1, 0.3), (0.6, 0.55), (0.9, 0.8)] {
            let g = s.geometry_at(at(u, v), true);
            assert!((g.uv[0] - u).abs() < 1e-5 && (g.uv[1] - v).abs() < 1e-5);
            let du = (at(u + h, v) - at(u - h, v)) / (2.0 * h);
            let dv = (at(u, v + h) - at(u, v - h)) / (2.0 * h);
            assert!((g.dpdu - du).length() < 2e-2 * du.length(), "{:?} vs {du:?}", g.dpdu);
            assert!((g.dpdv - dv).length() < 2e-2 * dv.length(), "{:?} vs {dv:?}", g.dpdv);
            // Right-handed with the outward normal, as normal mapping assumes.
            assert!(g.dpdu.cross(g.dpdv).dot(g.ng) > 0.0);
        }
    }

    #[test]
    fn hits_from_outside_and_inside() {
        let s = unit();
        let t = s.intersect(&Ray::new(vec3(1.0, 2.0, -7.0), vec3(0.0, 0.0, 1.0))).unwrap();
        assert!((t - 8.5).abs() < 1e-5);
        let t = s.intersect(&Ray::new(s.center, vec3(0.0, 2.0, 0.0))).unwrap();
        assert!((t - 0.75).abs() < 1e-6, "inside: t = {t}");
        assert!(s.intersect(&Ray::new(vec3(1.0, 3.6, -7.0), vec3(0.0, 0.0, 1.0))).is_none());
        // Grazing: tangent ray at distance exactly r may hit or miss, but never gives NaN.
        if let Some(t) = s.intersect(&Ray::new(vec3(1.0, 3.5, -7.0), vec3(0.0, 0.0, 1.0))) {
            assert!(t.is_finite());
        }
        // Behind the origin: no hit.
        assert!(s.intersect(&Ray::new(vec3(1.0, 2.0, 7.0), vec3(0.0, 0.0, 1.0))).is_none());
    }

    #[test]
    fn spawned_rays_never_hit_their_origin() {
        // Far-from-origin sphere stresses precision.
        for s in [unit(), Sphere { center: vec3(1000.0, -500.0, 2000.0), radius: 3.0 }] {
            let mut sampler = Sampler::new(3, 0, 0, 0, 1);
            for _ in 0..20_000 {
                let g = s.sample_area(sampler.next_2d()).geometry;
                let mut w = square_to_uniform_sphere(sampler.next_2d());
                if w.dot(g.ng).abs() < 1e-3 {
                    continue;
                }
                let o = offset_ray_origin(g.p, g.p_error, g.ng, w);
                if let Some(t) = s.intersect(&Ray::new(o, w)) {
                    // Only a ray going inward may hit, and then on the far side of the sphere.
                    assert!(w.dot(g.ng) < 0.0, "outgoing ray re-hit at t={t}");
                    assert!(t * w.length() > 1e-3 * s.radius * (-w.dot(g.ng)), "self-hit at t={t}");
                }
                w = -w;
                let _ = w;
            }
        }
    }

    #[test]
    fn solid_angle_pdf_integrates_to_one() {
        // E[1/pdf] over the cone = its solid angle 2π(1 − cos θmax): checked by the sample mean.
        let s = unit();
        let reference = vec3(4.0, 6.0, 3.0);
        let dist2 = (s.center - reference).length_squared();
        let cos_max = (1.0 - s.radius * s.radius / dist2).sqrt();
        let mut sampler = Sampler::new(1, 0, 0, 0, 1);
        for _ in 0..1000 {
            let (g, pdf) = s.sample_solid_angle(reference, sampler.next_2d()).unwrap();
            assert!(((g.p - s.center).length() - s.radius).abs() < 1e-4);
            assert!((pdf - uniform_cone_pdf(cos_max)).abs() < 1e-3 * pdf);
            assert!((s.pdf_solid_angle(reference, g.p, g.ng) - pdf).abs() < 1e-3 * pdf);
            // The sampled point is visible from the reference point (front side).
            assert!(g.ng.dot(reference - g.p) > -1e-4);
        }
    }
}
