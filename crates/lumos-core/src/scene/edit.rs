//! Parameter edits: a scene built again from an edited description keeps its acceleration
//! structure when the edit left the geometry alone.
//!
//! A light's intensity, a material's colour, the camera or the background do not move a single
//! primitive, yet building the scene again from the edited description would build the BVH again.
//! [`SceneBuilder::rebuild_into`] takes the freshly collected parts and, when every primitive is
//! the same as in the built scene (see [`same_geometry`]), swaps in everything else — materials,
//! lights with the area lights and the light-selection CDF derived again, camera, background —
//! and keeps the BVH. The result is the scene [`SceneBuilder::build`] would give, bit for bit.
//!
//! The shading parts are derived here by the same steps as in `build` (area lights, light
//! selection, ambient intensity), written as functions that `build` can call too.

use super::{Scene, SceneBuilder, NO_LIGHT};
use crate::accel::Aabb;
use crate::bsdf::Material;
use crate::camera::Camera;
use crate::color::Color;
use crate::light::{AreaLight, Environment, Light};
use crate::math::{Vec3, PI};
use crate::sampling::Distribution1d;
use crate::shape::{Mesh, Shape};

impl SceneBuilder {
    /// Builds the collected scene into `scene`, keeping `scene`'s acceleration structure when the
    /// collected primitives are those of `scene` (the same kinds, the same bounds, triangles with
    /// the same vertices, bit for bit); otherwise builds it anew, as [`SceneBuilder::build`].
    /// Either way `scene` ends up equal to what `build` gives. Returns whether the acceleration
    /// structure was kept.
    pub fn rebuild_into(self, camera: Camera, scene: &mut Scene) -> bool {
        if !same_geometry(&self.shapes, &self.meshes, scene) {
            *scene = self.build(camera);
            return false;
        }
        let radius = scene_radius(scene.bounds());
        let SceneBuilder { meshes: new_meshes, shapes: new_shapes, primitive_material: new_primitive_material, materials: new_materials, lights: mut new_lights, objects, background: new_background, environment: new_environment } = self;
        // Every field is named, so that a field added to `Scene` cannot be forgotten here.
        let Scene { meshes, shapes, primitive_material, materials, lights, camera: scene_camera, background, environment, ambient, material_uses_uv, primitive_light, light_selection, bvh: _, blocks: _ } = scene;
        let new_primitive_light = add_area_lights(&objects, &new_shapes, &new_meshes, &new_materials, &mut new_lights);
        *light_selection = select_lights_by_power(&new_lights, new_environment.as_ref(), new_background, radius);
        *ambient = ambient_intensity(&new_lights);
        *material_uses_uv = new_materials.iter().map(Material::uses_uv).collect();
        *meshes = new_meshes;
        *shapes = new_shapes;
        *primitive_material = new_primitive_material;
        *materials = new_materials;
        *lights = new_lights;
        *scene_camera = camera;
        *background = new_background;
        *environment = new_environment;
        *primitive_light = new_primitive_light;
        true
    }
}

/// True when `shapes` (over `meshes`) are `scene`'s primitives as far as its acceleration
/// structure can tell: the BVH is built from the primitives' bounds alone, and its leaves keep
/// the triangles' vertices, so equal bounds (and vertices) mean the same BVH and leaves. Other
/// shapes are tested through `Scene::shapes`, which the caller replaces.
fn same_geometry(shapes: &[Shape], meshes: &[Mesh], scene: &Scene) -> bool {
    use rayon::prelude::*;
    let bits = |v: Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    let box_bits = |b: Aabb| [bits(b.min), bits(b.max)];
    shapes.len() == scene.shapes.len()
        && shapes.par_iter().zip(&scene.shapes).all(|(a, b)| match (a, b) {
            (Shape::Triangle { mesh: ma, index: ia }, Shape::Triangle { mesh: mb, index: ib }) => {
                meshes[*ma as usize].vertices(*ia).map(bits) == scene.meshes[*mb as usize].vertices(*ib).map(bits)
            }
            (Shape::Triangle { .. }, _) | (_, Shape::Triangle { .. }) => false,
            _ => box_bits(a.bounds(meshes)) == box_bits(b.bounds(&scene.meshes)),
        })
}

/// Appends an [`AreaLight`] to `lights` for every object whose material emits, as
/// [`SceneBuilder::build`] does; returns each primitive's light index (or [`NO_LIGHT`]).
pub(super) fn add_area_lights(objects: &[(u32, u32, u32)], shapes: &[Shape], meshes: &[Mesh], materials: &[Material], lights: &mut Vec<Light>) -> Vec<u32> {
    let mut primitive_light = vec![NO_LIGHT; shapes.len()];
    for &(start, end, material) in objects {
        let m = &materials[material as usize];
        if let Some(emission) = m.emission.filter(|e| !e.is_black()) {
            if let Some(light) = AreaLight::new((start..end).collect(), shapes, meshes, emission, m.two_sided) {
                primitive_light[start as usize..end as usize].fill(lights.len() as u32);
                lights.push(Light::Area(light));
            }
        }
    }
    primitive_light
}

/// The radius that bounds a scene of these bounds, as [`SceneBuilder::build`] takes it.
pub(super) fn scene_radius(bounds: Aabb) -> f32 {
    if bounds.is_empty() { 1.0 } else { (0.5 * bounds.diagonal().length()).max(1e-3) }
}

