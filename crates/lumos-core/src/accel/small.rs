//! Small scenes without their hierarchy: one ray against every primitive, eight at a time.
//!
//! A scene of a few dozen primitives (the Cornell box: six quads and two boxes of twelve
//! triangles) has a BVH of one or two levels, and a ray's walk of it is mostly overhead: the
//! reciprocal direction, the root's eight box tests, ordering and stacking the children hit,
//! then one leaf test per child, each a call with a mispredicted branch or two. Here the
//! primitives lie in rows of eight (quads, or the triangles of one object), each row with its
//! bounding box; a ray tests the eight rows' boxes at once, then the rows it enters nearer than
//! its nearest hit so far, all eight lanes of a row at once (AVX2).
//!
//! The rows do the IEEE operations of [`Quad::intersect`] and [`TriangleRay::intersect`] in the
//! same order (no fused multiply-add), so every lane's t and shape parameters have the scalar
//! tests' bits, which the tests compare against. The nearest hit is chosen the way a BVH leaf
//! block chooses it: the rows in order, each tested on the t found so far, the lowest lane
//! among equal t within a row. Other shapes (spheres, discs) follow, one scalar test each.
//!
//! `unsafe` here: AVX2 intrinsics behind run-time detection (a [`SmallScene`] exists only
//! where the CPU has AVX2), and reading `__m256` lanes as arrays.
#![allow(unsafe_code)]

use super::simd::{hit8_scalar, BoxRay, Boxes8};
use super::Aabb;
use crate::math::{Ray, Vec3};
use crate::shape::{Mesh, Quad, Shape, TriangleRay};

/// Scenes of at most this many rows of eight primitives (quads or triangles) are traced
/// without their BVH: the rows' boxes fill one 8-box test. At seven rows (the Cornell room with
/// four boxes) the rows still beat the BVH's walk by 10 % (bench/profile.md).
pub const SMALL_MAX_ROWS: usize = 8;
/// ... and of at most this many other shapes, each a scalar test per ray.
pub const SMALL_MAX_OTHERS: usize = 4;

const LANES: usize = 8;

/// Eight quads: their corners, unit normals and the vectors of their (s, t) dot products, one
/// row of lanes per axis; spare lanes are off in `valid`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct QuadRow {
    origin: [[f32; LANES]; 3],
    normal: [[f32; LANES]; 3],
    to_s: [[f32; LANES]; 3],
    to_t: [[f32; LANES]; 3],
    primitive: [u32; LANES],
    valid: u32,
}

/// Up to eight triangles' vertices `v[vertex][axis][lane]`; spare lanes are off in `valid`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct TriangleRow {
    v: [[[f32; LANES]; 3]; 3],
    primitive: [u32; LANES],
    valid: u32,
}

/// A primitive of a small scene, as [`SmallScene::new`] takes them.
#[derive(Clone, Copy, Debug)]
pub enum SmallPrimitive<'a> {
    /// A quad with its primitive index.
    Quad(&'a Quad, u32),
    /// A triangle's vertices, its primitive index, and its object (rows of triangles hold
    /// one object's, so that their boxes stay tight).
    Triangle([[f32; 3]; 3], u32, u32),
    /// Another shape: its index in the scene's shapes and its primitive index.
    Other(u32, u32),
}

/// Every primitive of a small scene in rows of eight (see the module's comment).
#[derive(Clone, Debug)]
pub struct SmallScene {
    quads: Vec<QuadRow>,
    triangles: Vec<TriangleRow>,
    /// The rows' boxes, the quad rows' first, in lanes (empty lanes enter nothing).
    bounds: Boxes8,
    /// (shape index, primitive index) of the shapes tested one at a time.
    others: Vec<(u32, u32)>,
    /// The quads and triangles as given, with their primitive indices, for the scalar
    /// reference the rows are tested against.
    reference: (Vec<(Quad, u32)>, Vec<Vec<Triangle>>),
}

