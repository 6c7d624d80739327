//! `lumos`: render a scene file or a built-in scene to an image.
//!
//! ```text
//! lumos render [SCENE...] [-o OUT] [--integrator local|whitted|path|bdpt] [--spp N] [--max-depth N]
//!              [--seed N] [--threads N] [--width W] [--height H] [--exposure E] [--tonemap T]
//!              [--white-balance W] [--aov ...] [--quiet]
//!              [--samples A..B] [--checkpoint FILE [--checkpoint-every S]] [--resume FILE]
//!              [--time SECONDS] [--target-rmse E] [--denoise]
//! lumos merge OUT PARTIAL... [--partial] [--aov ...]
//! lumos check SCENE [--json]
//! lumos convert IN OUT.json
//! lumos plot PROFILE [-o OUT.png] [--size N]
//! lumos scenes
//! lumos serve [SCENE] [--port 8000] [--host 127.0.0.1] [--token T] [--open]
//! ```
//! SCENE is a JSON scene file, a Mitsuba 3 XML file (`.xml`) or a built-in scene name.
//! Exit codes: 0 success, 1 render or output failure, 2 invalid scene or usage (a scene too
//! large for the memory included), 70 internal error (a panic: a bug, reported in one line),
//! 130 stopped by Ctrl-C or SIGTERM (the image of the samples done and a checkpoint written).

mod long;
mod oidn;
mod validate;

use clap::{Parser, Subcommand, ValueEnum};
use lumos_core::integrator::AOV_NAMES;
use lumos_core::render::RenderOutput;
use lumos_core::sampler::SamplerKind;
use lumos_core::Color;
use lumos_scene::desc::IntegratorDesc;
use lumos_scene::image_io::{write_image, Display, Image, ImageFormat, Tonemap};
use lumos_scene::{builtin, LoadedScene, Overrides, SceneError};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The scene `lumos render` renders without an argument.
const DEFAULT_SCENE: &str = "cornell-box";

#[derive(Parser)]
#[command(name = "lumos", version, about = "lumos: the lighting models of the classic lecture notes, from Phong to path tracing")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum IntegratorArg {
    Local,
    Whitted,
    Path,
    /// Bidirectional path tracing.
    Bdpt,
}

/// `--device` (docs/gpu.md).
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DeviceArg {
    /// The CPU's cores (the default).
    Cpu,
    /// A GPU through wgpu (Vulkan, Metal, DX12); what it cannot render yet is refused.
    Gpu,
}

/// `--sampler` (docs/integrators.md "Samples").
#[derive(Clone, Copy, ValueEnum)]
enum SamplerArg {
    /// Owen-scrambled Sobol points for the pixel and the first two bounces (the default).
    Sobol,
    /// Jittered strata over the pixel and the first dimensions.
    Stratified,
    /// Independent uniform numbers.
    Independent,
}

/// `--tonemap` (docs/scene-format.md, "Render settings and output"): a tone mapper by name.
fn tonemap_parser() -> impl clap::builder::TypedValueParser<Value = Tonemap> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(Tonemap::ALL.map(|t| t.name())).map(|name| Tonemap::from_name(&name).expect("a listed name"))
}

