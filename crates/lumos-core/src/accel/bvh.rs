//! Bounding volume hierarchy: binned SAH build (Wald 2007, "On fast construction of SAH-based
//! bounding volume hierarchies"; PBR book 3rd ed. §4.3), parallel over subtrees with rayon,
//! flattened depth-first into 32-byte nodes and traversed front to back with a fixed stack.

use super::Aabb;
use crate::math::{vec3, Ray, Vec3};

const BINS: usize = 16;
const MAX_LEAF: usize = 4;
/// Cost of a traversal step relative to one primitive test, in the SAH.
const TRAVERSAL_COST: f32 = 0.5;
/// Subtrees with more primitives than this are built on separate rayon tasks.
const PARALLEL_THRESHOLD: usize = 4096;

/// A flattened node: an interior node's first child follows it, its second is at `offset`;
/// a leaf holds primitives `offset..offset + count` of [`Bvh::primitives`].
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct BvhNode {
    min: [f32; 3],
    offset: u32,
    max: [f32; 3],
    count: u16,
    axis: u16,
}

/// The hierarchy over primitives given by their bounds.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<BvhNode>,
    /// Primitive indices in leaf order.
    primitives: Vec<u32>,
}

enum BuildNode {
    Leaf { bounds: Aabb, first: usize, count: usize },
    Interior { bounds: Aabb, axis: usize, children: Box<[BuildNode; 2]> },
}

struct BuildInput<'a> {
    bounds: &'a [Aabb],
    centroids: &'a [Vec3],
}

