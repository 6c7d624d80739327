//! `path` eight camera samples at a time: the packet kernel.
//!
//! The scalar path loop ([`Path::li`]) is one long chain of dependent arithmetic per sample
//! (normalisations, the shading frame, the concentric map's division and polynomials, the
//! light's pdf, the Sobol scrambles), which a core cannot overlap with the next sample's. This
//! kernel walks [`LANES`] samples in lockstep instead (a tile's samples pixel by pixel, eight
//! at a time, so a packet may span pixels), bounce by bounce: the rays
//! are traced lane by lane (the BVH walk is scalar), and the arithmetic between the traces runs
//! over arrays of lanes, in loops the compiler vectorises (eight floats per AVX instruction, or
//! two SSE halves). Every lane computes exactly what `li` computes for its sample, in the same
//! order with the same roundings, so the image is the same bit for bit (tested against `li`).
//! The lanes stay in step because every live path draws the same numbers per bounce; a lane
//! whose path has ended is masked until the last one ends.
//!
//! It serves the scenes it can render that way ([`PathPacket::new`]): RGB or spectral mode
//! (each lane at its own sample's four wavelengths, [`PathPacket::li_spectral`]) without terms,
//! Lambertian (`diffuse`) and pure emitting materials, area lights only, no sky. Any other scene
//! renders with `li`. `LUMOS_PATH_KERNEL=scalar` turns the kernel off, for comparisons.

// Two `unsafe`s: the calls of the AVX2 builds of the kernel (RGB, spectral) once the CPU is
// known to have it.
#![allow(unsafe_code)]

use super::path::{emitter_pdf, power_heuristic, Path, ROULETTE_DEPTH, ROULETTE_THROUGHPUT};
use crate::bsdf::Bsdf;
use crate::light::Light;
use crate::math::{gamma, offset_ray_origin, vec3, Frame, Ray, Vec3, INV_PI, PI};
#[cfg(target_arch = "x86_64")]
use crate::sampler::avx2;
use crate::sampler::{SamplerLanes, LANES};
use crate::sampling::{square_to_cosine_hemisphere, square_to_uniform_sphere};
use crate::scene::Scene;
use crate::shape::{Quad, Shape};
use crate::texture::Texture;
use crate::spectrum::{Sampled, Wavelengths};
use std::sync::OnceLock;

type F = [f32; LANES];

/// Three coordinates of eight lanes.
#[derive(Clone, Copy, Default)]
struct V3 {
    x: F,
    y: F,
    z: F,
}

impl V3 {
    #[inline(always)]
    fn get(&self, i: usize) -> Vec3 {
        vec3(self.x[i], self.y[i], self.z[i])
    }
    #[inline(always)]
    fn set(&mut self, i: usize, v: Vec3) {
        (self.x[i], self.y[i], self.z[i]) = (v.x, v.y, v.z);
    }
}

/// Whether `LUMOS_PATH_KERNEL=scalar` turned the packet kernel off (read once).
fn packets_disabled() -> bool {
    static OFF: OnceLock<bool> = OnceLock::new();
    *OFF.get_or_init(|| std::env::var("LUMOS_PATH_KERNEL").is_ok_and(|v| v == "scalar"))
}

/// The packet kernel of `path` for one scene.
pub struct PathPacket<'a> {
    scene: &'a Scene,
    max_depth: Option<u32>,
    /// Per light: its quad, where the light is one quad of constant radiance (its point is
    /// then sampled over the lanes), else `None` (lane by lane, by `AreaLight::sample`).
    quads: Vec<Option<QuadLight<'a>>>,
}

/// Per lane, the quad lamp last sampled (its address) and its radiance at the lane's
/// wavelengths (spectral mode).
type EmissionCache = [(*const (), Sampled); LANES];

/// A light that is one quad of constant radiance.
#[derive(Clone, Copy)]
struct QuadLight<'a> {
    quad: Quad,
    /// The area pdf of its points, 1 / area (`Quad::sample_area`'s).
    inv_area: f32,
    /// Its radiance in RGB mode, and its texture (spectral mode evaluates it per lane).
    radiance: [f32; 3],
    emission: &'a Texture,
    two_sided: bool,
}

