//! Tangent-space normal mapping (PBR book 4th ed. §10.5.2, "Normal Mapping"; the glTF 2.0
//! `normalTexture` convention): `{"type": "phong", "kd": 0.7, "normal_map": {"image": "bumps.png"}}`.
//!
//! A texel c (linear, in [0, 1]³; no sRGB decoding) encodes the normal m = 2c − 1 in the
//! tangent frame (T, B, N): T = ∂p/∂u made orthogonal to the shading normal N (Gram–Schmidt),
//! B = ±N × T, with the sign that makes B point along ∂p/∂v (+Y is "up" in the image, toward
//! growing v: the OpenGL convention glTF uses; DirectX maps flip green). The mapped normal is
//! normalize(m.x·T + m.y·B + m.z·N). Where ∂p/∂u is undefined (a sphere's pole, degenerate
//! uvs) T is an arbitrary tangent; a flat texel m = (0, 0, 1) leaves N exactly as it was. The
//! result is on N's side whenever m.z > 0; two-sided shading then turns it toward the viewer.

use crate::color::Color;
use crate::math::{Frame, Vec3};
use crate::shape::SurfaceGeometry;

/// The shading normal of `g` perturbed by the normal-map texel `c`.
#[inline]
pub fn perturb(g: &SurfaceGeometry, c: Color) -> Vec3 {
    let m = [2.0 * c.r - 1.0, 2.0 * c.g - 1.0, 2.0 * c.b - 1.0];
    let n = g.ns;
    if m[0] == 0.0 && m[1] == 0.0 && m[2] > 0.0 {
        return n;
    }
    let (t, b) = tangents(g);
    let mapped = t * m[0] + b * m[1] + n * m[2];
    let len = mapped.length();
    if len > 0.0 && len.is_finite() { mapped / len } else { n }
}

/// The tangent frame's T and B at `g` (unit, orthogonal to `g.ns` and to each other).
pub fn tangents(g: &SurfaceGeometry) -> (Vec3, Vec3) {
    let n = g.ns;
    let t = g.dpdu - n * n.dot(g.dpdu);
    let len = t.length();
    let t = if len > 1e-12 * g.dpdu.length() && len > 0.0 && len.is_finite() { t / len } else { Frame::from_normal(n).s };
    // B along ∂p/∂v: +N × T for a right-handed (u, v) parameterisation, −N × T for a mirrored one.
    let b = n.cross(t);
    let b = if g.dpdv.dot(b) < 0.0 { -b } else { b };
    (t, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vec3;

    fn geometry(dpdu: Vec3, dpdv: Vec3) -> SurfaceGeometry {
        SurfaceGeometry { p: Vec3::ZERO, p_error: Vec3::ZERO, ng: vec3(0.0, 0.0, 1.0), ns: vec3(0.0, 0.0, 1.0), uv: [0.0; 2], dpdu, dpdv }
    }

    #[test]
    fn flat_texel_is_the_identity() {
        let g = geometry(vec3(2.0, 0.0, 0.0), vec3(0.0, 3.0, 0.0));
        assert_eq!(perturb(&g, Color::new(0.5, 0.5, 1.0)), g.ns);
    }

    #[test]
    fn red_tilts_along_u_and_green_along_v() {
        // m = (0.6, 0, 0.8): the normal leans toward +T = +x.
        let g = geometry(vec3(2.0, 0.0, 0.1), vec3(0.0, 3.0, 0.0));
        let n = perturb(&g, Color::new(0.8, 0.5, 0.9));
        assert!((n - vec3(0.6, 0.0, 0.8)).length() < 1e-6, "{n:?}");
        // m = (0, 0.6, 0.8): toward +B = ∂p/∂v = +y.
        let n = perturb(&g, Color::new(0.5, 0.8, 0.9));
        assert!((n - vec3(0.0, 0.6, 0.8)).length() < 1e-6, "{n:?}");
        // A mirrored parameterisation (∂p/∂v = −y) flips B.
        let mirrored = geometry(vec3(2.0, 0.0, 0.0), vec3(0.0, -3.0, 0.0));
        let n = perturb(&mirrored, Color::new(0.5, 0.8, 0.9));
        assert!((n - vec3(0.0, -0.6, 0.8)).length() < 1e-6, "{n:?}");
    }

    #[test]
    fn degenerate_tangents_fall_back_to_an_orthonormal_frame() {
        let g = geometry(Vec3::ZERO, Vec3::ZERO);
        let (t, b) = tangents(&g);
        assert!((t.length() - 1.0).abs() < 1e-6 && (b.length() - 1.0).abs() < 1e-6);
        assert!(t.dot(g.ns).abs() < 1e-6 && b.dot(g.ns).abs() < 1e-6 && t.dot(b).abs() < 1e-6);
        let n = perturb(&g, Color::new(0.8, 0.5, 0.9));
        assert!((n.length() - 1.0).abs() < 1e-6 && (n.dot(g.ns) - 0.8).abs() < 1e-6);
        // A zero texel (m = −1) stays finite.
        assert!(perturb(&g, Color::new(0.5, 0.5, 0.5)).is_finite());
    }
}
