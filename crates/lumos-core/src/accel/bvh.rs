//! The bounding volume hierarchy over all primitives: a binary SAH tree ([`super::build`])
//! collapsed into an 8-wide BVH whose nodes hold their children's boxes in SoA form, tested
//! eight at a time by the SIMD kernels of [`super::simd`] (AVX2 where the CPU has it, else two
//! SSE2 halves), and visited nearest first.
//!
//! A child reference is a `u32`: a node index, or for a leaf `LEAF | first << 3 | count`, the
//! run of blocks `first..first + count`, block `k` being entries `4k..4k + 4` of
//! [`Bvh::primitives`] (a leaf's primitives padded with [`EMPTY_LANE`] to whole blocks, which
//! the leaf kernel of [`super::triangle4`] tests four at a time), or for a leaf of primitives
//! tested one at a time (other shapes than triangles) `LEAF | SCALAR_LEAF | first << 3 |
//! count`, the run `first..first + count` of [`Bvh::scalar_primitives`]. Leaves live in their parent's
//! slots, so a traversal step tests eight boxes and visits only what the ray enters.

use super::build::{blocks, build_recursive, BuildNode, BuildPrimitive, BLOCK, MAX_DEPTH, MAX_LEAF, MAX_SCALAR_LEAF, SCALAR};
use super::triangle4::EMPTY_LANE;
use super::simd::{BaselineBoxes, BoxKernel, BoxRay, Boxes8, HitBoxes, QBoxes8, StackEntry, TraversalStack, LANES};
use super::Aabb;
use crate::alloc::advise_huge_pages;
use crate::math::Ray;

/// Children per node.
pub const WIDTH: usize = LANES;
/// Marks a leaf reference.
const LEAF: u32 = 1 << 31;
/// Marks, in a leaf reference, a leaf of primitives tested one at a time.
const SCALAR_LEAF: u32 = 1 << 30;
/// [`LEAF`], for other back ends ([`Bvh::node`]).
pub const LEAF_FLAG: u32 = LEAF;
/// [`SCALAR_LEAF`], for other back ends ([`Bvh::node`]).
pub const SCALAR_LEAF_FLAG: u32 = SCALAR_LEAF;
/// The reference of an empty child slot ([`Bvh::node`]).
pub const EMPTY_CHILD: u32 = EMPTY;
/// Hierarchies with fewer nodes use the (inlined) SSE2 traversal even where AVX2 is available,
/// and prefetch nothing.
const AVX2_MIN_NODES: usize = 64;
/// Hierarchies with at least this many nodes store them quantised ([`QuantisedNode`], 128
/// bytes instead of 224; 2^17 full nodes are 28 MiB, about a server's last-level cache). Where
/// the nodes outgrow the cache, half the cache lines per visit pays for the decoding; where
/// they fit, decoding only costs (2 threads, incoherent rays, interleaved, medians of 3
/// alternating runs: 10M triangles +9 %, 1M triangles −5 %; bench/profile.md). A fixed count,
/// not the cache size of the machine, so that the same scene traverses alike everywhere.
const QUANTISED_MIN_NODES: usize = 1 << 17;
/// Reference of an empty slot (its box is empty, so it is never entered).
const EMPTY: u32 = u32::MAX;
/// Entries of the traversal stack: at most WIDTH − 1 per level of the binary tree.
const STACK: usize = (WIDTH - 1) * MAX_DEPTH;

/// What the traversal calls on each leaf block the ray reaches: `test(k, ray)` intersects block
/// `k`, shortening `ray.t_max` on a hit and returning true. A closure becomes one as [`Blocks`]; a renderer's
/// implementation marks `test` `#[inline(always)]` so that it joins the traversal loop (a
/// closure's body may stay a call, which costs on every leaf).
pub trait LeafTest {
    /// Tests block `k`.
    fn test(&mut self, k: usize, ray: &mut Ray) -> bool;
    /// Starts loading block `k`, which the traversal may test soon (a hint; by default nothing).
    #[inline(always)]
    fn prefetch(&mut self, _k: usize) {}
    /// Tests primitive `p` of a leaf tested one at a time, like `test`. The default is for
    /// hierarchies built with [`Bvh::build`], which have no such leaves.
    fn test_scalar(&mut self, p: u32, _ray: &mut Ray) -> bool {
        unreachable!("primitive {p} in a scalar leaf of a hierarchy without scalar primitives")
    }
}

impl<L: LeafTest + ?Sized> LeafTest for &mut L {
    #[inline(always)]
    fn test(&mut self, k: usize, ray: &mut Ray) -> bool {
        (**self).test(k, ray)
    }
    #[inline(always)]
    fn prefetch(&mut self, k: usize) {
        (**self).prefetch(k)
    }
    #[inline(always)]
    fn test_scalar(&mut self, p: u32, ray: &mut Ray) -> bool {
        (**self).test_scalar(p, ray)
    }
}

/// A closure as a [`LeafTest`] (of blocks only): `Blocks(|k, ray| ...)`.
pub struct Blocks<F>(pub F);

impl<F: FnMut(usize, &mut Ray) -> bool> LeafTest for Blocks<F> {
    #[inline(always)]
    fn test(&mut self, k: usize, ray: &mut Ray) -> bool {
        (self.0)(k, ray)
    }
}

/// A wide node: the boxes of up to eight children and their references (224 bytes, 32-byte
/// aligned so that each row of eight floats is one aligned AVX load).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub struct BvhNode {
    boxes: Boxes8,
    children: [u32; WIDTH],
}

/// A wide node whose child boxes are quantised to eight bits per plane ([`QBoxes8`]): 128
/// bytes, two cache lines (64-byte aligned).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct QuantisedNode {
    boxes: QBoxes8,
    children: [u32; WIDTH],
    /// Bit i set where slot i holds a child (a quantised empty slot is not empty as a box).
    valid: u32,
}

