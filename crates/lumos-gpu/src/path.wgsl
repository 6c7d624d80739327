// lumos's `path` integrator (crates/lumos-core/src/integrator/path.rs) as a compute shader, one
// invocation per pixel (a megakernel: docs/gpu.md says why, and what a wavefront would change).
// The same estimator: next-event estimation at every non-delta hit (one light chosen in
// proportion to power, the sky counting as a light) weighted against BSDF sampling by the power
// heuristic; Russian roulette from the third bounce sparing throughputs above 1/3. Its numbers
// are the CPU sampler's (`Sampler::next_1d` / `next_2d` of the Sobol sampler).

const SOBOL_DIMENSIONS: u32 = 12u;
const ROULETTE_DEPTH: u32 = 3u;
const ROULETTE_THROUGHPUT: f32 = 0.33333334;
const SHADOW_EPSILON: f32 = 1e-4;
const SAMPLE_KEY: vec2<u32> = vec2<u32>(0xd192ed03u, 0xd1b54a32u);

// A camera sample's numbers after its pixel position.
struct Stream {
    pixel_key: vec2<u32>,
    key: vec2<u32>,
    reversed: u32,
    dimension: u32,
}

fn stream(pixel_key: vec2<u32>, index: u32) -> Stream {
    // The pixel position was dimension 1.
    return Stream(pixel_key, mix64(pixel_key ^ mul64(vec2<u32>(index, 0u), SAMPLE_KEY)), reverseBits(index), 1u);
}

fn dimension_seed(key: vec2<u32>, dimension: u32) -> vec2<u32> {
    return mix64(key ^ mul64(vec2<u32>(dimension, 0u), GOLDEN));
}

// `Sampler::uniform`: the top 24 bits of a hash of (sample, dimension).
fn uniform_number(s: ptr<function, Stream>) -> f32 {
    (*s).dimension += 1u;
    return f32(dimension_seed((*s).key, (*s).dimension).y >> 8u) * (1.0 / 16777216.0);
}

fn next_1d(s: ptr<function, Stream>) -> f32 {
    if (*s).dimension < SOBOL_DIMENSIONS {
        (*s).dimension += 1u;
        let seed = dimension_seed((*s).pixel_key, (*s).dimension);
        let j = reverseBits(laine_karras((*s).reversed, seed.x));
        return to_unit(reverseBits(laine_karras(j, seed.y)));
    }
    return uniform_number(s);
}

fn next_2d(s: ptr<function, Stream>) -> vec2<f32> {
    if (*s).dimension < SOBOL_DIMENSIONS {
        (*s).dimension += 1u;
        let seed = dimension_seed((*s).pixel_key, (*s).dimension);
        let seed_y = mix64(seed).x;
        let j = reverseBits(laine_karras((*s).reversed, seed.x));
        let x = reverseBits(laine_karras(j, seed.y));
        let y = reverseBits(laine_karras(reverseBits(sobol1(j)), seed_y));
        return vec2<f32>(to_unit(x), to_unit(y));
    }
    let u = uniform_number(s);
    return vec2<f32>(u, uniform_number(s));
}

// ---- geometry helpers ----

// `Frame::from_normal` (Duff et al. 2017): s and t of the frame around unit n.
fn frame_s(n: vec3<f32>) -> vec3<f32> {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    return vec3<f32>(1.0 + sign * n.x * n.x * a, sign * n.x * n.y * a, -sign * n.x);
}

fn frame_t(n: vec3<f32>) -> vec3<f32> {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    return vec3<f32>(n.x * n.y * a, sign + n.y * n.y * a, -n.y);
}

fn square_to_disc_concentric(u: vec2<f32>) -> vec2<f32> {
    let o = 2.0 * u - vec2<f32>(1.0);
    if o.x == 0.0 && o.y == 0.0 {
        return vec2<f32>(0.0);
    }
    if abs(o.x) > abs(o.y) {
        let phi = (PI / 4.0) * (o.y / o.x);
        return o.x * vec2<f32>(cos(phi), sin(phi));
    }
    let phi = PI / 2.0 - (PI / 4.0) * (o.x / o.y);
    return o.y * vec2<f32>(cos(phi), sin(phi));
}

fn square_to_uniform_sphere(u: vec2<f32>) -> vec3<f32> {
    let z = 1.0 - 2.0 * u.x;
    let r = sqrt(max(0.0, 1.0 - z * z));
    let phi = 2.0 * PI * u.y;
    return vec3<f32>(r * cos(phi), r * sin(phi), z);
}