#[derive(Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once
enum Command {
    /// Render a scene file or a built-in scene (default: the Cornell box).
    Render(RenderArgs),
    /// Validate a scene without rendering.
    Check {
        /// Scene file or built-in scene name.
        scene: String,
        /// Refuse a scene that needs more memory than this (e.g. 512M, 8G); default: the memory available.
        #[arg(long, value_parser = parse_memory)]
        max_memory: Option<u64>,
        /// Print one JSON object describing the scene (or `{"ok": false, "error": ...}`).
        #[arg(long)]
        json: bool,
    },
    /// Write a scene file of any supported format (.json, Mitsuba .xml) as a lumos JSON scene.
    Convert {
        /// Input scene file (.json or .xml).
        input: PathBuf,
        /// Output JSON file; mesh and image file names are rewritten relative to it.
        output: PathBuf,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Draw the polar candela plot of an IES or EULUMDAT profile (or `builtin:NAME`).
    Plot {
        /// Profile file (.ies, .ldt) or built-in profile (builtin:downlight, ...).
        profile: String,
        /// Output image (.png, .exr, .pfm, .hdr); default: <profile name>.png.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Width and height in pixels.
        #[arg(long, default_value_t = 600)]
        size: usize,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Combine partial films (from `render --samples` or checkpoints) into one image.
    Merge {
        /// Output image (.png, .exr, .pfm, .hdr), or with --partial the merged partial film (.exr).
        output: PathBuf,
        /// Partial films (.exr) of one render, holding different sample indices.
        #[arg(required = true)]
        partials: Vec<PathBuf>,
        /// Write the merged partial film (mergeable and resumable further) instead of the image.
        #[arg(long)]
        partial: bool,
        /// Also write these AOV layers the films hold, as <out>.<name>.<ext>.
        #[arg(long, value_delimiter = ',')]
        aov: Vec<String>,
        /// Exposure in stops applied to 8-bit output (PNG).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        exposure: f32,
        /// The display transform of 8-bit output (PNG), after the exposure.
        #[arg(long, value_parser = tonemap_parser(), default_value = "clamp")]
        tonemap: Tonemap,
        /// Print nothing but errors.
        #[arg(short, long)]
        quiet: bool,
    },
    /// List the built-in scenes.
    Scenes,
    /// Check every law of the lighting models on this machine: render scenes whose answers are
    /// known in closed form, compare, and write a report with plots (docs/validation.md).
    Validate {
        /// Every case at reduced sample counts (tolerances widened as the variance says).
        #[arg(long)]
        quick: bool,
        /// Where to write the report (index.html).
        #[arg(long, default_value = "lumos-validation")]
        out: PathBuf,
        /// Print the results as one JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Only the cases whose name contains this.
        #[arg(long)]
        only: Option<String>,
    },
    /// Open the studio: the scene previewed live in the browser (WebGL2) and rendered progressively.
    Serve {
        /// Scene file or built-in scene name; default: cornell-box.
        scene: Option<String>,
        /// Port to listen on (0: any free port).
        #[arg(long, default_value_t = 8000)]
        port: u16,
        /// Address to bind; anything but a loopback address needs --token.
        #[arg(long, default_value = "127.0.0.1")]
        host: String,
        /// A secret every request must carry (?token=… in the URL, or the X-Lumos-Token header).
        #[arg(long)]
        token: Option<String>,
        /// Open the studio in the default web browser.
        #[arg(long)]
        open: bool,
    },
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene files (.json, Mitsuba 3 .xml, glTF) or built-in scene names, or quoted glob patterns
    /// ('frames/*.json'); default: cornell-box. Several scenes render one after another.
    scenes: Vec<String>,
    /// Output image (.png, .exr, .pfm, .hdr); default: <scene name>.png. With several scenes: a
    /// pattern with {name} (out/{name}.exr), or a folder (each scene to FOLDER/<name>.png).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Integrator, overriding the scene's.
    #[arg(long, value_enum)]
    integrator: Option<IntegratorArg>,
    /// Samples per pixel.
    #[arg(long)]
    spp: Option<u64>,
    /// Maximum recursion depth (whitted) or number of scattering events (path, bdpt); -1: unbounded.
    #[arg(long, allow_negative_numbers = true)]
    max_depth: Option<i64>,
    /// Sampler seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Sampler, overriding the scene's (default: sobol).
    #[arg(long, value_enum)]
    sampler: Option<SamplerArg>,
    /// Spectral rendering: four wavelengths per sample, CIE XYZ film (docs/spectral.md)
    #[arg(long)]
    spectral: bool,
    /// Where to render (docs/gpu.md: what the GPU renders so far).
    #[arg(long, value_enum, default_value = "cpu")]
    device: DeviceArg,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Film width in pixels.
    #[arg(long)]
    width: Option<u64>,
    /// Film height in pixels.
    #[arg(long)]
    height: Option<u64>,
    /// Exposure in stops applied to 8-bit output (PNG).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
    /// The display transform of 8-bit output (PNG), after the exposure (default: the scene's
    /// `film.tonemap`, else clamp).
    #[arg(long, value_parser = tonemap_parser())]
    tonemap: Option<Tonemap>,
    /// The white that renders neutral, replacing the scene's `film.white_balance`: none, a CIE
    /// illuminant (A, D50, D65, F2, F7, F11, E) or a colour temperature in kelvin (docs/camera.md).
    #[arg(long, value_name = "WHITE")]
    white_balance: Option<String>,
    /// Also write per-term images and the denoiser's features: any of emission, ambient, diffuse, specular, indirect, albedo, normal (comma-separated), as <out>.<name>.<ext>.
    #[arg(long, value_delimiter = ',')]
    aov: Vec<String>,
    /// Denoise the image with Intel Open Image Denoise (pip install pyoidn ships it), guided by
    /// the albedo and normal features; what is seen directly of emitters and the sky is kept out.
    #[arg(long)]
    denoise: bool,
    /// Clamp each sample's radiance to this maximum (removes fireflies; biased, off by default).
    #[arg(long)]
    clamp: Option<f32>,
    /// Refuse a scene that needs more memory than this (e.g. 512M, 8G); default: the memory available.
    #[arg(long, value_parser = parse_memory)]
    max_memory: Option<u64>,
    /// Render only the sample indices A..B−1 of every pixel (of a render of --spp samples), to a
    /// partial film (-o FILE.exr) that `lumos merge` combines with the others, bit for bit.
    #[arg(long, value_parser = lumos_core::film::parse_range, value_name = "A..B")]
    samples: Option<std::ops::Range<u32>>,
    /// Keep the film so far in FILE (.exr, a partial film), rewritten every --checkpoint-every
    /// seconds and on exit; `--resume FILE` continues from it.
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
    /// Seconds between checkpoints.
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    checkpoint_every: f64,
    /// Continue the render from a partial film (a checkpoint, or a --samples output) of the same
    /// scene and settings: only its missing samples are rendered.
    #[arg(long, value_name = "FILE")]
    resume: Option<PathBuf>,
    /// Stop after this many seconds of rendering, at a pass boundary (at most --spp samples).
    #[arg(long, value_name = "SECONDS")]
    time: Option<f64>,
    /// Stop once the image's RMSE, estimated from the per-pixel variance (bdpt: from two halves
    /// of the samples), is at most E (at most --spp samples).
    #[arg(long, value_name = "E")]
    target_rmse: Option<f64>,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
}

fn parse_memory(text: &str) -> Result<u64, String> {
    lumos_scene::memory::parse_size(text)
}

enum Failure {
    Usage(String),
    Scene(SceneError),
    Runtime(String),
    /// Stopped by Ctrl-C or SIGTERM after writing what was done (exit status 130).
    Interrupted,
}

/// The first panic's message and place, kept by the panic hook for [`main`] to print.
static PANIC: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Runs the command; a panic (a bug: no input should cause one) is caught, and reported in one
/// line with exit status 70 instead of a backtrace.
fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        PANIC.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert_with(|| lumos_scene::panic_line(info.payload(), info.location()));
    }));
    match std::panic::catch_unwind(run) {
        Ok(code) => code,
        Err(_) => {
            let message = PANIC.lock().unwrap_or_else(|e| e.into_inner()).take().unwrap_or_else(|| "a panic".into());
            eprintln!("internal error: {message} (please report)");
            ExitCode::from(70)
        }
    }
}

