//! Shapes: exact ray intersection, surface geometry with error bounds, and area sampling.
//!
//! Every shape is stored in world space (transforms are applied when the scene is built).
//! Intersection is split in two, pbrt-style: a cheap hit (t and two shape parameters), and the
//! full [`SurfaceGeometry`] computed only for the hit that is kept.

mod disc;
mod quad;
mod sphere;
mod triangle;

pub use disc::Disc;
pub use quad::Quad;
pub use sphere::Sphere;
pub use triangle::{edge_functions_f64, intersect_triangle, Mesh, TriangleHit, TriangleRay};

use crate::accel::Aabb;
use crate::math::{Ray, Vec3};
use crate::sampling::square_to_triangle;

/// Geometry of a surface point.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceGeometry {
    /// Position.
    pub p: Vec3,
    /// Absolute error bound on each component of `p`.
    pub p_error: Vec3,
    /// Unit geometric normal with the shape's true orientation (outward for spheres and closed meshes).
    pub ng: Vec3,
    /// Unit shading normal (interpolated on meshes), on the same side as `ng`.
    pub ns: Vec3,
    /// Texture coordinates.
    pub uv: [f32; 2],
    /// ∂p/∂u, the surface's change of position with u (the tangent normal maps use); zero where
    /// undefined (a sphere's poles, a disc's centre, a triangle with degenerate uvs) or not
    /// computed (a sphere hit without texture coordinates).
    pub dpdu: Vec3,
    /// ∂p/∂v; with `dpdu` it tells the handedness of the (u, v) parameterisation.
    pub dpdv: Vec3,
}

/// A point sampled on a surface with its pdf per unit area.
#[derive(Clone, Copy, Debug)]
pub struct AreaSample {
    /// The point.
    pub geometry: SurfaceGeometry,
    /// Pdf per unit area.
    pub pdf_area: f32,
}

/// One geometric primitive. The large shapes are boxed so that the table of primitives stays
/// at 24 bytes an entry, which a million-triangle mesh pays a million times.
#[derive(Clone, Debug)]
pub enum Shape {
    /// A sphere.
    Sphere(Sphere),
    /// A parallelogram.
    Quad(Box<Quad>),
    /// A disc.
    Disc(Box<Disc>),
    /// Triangle `index` of mesh `mesh`.
    Triangle {
        /// Mesh index in the scene.
        mesh: u32,
        /// Triangle index in the mesh.
        index: u32,
    },
}

impl Shape {
    /// Bounds.
    pub fn bounds(&self, meshes: &[Mesh]) -> Aabb {
        match self {
            Shape::Sphere(s) => s.bounds(),
            Shape::Quad(q) => q.bounds(),
            Shape::Disc(d) => d.bounds(),
            Shape::Triangle { mesh, index } => meshes[*mesh as usize].triangle_bounds(*index),
        }
    }

    /// Surface area.
    pub fn area(&self, meshes: &[Mesh]) -> f32 {
        match self {
            Shape::Sphere(s) => s.area(),
            Shape::Quad(q) => q.area(),
            Shape::Disc(d) => d.area(),
            Shape::Triangle { mesh, index } => meshes[*mesh as usize].triangle_area(*index),
        }
    }

    /// Nearest hit in (0, t_max): the distance and two shape parameters for [`Shape::geometry`].
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray, meshes: &[Mesh]) -> Option<(f32, [f32; 2])> {
        match self {
            Shape::Sphere(s) => s.intersect(ray).map(|t| (t, [0.0; 2])),
            Shape::Quad(q) => q.intersect(ray).map(|(t, s, tt)| (t, [s, tt])),
            Shape::Disc(d) => d.intersect(ray).map(|t| (t, [0.0; 2])),
            Shape::Triangle { mesh, index } => meshes[*mesh as usize].intersect_triangle(*index, ray).map(|h| (h.t, [h.b1, h.b2])),
        }
    }

    /// Surface geometry of a hit found by [`Shape::intersect`]; spheres skip their texture
    /// coordinates unless `with_uv`.
    #[inline]
    pub fn geometry(&self, ray: &Ray, t: f32, params: [f32; 2], meshes: &[Mesh], with_uv: bool) -> SurfaceGeometry {
        match self {
            Shape::Sphere(s) => s.geometry(ray, t, with_uv),
            Shape::Quad(q) => q.geometry(params[0], params[1]),
            Shape::Disc(d) => d.geometry(ray, t),
            Shape::Triangle { mesh, index } => meshes[*mesh as usize].geometry(*index, params[0], params[1], with_uv),
        }
    }

    /// A point sampled uniformly by area.
    #[inline]
    pub fn sample_area(&self, u: [f32; 2], meshes: &[Mesh]) -> AreaSample {
        match self {
            Shape::Sphere(s) => s.sample_area(u),
            Shape::Quad(q) => q.sample_area(u),
            Shape::Disc(d) => d.sample_area(u),
            Shape::Triangle { mesh, index } => {
                let m = &meshes[*mesh as usize];
                let [b0, b1] = square_to_triangle(u);
                AreaSample { geometry: m.geometry(*index, b1, 1.0 - b0 - b1, true), pdf_area: 1.0 / m.triangle_area(*index) }
            }
        }
    }
}
