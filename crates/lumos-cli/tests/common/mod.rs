//! Helpers shared by the CLI's integration tests: run the built `lumos`, scratch directories,
//! and reading its images back.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the built `lumos` with `args` in `dir`.
pub fn lumos(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lumos")).args(args).current_dir(dir).output().expect("lumos runs")
}

/// Runs lumos and asserts that it succeeded (its arguments and stderr in the failure message).
pub fn lumos_ok(args: &[&str], dir: &Path) -> Output {
    let r = lumos(args, dir);
    assert!(r.status.success(), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
    r
}

/// An empty scratch directory named after the test process and `name`.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lumos-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Reads an image written by lumos (PFM: bottom row first on disk) as top-row-first RGB floats.
pub fn read_pfm(path: &Path) -> (usize, usize, Vec<f32>) {
    let image = lumos_scene::image_io::read_image(path).unwrap_or_else(|e| panic!("{e}"));
    (image.width, image.height, image.data)
}
