//! Light sources: ambient, directional, point, spot and area (emissive surfaces).

mod area;
mod punctual;

pub use area::{AreaLight, AreaLightSample};
pub use punctual::{smoothstep, Directional, Point, Spot};

use crate::color::Color;

/// A light source of the scene.
#[derive(Clone, Debug)]
pub enum Light {
    /// Constant ambient intensity I_A, reflected by K_A (ignored by `path`).
    Ambient(Color),
    /// A directional light.
    Directional(Directional),
    /// A point or spot light.
    Point(Point),
    /// An emissive object.
    Area(AreaLight),
}
