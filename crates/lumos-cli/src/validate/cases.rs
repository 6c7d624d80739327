//! The cases of `lumos validate`, by family (docs/validation.md).

use super::{image_of, region, render_scene, render_with, Budget, Case, Measured, Point, SIGMAS};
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
    Case {
        id: "point-source-plane",
        family: "Lighting cases (CIE 171:2006 style)",
        title: "Point source on a plane",
        checks: "Under a point source at height h, a Lambertian plane's illuminance falls as cos θ/d² = h/d³ away from the foot of the source (path tracer).",
        formula: "L = ρ/π · E,  E = π·I · h / (h² + x²)^(3/2)",
        axes: ("distance x from the foot of the source", "pixel value"),
        run: point_source_plane,
    },
    Case {
        id: "rectangle-source",
        family: "Lighting cases (CIE 171:2006 style)",
        title: "Rectangular area source",
        checks: "A uniform rectangular source parallel to a Lambertian plane gives the illuminance of its point-to-rectangle form factor, at points under its centre, its edge and beyond (path tracer, the source sampled by area).",
        formula: "L = ρ · L_s · F,  F = Σ corners ± (1/2π)[A/√(1+A²)·atan(B/√(1+A²)) + B/√(1+B²)·atan(A/√(1+B²))],  A = X/h, B = Z/h",
        axes: ("x of the receiving point (the source spans −1 to 1)", "pixel value"),
        run: rectangle_source,
    },
    Case {
        id: "disc-source",
        family: "Lighting cases (CIE 171:2006 style)",
        title: "Disc area source",
        checks: "A uniform disc source of radius R lights the point on its axis at distance h with the form factor R²/(R² + h²) (path tracer).",
        formula: "L = ρ · L_s · R² / (R² + h²)",
        axes: ("distance h", "pixel value"),
        run: disc_source,
    },
    Case {
        id: "penumbra",
        family: "Lighting cases (CIE 171:2006 style)",
        title: "An obstruction's shadow and penumbra",
        checks: "An opaque half-plane between a rectangular source and the floor casts an umbra, a penumbra whose profile is the form factor of the source's visible part, and full light beyond (path tracer).",
        formula: "L = ρ · L_s · F(visible part of the source),  visible: x_s > x·(1 − H/h_o)",
        axes: ("x on the floor (the occluder's edge is above x = 0)", "pixel value"),
        run: penumbra,
    },
    Case {
        id: "sphere-interreflection",
        family: "Lighting cases (CIE 171:2006 style)",
        title: "Interreflection in a closed diffuse sphere",
        checks: "A point source at the centre of a closed Lambertian sphere of reflectance ρ: the wall's illuminance is the direct Φ/A times 1/(1 − ρ), the sum of every bounce (path tracer, unbounded depth).",
        formula: "E = Φ/A + ρ·Φ/(A·(1 − ρ)) = Φ/(A·(1 − ρ)),  L = ρ·E/π = ρ·I/(R²·(1 − ρ))",
        axes: ("reflectance ρ", "pixel value"),
        run: sphere_interreflection,
    },
    Case {
        id: "furnace",
        family: "Global illumination",
        title: "The white furnace: Le/(1 − ρ)",
        checks: "Inside a closed sphere that emits Le and reflects ρ, every point shows Le·(1 + ρ + ρ² + …) = Le/(1 − ρ) (path tracer, unbounded depth).",
        formula: "L = Le / (1 − ρ)",
        axes: ("reflectance ρ", "pixel value"),
        run: furnace,
    },
    Case {
        id: "fresnel",
        family: "Global illumination",
        title: "Fresnel reflection of glass",
        checks: "A smooth glass surface (n = 1.5) under a uniform sky reflects the unpolarised Fresnel fraction of it at each angle, from 4 % at normal incidence to 1 at grazing (whitted).",
        formula: "F = (r_s² + r_p²)/2,  r_s = (cos θ_i − n cos θ_t)/(cos θ_i + n cos θ_t),  r_p = (n cos θ_i − cos θ_t)/(n cos θ_i + cos θ_t)",
        axes: ("angle of incidence (degrees)", "pixel value"),
        run: fresnel,
    },
    Case {
        id: "slab-series",
        family: "Global illumination",
        title: "A glass slab's reflections in series",
        checks: "A thick glass slab reflects the sum of its infinitely many internal reflections, R + T²R·(1 + R² + R⁴ + …) = 2F/(1 + F), not the single surface's F (whitted, deep recursion). lumos carries no polarisation, so F is the unpolarised average at every interface; optics that track s and p apart give ½ Σ 2F_s,p/(1 + F_s,p), the grey curve, up to 3 % lower at grazing angles.",
        formula: "R = 2F/(1 + F),  F = (F_s + F_p)/2",
        axes: ("angle of incidence (degrees)", "pixel value"),
        run: slab_series,
    },
    Case {
        id: "mirror-series",
        family: "Global illumination",
        title: "Mirrors in series",
        checks: "A ray reflected by k mirrors of reflectance r in a periscope staircase carries r^k of the emitter it reaches (whitted).",
        formula: "I = r^k · I_E",
        axes: ("number of mirrors k", "pixel value"),
        run: mirror_series,
    },
    Case {
        id: "mirrored-lamp",
        family: "Global illumination",
        title: "A lamp seen in a mirror lights the floor (bdpt)",
        checks: "Under a point light and a mirror ceiling, the floor receives the light directly and from the lamp's mirror image, r·I from the reflected position; bdpt finds both, the path tracer only the direct part (a point light via a perfect mirror is a path it cannot sample).",
        formula: "L = ρ·I·[h/d₁³ + r·h'/d₂³],  h' = 2H − h (the image's height)",
        axes: ("x of the band of columns (the lamp is above x = 0)", "mean pixel value"),
        run: mirrored_lamp,
    },
    Case {
        id: "cornell-box",
        family: "Global illumination",
        title: "The Cornell box against Mitsuba 3",
        checks: "The Cornell box rendered by the path tracer matches Mitsuba 3's converged render (16 384 spp) block by block: 64 blocks of a 8×8 grid, three channels each.",
        formula: "mean of each block = Mitsuba 3's (tests/data: llvm_ad_rgb, path, max_depth 8 = lumos's 7)",
        axes: ("block (row-major) and channel", "block mean"),
        run: cornell_box,
    },
    Case {
        id: "photometric-flux",
        family: "Photometric",
        title: "A luminaire's flux from its rendered illuminance",
        checks: "The illuminance a shipped IES profile (the built-in downlight, RAB's LED downlight) renders on a white sphere around it, summed over the sphere, is the luminous flux the manufacturer's data give: 531.98 lm (Photometric Toolbox).",
        formula: "Φ = ∮ E dA = Σ over six 90° views of E · R² · dω,  dω = (2/n)² / (1 + u² + v²)^(3/2)",
        axes: ("intensity multiplier", "flux (lm)"),
        run: photometric_flux,
    },
    Case {
        id: "blackbody-locus",
        family: "Spectral",
        title: "Blackbody colours",
        checks: "In spectral mode, an emitter of a blackbody spectrum (normalised to Y = 1) renders the CIE XYZ of Planck's law integrated against the CIE 1931 functions, from 1500 K to 15000 K (four hero wavelengths per sample).",
        formula: "(X, Y, Z) = ∫ B(λ, T)·(x̄, ȳ, z̄)(λ) dλ / ∫ B(λ, T)·ȳ(λ) dλ",
        axes: ("temperature (K)", "X and Z (Y = 1)"),
        run: blackbody_locus,
    },
    Case {
        id: "path-equals-local",
        family: "Global illumination",
        title: "path = local where the physics agree",
        checks: "On a convex object under one area light (no shadows, no interreflection), the path tracer's image is the local equation's, pixel group by pixel group (both Monte Carlo).",
        formula: "L_path = L_local",
        axes: ("pixel row band", "mean pixel value"),
        run: path_equals_local,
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
    let mut scene = view(base, point, normal, 2.0, 1e-5, 2);
    if scene.get("render").is_none() {
        scene["render"] = json!({"integrator": "local", "spp": 1});
    }
    scene
}