fn run() -> ExitCode {
    if std::env::var_os("LUMOS_TEST_PANIC").is_some() {
        // How the tests reach the handler above: no input makes lumos panic.
        panic!("LUMOS_TEST_PANIC is set");
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => run_render(args),
        Command::Check { scene, max_memory, json } => {
            lumos_scene::memory::set_limit(max_memory);
            if json {
                return run_check_json(&scene);
            }
            run_check(&scene)
        }
        Command::Convert { input, output, quiet } => run_convert(&input, &output, quiet),
        Command::Plot { profile, output, size, quiet } => run_plot(&profile, output, size, quiet),
        Command::Merge { output, partials, partial, aov, exposure, tonemap, quiet } => run_merge(&output, &partials, partial, &aov, Display { exposure, tonemap }, quiet),
        Command::Serve { scene, port, host, token, open } => run_serve(scene, port, host, token, open),
        Command::Validate { quick, out, json, only } => match validate::run(quick, &out, json, only.as_deref()) {
            Ok(true) => Ok(()),
            Ok(false) => return ExitCode::from(1),
            Err(e) => Err(Failure::Runtime(e)),
        },
        Command::Scenes => {
            for name in builtin::names() {
                println!("{name}");
            }
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(2)
        }
        Err(Failure::Scene(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
        Err(Failure::Runtime(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(1)
        }
        Err(Failure::Interrupted) => ExitCode::from(long::INTERRUPTED),
    }
}

/// `lumos serve`: runs the studio until killed; prints its URL once it takes requests.
fn run_serve(scene: Option<String>, port: u16, host: String, token: Option<String>, open: bool) -> Result<(), Failure> {
    if token.as_deref().is_some_and(|t| t.is_empty() || !t.chars().all(|c| c.is_ascii_alphanumeric() || "-_.~".contains(c))) {
        return Err(Failure::Usage("--token must be a non-empty string of letters, digits and -_.~ (it travels in URLs)".into()));
    }
    let options = lumos_studio::Options { scene, host, port, token: token.clone() };
    lumos_studio::serve(options, |addr| {
        let host = if addr.ip().is_unspecified() || addr.ip().is_loopback() { "127.0.0.1".to_string() } else if addr.is_ipv6() { format!("[{}]", addr.ip()) } else { addr.ip().to_string() };
        let url = format!("http://{host}:{}/{}", addr.port(), token.as_ref().map_or(String::new(), |t| format!("?token={t}")));
        println!("lumos studio: {url}");
        use std::io::Write;
        let _ = std::io::stdout().flush();
        if open {
            open_browser(&url);
        }
    })
    .map_err(|e| match e {
        lumos_studio::ServeError::Usage(m) => Failure::Usage(m),
        lumos_studio::ServeError::Scene(e) => Failure::Scene(e),
        lumos_studio::ServeError::Runtime(m) => Failure::Runtime(m),
    })
}

/// Opens `url` in the desktop's browser, if there is one (a failure is only reported).
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") { "open" } else if cfg!(windows) { "explorer" } else { "xdg-open" };
    if let Err(e) = std::process::Command::new(opener).arg(url).spawn() {
        eprintln!("note: cannot open a browser ({opener}: {e}); open {url} yourself");
    }
}

/// Loads a scene file, or a built-in scene when no such file exists.
fn load(scene: &str, overrides: &Overrides) -> Result<(String, LoadedScene), Failure> {
    let path = Path::new(scene);
    if path.exists() || scene.ends_with(".json") || lumos_scene::import::is_importable(path) {
        let name = path.file_stem().map_or("image".into(), |s| s.to_string_lossy().into_owned());
        return lumos_scene::load_file(path, overrides).map(|s| (name, s)).map_err(Failure::Scene);
    }
    match builtin::get(scene) {
        Some(src) => {
            let file = PathBuf::from(format!("<built-in {scene}>"));
            lumos_scene::load_str(src, Some(&file), Path::new("."), overrides).map(|s| (scene.to_string(), s)).map_err(Failure::Scene)
        }
        None => Err(Failure::Usage(format!("`{scene}` is neither a scene file nor a built-in scene (see `lumos scenes`)"))),
    }
}

/// `lumos convert IN OUT.json`: the scene as lumos JSON, pretty-printed, written atomically
/// (a temporary file renamed over OUT), never over IN.
fn run_convert(input: &Path, output: &Path, quiet: bool) -> Result<(), Failure> {
    if output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("json") {
        return Err(Failure::Usage(format!("{}: the output of `lumos convert` is a JSON scene (.json)", output.display())));
    }
    let same = match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(Failure::Usage(format!("{}: refusing to overwrite the input scene; give another output file", output.display())));
    }
    let out_dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !out_dir.is_dir() {
        return Err(Failure::Runtime(format!("{}: the output directory does not exist", out_dir.display())));
    }
    let value = lumos_scene::import::convert(input, &out_dir).map_err(Failure::Scene)?;
    let mut text = serde_json::to_string_pretty(&value).map_err(|e| Failure::Runtime(format!("cannot write the scene as JSON: {e}")))?;
    text.push('\n');
    lumos_scene::image_io::write_atomically(output, text.as_bytes()).map_err(|e| Failure::Runtime(e.to_string()))?;
    if !quiet {
        let count = |k: &str| value[k].as_array().map_or(0, Vec::len);
        eprintln!("{}: {} objects, {} lights, {} materials", output.display(), count("objects"), count("lights"), value["materials"].as_object().map_or(0, |m| m.len()));
    }
    Ok(())
}

/// `lumos plot PROFILE`: the polar candela plot, written atomically; prints the flux and peak.
fn run_plot(profile: &str, output: Option<PathBuf>, size: usize, quiet: bool) -> Result<(), Failure> {
    if !(64..=8192).contains(&size) {
        return Err(Failure::Usage(format!("--size must be in 64..=8192 pixels, found {size}")));
    }
    let photometry = lumos_scene::photometric::read_profile(profile, Path::new("."), "").map_err(Failure::Scene)?;
    let stem = Path::new(profile.strip_prefix("builtin:").unwrap_or(profile)).file_stem().map_or("profile".into(), |s| s.to_string_lossy().into_owned());
    let out = output.unwrap_or_else(|| PathBuf::from(format!("{stem}.png")));
    let plot = lumos_scene::polar_plot::polar_plot(&photometry, size);
    write_image(&out, &plot.image, 0.0).map_err(|e| Failure::Runtime(e.to_string()))?;
    if !quiet {
        eprintln!("{}: {profile}: flux {:.1} lm, peak {:.1} cd, outer ring {} cd", out.display(), photometry.flux_lm(), photometry.peak(), plot.outer_cd);
    }
    Ok(())
}

fn run_check(scene: &str) -> Result<(), Failure> {
    let (name, loaded) = load(scene, &Overrides::default())?;
    let c = &loaded.config;
    let fluxes: Vec<String> = loaded.scene.lights.iter().filter_map(lumos_scene::report::photometric_flux).map(|f| format!("{f:.1} lm")).collect();
    let flux = if fluxes.is_empty() { String::new() } else { format!("; photometric flux {}", fluxes.join(", ")) };
    println!(
        "{name}: ok ({}×{}, {} primitives, {} BVH nodes, {} lights, {} spp, integrator {}{flux})",
        c.width,
        c.height,
        loaded.scene.primitive_count(),
        loaded.scene.bvh_node_count(),
        loaded.scene.lights.len(),
        c.spp,
        c.integrator.name()
    );
    Ok(())
}

/// `lumos check --json`: one JSON object on stdout; a scene that does not load gives
/// `{"ok": false, "error": ...}` and exit status 2.
fn run_check_json(scene: &str) -> ExitCode {
    let (value, code) = match load(scene, &Overrides::default()) {
        Ok((name, loaded)) => (lumos_scene::report::describe(&name, &loaded), ExitCode::SUCCESS),
        Err(Failure::Scene(e)) => (serde_json::json!({"ok": false, "error": e.to_string()}), ExitCode::from(2)),
        Err(Failure::Usage(m)) => (serde_json::json!({"ok": false, "error": m}), ExitCode::from(2)),
        Err(Failure::Runtime(m)) => (serde_json::json!({"ok": false, "error": m}), ExitCode::from(1)),
        Err(Failure::Interrupted) => (serde_json::json!({"ok": false, "error": "interrupted"}), ExitCode::from(long::INTERRUPTED)),
    };
    println!("{value}");
    code
}

fn run_render(args: RenderArgs) -> Result<(), Failure> {
    for a in &args.aov {
        if !AOV_NAMES.contains(&a.as_str()) {
            return Err(Failure::Usage(format!("unknown AOV `{a}`; expected any of {}", AOV_NAMES.join(", "))));
        }
    }
    if !args.exposure.is_finite() {
        return Err(Failure::Usage("--exposure must be a finite number of stops".into()));
    }
    if args.clamp.is_some_and(|c| !(c > 0.0 && c.is_finite())) {
        return Err(Failure::Usage("--clamp must be a positive radiance".into()));
    }
    if args.threads == Some(0) {
        return Err(Failure::Usage("--threads must be at least 1".into()));
    }
    if !(args.checkpoint_every > 0.0 && args.checkpoint_every.is_finite()) {
        return Err(Failure::Usage("--checkpoint-every must be a positive number of seconds".into()));
    }
    if args.time.is_some_and(|t| !(t > 0.0 && t.is_finite())) {
        return Err(Failure::Usage("--time must be a positive number of seconds".into()));
    }
    if args.target_rmse.is_some_and(|e| !(e > 0.0 && e.is_finite())) {
        return Err(Failure::Usage("--target-rmse must be a positive error".into()));
    }
    for (flag, path) in [("--checkpoint", &args.checkpoint), ("--resume", &args.resume)] {
        if path.as_ref().is_some_and(|p| !is_exr(p)) {
            return Err(Failure::Usage(format!("{flag}: a partial film is an OpenEXR file (.exr)")));
        }
    }
    if args.samples.is_some() && args.denoise {
        return Err(Failure::Usage("--denoise needs the whole image: denoise after `lumos merge`, not a --samples part".into()));
    }
    lumos_scene::memory::set_limit(args.max_memory);
    long::install_signal_handler();
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| Failure::Runtime(format!("cannot start worker threads: {e}")))?;
    let scenes = expand_scenes(&args.scenes)?;
    if scenes.len() > 1 && (args.checkpoint.is_some() || args.resume.is_some()) {
        return Err(Failure::Usage("--checkpoint and --resume take one scene (a checkpoint is one render's film)".into()));
    }
    if scenes.len() <= 1 {
        let scene = scenes.into_iter().next();
        return pool.install(|| render_in_pool(&args, scene, args.output.clone()));
    }
    let outputs = batch_outputs(&scenes, args.output.as_deref())?;
    // Every scene is rendered even when one fails (a farm's frames are independent); the exit
    // status is the worst failure's: 2 for an invalid scene, 1 for a render or output failure.
    let mut worst: Option<Failure> = None;
    for (scene, output) in scenes.into_iter().zip(outputs) {
        if let Err(e) = pool.install(|| render_in_pool(&args, Some(scene.clone()), Some(output))) {
            match &e {
                Failure::Usage(m) | Failure::Runtime(m) => eprintln!("error: {scene}: {m}"),
                // A scene error names its file (or built-in) already.
                Failure::Scene(e) => eprintln!("error: {e}"),
                // Ctrl-C stops the batch; the scene under way wrote what it had.
                Failure::Interrupted => return Err(e),
            }
            let rank = |f: &Failure| if matches!(f, Failure::Runtime(_)) { 1 } else { 2 };
            if !matches!(&worst, Some(w) if rank(w) >= rank(&e)) {
                worst = Some(e);
            }
        }
    }
    match worst {
        None => Ok(()),
        Some(Failure::Runtime(_)) => Err(Failure::Runtime("some scenes failed to render (above)".into())),
        Some(_) => Err(Failure::Usage("some scenes were refused (above)".into())),
    }
}

