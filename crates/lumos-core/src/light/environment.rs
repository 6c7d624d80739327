//! Image-based environment light: an equirectangular (latitude-longitude) radiance map at
//! infinity, importance-sampled by a 2D piecewise-constant distribution over texels weighted by
//! brightness × sin θ (PBR book 3rd ed. §14.2.4). `"background": {"image": "sky.exr", "rotate": 90}`.
//!
//! Mapping: u = φ/2π with φ = atan2(z, x) + rotation about +y, v = θ/π with θ from +y (up);
//! texel row 0 is the top (v = 0, straight up). A direction's radiance is its texel's (nearest).
//! Pdf per solid angle of a direction: p(u, v) / (2π² sin θ), p the texel density on [0,1]².

use crate::color::Color;
use crate::spectrum::rgb2spec::Illuminant;
use crate::spectrum::{Sampled, Wavelengths};
use crate::math::{vec3, Vec3, PI};
use crate::sampling::Distribution1d;

/// An environment map.
#[derive(Clone, Debug)]
pub struct Environment {
    width: usize,
    height: usize,
    pixels: Vec<Color>,
    rotation: f32,
    rows: Distribution1d,
    columns: Vec<Option<Distribution1d>>,
    average: Color,
}

/// A sampled direction toward the environment.
#[derive(Clone, Copy, Debug)]
pub struct EnvironmentSample {
    /// Unit direction toward the environment.
    pub direction: Vec3,
    /// Radiance arriving from it.
    pub radiance: Sampled,
    /// Pdf per solid angle.
    pub pdf: f32,
}

/// A texel as radiance at `w` (upsampled as an emission in spectral mode).
#[inline]
fn radiance(c: Color, w: &Wavelengths) -> Sampled {
    if w.spectral { Illuminant::new(c).sample(w) } else { Sampled::from_rgb(c) }
}

impl Environment {
    /// From `width × height` texels (row-major, top row first) and a rotation about +y in
    /// degrees; `None` for an empty or all-black map or a non-finite texel.
    pub fn new(width: usize, height: usize, pixels: Vec<Color>, rotate_degrees: f32) -> Option<Environment> {
        if width == 0 || height == 0 || pixels.len() != width * height || pixels.iter().any(|c| !c.is_finite() || c.r < 0.0 || c.g < 0.0 || c.b < 0.0) {
            return None;
        }
        let mut row_weights = Vec::with_capacity(height);
        let mut columns = Vec::with_capacity(height);
        for y in 0..height {
            let sin_theta = (PI * (y as f32 + 0.5) / height as f32).sin();
            let weights: Vec<f32> = pixels[y * width..(y + 1) * width].iter().map(|c| c.max_channel() * sin_theta).collect();
            row_weights.push(weights.iter().sum::<f32>());
            columns.push(Distribution1d::new(&weights));
        }
        let rows = Distribution1d::new(&row_weights)?;
        // Mean radiance over the sphere: texels weighted by their solid angle (∝ sin θ).
        let mut sum = Color::BLACK;
        let mut wsum = 0.0;
        for y in 0..height {
            let s = (PI * (y as f32 + 0.5) / height as f32).sin();
            for x in 0..width {
                sum += pixels[y * width + x] * s;
            }
            wsum += s * width as f32;
        }
        Some(Environment { width, height, pixels, rotation: rotate_degrees.to_radians(), rows, columns, average: sum / wsum })
    }

    /// Width and height in pixels (a back end of its own uploads the map: the GPU's).
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Pixel (x, y), row 0 at the top (θ = 0, straight up).
    pub fn pixel(&self, x: usize, y: usize) -> Color {
        self.pixels[y * self.width + x]
    }

    /// The turn about +y, in radians.
    pub fn rotation(&self) -> f32 {
        self.rotation
    }

    /// The distribution [`Environment::sample`] picks rows by, and row y's over its columns
    /// (`None`: the row is black).
    pub fn distributions(&self) -> (&Distribution1d, &[Option<Distribution1d>]) {
        (&self.rows, &self.columns)
    }

    /// Mean radiance over all directions.
    pub fn average(&self) -> Color {
        self.average
    }

    fn uv(&self, d: Vec3) -> [f32; 2] {
        let d = d.normalize();
        let mut phi = d.z.atan2(d.x) - self.rotation;
        phi = phi.rem_euclid(2.0 * PI);
        [phi / (2.0 * PI), d.y.clamp(-1.0, 1.0).acos() / PI]
    }