impl<'a> PathPacket<'a> {
    /// The kernel for `scene`, if the scene is one it renders exactly as [`Path::li`] does (the
    /// module documentation); the caller checks the absence of terms.
    pub fn new(path: &Path, scene: &'a Scene) -> Option<PathPacket<'a>> {
        if packets_disabled() || scene.has_sky() {
            return None;
        }
        if !scene.lights.iter().all(|l| matches!(l, Light::Area(_))) {
            return None;
        }
        let supported = |m: &crate::bsdf::Material| match &m.bsdf {
            Bsdf::Phong(p) => p.is_lambertian(),
            Bsdf::Black => true,
            _ => false,
        };
        if !scene.materials.iter().all(supported) {
            return None;
        }
        let quads = scene
            .lights
            .iter()
            .map(|l| match l {
                Light::Area(a) => match (a.shapes.as_slice(), &a.emission) {
                    ([Shape::Quad(q)], Texture::Constant(c)) if a.by_area.is_none() => Some(QuadLight { quad: **q, inv_area: 1.0 / q.area(), radiance: c.rgb.to_array(), emission: &a.emission, two_sided: a.two_sided }),
                    _ => None,
                },
                _ => None,
            })
            .collect();
        Some(PathPacket { scene, max_depth: path.max_depth, quads })
    }

    /// The radiance along each of the first `n` of `rays` (camera rays of the lanes' samples)
    /// as [`Path::li`] gives it, drawing from `sampler`; `traced` counts the rays.
    pub fn li(&self, rays: &[Ray; LANES], n: usize, sampler: &mut SamplerLanes, traced: &mut u64) -> [Sampled; LANES] {
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            // SAFETY: the CPU has AVX2 (checked at run time).
            return unsafe { self.li_avx2(rays, n, sampler, traced) };
        }
        self.li_lanes::<3, false>(rays, None, n, sampler, traced)
    }

