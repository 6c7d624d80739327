//! The binned SAH build of a binary hierarchy (Wald 2007, "On fast construction of SAH-based
//! bounding volume hierarchies"; PBR book 3rd ed. §4.3), parallel over subtrees with rayon. The
//! binary tree is then collapsed into the wide BVH of [`super::bvh`].

use super::Aabb;
use crate::math::{vec3, Vec3};

const BINS: usize = 8;
/// Primitives tested at once by the leaf kernel: the SAH counts a leaf's cost in blocks of this
/// many ([`super::triangle4`]).
pub const BLOCK: usize = 4;
/// Most primitives in a leaf.
pub const MAX_LEAF: usize = 16;
/// Most primitives in a leaf of [`SCALAR`] primitives only (its count has three bits).
pub const MAX_SCALAR_LEAF: usize = 7;
/// Cost of a traversal step relative to one block test, in the SAH.
const TRAVERSAL_COST: f32 = 0.5;

/// Blocks needed for `n` primitives.
#[inline(always)]
pub fn blocks(n: usize) -> usize {
    n.div_ceil(BLOCK)
}

/// Marks, in a [`BuildPrimitive`]'s index, a primitive that the leaf tests alone (a shape other
/// than a triangle): the SAH counts it as one test, not a quarter block.
pub const SCALAR: u32 = 1 << 31;

/// Primitive counts packed in one integer: triangles in the low 32 bits, [`SCALAR`] primitives
/// in the high ones.
#[inline(always)]
fn count_of(index: u32) -> u64 {
    if index & SCALAR == 0 { 1 } else { 1 << 32 }
}

/// Whether `n` primitives counted in `c` may form a leaf.
#[inline(always)]
fn leaf_allowed(n: usize, c: u64) -> bool {
    n <= MAX_LEAF && (c & 0xFFFF_FFFF != 0 || n <= MAX_SCALAR_LEAF)
}

/// The SAH cost, in block tests, of a leaf holding the primitives counted in `c`.
#[inline(always)]
fn leaf_cost(c: u64) -> f32 {
    (blocks((c & 0xFFFF_FFFF) as usize) + (c >> 32) as usize) as f32
}
/// Subtrees with more primitives than this are built on separate rayon tasks.
const PARALLEL_THRESHOLD: usize = 4096;
/// Depth past which splits are by index (median), so that no tree is deeper than
/// MAX_SAH_DEPTH + log2(n) levels.
const MAX_SAH_DEPTH: usize = 48;
/// A bound on the depth of any binary tree built here (n < 2^32 primitives).
pub const MAX_DEPTH: usize = MAX_SAH_DEPTH + 33;

/// A node of the binary tree.
pub(super) enum BuildNode {
    /// Primitives `first..first + count` of the leaf order.
    Leaf { bounds: Aabb, first: usize, count: usize },
    /// Two subtrees.
    Interior { bounds: Aabb, children: Box<[BuildNode; 2]> },
}

impl BuildNode {
    pub(super) fn bounds(&self) -> Aabb {
        match self {
            BuildNode::Leaf { bounds, .. } | BuildNode::Interior { bounds, .. } => *bounds,
        }
    }
}

/// A primitive as the build sees it. The records are partitioned in place, so every pass
/// over a node's primitives reads one contiguous run (no gathers through an index array).
#[derive(Clone, Copy, Debug)]
pub(super) struct BuildPrimitive {
    pub bounds: Box6,
    pub centroid: Vec3,
    pub index: u32,
}

impl BuildPrimitive {
    pub(super) fn new(index: u32, bounds: Aabb) -> BuildPrimitive {
        BuildPrimitive { bounds: Box6::of(&bounds), centroid: bounds.centroid(), index }
    }
}

/// A box as six lanes that all shrink under union: the lower corner and the negated upper
/// corner, so that a union is one lane-wise minimum (`minps` and a pair; with the corners as
/// two `Vec3`s, one register mixes minima and maxima and each union costs compares, shuffles
/// and blends). The build's boxes (records, bins, sweeps) are all of this form.
#[derive(Clone, Copy, Debug)]
pub(super) struct Box6([f32; 6]);

impl Box6 {
    /// The empty box (every lane +∞).
    const EMPTY: Box6 = Box6([f32::INFINITY; 6]);

    fn of(b: &Aabb) -> Box6 {
        Box6([b.min.x, b.min.y, b.min.z, -b.max.x, -b.max.y, -b.max.z])
    }

    /// The box around one point.
    #[inline(always)]
    fn point(p: Vec3) -> Box6 {
        Box6([p.x, p.y, p.z, -p.x, -p.y, -p.z])
    }

    fn aabb(&self) -> Aabb {
        let l = &self.0;
        Aabb { min: vec3(l[0], l[1], l[2]), max: vec3(-l[3], -l[4], -l[5]) }
    }

