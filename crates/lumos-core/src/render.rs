//! The pixel loop: tiles rendered in parallel on rayon, samples seeded by (seed, pixel, index),
//! progress reporting and cancellation. A render adds a range of sample indices to a [`Film`]
//! ([`render_samples`]); [`render`] is the range of them all. The image is the same bit for bit
//! for any thread count and any split of the samples into ranges: every sample depends only on
//! its seed, and the film's sums are exact integers (see [`crate::film`]). An integrator that
//! splats (light tracing) has its tiles rendered in batches of a bounded number of samples,
//! each batch's tiles and splats added to the film before the next starts.

use crate::alloc::{try_with_capacity, OutOfMemory};
use crate::color::Color;
use crate::response::Response;
use crate::spectrum::Wavelengths;
use crate::film::{Film, Filter, Splat, Tile, Window};
use crate::integrator::{Features, Integrator, RadianceSample, Splats, AOV_NAMES, TERM_NAMES};
use crate::math::{Ray, Vec3};
use crate::sampler::{PixelSampler, Sampler, SamplerKind, SamplerLanes, LANES};
use crate::scene::Scene;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// Tile edge in pixels.
const TILE: usize = 16;

/// Camera samples per batch of tiles for an integrator that splats: bounds the splats held at
/// once (a few per sample) to tens of megabytes.
const SPLAT_BATCH_SAMPLES: usize = 1 << 20;

/// A finished tile and the splats its samples made, in sample order.
type TileResult = Result<(Tile, Vec<Splat>), RenderError>;

/// What to render.
#[derive(Clone, Debug)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: usize,
    /// Image height in pixels.
    pub height: usize,
    /// Pixel filter.
    pub filter: Filter,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed of the sampler.
    pub seed: u64,
    /// Also accumulate the per-term images.
    pub terms: bool,
    /// Scale down any sample whose largest channel exceeds this (firefly clamping: biased,
    /// off by default).
    pub clamp: Option<f32>,
    /// Spectral mode: four wavelengths per camera sample, the film in XYZ → linear sRGB
    /// (docs/spectral.md); otherwise RGB.
    pub spectral: bool,
    /// How a sample's radiance becomes the film's value: exposure, white balance, sensor, and
    /// CIE XYZ instead of linear sRGB (`film.color_space: "xyz"`) ([`Response`]).
    pub response: Response,
    /// How the samples' numbers are drawn (`render.sampler`).
    pub sampler: SamplerKind,
}

/// Counters of a finished render.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderStats {
    /// Camera samples taken.
    pub samples: u64,
    /// Rays traced.
    pub rays: u64,
    /// Samples dropped because their radiance was NaN or infinite.
    pub nonfinite: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// A rendered image with its layers.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The image, row-major, top row first.
    pub beauty: Vec<Color>,
    /// The per-term images and the features ([`crate::integrator::AOV_NAMES`] order), when requested.
    pub terms: Option<Vec<Vec<Color>>>,
    /// Counters.
    pub stats: RenderStats,
}

/// Why a render stopped without an image.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RenderError {
    /// The cancel flag was raised.
    Cancelled,
    /// The film's buffers could not be allocated.
    OutOfMemory(OutOfMemory),
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RenderError::Cancelled => write!(f, "render cancelled"),
            RenderError::OutOfMemory(e) => write!(f, "the film's buffers: {e}"),
        }
    }
}

impl From<OutOfMemory> for RenderError {
    fn from(e: OutOfMemory) -> RenderError {
        RenderError::OutOfMemory(e)
    }
}

/// Colour layers of the film: the image, and with `terms` one per term and per feature
/// ([`AOV_NAMES`]).
pub fn layer_count(terms: bool) -> usize {
    if terms { 1 + AOV_NAMES.len() } else { 1 }
}

