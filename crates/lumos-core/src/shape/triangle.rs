//! Triangle meshes: `{"shape": "mesh", "positions": [...], "indices": [...]}` or `"file": "bunny.obj"`.
//!
//! Watertight ray/triangle intersection (Woop, Benthin & Wald 2013, as in PBR book 3rd ed.
//! §3.6.2) with its conservative test that t > 0; the hit point comes from the barycentric
//! combination with the error bound γ(7)·Σ|bᵢ·pᵢ| (§3.9.3). Shading normals are interpolated
//! when the mesh has them; texture coordinates are interpolated, or (b1, b2) without `uvs`;
//! ∂p/∂u and ∂p/∂v follow from the uvs of the vertices (§3.6.2).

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

    /// Surface geometry at barycentrics (b1, b2) of triangle `i`; without `with_uv` its texture
    /// coordinates are the barycentrics and its ∂p/∂u, ∂p/∂v the edges (the mesh's own are read
    /// only for materials that use them: textures, normal maps).
    pub fn geometry(&self, i: u32, b1: f32, b2: f32, with_uv: bool) -> SurfaceGeometry {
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
        let (uv, dpdu, dpdv) = if self.uvs.is_empty() || !with_uv {
            // uv = (b1, b2): p = p0 + b1·(p1 − p0) + b2·(p2 − p0).
            ([b1, b2], p1 - p0, p2 - p0)
        } else {
            let [u0, u1, u2] = idx.map(|k| self.uvs[k as usize]);
            let uv = [u0[0] * b0 + u1[0] * b1 + u2[0] * b2, u0[1] * b0 + u1[1] * b1 + u2[1] * b2];
            let (dpdu, dpdv) = uv_derivatives([p0, p1, p2], [u0, u1, u2]);
            (uv, dpdu, dpdv)
        };
        SurfaceGeometry { p, p_error, ng, ns, uv, dpdu, dpdv }
    }
}

/// ∂p/∂u and ∂p/∂v of a triangle from its vertices and their uvs (PBR book 3rd ed. §3.6.2):
/// the 2×2 system [Δuv02; Δuv12]·[∂p/∂u; ∂p/∂v] = [Δp02; Δp12]. Zero when the uvs are degenerate.
fn uv_derivatives(p: [Vec3; 3], uv: [[f32; 2]; 3]) -> (Vec3, Vec3) {
    let (d02, d12) = ([uv[0][0] - uv[2][0], uv[0][1] - uv[2][1]], [uv[1][0] - uv[2][0], uv[1][1] - uv[2][1]]);
    let (dp02, dp12) = (p[0] - p[2], p[1] - p[2]);
    let det = d02[0] * d12[1] - d02[1] * d12[0];
    let inv = 1.0 / det;
    if det == 0.0 || !inv.is_finite() {
        return (Vec3::ZERO, Vec3::ZERO);
    }
    ((dp02 * d12[1] - dp12 * d02[1]) * inv, (dp12 * d02[0] - dp02 * d12[0]) * inv)
}

/// Watertight ray/triangle test; `None` on a miss or a degenerate triangle.
#[inline(always)]
pub fn intersect_triangle(vertices: [Vec3; 3], ray: &Ray) -> Option<TriangleHit> {
    TriangleRay::new(ray).intersect(vertices.map(Vec3::to_array), ray.t_max)
}

/// A ray prepared for watertight triangle tests: the permutation that makes the direction's
/// largest axis z, and the shear that maps the direction to +z. Preparing once per ray lets a
/// leaf test many triangles (four at a time in [`crate::accel`]'s SIMD kernel) without redoing it.
#[derive(Clone, Copy, Debug, Default)]
pub struct TriangleRay {
    /// Origin (unpermuted).
    pub o: [f32; 3],
    /// Axes that become x, y and z.
    pub k: [usize; 3],
    /// Shear: x += s[0]·z, y += s[1]·z, then z *= s[2].
    pub s: [f32; 3],
}

impl TriangleRay {
    /// Prepares `ray`.
    #[inline(always)]
    pub fn new(ray: &Ray) -> TriangleRay {
        let kz = ray.d.abs().max_dimension();
        let kx = if kz == 2 { 0 } else { kz + 1 };
        let ky = if kx == 2 { 0 } else { kx + 1 };
        let d = ray.d.permute(kx, ky, kz);
        let sz = 1.0 / d.z;
        TriangleRay { o: ray.o.to_array(), k: [kx, ky, kz], s: [-d.x * sz, -d.y * sz, sz] }
    }

