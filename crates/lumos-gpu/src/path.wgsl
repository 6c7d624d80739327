// lumos's `path` integrator (crates/lumos-core/src/integrator/path.rs) as a compute shader, one
// invocation per pixel (a megakernel: docs/gpu.md says why, and what a wavefront would change).
// The same estimator: next-event estimation at every non-delta hit (one light chosen in
// proportion to power, the sky counting as a light) weighted against BSDF sampling by the power
// heuristic; Russian roulette from the third bounce sparing throughputs above 1/3. Its numbers
// are the CPU sampler's (`Sampler::next_1d` / `next_2d` of the Sobol sampler).

const ROULETTE_DEPTH: u32 = 3u;
const ROULETTE_THROUGHPUT: f32 = 0.33333334;

// ---- sampling the materials: Phong (with its mirror and refraction lobes), mirrors, dielectrics ----

// The Phong material's lobe probabilities (diffuse, specular, mirror, transmission) in
// proportion to the mean of K_D, K_S, K_R, K_T (scatter.rs `Phong::lobes`).
fn phong_lobes(mat: Mat) -> vec4<f32> {
    let l = vec4<f32>(average(mat.kd), average(mat.ks), average(mat.kr), average(mat.kt));
    let total = l.x + l.y + l.z + l.w;
    if total <= 0.0 {
        return vec4<f32>(0.0);
    }
    return l / total;
}

// The pdf of Phong's non-delta lobes for wi (`Phong::mixture_pdf`).
fn phong_pdf(mat: Mat, lobes: vec4<f32>, n: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    var pdf = 0.0;
    if lobes.x > 0.0 {
        pdf += lobes.x * max(dot(wi, n), 0.0) * INV_PI;
    }
    if lobes.y > 0.0 {
        let cos_a = dot(reflect_about(wo, n), wi);
        if cos_a > 0.0 {
            pdf += lobes.y * (mat.shininess + 1.0) * 0.5 * INV_PI * pow(cos_a, mat.shininess);
        }
    }
    return pdf;
}

// Phong's f·cos θ_i (diffuse plus specular term).
fn phong_f(mat: Mat, n: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    var diffuse: vec3<f32>;
    var specular: vec3<f32>;
    phong_terms(mat, n, wo, wi, &diffuse, &specular);
    return diffuse + specular;
}

fn sample_bsdf(mat: Mat, n: vec3<f32>, wo: vec3<f32>, entering: bool, u_lobe: f32, u: vec2<f32>) -> BsdfSample {
    let none = BsdfSample(vec3<f32>(0.0), vec3<f32>(0.0), 0.0, false, false);
    let cos_o = dot(wo, n);
    if cos_o <= 0.0 {
        return none;
    }
    let kind = mat.kind;
    if kind == PBR || kind == CONDUCTOR || kind == MEASURED {
        return sample_microfacet(mat, n, wo, entering, u_lobe, u);
    }
    if kind == PHONG {
        let lobes = phong_lobes(mat);
        var x = u_lobe;
        if x < lobes.x + lobes.y {
            var wi: vec3<f32>;
            if x < lobes.x {
                let d = square_to_disc_concentric(u);
                wi = frame_s(n) * d.x + frame_t(n) * d.y + n * sqrt(max(0.0, 1.0 - d.x * d.x - d.y * d.y));
            } else {
                // cos α = u^(1/(n+1)) around R.
                let cos_a = pow(u.x, 1.0 / (mat.shininess + 1.0));
                let sin_a = sqrt(max(1.0 - cos_a * cos_a, 0.0));
                let phi = 2.0 * PI * u.y;
                let r = reflect_about(wo, n);
                wi = frame_s(r) * (sin_a * cos(phi)) + frame_t(r) * (sin_a * sin(phi)) + r * cos_a;
            }
            if dot(wi, n) <= 0.0 {
                return none;
            }
            let pdf = phong_pdf(mat, lobes, n, wo, wi);
            if !(pdf > 0.0) {
                return none;
            }
            return BsdfSample(wi, phong_f(mat, n, wo, wi) / pdf, pdf, false, true);
        }
        x -= lobes.x + lobes.y;
        if x < lobes.z {
            return BsdfSample(reflect_about(wo, n), mat.kr / lobes.z, lobes.z, true, true);
        }
        if lobes.w <= 0.0 {
            return none;
        }
        let kt = mat.kt / lobes.w;
        let ior = mat.ior;
        let eta = select(1.0 / ior, ior, entering);
        let t = refract(wo, n, eta);
        if t.w == 0.0 {
            // Total internal reflection sends the kt share back, as `whitted` does.
            return BsdfSample(reflect_about(wo, n), kt, lobes.w, true, true);
        }
        return BsdfSample(t.xyz, kt / (eta * eta), lobes.w, true, true);
    }
    if kind == MIRROR {
        return BsdfSample(reflect_about(wo, n), mat.ks, 1.0, true, true);
    }
    if kind == DIELECTRIC {
        let eta = select(1.0 / mat.ior, mat.ior, entering);
        let f = fresnel_dielectric(cos_o, eta);
        if u_lobe < f {
            return BsdfSample(reflect_about(wo, n), vec3<f32>(1.0), f, true, true);
        }
        let t = refract(wo, n, eta);
        if t.w == 0.0 {
            return none;
        }
        return BsdfSample(t.xyz, mat.kt / (eta * eta), 1.0 - f, true, true);
    }
    return none;
}

