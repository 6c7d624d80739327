//! The report of `lumos validate`: one self-contained HTML page (inline SVG plots, PNG images
//! as data URLs, no script, nothing fetched), a summary table first, then a section per case.

use super::{Measured, Outcome, Point};
use serde_json::Value;
use std::fmt::Write;

/// Text for HTML (element content and attribute values).
fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A plot's tick label: 3 significant digits.
fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if v.abs() >= 1e5 || v.abs() < 1e-3 {
        return format!("{v:.2e}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.digits$}")
}

/// A number for the tables: 6 significant digits.
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (5 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    if v.abs() >= 1e6 || v.abs() < 1e-4 { format!("{v:.5e}") } else { format!("{v:.digits$}") }
}

const COLOURS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf"];

/// The plot of a case: the expected curves as lines, the measured points as dots with their
/// tolerance as bars; without curves, measured against expected (the diagonal is exact).
fn plot(m: &Measured, axes: (&str, &str)) -> String {
    let (w, h, left, right, top, bottom) = (560.0, 300.0, 64.0, 16.0, 12.0, 40.0);
    let series: Vec<&str> = {
        let mut s: Vec<&str> = Vec::new();
        for p in &m.points {
            if !s.contains(&p.series.as_str()) {
                s.push(&p.series);
            }
        }
        s
    };
    let diagonal = m.curves.is_empty();
    let xy = |p: &Point| if diagonal { (p.expected, p.measured) } else { (p.x, p.measured) };
    let mut xs: Vec<f64> = m.points.iter().map(|p| xy(p).0).collect();
    let mut ys: Vec<f64> = m.points.iter().flat_map(|p| [xy(p).1, p.expected]).collect();
    for (_, c) in &m.curves {
        xs.extend(c.iter().map(|q| q.0));
        ys.extend(c.iter().map(|q| q.1));
    }
    let finite = |v: &Vec<f64>| v.iter().cloned().filter(|x| x.is_finite()).collect::<Vec<_>>();
    let (xs, ys) = (finite(&xs), finite(&ys));
    let range = |v: &[f64]| {
        let (a, b) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        if !a.is_finite() { (0.0, 1.0) } else if b - a < 1e-12 * a.abs().max(1e-12) { (a - 0.5 * a.abs().max(1e-9), b + 0.5 * b.abs().max(1e-9)) } else { (a, b) }
    };
    let (x0, x1) = range(&xs);
    let (y0, y1) = range(&ys);
    let pad = (y1 - y0) * 0.05;
    let (y0, y1) = (y0 - pad, y1 + pad);
    let sx = |x: f64| left + (x - x0) / (x1 - x0) * (w - left - right);
    let sy = |y: f64| h - bottom - (y - y0) / (y1 - y0) * (h - top - bottom);
    let mut s = String::new();
    let _ = write!(s, r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" role="img">"##);
    let _ = write!(s, r##"<rect x="{left}" y="{top}" width="{}" height="{}" fill="#fafafa" stroke="#bbb"/>"##, w - left - right, h - top - bottom);
    for k in 0..=4 {
        let (fx, fy) = (x0 + (x1 - x0) * k as f64 / 4.0, y0 + (y1 - y0) * k as f64 / 4.0);
        let _ = write!(s, r##"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"##, sx(fx), h - bottom + 14.0, esc(&tick(fx)));
        let _ = write!(s, r##"<text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">{}</text>"##, left - 4.0, sy(fy) + 4.0, esc(&tick(fy)));
    }
    let _ = write!(s, r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{}</text>"##, (left + w - right) / 2.0, h - 6.0, esc(if diagonal { "expected" } else { axes.0 }));
    let _ = write!(s, r##"<text x="12" y="{:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 12 {:.1})">{}</text>"##, (top + h - bottom) / 2.0, (top + h - bottom) / 2.0, esc(if diagonal { "measured" } else { axes.1 }));
    let colour = |name: &str| COLOURS[series.iter().position(|s| *s == name).unwrap_or(0) % COLOURS.len()];
    if diagonal {
        let _ = write!(s, r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#888" stroke-dasharray="4 3"/>"##, sx(x0.max(y0)), sy(x0.max(y0)), sx(x1.min(y1)), sy(x1.min(y1)));
    }
    for (name, c) in &m.curves {
        let path: Vec<String> = c.iter().filter(|q| q.1.is_finite()).map(|&(x, y)| format!("{:.1},{:.1}", sx(x), sy(y))).collect();
        let stroke = if series.contains(&name.as_str()) { colour(name) } else { "#888" };
        let _ = write!(s, r##"<polyline fill="none" stroke="{stroke}" stroke-width="1.5" points="{}"/>"##, path.join(" "));
    }
    for p in &m.points {
        let (x, y) = xy(p);
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        let c = if p.passes() { colour(&p.series) } else { "#000" };
        let (ylo, yhi) = (sy((p.expected - p.tolerance).max(y0)), sy((p.expected + p.tolerance).min(y1)));
        if yhi < ylo - 2.0 {
            let _ = write!(s, r##"<line x1="{:.1}" y1="{ylo:.1}" x2="{:.1}" y2="{yhi:.1}" stroke="{c}" stroke-opacity="0.35" stroke-width="5"/>"##, sx(x), sx(x));
        }
        let _ = write!(s, r##"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{}" stroke="{c}"><title>{}: measured {}, expected {}, tolerance {}</title></circle>"##, sx(x), sy(y), if p.passes() { "white" } else { "#000" }, esc(&num(p.x)), esc(&num(p.measured)), esc(&num(p.expected)), esc(&num(p.tolerance)));
    }
    // The legend: the points' series (when there are several), then curves drawn for reference
    // only (grey).
    let mut legend: Vec<(&str, &str)> = if series.len() > 1 { series.iter().map(|n| (*n, colour(n))).collect() } else { Vec::new() };
    legend.extend(m.curves.iter().filter(|(n, _)| !n.is_empty() && !series.contains(&n.as_str())).map(|(n, _)| (n.as_str(), "#888")));
    let mut at = left + 8.0;
    for (name, fill) in legend {
        let _ = write!(s, r##"<text x="{at:.1}" y="{:.1}" font-size="11" fill="{fill}">{}</text>"##, top + 14.0, esc(name));
        at += 16.0 + 6.5 * name.chars().count() as f64;
    }
    s.push_str("</svg>");
    s
}

/// The report page.
pub fn html(outcomes: &[Outcome], summary: &Value) -> String {
    let mut s = String::new();
    let machine = &summary["machine"];
    let _ = write!(
        s,
        r#"<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>lumos validation</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2em auto; max-width: 980px; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5em 0; }}
td, th {{ border: 1px solid #ccc; padding: 2px 8px; text-align: left; font-size: 13px; }}
.pass {{ color: #176b1a; font-weight: bold; }}
.fail {{ color: #b00; font-weight: bold; }}
code {{ background: #f3f3f3; padding: 1px 4px; }}
section {{ border-top: 1px solid #ddd; margin-top: 1.5em; padding-top: 0.5em; }}
.row {{ display: flex; gap: 1em; align-items: flex-start; flex-wrap: wrap; }}
img {{ image-rendering: pixelated; border: 1px solid #ccc; }}
details td {{ font-family: monospace; }}
</style>
</head>
<body>
<h1>lumos validation</h1>
<p>lumos {version}{quick} on {cpu} ({cores} cores, {threads} threads, {os}/{arch}): <span class="{cls}">{passed} of {total} cases pass</span> in {seconds:.1} s.
Each case renders scenes whose answer is known in closed form and compares; docs/validation.md explains them.</p>{perturbed}
<table>
<tr><th>case</th><th>family</th><th>what it checks</th><th>points</th><th>worst |measured − expected| / tolerance</th><th>result</th></tr>
"#,
        version = esc(summary["version"].as_str().unwrap_or("")),
        quick = if summary["quick"] == true { " (--quick)" } else { "" },
        cpu = esc(machine["cpu"].as_str().unwrap_or("")),
        cores = machine["cores"],
        threads = machine["threads"],
        os = esc(machine["os"].as_str().unwrap_or("")),
        arch = esc(machine["arch"].as_str().unwrap_or("")),
        cls = if summary["ok"] == true { "pass" } else { "fail" },
        passed = summary["passed"],
        total = outcomes.len(),
        seconds = summary["seconds"].as_f64().unwrap_or(0.0),
        perturbed = match summary["perturbation"].as_str() {
            Some("none") | None => String::new(),
            Some(p) => format!(r#"<p class="fail">LUMOS_PERTURB={}: this run's models were made wrong on purpose, to test the tests.</p>"#, esc(p)),
        },
    );
    for o in outcomes {
        let (n, worst) = match &o.result {
            Ok(m) => (m.points.len().to_string(), format!("{:.3}", m.points.iter().map(|p| (p.measured - p.expected).abs() / p.tolerance.max(f64::MIN_POSITIVE)).fold(0.0, f64::max))),
            Err(_) => ("–".into(), "–".into()),
        };
        let (cls, word) = if o.passes() { ("pass", "pass") } else { ("fail", "FAIL") };
        let _ = writeln!(s, r##"<tr><td><a href="#{id}">{id}</a></td><td>{}</td><td>{}</td><td>{n}</td><td>{worst}</td><td class="{cls}">{word}</td></tr>"##, esc(o.case.family), esc(o.case.checks), id = o.case.id);
    }
    s.push_str("</table>\n");
    for o in outcomes {
        let c = o.case;
        let (cls, word) = if o.passes() { ("pass", "pass") } else { ("fail", "FAIL") };
        let _ = write!(s, r#"<section id="{}"><h2>{} <span class="{cls}">{word}</span></h2><p>{}</p><p>Formula: <code>{}</code></p>"#, c.id, esc(c.title), esc(c.checks), esc(c.formula));
        match &o.result {
            Err(e) => {
                let _ = write!(s, r#"<p class="fail">The case could not run: {}</p>"#, esc(e));
            }
            Ok(m) => {
                let _ = write!(s, "<p>Tolerance: {}. Rendered in {:.2} s.</p><div class=\"row\">{}", esc(&m.tolerance_source), o.seconds, plot(m, c.axes));
                if let Some(image) = &m.image {
                    if let Ok(png) = lumos_scene::image_io::png_bytes(image, 0.0) {
                        // Small renders doubled (pixelated), larger ones as they are.
                        let zoom = if image.width < 128 { 2 } else { 1 };
                        let _ = write!(s, r#"<img alt="the rendered scene of {}" width="{}" height="{}" src="data:image/png;base64,{}">"#, c.id, image.width * zoom, image.height * zoom, base64(&png));
                    }
                }
                s.push_str("</div><details><summary>Every point</summary><table><tr><th>series</th><th>x</th><th>expected</th><th>measured</th><th>tolerance</th><th>result</th></tr>");
                for p in &m.points {
                    let _ = write!(s, r#"<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class="{}">{}</td></tr>"#, esc(&p.series), num(p.x), num(p.expected), num(p.measured), num(p.tolerance), if p.passes() { "pass" } else { "fail" }, if p.passes() { "pass" } else { "FAIL" });
                }
                s.push_str("</table></details>");
            }
        }
        s.push_str("</section>\n");
    }
    s.push_str("</body>\n</html>\n");
    s
}

/// Standard base64 (RFC 4648) of `bytes`, for data URLs.
fn base64(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}