/// The most bytes [`render`] allocates for `settings` (with the variance sums when
/// `variance`): the film's accumulators, the finished tiles held until they are added, and
/// the developed layers returned. Saturates instead of overflowing. The scene itself is not
/// counted.
pub fn memory_needed(settings: &RenderSettings, variance: bool) -> u64 {
    let layers = layer_count(settings.terms);
    let pixels = (settings.width as u64).saturating_mul(settings.height as u64);
    let tiles = (settings.width.div_ceil(TILE) as u64).saturating_mul(settings.height.div_ceil(TILE) as u64);
    let per_tile = (TILE * TILE) as u64 * Film::bytes_per_pixel(layers, variance) + std::mem::size_of::<TileResult>() as u64 + std::mem::size_of::<(usize, usize)>() as u64;
    let developed = (layers * std::mem::size_of::<Color>()) as u64;
    pixels.saturating_mul(Film::bytes_per_pixel(layers, variance) + developed).saturating_add(tiles.saturating_mul(per_tile))
}

/// The bytes of the splat lists a splatting integrator holds during one batch of tiles, for
/// `splats_per_sample` splats per camera sample on average (an estimate: it depends on the
/// scene) and one more copy of each with the terms.
pub fn splat_batch_bytes(settings: &RenderSettings, splats_per_sample: u64) -> u64 {
    let samples = (settings.width as u64).saturating_mul(settings.height as u64).saturating_mul(settings.spp.max(1) as u64);
    let copies = if settings.terms { 2 } else { 1 };
    samples.min(SPLAT_BATCH_SAMPLES as u64 + (TILE * TILE) as u64 * settings.spp as u64).saturating_mul(splats_per_sample).saturating_mul(copies * std::mem::size_of::<Splat>() as u64)
}

impl std::error::Error for RenderError {}

/// An empty film of the whole image for `settings` rendered by `integrator` (with a splat
/// buffer if it splats), keeping the variance sums when `variance`.
pub fn film_for<I: Integrator + ?Sized>(settings: &RenderSettings, integrator: &I, variance: bool) -> Result<Film, OutOfMemory> {
    Film::new(settings.width, settings.height, settings.filter, layer_count(settings.terms), settings.spp.max(1), variance, integrator.splats())
}

/// An empty film of the pixels of `region` only (a tile), for an integrator that does not
/// splat.
pub fn film_for_region<I: Integrator + ?Sized>(settings: &RenderSettings, integrator: &I, variance: bool, region: Window) -> Result<Film, OutOfMemory> {
    assert!(!integrator.splats(), "light tracing reaches every pixel: render the whole film");
    Film::new_in(settings.width, settings.height, settings.filter, layer_count(settings.terms), settings.spp.max(1), variance, false, region)
}

/// The image and its layers developed from `film` (over its window: the image for a whole
/// film), with the counters `stats`.
pub fn develop(film: &Film, stats: RenderStats) -> Result<RenderOutput, OutOfMemory> {
    let beauty = film.layer(0)?;
    let terms = if film.layers() > 1 { Some((1..film.layers()).map(|l| film.layer(l)).collect::<Result<_, _>>()?) } else { None };
    Ok(RenderOutput { width: film.window.width(), height: film.window.height(), beauty, terms, stats })
}

/// Renders on the current rayon pool. `progress(done, total)` is called with pixel-sample counts
/// as tiles finish; raising `cancel` stops the render within [`LANES`] samples on every
/// thread and returns [`RenderError::Cancelled`].
pub fn render<I: Integrator + ?Sized>(scene: &Scene, integrator: &I, settings: &RenderSettings, progress: &(dyn Fn(u64, u64) + Sync), cancel: &AtomicBool) -> Result<RenderOutput, RenderError> {
    let mut film = film_for(settings, integrator, false)?;
    let stats = render_samples(&mut film, scene, integrator, settings, 0..settings.spp.max(1), progress, cancel)?;
    Ok(develop(&film, stats)?)
}

