//! Long renders end to end: sample ranges and `lumos merge` (bit for bit against one render),
//! checkpoints and `--resume` after SIGKILL at several moments, Ctrl-C (SIGINT), and the time
//! and noise budgets.

mod common;

use common::{lumos, lumos_ok, read_pfm, temp_dir};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bytes(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The samples 0..n split at any k, rendered on different thread counts and merged, give the
/// image of the single 0..n render bit for bit: for the path tracer with a box filter, for bdpt
/// (light-tracing splats) with a Gaussian one, and for the AOV layers. A part's RGB is the
/// image of its own samples (here: of the 0..n render when it is the only part).
#[test]
fn merged_sample_ranges_equal_one_render_bit_for_bit() {
    let dir = temp_dir("merge");
    let cases: [(&str, &[&str]); 2] = [
        ("cornell-box", &["--integrator", "path"]),
        ("caustic", &["--integrator", "bdpt"]),
    ];
    for (scene, extra) in cases {
        let base = |rest: &[&str]| -> Vec<String> {
            let mut a: Vec<String> = ["render", scene, "--spp", "8", "--width", "40", "--height", "30", "--quiet"].iter().map(|s| s.to_string()).collect();
            a.extend(extra.iter().map(|s| s.to_string()));
            a.extend(rest.iter().map(|s| s.to_string()));
            a
        };
        let run = |rest: &[&str]| lumos_ok(&base(rest).iter().map(String::as_str).collect::<Vec<_>>(), &dir);
        run(&["-o", "full.pfm", "--aov", "diffuse,albedo", "--threads", "2"]);
        for (k, threads) in [(1, ["1", "2"]), (3, ["2", "1"]), (7, ["2", "2"])] {
            run(&["--samples", &format!("0..{k}"), "-o", "a.exr", "--aov", "diffuse,albedo", "--threads", threads[0]]);
            run(&["--samples", &format!("{k}..8"), "-o", "b.exr", "--aov", "diffuse,albedo", "--threads", threads[1]]);
            lumos_ok(&["merge", "merged.pfm", "b.exr", "a.exr", "--aov", "diffuse,albedo", "--quiet"], &dir);
            for file in ["", ".diffuse", ".albedo"] {
                assert!(bytes(&dir.join(format!("merged{file}.pfm"))) == bytes(&dir.join(format!("full{file}.pfm"))), "{scene}: split at {k}: merged{file}.pfm differs from the one render");
            }
        }
        // Three parts through an intermediate partial film.
        run(&["--samples", "0..2", "-o", "p1.exr", "--aov", "diffuse,albedo"]);
        run(&["--samples", "2..5", "-o", "p2.exr", "--aov", "diffuse,albedo"]);
        run(&["--samples", "5..8", "-o", "p3.exr", "--aov", "diffuse,albedo"]);
        lumos_ok(&["merge", "p12.exr", "p1.exr", "p2.exr", "--partial", "--quiet"], &dir);
        lumos_ok(&["merge", "merged.pfm", "p3.exr", "p12.exr", "--quiet"], &dir);
        assert!(bytes(&dir.join("merged.pfm")) == bytes(&dir.join("full.pfm")), "{scene}: three parts");
        // A part holding every sample shows the full image in its RGB channels.
        run(&["--samples", "0..8", "-o", "all.exr"]);
        let (_, _, full) = read_pfm(&dir.join("full.pfm"));
        let (_, _, all) = read_pfm(&dir.join("all.exr"));
        assert!(full == all, "{scene}: the RGB of the 0..8 part is the image");
    }
}

#[test]
fn mismatched_parts_are_refused_by_name() {
    let dir = temp_dir("merge-errors");
    let render = |args: &[&str]| lumos_ok(&[&["render", "cornell-box", "--spp", "4", "--width", "16", "--height", "12", "--quiet"], args].concat(), &dir);
    render(&["--samples", "0..2", "-o", "a.exr"]);
    render(&["--samples", "1..4", "-o", "overlap.exr"]);
    render(&["--samples", "2..4", "-o", "seed.exr", "--seed", "9"]);
    let fails = |args: &[&str], expect: &[&str]| {
        let r = lumos(args, &dir);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {stderr}");
        for e in expect {
            assert!(stderr.contains(e), "{args:?}: `{e}` not in: {stderr}");
        }
        assert!(!dir.join("m.png").exists(), "no output on failure");
    };
    fails(&["merge", "m.png", "a.exr", "overlap.exr"], &["overlap.exr", "both films hold samples 1..2"]);
    fails(&["merge", "m.png", "a.exr", "seed.exr"], &["seed.exr", "another render"]);
    fails(&["merge", "m.png", "a.exr", "missing.exr"], &["missing.exr"]);
    std::fs::write(dir.join("junk.exr"), b"not an image").unwrap();
    fails(&["merge", "m.png", "a.exr", "junk.exr"], &["junk.exr"]);
    fails(&["render", "cornell-box", "--samples", "0..2", "-o", "m.png"], &["m.png", ".exr"]);
    fails(&["render", "cornell-box", "--samples", "3..3", "-o", "m.exr"], &["empty"]);
    fails(&["render", "cornell-box", "--spp", "4", "--seed", "9", "--width", "16", "--height", "12", "--resume", "a.exr", "-o", "m.png"], &["a.exr", "another render"]);
}

/// A render that takes about five seconds here, with checkpoints every 0.1 s.
fn checkpointed(extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = ["render", "cornell-box", "--spp", "512", "--width", "128", "--height", "96", "--threads", "2", "--quiet", "--checkpoint", "c.exr", "--checkpoint-every", "0.1"].iter().map(|s| s.to_string()).collect();
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn spawn(args: &[String], dir: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_lumos")).args(args).current_dir(dir).stderr(Stdio::piped()).spawn().expect("lumos starts")
}

/// The checkpointed render without its checkpoint, to `out`: its image and how long it took.
fn plain_render(dir: &Path, out: &str) -> (Vec<u8>, Duration) {
    let mut args = checkpointed(&["-o", out]);
    args.retain(|a| a != "--checkpoint" && a != "c.exr" && a != "--checkpoint-every" && a != "0.1");
    let start = Instant::now();
    lumos_ok(&args.iter().map(String::as_str).collect::<Vec<_>>(), dir);
    (bytes(&dir.join(out)), start.elapsed())
}

/// Waits until `path` exists (a first checkpoint), then `extra` more.
fn wait_for(path: &Path, extra: Duration) {
    let start = Instant::now();
    while !path.exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(extra);
}

/// Killed with SIGKILL at several moments and resumed (from the checkpoint, checkpointing
/// again, killed again once), the render gives the uninterrupted image bit for bit.
#[test]
fn killed_and_resumed_renders_equal_the_uninterrupted_one() {
    let dir = temp_dir("resume");
    let (reference, length) = plain_render(&dir, "reference.pfm");
    // The kill times, as fractions of the uninterrupted render's length (about 5 s here), so
    // that they fall inside the render on a faster or slower machine too.
    for (i, delays) in [[0.0, 0.0], [0.05, 0.0], [0.14, 0.06], [0.26, 0.04]].iter().enumerate() {
        let _ = std::fs::remove_file(dir.join("c.exr"));
        let out = format!("resumed{i}.pfm");
        let mut child = spawn(&checkpointed(&["-o", &out]), &dir);
        wait_for(&dir.join("c.exr"), length.mul_f64(delays[0]));
        child.kill().unwrap();
        assert!(!child.wait().unwrap().success(), "kill {i}: the render ended before it was killed");
        // Resumed, and killed once more a moment later.
        let mut child = spawn(&checkpointed(&["-o", &out, "--resume", "c.exr"]), &dir);
        std::thread::sleep(length.mul_f64(delays[1]));
        child.kill().unwrap();
        child.wait().unwrap();
        let args = checkpointed(&["-o", &out, "--resume", "c.exr"]);
        lumos_ok(&args.iter().map(String::as_str).collect::<Vec<_>>(), &dir);
        assert!(bytes(&dir.join(&out)) == reference, "kill {i} (after {delays:?} of the render): the resumed image differs");
    }
    assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")), "no temporary file is left");
}

/// SIGINT (and SIGTERM) stops the render at a pass boundary: exit status 130, the image of the
/// samples done (a valid file, not black) and the checkpoint (the one asked for, or one beside
/// the output), which resumes to the uninterrupted image.
#[cfg(unix)]
#[test]
fn sigint_and_sigterm_write_the_image_and_a_checkpoint_and_exit_130() {
    let dir = temp_dir("sigint");
    let (plain, length) = plain_render(&dir, "plain.pfm");
    for (checkpoint, resume_from, signal) in [(true, "c.exr", "-INT"), (false, "out.checkpoint.exr", "-TERM")] {
        let mut base = checkpointed(&[]);
        if !checkpoint {
            base.truncate(base.len() - 4);
        }
        let with = |extra: &[&str]| -> Vec<String> { base.iter().cloned().chain(extra.iter().map(|s| s.to_string())).collect() };
        let args = with(&["-o", "out.pfm"]);
        let _ = std::fs::remove_file(dir.join("c.exr"));
        let mut child = spawn(&args, &dir);
        // A quarter of the way through the render.
        std::thread::sleep(length.mul_f64(0.25));
        let pid = child.id().to_string();
        assert!(Command::new("kill").args([signal, &pid]).status().unwrap().success());
        let status = child.wait().unwrap();
        let mut stderr = String::new();
        std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
        assert_eq!(status.code(), Some(130), "{stderr}");
        assert!(stderr.contains("--resume"), "{stderr}");
        let (w, h, px) = read_pfm(&dir.join("out.pfm"));
        assert_eq!((w, h), (128, 96));
        assert!(px.iter().all(|v| v.is_finite()) && px.iter().any(|v| *v > 0.0));
        let partial = lumos_scene::partial::read_partial(&dir.join(resume_from)).unwrap();
        let done = partial.film.samples.count();
        assert!(done > 0 && done < 512, "{done} samples done");
        let resume = with(&["--resume", resume_from, "-o", "finished.pfm"]);
        lumos_ok(&resume.iter().map(String::as_str).collect::<Vec<_>>(), &dir);
        assert!(bytes(&dir.join("finished.pfm")) == plain, "checkpoint {checkpoint}");
    }
}

/// The render seconds the summary line reports, and its estimated RMSE if any.
fn summary(stderr: &str) -> (f64, Option<f64>, u64) {
    let seconds = stderr.split("render ").nth(1).and_then(|s| s.split(" s").next()).and_then(|s| s.parse().ok()).unwrap_or_else(|| panic!("no render time in {stderr}"));
    let rmse = stderr.split("estimated RMSE ").nth(1).and_then(|s| s.split([',', '\n']).next()).map(|s| s.trim().parse().unwrap());
    let spp = stderr.split(" spp").next().and_then(|s| s.rsplit(' ').next()).and_then(|s| s.parse().ok()).unwrap_or_else(|| panic!("no spp in {stderr}"));
    (seconds, rmse, spp)
}

/// `--time T` spends the budget and stops within 10 % of it plus one pass (passes aim at T/10
/// here; one may take up to twice that when the timing is noisy).
#[test]
fn a_time_budget_stops_within_ten_percent_plus_a_pass() {
    let dir = temp_dir("time");
    let budget = 2.0;
    let r = lumos_ok(&["render", "cornell-box", "--spp", "100000", "--width", "64", "--height", "48", "--time", "2", "-o", "t.png"], &dir);
    let stderr = String::from_utf8_lossy(&r.stderr);
    let (seconds, estimate, spp) = summary(&stderr);
    assert!(stderr.contains("time budget spent") && estimate.is_some_and(|e| e > 0.0), "the summary has the spp and the estimated error: {stderr}");
    assert!(seconds >= budget && seconds <= 1.1 * budget + 2.0 * budget / 10.0, "{seconds} s for a {budget} s budget: {stderr}");
    assert!(spp > 1 && spp < 100000, "{stderr}");
}

/// `--target-rmse E` stops once its estimate is at most E, and the image's real RMSE against a
/// render of many more samples is within 30 % of the estimate. For the path tracer (the
/// per-pixel variance) in one render, against 16 times as many samples (whose own noise adds
/// 1/16 to the MSE, taken out). For bdpt (two halves of the samples, which see its light
/// tracing) the error of one image is itself heavy-tailed (rare light paths: at ~125 spp the
/// real RMSE of single renders spreads from 0.03 to 0.06), so the test compares the mean over
/// six seeds of the real MSE with that of the estimated MSE. Both estimates assume independent
/// samples, which the `stratified` sampler's first samples of a 4096-spp render nearly are (a
/// random choice of cells); under the default `sobol` sampler any prefix of a pixel's samples
/// is a well-spread net and the real error falls faster: the estimate is then an upper bound
/// (tested too).
#[test]
fn a_target_rmse_is_reached_and_the_estimate_is_honest() {
    let dir = temp_dir("rmse");
    let rmse_of = |a: &str, b: &str| {
        let (_, _, image) = read_pfm(&dir.join(a));
        let (_, _, reference) = read_pfm(&dir.join(b));
        image.iter().zip(&reference).map(|(a, b)| ((a - b) as f64).powi(2)).sum::<f64>() / image.len() as f64
    };
    let target_with = |sampler: &str, integrator: &str, seed: &str, out: &str| {
        let r = lumos_ok(&["render", "cornell-box", "--width", "48", "--height", "36", "--threads", "2", "--integrator", integrator, "--seed", seed, "--spp", "4096", "--target-rmse", "0.05", "--sampler", sampler, "-o", out], &dir);
        let stderr = String::from_utf8_lossy(&r.stderr).into_owned();
        let (_, estimate, spp) = summary(&stderr);
        let estimate = estimate.unwrap_or_else(|| panic!("no estimate: {stderr}"));
        assert!(stderr.contains("target RMSE reached") && estimate <= 0.05, "{stderr}");
        (estimate, spp)
    };
    let target = |integrator: &str, seed: &str, out: &str| target_with("stratified", integrator, seed, out);
    let reference = |integrator: &str, spp: u64| {
        lumos_ok(&["render", "cornell-box", "--width", "48", "--height", "36", "--threads", "2", "--integrator", integrator, "--seed", "77", "--spp", &spp.to_string(), "--quiet", "-o", "ref.pfm"], &dir);
    };
    let (estimate, spp) = target("path", "0", "t.pfm");
    reference("path", 16 * spp);
    let real = (rmse_of("t.pfm", "ref.pfm") * 16.0 / 17.0).sqrt();
    eprintln!("path: real RMSE {real}, estimate {estimate}, {spp} spp");
    assert!((real / estimate - 1.0).abs() <= 0.3, "path: real RMSE {real} vs estimate {estimate} at {spp} spp");
    // The default sampler: the estimate is reached, and the real error is below it.
    let (estimate, spp) = target_with("sobol", "path", "0", "s.pfm");
    reference("path", 16 * spp);
    let real = (rmse_of("s.pfm", "ref.pfm") * 16.0 / 17.0).sqrt();
    eprintln!("path, sobol: real RMSE {real}, estimate {estimate}, {spp} spp");
    assert!(real <= estimate, "path, sobol: real RMSE {real} above the estimate {estimate} at {spp} spp");
    let runs: Vec<(f64, u64)> = (1..=6).map(|seed| target("bdpt", &seed.to_string(), &format!("b{seed}.pfm"))).collect();
    reference("bdpt", 2048);
    let mean_spp = runs.iter().map(|r| r.1 as f64).sum::<f64>() / 6.0;
    let real = ((1..=6).map(|seed| rmse_of(&format!("b{seed}.pfm"), "ref.pfm")).sum::<f64>() / 6.0 / (1.0 + mean_spp / 2048.0)).sqrt();
    let estimate = (runs.iter().map(|r| r.0 * r.0).sum::<f64>() / 6.0).sqrt();
    eprintln!("bdpt: real RMSE {real}, estimate {estimate} (six seeds, {mean_spp} spp on average)");
    assert!((real / estimate - 1.0).abs() <= 0.3, "bdpt: real RMSE {real} vs estimate {estimate} over six seeds");
}
