//! `bdpt`: bidirectional path tracing (Veach 1997 ch. 10; the design of the PBR book 3rd ed.
//! ch. 16). `"render": {"integrator": "bdpt", "max_depth": 8}`.
//!
//! Every camera sample traces a camera subpath (from the lens) and a light subpath (from a
//! light chosen in proportion to power, the sky included), then joins each prefix of one to each
//! prefix of the other: a path of s light vertices and t camera vertices is one *strategy*.
//! s = 0 is the camera path finding an emitter (or the sky) by itself, s = 1 next-event
//! estimation (a fresh light sample, as `path` makes), t = 1 light tracing (the light path's
//! vertex joined to a fresh lens point and splatted where it lands on the film), and the rest
//! join a light vertex to a camera vertex with a shadow ray. Every strategy's contribution is
//! weighted by the power heuristic (β = 2) over all strategies that could have made the same path,
//! with the densities of each vertex stored in both directions (`pdf_fwd`, `pdf_rev`, per unit
//! area; per solid angle for vertices at infinity) and the ratio walk of PBR book §16.3.4.
//! Delta vertices (mirrors, glass, point and directional lights) cannot be joined, and the
//! strategies that would join them get no weight.
//!
//! The light paths walk with the adjoint BSDF: the radiance BSDF evaluated with the camera side
//! as the viewer. Refraction's 1/η² (which radiance has and importance has not) is undone on
//! the light side, and shading normals get Veach's correction |ω_o·n_s||ω_i·n_g| / (|ω_o·n_g||ω_i·n_s|).
//!
//! `max_depth` counts scattering events as `path` counts them: a path of s + t vertices has
//! s + t − 2 of them (0: emitters seen directly). Unbounded depth (`None`) ends subpaths by
//! Russian roulette, and at [`UNBOUNDED_VERTICES`] vertices. Russian roulette (after three
//! bounces on camera paths, as `path`, and after one on light paths; with β relative to the
//! subpath's first, as a light path's is in units of its light's power) scales throughputs and leaves the MIS densities as they are: the weights
//! still sum to one over the strategies, so the estimate stays unbiased.
//!
//! AOVs: s = 0, t = 2 (emitters and the sky seen directly) is `emission`, all else `indirect`,
//! as in `path`. In spectral mode a path through a dispersive interface keeps only its hero
//! wavelength, weighted once by the number of wavelengths whichever subpath crossed it.
//! An orthographic camera has no importance (a delta in direction): no t = 1 strategy.

use super::direct::{shadow_ray, ShadingPoint, ShadowTarget};
use super::{Integrator, RadianceSample, Splats, HERO};
use crate::bsdf::Material;
use crate::camera::Projection;
use crate::light::{sky_ray_origin, Light};
use crate::math::{offset_ray_origin, Frame, Ray, Vec3, PI};
use crate::sampler::Sampler;
use crate::scene::{Scene, NO_LIGHT};
use crate::shape::SurfaceGeometry;
use crate::spectrum::{Sampled, Wavelengths, N as LANES};
use smallvec::SmallVec;

// Bounces after which Russian roulette starts on camera subpaths, and the throughput below
// which it ends them (as `path`).
use super::path::{ROULETTE_DEPTH, ROULETTE_THROUGHPUT};

/// Bounces after which it starts on light subpaths: every light vertex is joined to the whole
/// camera subpath, so a long light path costs more than a long camera path does.
const LIGHT_ROULETTE_DEPTH: u32 = 1;

/// The most vertices a subpath has when the depth is unbounded.
pub const UNBOUNDED_VERTICES: usize = 256;

/// A subpath: on the stack up to the default depth's length (no allocation per sample).
type Subpath<'a> = SmallVec<[Vertex<'a>; 10]>;

/// The bidirectional path tracer.
#[derive(Clone, Copy, Debug)]
pub struct Bdpt {
    /// Maximum number of scattering events (`None`: unbounded, ended by Russian roulette).
    pub max_depth: Option<u32>,
    /// For tests: only the strategy (s, t), unweighted (MIS off); `None`: all, weighted.
    pub strategy: Option<(usize, usize)>,
}

impl Default for Bdpt {
    fn default() -> Self {
        Bdpt { max_depth: Some(8), strategy: None }
    }
}

/// What a vertex is.
#[derive(Clone, Copy, Debug)]
enum Kind<'a> {
    /// The lens point (`p`).
    Camera,
    /// A point on light `light`: a punctual light (no normal) or a point of an area light with
    /// its surface normal.
    Light { light: usize, normal: Option<Vec3> },
    /// A light at infinity, `p` the unit direction toward it: the sky (`light` = the number of
    /// lights) or a directional light.
    Infinite { light: usize },
    /// A surface point; `frame` is about its shading normal, `light` its object's area light
    /// or [`NO_LIGHT`].
    Surface { g: SurfaceGeometry, material: &'a Material, frame: Frame, light: u32 },
}

/// A subpath vertex.
#[derive(Clone, Copy, Debug)]
struct Vertex<'a> {
    kind: Kind<'a>,
    /// Position (for [`Kind::Infinite`]: the direction toward the light).
    p: Vec3,
    /// Throughput of the subpath up to and including the sampling of this vertex.
    beta: Sampled,
    /// Density of sampling this vertex from its predecessor on its own subpath (per unit area;
    /// per solid angle at infinity).
    pdf_fwd: f32,
    /// Density of sampling it from its successor, as the other subpath would.
    pdf_rev: f32,
    /// The scattering here was a delta lobe.
    delta: bool,
    /// The subpath up to here crossed a dispersive interface (spectral mode: the hero rule).
    hero: bool,
    /// Unit direction to the predecessor on its own subpath (toward it at infinity), and the
    /// squared distance (∞ from infinity); zero for a subpath's first vertex.
    to_prev: Vec3,
    d2_prev: f32,
    /// The numbers of this vertex's fresh endpoint, drawn when the vertex was made (so that the
    /// first next-event estimation gets the pixel's stratified dimensions, as in `path`): light
    /// choice, primitive choice and point for s = 1 at a camera vertex; the lens point for t = 1
    /// at a light vertex.
    u: [f32; 4],
}

/// Whose subpath a vertex is on: the BSDF is evaluated with the camera side as the viewer.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Mode {
    Radiance,
    Importance,
}