// One ulp up (`up`) or down from x.
fn ulp_step(x: f32, up: bool) -> f32 {
    if x == 0.0 {
        return select(-1.4e-45, 1.4e-45, up);
    }
    let bits = bitcast<u32>(x);
    if (x > 0.0) == up {
        return bitcast<f32>(bits + 1u);
    }
    return bitcast<f32>(bits - 1u);
}

// `offset_ray_origin`: p moved off its surface by its error bound, to the side of w.
fn offset_ray_origin(p: vec3<f32>, p_error: vec3<f32>, n: vec3<f32>, w: vec3<f32>) -> vec3<f32> {
    let d = dot(abs(n), p_error);
    var offset = n * d;
    if dot(w, n) < 0.0 {
        offset = -offset;
    }
    var po = p + offset;
    for (var i = 0u; i < 3u; i++) {
        if offset[i] != 0.0 {
            po[i] = ulp_step(po[i], offset[i] > 0.0);
        }
    }
    return po;
}

// A conservative bound on the rounding error of a computed surface point p.
fn point_error(p: vec3<f32>) -> vec3<f32> {
    return abs(p) * gamma(7.0);
}

fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    let b2 = b * b;
    if a2 + b2 > 0.0 {
        return a2 / (a2 + b2);
    }
    return 0.0;
}

fn is_finite3(v: vec3<f32>) -> bool {
    let m = vec3<u32>(0x7f800000u);
    return all((bitcast<vec3<u32>>(v) & m) != m);
}

// ---- lights ----

fn light_count() -> u32 {
    return params.rows.w;
}

// The light selection's entry i (i = light_count(): the sky): (end in the CDF, probability).
fn selection(i: u32) -> vec2<f32> {
    return lights[5u * light_count() + i].xy;
}

fn has_selection() -> bool {
    return params.seed.z != 0u;
}

fn area_entry(i: u32) -> vec4<f32> {
    return lights[6u * light_count() + 1u + i];
}

// A point sampled uniformly on primitive p: position, normal; its area from the light's entry.
struct LightPoint {
    p: vec3<f32>,
    n: vec3<f32>,
}

fn sample_primitive(p: u32, u: vec2<f32>) -> LightPoint {
    let base = prim_base(p);
    let kind = prim_kind(p);
    if kind == 0u {
        let p0 = prim_data[base].xyz;
        let p1 = prim_data[base + 1u].xyz;
        let p2 = prim_data[base + 2u].xyz;
        let su = sqrt(u.x);
        let b0 = 1.0 - su;
        let b1 = u.y * su;
        return LightPoint(p0 * b0 + p1 * b1 + p2 * (1.0 - b0 - b1), normalize(cross(p1 - p0, p2 - p0)));
    }
    if kind == 1u {
        let c = prim_data[base];
        let n = square_to_uniform_sphere(u);
        return LightPoint(c.xyz + n * c.w, n);
    }
    if kind == 2u {
        return LightPoint(prim_data[base].xyz + prim_data[base + 1u].xyz * u.x + prim_data[base + 2u].xyz * u.y, prim_data[base + 3u].xyz);
    }
    let c = prim_data[base];
    let n = prim_data[base + 1u].xyz;
    let d = square_to_disc_concentric(u);
    return LightPoint(c.xyz + (frame_s(n) * d.x + frame_t(n) * d.y) * c.w, n);
}

// The single sphere of area light l, if that is what it is (as the CPU, such a light is
// sampled by the cone it subtends rather than by area).
fn light_sphere(l: u32) -> u32 {
    let l2 = lights[5u * l + 2u];
    if bitcast<u32>(l2.y) != 1u {
        return EMPTY;
    }
    let prim = bitcast<u32>(area_entry(bitcast<u32>(l2.x)).x);
    if prim_kind(prim) == 1u {
        return prim;
    }
    return EMPTY;
}

// Whether `reference` is inside the sphere (c, r) or on it (`Sphere::sample_solid_angle`).
fn inside_sphere(c: vec4<f32>, reference: vec3<f32>) -> bool {
    let to_center = c.xyz - reference;
    return dot(to_center, to_center) <= c.w * c.w * 1.0001;
}

// The cone the sphere (c, r) subtends from outside: cos of its half-angle.
fn cone_cos_max(c: vec4<f32>, reference: vec3<f32>) -> f32 {
    let to_center = c.xyz - reference;
    return sqrt(max(1.0 - c.w * c.w / dot(to_center, to_center), 0.0));
}