/// `base` seen by an orthographic camera `width` units wide, `pixels`² pixels, `distance` from
/// `point` along `normal`, looking at it.
fn view(base: &Value, point: [f64; 3], normal: [f64; 3], distance: f64, width: f64, pixels: u64) -> Value {
    let mut scene = base.clone();
    let eye = [point[0] + distance * normal[0], point[1] + distance * normal[1], point[2] + distance * normal[2]];
    let up = if normal[1].abs() > 0.9 { [0.0, 0.0, -1.0] } else { [0.0, 1.0, 0.0] };
    scene["film"] = json!({"width": pixels, "height": pixels});
    scene["camera"] = json!({"type": "orthographic", "position": eye, "look_at": point, "up": up, "height": width});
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

/// The absolute floor of every tolerance: f32's rounding of values near 0.
const FLOOR: f64 = 1e-7;

/// A deterministic point: tolerance ROUNDING relative plus `abs` (and FLOOR).
fn exact(series: &str, x: f64, expected: f64, measured: f64, abs: f64) -> Point {
    Point { series: series.into(), x, expected, measured, tolerance: ROUNDING * expected.abs() + abs + FLOOR }
}

/// `f` at `n` + 1 points over [a, b].
fn curve(a: f64, b: f64, n: usize, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).map(|x| (x, f(x))).collect()
}

fn deterministic(points: Vec<Point>, curves: Vec<(String, Vec<(f64, f64)>)>, image: Option<lumos_scene::image_io::Image>, source: &str) -> Measured {
    Measured { points, tolerance_source: source.into(), monte_carlo: false, curves, image }
}

const FLOAT_SOURCE: &str = "deterministic (one sample on a uniform region): float rounding, 10⁻⁵ relative";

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

// ------------------------------------------------------------------------------------------
// Monte Carlo cases
// ------------------------------------------------------------------------------------------