    fn texel(&self, uv: [f32; 2]) -> (usize, usize) {
        (((uv[0] * self.width as f32) as usize).min(self.width - 1), ((uv[1] * self.height as f32) as usize).min(self.height - 1))
    }

    /// Radiance arriving from direction `d`.
    pub fn eval(&self, d: Vec3, w: &Wavelengths) -> Sampled {
        let (x, y) = self.texel(self.uv(d));
        radiance(self.pixels[y * self.width + x], w)
    }

    /// Pdf per solid angle of [`Environment::sample`] returning `d`.
    pub fn pdf(&self, d: Vec3) -> f32 {
        let uv = self.uv(d);
        let (x, y) = self.texel(uv);
        // sin θ from the direction itself: acos loses it near the poles.
        let n = d.normalize();
        let sin_theta = (n.x * n.x + n.z * n.z).sqrt();
        let Some(col) = &self.columns[y] else { return 0.0 };
        if sin_theta <= 0.0 {
            return 0.0;
        }
        let p_uv = self.rows.probability(y) * col.probability(x) * (self.width * self.height) as f32;
        p_uv / (2.0 * PI * PI * sin_theta)
    }

    /// A direction drawn in proportion to brightness × sin θ.
    pub fn sample(&self, u: [f32; 2], w: &Wavelengths) -> Option<EnvironmentSample> {
        let (y, p_row, v_in) = self.rows.sample(u[0]);
        let (x, p_col, u_in) = self.columns[y].as_ref()?.sample(u[1]);
        let (uu, vv) = ((x as f32 + u_in) / self.width as f32, (y as f32 + v_in) / self.height as f32);
        let theta = vv * PI;
        let phi = uu * 2.0 * PI + self.rotation;
        let sin_theta = theta.sin();
        if sin_theta <= 0.0 {
            return None;
        }
        let direction = vec3(sin_theta * phi.cos(), theta.cos(), sin_theta * phi.sin());
        let pdf = p_row * p_col * (self.width * self.height) as f32 / (2.0 * PI * PI * sin_theta);
        Some(EnvironmentSample { direction, radiance: radiance(self.pixels[y * self.width + x], w), pdf })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Sampler;

    #[test]
    fn sampled_pdf_matches_pdf_and_integrates_to_one() {
        // A map with a bright spot and a gradient; E[1/pdf] = 4π (the sphere's solid angle).
        let (w, h) = (32, 16);
        let pixels: Vec<Color> = (0..w * h).map(|i| if i == 5 * w + 7 { Color::grey(50.0) } else { Color::grey(0.1 + (i % w) as f32 / w as f32) }).collect();
        let env = Environment::new(w, h, pixels, 30.0).unwrap();
        let mut s = Sampler::new(2, 0, 0, 0, 1);
        let n = 200_000;
        let mut inv = 0.0f64;
        for _ in 0..n {
            let e = env.sample(s.next_2d(), &Wavelengths::RGB).unwrap();
            assert!((env.pdf(e.direction) - e.pdf).abs() <= 1e-2 * e.pdf, "{} vs {}", env.pdf(e.direction), e.pdf);
            assert_eq!(env.eval(e.direction, &Wavelengths::RGB), e.radiance);
            inv += 1.0 / e.pdf as f64;
        }
        let estimate = inv / n as f64;
        assert!((estimate - 4.0 * std::f64::consts::PI).abs() < 0.02 * 4.0 * std::f64::consts::PI, "∫dω = {estimate}");
    }

    #[test]
    fn rotation_turns_the_map_about_up() {
        let (w, h) = (8, 4);
        let mut pixels = vec![Color::grey(0.1); w * h];
        pixels[w + 2] = Color::grey(9.0);
        let env = Environment::new(w, h, pixels.clone(), 0.0).unwrap();
        let turned = Environment::new(w, h, pixels, 90.0).unwrap();
        let d = vec3((2.5 / 8.0 * 2.0 * PI).cos() * (1.5 / 4.0 * PI).sin(), (1.5 / 4.0 * PI).cos(), (2.5 / 8.0 * 2.0 * PI).sin() * (1.5 / 4.0 * PI).sin());
        assert_eq!(env.eval(d, &Wavelengths::RGB).0[0], 9.0);
        let r = 90f32.to_radians();
        let rotated = vec3(d.x * r.cos() - d.z * r.sin(), d.y, d.x * r.sin() + d.z * r.cos());
        assert_eq!(turned.eval(rotated, &Wavelengths::RGB).0[0], 9.0);
    }
}
