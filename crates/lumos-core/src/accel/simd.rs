//! The box-test kernels of the wide BVH: one ray against the eight child boxes of a node at once.
//!
//! Three implementations that return the same bits: AVX2 (all eight lanes in one pass, chosen at
//! run time where the CPU has it), SSE2 (two passes of four lanes; part of the x86-64 baseline,
//! so every x86-64 CPU runs it) and a scalar fallback for other targets, also used by the tests
//! as the reference. All do the same IEEE operations in the same order (no fused multiply-add),
//! and the scalar `min`/`max` are written as the comparisons that `minps`/`maxps` perform
//! (`a < b ? a : b`), so NaN propagates identically.
//!
//! `unsafe` here (with the leaf kernel of [`super::triangle4`], and besides one `madvise` in
//! [`crate::alloc::advise_huge_pages`], the only places where the core uses it): SSE2 and AVX intrinsics (sound because SSE2 code compiles only where the target
//! guarantees SSE2, and AVX2 code runs only in functions compiled for AVX2, called after a CPU
//! check),
//! reinterpreting vectors as float arrays, and the traversal stack's uninitialised storage.
#![allow(unsafe_code)]

use crate::math::gamma;
use std::mem::MaybeUninit;

/// An entry of a [`TraversalStack`]: a subtree and the distance at which the ray (or the
/// nearest ray of a packet) enters it.
pub trait StackEntry: Copy {
    /// The entry distance, which orders [`TraversalStack::push_sorted`].
    fn distance(&self) -> f32;
}

impl StackEntry for (u32, f32) {
    #[inline(always)]
    fn distance(&self) -> f32 {
        self.1
    }
}

/// A fixed-capacity stack of entries (by default `(node reference, entry distance)`) that
/// skips zeroing its storage (which would cost more than a short traversal). Pushing past
/// capacity panics.
pub struct TraversalStack<const N: usize, E: StackEntry = (u32, f32)> {
    items: [MaybeUninit<E>; N],
    len: usize,
}

impl<const N: usize, E: StackEntry> TraversalStack<N, E> {
    /// An empty stack.
    #[inline(always)]
    pub fn new() -> Self {
        TraversalStack { items: [const { MaybeUninit::uninit() }; N], len: 0 }
    }
    /// Pushes an entry.
    #[inline(always)]
    pub fn push(&mut self, item: E) {
        self.items[self.len].write(item);
        self.len += 1;
    }
    /// Empties the stack.
    #[inline(always)]
    pub fn clear(&mut self) {
        self.len = 0;
    }
    /// Pops the top entry.
    #[inline(always)]
    pub fn pop(&mut self) -> Option<E> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: entries below `len` were written by `push` and never moved out (E is Copy).
        Some(unsafe { self.items[self.len].assume_init() })
    }
    /// Pushes `item` into the run of the last `run` entries, kept in decreasing entry distance
    /// (so that the nearest is on top).
    #[inline(always)]
    pub fn push_sorted(&mut self, item: E, run: usize) {
        let base = self.len - run;
        let mut i = self.len;
        self.len += 1;
        while i > base {
            // SAFETY: i − 1 < the old len: an entry written by `push` or `push_sorted`.
            let below = unsafe { self.items[i - 1].assume_init() };
            if below.distance() >= item.distance() {
                break;
            }
            self.items[i].write(below);
            i -= 1;
        }
        self.items[i].write(item);
    }
}

impl<const N: usize, E: StackEntry> Default for TraversalStack<N, E> {
    fn default() -> Self {
        Self::new()
    }
}

/// Children per wide node.
pub const LANES: usize = 8;

/// Child boxes of a wide node in SoA form: `[min_x, min_y, min_z, max_x, max_y, max_z]`, eight
/// lanes each. An empty slot has min = +∞ and max = −∞, which no ray enters.
pub type Boxes8 = [[f32; LANES]; 6];

