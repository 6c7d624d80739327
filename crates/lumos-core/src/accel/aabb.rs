//! Axis-aligned bounding boxes (the ray/box test is the wide BVH's kernel, `simd.rs`).

use crate::math::{vec3, Vec3};

/// An axis-aligned box; the empty box has min = +∞, max = −∞.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Aabb::EMPTY
    }
}

impl Aabb {
    /// The empty box.
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };
    /// The box around one point.
    pub fn from_point(p: Vec3) -> Aabb {
        Aabb { min: p, max: p }
    }
    /// Union with a point.
    #[inline]
    pub fn grow(self, p: Vec3) -> Aabb {
        self.union(Aabb { min: p, max: p })
    }
    /// Union with a box. Boxes hold no NaN, so plain comparisons (single `minss`/`maxss`) do
    /// what `f32::min`/`max` would, without their NaN handling.
    #[inline]
    pub fn union(self, o: Aabb) -> Aabb {
        #[inline(always)]
        fn lo(a: f32, b: f32) -> f32 {
            if a < b { a } else { b }
        }
        #[inline(always)]
        fn hi(a: f32, b: f32) -> f32 {
            if a > b { a } else { b }
        }
        let (a, b) = (self.min, o.min);
        let min = vec3(lo(a.x, b.x), lo(a.y, b.y), lo(a.z, b.z));
        let (a, b) = (self.max, o.max);
        let max = vec3(hi(a.x, b.x), hi(a.y, b.y), hi(a.z, b.z));
        Aabb { min, max }
    }
    /// Centre.
    #[inline]
    pub fn centroid(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
    /// Extent per axis.
    #[inline]
    pub fn diagonal(&self) -> Vec3 {
        self.max - self.min
    }
    /// Surface area (0 for the empty box).
    #[inline]
    pub fn surface_area(&self) -> f32 {
        let d = self.diagonal();
        if d.x < 0.0 || d.y < 0.0 || d.z < 0.0 {
            return 0.0;
        }
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }
    /// True for the empty box.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }
}
