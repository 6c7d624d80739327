//! lumos's GPU back end (issue #21): the scene built as for the CPU, uploaded as plain arrays,
//! and rendered by WGSL compute shaders through wgpu, on any Vulkan, Metal or DX12 device
//! (Mesa's lavapipe, a CPU implementation of Vulkan, in the tests).
//!
//! What renders here so far (docs/gpu.md has the table): `local` (the combined equation of the
//! lighting notes), `whitted` (shadows, perfect reflection and refraction) and `path`
//! (next-event estimation, MIS, Russian roulette); ambient, directional, point, spot,
//! photometric and area lights and environment maps; `diffuse`, `phong`, mirrors, glass, `pbr`,
//! conductors and measured BRDFs, with textures and normal maps; spheres, quads, discs and triangle meshes
//! (vertex normals and uvs); pinhole, thin-lens and orthographic cameras; the Sobol,
//! stratified and independent samplers; every pixel filter. Anything else is refused by [`check`]
//! with what is missing, never rendered differently.
//!
//! The hierarchy is the CPU's own wide BVH ([`lumos_core::accel::Bvh`]), built over the
//! scene's primitives in full precision and walked by the shader with a sorted stack; the
//! sampler, the primitive tests and the shading are the CPU's formulas ported to WGSL
//! (src/common.wgsl, microfacet.wgsl, measured.wgsl, local.wgsl, whitted.wgsl, path.wgsl), so that `path` draws the CPU's numbers.

mod upload;

use lumos_core::film::Film;
use lumos_core::render::{layer_count, RenderOutput, RenderSettings, RenderStats};
use lumos_core::scene::Scene;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Why the GPU cannot render a scene.
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
pub enum GpuError {
    /// No adapter (GPU or software Vulkan) was found.
    #[error("no GPU adapter found (wgpu found no Vulkan, Metal or DX12 device; on Linux without a GPU, install Mesa's lavapipe: apt-get install mesa-vulkan-drivers)")]
    NoAdapter,
    /// The adapter would not give a device.
    #[error("the GPU adapter {adapter} gave no device: {reason}")]
    NoDevice {
        /// The adapter's name.
        adapter: String,
        /// wgpu's message.
        reason: String,
    },
    /// The scene or settings use something the GPU back end does not render yet.
    #[error("the GPU back end cannot render this yet: {0} (render it with --device cpu)")]
    Unsupported(String),
    /// The device failed while rendering.
    #[error("the GPU failed: {0}")]
    Device(String),
    /// The cancel flag was raised.
    #[error("the render was cancelled")]
    Cancelled,
}

/// The integrators the GPU renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GpuIntegrator {
    /// `local`, with `light_samples` samples per area light per shading point.
    Local {
        /// As [`lumos_core::integrator::Local::light_samples`].
        light_samples: u32,
    },
    /// `whitted`, with at most `max_depth` reflection and refraction bounces and
    /// `light_samples` samples per area light per shading point.
    Whitted {
        /// As [`lumos_core::integrator::Whitted::max_depth`].
        max_depth: u32,
        /// As [`lumos_core::integrator::Whitted::light_samples`].
        light_samples: u32,
    },
    /// `path`, with at most `max_depth` scattering events (`None`: unbounded).
    Path {
        /// As [`lumos_core::integrator::Path::max_depth`].
        max_depth: Option<u32>,
    },
}

impl GpuIntegrator {
    /// The GPU integrator of a scene's render settings (its integrator, `max_depth`,
    /// `light_samples`), or what the GPU lacks for it.
    pub fn of(config: &lumos_scene::RenderConfig) -> Result<GpuIntegrator, GpuError> {
        use lumos_scene::desc::IntegratorDesc;
        match config.integrator {
            IntegratorDesc::Local => Ok(GpuIntegrator::Local { light_samples: config.light_samples }),
            IntegratorDesc::Whitted => Ok(GpuIntegrator::Whitted { max_depth: lumos_scene::build::whitted_max_depth(config), light_samples: config.light_samples }),
            IntegratorDesc::Path => Ok(GpuIntegrator::Path { max_depth: lumos_scene::build::path_max_depth(config) }),
            other => Err(GpuError::Unsupported(format!("the `{}` integrator", other.name()))),
        }
    }
}