/// The child boxes of a wide node quantised to eight bits per plane (72 bytes instead of 192):
/// per axis an origin (the node's own lower bound) and a power-of-two scale, and per lane and
/// plane an integer q, the plane being `origin + q · scale` in f32 (q · scale is exact; the sum
/// is rounded to nearest). [`QBoxes8::quantise`] rounds each lower plane down and each upper
/// plane up, checking the rounded sums themselves, so that every decoded box contains the box
/// it was made from: a ray finds the same hits, only visiting a little more (Ylitie et al.
/// 2017; Embree's compressed BVH8). Every kernel decodes to the same bits.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct QBoxes8 {
    /// The lower bound of the node's box, per axis.
    pub origin: [f32; 3],
    /// A power of two per axis.
    pub scale: [f32; 3],
    /// `q[row][lane]`, rows as in [`Boxes8`].
    pub q: [[u8; LANES]; 6],
}

/// The plane `origin + q · scale`, as every kernel computes it (two IEEE operations, no fused
/// multiply-add).
#[inline(always)]
fn plane(origin: f32, scale: f32, q: u8) -> f32 {
    origin + f32::from(q) * scale
}

impl QBoxes8 {
    /// Quantises the boxes of the lanes in `valid` (bit i for lane i; the others are never
    /// entered, which the traversal ensures by masking them off). None where a box is not
    /// finite (the node keeps full precision).
    pub fn quantise(boxes: &Boxes8, valid: u32) -> Option<QBoxes8> {
        let lanes = || (0..LANES).filter(move |l| valid & (1 << l) != 0);
        let mut out = QBoxes8 { origin: [0.0; 3], scale: [1.0; 3], q: [[255; LANES], [255; LANES], [255; LANES], [0; LANES], [0; LANES], [0; LANES]] };
        for a in 0..3 {
            let lo = lanes().map(|l| boxes[a][l]).fold(f32::INFINITY, f32::min);
            let hi = lanes().map(|l| boxes[a + 3][l]).fold(f32::NEG_INFINITY, f32::max);
            if !lo.is_finite() || !hi.is_finite() || lo > hi {
                return None;
            }
            // The smallest power of two whose 255 steps from lo reach hi (and leave lo, so that
            // a flat axis still has distinct planes), as the rounded sum says.
            let extent = (f64::from(hi) - f64::from(lo)).max(f64::from(lo.abs()) * 1e-7).max(1e-38);
            let mut e = ((extent / 255.0).log2().floor() as i32 - 1).clamp(-149, 127);
            let scale = loop {
                let s = (2.0f64).powi(e) as f32;
                let top = plane(lo, s, 255);
                if top >= hi && top > lo {
                    break s;
                }
                if e == 127 {
                    return None;
                }
                e += 1;
            };
            out.origin[a] = lo;
            out.scale[a] = scale;
            for l in lanes() {
                let (bl, bh) = (boxes[a][l], boxes[a + 3][l]);
                // The largest q whose plane is at or below the box's lower plane (0 always is),
                // the smallest whose plane is at or above its upper one (255 always is).
                let guess = ((f64::from(bl) - f64::from(lo)) / f64::from(scale)).floor().clamp(0.0, 255.0) as u8;
                let mut ql = guess;
                while ql > 0 && plane(lo, scale, ql) > bl {
                    ql -= 1;
                }
                while ql < 255 && plane(lo, scale, ql + 1) <= bl {
                    ql += 1;
                }
                let guess = ((f64::from(bh) - f64::from(lo)) / f64::from(scale)).ceil().clamp(0.0, 255.0) as u8;
                let mut qh = guess;
                while qh < 255 && plane(lo, scale, qh) < bh {
                    qh += 1;
                }
                while qh > 0 && plane(lo, scale, qh - 1) >= bh {
                    qh -= 1;
                }
                debug_assert!(plane(lo, scale, ql) <= bl && plane(lo, scale, qh) >= bh);
                out.q[a][l] = ql;
                out.q[a + 3][l] = qh;
            }
        }
        Some(out)
    }

    /// The boxes, lane by lane (the reference of the SIMD decoders).
    #[inline(always)]
    pub fn decode_scalar(&self) -> Boxes8 {
        std::array::from_fn(|row| std::array::from_fn(|lane| plane(self.origin[row % 3], self.scale[row % 3], self.q[row][lane])))
    }
}

/// The box kernels: which instructions test the eight boxes of a node. The choice is made once
/// per BVH ([`BoxKernel::detect`]); all give the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoxKernel {
    /// Plain Rust, lane by lane (the reference).
    Scalar,
    /// SSE2, four lanes at a time (the x86-64 baseline).
    Sse2,
    /// AVX2, all eight lanes at once (detected at run time).
    Avx2,
}

