//! The scene as the shader reads it: plain arrays of words and vec4s, in the layouts that
//! src/local.wgsl documents at its bindings.

use lumos_core::accel::{Bvh, NodeFormat, WIDTH};
use lumos_core::bsdf::measured::{HALF_COLUMNS, HALF_ROWS, THETA_O_BINS};
use lumos_core::bsdf::{Bsdf, Material, Measured};
use lumos_core::sampling::Distribution1d;
use lumos_core::camera::Projection;
use lumos_core::film::Filter;
use lumos_core::light::Light;
use lumos_core::render::RenderSettings;
use lumos_core::sampler::SamplerKind;
use lumos_core::scene::Scene;
use lumos_core::shape::Shape;
use lumos_core::spectrum::{Sampled, Wavelengths};
use lumos_core::texture::{TexelFilter, Texture, Wrap};
use std::sync::Arc;
use wgpu::util::DeviceExt;

/// Primitive kinds, as the shader numbers them.
const TRIANGLE: u32 = 0;
const SPHERE: u32 = 1;
const QUAD: u32 = 2;
const DISC: u32 = 3;

/// A triangle's flags in the fourth word of its `info` entry: it has texture coordinates, it
/// has vertex normals (then its `prim_data` has three more vec4s).
const HAS_UV: u32 = 1;
const HAS_NORMALS: u32 = 2;

/// The materials' textures as the shader reads them (binding 8, `textures`): words 0 and 1 the
/// word where the texels start and the number of textures, then from word 4 sixteen words per
/// texture (kind 1 checker / 2 image, wrap | filter << 1, width, height, scale u, scale v, first
/// texel relative to the texels' start, 0, the even colour rgb, 0, the odd colour rgb, 0), then
/// the images' texels, three words (rgb) each, bottom row first. A photometric table (kind 3)
/// and an environment map (kind 4) have headers too, word 6 where their data start.
#[derive(Default)]
struct TextureTable {
    headers: Vec<u32>,
    texels: Vec<u32>,
    /// The textures already in the table, with their ids.
    known: Vec<(Texture, u32)>,
    /// The images whose texels are in the table (by their shared texels), with their offsets.
    images: Vec<(*const lumos_core::texture::TextureImage, u32)>,
    /// The measured BRDFs in the table (by their shared tables), with their ids.
    measured: Vec<(*const Measured, f32)>,
}

/// Words of a measured BRDF's data before its first θ_o bin: the dims, the rows' edges, the
/// rows' cells (measured.wgsl's `MEASURED_HEAD`).
const MEASURED_HEAD: usize = 4 + (HALF_ROWS + 1) + HALF_ROWS;
/// Words per θ_o bin: the rows' total and running sums, then per row the columns' total and
/// running sums (measured.wgsl's `MEASURED_BIN`).
const MEASURED_BIN: usize = 1 + HALF_ROWS + HALF_ROWS * (1 + HALF_COLUMNS);
// The shader's constants.
const _: () = assert!(THETA_O_BINS == 32 && HALF_ROWS == 64 && HALF_COLUMNS == 32 && MEASURED_HEAD == 133 && MEASURED_BIN == 2177);

impl TextureTable {
    /// The id of `t` in the table as an f32 (exact: ids stay far below 2²⁴), added on first
    /// use; −1 for a constant, which the material's own colour slot holds.
    fn id(&mut self, t: &Texture) -> f32 {
        if let Texture::Constant(_) = t {
            return -1.0;
        }
        if let Some((_, id)) = self.known.iter().find(|(k, _)| k == t) {
            return *id as f32;
        }
        let id = (self.headers.len() / 16) as u32;
        let bits = |c: lumos_core::Color| [c.r.to_bits(), c.g.to_bits(), c.b.to_bits(), 0];
        match t {
            Texture::Checker { even, odd, scale } => {
                self.headers.extend([1, 0, 0, 0, scale[0].to_bits(), scale[1].to_bits(), 0, 0]);
                self.headers.extend(bits(even.rgb));
                self.headers.extend(bits(odd.rgb));
            }
            Texture::Image(image) => {
                let img = &*image.image;
                let key = Arc::as_ptr(&image.image);
                let offset = match self.images.iter().find(|(k, _)| *k == key) {
                    Some((_, offset)) => *offset,
                    None => {
                        let offset = self.texels.len() as u32;
                        for j in 0..img.height() {
                            for i in 0..img.width() {
                                let c = img.texel(i, j);
                                self.texels.extend([c.r.to_bits(), c.g.to_bits(), c.b.to_bits()]);
                            }
                        }
                        self.images.push((key, offset));
                        offset
                    }
                };
                let flags = (image.wrap == Wrap::Clamp) as u32 | ((image.filter == TexelFilter::Nearest) as u32) << 1;
                self.headers.extend([2, flags, img.width() as u32, img.height() as u32, image.scale[0].to_bits(), image.scale[1].to_bits(), offset, 0]);
                self.headers.extend([0; 8]);
            }
            Texture::Constant(_) => unreachable!("constants have no entry"),
        }
        self.known.push((t.clone(), id));
        id as f32
    }

