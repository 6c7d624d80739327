//! The built runtime scene: primitives with their materials, meshes, lights, camera and BVH.
//!
//! Built once by [`SceneBuilder`] from the scene description (the `lumos-scene` crate), then
//! shared read-only by all render threads. An object is a run of primitives with one material;
//! every object whose material emits becomes an [`AreaLight`].

use crate::accel::{intersect4, Aabb, BoxKernel, Bvh, LeafTest, NodeFormat, TriangleBlock, EMPTY_LANE, NOT_TRIANGLE, PACKET, SmallPrimitive, SmallScene, SMALL_MAX_OTHERS, SMALL_MAX_ROWS};
use crate::bsdf::Material;
use crate::camera::Camera;
use crate::spectrum::{Sampled, Spectral, Wavelengths};
use crate::light::{Environment, EnvironmentSample, Light};
use crate::math::{Ray, Vec3, PI};
use crate::sampling::{square_to_uniform_sphere, Distribution1d};
use crate::shape::{Mesh, Shape, SurfaceGeometry, TriangleRay};
use std::sync::atomic::{AtomicUsize, Ordering};

mod edit;

/// Number of BVH builds in this process (lets tests check that parameter edits don't rebuild).
pub static BVH_BUILD_COUNT: AtomicUsize = AtomicUsize::new(0);

/// What an object is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectKind {
    /// One shape, `Scene::shapes[i]`.
    Shape(u32),
    /// Every triangle of `Scene::meshes[i]`, in order.
    Mesh(u32),
}

/// An object: the primitives `start..end`, with one material, and its area light if the
/// material emits. Objects partition the primitive indices in order, so a primitive's object is
/// found by binary search: nothing is stored per triangle but the mesh itself.
#[derive(Clone, Copy, Debug)]
pub struct Object {
    /// First primitive.
    pub start: u32,
    /// One past the last primitive.
    pub end: u32,
    /// What the primitives are.
    pub kind: ObjectKind,
    /// Material index.
    pub material: u32,
    /// Index in `Scene::lights` of the object's area light, or [`NO_LIGHT`].
    pub light: u32,
}

/// The object of primitive `p` among `objects` (in primitive order): a binary search.
#[inline]
fn object_of(objects: &[Object], p: u32) -> &Object {
    &objects[objects.partition_point(|o| o.end <= p)]
}

/// Collects the parts of a scene.
#[derive(Default)]
pub struct SceneBuilder {
    meshes: Vec<Mesh>,
    shapes: Vec<Shape>,
    materials: Vec<Material>,
    lights: Vec<Light>,
    objects: Vec<Object>,
    primitives: u32,
    background: Spectral,
    environment: Option<Environment>,
    /// How the BVH stores its nodes (None: by their number, [`Bvh::build_mixed`]).
    node_format: Option<NodeFormat>,
}

/// The centre of `b` and the scene radius of [`edit::scene_radius`].
fn sphere_around(b: Aabb) -> (Vec3, f32) {
    let centre = if b.is_empty() { Vec3::ZERO } else { (b.min + b.max) * 0.5 };
    (centre, edit::scene_radius(b))
}

impl SceneBuilder {
    /// The bounding sphere [`Scene::bounding_sphere`] of the scene this builder would build,
    /// without building its BVH: the primitives' bounds.
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        let meshes = self.meshes.iter().flat_map(|m| &m.positions).fold(Aabb::EMPTY, |b, &p| b.grow(p));
        sphere_around(self.shapes.iter().fold(meshes, |b, s| b.union(s.bounds(&self.meshes))))
    }

    /// An empty scene.
    pub fn new() -> SceneBuilder {
        SceneBuilder::default()
    }
    /// Makes the build store the BVH's nodes in `format` whatever their number (the hits are
    /// the same either way; for tests and benchmarks).
    pub fn set_node_format(&mut self, format: NodeFormat) {
        self.node_format = Some(format);
    }
    /// Adds a material; returns its index.
    pub fn add_material(&mut self, m: Material) -> u32 {
        self.materials.push(m);
        (self.materials.len() - 1) as u32
    }
    /// Adds an object made of one shape (a triangle of a mesh goes in with [`Self::add_mesh`]).
    pub fn add_shape(&mut self, shape: Shape, material: u32) {
        let start = self.primitives;
        self.objects.push(Object { start, end: start + 1, kind: ObjectKind::Shape(self.shapes.len() as u32), material, light: NO_LIGHT });
        self.shapes.push(shape);
        self.primitives += 1;
    }
    /// Adds an object made of all triangles of `mesh`.
    pub fn add_mesh(&mut self, mesh: Mesh, material: u32) {
        let start = self.primitives;
        let end = start.checked_add(mesh.indices.len() as u32).expect("fewer than 2^32 primitives");
        self.objects.push(Object { start, end, kind: ObjectKind::Mesh(self.meshes.len() as u32), material, light: NO_LIGHT });
        self.meshes.push(mesh);
        self.primitives = end;
    }
    /// Primitives added so far (shapes and triangles).
    pub fn primitive_count(&self) -> u32 {
        self.primitives
    }
    /// Adds a light that is not an object (ambient, directional, point, spot).
    pub fn add_light(&mut self, light: Light) {
        self.lights.push(light);
    }
    /// Sets the colour of rays that escape.
    pub fn set_background(&mut self, c: impl Into<Spectral>) {
        self.background = c.into();
    }
    /// Sets an environment map seen (and, in `path`, lit by) rays that escape; it replaces the
    /// background colour.
    pub fn set_environment(&mut self, env: Environment) {
        self.environment = Some(env);
    }
    /// Builds the BVH (in parallel, on the current rayon pool) and the area lights.
    pub fn build(self, camera: Camera) -> Scene {
        use rayon::prelude::*;
        let SceneBuilder { meshes, shapes, materials, mut lights, mut objects, primitives, background, environment, node_format } = self;
        edit::add_area_lights(&mut objects, &shapes, &meshes, &materials, &mut lights);
        // Bounds and kinds in primitive order, object by object.
        let mut bounds = Vec::with_capacity(primitives as usize);
        crate::alloc::advise_huge_pages(&bounds);
        let mut scalar = Vec::with_capacity(primitives as usize);
        for o in &objects {
            match o.kind {
                ObjectKind::Shape(i) => bounds.push(shapes[i as usize].bounds(&meshes)),
                ObjectKind::Mesh(m) => {
                    let mesh = &meshes[m as usize];
                    bounds.par_extend((0..mesh.indices.len() as u32).into_par_iter().map(|t| mesh.triangle_bounds(t)));
                }
            }
            scalar.resize(bounds.len(), matches!(o.kind, ObjectKind::Shape(_)));
        }
        let mut bvh = Bvh::build_as(&bounds, &scalar, node_format);
        BVH_BUILD_COUNT.fetch_add(1, Ordering::Relaxed);
        drop((bounds, scalar));
        let object_of = |p: u32| object_of(&objects, p);
        // Leaves name other shapes by their index in `shapes` (`shape_primitive` maps back).
        let shape_index = |p: u32| match object_of(p).kind {
            ObjectKind::Shape(i) => i,
            ObjectKind::Mesh(_) => unreachable!("a triangle in a scalar leaf"),
        };
        bvh.map_scalar_primitives(shape_index);
        let order = bvh.take_primitives();
        let mut blocks = Vec::with_capacity(order.len() / 4);
        crate::alloc::advise_huge_pages(&blocks);
        order
            .par_chunks(4)
            .map(|lanes| {
                // Spare lanes (EMPTY_LANE) come last in a block.
                let mut entries = [(0, None); 4];
                let mut n = 0;
                for &p in lanes.iter().filter(|&&p| p != EMPTY_LANE) {
                    let o = object_of(p);
                    entries[n] = match o.kind {
                        ObjectKind::Mesh(m) => (p, Some(meshes[m as usize].vertices(p - o.start).map(Vec3::to_array))),
                        ObjectKind::Shape(i) => (i, None),
                    };
                    n += 1;
                }
                TriangleBlock::new(&entries[..n])
            })
            .collect_into_vec(&mut blocks);
        drop(order);
        let shape_primitive = objects.iter().filter(|o| matches!(o.kind, ObjectKind::Shape(_))).map(|o| o.start).collect();
        let ambient = edit::ambient_intensity(&lights);
        let light_selection = edit::select_lights_by_power(&lights, environment.as_ref(), background.rgb, edit::scene_radius(bvh.bounds()));
        let material_uses_uv = materials.iter().map(Material::uses_uv).collect();
        let flat = blocks.is_empty() && (1..=FLAT_MAX_SHAPES).contains(&shapes.len());
        let small = small_scene(flat, &objects, &shapes, &meshes);
        Scene { meshes, shapes, shape_primitive, objects, material_uses_uv, materials, lights, camera, background, environment, ambient, light_selection, bvh, blocks, flat, small }
    }
}

