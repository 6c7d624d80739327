//! Vectors, rays, frames, transforms and the floating-point error bounds used to spawn rays.

mod frame;
mod transform;
mod vec3;

pub use frame::Frame;
pub use transform::Transform;
pub use vec3::{vec3, Vec3};

/// π.
pub const PI: f32 = std::f32::consts::PI;
/// 1/π.
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;

/// A ray `o + t·d` for t in (0, t_max).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub struct Ray {
    /// Origin.
    pub o: Vec3,
    /// Upper bound of the parametric interval.
    pub t_max: f32,
    /// Direction (not necessarily unit length).
    pub d: Vec3,
}

impl Ray {
    /// A ray with an unbounded interval.
    pub fn new(o: Vec3, d: Vec3) -> Ray {
        Ray { o, d, t_max: f32::INFINITY }
    }
    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// γ(n) = n·ε / (1 − n·ε), the bound on the relative error of n floating-point operations
/// (PBR book 3rd ed., §3.9.1).
#[inline]
pub const fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5;
    (n as f32 * e) / (1.0 - n as f32 * e)
}

/// `v` moved one ulp toward +∞ (`up`) or −∞; ±0 steps to the smallest subnormal of that sign.
/// The bit pattern moves up for a positive value moving up or a negative one moving down.
#[inline(always)]
fn ulp_step(v: f32, up: bool) -> f32 {
    if v == 0.0 {
        return f32::from_bits(1).copysign(if up { 1.0 } else { -1.0 });
    }
    let bits = v.to_bits();
    f32::from_bits(if (v > 0.0) == up { bits + 1 } else { bits - 1 })
}

/// The next representable float above `v`.
#[inline]
pub fn next_float_up(v: f32) -> f32 {
    if v == f32::INFINITY { v } else { ulp_step(v, true) }
}

/// The next representable float below `v`.
#[inline]
pub fn next_float_down(v: f32) -> f32 {
    if v == f32::NEG_INFINITY { v } else { ulp_step(v, false) }
}

/// Origin of a ray leaving the surface point `p` (with absolute error bound `p_error`, geometric
/// normal `n`) in direction `w`: `p` pushed along ±n past its error box, then rounded away from the
/// surface, so the spawned ray cannot re-hit the surface it leaves (PBR book 3rd ed., §3.9.5).
#[inline]
pub fn offset_ray_origin(p: Vec3, p_error: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let d = n.abs().dot(p_error);
    let offset = if w.dot(n) < 0.0 { n * -d } else { n * d };
    let po = p + offset;
    // One ulp further in the offset's direction (p is finite, so no infinity to keep).
    let away = |v: f32, o: f32| if o == 0.0 { v } else { ulp_step(v, o > 0.0) };
    vec3(away(po.x, offset.x), away(po.y, offset.y), away(po.z, offset.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_float_steps_one_ulp() {
        assert!(next_float_up(1.0) > 1.0 && next_float_up(1.0) - 1.0 == f32::EPSILON);
        assert!(next_float_down(1.0) < 1.0);
        assert!(next_float_up(-0.0) > 0.0 && next_float_down(0.0) < 0.0);
    }

    #[test]
    fn frame_is_orthonormal() {
        for n in [vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, -1.0), vec3(1.0, 2.0, 3.0).normalize(), vec3(-0.3, 0.9, -0.1).normalize()] {
            let f = Frame::from_normal(n);
            assert!(f.s.dot(f.t).abs() < 1e-6 && f.s.dot(n).abs() < 1e-6 && f.t.dot(n).abs() < 1e-6);
            assert!((f.s.cross(f.t) - n).length() < 1e-5);
            let v = vec3(0.2, -0.5, 0.7);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-6);
        }
    }
}