    /// [`TextureTable::id`], a constant given an entry too (a checker of one colour): for a
    /// normal map, which has no colour slot of its own.
    fn id_of_any(&mut self, t: &Texture) -> f32 {
        match t {
            Texture::Constant(c) => self.id(&Texture::Checker { even: c.clone(), odd: c.clone(), scale: [1.0, 1.0] }),
            _ => self.id(t),
        }
    }

    /// A header of `kind` pointing at texel word `at` (for data other than textures, whose
    /// offset an f32 could not hold exactly past 2²⁴ words): its id, as an f32 (exact).
    fn data_header(&mut self, kind: u32, at: usize) -> f32 {
        let id = self.headers.len() / 16;
        self.headers.extend([kind, 0, 0, 0, 0, 0, at as u32, 0]);
        self.headers.extend([0; 8]);
        id as f32
    }

    /// The id of photometric table `p` (kind 3; its data: nc, ng, the C angles, the γ angles,
    /// then nc rows of ng candela values, f32 bits).
    fn profile(&mut self, p: &lumos_core::light::Photometry) -> f32 {
        let at = self.texels.len();
        self.texels.extend([p.c.len() as u32, p.gamma.len() as u32]);
        self.texels.extend(p.c.iter().chain(&p.gamma).chain(p.candela.iter().flatten()).map(|&v| (v as f32).to_bits()));
        self.data_header(3, at)
    }

    /// The id of environment map `env` (kind 4; its data: width, height, the rotation, the row distribution's total and running sums (height of them), per row its
    /// column distribution's total (0: a black row) and running sums (width), then the pixels,
    /// rgb, top row first (f32 bits).
    fn environment(&mut self, env: &lumos_core::light::Environment) -> f32 {
        let at = self.texels.len();
        let (w, h) = env.size();
        let (rows, columns) = env.distributions();
        self.texels.extend([w as u32, h as u32, env.rotation().to_bits()]);
        self.distribution(Some(rows), h);
        for column in columns {
            self.distribution(column.as_ref(), w);
        }
        for y in 0..h {
            for x in 0..w {
                let c = env.pixel(x, y);
                self.texels.extend([c.r.to_bits(), c.g.to_bits(), c.b.to_bits()]);
            }
        }
        self.data_header(4, at)
    }

    /// The id of measured BRDF `m` (kind 5; its data: n_h, n_d, n_p, 0, the rows' edges
    /// (1 − cos θ_h) and cells (`Measured::rows`), then per θ_o bin the rows' total (0: the
    /// cosine lobe alone) and running sums, and per row the columns' total (0: no weight) and
    /// running sums, then the table's values, rgb per bin, in the table's order (f32 bits).
    fn measured(&mut self, m: &Arc<Measured>) -> f32 {
        let key = Arc::as_ptr(m);
        if let Some((_, id)) = self.measured.iter().find(|(k, _)| *k == key) {
            return *id;
        }
        let at = self.texels.len();
        let table = m.table();
        let [nh, nd, np] = table.dims();
        self.texels.extend([nh as u32, nd as u32, np as u32, 0]);
        let (edges, cells) = m.rows();
        self.texels.extend(edges.iter().chain(cells).map(|v| v.to_bits()));
        for bin in m.half_distributions() {
            match bin {
                Some((rows, columns)) => {
                    self.distribution(Some(rows), HALF_ROWS);
                    for c in columns {
                        self.distribution(c.as_ref(), HALF_COLUMNS);
                    }
                }
                None => self.texels.resize(self.texels.len() + MEASURED_BIN, 0),
            }
        }
        debug_assert_eq!(self.texels.len(), at + MEASURED_HEAD + THETA_O_BINS * MEASURED_BIN);
        self.texels.extend(table.values().iter().flatten().map(|v| v.to_bits()));
        let id = self.data_header(5, at);
        self.measured.push((key, id));
        id
    }

