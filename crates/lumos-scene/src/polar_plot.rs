//! The polar candela plot lighting people read profiles by: the intensity in the C0–C180 plane
//! (red) and the C90–C270 plane (blue, dashed) against γ, nadir down, C0 and C90 to the right.
//! Rings every `step` candela are labelled on the upward axis; the radial lines are every 30°.
//! `lumos plot lamp.ies -o lamp.png` writes one.

use crate::image_io::Image;
use crate::photometric::Photometry;

const BACKGROUND: [f32; 3] = [1.0, 1.0, 1.0];
const GRID: [f32; 3] = [0.55, 0.55, 0.55];
const AXIS: [f32; 3] = [0.2, 0.2, 0.2];
/// The C0–C180 curve.
pub const C0_COLOUR: [f32; 3] = [0.75, 0.02, 0.02];
/// The C90–C270 curve.
pub const C90_COLOUR: [f32; 3] = [0.02, 0.12, 0.75];

/// A picture of the plot: its pixels and its geometry (for tests).
pub struct PolarPlot {
    /// The image, linear RGB.
    pub image: Image,
    /// Centre (x, y) in pixels, the radius of the outer ring in pixels, and its candela value.
    pub centre: (f64, f64),
    /// The outer ring's radius in pixels.
    pub radius: f64,
    /// The candela value of the outer ring.
    pub outer_cd: f64,
}

struct Canvas {
    w: usize,
    h: usize,
    data: Vec<f32>,
}

impl Canvas {
    fn blend(&mut self, x: i64, y: i64, c: [f32; 3], a: f32) {
        if x < 0 || y < 0 || x >= self.w as i64 || y >= self.h as i64 || a <= 0.0 {
            return;
        }
        let i = 3 * (y as usize * self.w + x as usize);
        for (v, c) in self.data[i..i + 3].iter_mut().zip(c) {
            *v = *v * (1.0 - a) + c * a;
        }
    }

    /// An antialiased segment of `width` pixels.
    fn line(&mut self, a: (f64, f64), b: (f64, f64), width: f64, c: [f32; 3]) {
        let r = width / 2.0 + 1.0;
        let (x0, x1) = ((a.0.min(b.0) - r).floor() as i64, (a.0.max(b.0) + r).ceil() as i64);
        let (y0, y1) = ((a.1.min(b.1) - r).floor() as i64, (a.1.max(b.1) + r).ceil() as i64);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len2 = dx * dx + dy * dy;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let t = if len2 > 0.0 { (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
                let d = ((px - a.0 - t * dx).powi(2) + (py - a.1 - t * dy).powi(2)).sqrt();
                self.blend(x, y, c, (width / 2.0 + 0.5 - d).clamp(0.0, 1.0) as f32);
            }
        }
    }

    /// Digits, `.`, `-`, `°`, `c` and `d` in a 3 × 5 font scaled by `s`, left edge at `x`, top at `y`.
    fn text(&mut self, text: &str, x: f64, y: f64, s: i64, c: [f32; 3]) {
        let mut cx = x as i64;
        for ch in text.chars() {
            let rows: [u8; 5] = match ch {
                '0' => [7, 5, 5, 5, 7],
                '1' => [2, 6, 2, 2, 7],
                '2' => [7, 1, 7, 4, 7],
                '3' => [7, 1, 7, 1, 7],
                '4' => [5, 5, 7, 1, 1],
                '5' => [7, 4, 7, 1, 7],
                '6' => [7, 4, 7, 5, 7],
                '7' => [7, 1, 1, 1, 1],
                '8' => [7, 5, 7, 5, 7],
                '9' => [7, 5, 7, 1, 7],
                '.' => [0, 0, 0, 0, 2],
                '-' => [0, 0, 7, 0, 0],
                '°' => [7, 5, 7, 0, 0],
                'c' => [0, 7, 4, 4, 7],
                'd' => [1, 1, 7, 5, 7],
                _ => [0; 5],
            };
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        for yy in 0..s {
                            for xx in 0..s {
                                self.blend(cx + col * s + xx, y as i64 + r as i64 * s + yy, c, 1.0);
                            }
                        }
                    }
                }
            }
            cx += 4 * s;
        }
    }
}

/// A "nice" ring step: 1, 2 or 5 × 10ⁿ, about a fifth of `peak`.
fn ring_step(peak: f64) -> f64 {
    if peak <= 0.0 {
        return 1.0;
    }
    let raw = peak / 5.0;
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&s| s >= raw).unwrap_or(10.0 * p)
}

