//! Light leaving the lights: emitted rays for light tracing and bidirectional path tracing
//! (issue #17; PBR book 3rd ed. §14.2 and §16.1: `Sample_Le`).
//!
//! A sample is a ray with the light it carries and the densities it was drawn with: per unit
//! area for its origin (1 for a point light, per unit area of a disc across the scene for the
//! lights at infinity) and per unit solid angle for its direction (1 for a directional light).
//! The path's starting throughput is `value · |cos θ| / (pdf_pos · pdf_dir)` (cos θ against the
//! emitting surface's normal; 1 without a surface), and its expectation over samples is the
//! light's radiant power. In lumos's units a punctual light of intensity I emits the radiant
//! intensity π·I (docs/scene-format.md, "Units"), an area light its radiance, a directional
//! light the irradiance π·I across its beam and the sky its radiance.
//!
//! Punctual lights are sampled uniformly in the directions they reach (the sphere; a spot's
//! cone), so that a non-zero emission always has a non-zero pdf. A point light's `attenuation`
//! and `range` are functions of the distance to the lit point and are not part of the emitted
//! ray: the integrator applies them to the first segment.

use super::{Light, Point};
use crate::math::{Frame, Vec3, PI};
use crate::sampling::{square_to_cosine_hemisphere, square_to_disc_concentric, square_to_uniform_sphere};
use crate::shape::{Mesh, Shape};
use crate::spectrum::{Sampled, Wavelengths};

/// An emitted ray ([`Light::sample_emission`]).
#[derive(Clone, Copy, Debug)]
pub struct Emission {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Unit direction it leaves along.
    pub direction: Vec3,
    /// The surface normal at the origin, turned toward `direction` (area lights only).
    pub normal: Option<Vec3>,
    /// Emitted radiance (area lights, the sky), radiant intensity π·I (punctual lights) or
    /// irradiance π·I (directional lights) along the ray.
    pub value: Sampled,
    /// Density of the origin per unit area (1 for a point light).
    pub pdf_pos: f32,
    /// Density of the direction per unit solid angle (1 for a directional light).
    pub pdf_dir: f32,
}

impl Emission {
    /// The throughput the light subpath starts with: value · |cos θ| / (pdf_pos · pdf_dir).
    pub fn throughput(&self) -> Sampled {
        let cos = self.normal.map_or(1.0, |n| n.dot(self.direction).abs());
        self.value * (cos / (self.pdf_pos * self.pdf_dir))
    }
}

/// A point sampled uniformly on the disc of radius `radius` about `centre` facing `axis`.
fn disc_point(centre: Vec3, axis: Vec3, radius: f32, u: [f32; 2]) -> Vec3 {
    let f = Frame::from_normal(axis);
    let [x, y] = square_to_disc_concentric(u);
    centre + (f.s * x + f.t * y) * radius
}

/// A direction uniform in the cone of half-angle acos(`cos_max`) about `axis`, and its pdf.
fn cone_direction(axis: Vec3, cos_max: f32, u: [f32; 2]) -> (Vec3, f32) {
    let cos = 1.0 - u[0] * (1.0 - cos_max);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    let f = Frame::from_normal(axis);
    ((f.s * (sin * phi.cos()) + f.t * (sin * phi.sin()) + f.n * cos).normalize(), 1.0 / (2.0 * PI * (1.0 - cos_max)))
}

impl Point {
    /// The radiant intensity π·I(ω) toward unit `w` (spot factor and profile, no distance terms).
    pub fn radiant_intensity(&self, w: Vec3, wl: &Wavelengths) -> Sampled {
        self.intensity.emission(wl) * (PI * self.angular(w))
    }
}

impl Light {
    /// An emitted ray; `centre` and `radius` bound the scene (the lights at infinity enter
    /// through a disc of that radius). `u_select` picks a primitive of an area light. `None`
    /// for an ambient light, and where the sample carries no light.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_emission(&self, centre: Vec3, radius: f32, u_select: f32, u_pos: [f32; 2], u_dir: [f32; 2], meshes: &[Mesh], wl: &Wavelengths) -> Option<Emission> {
        let e = match self {
            Light::Ambient(_) => return None,
            Light::Point(p) => {
                let (direction, pdf_dir) = match p.spot {
                    Some(s) => cone_direction(s.axis, s.cos_cutoff, u_dir),
                    None => (square_to_uniform_sphere(u_dir), 1.0 / (4.0 * PI)),
                };
                Emission { origin: p.position, direction, normal: None, value: p.radiant_intensity(direction, wl), pdf_pos: 1.0, pdf_dir }
            }
            Light::Directional(d) => {
                let direction = -d.to_light;
                let origin = disc_point(centre, d.to_light, radius, u_pos) + d.to_light * radius;
                Emission { origin, direction, normal: None, value: d.intensity.emission(wl) * PI, pdf_pos: 1.0 / (PI * radius * radius), pdf_dir: 1.0 }
            }
            Light::Area(a) => {
                let (index, prob) = match &a.by_area {
                    Some(dist) => dist.sample_discrete(u_select),
                    None => (0, 1.0),
                };
                let shape: &Shape = &a.shapes[index];
                let s = shape.sample_area(u_pos, meshes);
                let g = s.geometry;
                // Cosine-weighted about the emitting side (a two-sided light picks a side).
                let (n, u_dir, sides) = if a.two_sided {
                    if u_dir[0] < 0.5 { (g.ng, [2.0 * u_dir[0], u_dir[1]], 2.0) } else { (-g.ng, [2.0 * u_dir[0] - 1.0, u_dir[1]], 2.0) }
                } else {
                    (g.ng, u_dir, 1.0)
                };
                let local = square_to_cosine_hemisphere(u_dir);
                let direction = Frame::from_normal(n).to_world(local);
                let pdf_dir = local.z / PI / sides;
                if !(pdf_dir > 0.0) {
                    return None;
                }
                Emission { origin: g.p, direction, normal: Some(n), value: a.emission.emission(g.uv, wl), pdf_pos: s.pdf_area * prob, pdf_dir }
            }
        };
        (e.pdf_pos > 0.0 && e.pdf_dir > 0.0 && !e.value.is_black() && e.direction.is_finite()).then_some(e)
    }

    /// The densities ([`Emission::pdf_pos`], [`Emission::pdf_dir`]) with which
    /// [`Light::sample_emission`] draws the ray leaving `origin` (with `normal`, for area
    /// lights; its primitive's area pdf `pdf_area_point`) along `direction`.
    pub fn pdf_emission(&self, radius: f32, pdf_area_point: f32, normal: Option<Vec3>, direction: Vec3) -> (f32, f32) {
        match self {
            Light::Ambient(_) => (0.0, 0.0),
            Light::Point(p) => match p.spot {
                Some(s) => (1.0, if s.axis.dot(direction) >= s.cos_cutoff { 1.0 / (2.0 * PI * (1.0 - s.cos_cutoff)) } else { 0.0 }),
                None => (1.0, 1.0 / (4.0 * PI)),
            },
            Light::Directional(_) => (1.0 / (PI * radius * radius), 1.0),
            Light::Area(a) => {
                let cos = normal.map_or(0.0, |n| n.dot(direction));
                let cos = if a.two_sided { cos.abs() * 0.5 } else { cos.max(0.0) };
                (pdf_area_point, cos / PI)
            }
        }
    }
}

