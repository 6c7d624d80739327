//! `lumos validate` (issue #23, docs/validation.md): the quick suite passes on this machine,
//! every case within its tolerance and no Monte Carlo value exactly its expected one; a
//! deliberately wrong build (`LUMOS_PERTURB`) fails the cases of the model it breaks, with exit
//! status 1. The report is kept under target/lumos-validation (CI's artifact).

mod common;

use common::temp_dir;
use std::path::PathBuf;
use std::process::Command;

/// Runs `lumos validate --quick --json` with `perturb` (or none) writing its report to `out`;
/// (exit code, the JSON).
fn validate(perturb: Option<&str>, out: &std::path::Path) -> (i32, serde_json::Value) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lumos"));
    c.args(["validate", "--quick", "--json", "--out"]).arg(out);
    match perturb {
        Some(p) => c.env("LUMOS_PERTURB", p),
        None => c.env_remove("LUMOS_PERTURB"),
    };
    let r = c.output().expect("lumos runs");
    let json = serde_json::from_slice(&r.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&r.stderr)));
    (r.status.code().unwrap_or(-1), json)
}

/// The cases every run lists (the suite may grow; these may not disappear).
const CASES: [&str; 23] = [
    "ambient", "lambert-cosine", "inverse-square", "spot-factor", "phong-lobe", "emission", "combined-equation", "linearity", "terms-sum",
    "point-source-plane", "rectangle-source", "disc-source", "penumbra", "sphere-interreflection", "furnace", "fresnel", "slab-series", "mirror-series", "mirrored-lamp", "cornell-box", "photometric-flux", "blackbody-locus", "path-equals-local",
];

#[test]
fn the_quick_suite_passes_with_every_case_within_its_tolerance() {
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/lumos-validation");
    let (code, v) = validate(None, &out);
    let cases = v["cases"].as_array().expect("cases");
    let ids: Vec<&str> = cases.iter().map(|c| c["id"].as_str().unwrap()).collect();
    for id in CASES {
        assert!(ids.contains(&id), "{id} missing from {ids:?}");
    }
    for c in cases {
        let points = c["points"].as_array().unwrap_or_else(|| panic!("{}: {}", c["id"], c["error"]));
        assert!(!points.is_empty(), "{}", c["id"]);
        for p in points {
            let (e, m, t) = (p["expected"].as_f64().unwrap(), p["measured"].as_f64().unwrap(), p["tolerance"].as_f64().unwrap());
            assert!((m - e).abs() <= t, "{}: {p}", c["id"]);
            assert!(t > 0.0, "{}: a tolerance of 0", c["id"]);
        }
        for key in ["checks", "formula", "tolerance_source", "family", "title"] {
            assert!(c[key].as_str().is_some_and(|s| !s.is_empty()), "{}: {key}", c["id"]);
        }
        if c["monte_carlo"] == true {
            // A Monte Carlo estimate equal to its expected value to the last bit would mean the
            // case measured nothing (an umbra's exact zero aside).
            assert!(points.iter().any(|p| p["measured"] != p["expected"]), "{}: every measured value equals its expected one", c["id"]);
            assert!(points.iter().filter(|p| p["expected"].as_f64() != Some(0.0)).all(|p| p["measured"] != p["expected"]), "{}", c["id"]);
        }
    }
    assert_eq!((code, &v["ok"], &v["perturbation"]), (0, &serde_json::json!(true), &serde_json::json!("none")));
    assert!(v["machine"]["threads"].as_u64().unwrap() >= 1 && v["seconds"].as_f64().unwrap() > 0.0);
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for id in CASES {
        assert!(html.contains(&format!(r#"<section id="{id}">"#)), "{id} has no section");
    }
    assert_eq!(html.matches("<svg").count(), cases.len(), "a plot per case");
}

/// Each deliberate error fails the cases of the model it breaks, and only cases that use that
/// model; the exit status is 1.
#[test]
fn deliberately_wrong_models_are_caught() {
    let dir = temp_dir("validate-perturbed");
    for (perturb, must_fail, must_pass) in [
        ("phong-exponent", &["phong-lobe", "combined-equation"][..], &["ambient", "lambert-cosine", "inverse-square", "furnace"][..]),
        ("lambert-cosine", &["lambert-cosine", "spot-factor", "combined-equation"][..], &["ambient", "phong-lobe", "emission", "fresnel"][..]),
        ("inverse-distance", &["inverse-square", "spot-factor", "point-source-plane", "combined-equation"][..], &["ambient", "lambert-cosine", "phong-lobe", "rectangle-source"][..]),
    ] {
        let (code, v) = validate(Some(perturb), &dir);
        assert_eq!((code, &v["ok"], v["perturbation"].as_str()), (1, &serde_json::json!(false), Some(perturb)));
        let pass = |id: &str| v["cases"].as_array().unwrap().iter().find(|c| c["id"] == id).unwrap_or_else(|| panic!("{id}"))["pass"] == true;
        for id in must_fail {
            assert!(!pass(id), "{perturb}: {id} should fail");
        }
        for id in must_pass {
            assert!(pass(id), "{perturb}: {id} should pass");
        }
        let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
        assert!(html.contains("LUMOS_PERTURB=") && html.contains("FAIL"));
    }
}
