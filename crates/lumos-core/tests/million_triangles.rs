//! A 1-million-triangle mesh builds and renders, and renders right: a flat grid of 2·708² ≈ 1.0M
//! triangles in the plane y = 0 under a directional light at 30° shows K_D·cos 30°·I in every
//! pixel (orthographic camera from above), exactly as a single quad would.

use lumos_core::bsdf::{Bsdf, Material, Phong};
use lumos_core::camera::{Camera, CameraFrame, Projection};
use lumos_core::film::Filter;
use lumos_core::integrator::Local;
use lumos_core::light::{Directional, Light};
use lumos_core::math::vec3;
use lumos_core::render::{render, RenderSettings};
use lumos_core::scene::SceneBuilder;
use lumos_core::shape::Mesh;
use lumos_core::texture::Texture;
use lumos_core::Color;
use std::sync::atomic::AtomicBool;

#[test]
fn a_million_triangle_grid_renders_the_closed_form() {
    let n = 708u32;
    let mut mesh = Mesh::default();
    for j in 0..=n {
        for i in 0..=n {
            // A slight wave in the vertex spacing keeps triangles unequal without leaving the plane.
            let u = i as f32 / n as f32;
            let v = j as f32 / n as f32;
            mesh.positions.push(vec3(4.0 * u - 2.0 + 0.001 * (7.0 * v).sin(), 0.0, 4.0 * v - 2.0));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            mesh.indices.push([a, a + n + 1, a + 1]);
            mesh.indices.push([a + 1, a + n + 1, a + n + 2]);
        }
    }
    assert!(mesh.indices.len() >= 1_000_000);
    let mut b = SceneBuilder::new();
    let black = Texture::constant(Color::BLACK);
    let m = b.add_material(Material { bsdf: Bsdf::Phong(Phong { ka: black.clone(), kd: Texture::constant(Color::grey(0.7)), ks: black.clone(), shininess: 1.0, kr: black.clone(), kt: black, ior: 1.5.into(), normalized: false }), emission: None, two_sided: false, normal_map: None });
    b.add_mesh(mesh, m);
    let theta = 30f32.to_radians();
    b.add_light(Light::Directional(Directional { to_light: vec3(theta.sin(), theta.cos(), 0.0), intensity: Color::grey(2.0).into() }));
    let frame = CameraFrame::look_at(vec3(0.0, 5.0, 0.0), vec3(0.0, 0.0, 0.0), vec3(0.0, 0.0, -1.0)).unwrap();
    let scene = b.build(Camera { frame, projection: Projection::Orthographic { half_width: 1.5, half_height: 1.5 } });
    let settings = RenderSettings { width: 64, height: 64, filter: Filter::Box, spp: 2, seed: 0, terms: false, clamp: None, spectral: false, response: Default::default(), sampler: Default::default() };
    let out = render(&scene, &Local::default(), &settings, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let expected = 0.7 * theta.cos() * 2.0;
    for (i, c) in out.beauty.iter().enumerate() {
        assert!((c.r - expected).abs() < 1e-5, "pixel {i}: {} vs {expected}", c.r);
    }
}