impl BoxKernel {
    /// The fastest kernel this CPU runs.
    pub fn detect() -> BoxKernel {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                return BoxKernel::Avx2;
            }
            #[cfg(target_feature = "sse2")]
            return BoxKernel::Sse2;
        }
        #[allow(unreachable_code)]
        BoxKernel::Scalar
    }

    /// Whether this CPU runs the kernel.
    pub fn is_supported(self) -> bool {
        match self {
            // Where SSE2 is the baseline, it replaces the scalar kernel in the traversal (the
            // tests still compare the two kernels directly).
            BoxKernel::Scalar => cfg!(not(all(target_arch = "x86_64", target_feature = "sse2"))),
            #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
            BoxKernel::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            BoxKernel::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }
}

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

/// Slab test of `ray` on (0, t_max) against the eight boxes with the kernel `K`: a bit mask of
/// the boxes entered (bit i for lane i) and the entry distances.
pub trait HitBoxes {
    /// The test; `lower_only` says that lanes 4–7 are empty slots (a kernel may then skip them).
    fn hit8(boxes: &Boxes8, ray: &BoxRay, t_max: f32, lower_only: bool) -> (u32, [f32; LANES]);

    /// The test of ray `r` of a packet, added to the packet's records of the node's children:
    /// for each child c the ray enters, bit r of `rays[c]` is set and `t[c]` lowered to the
    /// ray's entry distance if that is nearer. Returns the mask of [`HitBoxes::hit8`].
    #[inline(always)]
    fn hit8_gather(boxes: &Boxes8, ray: &BoxRay, t_max: f32, lower_only: bool, r: u32, rays: &mut [u32; LANES], t: &mut [f32; LANES]) -> u32 {
        let (mask, entry) = Self::hit8(boxes, ray, t_max, lower_only);
        gather_scalar(mask, &entry, r, rays, t);
        mask
    }

    /// The boxes of a quantised node ([`QBoxes8::decode_scalar`]'s bits).
    #[inline(always)]
    fn decode(q: &QBoxes8) -> Boxes8 {
        q.decode_scalar()
    }

    /// The mask of the lanes `r` with `t <= t_max[r]` (the rays of a packet whose nearest hit
    /// so far is not nearer than `t`).
    #[inline(always)]
    fn not_beyond(t: f32, t_max: &[f32; LANES]) -> u32 {
        not_beyond_scalar(t, t_max)
    }
}

/// [`HitBoxes::hit8_gather`]'s records, lane by lane.
#[inline(always)]
pub fn gather_scalar(mask: u32, entry: &[f32; LANES], r: u32, rays: &mut [u32; LANES], t: &mut [f32; LANES]) {
    for c in 0..LANES {
        let inside = mask & (1 << c) != 0;
        rays[c] |= (inside as u32) << r;
        let e = if inside { entry[c] } else { f32::INFINITY };
        t[c] = if e < t[c] { e } else { t[c] };
    }
}

/// [`HitBoxes::not_beyond`], lane by lane.
#[inline(always)]
pub fn not_beyond_scalar(t: f32, t_max: &[f32; LANES]) -> u32 {
    t_max.iter().enumerate().fold(0, |m, (r, &tm)| m | ((t <= tm) as u32) << r)
}

/// The kernel every CPU of the target runs: SSE2 on x86-64, scalar elsewhere.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub type BaselineBoxes = Sse2Boxes;
/// The kernel every CPU of the target runs: SSE2 on x86-64, scalar elsewhere.
#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
pub type BaselineBoxes = ScalarBoxes;

/// [`BoxKernel::Scalar`] (the traversal's kernel where SSE2 is not the baseline).
#[cfg_attr(all(target_arch = "x86_64", target_feature = "sse2"), allow(dead_code))]
pub struct ScalarBoxes;
impl HitBoxes for ScalarBoxes {
    #[inline(always)]
    fn hit8(boxes: &Boxes8, ray: &BoxRay, t_max: f32, _lower_only: bool) -> (u32, [f32; LANES]) {
        hit8_scalar(boxes, ray, t_max)
    }
}