// Whether light sampling is useless at material m (`Material::is_delta`).
fn is_delta(mat: Mat) -> bool {
    if mat.kind == PHONG {
        return all(mat.kd == vec3<f32>(0.0)) && all(mat.ks == vec3<f32>(0.0));
    }
    return !has_local_terms(mat);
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
fn light_sample(mat: Mat, p: vec3<f32>, p_err: vec3<f32>, ng: vec3<f32>, n: vec3<f32>, wo: vec3<f32>, entering: bool, u_light: f32, u_select: f32, u_point: vec2<f32>) -> LightSample {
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
        var s: vec4<f32>;
        wi = sample_sky(u_point, &s);
        if !(s.w > 0.0) {
            return none;
        }
        pdf = p_select * s.w;
        li = s.xyz / pdf;
        to_infinity = true;
    } else {
        let l0 = lights[LIGHT * index];
        let l1 = lights[LIGHT * index + 1u];
        if l0.w == 0.0 {
            wi = l0.xyz;
            li = l1.xyz * (PI / p_select);
            to_infinity = true;
        } else if l0.w == 1.0 {
            var intensity: vec3<f32>;
            let arriving = point_light_arriving(index, p, &intensity);
            if arriving.w == 0.0 {
                return none;
            }
            wi = arriving.xyz;
            li = intensity * (PI / p_select);
            end = l0.xyz;
        } else if l0.w == 2.0 {
            let s = sample_area_light(index, p, u_select, u_point);
            if !s.ok {
                return none;
            }
            pdf = s.pdf * p_select;
            let to = s.p - p;
            wi = to / sqrt(dot(to, to));
            li = area_emission(index, s.uv) / pdf;
            end = offset_ray_origin(s.p, s.p_err, s.n, p - s.p);
        } else {
            return none;
        }
    }
    // The BSDF's f·cos θ_i and its sampling pdf (`Material::eval_pdf`).
    var f: vec3<f32>;
    var bsdf_pdf: f32;
    if mat.kind == PHONG {
        f = phong_f(mat, n, wo, wi);
        bsdf_pdf = phong_pdf(mat, phong_lobes(mat), n, wo, wi);
    } else {
        var diffuse: vec3<f32>;
        var specular: vec3<f32>;
        bsdf_pdf = microfacet_eval(mat, n, wo, wi, entering, &diffuse, &specular);
        f = diffuse + specular;
    }
    if all(f == vec3<f32>(0.0)) || !is_finite3(wi) {
        return none;
    }
    var w = 1.0;
    if pdf > 0.0 {
        w = power_heuristic(pdf, bsdf_pdf);
    }
    let o = offset_ray_origin(p, p_err, ng, wi);
    if to_infinity {
        return LightSample(o, wi, 3.402823e38, f * li * w, true);
    }
    return LightSample(o, end - o, 1.0 - SHADOW_EPSILON, f * li * w, true);
}

// Adds a contribution: at depth 0 (seen directly) to the emission term, else to `indirect`.
fn add(ps: ptr<function, PathState>, depth: u32, c: vec3<f32>) {
    (*ps).radiance += c;
    terms[select(4u, 0u, depth == 0u)] += c;
}

// A path between bounces (`Path::li`'s locals): the ray to trace next, the throughput, the
// radiance gathered, and what MIS needs of the last scattering (its point, pdf, whether delta).
struct PathState {
    ray: Ray,
    beta: vec3<f32>,
    radiance: vec3<f32>,
    has_previous: bool,
    previous_delta: bool,
    previous_pdf: f32,
    previous_p: vec3<f32>,
    depth: u32,
}

