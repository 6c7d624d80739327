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
//! stratified and independent samplers; the box filter. Anything else is refused by [`check`]
//! with what is missing, never rendered differently.
//!
//! The hierarchy is the CPU's own wide BVH ([`lumos_core::accel::Bvh`]), built over the
//! scene's primitives in full precision and walked by the shader with a sorted stack; the
//! sampler, the primitive tests and the shading are the CPU's formulas ported to WGSL
//! (src/common.wgsl, microfacet.wgsl, measured.wgsl, local.wgsl, whitted.wgsl, path.wgsl), so that `path` draws the CPU's numbers.

mod upload;

use lumos_core::film::Filter;
use lumos_core::integrator::AOV_NAMES;
use lumos_core::render::{RenderOutput, RenderSettings, RenderStats};
use lumos_core::scene::Scene;
use lumos_core::Color;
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

/// A device to render on.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    local: wgpu::ComputePipeline,
    whitted: wgpu::ComputePipeline,
    path: wgpu::ComputePipeline,
    samples_per_dispatch: u64,
}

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
        // A shader the driver rejects is an error of this build, reported with the compiler's
        // messages rather than through wgpu's panicking default handler.
        let pipeline = |name: &str, source: &str| -> Result<wgpu::ComputePipeline, GpuError> {
            let source = format!("{}\n{}\n{}\n{source}", include_str!("common.wgsl"), include_str!("microfacet.wgsl"), include_str!("measured.wgsl"));
            let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some(name), source: wgpu::ShaderSource::Wgsl(source.into()) });
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor { label: Some(name), layout: None, module: &module, entry_point: Some("main"), compilation_options: Default::default(), cache: None });
            match pollster::block_on(scope.pop()) {
                None => Ok(pipeline),
                Some(e) => {
                    let messages: Vec<String> = pollster::block_on(module.get_compilation_info()).messages.iter().map(|m| format!("{:?}: {}", m.location, m.message)).collect();
                    Err(GpuError::Device(format!("the {name} shader: {e}; {}", messages.join("; "))))
                }
            }
        };
        let local = pipeline("local", include_str!("local.wgsl"))?;
        let whitted = pipeline("whitted", include_str!("whitted.wgsl"))?;
        let path = pipeline("path", include_str!("path.wgsl"))?;
        Ok(Gpu { device, queue, info, local, whitted, path, samples_per_dispatch: SAMPLES_PER_DISPATCH })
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
        check(scene, integrator, settings)?;
        let start = Instant::now();
        let (width, height) = (settings.width, settings.height);
        let data = upload::SceneData::new(scene);
        // Per pixel the image, then with the AOVs the seven layers of AOV_NAMES.
        let layers = if settings.terms { 1 + AOV_NAMES.len() } else { 1 };
        let film_bytes = (width * height * 16 * layers) as u64;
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
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let buffers = data.buffers(&self.device);
        let (pipeline, max_depth, light_samples) = match integrator {
            GpuIntegrator::Local { light_samples } => (&self.local, None, light_samples),
            GpuIntegrator::Whitted { max_depth, light_samples } => (&self.whitted, Some(max_depth), light_samples),
            GpuIntegrator::Path { max_depth } => (&self.path, max_depth, 1),
        };
        let film = self.device.create_buffer(&wgpu::BufferDescriptor { label: Some("film"), size: film_bytes, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let readback = self.device.create_buffer(&wgpu::BufferDescriptor { label: Some("readback"), size: film_bytes, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let spp = settings.spp.max(1);
        let total = (width * height) as u64 * spp as u64;
        let layout = pipeline.get_bind_group_layout(0);
        // Bindings 0 to 8: the parameters, the scene's arrays 1 to 6, the film, the textures.
        let (scene_arrays, textures) = buffers.split_at(6);
        // Bands of rows, each in chunks of its sample indices (the film adds them up).
        let mut dispatches = Vec::new();
        for row in (0..height).step_by(ROWS_PER_DISPATCH) {
            let rows = ROWS_PER_DISPATCH.min(height - row);
            let chunk = (self.samples_per_dispatch / (rows * width) as u64).clamp(1, spp as u64) as u32;
            dispatches.extend((0..spp).step_by(chunk as usize).map(|first| (row, rows, first..(first + chunk).min(spp))));
        }
        let mut done = 0;
        for (row, rows, samples) in dispatches {
            if cancel.load(Ordering::Relaxed) {
                return Err(GpuError::Cancelled);
            }
            done += (rows * width) as u64 * (samples.end - samples.start) as u64;
            let params = upload::params(scene, &data, settings, max_depth, light_samples, row as u32, rows as u32, samples, 0);
            let params = upload::buffer(&self.device, "params", bytemuck::cast_slice(&params), wgpu::BufferUsages::UNIFORM);
            let entries: Vec<wgpu::BindGroupEntry> = std::iter::once(&params).chain(scene_arrays).chain([&film]).chain(textures).enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
            let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &layout, entries: &entries });
            let mut encoder = self.device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &group, &[]);
                pass.dispatch_workgroups(width.div_ceil(8) as u32, rows.div_ceil(8) as u32, 1);
            }
            self.queue.submit([encoder.finish()]);
            self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Device(e.to_string()))?;
            progress(done, total);
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(e.to_string()));
        }
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&film, 0, &readback, 0, film_bytes);
        self.queue.submit([encoder.finish()]);
        let slice = readback.slice(..);
        let (send, receive) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = send.send(r);
        });
        self.device.poll(wgpu::PollType::wait_indefinitely()).map_err(|e| GpuError::Device(e.to_string()))?;
        receive.recv().map_err(|e| GpuError::Device(e.to_string()))?.map_err(|e| GpuError::Device(e.to_string()))?;
        let pixels: Vec<[f32; 4]> = bytemuck::cast_slice(&slice.get_mapped_range().map_err(|e| GpuError::Device(e.to_string()))?).to_vec();
        readback.unmap();
        // Sums over each pixel's finite samples, their count in the first vec4's fourth channel
        // (the others were dropped, as the CPU drops them).
        let mean = |k: usize| pixels.chunks_exact(layers).map(move |p| Color::new(p[k][0], p[k][1], p[k][2]) / p[0][3].max(1.0));
        let beauty = mean(0).collect();
        let terms = settings.terms.then(|| (1..layers).map(|k| mean(k).collect()).collect());
        let samples: u64 = pixels.iter().step_by(layers).map(|p| p[3] as u64).sum();
        let nonfinite = total - samples;
        Ok(RenderOutput { width, height, beauty, terms, stats: RenderStats { samples, rays: 0, nonfinite, seconds: start.elapsed().as_secs_f64() } })
    }
}