impl Bvh {
    /// Builds over the primitives `0..bounds.len()`.
    pub fn build(bounds: &[Aabb]) -> Bvh {
        use rayon::prelude::*;
        if bounds.is_empty() {
            return Bvh::default();
        }
        let centroids: Vec<Vec3> = bounds.par_iter().map(|b| b.centroid()).collect();
        let mut primitives: Vec<u32> = (0..bounds.len() as u32).collect();
        let input = BuildInput { bounds, centroids: &centroids };
        let root = build_recursive(&input, &mut primitives, 0);
        let mut nodes = Vec::with_capacity(2 * bounds.len() / MAX_LEAF + 1);
        flatten(&root, &mut nodes);
        Bvh { nodes, primitives }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Primitive indices in leaf order.
    pub fn primitives(&self) -> &[u32] {
        &self.primitives
    }

    /// Bounds of everything.
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| Aabb { min: Vec3::from_array(n.min), max: Vec3::from_array(n.max) })
    }

    /// Visits the primitives whose boxes the ray enters, nearer boxes first. `test(prim, ray)`
    /// intersects one primitive, shortening `ray.t_max` on a hit and returning true; with
    /// `any_hit` the traversal stops at the first hit (shadow rays). Returns whether anything was
    /// hit. Both children's boxes are tested at their parent, so only entered nodes are visited.
    #[inline]
    pub fn traverse(&self, ray: &mut Ray, any_hit: bool, mut test: impl FnMut(u32, &mut Ray) -> bool) -> bool {
        let Some(root) = self.nodes.first() else { return false };
        let inv_d = vec3(1.0 / ray.d.x, 1.0 / ray.d.y, 1.0 / ray.d.z);
        if node_box(root).hit(ray.o, inv_d, ray.t_max).is_none() {
            return false;
        }
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        let mut current = 0usize;
        let mut hit = false;
        loop {
            let node = &self.nodes[current];
            if node.count > 0 {
                let first = node.offset as usize;
                for &prim in &self.primitives[first..first + node.count as usize] {
                    if test(prim, ray) {
                        hit = true;
                        if any_hit {
                            return true;
                        }
                    }
                }
            } else {
                let (a, b) = (current + 1, node.offset as usize);
                let ta = node_box(&self.nodes[a]).hit(ray.o, inv_d, ray.t_max);
                let tb = node_box(&self.nodes[b]).hit(ray.o, inv_d, ray.t_max);
                match (ta, tb) {
                    (Some(ta), Some(tb)) => {
                        let (near, far) = if ta <= tb { (a, b) } else { (b, a) };
                        stack[sp] = far as u32;
                        sp += 1;
                        current = near;
                        continue;
                    }
                    (Some(_), None) => {
                        current = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        current = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop, skipping nodes that a closer hit found since has put out of reach.
            loop {
                if sp == 0 {
                    return hit;
                }
                sp -= 1;
                current = stack[sp] as usize;
                if !hit || node_box(&self.nodes[current]).hit(ray.o, inv_d, ray.t_max).is_some() {
                    break;
                }
            }
        }
    }
}

#[inline(always)]
fn node_box(n: &BvhNode) -> Aabb {
    Aabb { min: Vec3::from_array(n.min), max: Vec3::from_array(n.max) }
}

fn build_recursive(input: &BuildInput, prims: &mut [u32], first: usize) -> BuildNode {
    let bounds = prims.iter().fold(Aabb::EMPTY, |b, &p| b.union(input.bounds[p as usize]));
    let n = prims.len();
    if n == 1 {
        return BuildNode::Leaf { bounds, first, count: 1 };
    }
    let centroid_bounds = prims.iter().fold(Aabb::EMPTY, |b, &p| b.grow(input.centroids[p as usize]));
    let split = find_split(input, prims, &bounds, &centroid_bounds);
    let mid = match split {
        Some((axis, bin, cost)) if n > MAX_LEAF || cost < n as f32 => {
            let (lo, extent) = (centroid_bounds.min[axis], centroid_bounds.diagonal()[axis]);
            let mid = partition(prims, |p| bin_index(input.centroids[p as usize][axis], lo, extent) <= bin);
            if mid == 0 || mid == n { n / 2 } else { mid }
        }
        _ if n <= MAX_LEAF => return BuildNode::Leaf { bounds, first, count: n },
        // All centroids coincide: split by index, the only way left to bound leaf size.
        _ => n / 2,
    };
    let axis = split.map_or(centroid_bounds.diagonal().max_dimension(), |s| s.0);
    let (left, right) = prims.split_at_mut(mid);
    let (a, b) = if n > PARALLEL_THRESHOLD {
        rayon::join(|| build_recursive(input, left, first), || build_recursive(input, right, first + mid))
    } else {
        (build_recursive(input, left, first), build_recursive(input, right, first + mid))
    };
    BuildNode::Interior { bounds, axis, children: Box::new([a, b]) }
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

fn flatten(node: &BuildNode, nodes: &mut Vec<BvhNode>) -> usize {
    let index = nodes.len();
    match node {
        BuildNode::Leaf { bounds, first, count } => {
            nodes.push(BvhNode { min: bounds.min.to_array(), max: bounds.max.to_array(), offset: *first as u32, count: *count as u16, axis: 0 });
        }
        BuildNode::Interior { bounds, axis, children } => {
            nodes.push(BvhNode { min: bounds.min.to_array(), max: bounds.max.to_array(), offset: 0, count: 0, axis: *axis as u16 });
            flatten(&children[0], nodes);
            let second = flatten(&children[1], nodes);
            nodes[index].offset = second as u32;
        }
    }
    index
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Sampler;
    use crate::sampling::square_to_uniform_sphere;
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
            let bvh = Bvh::build(&bounds);
            let mut sorted = bvh.primitives().to_vec();
            sorted.sort_unstable();
            assert!(sorted.iter().enumerate().all(|(i, &p)| i as u32 == p), "every primitive appears once");
            let mut s = Sampler::new(seed + 100, 0, 0, 0, 1);
            for _ in 0..2000 {
                let o = vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 14.0 - Vec3::splat(2.0);
                let d = square_to_uniform_sphere(s.next_2d());
                let brute = tris.iter().enumerate().filter_map(|(i, t)| intersect_triangle(*t, &Ray::new(o, d)).map(|h| (h.t, i))).min_by(|a, b| a.0.total_cmp(&b.0));
                let mut ray = Ray::new(o, d);
                let mut found = None;
                bvh.traverse(&mut ray, false, |p, r| match intersect_triangle(tris[p as usize], r) {
                    Some(h) => {
                        r.t_max = h.t;
                        found = Some((h.t, p as usize));
                        true
                    }
                    None => false,
                });
                assert_eq!(found.map(|f| f.0), brute.map(|b| b.0), "n={n}");
                let mut shadow = Ray::new(o, d);
                assert_eq!(bvh.traverse(&mut shadow, true, |p, r| intersect_triangle(tris[p as usize], r).is_some()), brute.is_some());
            }
        }
    }

    #[test]
    fn identical_centroids_still_bound_leaf_size() {
        let b = Aabb { min: Vec3::ZERO, max: Vec3::splat(1.0) };
        let bvh = Bvh::build(&vec![b; 1000]);
        assert!(bvh.node_count() >= 2 * 1000 / MAX_LEAF - 1);
        assert!(bvh.nodes.iter().all(|n| (n.count as usize) <= MAX_LEAF));
    }
}
