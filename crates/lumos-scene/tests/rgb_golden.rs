//! RGB mode stays bit for bit what it was before spectral rendering existed: every scene in
//! scenes/ rendered small with each integrator (and the per-term images) hashes to the value
//! recorded in tests/data/rgb-golden.txt (scenes that ask for spectral mode rendered in RGB mode).
//! The lines of the scenes that existed then were written by this test at commit e602f78,
//! the last commit before spectral mode (`LUMOS_BLESS=1 cargo test -p lumos-scene --test
//! rgb_golden` rewrites it; do that only for a change meant to alter RGB images, and say so).
//! Blessed again for issue #17: the `bdpt` lines, the new `mirrored-lamp` and `pool`, and
//! `caustic`, whose area light became a point light; every other line is unchanged.
//! Blessed again for issue #22: the lines of the new `exposure-bracket` and `white-balance`
//! only (the camera's response at its defaults leaves every image bit for bit).
//! Blessed again for issue #20: `refraction whitted` only, where small scenes began to be traced
//! without their BVH (`SmallScene`). The glass slab's bottom face lies in the floor's plane, and
//! rays that meet both there (3 of its 432 pixels) take the other of the two coincident hits: the
//! two surfaces are tested in another order, and equal or one-ulp-apart hits go to the one tested
//! first or last, as in a BVH whose leaves are ordered otherwise.

mod common;

use lumos_scene::desc::IntegratorDesc;
use lumos_scene::{load_file, Overrides};
use std::path::{Path, PathBuf};

/// FNV-1a over the bits of every channel of every layer.
fn hash(layers: &[&[lumos_core::color::Color]]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for layer in layers {
        for c in layer.iter() {
            for v in c.to_array() {
                for b in v.to_bits().to_le_bytes() {
                    h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
                }
            }
        }
    }
    h
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn golden_lines() -> Vec<String> {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(root().join("scenes")).unwrap().map(|e| e.unwrap().path()).filter(|p| p.extension().is_some_and(|e| e == "json")).collect();
    scenes.sort();
    let mut lines = Vec::new();
    for scene in &scenes {
        let name = scene.file_stem().unwrap().to_string_lossy().to_string();
        for integrator in [IntegratorDesc::Local, IntegratorDesc::Whitted, IntegratorDesc::Path, IntegratorDesc::Bdpt] {
            let overrides = Overrides { width: Some(24), height: Some(18), spp: Some(4), seed: Some(3), integrator: Some(integrator), spectral: Some(false), ..Default::default() };
            let loaded = load_file(scene, &overrides).unwrap_or_else(|e| panic!("{e}"));
            let out = common::render_loaded(&loaded, true);
            let terms = out.terms.as_ref().unwrap();
            let mut layers: Vec<&[lumos_core::color::Color]> = vec![&out.beauty];
            // The terms (the denoiser's features after them are no radiance, and newer).
            layers.extend(terms.iter().take(lumos_core::integrator::TERM_NAMES.len()).map(Vec::as_slice));
            lines.push(format!("{name} {} {:016x}", integrator.name(), hash(&layers)));
        }
    }
    lines
}

#[test]
fn rgb_images_are_unchanged() {
    let file = root().join("tests/data/rgb-golden.txt");
    let lines = golden_lines();
    if std::env::var_os("LUMOS_BLESS").is_some() {
        std::fs::write(&file, lines.join("\n") + "\n").unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&file).unwrap();
    let expected: Vec<&str> = expected.lines().collect();
    let mismatched: Vec<String> = lines.iter().filter(|l| !expected.contains(&l.as_str())).cloned().collect();
    assert!(mismatched.is_empty(), "RGB images changed (scene integrator hash), expected as in {}:\n{}", file.display(), mismatched.join("\n"));
    assert_eq!(lines.len(), expected.len(), "one line per scene and integrator");
}