    /// [`PathPacket::li`] in spectral mode, each lane at its sample's wavelengths `wls` (as
    /// [`Path::li`] gives it at those wavelengths).
    pub fn li_spectral(&self, rays: &[Ray; LANES], wls: &[Wavelengths; LANES], n: usize, sampler: &mut SamplerLanes, traced: &mut u64) -> [Sampled; LANES] {
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            // SAFETY: the CPU has AVX2 (checked at run time).
            return unsafe { self.li_spectral_avx2(rays, wls, n, sampler, traced) };
        }
        self.li_lanes::<{ crate::spectrum::N }, false>(rays, Some(wls), n, sampler, traced)
    }

    /// [`PathPacket::li_spectral`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn li_spectral_avx2(&self, rays: &[Ray; LANES], wls: &[Wavelengths; LANES], n: usize, sampler: &mut SamplerLanes, traced: &mut u64) -> [Sampled; LANES] {
        self.li_lanes::<{ crate::spectrum::N }, true>(rays, Some(wls), n, sampler, traced)
    }

    /// [`PathPacket::li`] compiled for AVX2: the lane loops become eight-wide instructions (and
    /// the hashes' 32-bit multiplications and bit reversals vector ones, which SSE2 lacks).
    /// Only the instructions differ: IEEE arithmetic rounds the same in either.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn li_avx2(&self, rays: &[Ray; LANES], n: usize, sampler: &mut SamplerLanes, traced: &mut u64) -> [Sampled; LANES] {
        self.li_lanes::<3, true>(rays, None, n, sampler, traced)
    }

    /// The kernel over `C` channels: RGB mode's three (its fourth is 0 throughout), or the
    /// four wavelengths of each lane's `wls` in spectral mode; `AVX2` where it is compiled for
    /// AVX2, whose small-scene ray tests it then inlines ([`Scene::hit_with`]).
    #[inline(always)]
    fn li_lanes<const C: usize, const AVX2: bool>(&self, rays: &[Ray; LANES], wls: Option<&[Wavelengths; LANES]>, n: usize, sampler: &mut SamplerLanes, traced: &mut u64) -> [Sampled; LANES] {
        let scene = self.scene;
        let wl_of = |i: usize| wls.map_or(&Wavelengths::RGB, |w| &w[i]);
        let mut alive = [false; LANES];
        alive[..n].iter_mut().for_each(|a| *a = true);
        let (mut o, mut d) = (V3::default(), V3::default());
        for (i, r) in rays.iter().enumerate() {
            o.set(i, r.o);
            d.set(i, r.d);
        }
        // Throughput and radiance by channel.
        let mut beta = [[1.0f32; LANES]; C];
        let mut radiance = [[0.0f32; LANES]; C];
        let (mut prev_p, mut prev_pdf) = (V3::default(), [0.0f32; LANES]);
        // The hit of each lane: geometry, its material's reflectance, and whether it is a delta.
        let (mut p, mut p_error, mut ng, mut ns) = (V3::default(), V3::default(), V3::default(), V3::default());
        let mut kd = [[0.0f32; LANES]; C];
        let mut delta = [false; LANES];
        let mut hit_info = [(0u32, 0u32, [0.0f32; 2]); LANES];
        let mut depth = 0u32;
        // Spectral mode: each lane's last quad lamp and its radiance at the lane's wavelengths,
        // which stay the same all along the path.
        let mut emission_cache: EmissionCache = [(std::ptr::null::<()>(), Sampled::BLACK); LANES];
        loop {
            // Extend: the closest hit of each live lane.
            for i in 0..LANES {
                if !alive[i] {
                    continue;
                }
                *traced += 1;
                let Some(hit) = scene.intersect_with::<AVX2>(&Ray::new(o.get(i), d.get(i))) else {
                    alive[i] = false;
                    continue;
                };
                let g = &hit.geometry;
                let material = &scene.materials[hit.material as usize];
                p.set(i, g.p);
                p_error.set(i, g.p_error);
                ng.set(i, g.ng);
                ns.set(i, material.shading_normal(g));
                let k = match &material.bsdf {
                    Bsdf::Phong(ph) => ph.kd.reflectance(g.uv, wl_of(i)),
                    _ => Sampled::BLACK,
                };
                set_lane(&mut kd, i, k);
                delta[i] = material.is_delta();
                hit_info[i] = (hit.primitive, hit.material, g.uv);
            }
            if !alive.iter().any(|&a| a) {
                break;
            }
            // The shading point (ShadingPoint::new), lane by lane in one vectorised loop.
            let (mut wo_world, mut wo) = (V3::default(), V3::default());
            let mut frame = [V3::default(); 3];
            for i in 0..LANES {
                let w = -d.get(i).normalize();
                let f = Frame::from_normal(ns.get(i).face_forward(w));
                wo_world.set(i, w);
                frame[0].set(i, f.s);
                frame[1].set(i, f.t);
                frame[2].set(i, f.n);
                wo.set(i, f.to_local(w));
            }
            let frame_of = |i: usize| Frame { s: frame[0].get(i), t: frame[1].get(i), n: frame[2].get(i) };
            // Emission, weighted against next-event estimation past the camera.
            for i in 0..LANES {
                if !alive[i] {
                    continue;
                }
                let (primitive, material, uv) = hit_info[i];
                let emitted = scene.materials[material as usize].emitted(uv, wl_of(i), ng.get(i), wo_world.get(i));
                if !emitted.is_black() {
                    let w = if depth == 0 {
                        1.0
                    } else {
                        let g = scene_geometry(p.get(i), ng.get(i), uv);
                        power_heuristic(prev_pdf[i], emitter_pdf(scene, primitive, prev_p.get(i), &g))
                    };
                    let c = lane(&beta, i) * emitted * w;
                    add_to(&mut radiance, i, c);
                }
            }
            if self.max_depth.is_some_and(|m| depth >= m) {
                break;
            }
            // Next-event estimation: the light and its point, lane by lane (scalar), then the
            // BSDF's value and the MIS weight over the lanes.
            let (u_light, u_select, u_point) = (sampler.next_1d(&alive), sampler.next_1d(&alive), sampler.next_2d(&alive));
            let mut light = [false; LANES];
            // A point on an area light (`surface`), or the (black) background's direction.
            let mut surface = [false; LANES];
            let (mut wi, mut lp, mut lp_error, mut lng) = (V3::default(), V3::default(), V3::default(), V3::default());
            let mut li = [[0.0f32; LANES]; C];
            let mut light_pdf = [0.0f32; LANES];
            let mut quad_lanes: [Option<(&QuadLight, f32)>; LANES] = [None; LANES];
            if let Some(selection) = &scene.light_selection {
                for i in 0..LANES {
                    if !alive[i] || delta[i] {
                        continue;
                    }
                    let (index, p_select) = selection.sample_discrete(u_light[i]);
                    let u = [u_point[0][i], u_point[1][i]];
                    let (w, l, pdf) = if index == scene.lights.len() {
                        // The sky's entry (of weight zero: PathPacket::new admits no sky), as
                        // the scalar loop takes it.
                        let pdf = p_select / (4.0 * PI);
                        (square_to_uniform_sphere(u), scene.background.emission(wl_of(i)) / pdf, pdf)
                    } else if let Some(q) = &self.quads[index] {
                        // Sampled over the lanes below.
                        quad_lanes[i] = Some((q, p_select));
                        continue;
                    } else {
                        let Light::Area(a) = &scene.lights[index] else { unreachable!("PathPacket::new admits area lights only") };
                        let Some(s) = a.sample(p.get(i), u_select[i], u, &scene.meshes, wl_of(i)) else { continue };
                        let pdf = s.pdf * p_select;
                        surface[i] = true;
                        lp.set(i, s.geometry.p);
                        lp_error.set(i, s.geometry.p_error);
                        lng.set(i, s.geometry.ng);
                        ((s.geometry.p - p.get(i)).normalize(), s.radiance / pdf, pdf)
                    };
                    light[i] = true;
                    wi.set(i, w);
                    set_lane(&mut li, i, l);
                    light_pdf[i] = pdf;
                }
            }
            if quad_lanes.iter().any(Option::is_some) {
                self.sample_quads(&quad_lanes, wls.map(|w| (w, &mut emission_cache)), &p, u_point, &mut light, &mut surface, &mut wi, [&mut lp, &mut lp_error, &mut lng], &mut li, &mut light_pdf);
            }
            let mut shadow = [Ray::new(Vec3::ZERO, Vec3::ZERO); LANES];
            let mut f = [[0.0f32; LANES]; C];
            let mut bsdf_pdf = [0.0f32; LANES];
            for i in 0..LANES {
                let wi = wi.get(i);
                let wi_local = frame_of(i).to_local(wi);
                // Material::eval_pdf of a Lambertian surface: K_D·cos θ/π, none where K_D or it
                // is black.
                let cos_pi = INV_PI * wi_local.z;
                let (mut k_black, mut f_black) = (true, true);
                for c in 0..C {
                    let fk = kd[c][i] * cos_pi;
                    k_black &= kd[c][i] == 0.0;
                    f_black &= fk == 0.0;
                    f[c][i] = fk;
                }
                let lit = wi_local.z > 0.0 && wo.z[i] > 0.0 && !k_black;
                light[i] &= lit && !f_black && wi.is_finite();
                bsdf_pdf[i] = wi_local.z.max(0.0) * INV_PI;
                // The shadow ray (direct::shadow_ray to a surface point, or to infinity).
                let origin = offset_ray_origin(p.get(i), p_error.get(i), ng.get(i), wi);
                let end = offset_ray_origin(lp.get(i), lp_error.get(i), lng.get(i), origin - lp.get(i));
                shadow[i] = if surface[i] { Ray { o: origin, d: end - origin, t_max: 1.0 - super::direct::SHADOW_EPSILON } } else { Ray::new(origin, wi) };
            }
            for i in 0..LANES {
                if !light[i] {
                    continue;
                }
                *traced += 1;
                if scene.occluded_with::<AVX2>(&shadow[i]) {
                    continue;
                }
                let w = power_heuristic(light_pdf[i], bsdf_pdf[i]);
                let direct = lane(&f, i) * lane(&li, i) * w;
                add_to(&mut radiance, i, lane(&beta, i) * direct);
            }
            // Continue by sampling the BSDF (Material::sample of a Lambertian surface).
            let (_u_lobe, u_dir) = (sampler.next_1d(&alive), sampler.next_2d(&alive));
            let mut next = [false; LANES];
            for i in 0..LANES {
                let wi_local = square_to_cosine_hemisphere([u_dir[0][i], u_dir[1][i]]);
                let pdf = wi_local.z.max(0.0) * INV_PI;
                let (mut k_black, mut black, mut finite) = (true, true, true);
                for c in 0..C {
                    let b = beta[c][i] * kd[c][i];
                    k_black &= kd[c][i] == 0.0;
                    black &= b == 0.0;
                    finite &= b.is_finite();
                    beta[c][i] = b;
                }
                let sampled = wo.z[i] > 0.0 && pdf > 0.0 && !k_black;
                let wi = frame_of(i).to_world(wi_local);
                next[i] = alive[i] && !delta[i] && sampled && !black && finite && wi.is_finite();
                prev_pdf[i] = pdf;
                o.set(i, offset_ray_origin(p.get(i), p_error.get(i), ng.get(i), wi));
                d.set(i, wi);
            }
            alive = next;
            prev_p = p;
            depth += 1;
            if depth >= ROULETTE_DEPTH {
                if !alive.iter().any(|&a| a) {
                    break;
                }
                let u = sampler.next_1d(&alive);
                for i in 0..LANES {
                    // Sampled::max_lane (RGB mode's fourth channel is 0).
                    let m = (1..C).fold(beta[0][i], |m, c| m.max(beta[c][i]));
                    let m = if C < crate::spectrum::N { m.max(0.0) } else { m };
                    let q = (1.0 - m / ROULETTE_THROUGHPUT).clamp(0.0, 0.95);
                    alive[i] &= !(u[i] < q);
                    let s = 1.0 / (1.0 - q);
                    for c in &mut beta {
                        c[i] *= s;
                    }
                }
            }
        }
        std::array::from_fn(|i| lane(&radiance, i))
    }
}