/// How the GPU runs `path` (bench/profile.md has the measurements behind the default).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathKernel {
    /// One kernel: an invocation per pixel follows each of its samples' paths to its end
    /// (src/path.wgsl).
    Megakernel,
    /// Kernels over queues of paths, bounce by bounce: extend (closest hits), sort by material,
    /// shade, connect (shadow rays); the same image (src/wavefront.wgsl).
    Wavefront,
}

impl PathKernel {
    /// The kernel `$LUMOS_GPU_KERNEL` names (`megakernel` or `wavefront`), else the megakernel.
    pub fn from_env() -> Result<PathKernel, GpuError> {
        match std::env::var("LUMOS_GPU_KERNEL").as_deref() {
            Err(_) | Ok("") | Ok("megakernel") => Ok(PathKernel::Megakernel),
            Ok("wavefront") => Ok(PathKernel::Wavefront),
            Ok(other) => Err(GpuError::Unsupported(format!("LUMOS_GPU_KERNEL={other}: expected `megakernel` or `wavefront`"))),
        }
    }
}

/// A device to render on.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    local: wgpu::ComputePipeline,
    whitted: wgpu::ComputePipeline,
    path: wgpu::ComputePipeline,
    /// The wavefront's pipelines, compiled on first use.
    wavefront: std::sync::OnceLock<Result<Wavefront, GpuError>>,
    path_kernel: PathKernel,
    samples_per_dispatch: u64,
}

/// The kernels of the wavefront `path` (src/wavefront.wgsl): those of a bounce in the order
/// [`BOUNCE_STAGES`] runs them, and their bind group's layout (all eleven bindings).
struct Wavefront {
    layout: wgpu::BindGroupLayout,
    generate: wgpu::ComputePipeline,
    bounce: Vec<wgpu::ComputePipeline>,
    accumulate: wgpu::ComputePipeline,
}

/// The wavefront's kernels of one bounce, in order, and whether each is one invocation.
const BOUNCE_STAGES: [(&str, bool); 6] = [("extend", false), ("sort_setup", true), ("sort", false), ("shade", false), ("connect_shadows", false), ("next", true)];
/// Words of state per path of the wavefront (wavefront.wgsl's `WAVE_WORDS`).
const WAVE_WORDS: u64 = 59;
/// Words of the wavefront's counters (wavefront.wgsl: `C_QUEUED` … `C_PLACES` + 8).
const COUNTERS: u64 = 20;
/// The most paths the wavefront keeps in flight (its state: 236 bytes each).
const WAVE_PATHS: u64 = 1 << 20;
/// Bounces the wavefront runs between looks at whether any path is left (unbounded depth).
const WAVE_BOUNCES_PER_CHECK: u32 = 8;

/// The deepest `whitted` tree the shader's stack of pending branches holds (whitted.wgsl's
/// `STACK` − 1).
pub const WHITTED_MAX_DEPTH: u32 = 31;

/// Rows rendered per dispatch, and at most about this many samples (a band's pixels times the
/// sample indices it takes at once): short enough that no dispatch runs long on a slow device
/// (a driver may reset one that takes seconds) and that progress and cancel come often.
const ROWS_PER_DISPATCH: usize = 32;
/// The default of [`Gpu::set_samples_per_dispatch`].
pub const SAMPLES_PER_DISPATCH: u64 = 1 << 22;