/// How a hierarchy stores its nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeFormat {
    /// Full-precision child boxes ([`BvhNode`]).
    Full,
    /// Quantised child boxes ([`QuantisedNode`]).
    Quantised,
}

/// What the traversal needs of a node, in either format.
trait WideNode {
    /// Cache lines to prefetch.
    const LINES: usize;
    /// The child references.
    fn children(&self) -> &[u32; WIDTH];
    /// The slots that hold a child (the traversal masks the others off).
    fn valid(&self) -> u32;
    /// The child boxes: the node's own, or decoded by the kernel `K` into `scratch`. (A
    /// method, not a closure: a closure is a function of its own, which does not inherit the
    /// AVX2 walk's target features, so its intrinsics became calls: the 1M-triangle mesh
    /// rendered at half speed.)
    fn boxes<'a, K: HitBoxes>(&'a self, scratch: &'a mut Boxes8) -> &'a Boxes8;
}

impl WideNode for BvhNode {
    const LINES: usize = 4;
    #[inline(always)]
    fn children(&self) -> &[u32; WIDTH] {
        &self.children
    }
    #[inline(always)]
    fn valid(&self) -> u32 {
        // Empty slots have empty boxes, which no ray enters.
        u32::MAX
    }
    #[inline(always)]
    fn boxes<'a, K: HitBoxes>(&'a self, _scratch: &'a mut Boxes8) -> &'a Boxes8 {
        &self.boxes
    }
}

impl WideNode for QuantisedNode {
    const LINES: usize = 2;
    #[inline(always)]
    fn children(&self) -> &[u32; WIDTH] {
        &self.children
    }
    #[inline(always)]
    fn valid(&self) -> u32 {
        self.valid
    }
    #[inline(always)]
    fn boxes<'a, K: HitBoxes>(&'a self, scratch: &'a mut Boxes8) -> &'a Boxes8 {
        *scratch = K::decode(&self.boxes);
        scratch
    }
}

/// The hierarchy over primitives given by their bounds.
#[derive(Clone, Debug)]
pub struct Bvh {
    /// The nodes in full precision, or none where they are quantised.
    nodes: Vec<BvhNode>,
    /// The nodes quantised, or none.
    quantised: Vec<QuantisedNode>,
    /// Primitive indices in leaf order, each leaf padded with [`EMPTY_LANE`] to whole blocks.
    primitives: Vec<u32>,
    /// Primitive indices of the leaves tested one at a time, in leaf order.
    scalar_primitives: Vec<u32>,
    root: u32,
    bounds: Aabb,
    kernel: BoxKernel,
}

impl Default for Bvh {
    fn default() -> Self {
        Bvh { nodes: Vec::new(), quantised: Vec::new(), primitives: Vec::new(), scalar_primitives: Vec::new(), root: EMPTY, bounds: Aabb::EMPTY, kernel: BoxKernel::detect() }
    }
}

impl Bvh {
    /// Builds over the primitives `0..bounds.len()`, all tested four at a time (triangles).
    pub fn build(bounds: &[Aabb]) -> Bvh {
        Bvh::build_mixed(bounds, &[])
    }

    /// Builds over the primitives `0..bounds.len()`; those with `scalar[i]` true (when `scalar`
    /// is not empty) are tested one at a time, which the SAH takes into account.
    pub fn build_mixed(bounds: &[Aabb], scalar: &[bool]) -> Bvh {
        Bvh::build_as(bounds, scalar, None)
    }

    /// [`Bvh::build_mixed`] with the nodes stored in `format` (None: quantised from
    /// [`QUANTISED_MIN_NODES`] nodes on, see [`Bvh::quantise`]).
    pub fn build_as(bounds: &[Aabb], scalar: &[bool], format: Option<NodeFormat>) -> Bvh {
        use rayon::prelude::*;
        if bounds.is_empty() {
            return Bvh::default();
        }
        assert!(bounds.len() < (1 << 28), "at most 2^28 primitives");
        // The large buffers on huge pages where the kernel gives them (alloc::advise_huge_pages).
        let mut records: Vec<BuildPrimitive> = Vec::with_capacity(bounds.len());
        advise_huge_pages(&records);
        bounds.par_iter().enumerate().map(|(i, &b)| BuildPrimitive::new(i as u32 | if scalar.get(i) == Some(&true) { SCALAR } else { 0 }, b)).collect_into_vec(&mut records);
        let root = build_recursive(&mut records, 0, 0);
        let order: Vec<u32> = records.par_iter().map(|r| r.index).collect();
        let mut nodes = Vec::with_capacity(bounds.len() / 8 + 1);
        advise_huge_pages(&nodes);
        let mut leaves = Leaves { order: &order, primitives: Vec::with_capacity(bounds.len() + bounds.len() / 4 + BLOCK), scalar: Vec::new() };
        advise_huge_pages(&leaves.primitives);
        let root_ref = collapse(&root, &mut nodes, &mut leaves);
        let Leaves { primitives, scalar: scalar_primitives, .. } = leaves;
        // The AVX2 traversal is a function of its own (compiled for AVX2, it cannot inline into
        // its callers): worth its call only where traversals are long.
        let kernel = match BoxKernel::detect() {
            BoxKernel::Avx2 if nodes.len() < AVX2_MIN_NODES => BoxKernel::Sse2,
            k => k,
        };
        let mut bvh = Bvh { nodes, quantised: Vec::new(), primitives, scalar_primitives, root: root_ref, bounds: root.bounds(), kernel };
        drop(records);
        super::build::drop_tree(root);
        if format.unwrap_or(if bvh.nodes.len() >= QUANTISED_MIN_NODES { NodeFormat::Quantised } else { NodeFormat::Full }) == NodeFormat::Quantised {
            bvh.quantise();
        }
        bvh
    }