/// Adds the sample indices `samples` of every pixel to `film` (made by [`film_for`] for these
/// settings), on the current rayon pool; the film then lists them in [`Film::samples`]. Since the
/// film's sums are exact integers, the film of ranges rendered one after another, in any order,
/// equals that of one call over their union. Indices from `settings.spp` on take the sampler's
/// strata again (a render can grow past its spp). Indices the film holds already are refused
/// (a panic: callers check). On an error (cancellation, memory) the film is left partly
/// updated: discard it.
pub fn render_samples<I: Integrator + ?Sized>(film: &mut Film, scene: &Scene, integrator: &I, settings: &RenderSettings, samples: Range<u32>, progress: &(dyn Fn(u64, u64) + Sync), cancel: &AtomicBool) -> Result<RenderStats, RenderError> {
    use rayon::prelude::*;
    let start = Instant::now();
    let RenderSettings { width, height, filter, spp, seed, terms, clamp, spectral, ref response, sampler: sampler_kind } = *settings;
    let spp = spp.max(1);
    let layers = layer_count(terms);
    assert!((film.width, film.height, film.filter, film.layers(), film.spp) == (width, height, filter, layers, spp), "the film was made for other settings");
    if let Some(r) = film.samples.ranges().iter().find(|r| r.start < samples.end && samples.start < r.end) {
        panic!("the film holds samples {r:?} already");
    }
    let count = samples.end.saturating_sub(samples.start);
    // The tiles of the film's region (the whole image, or a cluster task's tile of it).
    let region = film.region;
    let mut tiles: Vec<(usize, usize)> = try_with_capacity(region.width().div_ceil(TILE) * region.height().div_ceil(TILE))?;
    tiles.extend((0..region.height().div_ceil(TILE)).flat_map(|ty| (0..region.width().div_ceil(TILE)).map(move |tx| (region.x0 + tx * TILE, region.y0 + ty * TILE))));
    // Reserved here so that collecting the finished tiles cannot abort.
    let mut rendered: Vec<TileResult> = try_with_capacity(tiles.len())?;
    let splatting = integrator.splats();
    let total = region.pixels() as u64 * count as u64;
    let done = AtomicU64::new(0);
    let rays = AtomicU64::new(0);
    let nonfinite = AtomicU64::new(0);
    let (inv_width, inv_height) = (1.0 / width as f32, 1.0 / height as f32);
    let has_lens = scene.camera.has_lens();
    let pinhole = scene.camera.is_pinhole();
    #[cfg(target_arch = "x86_64")]
    let avx2 = crate::sampler::avx2();
    let filter_table = (filter != Filter::Box).then(|| filter.table());
    let variance = film.has_variance();
    // The packet kernel, where the integrator has one for this scene (no terms).
    let packet = if terms { None } else { integrator.packet(scene) };
    // Sample `i` of pixel (x, y): its stream, camera ray and filter weight. The film position
    // is the sampler's first pair, through the filter (a box's is the pair itself, inside the
    // pixel); a pinhole camera draws no lens sample, which leaves the stratified dimensions to
    // the integrator.
    let camera_sample = |pixel: &PixelSampler, x: usize, y: usize, i: u32| -> (Sampler, Ray, f32) {
        let (mut sampler, u) = pixel.sample(i);
        let ([px, py], weight) = match filter_table {
            None => ([x as f32 + u[0], y as f32 + u[1]], 1.0),
            Some(t) => t.position(x, y, u),
        };
        let lens = if has_lens { sampler.next_2d() } else { [0.5; 2] };
        (sampler, scene.camera.generate_ray([px * inv_width, py * inv_height], lens), weight)
    };
    // The camera samples of eight (pixel, index) pairs: with a box filter and a pinhole camera
    // under `sobol`, their positions and rays in loops over the eight that vectorise (the same
    // numbers as `camera_sample`'s).
    let camera_lanes = |pixels: &[PixelSampler; LANES], at: &[(usize, usize); LANES], indices: &[u32; LANES]| -> ([Sampler; LANES], [Ray; LANES], [f32; LANES]) {
        if filter_table.is_none() && pinhole && sampler_kind == SamplerKind::Sobol {
            let lanes = PinholeLanes { camera: &scene.camera, pixels, at, indices, inv_size: [inv_width, inv_height] };
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: the CPU has AVX2 (checked at run time).
                #[allow(unsafe_code)]
                let (streams, rays) = unsafe { lanes.generate_avx2() };
                return (streams, rays, [1.0; LANES]);
            }
            let (streams, rays) = lanes.generate();
            return (streams, rays, [1.0; LANES]);
        }
        let mut rays = [Ray::new(Vec3::ZERO, Vec3::ZERO); LANES];
        let mut weights = [1.0f32; LANES];
        let streams = std::array::from_fn(|k| {
            let (stream, ray, weight) = camera_sample(&pixels[k], at[k].0, at[k].1, indices[k]);
            (rays[k], weights[k]) = (ray, weight);
            stream
        });
        (streams, rays, weights)
    };
    let render_tile = |&(x0, y0): &(usize, usize)| -> TileResult {
        if cancel.load(Ordering::Relaxed) {
            return Err(RenderError::Cancelled);
        }
        let (x1, y1) = ((x0 + TILE).min(region.x1), (y0 + TILE).min(region.y1));
        let mut tile = Tile::new(x0, y0, x1, y1, layers, variance)?;
        let mut splat_list = Vec::new();
        let mut splats = Splats::new(width, height, response, terms, &mut splat_list).with_clamp(clamp);
        let (mut tile_rays, mut tile_bad) = (0u64, 0u64);
        let mut values = [Color::BLACK; 1 + AOV_NAMES.len()];
        // The layers of radiance (the image and its terms), which clamping scales.
        let radiance_layers = if terms { 1 + TERM_NAMES.len() } else { 1 };
        // The tile's samples pixel by pixel, eight at a time (a run of eight may span pixels, so
        // that a pass of few samples per pixel still fills it): their camera samples at once,
        // then the packet kernel over them, or the integrator sample by sample. The same numbers,
        // and the same order into the film, as one sample after another.
        let pairs = (x1 - x0) * (y1 - y0) * count as usize;
        let mut pixel: Option<((usize, usize), PixelSampler)> = None;
        // The next (pixel, sample index) pair.
        let (mut cx, mut cy, mut index) = (x0, y0, samples.start);
        let advance = |cx: &mut usize, cy: &mut usize, index: &mut u32| {
            *index += 1;
            if *index == samples.end {
                *index = samples.start;
                *cx += 1;
                if *cx == x1 {
                    (*cx, *cy) = (x0, *cy + 1);
                }
            }
        };
        let mut next = 0;
        while next < pairs {
            if cancel.load(Ordering::Relaxed) {
                return Err(RenderError::Cancelled);
            }
            let n = (pairs - next).min(LANES);
            let mut at = [(0, 0); LANES];
            let mut indices = [0u32; LANES];
            // Idle lanes (past `n`) repeat the last sample and are not traced.
            let pixels: [PixelSampler; LANES] = std::array::from_fn(|k| {
                (at[k], indices[k]) = ((cx, cy), index);
                let p = match pixel {
                    Some((at, p)) if at == (cx, cy) => p,
                    _ => pixel.insert(((cx, cy), PixelSampler::with(sampler_kind, seed, cx as u32, cy as u32, spp))).1,
                };
                if k + 1 < n {
                    advance(&mut cx, &mut cy, &mut index);
                }
                p
            });
            // Past the chunk's last pair.
            advance(&mut cx, &mut cy, &mut index);
            let (streams, rays, weights) = camera_lanes(&pixels, &at, &indices);
            if let Some(kernel) = &packet {
                // Spectral mode: each sample's wavelengths, drawn as the scalar loop draws them.
                let wls: Option<[Wavelengths; LANES]> = spectral.then(|| std::array::from_fn(|k| Wavelengths::sample(streams[k].wavelength_sample())));
                let mut lanes = SamplerLanes::new(streams);
                let radiance = match &wls {
                    None => kernel.li(&rays, n, &mut lanes, &mut tile_rays),
                    Some(w) => kernel.li_spectral(&rays, w, n, &mut lanes, &mut tile_rays),
                };
                for k in 0..n {
                    let l = response.film(wls.as_ref().map_or(&Wavelengths::RGB, |w| &w[k]), radiance[k]);
                    if !l.is_finite() {
                        tile_bad += 1;
                        continue;
                    }
                    values[0] = l;
                    clamp_sample(&mut values[..1], l, clamp);
                    tile.add_sample(at[k].0, at[k].1, weights[k], &values[..1]);
                }
                next += n;
                continue;
            }
            for (k, mut sampler) in streams.into_iter().enumerate().take(n) {
                let (ray, weight, (x, y)) = (rays[k], weights[k], at[k]);
                // RGB mode borrows the constant; spectral mode draws this sample's wavelengths.
                let drawn;
                let wl = if spectral {
                    drawn = Wavelengths::sample(sampler.wavelength_sample());
                    &drawn
                } else {
                    &Wavelengths::RGB
                };
                let mut sample = RadianceSample::default();
                if !terms {
                    sample.features = Features::skipped();
                }
                let l = response.film(wl, integrator.li_splat(&ray, scene, &mut sampler, wl, &mut sample, &mut splats));
                tile_rays += sample.rays;
                // The terms sum to `l`, so a non-finite term makes `l` non-finite; they
                // need their own check only when they are written.
                if !l.is_finite() || (terms && sample.terms.iter().any(|t| !t.is_finite())) {
                    tile_bad += 1;
                    continue;
                }
                values[0] = l;
                if terms {
                    for (v, t) in values[1..].iter_mut().zip(sample.terms) {
                        *v = response.film(wl, t);
                    }
                }
                // The terms shrink with the sample, so they still sum to it.
                clamp_sample(&mut values[..radiance_layers], l, clamp);
                if terms {
                    // The features are not radiance: neither converted nor clamped.
                    let f = sample.features;
                    values[radiance_layers] = f.albedo;
                    values[radiance_layers + 1] = Color::new(f.normal.x, f.normal.y, f.normal.z);
                }
                tile.add_sample(x, y, weight, &values[..layers]);
            }
            next += n;
        }
        rays.fetch_add(tile_rays, Ordering::Relaxed);
        nonfinite.fetch_add(tile_bad, Ordering::Relaxed);
        let tile_samples = ((x1 - x0) * (y1 - y0)) as u64 * count as u64;
        progress(done.fetch_add(tile_samples, Ordering::Relaxed) + tile_samples, total);
        Ok((tile, splat_list))
    };
    // Without splats, one batch of every tile; with them, batches of a fixed sample count
    // (bounding the splats held at once).
    let batch = if splatting { (SPLAT_BATCH_SAMPLES / (TILE * TILE * count.max(1) as usize)).max(1) } else { tiles.len().max(1) };
    for chunk in tiles.chunks(batch) {
        // One tile per task, so that no thread waits at the end for another's long run of tiles.
        chunk.par_iter().with_max_len(1).map(render_tile).collect_into_vec(&mut rendered);
        if cancel.load(Ordering::Relaxed) {
            return Err(RenderError::Cancelled);
        }
        for result in &rendered {
            let (tile, splats) = result.as_ref().map_err(Clone::clone)?;
            film.add_tile(tile);
            film.add_splats(splats);
        }
    }
    film.samples.insert(samples).expect("checked above");
    let bad = nonfinite.load(Ordering::Relaxed);
    Ok(RenderStats { samples: total - bad, rays: rays.load(Ordering::Relaxed), nonfinite: bad, seconds: start.elapsed().as_secs_f64() })
}

