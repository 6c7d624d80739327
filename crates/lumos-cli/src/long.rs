//! Long renders: the pass loop behind `lumos render` (time and noise budgets, checkpoints,
//! Ctrl-C) and the sample ranges it works through (docs/long-renders.md).
//!
//! A render is a list of sample ranges; it takes them in passes of whole sample indices (every
//! pixel gets sample i before the pass ends), sized to last about a second, at most four times the
//! last pass. Between passes it looks at the budgets, the checkpoint clock and the stop flag
//! that Ctrl-C raises. Since the film's sums are exact, the passes give the image of one
//! uninterrupted render bit for bit.

use lumos_core::film::Film;
use lumos_core::render::RenderStats;
use std::collections::VecDeque;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Raised by the first Ctrl-C (SIGINT) or SIGTERM: the render stops once the pass under way ends.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// Exit status of a render stopped by a signal (128 + SIGINT, as shells report it).
pub const INTERRUPTED: u8 = 130;

/// Installs the handler of SIGINT and SIGTERM: the first raises [`STOP`]; a second ends the
/// process at once with status 130, keeping what is on disk (outputs are written atomically).
pub fn install_signal_handler() {
    let installed = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            eprintln!("\naborted; files written so far (the last checkpoint) are kept");
            std::process::exit(i32::from(INTERRUPTED));
        }
        eprintln!("\nstopping after this pass (Ctrl-C again to abort)…");
    });
    // Only a second installation fails; then the first handler is in place.
    drop(installed);
}

/// The ranges of `want` not held by `film`, in order.
pub fn missing(film: &Film, want: &Range<u32>) -> Vec<Range<u32>> {
    film.samples.missing(want.end).into_iter().map(|r| r.start.max(want.start)..r.end).filter(|r| !r.is_empty()).collect()
}

/// When to stop before the ranges run out, and when to write checkpoints.
#[derive(Clone, Copy, Debug, Default)]
pub struct Budget {
    /// Render time budget in seconds (`--time`).
    pub seconds: Option<f64>,
    /// Estimated RMSE to reach (`--target-rmse`; the film must keep its variance).
    pub target_rmse: Option<f64>,
    /// Seconds between checkpoints (with `--checkpoint`).
    pub checkpoint_every: Option<f64>,
    /// Estimate the image's error (for the summary; `--target-rmse` needs it).
    pub estimate: bool,
}

/// Why the pass loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// Every sample asked for was rendered.
    Done,
    /// The time budget was spent.
    Time,
    /// The estimated error reached the target.
    Target,
    /// Ctrl-C or SIGTERM.
    Interrupted,
}

/// What the pass loop did.
pub struct Outcome {
    /// Counters summed over the passes.
    pub stats: RenderStats,
    /// Why it ended.
    pub stop: Stop,
    /// The estimated RMSE of the image, when estimating.
    pub rmse: Option<f64>,
}

/// The passes' length aimed at, in seconds.
const PASS_SECONDS: f64 = 1.0;

/// What renders a pass: adds the sample indices of a range to a film (the CPU's
/// `render_samples`, or the GPU's `render_into`), calling `progress(done, total)` with its pixel
/// samples.
pub type PassRenderer<'a> = dyn FnMut(&mut Film, Range<u32>, &(dyn Fn(u64, u64) + Sync)) -> Result<RenderStats, String> + 'a;