    /// Stores the nodes quantised ([`QuantisedNode`]; from [`QUANTISED_MIN_NODES`] nodes on
    /// [`Bvh::build_mixed`] does it itself). The hits stay the same. Returns whether the nodes are
    /// quantised now: a hierarchy with a box that is not finite keeps full precision.
    pub fn quantise(&mut self) -> bool {
        use rayon::prelude::*;
        if self.quantised.is_empty() && !self.nodes.is_empty() {
            let quantised: Option<Vec<QuantisedNode>> = self
                .nodes
                .par_iter()
                .map(|n| {
                    let valid = n.children.iter().enumerate().fold(0, |m, (i, &c)| m | ((c != EMPTY) as u32) << i);
                    QBoxes8::quantise(&n.boxes, valid).map(|boxes| QuantisedNode { boxes, children: n.children, valid })
                })
                .collect();
            if let Some(q) = quantised {
                self.quantised = q;
                self.nodes = Vec::new();
            }
        }
        !self.quantised.is_empty()
    }

    /// The root's reference: a node index, a leaf ([`LEAF_FLAG`]) or [`EMPTY_CHILD`] for an
    /// empty hierarchy. With [`Bvh::node`], [`Bvh::primitives`] and [`Bvh::scalar_primitives`],
    /// the whole hierarchy as plain arrays, for a back end that walks it on its own (the GPU's).
    pub fn root(&self) -> u32 {
        self.root
    }

    /// Node `i`'s child boxes (rows: lower x, y, z, upper x, y, z; one lane per child, empty
    /// lanes +∞ / −∞, quantised nodes decoded: the boxes the CPU's walk tests) and its child
    /// references. A reference is a node index, [`EMPTY_CHILD`], or a leaf: [`LEAF_FLAG`] |
    /// first << 3 | count, the blocks `first..first + count` of four entries of
    /// [`Bvh::primitives`], or with [`SCALAR_LEAF_FLAG`] set too the `count` entries of
    /// [`Bvh::scalar_primitives`] from `first`.
    pub fn node(&self, i: usize) -> (Boxes8, [u32; WIDTH]) {
        match self.nodes.get(i) {
            Some(n) => (n.boxes, n.children),
            None => {
                let q = &self.quantised[i];
                let mut boxes = q.boxes.decode_scalar();
                for (row, empty) in boxes.iter_mut().zip([f32::INFINITY, f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY]) {
                    for (lane, plane) in row.iter_mut().enumerate() {
                        if q.valid & (1 << lane) == 0 {
                            *plane = empty;
                        }
                    }
                }
                (boxes, q.children)
            }
        }
    }

    /// How the nodes are stored.
    pub fn node_format(&self) -> NodeFormat {
        if self.quantised.is_empty() { NodeFormat::Full } else { NodeFormat::Quantised }
    }

    /// The box kernel the traversal uses (the fastest this CPU runs, unless set).
    pub fn kernel(&self) -> BoxKernel {
        self.kernel
    }

    /// Makes the traversal use `kernel` (all give the same hits; for tests and benchmarks).
    /// Returns false, changing nothing, when the CPU does not run it.
    pub fn set_kernel(&mut self, kernel: BoxKernel) -> bool {
        let ok = kernel.is_supported();
        if ok {
            self.kernel = kernel;
        }
        ok
    }

