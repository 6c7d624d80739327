//! Photometric data: IES LM-63 and EULUMDAT files read into a candela distribution in type C
//! photometry ([`Photometry`], lumos-core), with the formats' symmetries expanded. The
//! `photometric` light places it in a scene (docs/photometric.md).

use std::path::Path;

use crate::error::SceneError;
pub use lumos_core::light::Photometry;

/// The profiles shipped with lumos, named `builtin:NAME` in a scene: real manufacturer files
/// (tests/data/photometric/ORIGIN.md says where each comes from).
pub const BUILTIN: &[(&str, &[u8])] = &[
    ("downlight", include_bytes!("../../../tests/data/photometric/rab-7.ies")),
    ("asymmetric", include_bytes!("../../../tests/data/photometric/rab-3.ies")),
    ("wallpack", include_bytes!("../../../tests/data/photometric/rab-8.ies")),
];

/// A profile file's bytes as text: UTF-8, or Latin-1 when they are not (as manufacturers'
/// files often are).
pub(crate) fn profile_text(bytes: Vec<u8>) -> String {
    String::from_utf8(bytes).unwrap_or_else(|e| e.into_bytes().iter().map(|&b| b as char).collect())
}

/// Reads the profile a scene describes (a name as [`read_profile`] reads it, or the text of an
/// IES or EULUMDAT file inline, exactly one); errors carry `json_path`.
pub fn profile_of(desc: &crate::desc::ProfileDesc, base_dir: &Path, json_path: &str) -> Result<Photometry, SceneError> {
    use crate::desc::{InlineProfile, ProfileDesc};
    match desc {
        ProfileDesc::File(name) => read_profile(name, base_dir, json_path),
        ProfileDesc::Inline(InlineProfile { ies: Some(text), ldt: None }) => parse_ies(text, Path::new("<inline IES text>")).map_err(|e| SceneError::at(json_path, e.to_string())),
        ProfileDesc::Inline(InlineProfile { ies: None, ldt: Some(text) }) => parse_ldt(text, Path::new("<inline EULUMDAT text>")).map_err(|e| SceneError::at(json_path, e.to_string())),
        ProfileDesc::Inline(_) => Err(SceneError::at(json_path, "expected exactly one of `ies` or `ldt` (the text of a profile file)")),
    }
}

/// Reads the profile a scene names: `builtin:NAME` or a file resolved against `base_dir`,
/// EULUMDAT when its extension is `.ldt`, else IES. Text that is not UTF-8 is read as Latin-1
/// (as manufacturers' files often are). Errors carry `json_path` and name the file and line.
pub fn read_profile(name: &str, base_dir: &Path, json_path: &str) -> Result<Photometry, SceneError> {
    let fail = |m: String| SceneError::at(json_path, m);
    let (file, bytes) = match name.strip_prefix("builtin:") {
        Some(b) => match BUILTIN.iter().find(|(n, _)| *n == b) {
            Some((_, bytes)) => (Path::new(name).to_path_buf(), bytes.to_vec()),
            None => return Err(fail(format!("unknown built-in profile `{b}`; expected one of {}", BUILTIN.iter().map(|(n, _)| format!("builtin:{n}")).collect::<Vec<_>>().join(", ")))),
        },
        None => {
            let file = base_dir.join(name);
            let bytes = std::fs::read(&file).map_err(|e| fail(format!("cannot read the profile `{}`: {e}", file.display())))?;
            (file, bytes)
        }
    };
    let text = profile_text(bytes);
    let ldt = file.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("ldt"));
    let parsed = if ldt { parse_ldt(&text, &file) } else { parse_ies(&text, &file) };
    parsed.map_err(|e| fail(e.to_string()))
}

/// Whitespace- or comma-separated numbers with the line each came from.
struct Numbers<'a> {
    items: Vec<(f64, usize, &'a str)>,
    at: usize,
    last_line: usize,
}