impl Gpu {
    /// The first adapter wgpu offers (a discrete GPU before an integrated one before a software
    /// one), or the one whose name contains `$LUMOS_GPU_ADAPTER`.
    pub fn new() -> Result<Gpu, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = BACKENDS;
        let instance = wgpu::Instance::new(desc);
        let mut adapters = pollster::block_on(instance.enumerate_adapters(BACKENDS));
        if let Ok(name) = std::env::var("LUMOS_GPU_ADAPTER") {
            adapters.retain(|a| a.get_info().name.contains(&name));
        }
        adapters.sort_by_key(|a| match a.get_info().device_type {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Cpu => 3,
            wgpu::DeviceType::Other => 4,
        });
        let adapter = adapters.into_iter().next().ok_or(GpuError::NoAdapter)?;
        let info = adapter.get_info();
        // All the adapter allows: a big scene's buffers need more than WebGPU's default limits.
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor { label: Some("lumos"), required_limits: adapter.limits(), ..Default::default() }))
            .map_err(|e| GpuError::NoDevice { adapter: info.name.clone(), reason: e.to_string() })?;
        let pipeline = |name: &str, source: &str| Ok(compile(&device, name, source, None, &["main"])?.remove(0));
        let local = pipeline("local", include_str!("local.wgsl"))?;
        let whitted = pipeline("whitted", include_str!("whitted.wgsl"))?;
        let path = pipeline("path", include_str!("path.wgsl"))?;
        Ok(Gpu { device, queue, info, local, whitted, path, wavefront: Default::default(), path_kernel: PathKernel::from_env()?, samples_per_dispatch: SAMPLES_PER_DISPATCH })
    }

    /// Runs `path` with `kernel` from now on (the default: `$LUMOS_GPU_KERNEL`, else the
    /// megakernel). The image does not depend on it beyond float rounding.
    pub fn set_path_kernel(&mut self, kernel: PathKernel) {
        self.path_kernel = kernel;
    }

    /// The kernel `path` runs with.
    pub fn path_kernel(&self) -> PathKernel {
        self.path_kernel
    }

    /// The wavefront's pipelines, compiled on first use (or why the device cannot run them: it
    /// needs ten storage buffers in one shader).
    fn wavefront(&self) -> Result<&Wavefront, GpuError> {
        self.wavefront
            .get_or_init(|| {
                let storage = |binding: u32, read_only: bool| wgpu::BindGroupLayoutEntry { binding, visibility: wgpu::ShaderStages::COMPUTE, ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only }, has_dynamic_offset: false, min_binding_size: None }, count: None };
                let mut entries = vec![wgpu::BindGroupLayoutEntry { binding: 0, visibility: wgpu::ShaderStages::COMPUTE, ty: wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Uniform, has_dynamic_offset: false, min_binding_size: None }, count: None }];
                entries.extend((1..=10).map(|b| storage(b, !matches!(b, 7 | 9 | 10))));
                if self.device.limits().max_storage_buffers_per_shader_stage < 10 {
                    return Err(GpuError::Unsupported(format!("the wavefront kernel on {}: it allows {} storage buffers per shader, the wavefront needs 10", self.info.name, self.device.limits().max_storage_buffers_per_shader_stage)));
                }
                let layout = self.device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("wavefront"), entries: &entries });
                let source = format!("{}\n{}", include_str!("path.wgsl"), include_str!("wavefront.wgsl"));
                let stages: Vec<&str> = std::iter::once("generate").chain(BOUNCE_STAGES.map(|(name, _)| name)).chain(["accumulate"]).collect();
                let mut bounce = compile(&self.device, "wavefront", &source, Some(&layout), &stages)?;
                let accumulate = bounce.pop().expect("one pipeline per stage");
                let generate = bounce.remove(0);
                Ok(Wavefront { layout, generate, bounce, accumulate })
            })
            .as_ref()
            .map_err(Clone::clone)
    }

    /// About how many samples one dispatch takes ([`SAMPLES_PER_DISPATCH`] by default; at least
    /// a band's pixels once): fewer for a slow device whose driver resets long dispatches, or for
    /// progress and cancel more often. The image does not depend on it beyond float rounding.
    pub fn set_samples_per_dispatch(&mut self, samples: u64) {
        self.samples_per_dispatch = samples.max(1);
    }

    /// The device's name and driver, for messages and reports.
    pub fn name(&self) -> String {
        format!("{} ({:?}, {})", self.info.name, self.info.backend, self.info.driver_info)
    }

    /// Renders `scene` with `integrator`; refuses (with [`GpuError::Unsupported`]) what
    /// [`check`] refuses.
    pub fn render(&self, scene: &Scene, integrator: GpuIntegrator, settings: &RenderSettings) -> Result<RenderOutput, GpuError> {
        self.render_with(scene, integrator, settings, &|_, _| {}, &AtomicBool::new(false))
    }

    /// [`Gpu::render`], calling `progress(samples done, total)` after each band of rows the
    /// device finishes, and stopping with [`GpuError::Cancelled`] at the first band boundary
    /// after `cancel` is raised.
    pub fn render_with(&self, scene: &Scene, integrator: GpuIntegrator, settings: &RenderSettings, progress: &dyn Fn(u64, u64), cancel: &AtomicBool) -> Result<RenderOutput, GpuError> {
        let mut film = film_for(settings)?;
        let stats = self.render_into(&mut film, scene, integrator, settings, 0..settings.spp.max(1), progress, cancel)?;
        lumos_core::render::develop(&film, stats).map_err(|e| GpuError::Device(e.to_string()))
    }

    /// Adds the sample indices `samples` of every pixel to `film`, as
    /// [`lumos_core::render::render_samples`] adds them on the CPU: a film of the whole image
    /// made by [`film_for`] for these settings (or a partial film of the same render), without
    /// variance sums, not holding any of `samples` yet. The device accumulates in the film's
    /// own fixed point, each sample rounded once, so the film is the same bit for bit however a
    /// render's samples are split into calls (passes, a render resumed). `progress(done, total)`
    /// counts this call's pixel samples; `cancel` stops it at the next band boundary, the film
    /// unchanged.
    #[allow(clippy::too_many_arguments)]
    pub fn render_into(&self, film: &mut Film, scene: &Scene, integrator: GpuIntegrator, settings: &RenderSettings, samples: Range<u32>, progress: &dyn Fn(u64, u64), cancel: &AtomicBool) -> Result<RenderStats, GpuError> {
        self.upload(scene, integrator, settings)?.render_into(film, samples, progress, cancel)
    }

    /// `scene` checked ([`check`]) and uploaded for renders with `integrator` and `settings`:
    /// [`Uploaded::render_into`] then renders ranges of its samples without uploading it again
    /// (a long render's passes).
    pub fn upload<'a>(&'a self, scene: &'a Scene, integrator: GpuIntegrator, settings: &RenderSettings) -> Result<Uploaded<'a>, GpuError> {
        check(scene, integrator, settings)?;
        let data = upload::SceneData::new(scene, settings.filter);
        let layers = layer_count(settings.terms);
        let film_bytes = (settings.width * settings.height * 4 * film_words(layers)) as u64;
        // A buffer past the device's limits would fail in the driver: refused before upload.
        let limits = self.device.limits();
        let largest = data.largest_buffer().max(film_bytes);
        if largest > limits.max_storage_buffer_binding_size.min(limits.max_buffer_size) {
            return Err(GpuError::Unsupported(format!(
                "a scene this large on this device: {} MB in one buffer, where {} allows {} MB",
                largest >> 20,
                self.info.name,
                limits.max_storage_buffer_binding_size.min(limits.max_buffer_size) >> 20
            )));
        }
        let buffers = data.buffers(&self.device);
        Ok(Uploaded { gpu: self, scene, integrator, settings: settings.clone(), data, buffers })
    }
}

