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

use super::{Object, ObjectKind, Scene, SceneBuilder, NO_LIGHT};
use crate::accel::Aabb;
use crate::bsdf::Material;
use crate::camera::Camera;
use crate::color::Color;
use crate::spectrum::Spectral;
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
        if !same_geometry(&self.objects, &self.shapes, &self.meshes, scene) {
            *scene = self.build(camera);
            return false;
        }
        let radius = scene_radius(scene.bounds());
        let SceneBuilder { meshes: new_meshes, shapes: new_shapes, materials: new_materials, lights: mut new_lights, objects: mut new_objects, primitives: _, background: new_background, environment: new_environment, node_format: _ } = self;
        // Every field is named (the kept BVH keeps its node format), so that a field added to `Scene` cannot be forgotten here. The
        // objects cover the same primitives with the same shapes, so `shape_primitive` holds.
        let Scene { meshes, shapes, shape_primitive: _, objects, materials, lights, camera: scene_camera, background, environment, ambient, material_uses_uv, light_selection, bvh: _, blocks: _, flat, small } = scene;
        add_area_lights(&mut new_objects, &new_shapes, &new_meshes, &new_materials, &mut new_lights);
        *light_selection = select_lights_by_power(&new_lights, new_environment.as_ref(), new_background.rgb, radius);
        *ambient = ambient_intensity(&new_lights);
        *material_uses_uv = new_materials.iter().map(Material::uses_uv).collect();
        *meshes = new_meshes;
        *shapes = new_shapes;
        *objects = new_objects;
        *materials = new_materials;
        *lights = new_lights;
        *scene_camera = camera;
        *background = new_background;
        *environment = new_environment;
        // The rows copy the quads (a quad of the same bounds may have other edges).
        *small = super::small_scene(*flat, objects, shapes, meshes);
        true
    }
}

/// True when the collected objects (over `shapes` and `meshes`) are `scene`'s primitives as far
/// as its acceleration structure can tell: the same objects over the same primitive ranges, the
/// BVH built from the primitives' bounds alone, and its leaves keeping the triangles' vertices,
/// so equal bounds (and vertices) mean the same BVH and leaves. Other shapes are tested through
/// `Scene::shapes`, which the caller replaces.
fn same_geometry(objects: &[Object], shapes: &[Shape], meshes: &[Mesh], scene: &Scene) -> bool {
    use rayon::prelude::*;
    let bits = |v: Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    let box_bits = |b: Aabb| [bits(b.min), bits(b.max)];
    objects.len() == scene.objects.len()
        && objects.iter().zip(&scene.objects).all(|(a, b)| {
            (a.start, a.end) == (b.start, b.end)
                && match (a.kind, b.kind) {
                    (ObjectKind::Shape(i), ObjectKind::Shape(j)) => {
                        let (s, t) = (&shapes[i as usize], &scene.shapes[j as usize]);
                        !matches!(s, Shape::Triangle { .. }) && !matches!(t, Shape::Triangle { .. }) && box_bits(s.bounds(meshes)) == box_bits(t.bounds(&scene.meshes))
                    }
                    (ObjectKind::Mesh(m), ObjectKind::Mesh(n)) => {
                        let (m, n) = (&meshes[m as usize], &scene.meshes[n as usize]);
                        m.indices.len() == n.indices.len() && (0..m.indices.len() as u32).into_par_iter().all(|t| m.vertices(t).map(bits) == n.vertices(t).map(bits))
                    }
                    _ => false,
                }
        })
}

/// Makes an [`AreaLight`] (appended to `lights`) of every object whose material emits, as
/// [`SceneBuilder::build`] does, and records it in the object (else [`NO_LIGHT`]).
pub(super) fn add_area_lights(objects: &mut [Object], shapes: &[Shape], meshes: &[Mesh], materials: &[Material], lights: &mut Vec<Light>) {
    for o in objects.iter_mut() {
        o.light = NO_LIGHT;
        let m = &materials[o.material as usize];
        if let Some(emission) = m.emission.clone().filter(|e| !e.is_black()) {
            let object_shapes = match o.kind {
                ObjectKind::Shape(i) => vec![shapes[i as usize].clone()],
                ObjectKind::Mesh(mesh) => (0..o.end - o.start).map(|index| Shape::Triangle { mesh, index }).collect(),
            };
            if let Some(light) = AreaLight::new(object_shapes, meshes, emission, m.two_sided) {
                o.light = lights.len() as u32;
                lights.push(Light::Area(light));
            }
        }
    }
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
pub(super) fn ambient_intensity(lights: &[Light]) -> Spectral {
    Spectral::sum_emissions(lights.iter().filter_map(|l| if let Light::Ambient(c) = l { Some(c) } else { None }))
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
        let black = Texture::constant(Color::BLACK);
        let bsdf = Bsdf::Phong(Phong { ka: black.clone(), kd: Texture::constant(Color::grey(kd)), ks: black.clone(), shininess: 1.0, kr: black.clone(), kt: black, ior: 1.5.into(), normalized: false });
        Material { bsdf, emission: emission.map(|e| Texture::constant(Color::grey(e))), two_sided: false, normal_map: None }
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
        b.add_light(Light::Directional(Directional { to_light: vec3(0.0, 1.0, 0.0), intensity: Color::grey(intensity).into() }));
        let frame = CameraFrame::look_at(vec3(0.0, 1.5, 6.0), vec3(0.0, 0.8, 0.0), vec3(0.0, 1.0, 0.0)).unwrap();
        let h = 0.4 * fov_scale;
        (b, Camera { frame, projection: Projection::Perspective { half_width: h, half_height: h, aperture_radius: 0.0, focus_distance: 6.0 } })
    }

    fn image(scene: &Scene) -> Vec<[u32; 3]> {
        let settings = RenderSettings { width: 24, height: 24, filter: crate::film::Filter::Box, spp: 4, seed: 7, terms: false, clamp: None, spectral: false, response: Default::default(), sampler: Default::default() };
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
        assert!(edited.objects.iter().all(|o| o.light == NO_LIGHT));
        // Moving geometry builds the BVH again.
        let (b, camera) = scene(2.5, 0.3, 9.0, 0.9, 1.3);
        assert!(!b.rebuild_into(camera, &mut edited));
        let (b, camera) = scene(2.5, 0.3, 9.0, 0.9, 1.3);
        assert_eq!(image(&edited), image(&b.build(camera)));
    }
}