/// The scene, its wavelengths and bounds: what vertex methods need.
struct Ctx<'a> {
    scene: &'a Scene,
    wl: &'a Wavelengths,
    centre: Vec3,
    radius: f32,
}

/// `wo` and `wi` in `frame`, or in (s, −t, −n) when `wo` is below it: the local frame with +z
/// toward the viewer that the BSDFs expect.
#[inline]
fn facing(frame: &Frame, wo: Vec3, wi: Vec3) -> (Vec3, Vec3) {
    let (mut lo, mut li) = (frame.to_local(wo), frame.to_local(wi));
    if lo.z < 0.0 {
        (lo.y, lo.z, li.y, li.z) = (-lo.y, -lo.z, -li.y, -li.z);
    }
    (lo, li)
}

/// |n·w| for a normal `n`, or 1 without one.
#[inline]
fn cos_or_one(n: Option<Vec3>, w: Vec3) -> f32 {
    n.map_or(1.0, |n| n.dot(w).abs())
}

impl<'a> Vertex<'a> {
    fn new(kind: Kind<'a>, p: Vec3, beta: Sampled, pdf_fwd: f32) -> Vertex<'a> {
        Vertex { kind, p, beta, pdf_fwd, pdf_rev: 0.0, delta: false, hero: false, to_prev: Vec3::ZERO, d2_prev: 0.0, u: [0.0; 4] }
    }

    fn is_infinite(&self) -> bool {
        matches!(self.kind, Kind::Infinite { .. })
    }

    /// The geometric normal of a point on a surface (a surface hit or an area light's point).
    fn ng(&self) -> Option<Vec3> {
        match self.kind {
            Kind::Surface { ref g, .. } => Some(g.ng),
            Kind::Light { normal, .. } => normal,
            _ => None,
        }
    }

    /// The light this vertex emits as ([`NO_LIGHT`] as none), for the light-side densities.
    fn light(&self) -> Option<usize> {
        match self.kind {
            Kind::Light { light, .. } | Kind::Infinite { light } => Some(light),
            Kind::Surface { light, .. } if light != NO_LIGHT => Some(light as usize),
            _ => None,
        }
    }

    /// A punctual or directional light: no strategy can hit it.
    fn is_delta_light(&self, ctx: &Ctx) -> bool {
        match self.kind {
            Kind::Light { light, .. } | Kind::Infinite { light } => matches!(ctx.scene.lights.get(light), Some(Light::Point(_) | Light::Directional(_))),
            _ => false,
        }
    }

    /// Can a connection end here: a surface with a non-delta lobe, or a light or camera point.
    fn connectible(&self) -> bool {
        match self.kind {
            Kind::Surface { material, .. } => !material.is_delta(),
            _ => true,
        }
    }

    /// The unit direction from this vertex to `to`, and the squared distance (∞ at infinity).
    fn toward(&self, to: &Vertex) -> (Vec3, f32) {
        if to.is_infinite() {
            return (to.p, f32::INFINITY);
        }
        if self.is_infinite() {
            return (-self.p, f32::INFINITY);
        }
        let d = to.p - self.p;
        let d2 = d.length_squared();
        (d / d2.sqrt(), d2)
    }

    /// A density per solid angle at this vertex toward `next` as a density per unit area at
    /// `next` (unchanged for a vertex at infinity).
    fn convert_density(&self, pdf: f32, next: &Vertex) -> f32 {
        if next.is_infinite() {
            return pdf;
        }
        let (w, d2) = self.toward(next);
        pdf * cos_or_one(next.ng(), w) / d2
    }

    /// The BSDF of a surface vertex (f·|cos| toward `wi`) and the pdf of sampling `wi`, `wo`
    /// as the viewer. The frame is turned to face `wo` (the BSDFs are isotropic: any tangents do).
    fn bsdf(&self, ctx: &Ctx, wo: Vec3, wi: Vec3) -> (Sampled, f32) {
        let Kind::Surface { g, material, frame, .. } = &self.kind else { return (Sampled::BLACK, 0.0) };
        let (lo, li) = facing(frame, wo, wi);
        material.eval_pdf(g.uv, ctx.wl, lo, li, wo.dot(g.ng) > 0.0)
    }

    /// The pdf alone of [`Vertex::bsdf`].
    fn bsdf_pdf(&self, ctx: &Ctx, wo: Vec3, wi: Vec3) -> f32 {
        let Kind::Surface { g, material, frame, .. } = &self.kind else { return 0.0 };
        let (lo, li) = facing(frame, wo, wi);
        material.pdf(g.uv, ctx.wl, lo, li, wo.dot(g.ng) > 0.0)
    }

    /// The scattering factor of a connection from this surface vertex toward unit `to_next`
    /// (`to_prev`: toward its predecessor on its own subpath), the cosine here included; and
    /// the pdf per solid angle of sampling `to_prev` given `to_next` (importance) or `to_next`
    /// given `to_prev` (radiance): the BSDF density the weight needs toward the other subpath.
    fn f_toward(&self, ctx: &Ctx, to_prev: Vec3, to_next: Vec3, mode: Mode) -> (Sampled, f32) {
        let Kind::Surface { g, .. } = &self.kind else { return (Sampled::BLACK, 0.0) };
        match mode {
            Mode::Radiance => self.bsdf(ctx, to_prev, to_next),
            Mode::Importance => {
                let cos_prev = g.ng.dot(to_prev).abs();
                if !(cos_prev > 0.0) {
                    return (Sampled::BLACK, 0.0);
                }
                let (f, pdf) = self.bsdf(ctx, to_next, to_prev);
                (f * (g.ng.dot(to_next).abs() / cos_prev), pdf)
            }
        }
    }

    /// A density per solid angle toward this vertex, arriving along unit `w` from `d2` away,
    /// as a density per unit area here (unchanged at infinity).
    fn area_density(&self, pdf: f32, w: Vec3, d2: f32) -> f32 {
        if self.is_infinite() { pdf } else { pdf * cos_or_one(self.ng(), w) / d2 }
    }

    /// Density per unit area at `next` of this vertex's subpath sampling `next` after `prev`.
    fn pdf(&self, ctx: &Ctx, prev: Option<&Vertex>, next: &Vertex) -> f32 {
        let (to_next, _) = self.toward(next);
        let pdf = match &self.kind {
            Kind::Light { .. } | Kind::Infinite { .. } => return self.pdf_light(ctx, next),
            Kind::Camera => ctx.scene.camera.pdf_importance(self.p, to_next).1,
            Kind::Surface { .. } => {
                let Some(prev) = prev else { return 0.0 };
                self.bsdf_pdf(ctx, self.toward(prev).0, to_next)
            }
        };
        self.convert_density(pdf, next)
    }

    /// Density per unit area at `next` of this light vertex emitting toward `next` (the
    /// direction's density; the position's for a light at infinity).
    fn pdf_light(&self, ctx: &Ctx, next: &Vertex) -> f32 {
        let (w, d2) = self.toward(next);
        let cos_next = cos_or_one(next.ng(), w);
        let Some(light) = self.light() else { return 0.0 };
        if self.is_infinite() {
            return cos_next / (PI * ctx.radius * ctx.radius);
        }
        let Some(l) = ctx.scene.lights.get(light) else { return 0.0 };
        let (_, pdf_dir) = l.pdf_emission(ctx.radius, 0.0, self.ng(), w);
        pdf_dir * cos_next / d2
    }

    /// Density of the light side choosing this light vertex (light selection × position; for
    /// the sky, × the direction toward it per solid angle), `next` being where it shines.
    fn pdf_light_origin(&self, ctx: &Ctx) -> f32 {
        let Some(selection) = &ctx.scene.light_selection else { return 0.0 };
        let Some(light) = self.light() else { return 0.0 };
        let p_select = selection.probability(light);
        if light == ctx.scene.lights.len() {
            return p_select * ctx.scene.sky_pdf(self.p);
        }
        match &ctx.scene.lights[light] {
            Light::Area(a) => p_select / a.area,
            Light::Point(_) => p_select,
            _ => 0.0,
        }
    }

    /// Radiance this emitting camera-path vertex sends toward `to` (s = 0).
    fn emitted(&self, ctx: &Ctx, to: &Vertex) -> Sampled {
        match &self.kind {
            Kind::Infinite { .. } => ctx.scene.escaped(self.p, ctx.wl),
            Kind::Surface { g, material, .. } => material.emitted(g.uv, ctx.wl, g.ng, self.toward(to).0),
            _ => Sampled::BLACK,
        }
    }
}

/// 0 read as 1: the densities next to a delta vertex are zero on both sides of a ratio.
#[inline]
fn remap0(f: f32) -> f32 {
    if f != 0.0 { f } else { 1.0 }
}

impl Integrator for Bdpt {
    fn li(&self, ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample) -> Sampled {
        let mut list = Vec::new();
        let mut none = Splats::new(0, 0, crate::response::Response::plain(), false, &mut list);
        self.li_splat(ray, scene, sampler, wl, sample, &mut none)
    }

