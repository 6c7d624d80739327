//! Disc: `{"shape": "disc", "center": [0, 2, 0], "normal": [0, -1, 0], "radius": 0.5}`.
//!
//! Texture coordinates are polar: (r / radius, φ / 2π). The hit point is projected back onto
//! the plane and given an error bound (PBR book 3rd ed. §3.9); sampling is uniform by area
//! through the concentric map.

use super::{AreaSample, SurfaceGeometry};
use crate::accel::Aabb;
use crate::math::{gamma, Frame, Ray, Vec3, PI};
use crate::sampling::square_to_disc_concentric;

/// A disc in world space.
#[derive(Clone, Copy, Debug)]
pub struct Disc {
    /// Centre.
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: f32,
    frame: Frame,
}

impl Disc {
    /// A disc; `normal` need not be unit length. `None` for a zero normal or radius.
    pub fn new(center: Vec3, normal: Vec3, radius: f32) -> Option<Disc> {
        let len = normal.length();
        (len > 0.0 && len.is_finite() && radius > 0.0).then(|| Disc { center, radius, frame: Frame::from_normal(normal / len) })
    }

    /// The disc's frame: `n` its normal, `s` and `t` the axes its texture angle is measured in
    /// (φ = atan2(t·q, s·q) for q the offset from the centre).
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// Unit normal.
    pub fn normal(&self) -> Vec3 {
        self.frame.n
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        PI * self.radius * self.radius
    }

    /// Bounds (tight per axis: the disc's extent along axis a is r·sqrt(1 − n_a²)).
    pub fn bounds(&self) -> Aabb {
        let n = self.frame.n;
        let e = disc_extent(n) * self.radius;
        Aabb { min: self.center - e, max: self.center + e }
    }

    /// Nearest hit in (0, t_max).
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        let n = self.frame.n;
        let denom = n.dot(ray.d);
        if denom == 0.0 {
            return None;
        }
        let t = n.dot(self.center - ray.o) / denom;
        if !(t > 0.0 && t < ray.t_max) {
            return None;
        }
        ((ray.at(t) - self.center).length_squared() <= self.radius * self.radius).then_some(t)
    }

    /// Surface geometry at the hit `ray(t)`.
    pub fn geometry(&self, ray: &Ray, t: f32) -> SurfaceGeometry {
        self.geometry_at(ray.at(t))
    }

    fn geometry_at(&self, p: Vec3) -> SurfaceGeometry {
        let n = self.frame.n;
        let mut q = p - self.center;
        q -= n * q.dot(n);
        let p = self.center + q;
        let p_error = (self.center.abs() + q.abs()) * gamma(5);
        let local = self.frame.to_local(q);
        let mut phi = local.y.atan2(local.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        // p = c + u·R·(cos φ s + sin φ t) with φ = 2πv: ∂p/∂u = R·q/|q|, ∂p/∂v = 2π·(n × q).
        let r = q.length();
        let dpdu = if r > 0.0 { q * (self.radius / r) } else { Vec3::ZERO };
        let dpdv = n.cross(q) * (2.0 * PI);
        SurfaceGeometry { p, p_error, ng: n, ns: n, uv: [(r / self.radius).min(1.0), phi / (2.0 * PI)], dpdu, dpdv }
    }

    /// A point sampled uniformly by area.
    pub fn sample_area(&self, u: [f32; 2]) -> AreaSample {
        let [x, y] = square_to_disc_concentric(u);
        let p = self.center + self.frame.s * (x * self.radius) + self.frame.t * (y * self.radius);
        AreaSample { geometry: self.geometry_at(p), pdf_area: 1.0 / self.area() }
    }
}

/// Half-extent of a unit disc with normal `n` along each axis: sqrt(1 − n_a²).
fn disc_extent(n: Vec3) -> Vec3 {
    let f = |a: f32| (1.0 - a * a).max(0.0).sqrt();
    crate::math::vec3(f(n.x), f(n.y), f(n.z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{offset_ray_origin, vec3};
    use crate::sampler::Sampler;
    use crate::sampling::square_to_uniform_sphere;

    #[test]
    fn position_derivatives_match_finite_differences() {
        let d = Disc::new(vec3(1.0, 2.0, 3.0), vec3(0.3, -1.0, 0.2), 1.5).unwrap();
        let at = |u: f32, v: f32| {
            let phi = 2.0 * PI * v;
            d.center + (d.frame.s * phi.cos() + d.frame.t * phi.sin()) * (u * d.radius)
        };
        let h = 1e-3;
        for (u, v) in [(0.2, 0.1), (0.5, 0.45), (0.8, 0.9)] {
            let g = d.geometry_at(at(u, v));
            assert!((g.uv[0] - u).abs() < 1e-4 && (g.uv[1] - v).abs() < 1e-4, "{:?}", g.uv);
            let du = (at(u + h, v) - at(u - h, v)) / (2.0 * h);
            let dv = (at(u, v + h) - at(u, v - h)) / (2.0 * h);
            assert!((g.dpdu - du).length() < 1e-2 * du.length(), "{:?} vs {du:?}", g.dpdu);
            assert!((g.dpdv - dv).length() < 1e-2 * dv.length(), "{:?} vs {dv:?}", g.dpdv);
            assert!(g.dpdu.cross(g.dpdv).dot(g.ng) > 0.0);
        }
    }

    #[test]
    fn hits_inside_radius_only() {
        let d = Disc::new(vec3(0.0, 2.0, 0.0), vec3(0.0, -3.0, 0.0), 0.5).unwrap();
        let t = d.intersect(&Ray::new(vec3(0.3, 0.0, 0.3), vec3(0.0, 1.0, 0.0))).unwrap();
        assert_eq!(t, 2.0);
        assert!(d.intersect(&Ray::new(vec3(0.4, 0.0, 0.4), vec3(0.0, 1.0, 0.0))).is_none());
        let b = d.bounds();
        assert!((b.max.x - 0.5).abs() < 1e-6 && (b.max.y - 2.0).abs() < 1e-6);
    }

    #[test]
    fn samples_lie_on_the_disc_and_spawned_rays_escape() {
        let d = Disc::new(vec3(10.0, 20.0, -30.0), vec3(1.0, 2.0, 3.0), 2.0).unwrap();
        let mut s = Sampler::new(2, 0, 0, 0, 1);
        for _ in 0..20_000 {
            let g = d.sample_area(s.next_2d()).geometry;
            assert!((g.p - d.center).length() <= 2.0 + 1e-4);
            let w = square_to_uniform_sphere(s.next_2d());
            assert!(d.intersect(&Ray::new(offset_ray_origin(g.p, g.p_error, g.ng, w), w)).is_none());
        }
    }
}
