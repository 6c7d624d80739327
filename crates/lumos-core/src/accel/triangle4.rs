//! The leaf kernel of the wide BVH: one ray against four triangles at once.
//!
//! A leaf's primitives are stored as [`TriangleBlock`]s: four triangles' vertices in SoA form
//! (one 16-byte row per vertex and axis) and their primitive indices. The kernel runs the
//! watertight test of [`TriangleRay::intersect`] on the four lanes with SSE2, doing the same IEEE
//! operations in the same order (no fused multiply-add), so every lane's hit (mask, t and
//! barycentrics) has exactly the bits of the scalar test, which [`intersect4_scalar`] runs lane by
//! lane and the tests compare against. Lanes whose f32 edge functions are exactly zero are
//! recomputed in f64 one by one, as the scalar test does.
//!
//! `unsafe` here: SSE2 intrinsics (sound because the code compiles only where the target
//! guarantees SSE2) and reinterpreting an `__m128` as `[f32; 4]`.
#![allow(unsafe_code)]

use crate::shape::{TriangleHit, TriangleRay};

/// Marks a lane that holds no triangle: another shape (tested through the scene's shape table),
/// or, as [`EMPTY_LANE`], nothing.
pub const NOT_TRIANGLE: u32 = 1 << 31;
/// A lane that holds nothing.
pub const EMPTY_LANE: u32 = u32::MAX;

/// Four leaf primitives: triangle vertices `v[vertex][axis][lane]` and primitive indices. A lane
/// that is not a triangle has [`NOT_TRIANGLE`] set in its index and zero vertices; a leaf whose
/// primitive count is not a multiple of four repeats a triangle of its block in the spare lanes
/// (a repeated hit is the same hit), or marks them [`EMPTY_LANE`] when the block has none.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub struct TriangleBlock {
    /// Vertex coordinates in SoA form.
    pub v: [[[f32; 4]; 3]; 3],
    /// Primitive index of each lane, with the flags above.
    pub primitive: [u32; 4],
}

impl TriangleBlock {
    /// Builds a block from up to four lanes: `(primitive, Some(vertices))` for a triangle,
    /// `(primitive, None)` for another shape.
    pub fn new(lanes: &[(u32, Option<[[f32; 3]; 3]>)]) -> TriangleBlock {
        assert!(!lanes.is_empty() && lanes.len() <= 4, "a block holds one to four primitives");
        let mut block = TriangleBlock { v: [[[0.0; 4]; 3]; 3], primitive: [EMPTY_LANE; 4] };
        let filler = lanes.iter().find(|l| l.1.is_some()).copied();
        for lane in 0..4 {
            let entry = match lanes.get(lane) {
                Some(&l) => Some(l),
                None => filler,
            };
            match entry {
                Some((p, Some(v))) => {
                    debug_assert!(p & NOT_TRIANGLE == 0, "primitive indices below 2^31");
                    block.primitive[lane] = p;
                    for (rows, vertex) in block.v.iter_mut().zip(v) {
                        for (row, c) in rows.iter_mut().zip(vertex) {
                            row[lane] = c;
                        }
                    }
                }
                Some((p, None)) => block.primitive[lane] = p | NOT_TRIANGLE,
                None => {}
            }
        }
        block
    }

    /// The vertices of lane `lane`.
    #[inline(always)]
    pub fn vertices(&self, lane: usize) -> [[f32; 3]; 3] {
        [0, 1, 2].map(|i| [self.v[i][0][lane], self.v[i][1][lane], self.v[i][2][lane]])
    }

    /// Bit mask of the lanes that are not triangles (other shapes and empty lanes).
    #[inline(always)]
    pub fn flagged_lanes(&self) -> u32 {
        (0..4).fold(0, |m, lane| m | (self.primitive[lane] >> 31) << lane)
    }

    /// Bit mask of the lanes holding other shapes (flagged, not empty).
    #[inline(always)]
    pub fn scalar_lanes(&self) -> u32 {
        (0..4).fold(0, |m, lane| {
            let p = self.primitive[lane];
            m | ((p & NOT_TRIANGLE != 0 && p != EMPTY_LANE) as u32) << lane
        })
    }
}

/// The triangle hits of one block: a mask of the lanes hit on (0, t_max) and, for those lanes,
/// t and the barycentrics of vertices 1 and 2.
#[derive(Clone, Copy, Debug)]
pub struct Hits4 {
    /// Bit `i` set when lane `i` is hit.
    pub mask: u32,
    /// Ray parameters.
    pub t: [f32; 4],
    /// Barycentric weights of vertex 1.
    pub b1: [f32; 4],
    /// Barycentric weights of vertex 2.
    pub b2: [f32; 4],
}