    /// The id of the filter table `t` (kind 6; its data: the bins n, the radius, the weight
    /// c, the bins' total, their running sums (n), then per bin 1 where the filter is
    /// negative).
    fn filter(&mut self, t: &lumos_core::film::FilterTable) -> f32 {
        let at = self.texels.len();
        let n = t.negative.len();
        self.texels.extend([n as u32, t.radius.to_bits(), t.weight.to_bits()]);
        self.distribution(Some(&t.bins), n);
        self.texels.extend(t.negative.iter().map(|&b| b as u32));
        self.data_header(6, at)
    }

    /// Distribution `d` of `n` items as the shaders read one: its total, then its running sums
    /// (f32 bits); `None` (no weight) as n + 1 zeros.
    fn distribution(&mut self, d: Option<&Distribution1d>, n: usize) {
        match d {
            Some(d) => {
                self.texels.push(d.total().to_bits());
                self.texels.extend(d.cdf().iter().map(|c| c.to_bits()));
            }
            None => self.texels.resize(self.texels.len() + 1 + n, 0),
        }
    }

    /// The table's words.
    fn words(self) -> Vec<u32> {
        let start = 4 + self.headers.len() as u32;
        let mut words = vec![start, (self.headers.len() / 16) as u32, 0, 0];
        words.extend(self.headers);
        words.extend(self.texels);
        words
    }
}

/// The ten vec4s of material `m` (their layout: common.wgsl, `materials`), its textures added to
/// `textures`.
fn material_record(m: &Material, textures: &mut TextureTable) -> [[f32; 4]; 10] {
    let rgb_mode = &Wavelengths::RGB;
    let c = |t: &Texture| constant(t).unwrap_or_default();
    let none = Texture::constant(lumos_core::Color::BLACK);
    // The kind, the constant colours and factors, and the textures of the colour slots K_A,
    // K_D, K_S, K_R, K_T (−1 where constant) and of the metallic-roughness map.
    let mut r = [[0.0f32; 4]; 10];
    let (ka, kd, ks, kr, kt, mr) = match &m.bsdf {
        Bsdf::Phong(p) => {
            r[0] = v4(c(&p.ka), 1.0);
            r[1] = v4(c(&p.kd), p.shininess);
            r[2] = v4(c(&p.ks), p.normalized as u32 as f32);
            r[4] = v4(c(&p.kr), p.ior.at(rgb_mode));
            r[5] = v4(c(&p.kt), 0.0);
            (&p.ka, &p.kd, &p.ks, &p.kr, &p.kt, None)
        }
        Bsdf::Mirror { reflectance } => {
            r[0][3] = 2.0;
            r[2] = v4(c(reflectance), 0.0);
            (&none, &none, reflectance, &none, &none, None)
        }
        Bsdf::Dielectric { ior, tint } => {
            r[0][3] = 3.0;
            r[4] = v4([0.0; 3], ior.at(rgb_mode));
            r[5] = v4(c(tint), 0.0);
            (&none, &none, &none, &none, tint, None)
        }
        Bsdf::Pbr(p) => {
            // The base colour in K_D's slot; metallic, roughness, transmission in K_S's.
            r[0][3] = 4.0;
            r[1] = v4(c(&p.base_color), 0.0);
            r[2] = [p.metallic, p.roughness, p.transmission, 0.0];
            r[4] = v4([0.0; 3], p.ior.at(rgb_mode));
            (&none, &p.base_color, &none, &none, &none, p.metallic_roughness.as_ref())
        }
        Bsdf::Conductor(cd) => {
            // η in K_D's slot with the GGX α (0: smooth), k in K_S's.
            r[0][3] = 5.0;
            r[1] = v4(rgb(cd.eta.value(rgb_mode)), cd.ggx.map_or(0.0, |g| g.alpha));
            r[2] = v4(rgb(cd.k.value(rgb_mode)), 0.0);
            (&none, &none, &none, &none, &none, None)
        }
        Bsdf::Measured(measured) => {
            // Its data's id in K_S's slot.
            r[0][3] = 6.0;
            r[2][0] = textures.measured(measured);
            (&none, &none, &none, &none, &none, None)
        }
        // An emitter.
        Bsdf::Black => (&none, &none, &none, &none, &none, None),
    };
    r[3] = v4(m.emission.as_ref().map_or([0.0; 3], |e| constant(e).unwrap_or_default()), m.two_sided as u32 as f32);

    // The denoiser's albedo, and whether the features look through the material.
    let albedo = m.albedo([0.0; 2]);
    r[6] = v4([albedo.r, albedo.g, albedo.b], (m.is_delta() && !matches!(m.bsdf, Bsdf::Black)) as u32 as f32);
    // Whether the albedo varies with the textures.
    let emitter_varies = matches!(m.bsdf, Bsdf::Black) && m.emission.as_ref().is_some_and(Texture::varies);
    let varies = emitter_varies || [kd, ks, kt].iter().any(|t| t.varies());
    r[7] = [textures.id(ka), textures.id(kd), textures.id(ks), textures.id(kr)];
    let normal_map = m.normal_map.as_ref().map_or(-1.0, |t| textures.id_of_any(t));
    r[8] = [textures.id(kt), varies as u32 as f32, normal_map, mr.map_or(-1.0, |t| textures.id_of_any(t))];
    let emission = m.emission.as_ref().map_or(-1.0, |e| textures.id(e));
    // Whether anything reads the hit's texture coordinates.
    let with_uv = r[7].iter().chain(&[r[8][0], r[8][2], r[8][3], emission]).any(|&id| id >= 0.0);
    r[9] = [emission, with_uv as u32 as f32, 0.0, 0.0];
    r
}