    fn splats(&self) -> bool {
        true
    }

    fn li_splat(&self, camera_ray: &Ray, scene: &Scene, sampler: &mut Sampler, wl: &Wavelengths, sample: &mut RadianceSample, splats: &mut Splats) -> Sampled {
        let (centre, radius) = scene.bounding_sphere();
        let ctx = Ctx { scene, wl, centre, radius };
        let most = self.max_depth.map_or(UNBOUNDED_VERTICES, |d| d as usize + 2);
        // The camera subpath first: its first next-event estimation and bounce get the pixel's
        // stratified dimensions, as in `path` (drawing the light subpath first instead raises the
        // Cornell box's MSE by 3 % and leaves the mirror test's light tracing as noisy).
        let mut light_sampler = sampler.second_stream();
        let (mut camera, mut light) = (Subpath::new(), Subpath::new());
        self.camera_subpath(&ctx, camera_ray, sampler, most, &mut camera, &mut sample.rays);
        self.light_subpath(&ctx, &mut light_sampler, most - 1, &mut light, &mut sample.rays);
        // The denoiser's features, along the camera subpath.
        for v in &camera[1..] {
            match &v.kind {
                Kind::Surface { g, material, frame, .. } => sample.features.hit(material, g.uv, if frame.n.dot(v.to_prev) < 0.0 { -frame.n } else { frame.n }),
                Kind::Infinite { .. } => sample.features.escape(scene, v.p),
                _ => {}
            }
        }
        let mut radiance = Sampled::BLACK;
        for t in 1..=camera.len() {
            // s = 1 samples a light afresh: it needs no light subpath (whose emitted ray may
            // have carried nothing).
            for s in 0..=light.len().max(1) {
                let depth = s as i64 + t as i64 - 2;
                if (s == 1 && t == 1) || depth < 0 || self.max_depth.is_some_and(|m| depth > m as i64) {
                    continue;
                }
                if self.strategy.is_some_and(|only| only != (s, t)) {
                    continue;
                }
                let Some((value, film)) = self.connect(&ctx, &light, &camera, s, t, &mut sample.rays) else { continue };
                if !value.is_finite() {
                    continue;
                }
                match film {
                    Some(film) => splats.add_film(film, wl, value, 4),
                    None => {
                        radiance += value;
                        sample.terms[if s == 0 && t == 2 { 0 } else { 4 }] += value;
                    }
                }
            }
        }
        radiance
    }
}

impl Bdpt {
    /// The camera subpath: the lens point, then up to `most` − 1 vertices along `ray` (the
    /// last may be the sky).
    fn camera_subpath<'a>(&self, ctx: &Ctx<'a>, ray: &Ray, sampler: &mut Sampler, most: usize, path: &mut Subpath<'a>, rays: &mut u64) {
        let camera = &ctx.scene.camera;
        let mut lens = Vertex::new(Kind::Camera, ray.o, ctx.wl.one(), 0.0);
        // An orthographic camera is a delta in direction: nothing joins it.
        lens.delta = matches!(camera.projection, Projection::Orthographic { .. });
        path.push(lens);
        let d = ray.d.normalize();
        let (_, pdf_dir) = camera.pdf_importance(ray.o, d);
        self.walk(ctx, Ray::new(ray.o, d), ctx.wl.one(), pdf_dir, Mode::Radiance, path, most, sampler, rays);
    }