impl<'a> Numbers<'a> {
    fn next(&mut self, what: &str) -> Result<(f64, usize), (usize, String)> {
        match self.items.get(self.at) {
            Some(&(v, line, text)) => {
                self.at += 1;
                if v.is_finite() { Ok((v, line)) } else { Err((line, format!("expected {what} (a finite number), found `{text}`"))) }
            }
            None => Err((self.last_line, format!("the file ends before {what}"))),
        }
    }
    /// `rows` × `cols` values ≥ 0 (`what`: one value, all of them), each times `scale`.
    fn table(&mut self, rows: usize, cols: usize, what: (&str, &str), scale: f64) -> Result<Vec<Vec<f64>>, (usize, String)> {
        let mut table = Vec::with_capacity(rows);
        for _ in 0..rows {
            let mut row = Vec::with_capacity(cols);
            for _ in 0..cols {
                let (v, line) = self.next(what.0)?;
                if v < 0.0 {
                    return Err((line, format!("expected {} >= 0, found {v}", what.1)));
                }
                row.push(v * scale);
            }
            table.push(row);
        }
        Ok(table)
    }
    /// An error at the first value left after `what`.
    fn finish(&self, what: &str) -> Result<(), (usize, String)> {
        match self.items.get(self.at) {
            Some(&(_, line, t)) => Err((line, format!("unexpected `{t}` after {what}"))),
            None => Ok(()),
        }
    }
    fn count(&mut self, what: &str, max: usize) -> Result<usize, (usize, String)> {
        let (v, line) = self.next(what)?;
        if v.fract() != 0.0 || v < 1.0 || v > max as f64 {
            return Err((line, format!("expected {what}: a whole number in 1..={max}, found {v}")));
        }
        Ok(v as usize)
    }
}

/// A reader's (line, message) as an error naming `file` and the line.
fn located(file: &Path, (line, message): (usize, String)) -> SceneError {
    SceneError { file: Some(file.to_path_buf()), position: Some((line, 1)), path: String::new(), message }
}

/// Reads an IES LM-63 file (1986, 1991, 1995, 2002, 2019): keywords, `TILT=NONE`, type C
/// photometry. `TILT=INCLUDE` or a tilt file, and type A or B photometry, are refused with a
/// message. Errors name the file and line.
pub fn parse_ies(text: &str, file: &Path) -> Result<Photometry, SceneError> {
    parse_ies_lines(text).map_err(|e| located(file, e))
}

fn parse_ies_lines(text: &str) -> Result<Photometry, (usize, String)> {
    let lines: Vec<&str> = text.lines().collect();
    // Header: an optional format line, keyword lines, then TILT=.
    let tilt = lines.iter().position(|l| l.trim_start().to_ascii_uppercase().starts_with("TILT")).ok_or((lines.len().max(1), "no `TILT=` line: not an IES LM-63 file".to_string()))?;
    let value = lines[tilt].trim_start()[4..].trim_start().trim_start_matches('=').trim();
    match value.to_ascii_uppercase().as_str() {
        "NONE" => {}
        "INCLUDE" => return Err((tilt + 1, "TILT=INCLUDE (lamp tilt factors) is not supported: give a file with TILT=NONE".into())),
        _ => return Err((tilt + 1, format!("a tilt file (TILT={value}) is not supported: give a file with TILT=NONE"))),
    }
    let mut items = Vec::new();
    for (i, l) in lines.iter().enumerate().skip(tilt + 1) {
        for t in l.split(|c: char| c.is_whitespace() || c == ',').filter(|t| !t.is_empty()) {
            items.push((t.parse::<f64>().unwrap_or(f64::NAN), i + 1, t));
        }
    }
    let mut n = Numbers { items, at: 0, last_line: lines.len().max(1) };
    n.next("the number of lamps")?;
    n.next("the lumens per lamp")?;
    let (multiplier, line) = n.next("the candela multiplier")?;
    if multiplier < 0.0 {
        return Err((line, format!("expected a candela multiplier >= 0, found {multiplier}")));
    }
    let vertical = n.count("the number of vertical angles", 10_000)?;
    let horizontal = n.count("the number of horizontal angles", 10_000)?;
    let (kind, line) = n.next("the photometric type")?;
    match kind as i64 {
        1 if kind == 1.0 => {}
        2 | 3 if kind.fract() == 0.0 => return Err((line, format!("type {} photometry is not supported: only type C (1)", if kind == 2.0 { "B" } else { "A" }))),
        _ => return Err((line, format!("expected a photometric type 1, 2 or 3, found {kind}"))),
    }
    for what in ["the units type", "the width", "the length", "the height"] {
        n.next(what)?;
    }
    let (ballast, line) = n.next("the ballast factor")?;
    if ballast < 0.0 {
        return Err((line, format!("expected a ballast factor >= 0, found {ballast}")));
    }
    n.next("the ballast-lamp photometric factor (future use)")?;
    n.next("the input watts")?;
    let angles = |n: &mut Numbers, count: usize, what: &str, lo: f64, hi: f64| -> Result<Vec<f64>, (usize, String)> {
        let mut v = Vec::with_capacity(count);
        for k in 0..count {
            let (a, line) = n.next(what)?;
            if !(lo..=hi).contains(&a) {
                return Err((line, format!("expected {what} in [{lo}, {hi}] degrees, found {a}")));
            }
            if v.last().is_some_and(|&p| a <= p) {
                return Err((line, format!("expected {what} in increasing order, found {a} after {}", v[k - 1])));
            }
            v.push(a);
        }
        Ok(v)
    };
    let gamma = angles(&mut n, vertical, "vertical angles", 0.0, 180.0)?;
    let c = angles(&mut n, horizontal, "horizontal angles", 0.0, 360.0)?;
    let candela = n.table(horizontal, vertical, ("a candela value", "candela values"), multiplier * ballast)?;
    n.finish(&format!("the candela table ({horizontal} × {vertical} values)"))?;
    expand(c, gamma, candela).map_err(|m| (tilt + 1, m))
}