/// The runtime scene.
pub struct Scene {
    /// Triangle meshes.
    pub meshes: Vec<Mesh>,
    /// The shapes of the objects that are not meshes (a mesh's triangles are not stored as
    /// shapes: see [`Scene::shape`]).
    pub shapes: Vec<Shape>,
    /// The primitive index of each of `shapes`.
    shape_primitive: Vec<u32>,
    /// The objects, in primitive order.
    pub objects: Vec<Object>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Lights, area lights of emissive objects included.
    pub lights: Vec<Light>,
    /// The camera.
    pub camera: Camera,
    /// Radiance of rays that escape (when there is no environment map).
    pub background: Spectral,
    /// The environment map, if any.
    pub environment: Option<Environment>,
    /// Sum of the ambient lights' intensities I_A.
    pub ambient: Spectral,
    /// Whether each material varies with texture coordinates (else hits skip computing them).
    material_uses_uv: Vec<bool>,
    /// Choice of a light in proportion to power: entries `0..lights.len()` are the lights, the
    /// last the background; `None` when nothing emits.
    pub light_selection: Option<Distribution1d>,
    bvh: Bvh,
    /// The primitives in the BVH's leaf order, four to a block, triangles with their vertices
    /// inline (one contiguous read per four triangle tests instead of primitive → shape → mesh
    /// indices → vertices); other shapes are tested through `shapes`.
    blocks: Vec<TriangleBlock>,
    /// Every primitive is a shape and there are at most [`FLAT_MAX_SHAPES`]: single rays test
    /// them all in order instead of walking the BVH.
    flat: bool,
    /// A scene of a few dozen quads and triangles: single rays test them all, eight at a time,
    /// instead of walking the BVH ([`SmallScene`]).
    small: Option<Box<SmallScene>>,
}

/// The rows of [`SmallScene`] over `objects`, where the scene is small enough and not flat
/// (a flat scene's shapes are tested one by one).
pub(crate) fn small_scene(flat: bool, objects: &[Object], shapes: &[Shape], meshes: &[Mesh]) -> Option<Box<SmallScene>> {
    let count: u32 = objects.iter().map(|o| o.end - o.start).sum();
    if flat || count as usize > SMALL_MAX_ROWS * 8 + SMALL_MAX_OTHERS {
        return None;
    }
    let mut primitives = Vec::with_capacity(count as usize);
    for o in objects {
        match o.kind {
            ObjectKind::Shape(i) => primitives.push(match &shapes[i as usize] {
                Shape::Quad(q) => SmallPrimitive::Quad(q, o.start),
                _ => SmallPrimitive::Other(i, o.start),
            }),
            ObjectKind::Mesh(m) => {
                let mesh = &meshes[m as usize];
                primitives.extend((o.start..o.end).map(|p| SmallPrimitive::Triangle(mesh.vertices(p - o.start).map(Vec3::to_array), p, m)));
            }
        }
    }
    SmallScene::new(&primitives).map(Box::new)
}

/// Scenes of at most this many shapes (no triangles) are traced without their BVH by single
/// rays: a ray then pays no reciprocal direction, root box test or stack (POV-Ray, too, bounds
/// nothing below three objects). The hits are the same.
const FLAT_MAX_SHAPES: usize = 4;