    /// The light subpath: a light point (or a light at infinity), then up to `most` − 1
    /// vertices along the emitted ray. Empty when nothing emits.
    fn light_subpath<'a>(&self, ctx: &Ctx<'a>, sampler: &mut Sampler, most: usize, path: &mut Subpath<'a>, rays: &mut u64) {
        let scene = ctx.scene;
        let (u_light, u_select, u_pos, u_dir) = (sampler.next_1d(), sampler.next_1d(), sampler.next_2d(), sampler.next_2d());
        let Some(selection) = &scene.light_selection else { return };
        let (index, p_select) = selection.sample_discrete(u_light);
        let wl = ctx.wl;
        if index == scene.lights.len() {
            // The sky: a direction it arrives from, entering through the disc facing it.
            let Some(e) = scene.sample_sky(u_dir, wl) else { return };
            let (d, value, pdf_dir) = (e.direction, e.radiance, e.pdf);
            let (origin, pdf_pos) = sky_ray_origin(ctx.centre, ctx.radius, d, u_pos);
            let beta = value / (pdf_pos * pdf_dir * p_select);
            path.push(Vertex::new(Kind::Infinite { light: index }, d, value, p_select * pdf_dir));
            self.walk_from_infinity(ctx, Ray::new(origin, -d), beta, pdf_pos, path, most, sampler, rays);
            return;
        }
        let light = &scene.lights[index];
        let Some(e) = light.sample_emission(ctx.centre, ctx.radius, u_select, u_pos, u_dir, &scene.meshes, wl) else { return };
        let beta = e.throughput() / p_select;
        match light {
            Light::Directional(d) => {
                path.push(Vertex::new(Kind::Infinite { light: index }, d.to_light, e.value, 0.0));
                self.walk_from_infinity(ctx, Ray::new(e.origin, e.direction), beta, e.pdf_pos, path, most, sampler, rays);
            }
            _ => {
                let normal = match light {
                    Light::Area(_) => e.normal,
                    _ => None,
                };
                let origin = match e.normal {
                    // Off the emitting surface, on the side the ray leaves (the vertex too, so
                    // that its densities are those of the ray traced).
                    Some(n) => e.origin + n * (1e-4 * ctx.radius.max(1.0)),
                    None => e.origin,
                };
                path.push(Vertex::new(Kind::Light { light: index, normal }, origin, e.value, e.pdf_pos * p_select));
                self.walk(ctx, Ray::new(origin, e.direction), beta, e.pdf_dir, Mode::Importance, path, most, sampler, rays);
            }
        }
    }

    /// The walk from a light at infinity: its first vertex's density is the entry disc's
    /// (per unit area, × the cosine there).
    #[allow(clippy::too_many_arguments)]
    fn walk_from_infinity<'a>(&self, ctx: &Ctx<'a>, ray: Ray, beta: Sampled, pdf_pos: f32, path: &mut Subpath<'a>, most: usize, sampler: &mut Sampler, rays: &mut u64) {
        let start = path.len();
        self.walk(ctx, ray, beta, 0.0, Mode::Importance, path, most, sampler, rays);
        if let Some(v) = path.get_mut(start) {
            v.pdf_fwd = pdf_pos * cos_or_one(v.ng(), ray.d);
        }
    }

    /// Extends `path` along `ray` (leaving its last vertex with throughput `beta`, direction
    /// density `pdf_dir` per solid angle) by sampling the BSDF at each hit, to at most `most`
    /// vertices. A camera path that escapes ends at the sky.
    #[allow(clippy::too_many_arguments)]
    fn walk<'a>(&self, ctx: &Ctx<'a>, mut ray: Ray, mut beta: Sampled, pdf_dir: f32, mode: Mode, path: &mut Subpath<'a>, most: usize, sampler: &mut Sampler, rays: &mut u64) {
        let scene = ctx.scene;
        let wl = ctx.wl;
        let mut pdf_fwd = pdf_dir;
        let start = beta.max_lane().max(f32::MIN_POSITIVE);
        let mut hero = false;
        let mut bounces = 0u32;
        while path.len() < most {
            *rays += 1;
            let prev_index = path.len() - 1;
            let Some(hit) = scene.intersect(&ray) else {
                if mode == Mode::Radiance {
                    let mut sky = Vertex::new(Kind::Infinite { light: scene.lights.len() }, ray.d, beta, pdf_fwd);
                    sky.hero = hero;
                    path.push(sky);
                }
                break;
            };
            let g = hit.geometry;
            let material = scene.material(&hit);
            if bounces == 0 && mode == Mode::Importance {
                if let Kind::Light { light, .. } = path[prev_index].kind {
                    if let Light::Point(p) = &scene.lights[light] {
                        // A point light's attenuation and range at the first hit, relative to 1/d².
                        let d = (g.p - p.position).length();
                        let (window, polynomial) = p.falloff(d);
                        beta = beta * (window * d * d / polynomial);
                    }
                }
            }
            let light = scene.object(hit.primitive).light;
            let kind = Kind::Surface { g, material, frame: Frame::from_normal(material.shading_normal(&g)), light };
            let mut vertex = Vertex::new(kind, g.p, beta, 0.0);
            vertex.pdf_fwd = path[prev_index].convert_density(pdf_fwd, &vertex);
            vertex.hero = hero;
            vertex.to_prev = -ray.d;
            vertex.d2_prev = if path[prev_index].is_infinite() { f32::INFINITY } else { (g.p - path[prev_index].p).length_squared() };
            vertex.u = match mode {
                Mode::Radiance => {
                    let (u_light, u_select, [a, b]) = (sampler.next_1d(), sampler.next_1d(), sampler.next_2d());
                    [u_light, u_select, a, b]
                }
                Mode::Importance => {
                    let [a, b] = sampler.next_2d();
                    [a, b, 0.0, 0.0]
                }
            };
            path.push(vertex);
            if path.len() >= most {
                break;
            }
            let here = path.len() - 1;
            // The hero rule (docs/spectral.md): past a dispersive interface only λ₀ goes on.
            if wl.spectral && !hero && material.is_dispersive() {
                beta *= HERO;
                hero = true;
            }
            let sp = ShadingPoint::new(&ray, &g, material, wl);
            let (u_lobe, u_dir) = (sampler.next_1d(), sampler.next_2d());
            let Some(s) = material.sample(g.uv, wl, sp.wo, sp.entering, u_lobe, u_dir) else { break };
            let wi = sp.frame.to_world(s.wi);
            if !wi.is_finite() {
                break;
            }
            let wo = sp.wo_world;
            // The reverse density (of wo given wi), and for a light path the adjoint's weight:
            // the camera side (wi) is the viewer.
            let (f_adjoint, pdf_rev) = match (s.delta, mode) {
                (true, _) => (Sampled::BLACK, 0.0),
                (false, Mode::Radiance) => (Sampled::BLACK, path[here].bsdf_pdf(ctx, wi, wo)),
                (false, Mode::Importance) => path[here].bsdf(ctx, wi, wo),
            };
            let weight = match mode {
                Mode::Radiance => s.weight,
                Mode::Importance => {
                    let (cos_o, cos_i) = (g.ng.dot(wo).abs(), g.ng.dot(wi).abs());
                    if !(cos_o > 0.0) {
                        break;
                    }
                    if s.delta {
                        let eta = if s.wi.z < 0.0 { material.refraction_eta(wl, sp.entering) } else { 1.0 };
                        let ns = sp.frame.n;
                        s.weight * (eta * eta * ns.dot(wo).abs() * cos_i / (cos_o * ns.dot(wi).abs().max(1e-8)))
                    } else {
                        f_adjoint * (cos_i / (cos_o * s.pdf))
                    }
                }
            };
            beta *= weight;
            if beta.is_black() || !beta.is_finite() {
                break;
            }
            pdf_fwd = if s.delta { 0.0 } else { s.pdf };
            path[here].delta = s.delta;
            let rev = path[here].convert_density(pdf_rev, &path[prev_index]);
            path[prev_index].pdf_rev = rev;
            ray = Ray::new(offset_ray_origin(g.p, g.p_error, g.ng, wi), wi);
            bounces += 1;
            if bounces >= if mode == Mode::Importance { LIGHT_ROULETTE_DEPTH } else { ROULETTE_DEPTH } {
                // Relative to the throughput the walk started with: a light path's β is in
                // units of the light's power, a camera path's starts at 1.
                // Camera paths are spared down to `path`'s throughput threshold.
                let threshold = if mode == Mode::Importance { 1.0 } else { ROULETTE_THROUGHPUT };
                let q = (1.0 - beta.max_lane() / (start * threshold)).clamp(0.0, 0.95);
                if sampler.next_1d() < q {
                    break;
                }
                beta = beta / (1.0 - q);
            }
        }
    }

    /// Strategy (s, t): its weighted contribution, and the film point for t = 1 (a splat).
    #[allow(clippy::too_many_arguments)]
    fn connect(&self, ctx: &Ctx, light: &[Vertex], camera: &[Vertex], s: usize, t: usize, rays: &mut u64) -> Option<(Sampled, Option<[f32; 2]>)> {
        let scene = ctx.scene;
        let pt = &camera[t - 1];
        if t > 1 && s != 0 && pt.is_infinite() {
            return None;
        }
        let mut sampled = None;
        let mut film = None;
        let mut known = Known::default();
        let value = if s == 0 {
            // The camera path found an emitter.
            if pt.light().is_none() && !pt.is_infinite() {
                return None;
            }
            let value = pt.beta * pt.emitted(ctx, &camera[t - 2]);
            if value.is_black() {
                return None;
            }
            value
        } else if t == 1 {
            // Light tracing: the light vertex joined to a lens point.
            let qs = &light[s - 1];
            let u_lens = [qs.u[0], qs.u[1]];
            if !qs.connectible() {
                return None;
            }
            let Kind::Surface { g, .. } = &qs.kind else { return None };
            let c = scene.camera.sample_importance(qs.p, u_lens)?;
            let lens = Vertex::new(Kind::Camera, c.lens_point, ctx.wl.one() * (c.importance / c.pdf), 0.0);
            known.qs_rev = Some(lens.convert_density(c.pdf_dir, qs));
            let (f, pdf) = qs.f_toward(ctx, qs.to_prev, c.wi, Mode::Importance);
            known.qs_minus_rev = Some(light[s - 2].area_density(pdf, qs.to_prev, qs.d2_prev));
            known.pt_rev = Some(lens.area_density(qs.bsdf_pdf(ctx, qs.to_prev, c.wi), c.wi, c.dist * c.dist));
            let value = qs.beta * f * lens.beta;
            if value.is_black() {
                return None;
            }
            *rays += 1;
            if scene.occluded(&shadow_ray(g, c.wi, ShadowTarget::Point(c.lens_point))) {
                return None;
            }
            film = Some(c.film);
            sampled = Some(lens);
            value
        } else if s == 1 {
            // Next-event estimation: a fresh light sample.
            let (u_light, u_select, u_point) = (pt.u[0], pt.u[1], [pt.u[2], pt.u[3]]);
            if !pt.connectible() {
                return None;
            }
            let Kind::Surface { g, .. } = &pt.kind else { return None };
            let (mut v, target) = sample_light(ctx, g, u_light, u_select, u_point)?;
            v.pdf_fwd = v.pdf_light_origin(ctx);
            let wi = pt.toward(&v).0;
            let (f, pdf) = pt.f_toward(ctx, pt.to_prev, wi, Mode::Radiance);
            let value = pt.beta * f * v.beta;
            if value.is_black() {
                return None;
            }
            known.qs_rev = Some(pt.convert_density(pdf, &v));
            known.pt_minus_rev = Some(camera[t - 2].area_density(pt.bsdf_pdf(ctx, wi, pt.to_prev), pt.to_prev, pt.d2_prev));
            *rays += 1;
            let light_point;
            let target = match target {
                Some(lg) => {
                    light_point = lg;
                    ShadowTarget::Surface(&light_point)
                }
                None if v.is_infinite() => ShadowTarget::Infinity,
                None => ShadowTarget::Point(v.p),
            };
            if scene.occluded(&shadow_ray(g, wi, target)) {
                return None;
            }
            sampled = Some(v);
            value
        } else {
            // Two subpath vertices joined by a shadow ray.
            let qs = &light[s - 1];
            if !qs.connectible() || !pt.connectible() {
                return None;
            }
            let (Kind::Surface { g: gq, .. }, Kind::Surface { g: gp, .. }) = (&qs.kind, &pt.kind) else { return None };
            let (w, d2) = pt.toward(qs);
            let (fq, pdf_q) = qs.f_toward(ctx, qs.to_prev, -w, Mode::Importance);
            let (fp, pdf_p) = pt.f_toward(ctx, pt.to_prev, w, Mode::Radiance);
            let value = qs.beta * fq * fp * pt.beta * (1.0 / d2);
            if value.is_black() {
                return None;
            }
            *rays += 1;
            if scene.occluded(&shadow_ray(gp, w, ShadowTarget::Surface(gq))) {
                return None;
            }
            // The four densities next to the join, from the directions at hand.
            let (qm, pm) = (&light[s - 2], &camera[t - 2]);
            known = Known {
                qs_rev: Some(qs.area_density(pdf_p, w, d2)),
                qs_minus_rev: Some(qm.area_density(pdf_q, qs.to_prev, qs.d2_prev)),
                pt_rev: Some(pt.area_density(qs.bsdf_pdf(ctx, qs.to_prev, -w), w, d2)),
                pt_minus_rev: Some(pm.area_density(pt.bsdf_pdf(ctx, w, pt.to_prev), pt.to_prev, pt.d2_prev)),
            };
            value
        };
        // The hero wavelength counts once, whichever subpath (or both) crossed dispersion.
        let value = if s >= 2 && t >= 2 && light[s - 1].hero && pt.hero { value * (1.0 / LANES as f32) } else { value };
        let weight = if self.strategy.is_some() { 1.0 } else { mis_weight(ctx, light, camera, sampled.as_ref(), s, t, known) };
        Some((value * weight, film))
    }
}

