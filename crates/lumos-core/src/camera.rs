//! Cameras: perspective (with an optional thin lens) and orthographic.
//!
//! `{"type": "perspective", "position": [0,1,5], "look_at": [0,1,0], "up": [0,1,0], "fov": 40}`
//! `fov` is the full vertical field of view. Film coordinates (x, y) run over [0,1]², x to the
//! right and y downward, as pixels do. Thin lens: PBR book 3rd ed. §6.2.3.
//!
//! Importance (for light tracing, PBR book 3rd ed. §16.1.1): a perspective camera's
//! W_e(ω) = 1 / (A · A_lens · cos⁴ θ) for a ray leaving the lens at angle θ to the view axis
//! inside the film, A = 4·half_width·half_height the film's area at distance 1 and A_lens the
//! lens area (1 for a pinhole), so that ∫ W_e cos θ dω over the film is 1 / A_lens: a pixel
//! value is then W·H ∫_pixel W_e cos θ L dω, the mean radiance over the pixel. An orthographic
//! camera sees along one direction only (a delta in direction): light paths cannot connect
//! to it, and it has no importance function.

use crate::math::{Ray, Vec3};
use crate::sampling::square_to_disc_concentric;

/// The camera's position and orientation.
#[derive(Clone, Copy, Debug)]
pub struct CameraFrame {
    /// Eye position.
    pub position: Vec3,
    /// Unit view direction.
    pub forward: Vec3,
    /// Unit vector to the right of the image.
    pub right: Vec3,
    /// Unit vector to the top of the image.
    pub up: Vec3,
}

impl CameraFrame {
    /// The frame looking from `position` at `look_at`; `None` if they coincide or `up` is
    /// parallel to the view direction.
    pub fn look_at(position: Vec3, look_at: Vec3, up: Vec3) -> Option<CameraFrame> {
        let forward = (look_at - position).normalize();
        let right = forward.cross(up);
        let len = right.length();
        if !forward.is_finite() || !(len > 1e-6 * up.length()) {
            return None;
        }
        let right = right / len;
        Some(CameraFrame { position, forward, right, up: right.cross(forward) })
    }
}

/// The projection.
#[derive(Clone, Copy, Debug)]
pub enum Projection {
    /// Perspective with half-extents of the image plane at distance 1.
    Perspective {
        /// tan(fov/2) · aspect.
        half_width: f32,
        /// tan(fov/2).
        half_height: f32,
        /// Lens radius (0: pinhole).
        aperture_radius: f32,
        /// Distance to the plane in focus.
        focus_distance: f32,
    },
    /// Orthographic with half-extents of the view in scene units.
    Orthographic {
        /// Half the visible width.
        half_width: f32,
        /// Half the visible height.
        half_height: f32,
    },
}

/// A light path's connection to the camera ([`Camera::sample_importance`]).
#[derive(Clone, Copy, Debug)]
pub struct CameraConnection {
    /// Unit direction from the path's point toward the lens point.
    pub wi: Vec3,
    /// Distance to the lens point.
    pub dist: f32,
    /// The lens point.
    pub lens_point: Vec3,
    /// The film point the connection lands on, in [0,1]², y down.
    pub film: [f32; 2],
    /// W_e of the ray from the lens point to the path's point.
    pub importance: f32,
    /// Pdf of the lens point, per unit solid angle at the path's point.
    pub pdf: f32,
    /// The camera's pdf per solid angle of emitting the ray from the lens point toward the
    /// path's point ([`Camera::pdf_importance`]'s second density).
    pub pdf_dir: f32,
}

/// A camera.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Position and orientation.
    pub frame: CameraFrame,
    /// Projection.
    pub projection: Projection,
}

impl Camera {
    /// Whether rays start on a lens (a thin-lens perspective camera), so that
    /// [`Camera::generate_ray`] reads its lens sample.
    pub fn has_lens(&self) -> bool {
        matches!(self.projection, Projection::Perspective { aperture_radius, .. } if aperture_radius > 0.0)
    }

