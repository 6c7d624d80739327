//! Acceleration structures: boxes and the bounding volume hierarchy over all primitives.

mod aabb;
mod bvh;

pub use aabb::Aabb;
pub use bvh::{Bvh, BvhNode};