/// A triangle's vertices and primitive index.
type Triangle = ([[f32; 3]; 3], u32);

/// The closest hit of [`SmallScene::hit`]: t, primitive index, shape parameters.
pub type SmallHit = (f32, u32, [f32; 2]);

impl SmallScene {
    /// The rows of `primitives` (in their order), or `None` where they are too many for rows to
    /// beat the BVH, or the CPU has no AVX2.
    pub fn new(primitives: &[SmallPrimitive]) -> Option<SmallScene> {
        if !Self::supported() {
            return None;
        }
        let (mut quads, mut triangles, mut others) = (Vec::new(), Vec::new(), Vec::new());
        for p in primitives {
            match *p {
                SmallPrimitive::Quad(q, id) => quads.push((*q, id)),
                SmallPrimitive::Triangle(v, id, object) => triangles.push((v, id, object)),
                SmallPrimitive::Other(s, id) => others.push((s, id)),
            }
        }
        // Rows of one object's triangles where that keeps to the limit, else rows of any.
        let mut triangle_rows: Vec<Vec<Triangle>> = Vec::new();
        for (k, &(v, id, object)) in triangles.iter().enumerate() {
            let same = k > 0 && triangles[k - 1].2 == object;
            match triangle_rows.last_mut() {
                Some(row) if same && row.len() < LANES => row.push((v, id)),
                _ => triangle_rows.push(vec![(v, id)]),
            }
        }
        let quad_rows = quads.len().div_ceil(LANES);
        if quad_rows + triangle_rows.len() > SMALL_MAX_ROWS {
            triangle_rows = triangles.chunks(LANES).map(|c| c.iter().map(|&(v, id, _)| (v, id)).collect()).collect();
        }
        let rows = quad_rows + triangle_rows.len();
        if rows == 0 || rows > SMALL_MAX_ROWS || others.len() > SMALL_MAX_OTHERS {
            return None;
        }
        let mut bounds: Boxes8 = [[f32::INFINITY; LANES], [f32::INFINITY; LANES], [f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES], [f32::NEG_INFINITY; LANES], [f32::NEG_INFINITY; LANES]];
        let mut set_bounds = |lane: usize, b: Aabb| {
            for axis in 0..3 {
                bounds[axis][lane] = b.min[axis];
                bounds[axis + 3][lane] = b.max[axis];
            }
        };
        for (lane, qs) in quads.chunks(LANES).enumerate() {
            set_bounds(lane, qs.iter().fold(Aabb::EMPTY, |b, (q, _)| b.union(q.bounds())));
        }
        for (k, row) in triangle_rows.iter().enumerate() {
            let b = row.iter().flat_map(|(v, _)| v).fold(Aabb::EMPTY, |b, p| b.grow(Vec3::from_array(*p)));
            set_bounds(quad_rows + k, b);
        }
        let quad_lanes = quads
            .chunks(LANES)
            .map(|qs| {
                let mut row = QuadRow { origin: [[0.0; LANES]; 3], normal: [[0.0; LANES]; 3], to_s: [[0.0; LANES]; 3], to_t: [[0.0; LANES]; 3], primitive: [0; LANES], valid: (1 << qs.len()) - 1 };
                for (lane, (q, id)) in qs.iter().enumerate() {
                    let [o, n, s, t] = q.lanes();
                    for axis in 0..3 {
                        row.origin[axis][lane] = o[axis];
                        row.normal[axis][lane] = n[axis];
                        row.to_s[axis][lane] = s[axis];
                        row.to_t[axis][lane] = t[axis];
                    }
                    row.primitive[lane] = *id;
                }
                row
            })
            .collect();
        let triangle_lanes = triangle_rows
            .iter()
            .map(|ts| {
                let mut row = TriangleRow { v: [[[0.0; LANES]; 3]; 3], primitive: [0; LANES], valid: (1 << ts.len()) - 1 };
                for (lane, (v, id)) in ts.iter().enumerate() {
                    for (vertex, p) in v.iter().enumerate() {
                        for (axis, &c) in p.iter().enumerate() {
                            row.v[vertex][axis][lane] = c;
                        }
                    }
                    row.primitive[lane] = *id;
                }
                row
            })
            .collect();
        Some(SmallScene { quads: quad_lanes, triangles: triangle_lanes, bounds, others, reference: (quads, triangle_rows) })
    }