/// The leaf test of [`Scene::hit`]: keeps the nearest hit's primitive and shape parameters.
struct Closest<'a> {
    scene: &'a Scene,
    triangle_ray: TriangleRay,
    best: Option<(u32, [f32; 2])>,
}

impl<'a> Closest<'a> {
    #[inline(always)]
    fn new(scene: &'a Scene, ray: &Ray) -> Self {
        Closest { scene, triangle_ray: scene.triangle_ray(ray), best: None }
    }

    /// The hit found, `ray` being the traversed ray (its t_max shortened to the hit).
    fn hit(&self, ray: &Ray) -> Option<Hit> {
        self.best.map(|(primitive, params)| Hit { t: ray.t_max, primitive, params })
    }
}

impl LeafTest for Closest<'_> {
    #[inline(always)]
    fn test(&mut self, k: usize, ray: &mut Ray) -> bool {
        let Some(best) = self.scene.intersect_block(k, ray, &self.triangle_ray, false) else { return false };
        self.best = Some(best);
        true
    }
    #[inline(always)]
    fn test_scalar(&mut self, s: u32, ray: &mut Ray) -> bool {
        let Some((t, params)) = self.scene.shapes[s as usize].intersect(ray, &self.scene.meshes) else { return false };
        ray.t_max = t;
        self.best = Some((self.scene.shape_primitive[s as usize], params));
        true
    }
    #[inline(always)]
    fn prefetch(&mut self, k: usize) {
        crate::accel::prefetch(&self.scene.blocks[k], 3);
    }
}

/// The leaf test of [`Scene::occluded`]: any hit.
struct Any<'a> {
    scene: &'a Scene,
    triangle_ray: TriangleRay,
}

impl<'a> Any<'a> {
    fn new(scene: &'a Scene, ray: &Ray) -> Self {
        Any { scene, triangle_ray: scene.triangle_ray(ray) }
    }
}

impl LeafTest for Any<'_> {
    #[inline(always)]
    fn test(&mut self, k: usize, ray: &mut Ray) -> bool {
        self.scene.intersect_block(k, ray, &self.triangle_ray, true).is_some()
    }
    #[inline(always)]
    fn test_scalar(&mut self, s: u32, ray: &mut Ray) -> bool {
        self.scene.shapes[s as usize].intersect(ray, &self.scene.meshes).is_some()
    }
    #[inline(always)]
    fn prefetch(&mut self, k: usize) {
        crate::accel::prefetch(&self.scene.blocks[k], 3);
    }
}

/// Marks an object that is not an area light.
pub const NO_LIGHT: u32 = u32::MAX;

/// The closest primitive hit by a ray, before its surface geometry is computed.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Ray parameter.
    pub t: f32,
    /// Primitive index.
    pub primitive: u32,
    /// The two shape parameters of the hit (barycentrics b1, b2 for triangles).
    pub params: [f32; 2],
}

/// The closest surface hit by a ray.
#[derive(Clone, Copy, Debug)]
pub struct Intersection {
    /// Ray parameter.
    pub t: f32,
    /// Surface point.
    pub geometry: SurfaceGeometry,
    /// Primitive index.
    pub primitive: u32,
    /// Material index.
    pub material: u32,
}

impl Scene {
    /// `ray` prepared for triangle tests (skipped, division and all, in scenes without
    /// triangles, whose blocks never read it).
    #[inline(always)]
    fn triangle_ray(&self, ray: &Ray) -> TriangleRay {
        if self.meshes.is_empty() { TriangleRay::default() } else { TriangleRay::new(ray) }
    }

    /// Intersects the primitives of leaf block `k` on (0, ray.t_max): the nearest hit as
    /// (primitive, shape parameters), or with `any_hit` the first found, its t left in
    /// `ray.t_max`.
    #[inline(always)]
    fn intersect_block(&self, k: usize, ray: &mut Ray, triangle_ray: &TriangleRay, any_hit: bool) -> Option<(u32, [f32; 2])> {
        let block = &self.blocks[k];
        let flagged = block.flagged_lanes();
        let mut best = None;
        if flagged != 0b1111 {
            let hits = intersect4(block, triangle_ray, ray.t_max);
            if let Some(lane) = hits.nearest() {
                ray.t_max = hits.t[lane];
                best = Some((block.primitive[lane], [hits.b1[lane], hits.b2[lane]]));
                if any_hit {
                    return best;
                }
            }
        }
        if flagged == 0 {
            return best;
        }
        let mut others = block.scalar_lanes();
        while others != 0 {
            let lane = others.trailing_zeros() as usize;
            others &= others - 1;
            let s = block.primitive[lane] & !NOT_TRIANGLE;
            if let Some((t, params)) = self.shapes[s as usize].intersect(ray, &self.meshes) {
                ray.t_max = t;
                best = Some((self.shape_primitive[s as usize], params));
                if any_hit {
                    break;
                }
            }
        }
        best
    }

    /// The closest hit along `ray` within (0, t_max), without its surface geometry: the cheap
    /// part of [`Scene::intersect`] (what a ray-casting benchmark or a visibility query needs).
    #[inline(always)]
    pub fn hit(&self, ray: &Ray) -> Option<Hit> {
        self.hit_with::<false>(ray)
    }

    /// [`Scene::hit`]; with `INLINE` a small scene's kernels are inlined into the caller (for
    /// code compiled for AVX2: [`SmallScene::hit`]). The same results either way.
    #[inline(always)]
    pub fn hit_with<const INLINE: bool>(&self, ray: &Ray) -> Option<Hit> {
        let mut r = *ray;
        if self.flat {
            let mut best = None;
            for (s, shape) in self.shapes.iter().enumerate() {
                if let Some((t, params)) = shape.intersect(&r, &self.meshes) {
                    r.t_max = t;
                    best = Some((s, params));
                }
            }
            return best.map(|(s, params)| Hit { t: r.t_max, primitive: self.shape_primitive[s], params });
        }
        if let Some(small) = &self.small {
            return small.hit::<INLINE>(ray, &self.shapes, &self.meshes).map(|(t, primitive, params)| Hit { t, primitive, params });
        }
        let mut leaves = Closest::new(self, ray);
        self.bvh.traverse(&mut r, false, &mut leaves);
        leaves.hit(&r)
    }