    /// The importance W_e of the ray leaving the lens at `o` along unit `d`, and the film point
    /// (in [0,1]², y down) it passes through; `None` for rays that miss the film, leave
    /// backwards, or for an orthographic camera.
    pub fn importance(&self, o: Vec3, d: Vec3) -> Option<(f32, [f32; 2])> {
        let Projection::Perspective { half_width, half_height, aperture_radius, focus_distance } = self.projection else { return None };
        let f = &self.frame;
        let cos = d.dot(f.forward);
        if !(cos > 0.0) {
            return None;
        }
        // The point the ray reaches on the plane in focus (at distance 1 for a pinhole), seen
        // from the lens centre: the film point of every lens ray through it.
        let (distance, lens_area) = if aperture_radius > 0.0 { (focus_distance, std::f32::consts::PI * aperture_radius * aperture_radius) } else { (1.0, 1.0) };
        let q = (o + d * (distance / cos) - f.position) / distance;
        let (sx, sy) = (q.dot(f.right) / half_width, q.dot(f.up) / half_height);
        if !(sx.abs() <= 1.0 && sy.abs() <= 1.0) {
            return None;
        }
        let area = 4.0 * half_width * half_height;
        Some((1.0 / (area * lens_area * cos * cos * cos * cos), [0.5 * (sx + 1.0), 0.5 * (1.0 - sy)]))
    }

    /// The pdfs of the camera emitting the ray leaving the lens along unit `d`: per unit lens
    /// area (1/A_lens) and per solid angle (1 / (A cos³ θ)); zero outside the film.
    pub fn pdf_importance(&self, o: Vec3, d: Vec3) -> (f32, f32) {
        let Projection::Perspective { half_width, half_height, aperture_radius, .. } = self.projection else { return (0.0, 0.0) };
        if self.importance(o, d).is_none() {
            return (0.0, 0.0);
        }
        let cos = d.dot(self.frame.forward);
        let lens_area = if aperture_radius > 0.0 { std::f32::consts::PI * aperture_radius * aperture_radius } else { 1.0 };
        (1.0 / lens_area, 1.0 / (4.0 * half_width * half_height * cos * cos * cos))
    }

    /// A point on the lens seen from `p` (`u_lens` in [0,1]² picks it; a pinhole has one): the
    /// connection of a light path at `p` to the camera.
    pub fn sample_importance(&self, p: Vec3, u_lens: [f32; 2]) -> Option<CameraConnection> {
        let Projection::Perspective { aperture_radius, .. } = self.projection else { return None };
        let f = &self.frame;
        let (lens_point, lens_area) = if aperture_radius > 0.0 {
            let [lx, ly] = square_to_disc_concentric(u_lens);
            (f.position + (f.right * lx + f.up * ly) * aperture_radius, std::f32::consts::PI * aperture_radius * aperture_radius)
        } else {
            (f.position, 1.0)
        };
        let to_lens = lens_point - p;
        let dist = to_lens.length();
        if !(dist > 0.0) {
            return None;
        }
        let wi = to_lens / dist;
        let (importance, film) = self.importance(lens_point, -wi)?;
        let cos = (-wi).dot(f.forward);
        // W_e = 1/(A·A_lens·cos⁴) and the direction's pdf 1/(A·cos³).
        Some(CameraConnection { wi, dist, lens_point, film, importance, pdf: dist * dist / (cos * lens_area), pdf_dir: importance * lens_area * cos })
    }

    /// A perspective camera without a lens: [`Camera::generate_pinhole_rays`] makes its rays.
    pub fn is_pinhole(&self) -> bool {
        matches!(self.projection, Projection::Perspective { aperture_radius, .. } if aperture_radius <= 0.0)
    }