/// The light-selection CDF of [`SceneBuilder::build`]: in proportion to power, the sky last.
pub(super) fn select_lights_by_power(lights: &[Light], environment: Option<&Environment>, background: Color, radius: f32) -> Option<Distribution1d> {
    let mut powers: Vec<f32> = lights.iter().map(|l| l.power(radius)).collect();
    let sky = environment.map_or(background, Environment::average);
    powers.push(sky.average() * PI * PI * radius * radius);
    Distribution1d::new(&powers)
}

/// The summed intensity I_A of the ambient lights.
pub(super) fn ambient_intensity(lights: &[Light]) -> Color {
    lights.iter().fold(Color::BLACK, |a, l| if let Light::Ambient(c) = l { a + *c } else { a })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::{Bsdf, Phong};
    use crate::camera::{CameraFrame, Projection};
    use crate::integrator::{Integrator, Path};
    use crate::light::Directional;
    use crate::math::vec3;
    use crate::render::{render, RenderSettings};
    use crate::shape::{Quad, Sphere};
    use crate::texture::Texture;
    use std::sync::atomic::AtomicBool;

    fn diffuse(kd: f32, emission: Option<f32>) -> Material {
        let black = Texture::Constant(Color::BLACK);
        let bsdf = Bsdf::Phong(Phong { ka: black, kd: Texture::Constant(Color::grey(kd)), ks: black, shininess: 1.0, kr: black, kt: black, ior: 1.5, normalized: false });
        Material { bsdf, emission: emission.map(|e| Texture::Constant(Color::grey(e))), two_sided: false }
    }

    /// A floor, a sphere, a triangle, an emissive quad and a directional light of intensity
    /// `intensity`; `sphere_radius` moves geometry.
    fn scene(intensity: f32, kd: f32, emission: f32, sphere_radius: f32, fov_scale: f32) -> (SceneBuilder, Camera) {
        let mut b = SceneBuilder::new();
        let m = b.add_material(diffuse(kd, None));
        let e = b.add_material(diffuse(0.0, Some(emission)));
        b.add_shape(Shape::Quad(Box::new(Quad::new(vec3(-3.0, 0.0, 3.0), vec3(6.0, 0.0, 0.0), vec3(0.0, 0.0, -6.0)).unwrap())), m);
        b.add_shape(Shape::Sphere(Sphere { center: vec3(0.0, 1.0, 0.0), radius: sphere_radius }), m);
        b.add_mesh(Mesh { positions: vec![vec3(1.0, 0.0, 0.0), vec3(2.0, 0.0, 0.0), vec3(1.5, 1.5, 0.0)], indices: vec![[0, 1, 2]], ..Default::default() }, m);
        b.add_shape(Shape::Quad(Box::new(Quad::new(vec3(-1.0, 2.5, 1.0), vec3(0.0, 0.0, -1.0), vec3(1.0, 0.0, 0.0)).unwrap())), e);
        b.add_light(Light::Directional(Directional { to_light: vec3(0.0, 1.0, 0.0), intensity: Color::grey(intensity) }));
        let frame = CameraFrame::look_at(vec3(0.0, 1.5, 6.0), vec3(0.0, 0.8, 0.0), vec3(0.0, 1.0, 0.0)).unwrap();
        let h = 0.4 * fov_scale;
        (b, Camera { frame, projection: Projection::Perspective { half_width: h, half_height: h, aperture_radius: 0.0, focus_distance: 6.0 } })
    }

    fn image(scene: &Scene) -> Vec<[u32; 3]> {
        let settings = RenderSettings { width: 24, height: 24, filter: crate::film::Filter::Box, spp: 4, seed: 7, terms: false, clamp: None };
        let out = render(scene, &Path::default() as &dyn Integrator, &settings, &|_, _| {}, &AtomicBool::new(false)).unwrap();
        out.beauty.iter().map(|c| c.to_array().map(f32::to_bits)).collect()
    }

    /// An edit of lights, materials (emission included) and camera keeps the BVH and gives the
    /// image of a scene built afresh from the edited parts, bit for bit; a geometry edit builds.
    /// (`BVH_BUILD_COUNT` is process-wide and other tests build scenes in parallel, so the
    /// Python tests, which run one at a time, check the counter.)
    #[test]
    fn shading_edits_keep_the_bvh_and_equal_a_fresh_build() {
        let (b, camera) = scene(1.0, 0.5, 4.0, 0.8, 1.0);
        let mut edited = b.build(camera);
        let (b, camera) = scene(2.5, 0.3, 9.0, 0.8, 1.3);
        assert!(b.rebuild_into(camera, &mut edited), "the acceleration structure is kept");
        let (b, camera) = scene(2.5, 0.3, 9.0, 0.8, 1.3);
        let fresh = b.build(camera);
        assert_eq!(image(&edited), image(&fresh));
        assert_eq!(edited.lights.len(), 2, "the directional light and the emissive quad");
        // Turning the emitter off removes its area light, exactly as a fresh build does.
        let (b, camera) = scene(2.5, 0.3, 0.0, 0.8, 1.3);
        assert!(b.rebuild_into(camera, &mut edited));
        assert_eq!(edited.lights.len(), 1);
        assert!(edited.primitive_light.iter().all(|&l| l == NO_LIGHT));
        // Moving geometry builds the BVH again.
        let (b, camera) = scene(2.5, 0.3, 9.0, 0.9, 1.3);
        assert!(!b.rebuild_into(camera, &mut edited));
        let (b, camera) = scene(2.5, 0.3, 9.0, 0.9, 1.3);
        assert_eq!(image(&edited), image(&b.build(camera)));
    }
}
