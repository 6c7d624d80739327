//! The cases of `lumos validate`, by family (docs/validation.md).

use super::{image_of, region, render_scene, render_with, Budget, Case, Measured, Point};
use serde_json::{json, Value};

/// Every case, in report order.
pub static ALL: &[Case] = &[
    Case {
        id: "ambient",
        family: "The lighting equation",
        title: "Ambient light",
        checks: "An ambient light adds K_A·I_A to every surface, whatever its orientation.",
        formula: "I = K_A · I_A",
        axes: ("K_A · I_A (expected)", "pixel value"),
        run: ambient,
    },
    Case {
        id: "lambert-cosine",
        family: "The lighting equation",
        title: "Lambert's cosine law",
        checks: "A Lambertian surface under a directional light shows K_D·I·cos θ from θ = 0° to 90°.",
        formula: "I = K_D · I_L · max(N·L, 0) = K_D · I_L · cos θ",
        axes: ("θ between N and L (degrees)", "pixel value"),
        run: lambert_cosine,
    },
    Case {
        id: "inverse-square",
        family: "The lighting equation",
        title: "The inverse-square law",
        checks: "A point light at distance d lights the surface facing it with K_D·I/d².",
        formula: "I = K_D · I_L / d²",
        axes: ("distance d", "pixel value"),
        run: inverse_square,
    },
    Case {
        id: "spot-factor",
        family: "The lighting equation",
        title: "The spotlight's cone",
        checks: "A spot light's intensity follows smoothstep(cos cutoff, cos falloff_start, cos α)·cos^e α across its cone, and is 0 outside.",
        formula: "I = K_D · I_L · smoothstep(cos 30°, cos 20°, cos α) · cos² α · cos³ α / h²  (floor at depth h: distance h/cos α, incidence α)",
        axes: ("angle α from the spot axis (degrees)", "pixel value"),
        run: spot_factor,
    },
    Case {
        id: "phong-lobe",
        family: "The lighting equation",
        title: "Phong's specular lobe",
        checks: "The specular term is K_S·(V·R)^n·I for each shininess n, over the angle between V and R.",
        formula: "I = K_S · max(V·R, 0)^n · I_L",
        axes: ("angle between V and R (degrees)", "pixel value"),
        run: phong_lobe,
    },
    Case {
        id: "emission",
        family: "The lighting equation",
        title: "Emission",
        checks: "A camera looking at an emitter of radiance I_E sees I_E, from 10⁻² to 10⁴.",
        formula: "I = I_E",
        axes: ("I_E (expected)", "pixel value"),
        run: emission,
    },
    Case {
        id: "combined-equation",
        family: "The lighting equation",
        title: "The combined equation, many lights",
        checks: "Emission, ambient, and the diffuse and specular terms of two directional, two point and one spot light add up as the OpenGL equation says, per channel, from three viewpoints.",
        formula: "I = I_E + K_A·I_A + Σ_i [K_D·max(N·L_i, 0)·I_i + K_S·max(V·R_i, 0)^n·I_i]",
        axes: ("viewpoint and channel", "pixel value"),
        run: combined_equation,
    },
    Case {
        id: "linearity",
        family: "The lighting equation",
        title: "Linearity in the lights",
        checks: "The image lit by two lights together is the sum of the images lit by each alone, pixel by pixel.",
        formula: "I(A + B) = I(A) + I(B)",
        axes: ("pixel (every 64th)", "I(A + B) − I(A) − I(B)"),
        run: linearity,
    },
    Case {
        id: "terms-sum",
        family: "The lighting equation",
        title: "The terms sum to the image",
        checks: "The per-term images (emission, ambient, diffuse, specular, indirect) add up to the image, pixel by pixel.",
        formula: "I = I_E + I_ambient + I_diffuse + I_specular",
        axes: ("pixel (every 64th)", "Σ terms − I"),
        run: terms_sum,
    },
];