fn start_path(camera: Ray) -> PathState {
    return PathState(camera, vec3<f32>(1.0), vec3<f32>(0.0), false, false, 0.0, vec3<f32>(0.0), 0u);
}

// What a bounce leaves to do: its shadow ray (`ok` false: none; `value` what it adds to the
// radiance unless blocked, the throughput included), and whether the path goes on.
struct Bounce {
    shadow: LightSample,
    goes_on: bool,
}

// One bounce of the path at `hit` of its ray (t < 0: it escaped): the light it sees there
// (the sky, or the surface's emission, MIS-weighted against the last scattering's light
// sample), then at a surface below the depth limit the light sample (next-event estimation;
// its dimensions drawn whether used or not), the BSDF's sample of the next ray, and Russian
// roulette.
fn bounce(ps: ptr<function, PathState>, hit: Hit, st: ptr<function, Stream>) -> Bounce {
    var out = Bounce(LightSample(vec3<f32>(0.0), vec3<f32>(0.0), 0.0, vec3<f32>(0.0), false), false);
    let ray = (*ps).ray;
    let depth = (*ps).depth;
    if hit.t < 0.0 {
        let l = sky(ray.d);
        feature_escape(l);
        if has_sky() {
            var w = 1.0;
            if (*ps).has_previous && !(*ps).previous_delta && has_selection() {
                w = power_heuristic((*ps).previous_pdf, selection(light_count()).y * sky_pdf(normalize(ray.d)));
            }
            add(ps, depth, (*ps).beta * l * w);
        }
        return out;
    }
    let sp = shading_point(ray, hit);
    let g = sp.g;
    let wo = sp.wo;
    let n = sp.n;
    let emission = emitted(sp);
    if any(emission != vec3<f32>(0.0)) {
        var w = 1.0;
        let l = prim_light(hit.prim);
        if (*ps).has_previous && !(*ps).previous_delta {
            var pdf_light = 0.0;
            if l != EMPTY && has_selection() {
                pdf_light = area_light_pdf(l, (*ps).previous_p, g.p, g.ng);
            }
            w = power_heuristic((*ps).previous_pdf, pdf_light);
        }
        add(ps, depth, (*ps).beta * emission * w);
    }
    if depth >= params.rows.z {
        return out;
    }
    let p_err = g.p_err;
    // Next-event estimation (the dimensions are drawn whether used or not).
    let u_light = next_1d(st);
    let u_select = next_1d(st);
    let u_point = next_2d(st);
    if !is_delta(sp.mat) {
        out.shadow = light_sample(sp.mat, g.p, p_err, g.ng, n, wo, dot(wo, g.ng) > 0.0, u_light, u_select, u_point);
        out.shadow.value = (*ps).beta * out.shadow.value;
    }
    // Continue the path by sampling the BSDF.
    let u_lobe = next_1d(st);
    let u_dir = next_2d(st);
    let s = sample_bsdf(sp.mat, n, wo, dot(wo, g.ng) > 0.0, u_lobe, u_dir);
    if !s.ok {
        return out;
    }
    let wi = s.wi;
    var beta = (*ps).beta * s.weight;
    (*ps).previous_pdf = s.pdf;
    (*ps).previous_delta = s.delta;
    if all(beta == vec3<f32>(0.0)) || !is_finite3(beta) || !is_finite3(wi) {
        return out;
    }
    (*ps).has_previous = true;
    (*ps).previous_p = g.p;
    (*ps).ray = Ray(offset_ray_origin(g.p, p_err, g.ng, wi), wi);
    (*ps).depth = depth + 1u;
    if depth + 1u >= ROULETTE_DEPTH {
        let q = clamp(1.0 - max(beta.x, max(beta.y, beta.z)) / ROULETTE_THROUGHPUT, 0.0, 0.95);
        if next_1d(st) < q {
            return out;
        }
        beta = beta / (1.0 - q);
    }
    (*ps).beta = beta;
    out.goes_on = true;
    return out;
}

// The shadow ray's light, added unless blocked; drawn one bounce below: never the emission
// term.
fn connect(ps: ptr<function, PathState>, shadow: LightSample) {
    if shadow.ok && !occluded(Ray(shadow.o, shadow.d), shadow.t_max) {
        add(ps, 1u, shadow.value);
    }
}

// The megakernel: the path's bounces in turn.
fn radiance_of(camera: Ray, st: ptr<function, Stream>) -> vec3<f32> {
    var ps = start_path(camera);
    loop {
        let b = bounce(&ps, closest_hit(ps.ray), st);
        connect(&ps, b.shadow);
        if !b.goes_on {
            break;
        }
    }
    return ps.radiance;
}