/// The camera samples of eight (pixel, index) pairs of a render with a box filter, a pinhole
/// camera and the `sobol` sampler: their positions and rays computed in loops over the eight
/// (the same numbers as one by one).
struct PinholeLanes<'a> {
    camera: &'a crate::camera::Camera,
    pixels: &'a [PixelSampler; LANES],
    at: &'a [(usize, usize); LANES],
    indices: &'a [u32; LANES],
    inv_size: [f32; 2],
}

impl PinholeLanes<'_> {
    /// The streams (past the position) and camera rays.
    #[inline(always)]
    fn generate(&self) -> ([Sampler; LANES], [Ray; LANES]) {
        let (streams, [u, v]) = PixelSampler::sample_lanes(self.pixels, self.indices);
        let px: [f32; LANES] = std::array::from_fn(|k| (self.at[k].0 as f32 + u[k]) * self.inv_size[0]);
        let py: [f32; LANES] = std::array::from_fn(|k| (self.at[k].1 as f32 + v[k]) * self.inv_size[1]);
        (streams, self.camera.generate_pinhole_rays(&px, &py).expect("a pinhole camera"))
    }

    /// [`PinholeLanes::generate`] compiled for AVX2 (the hashes' 32-bit multiplications, the
    /// bit reversals, square roots and divisions eight-wide); IEEE arithmetic rounds the same.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn generate_avx2(&self) -> ([Sampler; LANES], [Ray; LANES]) {
        self.generate()
    }
}