    /// Number of wide nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len() + self.quantised.len()
    }

    /// Bytes of nodes and primitive indices (those that [`Bvh::take_primitives`] left).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<BvhNode>() + self.quantised.len() * std::mem::size_of::<QuantisedNode>() + (self.primitives.len() + self.scalar_primitives.len()) * 4
    }

    /// Primitive indices in leaf order, in blocks of four ([`EMPTY_LANE`] in spare lanes).
    pub fn primitives(&self) -> &[u32] {
        &self.primitives
    }

    /// Primitive indices of the leaves tested one at a time, in leaf order.
    pub fn scalar_primitives(&self) -> &[u32] {
        &self.scalar_primitives
    }

    /// Replaces every entry `p` of [`Bvh::scalar_primitives`] by `f(p)`, for a caller that
    /// names those primitives otherwise in its leaf tests (`LeafTest::test_scalar` receives the
    /// new values).
    pub fn map_scalar_primitives(&mut self, f: impl Fn(u32) -> u32) {
        for p in &mut self.scalar_primitives {
            *p = f(*p);
        }
    }

    /// Moves the leaf order out, for a caller that keeps its own copy of the primitives in that
    /// order (the traversal itself never reads it); [`Bvh::primitives`] is empty afterwards.
    pub fn take_primitives(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.primitives)
    }

    /// Bounds of everything.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Visits the primitives in the leaves whose boxes the ray enters, nearer boxes first.
    /// `test.test(k, ray)` intersects block `k` of the leaf order (primitives `4k..4k + 4` of
    /// [`Bvh::primitives`], so that data stored in that order is read contiguously) and
    /// `test.test_scalar(p, ray)` primitive `p` of a scalar leaf, each shortening `ray.t_max` on
    /// a hit and returning true; with `any_hit` the traversal stops at the first hit (shadow
    /// rays). Returns whether anything was hit. A subtree whose entry distance a closer hit has
    /// passed is skipped.
    // Always inlined: the small hierarchies' SSE2 walk then joins its caller's loop (the AVX2
    // and quantised walks are calls of their own); left to LLVM it stayed a call once the node
    // formats came (whitted +7 % instructions).
    #[inline(always)]
    pub fn traverse(&self, ray: &mut Ray, any_hit: bool, test: impl LeafTest) -> bool {
        if self.root == EMPTY {
            return false;
        }
        match self.kernel {
            #[cfg(target_arch = "x86_64")]
            BoxKernel::Avx2 => {
                #[allow(unsafe_code)]
                // SAFETY: `kernel` is Avx2 only where `is_supported` found AVX2 on this CPU.
                unsafe {
                    self.traverse_avx2(ray, any_hit, test)
                }
            }
            _ if !self.quantised.is_empty() => self.traverse_quantised_baseline(ray, any_hit, test),
            _ => self.traverse_with::<BaselineBoxes, _>(&self.nodes, ray, any_hit, test),
        }
    }

    /// [`Bvh::traverse`] of quantised nodes with the baseline kernel: a function of its own, so
    /// that the small hierarchies' inlined traversal stays one loop.
    #[inline(never)]
    fn traverse_quantised_baseline(&self, ray: &mut Ray, any_hit: bool, test: impl LeafTest) -> bool {
        self.traverse_with::<BaselineBoxes, _>(&self.quantised, ray, any_hit, test)
    }

    /// [`Bvh::traverse`] with the AVX2 box kernel, compiled with AVX2 enabled (so that the
    /// kernel's intrinsics inline into the loop); the caller checks that the CPU has AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn traverse_avx2(&self, ray: &mut Ray, any_hit: bool, test: impl LeafTest) -> bool {
        if self.quantised.is_empty() {
            self.traverse_with::<super::simd::Avx2Boxes, _>(&self.nodes, ray, any_hit, test)
        } else {
            self.traverse_with::<super::simd::Avx2Boxes, _>(&self.quantised, ray, any_hit, test)
        }
    }

    /// Starts loading what visiting `child` will read (its node, or its leaf's first block).
    #[inline(always)]
    fn prefetch<N: WideNode>(&self, nodes: &[N], child: u32, test: &mut impl LeafTest) {
        if nodes.len() < AVX2_MIN_NODES {
            // A small hierarchy stays in the cache.
        } else if child & LEAF == 0 {
            super::simd::prefetch(&nodes[child as usize], N::LINES);
        } else if child & SCALAR_LEAF == 0 {
            test.prefetch(block_run(child).start);
        }
    }

    /// [`Bvh::traverse`] with the box kernel `K`: [`Bvh::step`] until the walk ends, its state
    /// in locals (which stay in registers; kept in a struct, the same walk ran 15% slower on
    /// the `whitted` scene).
    #[inline(always)]
    fn traverse_with<K: HitBoxes, N: WideNode>(&self, nodes: &[N], ray: &mut Ray, any_hit: bool, mut test: impl LeafTest) -> bool {
        let box_ray = BoxRay::new(ray.o.to_array(), ray.d.to_array());
        let mut stack = TraversalStack::<STACK>::new();
        let mut walk = Walk { current: self.root, hit: false };
        while self.step::<K, N, _>(nodes, &mut walk, ray, &box_ray, &mut test, &mut stack, any_hit) {}
        walk.hit
    }

    /// Traverses `count` rays with several in flight at once: `start(i)` gives ray `i` and its
    /// leaf test, and `finish(i, ray, hit, test)` receives them when its traversal ends (`ray`
    /// with `t_max` shortened to the nearest hit, as [`Bvh::traverse`] leaves it; rays finish
    /// out of order). Each ray's visits and results are exactly those of [`Bvh::traverse`]; the
    /// rays only take turns, one node or leaf at a time, so that while one waits for memory
    /// (the next node was prefetched when chosen) the others compute. This pays for
    /// incoherent rays in a scene larger than the caches (1M triangles: +25% single-thread);
    /// coherent rays, whose nodes are in the cache anyway, trace faster one at a time (−23%:
    /// switching rays at every visit costs more than it hides; bench/profile.md).
    pub fn traverse_interleaved<T: LeafTest>(&self, count: usize, any_hit: bool, start: impl FnMut(usize) -> (Ray, T), finish: impl FnMut(usize, Ray, bool, T)) {
        if self.root == EMPTY {
            let (mut start, mut finish) = (start, finish);
            for i in 0..count {
                let (ray, test) = start(i);
                finish(i, ray, false, test);
            }
            return;
        }
        match self.kernel {
            #[cfg(target_arch = "x86_64")]
            BoxKernel::Avx2 => {
                #[allow(unsafe_code)]
                // SAFETY: `kernel` is Avx2 only where `is_supported` found AVX2 on this CPU.
                unsafe {
                    self.interleaved_avx2(count, any_hit, start, finish)
                }
            }
            _ if !self.quantised.is_empty() => self.interleaved_quantised_baseline(count, any_hit, start, finish),
            _ => self.interleaved_with::<BaselineBoxes, _, T>(&self.nodes, count, any_hit, start, finish),
        }
    }

    /// [`Bvh::traverse_interleaved`] of quantised nodes with the baseline kernel.
    #[inline(never)]
    fn interleaved_quantised_baseline<T: LeafTest>(&self, count: usize, any_hit: bool, start: impl FnMut(usize) -> (Ray, T), finish: impl FnMut(usize, Ray, bool, T)) {
        self.interleaved_with::<BaselineBoxes, _, T>(&self.quantised, count, any_hit, start, finish)
    }

    /// [`Bvh::traverse_interleaved`] with the AVX2 box kernel (see [`Bvh::traverse_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn interleaved_avx2<T: LeafTest>(&self, count: usize, any_hit: bool, start: impl FnMut(usize) -> (Ray, T), finish: impl FnMut(usize, Ray, bool, T)) {
        if self.quantised.is_empty() {
            self.interleaved_with::<super::simd::Avx2Boxes, _, T>(&self.nodes, count, any_hit, start, finish)
        } else {
            self.interleaved_with::<super::simd::Avx2Boxes, _, T>(&self.quantised, count, any_hit, start, finish)
        }
    }

    /// [`Bvh::traverse_interleaved`] with the box kernel `K`: up to [`IN_FLIGHT`] rays visited
    /// in turn, a finished ray's place taken by the next.
    #[inline(always)]
    fn interleaved_with<K: HitBoxes, N: WideNode, T: LeafTest>(&self, nodes: &[N], count: usize, any_hit: bool, mut start: impl FnMut(usize) -> (Ray, T), mut finish: impl FnMut(usize, Ray, bool, T)) {
        let mut begin = |i: usize| {
            let (ray, test) = start(i);
            (i, Flight { box_ray: BoxRay::new(ray.o.to_array(), ray.d.to_array()), ray, test, walk: Walk { current: self.root, hit: false } })
        };
        let mut slots: [Option<(usize, Flight<T>)>; IN_FLIGHT] = std::array::from_fn(|_| None);
        let mut stacks: [TraversalStack<STACK>; IN_FLIGHT] = std::array::from_fn(|_| TraversalStack::new());
        let mut next = 0;
        for slot in slots.iter_mut().take(count) {
            *slot = Some(begin(next));
            next += 1;
        }
        let mut active = count.min(IN_FLIGHT);
        while active > 0 {
            for (slot, stack) in slots.iter_mut().zip(stacks.iter_mut()) {
                let Some((_, f)) = slot else { continue };
                if self.step::<K, N, _>(nodes, &mut f.walk, &mut f.ray, &f.box_ray, &mut f.test, stack, any_hit) {
                    self.prefetch(nodes, f.walk.current, &mut f.test);
                    continue;
                }
                let (i, done) = slot.take().expect("the slot is in flight");
                finish(i, done.ray, done.walk.hit, done.test);
                stack.clear();
                if next < count {
                    *slot = Some(begin(next));
                    next += 1;
                } else {
                    active -= 1;
                }
            }
        }
    }

    /// Traverses the rays of a packet (at most [`PACKET`]) together, for rays that travel
    /// alike (camera rays of neighbouring pixels): each node is loaded, and its children
    /// ordered and pushed, once for the whole packet, its boxes tested by each ray that
    /// entered it. `tests[r]` is ray `r`'s leaf test, called as [`Bvh::traverse`] calls it;
    /// each ray's result (its `t_max` shortened to its nearest hit, what its test kept) is
    /// that of [`Bvh::traverse`] on its own (the same leaves are tested, in another order: only
    /// a tie, two primitives at exactly the same distance, could end otherwise). With `any_hit`
    /// a ray stops at its first hit. Returns the mask of the rays that hit something (bit r
    /// for ray r).
    pub fn traverse_packet<T: LeafTest>(&self, rays: &mut [Ray], tests: &mut [T], any_hit: bool) -> u32 {
        assert!(rays.len() <= PACKET && tests.len() == rays.len(), "one leaf test per ray, at most PACKET rays");
        if self.root == EMPTY || rays.is_empty() {
            return 0;
        }
        match self.kernel {
            #[cfg(target_arch = "x86_64")]
            BoxKernel::Avx2 => {
                #[allow(unsafe_code)]
                // SAFETY: `kernel` is Avx2 only where `is_supported` found AVX2 on this CPU.
                unsafe {
                    self.packet_avx2(rays, tests, any_hit)
                }
            }
            _ if !self.quantised.is_empty() => self.packet_quantised_baseline(rays, tests, any_hit),
            _ => self.packet_with::<BaselineBoxes, _, T>(&self.nodes, rays, tests, any_hit),
        }
    }

    /// [`Bvh::traverse_packet`] of quantised nodes with the baseline kernel.
    #[inline(never)]
    fn packet_quantised_baseline<T: LeafTest>(&self, rays: &mut [Ray], tests: &mut [T], any_hit: bool) -> u32 {
        self.packet_with::<BaselineBoxes, _, T>(&self.quantised, rays, tests, any_hit)
    }

    /// [`Bvh::traverse_packet`] with the AVX2 box kernel (see [`Bvh::traverse_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn packet_avx2<T: LeafTest>(&self, rays: &mut [Ray], tests: &mut [T], any_hit: bool) -> u32 {
        if self.quantised.is_empty() {
            self.packet_with::<super::simd::Avx2Boxes, _, T>(&self.nodes, rays, tests, any_hit)
        } else {
            self.packet_with::<super::simd::Avx2Boxes, _, T>(&self.quantised, rays, tests, any_hit)
        }
    }

    /// [`Bvh::traverse_packet`] with the box kernel `K`.
    #[inline(always)]
    fn packet_with<K: HitBoxes, N: WideNode, T: LeafTest>(&self, nodes: &[N], rays: &mut [Ray], tests: &mut [T], any_hit: bool) -> u32 {
        let n = rays.len();
        let all = u32::MAX >> (32 - n);
        let box_rays: [BoxRay; PACKET] = std::array::from_fn(|r| if r < n { BoxRay::new(rays[r].o.to_array(), rays[r].d.to_array()) } else { BoxRay::new([0.0; 3], [1.0; 3]) });
        // Each ray's t_max, kept beside the rays so that the per-node loops read it densely.
        let mut t_max = [f32::NEG_INFINITY; PACKET];
        for (t, ray) in t_max.iter_mut().zip(rays.iter()) {
            *t = ray.t_max;
        }
        let mut hit = 0u32;
        let mut done = 0u32;
        let mut stack = TraversalStack::<STACK, PacketEntry>::new();
        let mut current = PacketEntry { child: self.root, rays: all, t: 0.0 };
        loop {
            // The rays that entered this subtree, still looking, and not yet hit nearer than
            // the subtree's entry (the nearest of theirs, so a bound for each).
            let mut near = 0;
            for (part, lanes) in t_max.chunks_exact(LANES).enumerate() {
                near |= K::not_beyond(current.t, lanes.try_into().expect("eight lanes")) << (LANES * part);
            }
            let active = current.rays & !done & near;
            if active != 0 {
                let child = current.child;
                if child & LEAF == 0 {
                    let node = &nodes[child as usize];
                    let children = node.children();
                    let lower_only = children[WIDTH / 2] == EMPTY;
                    let mut child_rays = [0u32; WIDTH];
                    let mut child_t = [f32::INFINITY; WIDTH];
                    let mut scratch = EMPTY_NODE.boxes;
                    let boxes = node.boxes::<K>(&mut scratch);
                    let mut entered = 0;
                    let mut m = active;
                    while m != 0 {
                        let r = m.trailing_zeros() as usize;
                        m &= m - 1;
                        entered |= K::hit8_gather(boxes, &box_rays[r], t_max[r], lower_only, r as u32, &mut child_rays, &mut child_t);
                    }
                    // The records of slots masked off here are never read.
                    let entered = entered & node.valid();
                    if entered != 0 {
                        // Push the entered children, farthest deepest, and go on with the nearest.
                        let mut m = entered;
                        let mut run = 0;
                        while m != 0 {
                            let c = m.trailing_zeros() as usize;
                            m &= m - 1;
                            self.prefetch(nodes, children[c], &mut tests[0]);
                            stack.push_sorted(PacketEntry { child: children[c], rays: child_rays[c], t: child_t[c] }, run);
                            run += 1;
                        }
                        current = stack.pop().expect("an entered child was just pushed");
                        continue;
                    }
                } else if child & SCALAR_LEAF != 0 {
                    let run = scalar_run(child);
                    let mut m = active;
                    while m != 0 {
                        let r = m.trailing_zeros() as usize;
                        m &= m - 1;
                        for &p in &self.scalar_primitives[run.clone()] {
                            if tests[r].test_scalar(p, &mut rays[r]) {
                                hit |= 1 << r;
                                t_max[r] = rays[r].t_max;
                                if any_hit {
                                    done |= 1 << r;
                                    break;
                                }
                            }
                        }
                    }
                } else {
                    let run = block_run(child);
                    let mut m = active;
                    while m != 0 {
                        let r = m.trailing_zeros() as usize;
                        m &= m - 1;
                        for k in run.clone() {
                            if tests[r].test(k, &mut rays[r]) {
                                hit |= 1 << r;
                                t_max[r] = rays[r].t_max;
                                if any_hit {
                                    done |= 1 << r;
                                    break;
                                }
                            }
                        }
                    }
                }
            }
            if done == all {
                return hit;
            }
            let Some(next) = stack.pop() else { return hit };
            current = next;
        }
    }

    /// One visit of a walk: its current node (choosing the child to visit next and pushing the
    /// other entered ones) or leaf, then, after a leaf or a node that the ray misses, the
    /// nearest pushed subtree still in reach. Returns false when the walk is over (nothing
    /// left, or with `any_hit` a hit). The single-ray and the interleaved traversals are both
    /// loops over it.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn step<K: HitBoxes, N: WideNode, T: LeafTest>(&self, nodes: &[N], walk: &mut Walk, ray: &mut Ray, box_ray: &BoxRay, test: &mut T, stack: &mut TraversalStack<STACK>, any_hit: bool) -> bool {
        let current = walk.current;
        if current & LEAF == 0 {
            let node = &nodes[current as usize];
            let children = node.children();
            let mut scratch = EMPTY_NODE.boxes;
            let (mask, entry) = K::hit8(node.boxes::<K>(&mut scratch), box_ray, ray.t_max, children[WIDTH / 2] == EMPTY);
            let mask = mask & node.valid();
            if mask != 0 {
                let first = mask.trailing_zeros() as usize;
                let rest = mask & (mask - 1);
                if rest == 0 {
                    walk.current = children[first];
                    return true;
                }
                let second = rest.trailing_zeros() as usize;
                if rest & (rest - 1) == 0 {
                    // Two children entered (the common case): visit the nearer, push the other.
                    let (near, far) = if entry[first] <= entry[second] { (first, second) } else { (second, first) };
                    self.prefetch(nodes, children[far], test);
                    stack.push((children[far], entry[far]));
                    walk.current = children[near];
                    return true;
                }
                // Three or more: push all, farthest first, and pop the nearest.
                let mut m = mask;
                let mut run = 0;
                while m != 0 {
                    let lane = m.trailing_zeros() as usize;
                    m &= m - 1;
                    self.prefetch(nodes, children[lane], test);
                    stack.push_sorted((children[lane], entry[lane]), run);
                    run += 1;
                }
                walk.current = stack.pop().expect("three or more entries were just pushed").0;
                return true;
            }
        } else if current & SCALAR_LEAF != 0 {
            for &p in &self.scalar_primitives[scalar_run(current)] {
                if test.test_scalar(p, ray) {
                    walk.hit = true;
                    if any_hit {
                        return false;
                    }
                }
            }
        } else {
            for k in block_run(current) {
                if test.test(k, ray) {
                    walk.hit = true;
                    if any_hit {
                        return false;
                    }
                }
            }
        }
        // Pop, skipping subtrees that a closer hit has since put out of reach.
        loop {
            let Some((next, t)) = stack.pop() else { return false };
            if t <= ray.t_max {
                walk.current = next;
                return true;
            }
        }
    }
}

