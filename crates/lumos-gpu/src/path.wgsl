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

// The pdf per solid angle at `reference` of next-event estimation choosing light l and, on it,
// the point `g` (normal ng): its selection probability × d² / (|cos| × the light's area).
fn area_light_pdf(l: u32, reference: vec3<f32>, p: vec3<f32>, ng: vec3<f32>) -> f32 {
    let to = p - reference;
    let d2 = dot(to, to);
    let cos = abs(dot(ng, to)) / sqrt(d2);
    if !(cos > 0.0) {
        return 0.0;
    }
    return selection(l).y * d2 / (cos * lights[5u * l + 2u].z);
}

// ---- materials: `diffuse` (Lambert), mirrors and emitters (lib.rs `check` refuses the rest) ----

const DIFFUSE: f32 = 1.0;
const MIRROR: f32 = 2.0;

fn material_kind(m: u32) -> f32 {
    return materials[4u * m].w;
}

// A light sample: the shadow ray (origin, direction, t_max) and what it adds unless blocked.
struct LightSample {
    o: vec3<f32>,
    d: vec3<f32>,
    t_max: f32,
    value: vec3<f32>,
    ok: bool,
}

// `light_sample` of path.rs at the surface point (p, p_error, ng) with facing shading normal n,
// for the diffuse reflectance kd.
fn light_sample(p: vec3<f32>, p_err: vec3<f32>, ng: vec3<f32>, n: vec3<f32>, kd: vec3<f32>, u_light: f32, u_select: f32, u_point: vec2<f32>) -> LightSample {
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
            let lp = sample_primitive(bitcast<u32>(area_entry(k).x), u_point);
            let to = lp.p - p;
            let d2 = dot(to, to);
            let cos = abs(dot(lp.n, to)) / sqrt(d2);
            if !(cos > 0.0) {
                return none;
            }
            // As the CPU: the point with pdf (1/area_k) · d²/cos, the primitive with area_k/area.
            pdf = d2 / (cos * l2.z) * p_select;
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
    // The diffuse BRDF's f·cos θ_i and its sampling pdf.
    let cos_i = dot(wi, n);
    if !(cos_i > 0.0) || !is_finite3(wi) {
        return none;
    }
    let f = kd * (INV_PI * cos_i);
    var w = 1.0;
    if pdf > 0.0 {
        w = power_heuristic(pdf, cos_i * INV_PI);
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
        let mat_e = materials[4u * m + 3u];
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
        let kind = material_kind(m);
        let p_err = point_error(g.p);
        // Next-event estimation (the dimensions are drawn whether used or not).
        let u_light = next_1d(st);
        let u_select = next_1d(st);
        let u_point = next_2d(st);
        let kd = materials[4u * m + 1u].xyz;
        if kind == DIFFUSE {
            let ls = light_sample(g.p, p_err, g.ng, n, kd, u_light, u_select, u_point);
            if ls.ok && !occluded(Ray(ls.o, ls.d), ls.t_max) {
                radiance += beta * ls.value;
            }
        }
        // Continue the path by sampling the BSDF.
        let u_lobe = next_1d(st);
        let u_dir = next_2d(st);
        var wi: vec3<f32>;
        if kind == DIFFUSE {
            let d = square_to_disc_concentric(u_dir);
            let z = sqrt(max(0.0, 1.0 - d.x * d.x - d.y * d.y));
            if !(z > 0.0) {
                break;
            }
            wi = frame_s(n) * d.x + frame_t(n) * d.y + n * z;
            beta *= kd;
            previous_pdf = z * INV_PI;
            previous_delta = false;
        } else if kind == MIRROR {
            wi = 2.0 * dot(wo, n) * n - wo;
            beta *= materials[4u * m + 2u].xyz;
            previous_pdf = 1.0;
            previous_delta = true;
        } else {
            break;
        }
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