/// Words per pixel of the device's film (common.wgsl's `film`): the count of finite samples,
/// Σw (two words), then two words per channel of each of `layers` layers.
fn film_words(layers: usize) -> usize {
    3 + 6 * layers
}

/// A scene uploaded to a device for renders with one integrator and settings ([`Gpu::upload`]).
pub struct Uploaded<'a> {
    gpu: &'a Gpu,
    scene: &'a Scene,
    integrator: GpuIntegrator,
    settings: RenderSettings,
    data: upload::SceneData,
    buffers: Vec<wgpu::Buffer>,
}

impl<'a> Uploaded<'a> {
    /// The device it is uploaded to.
    pub fn gpu(&self) -> &'a Gpu {
        self.gpu
    }

    /// [`Gpu::render_into`] of the uploaded scene.
    pub fn render_into(&self, film: &mut Film, samples: Range<u32>, progress: &dyn Fn(u64, u64), cancel: &AtomicBool) -> Result<RenderStats, GpuError> {
        let Uploaded { gpu, scene, integrator, ref settings, ref data, ref buffers } = *self;
        let start = Instant::now();
        let (width, height) = (settings.width, settings.height);
        let spp = settings.spp.max(1);
        let layers = layer_count(settings.terms);
        assert!((film.width, film.height, film.filter, film.layers(), film.spp) == (width, height, settings.filter, layers, spp), "the film was made for other settings");
        if !film.is_full() {
            return Err(GpuError::Unsupported(format!("a film of the pixels {} only (the GPU renders whole images)", film.region)));
        }
        if film.has_variance() {
            return Err(GpuError::Unsupported("a film with variance sums (the GPU does not compute them: drop them first)".into()));
        }
        if let Some(r) = film.samples.ranges().iter().find(|r| r.start < samples.end && samples.start < r.end) {
            panic!("the film holds samples {r:?} already");
        }
        let stride = film_words(layers);
        let film_bytes = (width * height * 4 * stride) as u64;
        let limits = gpu.device.limits();
        let (pipeline, max_depth, light_samples) = match integrator {
            GpuIntegrator::Local { light_samples } => (&gpu.local, None, light_samples),
            GpuIntegrator::Whitted { max_depth, light_samples } => (&gpu.whitted, Some(max_depth), light_samples),
            GpuIntegrator::Path { max_depth } => (&gpu.path, max_depth, 1),
        };
        let count = samples.end.saturating_sub(samples.start);
        let total = (width * height) as u64 * count as u64;
        // The wavefront's kernels, for `path` when asked; its paths in flight bound a dispatch.
        let wavefront = match integrator {
            GpuIntegrator::Path { .. } if gpu.path_kernel == PathKernel::Wavefront => Some(gpu.wavefront()?),
            _ => None,
        };
        let per_dispatch = if wavefront.is_some() { gpu.samples_per_dispatch.min(WAVE_PATHS) } else { gpu.samples_per_dispatch };
        // Bands of rows, each in chunks of its sample indices (the film adds them up).
        let mut dispatches = Vec::new();
        for row in (0..height).step_by(ROWS_PER_DISPATCH) {
            let rows = ROWS_PER_DISPATCH.min(height - row);
            let chunk = (per_dispatch / (rows * width) as u64).clamp(1, count.max(1) as u64) as u32;
            dispatches.extend(samples.clone().step_by(chunk as usize).map(|first| (row, rows, first..(first + chunk).min(samples.end))));
        }
        // The wavefront's state, for the largest dispatch's paths (0: none).
        let capacity = match wavefront {
            Some(_) => dispatches.iter().map(|(_, rows, samples)| (rows * width) as u64 * (samples.end - samples.start) as u64).max().unwrap_or(0),
            None => 0,
        };
        if capacity * WAVE_WORDS * 4 > limits.max_storage_buffer_binding_size.min(limits.max_buffer_size) {
            return Err(GpuError::Unsupported(format!("the wavefront kernel for an image {width} pixels wide on {}: its state exceeds the device's largest buffer", gpu.info.name)));
        }
        let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let device_film = gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some("film"), size: film_bytes, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let wave = wavefront.map(|_| {
            let state = gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some("wavefront"), size: capacity * WAVE_WORDS * 4, usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false });
            let counters = gpu.device.create_buffer(&wgpu::BufferDescriptor { label: Some("wavefront counters"), size: 4 * COUNTERS, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
            (state, counters)
        });
        // Bindings 0 to 8: the parameters, the scene's arrays 1 to 6, the film, the textures;
        // the wavefront's 9 and 10: its paths' state, its counters.
        let (scene_arrays, textures) = buffers.split_at(6);
        let layout = match wavefront {
            Some(w) => w.layout.clone(),
            None => pipeline.get_bind_group_layout(0),
        };
        let mut done = 0;
        for (row, rows, samples) in dispatches {
            if cancel.load(Ordering::Relaxed) {
                return Err(GpuError::Cancelled);
            }
            let paths = (rows * width) as u32 * (samples.end - samples.start);
            done += paths as u64;
            let params = upload::params(scene, data, settings, max_depth, light_samples, row as u32, rows as u32, samples, capacity as u32);
            let params = upload::buffer(&gpu.device, "params", bytemuck::cast_slice(&params), wgpu::BufferUsages::UNIFORM);
            let wave_buffers = wave.iter().flat_map(|(state, counters)| [state, counters]);
            let entries: Vec<wgpu::BindGroupEntry> = std::iter::once(&params).chain(scene_arrays).chain([&device_film]).chain(textures).chain(wave_buffers).enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
            let group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &layout, entries: &entries });
            match (wavefront, &wave) {
                (Some(w), Some((_, counters))) => gpu.run_wavefront(w, &group, counters, paths, (rows * width) as u32, max_depth)?,
                _ => {
                    let mut encoder = gpu.device.create_command_encoder(&Default::default());
                    {
                        let mut pass = encoder.begin_compute_pass(&Default::default());
                        pass.set_pipeline(pipeline);
                        pass.set_bind_group(0, &group, &[]);
                        pass.dispatch_workgroups(width.div_ceil(8) as u32, rows.div_ceil(8) as u32, 1);
                    }
                    gpu.queue.submit([encoder.finish()]);
                    gpu.wait()?;
                }
            }
            progress(done, total);
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(e.to_string()));
        }
        let words: Vec<u32> = bytemuck::cast_slice(&gpu.read_back(&device_film, film_bytes)?).to_vec();
        let wide = |lo: u32, hi: u32| ((u64::from(hi) << 32) | u64::from(lo)) as i64;
        let mut sums = vec![[0i64; 3]; layers];
        let mut finite = 0u64;
        for (i, p) in words.chunks_exact(stride).enumerate() {
            finite += u64::from(p[0]);
            for (k, s) in sums.iter_mut().enumerate() {
                let c = &p[3 + 6 * k..9 + 6 * k];
                *s = [wide(c[0], c[1]), wide(c[2], c[3]), wide(c[4], c[5])];
            }
            film.add_sums(i, wide(p[1], p[2]), &sums);
        }
        film.samples.insert(samples).expect("checked above");
        Ok(RenderStats { samples: finite, rays: 0, nonfinite: total - finite, seconds: start.elapsed().as_secs_f64() })
    }
}