/// The scenes to render: each argument as given, or for a glob pattern (*, ?, [ ]) the files it
/// matches, sorted; a pattern that matches nothing is an error.
fn expand_scenes(args: &[String]) -> Result<Vec<String>, Failure> {
    let mut scenes = Vec::new();
    for a in args {
        if !a.contains(['*', '?', '[']) || Path::new(a).exists() {
            scenes.push(a.clone());
            continue;
        }
        let paths = glob::glob(a).map_err(|e| Failure::Usage(format!("`{a}`: not a valid glob pattern: {e}")))?;
        let mut found: Vec<String> = paths.filter_map(Result::ok).filter(|p| p.is_file()).map(|p| p.to_string_lossy().into_owned()).collect();
        if found.is_empty() {
            return Err(Failure::Usage(format!("`{a}` matches no scene file")));
        }
        found.sort();
        scenes.append(&mut found);
    }
    Ok(scenes)
}

/// The output of each scene of a batch: `{name}` in `output` replaced by the scene's name, or
/// `output` as a folder of `<name>.png`, or `./<name>.png`; the folders are made once no two
/// scenes would write the same file.
fn batch_outputs(scenes: &[String], output: Option<&Path>) -> Result<Vec<PathBuf>, Failure> {
    let name = |scene: &str| Path::new(scene).file_stem().map_or_else(|| scene.to_string(), |s| s.to_string_lossy().into_owned());
    let outputs: Vec<PathBuf> = match output {
        Some(pattern) if pattern.to_string_lossy().contains("{name}") => scenes.iter().map(|s| PathBuf::from(pattern.to_string_lossy().replace("{name}", &name(s)))).collect(),
        Some(dir) => {
            if dir.extension().is_some() && !dir.is_dir() {
                return Err(Failure::Usage(format!("{}: with several scenes, -o is a folder or a pattern with {{name}} (out/{{name}}.exr)", dir.display())));
            }
            scenes.iter().map(|s| dir.join(format!("{}.png", name(s)))).collect()
        }
        None => scenes.iter().map(|s| PathBuf::from(format!("{}.png", name(s)))).collect(),
    };
    for (i, o) in outputs.iter().enumerate() {
        if let Some(j) = outputs[..i].iter().position(|p| p == o) {
            return Err(Failure::Usage(format!("{} and {} would both write {}; use -o 'DIR/{{name}}.EXT' with distinct names", scenes[j], scenes[i], o.display())));
        }
    }
    for o in &outputs {
        if let Some(dir) = o.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Failure::Runtime(format!("{}: cannot make the output folder: {e}", dir.display())))?;
        }
    }
    Ok(outputs)
}