/// The mean and standard error a probe of `pixels`² pixels sees from `distance` above `point`
/// along `normal`, 10⁻³ units wide, at `spp` with the scene's integrator.
fn probe_mc(base: &Value, point: [f64; 3], normal: [f64; 3], distance: f64, pixels: u64, spp: u64) -> Result<(f64, f64), String> {
    let mut scene = view(base, point, normal, distance, 1e-3, pixels);
    scene["render"]["spp"] = json!(spp);
    let out = render_scene(&scene)?;
    let (m, se) = region(&out, (0, 0, out.width, out.height));
    Ok((m[1], se[1]))
}

/// A Monte Carlo point: tolerance SIGMAS standard errors plus `bias` (and FLOOR).
fn mc(series: &str, x: f64, expected: f64, (measured, se): (f64, f64), bias: f64) -> Point {
    Point { series: series.into(), x, expected, measured, tolerance: SIGMAS * se + bias + FLOOR }
}

fn monte_carlo(points: Vec<Point>, curves: Vec<(String, Vec<(f64, f64)>)>, image: Option<lumos_scene::image_io::Image>, source: &str) -> Measured {
    Measured { points, tolerance_source: source.into(), monte_carlo: true, curves, image }
}

const MC_SOURCE: &str = "Monte Carlo: 5 standard errors of the probe's mean, estimated from its 64 pixels' spread (a false failure once in 1.7 million points)";

/// The corner form factor: from a point to the rectangle [0, X] × [0, Z] in a parallel plane
/// at height h (odd in X and in Z, so that rectangles add by their corners).
fn corner(x: f64, z: f64, h: f64) -> f64 {
    let (a, b) = (x / h, z / h);
    let (sa, sb) = ((1.0 + a * a).sqrt(), (1.0 + b * b).sqrt());
    (a / sa * (b / sa).atan() + b / sb * (a / sb).atan()) / (2.0 * std::f64::consts::PI)
}

/// The form factor from point (px, pz) to the rectangle [x1, x2] × [z1, z2] at height h above it.
fn rectangle_factor(px: f64, pz: f64, (x1, x2, z1, z2): (f64, f64, f64, f64), h: f64) -> f64 {
    let f = |x: f64, z: f64| corner(x - px, z - pz, h);
    f(x2, z2) - f(x1, z2) - f(x2, z1) + f(x1, z1)
}

fn point_source_plane(budget: &Budget) -> Result<Measured, String> {
    let (rho, i, h) = (0.5, 8.0, 2.0);
    let base = json!({"render": {"integrator": "path", "max_depth": 1}, "lights": [{"type": "point", "position": [0, h, 0], "intensity": i}], "objects": [floor(json!({"type": "diffuse", "reflectance": rho}))]});
    let expected = |x: f64| rho * i * h / (h * h + x * x).powf(1.5);
    let mut points = Vec::new();
    for k in 0..=10 {
        let x = 0.5 * k as f64;
        let m = probe_mc(&base, [x, 0.0, 0.0], [0.0, 1.0, 0.0], 1.0, 4, budget.spp(4))?;
        // A point light's shadow ray is one sample: the estimate's only spread is the pixel
        // positions', 10⁻³ units; the irradiance's slope over that bounds it.
        points.push(mc("", x, expected(x), m, 2e-4 * expected(x)));
    }
    let image = overview(&base, json!({"type": "perspective", "position": [0, 3, 5], "look_at": [0, 0, 0], "fov": 60}), 16);
    // The path tracer's one shadow ray toward a point light leaves no noise but the pixels'
    // positions: deterministic but for the footprint.
    Ok(deterministic(points, vec![("".into(), curve(0.0, 5.0, 100, expected))], image, "deterministic (`path`'s one shadow ray per point light; its escaping bounces see black): 5 standard errors of the probe's 16 pixels, over its 10⁻³-unit footprint, plus 2·10⁻⁴ of the value, the irradiance's change across it"))
}

/// A one-sided rectangular emitter facing down, x in [−1, 1], z in [−0.5, 0.5] at height h.
fn rectangle_light(h: f64, radiance: f64) -> Value {
    json!({"type": "area", "shape": {"shape": "quad", "origin": [-1, h, -0.5], "edge_u": [2, 0, 0], "edge_v": [0, 0, 1]}, "radiance": radiance})
}

fn rectangle_source(budget: &Budget) -> Result<Measured, String> {
    let (rho, l, h) = (0.7, 3.0, 1.0);
    let base = json!({"render": {"integrator": "path", "max_depth": 1}, "lights": [rectangle_light(h, l)], "objects": [floor(json!({"type": "diffuse", "reflectance": rho}))]});
    let expected = |x: f64| rho * l * rectangle_factor(x, 0.0, (-1.0, 1.0, -0.5, 0.5), h);
    let mut points = Vec::new();
    for k in 0..=8 {
        let x = 0.375 * k as f64;
        points.push(mc("", x, expected(x), probe_mc(&base, [x, 0.0, 0.0], [0.0, 1.0, 0.0], 0.5, 8, budget.spp(64))?, 0.0));
    }
    let image = overview(&base, json!({"type": "perspective", "position": [0, 2.5, 4], "look_at": [0, 0, 0], "fov": 60}), 64);
    Ok(monte_carlo(points, vec![("".into(), curve(0.0, 3.0, 120, expected))], image, MC_SOURCE))
}