    /// [`Scene::hit`] of each of `rays`, into `hits` (of the same length), several rays in
    /// flight at once so that one's memory waits overlap the others' work
    /// ([`Bvh::traverse_interleaved`]); the same results as one call per ray, faster where the
    /// scene does not fit in the caches.
    pub fn hit_batch(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), hits.len(), "one result per ray");
        self.bvh.traverse_interleaved(
            rays.len(),
            false,
            |i| (rays[i], Closest::new(self, &rays[i])),
            |i, ray, _, leaves| hits[i] = leaves.hit(&ray),
        );
    }

    /// [`Scene::occluded`] of each of `rays`, into `occluded`, interleaved like [`Scene::hit_batch`].
    pub fn occluded_batch(&self, rays: &[Ray], occluded: &mut [bool]) {
        assert_eq!(rays.len(), occluded.len(), "one result per ray");
        self.bvh.traverse_interleaved(rays.len(), true, |i| (rays[i], Any::new(self, &rays[i])), |i, _, hit, _| occluded[i] = hit);
    }

    /// [`Scene::hit`] of each of `rays`, into `hits` (of the same length), the rays traced in
    /// packets of [`PACKET`] consecutive ones ([`Bvh::traverse_packet`]): faster than one call
    /// per ray where consecutive rays travel alike (camera rays of neighbouring pixels), the
    /// same results.
    pub fn hit_packets(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), hits.len(), "one result per ray");
        self.packets(rays, false, Closest::new, |i, ray, test, _| hits[i] = test.hit(ray));
    }

    /// [`Scene::occluded`] of each of `rays`, into `occluded`, in packets like [`Scene::hit_packets`].
    pub fn occluded_packets(&self, rays: &[Ray], occluded: &mut [bool]) {
        assert_eq!(rays.len(), occluded.len(), "one result per ray");
        self.packets(rays, true, Any::new, |i, _, _, hit| occluded[i] = hit);
    }

    /// `rays` traversed in packets of [`PACKET`] with the leaf tests `make` gives them;
    /// `finish(i, ray, test, hit)` receives ray `i` after its traversal.
    fn packets<'a, T: LeafTest>(&'a self, rays: &[Ray], any_hit: bool, make: impl Fn(&'a Scene, &Ray) -> T, mut finish: impl FnMut(usize, &Ray, &T, bool)) {
        for (p, rays) in rays.chunks(PACKET).enumerate() {
            let n = rays.len();
            // Lanes past the last ray repeat it; they are not traversed.
            let mut packet: [Ray; PACKET] = std::array::from_fn(|r| rays[r.min(n - 1)]);
            let mut tests: [T; PACKET] = std::array::from_fn(|r| make(self, &packet[r.min(n - 1)]));
            let hit = self.bvh.traverse_packet(&mut packet[..n], &mut tests[..n], any_hit);
            for (r, (ray, test)) in packet[..n].iter().zip(&tests).enumerate() {
                finish(p * PACKET + r, ray, test, hit & (1 << r) != 0);
            }
        }
    }

    /// The closest hit along `ray` within (0, t_max), with its surface geometry.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray) -> Option<Intersection> {
        self.intersect_with::<false>(ray)
    }

    /// [`Scene::intersect`], with `INLINE` as in [`Scene::hit_with`].
    #[inline(always)]
    pub fn intersect_with<const INLINE: bool>(&self, ray: &Ray) -> Option<Intersection> {
        let Hit { t, primitive: p, params } = self.hit_with::<INLINE>(ray)?;
        let object = self.object(p);
        let material = object.material;
        let uses_uv = self.material_uses_uv[material as usize];
        let geometry = match object.kind {
            ObjectKind::Shape(i) => self.shapes[i as usize].geometry(ray, t, params, &self.meshes, uses_uv),
            ObjectKind::Mesh(m) => self.meshes[m as usize].geometry(p - object.start, params[0], params[1], uses_uv),
        };
        Some(Intersection { t, geometry, primitive: p, material })
    }

    /// True when something blocks `ray` within (0, t_max).
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.occluded_with::<false>(ray)
    }

    /// [`Scene::occluded`], with `INLINE` as in [`Scene::hit_with`].
    #[inline(always)]
    pub fn occluded_with<const INLINE: bool>(&self, ray: &Ray) -> bool {
        if self.flat {
            // A loop, not `Iterator::any`: that stayed a call, the shadow ray passed through
            // memory just after it was written (a stalled load at every shadow ray).
            for shape in &self.shapes {
                if shape.intersect(ray, &self.meshes).is_some() {
                    return true;
                }
            }
            return false;
        }
        if let Some(small) = &self.small {
            return small.occluded::<INLINE>(ray, &self.shapes, &self.meshes);
        }
        let mut r = *ray;
        self.bvh.traverse(&mut r, true, Any { scene: self, triangle_ray: self.triangle_ray(ray) })
    }

    /// Radiance arriving along a ray that escapes in direction `d`.
    #[inline]
    pub fn escaped(&self, d: Vec3, w: &Wavelengths) -> Sampled {
        match &self.environment {
            Some(env) => env.eval(d, w),
            None => self.background.emission(w),
        }
    }

    /// A direction toward the sky drawn from `u`, with the radiance arriving from it and its pdf
    /// per solid angle: an environment map by its importance, a uniform background uniformly
    /// over the sphere.
    #[inline]
    pub fn sample_sky(&self, u: [f32; 2], w: &Wavelengths) -> Option<EnvironmentSample> {
        match &self.environment {
            Some(env) => env.sample(u, w),
            None => Some(EnvironmentSample { direction: square_to_uniform_sphere(u), radiance: self.background.emission(w), pdf: 1.0 / (4.0 * PI) }),
        }
    }

    /// The pdf per solid angle with which [`Scene::sample_sky`] returns direction `d`.
    #[inline]
    pub fn sky_pdf(&self, d: Vec3) -> f32 {
        match &self.environment {
            Some(env) => env.pdf(d),
            None => 1.0 / (4.0 * PI),
        }
    }

    /// True when escaping rays carry light.
    pub fn has_sky(&self) -> bool {
        self.environment.is_some() || !self.background.is_black()
    }

    /// The material of a hit.
    pub fn material(&self, hit: &Intersection) -> &Material {
        &self.materials[hit.material as usize]
    }

    /// Bounds of the whole scene.
    pub fn bounds(&self) -> Aabb {
        self.bvh.bounds()
    }

    /// The centre and radius of a sphere bounding the scene (the lights at infinity enter
    /// through a disc of that radius).
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        sphere_around(self.bounds())
    }

    /// The emitted power of light `i` in lumos units, as light selection weighs it
    /// ([`Light::power`] with this scene's bounding radius).
    pub fn light_power(&self, i: usize) -> f32 {
        self.lights[i].power(edit::scene_radius(self.bounds()))
    }

    /// Bytes of the acceleration structure: BVH nodes and the leaf blocks (triangle vertices and
    /// primitive indices).
    pub fn bvh_memory_bytes(&self) -> usize {
        self.bvh.memory_bytes() + self.blocks.len() * std::mem::size_of::<TriangleBlock>()
    }

    /// Bytes of the tables beside the meshes and the BVH: shapes and objects (nothing per
    /// triangle).
    pub fn primitive_table_bytes(&self) -> usize {
        self.shapes.len() * (std::mem::size_of::<Shape>() + 4) + self.objects.len() * std::mem::size_of::<Object>()
    }

    /// Number of primitives (shapes and triangles).
    pub fn primitive_count(&self) -> usize {
        self.objects.last().map_or(0, |o| o.end as usize)
    }

    /// The object of primitive `p` (a binary search over the objects).
    #[inline]
    pub fn object(&self, p: u32) -> &Object {
        object_of(&self.objects, p)
    }

    /// Primitive `p` as a shape: borrowed from `shapes`, or a mesh's triangle.
    pub fn shape(&self, p: u32) -> std::borrow::Cow<'_, Shape> {
        let o = self.object(p);
        match o.kind {
            ObjectKind::Shape(i) => std::borrow::Cow::Borrowed(&self.shapes[i as usize]),
            ObjectKind::Mesh(m) => std::borrow::Cow::Owned(Shape::Triangle { mesh: m, index: p - o.start }),
        }
    }

    /// The box kernel of the BVH traversal.
    pub fn box_kernel(&self) -> BoxKernel {
        self.bvh.kernel()
    }

    /// Makes the BVH traversal use `kernel` (every kernel gives the same hits; for tests and
    /// benchmarks); false, changing nothing, when this CPU does not run it.
    pub fn set_box_kernel(&mut self, kernel: BoxKernel) -> bool {
        self.bvh.set_kernel(kernel)
    }

    /// Stores the BVH's nodes quantised (as the build does for large hierarchies; the hits
    /// stay the same: for tests and benchmarks). Returns whether they are.
    pub fn quantise_bvh(&mut self) -> bool {
        self.bvh.quantise()
    }

    /// How the BVH stores its nodes.
    pub fn bvh_node_format(&self) -> NodeFormat {
        self.bvh.node_format()
    }

    /// Number of BVH nodes.
    pub fn bvh_node_count(&self) -> usize {
        self.bvh.node_count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::Bsdf;
    use crate::camera::{CameraFrame, Projection};
    use crate::math::vec3;
    use crate::sampler::Sampler;
    use crate::sampling::square_to_uniform_sphere;
    use crate::shape::{Disc, Quad, Sphere};
    use crate::accel::IN_FLIGHT;

    /// The leaf-ordered primitive data (triangle vertices inline, other shapes through `shapes`)
    /// gives the same closest hits and occlusion as testing every primitive, with every box
    /// kernel this CPU runs.
    #[test]
    fn hits_through_the_leaves_equal_brute_force_on_mixed_primitives() {
        let mut s = Sampler::new(11, 0, 0, 0, 1);
        let mut b = SceneBuilder::new();
        let m = b.add_material(Material { bsdf: Bsdf::Black, emission: None, two_sided: false, normal_map: None });
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for i in 0..300u32 {
            let c = vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 6.0 - Vec3::splat(3.0);
            for _ in 0..3 {
                positions.push(c + vec3(s.next_1d(), s.next_1d(), s.next_1d()) - Vec3::splat(0.5));
            }
            indices.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        b.add_mesh(Mesh { positions, indices, ..Default::default() }, m);
        for k in 0..20 {
            let c = vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 6.0 - Vec3::splat(3.0);
            let shape = match k % 3 {
                0 => Shape::Sphere(Sphere { center: c, radius: 0.3 }),
                1 => Shape::Quad(Box::new(Quad::new(c, vec3(0.5, 0.1, 0.0), vec3(0.0, 0.2, 0.6)).unwrap())),
                _ => Shape::Disc(Box::new(Disc::new(c, vec3(0.3, 1.0, 0.2), 0.4).unwrap())),
            };
            b.add_shape(shape, m);
        }
        let frame = CameraFrame::look_at(vec3(0.0, 0.0, 5.0), Vec3::ZERO, vec3(0.0, 1.0, 0.0)).unwrap();
        let mut scene = b.build(Camera { frame, projection: Projection::Orthographic { half_width: 1.0, half_height: 1.0 } });
        let mut hits = 0;
        let kernels: Vec<BoxKernel> = [BoxKernel::Scalar, BoxKernel::Sse2, BoxKernel::Avx2].into_iter().filter(|k| k.is_supported()).collect();
        let rays: Vec<Ray> = (0..3000).map(|_| Ray::new(vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 8.0 - Vec3::splat(4.0), square_to_uniform_sphere(s.next_2d()))).collect();
        // Full-precision nodes, then quantised ones (the same hits).
        for format in [NodeFormat::Full, NodeFormat::Quantised] {
            if format == NodeFormat::Quantised {
                assert!(scene.quantise_bvh());
            }
            assert_eq!(scene.bvh_node_format(), format);
            for ray in &rays {
                let brute = (0..scene.primitive_count() as u32).filter_map(|p| scene.shape(p).intersect(ray, &scene.meshes).map(|h| (h.0, p))).min_by(|a, b| a.0.total_cmp(&b.0));
                for &kernel in &kernels {
                    assert!(scene.set_box_kernel(kernel));
                    let hit = scene.hit(ray);
                    assert_eq!(hit.map(|h| (h.t, h.primitive)), brute, "{kernel:?}, {format:?}");
                    assert_eq!(scene.occluded(ray), brute.is_some(), "{kernel:?}, {format:?}");
                }
                hits += brute.is_some() as u32;
            }
        }
        assert!(hits > 600, "the rays hit often enough to test ({hits})");
    }

    /// Asserts that `scene.hit` and `scene.occluded` give, ray by ray, the results of the BVH's
    /// walk (`hit_batch`, `occluded_batch`) bit for bit; returns the hits.
    fn assert_hits_as_the_walk(scene: &Scene, rays: &[Ray], what: &str) -> Vec<Option<Hit>> {
        let bits = |h: Option<Hit>| h.map(|h| (h.t.to_bits(), h.primitive, h.params.map(f32::to_bits)));
        let mut walked = vec![None; rays.len()];
        scene.hit_batch(rays, &mut walked);
        let mut blocked = vec![false; rays.len()];
        scene.occluded_batch(rays, &mut blocked);
        rays.iter()
            .enumerate()
            .map(|(i, ray)| {
                let hit = scene.hit(ray);
                assert_eq!(bits(hit), bits(walked[i]), "{what}, ray {i}");
                assert_eq!(scene.occluded(ray), blocked[i], "{what}, ray {i}");
                hit
            })
            .collect()
    }

    /// A scene of at most FLAT_MAX_SHAPES shapes is traced by single rays without its BVH: the
    /// same hits, bit for bit, as the BVH's walk (`hit_batch`, `occluded_batch`), and the
    /// brute-force nearest hit, for touching and overlapping shapes.
    #[test]
    fn flat_scenes_hit_as_their_bvh_does() {
        let mut s = Sampler::new(13, 0, 0, 0, 1);
        let m = |b: &mut SceneBuilder| b.add_material(Material { bsdf: Bsdf::Black, emission: None, two_sided: false, normal_map: None });
        for count in 1..=FLAT_MAX_SHAPES + 1 {
            let mut b = SceneBuilder::new();
            let mat = m(&mut b);
            // A floor quad, then spheres resting on it and overlapping one another.
            b.add_shape(Shape::Quad(Box::new(Quad::new(vec3(-3.0, -1.0, 3.0), vec3(6.0, 0.0, 0.0), vec3(0.0, 0.0, -6.0)).unwrap())), mat);
            for k in 1..count {
                b.add_shape(Shape::Sphere(Sphere { center: vec3(k as f32 * 0.7 - 1.5, -0.2, 0.0), radius: 0.8 }), mat);
            }
            let frame = CameraFrame::look_at(vec3(0.0, 0.0, 5.0), Vec3::ZERO, vec3(0.0, 1.0, 0.0)).unwrap();
            let scene = b.build(Camera { frame, projection: Projection::Orthographic { half_width: 1.0, half_height: 1.0 } });
            assert_eq!(scene.flat, count <= FLAT_MAX_SHAPES);
            let rays: Vec<Ray> = (0..3000)
                .map(|_| {
                    let mut ray = Ray::new(vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 6.0 - Vec3::splat(3.0), square_to_uniform_sphere(s.next_2d()));
                    ray.t_max = if s.next_1d() < 0.5 { 0.5 + 4.0 * s.next_1d() } else { f32::INFINITY };
                    ray
                })
                .collect();
            let hits = assert_hits_as_the_walk(&scene, &rays, &format!("{count} shapes"));
            let mut found = 0;
            for (i, (ray, &hit)) in rays.iter().zip(&hits).enumerate() {
                let brute = (0..scene.primitive_count() as u32).filter_map(|p| scene.shape(p).intersect(ray, &scene.meshes).map(|h| h.0)).min_by(f32::total_cmp);
                assert_eq!(hit.map(|h| h.t), brute, "{count} shapes, ray {i}");
                found += hit.is_some() as u32;
            }
            assert!(found > 300 && found < 2700, "hits and misses both occur ({found})");
        }
    }

    /// A small scene (a room of quads with two boxes of triangles and a sphere in it, as the
    /// Cornell box) traced without its BVH finds the hits of the BVH's walk, bit for bit, and
    /// larger ones keep the walk; rays from inside and outside, some ending short.
    #[test]
    fn small_scenes_hit_as_their_bvh_does() {
        let mut s = Sampler::new(14, 0, 0, 0, 1);
        for boxes in [2, 6] {
            let mut b = SceneBuilder::new();
            let m = b.add_material(Material { bsdf: Bsdf::Black, emission: None, two_sided: false, normal_map: None });
            let walls = [(vec3(-1.0, -1.0, 1.0), vec3(2.0, 0.0, 0.0), vec3(0.0, 0.0, -2.0)), (vec3(-1.0, 1.0, -1.0), vec3(2.0, 0.0, 0.0), vec3(0.0, 0.0, 2.0)), (vec3(-1.0, -1.0, -1.0), vec3(2.0, 0.0, 0.0), vec3(0.0, 2.0, 0.0)), (vec3(1.0, -1.0, -1.0), vec3(0.0, 0.0, 2.0), vec3(0.0, 2.0, 0.0)), (vec3(-1.0, -1.0, 1.0), vec3(0.0, 0.0, -2.0), vec3(0.0, 2.0, 0.0)), (vec3(-0.2, 0.99, -0.2), vec3(0.4, 0.0, 0.0), vec3(0.0, 0.0, 0.4))];
            for (o, u, v) in walls {
                b.add_shape(Shape::Quad(Box::new(Quad::new(o, u, v).unwrap())), m);
            }
            for k in 0..boxes {
                // A box of twelve triangles, turned about y.
                let (c, h, a) = (vec3(k as f32 * 0.3 - 0.6, -0.6, (k % 2) as f32 * 0.5 - 0.25), 0.2 + 0.05 * k as f32, 0.3 * k as f32);
                let corner = |i: u32| {
                    let p = vec3(if i & 1 != 0 { h } else { -h }, if i & 2 != 0 { h } else { -h }, if i & 4 != 0 { h } else { -h });
                    c + vec3(p.x * a.cos() - p.z * a.sin(), p.y, p.x * a.sin() + p.z * a.cos())
                };
                let positions = (0..8).map(corner).collect();
                let faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
                let indices = faces.iter().flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]).collect();
                b.add_mesh(Mesh { positions, indices, ..Default::default() }, m);
            }
            b.add_shape(Shape::Sphere(Sphere { center: vec3(0.4, 0.3, 0.2), radius: 0.25 }), m);
            let frame = CameraFrame::look_at(vec3(0.0, 0.0, 5.0), Vec3::ZERO, vec3(0.0, 1.0, 0.0)).unwrap();
            let scene = b.build(Camera { frame, projection: Projection::Orthographic { half_width: 1.0, half_height: 1.0 } });
            assert_eq!(scene.small.is_some(), boxes == 2 && SmallScene::supported(), "{boxes} boxes");
            let rays: Vec<Ray> = (0..20_000)
                .map(|i| {
                    let o = vec3(s.next_1d(), s.next_1d(), s.next_1d()) * if i % 4 == 0 { 4.0 } else { 1.9 } - Vec3::splat(if i % 4 == 0 { 2.0 } else { 0.95 });
                    let mut ray = Ray::new(o, square_to_uniform_sphere(s.next_2d()));
                    ray.t_max = if s.next_1d() < 0.5 { 0.1 + 2.0 * s.next_1d() } else { f32::INFINITY };
                    ray
                })
                .collect();
            let hits = assert_hits_as_the_walk(&scene, &rays, &format!("{boxes} boxes"));
            let found = hits.iter().filter(|h| h.is_some_and(|h| h.primitive >= 6)).count();
            assert!(found > 1_000, "the boxes and the sphere are hit ({found})");
        }
    }

    /// `hit_batch` and `occluded_batch` (several rays in flight) and `hit_packets` and
    /// `occluded_packets` (rays traversed together) give exactly the results of one `hit` and
    /// `occluded` call per ray, for batches smaller than, equal to and larger than the number
    /// in flight or a packet, with every box kernel this CPU runs; on scattered rays and on a
    /// fan of camera-like rays (which packets share nodes on).
    #[test]
    fn batches_and_packets_equal_one_ray_at_a_time() {
        let mut s = Sampler::new(12, 0, 0, 0, 1);
        let mut b = SceneBuilder::new();
        let m = b.add_material(Material { bsdf: Bsdf::Black, emission: None, two_sided: false, normal_map: None });
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for i in 0..20_000u32 {
            let c = vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 6.0 - Vec3::splat(3.0);
            for _ in 0..3 {
                positions.push(c + (vec3(s.next_1d(), s.next_1d(), s.next_1d()) - Vec3::splat(0.5)) * 0.3);
            }
            indices.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        b.add_mesh(Mesh { positions, indices, ..Default::default() }, m);
        for k in 0..30 {
            let c = vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 6.0 - Vec3::splat(3.0);
            b.add_shape(if k % 2 == 0 { Shape::Sphere(Sphere { center: c, radius: 0.2 }) } else { Shape::Disc(Box::new(Disc::new(c, vec3(0.3, 1.0, 0.2), 0.3).unwrap())) }, m);
        }
        let frame = CameraFrame::look_at(vec3(0.0, 0.0, 5.0), Vec3::ZERO, vec3(0.0, 1.0, 0.0)).unwrap();
        let mut scene = b.build(Camera { frame, projection: Projection::Orthographic { half_width: 1.0, half_height: 1.0 } });
        let mut rays: Vec<Ray> = (0..2000)
            .map(|_| {
                let o = vec3(s.next_1d(), s.next_1d(), s.next_1d()) * 8.0 - Vec3::splat(4.0);
                let mut ray = Ray::new(o, square_to_uniform_sphere(s.next_2d()));
                ray.t_max = 1.0 + 8.0 * s.next_1d();
                ray
            })
            .collect();
        // A 40×50 fan from one eye, in rows: neighbours in a packet travel alike.
        for y in 0..50 {
            for x in 0..40 {
                let d = vec3(x as f32 / 40.0 - 0.5, y as f32 / 50.0 - 0.5, -1.0);
                let mut ray = Ray::new(vec3(0.1, -0.2, 6.0), d);
                ray.t_max = if (x + y) % 5 == 0 { 6.0 } else { f32::INFINITY };
                rays.push(ray);
            }
        }
        let bits = |h: Option<Hit>| h.map(|h| (h.t.to_bits(), h.primitive, h.params.map(f32::to_bits)));
        // Every kernel with full-precision nodes, then with quantised ones: the same results.
        let kernels: Vec<BoxKernel> = [BoxKernel::Scalar, BoxKernel::Sse2, BoxKernel::Avx2].into_iter().filter(|k| k.is_supported()).collect();
        let mut reference: Option<(Vec<_>, Vec<bool>)> = None;
        for (kernel, quantised) in kernels.iter().map(|&k| (k, false)).chain(kernels.iter().map(|&k| (k, true))) {
            if quantised {
                assert!(scene.quantise_bvh());
            }
            assert!(scene.set_box_kernel(kernel));
            let single: Vec<_> = rays.iter().map(|r| bits(scene.hit(r))).collect();
            let blocked: Vec<bool> = rays.iter().map(|r| scene.occluded(r)).collect();
            let (first_single, first_blocked) = reference.get_or_insert_with(|| (single.clone(), blocked.clone()));
            assert!(single == *first_single && blocked == *first_blocked, "{kernel:?}, quantised {quantised}: the hits of the first kernel");
            let found = single[..2000].iter().filter(|h| h.is_some()).count();
            assert!(found > 200 && found < 1800, "hits and misses both occur ({found})");
            for (start, n) in [(0, 0), (0, 1), (0, 7), (0, IN_FLIGHT), (0, IN_FLIGHT + 1), (0, 2000), (2000, 2000), (2003, 13)] {
                let range = start..start + n;
                let mut hits = vec![None; n];
                scene.hit_batch(&rays[range.clone()], &mut hits);
                assert!(hits.into_iter().map(bits).eq(single[range.clone()].iter().copied()), "{kernel:?}, quantised {quantised}, {n} rays from {start}");
                let mut hits = vec![None; n];
                scene.hit_packets(&rays[range.clone()], &mut hits);
                assert!(hits.into_iter().map(bits).eq(single[range.clone()].iter().copied()), "{kernel:?}, packets of {n} rays from {start}");
                let mut occluded = vec![false; n];
                scene.occluded_batch(&rays[range.clone()], &mut occluded);
                assert_eq!(occluded, blocked[range.clone()], "{kernel:?}, {n} rays from {start}");
                let mut occluded = vec![false; n];
                scene.occluded_packets(&rays[range.clone()], &mut occluded);
                assert_eq!(occluded, blocked[range.clone()], "{kernel:?}, packets of {n} rays from {start}");
            }
            let fan_hits = single[2000..].iter().filter(|h| h.is_some()).count();
            assert!(fan_hits > 200 && fan_hits < 1900, "the fan hits and misses ({fan_hits})");
        }
    }
}