    /// Union (boxes hold no NaN, so a comparison per lane is `minps`).
    #[inline(always)]
    fn union(self, o: Box6) -> Box6 {
        Box6(std::array::from_fn(|i| if self.0[i] < o.0[i] { self.0[i] } else { o.0[i] }))
    }

    /// Lower corner on axis `a`.
    #[inline(always)]
    fn min(&self, a: usize) -> f32 {
        self.0[a]
    }

    /// Extent on axis `a` (negative for the empty box).
    #[inline(always)]
    fn extent(&self, a: usize) -> f32 {
        -self.0[a + 3] - self.0[a]
    }

    /// Surface area (0 for the empty box), as [`Aabb::surface_area`].
    #[inline(always)]
    fn surface_area(&self) -> f32 {
        let d = [self.extent(0), self.extent(1), self.extent(2)];
        if d[0] < 0.0 || d[1] < 0.0 || d[2] < 0.0 {
            return 0.0;
        }
        2.0 * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0])
    }
}

/// Builds the subtree over `prims`, which start at position `first` of the leaf order, at
/// `depth` below the root.
pub(super) fn build_recursive(prims: &mut [BuildPrimitive], first: usize, depth: usize) -> BuildNode {
    let extent = Extent::of(prims);
    build_node(prims, first, depth, extent)
}

/// [`build_recursive`] for a node whose [`Extent`] is known (the partition that made the node
/// gathered it, so no node makes a pass of its own for it).
fn build_node(prims: &mut [BuildPrimitive], first: usize, depth: usize, extent: Extent) -> BuildNode {
    let Extent { bounds: boxed, centroids: centroid_bounds, count } = extent;
    let bounds = boxed.aabb();
    let n = prims.len();
    if n == 1 {
        return BuildNode::Leaf { bounds, first, count: 1 };
    }
    let split = match n {
        // Past MAX_SAH_DEPTH, median splits bound the depth (and so the traversal stack).
        _ if depth >= MAX_SAH_DEPTH => None,
        // Bin arrays sized to the node: most nodes of a big tree are small, and the arrays are
        // initialised on every call.
        0..=4 => find_split::<4>(prims, &boxed, &centroid_bounds),
        5..=8 => find_split::<8>(prims, &boxed, &centroid_bounds),
        _ => find_split::<BINS>(prims, &boxed, &centroid_bounds),
    };
    let (mid, sides) = match split {
        Some((axis, binning, bin, cost)) if !leaf_allowed(n, count) || cost < leaf_cost(count) => {
            let (mid, left, right) = partition(prims, |p| binning.bin(p.centroid[axis]) <= bin);
            if mid == 0 || mid == n { (n / 2, None) } else { (mid, Some((left, right))) }
        }
        _ if leaf_allowed(n, count) => return BuildNode::Leaf { bounds, first, count: n },
        // All centroids coincide, or the tree is deep: split by index.
        _ => (n / 2, None),
    };
    let (left, right) = prims.split_at_mut(mid);
    let (le, re) = sides.unwrap_or_else(|| (Extent::of(left), Extent::of(right)));
    let (a, b) = if n > PARALLEL_THRESHOLD {
        rayon::join(|| build_node(left, first, depth + 1, le), || build_node(right, first + mid, depth + 1, re))
    } else {
        (build_node(left, first, depth + 1, le), build_node(right, first + mid, depth + 1, re))
    };
    BuildNode::Interior { bounds, children: Box::new([a, b]) }
}

/// Frees a binary tree, its upper levels' subtrees on rayon tasks (one allocation per interior
/// node: freed one after another, the 1M-triangle tree took about 30 ms, on two threads 20).
pub(super) fn drop_tree(node: BuildNode) {
    fn drop_at(node: BuildNode, depth: usize) {
        if let BuildNode::Interior { children, .. } = node {
            let [a, b] = *children;
            if depth < PARALLEL_DROP_DEPTH {
                rayon::join(|| drop_at(a, depth + 1), || drop_at(b, depth + 1));
            } else {
                drop((a, b));
            }
        }
    }
    drop_at(node, 0)
}

/// Levels of a binary tree whose subtrees [`drop_tree`] frees on tasks of their own.
const PARALLEL_DROP_DEPTH: usize = 6;

/// What a node needs to know of its primitives: their bounds, the bounds of their centroids
/// and their packed counts.
#[derive(Clone, Copy)]
struct Extent {
    bounds: Box6,
    centroids: Box6,
    count: u64,
}

impl Extent {
    const EMPTY: Extent = Extent { bounds: Box6::EMPTY, centroids: Box6::EMPTY, count: 0 };

    /// Adds one primitive.
    #[inline(always)]
    fn add(&mut self, p: &BuildPrimitive) {
        self.bounds = self.bounds.union(p.bounds);
        self.centroids = self.centroids.union(Box6::point(p.centroid));
        self.count += count_of(p.index);
    }