fn disc_source(budget: &Budget) -> Result<Measured, String> {
    let (rho, l, r) = (0.6, 2.0, 0.5);
    let mut points = Vec::new();
    let mut image = None;
    for h in [0.25, 0.5, 1.0, 2.0, 4.0] {
        let base = json!({
            "render": {"integrator": "path", "max_depth": 1},
            "lights": [{"type": "area", "shape": {"shape": "disc", "center": [0, h, 0], "normal": [0, -1, 0], "radius": r}, "radiance": l}],
            "objects": [floor(json!({"type": "diffuse", "reflectance": rho}))]
        });
        points.push(mc("", h, rho * l * r * r / (r * r + h * h), probe_mc(&base, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0.1, 8, budget.spp(64))?, 0.0));
        if h == 1.0 {
            image = overview(&base, json!({"type": "perspective", "position": [0, 2.5, 4], "look_at": [0, 0, 0], "fov": 60}), 64);
        }
    }
    Ok(monte_carlo(points, vec![("".into(), curve(0.25, 4.0, 150, |h| rho * l * r * r / (r * r + h * h)))], image, MC_SOURCE))
}

fn penumbra(budget: &Budget) -> Result<Measured, String> {
    let (rho, l, big_h, h_o) = (0.8, 2.0, 2.0, 1.0);
    let base = json!({
        "render": {"integrator": "path", "max_depth": 1},
        "lights": [rectangle_light(big_h, l)],
        "objects": [
            floor(json!({"type": "diffuse", "reflectance": rho})),
            {"shape": "quad", "origin": [-20, h_o, 20], "edge_u": [20, 0, 0], "edge_v": [0, 0, -40], "material": {"type": "diffuse", "reflectance": 0}}
        ]
    });
    let expected = |x: f64| {
        let c = (x * (1.0 - big_h / h_o)).max(-1.0);
        if c >= 1.0 { 0.0 } else { rho * l * rectangle_factor(x, 0.0, (c, 1.0, -0.5, 0.5), big_h) }
    };
    let mut points = Vec::new();
    for k in -4..=8 {
        let x = 0.25 * k as f64;
        points.push(mc("", x, expected(x), probe_mc(&base, [x, 0.0, 0.0], [0.0, 1.0, 0.0], 0.5, 8, budget.spp(64))?, 0.0));
    }
    let image = overview(&base, json!({"type": "perspective", "position": [0.5, 0.9, 3], "look_at": [0.5, 0, 0], "fov": 70}), 64);
    Ok(monte_carlo(points, vec![("".into(), curve(-1.0, 2.0, 240, expected))], image, &format!("{MC_SOURCE}; in the umbra the value is exactly 0 and so is its spread")))
}

/// The whole image of a camera inside a sphere of radius 1 at the origin.
fn inside_sphere(material: Value, lights: Value, spp: u64) -> Result<(f64, f64, lumos_scene::image_io::Image), String> {
    let scene = json!({
        "film": {"width": 16, "height": 16},
        "camera": {"type": "perspective", "position": [0, 0, 0.3], "look_at": [0, 0, -1], "fov": 90},
        "render": {"integrator": "path", "max_depth": -1, "spp": spp},
        "lights": lights,
        "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": material}]
    });
    let out = render_scene(&scene)?;
    let (m, se) = region(&out, (0, 0, 16, 16));
    Ok((m[1], se[1], image_of(&out)))
}

fn sphere_interreflection(budget: &Budget) -> Result<Measured, String> {
    let i = 2.0;
    let mut points = Vec::new();
    let mut image = None;
    for rho in [0.2, 0.5, 0.8] {
        let (m, se, img) = inside_sphere(json!({"type": "diffuse", "reflectance": rho}), json!([{"type": "point", "position": [0, 0, 0], "intensity": i}]), budget.spp(256))?;
        points.push(mc("", rho, rho * i / (1.0 - rho), (m, se), 0.0));
        image.get_or_insert(img);
    }
    Ok(monte_carlo(points, vec![("".into(), curve(0.2, 0.8, 60, |r| r * i / (1.0 - r)))], image, "Monte Carlo: 5 standard errors of the image mean, estimated from its 256 pixels' spread"))
}

fn furnace(budget: &Budget) -> Result<Measured, String> {
    let le = 0.5;
    let mut points = Vec::new();
    let mut image = None;
    for rho in [0.3, 0.6, 0.9] {
        let (m, se, img) = inside_sphere(json!({"type": "diffuse", "reflectance": rho, "emission": le, "two_sided": true}), json!([]), budget.spp(64))?;
        points.push(mc("", rho, le / (1.0 - rho), (m, se), 0.0));
        image.get_or_insert(img);
    }
    Ok(monte_carlo(points, vec![("".into(), curve(0.3, 0.9, 60, |r| le / (1.0 - r)))], image, "Monte Carlo: 5 standard errors of the image mean, estimated from its 256 pixels' spread"))
}

