//! `lumos validate` (docs/validation.md): renders scenes whose answers are known in closed form,
//! with this binary on this machine, and compares. Each [`Case`] says what it checks, its
//! formula, and where its tolerance comes from; the run writes a self-contained HTML report
//! (report.rs) and, with `--json`, prints the same as one JSON object.
//!
//! Cases are deterministic (the `local` and `whitted` integrators on uniform regions: the
//! tolerance is float rounding and the probe's footprint) or Monte Carlo (`path`, `bdpt`,
//! spectral: the tolerance is a number of standard errors estimated from the render's own
//! pixels, plus any stated bias bound).

mod cases;
mod report;

use lumos_core::color::Color;
use lumos_core::render::{render, RenderOutput};
use lumos_scene::image_io::Image;
use lumos_scene::{load_str, Overrides};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Standard errors a Monte Carlo case allows: a false failure once in 1.7 million points
/// (two-sided normal tail at 5σ), so a full run of a few hundred points fails by chance about
/// once in several thousand runs.
pub const SIGMAS: f64 = 5.0;

/// One compared value.
#[derive(Clone, Debug)]
pub struct Point {
    /// Which curve it belongs to (`""` when the case has one).
    pub series: String,
    /// The parameter (an angle, a distance, ...).
    pub x: f64,
    /// The closed form's value.
    pub expected: f64,
    /// The render's value.
    pub measured: f64,
    /// The largest |measured − expected| that passes.
    pub tolerance: f64,
}

impl Point {
    /// Whether the measured value is within tolerance (NaN fails).
    pub fn passes(&self) -> bool {
        (self.measured - self.expected).abs() <= self.tolerance
    }
}

/// What a case's renders measured.
pub struct Measured {
    /// The compared values.
    pub points: Vec<Point>,
    /// Where the tolerance comes from.
    pub tolerance_source: String,
    /// A Monte Carlo estimate (its measured values carry noise), or deterministic.
    pub monte_carlo: bool,
    /// The expected curve, densely, per series, for the plot (`None`: the points alone).
    pub curves: Vec<(String, Vec<(f64, f64)>)>,
    /// A render of the case's scene to show.
    pub image: Option<Image>,
}

/// A case of the suite.
pub struct Case {
    /// Short name (a JSON key).
    pub id: &'static str,
    /// The family (lecture laws, CIE 171-style lighting, global illumination, ...).
    pub family: &'static str,
    /// Its title.
    pub title: &'static str,
    /// What it checks, in one sentence.
    pub checks: &'static str,
    /// The closed form.
    pub formula: &'static str,
    /// The axes of its plot.
    pub axes: (&'static str, &'static str),
    /// Renders and measures.
    pub run: fn(&Budget) -> Result<Measured, String>,
}

/// How much rendering a run may do: `--quick` divides the sample counts.
pub struct Budget {
    /// `--quick`.
    pub quick: bool,
}

impl Budget {
    /// `full` samples per pixel, or a sixteenth of it (at least 1) with `--quick`.
    pub fn spp(&self, full: u64) -> u64 {
        if self.quick { (full / 16).max(1) } else { full }
    }
}

/// A case's result.
pub struct Outcome<'a> {
    pub case: &'a Case,
    pub result: Result<Measured, String>,
    pub seconds: f64,
}

impl Outcome<'_> {
    /// Every point within its tolerance, and at least one point.
    pub fn passes(&self) -> bool {
        self.result.as_ref().is_ok_and(|m| !m.points.is_empty() && m.points.iter().all(Point::passes))
    }
}

/// Renders a scene given as JSON with its own settings.
pub fn render_scene(scene: &Value) -> Result<RenderOutput, String> {
    render_with(scene, false)
}

/// [`render_scene`], with the per-term images and features when `terms`.
pub fn render_with(scene: &Value, terms: bool) -> Result<RenderOutput, String> {
    let loaded = load_str(&scene.to_string(), None, Path::new("."), &Overrides::default()).map_err(|e| e.to_string())?;
    let c = &loaded.config;
    render(&loaded.scene, lumos_scene::build::integrator(c).as_ref(), &c.settings(terms), &|_, _| {}, &AtomicBool::new(false)).map_err(|e| e.to_string())
}

/// The mean colour of a render's pixels in `[x0, x1) × [y0, y1)` and the standard error of
/// that mean per channel, from the pixels' spread (pixels are independent estimates).
pub fn region(out: &RenderOutput, (x0, y0, x1, y1): (usize, usize, usize, usize)) -> ([f64; 3], [f64; 3]) {
    let values: Vec<Color> = (y0..y1).flat_map(|y| (x0..x1).map(move |x| (x, y))).map(|(x, y)| out.beauty[y * out.width + x]).collect();
    let n = values.len() as f64;
    let mean: [f64; 3] = std::array::from_fn(|c| values.iter().map(|p| p.to_array()[c] as f64).sum::<f64>() / n);
    let se = std::array::from_fn(|c| (values.iter().map(|p| (p.to_array()[c] as f64 - mean[c]).powi(2)).sum::<f64>() / (n - 1.0).max(1.0) / n).sqrt());
    (mean, se)
}

