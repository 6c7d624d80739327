//! Acceleration structures: boxes, the SAH build and the wide bounding volume hierarchy over
//! all primitives with its SIMD box-test kernel.

mod aabb;
mod build;
mod bvh;
mod simd;

pub use aabb::Aabb;
pub use bvh::{Bvh, BvhNode};
pub use simd::{hit4, hit4_scalar, BoxRay, Boxes4};