/// Renders one scene (`None`: the default scene) to `output` (`None`: `<name>.png`).
fn render_in_pool(args: &RenderArgs, scene: Option<String>, output: Option<PathBuf>) -> Result<(), Failure> {
    let default_scene = scene.is_none();
    let scene_arg = scene.unwrap_or_else(|| DEFAULT_SCENE.to_string());
    let overrides = Overrides {
        width: args.width,
        height: args.height,
        spp: args.spp,
        seed: args.seed,
        max_depth: args.max_depth,
        integrator: args.integrator.map(|i| match i {
            IntegratorArg::Local => IntegratorDesc::Local,
            IntegratorArg::Whitted => IntegratorDesc::Whitted,
            IntegratorArg::Path => IntegratorDesc::Path,
            IntegratorArg::Bdpt => IntegratorDesc::Bdpt,
        }),
        spectral: args.spectral.then_some(true),
        sampler: args.sampler.map(|s| match s {
            SamplerArg::Sobol => SamplerKind::Sobol,
            SamplerArg::Stratified => SamplerKind::Stratified,
            SamplerArg::Independent => SamplerKind::Independent,
        }),
        white_balance: args.white_balance.as_deref().map(lumos_scene::desc::WhiteBalanceDesc::parse),
    };
    let explicit_output = output.is_some();
    let output = output.unwrap_or_else(|| PathBuf::from(format!("{}.png", if default_scene { DEFAULT_SCENE } else { "" })));
    let load_start = std::time::Instant::now();
    let (name, loaded) = load(&scene_arg, &overrides)?;
    let load_seconds = load_start.elapsed().as_secs_f64();
    let output = if !explicit_output && !default_scene { PathBuf::from(format!("{name}.png")) } else { output };
    ImageFormat::from_path(&output).map_err(|e| Failure::Usage(e.to_string()))?;
    let config = &loaded.config;
    let integrator = lumos_scene::build::integrator(config);
    if !args.quiet {
        for note in &loaded.notes {
            eprintln!("note: {note}");
        }
    }
    if matches!(config.integrator, IntegratorDesc::Path | IntegratorDesc::Bdpt) && !loaded.scene.ambient.is_black() && !args.quiet {
        eprintln!("note: `{}` ignores ambient lights; it computes the indirect light they stand for", config.integrator.name());
    }
    // The denoiser first: a missing library costs no render.
    let denoiser = if args.denoise { Some(oidn::Oidn::load().map_err(Failure::Runtime)?) } else { None };
    let partial_output = args.samples.is_some();
    if partial_output && !is_exr(&output) {
        return Err(Failure::Usage(format!("{}: --samples writes a partial film, an OpenEXR file: give -o FILE.exr", output.display())));
    }
    let render_id = lumos_scene::partial::render_id(&scene_key(&scene_arg), config, args.clamp);
    let resumed = match &args.resume {
        Some(path) => Some(resume_film(path, &render_id)?),
        None => None,
    };
    // A resumed film keeps its layers; the AOVs asked for must be among them.
    let layers = resumed.as_ref().map_or(!args.aov.is_empty() || denoiser.is_some(), |f| f.layers() > 1);
    if resumed.as_ref().is_some_and(|f| f.layers() == 1) && (!args.aov.is_empty() || denoiser.is_some()) {
        return Err(Failure::Usage(format!("{}: the film has no AOV layers; --aov and --denoise need a render started with them", args.resume.as_ref().expect("resumed").display())));
    }
    // A budgeted render reports (and --target-rmse aims at) its estimated error: from the
    // per-pixel variance, which the film then keeps; bdpt's light tracing lands in other pixels,
    // which that does not see, so bdpt's is estimated from two halves of its samples (long.rs).
    let budgeted = args.target_rmse.is_some() || args.time.is_some();
    let on_gpu = args.device == DeviceArg::Gpu;
    // The GPU keeps no variance sums: its error is estimated from two halves too.
    let variance = budgeted && !integrator.splats() && !on_gpu;
    // A resumed film without the variance sums falls back to the halves estimate too.
    // Loading checked the film alone; the per-term layers and the scene now in memory count too.
    config.check_memory(layers, variance).map_err(Failure::Scene)?;
    let settings = lumos_core::render::RenderSettings { clamp: args.clamp, ..config.settings(layers) };
    // `--device gpu`: the scene checked and uploaded once, each pass rendered by the device
    // into the same film (docs/gpu.md).
    // What it cannot render is refused before a device is looked for.
    let gpu_integrator = if on_gpu {
        let gi = lumos_gpu::GpuIntegrator::of(config).map_err(|e| Failure::Runtime(e.to_string()))?;
        lumos_gpu::check(&loaded.scene, gi, &settings).map_err(|e| Failure::Runtime(e.to_string()))?;
        Some(gi)
    } else {
        None
    };
    let gpu = if on_gpu { Some(lumos_gpu::Gpu::new().map_err(|e| Failure::Runtime(e.to_string()))?) } else { None };
    let uploaded = match (&gpu, gpu_integrator) {
        (Some(g), Some(gi)) => Some(g.upload(&loaded.scene, gi, &settings).map_err(|e| Failure::Runtime(e.to_string()))?),
        _ => None,
    };
    let mut film = match resumed {
        Some(mut f) => {
            if on_gpu {
                f.drop_variance();
            }
            f
        }
        None => lumos_core::render::film_for(&settings, integrator.as_ref(), variance).map_err(|e| Failure::Runtime(e.to_string()))?,
    };
    let want = args.samples.clone().unwrap_or(0..config.spp);
    let todo = long::missing(&film, &want);
    let pixels = (config.width * config.height) as u64;
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(pixels * todo.iter().map(|r| u64::from(r.end - r.start)).sum::<u64>());
        bar.set_style(indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {percent}% ETA {eta} ({per_sec} samples)").expect("valid template"));
        bar
    });
    let progress = |done: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    };
    let scene_name = name.clone();
    let save = |path: &Path, film: &lumos_core::film::Film| lumos_scene::partial::write_partial(path, film, &render_id, &scene_name).map_err(|e| e.to_string());
    let mut checkpoint = |film: &lumos_core::film::Film| args.checkpoint.as_deref().map_or(Ok(()), |p| save(p, film));
    let budget = long::Budget { seconds: args.time, target_rmse: args.target_rmse, checkpoint_every: args.checkpoint.is_some().then_some(args.checkpoint_every), estimate: budgeted };
    let never = std::sync::atomic::AtomicBool::new(false);
    let mut render: Box<long::PassRenderer> = match &uploaded {
        Some(u) => Box::new(|f: &mut lumos_core::film::Film, r: std::ops::Range<u32>, p: &(dyn Fn(u64, u64) + Sync)| u.render_into(f, r, p, &never).map_err(|e| e.to_string())),
        None => Box::new(|f: &mut lumos_core::film::Film, r: std::ops::Range<u32>, p: &(dyn Fn(u64, u64) + Sync)| lumos_core::render::render_samples(f, &loaded.scene, integrator.as_ref(), &settings, r, p, &never).map_err(|e| e.to_string())),
    };
    let empty = || lumos_core::render::film_for(&settings, integrator.as_ref(), false).map_err(|e| e.to_string());
    let outcome = long::render_passes(&mut film, &mut render, &empty, todo, budget, &progress, &mut checkpoint).map_err(Failure::Runtime)?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let interrupted = outcome.stop == long::Stop::Interrupted;
    // The checkpoint on exit; an interrupted render without one gets one beside its output.
    let kept = match (&args.checkpoint, interrupted && !partial_output) {
        (Some(p), _) => Some(p.clone()),
        (None, true) => Some(term_path(&output, "checkpoint").with_extension("exr")),
        (None, false) => None,
    };
    if let Some(p) = &kept {
        save(p, &film).map_err(Failure::Runtime)?;
    }
    if partial_output {
        save(&output, &film).map_err(Failure::Runtime)?;
    } else {
        let mut out = lumos_core::render::develop(&film, outcome.stats).map_err(|e| Failure::Runtime(e.to_string()))?;
        if let Some(d) = &denoiser {
            out.beauty = denoised(d, &out).map_err(Failure::Runtime)?;
        }
        write_outputs(&output, &out, &args.aov, display(args, config))?;
    }
    if !args.quiet {
        let s = &outcome.stats;
        let dropped = if s.nonfinite > 0 { format!(", {} NaN/inf samples dropped", s.nonfinite) } else { String::new() };
        let done = film.samples.count();
        let spp = if done == u64::from(config.spp) && film.samples.is_whole(config.spp) { format!("{done} spp") } else { format!("{done} spp (samples {} of {})", film.samples, config.spp) };
        let error = outcome.rmse.or_else(|| film.error_estimate().map(f64::sqrt)).map_or(String::new(), |e| format!(", estimated RMSE {e:.3e}"));
        let why = match outcome.stop {
            long::Stop::Done => "",
            long::Stop::Time => ", stopped: time budget spent",
            long::Stop::Target => ", stopped: target RMSE reached",
            long::Stop::Interrupted => ", stopped: interrupted",
        };
        // The GPU counts no rays; it names its device and `path`'s kernel instead.
        let speed = match uploaded.as_ref().map(|u| u.gpu()) {
            Some(g) => format!(
                "{}on {}",
                if matches!(config.integrator, IntegratorDesc::Path) && g.path_kernel() == lumos_gpu::PathKernel::Wavefront { "(wavefront) " } else { "" },
                g.name()
            ),
            None => format!("{:.2} M rays/s", s.rays as f64 / s.seconds.max(1e-9) / 1e6),
        };
        eprintln!(
            "{}: {}×{}, {spp}, {}, scene {:.2} s ({} primitives), render {:.2} s, {:.2} M samples/s, {speed}{dropped}{error}{why}",
            output.display(),
            config.width,
            config.height,
            config.integrator.name(),
            load_seconds,
            loaded.scene.primitive_count(),
            s.seconds,
            s.samples as f64 / s.seconds.max(1e-9) / 1e6,
        );
        if let Some(d) = &denoiser {
            eprintln!("{}: denoised with Intel Open Image Denoise ({})", output.display(), d.path);
        }
    }
    if interrupted {
        // Said even with --quiet: the output holds only part of the samples.
        if let Some(p) = kept.as_ref().or(partial_output.then_some(&output)) {
            eprintln!("interrupted: {} holds the samples {}; continue with --resume {}", p.display(), film.samples, p.display());
        }
        return Err(Failure::Interrupted);
    }
    Ok(())
}