/// Draws the polar plot of `p` on a `size` × `size` image.
pub fn polar_plot(p: &Photometry, size: usize) -> PolarPlot {
    let size = size.max(64);
    let mut cv = Canvas { w: size, h: size, data: BACKGROUND.iter().copied().cycle().take(3 * size * size).collect() };
    let (cx, cy) = (size as f64 / 2.0, size as f64 / 2.0);
    let radius = 0.42 * size as f64;
    let step = ring_step(p.peak());
    let rings = (p.peak() / step).ceil().max(1.0) as usize;
    let outer_cd = rings as f64 * step;
    let scale = (size / 300).max(1) as i64;
    // Rings and their labels (on the upward axis, γ = 180°).
    for k in 1..=rings {
        let r = radius * k as f64 / rings as f64;
        let n = 180;
        for i in 0..n {
            let (a, b) = (i as f64 / n as f64 * std::f64::consts::TAU, (i + 1) as f64 / n as f64 * std::f64::consts::TAU);
            cv.line((cx + r * a.cos(), cy + r * a.sin()), (cx + r * b.cos(), cy + r * b.sin()), 1.0, GRID);
        }
        let label = format_cd(k as f64 * step);
        cv.text(&label, cx + 4.0, cy - r + 2.0, scale, AXIS);
    }
    // Radial lines every 30°, labelled outside the outer ring.
    for k in 0..12 {
        let g = (k as f64 * 30.0).to_radians();
        let (sx, sy) = (g.sin(), g.cos());
        cv.line((cx, cy), (cx + radius * sx, cy + radius * sy), if k % 6 == 0 { 1.5 } else { 1.0 }, if k % 6 == 0 { AXIS } else { GRID });
        let deg = if k <= 6 { k * 30 } else { 360 - k * 30 };
        let label = format!("{deg}°");
        let w = (label.chars().count() as i64 * 4 * scale) as f64;
        let (lx, ly) = (cx + (radius + 14.0 * scale as f64) * sx, cy + (radius + 14.0 * scale as f64) * sy);
        cv.text(&label, lx - w / 2.0, ly - 2.5 * scale as f64, scale, AXIS);
    }
    // The curves: right half C (0 or 90), left half C + 180, γ from 0 (down) to 180 (up).
    let point = |c: f64, g: f64, side: f64| {
        let r = radius * p.candela(c, g) / outer_cd;
        let gr = g.to_radians();
        (cx + side * r * gr.sin(), cy + r * gr.cos())
    };
    let n = 720;
    for (c, colour, dashed) in [(0.0, C0_COLOUR, false), (90.0, C90_COLOUR, true)] {
        for (side, plane) in [(1.0, c), (-1.0, c + 180.0)] {
            for i in 0..n {
                if dashed && (i / 8) % 2 == 1 {
                    continue;
                }
                let (g0, g1) = (180.0 * i as f64 / n as f64, 180.0 * (i + 1) as f64 / n as f64);
                cv.line(point(plane, g0, side), point(plane, g1, side), 2.5, colour);
            }
        }
    }
    // The peak in candela, top left.
    cv.text(&format!("{} cd", format_cd(p.peak())), 6.0, 6.0, 2 * scale, AXIS);
    PolarPlot { image: Image { width: size, height: size, data: cv.data }, centre: (cx, cy), radius, outer_cd }
}

/// A candela value for a label: whole numbers from 10 up, else 3 significant digits.
fn format_cd(v: f64) -> String {
    if v >= 10.0 { format!("{v:.0}") } else { format!("{v:.3}").trim_end_matches('0').trim_end_matches('.').to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(plot: &PolarPlot, x: f64, y: f64) -> [f32; 3] {
        let i = 3 * (y as usize * plot.image.width + x as usize);
        [plot.image.data[i], plot.image.data[i + 1], plot.image.data[i + 2]]
    }

    /// A profile of 100 cd below the horizon in C0–C180 and 50 cd in C90–C270 (linear between):
    /// the red curve crosses the nadir axis at 100 cd, the blue one at 50 cd along γ = 90°'s
    /// ray... and nothing is drawn above the horizon.
    #[test]
    fn the_curves_lie_at_their_candela() {
        let c = vec![0.0, 90.0, 180.0, 270.0, 360.0];
        let rows: Vec<Vec<f64>> = [100.0, 50.0, 100.0, 50.0, 100.0].iter().map(|&v| vec![v, v]).collect();
        let p = Photometry { c, gamma: vec![0.0, 90.0], candela: rows };
        let plot = polar_plot(&p, 600);
        assert_eq!(ring_step(100.0), 20.0);
        assert_eq!(plot.outer_cd, 100.0);
        let (cx, cy) = plot.centre;
        let r = plot.radius;
        // γ = 45° in C0 (right): 100 cd; in C90 (right, blue): 50 cd.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let red = pixel(&plot, cx + r * s, cy + r * s);
        assert!(red[0] > 0.6 && red[1] < 0.2, "{red:?}");
        let blue_at = |g: f64| pixel(&plot, cx + 0.5 * r * g.to_radians().sin(), cy + 0.5 * r * g.to_radians().cos());
        // The blue curve is dashed: some of the points along it are blue.
        let blue = (0..40).map(|k| blue_at(20.0 + k as f64)).filter(|c| c[2] > 0.6 && c[0] < 0.3).count();
        assert!(blue > 10, "{blue} blue pixels along the 50 cd arc");
        // Above the horizon (γ = 135°, at 100 cd's radius): only background.
        assert_eq!(pixel(&plot, cx + r * s + 3.0, cy - r * s - 3.0), BACKGROUND);
    }
}
