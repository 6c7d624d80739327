//! lumos-core: the lumos renderer as a library — geometry, the BVH, sampling, materials,
//! lights, cameras, the film and the integrators. No serde and no file I/O: scenes are built
//! through [`scene::SceneBuilder`] (the `lumos-scene` crate does it from JSON).
//!
//! One sample ray, end to end: [`render::render`] takes a tile, a pixel and a sample index →
//! [`sampler::Sampler`] seeded from (seed, pixel, index) → [`camera::Camera::generate_ray`] →
//! [`integrator::Integrator::li`] → [`scene::Scene::intersect`] → the film tile → merged in order.

// `!(x > 0.0)` is how this crate says "not positive, or NaN": the point of those tests.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod alloc;
pub mod bsdf;
pub mod camera;
pub mod color;
pub mod film;
pub mod integrator;
pub mod light;
pub mod math;
pub mod perturb;
pub mod render;
pub mod response;
pub mod sampler;
pub mod sampling;
pub mod scene;
pub mod spectrum;
pub mod shape;
pub mod sobol;
pub mod texture;

pub use color::{Color, Rgb};