/// The uploaded arrays, in binding order 1 to 6, then 8 (their layouts: src/common.wgsl).
pub(crate) struct SceneData {
    root: u32,
    nodes: Vec<u32>,
    leaf_prims: Vec<u32>,
    info: Vec<u32>,
    prim_data: Vec<[f32; 4]>,
    materials: Vec<[f32; 4]>,
    lights: Vec<[f32; 4]>,
    textures: Vec<u32>,
    light_count: u32,
    /// Whether anything emits (the scene has a light selection).
    selection: bool,
    /// The environment map's id in the texture table, or −1.
    environment: f32,
    /// The pixel filter's table's id in the texture table, or −1 for the box.
    filter: f32,
}

fn rgb(s: Sampled) -> [f32; 3] {
    [s.0[0], s.0[1], s.0[2]]
}

fn v4(v: [f32; 3], w: f32) -> [f32; 4] {
    [v[0], v[1], v[2], w]
}

/// A texture's colour where it is constant (`None` otherwise).
fn constant(t: &Texture) -> Option<[f32; 3]> {
    match t {
        Texture::Constant(_) => Some(rgb(t.reflectance([0.0; 2], &Wavelengths::RGB))),
        _ => None,
    }
}


/// What the GPU cannot render of `scene`'s contents (lights, shapes, sky), if anything. Every
/// kind of material renders: `material_record` matches them all, so that a new kind must be
/// decided on there.
pub(crate) fn check_scene(scene: &Scene) -> Result<(), String> {
    // A table whose rows are not all as long as its γ angles would be read past its end.
    if scene.lights.iter().any(|l| matches!(l, Light::Point(p) if p.profile.as_ref().is_some_and(|f| f.photometry.candela.iter().any(|r| r.len() != f.photometry.gamma.len())))) {
        return Err("photometric profiles with rows of unequal length".into());
    }
    Ok(())
}