#[cfg(test)]
mod kernel_tests {
    use super::*;
    use crate::bsdf::{Bsdf, Phong};
    use crate::camera::{CameraFrame, Projection};
    use crate::integrator::{Integrator, Path};
    use crate::math::vec3;
    use crate::render::{render, RenderSettings};
    use crate::sampler::Sampler;
    use crate::shape::{Quad, Sphere};
    use crate::texture::Texture;
    use crate::color::Color;
    use std::sync::atomic::AtomicBool;

    /// A path-traced image of a scene with a few thousand triangles (a BVH of hundreds of nodes),
    /// spheres and an emissive quad has the same bits with every box kernel this CPU runs, with
    /// full-precision and with quantised nodes.
    #[test]
    fn renders_are_the_same_with_every_box_kernel() {
        let grey = |x: f32| Texture::constant(Color::grey(x));
        let diffuse = |kd: f32, emission: Option<f32>| Material { bsdf: Bsdf::Phong(Phong { ka: grey(0.0), kd: grey(kd), ks: grey(0.0), shininess: 1.0, kr: grey(0.0), kt: grey(0.0), ior: 1.5.into(), normalized: false }), emission: emission.map(grey), two_sided: false, normal_map: None };
        let mut b = SceneBuilder::new();
        let m = b.add_material(diffuse(0.7, None));
        let e = b.add_material(diffuse(0.0, Some(5.0)));
        let mut s = Sampler::new(3, 0, 0, 0, 1);
        let (mut positions, mut indices) = (Vec::new(), Vec::new());
        for i in 0..4000u32 {
            let c = vec3(s.next_1d() * 4.0 - 2.0, s.next_1d() * 2.0, s.next_1d() * 4.0 - 2.0);
            for _ in 0..3 {
                positions.push(c + (vec3(s.next_1d(), s.next_1d(), s.next_1d()) - Vec3::splat(0.5)) * 0.3);
            }
            indices.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        b.add_mesh(Mesh { positions, indices, ..Default::default() }, m);
        b.add_shape(Shape::Sphere(Sphere { center: vec3(0.5, 1.0, 0.5), radius: 0.4 }), m);
        b.add_shape(Shape::Quad(Box::new(Quad::new(vec3(-3.0, 0.0, 3.0), vec3(6.0, 0.0, 0.0), vec3(0.0, 0.0, -6.0)).unwrap())), m);
        b.add_shape(Shape::Quad(Box::new(Quad::new(vec3(-0.5, 3.0, -0.5), vec3(1.0, 0.0, 0.0), vec3(0.0, 0.0, 1.0)).unwrap())), e);
        let frame = CameraFrame::look_at(vec3(0.0, 2.0, 6.0), vec3(0.0, 0.8, 0.0), vec3(0.0, 1.0, 0.0)).unwrap();
        let mut scene = b.build(Camera { frame, projection: Projection::Perspective { half_width: 0.5, half_height: 0.5, aperture_radius: 0.0, focus_distance: 6.0 } });
        assert!(scene.bvh_node_count() >= 64, "a hierarchy the AVX2 walk serves by default ({} nodes)", scene.bvh_node_count());
        let settings = RenderSettings { width: 32, height: 32, filter: crate::film::Filter::Box, spp: 4, seed: 1, terms: false, clamp: None, spectral: false, response: Default::default(), sampler: Default::default() };
        let mut images = Vec::new();
        // With full-precision nodes, then with quantised ones.
        for quantised in [false, true] {
            if quantised {
                assert!(scene.quantise_bvh());
            }
            for kernel in [BoxKernel::Scalar, BoxKernel::Sse2, BoxKernel::Avx2] {
                if scene.set_box_kernel(kernel) {
                    let out = render(&scene, &Path::default() as &dyn Integrator, &settings, &|_, _| {}, &AtomicBool::new(false)).unwrap();
                    images.push(((kernel, quantised), out.beauty.iter().map(|c| c.to_array().map(f32::to_bits)).collect::<Vec<_>>()));
                }
            }
        }
        assert!(images.iter().any(|(_, img)| img.iter().any(|p| p.iter().any(|&b| b != 0))), "the image is not black");
        for (kernel, img) in &images[1..] {
            assert!(img == &images[0].1, "{kernel:?} renders as {:?}", images[0].0);
        }
    }
}