/// Renders `todo` into `film` in passes (each by `render`) until it is done, a budget is met or
/// [`STOP`] is raised; `empty()` makes an empty film of the render (the halves estimate's).
/// `progress(samples)` gets the pixel samples done so far; `checkpoint(film)` is called every
/// `budget.checkpoint_every` seconds (between passes). The error that `--target-rmse` aims at is
/// estimated from the film's per-pixel variance; for a film without it (bdpt, whose light
/// tracing adds to pixels other than the one sampled) from two halves of the samples instead:
/// each pass is rendered into a film of its own and added to the film, and every other pass to
/// a second film ([`Film::halves_error_estimate`]).
#[allow(clippy::too_many_arguments)]
pub fn render_passes(
    film: &mut Film,
    render: &mut PassRenderer,
    empty: &dyn Fn() -> Result<Film, String>,
    todo: Vec<Range<u32>>,
    budget: Budget,
    progress: &(dyn Fn(u64) + Sync),
    checkpoint: &mut dyn FnMut(&Film) -> Result<(), String>,
) -> Result<Outcome, String> {
    let start = Instant::now();
    let mut last_checkpoint = Instant::now();
    let pass_seconds = [Some(PASS_SECONDS), budget.checkpoint_every.map(|s| s / 2.0), budget.seconds.map(|s| s / 10.0)].into_iter().flatten().fold(f64::INFINITY, f64::min);
    let mut queue: VecDeque<Range<u32>> = todo.into();
    let mut stats = RenderStats::default();
    // Seconds per sample index (one sample of every pixel), once measured.
    let mut per_index: Option<f64> = None;
    let mut size = 1u32;
    let estimating = budget.estimate || budget.target_rmse.is_some();
    let halves = estimating && !film.has_variance();
    let mut half = if halves { Some(empty()?) } else { None };
    // Whether the next pass goes into the half film too (every other pass).
    let mut into_half = true;
    let estimate = |film: &Film, half: &Option<Film>| match half {
        Some(h) => film.halves_error_estimate(h),
        None => film.error_estimate(),
    };
    let mut rmse = None;
    let stop = loop {
        let Some(front) = queue.front().cloned() else { break Stop::Done };
        if STOP.load(Ordering::SeqCst) {
            break Stop::Interrupted;
        }
        let elapsed = start.elapsed().as_secs_f64();
        let mut n = size;
        if let Some(limit) = budget.seconds {
            if elapsed >= limit {
                break Stop::Time;
            }
            if let Some(t) = per_index {
                n = n.min(((limit - elapsed) / t).floor().clamp(1.0, u32::MAX as f64) as u32);
            }
        }
        if let Some(target) = budget.target_rmse {
            if let Some(mse) = estimate(film, &half) {
                rmse = Some(mse.sqrt());
                if mse.sqrt() <= target {
                    break Stop::Target;
                }
                // The error falls as 1/√n: the samples that should reach the target.
                let k = film.samples.count() as f64;
                n = n.min((k * mse / (target * target) - k).ceil().clamp(1.0, u32::MAX as f64) as u32);
            }
        }
        let range = front.start..front.start + n.min(front.end - front.start);
        let before = stats.samples + stats.nonfinite;
        let pass_progress = |done: u64, _total: u64| progress(before + done);
        let pass = match &mut half {
            None => render(film, range.clone(), &pass_progress)?,
            Some(half) => {
                let mut own = empty()?;
                let stats = render(&mut own, range.clone(), &pass_progress)?;
                film.add_film(&own).map_err(|e| e.to_string())?;
                if into_half {
                    half.add_film(&own).map_err(|e| e.to_string())?;
                }
                stats
            }
        };
        into_half = !into_half;
        stats.samples += pass.samples;
        stats.nonfinite += pass.nonfinite;
        stats.rays += pass.rays;
        stats.seconds += pass.seconds;
        if range.end == front.end {
            queue.pop_front();
        } else if let Some(f) = queue.front_mut() {
            f.start = range.end;
        }
        let t = pass.seconds / (range.end - range.start) as f64;
        per_index = Some(t);
        size = (pass_seconds / t.max(1e-9)).floor().clamp(1.0, 4.0 * size as f64) as u32;
        if budget.checkpoint_every.is_some_and(|every| last_checkpoint.elapsed().as_secs_f64() >= every) {
            checkpoint(film)?;
            last_checkpoint = Instant::now();
        }
    };
    stats.seconds = start.elapsed().as_secs_f64();
    if estimating {
        rmse = estimate(film, &half).map(f64::sqrt);
    }
    Ok(Outcome { stats, stop, rmse })
}