impl SceneData {
    /// The arrays of `scene` (which [`check_scene`] accepted), with the table of `filter`.
    pub(crate) fn new(scene: &Scene, filter: Filter) -> SceneData {
        let count = scene.primitive_count();
        let shapes: Vec<Shape> = (0..count as u32).map(|p| scene.shape(p).into_owned()).collect();
        let bounds: Vec<_> = shapes.iter().map(|s| s.bounds(&scene.meshes)).collect();
        let scalar: Vec<bool> = shapes.iter().map(|s| !matches!(s, Shape::Triangle { .. })).collect();
        // The CPU's own hierarchy over the same primitives, its nodes in full precision.
        let bvh = Bvh::build_as(&bounds, &scalar, Some(NodeFormat::Full));
        let mut nodes = Vec::with_capacity(bvh.node_count() * (6 * WIDTH + WIDTH));
        for i in 0..bvh.node_count() {
            let (boxes, children) = bvh.node(i);
            nodes.extend(boxes.iter().flatten().map(|f| f.to_bits()));
            nodes.extend(children);
        }
        let mut leaf_prims = bvh.primitives().to_vec();
        let scalar_base = leaf_prims.len() as u32;
        leaf_prims.extend(bvh.scalar_primitives());
        let mut info = vec![scalar_base, 0, 0, 0];
        let mut prim_data: Vec<[f32; 4]> = Vec::new();
        for (p, shape) in shapes.iter().enumerate() {
            let object = scene.object(p as u32);
            let material = object.material;
            let kind = match shape {
                Shape::Triangle { mesh, index } => {
                    // (p_k, u_k) for the three vertices, then with vertex normals (n_k, v_k).
                    let m = &scene.meshes[*mesh as usize];
                    let vertices = m.indices[*index as usize];
                    let uv = |v: u32| m.uvs.get(v as usize).copied().unwrap_or_default();
                    info.push(prim_data.len() as u32);
                    prim_data.extend(vertices.map(|v| v4(m.positions[v as usize].to_array(), uv(v)[0])));
                    if !m.normals.is_empty() {
                        prim_data.extend(vertices.map(|v| v4(m.normals[v as usize].to_array(), uv(v)[1])));
                    } else if !m.uvs.is_empty() {
                        prim_data.extend(vertices.map(|v| [0.0, 0.0, 0.0, uv(v)[1]]));
                    }
                    TRIANGLE
                }
                Shape::Sphere(s) => {
                    info.push(prim_data.len() as u32);
                    prim_data.push(v4(s.center.to_array(), s.radius));
                    SPHERE
                }
                Shape::Quad(q) => {
                    info.push(prim_data.len() as u32);
                    // As `Quad::new`: w = (u × v)/|u × v|², s = p·(v × w), t = p·(w × u).
                    let c = q.edge_u.cross(q.edge_v);
                    let area = c.length();
                    let w = c / (area * area);
                    for v in [q.origin, q.edge_u, q.edge_v, q.normal(), q.edge_v.cross(w), w.cross(q.edge_u)] {
                        prim_data.push(v4(v.to_array(), 0.0));
                    }
                    QUAD
                }
                Shape::Disc(d) => {
                    info.push(prim_data.len() as u32);
                    prim_data.push(v4(d.center.to_array(), d.radius));
                    prim_data.push(v4(d.normal().to_array(), 0.0));
                    DISC
                }
            };
            let flags = match shape {
                Shape::Triangle { mesh, .. } => {
                    let m = &scene.meshes[*mesh as usize];
                    let uv = if m.uvs.is_empty() { 0 } else { HAS_UV };
                    uv | if m.normals.is_empty() { 0 } else { HAS_NORMALS }
                }
                _ => 0,
            };
            info.extend([kind | material << 3, object.light, flags]);
        }
        let rgb_mode = &Wavelengths::RGB;
        let mut materials = Vec::new();
        let mut textures = TextureTable::default();
        for m in &scene.materials {
            materials.extend(material_record(m, &mut textures));
        }
        // Every light in the scene's order (the light selection numbers them so), then the
        // selection, then the area lights' primitives.
        let mut lights = Vec::new();
        let mut area_entries: Vec<[f32; 4]> = Vec::new();
        let bits = |n: u32| f32::from_bits(n);
        for (i, light) in scene.lights.iter().enumerate() {
            match light {
                Light::Directional(d) => {
                    lights.extend([v4(d.to_light.to_array(), 0.0), v4(rgb(d.intensity.emission(rgb_mode)), 0.0), [0.0; 4], [0.0; 4], [0.0; 4], [0.0, 0.0, 0.0, -1.0], [0.0; 4]]);
                }
                Light::Point(p) => {
                    let [kc, kl, kq] = p.attenuation;
                    let (axis, cos_cutoff, cos_start, exponent) = p.spot.map_or(([0.0; 3], 0.0, 0.0, 0.0), |s| (s.axis.to_array(), s.cos_cutoff, s.cos_falloff_start, s.exponent));
                    let (nadir, table, c0) = match &p.profile {
                        Some(profile) => (profile.nadir.to_array(), textures.profile(&profile.photometry), profile.c0.to_array()),
                        None => ([0.0; 3], -1.0, [0.0; 3]),
                    };
                    lights.extend([v4(p.position.to_array(), 1.0), v4(rgb(p.intensity.emission(rgb_mode)), p.range.unwrap_or(0.0)), [kc, kl, kq, p.spot.is_some() as u32 as f32], v4(axis, cos_cutoff), [cos_start, exponent, 0.0, 0.0], v4(nadir, table), v4(c0, 0.0)]);
                }
                Light::Area(a) => {
                    // The object whose primitives the light is made of, in their order.
                    let object = scene.objects.iter().find(|o| o.light == i as u32).expect("an area light is an object's");
                    let first = area_entries.len() as u32;
                    let areas: Vec<f32> = (object.start..object.end).map(|p| shapes[p as usize].area(&scene.meshes)).collect();
                    let total: f32 = areas.iter().sum();
                    let mut end = 0.0;
                    for (p, area) in (object.start..object.end).zip(&areas) {
                        end += area / total;
                        area_entries.push([bits(p), end, *area, 0.0]);
                    }
                    if let Some(last) = area_entries.last_mut() {
                        last[1] = 1.0;
                    }
                    // The emission's constant, or its texture's id.
                    let emission = constant(&a.emission).unwrap_or_default();
                    lights.extend([[0.0, 0.0, 0.0, 2.0], v4(emission, a.two_sided as u32 as f32), [bits(first), bits(areas.len() as u32), a.area, textures.id(&a.emission)], [0.0; 4], [0.0; 4], [0.0, 0.0, 0.0, -1.0], [0.0; 4]]);
                }
                Light::Ambient(_) => lights.extend([[0.0, 0.0, 0.0, 3.0], [0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4], [0.0, 0.0, 0.0, -1.0], [0.0; 4]]),
            }
        }
        let light_count = scene.lights.len() as u32;
        if let Some(sel) = &scene.light_selection {
            let mut end = 0.0;
            for i in 0..=scene.lights.len() {
                let p = sel.probability(i);
                end += p;
                lights.push([if i == scene.lights.len() { 1.0 } else { end }, p, 0.0, 0.0]);
            }
        } else {
            lights.extend((0..=scene.lights.len()).map(|_| [0.0; 4]));
        }
        lights.extend(area_entries);
        let selection = scene.light_selection.is_some();
        let environment = scene.environment.as_ref().map_or(-1.0, |env| textures.environment(env));
        let filter = if filter == Filter::Box { -1.0 } else { textures.filter(filter.table()) };
        SceneData { root: bvh.root(), nodes, leaf_prims, info, prim_data, materials, lights, textures: textures.words(), light_count, selection, environment, filter }
    }

