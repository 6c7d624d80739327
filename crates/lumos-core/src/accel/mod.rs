//! Acceleration structures: boxes, the SAH build and the wide bounding volume hierarchy over
//! all primitives with its SIMD kernels: eight boxes, and four triangles, at a time.

mod aabb;
mod build;
mod bvh;
mod simd;
mod small;
mod triangle4;

pub use aabb::Aabb;
pub use bvh::{Blocks, Bvh, BvhNode, LeafTest, NodeFormat, QuantisedNode, EMPTY_CHILD, IN_FLIGHT, LEAF_FLAG, PACKET, SCALAR_LEAF_FLAG, WIDTH};
pub use simd::{hit8_scalar, prefetch, BoxKernel, BoxRay, Boxes8, QBoxes8, LANES};
pub use small::{SmallHit, SmallPrimitive, SmallScene, SMALL_MAX_OTHERS, SMALL_MAX_ROWS};
pub use triangle4::{intersect4, intersect4_scalar, Hits4, TriangleBlock, EMPTY_LANE, NOT_TRIANGLE};