/// `--clamp`: scales a sample's radiance `layers` (the image and its terms) by limit / max,
/// where the image's value `l` has a channel above `limit`.
#[inline]
fn clamp_sample(layers: &mut [Color], l: Color, clamp: Option<f32>) {
    if let Some(limit) = clamp {
        let m = l.max_channel();
        if m > limit {
            layers.iter_mut().for_each(|v| *v *= limit / m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::{Bsdf, Material};
    use crate::camera::{Camera, CameraFrame, Projection};
    use crate::math::{vec3, Ray};
    use crate::sampler::Sampler;
    use crate::scene::SceneBuilder;
    use crate::shape::{Shape, Sphere};
    use std::sync::atomic::AtomicUsize;

    /// Counts its samples and raises the cancel flag at sample `stop_at`.
    struct CancelAt<'a> {
        stop_at: usize,
        calls: AtomicUsize,
        cancel: &'a AtomicBool,
    }

    impl Integrator for CancelAt<'_> {
        fn li(&self, _: &Ray, _: &Scene, _: &mut Sampler, wl: &Wavelengths, _: &mut RadianceSample) -> crate::spectrum::Sampled {
            if self.calls.fetch_add(1, Ordering::Relaxed) + 1 == self.stop_at {
                self.cancel.store(true, Ordering::Relaxed);
            }
            wl.one()
        }
    }

    /// Splats each sample's random value (uniform in [0, 1000)) at a random pixel below the top
    /// row, and one unit at pixel 5 (top row).
    struct Scatter;

    impl Integrator for Scatter {
        fn li(&self, _: &Ray, _: &Scene, _: &mut Sampler, wl: &Wavelengths, _: &mut RadianceSample) -> crate::spectrum::Sampled {
            wl.grey(0.0)
        }
        fn splats(&self) -> bool {
            true
        }
        fn li_splat(&self, _: &Ray, _: &Scene, sampler: &mut Sampler, wl: &Wavelengths, _: &mut RadianceSample, splats: &mut Splats) -> crate::spectrum::Sampled {
            let [u, v] = sampler.next_2d();
            splats.add([u * 40.0, 1.0 + v * 23.0], wl, wl.grey(sampler.next_1d() * 1e3), 4);
            splats.add([5.5, 0.5], wl, wl.grey(1.0), 4);
            // Outside the film: dropped.
            splats.add([-1.0, 3.0], wl, wl.grey(1.0), 4);
            wl.grey(0.0)
        }
    }

    fn one_sphere_scene() -> Scene {
        let mut b = SceneBuilder::new();
        let m = b.add_material(Material { bsdf: Bsdf::Black, emission: None, two_sided: false, normal_map: None });
        b.add_shape(Shape::Sphere(Sphere { center: vec3(0.0, 0.0, 0.0), radius: 1.0 }), m);
        let frame = CameraFrame::look_at(vec3(0.0, 0.0, 5.0), vec3(0.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0)).unwrap();
        b.build(Camera { frame, projection: Projection::Orthographic { half_width: 1.0, half_height: 1.0 } })
    }

    /// Splats land at their pixel scaled by 1/spp (pixel 5 gets one unit from every sample of
    /// the image: 40·24 = 960 exactly), in the terms too, and the image is bit-identical for 1
    /// and 3 threads although splats from every tile land everywhere (batches applied in tile
    /// order; spp 2048 makes batches of two tiles). The random splats average 1000/2 per sample:
    /// over 3840 samples, spp 4 and 960 pixels the image mean is 1 + 500, with standard
    /// deviation 1000/√12·√3840/4/960 = 4.7; the bound 25 is 5 of them.
    #[test]
    fn splats_land_deterministically_whatever_the_threads() {
        let scene = one_sphere_scene();
        let run = |threads: usize, spp: u32| {
            let settings = RenderSettings { width: 40, height: 24, filter: Filter::Gaussian, spp, seed: 3, terms: true, clamp: None, spectral: false, response: Default::default(), sampler: Default::default() };
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| render(&scene, &Scatter, &settings, &|_, _| {}, &AtomicBool::new(false))).unwrap()
        };
        let (a, b) = (run(1, 2048), run(3, 2048));
        assert_eq!(a.beauty, b.beauty);
        let small = run(2, 4);
        assert_eq!(small.beauty[5].r, 960.0);
        let mean: f32 = small.beauty.iter().map(|c| c.r).sum::<f32>() / 960.0;
        assert!((mean - 501.0).abs() < 25.0, "{mean}");
        assert_eq!(small.terms.as_ref().unwrap()[4], small.beauty, "the indirect term holds the splats");
    }

    /// A noisy value per sample, depending on the ray (so that pixels differ).
    struct Noise;

    impl Integrator for Noise {
        fn li(&self, ray: &Ray, _: &Scene, sampler: &mut Sampler, wl: &Wavelengths, _: &mut RadianceSample) -> crate::spectrum::Sampled {
            wl.grey(sampler.next_1d() * (1.0 + ray.d.x.abs() * 3.0))
        }
    }

    /// Tiles rendered as films of their own (columns of a band, in two sample ranges) and
    /// assembled give the film of the whole image bit for bit, with a Gaussian filter whose
    /// border crosses the tiles; tiles that do not make a rectangle are refused.
    #[test]
    fn tile_films_assemble_into_the_whole_film() {
        let scene = one_sphere_scene();
        let settings = RenderSettings { width: 37, height: 29, filter: Filter::Gaussian, spp: 6, seed: 5, terms: false, clamp: None, spectral: false, response: Default::default(), sampler: Default::default() };
        let run = |film: &mut Film, samples: Range<u32>| {
            render_samples(film, &scene, &Noise, &settings, samples, &|_, _| {}, &AtomicBool::new(false)).unwrap();
        };
        let mut whole = film_for(&settings, &Noise, true).unwrap();
        run(&mut whole, 0..6);
        let part = |region: Window, samples: Range<u32>| {
            let mut f = film_for_region(&settings, &Noise, true, region).unwrap();
            run(&mut f, samples);
            f
        };
        let w = |x0, y0, x1, y1| Window { x0, y0, x1, y1 };
        let mut right = part(w(20, 10, 37, 29), 2..6);
        right.add_film(&part(w(20, 10, 37, 29), 0..2)).unwrap();
        let mut band = part(w(0, 10, 20, 29), 0..6);
        band.add_film(&right).unwrap();
        assert_eq!(band.region, w(0, 10, 37, 29));
        let mut top = part(w(0, 0, 37, 10), 0..6);
        let apart = top.clone().add_film(&part(w(0, 20, 37, 29), 0..6)).unwrap_err();
        assert!(apart.0.contains("side by side"), "{apart}");
        let other_samples = top.clone().add_film(&part(w(0, 10, 37, 29), 0..3)).unwrap_err();
        assert!(other_samples.0.contains("same samples"), "{other_samples}");
        top.add_film(&band).unwrap();
        assert!(top == whole, "the assembled tiles differ from the whole film");
        assert_eq!(develop(&top, RenderStats::default()).unwrap().beauty, develop(&whole, RenderStats::default()).unwrap().beauty);
    }

    /// A raised flag stops the render within eight samples (LANES), not at the end of the pixel
    /// or tile.
    #[test]
    fn cancel_stops_within_a_few_samples() {
        let mut b = SceneBuilder::new();
        let m = b.add_material(Material { bsdf: Bsdf::Black, emission: None, two_sided: false, normal_map: None });
        b.add_shape(Shape::Sphere(Sphere { center: vec3(0.0, 0.0, 0.0), radius: 1.0 }), m);
        let frame = CameraFrame::look_at(vec3(0.0, 0.0, 5.0), vec3(0.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0)).unwrap();
        let scene = b.build(Camera { frame, projection: Projection::Orthographic { half_width: 1.0, half_height: 1.0 } });
        let cancel = AtomicBool::new(false);
        let spp = 200;
        // Raised by the 70th sample of the 4th pixel.
        let integrator = CancelAt { stop_at: 3 * spp as usize + 70, calls: AtomicUsize::new(0), cancel: &cancel };
        let settings = RenderSettings { width: 32, height: 32, filter: Filter::Box, spp, seed: 0, terms: false, clamp: None, spectral: false, response: Default::default(), sampler: Default::default() };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let result = pool.install(|| render(&scene, &integrator, &settings, &|_, _| {}, &cancel));
        assert_eq!(result.unwrap_err(), RenderError::Cancelled);
        // The rest of its run of eight samples still runs; the look before the next run stops it.
        assert_eq!(integrator.calls.load(Ordering::Relaxed), (3 * spp as usize + 70).next_multiple_of(LANES));
    }
}