/// The symmetries of type C files, by their horizontal angles (LM-63): one plane 0 (axial),
/// 0–90 (quadrants), 0–180 (bilateral about 0–180), 90–270 (bilateral about 90–270), 0–360.
/// The result covers C = 0…360 (or is one plane).
fn expand(c: Vec<f64>, gamma: Vec<f64>, candela: Vec<Vec<f64>>) -> Result<Photometry, String> {
    let (first, last) = (c[0], *c.last().expect("at least one plane"));
    if c.len() == 1 {
        return if first == 0.0 { Ok(Photometry { c, gamma, candela }) } else { Err(format!("a single horizontal angle must be 0 (axial symmetry), found {first}")) };
    }
    let mirror = |c: &[f64], rows: &[Vec<f64>], about: f64| -> (Vec<f64>, Vec<Vec<f64>>) {
        // Planes about+d from about−d (d > 0), appended in increasing order.
        let mut cs = c.to_vec();
        let mut rs = rows.to_vec();
        for (a, r) in c.iter().zip(rows).rev() {
            let m = 2.0 * about - a;
            if m > *cs.last().unwrap() + 1e-9 {
                cs.push(m);
                rs.push(r.clone());
            }
        }
        (cs, rs)
    };
    let (c, rows) = match (first, last) {
        (f, l) if f == 0.0 && l == 90.0 => {
            let (c, r) = mirror(&c, &candela, 90.0);
            mirror(&c, &r, 180.0)
        }
        (f, l) if f == 0.0 && l == 180.0 => mirror(&c, &candela, 180.0),
        (f, l) if f == 90.0 && l == 270.0 => {
            // C in 90…270 mirrored about the 90–270 plane: C ↦ 180 − C (mod 360) fills 270…450.
            let mut cs: Vec<f64> = Vec::new();
            let mut rs: Vec<Vec<f64>> = Vec::new();
            for (a, r) in c.iter().zip(&candela).rev() {
                let m = 180.0 - a;
                let m = if m < 0.0 { m + 360.0 } else { m };
                if m <= 90.0 {
                    cs.push(m);
                    rs.push(r.clone());
                }
            }
            // cs now runs 0…90 (from 180 − 180 … 180 − 90); then 90…270 as given, then 270…360.
            let (mut out_c, mut out_r) = (cs, rs);
            for (a, r) in c.iter().zip(&candela) {
                if *a > *out_c.last().unwrap_or(&-1.0) + 1e-9 {
                    out_c.push(*a);
                    out_r.push(r.clone());
                }
            }
            for (a, r) in c.iter().zip(&candela).rev() {
                let m = 540.0 - a;
                if m <= 360.0 && m > *out_c.last().unwrap() + 1e-9 {
                    out_c.push(m);
                    out_r.push(r.clone());
                }
            }
            (out_c, out_r)
        }
        (f, l) if f == 0.0 && l == 360.0 => (c, candela),
        (f, l) => return Err(format!("horizontal angles from {f} to {l}: expected 0, 0–90, 0–180, 90–270 or 0–360 (type C symmetries)")),
    };
    Ok(Photometry { c, gamma, candela: rows })
}