/// A point of the sky's entry disc and the sky's emitted ray for `direction` arriving from
/// the sky (the ray travels along −`direction`): the origin on the disc of radius `radius`
/// facing it, one scene radius beyond the centre; the pdf per unit area of the origin.
pub fn sky_ray_origin(centre: Vec3, radius: f32, direction: Vec3, u_pos: [f32; 2]) -> (Vec3, f32) {
    (disc_point(centre, direction, radius, u_pos) + direction * radius, 1.0 / (PI * radius * radius))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Color;
    use crate::light::{AreaLight, Directional, Spot};
    use crate::math::vec3;
    use crate::sampler::Sampler;
    use crate::shape::Quad;
    use crate::texture::Texture;

    /// The mean starting throughput is the light's radiant power: 4π·π·I for a point light,
    /// 2π(1 − cos cutoff)·π·I for a hard spot, π·L·A for a one-sided quad (2× two-sided), and
    /// π·I·π·R² through the disc of a directional light. These uniform emitters are sampled in
    /// proportion to their emission, so every sample's throughput is the power itself: the
    /// mean over 100 000 samples must match to rounding (1e-4), and the pdfs read back.
    #[test]
    fn emitted_power_is_the_lights_power() {
        let wl = &Wavelengths::RGB;
        let point = Light::Point(Point { position: Vec3::ZERO, intensity: Color::grey(2.0).into(), attenuation: [0.0, 0.0, 1.0], spot: None, range: None, profile: None });
        let cutoff = 30f32.to_radians().cos();
        let spot = Light::Point(Point { position: Vec3::ZERO, intensity: Color::grey(2.0).into(), attenuation: [0.0, 0.0, 1.0], spot: Some(Spot { axis: vec3(0.0, -1.0, 0.0), cos_cutoff: cutoff, cos_falloff_start: cutoff, exponent: 0.0 }), range: None, profile: None });
        let quad = |two_sided| {
            let q = Quad::new(vec3(-1.0, 2.0, -1.0), vec3(2.0, 0.0, 0.0), vec3(0.0, 0.0, 1.5));
            Light::Area(AreaLight::new(vec![Shape::Quad(Box::new(q.unwrap()))], &[], Texture::constant(Color::grey(3.0)), two_sided).unwrap())
        };
        let sun = Light::Directional(Directional { to_light: vec3(0.0, 1.0, 0.0), intensity: Color::grey(0.5).into() });
        let radius = 4.0;
        for (light, power) in [
            (point, 4.0 * PI * PI * 2.0),
            (spot, 2.0 * PI * (1.0 - cutoff) * PI * 2.0),
            (quad(false), PI * 3.0 * 3.0),
            (quad(true), 2.0 * PI * 3.0 * 3.0),
            (sun, PI * 0.5 * PI * radius * radius),
        ] {
            let mut s = Sampler::new(9, 0, 0, 0, 1);
            let n = 100_000;
            let mut sum = 0.0f64;
            for _ in 0..n {
                let (u, p, d) = (s.next_1d(), s.next_2d(), s.next_2d());
                if let Some(e) = light.sample_emission(Vec3::ZERO, radius, u, p, d, &[], wl) {
                    sum += e.throughput().0[0] as f64;
                    let (pp, pd) = light.pdf_emission(radius, e.pdf_pos, e.normal, e.direction);
                    assert!((pp - e.pdf_pos).abs() <= 1e-5 * pp && (pd - e.pdf_dir).abs() <= 1e-4 * pd.max(1.0), "{pp} {pd} vs {} {}", e.pdf_pos, e.pdf_dir);
                }
            }
            let mean = sum / n as f64;
            assert!((mean / power as f64 - 1.0).abs() < 1e-4, "{light:?}: {mean} vs {power}");
        }
    }
}