/// An empty film for renders of `settings` on the GPU: the whole image, no variance sums, no
/// splats ([`Gpu::render_into`]).
pub fn film_for(settings: &RenderSettings) -> Result<Film, GpuError> {
    let layers = layer_count(settings.terms);
    Film::new(settings.width, settings.height, settings.filter, layers, settings.spp.max(1), false, false).map_err(|e| GpuError::Device(e.to_string()))
}

impl Gpu {
    /// Waits for the work submitted so far.
    fn wait(&self) -> Result<(), GpuError> {
        self.device.poll(wgpu::PollType::wait_indefinitely()).map(drop).map_err(|e| GpuError::Device(e.to_string()))
    }

    /// The first `bytes` of `buffer` (made with COPY_SRC), once the work submitted so far is done.
    fn read_back(&self, buffer: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>, GpuError> {
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor { label: Some("readback"), size: bytes, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &readback, 0, bytes);
        self.queue.submit([encoder.finish()]);
        let slice = readback.slice(..);
        let (send, receive) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = send.send(r);
        });
        self.wait()?;
        receive.recv().map_err(|e| GpuError::Device(e.to_string()))?.map_err(|e| GpuError::Device(e.to_string()))?;
        let data = slice.get_mapped_range().map_err(|e| GpuError::Device(e.to_string()))?.to_vec();
        readback.unmap();
        Ok(data)
    }

    /// One dispatch of the wavefront `path` (wavefront.wgsl): its `paths` generated, bounced
    /// until none is left (or `max_depth` is reached; a look at the queue every
    /// [`WAVE_BOUNCES_PER_CHECK`] bounces), then its `pixels` accumulated.
    fn run_wavefront(&self, w: &Wavefront, group: &wgpu::BindGroup, counters: &wgpu::Buffer, paths: u32, pixels: u32, max_depth: Option<u32>) -> Result<(), GpuError> {
        let mut init = [0u32; COUNTERS as usize];
        init[0] = paths;
        self.queue.write_buffer(counters, 0, bytemuck::cast_slice(&init));
        // Extends left: one per bounce up to max_depth (a path at max_depth still sees its hit's
        // emission).
        let mut left = max_depth.map_or(u32::MAX, |d| d.saturating_add(1));
        let mut first = true;
        while left > 0 {
            let bounces = left.min(WAVE_BOUNCES_PER_CHECK);
            left -= bounces;
            let mut encoder = self.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_bind_group(0, group, &[]);
                if first {
                    pass.set_pipeline(&w.generate);
                    pass.dispatch_workgroups(paths.div_ceil(64), 1, 1);
                }
                for _ in 0..bounces {
                    for (stage, (_, single)) in w.bounce.iter().zip(BOUNCE_STAGES) {
                        pass.set_pipeline(stage);
                        pass.dispatch_workgroups(if single { 1 } else { paths.div_ceil(64) }, 1, 1);
                    }
                }
            }
            self.queue.submit([encoder.finish()]);
            first = false;
            if left > 0 && bytemuck::cast_slice::<u8, u32>(&self.read_back(counters, 4)?)[0] == 0 {
                break;
            }
        }
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_bind_group(0, group, &[]);
            pass.set_pipeline(&w.accumulate);
            pass.dispatch_workgroups(pixels.div_ceil(64), 1, 1);
        }
        self.queue.submit([encoder.finish()]);
        self.wait()
    }
}

