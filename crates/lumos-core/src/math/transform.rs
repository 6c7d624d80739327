//! Affine transforms as 4×4 matrices (row-major, column vectors: p' = M·p).
//!
//! Named `a_from_b` by convention, so `a_from_b * b_from_c` reads right.

use super::{vec3, Vec3};
use std::ops::Mul;

/// An affine transform with its inverse, kept in `f64` so that composition stays exact enough.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    m: [[f64; 4]; 4],
    inv: [[f64; 4]; 4],
}

const IDENTITY: [[f64; 4]; 4] = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];

fn mat_mul(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut r = [[0.0; 4]; 4];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

/// General 4×4 inverse by Gauss-Jordan elimination with partial pivoting; `None` when singular.
fn mat_inverse(m: &[[f64; 4]; 4]) -> Option<[[f64; 4]; 4]> {
    let mut a = *m;
    let mut inv = IDENTITY;
    for col in 0..4 {
        let pivot = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        inv.swap(col, pivot);
        let p = a[col][col];
        for j in 0..4 {
            a[col][j] /= p;
            inv[col][j] /= p;
        }
        for i in 0..4 {
            if i != col {
                let f = a[i][col];
                for j in 0..4 {
                    a[i][j] -= f * a[col][j];
                    inv[i][j] -= f * inv[col][j];
                }
            }
        }
    }
    Some(inv)
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform { m: IDENTITY, inv: IDENTITY };

    /// From a row-major matrix; `None` if it is singular or not affine (last row must be 0 0 0 1).
    pub fn from_matrix(m: [[f64; 4]; 4]) -> Option<Transform> {
        let last = m[3];
        if (last[0].abs() + last[1].abs() + last[2].abs()) > 1e-9 || (last[3] - 1.0).abs() > 1e-9 {
            return None;
        }
        if m.iter().flatten().any(|v| !v.is_finite()) {
            return None;
        }
        mat_inverse(&m).map(|inv| Transform { m, inv })
    }
    /// Translation by `t`.
    pub fn translate(t: [f64; 3]) -> Transform {
        let mut m = IDENTITY;
        let mut inv = IDENTITY;
        for i in 0..3 {
            m[i][3] = t[i];
            inv[i][3] = -t[i];
        }
        Transform { m, inv }
    }
    /// Scale by `s` per axis; `None` if any factor is zero.
    pub fn scale(s: [f64; 3]) -> Option<Transform> {
        if s.iter().any(|v| *v == 0.0 || !v.is_finite()) {
            return None;
        }
        let mut m = IDENTITY;
        let mut inv = IDENTITY;
        for i in 0..3 {
            m[i][i] = s[i];
            inv[i][i] = 1.0 / s[i];
        }
        Some(Transform { m, inv })
    }
    /// Rotation by `degrees` about `axis` (right-handed); `None` for a zero axis.
    pub fn rotate(axis: [f64; 3], degrees: f64) -> Option<Transform> {
        let len = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if len == 0.0 || !len.is_finite() {
            return None;
        }
        let (x, y, z) = (axis[0] / len, axis[1] / len, axis[2] / len);
        let (s, c) = degrees.to_radians().sin_cos();
        let t = 1.0 - c;
        let m = [
            [t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0.0],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0.0],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let mut inv = m;
        for (i, row) in inv.iter_mut().enumerate().take(3) {
            for (j, v) in row.iter_mut().enumerate().take(3) {
                *v = m[j][i];
            }
        }
        Some(Transform { m, inv })
    }
    /// The inverse transform.
    pub fn inverse(&self) -> Transform {
        Transform { m: self.inv, inv: self.m }
    }
    /// The row-major matrix.
    pub fn matrix(&self) -> &[[f64; 4]; 4] {
        &self.m
    }
    /// Applies to a point.
    pub fn point(&self, p: Vec3) -> Vec3 {
        let m = &self.m;
        let (x, y, z) = (p.x as f64, p.y as f64, p.z as f64);
        vec3(
            (m[0][0] * x + m[0][1] * y + m[0][2] * z + m[0][3]) as f32,
            (m[1][0] * x + m[1][1] * y + m[1][2] * z + m[1][3]) as f32,
            (m[2][0] * x + m[2][1] * y + m[2][2] * z + m[2][3]) as f32,
        )
    }
    /// Applies to a direction (no translation).
    pub fn vector(&self, v: Vec3) -> Vec3 {
        let m = &self.m;
        let (x, y, z) = (v.x as f64, v.y as f64, v.z as f64);
        vec3(
            (m[0][0] * x + m[0][1] * y + m[0][2] * z) as f32,
            (m[1][0] * x + m[1][1] * y + m[1][2] * z) as f32,
            (m[2][0] * x + m[2][1] * y + m[2][2] * z) as f32,
        )
    }
    /// Applies to a normal (by the inverse transpose); the result is not normalised.
    pub fn normal(&self, n: Vec3) -> Vec3 {
        let m = &self.inv;
        let (x, y, z) = (n.x as f64, n.y as f64, n.z as f64);
        vec3(
            (m[0][0] * x + m[1][0] * y + m[2][0] * z) as f32,
            (m[0][1] * x + m[1][1] * y + m[2][1] * z) as f32,
            (m[0][2] * x + m[1][2] * y + m[2][2] * z) as f32,
        )
    }
    /// If this transform is a similarity (rotation, uniform scale, translation, possibly a
    /// mirror), its scale factor.
    pub fn similarity_scale(&self) -> Option<f64> {
        let col = |j: usize| [self.m[0][j], self.m[1][j], self.m[2][j]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let (c0, c1, c2) = (col(0), col(1), col(2));
        let l0 = dot(c0, c0);
        let tol = 1e-6 * l0;
        let ok = (dot(c1, c1) - l0).abs() <= tol
            && (dot(c2, c2) - l0).abs() <= tol
            && dot(c0, c1).abs() <= tol
            && dot(c0, c2).abs() <= tol
            && dot(c1, c2).abs() <= tol;
        ok.then(|| l0.sqrt())
    }
    /// True when the transform flips handedness (negative determinant).
    pub fn swaps_handedness(&self) -> bool {
        let m = &self.m;
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        det < 0.0
    }
}

impl Mul for Transform {
    type Output = Transform;
    fn mul(self, o: Transform) -> Transform {
        Transform { m: mat_mul(&self.m, &o.m), inv: mat_mul(&o.inv, &self.inv) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_z_90_maps_x_to_y() {
        let r = Transform::rotate([0.0, 0.0, 1.0], 90.0).unwrap();
        let p = r.point(vec3(1.0, 0.0, 0.0));
        assert!((p - vec3(0.0, 1.0, 0.0)).length() < 1e-6);
        assert_eq!(r.similarity_scale().map(|s| (s * 1e6).round()), Some(1e6));
    }

    #[test]
    fn inverse_composes_to_identity() {
        let t = Transform::translate([1.0, 2.0, 3.0]) * Transform::rotate([1.0, 1.0, 0.0], 33.0).unwrap() * Transform::scale([2.0, 3.0, 4.0]).unwrap();
        let p = vec3(0.3, -0.7, 5.0);
        assert!((t.inverse().point(t.point(p)) - p).length() < 1e-5);
        let m = Transform::from_matrix(*t.matrix()).unwrap();
        assert!((m.inverse().point(t.point(p)) - p).length() < 1e-5);
        assert!(t.similarity_scale().is_none());
    }

    #[test]
    fn normals_stay_perpendicular_under_nonuniform_scale() {
        let t = Transform::scale([1.0, 4.0, 1.0]).unwrap();
        let (a, b) = (vec3(1.0, 1.0, 0.0), vec3(0.0, 0.0, 1.0));
        let n = a.cross(b);
        assert!(t.normal(n).dot(t.vector(a)).abs() < 1e-6);
    }

    #[test]
    fn singular_matrix_is_refused() {
        let mut m = IDENTITY;
        m[2][2] = 0.0;
        assert!(Transform::from_matrix(m).is_none());
    }
}