/// Rays a packet traversal carries together ([`Bvh::traverse_packet`]): 32, two 4×4 tiles of
/// camera rays (1M triangles, coherent rays, 2 threads: 8 rays 9.3 M rays/s, 16 rays 11.0, 32
/// rays 12.0). A multiple of the box kernel's lanes (the rays' t_max are compared eight at a
/// time), at most 32 (the ray masks are `u32`).
pub const PACKET: usize = 4 * LANES;
const _: () = assert!(PACKET.is_multiple_of(LANES) && PACKET <= 32);

/// An entry of a packet traversal's stack: a subtree, the rays of the packet that entered its
/// box (bit r for ray r) and the nearest of their entry distances.
#[derive(Clone, Copy)]
struct PacketEntry {
    child: u32,
    rays: u32,
    t: f32,
}

impl StackEntry for PacketEntry {
    #[inline(always)]
    fn distance(&self) -> f32 {
        self.t
    }
}

/// Rays an interleaved traversal keeps in flight.
pub const IN_FLIGHT: usize = 8;

/// Where a walk stands: the reference to visit next and whether anything was hit.
struct Walk {
    current: u32,
    hit: bool,
}

/// A ray's interleaved traversal in progress: the ray, its box-test form, its leaf test and its walk.
struct Flight<T> {
    ray: Ray,
    box_ray: BoxRay,
    test: T,
    walk: Walk,
}