/// A fresh light sample seen from surface point `g` (s = 1): the light vertex with
/// β = emission / (pdf per solid angle × selection), and the sampled surface point for the
/// shadow ray of an area light.
fn sample_light<'a>(ctx: &Ctx<'a>, g: &SurfaceGeometry, u_light: f32, u_select: f32, u_point: [f32; 2]) -> Option<(Vertex<'a>, Option<SurfaceGeometry>)> {
    let scene = ctx.scene;
    let wl = ctx.wl;
    let (index, p_select) = scene.light_selection.as_ref()?.sample_discrete(u_light);
    if index == scene.lights.len() {
        let e = scene.sample_sky(u_point, wl)?;
        return Some((Vertex::new(Kind::Infinite { light: index }, e.direction, e.radiance / (e.pdf * p_select), 0.0), None));
    }
    match &scene.lights[index] {
        Light::Ambient(_) => None,
        Light::Directional(d) => Some((Vertex::new(Kind::Infinite { light: index }, d.to_light, d.intensity.emission(wl) * (PI / p_select), 0.0), None)),
        Light::Point(p) => {
            let (_, intensity) = p.arriving(g.p, wl)?;
            Some((Vertex::new(Kind::Light { light: index, normal: None }, p.position, intensity * (PI / p_select), 0.0), None))
        }
        Light::Area(a) => {
            let s = a.sample(g.p, u_select, u_point, &scene.meshes, wl)?;
            let v = Vertex::new(Kind::Light { light: index, normal: Some(s.geometry.ng) }, s.geometry.p, s.radiance / (s.pdf * p_select), 0.0);
            Some((v, Some(s.geometry)))
        }
    }
}