// ------------------------------------------------------------------------------------------
// Helpers
// ------------------------------------------------------------------------------------------

/// A float's rounding over a few operations, relative: f32 has 2⁻²⁴ ≈ 6·10⁻⁸; 10⁻⁵ leaves room
/// for a few hundred operations.
const ROUNDING: f64 = 1e-5;

/// The scene's lights, materials and objects seen by a probe: an orthographic camera 10⁻⁵
/// units wide looking at `point` from along `normal`, 2×2 pixels, `local`, one sample. (Over
/// that footprint the light varies by its gradient × 5·10⁻⁶ at most: a relative 10⁻⁵ where it
/// changes by its own value over a twentieth of a unit.)
fn probe(base: &Value, point: [f64; 3], normal: [f64; 3]) -> Value {
    let mut scene = base.clone();
    let eye = [point[0] + 2.0 * normal[0], point[1] + 2.0 * normal[1], point[2] + 2.0 * normal[2]];
    let up = if normal[1].abs() > 0.9 { [0.0, 0.0, -1.0] } else { [0.0, 1.0, 0.0] };
    scene["film"] = json!({"width": 2, "height": 2});
    scene["camera"] = json!({"type": "orthographic", "position": eye, "look_at": point, "up": up, "height": 1e-5});
    if scene.get("render").is_none() {
        scene["render"] = json!({"integrator": "local", "spp": 1});
    }
    scene
}

/// The mean colour a probe sees.
fn probe_value(scene: &Value) -> Result<[f64; 3], String> {
    let out = render_scene(scene)?;
    Ok(region(&out, (0, 0, out.width, out.height)).0)
}

/// `scene` as an overview picture: `camera`, 160×120, the scene's own integrator.
fn overview(base: &Value, camera: Value, spp: u64) -> Option<lumos_scene::image_io::Image> {
    let mut scene = base.clone();
    scene["film"] = json!({"width": 160, "height": 120});
    scene["camera"] = camera;
    let integrator = scene["render"]["integrator"].as_str().unwrap_or("local").to_string();
    scene["render"] = json!({"integrator": integrator, "spp": spp});
    render_scene(&scene).ok().map(|o| image_of(&o))
}

/// A deterministic point: tolerance ROUNDING relative plus `abs`.
fn exact(series: &str, x: f64, expected: f64, measured: f64, abs: f64) -> Point {
    Point { series: series.into(), x, expected, measured, tolerance: ROUNDING * expected.abs() + abs }
}

/// `f` at `n` + 1 points over [a, b].
fn curve(a: f64, b: f64, n: usize, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).map(|x| (x, f(x))).collect()
}

fn deterministic(points: Vec<Point>, curves: Vec<(String, Vec<(f64, f64)>)>, image: Option<lumos_scene::image_io::Image>, source: &str) -> Measured {
    Measured { points, tolerance_source: source.into(), monte_carlo: false, curves, image }
}

const FLOAT_SOURCE: &str = "deterministic (`local`, one sample on a uniform region): float rounding, 10⁻⁵ relative";

/// A big quad through the origin facing +z, of `material`.
fn wall(material: Value) -> Value {
    json!({"shape": "quad", "origin": [-50, -50, 0], "edge_u": [100, 0, 0], "edge_v": [0, 100, 0], "material": material})
}

/// A big floor at y = 0 facing +y.
fn floor(material: Value) -> Value {
    json!({"shape": "quad", "origin": [-50, 0, 50], "edge_u": [100, 0, 0], "edge_v": [0, 0, -100], "material": material})
}

fn deg(x: f64) -> f64 {
    x.to_radians()
}

// ------------------------------------------------------------------------------------------
// The lighting equation
// ------------------------------------------------------------------------------------------