/// Reads a EULUMDAT (`.ldt`) file: the fixed header lines, the lamp sets, the C and γ angles and
/// the intensities in cd/klm, which become candela × (the first lamp set's total flux) / 1000.
/// The symmetry indicator Isym 0–4 says which C planes the file holds (all; one, axially
/// symmetric; C0–C180; C270–C90 through 0; C0–C90). Errors name the file and line.
pub fn parse_ldt(text: &str, file: &Path) -> Result<Photometry, SceneError> {
    parse_ldt_lines(text).map_err(|e| located(file, e))
}

fn parse_ldt_lines(text: &str) -> Result<Photometry, (usize, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let line = |i: usize| -> Result<&str, (usize, String)> { lines.get(i).map(|l| l.trim()).ok_or((lines.len().max(1), format!("the file ends at line {}; a EULUMDAT header has at least 26 lines", lines.len()))) };
    let number = |i: usize, what: &str| -> Result<f64, (usize, String)> {
        let t = line(i)?;
        match t.replace(',', ".").parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err((i + 1, format!("expected {what} (a number), found `{t}`"))),
        }
    };
    let whole = |i: usize, what: &str, lo: f64, hi: f64| -> Result<usize, (usize, String)> {
        let v = number(i, what)?;
        if v.fract() != 0.0 || v < lo || v > hi {
            return Err((i + 1, format!("expected {what}: a whole number in {lo}..={hi}, found {v}")));
        }
        Ok(v as usize)
    };
    // Lines (1-based): 3 Isym, 4 Mc, 6 Ng, 26 number of lamp sets, then 6 lines per set
    // (lamps, type, total flux, colour, CRI, watts), 10 direct ratios, Mc C angles, Ng γ angles,
    // the intensities.
    let isym = whole(2, "the symmetry indicator Isym", 0.0, 4.0)?;
    let mc = whole(3, "the number of C planes Mc", 1.0, 3600.0)?;
    let ng = whole(5, "the number of intensities per C plane Ng", 1.0, 3600.0)?;
    let sets = whole(25, "the number of lamp sets", 1.0, 20.0)?;
    let flux = number(26 + 2 * sets, "the first lamp set's total luminous flux (lm)")?;
    if flux < 0.0 {
        return Err((27 + 2 * sets, format!("expected a lamp flux >= 0, found {flux}")));
    }
    // The values after the lamp sets and direct ratios, with their lines.
    let start = 26 + 6 * sets + 10;
    let mut items = Vec::new();
    for (i, l) in lines.iter().enumerate().skip(start) {
        for t in l.split_whitespace() {
            items.push((t.replace(',', ".").parse::<f64>().unwrap_or(f64::NAN), i + 1, t));
        }
    }
    let mut n = Numbers { items, at: 0, last_line: lines.len().max(1) };
    let mut angles = |count: usize, what: &str, hi: f64| -> Result<Vec<f64>, (usize, String)> {
        let mut v: Vec<f64> = Vec::with_capacity(count);
        for _ in 0..count {
            let (a, line) = n.next(what)?;
            if !(0.0..=hi).contains(&a) || v.last().is_some_and(|&p| a <= p) {
                return Err((line, format!("expected {what} increasing in [0, {hi}] degrees, found {a}")));
            }
            v.push(a);
        }
        Ok(v)
    };
    let c_all = angles(mc, "C angles", 360.0)?;
    let gamma = angles(ng, "γ angles", 180.0)?;
    // Which planes the file holds (EULUMDAT: Mc1..Mc2, 1-based, wrapping for Isym 3).
    let planes: Vec<usize> = match isym {
        0 => (0..mc).collect(),
        1 => vec![0],
        2 => (0..=mc / 2).collect(),
        3 => (0..=mc / 2).map(|k| (3 * mc / 4 + k) % mc).collect(),
        _ => (0..=mc / 4).collect(),
    };
    if planes.iter().any(|&p| p >= mc) || (isym >= 2 && mc % 4 != 0) {
        return Err((4, format!("Mc = {mc} C planes cannot hold symmetry {isym} (expected a multiple of 4)")));
    }
    let scale = flux / 1000.0;
    let rows = n.table(planes.len(), ng, ("an intensity (cd/klm)", "intensities"), scale)?;
    n.finish(&format!("the intensities ({} planes × {ng})", planes.len()))?;
    let c: Vec<f64> = planes.iter().map(|&p| c_all[p]).collect();
    let err = |m: String| (4usize, m);
    match isym {
        1 => Ok(Photometry { c: vec![0.0], gamma, candela: rows }),
        0 => {
            let (mut c, mut rows) = (c, rows);
            if c[0] != 0.0 {
                return Err((start + 1, format!("expected the C angles to start at 0, found {}", c[0])));
            }
            if *c.last().unwrap() < 360.0 {
                c.push(360.0);
                rows.push(rows[0].clone());
            }
            Ok(Photometry { c, gamma, candela: rows })
        }
        3 => {
            // Planes C270…C360/C0…C90 mirrored into 90…270 (C ↦ 180 − C), then expanded.
            let mut pairs: Vec<(f64, Vec<f64>)> = c.iter().zip(rows).map(|(a, r)| ((180.0 - a).rem_euclid(360.0), r)).collect();
            pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
            let (c, rows): (Vec<f64>, Vec<Vec<f64>>) = pairs.into_iter().unzip();
            expand(c, gamma, rows).map_err(err)
        }
        _ => expand(c, gamma, rows).map_err(err),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ies(body: &str) -> Result<Photometry, (usize, String)> {
        parse_ies_lines(body)
    }

    #[test]
    fn an_isotropic_axial_source_has_flux_4_pi_i() {
        // 1000 cd in every direction (γ 0–180, one plane), multiplier 2, ballast 0.5.
        let p = ies("IESNA:LM-63-2002\n[TEST] isotropic\nTILT=NONE\n1 -1 2 3 1 1 2 0 0 0\n0.5 1 10\n0 90 180\n0\n1000 1000 1000\n").unwrap();
        assert!((p.candela(37.0, 123.0) - 1000.0).abs() < 1e-9);
        let flux = p.flux_lm();
        assert!((flux / (4.0 * std::f64::consts::PI * 1000.0) - 1.0).abs() < 1e-4, "{flux}");
    }

    #[test]
    fn a_cosine_downlight_has_flux_pi_i0() {
        // I(γ) = I0·cos γ below the horizon (a Lambertian emitter facing down): flux π·I0. Values
        // spread over lines and separated by commas, CRLF, a 1986 file (no format line).
        let gammas: Vec<f64> = (0..=90).map(f64::from).collect();
        let values: Vec<String> = gammas.iter().map(|g| format!("{:.6}", 500.0 * g.to_radians().cos())).collect();
        let text = format!("TILT=NONE\r\n1 1000 1 {} 1 1 2 0 0 0\r\n1 1 0\r\n{}\r\n0\r\n{}\r\n", gammas.len(), gammas.iter().map(|g| g.to_string()).collect::<Vec<_>>().join(",\r\n"), values.join(", "));
        let p = ies(&text).unwrap();
        assert_eq!(p.candela(0.0, 120.0), 0.0, "nothing above the γ range");
        let flux = p.flux_lm();
        assert!((flux / (std::f64::consts::PI * 500.0) - 1.0).abs() < 2e-4, "{flux}");
    }

    /// The same data under the header of every LM-63 edition (1986: none; 1991: `IESNA91`;
    /// 1995, 2002, 2019 with keywords and `[MORE]` continuations) reads the same.
    #[test]
    fn every_edition_s_header_reads_the_same() {
        let body = "TILT=NONE\n1 1000 1 3 1 1 2 0.1 0.1 0\n1 1 12\n0 45 90\n0\n300 200 0\n";
        let first = ies(body).unwrap();
        for header in [
            "IESNA91\n[TEST] 123\n[MANUFAC] lumos\n",
            "IESNA:LM-63-1995\n[TEST] 123\n[LUMINAIRE] a luminaire whose description\n[MORE] continues here\n",
            "IESNA:LM-63-2002\n[TEST] 123\n[_ABSOLUTELUMENS] 1000\n[MORE] more\n",
            "IES:LM-63-2019\n[TEST] 123\n[TESTLAB] lab\n[ISSUEDATE] 2024-01-01\n[MANUFAC] lumos\n[FILEGENINFO] generated\n[MORE] by a test\n",
        ] {
            assert_eq!(ies(&format!("{header}{body}")).unwrap(), first, "{header}");
            assert_eq!(ies(&format!("{header}{body}").replace('\n', "\r\n")).unwrap(), first, "{header} with CRLF");
        }
        assert_eq!(first.candela(0.0, 22.5), 250.0);
    }

    #[test]
    fn quadrant_and_bilateral_files_expand_to_the_full_circle() {
        // C 0–90 with I = 100 + C: mirrored to 90–180 and then 180–360.
        let p = ies("TILT=NONE\n1 1000 1 2 3 1 1 0 0 0\n1 1 0\n0 90\n0 45 90\n100 100 145 145 190 190\n").unwrap();
        assert_eq!(p.c, vec![0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0, 360.0]);
        for (c, want) in [(30.0, 130.0), (150.0, 130.0), (210.0, 130.0), (330.0, 130.0), (90.0, 190.0), (270.0, 190.0)] {
            assert!((p.candela(c, 45.0) - want).abs() < 1e-9, "C {c}: {}", p.candela(c, 45.0));
        }
        // 0–180 mirrored about the 0–180 plane: C ↦ 360 − C.
        let b = ies("TILT=NONE\n1 1000 1 2 3 1 1 0 0 0\n1 1 0\n0 90\n0 90 180\n1 1 2 2 3 3\n").unwrap();
        assert!((b.candela(270.0, 0.0) - 2.0).abs() < 1e-12 && (b.candela(300.0, 0.0) - b.candela(60.0, 0.0)).abs() < 1e-12);
        // 90–270 mirrored about the 90–270 plane: C ↦ 180 − C.
        let m = ies("TILT=NONE\n1 1000 1 2 3 1 1 0 0 0\n1 1 0\n0 90\n90 180 270\n1 1 2 2 3 3\n").unwrap();
        assert!((m.candela(0.0, 0.0) - 2.0).abs() < 1e-12, "C 0 mirrors C 180");
        assert!((m.candela(45.0, 0.0) - m.candela(135.0, 0.0)).abs() < 1e-12);
        assert!((m.candela(315.0, 0.0) - m.candela(225.0, 0.0)).abs() < 1e-12);
    }

    /// A EULUMDAT file: `isym`, C planes every 360/`mc`°, γ 0–180 every 15°, one lamp set of
    /// `flux` lm, intensities (cd/klm) from `i(c, γ)` for the planes the symmetry keeps.
    fn ldt(isym: usize, mc: usize, flux: f64, i: impl Fn(f64, f64) -> f64) -> String {
        let ng = 13;
        let mut l: Vec<String> = vec!["lumos test".into(), "1".into(), isym.to_string(), mc.to_string(), format!("{}", 360 / mc), ng.to_string(), "15".into()];
        l.extend(["report", "luminaire", "number", "file.ldt", "date"].map(String::from));
        l.extend(["100", "0", "50", "90", "0", "0", "0", "0", "0", "100", "80", "1", "0"].map(String::from));
        l.extend(["1", "1", "LED", &format!("{flux}"), "3000", "80", "20"].map(String::from));
        l.extend((0..10).map(|_| "0.5".to_string()));
        let cs: Vec<f64> = (0..mc).map(|k| (k * 360 / mc) as f64).collect();
        l.extend(cs.iter().map(|c| c.to_string()));
        l.extend((0..ng).map(|k| (k * 15).to_string()));
        let planes: Vec<usize> = match isym {
            0 => (0..mc).collect(),
            1 => vec![0],
            2 => (0..=mc / 2).collect(),
            3 => (0..=mc / 2).map(|k| (3 * mc / 4 + k) % mc).collect(),
            _ => (0..=mc / 4).collect(),
        };
        for p in planes {
            for k in 0..ng {
                l.push(format!("{:.4}", i(cs[p], (k * 15) as f64)));
            }
        }
        l.join("\r\n") + "\r\n"
    }

    #[test]
    fn eulumdat_symmetries_scale_and_flux() {
        // An isotropic 100 cd/klm source with 2000 lm of lamps: 200 cd everywhere, flux 4π·200.
        for isym in 0..=4 {
            let p = parse_ldt_lines(&ldt(isym, 24, 2000.0, |_, _| 100.0)).unwrap_or_else(|e| panic!("Isym {isym}: {e:?}"));
            assert!((p.candela(123.0, 77.0) - 200.0).abs() < 1e-9, "Isym {isym}");
            assert!((p.flux_lm() / (4.0 * std::f64::consts::PI * 200.0) - 1.0).abs() < 1e-4, "Isym {isym}: {}", p.flux_lm());
        }
        // A distribution with each symmetry reads back exactly at every C plane of the full circle
        // (the planes the file omits come from the mirrored ones).
        let f = |c: f64, g: f64| 50.0 + 30.0 * c.to_radians().cos().abs() + 10.0 * (c.to_radians().sin()).abs() + g / 10.0;
        for isym in [2usize, 3, 4] {
            let p = parse_ldt_lines(&ldt(isym, 24, 1000.0, f)).unwrap();
            for c in [0.0, 15.0, 60.0, 135.0, 195.0, 285.0, 345.0] {
                assert!((p.candela(c, 30.0) - f(c, 30.0)).abs() < 1e-3, "Isym {isym}, C {c}: {} vs {}", p.candela(c, 30.0), f(c, 30.0));
            }
        }
        let p = parse_ldt_lines(&ldt(0, 24, 1000.0, f)).unwrap();
        assert!((p.candela(352.5, 30.0) - 0.5 * (f(345.0, 30.0) + f(0.0, 30.0))).abs() < 1e-3, "between the last plane and 360");
    }

    #[test]
    fn malformed_eulumdat_files_are_refused_with_their_line() {
        let good = ldt(1, 24, 1000.0, |_, _| 10.0);
        let lines: Vec<&str> = good.lines().collect();
        let with = |k: usize, v: &str| { let mut l = lines.clone(); l[k] = v; l.join("\n") };
        for (text, line, message) in [
            (with(2, "7"), 3, "Isym"),
            (with(3, "abc"), 4, "Mc"),
            (lines[..20].join("\n"), 20, "at least 26 lines"),
            (with(28, "-5"), 29, "lamp flux >= 0"),
            (lines[..lines.len() - 2].join("\n"), lines.len() - 2, "the file ends before an intensity"),
            (with(lines.len() - 1, "-1"), lines.len(), "intensities >= 0"),
            (good.clone() + "4\n", lines.len() + 1, "unexpected `4`"),
        ] {
            let (l, m) = parse_ldt_lines(&text).expect_err(message);
            assert_eq!(l, line, "{message}: line of `{m}`");
            assert!(m.contains(message), "{m}");
        }
    }

    #[test]
    fn malformed_files_are_refused_with_their_line() {
        let head = "IESNA:LM-63-1995\nTILT=NONE\n1 1000 1 2 1 1 1 0 0 0\n1 1 0\n";
        for (text, line, message) in [
            ("IESNA:LM-63-1995\n[TEST] x\n", 2, "no `TILT=` line"),
            ("TILT=INCLUDE\n1\n", 1, "TILT=INCLUDE"),
            ("TILT=lamp.tlt\n", 1, "tilt file"),
            (&format!("{head}0 90\n0\n100\n")[..], 7, "the file ends before a candela value"),
            (&format!("{head}90 0\n0\n100 100\n")[..], 5, "increasing order"),
            (&format!("{head}0 90\n0\n100 -1\n")[..], 7, "candela values >= 0"),
            (&format!("{head}0 90\n0\n100 nan\n")[..], 7, "a finite number"),
            (&format!("{head}0 90\n0\n100 100 7\n")[..], 7, "unexpected `7`"),
            ("TILT=NONE\n1 1000 1 2 1 3 1 0 0 0\n1 1 0\n0 90\n0\n1 1\n", 2, "type A photometry"),
            ("TILT=NONE\n1 1000 1 2.5 1 1 1 0 0 0\n", 2, "whole number"),
        ] {
            let (l, m) = ies(text).expect_err(message);
            assert_eq!(l, line, "{message}: line of `{m}`");
            assert!(m.contains(message), "{m}");
        }
    }
}