impl PathPacket<'_> {
    /// `AreaLight::sample` of a quad light (`Quad::sample_area`, the pdf per solid angle) and
    /// next-event estimation's use of it (`path::sample_light`), for the lanes of `lanes` that
    /// chose one (with its selection probability), over the lanes at once: the light's point,
    /// its error bound and normal, the direction to it, radiance / pdf and the pdf.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn sample_quads<const C: usize>(&self, lanes: &[Option<(&QuadLight, f32)>; LANES], mut wls: Option<(&[Wavelengths; LANES], &mut EmissionCache)>, reference: &V3, u: [F; 2], light: &mut [bool; LANES], surface: &mut [bool; LANES], wi: &mut V3, point: [&mut V3; 3], li: &mut [F; C], light_pdf: &mut F) {
        let [lp, lp_error, lng] = point;
        // Gathered lane by lane (lanes without a quad keep zeros, and their results are dropped).
        let (mut origin, mut edge_u, mut edge_v, mut normal) = (V3::default(), V3::default(), V3::default(), V3::default());
        let (mut inv_area, mut p_select, mut two_sided) = ([0.0f32; LANES], [0.0f32; LANES], [false; LANES]);
        let mut radiance = [[0.0f32; LANES]; C];
        for i in 0..LANES {
            if let Some((q, ps)) = lanes[i] {
                match &mut wls {
                    None => (0..C).for_each(|c| radiance[c][i] = q.radiance[c]),
                    // AreaLight::sample's radiance at the point (u, v) of the quad (a constant
                    // texture's, the same at every point: kept for the lane's next bounces).
                    Some((w, cache)) => {
                        let key = (q as *const QuadLight).cast::<()>();
                        if cache[i].0 != key {
                            cache[i] = (key, q.emission.emission([u[0][i], u[1][i]], &w[i]));
                        }
                        set_lane(&mut radiance, i, cache[i].1);
                    }
                }
                origin.set(i, q.quad.origin);
                edge_u.set(i, q.quad.edge_u);
                edge_v.set(i, q.quad.edge_v);
                normal.set(i, q.quad.normal());
                inv_area[i] = q.inv_area;
                (p_select[i], two_sided[i]) = (ps, q.two_sided);
            }
        }
        // Over the lanes: into locals, kept below where a lane took a quad.
        let (mut p, mut p_error, mut w) = (V3::default(), V3::default(), V3::default());
        let (mut pdf, mut sampled) = ([0.0f32; LANES], [false; LANES]);
        for i in 0..LANES {
            // Quad::geometry at (u, v).
            let o = origin.get(i);
            let (su, tv) = (edge_u.get(i) * u[0][i], edge_v.get(i) * u[1][i]);
            let point = o + su + tv;
            p.set(i, point);
            p_error.set(i, (o.abs() + su.abs() + tv.abs()) * gamma(3));
            // AreaLight::sample: the pdf per solid angle, and facing.
            let ng = normal.get(i);
            let to = point - reference.get(i);
            let d2 = to.length_squared();
            let cos = ng.dot(to).abs() / d2.sqrt();
            // (The light's selection of its shape, by area, is certain: one quad.)
            let solid = inv_area[i] * d2 / cos;
            let facing = two_sided[i] || ng.dot(reference.get(i) - point) > 0.0;
            sampled[i] = cos > 0.0 && facing && solid > 0.0 && solid.is_finite();
            // path::sample_light: with the light's selection probability.
            pdf[i] = solid * p_select[i];
            w.set(i, (point - reference.get(i)).normalize());
        }
        for i in 0..LANES {
            if lanes[i].is_none() || !sampled[i] {
                continue;
            }
            (light[i], surface[i]) = (true, true);
            lp.set(i, p.get(i));
            lp_error.set(i, p_error.get(i));
            lng.set(i, normal.get(i));
            wi.set(i, w.get(i));
            let inv = 1.0 / pdf[i];
            for c in 0..C {
                li[c][i] = radiance[c][i] * inv;
            }
            light_pdf[i] = pdf[i];
        }
    }
}