fn ambient(_: &Budget) -> Result<Measured, String> {
    let mut points = Vec::new();
    for (ka, ia) in [(0.2, 0.5), (0.5, 1.0), (0.8, 0.25), (1.0, 2.0), (0.3, 3.0)] {
        let base = json!({"lights": [{"type": "ambient", "intensity": ia}], "objects": [wall(json!({"type": "phong", "ka": ka, "kd": 0}))]});
        let v = probe_value(&probe(&base, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]))?;
        points.push(exact("", ka * ia, ka * ia, v[0], 0.0));
    }
    let image = overview(&json!({"lights": [{"type": "ambient", "intensity": 1}], "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "phong", "ka": 0.8, "kd": 0}}]}), json!({"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 40}), 4);
    Ok(deterministic(points, vec![("".into(), curve(0.0, 3.0, 2, |x| x))], image, FLOAT_SOURCE))
}

fn lambert_cosine(_: &Budget) -> Result<Measured, String> {
    let kd = 0.8;
    let mut points = Vec::new();
    for i in 0..=18 {
        let theta = 5.0 * i as f64;
        let l = [deg(theta).sin(), 0.0, deg(theta).cos()];
        let base = json!({"lights": [{"type": "directional", "direction": [-l[0], 0, -l[2]], "intensity": 1}], "objects": [wall(json!({"type": "diffuse", "reflectance": kd}))]});
        let v = probe_value(&probe(&base, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]))?;
        // cos 90° in f32 is 4·10⁻⁸, not 0.
        points.push(exact("", theta, kd * deg(theta).cos(), v[0], 1e-6));
    }
    let sphere = json!({"lights": [{"type": "directional", "direction": [-1, -0.4, -0.6], "intensity": 1}], "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": kd}}]});
    let image = overview(&sphere, json!({"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 40}), 4);
    Ok(deterministic(points, vec![("".into(), curve(0.0, 90.0, 90, |t| kd * deg(t).cos()))], image, &format!("{FLOAT_SOURCE}, plus 10⁻⁶ absolute (cos 90° in f32)")))
}

fn inverse_square(_: &Budget) -> Result<Measured, String> {
    let (kd, i) = (0.5, 10.0);
    let mut points = Vec::new();
    for d in [0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0] {
        let base = json!({"lights": [{"type": "point", "position": [0, d, 0], "intensity": i}], "objects": [floor(json!({"type": "diffuse", "reflectance": kd}))]});
        let v = probe_value(&probe(&base, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]))?;
        points.push(exact("", d, kd * i / (d * d), v[0], 0.0));
    }
    let base = json!({"lights": [{"type": "point", "position": [0, 1, 0], "intensity": i}], "objects": [floor(json!({"type": "diffuse", "reflectance": kd}))]});
    let image = overview(&base, json!({"type": "perspective", "position": [0, 3, 5], "look_at": [0, 0, 0], "fov": 50}), 4);
    Ok(deterministic(points, vec![("".into(), curve(0.5, 8.0, 150, |d| kd * i / (d * d)))], image, "deterministic (`local`): float rounding, 10⁻⁵ relative (over the probe's footprint the irradiance changes by under 10⁻¹⁰)"))
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn spot_factor(_: &Budget) -> Result<Measured, String> {
    let (kd, i, h) = (0.5, 10.0, 2.0);
    let expected = |a: f64| {
        let c = deg(a).cos();
        kd * i * smoothstep(deg(30.0).cos(), deg(20.0).cos(), c) * c * c * c * c * c / (h * h)
    };
    let base = json!({
        "lights": [{"type": "spot", "position": [0, h, 0], "direction": [0, -1, 0], "cutoff": 30, "falloff_start": 20, "exponent": 2, "intensity": i}],
        "objects": [floor(json!({"type": "diffuse", "reflectance": kd}))]
    });
    let mut points = Vec::new();
    for k in 0..=18 {
        let a = 2.0 * k as f64;
        let x = h * deg(a).tan();
        let v = probe_value(&probe(&base, [x, 0.0, 0.0], [0.0, 1.0, 0.0]))?;
        // The probe spans ±5·10⁻⁶ units, ±5·10⁻⁶·cos²α/h radians: the value's slope times that.
        let da = 5e-6 * deg(a).cos().powi(2) / h;
        let slope = (expected(a + da.to_degrees()) - expected(a - da.to_degrees())).abs() / 2.0;
        points.push(exact("", a, expected(a), v[0], slope + 1e-7));
    }
    let image = overview(&base, json!({"type": "perspective", "position": [0, 4, 3], "look_at": [0, 0, 0], "fov": 50}), 4);
    Ok(deterministic(points, vec![("".into(), curve(0.0, 36.0, 180, expected))], image, "deterministic (`local`): float rounding (10⁻⁵ relative) plus the value's change across the probe's footprint"))
}

fn phong_lobe(_: &Budget) -> Result<Measured, String> {
    let (ks, i) = (0.9, 1.0);
    // L at 30° from N in the xz plane; R at −30°; V at angle φ from R, toward +x.
    let l = [deg(30.0).sin(), 0.0, deg(30.0).cos()];
    let mut points = Vec::new();
    let mut curves = Vec::new();
    for n in [1.0, 5.0, 20.0, 100.0] {
        let base = json!({"lights": [{"type": "directional", "direction": [-l[0], 0, -l[2]], "intensity": i}], "objects": [wall(json!({"type": "phong", "kd": 0, "ks": ks, "shininess": n}))]});
        for k in 0..=16 {
            let phi = 5.0 * k as f64;
            let psi = phi - 30.0;
            let v = [deg(psi).sin(), 0.0, deg(psi).cos()];
            let m = probe_value(&probe(&base, [0.0, 0.0, 0.0], v))?;
            let e = ks * deg(phi).cos().max(0.0).powf(n) * i;
            points.push(exact(&format!("n = {n}"), phi, e, m[0], 1e-6));
        }
        curves.push((format!("n = {n}"), curve(0.0, 80.0, 160, move |p| ks * deg(p).cos().max(0.0).powf(n) * i)));
    }
    let objects: Vec<Value> = [1.0, 5.0, 20.0, 100.0].iter().enumerate().map(|(k, n)| json!({"shape": "sphere", "center": [k as f64 * 2.2 - 3.3, 0, 0], "radius": 1, "material": {"type": "phong", "kd": 0.1, "ks": ks, "shininess": n}})).collect();
    let spheres = json!({"lights": [{"type": "directional", "direction": [-0.3, -0.3, -1], "intensity": 1}], "objects": objects});
    let image = overview(&spheres, json!({"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 4}), 4);
    Ok(deterministic(points, curves, image, &format!("{FLOAT_SOURCE}, plus 10⁻⁶ absolute")))
}

fn emission(budget: &Budget) -> Result<Measured, String> {
    let mut points = Vec::new();
    for e in [0.01, 0.5, 1.0, 7.0, 100.0, 10000.0] {
        for integrator in ["local", "path"] {
            let base = json!({"render": {"integrator": integrator, "spp": budget.spp(16)}, "objects": [wall(json!({"type": "emitter", "radiance": e}))]});
            let v = probe_value(&probe(&base, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]))?;
            points.push(exact(integrator, e, e, v[0], 0.0));
        }
    }
    Ok(deterministic(points, vec![("".into(), curve(0.01, 10000.0, 2, |x| x))], None, "deterministic: an emitter seen directly carries no noise in any integrator (float rounding, 10⁻⁵ relative)"))
}

/// The lights of the combined-equation case, and the equation evaluated for them.
struct Lights {
    ambient: f64,
    /// (direction of travel, intensity).
    directional: Vec<([f64; 3], [f64; 3])>,
    /// (position, intensity).
    point: Vec<([f64; 3], [f64; 3])>,
    spot: Vec<Spot>,
}

/// A spot light: position, axis, cutoff, falloff_start (degrees), exponent, intensity.
struct Spot {
    position: [f64; 3],
    axis: [f64; 3],
    cutoff: f64,
    falloff_start: f64,
    exponent: f64,
    intensity: [f64; 3],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The notes' equation at point `p` with normal `n` seen from `v`: emission, ambient, then each
/// light's (L, I arriving) as its type says.
fn equation(lights: &Lights, m: &Material, p: [f64; 3], n: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let mut arriving: Vec<([f64; 3], [f64; 3])> = lights.directional.iter().map(|(d, i)| (normalize([-d[0], -d[1], -d[2]]), *i)).collect();
    for (pos, i) in &lights.point {
        let d = sub(*pos, p);
        let r2 = dot(d, d);
        arriving.push((normalize(d), i.map(|c| c / r2)));
    }
    for s in &lights.spot {
        let d = sub(s.position, p);
        let r2 = dot(d, d);
        let l = normalize(d);
        let cos_a = -dot(l, normalize(s.axis));
        let (outer, inner) = (deg(s.cutoff).cos(), deg(s.falloff_start).cos());
        let f = if cos_a < outer { 0.0 } else { smoothstep(outer, inner, cos_a) * cos_a.powf(s.exponent) };
        arriving.push((l, s.intensity.map(|c| c * f / r2)));
    }
    std::array::from_fn(|c| {
        let mut sum = m.emission[c] + m.ka[c] * lights.ambient;
        for (l, i) in &arriving {
            let nl = dot(n, *l);
            if nl > 0.0 {
                let r = [2.0 * nl * n[0] - l[0], 2.0 * nl * n[1] - l[1], 2.0 * nl * n[2] - l[2]];
                sum += m.kd[c] * nl * i[c] + m.ks[c] * dot(v, r).max(0.0).powf(m.shininess) * i[c];
            }
        }
        sum
    })
}

struct Material {
    emission: [f64; 3],
    ka: [f64; 3],
    kd: [f64; 3],
    ks: [f64; 3],
    shininess: f64,
}

fn combined_equation(_: &Budget) -> Result<Measured, String> {
    let lights = Lights {
        ambient: 0.15,
        directional: vec![([-0.3, -0.5, -1.0], [0.6, 0.5, 0.4]), ([0.8, 0.2, -1.0], [0.1, 0.2, 0.5])],
        point: vec![([1.0, 1.0, 2.0], [2.0, 2.0, 2.0]), ([-1.5, 0.5, 1.0], [0.5, 1.5, 0.7])],
        spot: vec![Spot { position: [0.3, -0.4, 3.0], axis: [-0.1, 0.1, -1.0], cutoff: 35.0, falloff_start: 15.0, exponent: 3.0, intensity: [4.0, 3.0, 2.0] }],
    };
    let m = Material { emission: [0.02, 0.01, 0.0], ka: [0.3, 0.2, 0.1], kd: [0.5, 0.35, 0.2], ks: [0.4, 0.4, 0.4], shininess: 12.0 };
    let mut light_json = vec![json!({"type": "ambient", "intensity": lights.ambient})];
    light_json.extend(lights.directional.iter().map(|(d, i)| json!({"type": "directional", "direction": d, "intensity": i})));
    light_json.extend(lights.point.iter().map(|(p, i)| json!({"type": "point", "position": p, "intensity": i})));
    light_json.extend(lights.spot.iter().map(|s| json!({"type": "spot", "position": s.position, "direction": s.axis, "cutoff": s.cutoff, "falloff_start": s.falloff_start, "exponent": s.exponent, "intensity": s.intensity})));
    let base = json!({"lights": light_json, "objects": [wall(json!({"type": "phong", "emission": m.emission, "ka": m.ka, "kd": m.kd, "ks": m.ks, "shininess": m.shininess}))]});
    let mut points = Vec::new();
    for (k, view) in [[0.0, 0.0, 1.0], [0.5, 0.2, 1.0], [-0.4, -0.3, 1.0]].into_iter().enumerate() {
        let v = normalize(view);
        let measured = probe_value(&probe(&base, [0.0, 0.0, 0.0], v))?;
        let expected = equation(&lights, &m, [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], v);
        for (c, channel) in ["R", "G", "B"].iter().enumerate() {
            points.push(exact(channel, (3 * k + c) as f64, expected[c], measured[c], 1e-6));
        }
    }
    let image = overview(&base, json!({"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 70}), 4);
    Ok(deterministic(points, Vec::new(), image, &format!("{FLOAT_SOURCE}, plus 10⁻⁶ absolute; the equation evaluated independently in f64")))
}

/// A sphere on a floor, lit by `lights`, rendered 64×48 by `local` at 1 sample.
fn two_light_scene(lights: Value, terms_material: bool) -> Value {
    let material = if terms_material { json!({"type": "phong", "ka": 0.2, "kd": [0.6, 0.4, 0.3], "ks": 0.5, "shininess": 20, "emission": 0.05}) } else { json!({"type": "phong", "kd": [0.6, 0.4, 0.3], "ks": 0.5, "shininess": 20}) };
    json!({
        "film": {"width": 64, "height": 48},
        "camera": {"type": "perspective", "position": [0, 1.5, 4], "look_at": [0, 0.5, 0], "fov": 45},
        "render": {"integrator": "local", "spp": 1},
        "lights": lights,
        "objects": [floor(json!({"type": "diffuse", "reflectance": 0.5})), {"shape": "sphere", "center": [0, 0.8, 0], "radius": 0.8, "material": material}]
    })
}

fn linearity(_: &Budget) -> Result<Measured, String> {
    let a = json!({"type": "point", "position": [1.5, 2.5, 1], "intensity": 4});
    let b = json!({"type": "spot", "position": [-1.5, 3, 0.5], "target": [0, 0, 0], "cutoff": 40, "falloff_start": 25, "intensity": [6, 5, 3]});
    let ia = render_scene(&two_light_scene(json!([a]), false))?;
    let ib = render_scene(&two_light_scene(json!([b]), false))?;
    let iab = render_scene(&two_light_scene(json!([a, b]), false))?;
    let mut points = Vec::new();
    for (k, ((x, y), z)) in ia.beauty.iter().zip(&ib.beauty).zip(&iab.beauty).enumerate().step_by(64) {
        let sum = (*x + *y).r as f64;
        points.push(exact("", k as f64, 0.0, z.r as f64 - sum, ROUNDING * sum.abs()));
    }
    Ok(deterministic(points, Vec::new(), Some(image_of(&iab)), "deterministic (`local`, the same samples in each image): float rounding of the sum, 10⁻⁵ of the value"))
}

fn terms_sum(_: &Budget) -> Result<Measured, String> {
    let lights = json!([{"type": "ambient", "intensity": 0.3}, {"type": "point", "position": [1.5, 2.5, 1], "intensity": 4}, {"type": "directional", "direction": [-0.5, -1, -0.3], "intensity": 0.5}]);
    let out = render_with(&two_light_scene(lights, true), true)?;
    let terms = out.terms.as_ref().ok_or("no terms")?;
    let mut points = Vec::new();
    for k in (0..out.beauty.len()).step_by(64) {
        let sum: f64 = terms[..lumos_core::integrator::TERM_NAMES.len()].iter().map(|t| t[k].g as f64).sum();
        let image = out.beauty[k].g as f64;
        points.push(exact("", k as f64, 0.0, sum - image, ROUNDING * image.abs()));
    }
    Ok(deterministic(points, Vec::new(), Some(image_of(&out)), "deterministic: float rounding of the sum, 10⁻⁵ of the value"))
}