    /// The watertight test (Woop, Benthin & Wald 2013) of the triangle with vertices `p` on
    /// (0, t_max); `None` on a miss or a degenerate triangle.
    #[inline(always)]
    pub fn intersect(&self, p: [[f32; 3]; 3], t_max: f32) -> Option<TriangleHit> {
        let [kx, ky, kz] = self.k;
        let [sx, sy, sz] = self.s;
        // Translate to the ray origin, permute, shear to +z.
        let (mut x, mut y, mut z) = ([0.0f32; 3], [0.0f32; 3], [0.0f32; 3]);
        for i in 0..3 {
            z[i] = p[i][kz] - self.o[kz];
            x[i] = (p[i][kx] - self.o[kx]) + sx * z[i];
            y[i] = (p[i][ky] - self.o[ky]) + sy * z[i];
        }
        // Edge functions, in f64 when an f32 result is exactly zero (edge hits stay watertight).
        let mut e0 = x[1] * y[2] - y[1] * x[2];
        let mut e1 = x[2] * y[0] - y[2] * x[0];
        let mut e2 = x[0] * y[1] - y[0] * x[1];
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            [e0, e1, e2] = edge_functions_f64(x, y);
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 || det.is_nan() {
            return None;
        }
        for zi in &mut z {
            *zi *= sz;
        }
        let t_scaled = e0 * z[0] + e1 * z[1] + e2 * z[2];
        if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
            return None;
        }
        if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
            return None;
        }
        let inv_det = 1.0 / det;
        let (b1, b2) = (e1 * inv_det, e2 * inv_det);
        let t = t_scaled * inv_det;
        // Conservative check that t is positive despite rounding (PBR book 3rd ed. §3.9.2).
        let max_zt = vec3(z[0], z[1], z[2]).abs().max_component();
        let max_xt = vec3(x[0], x[1], x[2]).abs().max_component();
        let max_yt = vec3(y[0], y[1], y[2]).abs().max_component();
        let max_e = vec3(e0, e1, e2).abs().max_component();
        (t > t_error_bound(max_xt, max_yt, max_zt, max_e, inv_det)).then_some(TriangleHit { t, b1, b2 })
    }
}

/// The edge functions of the sheared vertices (x, y) computed in f64 and rounded.
#[inline(never)]
pub fn edge_functions_f64(x: [f32; 3], y: [f32; 3]) -> [f32; 3] {
    let (x, y) = (x.map(f64::from), y.map(f64::from));
    [(x[1] * y[2] - y[1] * x[2]) as f32, (x[2] * y[0] - y[2] * x[0]) as f32, (x[0] * y[1] - y[0] * x[1]) as f32]
}

/// The bound on the rounding error of t (PBR book 3rd ed. §3.9.2), from the largest magnitudes
/// of the sheared coordinates and edge functions; a hit needs t above it.
#[inline(always)]
pub fn t_error_bound(max_xt: f32, max_yt: f32, max_zt: f32, max_e: f32, inv_det: f32) -> f32 {
    let delta_z = gamma(3) * max_zt;
    let delta_x = gamma(5) * (max_xt + max_zt);
    let delta_y = gamma(5) * (max_yt + max_zt);
    let delta_e = 2.0 * (gamma(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    3.0 * (gamma(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::offset_ray_origin;
    use crate::sampler::Sampler;
    use crate::sampling::{square_to_triangle, square_to_uniform_sphere};

    #[test]
    fn position_derivatives_follow_the_uvs() {
        // p and uv are both affine in the barycentrics, so p(b) − p(a) = ∂p/∂u·Δu + ∂p/∂v·Δv exactly
        // (up to rounding), for a mirrored uv layout too.
        for uvs in [vec![[0.1, 0.2], [0.9, 0.3], [0.4, 0.8]], vec![[0.9, 0.3], [0.1, 0.2], [0.4, 0.8]], vec![]] {
            let mesh = Mesh { positions: vec![vec3(0.0, 0.0, 0.0), vec3(2.0, 0.5, 0.0), vec3(0.3, 1.5, 0.7)], uvs, indices: vec![[0, 1, 2]], ..Default::default() };
            let (a, b) = (mesh.geometry(0, 0.2, 0.3, true), mesh.geometry(0, 0.5, 0.1, true));
            let predicted = a.dpdu * (b.uv[0] - a.uv[0]) + a.dpdv * (b.uv[1] - a.uv[1]);
            assert!((predicted - (b.p - a.p)).length() < 1e-5, "{predicted:?} vs {:?}", b.p - a.p);
        }
        // Degenerate uvs: no derivatives.
        let mesh = Mesh { positions: vec![vec3(0.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0)], uvs: vec![[0.5; 2]; 3], indices: vec![[0, 1, 2]], ..Default::default() };
        assert_eq!(mesh.geometry(0, 0.2, 0.3, true).dpdu, Vec3::ZERO);
    }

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
            let g = mesh.geometry(0, b1, b2, true);
            let w = square_to_uniform_sphere(s.next_2d());
            assert!(mesh.intersect_triangle(0, &Ray::new(offset_ray_origin(g.p, g.p_error, g.ng, w), w)).is_none());
        }
    }
}