/// Lane `i` of channels `v` as the scalar loop holds it (channels past `C` are 0).
#[inline(always)]
fn lane<const C: usize>(v: &[F; C], i: usize) -> Sampled {
    let mut s = [0.0; crate::spectrum::N];
    for c in 0..C {
        s[c] = v[c][i];
    }
    Sampled(s)
}

/// Adds `c` to lane `i` of the radiance.
#[inline(always)]
fn add_to<const C: usize>(radiance: &mut [F; C], i: usize, c: Sampled) {
    let r = lane(radiance, i) + c;
    set_lane(radiance, i, r);
}

/// Sets lane `i` of channels `v` to the first `C` channels of `s` ([`lane`]'s inverse).
#[inline(always)]
fn set_lane<const C: usize>(v: &mut [F; C], i: usize, s: Sampled) {
    for (channel, &x) in v.iter_mut().zip(&s.0) {
        channel[i] = x;
    }
}

/// The parts of a hit's geometry that an emitter's pdf reads.
fn scene_geometry(p: Vec3, ng: Vec3, uv: [f32; 2]) -> crate::shape::SurfaceGeometry {
    crate::shape::SurfaceGeometry { p, p_error: Vec3::ZERO, ng, ns: ng, uv, dpdu: Vec3::ZERO, dpdv: Vec3::ZERO }
}
