//! Every committed fuzz input, replayed through its target on the stable toolchain: the
//! minimised corpora (`fuzz/corpus/<target>/`) and the inputs of past findings
//! (`fuzz/regressions/<target>/`, each fixed). A panic fails the test and names the file; an
//! abort or a hang fails the test binary. The targets are `lumos_scene::fuzzing`'s functions,
//! the same the cargo-fuzz binaries call (fuzz/README.md).

use lumos_scene::fuzzing::TARGETS;
use std::path::Path;

fn replay(folder: &str) -> usize {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz").join(folder);
    let mut count = 0;
    for (name, target) in TARGETS {
        let dir = root.join(name);
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        let mut files: Vec<_> = entries.flatten().map(|e| e.path()).filter(|p| p.is_file()).collect();
        files.sort();
        for file in files {
            let data = std::fs::read(&file).unwrap();
            if std::panic::catch_unwind(|| target(&data)).is_err() {
                panic!("fuzz target {name} panicked on {}", file.display());
            }
            count += 1;
        }
    }
    count
}

#[test]
fn corpora_replay_without_a_panic() {
    // Every target has a corpus, seeded at least by the inputs fuzz_seeds writes.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    for (name, _) in TARGETS {
        let n = std::fs::read_dir(root.join(name)).map_or(0, |d| d.count());
        assert!(n >= 2, "fuzz/corpus/{name} holds {n} inputs");
    }
    let n = replay("corpus");
    eprintln!("{n} corpus inputs replayed");
}

#[test]
fn past_findings_stay_fixed() {
    let n = replay("regressions");
    eprintln!("{n} regression inputs replayed");
}