    /// [`Camera::generate_ray`] through the film points (`x[k]`, `y[k]`) of a pinhole camera,
    /// in loops over the points that vectorise (the same rays); `None` for a lens or an
    /// orthographic camera.
    #[inline(always)]
    pub fn generate_pinhole_rays<const L: usize>(&self, x: &[f32; L], y: &[f32; L]) -> Option<[Ray; L]> {
        let Projection::Perspective { half_width, half_height, aperture_radius, .. } = self.projection else { return None };
        if aperture_radius > 0.0 {
            return None;
        }
        let f = &self.frame;
        let mut d = [[0.0f32; L]; 3];
        for k in 0..L {
            // generate_ray's operations, in its order.
            let (a, b) = ((2.0 * x[k] - 1.0) * half_width, (1.0 - 2.0 * y[k]) * half_height);
            let v = [f.forward.x + f.right.x * a + f.up.x * b, f.forward.y + f.right.y * a + f.up.y * b, f.forward.z + f.right.z * a + f.up.z * b];
            let inv = 1.0 / (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            for (c, v) in d.iter_mut().zip(v) {
                c[k] = v * inv;
            }
        }
        Some(std::array::from_fn(|k| Ray::new(f.position, Vec3 { x: d[0][k], y: d[1][k], z: d[2][k] })))
    }

    /// The ray through film point `film` (in [0,1]², y down), with `lens` in [0,1]² for the thin lens.
    #[inline(always)]
    pub fn generate_ray(&self, film: [f32; 2], lens: [f32; 2]) -> Ray {
        let f = &self.frame;
        let sx = 2.0 * film[0] - 1.0;
        let sy = 1.0 - 2.0 * film[1];
        match self.projection {
            Projection::Perspective { half_width, half_height, aperture_radius, focus_distance } => {
                let d = f.forward + f.right * (sx * half_width) + f.up * (sy * half_height);
                if aperture_radius > 0.0 {
                    // Points at focus_distance along the view axis stay sharp.
                    let focus = f.position + d * focus_distance;
                    let [lx, ly] = square_to_disc_concentric(lens);
                    let o = f.position + (f.right * lx + f.up * ly) * aperture_radius;
                    Ray::new(o, (focus - o).normalize())
                } else {
                    Ray::new(f.position, d.normalize())
                }
            }
            Projection::Orthographic { half_width, half_height } => {
                let o = f.position + f.right * (sx * half_width) + f.up * (sy * half_height);
                Ray::new(o, f.forward)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vec3;

    #[test]
    fn centre_and_corner_rays() {
        let frame = CameraFrame::look_at(vec3(0.0, 0.0, 5.0), Vec3::ZERO, vec3(0.0, 1.0, 0.0)).unwrap();
        let half = 20f32.to_radians().tan();
        let cam = Camera { frame, projection: Projection::Perspective { half_width: half * 2.0, half_height: half, aperture_radius: 0.0, focus_distance: 1.0 } };
        let r = cam.generate_ray([0.5, 0.5], [0.5, 0.5]);
        assert!((r.d - vec3(0.0, 0.0, -1.0)).length() < 1e-6);
        // Top edge, centre column: 20° above the axis.
        let r = cam.generate_ray([0.5, 0.0], [0.5, 0.5]);
        assert!((r.d.y.atan2(-r.d.z).to_degrees() - 20.0).abs() < 1e-4);
        // Right edge: x to the right.
        assert!(cam.generate_ray([1.0, 0.5], [0.5, 0.5]).d.x > 0.0);
        assert!(CameraFrame::look_at(Vec3::ZERO, vec3(0.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0)).is_none());
    }

    /// The film point of a generated ray reads back through [`Camera::importance`], for the
    /// pinhole and the thin lens; a connection from a point lands where the generated ray
    /// through that film point and lens point passes through the point.
    #[test]
    fn importance_inverts_generate_ray() {
        let frame = CameraFrame::look_at(vec3(0.3, 1.0, 5.0), vec3(0.0, 0.5, 0.0), vec3(0.0, 1.0, 0.0)).unwrap();
        for aperture_radius in [0.0, 0.15] {
            let cam = Camera { frame, projection: Projection::Perspective { half_width: 0.6, half_height: 0.4, aperture_radius, focus_distance: 4.0 } };
            for (film, lens) in [([0.5, 0.5], [0.5, 0.5]), ([0.1, 0.9], [0.2, 0.7]), ([0.95, 0.02], [0.9, 0.1])] {
                let r = cam.generate_ray(film, lens);
                let (_, back) = cam.importance(r.o, r.d).unwrap();
                assert!((back[0] - film[0]).abs() < 1e-5 && (back[1] - film[1]).abs() < 1e-5, "{film:?} read back as {back:?}");
                let p = r.at(3.3);
                let c = cam.sample_importance(p, lens).unwrap();
                assert!((c.film[0] - film[0]).abs() < 1e-4 && (c.film[1] - film[1]).abs() < 1e-4, "{film:?} connected at {:?}", c.film);
                assert!((c.lens_point - r.o).length() < 1e-5 && (c.dist - 3.3).abs() < 1e-4);
            }
            assert!(cam.importance(frame.position, -frame.forward).is_none(), "backwards");
        }
        let ortho = Camera { frame, projection: Projection::Orthographic { half_width: 1.0, half_height: 1.0 } };
        assert!(ortho.importance(frame.position, frame.forward).is_none() && ortho.sample_importance(Vec3::ZERO, [0.5; 2]).is_none());
    }

    /// ∫ W_e cos θ dω over the film = 1/A_lens (a pinhole: 1), by Monte Carlo over the sphere:
    /// 200 000 uniform directions, the estimate's standard error is 0.73 % here; bound 3 % (4 of them).
    #[test]
    fn importance_is_normalised_over_the_film() {
        let frame = CameraFrame::look_at(Vec3::ZERO, vec3(0.0, 0.0, -1.0), vec3(0.0, 1.0, 0.0)).unwrap();
        let cam = Camera { frame, projection: Projection::Perspective { half_width: 0.8, half_height: 0.5, aperture_radius: 0.0, focus_distance: 1.0 } };
        let n = 200_000;
        let mut sum = 0.0f64;
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for _ in 0..n {
            let d = crate::sampling::square_to_uniform_sphere([next(), next()]);
            if let Some((we, _)) = cam.importance(Vec3::ZERO, d) {
                sum += (we * d.dot(frame.forward)) as f64 * 4.0 * std::f64::consts::PI;
            }
        }
        let integral = sum / n as f64;
        assert!((integral - 1.0).abs() < 0.03, "{integral}");
        let (pdf_pos, pdf_dir) = cam.pdf_importance(Vec3::ZERO, vec3(0.3, 0.2, -1.0).normalize());
        let cos = vec3(0.3, 0.2, -1.0).normalize().z.abs();
        assert_eq!(pdf_pos, 1.0);
        assert!((pdf_dir - 1.0 / (4.0 * 0.8 * 0.5 * cos * cos * cos)).abs() < 1e-4);
    }

    #[test]
    fn thin_lens_rays_meet_at_the_focus_plane() {
        let frame = CameraFrame::look_at(Vec3::ZERO, vec3(0.0, 0.0, -1.0), vec3(0.0, 1.0, 0.0)).unwrap();
        let cam = Camera { frame, projection: Projection::Perspective { half_width: 0.5, half_height: 0.5, aperture_radius: 0.2, focus_distance: 4.0 } };
        let a = cam.generate_ray([0.3, 0.6], [0.1, 0.9]);
        let b = cam.generate_ray([0.3, 0.6], [0.8, 0.2]);
        let pa = a.at((-4.0 - a.o.z) / a.d.z);
        let pb = b.at((-4.0 - b.o.z) / b.d.z);
        assert!((pa - pb).length() < 1e-5);
    }
}