/// A render's image, for the report.
pub fn image_of(out: &RenderOutput) -> Image {
    Image { width: out.width, height: out.height, data: out.beauty.iter().flat_map(|c| c.to_array()).collect() }
}

/// Runs the suite (`filter`: only the cases whose id contains it).
pub fn run_suite(budget: &Budget, filter: Option<&str>, progress: &dyn Fn(&Outcome)) -> (Vec<Outcome<'static>>, f64) {
    let start = Instant::now();
    let mut outcomes = Vec::new();
    for case in cases::ALL.iter().filter(|c| filter.is_none_or(|f| c.id.contains(f))) {
        let t = Instant::now();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (case.run)(budget))).unwrap_or_else(|_| Err("the case panicked".into()));
        let outcome = Outcome { case, result, seconds: t.elapsed().as_secs_f64() };
        progress(&outcome);
        outcomes.push(outcome);
    }
    (outcomes, start.elapsed().as_secs_f64())
}

/// The machine the run is on: CPU model, cores, OS.
pub fn machine() -> Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|t| t.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split(':').nth(1)).map(|s| s.trim().to_string())).unwrap_or_else(|| "unknown".into());
    json!({
        "cpu": cpu,
        "cores": std::thread::available_parallelism().map_or(1, |n| n.get()),
        "threads": rayon::current_num_threads(),
        "os": std::env::consts::OS,
        "arch": std::env::consts::ARCH,
    })
}

/// The run as one JSON object.
pub fn to_json(outcomes: &[Outcome], seconds: f64, quick: bool) -> Value {
    let cases: Vec<Value> = outcomes
        .iter()
        .map(|o| {
            let c = o.case;
            let mut v = json!({"id": c.id, "family": c.family, "title": c.title, "checks": c.checks, "formula": c.formula, "pass": o.passes(), "seconds": o.seconds});
            match &o.result {
                Ok(m) => {
                    v["monte_carlo"] = m.monte_carlo.into();
                    v["tolerance_source"] = m.tolerance_source.clone().into();
                    v["points"] = m.points.iter().map(|p| json!({"series": p.series, "x": p.x, "expected": p.expected, "measured": p.measured, "tolerance": p.tolerance, "pass": p.passes()})).collect();
                }
                Err(e) => v["error"] = e.clone().into(),
            }
            v
        })
        .collect();
    json!({
        "ok": outcomes.iter().all(Outcome::passes),
        "version": env!("CARGO_PKG_VERSION"),
        "quick": quick,
        "perturbation": lumos_core::perturb::perturbation().name(),
        "machine": machine(),
        "seconds": seconds,
        "passed": outcomes.iter().filter(|o| o.passes()).count(),
        "failed": outcomes.iter().filter(|o| !o.passes()).count(),
        "cases": cases,
    })
}

/// `lumos validate`: runs the suite, writes the report to `out` (index.html), prints a line per
/// case (or, with `json`, the JSON object); Ok(true) when every case passes.
pub fn run(quick: bool, out: &Path, json_output: bool, filter: Option<&str>) -> Result<bool, String> {
    let budget = Budget { quick };
    let perturbation = lumos_core::perturb::perturbation();
    if perturbation != lumos_core::perturb::Perturbation::None && !json_output {
        eprintln!("LUMOS_PERTURB={}: this run's models are wrong on purpose (a test of the tests)", perturbation.name());
    }
    let (outcomes, seconds) = run_suite(&budget, filter, &|o| {
        if !json_output {
            let status = if o.passes() { "ok  " } else { "FAIL" };
            let detail = match &o.result {
                Ok(m) => {
                    let worst = m.points.iter().map(|p| (p.measured - p.expected).abs() / p.tolerance.max(f64::MIN_POSITIVE)).fold(0.0, f64::max);
                    format!("{} points, worst {:.2} of its tolerance", m.points.len(), worst)
                }
                Err(e) => format!("error: {e}"),
            };
            eprintln!("{status} {:<28} {detail} ({:.1} s)", o.case.id, o.seconds);
        }
    });
    if outcomes.is_empty() {
        return Err(format!("no case matches `{}`", filter.unwrap_or_default()));
    }
    let value = to_json(&outcomes, seconds, quick);
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create `{}`: {e}", out.display()))?;
    let html = report::html(&outcomes, &value);
    let index: PathBuf = out.join("index.html");
    lumos_scene::image_io::write_atomically(&index, html.as_bytes()).map_err(|e| e.to_string())?;
    let ok = value["ok"] == true;
    if json_output {
        println!("{value}");
    } else {
        eprintln!("{} of {} cases pass in {:.1} s; report: {}", value["passed"], outcomes.len(), seconds, index.display());
    }
    Ok(ok)
}