    fn of(prims: &[BuildPrimitive]) -> Extent {
        let mut e = Extent::EMPTY;
        for p in prims {
            e.add(p);
        }
        e
    }
}

/// Maps centroid coordinates on one axis to bins: bin = ⌊(c − lo)·scale⌋, clamped.
#[derive(Clone, Copy)]
struct Binning {
    lo: f32,
    scale: f32,
    last: f32,
}

impl Binning {
    fn new(lo: f32, extent: f32, bins: usize) -> Binning {
        Binning { lo, scale: if extent > 0.0 { bins as f32 / extent } else { 0.0 }, last: (bins - 1) as f32 }
    }
    #[inline(always)]
    fn bin(&self, c: f32) -> usize {
        // ⌊x⌋ as round(x − ½) clamped to [0, last] as a float (a NaN goes to the last bin), the
        // rounding done by adding 2²³, whose mantissa then holds the integer: no float-to-int
        // conversion and its saturation fixups. (An exact integer x may land one bin lower, in
        // find_split and partition alike.)
        let x = (c - self.lo) * self.scale - 0.5;
        let x = if x < self.last { x } else { self.last };
        let x = if x > 0.0 { x } else { 0.0 };
        ((x + 8_388_608.0).to_bits() & 0x7f_ffff) as usize
    }
}

/// The cheapest SAH split over all three axes: (axis, last bin of the left side, cost relative
/// to one block test). `None` when the centroids do not spread on any axis. One pass over
/// the primitives bins all three axes.
fn find_split<const B: usize>(prims: &[BuildPrimitive], bounds: &Box6, centroid_bounds: &Box6) -> Option<(usize, Binning, usize, f32)> {
    const { assert!(B.is_power_of_two()) };
    let extent = [0, 1, 2].map(|a| centroid_bounds.extent(a));
    // A small node gets as many bins as primitives: the sweeps below cost per bin, and most
    // nodes of a big tree are small.
    let nb = prims.len().clamp(2, B);
    let binning = [0, 1, 2].map(|a| Binning::new(centroid_bounds.min(a), extent[a], nb));
    let mut counts = [[0u64; B]; 3];
    let mut boxes = [[Box6::EMPTY; B]; 3];
    for p in prims {
        let (c, b) = (p.centroid, p.bounds);
        for axis in 0..3 {
            // The bin is below nb ≤ B, a power of two: the mask changes nothing but lets the
            // compiler drop the bounds checks.
            let i = binning[axis].bin(c[axis]) & (B - 1);
            counts[axis][i] += count_of(p.index);
            boxes[axis][i] = boxes[axis][i].union(b);
        }
    }
    let mut best: Option<(usize, Binning, usize, f32)> = None;
    let parent_area = bounds.surface_area().max(f32::MIN_POSITIVE);
    for axis in 0..3 {
        if extent[axis] <= 0.0 {
            continue;
        }
        let (counts, boxes) = (&counts[axis], &boxes[axis]);
        // Sweep from the right to get suffix areas, then from the left.
        let mut right_area = [0.0f32; B];
        let mut right_count = [0u64; B];
        let (mut acc, mut cnt) = (Box6::EMPTY, 0);
        for i in (1..nb).rev() {
            acc = acc.union(boxes[i]);
            cnt += counts[i];
            right_area[i] = acc.surface_area();
            right_count[i] = cnt;
        }
        let (mut acc, mut cnt) = (Box6::EMPTY, 0);
        for i in 0..nb - 1 {
            acc = acc.union(boxes[i]);
            cnt += counts[i];
            if cnt == 0 || right_count[i + 1] == 0 {
                continue;
            }
            let cost = TRAVERSAL_COST + (leaf_cost(cnt) * acc.surface_area() + leaf_cost(right_count[i + 1]) * right_area[i + 1]) / parent_area;
            if best.is_none_or(|b| cost < b.3) {
                best = Some((axis, binning[axis], i, cost));
            }
        }
    }
    best
}

/// Moves the elements satisfying `pred` to the front; returns their count and the extents of
/// the two sides, each element added to the side it ends on. Hoare's scheme: a pair is
/// swapped only when both are on the wrong side.
fn partition(v: &mut [BuildPrimitive], pred: impl Fn(&BuildPrimitive) -> bool) -> (usize, Extent, Extent) {
    let (mut left, mut right) = (Extent::EMPTY, Extent::EMPTY);
    let (mut i, mut j) = (0, v.len());
    loop {
        while i < j && pred(&v[i]) {
            left.add(&v[i]);
            i += 1;
        }
        while i < j && !pred(&v[j - 1]) {
            right.add(&v[j - 1]);
            j -= 1;
        }
        if i >= j {
            return (i, left, right);
        }
        v.swap(i, j - 1);
        left.add(&v[i]);
        right.add(&v[j - 1]);
        i += 1;
        j -= 1;
    }
}

