//! Photometric lights with real manufacturer files: flux against the lumens photometric tools
//! report, the frame and the candela interpolation in renders, and errors.

use lumos_scene::photometric::read_profile;
use std::path::Path;

fn data() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/photometric"))
}

/// Real IES files of RAB Lighting (tests/data/photometric/ORIGIN.md) with the luminaire lumens
/// Photometric Toolbox reports for each: our exact integral of the interpolated candela
/// distribution agrees within 0.5 %.
#[test]
fn flux_of_real_files_matches_published_lumens() {
    for (file, kind, lumens) in [
        ("rab-1.ies", "roadway, quadrilateral (0–90)", 9217.18),
        ("rab-2.ies", "roadway, bilateral (0–180), uneven γ steps", 5834.2),
        ("rab-3.ies", "indoor, asymmetric (0–360)", 13359.57),
        ("rab-4.ies", "indoor, bilateral (0–180), Latin-1 text", 5821.76),
        ("rab-5.ies", "indoor, quadrilateral (0–90)", 753.8),
        ("rab-6.ies", "indoor, asymmetric (0–360)", 9230.16),
        ("rab-7.ies", "downlight, axial (one plane)", 531.98),
        ("rab-8.ies", "wall pack, bilateral (0–180), 199 γ angles", 828.32),
    ] {
        let p = read_profile(file, data(), "lights[0].profile").unwrap_or_else(|e| panic!("{file}: {e}"));
        let flux = p.flux_lm();
        eprintln!("{file} ({kind}): {flux:.2} lm, published {lumens}");
        assert!((flux / lumens - 1.0).abs() < 0.005, "{file} ({kind}): {flux:.2} lm, published {lumens}");
    }
}

/// Real EULUMDAT files of LEDVANCE floodlights (ORIGIN.md): the luminaire flux they publish is
/// the lamp flux × the light output ratio (LORL) of the header; the integral of their
/// intensities (cd/klm × lamp klm) agrees within 0.5 %.
#[test]
fn flux_of_real_eulumdat_files_matches_their_light_output_ratio() {
    for (file, kind, lamp_lm, lorl) in [
        ("ledvance-fl-max-lum-900w-asym.ldt", "floodlight, asymmetric 50°×110° (Isym 0)", 123000.0, 99.8),
        ("ledvance-fl-max-lum-600w-sym60.ldt", "floodlight, symmetric 60° (Isym 0)", 80500.0, 99.9),
    ] {
        let p = read_profile(file, data(), "lights[0].profile").unwrap_or_else(|e| panic!("{file}: {e}"));
        let (flux, published) = (p.flux_lm(), lamp_lm * lorl / 100.0);
        eprintln!("{file} ({kind}): {flux:.1} lm, published {published}");
        assert!((flux / published - 1.0).abs() < 0.005, "{file} ({kind}): {flux:.1} lm, published {published}");
    }
}

/// A real type B file is refused with its file, line and reason.
#[test]
fn a_real_type_b_file_is_refused_with_its_line() {
    let e = read_profile("rab-flood-type-b.ies", data(), "lights[1].profile").unwrap_err();
    let text = e.to_string();
    assert_eq!(e.path, "lights[1].profile");
    assert!(text.contains("rab-flood-type-b.ies:29:1: type B photometry is not supported"), "{text}");
    let missing = read_profile("nowhere.ies", data(), "lights[0].profile").unwrap_err().to_string();
    assert!(missing.starts_with("lights[0].profile: cannot read the profile") && missing.contains("nowhere.ies"), "{missing}");
    let unknown = read_profile("builtin:nothing", data(), "lights[0].profile").unwrap_err().to_string();
    assert!(unknown.contains("unknown built-in profile `nothing`; expected one of builtin:downlight"), "{unknown}");
}