/// The pipelines of `entry_points` in the shader `source` (common.wgsl, microfacet.wgsl and
/// measured.wgsl put in front of it), with bind group `layout` (None: each its own, from what it
/// uses). A shader the driver rejects is an error of this build, reported with the compiler's
/// messages rather than through wgpu's panicking default handler.
fn compile(device: &wgpu::Device, name: &str, source: &str, layout: Option<&wgpu::BindGroupLayout>, entry_points: &[&str]) -> Result<Vec<wgpu::ComputePipeline>, GpuError> {
    let source = format!("{}\n{}\n{}\n{source}", include_str!("common.wgsl"), include_str!("microfacet.wgsl"), include_str!("measured.wgsl"));
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(name), source: wgpu::ShaderSource::Wgsl(source.into()) });
    let pipeline_layout = layout.map(|l| device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: Some(name), bind_group_layouts: &[Some(l)], immediate_size: 0 }));
    let pipelines = entry_points
        .iter()
        .map(|entry| device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor { label: Some(entry), layout: pipeline_layout.as_ref(), module: &module, entry_point: Some(entry), compilation_options: Default::default(), cache: None }))
        .collect();
    match pollster::block_on(scope.pop()) {
        None => Ok(pipelines),
        Some(e) => {
            let messages: Vec<String> = pollster::block_on(module.get_compilation_info()).messages.iter().map(|m| format!("{:?}: {}", m.location, m.message)).collect();
            Err(GpuError::Device(format!("the {name} shader: {e}; {}", messages.join("; "))))
        }
    }
}

/// The native APIs wgpu may use (not WebGPU in a browser, nor OpenGL: compute shaders of this
/// size need one of these).
const BACKENDS: wgpu::Backends = wgpu::Backends::VULKAN.union(wgpu::Backends::METAL).union(wgpu::Backends::DX12);

/// Whether the GPU renders `scene` with `integrator` and `settings` as the CPU would: `Err`
/// names the first thing it does not render yet.
pub fn check(scene: &Scene, integrator: GpuIntegrator, settings: &RenderSettings) -> Result<(), GpuError> {
    let no = |what: &str| Err(GpuError::Unsupported(what.to_string()));
    if settings.spectral {
        return no("spectral mode");
    }
    if let GpuIntegrator::Whitted { max_depth, .. } = integrator {
        if max_depth > WHITTED_MAX_DEPTH {
            return Err(GpuError::Unsupported(format!("`whitted` deeper than {WHITTED_MAX_DEPTH} bounces (max_depth {max_depth})")));
        }
    }
    upload::check_scene(scene).map_err(GpuError::Unsupported)
}
