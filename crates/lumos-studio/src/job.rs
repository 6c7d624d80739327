//! Progressive renders: one at a time, on its own thread, publishing each pass to the page.
//!
//! A render of N samples per pixel adds its samples to one film in passes ending at 1, 4, 16, …
//! samples and then N (`lumos_core::render::render_samples`): the image after a pass is the
//! first samples of the N-spp render, spread over every pixel, no sample is rendered twice, and
//! since the film's sums are exact the last pass *is* `lumos render` of the same scene at N spp,
//! bit for bit. Within a pass, progress events (no image) come every half second with the ETA.
//! Starting another render, or editing the scene, cancels the running one at its next tile.

use lumos_core::render::{develop, film_for, render_samples, RenderError};
use lumos_core::Color;
use lumos_scene::desc::IntegratorDesc;
use lumos_scene::image_io::{png_bytes, Display, Image};
use lumos_scene::LoadedScene;
use serde_json::{json, Value};
use crate::{lock, read};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// The latest image a render produced.
#[derive(Clone)]
pub struct Frame {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Linear RGB, top row first.
    pub pixels: Vec<Color>,
    /// Its samples per pixel.
    pub spp: u32,
}

impl Frame {
    /// As an image for the writers of lumos-scene.
    pub fn image(&self) -> Image {
        Image { width: self.width, height: self.height, data: self.pixels.iter().flat_map(|c| c.to_array()).collect() }
    }
}

/// What a render was asked for.
pub struct Request {
    /// The integrator (the scene's when `None`).
    pub integrator: Option<IntegratorDesc>,
    /// Samples per pixel of the final pass.
    pub spp: u32,
    /// Spectral mode (the scene's when `None`).
    pub spectral: Option<bool>,
}

/// The running render and what renders publish.
pub struct Jobs {
    next: AtomicU64,
    running: Mutex<Option<Running>>,
    /// The latest event, for every page listening (Server-Sent Events).
    pub events: watch::Sender<Value>,
    /// The latest finished pass.
    pub latest: Mutex<Option<Frame>>,
}

struct Running {
    id: u64,
    cancel: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<()>,
}

/// The sample counts at which passes end: 1, 4, 16, … below `target`, then `target`.
pub fn schedule(target: u32) -> Vec<u32> {
    let mut passes = Vec::new();
    let mut n = 1u32;
    while n < target {
        passes.push(n);
        n = n.saturating_mul(4);
    }
    passes.push(target.max(1));
    passes
}

impl Default for Jobs {
    fn default() -> Self {
        Jobs { next: AtomicU64::new(1), running: Mutex::new(None), events: watch::channel(json!({"job": 0, "idle": true})).0, latest: Mutex::new(None) }
    }
}

impl Jobs {
    /// Stops the running render, if any, and waits for its thread (a tile's time at most).
    /// Returns whether one was running.
    pub fn stop(&self) -> bool {
        let running = lock(&self.running).take();
        match running {
            Some(r) => {
                r.cancel.store(true, Ordering::Relaxed);
                let _ = r.thread.join();
                self.events.send_replace(json!({"job": r.id, "stopped": true, "done": true}));
                true
            }
            None => false,
        }
    }

    /// Starts a render of the scene in `scene` (read-locked during each pass), stopping any
    /// other. Returns the job's id.
    pub fn start(self: &Arc<Self>, scene: Arc<RwLock<crate::session::Session>>, request: Request) -> u64 {
        self.stop();
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        let cancel = Arc::new(AtomicBool::new(false));
        let jobs = Arc::clone(self);
        let flag = Arc::clone(&cancel);
        let thread = std::thread::spawn(move || jobs.run(id, &scene, &request, &flag));
        *lock(&self.running) = Some(Running { id, cancel, thread });
        id
    }