// The pdf per solid angle at `reference` of next-event estimation choosing light l and, on it,
// the point `g` (normal ng): its selection probability × d² / (|cos| × the light's area), or for
// a sphere seen from outside × the cone's uniform density.
fn area_light_pdf(l: u32, reference: vec3<f32>, p: vec3<f32>, ng: vec3<f32>) -> f32 {
    let sphere = light_sphere(l);
    if sphere != EMPTY {
        let c = prim_data[prim_base(sphere)];
        if !inside_sphere(c, reference) {
            return selection(l).y / (2.0 * PI * (1.0 - cone_cos_max(c, reference)));
        }
    }
    let to = p - reference;
    let d2 = dot(to, to);
    let cos = abs(dot(ng, to)) / sqrt(d2);
    if !(cos > 0.0) {
        return 0.0;
    }
    return selection(l).y * d2 / (cos * lights[5u * l + 2u].z);
}

// ---- materials: Phong (with its mirror and refraction lobes), mirrors, dielectrics, emitters ----

const PHONG: f32 = 1.0;
const MIRROR: f32 = 2.0;
const DIELECTRIC: f32 = 3.0;

fn material_kind(m: u32) -> f32 {
    return materials[6u * m].w;
}

fn average(c: vec3<f32>) -> f32 {
    return (c.x + c.y + c.z) / 3.0;
}

// The Phong material's lobe probabilities (diffuse, specular, mirror, transmission) in
// proportion to the mean of K_D, K_S, K_R, K_T (scatter.rs `Phong::lobes`).
fn phong_lobes(m: u32) -> vec4<f32> {
    let l = vec4<f32>(average(materials[6u * m + 1u].xyz), average(materials[6u * m + 2u].xyz), average(materials[6u * m + 4u].xyz), average(materials[6u * m + 5u].xyz));
    let total = l.x + l.y + l.z + l.w;
    if total <= 0.0 {
        return vec4<f32>(0.0);
    }
    return l / total;
}

fn reflect_about(wo: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return 2.0 * dot(wo, n) * n - wo;
}

// The pdf of Phong's non-delta lobes for wi (`Phong::mixture_pdf`).
fn phong_pdf(m: u32, lobes: vec4<f32>, n: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    var pdf = 0.0;
    if lobes.x > 0.0 {
        pdf += lobes.x * max(dot(wi, n), 0.0) * INV_PI;
    }
    if lobes.y > 0.0 {
        let cos_a = dot(reflect_about(wo, n), wi);
        if cos_a > 0.0 {
            let shininess = materials[6u * m + 1u].w;
            pdf += lobes.y * (shininess + 1.0) * 0.5 * INV_PI * pow(cos_a, shininess);
        }
    }
    return pdf;
}

// Phong's f·cos θ_i (diffuse plus specular term).
fn phong_f(m: u32, n: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    var diffuse: vec3<f32>;
    var specular: vec3<f32>;
    phong_terms(m, n, wo, wi, &diffuse, &specular);
    return diffuse + specular;
}