/// Appends the wide nodes of the binary subtree `node` to `nodes` and its leaves' primitives
/// to `leaves` (blocks of four, or runs of scalar primitives); returns its reference. An interior node takes as children the eight subtrees found by repeatedly opening
/// the largest (by surface area) interior child. A node's interior children get consecutive
/// nodes and its leaves consecutive blocks, so that what one visit reads next lies together.
fn collapse(node: &BuildNode, nodes: &mut Vec<BvhNode>, leaves: &mut Leaves) -> u32 {
    match node {
        BuildNode::Leaf { first, count, .. } => leaves.emit(*first, *count),
        BuildNode::Interior { .. } => {
            let index = nodes.len();
            nodes.push(EMPTY_NODE);
            fill_node(index, node, nodes, leaves);
            index as u32
        }
    }
}

/// The leaves' primitives as the collapse writes them out.
struct Leaves<'a> {
    /// The build's leaf order, [`SCALAR`] flags included.
    order: &'a [u32],
    /// Blocks of four.
    primitives: Vec<u32>,
    /// Runs tested one at a time.
    scalar: Vec<u32>,
}

impl Leaves<'_> {
    /// Appends the leaf over `order[first..first + count]`; returns its reference: a run of
    /// scalar primitives when every one is [`SCALAR`], else whole blocks.
    fn emit(&mut self, first: usize, count: usize) -> u32 {
        debug_assert!(count <= MAX_LEAF);
        let run = &self.order[first..first + count];
        if run.iter().all(|&p| p & SCALAR != 0) {
            debug_assert!(count <= MAX_SCALAR_LEAF);
            let start = self.scalar.len() as u32;
            self.scalar.extend(run.iter().map(|&p| p & !SCALAR));
            return LEAF | SCALAR_LEAF | start << 3 | count as u32;
        }
        let first_block = self.primitives.len() / BLOCK;
        self.primitives.extend(run.iter().map(|&p| p & !SCALAR));
        self.primitives.resize((first_block + blocks(count)) * BLOCK, EMPTY_LANE);
        LEAF | (first_block as u32) << 3 | blocks(count) as u32
    }
}

