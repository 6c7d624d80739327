//! Rendering from Python: the CLI's render, with the GIL released.
//!
//! The render settings come from the description with the call's overrides applied, as the CLI
//! applies its flags (`lumos_scene::build::render_config`), and the render is
//! `lumos_core::render::render` with the integrator the CLI picks: the image is the CLI's, bit
//! for bit. It runs on a worker thread while the calling thread, without the GIL, waits for it
//! and every [`POLL`] attaches to Python to run signal handlers (Ctrl-C raises
//! KeyboardInterrupt), look at the `cancel` event and report progress. Any of these stopping the
//! render raises the cancel flag, which the render loop checks per pixel, so it stops within a
//! pixel's samples on every thread; the exception is raised once the worker has returned.

use crate::errors::{catch_quietly, scene_error, RenderCancelled};
use crate::image::array_from_colors;
use crate::scene::NativeScene;
use lumos_core::integrator::AOV_NAMES;
use crate::partial::NativePartial;
use lumos_core::film::Window;
use lumos_core::sampler::SamplerKind;
use lumos_core::render::{develop, film_for, film_for_region, render_samples, RenderError, RenderOutput};
use lumos_scene::build::render_config;
use lumos_scene::desc::IntegratorDesc;
use lumos_scene::Overrides;
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// How often a waiting render looks at Python (signals, the cancel event, progress).
const POLL: Duration = Duration::from_millis(50);

/// Why a render stopped short: the CPU's render or the GPU's.
enum Stopped {
    Render(RenderError),
    Gpu(lumos_gpu::GpuError),
}

impl<E: Into<RenderError>> From<E> for Stopped {
    fn from(e: E) -> Stopped {
        Stopped::Render(e.into())
    }
}

/// The process's GPU device, created on first use (creating one compiles the shaders) and kept:
/// every later GPU render reuses it.
fn shared_gpu() -> Result<&'static lumos_gpu::Gpu, lumos_gpu::GpuError> {
    static GPU: std::sync::OnceLock<Result<lumos_gpu::Gpu, lumos_gpu::GpuError>> = std::sync::OnceLock::new();
    GPU.get_or_init(lumos_gpu::Gpu::new).as_ref().map_err(Clone::clone)
}

/// What `render_scene` returns: the image, its AOVs by name, the counters, the partial film.
type Rendered<'py> = (Bound<'py, PyAny>, Bound<'py, PyDict>, Bound<'py, PyDict>, Option<NativePartial>);

/// A non-negative integer argument, or a ValueError naming it.
fn unsigned(name: &str, value: Option<i64>, expected: &str) -> PyResult<Option<u64>> {
    value.map(|v| u64::try_from(v).map_err(|_| PyValueError::new_err(format!("{name}: expected {expected}, found {v}")))).transpose()
}

/// What the waiting thread does at each poll: run signal handlers, look at the cancel event,
/// report progress. An error stops the render and is raised.
fn poll(py: Python<'_>, cancel: Option<&Py<PyAny>>, progress: Option<&Py<PyAny>>, done: u64, total: u64) -> PyResult<()> {
    py.check_signals()?;
    if let Some(c) = cancel {
        if c.bind(py).call_method0("is_set")?.is_truthy()? {
            return Err(RenderCancelled::new_err("render cancelled"));
        }
    }
    if let Some(p) = progress {
        p.bind(py).call1((done, total))?;
    }
    Ok(())
}