/// Unpolarised Fresnel reflectance (s, p) at incidence `theta` from air into index `n`.
fn fresnel_sp(theta: f64, n: f64) -> (f64, f64) {
    let ci = theta.cos();
    let st = theta.sin() / n;
    let ct = (1.0 - st * st).sqrt();
    let rs = (ci - n * ct) / (ci + n * ct);
    let rp = (n * ci - ct) / (n * ci + ct);
    (rs * rs, rp * rp)
}

/// A probe looking at the top of glass (a quad, or a slab `thickness` thick) at `angle` from
/// its normal, under a uniform sky of 1, over a black floor.
fn glass_view(angle: f64, slab: Option<f64>) -> Value {
    let glass = json!({"type": "dielectric", "ior": 1.5});
    let mut objects = vec![{
        let mut f = floor(json!({"type": "diffuse", "reflectance": 0}));
        f["origin"] = json!([-50, -3, 50]);
        f
    }];
    objects.push(match slab {
        None => floor(glass),
        Some(t) => json!({"shape": "box", "min": [-40, -t, -40], "max": [40, 0, 40], "material": glass}),
    });
    let v = [deg(angle).sin(), deg(angle).cos(), 0.0];
    let mut scene = probe(&json!({"background": 1, "render": {"integrator": "whitted", "max_depth": 24, "spp": 1}, "objects": objects}), [0.0, 0.0, 0.0], v);
    scene["camera"]["up"] = json!([0, 0, -1]);
    scene
}

fn fresnel(_: &Budget) -> Result<Measured, String> {
    let mut points = Vec::new();
    for k in 0..=17 {
        let a = 5.0 * k as f64;
        let (s, p) = fresnel_sp(deg(a), 1.5);
        let m = probe_value(&glass_view(a, None))?;
        points.push(exact("", a, (s + p) / 2.0, m[1], 1e-6));
    }
    let curves = vec![("".into(), curve(0.0, 89.0, 178, |a| {
        let (s, p) = fresnel_sp(deg(a), 1.5);
        (s + p) / 2.0
    }))];
    Ok(deterministic(points, curves, None, &format!("{FLOAT_SOURCE}, plus 10⁻⁶ absolute")))
}

fn slab_series(_: &Budget) -> Result<Measured, String> {
    let series = |a: f64| {
        let (s, p) = fresnel_sp(deg(a), 1.5);
        let f = (s + p) / 2.0;
        2.0 * f / (1.0 + f)
    };
    let polarised = |a: f64| {
        let (s, p) = fresnel_sp(deg(a), 1.5);
        (2.0 * s / (1.0 + s) + 2.0 * p / (1.0 + p)) / 2.0
    };
    // whitted traces a branch only while its weight is at least 10⁻⁴, a weight that inside the
    // glass carries radiance's 1/n² (given back on the way out): the series as it sums it (at
    // normal incidence it stops after two internal reflections, 6·10⁻⁵ short of the infinite
    // sum).
    let truncated = |a: f64| {
        let (s, p) = fresnel_sp(deg(a), 1.5);
        let f = (s + p) / 2.0;
        let (t, min, n2) = (1.0 - f, 1e-4, 1.5f64 * 1.5);
        let mut sum = f;
        let mut inside = t / n2;
        loop {
            let reflected = inside * f;
            if reflected < min {
                break;
            }
            if reflected * t * n2 >= min {
                sum += reflected * t * n2;
            }
            inside = reflected * f;
            if inside < min {
                break;
            }
        }
        sum
    };
    let mut points = Vec::new();
    for k in 0..=16 {
        let a = 5.0 * k as f64;
        let m = probe_value(&glass_view(a, Some(0.5)))?;
        points.push(exact("", a, truncated(a), m[1], 1e-6));
    }
    let curves = vec![("".into(), curve(0.0, 80.0, 160, series)), ("polarised optics (not modelled)".into(), curve(0.0, 80.0, 160, polarised))];
    Ok(deterministic(points, curves, None, &format!("{FLOAT_SOURCE}, plus 10⁻⁶ absolute; expected is the series as whitted sums it, each branch traced while its weight is at least 10⁻⁴ (under 2·10⁻⁴ short of the infinite sum drawn)")))
}