impl Hits4 {
    /// The nearest hit lane (the lowest lane among equal t), if any.
    #[inline(always)]
    pub fn nearest(&self) -> Option<usize> {
        let mut m = self.mask;
        let mut best: Option<usize> = None;
        while m != 0 {
            let lane = m.trailing_zeros() as usize;
            m &= m - 1;
            if best.is_none_or(|b| self.t[lane] < self.t[b]) {
                best = Some(lane);
            }
        }
        best
    }
}

/// Intersects the triangle lanes of `block` with the prepared ray on (0, t_max).
#[inline(always)]
pub fn intersect4(block: &TriangleBlock, ray: &TriangleRay, t_max: f32) -> Hits4 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        sse::intersect4(block, ray, t_max)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        intersect4_scalar(block, ray, t_max)
    }
}

/// The scalar kernel: [`TriangleRay::intersect`] lane by lane.
pub fn intersect4_scalar(block: &TriangleBlock, ray: &TriangleRay, t_max: f32) -> Hits4 {
    let mut hits = Hits4 { mask: 0, t: [0.0; 4], b1: [0.0; 4], b2: [0.0; 4] };
    let flagged = block.flagged_lanes();
    for lane in 0..4 {
        if flagged & (1 << lane) != 0 {
            continue;
        }
        if let Some(TriangleHit { t, b1, b2 }) = ray.intersect(block.vertices(lane), t_max) {
            hits.mask |= 1 << lane;
            (hits.t[lane], hits.b1[lane], hits.b2[lane]) = (t, b1, b2);
        }
    }
    hits
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse {
    use super::{Hits4, TriangleBlock};
    use crate::math::gamma;
    use crate::shape::{edge_functions_f64, TriangleRay};
    use std::arch::x86_64::*;

    /// The lanes of a vector.
    #[inline(always)]
    fn lanes(v: __m128) -> [f32; 4] {
        // SAFETY: same size, every bit pattern valid.
        unsafe { std::mem::transmute::<__m128, [f32; 4]>(v) }
    }

    /// SSE2 watertight test of four triangles.
    #[inline(always)]
    pub(super) fn intersect4(block: &TriangleBlock, ray: &TriangleRay, t_max: f32) -> Hits4 {
        // SAFETY: the module is compiled only where SSE2 is enabled; `block` is 16-byte aligned,
        // so the aligned loads read whole rows of it.
        unsafe {
            let load = |row: &[f32; 4]| _mm_load_ps(row.as_ptr());
            let [kx, ky, kz] = ray.k;
            let (ox, oy, oz) = (_mm_set1_ps(ray.o[kx]), _mm_set1_ps(ray.o[ky]), _mm_set1_ps(ray.o[kz]));
            let (sx, sy, sz) = (_mm_set1_ps(ray.s[0]), _mm_set1_ps(ray.s[1]), _mm_set1_ps(ray.s[2]));
            let zero = _mm_setzero_ps();
            let (mut x, mut y, mut z) = ([zero; 3], [zero; 3], [zero; 3]);
            for i in 0..3 {
                let v = &block.v[i];
                z[i] = _mm_sub_ps(load(&v[kz]), oz);
                x[i] = _mm_add_ps(_mm_sub_ps(load(&v[kx]), ox), _mm_mul_ps(sx, z[i]));
                y[i] = _mm_add_ps(_mm_sub_ps(load(&v[ky]), oy), _mm_mul_ps(sy, z[i]));
            }
            let mut e0 = _mm_sub_ps(_mm_mul_ps(x[1], y[2]), _mm_mul_ps(y[1], x[2]));
            let mut e1 = _mm_sub_ps(_mm_mul_ps(x[2], y[0]), _mm_mul_ps(y[2], x[0]));
            let mut e2 = _mm_sub_ps(_mm_mul_ps(x[0], y[1]), _mm_mul_ps(y[0], x[1]));
            let triangles = !_mm_movemask_ps(_mm_castsi128_ps(_mm_load_si128(block.primitive.as_ptr().cast()))) as u32 & 0xF;
            let exact_zero = _mm_movemask_ps(_mm_or_ps(_mm_or_ps(_mm_cmpeq_ps(e0, zero), _mm_cmpeq_ps(e1, zero)), _mm_cmpeq_ps(e2, zero))) as u32 & triangles;
            if exact_zero != 0 {
                // Rare: an edge passes exactly through the ray; redo those lanes in f64.
                let (xs, ys) = (x.map(lanes), y.map(lanes));
                let mut es = [lanes(e0), lanes(e1), lanes(e2)];
                let mut m = exact_zero;
                while m != 0 {
                    let lane = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let e = edge_functions_f64(xs.map(|v| v[lane]), ys.map(|v| v[lane]));
                    for k in 0..3 {
                        es[k][lane] = e[k];
                    }
                }
                let reload = |v: [f32; 4]| _mm_loadu_ps(v.as_ptr());
                (e0, e1, e2) = (reload(es[0]), reload(es[1]), reload(es[2]));
            }
            let negative = _mm_or_ps(_mm_or_ps(_mm_cmplt_ps(e0, zero), _mm_cmplt_ps(e1, zero)), _mm_cmplt_ps(e2, zero));
            let positive = _mm_or_ps(_mm_or_ps(_mm_cmpgt_ps(e0, zero), _mm_cmpgt_ps(e1, zero)), _mm_cmpgt_ps(e2, zero));
            let mut fail = _mm_and_ps(negative, positive);
            // Most block tests miss every lane here: skip the rest (a division among it).
            if _mm_movemask_ps(fail) as u32 & triangles == triangles {
                return Hits4 { mask: 0, t: [0.0; 4], b1: [0.0; 4], b2: [0.0; 4] };
            }
            let det = _mm_add_ps(_mm_add_ps(e0, e1), e2);
            fail = _mm_or_ps(fail, _mm_or_ps(_mm_cmpeq_ps(det, zero), _mm_cmpunord_ps(det, det)));
            for zi in &mut z {
                *zi = _mm_mul_ps(*zi, sz);
            }
            let t_scaled = _mm_add_ps(_mm_add_ps(_mm_mul_ps(e0, z[0]), _mm_mul_ps(e1, z[1])), _mm_mul_ps(e2, z[2]));
            let t_max_det = _mm_mul_ps(_mm_set1_ps(t_max), det);
            let below = _mm_and_ps(_mm_cmplt_ps(det, zero), _mm_or_ps(_mm_cmpge_ps(t_scaled, zero), _mm_cmplt_ps(t_scaled, t_max_det)));
            let above = _mm_and_ps(_mm_cmpgt_ps(det, zero), _mm_or_ps(_mm_cmple_ps(t_scaled, zero), _mm_cmpgt_ps(t_scaled, t_max_det)));
            fail = _mm_or_ps(fail, _mm_or_ps(below, above));
            let inv_det = _mm_div_ps(_mm_set1_ps(1.0), det);
            let b1 = _mm_mul_ps(e1, inv_det);
            let b2 = _mm_mul_ps(e2, inv_det);
            let t = _mm_mul_ps(t_scaled, inv_det);
            // The conservative t > 0 test, as `t_error_bound` computes it.
            let abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7FFF_FFFF));
            let max_abs = |v: [__m128; 3]| _mm_max_ps(_mm_max_ps(_mm_and_ps(v[0], abs_mask), _mm_and_ps(v[1], abs_mask)), _mm_and_ps(v[2], abs_mask));
            let (max_xt, max_yt, max_zt, max_e) = (max_abs(x), max_abs(y), max_abs(z), max_abs([e0, e1, e2]));
            let g = |n: i32| _mm_set1_ps(gamma(n));
            let delta_z = _mm_mul_ps(g(3), max_zt);
            let delta_x = _mm_mul_ps(g(5), _mm_add_ps(max_xt, max_zt));
            let delta_y = _mm_mul_ps(g(5), _mm_add_ps(max_yt, max_zt));
            let delta_e = _mm_mul_ps(_mm_set1_ps(2.0), _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_mul_ps(g(2), max_xt), max_yt), _mm_mul_ps(delta_y, max_xt)), _mm_mul_ps(delta_x, max_yt)));
            let inner = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_mul_ps(g(3), max_e), max_zt), _mm_mul_ps(delta_e, max_zt)), _mm_mul_ps(delta_z, max_e));
            let delta_t = _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(3.0), inner), _mm_and_ps(inv_det, abs_mask));
            let ok = _mm_andnot_ps(fail, _mm_cmpgt_ps(t, delta_t));
            let mask = _mm_movemask_ps(ok) as u32 & triangles;
            Hits4 { mask, t: lanes(t), b1: lanes(b1), b2: lanes(b2) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{vec3, Ray};
    use crate::sampler::Sampler;
    use crate::sampling::square_to_uniform_sphere;

    /// The kernel in use gives the scalar test's bits on random blocks and rays, including
    /// vertices and origins on a coarse grid (edges through the ray, exact-zero edge functions),
    /// axis-parallel directions, degenerate triangles, other-shape and empty lanes.
    #[test]
    fn simd_kernel_equals_scalar_bit_for_bit() {
        let mut s = Sampler::new(9, 0, 0, 0, 1);
        let mut u = move || s.next_1d();
        let (mut hits, mut exact_zero_cases) = (0, 0);
        for i in 0..100_000 {
            let grid = i % 2 == 0;
            let coord = |u: &mut dyn FnMut() -> f32| if grid { (u() * 4.0 - 2.0).round() * 0.5 } else { u() * 4.0 - 2.0 };
            let mut lanes = Vec::new();
            let n = 1 + (u() * 4.0) as usize % 4;
            for lane in 0..n {
                if u() < 0.1 {
                    lanes.push((lane as u32 + 7, None));
                } else {
                    let mut v = [[0.0f32; 3]; 3];
                    for vertex in &mut v {
                        for c in vertex.iter_mut() {
                            *c = coord(&mut u);
                        }
                    }
                    if u() < 0.05 {
                        v[2] = v[1];
                    }
                    lanes.push((lane as u32 + 7, Some(v)));
                }
            }
            let block = TriangleBlock::new(&lanes);
            let o = vec3(coord(&mut u), coord(&mut u), coord(&mut u)) * 2.0;
            let aim = lanes.iter().find_map(|l| l.1);
            let d = match (u(), aim) {
                (x, _) if x < 0.2 => [vec3(1.0, 0.0, 0.0), vec3(0.0, -1.0, 0.0), vec3(0.0, 0.0, 1.0)][(u() * 3.0) as usize % 3],
                // At a point of a triangle (on an edge or vertex for some grid cases).
                (x, Some(v)) if x < 0.7 => {
                    let (b1, b2) = ((u() * 2.0).round() * 0.5, (u() * 2.0).round() * 0.5);
                    let b = if grid { [1.0 - b1 - b2, b1, b2] } else { let (p, q) = (u(), u() * 0.5); [1.0 - p - q, p * 0.5, q] };
                    let target = [0, 1, 2].map(|a| b[0] * v[0][a] + b[1] * v[1][a] + b[2] * v[2][a]);
                    let d = vec3(target[0], target[1], target[2]) - o;
                    if d.length() > 0.0 { d.normalize() } else { vec3(0.0, 0.0, 1.0) }
                }
                _ => square_to_uniform_sphere([u(), u()]),
            };
            let ray = TriangleRay::new(&Ray::new(o, d));
            let t_max = if i % 3 == 0 { f32::INFINITY } else { u() * 4.0 };
            let (a, b) = (intersect4(&block, &ray, t_max), intersect4_scalar(&block, &ray, t_max));
            assert_eq!(a.mask, b.mask, "mask, case {i}");
            for lane in 0..4 {
                if a.mask & (1 << lane) != 0 {
                    assert_eq!([a.t[lane], a.b1[lane], a.b2[lane]].map(f32::to_bits), [b.t[lane], b.b1[lane], b.b2[lane]].map(f32::to_bits), "hit, case {i}");
                }
            }
            hits += a.mask.count_ones();
            // Hits with a zero barycentric lie on an edge: the exact-zero (f64) path.
            exact_zero_cases += (0..4).filter(|&l| a.mask & (1 << l) != 0 && (a.b1[l] == 0.0 || a.b2[l] == 0.0)).count() as u32;
        }
        assert!(hits > 20_000 && exact_zero_cases > 1_000, "the cases exercise hits ({hits}, {exact_zero_cases} on edges)");
    }

    #[test]
    fn spare_lanes_repeat_a_triangle_and_flags_mark_the_rest() {
        let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let block = TriangleBlock::new(&[(3, None), (5, Some(tri))]);
        assert_eq!(block.primitive, [3 | NOT_TRIANGLE, 5, 5, 5]);
        assert_eq!(block.flagged_lanes(), 0b0001);
        let ray = TriangleRay::new(&Ray::new(vec3(0.25, 0.25, 1.0), vec3(0.0, 0.0, -1.0)));
        let h = intersect4(&block, &ray, f32::INFINITY);
        assert_eq!((h.mask, h.nearest()), (0b1110, Some(1)));
        assert_eq!((h.t[1], h.b1[1], h.b2[1]), (1.0, 0.25, 0.25));
        let others = TriangleBlock::new(&[(4, None)]);
        assert_eq!((others.primitive, others.flagged_lanes()), ([4 | NOT_TRIANGLE, EMPTY_LANE, EMPTY_LANE, EMPTY_LANE], 0b1111));
        assert_eq!(intersect4(&others, &ray, f32::INFINITY).mask, 0);
    }
}