/// [`BoxKernel::Sse2`]: two halves of four lanes.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub struct Sse2Boxes;
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
impl HitBoxes for Sse2Boxes {
    #[inline(always)]
    fn hit8(boxes: &Boxes8, ray: &BoxRay, t_max: f32, lower_only: bool) -> (u32, [f32; LANES]) {
        let mut entry = [0.0; LANES];
        let (lo, e0) = sse::hit4(boxes, 0, ray, t_max);
        entry[..4].copy_from_slice(&e0);
        if lower_only {
            // Small hierarchies' nodes: the upper lanes are empty, which no ray enters.
            return (lo, entry);
        }
        let (hi, e1) = sse::hit4(boxes, 4, ray, t_max);
        entry[4..].copy_from_slice(&e1);
        (lo | hi << 4, entry)
    }
}

/// [`BoxKernel::Avx2`]: eight lanes at once. Only for code that has checked
/// [`BoxKernel::is_supported`] and runs with AVX2 enabled (see `Bvh::traverse`).
#[cfg(target_arch = "x86_64")]
pub struct Avx2Boxes;
#[cfg(target_arch = "x86_64")]
impl HitBoxes for Avx2Boxes {
    #[inline(always)]
    fn hit8(boxes: &Boxes8, ray: &BoxRay, t_max: f32, _lower_only: bool) -> (u32, [f32; LANES]) {
        avx::hit8(boxes, ray, t_max)
    }
    #[inline(always)]
    fn hit8_gather(boxes: &Boxes8, ray: &BoxRay, t_max: f32, _lower_only: bool, r: u32, rays: &mut [u32; LANES], t: &mut [f32; LANES]) -> u32 {
        avx::hit8_gather(boxes, ray, t_max, r, rays, t)
    }
    #[inline(always)]
    fn not_beyond(t: f32, t_max: &[f32; LANES]) -> u32 {
        avx::not_beyond(t, t_max)
    }
    #[inline(always)]
    fn decode(q: &QBoxes8) -> Boxes8 {
        avx::decode(q)
    }
}

/// Asks the CPU to start loading the `lines` cache lines at `p` (a hint: no effect on results).
#[inline(always)]
pub fn prefetch<T>(p: &T, lines: usize) {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse"))]
    for i in 0..lines {
        // SAFETY: a prefetch never faults and reads nothing architecturally, whatever the address.
        unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>((p as *const T as *const i8).wrapping_add(64 * i)) };
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse")))]
    let _ = (p, lines);
}