    /// Bytes of the largest array.
    pub(crate) fn largest_buffer(&self) -> u64 {
        let bytes = [self.nodes.len() * 4, self.leaf_prims.len() * 4, self.info.len() * 4, self.prim_data.len() * 16, self.materials.len() * 16, self.lights.len() * 16, self.textures.len() * 4];
        bytes.into_iter().max().unwrap_or(0) as u64
    }

    /// The storage buffers of bindings 1 to 6, then of binding 8.
    pub(crate) fn buffers(&self, device: &wgpu::Device) -> Vec<wgpu::Buffer> {
        let storage = wgpu::BufferUsages::STORAGE;
        vec![
            buffer(device, "nodes", bytemuck::cast_slice(&self.nodes), storage),
            buffer(device, "leaf primitives", bytemuck::cast_slice(&self.leaf_prims), storage),
            buffer(device, "primitive info", bytemuck::cast_slice(&self.info), storage),
            buffer(device, "primitive data", bytemuck::cast_slice(&self.prim_data), storage),
            buffer(device, "materials", bytemuck::cast_slice(&self.materials), storage),
            buffer(device, "lights", bytemuck::cast_slice(&self.lights), storage),
            buffer(device, "textures", bytemuck::cast_slice(&self.textures), storage),
        ]
    }
}

