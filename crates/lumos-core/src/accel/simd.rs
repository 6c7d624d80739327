//! The box-test kernel of the wide BVH: one ray against the four child boxes of a node at once.
//!
//! Two implementations that return the same bits: SSE2 (`std::arch`, part of the x86-64
//! baseline, so every x86-64 CPU runs it without detection) and a scalar fallback for other
//! targets, also used by the tests as the reference. Both do the same IEEE operations in the
//! same order (no fused multiply-add), and the scalar `min`/`max` are written as the comparisons
//! that `minps`/`maxps` perform (`a < b ? a : b`), so NaN propagates identically.
//!
//! This module is the one place where lumos uses `unsafe`: SSE2 intrinsics (sound because the
//! module compiles only where the target guarantees SSE2), reinterpreting an `__m128` as
//! `[f32; 4]`, and the traversal stack's uninitialised storage.
#![allow(unsafe_code)]

use crate::math::gamma;
use std::mem::MaybeUninit;

/// A fixed-capacity stack of `(node reference, entry distance)` that skips zeroing its storage
/// (which would cost more than a short traversal). Pushing past capacity panics.
pub struct TraversalStack<const N: usize> {
    items: [MaybeUninit<(u32, f32)>; N],
    len: usize,
}

impl<const N: usize> TraversalStack<N> {
    /// An empty stack.
    #[inline(always)]
    pub fn new() -> Self {
        TraversalStack { items: [const { MaybeUninit::uninit() }; N], len: 0 }
    }
    /// Pushes an entry.
    #[inline(always)]
    pub fn push(&mut self, item: (u32, f32)) {
        self.items[self.len].write(item);
        self.len += 1;
    }
    /// Pops the top entry.
    #[inline(always)]
    pub fn pop(&mut self) -> Option<(u32, f32)> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: entries below `len` were written by `push` and never moved out ((u32, f32) is Copy).
        Some(unsafe { self.items[self.len].assume_init() })
    }
    /// Pushes `item` into the run of the last `run` entries, kept in decreasing entry distance
    /// (so that the nearest is on top).
    #[inline(always)]
    pub fn push_sorted(&mut self, item: (u32, f32), run: usize) {
        let base = self.len - run;
        let mut i = self.len;
        self.len += 1;
        while i > base {
            // SAFETY: i − 1 < the old len: an entry written by `push` or `push_sorted`.
            let below = unsafe { self.items[i - 1].assume_init() };
            if below.1 >= item.1 {
                break;
            }
            self.items[i].write(below);
            i -= 1;
        }
        self.items[i].write(item);
    }
}

impl<const N: usize> Default for TraversalStack<N> {
    fn default() -> Self {
        Self::new()
    }
}

/// Child boxes of a wide node in SoA form: `[min_x, min_y, min_z, max_x, max_y, max_z]`, four
/// lanes each. An empty slot has min = +∞ and max = −∞, which no ray enters.
pub type Boxes4 = [[f32; 4]; 6];

/// A ray prepared for box tests: origin, reciprocal direction, and which axes it travels down
/// (there the box's max plane is the near one, which is also what keeps an empty slot, min = +∞
/// and max = −∞, from ever being entered).
#[derive(Clone, Copy, Debug)]
pub struct BoxRay {
    /// Origin.
    pub o: [f32; 3],
    /// 1 / direction, per axis (±∞ for a zero component, with the zero's sign).
    pub inv_d: [f32; 3],
    /// Per axis, whether `inv_d` has its sign bit set.
    pub negative: [bool; 3],
}

impl BoxRay {
    /// Prepares origin `o` and direction `d`.
    #[inline]
    pub fn new(o: [f32; 3], d: [f32; 3]) -> BoxRay {
        let inv_d = reciprocal3(d);
        BoxRay { o, inv_d, negative: inv_d.map(f32::is_sign_negative) }
    }
}

/// `[1/d₀, 1/d₁, 1/d₂]`: one `divps` where SSE2 is available, three divisions elsewhere (IEEE
/// division is exact per lane, so both give the same bits).
#[inline(always)]
fn reciprocal3(d: [f32; 3]) -> [f32; 3] {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        sse::reciprocal3(d)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        [1.0 / d[0], 1.0 / d[1], 1.0 / d[2]]
    }
}