/// The native APIs wgpu may use (not WebGPU in a browser, nor OpenGL: compute shaders of this
/// size need one of these).
const BACKENDS: wgpu::Backends = wgpu::Backends::VULKAN.union(wgpu::Backends::METAL).union(wgpu::Backends::DX12);

/// Whether the GPU renders `scene` with `integrator` and `settings` as the CPU would: `Err`
/// names the first thing it does not render yet.
pub fn check(scene: &Scene, integrator: GpuIntegrator, settings: &RenderSettings) -> Result<(), GpuError> {
    check_with(scene, integrator, settings, &|i| format!("material {i}"))
}

/// [`check`] of a loaded scene, naming a material it refuses by where the description has it
/// (`materials.paint`).
pub fn check_loaded(loaded: &lumos_scene::LoadedScene, integrator: GpuIntegrator, settings: &RenderSettings) -> Result<(), GpuError> {
    check_with(&loaded.scene, integrator, settings, &|i| loaded.material_paths.get(i).cloned().unwrap_or_else(|| format!("material {i}")))
}

fn check_with(scene: &Scene, integrator: GpuIntegrator, settings: &RenderSettings, material: &dyn Fn(usize) -> String) -> Result<(), GpuError> {
    let no = |what: &str| Err(GpuError::Unsupported(what.to_string()));
    if settings.spectral {
        return no("spectral mode");
    }
    if settings.filter != Filter::Box {
        return no("pixel filters other than `box`");
    }
    if let GpuIntegrator::Whitted { max_depth, .. } = integrator {
        if max_depth > WHITTED_MAX_DEPTH {
            return Err(GpuError::Unsupported(format!("`whitted` deeper than {WHITTED_MAX_DEPTH} bounces (max_depth {max_depth})")));
        }
    }
    upload::check_scene(scene, material).map_err(GpuError::Unsupported)
}