/// The scalar kernel: the same operations as the SIMD ones, lane by lane.
#[inline(always)]
pub fn hit8_scalar(boxes: &Boxes8, ray: &BoxRay, t_max: f32) -> (u32, [f32; LANES]) {
    let mut mask = 0;
    let mut entry = [0.0f32; LANES];
    for lane in 0..LANES {
        let (mut t0, mut t1) = (0.0f32, t_max);
        for a in 0..3 {
            let lo = (boxes[a][lane] - ray.o[a]) * ray.inv_d[a];
            let hi = (boxes[a + 3][lane] - ray.o[a]) * ray.inv_d[a];
            let (n, f) = if ray.negative[a] { (hi, lo) } else { (lo, hi) };
            // maxps(n, t0) and minps(f, t1): a NaN in n or f keeps t0 or t1.
            t0 = if n > t0 { n } else { t0 };
            t1 = if f < t1 { f } else { t1 };
        }
        // Rounding is monotone, so scaling the smallest exit equals taking the smallest scaled
        // exit (t_max is scaled too: a little more permissive, still conservative).
        let t1 = t1 * EXIT_SCALE;
        entry[lane] = t0;
        mask |= ((t0 <= t1) as u32) << lane;
    }
    (mask, entry)
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse {
    use super::{BoxRay, Boxes8, EXIT_SCALE};
    use std::arch::x86_64::*;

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

    /// SSE2 slab test of the four boxes in lanes `half..half + 4`.
    #[inline(always)]
    pub(super) fn hit4(boxes: &Boxes8, half: usize, ray: &BoxRay, t_max: f32) -> (u32, [f32; 4]) {
        debug_assert!(half == 0 || half == 4);
        // SAFETY: the module is compiled only where SSE2 is enabled; the loads read four floats
        // inside a row (half ≤ 4 of 8); the transmute is between types of the same size for
        // which every bit pattern is valid.
        unsafe {
            let load = |a: usize| _mm_loadu_ps(boxes[a][half..half + 4].as_ptr());
            let mut t0 = _mm_setzero_ps();
            let mut t1 = _mm_set1_ps(t_max);
            let scale = _mm_set1_ps(EXIT_SCALE);
            for a in 0..3 {
                let o = _mm_set1_ps(ray.o[a]);
                let inv = _mm_set1_ps(ray.inv_d[a]);
                let lo = _mm_mul_ps(_mm_sub_ps(load(a), o), inv);
                let hi = _mm_mul_ps(_mm_sub_ps(load(a + 3), o), inv);
                // Select by the direction's sign (the same for all lanes: a well-predicted branch).
                let (n, f) = if ray.negative[a] { (hi, lo) } else { (lo, hi) };
                // maxps/minps return the second operand when either is NaN.
                t0 = _mm_max_ps(n, t0);
                t1 = _mm_min_ps(f, t1);
            }
            let t1 = _mm_mul_ps(t1, scale);
            let mask = _mm_movemask_ps(_mm_cmple_ps(t0, t1)) as u32;
            let entry: [f32; 4] = std::mem::transmute::<__m128, [f32; 4]>(t0);
            (mask, entry)
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{BoxRay, Boxes8, QBoxes8, EXIT_SCALE, LANES};
    use std::arch::x86_64::*;

    /// [`QBoxes8::decode_scalar`] eight lanes at a time: bytes widened to integers, converted
    /// (exactly), multiplied by the scale (exactly) and added to the origin (rounded as the
    /// scalar sum is).
    #[inline(always)]
    pub(super) fn decode(q: &QBoxes8) -> Boxes8 {
        // SAFETY: as `hit8` (AVX2 checked and enabled); each load reads the eight bytes of one
        // row, each store writes the eight floats of one row; the transmute is between types
        // of the same size for which every bit pattern is valid.
        unsafe {
            let mut out = [_mm256_setzero_ps(); 6];
            for (row, v) in out.iter_mut().enumerate() {
                let bytes = _mm_loadl_epi64(q.q[row].as_ptr() as *const __m128i);
                let f = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes));
                *v = _mm256_add_ps(_mm256_set1_ps(q.origin[row % 3]), _mm256_mul_ps(f, _mm256_set1_ps(q.scale[row % 3])));
            }
            std::mem::transmute::<[__m256; 6], Boxes8>(out)
        }
    }

    /// AVX slab test of eight boxes, the operations of the SSE2 kernel on eight lanes.
    #[inline(always)]
    pub(super) fn hit8(boxes: &Boxes8, ray: &BoxRay, t_max: f32) -> (u32, [f32; LANES]) {
        // SAFETY: reached only through `Avx2Boxes`, which `Bvh::traverse` uses after checking
        // that the CPU has AVX2, in a function compiled for AVX2; the transmute is between
        // types of the same size for which every bit pattern is valid.
        unsafe {
            let (t0, entered) = slabs(boxes, ray, t_max);
            let mask = _mm256_movemask_ps(entered) as u32;
            let entry: [f32; LANES] = std::mem::transmute::<__m256, [f32; LANES]>(t0);
            (mask, entry)
        }
    }

    /// [`super::HitBoxes::hit8_gather`] with the entry distances and the lanes entered kept in
    /// registers: `t` lowered by a blend and a min, `rays` marked by an and and an or.
    #[inline(always)]
    pub(super) fn hit8_gather(boxes: &Boxes8, ray: &BoxRay, t_max: f32, r: u32, rays: &mut [u32; LANES], t: &mut [f32; LANES]) -> u32 {
        // SAFETY: as `hit8` (AVX2 checked and enabled); the loads and stores cover exactly the
        // eight lanes of `rays` and `t`.
        unsafe {
            let (t0, entered) = slabs(boxes, ray, t_max);
            let e = _mm256_blendv_ps(_mm256_set1_ps(f32::INFINITY), t0, entered);
            // minps returns its second operand when either is NaN; t0 never is (see slabs).
            _mm256_storeu_ps(t.as_mut_ptr(), _mm256_min_ps(e, _mm256_loadu_ps(t.as_ptr())));
            let bit = _mm256_and_si256(_mm256_castps_si256(entered), _mm256_set1_epi32(1 << r));
            let marked = _mm256_or_si256(_mm256_loadu_si256(rays.as_ptr() as *const __m256i), bit);
            _mm256_storeu_si256(rays.as_mut_ptr() as *mut __m256i, marked);
            _mm256_movemask_ps(entered) as u32
        }
    }

    /// [`super::HitBoxes::not_beyond`]: one comparison of eight lanes.
    #[inline(always)]
    pub(super) fn not_beyond(t: f32, t_max: &[f32; LANES]) -> u32 {
        // SAFETY: as `hit8`; the load reads the eight lanes of `t_max`.
        unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(_mm256_set1_ps(t), _mm256_loadu_ps(t_max.as_ptr()))) as u32 }
    }

    /// The slab test's entry distances and the lanes entered (all bits set), in registers.
    /// The entry distances start at 0 and grow by maxps, which keeps the earlier value where
    /// the new one is NaN, so they are never NaN.
    #[inline(always)]
    fn slabs(boxes: &Boxes8, ray: &BoxRay, t_max: f32) -> (__m256, __m256) {
        // SAFETY: as `hit8`; the loads read whole rows of eight floats.
        unsafe {
            let mut t0 = _mm256_setzero_ps();
            let mut t1 = _mm256_set1_ps(t_max);
            let scale = _mm256_set1_ps(EXIT_SCALE);
            for a in 0..3 {
                let o = _mm256_set1_ps(ray.o[a]);
                let inv = _mm256_set1_ps(ray.inv_d[a]);
                let lo = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(boxes[a].as_ptr()), o), inv);
                let hi = _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(boxes[a + 3].as_ptr()), o), inv);
                let (n, f) = if ray.negative[a] { (hi, lo) } else { (lo, hi) };
                t0 = _mm256_max_ps(n, t0);
                t1 = _mm256_min_ps(f, t1);
            }
            let t1 = _mm256_mul_ps(t1, scale);
            (t0, _mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Sampler;

    /// Quantised boxes contain the boxes they were made from, their planes lie within one
    /// step of the originals (a step being at most 1/127 of the node's extent on that axis),
    /// and every kernel decodes them to the same bits: on random nodes at offsets from 0 to
    /// 10⁶ and extents from 10⁻⁶ to 10³, with flat boxes, flat axes and empty slots.
    #[test]
    fn quantised_boxes_contain_the_boxes_and_decode_alike() {
        let mut s = Sampler::new(77, 0, 0, 0, 1);
        for n in 0..4000 {
            let offset = [0.0f32, 1.0, 1e3, 1e6][n % 4] * (s.next_1d() - 0.5);
            let size = [1e-6f32, 1e-2, 1.0, 1e3][(n / 4) % 4];
            let valid = if n % 5 == 0 { 1 + (s.next_1d() * 254.0) as u32 } else { 0xff };
            let mut boxes: Boxes8 = [[f32::INFINITY; LANES], [f32::INFINITY; LANES], [f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES], [f32::NEG_INFINITY; LANES], [f32::NEG_INFINITY; LANES]];
            let flat_axis = (n / 16) % 4;
            for l in (0..LANES).filter(|l| valid & (1 << l) != 0) {
                for a in 0..3 {
                    let lo = offset + size * s.next_1d();
                    let hi = if a == flat_axis || n % 7 == l { lo } else { lo + size * s.next_1d() };
                    boxes[a][l] = lo;
                    boxes[a + 3][l] = hi;
                }
            }
            let q = QBoxes8::quantise(&boxes, valid).expect("finite boxes quantise");
            let decoded = q.decode_scalar();
            for a in 0..3 {
                let lanes = (0..LANES).filter(|l| valid & (1 << l) != 0);
                let (lo, hi) = (lanes.clone().map(|l| boxes[a][l]).fold(f32::INFINITY, f32::min), lanes.clone().map(|l| boxes[a + 3][l]).fold(f32::NEG_INFINITY, f32::max));
                let step = q.scale[a];
                assert!(step.log2().fract() == 0.0, "the scale is a power of two");
                assert!(f64::from(step) <= (f64::from(hi - lo) / 127.0).max(f64::from(lo.abs().max(hi.abs())) * 2.4e-7), "node {n}, axis {a}: step {step} for extent {}", hi - lo);
                for l in lanes {
                    assert!(decoded[a][l] <= boxes[a][l] && decoded[a + 3][l] >= boxes[a + 3][l], "node {n}, lane {l}, axis {a}: the decoded box contains the box");
                    assert!(f64::from(boxes[a][l]) - f64::from(decoded[a][l]) <= 2.0 * f64::from(step), "node {n}: lower plane within a step");
                    assert!(f64::from(decoded[a + 3][l]) - f64::from(boxes[a + 3][l]) <= 2.0 * f64::from(step), "node {n}: upper plane within a step");
                }
            }
            #[cfg(target_arch = "x86_64")]
            if BoxKernel::Avx2.is_supported() {
                #[target_feature(enable = "avx2")]
                fn decode_avx2(q: &QBoxes8) -> Boxes8 {
                    Avx2Boxes::decode(q)
                }
                // SAFETY: AVX2 was just detected on this CPU.
                let simd = unsafe { decode_avx2(&q) };
                assert_eq!(simd.map(|r| r.map(f32::to_bits)), decoded.map(|r| r.map(f32::to_bits)), "node {n}: AVX2 decodes the scalar bits");
            }
        }
        let mut infinite: Boxes8 = [[0.0; LANES], [0.0; LANES], [0.0; LANES], [1.0; LANES], [1.0; LANES], [1.0; LANES]];
        infinite[3][2] = f32::INFINITY;
        assert!(QBoxes8::quantise(&infinite, 0xff).is_none(), "a box that is not finite is refused");
    }

    /// The kernel in use gives exactly the scalar bits, on random boxes and rays that include
    /// axis-parallel directions, signed zeros, origins on slab planes and empty slots.
    #[test]
    fn simd_kernel_equals_scalar_bit_for_bit() {
        let mut s = Sampler::new(7, 0, 0, 0, 1);
        let mut u = move || s.next_1d();
        let mut entered = 0;
        for i in 0..200_000 {
            let mut boxes: Boxes8 = [[0.0; LANES]; 6];
            #[allow(clippy::needless_range_loop)]
            for lane in 0..LANES {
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
            let (ms, es) = hit8_scalar(&boxes, &ray, t_max);
            for (m, e) in kernels(&boxes, &ray, t_max) {
                assert_eq!(m, ms, "mask, case {i}");
                for lane in 0..LANES {
                    if m & (1 << lane) != 0 {
                        assert_eq!(e[lane].to_bits(), es[lane].to_bits(), "entry, case {i}");
                    }
                }
            }
            entered += ms.count_ones();
        }
        assert!(entered > 40_000, "the cases exercise hits ({entered})");
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn avx2_hit8(boxes: &Boxes8, ray: &BoxRay, t_max: f32) -> (u32, [f32; LANES]) {
        Avx2Boxes::hit8(boxes, ray, t_max, false)
    }

    /// The results of every SIMD kernel this CPU runs.
    fn kernels(boxes: &Boxes8, ray: &BoxRay, t_max: f32) -> Vec<(u32, [f32; LANES])> {
        let mut out = Vec::new();
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
        out.push(Sse2Boxes::hit8(boxes, ray, t_max, false));
        #[cfg(target_arch = "x86_64")]
        if BoxKernel::Avx2.is_supported() {
            // SAFETY: checked just above.
            out.push(unsafe { avx2_hit8(boxes, ray, t_max) });
        }
        out
    }

    /// A packet's per-child records (`hit8_gather`) and its ray filter (`not_beyond`) are the
    /// same with every kernel as lane by lane.
    #[test]
    fn packet_records_equal_scalar() {
        let mut s = Sampler::new(8, 0, 0, 0, 1);
        let mut u = move || s.next_1d();
        for i in 0..20_000 {
            let mut boxes: Boxes8 = [[0.0; LANES]; 6];
            #[allow(clippy::needless_range_loop)]
            for lane in 0..LANES {
                for a in 0..3 {
                    let (x, y) = (u() * 4.0 - 2.0, u() * 4.0 - 2.0);
                    boxes[a][lane] = x.min(y);
                    boxes[a + 3][lane] = x.max(y);
                }
            }
            let ray = BoxRay::new([0, 1, 2].map(|_| u() * 6.0 - 3.0), [0, 1, 2].map(|_| u() * 2.0 - 1.0));
            let t_max = if i % 4 == 0 { f32::INFINITY } else { u() * 5.0 };
            let r = (i % 32) as u32;
            let start_rays: [u32; LANES] = std::array::from_fn(|c| (c as u32 * 37 + i as u32) & 0xF7);
            let start_t: [f32; LANES] = std::array::from_fn(|_| if u() < 0.3 { f32::INFINITY } else { u() * 4.0 });
            let (mask, entry) = hit8_scalar(&boxes, &ray, t_max);
            let (mut rays, mut t) = (start_rays, start_t);
            gather_scalar(mask, &entry, r, &mut rays, &mut t);
            let t_maxes: [f32; LANES] = std::array::from_fn(|_| u() * 5.0);
            let probe = u() * 5.0;
            let beyond = not_beyond_scalar(probe, &t_maxes);
            for (m, got_rays, got_t, got_beyond) in packet_kernels(&boxes, &ray, t_max, r, start_rays, start_t, probe, &t_maxes) {
                assert_eq!(m, mask, "mask, case {i}");
                assert_eq!(got_rays, rays, "rays, case {i}");
                assert_eq!(got_t.map(f32::to_bits), t.map(f32::to_bits), "distances, case {i}");
                assert_eq!(got_beyond, beyond, "filter, case {i}");
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    fn avx2_packet(boxes: &Boxes8, ray: &BoxRay, t_max: f32, r: u32, rays: &mut [u32; LANES], t: &mut [f32; LANES], probe: f32, t_maxes: &[f32; LANES]) -> (u32, u32) {
        (Avx2Boxes::hit8_gather(boxes, ray, t_max, false, r, rays, t), Avx2Boxes::not_beyond(probe, t_maxes))
    }

    /// `(mask, rays, t, filter)` from every SIMD kernel this CPU runs.
    #[allow(clippy::too_many_arguments)]
    fn packet_kernels(boxes: &Boxes8, ray: &BoxRay, t_max: f32, r: u32, rays: [u32; LANES], t: [f32; LANES], probe: f32, t_maxes: &[f32; LANES]) -> Vec<(u32, [u32; LANES], [f32; LANES], u32)> {
        let mut out = Vec::new();
        #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
        {
            let (mut rs, mut ts) = (rays, t);
            let m = Sse2Boxes::hit8_gather(boxes, ray, t_max, false, r, &mut rs, &mut ts);
            out.push((m, rs, ts, Sse2Boxes::not_beyond(probe, t_maxes)));
        }
        #[cfg(target_arch = "x86_64")]
        if BoxKernel::Avx2.is_supported() {
            let (mut rs, mut ts) = (rays, t);
            // SAFETY: checked just above.
            let (m, f) = unsafe { avx2_packet(boxes, ray, t_max, r, &mut rs, &mut ts, probe, t_maxes) };
            out.push((m, rs, ts, f));
        }
        out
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
        let (inf, ninf) = ([f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES]);
        let boxes: Boxes8 = [inf, inf, inf, ninf, ninf, ninf];
        for d in [[1.0, 0.0, 0.0], [-0.0, 0.0, 1.0], [0.3, -0.5, 0.8], [0.0, 0.0, 0.0]] {
            let ray = BoxRay::new([0.0; 3], d);
            assert_eq!(hit8_scalar(&boxes, &ray, f32::INFINITY).0, 0);
            assert!(kernels(&boxes, &ray, f32::INFINITY).iter().all(|k| k.0 == 0));
        }
    }

    #[test]
    fn box_behind_or_beyond_t_max_is_missed() {
        let b = |lo: f32, hi: f32| -> Boxes8 { [[lo; LANES], [-1.0; LANES], [-1.0; LANES], [hi; LANES], [1.0; LANES], [1.0; LANES]] };
        let ray = BoxRay::new([0.0; 3], [1.0, 0.0, 0.0]);
        assert_eq!(hit8_scalar(&b(2.0, 3.0), &ray, 10.0), (0xFF, [2.0; LANES]));
        assert_eq!(hit8_scalar(&b(2.0, 3.0), &ray, 1.5).0, 0);
        assert_eq!(hit8_scalar(&b(-3.0, -2.0), &ray, 10.0).0, 0);
        assert_eq!(hit8_scalar(&b(-1.0, 1.0), &ray, 10.0), (0xFF, [0.0; LANES]));
    }
}
