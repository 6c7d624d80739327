//! Cameras: perspective (with an optional thin lens) and orthographic.
//!
//! `{"type": "perspective", "position": [0,1,5], "look_at": [0,1,0], "up": [0,1,0], "fov": 40}`
//! `fov` is the full vertical field of view. Film coordinates (x, y) run over [0,1]², x to the
//! right and y downward, as pixels do. Thin lens: PBR book 3rd ed. §6.2.3.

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

    /// The ray through film point `film` (in [0,1]², y down), with `lens` in [0,1]² for the thin lens.
    #[inline]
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