    fn run(&self, id: u64, scene: &RwLock<crate::session::Session>, request: &Request, cancel: &AtomicBool) {
        let start = Instant::now();
        let passes = schedule(request.spp);
        let total = u64::from(*passes.last().expect("a pass"));
        let mut done_before = 0u64;
        // The film of the whole render, made at the first pass (an edit stops the render first,
        // so the scene's settings hold for all its passes).
        let mut film = None;
        for &pass in &passes {
            let session = read(scene);
            let loaded: &LoadedScene = &session.loaded;
            let mut config = loaded.config.clone();
            if let Some(i) = request.integrator {
                config.integrator = i;
            }
            if let Some(spectral) = request.spectral {
                config.spectral = spectral;
            }
            config.spp = request.spp.max(1);
            let pixels = (config.width * config.height) as u64;
            let integrator = lumos_scene::build::integrator(&config);
            let settings = config.settings(false);
            let last_event = Mutex::new(Instant::now());
            let progress = |done: u64, _total: u64| {
                let mut last = lock(&last_event);
                if last.elapsed() < Duration::from_millis(500) {
                    return;
                }
                *last = Instant::now();
                let seconds = start.elapsed().as_secs_f64();
                let samples = done_before * pixels + done;
                let rate = samples as f64 / seconds.max(1e-6);
                let eta = (total * pixels).saturating_sub(samples) as f64 / rate.max(1e-6);
                self.events.send_replace(json!({"job": id, "spp": null, "pass": pass, "target": request.spp, "seconds": seconds, "samples_per_second": rate, "eta": eta, "done": false, "progress": samples as f64 / (total * pixels) as f64}));
            };
            let fail = |e: String| {
                self.events.send_replace(json!({"job": id, "error": e, "done": true}));
            };
            let film = match &mut film {
                Some(f) => f,
                None => match film_for(&settings, integrator.as_ref(), false) {
                    Ok(f) => film.insert(f),
                    Err(e) => return fail(e.to_string()),
                },
            };
            let out = match render_samples(film, &loaded.scene, integrator.as_ref(), &settings, done_before as u32..pass, &progress, cancel).and_then(|stats| Ok(develop(film, stats)?)) {
                Ok(out) => out,
                Err(RenderError::Cancelled) => return,
                Err(e) => return fail(e.to_string()),
            };
            drop(session);
            done_before = u64::from(pass);
            let frame = Frame { width: out.width, height: out.height, pixels: out.beauty, spp: pass };
            let image = match png_bytes(&frame.image(), Display { exposure: 0.0, tonemap: config.tonemap }) {
                Ok(bytes) => format!("data:image/png;base64,{}", base64_encode(&bytes)),
                Err(e) => return fail(e.to_string()),
            };
            *lock(&self.latest) = Some(frame);
            let seconds = start.elapsed().as_secs_f64();
            let rate = (done_before * pixels) as f64 / seconds.max(1e-6);
            let eta = ((total - done_before) * pixels) as f64 / rate.max(1e-6);
            let finished = pass == *passes.last().expect("a pass");
            self.events.send_replace(json!({"job": id, "spp": pass, "target": request.spp, "seconds": seconds, "samples_per_second": rate, "eta": eta, "done": finished, "progress": done_before as f64 / total as f64, "image": image}));
        }
        // Finished: no longer running (unless another start replaced it meanwhile).
        let mut running = lock(&self.running);
        if running.as_ref().is_some_and(|r| r.id == id) {
            *running = None;
        }
    }
}

fn base64_encode(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

#[cfg(test)]
mod tests {
    use super::schedule;

    #[test]
    fn passes_grow_fourfold_and_end_at_the_target() {
        assert_eq!(schedule(1), vec![1]);
        assert_eq!(schedule(64), vec![1, 4, 16, 64]);
        assert_eq!(schedule(100), vec![1, 4, 16, 64, 100]);
        assert_eq!(schedule(0), vec![1]);
        // Passes add samples to one film: the last adds three quarters of them at a power of 4.
        let s = schedule(1024);
        assert_eq!(s[s.len() - 2], 256, "{s:?}");
    }
}