// `fresnel_dielectric`.
fn fresnel_dielectric(cos_i0: f32, eta: f32) -> f32 {
    let cos_i = clamp(cos_i0, 0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = sqrt(1.0 - sin2_t);
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

// `refract` of wo through the boundary with normal n (on wo's side); w = 0 under total
// internal reflection, else 1.
fn refract(wo: vec3<f32>, n: vec3<f32>, eta: f32) -> vec4<f32> {
    let cos_i = dot(wo, n);
    let sin2_t = max(1.0 - cos_i * cos_i, 0.0) / (eta * eta);
    if sin2_t >= 1.0 {
        return vec4<f32>(0.0);
    }
    let cos_t = sqrt(1.0 - sin2_t);
    return vec4<f32>(normalize(-wo / eta + n * (cos_i / eta - cos_t)), 1.0);
}

// A BSDF sample (`Material::sample`): direction, weight f·cos/pdf, pdf, whether a delta lobe.
struct BsdfSample {
    wi: vec3<f32>,
    weight: vec3<f32>,
    pdf: f32,
    delta: bool,
    ok: bool,
}

fn sample_bsdf(m: u32, n: vec3<f32>, wo: vec3<f32>, entering: bool, u_lobe: f32, u: vec2<f32>) -> BsdfSample {
    let none = BsdfSample(vec3<f32>(0.0), vec3<f32>(0.0), 0.0, false, false);
    let cos_o = dot(wo, n);
    if cos_o <= 0.0 {
        return none;
    }
    let kind = material_kind(m);
    if kind == PHONG {
        let lobes = phong_lobes(m);
        var x = u_lobe;
        if x < lobes.x + lobes.y {
            var wi: vec3<f32>;
            if x < lobes.x {
                let d = square_to_disc_concentric(u);
                wi = frame_s(n) * d.x + frame_t(n) * d.y + n * sqrt(max(0.0, 1.0 - d.x * d.x - d.y * d.y));
            } else {
                // cos α = u^(1/(n+1)) around R.
                let shininess = materials[6u * m + 1u].w;
                let cos_a = pow(u.x, 1.0 / (shininess + 1.0));
                let sin_a = sqrt(max(1.0 - cos_a * cos_a, 0.0));
                let phi = 2.0 * PI * u.y;
                let r = reflect_about(wo, n);
                wi = frame_s(r) * (sin_a * cos(phi)) + frame_t(r) * (sin_a * sin(phi)) + r * cos_a;
            }
            if dot(wi, n) <= 0.0 {
                return none;
            }
            let pdf = phong_pdf(m, lobes, n, wo, wi);
            if !(pdf > 0.0) {
                return none;
            }
            return BsdfSample(wi, phong_f(m, n, wo, wi) / pdf, pdf, false, true);
        }
        x -= lobes.x + lobes.y;
        if x < lobes.z {
            return BsdfSample(reflect_about(wo, n), materials[6u * m + 4u].xyz / lobes.z, lobes.z, true, true);
        }
        if lobes.w <= 0.0 {
            return none;
        }
        let kt = materials[6u * m + 5u].xyz / lobes.w;
        let ior = materials[6u * m + 4u].w;
        let eta = select(1.0 / ior, ior, entering);
        let t = refract(wo, n, eta);
        if t.w == 0.0 {
            // Total internal reflection sends the kt share back, as `whitted` does.
            return BsdfSample(reflect_about(wo, n), kt, lobes.w, true, true);
        }
        return BsdfSample(t.xyz, kt / (eta * eta), lobes.w, true, true);
    }
    if kind == MIRROR {
        return BsdfSample(reflect_about(wo, n), materials[6u * m + 2u].xyz, 1.0, true, true);
    }
    if kind == DIELECTRIC {
        let ior = materials[6u * m + 4u].w;
        let eta = select(1.0 / ior, ior, entering);
        let f = fresnel_dielectric(cos_o, eta);
        if u_lobe < f {
            return BsdfSample(reflect_about(wo, n), vec3<f32>(1.0), f, true, true);
        }
        let t = refract(wo, n, eta);
        if t.w == 0.0 {
            return none;
        }
        return BsdfSample(t.xyz, materials[6u * m + 5u].xyz / (eta * eta), 1.0 - f, true, true);
    }
    return none;
}

// Whether light sampling is useless at material m (`Material::is_delta`).
fn is_delta(m: u32) -> bool {
    if material_kind(m) == PHONG {
        return all(materials[6u * m + 1u].xyz == vec3<f32>(0.0)) && all(materials[6u * m + 2u].xyz == vec3<f32>(0.0));
    }
    return true;
}

// A light sample: the shadow ray (origin, direction, t_max) and what it adds unless blocked.
struct LightSample {
    o: vec3<f32>,
    d: vec3<f32>,
    t_max: f32,
    value: vec3<f32>,
    ok: bool,
}

// `light_sample` of path.rs at the surface point (p, p_error, ng) of Phong material m, with
// facing shading normal n, seen from wo.
fn light_sample(m: u32, p: vec3<f32>, p_err: vec3<f32>, ng: vec3<f32>, n: vec3<f32>, wo: vec3<f32>, u_light: f32, u_select: f32, u_point: vec2<f32>) -> LightSample {
    var none = LightSample(vec3<f32>(0.0), vec3<f32>(0.0), 0.0, vec3<f32>(0.0), false);
    if !has_selection() {
        return none;
    }
    let count = light_count();
    // The light: the first entry whose end in the CDF passes u (a zero-probability entry never).
    var index = count;
    for (var i = 0u; i <= count; i++) {
        let e = selection(i);
        if e.y > 0.0 {
            index = i;
            if u_light < e.x {
                break;
            }
        }
    }
    let p_select = selection(index).y;
    var wi: vec3<f32>;
    var li: vec3<f32>;
    var pdf = -1.0;
    var end = vec3<f32>(0.0);
    var to_infinity = false;
    if index == count {
        wi = square_to_uniform_sphere(u_point);
        pdf = p_select / (4.0 * PI);
        li = params.background.xyz / pdf;
        to_infinity = true;
    } else {
        let l0 = lights[5u * index];
        let l1 = lights[5u * index + 1u];
        if l0.w == 0.0 {
            wi = l0.xyz;
            li = l1.xyz * (PI / p_select);
            to_infinity = true;
        } else if l0.w == 1.0 {
            let to = l0.xyz - p;
            let dist = length(to);
            if !(dist > 0.0) {
                return none;
            }
            wi = to / dist;
            let l2 = lights[5u * index + 2u];
            var angular = 1.0;
            if l2.w != 0.0 {
                let l3 = lights[5u * index + 3u];
                let l4 = lights[5u * index + 4u];
                let cos_a = dot(l3.xyz, -wi);
                if cos_a < l3.w {
                    angular = 0.0;
                } else {
                    let edge = smoothstep_edge(l3.w, l4.x, cos_a);
                    if l4.y == 0.0 { angular = edge; } else { angular = edge * pow(max(cos_a, 0.0), l4.y); }
                }
            }
            var window = 1.0;
            if l1.w > 0.0 {
                let x = dist / l1.w;
                let x2 = x * x;
                let w = clamp(1.0 - x2 * x2, 0.0, 1.0);
                window = w * w;
            }
            let polynomial = l2.x + l2.y * dist + l2.z * dist * dist;
            li = l1.xyz * (angular * window / polynomial) * (PI / p_select);
            end = l0.xyz;
        } else if l0.w == 2.0 {
            // An area light: one of its primitives by area, a point on it uniformly.
            let l2 = lights[5u * index + 2u];
            let first = bitcast<u32>(l2.x);
            let n_prims = bitcast<u32>(l2.y);
            var k = first;
            for (var i = first; i < first + n_prims; i++) {
                k = i;
                if u_select < area_entry(i).y {
                    break;
                }
            }
            var lp = sample_primitive(bitcast<u32>(area_entry(k).x), u_point);
            let sphere = light_sphere(index);
            var cone = false;
            if sphere != EMPTY {
                let c = prim_data[prim_base(sphere)];
                if !inside_sphere(c, p) {
                    // A direction in the cone the sphere subtends, and where it meets the sphere.
                    let cos_max = cone_cos_max(c, p);
                    let axis = normalize(c.xyz - p);
                    let cos_t = (1.0 - u_point.x) + u_point.x * cos_max;
                    let sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
                    let phi = 2.0 * PI * u_point.y;
                    let w = frame_s(axis) * (cos(phi) * sin_t) + frame_t(axis) * (sin(phi) * sin_t) + axis * cos_t;
                    var t = intersect_sphere(Ray(p, w), prim_base(sphere), 3.402823e38);
                    if t < 0.0 {
                        t = dot(w, c.xyz - p);
                    }
                    let local = p + w * t - c.xyz;
                    let n = local / length(local);
                    lp = LightPoint(c.xyz + n * c.w, n);
                    pdf = p_select / (2.0 * PI * (1.0 - cos_max));
                    cone = true;
                }
            }
            let to = lp.p - p;
            let d2 = dot(to, to);
            let cos = abs(dot(lp.n, to)) / sqrt(d2);
            if !(cos > 0.0) {
                return none;
            }
            // As the CPU: the point with pdf (1/area_k) · d²/cos, the primitive with area_k/area.
            if !cone {
                pdf = d2 / (cos * l2.z) * p_select;
            }
            if !(l1.w != 0.0 || dot(lp.n, p - lp.p) > 0.0) || !(pdf > 0.0) {
                return none;
            }
            wi = to / sqrt(d2);
            li = l1.xyz / pdf;
            end = offset_ray_origin(lp.p, point_error(lp.p), lp.n, p - lp.p);
        } else {
            return none;
        }
    }
    // The BSDF's f·cos θ_i and its sampling pdf (`Material::eval_pdf`).
    let f = phong_f(m, n, wo, wi);
    if all(f == vec3<f32>(0.0)) || !is_finite3(wi) {
        return none;
    }
    var w = 1.0;
    if pdf > 0.0 {
        w = power_heuristic(pdf, phong_pdf(m, phong_lobes(m), n, wo, wi));
    }
    let o = offset_ray_origin(p, p_err, ng, wi);
    if to_infinity {
        return LightSample(o, wi, 3.402823e38, f * li * w, true);
    }
    return LightSample(o, end - o, 1.0 - SHADOW_EPSILON, f * li * w, true);
}

fn path_radiance(camera: Ray, st: ptr<function, Stream>) -> vec3<f32> {
    var radiance = vec3<f32>(0.0);
    var beta = vec3<f32>(1.0);
    var ray = camera;
    var has_previous = false;
    var previous_p = vec3<f32>(0.0);
    var previous_pdf = 0.0;
    var previous_delta = false;
    var depth = 0u;
    let has_sky = any(params.background.xyz != vec3<f32>(0.0));
    loop {
        let hit = closest_hit(ray);
        if hit.t < 0.0 {
            if has_sky {
                var w = 1.0;
                if has_previous && !previous_delta && has_selection() {
                    w = power_heuristic(previous_pdf, selection(light_count()).y / (4.0 * PI));
                }
                radiance += beta * params.background.xyz * w;
            }
            break;
        }
        let m = prim_material(hit.prim);
        let g = surface(ray, hit);
        let wo = -normalize(ray.d);
        var n = g.ns;
        if dot(n, wo) < 0.0 { n = -n; }
        let mat_e = materials[6u * m + 3u];
        if (mat_e.w != 0.0 || dot(g.ng, wo) > 0.0) && any(mat_e.xyz != vec3<f32>(0.0)) {
            var w = 1.0;
            let l = prim_light(hit.prim);
            if has_previous && !previous_delta {
                var pdf_light = 0.0;
                if l != EMPTY && has_selection() {
                    pdf_light = area_light_pdf(l, previous_p, g.p, g.ng);
                }
                w = power_heuristic(previous_pdf, pdf_light);
            }
            radiance += beta * mat_e.xyz * w;
        }
        if depth >= params.rows.z {
            break;
        }
        let p_err = point_error(g.p);
        // Next-event estimation (the dimensions are drawn whether used or not).
        let u_light = next_1d(st);
        let u_select = next_1d(st);
        let u_point = next_2d(st);
        if !is_delta(m) {
            let ls = light_sample(m, g.p, p_err, g.ng, n, wo, u_light, u_select, u_point);
            if ls.ok && !occluded(Ray(ls.o, ls.d), ls.t_max) {
                radiance += beta * ls.value;
            }
        }
        // Continue the path by sampling the BSDF.
        let u_lobe = next_1d(st);
        let u_dir = next_2d(st);
        let s = sample_bsdf(m, n, wo, dot(wo, g.ng) > 0.0, u_lobe, u_dir);
        if !s.ok {
            break;
        }
        let wi = s.wi;
        beta *= s.weight;
        previous_pdf = s.pdf;
        previous_delta = s.delta;
        if all(beta == vec3<f32>(0.0)) || !is_finite3(beta) || !is_finite3(wi) {
            break;
        }
        has_previous = true;
        previous_p = g.p;
        ray = Ray(offset_ray_origin(g.p, p_err, g.ng, wi), wi);
        depth++;
        if depth >= ROULETTE_DEPTH {
            let q = clamp(1.0 - max(beta.x, max(beta.y, beta.z)) / ROULETTE_THROUGHPUT, 0.0, 0.95);
            if next_1d(st) < q {
                break;
            }
            beta = beta / (1.0 - q);
        }
    }
    return radiance;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let x = id.x;
    let y = params.rows.x + id.y;
    if x >= params.size.x || y >= params.rows.x + params.rows.y || y >= params.size.y {
        return;
    }
    let key = pixel_key(x, y);
    let inv_width = 1.0 / f32(params.size.x);
    let inv_height = 1.0 / f32(params.size.y);
    var sum = vec3<f32>(0.0);
    var count = 0u;
    for (var i = 0u; i < params.size.z; i++) {
        let f = pixel_position(key, i);
        let px = f32(x) + f.x;
        let py = f32(y) + f.y;
        let ray = generate_ray(vec2<f32>(px * inv_width, py * inv_height));
        var st = stream(key, i);
        var l = path_radiance(ray, &st);
        if !is_finite3(l) {
            // Dropped, as the CPU drops a NaN or infinite sample.
            continue;
        }
        if params.seed.w != 0u {
            let m = max(l.x, max(l.y, l.z));
            if m > params.cam_up.w {
                l = l * (params.cam_up.w / m);
            }
        }
        sum += l;
        count++;
    }
    film[y * params.size.x + x] = vec4<f32>(sum / f32(max(count, 1u)), f32(count));
}