fn path_equals_local(budget: &Budget) -> Result<Measured, String> {
    let scene = |integrator: &str, spp: u64| {
        json!({
            "film": {"width": 48, "height": 48},
            "camera": {"type": "perspective", "position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 32},
            "render": {"integrator": integrator, "spp": spp, "max_depth": 8, "light_samples": 4},
            "lights": [{"type": "area", "shape": {"shape": "quad", "origin": [-0.5, 2.5, -0.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, 1]}, "radiance": 6}],
            "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": [0.7, 0.6, 0.5]}}]
        })
    };
    let path = render_scene(&scene("path", budget.spp(64)))?;
    let local = render_scene(&scene("local", budget.spp(64)))?;
    let mut points = Vec::new();
    for band in 0..6 {
        let rows = (8 + band * 4, 12 + band * 4);
        let (p, sp) = region(&path, (12, rows.0, 36, rows.1));
        let (l, sl) = region(&local, (12, rows.0, 36, rows.1));
        let se = (sp[1] * sp[1] + sl[1] * sl[1]).sqrt();
        points.push(Point { series: "".into(), x: band as f64, expected: l[1], measured: p[1], tolerance: SIGMAS * se + FLOOR });
    }
    Ok(monte_carlo(points, Vec::new(), Some(image_of(&path)), "Monte Carlo, both sides: 5 standard errors of the difference of the two means (each from its 96 pixels' spread)"))
}

fn mirror_series(_: &Budget) -> Result<Measured, String> {
    let (r, e) = (0.9f64, 2.0);
    let mut points = Vec::new();
    let mut image = None;
    // Mirror i of the staircase at (⌈i/2⌉, ⌊i/2⌋): the first turns the camera's ray (down)
    // toward +x, then they alternate +x → +y → +x …; each a 0.6-wide square at 45°.
    let at = |i: usize| (i.div_ceil(2) as f64, (i / 2) as f64);
    for k in 1..=6usize {
        let mut objects = Vec::new();
        for i in 0..k {
            let (cx, cy) = at(i);
            let u = if i == 0 { [0.3, -0.3] } else { [0.3, 0.3] };
            objects.push(json!({"shape": "quad", "origin": [cx - u[0], cy - u[1], -0.3], "edge_u": [2.0 * u[0], 2.0 * u[1], 0], "edge_v": [0, 0, 0.6], "material": {"type": "mirror", "reflectance": r}}));
        }
        // After k mirrors the ray leaves the last one along +x (k odd) or +y (k even), to an
        // emitter facing it (out of the camera ray's way).
        let (px, py) = at(k - 1);
        let emitter = if k % 2 == 1 {
            json!({"shape": "quad", "origin": [px + 0.5, py - 0.4, -0.4], "edge_u": [0, 0.8, 0], "edge_v": [0, 0, 0.8], "material": {"type": "emitter", "radiance": e, "two_sided": true}})
        } else {
            json!({"shape": "quad", "origin": [px - 0.4, py + 0.5, -0.4], "edge_u": [0.8, 0, 0], "edge_v": [0, 0, 0.8], "material": {"type": "emitter", "radiance": e, "two_sided": true}})
        };
        objects.push(emitter);
        let base = json!({"render": {"integrator": "whitted", "max_depth": 10, "spp": 1}, "objects": objects});
        let m = probe_value(&probe(&base, [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]))?;
        points.push(exact("", k as f64, r.powi(k as i32) * e, m[1], 0.0));
        if k == 6 {
            image = overview(&base, json!({"type": "perspective", "position": [1.5, 1.5, 6], "look_at": [1.5, 1.2, 0], "fov": 50}), 4);
        }
    }
    Ok(deterministic(points, vec![("".into(), curve(1.0, 6.0, 50, |k| r.powf(k) * e))], image, FLOAT_SOURCE))
}

