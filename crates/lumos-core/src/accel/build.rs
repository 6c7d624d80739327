//! The binned SAH build of a binary hierarchy (Wald 2007, "On fast construction of SAH-based
//! bounding volume hierarchies"; PBR book 3rd ed. §4.3), parallel over subtrees with rayon. The
//! binary tree is then collapsed into the wide BVH of [`super::bvh`].

use super::Aabb;
use crate::math::Vec3;

const BINS: usize = 16;
/// Most primitives in a leaf.
pub const MAX_LEAF: usize = 4;
/// Cost of a traversal step relative to one primitive test, in the SAH.
const TRAVERSAL_COST: f32 = 0.5;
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

/// Primitive bounds and their centroids.
pub(super) struct BuildInput<'a> {
    pub bounds: &'a [Aabb],
    pub centroids: &'a [Vec3],
}

/// Builds the subtree over `prims`, which start at position `first` of the leaf order, at
/// `depth` below the root.
pub(super) fn build_recursive(input: &BuildInput, prims: &mut [u32], first: usize, depth: usize) -> BuildNode {
    let bounds = prims.iter().fold(Aabb::EMPTY, |b, &p| b.union(input.bounds[p as usize]));
    let n = prims.len();
    if n == 1 {
        return BuildNode::Leaf { bounds, first, count: 1 };
    }
    let centroid_bounds = prims.iter().fold(Aabb::EMPTY, |b, &p| b.grow(input.centroids[p as usize]));
    // Past MAX_SAH_DEPTH, median splits bound the depth (and so the traversal stack).
    let split = if depth < MAX_SAH_DEPTH { find_split(input, prims, &bounds, &centroid_bounds) } else { None };
    let mid = match split {
        Some((axis, bin, cost)) if n > MAX_LEAF || cost < n as f32 => {
            let (lo, extent) = (centroid_bounds.min[axis], centroid_bounds.diagonal()[axis]);
            let mid = partition(prims, |p| bin_index(input.centroids[p as usize][axis], lo, extent) <= bin);
            if mid == 0 || mid == n { n / 2 } else { mid }
        }
        _ if n <= MAX_LEAF => return BuildNode::Leaf { bounds, first, count: n },
        // All centroids coincide, or the tree is deep: split by index.
        _ => n / 2,
    };
    let (left, right) = prims.split_at_mut(mid);
    let (a, b) = if n > PARALLEL_THRESHOLD {
        rayon::join(|| build_recursive(input, left, first, depth + 1), || build_recursive(input, right, first + mid, depth + 1))
    } else {
        (build_recursive(input, left, first, depth + 1), build_recursive(input, right, first + mid, depth + 1))
    };
    BuildNode::Interior { bounds, children: Box::new([a, b]) }
}

#[inline]
fn bin_index(c: f32, lo: f32, extent: f32) -> usize {
    (((c - lo) / extent * BINS as f32) as usize).min(BINS - 1)
}

/// The cheapest SAH split over all three axes: (axis, last bin of the left side, cost relative
/// to one primitive test). `None` when the centroids do not spread on any axis.
fn find_split(input: &BuildInput, prims: &[u32], bounds: &Aabb, centroid_bounds: &Aabb) -> Option<(usize, usize, f32)> {
    let extent = centroid_bounds.diagonal();
    let mut best: Option<(usize, usize, f32)> = None;
    let parent_area = bounds.surface_area().max(f32::MIN_POSITIVE);
    for axis in 0..3 {
        if extent[axis] <= 0.0 {
            continue;
        }
        let mut counts = [0usize; BINS];
        let mut boxes = [Aabb::EMPTY; BINS];
        for &p in prims {
            let b = bin_index(input.centroids[p as usize][axis], centroid_bounds.min[axis], extent[axis]);
            counts[b] += 1;
            boxes[b] = boxes[b].union(input.bounds[p as usize]);
        }
        // Sweep from the right to get suffix areas, then from the left.
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for i in (1..BINS).rev() {
            acc = acc.union(boxes[i]);
            cnt += counts[i];
            right_area[i] = acc.surface_area();
            right_count[i] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for i in 0..BINS - 1 {
            acc = acc.union(boxes[i]);
            cnt += counts[i];
            if cnt == 0 || right_count[i + 1] == 0 {
                continue;
            }
            let cost = TRAVERSAL_COST + (cnt as f32 * acc.surface_area() + right_count[i + 1] as f32 * right_area[i + 1]) / parent_area;
            if best.is_none_or(|b| cost < b.2) {
                best = Some((axis, i, cost));
            }
        }
    }
    best
}

/// Moves the elements satisfying `pred` to the front; returns their count.
fn partition(v: &mut [u32], pred: impl Fn(u32) -> bool) -> usize {
    let mut i = 0;
    for j in 0..v.len() {
        if pred(v[j]) {
            v.swap(i, j);
            i += 1;
        }
    }
    i
}