/// The blocks of a leaf reference of blocks.
#[inline(always)]
fn block_run(leaf: u32) -> std::ops::Range<usize> {
    let first = ((leaf & !LEAF) >> 3) as usize;
    first..first + (leaf & 7) as usize
}

/// The entries of [`Bvh::scalar_primitives`] of a leaf reference of primitives tested one at a
/// time.
#[inline(always)]
fn scalar_run(leaf: u32) -> std::ops::Range<usize> {
    let first = ((leaf & !(LEAF | SCALAR_LEAF)) >> 3) as usize;
    first..first + (leaf & 7) as usize
}

/// A node with every slot empty.
const EMPTY_NODE: BvhNode = BvhNode { boxes: [[f32::INFINITY; WIDTH], [f32::INFINITY; WIDTH], [f32::INFINITY; WIDTH], [f32::NEG_INFINITY; WIDTH], [f32::NEG_INFINITY; WIDTH], [f32::NEG_INFINITY; WIDTH]], children: [EMPTY; WIDTH] };

/// Fills node `index` from the binary interior node `node`, then its subtrees.
fn fill_node(index: usize, node: &BuildNode, nodes: &mut Vec<BvhNode>, leaves: &mut Leaves) {
    let BuildNode::Interior { children, .. } = node else { unreachable!() };
    // The children: open the widest interior one until there are WIDTH (fixed arrays: no
    // allocation per node).
    let mut slots: [&BuildNode; WIDTH] = [&children[0]; WIDTH];
    slots[1] = &children[1];
    let mut len = 2;
    while len < WIDTH {
        let widest = slots[..len]
            .iter()
            .enumerate()
            .filter(|(_, n)| matches!(n, BuildNode::Interior { .. }))
            .max_by(|a, b| a.1.bounds().surface_area().total_cmp(&b.1.bounds().surface_area()))
            .map(|(i, _)| i);
        let Some(i) = widest else { break };
        let BuildNode::Interior { children, .. } = slots[i] else { unreachable!() };
        // As `swap_remove(i)` then pushing both children.
        slots[i] = slots[len - 1];
        slots[len - 1] = &children[0];
        slots[len] = &children[1];
        len += 1;
    }
    let slots = &slots[..len];
    let mut next = nodes.len();
    nodes.extend(slots.iter().filter(|c| matches!(c, BuildNode::Interior { .. })).map(|_| EMPTY_NODE));
    let mut interior: [(usize, &BuildNode); WIDTH] = [(0, node); WIDTH];
    let mut interior_count = 0;
    for (lane, child) in slots.iter().enumerate() {
        let b = child.bounds();
        for a in 0..3 {
            nodes[index].boxes[a][lane] = b.min[a];
            nodes[index].boxes[a + 3][lane] = b.max[a];
        }
        nodes[index].children[lane] = match child {
            BuildNode::Leaf { first, count, .. } => leaves.emit(*first, *count),
            BuildNode::Interior { .. } => {
                interior[interior_count] = (next, *child);
                interior_count += 1;
                next += 1;
                (next - 1) as u32
            }
        };
    }
    for &(i, child) in &interior[..interior_count] {
        fill_node(i, child, nodes, leaves);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Sampler;
    use crate::sampling::square_to_uniform_sphere;
    use crate::math::{vec3, Vec3};
    use crate::shape::intersect_triangle;

    fn random_soup(n: usize, seed: u64) -> Vec<[Vec3; 3]> {
        let mut s = Sampler::new(seed, 0, 0, 0, 1);
        let mut p = || vec3(s.next_1d(), s.next_1d(), s.next_1d());
        (0..n)
            .map(|_| {
                let c = p() * 10.0;
                [c + p() - Vec3::splat(0.5), c + p() - Vec3::splat(0.5), c + p() - Vec3::splat(0.5)]
            })
            .collect()
    }

    #[test]
    fn closest_hit_equals_brute_force_on_random_soups() {
        for (n, seed) in [(1usize, 1u64), (7, 2), (300, 3), (20_000, 4)] {
            let tris = random_soup(n, seed);
            let bounds: Vec<Aabb> = tris.iter().map(|t| Aabb::from_point(t[0]).grow(t[1]).grow(t[2])).collect();
            let mut bvh = Bvh::build(&bounds);
            let mut sorted: Vec<u32> = bvh.primitives().iter().copied().filter(|&p| p != EMPTY_LANE).collect();
            sorted.sort_unstable();
            assert!(sorted.iter().enumerate().all(|(i, &p)| i as u32 == p), "every primitive appears once");
            // Full-precision nodes, then quantised ones.
            for pass in 0..2 {
            if pass == 1 {
                assert!(bvh.node_count() == 0 || (bvh.quantise() && bvh.node_format() == NodeFormat::Quantised));
            }
            let mut s = Sampler::new(seed + 100, 0, 0, 0, 1);
            for _ in 0..2000 {
                let o = vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 14.0 - Vec3::splat(2.0);
                let d = square_to_uniform_sphere(s.next_2d());
                let brute = tris.iter().enumerate().filter_map(|(i, t)| intersect_triangle(*t, &Ray::new(o, d)).map(|h| (h.t, i))).min_by(|a, b| a.0.total_cmp(&b.0));
                let mut ray = Ray::new(o, d);
                let mut found = None;
                let order = bvh.primitives();
                bvh.traverse(&mut ray, false, Blocks(|k: usize, r: &mut Ray| {
                    let mut hit = false;
                    for &p in order[4 * k..4 * k + 4].iter().filter(|&&p| p != EMPTY_LANE) {
                        if let Some(h) = intersect_triangle(tris[p as usize], r) {
                            r.t_max = h.t;
                            found = Some((h.t, p as usize));
                            hit = true;
                        }
                    }
                    hit
                }));
                assert_eq!(found.map(|f| f.0), brute.map(|b| b.0), "n={n}, pass {pass}");
                let mut shadow = Ray::new(o, d);
                let any = |k: usize, r: &mut Ray| order[4 * k..4 * k + 4].iter().any(|&p| p != EMPTY_LANE && intersect_triangle(tris[p as usize], r).is_some());
                assert_eq!(bvh.traverse(&mut shadow, true, Blocks(any)), brute.is_some());
            }
            }
        }
    }

    #[test]
    fn identical_centroids_still_bound_leaf_size() {
        let b = Aabb { min: Vec3::ZERO, max: Vec3::splat(1.0) };
        let bvh = Bvh::build(&vec![b; 1000]);
        let leaves: Vec<u32> = bvh.nodes.iter().flat_map(|n| n.children).filter(|&c| c != EMPTY && c & LEAF != 0).collect();
        assert!(leaves.iter().all(|&c| (1..=blocks(MAX_LEAF) as u32).contains(&(c & 7))));
        assert_eq!(bvh.primitives().iter().filter(|&&p| p != EMPTY_LANE).count(), 1000, "every primitive in one leaf");
        assert_eq!(leaves.iter().map(|&c| c & 7).sum::<u32>() as usize, bvh.primitives().len() / BLOCK, "the leaves cover every block");
    }

    /// Shapes tested one at a time go to runs of at most MAX_SCALAR_LEAF, triangles to blocks;
    /// every primitive appears once, also where both kinds share identical boxes.
    #[test]
    fn scalar_primitives_get_short_runs_and_triangles_blocks() {
        let b = Aabb { min: Vec3::ZERO, max: Vec3::splat(1.0) };
        let scalar: Vec<bool> = (0..1000).map(|i| i % 3 != 0).collect();
        let bvh = Bvh::build_mixed(&vec![b; 1000], &scalar);
        let leaves: Vec<u32> = bvh.nodes.iter().flat_map(|n| n.children).filter(|&c| c != EMPTY && c & LEAF != 0).collect();
        for &c in &leaves {
            let first = ((c & !(LEAF | SCALAR_LEAF)) >> 3) as usize;
            if c & SCALAR_LEAF != 0 {
                assert!((1..=MAX_SCALAR_LEAF as u32).contains(&(c & 7)));
                assert!(bvh.scalar_primitives()[first..first + (c & 7) as usize].iter().all(|&p| scalar[p as usize]), "scalar runs hold only scalar primitives");
            } else {
                let lanes = &bvh.primitives()[BLOCK * first..BLOCK * (first + (c & 7) as usize)];
                assert!(lanes.iter().any(|&p| p != EMPTY_LANE && !scalar[p as usize]), "a block leaf holds a triangle");
            }
        }
        let mut all: Vec<u32> = bvh.primitives().iter().copied().filter(|&p| p != EMPTY_LANE).chain(bvh.scalar_primitives().iter().copied()).collect();
        all.sort_unstable();
        assert!(all.iter().enumerate().all(|(i, &p)| i as u32 == p) && all.len() == 1000, "every primitive once");
    }
}
