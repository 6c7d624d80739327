//! Light sources: ambient, directional, point, spot, photometric (a point light with a measured
//! profile) and area (emissive surfaces).

mod area;
mod emit;
mod environment;
mod goniometric;
mod punctual;

pub use area::{AreaLight, AreaLightSample};
pub use emit::{sky_ray_origin, Emission};
pub use environment::{Environment, EnvironmentSample};
pub use goniometric::{Photometry, Profile};
pub use punctual::{range_window, smoothstep, Directional, Point, Spot};

use crate::math::PI;
use crate::spectrum::Spectral;

/// A light source of the scene.
#[derive(Clone, Debug)]
pub enum Light {
    /// Constant ambient intensity I_A, reflected by K_A (ignored by `path`).
    Ambient(Spectral),
    /// A directional light.
    Directional(Directional),
    /// A point or spot light.
    Point(Point),
    /// An emissive object.
    Area(AreaLight),
}

impl Light {
    /// Emitted power in the renderer's units (mean over channels), for choosing lights in
    /// proportion to it; `scene_radius` bounds the scene (a directional light's flux crosses a
    /// disc of that radius). A light of intensity I radiates π·I per steradian (docs/scene-format.md, "Units").
    pub fn power(&self, scene_radius: f32) -> f32 {
        match self {
            Light::Ambient(_) => 0.0,
            Light::Directional(d) => d.intensity.rgb.average() * PI * PI * scene_radius * scene_radius,
            // A profile's ∫ I dω is its flux in lumens (candela × sr), times `intensity`.
            Light::Point(Point { intensity, profile: Some(profile), .. }) => intensity.rgb.average() * PI * profile.flux_lm as f32,
            Light::Point(p) => {
                let solid_angle = p.spot.map_or(4.0 * PI, |s| 2.0 * PI * (1.0 - 0.5 * (s.cos_cutoff + s.cos_falloff_start)));
                p.intensity.rgb.average() * PI * solid_angle
            }
            Light::Area(a) => a.power().average(),
        }
    }

    /// The light's type as the scene format names it: `ambient`, `directional`, `point`, `spot`,
    /// `photometric` or `area`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Light::Ambient(_) => "ambient",
            Light::Directional(_) => "directional",
            Light::Point(Point { profile: Some(_), .. }) => "photometric",
            Light::Point(Point { spot: Some(_), .. }) => "spot",
            Light::Point(_) => "point",
            Light::Area(_) => "area",
        }
    }
}