/// Renders `scene` with its settings, `spp`, `integrator`, `seed` and `max_depth` replacing
/// the scene's as the CLI's flags do, on `threads` threads (None: all cores). Returns
/// (image, {aov: image}, stats, partial). `progress(done, total)` is called with pixel-sample
/// counts; `cancel` is an object with `is_set()` (a threading.Event) that stops the render;
/// `spectral` replaces the scene's `render.spectral`. `samples` = (start, end) renders only
/// those sample indices of every pixel, `region` = (x0, y0, x1, y1) only those pixels (a
/// tile); with either, `partial` is their partial film (else None). `sampler` ('sobol',
/// 'stratified' or 'independent') replaces the scene's `render.sampler`. `device`: 'cpu' (the
/// default) or 'gpu' (lumos_gpu: the first adapter wgpu finds, or `$LUMOS_GPU_ADAPTER`'s), which
/// renders whole images only (no `region` or `threads`; `samples` makes a partial film as on
/// the CPU) and refuses, with a ValueError naming it, what it does not render yet.
#[pyfunction]
#[pyo3(signature = (scene, spp = None, integrator = None, seed = None, max_depth = None, threads = None, aovs = Vec::new(), progress = None, cancel = None, spectral = None, samples = None, region = None, sampler = None, device = None))]
#[allow(clippy::too_many_arguments)]
pub fn render_scene<'py>(
    py: Python<'py>,
    scene: PyRef<'py, NativeScene>,
    spp: Option<i64>,
    integrator: Option<&str>,
    seed: Option<i64>,
    max_depth: Option<i64>,
    threads: Option<i64>,
    aovs: Vec<String>,
    progress: Option<Py<PyAny>>,
    cancel: Option<Py<PyAny>>,
    spectral: Option<bool>,
    samples: Option<(u32, u32)>,
    region: Option<(usize, usize, usize, usize)>,
    sampler: Option<&str>,
    device: Option<&str>,
) -> PyResult<Rendered<'py>> {
    let gpu = match device {
        None | Some("cpu") => false,
        Some("gpu") => true,
        Some(other) => return Err(PyValueError::new_err(format!("device: expected 'cpu' or 'gpu', found {other:?}"))),
    };
    if gpu {
        for (given, name) in [(region.is_some(), "region"), (threads.is_some(), "threads")] {
            if given {
                return Err(PyValueError::new_err(format!("{name}: not with device='gpu' (the GPU renders whole images on its own cores); render with device='cpu'")));
            }
        }
    }
    // The arguments, checked as the CLI checks its flags.
    let integrator_desc = match integrator {
        None => None,
        Some("local") => Some(IntegratorDesc::Local),
        Some("whitted") => Some(IntegratorDesc::Whitted),
        Some("path") => Some(IntegratorDesc::Path),
        Some("bdpt") => Some(IntegratorDesc::Bdpt),
        Some(other) => return Err(PyValueError::new_err(format!("integrator: expected 'local', 'whitted', 'path' or 'bdpt', found {other:?}"))),
    };
    let sampler = sampler
        .map(|name| SamplerKind::from_name(name).ok_or_else(|| PyValueError::new_err(format!("sampler: expected one of {}, found {name:?}", SamplerKind::NAMES.map(|n| format!("'{n}'")).join(", ")))))
        .transpose()?;
    for a in &aovs {
        if !AOV_NAMES.contains(&a.as_str()) {
            return Err(PyValueError::new_err(format!("aovs: unknown AOV {a:?}; expected any of {}", AOV_NAMES.join(", "))));
        }
    }
    let threads = match unsigned("threads", threads, "at least 1 thread")? {
        Some(0) => return Err(PyValueError::new_err("threads: expected at least 1 thread, found 0")),
        t => t.map(|t| t as usize),
    };
    let overrides = Overrides {
        spp: unsigned("spp", spp, "a number of samples per pixel >= 1")?,
        seed: unsigned("seed", seed, "a seed >= 0")?,
        max_depth,
        integrator: integrator_desc,
        spectral,
        sampler,
        ..Overrides::default()
    };
    let config = render_config(&scene.desc, &scene.base_dir, &overrides).map_err(|e| {
        // Overrides are named as the CLI names its flags (`--max-depth`); here they are arguments.
        match e.path.strip_prefix("--") {
            Some(flag) => PyValueError::new_err(format!("{}: {}", flag.replace('-', "_"), e.message)),
            None => scene_error(py, &e),
        }
    })?;
    // render_config checked the image alone; the per-term layers need more.
    if !aovs.is_empty() {
        config.check_memory(true, false).map_err(|e| scene_error(py, &e))?;
    }
    let pool = threads.map(|n| rayon::ThreadPoolBuilder::new().num_threads(n).build().map_err(|e| PyRuntimeError::new_err(format!("cannot start {n} worker threads: {e}")))).transpose()?;
    let integrator = lumos_scene::build::integrator(&config);
    let settings = config.settings(!aovs.is_empty());
    let range = match samples {
        Some((a, b)) if a >= b => return Err(PyValueError::new_err(format!("samples: expected (start, end) with start < end, found ({a}, {b})"))),
        Some((a, b)) => a..b,
        None => 0..settings.spp.max(1),
    };
    let region = match region {
        None => None,
        Some((x0, y0, x1, y1)) if x0 < x1 && y0 < y1 && x1 <= settings.width && y1 <= settings.height => Some(Window { x0, y0, x1, y1 }),
        Some(r) => return Err(PyValueError::new_err(format!("region: expected (x0, y0, x1, y1) with x0 < x1 <= {} and y0 < y1 <= {}, found {r:?}", settings.width, settings.height))),
    };
    if region.is_some() && integrator.splats() {
        return Err(PyValueError::new_err("region: bdpt's light tracing reaches every pixel; render the whole film (or another integrator) in tiles"));
    }
    // The GPU's integrator and its refusals, before anything renders.
    let gpu_integrator = if gpu {
        let unsupported = |e: lumos_gpu::GpuError| match e {
            lumos_gpu::GpuError::Unsupported(what) => PyValueError::new_err(format!("device='gpu': the GPU back end cannot render this yet: {what} (render it with device='cpu')")),
            other => PyRuntimeError::new_err(format!("device='gpu': {other}")),
        };
        let i = lumos_gpu::GpuIntegrator::of(&config).map_err(unsupported)?;
        lumos_gpu::check(&scene.loaded.scene, i, &settings).map_err(unsupported)?;
        Some((shared_gpu().map_err(|e| PyRuntimeError::new_err(format!("device='gpu': {e}")))?, i))
    } else {
        None
    };
    // An event already set stops the render before it starts (a short one could finish
    // before the first poll).
    poll(py, cancel.as_ref(), None, 0, 0)?;
    let render_id = lumos_scene::partial::render_id(&scene.scene_key, &config, None);
    let scene_label = scene.info_label();
    let total = (settings.width * settings.height) as u64 * u64::from(range.end - range.start);
    let native: &NativeScene = &scene;
    let scene = &native.loaded.scene;
    let cancel_flag = AtomicBool::new(false);
    let done = AtomicU64::new(0);

    // Render on a worker thread; wait here without the GIL, attaching to Python at each poll.
    let (result, stopped) = py.detach(|| {
        let (sender, receiver) = mpsc::channel();
        std::thread::scope(|s| {
            let (done, cancel_flag, settings, pool, integrator, gpu_integrator) = (&done, &cancel_flag, &settings, &pool, &integrator, &gpu_integrator);
            s.spawn(move || {
                let report = |d: u64, _: u64| {
                    done.fetch_max(d, Ordering::Relaxed);
                };
                let run = || -> Result<(RenderOutput, Option<lumos_core::film::Film>), Stopped> {
                    if let Some((gpu, i)) = gpu_integrator {
                        let mut film = lumos_gpu::film_for(settings).map_err(Stopped::Gpu)?;
                        let stats = gpu.render_into(&mut film, scene, *i, settings, range.clone(), &report, cancel_flag).map_err(Stopped::Gpu)?;
                        return Ok((develop(&film, stats)?, Some(film)));
                    }
                    let mut film = match region {
                        Some(r) => film_for_region(settings, integrator.as_ref(), false, r)?,
                        None => film_for(settings, integrator.as_ref(), false)?,
                    };
                    let stats = render_samples(&mut film, scene, integrator.as_ref(), settings, range.clone(), &report, cancel_flag)?;
                    Ok((develop(&film, stats)?, Some(film)))
                };
                let result = catch_quietly(|| match pool {
                    Some(pool) => pool.install(run),
                    None => run(),
                });
                // The receiver outlives this thread (the scope joins it first).
                let _ = sender.send(result);
            });
            let mut stopped: Option<PyErr> = None;
            let mut reported = u64::MAX;
            loop {
                match receiver.recv_timeout(POLL) {
                    Ok(result) => break (Some(result), stopped),
                    Err(mpsc::RecvTimeoutError::Disconnected) => break (None, stopped),
                    Err(mpsc::RecvTimeoutError::Timeout) if stopped.is_none() => {
                        let d = done.load(Ordering::Relaxed);
                        let report_progress = progress.as_ref().filter(|_| d != reported);
                        reported = d;
                        if let Err(e) = Python::attach(|py| poll(py, cancel.as_ref(), report_progress, d, total)) {
                            cancel_flag.store(true, Ordering::Relaxed);
                            stopped = Some(e);
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Timeout) => {}
                }
            }
        })
    });
    if let Some(e) = stopped {
        return Err(e);
    }
    let (out, film): (RenderOutput, Option<lumos_core::film::Film>) = match result {
        Some(Ok(Ok(out))) => out,
        Some(Ok(Err(Stopped::Render(e @ RenderError::Cancelled)))) => return Err(RenderCancelled::new_err(e.to_string())),
        Some(Ok(Err(Stopped::Gpu(e @ lumos_gpu::GpuError::Cancelled)))) => return Err(RenderCancelled::new_err(e.to_string())),
        Some(Ok(Err(Stopped::Render(e @ RenderError::OutOfMemory(_))))) => return Err(PyMemoryError::new_err(e.to_string())),
        Some(Ok(Err(Stopped::Gpu(e)))) => return Err(PyRuntimeError::new_err(format!("device='gpu': {e}"))),
        Some(Err(internal)) => return Err(internal),
        None => return Err(PyRuntimeError::new_err("render failed: the worker thread stopped without a result")),
    };
    if let Some(p) = &progress {
        p.bind(py).call1((total, total))?;
    }
    let image = array_from_colors(py, out.width, out.height, &out.beauty)?.into_any();
    let layers = PyDict::new(py);
    if let Some(terms) = &out.terms {
        for a in &aovs {
            let i = AOV_NAMES.iter().position(|t| t == a).expect("validated AOV name");
            layers.set_item(a, array_from_colors(py, out.width, out.height, &terms[i])?)?;
        }
    }
    let stats = PyDict::new(py);
    stats.set_item("seconds", out.stats.seconds)?;
    stats.set_item("samples", out.stats.samples)?;
    stats.set_item("rays", out.stats.rays)?;
    stats.set_item("nonfinite", out.stats.nonfinite)?;
    let partial = film.filter(|_| samples.is_some() || region.is_some()).map(|film| NativePartial { partial: lumos_scene::partial::Partial { film, render: render_id, scene: scene_label } });
    Ok((image, layers, stats, partial))
}
