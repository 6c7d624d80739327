//! Triangle meshes: `{"shape": "mesh", "positions": [...], "indices": [...]}` or `"file": "bunny.obj"`.
//!
//! Watertight ray/triangle intersection (Woop, Benthin & Wald 2013, as in PBR book 3rd ed.
//! §3.6.2) with its conservative test that t > 0; the hit point comes from the barycentric
//! combination with the error bound γ(7)·Σ|bᵢ·pᵢ| (§3.9.3). Shading normals are interpolated
//! when the mesh has them; texture coordinates are interpolated, or (b1, b2) without `uvs`.

use super::SurfaceGeometry;
use crate::accel::Aabb;
use crate::math::{gamma, vec3, Ray, Vec3};

/// An indexed triangle mesh in world space.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals (empty: flat shading).
    pub normals: Vec<Vec3>,
    /// Per-vertex texture coordinates (empty: barycentric).
    pub uvs: Vec<[f32; 2]>,
    /// Vertex indices, three per triangle.
    pub indices: Vec<[u32; 3]>,
}

/// Barycentric hit on one triangle.
#[derive(Clone, Copy, Debug)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// Barycentric weight of vertex 1.
    pub b1: f32,
    /// Barycentric weight of vertex 2.
    pub b2: f32,
}

impl Mesh {
    /// The three vertices of triangle `i`.
    #[inline]
    pub fn vertices(&self, i: u32) -> [Vec3; 3] {
        let [a, b, c] = self.indices[i as usize];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Bounds of triangle `i`.
    pub fn triangle_bounds(&self, i: u32) -> Aabb {
        let [a, b, c] = self.vertices(i);
        Aabb::from_point(a).grow(b).grow(c)
    }

    /// Area of triangle `i`.
    pub fn triangle_area(&self, i: u32) -> f32 {
        let [a, b, c] = self.vertices(i);
        0.5 * (b - a).cross(c - a).length()
    }

    /// Watertight intersection with triangle `i`.
    #[inline]
    pub fn intersect_triangle(&self, i: u32, ray: &Ray) -> Option<TriangleHit> {
        intersect_triangle(self.vertices(i), ray)
    }

    /// Surface geometry at barycentrics (b1, b2) of triangle `i`.
    pub fn geometry(&self, i: u32, b1: f32, b2: f32) -> SurfaceGeometry {
        let idx = self.indices[i as usize];
        let [p0, p1, p2] = self.vertices(i);
        let b0 = 1.0 - b1 - b2;
        let (q0, q1, q2) = (p0 * b0, p1 * b1, p2 * b2);
        let p = q0 + q1 + q2;
        let p_error = (q0.abs() + q1.abs() + q2.abs()) * gamma(7);
        let mut ng = (p1 - p0).cross(p2 - p0).normalize();
        let ns = if self.normals.is_empty() {
            ng
        } else {
            let [n0, n1, n2] = idx.map(|k| self.normals[k as usize]);
            let n = n0 * b0 + n1 * b1 + n2 * b2;
            let len = n.length();
            if len > 0.0 && len.is_finite() {
                // The geometric normal follows the shading normal's side (PBR book §3.6.2).
                ng = ng.face_forward(n);
                n / len
            } else {
                ng
            }
        };
        let uv = if self.uvs.is_empty() {
            [b1, b2]
        } else {
            let [u0, u1, u2] = idx.map(|k| self.uvs[k as usize]);
            [u0[0] * b0 + u1[0] * b1 + u2[0] * b2, u0[1] * b0 + u1[1] * b1 + u2[1] * b2]
        };
        SurfaceGeometry { p, p_error, ng, ns, uv }
    }
}

/// Watertight ray/triangle test; `None` on a miss or a degenerate triangle.
#[inline(always)]
pub fn intersect_triangle([p0, p1, p2]: [Vec3; 3], ray: &Ray) -> Option<TriangleHit> {
    // Translate to the ray origin, permute so the ray's largest axis is z, then shear to +z.
    let (mut p0t, mut p1t, mut p2t) = (p0 - ray.o, p1 - ray.o, p2 - ray.o);
    let kz = ray.d.abs().max_dimension();
    let kx = if kz == 2 { 0 } else { kz + 1 };
    let ky = if kx == 2 { 0 } else { kx + 1 };
    let d = ray.d.permute(kx, ky, kz);
    p0t = p0t.permute(kx, ky, kz);
    p1t = p1t.permute(kx, ky, kz);
    p2t = p2t.permute(kx, ky, kz);
    let sz = 1.0 / d.z;
    let sx = -d.x * sz;
    let sy = -d.y * sz;
    p0t.x += sx * p0t.z;
    p0t.y += sy * p0t.z;
    p1t.x += sx * p1t.z;
    p1t.y += sy * p1t.z;
    p2t.x += sx * p2t.z;
    p2t.y += sy * p2t.z;
    // Edge functions, in f64 when an f32 result is exactly zero (edge hits stay watertight).
    let mut e0 = p1t.x * p2t.y - p1t.y * p2t.x;
    let mut e1 = p2t.x * p0t.y - p2t.y * p0t.x;
    let mut e2 = p0t.x * p1t.y - p0t.y * p1t.x;
    if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
        e0 = (p1t.x as f64 * p2t.y as f64 - p1t.y as f64 * p2t.x as f64) as f32;
        e1 = (p2t.x as f64 * p0t.y as f64 - p2t.y as f64 * p0t.x as f64) as f32;
        e2 = (p0t.x as f64 * p1t.y as f64 - p0t.y as f64 * p1t.x as f64) as f32;
    }
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return None;
    }
    let det = e0 + e1 + e2;
    if det == 0.0 || det.is_nan() {
        return None;
    }
    p0t.z *= sz;
    p1t.z *= sz;
    p2t.z *= sz;
    let t_scaled = e0 * p0t.z + e1 * p1t.z + e2 * p2t.z;
    if det < 0.0 && (t_scaled >= 0.0 || t_scaled < ray.t_max * det) {
        return None;
    }
    if det > 0.0 && (t_scaled <= 0.0 || t_scaled > ray.t_max * det) {
        return None;
    }
    let inv_det = 1.0 / det;
    let (b1, b2) = (e1 * inv_det, e2 * inv_det);
    let t = t_scaled * inv_det;
    // Conservative check that t is positive despite rounding (PBR book 3rd ed. §3.9.2).
    let max_zt = vec3(p0t.z, p1t.z, p2t.z).abs().max_component();
    let delta_z = gamma(3) * max_zt;
    let max_xt = vec3(p0t.x, p1t.x, p2t.x).abs().max_component();
    let max_yt = vec3(p0t.y, p1t.y, p2t.y).abs().max_component();
    let delta_x = gamma(5) * (max_xt + max_zt);
    let delta_y = gamma(5) * (max_yt + max_zt);
    let delta_e = 2.0 * (gamma(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = vec3(e0, e1, e2).abs().max_component();
    let delta_t = 3.0 * (gamma(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs();
    (t > delta_t).then_some(TriangleHit { t, b1, b2 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::offset_ray_origin;
    use crate::sampler::Sampler;
    use crate::sampling::{square_to_triangle, square_to_uniform_sphere};

    #[test]
    fn hit_barycentrics_and_miss() {
        let tri = [vec3(0.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0)];
        let h = intersect_triangle(tri, &Ray::new(vec3(0.25, 0.5, 1.0), vec3(0.0, 0.0, -1.0))).unwrap();
        assert!((h.t - 1.0).abs() < 1e-6 && (h.b1 - 0.25).abs() < 1e-6 && (h.b2 - 0.5).abs() < 1e-6);
        assert!(intersect_triangle(tri, &Ray::new(vec3(0.75, 0.5, 1.0), vec3(0.0, 0.0, -1.0))).is_none());
        // Degenerate (collinear) triangle: never a hit, never NaN.
        let flat = [vec3(0.0, 0.0, 0.0), vec3(1.0, 1.0, 0.0), vec3(2.0, 2.0, 0.0)];
        assert!(intersect_triangle(flat, &Ray::new(vec3(0.5, 0.5, 1.0), vec3(0.0, 0.0, -1.0))).is_none());
    }

    #[test]
    fn shared_edge_is_watertight() {
        // Rays through the shared diagonal of a split square hit exactly one or both, never neither.
        let a = [vec3(0.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0), vec3(1.0, 1.0, 0.0)];
        let b = [vec3(0.0, 0.0, 0.0), vec3(1.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0)];
        for i in 0..1000 {
            let x = i as f32 / 1000.0 + 0.0005;
            let d = vec3(0.0001 * (i % 7) as f32, -0.0001, -1.0);
            // Aimed at the point (x, x, 0) on the diagonal.
            let ray = Ray::new(vec3(x, x, 0.0) - d, d);
            assert!(intersect_triangle(a, &ray).is_some() || intersect_triangle(b, &ray).is_some(), "gap at {x}");
        }
    }

    #[test]
    fn spawned_rays_never_rehit() {
        let tri = [vec3(100.0, 20.0, -3.0), vec3(103.0, 21.0, -2.0), vec3(99.0, 25.0, 1.0)];
        let mesh = Mesh { positions: tri.to_vec(), indices: vec![[0, 1, 2]], ..Default::default() };
        let mut s = Sampler::new(5, 0, 0, 0, 1);
        for _ in 0..20_000 {
            let [b1, b2] = square_to_triangle(s.next_2d());
            let g = mesh.geometry(0, b1, b2);
            let w = square_to_uniform_sphere(s.next_2d());
            assert!(mesh.intersect_triangle(0, &Ray::new(offset_ray_origin(g.p, g.p_error, g.ng, w), w)).is_none());
        }
    }
}