/// Densities of a connection that its evaluation already computed (per unit area): the
/// reverse densities of the joined vertices and of their predecessors.
#[derive(Clone, Copy, Default)]
struct Known {
    qs_rev: Option<f32>,
    qs_minus_rev: Option<f32>,
    pt_rev: Option<f32>,
    pt_minus_rev: Option<f32>,
}

/// The power-heuristic weight of strategy (s, t) for the path it made (PBR book 3rd ed.
/// §16.3.4, squared as Veach recommends): 1 / Σ_k (p_k/p_s)² over the strategies k that could make the same path, walked as
/// ratios of the stored densities, the four next to the connection recomputed for it and
/// `sampled` standing for the fresh endpoint of s = 1 or t = 1.
fn mis_weight(ctx: &Ctx, light: &[Vertex], camera: &[Vertex], sampled: Option<&Vertex>, s: usize, t: usize, known: Known) -> f32 {
    if s + t == 2 {
        return 1.0;
    }
    let qs = match s {
        0 => None,
        1 => sampled,
        _ => Some(&light[s - 1]),
    };
    let pt = if t == 1 { sampled.expect("t = 1 has a sampled lens point") } else { &camera[t - 1] };
    let qs_minus = (s > 1).then(|| &light[s - 2]);
    let pt_minus = (t > 1).then(|| &camera[t - 2]);
    // Reverse densities of the vertices on either side of the connection, for this strategy.
    let pt_rev = known.pt_rev.unwrap_or_else(|| match qs {
        Some(q) => q.pdf(ctx, qs_minus, pt),
        None => pt.pdf_light_origin(ctx),
    });
    let pt_minus_rev = known.pt_minus_rev.or_else(|| {
        pt_minus.map(|pm| match qs {
            Some(q) => pt.pdf(ctx, Some(q), pm),
            None => pt.pdf_light(ctx, pm),
        })
    });
    let qs_rev = known.qs_rev.or_else(|| qs.map(|q| pt.pdf(ctx, pt_minus, q)));
    let qs_minus_rev = known.qs_minus_rev.or_else(|| qs_minus.map(|qm| qs.expect("s > 1").pdf(ctx, Some(pt), qm)));
    let mut sum = 0.0f32;
    // Strategies with fewer camera vertices: camera vertex i sampled from the light side.
    let mut ri = 1.0f32;
    for i in (1..t).rev() {
        let (rev, fwd, delta) = if i == t - 1 {
            (pt_rev, pt.pdf_fwd, false)
        } else if i == t - 2 {
            (pt_minus_rev.expect("t > 1"), camera[i].pdf_fwd, camera[i].delta)
        } else {
            (camera[i].pdf_rev, camera[i].pdf_fwd, camera[i].delta)
        };
        ri *= remap0(rev) / remap0(fwd);
        if !delta && !camera[i - 1].delta {
            sum += ri * ri;
        }
    }
    // Strategies with fewer light vertices: light vertex i sampled from the camera side.
    let mut ri = 1.0f32;
    for i in (0..s).rev() {
        let v = if i == s - 1 { qs.expect("s > 0") } else { &light[i] };
        let (rev, delta) = if i == s - 1 {
            (qs_rev.expect("s > 0"), false)
        } else if i == s - 2 {
            (qs_minus_rev.expect("s > 1"), light[i].delta)
        } else {
            (light[i].pdf_rev, light[i].delta)
        };
        ri *= remap0(rev) / remap0(v.pdf_fwd);
        let before_delta = if i > 0 { light[i - 1].delta } else { v.is_delta_light(ctx) };
        if !delta && !before_delta {
            sum += ri * ri;
        }
    }
    1.0 / (1.0 + sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::{Bsdf, Pbr, Phong};
    use crate::camera::{Camera, CameraFrame};
    use crate::color::Color;
    use crate::light::Point;
    use crate::math::vec3;
    use crate::sampling::square_to_uniform_sphere;
    use crate::scene::SceneBuilder;
    use crate::shape::{Quad, Shape, Sphere};
    use crate::texture::Texture;

    fn phong(kd: f32, ks: f32, emission: Option<f32>) -> Material {
        let c = |v: f32| Texture::constant(Color::grey(v));
        let bsdf = Bsdf::Phong(Phong { ka: c(0.0), kd: c(kd), ks: c(ks), shininess: 20.0, kr: c(0.0), kt: c(0.0), ior: 1.5.into(), normalized: true });
        Material { bsdf, emission: emission.map(c), two_sided: false, normal_map: None }
    }

    /// A diffuse floor, a glossy Phong wall, a rough glass sphere (`pbr`, non-delta and not
    /// symmetric under exchange of directions), an emitting quad facing down, a point light and
    /// a uniform sky: every kind of vertex but the delta ones.
    fn scene() -> Scene {
        let mut b = SceneBuilder::new();
        let floor = b.add_material(phong(0.7, 0.0, None));
        let wall = b.add_material(phong(0.3, 0.5, None));
        let glass = b.add_material(Material { bsdf: Bsdf::Pbr(Pbr { base_color: Texture::constant(Color::grey(0.9)), metallic: 0.0, roughness: 0.5, metallic_roughness: None, transmission: 1.0, ior: 1.5.into() }), emission: None, two_sided: false, normal_map: None });
        let lamp = b.add_material(phong(0.0, 0.0, Some(5.0)));
        b.add_shape(Shape::Quad(Box::new(Quad::new(vec3(-3.0, 0.0, 3.0), vec3(6.0, 0.0, 0.0), vec3(0.0, 0.0, -6.0)).unwrap())), floor);
        b.add_shape(Shape::Quad(Box::new(Quad::new(vec3(-3.0, 0.0, -2.0), vec3(6.0, 0.0, 0.0), vec3(0.0, 3.0, 0.0)).unwrap())), wall);
        b.add_shape(Shape::Sphere(Sphere { center: vec3(0.5, 0.7, 0.0), radius: 0.7 }), glass);
        b.add_shape(Shape::Quad(Box::new(Quad::new(vec3(-1.5, 2.5, 0.5), vec3(1.0, 0.0, 0.0), vec3(0.0, 0.0, -1.0)).unwrap())), lamp);
        b.add_light(Light::Point(Point { position: vec3(1.5, 2.0, 1.0), intensity: Color::grey(3.0).into(), attenuation: [0.0, 0.0, 1.0], spot: None, range: None, profile: None }));
        b.set_background(Color::grey(0.3));
        let frame = CameraFrame::look_at(vec3(0.0, 1.5, 6.0), vec3(0.0, 0.8, 0.0), vec3(0.0, 1.0, 0.0)).unwrap();
        b.build(Camera { frame, projection: Projection::Perspective { half_width: 0.6, half_height: 0.5, aperture_radius: 0.0, focus_distance: 6.0 } })
    }

    fn ctx(scene: &Scene) -> Ctx<'_> {
        let (centre, radius) = scene.bounding_sphere();
        Ctx { scene, wl: &Wavelengths::RGB, centre, radius }
    }

    /// The densities the walks store are those the vertices compute: each vertex's forward
    /// density is its predecessor's `pdf` toward it, its reverse density its successor's
    /// (light vertex 0's forward density its light's choice), to float rounding, on 2 000 pairs
    /// of subpaths.
    #[test]
    fn stored_densities_are_the_vertices_pdfs() {
        let scene = scene();
        let ctx = ctx(&scene);
        let bdpt = Bdpt { max_depth: Some(6), strategy: None };
        let close = |a: f32, b: f32| (a - b).abs() <= 1e-3 * a.abs().max(b.abs()) + 1e-9;
        let mut checked = 0;
        for i in 0..2000u32 {
            let mut sampler = Sampler::new(3, i % 40, i / 40, 0, 1);
            let (fx, fy) = (sampler.next_1d(), sampler.next_1d());
            let ray = scene.camera.generate_ray([fx, fy], [0.5, 0.5]);
            let mut rays = 0;
            let (mut camera, mut light) = (Subpath::new(), Subpath::new());
            bdpt.camera_subpath(&ctx, &ray, &mut sampler, 8, &mut camera, &mut rays);
            bdpt.light_subpath(&ctx, &mut sampler, 7, &mut light, &mut rays);
            for path in [&camera, &light] {
                for j in 1..path.len() {
                    let v = &path[j];
                    let expected_fwd = if j == 1 { path[0].pdf(&ctx, None, v) } else { path[j - 1].pdf(&ctx, Some(&path[j - 2]), v) };
                    // The walks store nothing across delta vertices, and light vertex 1 from infinity
                    // is per unit area of the entry disc.
                    if !path[j - 1].delta {
                        assert!(close(v.pdf_fwd, expected_fwd), "vertex {j} forward: stored {} vs {expected_fwd}", v.pdf_fwd);
                        checked += 1;
                    }
                    if j + 1 < path.len() && !path[j].delta && !(j + 1 == path.len() - 1 && path[j + 1].is_infinite()) {
                        let expected_rev = path[j].pdf(&ctx, Some(&path[j + 1]), &path[j - 1]);
                        assert!(close(path[j - 1].pdf_rev, expected_rev), "vertex {} reverse: stored {} vs {expected_rev}", j - 1, path[j - 1].pdf_rev);
                    }
                }
            }
            if let Some(v0) = light.first() {
                assert!(close(v0.pdf_fwd, v0.pdf_light_origin(&ctx)), "light origin {} vs {}", v0.pdf_fwd, v0.pdf_light_origin(&ctx));
            }
        }
        assert!(checked > 4000, "{checked} densities checked");
    }

    /// The MIS weights of the strategies that can make a path sum to 1: for random paths
    /// (a camera ray, then hits along random directions, ending on the area light, at the point
    /// light or in the sky), every split into a light prefix of s vertices and a camera prefix of
    /// t, with the densities the walks would have stored, gives weights summing to 1 (1e-4).
    #[test]
    fn mis_weights_sum_to_one_over_the_strategies() {
        let scene = scene();
        let ctx = ctx(&scene);
        let lamp_light = scene.objects[3].light;
        assert_ne!(lamp_light, NO_LIGHT);
        let mut sampler = Sampler::new(5, 0, 0, 0, 1);
        let mut tested = 0;
        for _ in 0..3000 {
            // Camera end first: the lens, then surface hits.
            let ray = scene.camera.generate_ray([sampler.next_1d(), sampler.next_1d()], [0.5, 0.5]);
            let mut cam = vec![Vertex::new(Kind::Camera, ray.o, Wavelengths::RGB.one(), 0.0)];
            let mut ray = Ray::new(ray.o, ray.d.normalize());
            let bounces = 1 + (sampler.next_1d() * 4.0) as usize;
            for _ in 0..bounces {
                let Some(hit) = scene.intersect(&ray) else { break };
                let g = hit.geometry;
                let material = scene.material(&hit);
                if hit.primitive == 3 {
                    break;
                }
                cam.push(Vertex::new(Kind::Surface { g, material, frame: Frame::from_normal(material.shading_normal(&g)), light: NO_LIGHT }, g.p, Wavelengths::RGB.one(), 0.0));
                let d = square_to_uniform_sphere(sampler.next_2d());
                ray = Ray::new(offset_ray_origin(g.p, g.p_error, g.ng, d), d);
            }
            if cam.len() < 2 {
                continue;
            }
            // The light end: the lamp, the point light or the sky (light index = lights.len()).
            let end = (sampler.next_1d() * 3.0) as usize;
            let lamp = &scene.lights[lamp_light as usize];
            let Light::Area(area) = lamp else { panic!("the lamp is an area light") };
            let emitter = match end {
                0 => {
                    let s = area.shapes[0].sample_area(sampler.next_2d(), &scene.meshes);
                    let material = &scene.materials[scene.objects[3].material as usize];
                    // As the camera finds it (s = 0) and as the light side samples it.
                    let surface = Vertex::new(Kind::Surface { g: s.geometry, material, frame: Frame::from_normal(s.geometry.ns), light: lamp_light }, s.geometry.p, Wavelengths::RGB.one(), 0.0);
                    let point = Vertex::new(Kind::Light { light: lamp_light as usize, normal: Some(s.geometry.ng) }, s.geometry.p, Wavelengths::RGB.one(), 0.0);
                    (Some(surface), point)
                }
                1 => (None, Vertex::new(Kind::Light { light: 0, normal: None }, vec3(1.5, 2.0, 1.0), Wavelengths::RGB.one(), 0.0)),
                _ => {
                    let d = square_to_uniform_sphere(sampler.next_2d());
                    let v = Vertex::new(Kind::Infinite { light: scene.lights.len() }, d, Wavelengths::RGB.one(), 0.0);
                    (Some(v), v)
                }
            };
            // The full path from the light: x_0 = the emitter, then the camera vertices reversed.
            let mut full: Vec<Vertex> = vec![emitter.1];
            full.extend(cam.iter().rev().cloned());
            let n = full.len();
            let mut sum = 0.0;
            for t in 1..=n {
                let s = n - t;
                if s == 0 && emitter.0.is_none() {
                    continue;
                }
                // The light prefix x_0..x_{s−1} and the camera prefix x_{n−1}..x_s, with the
                // densities their walks store.
                let mut light: Vec<Vertex> = full[..s].to_vec();
                let mut camera: Vec<Vertex> = full[s..].iter().rev().cloned().collect();
                if s == 0 {
                    let last = camera.len() - 1;
                    camera[last] = emitter.0.unwrap();
                }
                for j in 0..light.len() {
                    light[j].pdf_fwd = match j {
                        0 => light[0].pdf_light_origin(&ctx),
                        1 => light[0].pdf(&ctx, None, &light[1]),
                        _ => light[j - 1].pdf(&ctx, Some(&light[j - 2]), &light[j]),
                    };
                    if j + 2 < light.len() {
                        light[j].pdf_rev = light[j + 1].pdf(&ctx, Some(&light[j + 2]), &light[j]);
                    }
                }
                for j in 1..camera.len() {
                    camera[j].pdf_fwd = if j == 1 { camera[0].pdf(&ctx, None, &camera[1]) } else { camera[j - 1].pdf(&ctx, Some(&camera[j - 2]), &camera[j]) };
                    if j + 2 < camera.len() {
                        camera[j].pdf_rev = camera[j + 1].pdf(&ctx, Some(&camera[j + 2]), &camera[j]);
                    }
                }
                let sampled = match (s, t) {
                    (1, _) => Some(light[0]),
                    (_, 1) => Some(camera[0]),
                    _ => None,
                };
                // The sky's light vertex as the light side chooses it (selection × direction).
                if t == 1 && camera.len() != 1 {
                    unreachable!();
                }
                let w = mis_weight(&ctx, &light, &camera, sampled.as_ref(), s, t, Known::default());
                assert!((0.0..=1.0 + 1e-6).contains(&w), "weight {w}");
                sum += w;
            }
            assert!((sum - 1.0).abs() < 1e-4, "{n} vertices ending at {end}: weights sum to {sum}");
            tested += 1;
        }
        assert!(tested > 1500, "{tested} paths");
    }
}
