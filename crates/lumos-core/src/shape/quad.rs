//! Parallelogram: `{"shape": "quad", "origin": [-1,0,1], "edge_u": [2,0,0], "edge_v": [0,0,-2]}`.
//!
//! The points origin + s·u + t·v for s, t in [0, 1]; normal = normalize(u × v); texture
//! coordinates (s, t). The hit point is rebuilt from (s, t) so it lies on the plane up to a
//! few ulps, and the error bound follows from that sum (PBR book 3rd ed. §3.9). ∂p/∂u = u and
//! ∂p/∂v = v.

use super::{AreaSample, SurfaceGeometry};
use crate::accel::Aabb;
use crate::math::{gamma, Ray, Vec3};

/// A parallelogram in world space.
#[derive(Clone, Copy, Debug)]
pub struct Quad {
    /// Corner at (s, t) = (0, 0).
    pub origin: Vec3,
    /// First edge.
    pub edge_u: Vec3,
    /// Second edge.
    pub edge_v: Vec3,
    normal: Vec3,
    /// With w = (u × v)/|u × v|²: s = w·(p × v) = p·(v × w) and t = w·(u × p) = p·(w × u), so
    /// the hit's (s, t) are two dot products with these precomputed vectors.
    to_s: Vec3,
    to_t: Vec3,
    area: f32,
}

impl Quad {
    /// A quad; `None` when the edges are parallel or zero.
    pub fn new(origin: Vec3, edge_u: Vec3, edge_v: Vec3) -> Option<Quad> {
        let c = edge_u.cross(edge_v);
        let area = c.length();
        (area > 0.0 && area.is_finite()).then(|| {
            let w = c / (area * area);
            Quad { origin, edge_u, edge_v, normal: c / area, to_s: edge_v.cross(w), to_t: w.cross(edge_u), area }
        })
    }

    /// Unit normal, normalize(u × v).
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// What [`Quad::intersect`] reads: the corner, the unit normal and the vectors whose dot
    /// products with the hit point give (s, t).
    pub fn lanes(&self) -> [[f32; 3]; 4] {
        [self.origin, self.normal, self.to_s, self.to_t].map(Vec3::to_array)
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        self.area
    }

    /// Bounds.
    pub fn bounds(&self) -> Aabb {
        let o = self.origin;
        Aabb::from_point(o).grow(o + self.edge_u).grow(o + self.edge_v).grow(o + self.edge_u + self.edge_v)
    }

    /// Nearest hit in (0, t_max), with the (s, t) coordinates of the hit.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<(f32, f32, f32)> {
        let denom = self.normal.dot(ray.d);
        if denom == 0.0 {
            return None;
        }
        let num = self.normal.dot(self.origin - ray.o);
        // t = num / denom is not positive (or is NaN) where they are not both positive or both
        // negative: known before the division.
        if (num > 0.0) != (denom > 0.0) || num == 0.0 {
            return None;
        }
        let t = num / denom;
        if !(t > 0.0 && t < ray.t_max) {
            return None;
        }
        let rel = ray.at(t) - self.origin;
        let (s, tt) = (rel.dot(self.to_s), rel.dot(self.to_t));
        ((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&tt)).then_some((t, s, tt))
    }

    /// Surface geometry at (s, t).
    pub fn geometry(&self, s: f32, t: f32) -> SurfaceGeometry {
        let (su, tv) = (self.edge_u * s, self.edge_v * t);
        let p = self.origin + su + tv;
        let p_error = (self.origin.abs() + su.abs() + tv.abs()) * gamma(3);
        SurfaceGeometry { p, p_error, ng: self.normal, ns: self.normal, uv: [s, t], dpdu: self.edge_u, dpdv: self.edge_v }
    }

    /// A point sampled uniformly by area.
    pub fn sample_area(&self, u: [f32; 2]) -> AreaSample {
        AreaSample { geometry: self.geometry(u[0], u[1]), pdf_area: 1.0 / self.area }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{offset_ray_origin, vec3};
    use crate::sampler::Sampler;
    use crate::sampling::square_to_uniform_sphere;

    #[test]
    fn hit_inside_miss_outside_and_parallel() {
        let q = Quad::new(vec3(-1.0, 0.0, 1.0), vec3(2.0, 0.0, 0.0), vec3(0.0, 0.0, -2.0)).unwrap();
        assert!((q.normal() - vec3(0.0, 1.0, 0.0)).length() < 1e-7);
        let (t, s, tt) = q.intersect(&Ray::new(vec3(0.5, 2.0, 0.0), vec3(0.0, -1.0, 0.0))).unwrap();
        assert_eq!((t, s, tt), (2.0, 0.75, 0.5));
        assert!(q.intersect(&Ray::new(vec3(1.5, 2.0, 0.0), vec3(0.0, -1.0, 0.0))).is_none());
        assert!(q.intersect(&Ray::new(vec3(0.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0))).is_none());
        // From below, two-sided geometry: still a hit.
        assert!(q.intersect(&Ray::new(vec3(0.0, -1.0, 0.0), vec3(0.0, 1.0, 0.0))).is_some());
        assert!(Quad::new(Vec3::ZERO, vec3(1.0, 0.0, 0.0), vec3(2.0, 0.0, 0.0)).is_none());
    }

    #[test]
    fn spawned_rays_never_rehit() {
        let q = Quad::new(vec3(100.0, -3.0, 50.0), vec3(3.0, 1.0, 0.5), vec3(-0.2, 0.3, 4.0)).unwrap();
        let mut sampler = Sampler::new(9, 0, 0, 0, 1);
        for _ in 0..20_000 {
            let g = q.sample_area(sampler.next_2d()).geometry;
            let w = square_to_uniform_sphere(sampler.next_2d());
            let o = offset_ray_origin(g.p, g.p_error, g.ng, w);
            assert!(q.intersect(&Ray::new(o, w)).is_none());
        }
    }
}