/// A buffer holding `bytes` (at least 16 of them: no binding may be empty).
pub(crate) fn buffer(device: &wgpu::Device, label: &str, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    let mut contents = bytes.to_vec();
    contents.resize(contents.len().max(16).next_multiple_of(16), 0);
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents: &contents, usage })
}

/// The uniform `Params` of a dispatch over rows `first..first + rows` and sample indices
/// `samples`; `wave_capacity`: the paths the wavefront's state holds (0 without it).
#[allow(clippy::too_many_arguments)]
pub(crate) fn params(scene: &Scene, data: &SceneData, settings: &RenderSettings, max_depth: Option<u32>, light_samples: u32, first: u32, rows: u32, samples: std::ops::Range<u32>, wave_capacity: u32) -> Vec<u32> {
    let f = &scene.camera.frame;
    let (projection, half_width, half_height, aperture, focus) = match scene.camera.projection {
        Projection::Perspective { half_width, half_height, aperture_radius, focus_distance } => (0.0, half_width, half_height, aperture_radius, focus_distance),
        Projection::Orthographic { half_width, half_height } => (1.0, half_width, half_height, 0.0, 1.0),
    };
    let bits = |v: [f32; 4]| v.map(f32::to_bits);
    let rgb_mode = &Wavelengths::RGB;
    let mut p = vec![settings.width as u32, settings.height as u32, settings.spp.max(1), data.root];
    p.extend([settings.seed as u32, (settings.seed >> 32) as u32, data.selection as u32, settings.clamp.is_some() as u32]);
    p.extend(bits(v4(f.position.to_array(), projection)));
    p.extend(bits(v4(f.forward.to_array(), half_width)));
    p.extend(bits(v4(f.right.to_array(), half_height)));
    p.extend(bits(v4(f.up.to_array(), settings.clamp.unwrap_or(0.0))));
    p.extend(bits(v4(rgb(scene.background.emission(rgb_mode)), data.environment)));
    p.extend(bits(v4(rgb(scene.ambient.emission(rgb_mode)), 0.0)));
    p.extend([first, rows, max_depth.unwrap_or(u32::MAX), data.light_count]);
    // As `Grid::new`.
    let n = light_samples.max(1);
    let nx = (n as f64).sqrt().ceil() as u32;
    p.extend([n, nx, n.div_ceil(nx), settings.terms as u32]);
    p.extend(bits([aperture, focus, data.filter, settings.filter.has_negative_lobes() as u32 as f32]));
    // As `PixelSampler::with` and `Grid::new`.
    let kind = match settings.sampler {
        SamplerKind::Sobol => 0,
        SamplerKind::Stratified => 1,
        SamplerKind::Independent => 2,
    };
    let spp = settings.spp.max(1);
    let nx = (spp as f64).sqrt().ceil() as u32;
    let ny = spp.div_ceil(nx);
    p.extend([kind, nx, ny, 0]);
    p.extend(bits([1.0 / spp as f32, 1.0 / nx as f32, 1.0 / ny as f32, 0.0]));
    p.extend([samples.start, samples.end - samples.start, 0, 0]);
    let pixels = rows * settings.width as u32;
    p.extend([wave_capacity, pixels * (samples.end - samples.start), pixels, 0]);
    for row in settings.response.rgb_matrix() {
        p.extend(bits(v4(row, 0.0)));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Data past 2²⁴ words (an f32 would round its offset) is found through its header, whose
    /// offset is a u32, by an id an f32 holds exactly.
    #[test]
    fn data_far_into_the_table_keeps_its_exact_offset() {
        let mut table = TextureTable::default();
        table.texels.resize((1 << 24) + 3, 0);
        let p = lumos_core::light::Photometry { c: vec![0.0], gamma: vec![0.0, 90.0], candela: vec![vec![7.0, 5.0]] };
        let id = table.profile(&p);
        assert_eq!(id, 0.0);
        let words = table.words();
        let start = words[0] as usize + words[4 + 6] as usize;
        assert_eq!(words[4 + 6], (1 << 24) + 3);
        assert_eq!(&words[start..start + 2], &[1, 2]);
        // nc, ng, C 0°, γ 0° and 90°, then the row 7, 5.
        assert_eq!([f32::from_bits(words[start + 5]), f32::from_bits(words[start + 6])], [7.0, 5.0]);
    }
}