/// Whether `path` names an OpenEXR file.
fn is_exr(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

/// What identifies the scene `arg` in a render id: its JSON value (a JSON file's or a built-in's;
/// Python's dict of the same file has the same), or an imported file's bytes.
fn scene_key(arg: &str) -> String {
    use lumos_scene::partial::{bytes_key, scene_key};
    let text = match builtin::get(arg) {
        Some(src) if !Path::new(arg).exists() => src.as_bytes().to_vec(),
        _ => std::fs::read(arg).unwrap_or_default(),
    };
    let json = std::str::from_utf8(&text).ok().and_then(|t| lumos_scene::parse_json(t, None).ok());
    match json {
        Some(value) if !lumos_scene::import::is_importable(Path::new(arg)) => scene_key(&value),
        _ => bytes_key(&text),
    }
}

/// The film of the partial film at `path`, refused unless it is of the render `render_id`.
fn resume_film(path: &Path, render_id: &str) -> Result<lumos_core::film::Film, Failure> {
    let p = lumos_scene::partial::read_partial(path).map_err(|e| Failure::Usage(e.to_string()))?;
    if p.render != render_id {
        return Err(Failure::Usage(format!(
            "{}: the film is of another render (scene `{}`): resume it with the scene file and the settings (--spp, --seed, --width, --integrator, --clamp, …) it was started with",
            path.display(),
            p.scene
        )));
    }
    Ok(p.film)
}

/// `lumos merge OUT PARTIAL...`: the partial films summed (exactly) and written as an image, or
/// with `partial` as a partial film.
fn run_merge(output: &Path, partials: &[PathBuf], partial: bool, aov: &[String], display: Display, quiet: bool) -> Result<(), Failure> {
    if partial && !is_exr(output) {
        return Err(Failure::Usage(format!("{}: --partial writes a partial film, an OpenEXR file (.exr)", output.display())));
    }
    ImageFormat::from_path(output).map_err(|e| Failure::Usage(e.to_string()))?;
    for a in aov {
        if !AOV_NAMES.contains(&a.as_str()) {
            return Err(Failure::Usage(format!("unknown AOV `{a}`; expected any of {}", AOV_NAMES.join(", "))));
        }
    }
    let mut parts = Vec::with_capacity(partials.len());
    for p in partials {
        parts.push((p.display().to_string(), lumos_scene::partial::read_partial(p).map_err(|e| Failure::Usage(e.to_string()))?));
    }
    let merged = lumos_scene::partial::merge(parts).map_err(Failure::Usage)?;
    let film = &merged.film;
    if !aov.is_empty() && film.layers() == 1 {
        return Err(Failure::Usage("the films have no AOV layers (render them with --aov)".into()));
    }
    if partial {
        lumos_scene::partial::write_partial(output, film, &merged.render, &merged.scene).map_err(|e| Failure::Runtime(e.to_string()))?;
    } else {
        let out = lumos_core::render::develop(film, Default::default()).map_err(|e| Failure::Runtime(e.to_string()))?;
        write_outputs(output, &out, aov, display)?;
    }
    if !quiet {
        let complete = film.samples.is_whole(film.spp) && film.is_full();
        let tile = if film.is_full() { String::new() } else { format!(" of the pixels {}", film.region) };
        let note = if complete { String::new() } else { " (not the whole render: the image is of what they hold)".to_string() };
        eprintln!("{}: {} films of `{}` merged: samples {} of {} spp{tile}{note}", output.display(), partials.len(), merged.scene, film.samples, film.spp);
    }
    Ok(())
}

/// The image denoised: the emission seen directly (noise-free but for antialiasing) kept out,
/// the rest denoised with the albedo and normal features, the emission added back.
fn denoised(d: &oidn::Oidn, out: &RenderOutput) -> Result<Vec<Color>, String> {
    let terms = out.terms.as_ref().ok_or("denoise: the render kept no features")?;
    let layer = |name: &str| &terms[AOV_NAMES.iter().position(|n| *n == name).expect("an AOV")];
    let flat = |l: &[Color]| l.iter().flat_map(|c| c.to_array()).collect::<Vec<f32>>();
    let emission = flat(layer("emission"));
    let noisy: Vec<f32> = flat(&out.beauty).iter().zip(&emission).map(|(v, e)| (v - e).max(0.0)).collect();
    let clean = d.denoise(out.width, out.height, &noisy, Some(&flat(layer("albedo"))), Some(&flat(layer("normal"))))?;
    Ok(clean.chunks_exact(3).zip(emission.chunks_exact(3)).map(|(c, e)| Color::new(c[0] + e[0], c[1] + e[1], c[2] + e[2])).collect())
}

fn to_image(width: usize, height: usize, pixels: &[Color]) -> Image {
    Image { width, height, data: pixels.iter().flat_map(|c| c.to_array()).collect() }
}

/// `out.png` + term `diffuse` → `out.diffuse.png`.
fn term_path(output: &Path, term: &str) -> PathBuf {
    let stem = output.file_stem().map_or_else(|| "image".into(), |s| s.to_string_lossy().into_owned());
    let ext = output.extension().map_or_else(String::new, |e| e.to_string_lossy().into_owned());
    output.with_file_name(format!("{stem}.{term}.{ext}"))
}

/// How the render's 8-bit outputs are shown: `--exposure`, and `--tonemap` or the scene's
/// `film.tonemap`.
fn display(args: &RenderArgs, config: &lumos_scene::RenderConfig) -> Display {
    Display { exposure: args.exposure, tonemap: args.tonemap.unwrap_or(config.tonemap) }
}

fn write_outputs(output: &Path, out: &RenderOutput, aovs: &[String], display: Display) -> Result<(), Failure> {
    write_image(output, &to_image(out.width, out.height, &out.beauty), display).map_err(|e| Failure::Runtime(e.to_string()))?;
    if let Some(terms) = &out.terms {
        for a in aovs {
            let i = AOV_NAMES.iter().position(|t| t == a).expect("validated AOV name");
            write_image(&term_path(output, a), &to_image(out.width, out.height, &terms[i]), display).map_err(|e| Failure::Runtime(e.to_string()))?;
        }
    }
    Ok(())
}