fn mirrored_lamp(budget: &Budget) -> Result<Measured, String> {
    let (rho, i, h, big_h, r) = (0.6, 5.0, 1.0, 2.0, 0.8);
    let hi = 2.0 * big_h - h;
    let direct = |d2: f64| rho * i * h / (h * h + d2).powf(1.5);
    let both = |d2: f64| direct(d2) + rho * r * i * hi / (hi * hi + d2).powf(1.5);
    let (size, cx, height) = (64usize, 1.8, 1.5);
    let scene = |integrator: &str, spp: u64| {
        json!({
            "film": {"width": size, "height": size},
            // Looking straight down from between the floor and the mirror: 90° shows x in
            // [0.3, 3.3], z in [−1.5, 1.5].
            "camera": {"type": "perspective", "position": [cx, height, 0], "look_at": [cx, 0, 0], "up": [0, 0, -1], "fov": 90},
            // Two scattering events: the mirror and the floor. (A third would add the floor's own
            // light seen in the mirror, which has no closed form here.)
            "render": {"integrator": integrator, "max_depth": 2, "spp": spp},
            "lights": [{"type": "point", "position": [0, h, 0], "intensity": i}],
            "objects": [
                floor(json!({"type": "diffuse", "reflectance": rho})),
                {"shape": "quad", "origin": [-30, big_h, -30], "edge_u": [60, 0, 0], "edge_v": [0, 0, 60], "material": {"type": "mirror", "reflectance": r}}
            ]
        })
    };
    // Each pixel's expected value: the closed form averaged over its floor footprint (4×4).
    let expected = |f: &dyn Fn(f64) -> f64| -> Vec<f64> {
        (0..size * size)
            .map(|k| {
                let (c, row) = ((k % size) as f64, (k / size) as f64);
                let mut sum = 0.0;
                for a in 0..4 {
                    for b in 0..4 {
                        // tan 45° · height: the half-width seen on the floor.
                        let x = cx + height * (2.0 * (c + (a as f64 + 0.5) / 4.0) / size as f64 - 1.0);
                        let z = height * (2.0 * (row + (b as f64 + 0.5) / 4.0) / size as f64 - 1.0);
                        sum += f(x * x + z * z);
                    }
                }
                sum / 16.0
            })
            .collect()
    };
    let (e_both, e_direct) = (expected(&both), expected(&direct));
    let bdpt = render_scene(&scene("bdpt", budget.spp(64)))?;
    let path = render_scene(&scene("path", budget.spp(16)))?;
    let mut points = Vec::new();
    let bands = 8;
    for (name, out, e) in [("bdpt", &bdpt, &e_both), ("path", &path, &e_direct)] {
        for band in 0..bands {
            // The band's columns: its residuals' mean and standard error.
            let ks: Vec<usize> = (0..size * size).filter(|k| (k % size) / (size / bands) == band).collect();
            let n = ks.len() as f64;
            let residual: Vec<f64> = ks.iter().map(|&k| out.beauty[k].g as f64 - e[k]).collect();
            let mean_r = residual.iter().sum::<f64>() / n;
            let se = (residual.iter().map(|v| (v - mean_r).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
            let mean_e = ks.iter().map(|&k| e[k]).sum::<f64>() / n;
            let x = cx + height * (2.0 * (band as f64 + 0.5) / bands as f64 - 1.0);
            points.push(Point { series: name.into(), x, expected: mean_e, measured: mean_e + mean_r, tolerance: SIGMAS * se + FLOOR });
        }
    }
    Ok(monte_carlo(points, Vec::new(), Some(image_of(&bdpt)), "Monte Carlo: 5 standard errors of each band's mean residual (measured − the closed form averaged over each pixel's footprint), from its 512 pixels' spread"))
}

/// XYZ of Planck's law at `t` kelvin against the CIE 1931 functions (1 nm, f64), at Y = 1.
fn blackbody_xyz(t: f64) -> [f64; 3] {
    let mut xyz = [0.0f64; 3];
    for l in 360..=830 {
        let b = lumos_core::spectrum::planck(l as f64, t);
        let c = lumos_core::spectrum::cmf(l as f32);
        (0..3).for_each(|k| xyz[k] += b * c[k] as f64);
    }
    xyz.map(|v| v / xyz[1])
}

fn blackbody_locus(budget: &Budget) -> Result<Measured, String> {
    let mut points = Vec::new();
    for t in [1500.0, 2000.0, 2856.0, 4000.0, 5500.0, 6500.0, 9000.0, 15000.0] {
        let scene = json!({
            "film": {"width": 16, "height": 16, "color_space": "xyz"},
            "camera": {"type": "orthographic", "position": [0, 0, 2], "look_at": [0, 0, 0], "height": 1},
            "render": {"integrator": "local", "spp": budget.spp(64), "spectral": true},
            "objects": [wall(json!({"type": "emitter", "radiance": {"blackbody": t}}))]
        });
        let out = render_scene(&scene)?;
        let (m, se) = region(&out, (0, 0, 16, 16));
        let e = blackbody_xyz(t);
        points.push(mc("X", t, e[0], (m[0], se[0]), 0.0));
        points.push(mc("Z", t, e[2], (m[2], se[2]), 0.0));
    }
    let curves = vec![("X".into(), curve(1500.0, 15000.0, 135, |t| blackbody_xyz(t)[0])), ("Z".into(), curve(1500.0, 15000.0, 135, |t| blackbody_xyz(t)[2]))];
    Ok(monte_carlo(points, curves, None, "Monte Carlo over wavelengths: 5 standard errors of the image mean, from its 256 pixels' spread"))
}

/// The Cornell box and Mitsuba 3's render of it (tests/data/README.md), built into the binary.
const CORNELL_SCENE: &str = include_str!("../../../../tests/data/cornell-box.json");
const CORNELL_REFERENCE: &[u8] = include_bytes!("../../../../tests/data/cornell-box-mitsuba.pfm");
const CORNELL_VARIANCE: &[u8] = include_bytes!("../../../../tests/data/cornell-box-mitsuba-var1024.pfm");

/// Standard errors a Cornell block allows: |t| < 7 with 15 degrees of freedom has a two-sided
/// tail of 4·10⁻⁶, so the 192 blocks and channels fail together by chance once in 1200 runs.
const CORNELL_T: f64 = 7.0;

fn cornell_box(budget: &Budget) -> Result<Measured, String> {
    let decode = |name: &str, bytes: &[u8]| lumos_scene::image_io::decode_image(std::path::Path::new(name), bytes.to_vec()).map_err(|e| e.to_string());
    let reference = decode("cornell-box-mitsuba.pfm", CORNELL_REFERENCE)?;
    let variance = decode("cornell-box-mitsuba-var1024.pfm", CORNELL_VARIANCE)?;
    // 16 independent batches (seeds); --quick renders them at half the resolution, where each
    // block covers the same part of the picture.
    let (k, grid) = (16usize, 8usize);
    let size = if budget.quick { 128 } else { 256 };
    let spp = if budget.quick { 1 } else { 4 };
    let mut batches = Vec::new();
    for seed in 0..k {
        let mut scene: Value = serde_json::from_str(CORNELL_SCENE).map_err(|e| e.to_string())?;
        scene["film"]["width"] = json!(size);
        scene["film"]["height"] = json!(size);
        scene["render"]["spp"] = json!(spp);
        scene["render"]["seed"] = json!(7000 + seed);
        batches.push(render_scene(&scene)?);
    }
    let (w, rb, lb) = (reference.width, reference.width / grid, size / grid);
    let mut points = Vec::new();
    for by in 0..grid {
        for bx in 0..grid {
            for ch in 0..3 {
                let block = |x0: usize, y0: usize, b: usize, stride: usize| (0..b).flat_map(move |y| (0..b).map(move |x| (y0 + y) * stride + x0 + x));
                let n = (rb * rb) as f64;
                let ref_mean = block(bx * rb, by * rb, rb, w).map(|i| reference.data[3 * i + ch] as f64).sum::<f64>() / n;
                // The reference's own noise: 1/16 of a 1024-spp render's variance.
                let ref_var = block(bx * rb, by * rb, rb, w).map(|i| variance.data[3 * i + ch] as f64).sum::<f64>() / (n * n) / 16.0;
                let means: Vec<f64> = batches.iter().map(|b| block(bx * lb, by * lb, lb, size).map(|i| b.beauty[i].to_array()[ch] as f64).sum::<f64>() / (lb * lb) as f64).collect();
                let mean = means.iter().sum::<f64>() / k as f64;
                let var = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / ((k - 1) * k) as f64;
                let channel = ["R", "G", "B"][ch];
                points.push(Point { series: channel.into(), x: ((by * grid + bx) * 3 + ch) as f64, expected: ref_mean, measured: mean, tolerance: CORNELL_T * (var + ref_var).sqrt() + FLOOR });
            }
        }
    }
    Ok(monte_carlo(points, Vec::new(), Some(image_of(&batches[0])), &format!("Monte Carlo, both sides: 7 standard errors of the difference ({k} independent batches for lumos, t with 15 degrees of freedom; Mitsuba's variance from its 1024-spp variance image), all 192 together failing by chance once in 1200 runs")))
}

fn photometric_flux(budget: &Budget) -> Result<Measured, String> {
    // The published flux of tests/data/photometric/rab-7.ies (docs/photometric.md): 531.98 lm
    // by Photometric Toolbox; the exact integral of lumos's bilinear interpolant is 531.8 lm.
    let published = 531.98;
    let n = if budget.quick { 24usize } else { 64 };
    let mut points = Vec::new();
    for scale in [0.5, 1.0, 2.0] {
        let (mut sum, mut sum_sq, mut count) = (0.0f64, 0.0f64, 0usize);
        for (forward, up) in [([1, 0, 0], [0, 1, 0]), ([-1, 0, 0], [0, 1, 0]), ([0, 0, 1], [0, 1, 0]), ([0, 0, -1], [0, 1, 0]), ([0, 1, 0], [0, 0, 1]), ([0, -1, 0], [0, 0, 1])] {
            let scene = json!({
                "film": {"width": n, "height": n},
                "camera": {"type": "perspective", "position": [0, 0, 0], "look_at": forward, "up": up, "fov": 90},
                "render": {"integrator": "local", "spp": 1},
                "lights": [{"type": "photometric", "position": [0, 0, 0], "profile": "builtin:downlight", "intensity": scale}],
                "objects": [{"shape": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"type": "diffuse", "reflectance": 1}}]
            });
            let out = render_scene(&scene)?;
            for (k, p) in out.beauty.iter().enumerate() {
                let (u, v) = ((2.0 * ((k % n) as f64 + 0.5) / n as f64) - 1.0, (2.0 * ((k / n) as f64 + 0.5) / n as f64) - 1.0);
                let d_omega = (2.0 / n as f64).powi(2) / (1.0 + u * u + v * v).powf(1.5);
                let term = p.g as f64 * d_omega; // E · R² · dω with R = 1
                sum += term;
                sum_sq += term * term;
                count += 1;
            }
        }
        // The spread of the 6n² terms as if independent (conservative for a jittered grid).
        let c = count as f64;
        let se = (sum_sq - sum * sum / c).max(0.0).sqrt() / c.sqrt() * (c / (c - 1.0)).sqrt();
        // Beyond the noise: the published figure against the exact integral (0.18 lm) and the
        // pixel-centre solid angles against the jittered sample points (under 10⁻³).
        points.push(mc("", scale, published * scale, (sum, se), (0.2 + 1e-3 * published) * scale));
    }
    Ok(monte_carlo(points, vec![("".into(), curve(0.5, 2.0, 2, |s| published * s))], None, "Monte Carlo over the jittered pixels: 5 standard errors of the sum from its terms' spread, plus the published figure's 0.2 lm from the exact integral and 10⁻³ for the views' pixel-centre solid angles"))
}