    /// Whether this CPU runs the rows' kernels.
    pub fn supported() -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx2")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// The closest hit along `ray` within (0, t_max). With `INLINE` the row tests are inlined
    /// into the caller, for code compiled for AVX2 (the packet kernel of `path`): no call, and
    /// the ray stays in registers; elsewhere that gives the same results, but every vector
    /// instruction becomes a call, so other callers make one AVX2 call per ray.
    #[inline(always)]
    pub fn hit<const INLINE: bool>(&self, ray: &Ray, shapes: &[Shape], meshes: &[Mesh]) -> Option<SmallHit> {
        // SAFETY: a SmallScene is built only where the CPU has AVX2.
        #[cfg(target_arch = "x86_64")]
        unsafe {
            if INLINE { avx2::hit_inline(self, ray, shapes, meshes) } else { avx2::hit(self, ray, shapes, meshes) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.hit_scalar(ray, shapes, meshes)
    }

    /// True when something blocks `ray` within (0, t_max); `INLINE` as in [`SmallScene::hit`].
    #[inline(always)]
    pub fn occluded<const INLINE: bool>(&self, ray: &Ray, shapes: &[Shape], meshes: &[Mesh]) -> bool {
        // SAFETY: as in `hit`.
        #[cfg(target_arch = "x86_64")]
        unsafe {
            if INLINE { avx2::occluded_inline(self, ray, shapes, meshes) } else { avx2::occluded(self, ray, shapes, meshes) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.hit_scalar(ray, shapes, meshes).is_some()
    }

    /// The reference: [`Quad::intersect`] and [`TriangleRay::intersect`] lane by lane, each row
    /// on the t found before it (skipped where its box is missed or entered beyond that t, as a
    /// BVH skips a child), the lowest lane of a row among equal t.
    pub fn hit_scalar(&self, ray: &Ray, shapes: &[Shape], meshes: &[Mesh]) -> Option<SmallHit> {
        let (entered, entry) = hit8_scalar(&self.bounds, &BoxRay::new(ray.o.to_array(), ray.d.to_array()), ray.t_max);
        let mut t_max = ray.t_max;
        let mut best = None;
        for (k, row) in self.reference.0.chunks(LANES).enumerate() {
            if entered & (1 << k) == 0 || entry[k] > t_max {
                continue;
            }
            let mut row_best: Option<SmallHit> = None;
            for (q, id) in row {
                let mut r = *ray;
                r.t_max = t_max;
                if let Some((t, s, tt)) = q.intersect(&r) {
                    if row_best.is_none_or(|b| t < b.0) {
                        row_best = Some((t, *id, [s, tt]));
                    }
                }
            }
            if let Some(b) = row_best {
                t_max = b.0;
                best = Some(b);
            }
        }
        let tri_ray = TriangleRay::new(ray);
        for (k, row) in self.reference.1.iter().enumerate() {
            let k = k + self.quads.len();
            if entered & (1 << k) == 0 || entry[k] > t_max {
                continue;
            }
            let mut row_best: Option<SmallHit> = None;
            for (v, id) in row {
                if let Some(h) = tri_ray.intersect(*v, t_max) {
                    if row_best.is_none_or(|b| h.t < b.0) {
                        row_best = Some((h.t, *id, [h.b1, h.b2]));
                    }
                }
            }
            if let Some(b) = row_best {
                t_max = b.0;
                best = Some(b);
            }
        }
        others(&self.others, ray, t_max, shapes, meshes).or(best)
    }
}

/// The other shapes' closest hit on (0, t_max), tested one at a time.
#[inline(always)]
fn others(others: &[(u32, u32)], ray: &Ray, t_max: f32, shapes: &[Shape], meshes: &[Mesh]) -> Option<SmallHit> {
    let mut r = *ray;
    r.t_max = t_max;
    let mut best = None;
    for &(s, id) in others {
        if let Some((t, params)) = shapes[s as usize].intersect(&r, meshes) {
            r.t_max = t;
            best = Some((t, id, params));
        }
    }
    best
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{others, BoxRay, QuadRow, SmallHit, SmallScene, TriangleRow, LANES};
    use crate::accel::simd::{Avx2Boxes, HitBoxes};
    use crate::math::{gamma, Ray};
    use crate::shape::{edge_functions_f64, Mesh, Shape, TriangleRay};
    use std::arch::x86_64::*;

    #[inline(always)]
    fn lanes(v: __m256) -> [f32; LANES] {
        // SAFETY: same size, every bit pattern valid.
        unsafe { std::mem::transmute::<__m256, [f32; LANES]>(v) }
    }

    /// The lowest lane of `mask` (not empty) with the least t.
    #[inline(always)]
    fn nearest(mask: u32, t: &[f32; LANES]) -> usize {
        let mut m = mask;
        let mut best = m.trailing_zeros() as usize;
        m &= m - 1;
        while m != 0 {
            let lane = m.trailing_zeros() as usize;
            m &= m - 1;
            if t[lane] < t[best] {
                best = lane;
            }
        }
        best
    }

    /// The quads of `row` hit on (0, t_max): mask, t, s, t-coordinate.
    ///
    /// Safety: the CPU must have AVX2 (inlined into code compiled for it, or each intrinsic
    /// stays a call).
    #[inline(always)]
    unsafe fn quads(row: &QuadRow, o: [__m256; 3], d: [__m256; 3], t_max: f32) -> (u32, [__m256; 3]) {
        let load = |r: &[f32; LANES]| unsafe { _mm256_load_ps(r.as_ptr()) };
        let dot = |a: [__m256; 3], b: [__m256; 3]| _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1])), _mm256_mul_ps(a[2], b[2]));
        let zero = _mm256_setzero_ps();
        let n = row.normal.each_ref().map(load);
        let q = row.origin.each_ref().map(load);
        let denom = dot(n, d);
        let to_q = [0, 1, 2].map(|a| _mm256_sub_ps(q[a], o[a]));
        let num = dot(n, to_q);
        // t = num / denom is positive only where both are positive or both negative.
        let same_sign = _mm256_xor_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(num, zero), _mm256_cmp_ps::<_CMP_GT_OQ>(denom, zero));
        let fail = _mm256_or_ps(_mm256_or_ps(_mm256_cmp_ps::<_CMP_EQ_OQ>(denom, zero), same_sign), _mm256_cmp_ps::<_CMP_EQ_OQ>(num, zero));
        let mut mask = !(_mm256_movemask_ps(fail) as u32) & row.valid;
        if mask == 0 {
            return (0, [zero; 3]);
        }
        let t = _mm256_div_ps(num, denom);
        let in_range = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(t, zero), _mm256_cmp_ps::<_CMP_LT_OQ>(t, _mm256_set1_ps(t_max)));
        mask &= _mm256_movemask_ps(in_range) as u32;
        if mask == 0 {
            return (0, [zero; 3]);
        }
        // rel = (o + d·t) − origin, as `Ray::at` and `Quad::intersect` compute it.
        let rel = [0, 1, 2].map(|a| _mm256_sub_ps(_mm256_add_ps(o[a], _mm256_mul_ps(d[a], t)), q[a]));
        let s = dot(rel, row.to_s.each_ref().map(load));
        let tt = dot(rel, row.to_t.each_ref().map(load));
        let one = _mm256_set1_ps(1.0);
        let inside = |v| _mm256_and_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(v, zero), _mm256_cmp_ps::<_CMP_LE_OQ>(v, one));
        mask &= _mm256_movemask_ps(_mm256_and_ps(inside(s), inside(tt))) as u32;
        (mask, [t, s, tt])
    }

    /// The triangles of `row` hit on (0, t_max): mask, t, b1, b2 (the SSE2 block kernel's
    /// operations, eight lanes wide).
    ///
    /// Safety: the CPU must have AVX2 (inlined into code compiled for it, or each intrinsic
    /// stays a call).
    #[inline(always)]
    unsafe fn triangles(row: &TriangleRow, ray: &TriangleRay, t_max: f32) -> (u32, [__m256; 3]) {
        let load = |r: &[f32; LANES]| unsafe { _mm256_load_ps(r.as_ptr()) };
        let [kx, ky, kz] = ray.k;
        let (ox, oy, oz) = (_mm256_set1_ps(ray.o[kx]), _mm256_set1_ps(ray.o[ky]), _mm256_set1_ps(ray.o[kz]));
        let (sx, sy, sz) = (_mm256_set1_ps(ray.s[0]), _mm256_set1_ps(ray.s[1]), _mm256_set1_ps(ray.s[2]));
        let zero = _mm256_setzero_ps();
        let (mut x, mut y, mut z) = ([zero; 3], [zero; 3], [zero; 3]);
        for i in 0..3 {
            let v = &row.v[i];
            z[i] = _mm256_sub_ps(load(&v[kz]), oz);
            x[i] = _mm256_add_ps(_mm256_sub_ps(load(&v[kx]), ox), _mm256_mul_ps(sx, z[i]));
            y[i] = _mm256_add_ps(_mm256_sub_ps(load(&v[ky]), oy), _mm256_mul_ps(sy, z[i]));
        }
        let mut e0 = _mm256_sub_ps(_mm256_mul_ps(x[1], y[2]), _mm256_mul_ps(y[1], x[2]));
        let mut e1 = _mm256_sub_ps(_mm256_mul_ps(x[2], y[0]), _mm256_mul_ps(y[2], x[0]));
        let mut e2 = _mm256_sub_ps(_mm256_mul_ps(x[0], y[1]), _mm256_mul_ps(y[0], x[1]));
        let is_zero = |v| _mm256_cmp_ps::<_CMP_EQ_OQ>(v, zero);
        let exact_zero = _mm256_movemask_ps(_mm256_or_ps(_mm256_or_ps(is_zero(e0), is_zero(e1)), is_zero(e2))) as u32 & row.valid;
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
            let reload = |v: [f32; LANES]| unsafe { _mm256_loadu_ps(v.as_ptr()) };
            (e0, e1, e2) = (reload(es[0]), reload(es[1]), reload(es[2]));
        }
        let lt = |a, b| _mm256_cmp_ps::<_CMP_LT_OQ>(a, b);
        let gt = |a, b| _mm256_cmp_ps::<_CMP_GT_OQ>(a, b);
        let negative = _mm256_or_ps(_mm256_or_ps(lt(e0, zero), lt(e1, zero)), lt(e2, zero));
        let positive = _mm256_or_ps(_mm256_or_ps(gt(e0, zero), gt(e1, zero)), gt(e2, zero));
        let mut fail = _mm256_and_ps(negative, positive);
        if _mm256_movemask_ps(fail) as u32 & row.valid == row.valid {
            return (0, [zero; 3]);
        }
        let det = _mm256_add_ps(_mm256_add_ps(e0, e1), e2);
        fail = _mm256_or_ps(fail, _mm256_or_ps(is_zero(det), _mm256_cmp_ps::<_CMP_UNORD_Q>(det, det)));
        for zi in &mut z {
            *zi = _mm256_mul_ps(*zi, sz);
        }
        let t_scaled = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(e0, z[0]), _mm256_mul_ps(e1, z[1])), _mm256_mul_ps(e2, z[2]));
        let t_max_det = _mm256_mul_ps(_mm256_set1_ps(t_max), det);
        let below = _mm256_and_ps(lt(det, zero), _mm256_or_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(t_scaled, zero), lt(t_scaled, t_max_det)));
        let above = _mm256_and_ps(gt(det, zero), _mm256_or_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t_scaled, zero), gt(t_scaled, t_max_det)));
        fail = _mm256_or_ps(fail, _mm256_or_ps(below, above));
        let inv_det = _mm256_div_ps(_mm256_set1_ps(1.0), det);
        let b1 = _mm256_mul_ps(e1, inv_det);
        let b2 = _mm256_mul_ps(e2, inv_det);
        let t = _mm256_mul_ps(t_scaled, inv_det);
        // The conservative t > 0 test, as `t_error_bound` computes it.
        let abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7FFF_FFFF));
        let max_abs = |v: [__m256; 3]| _mm256_max_ps(_mm256_max_ps(_mm256_and_ps(v[0], abs_mask), _mm256_and_ps(v[1], abs_mask)), _mm256_and_ps(v[2], abs_mask));
        let (max_xt, max_yt, max_zt, max_e) = (max_abs(x), max_abs(y), max_abs(z), max_abs([e0, e1, e2]));
        let g = |n: i32| _mm256_set1_ps(gamma(n));
        let delta_z = _mm256_mul_ps(g(3), max_zt);
        let delta_x = _mm256_mul_ps(g(5), _mm256_add_ps(max_xt, max_zt));
        let delta_y = _mm256_mul_ps(g(5), _mm256_add_ps(max_yt, max_zt));
        let delta_e = _mm256_mul_ps(_mm256_set1_ps(2.0), _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(g(2), max_xt), max_yt), _mm256_mul_ps(delta_y, max_xt)), _mm256_mul_ps(delta_x, max_yt)));
        let inner = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(g(3), max_e), max_zt), _mm256_mul_ps(delta_e, max_zt)), _mm256_mul_ps(delta_z, max_e));
        let delta_t = _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(3.0), inner), _mm256_and_ps(inv_det, abs_mask));
        let ok = _mm256_andnot_ps(fail, gt(t, delta_t));
        (_mm256_movemask_ps(ok) as u32 & row.valid, [t, b1, b2])
    }

    /// The ray's origin and direction broadcast over the lanes.
    ///
    /// Safety: the CPU must have AVX2 (inlined into code compiled for it, or each intrinsic
    /// stays a call).
    #[inline(always)]
    unsafe fn broadcast(ray: &Ray) -> ([__m256; 3], [__m256; 3]) {
        let (o, d) = (ray.o.to_array(), ray.d.to_array());
        (o.map(|c| _mm256_set1_ps(c)), d.map(|c| _mm256_set1_ps(c)))
    }

    /// The rows' boxes that `ray` enters on (0, t_max), and their entry distances.
    #[inline(always)]
    fn rows(scene: &SmallScene, ray: &Ray) -> (u32, [f32; LANES]) {
        let box_ray = BoxRay::new(ray.o.to_array(), ray.d.to_array());
        Avx2Boxes::hit8(&scene.bounds, &box_ray, ray.t_max, false)
    }

    /// [`SmallScene::hit`] compiled for AVX2, for callers that are not.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) fn hit(scene: &SmallScene, ray: &Ray, shapes: &[Shape], meshes: &[Mesh]) -> Option<SmallHit> {
        // SAFETY: this function runs only where the CPU has AVX2.
        unsafe { hit_inline(scene, ray, shapes, meshes) }
    }

    /// [`SmallScene::occluded`] compiled for AVX2, for callers that are not.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) fn occluded(scene: &SmallScene, ray: &Ray, shapes: &[Shape], meshes: &[Mesh]) -> bool {
        // SAFETY: as in `hit`.
        unsafe { occluded_inline(scene, ray, shapes, meshes) }
    }

    /// The closest hit, inlined into the caller.
    ///
    /// Safety: as for `quads`.
    #[inline(always)]
    pub(super) unsafe fn hit_inline(scene: &SmallScene, ray: &Ray, shapes: &[Shape], meshes: &[Mesh]) -> Option<SmallHit> {
        let (entered, entry) = rows(scene, ray);
        let mut t_max = ray.t_max;
        let mut best = None;
        let quad_rows = scene.quads.len();
        let quads_entered = entered & ((1 << quad_rows) - 1);
        if quads_entered != 0 {
            let (o, d) = broadcast(ray);
            for (k, row) in scene.quads.iter().enumerate() {
                if quads_entered & (1 << k) == 0 || entry[k] > t_max {
                    continue;
                }
                let (mask, [t, s, tt]) = quads(row, o, d, t_max);
                if mask != 0 {
                    let t = lanes(t);
                    let lane = nearest(mask, &t);
                    t_max = t[lane];
                    best = Some((t_max, row.primitive[lane], [lanes(s)[lane], lanes(tt)[lane]]));
                }
            }
        }
        let triangles_entered = entered >> quad_rows;
        if triangles_entered != 0 {
            let tri_ray = TriangleRay::new(ray);
            for (k, row) in scene.triangles.iter().enumerate() {
                if triangles_entered & (1 << k) == 0 || entry[quad_rows + k] > t_max {
                    continue;
                }
                let (mask, [t, b1, b2]) = triangles(row, &tri_ray, t_max);
                if mask != 0 {
                    let t = lanes(t);
                    let lane = nearest(mask, &t);
                    t_max = t[lane];
                    best = Some((t_max, row.primitive[lane], [lanes(b1)[lane], lanes(b2)[lane]]));
                }
            }
        }
        others(&scene.others, ray, t_max, shapes, meshes).or(best)
    }

    /// Whether anything blocks `ray`, inlined into the caller.
    ///
    /// Safety: as for `quads`.
    #[inline(always)]
    pub(super) unsafe fn occluded_inline(scene: &SmallScene, ray: &Ray, shapes: &[Shape], meshes: &[Mesh]) -> bool {
        let (entered, _) = rows(scene, ray);
        let quad_rows = scene.quads.len();
        let quads_entered = entered & ((1 << quad_rows) - 1);
        if quads_entered != 0 {
            let (o, d) = broadcast(ray);
            for (k, row) in scene.quads.iter().enumerate() {
                if quads_entered & (1 << k) != 0 && quads(row, o, d, ray.t_max).0 != 0 {
                    return true;
                }
            }
        }
        let triangles_entered = entered >> quad_rows;
        if triangles_entered != 0 {
            let tri_ray = TriangleRay::new(ray);
            for (k, row) in scene.triangles.iter().enumerate() {
                if triangles_entered & (1 << k) != 0 && triangles(row, &tri_ray, ray.t_max).0 != 0 {
                    return true;
                }
            }
        }
        scene.others.iter().any(|&(s, _)| shapes[s as usize].intersect(ray, meshes).is_some())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vec3;
    use crate::sampler::Sampler;
    use crate::sampling::square_to_uniform_sphere;

    /// The AVX2 rows give the scalar tests' bits (mask, nearest lane, t and parameters) on
    /// random quads and triangles, including vertices and origins on a coarse grid (edges
    /// through the ray, exact-zero edge functions), degenerate triangles, and axis-parallel rays.
    #[test]
    fn rows_equal_the_scalar_tests_bit_for_bit() {
        if !SmallScene::supported() {
            return;
        }
        let mut s = Sampler::new(11, 0, 0, 0, 1);
        let mut u = move || s.next_1d();
        let mut hits = 0;
        for i in 0..20_000 {
            let grid = i % 2 == 0;
            let mut coord = |u: &mut dyn FnMut() -> f32| if grid { (u() * 4.0 - 2.0).round() * 0.5 } else { u() * 4.0 - 2.0 };
            let point = |u: &mut dyn FnMut() -> f32, coord: &mut dyn FnMut(&mut dyn FnMut() -> f32) -> f32| [coord(u), coord(u), coord(u)];
            let n_quads = (u() * 12.0) as usize;
            let n_tris = (u() * 20.0) as usize;
            let quads: Vec<Quad> = (0..n_quads).filter_map(|_| {
                let (o, a, b) = (point(&mut u, &mut coord), point(&mut u, &mut coord), point(&mut u, &mut coord));
                Quad::new(vec3(o[0], o[1], o[2]), vec3(a[0], a[1], a[2]), vec3(b[0], b[1], b[2]))
            }).collect();
            let mut prims: Vec<SmallPrimitive> = quads.iter().enumerate().map(|(k, q)| SmallPrimitive::Quad(q, k as u32)).collect();
            let mut tris = Vec::new();
            for k in 0..n_tris {
                let mut v = [point(&mut u, &mut coord), point(&mut u, &mut coord), point(&mut u, &mut coord)];
                if u() < 0.05 {
                    v[2] = v[1];
                }
                tris.push(v);
                prims.push(SmallPrimitive::Triangle(v, 100 + k as u32, (k / 5) as u32));
            }
            let Some(scene) = SmallScene::new(&prims) else { continue };
            let o = vec3(coord(&mut u), coord(&mut u), coord(&mut u)) * 2.0;
            let d = match (u(), tris.first()) {
                (x, _) if x < 0.2 => [vec3(1.0, 0.0, 0.0), vec3(0.0, -1.0, 0.0), vec3(0.0, 0.0, 1.0)][(u() * 3.0) as usize % 3],
                (x, Some(v)) if x < 0.6 => {
                    let (b1, b2) = ((u() * 2.0).round() * 0.5, (u() * 2.0).round() * 0.5);
                    let b = [1.0 - b1 - b2, b1, b2];
                    let target = [0, 1, 2].map(|a| b[0] * v[0][a] + b[1] * v[1][a] + b[2] * v[2][a]);
                    let d = vec3(target[0], target[1], target[2]) - o;
                    if d.length() > 0.0 { d.normalize() } else { vec3(0.0, 0.0, 1.0) }
                }
                _ => square_to_uniform_sphere([u(), u()]),
            };
            let mut ray = Ray::new(o, d);
            ray.t_max = if i % 3 == 0 { f32::INFINITY } else { u() * 6.0 };
            let (a, b) = (scene.hit::<false>(&ray, &[], &[]), scene.hit_scalar(&ray, &[], &[]));
            let bits = |h: Option<SmallHit>| h.map(|(t, p, [s, v])| (t.to_bits(), p, s.to_bits(), v.to_bits()));
            assert_eq!(bits(a), bits(b), "case {i}");
            assert_eq!(scene.occluded::<false>(&ray, &[], &[]), b.is_some(), "occlusion, case {i}");
            hits += a.is_some() as u32;
        }
        assert!(hits > 5_000, "the cases exercise hits ({hits})");
    }

    #[test]
    fn too_many_rows_or_shapes_keep_the_bvh() {
        if !SmallScene::supported() {
            return;
        }
        let q = Quad::new(Vec3::ZERO, vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0)).unwrap();
        let prims = |n: usize| (0..n as u32).map(|k| SmallPrimitive::Quad(&q, k)).collect::<Vec<_>>();
        assert!(SmallScene::new(&prims(LANES * SMALL_MAX_ROWS)).is_some());
        assert!(SmallScene::new(&prims(LANES * SMALL_MAX_ROWS + 1)).is_none());
        let others: Vec<_> = (0..SMALL_MAX_OTHERS as u32 + 1).map(|k| SmallPrimitive::Other(k, k)).collect();
        assert!(SmallScene::new(&others[..SMALL_MAX_OTHERS]).is_none(), "no rows: nothing to gain");
        let mut mixed = prims(3);
        mixed.extend_from_slice(&others);
        assert!(SmallScene::new(&mixed).is_none());
        mixed.pop();
        assert!(SmallScene::new(&mixed).is_some());
    }

    use crate::math::Vec3;
}