/// Exit distances are enlarged by this factor so that rounding never misses a box the ray
/// touches (PBR book 3rd ed. §3.9.2).
const EXIT_SCALE: f32 = 1.0 + 2.0 * gamma(3);

/// Slab test of `ray` on (0, t_max) against the four boxes: a bit mask of the boxes entered
/// (bit i for lane i) and the entry distances.
#[inline(always)]
pub fn hit4(boxes: &Boxes4, ray: &BoxRay, t_max: f32) -> (u32, [f32; 4]) {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        sse::hit4(boxes, ray, t_max)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        hit4_scalar(boxes, ray, t_max)
    }
}

/// The scalar kernel: the same operations as the SSE one, lane by lane.
#[inline(always)]
pub fn hit4_scalar(boxes: &Boxes4, ray: &BoxRay, t_max: f32) -> (u32, [f32; 4]) {
    let mut mask = 0;
    let mut entry = [0.0f32; 4];
    for lane in 0..4 {
        let (mut t0, mut t1) = (0.0f32, t_max);
        for a in 0..3 {
            let lo = (boxes[a][lane] - ray.o[a]) * ray.inv_d[a];
            let hi = (boxes[a + 3][lane] - ray.o[a]) * ray.inv_d[a];
            let (n, f) = if ray.negative[a] { (hi, lo) } else { (lo, hi) };
            let f = f * EXIT_SCALE;
            // maxps(n, t0) and minps(f, t1): a NaN in n or f keeps t0 or t1.
            t0 = if n > t0 { n } else { t0 };
            t1 = if f < t1 { f } else { t1 };
        }
        entry[lane] = t0;
        mask |= ((t0 <= t1) as u32) << lane;
    }
    (mask, entry)
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse {
    use super::{BoxRay, Boxes4, EXIT_SCALE};
    use std::arch::x86_64::*;

    #[inline(always)]
    fn load(v: &[f32; 4]) -> __m128 {
        // SAFETY: the module is compiled only where SSE2 is enabled.
        unsafe { _mm_set_ps(v[3], v[2], v[1], v[0]) }
    }

    /// Lane-wise reciprocal of three values (the fourth lane divides 1 by 1).
    #[inline(always)]
    pub(super) fn reciprocal3(d: [f32; 3]) -> [f32; 3] {
        // SAFETY: the module is compiled only where SSE2 is enabled; the transmute is between
        // types of the same size for which every bit pattern is valid.
        unsafe {
            let r = _mm_div_ps(_mm_set1_ps(1.0), _mm_set_ps(1.0, d[2], d[1], d[0]));
            let r: [f32; 4] = std::mem::transmute::<__m128, [f32; 4]>(r);
            [r[0], r[1], r[2]]
        }
    }

    /// SSE2 slab test of four boxes.
    #[inline(always)]
    pub(super) fn hit4(boxes: &Boxes4, ray: &BoxRay, t_max: f32) -> (u32, [f32; 4]) {
        // SAFETY: the module is compiled only where SSE2 is enabled; the transmute is between
        // types of the same size for which every bit pattern is valid.
        unsafe {
            let mut t0 = _mm_setzero_ps();
            let mut t1 = _mm_set1_ps(t_max);
            let scale = _mm_set1_ps(EXIT_SCALE);
            for a in 0..3 {
                let o = _mm_set1_ps(ray.o[a]);
                let inv = _mm_set1_ps(ray.inv_d[a]);
                let lo = _mm_mul_ps(_mm_sub_ps(load(&boxes[a]), o), inv);
                let hi = _mm_mul_ps(_mm_sub_ps(load(&boxes[a + 3]), o), inv);
                // Select by the direction's sign (the same for all lanes: a well-predicted branch).
                let (n, f) = if ray.negative[a] { (hi, lo) } else { (lo, hi) };
                let f = _mm_mul_ps(f, scale);
                // maxps/minps return the second operand when either is NaN.
                t0 = _mm_max_ps(n, t0);
                t1 = _mm_min_ps(f, t1);
            }
            let mask = _mm_movemask_ps(_mm_cmple_ps(t0, t1)) as u32;
            let entry: [f32; 4] = std::mem::transmute::<__m128, [f32; 4]>(t0);
            (mask, entry)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Sampler;

    /// The kernel in use gives exactly the scalar bits, on random boxes and rays that include
    /// axis-parallel directions, signed zeros, origins on slab planes and empty slots.
    #[test]
    fn simd_kernel_equals_scalar_bit_for_bit() {
        let mut s = Sampler::new(7, 0, 0, 0, 1);
        let mut u = move || s.next_1d();
        let mut entered = 0;
        for i in 0..200_000 {
            let mut boxes: Boxes4 = [[0.0; 4]; 6];
            #[allow(clippy::needless_range_loop)]
            for lane in 0..4 {
                for a in 0..3 {
                    let (x, y) = ((u() * 4.0 - 2.0).round() * 0.5, (u() * 4.0 - 2.0).round() * 0.5);
                    boxes[a][lane] = x.min(y);
                    boxes[a + 3][lane] = x.max(y);
                }
                if u() < 0.1 {
                    for a in 0..3 {
                        boxes[a][lane] = f32::INFINITY;
                        boxes[a + 3][lane] = f32::NEG_INFINITY;
                    }
                }
            }
            // Quantised origins land on slab planes; some direction components are ±0.
            let o = [0, 1, 2].map(|_| (u() * 8.0 - 4.0).round() * 0.5);
            let d = [0, 1, 2].map(|_| match (u() * 6.0) as u32 {
                0 => 0.0,
                1 => -0.0,
                _ => u() * 2.0 - 1.0,
            });
            let ray = BoxRay::new(o, d);
            assert_eq!(ray.inv_d.map(f32::to_bits), d.map(|x| (1.0 / x).to_bits()), "reciprocals, case {i}");
            let t_max = if i % 3 == 0 { f32::INFINITY } else { u() * 5.0 };
            let (m, e) = hit4(&boxes, &ray, t_max);
            let (ms, es) = hit4_scalar(&boxes, &ray, t_max);
            assert_eq!(m, ms, "mask, case {i}");
            for lane in 0..4 {
                if m & (1 << lane) != 0 {
                    assert_eq!(e[lane].to_bits(), es[lane].to_bits(), "entry, case {i}");
                }
            }
            entered += m.count_ones();
        }
        assert!(entered > 20_000, "the cases exercise hits ({entered})");
    }

    #[test]
    fn sorted_pushes_pop_nearest_first() {
        let mut st = TraversalStack::<8>::new();
        st.push((99, 0.0));
        for (run, (r, t)) in [(1, 3.0), (2, 1.0), (3, 4.0), (4, 2.0)].into_iter().enumerate() {
            st.push_sorted((r, t), run);
        }
        let order: Vec<u32> = std::iter::from_fn(|| st.pop()).map(|e| e.0).collect();
        assert_eq!(order, [2, 4, 1, 3, 99], "nearest first, the older entry last");
    }

    #[test]
    fn empty_slots_are_never_entered() {
        let boxes: Boxes4 = [[f32::INFINITY; 4], [f32::INFINITY; 4], [f32::INFINITY; 4], [f32::NEG_INFINITY; 4], [f32::NEG_INFINITY; 4], [f32::NEG_INFINITY; 4]];
        for d in [[1.0, 0.0, 0.0], [-0.0, 0.0, 1.0], [0.3, -0.5, 0.8], [0.0, 0.0, 0.0]] {
            let ray = BoxRay::new([0.0; 3], d);
            assert_eq!(hit4(&boxes, &ray, f32::INFINITY).0, 0);
            assert_eq!(hit4_scalar(&boxes, &ray, f32::INFINITY).0, 0);
        }
    }

    #[test]
    fn box_behind_or_beyond_t_max_is_missed() {
        let b = |lo: f32, hi: f32| -> Boxes4 { [[lo; 4], [-1.0; 4], [-1.0; 4], [hi; 4], [1.0; 4], [1.0; 4]] };
        let ray = BoxRay::new([0.0; 3], [1.0, 0.0, 0.0]);
        assert_eq!(hit4(&b(2.0, 3.0), &ray, 10.0), (0b1111, [2.0; 4]));
        assert_eq!(hit4(&b(2.0, 3.0), &ray, 1.5).0, 0);
        assert_eq!(hit4(&b(-3.0, -2.0), &ray, 10.0).0, 0);
        assert_eq!(hit4(&b(-1.0, 1.0), &ray, 10.0), (0b1111, [0.0; 4]));
    }
}
