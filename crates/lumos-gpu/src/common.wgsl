// What lumos's compute shaders share (src/lib.rs puts this file in front of local.wgsl,
// whitted.wgsl and path.wgsl): the bindings, the sampler, the camera, the BVH walk, the
// primitive tests, the material kinds and the direct lighting of `local` and `whitted`.
// Every formula is the CPU's (crates/lumos-core), ported line for line where the result must
// match it: the sampler's Sobol numbers, the camera, the watertight triangle test, the Phong
// terms of the combined equation, the punctual lights. The layouts of the buffers are written
// by src/upload.rs; a change to one is a change to both.

struct Params {
    // width, height, spp, BVH root reference
    size: vec4<u32>,
    // seed (low, high), whether anything emits (a light selection exists), clamp on (1) or off (0)
    seed: vec4<u32>,
    // camera position, projection (0 perspective, 1 orthographic)
    cam_pos: vec4<f32>,
    // forward, half width
    cam_forward: vec4<f32>,
    // right, half height
    cam_right: vec4<f32>,
    // up, clamp limit
    cam_up: vec4<f32>,
    // background radiance (rgb), the environment map's id among the textures (−1: none)
    background: vec4<f32>,
    // the ambient lights' summed intensity I_A (rgb)
    ambient: vec4<f32>,
    // first row of this dispatch, rows, max depth (0xffffffff: none), light count (all kinds)
    rows: vec4<u32>,
    // `local`'s samples per area light n, the ⌈√n⌉-wide grid that stratifies them (nx, ny), and
    // whether the AOVs are kept (1) or not (0)
    strata: vec4<u32>,
    // the thin lens: aperture radius (0: a pinhole), focus distance; the pixel filter's table's
    // id among the textures (−1: the box), and whether its weights are signed (1: the film keeps
    // each pixel's weight sum, which divides it) or all 1 (0: the sample count divides it)
    lens: vec4<f32>,
    // the sampler (0 sobol, 1 stratified, 2 independent), the ⌈√spp⌉-wide grid of its pixel
    // positions (nx, ny)
    sampler: vec4<u32>,
    // 1/spp, 1/nx, 1/ny as the CPU rounds them
    inverse: vec4<f32>,
    // this dispatch's sample indices: the first, how many
    samples: vec4<u32>,
    // the wavefront's (wavefront.wgsl): the paths its state has room for, the paths of this
    // dispatch (its pixels times its sample indices), its pixels
    wave: vec4<u32>,
    // the camera's response in RGB mode, film = M · linear sRGB (exposure, white balance, an
    // XYZ film), by rows: applied to each sample before the clamp compares the largest channel
    // of its film value, as on the CPU
    response_x: vec4<f32>,
    response_y: vec4<f32>,
    response_z: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
// 56 words per wide node: 48 box planes (f32 bits; rows lower x, y, z, upper x, y, z; a lane
// per child), then 8 child references.
@group(0) @binding(1) var<storage, read> nodes: array<u32>;
// Leaf primitive indices: blocks of four (0xffffffff in spare lanes), then the runs of
// primitives tested one at a time; `params`-free offsets: a scalar leaf's entries start at
// `scalar_base` (the first word of `info`).
@group(0) @binding(2) var<storage, read> leaf_prims: array<u32>;
// Word 0: where the scalar runs start in `leaf_prims`; from word 4, four words per primitive: its
// first vec4 in `prim_data`, kind | material << 3, its area light (0xffffffff: none), and for a
// triangle whether it has texture coordinates (1) and vertex normals (2). A triangle's data are
// (p_k, u_k) for its three vertices, then where it has either (n_k, v_k).
@group(0) @binding(3) var<storage, read> info: array<u32>;
@group(0) @binding(4) var<storage, read> prim_data: array<vec4<f32>>;
// Ten vec4 per material (`MATERIAL`): (K_A, kind: 1 Phong, 2 mirror, 3 dielectric, 0 none of
// them), (K_D, shininess), (K_S or a mirror's reflectance, normalised), (emission, two-sided),
// (K_R, index of refraction), (K_T or a dielectric's tint, 0), (the denoiser's albedo, 1 where
// the features look through it: a delta material that is not an emitter), then the textures of
// K_A, K_D, K_S, K_R and of K_T, each an id in `textures` or −1 where the slot's colour is
// constant, (after K_T's) 1 where the albedo varies with them, the normal map's id or −1, the
// metallic-roughness map's id or −1; then (the emission's texture id or −1, 1 where any of these
// is a texture: the hit's uv is read, 0, 0).
@group(0) @binding(5) var<storage, read> materials: array<vec4<f32>>;
const MATERIAL: u32 = 10u;
// Seven vec4 per light of the scene (`LIGHT`), in its order: (position or direction to the
// light, type 0 directional / 1 point / 2 area / 3 ambient), then for a point light (intensity,
// range or 0), (kc, kl, kq, spot 0/1), (axis, cos cutoff), (cos falloff start, exponent, 0, 0),
// (the photometric profile's nadir, its table's id among the textures or −1),
// (its C = 0° direction, 0); for a directional light (intensity, 0); for an area light (emission,
// two-sided), (first entry of its primitives and their count as u32 bits, total area, the
// emission's texture id or −1). Then the light selection,
// one vec4 per light and one for the sky (its end in the CDF, its probability); then the area
// lights' primitives, one vec4 each (primitive as u32 bits, end in the light's CDF by area, area).
@group(0) @binding(6) var<storage, read> lights: array<vec4<f32>>;
const LIGHT: u32 = 7u;
// The film in the CPU's fixed point (lumos_core::film): per pixel FILM_HEAD words (the count of
// finite samples, then Σ w in units of 2⁻³² as a 64-bit integer, low word first), then per
// layer and channel Σ w·v in units of 2⁻²⁴ (64 bits each): the image, and with the AOVs
// (`strata.w`) the terms emission, ambient, diffuse, specular, indirect, then albedo and normal.
// Integers add associatively, so the film is the same bit for bit however the samples are split
// among dispatches and passes.
@group(0) @binding(7) var<storage, read_write> film: array<u32>;
const FILM_HEAD: u32 = 3u;
// The textures (src/upload.rs `TextureTable`): word 0 where the texels start, from word 4
// sixteen words per texture (kind 1 checker / 2 image, wrap | filter << 1, width, height, scale
// u and v as f32 bits, first texel relative to the texels' start, 0, even rgb, 0, odd rgb, 0),
// then the texels, rgb as f32 bits, bottom row first. Kinds 3 (a photometric table) and 4 (an
// environment map) have headers too, word 6 where their data start among the texels.
@group(0) @binding(8) var<storage, read> textures: array<u32>;

const LEAF: u32 = 0x80000000u;
const SCALAR_LEAF: u32 = 0x40000000u;
const EMPTY: u32 = 0xffffffffu;
const INV_PI: f32 = 0.31830988618379067;
const PI: f32 = 3.14159265358979323;
const MACHINE_EPSILON: f32 = 5.960464477539063e-8;

fn gamma(n: f32) -> f32 {
    return (n * MACHINE_EPSILON) / (1.0 - n * MACHINE_EPSILON);
}

// ---- 64-bit integers as (low, high) pairs: WGSL has none ----

fn mul_hi(x: u32, y: u32) -> u32 {
    let x0 = x & 0xffffu;
    let x1 = x >> 16u;
    let y0 = y & 0xffffu;
    let y1 = y >> 16u;
    let p00 = x0 * y0;
    let p01 = x0 * y1;
    let p10 = x1 * y0;
    let p11 = x1 * y1;
    let mid = (p00 >> 16u) + (p01 & 0xffffu) + (p10 & 0xffffu);
    return p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
}

fn mul64(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    return vec2<u32>(a.x * b.x, mul_hi(a.x, b.x) + a.x * b.y + a.y * b.x);
}

// a >> s for 0 < s < 32.
fn shr64(a: vec2<u32>, s: u32) -> vec2<u32> {
    return vec2<u32>((a.x >> s) | (a.y << (32u - s)), a.y >> s);
}

// SplitMix64's finaliser (sampler.rs `mix64`).
fn mix64(z0: vec2<u32>) -> vec2<u32> {
    var z = z0;
    z = mul64(z ^ shr64(z, 30u), vec2<u32>(0x1ce4e5b9u, 0xbf58476du));
    z = mul64(z ^ shr64(z, 27u), vec2<u32>(0x133111ebu, 0x94d049bbu));
    return z ^ shr64(z, 31u);
}

const GOLDEN: vec2<u32> = vec2<u32>(0x7f4a7c15u, 0x9e3779b9u);

// ---- the Sobol sampler's pixel position (sampler.rs, sobol.rs) ----

fn laine_karras(x0: u32, seed: u32) -> u32 {
    var x = x0;
    x = x ^ (x * 0x3d20adeau);
    x = x + seed;
    x = x * ((seed >> 16u) | 1u);
    x = x ^ (x * 0x05526c56u);
    x = x ^ (x * 0x53a22864u);
    return x;
}

// The second Sobol dimension (the Pascal matrix) of index i.
fn sobol1(i0: u32) -> u32 {
    var i = i0;
    var r = 0u;
    var v = 0x80000000u;
    while i != 0u {
        if (i & 1u) != 0u {
            r = r ^ v;
        }
        i = i >> 1u;
        v = v ^ (v >> 1u);
    }
    return r;
}

fn to_unit(x: u32) -> f32 {
    return f32(x >> 8u) * (1.0 / 16777216.0);
}

// The key of pixel (x, y) (`PixelSampler::with`).
fn pixel_key(x: u32, y: u32) -> vec2<u32> {
    let seed = vec2<u32>(params.seed.x, params.seed.y);
    return mix64(mix64(seed ^ GOLDEN) ^ vec2<u32>(x, y));
}

// A Sobol number of the sample whose bit-reversed index is `reversed`, scrambled by `seed`
// (sobol.rs `sample_1d`: the sample's place among the pixel's shuffled, then Owen-scrambled).
fn sobol_1d(reversed: u32, seed: vec2<u32>) -> f32 {
    let j = reverseBits(laine_karras(reversed, seed.x));
    return to_unit(reverseBits(laine_karras(j, seed.y)));
}

// A Sobol pair (sobol.rs `sample_2d`): the first two dimensions of the shuffled index, each
// Owen-scrambled.
fn sobol_2d(reversed: u32, seed: vec2<u32>) -> vec2<f32> {
    let j = reverseBits(laine_karras(reversed, seed.x));
    let x = reverseBits(laine_karras(j, seed.y));
    let y = reverseBits(laine_karras(reverseBits(sobol1(j)), mix64(seed).x));
    return vec2<f32>(to_unit(x), to_unit(y));
}

// ---- rays and the hierarchy ----

struct Ray {
    o: vec3<f32>,
    d: vec3<f32>,
}

struct Hit {
    t: f32,
    prim: u32,
    // triangle barycentrics b1, b2 (unused by other shapes)
    b: vec2<f32>,
}

fn generate_ray(film: vec2<f32>, lens: vec2<f32>) -> Ray {
    let sx = 2.0 * film.x - 1.0;
    let sy = 1.0 - 2.0 * film.y;
    let f = params.cam_forward.xyz;
    let r = params.cam_right.xyz;
    let u = params.cam_up.xyz;
    let hw = params.cam_forward.w;
    let hh = params.cam_right.w;
    if params.cam_pos.w == 0.0 {
        let d = f + r * (sx * hw) + u * (sy * hh);
        if params.lens.x > 0.0 {
            // A thin lens (`Camera::generate_ray`): points at the focus distance along the view
            // axis stay sharp.
            let focus = params.cam_pos.xyz + d * params.lens.y;
            let l = square_to_disc_concentric(lens);
            let o = params.cam_pos.xyz + (r * l.x + u * l.y) * params.lens.x;
            return Ray(o, normalize(focus - o));
        }
        return Ray(params.cam_pos.xyz, normalize(d));
    }
    return Ray(params.cam_pos.xyz + r * (sx * hw) + u * (sy * hh), f);
}

fn max_dimension(v: vec3<f32>) -> u32 {
    if v.x > v.y {
        if v.x > v.z { return 0u; }
        return 2u;
    }
    if v.y > v.z { return 1u; }
    return 2u;
}

fn t_error_bound(max_xt: f32, max_yt: f32, max_zt: f32, max_e: f32, inv_det: f32) -> f32 {
    let delta_z = gamma(3.0) * max_zt;
    let delta_x = gamma(5.0) * (max_xt + max_zt);
    let delta_y = gamma(5.0) * (max_yt + max_zt);
    let delta_e = 2.0 * (gamma(2.0) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    return 3.0 * (gamma(3.0) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * abs(inv_det);
}

// The watertight test (Woop, Benthin & Wald 2013; shape/triangle.rs `TriangleRay`), without
// the CPU's f64 recomputation of an edge function that rounds to exactly zero.
fn intersect_triangle(ray: Ray, k: vec3<u32>, s: vec3<f32>, base: u32, t_max: f32, hit: ptr<function, Hit>, prim: u32) -> bool {
    var x: array<f32, 3>;
    var y: array<f32, 3>;
    var z: array<f32, 3>;
    for (var i = 0u; i < 3u; i++) {
        let p = prim_data[base + i].xyz;
        z[i] = p[k.z] - ray.o[k.z];
        x[i] = (p[k.x] - ray.o[k.x]) + s.x * z[i];
        y[i] = (p[k.y] - ray.o[k.y]) + s.y * z[i];
    }
    let e0 = x[1] * y[2] - y[1] * x[2];
    let e1 = x[2] * y[0] - y[2] * x[0];
    let e2 = x[0] * y[1] - y[0] * x[1];
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return false;
    }
    let det = e0 + e1 + e2;
    if det == 0.0 {
        return false;
    }
    let z0 = z[0] * s.z;
    let z1 = z[1] * s.z;
    let z2 = z[2] * s.z;
    let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
    if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
        return false;
    }
    if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
        return false;
    }
    let inv_det = 1.0 / det;
    let t = t_scaled * inv_det;
    let max_zt = max(abs(z0), max(abs(z1), abs(z2)));
    let max_xt = max(abs(x[0]), max(abs(x[1]), abs(x[2])));
    let max_yt = max(abs(y[0]), max(abs(y[1]), abs(y[2])));
    let max_e = max(abs(e0), max(abs(e1), abs(e2)));
    if !(t > t_error_bound(max_xt, max_yt, max_zt, max_e, inv_det)) {
        return false;
    }
    *hit = Hit(t, prim, vec2<f32>(e1 * inv_det, e2 * inv_det));
    return true;
}

// shape/sphere.rs `Sphere::intersect`.
fn intersect_sphere(ray: Ray, base: u32, t_max: f32) -> f32 {
    let c = prim_data[base];
    let f = ray.o - c.xyz;
    let a = dot(ray.d, ray.d);
    let b = -dot(f, ray.d);
    let r2 = c.w * c.w;
    let inv_a = 1.0 / a;
    let l = f + ray.d * (b * inv_a);
    let disc = r2 - dot(l, l);
    if disc < 0.0 {
        return -1.0;
    }
    let f2 = dot(f, f);
    var sq = sqrt(a * disc);
    if b < 0.0 { sq = -sq; }
    let q = b + sq;
    var t0 = 0.0;
    var t1 = 0.0;
    if q != 0.0 {
        t0 = q * inv_a;
        t1 = (f2 - r2) / q;
    }
    if t0 > t1 {
        let tmp = t0;
        t0 = t1;
        t1 = tmp;
    }
    if t1 <= 0.0 || t0 >= t_max {
        return -1.0;
    }
    let eps = gamma(8.0) * (sqrt(f2) + c.w) * sqrt(inv_a);
    if t0 > eps && t0 < t_max {
        return t0;
    }
    if t1 > eps && t1 < t_max {
        return t1;
    }
    return -1.0;
}

// shape/quad.rs `Quad::intersect`.
fn intersect_quad(ray: Ray, base: u32, t_max: f32) -> vec3<f32> {
    let origin = prim_data[base].xyz;
    let n = prim_data[base + 3u].xyz;
    let denom = dot(n, ray.d);
    if denom == 0.0 {
        return vec3<f32>(-1.0, 0.0, 0.0);
    }
    let t = dot(n, origin - ray.o) / denom;
    if !(t > 0.0 && t < t_max) {
        return vec3<f32>(-1.0, 0.0, 0.0);
    }
    let rel = (ray.o + ray.d * t) - origin;
    let s = dot(rel, prim_data[base + 4u].xyz);
    let tt = dot(rel, prim_data[base + 5u].xyz);
    if s >= 0.0 && s <= 1.0 && tt >= 0.0 && tt <= 1.0 {
        return vec3<f32>(t, s, tt);
    }
    return vec3<f32>(-1.0, 0.0, 0.0);
}

// shape/disc.rs `Disc::intersect`.
fn intersect_disc(ray: Ray, base: u32, t_max: f32) -> f32 {
    let c = prim_data[base];
    let n = prim_data[base + 1u].xyz;
    let denom = dot(n, ray.d);
    if denom == 0.0 {
        return -1.0;
    }
    let t = dot(n, c.xyz - ray.o) / denom;
    if !(t > 0.0 && t < t_max) {
        return -1.0;
    }
    let r = (ray.o + ray.d * t) - c.xyz;
    if dot(r, r) <= c.w * c.w {
        return t;
    }
    return -1.0;
}

fn prim_base(p: u32) -> u32 {
    return info[4u + 4u * p];
}

fn prim_kind(p: u32) -> u32 {
    return info[5u + 4u * p] & 7u;
}

fn prim_material(p: u32) -> u32 {
    return info[5u + 4u * p] >> 3u;
}

fn prim_light(p: u32) -> u32 {
    return info[6u + 4u * p];
}

// Tests primitive `p`; on a hit nearer than `(*hit).t`, records it.
fn test_primitive(ray: Ray, k: vec3<u32>, s: vec3<f32>, p: u32, hit: ptr<function, Hit>) {
    let base = prim_base(p);
    let kind = prim_kind(p);
    let t_max = (*hit).t;
    if kind == 0u {
        intersect_triangle(ray, k, s, base, t_max, hit, p);
    } else if kind == 1u {
        let t = intersect_sphere(ray, base, t_max);
        if t > 0.0 { *hit = Hit(t, p, vec2<f32>(0.0)); }
    } else if kind == 2u {
        let r = intersect_quad(ray, base, t_max);
        if r.x > 0.0 { *hit = Hit(r.x, p, r.yz); }
    } else {
        let t = intersect_disc(ray, base, t_max);
        if t > 0.0 { *hit = Hit(t, p, vec2<f32>(0.0)); }
    }
}

fn node_plane(node: u32, row: u32, lane: u32) -> f32 {
    return bitcast<f32>(nodes[node * 56u + row * 8u + lane]);
}

// The closest hit along `ray` within (0, t_max), or with `any` the first found; `t` is
// negative on a miss.
fn trace(ray: Ray, t_max: f32, any: bool) -> Hit {
    var hit = Hit(t_max, EMPTY, vec2<f32>(0.0));
    let root = params.size.w;
    if root == EMPTY {
        hit.t = -1.0;
        return hit;
    }
    // The triangle test's permutation and shear (`TriangleRay::new`).
    let kz = max_dimension(abs(ray.d));
    var kx = kz + 1u;
    if kz == 2u { kx = 0u; }
    var ky = kx + 1u;
    if kx == 2u { ky = 0u; }
    let k = vec3<u32>(kx, ky, kz);
    let sz = 1.0 / ray.d[kz];
    let s = vec3<f32>(-ray.d[kx] * sz, -ray.d[ky] * sz, sz);
    let inv_d = 1.0 / ray.d;
    var stack_ref: array<u32, 64>;
    var stack_t: array<f32, 64>;
    var top = 0u;
    var current = root;
    // A box's exit distance is scaled up by this, so that rounding cannot cull a hit
    // (PBR book 3rd ed. §3.9.2).
    let slack = 1.0 + 2.0 * gamma(3.0);
    loop {
        if (current & LEAF) == 0u {
            for (var lane = 0u; lane < 8u; lane++) {
                let child = nodes[current * 56u + 48u + lane];
                if child == EMPTY {
                    continue;
                }
                let lo = vec3<f32>(node_plane(current, 0u, lane), node_plane(current, 1u, lane), node_plane(current, 2u, lane));
                let hi = vec3<f32>(node_plane(current, 3u, lane), node_plane(current, 4u, lane), node_plane(current, 5u, lane));
                let t0 = (lo - ray.o) * inv_d;
                let t1 = (hi - ray.o) * inv_d;
                let near = min(t0, t1);
                let far = max(t0, t1);
                let t_in = max(max(near.x, near.y), max(near.z, 0.0));
                let t_out = min(min(far.x, far.y), far.z) * slack;
                if t_in <= t_out && t_in <= hit.t && top < 64u {
                    // Kept sorted, nearest on top.
                    var j = top;
                    while j > 0u && stack_t[j - 1u] < t_in {
                        stack_ref[j] = stack_ref[j - 1u];
                        stack_t[j] = stack_t[j - 1u];
                        j--;
                    }
                    stack_ref[j] = child;
                    stack_t[j] = t_in;
                    top++;
                }
            }
        } else if (current & SCALAR_LEAF) != 0u {
            let first = info[0] + ((current & ~(LEAF | SCALAR_LEAF)) >> 3u);
            let count = current & 7u;
            for (var i = 0u; i < count; i++) {
                test_primitive(ray, k, s, leaf_prims[first + i], &hit);
            }
            if any && hit.prim != EMPTY {
                break;
            }
        } else {
            let first = ((current & ~LEAF) >> 3u) * 4u;
            let count = (current & 7u) * 4u;
            for (var i = 0u; i < count; i++) {
                let p = leaf_prims[first + i];
                if p != EMPTY {
                    test_primitive(ray, k, s, p, &hit);
                }
            }
            if any && hit.prim != EMPTY {
                break;
            }
        }
        // Pop, skipping subtrees that a closer hit has since put out of reach.
        var next = EMPTY;
        while top > 0u {
            top--;
            if stack_t[top] <= hit.t {
                next = stack_ref[top];
                break;
            }
        }
        if next == EMPTY {
            break;
        }
        current = next;
    }
    if hit.prim == EMPTY {
        hit.t = -1.0;
    }
    return hit;
}

fn closest_hit(ray: Ray) -> Hit {
    return trace(ray, 3.402823e38, false);
}

// Whether something blocks `ray` within (0, t_max).
fn occluded(ray: Ray, t_max: f32) -> bool {
    return trace(ray, t_max, true).t >= 0.0;
}

// ---- shading ----

// A material at a hit: its colours with their textures looked up at the hit's uv.
struct Mat {
    kind: f32,
    // K_A (`pbr`: its base colour times its opaque dielectric share).
    ka: vec3<f32>,
    // K_D, `pbr`'s base colour, a conductor's η.
    kd: vec3<f32>,
    // The Phong exponent; the GGX α of `pbr` and of a rough conductor (0: a smooth one).
    shininess: f32,
    // K_S, a mirror's reflectance, a conductor's k.
    ks: vec3<f32>,
    normalized: bool,
    kr: vec3<f32>,
    ior: f32,
    // K_T, or a dielectric's tint.
    kt: vec3<f32>,
    // `pbr`'s metallic and transmission factors.
    metallic: f32,
    transmission: f32,
    // A measured BRDF's first data word in the texture table.
    table: u32,
}

// Colour slot `k` of material m at uv: its constant, or texture `id`'s value.
fn slot(m: u32, k: u32, id: f32, uv: vec2<f32>) -> vec3<f32> {
    if id < 0.0 {
        return materials[MATERIAL * m + k].xyz;
    }
    return texture_value(u32(id), uv);
}

fn resolve(m: u32, uv: vec2<f32>) -> Mat {
    let b = MATERIAL * m;
    let ids = materials[b + 7u];
    let more = materials[b + 8u];
    var mat = Mat(materials[b].w, slot(m, 0u, ids.x, uv), slot(m, 1u, ids.y, uv), materials[b + 1u].w, slot(m, 2u, ids.z, uv), materials[b + 2u].w != 0.0, slot(m, 4u, ids.w, uv), materials[b + 4u].w, slot(m, 5u, more.x, uv), 0.0, 0.0, 0u);
    if mat.kind == MEASURED {
        mat.table = data_start(u32(materials[b + 2u].x));
    }
    if mat.kind == PBR {
        // `Pbr::at`: the metallic-roughness texture scales roughness by its green and metallic
        // by its blue; α = roughness², at least 10⁻³.
        let f = materials[b + 2u];
        var metallic = f.x;
        var roughness = f.y;
        if more.w >= 0.0 {
            let mr = texture_value(u32(more.w), uv);
            roughness *= mr.y;
            metallic *= mr.z;
        }
        mat.metallic = clamp(metallic, 0.0, 1.0);
        mat.transmission = f.z;
        let r = clamp(roughness, 0.0, 1.0);
        mat.shininess = max(r * r, 1e-3);
        mat.ka = mat.kd * ((1.0 - mat.metallic) * (1.0 - mat.transmission));
    }
    return mat;
}

// The shading normal a normal map's texel c gives at g (`normal_map::perturb`): 2c − 1 in the
// frame of the tangent along ∂p/∂u, the bitangent on ∂p/∂v's side and the shading normal.
fn perturb(g: Surface, c: vec3<f32>) -> vec3<f32> {
    let m = 2.0 * c - 1.0;
    let n = g.ns;
    if m.x == 0.0 && m.y == 0.0 && m.z > 0.0 {
        return n;
    }
    var t = g.dpdu - n * dot(n, g.dpdu);
    let len = length(t);
    if len > 1e-12 * length(g.dpdu) && len > 0.0 && is_finite3(t / len) {
        t = t / len;
    } else {
        t = frame_s(n);
    }
    var b = cross(n, t);
    if dot(g.dpdv, b) < 0.0 { b = -b; }
    let mapped = t * m.x + b * m.y + n * m.z;
    let ml = length(mapped);
    if ml > 0.0 && is_finite3(mapped / ml) {
        return mapped / ml;
    }
    return n;
}

// A hit ready to shade (`ShadingPoint::new`): its material, geometry, the direction to the
// viewer and the shading normal turned to face it; the camera path's features recorded.
struct ShadingPoint {
    m: u32,
    mat: Mat,
    g: Surface,
    wo: vec3<f32>,
    n: vec3<f32>,
}

fn shading_point(ray: Ray, hit: Hit) -> ShadingPoint {
    let m = prim_material(hit.prim);
    let g = surface(ray, hit, materials[MATERIAL * m + 9u].y != 0.0);
    let mat = resolve(m, g.uv);
    let wo = -normalize(ray.d);
    var n = g.ns;
    let normal_map = materials[MATERIAL * m + 8u].z;
    if normal_map >= 0.0 {
        n = perturb(g, texture_value(u32(normal_map), g.uv));
    }
    if dot(n, wo) < 0.0 { n = -n; }
    feature_hit(m, mat, g.uv, n);
    return ShadingPoint(m, mat, g, wo, n);
}

// The radiance the material emits toward the viewer (`Material::emitted`): on the side the
// geometric normal points to, or both when two-sided.
fn emitted(sp: ShadingPoint) -> vec3<f32> {
    let e = materials[MATERIAL * sp.m + 3u];
    if e.w != 0.0 || dot(sp.g.ng, sp.wo) > 0.0 {
        return slot(sp.m, 3u, materials[MATERIAL * sp.m + 9u].x, sp.g.uv);
    }
    return vec3<f32>(0.0);
}

// A hit's geometry (`SurfaceGeometry`): the point and the bound on its rounding error, the
// geometric and shading normals, the texture coordinates; each as the CPU's shape computes it.
struct Surface {
    p: vec3<f32>,
    p_err: vec3<f32>,
    ng: vec3<f32>,
    ns: vec3<f32>,
    uv: vec2<f32>,
    // ∂p/∂u and ∂p/∂v, for normal maps.
    dpdu: vec3<f32>,
    dpdv: vec3<f32>,
}

// ∂p/∂u and ∂p/∂v of a triangle from its vertices and their uvs (`uv_derivatives`); zero when
// the uvs are degenerate.
fn uv_derivatives(p0: vec3<f32>, p1: vec3<f32>, p2: vec3<f32>, uv0: vec2<f32>, uv1: vec2<f32>, uv2: vec2<f32>, dpdu: ptr<function, vec3<f32>>, dpdv: ptr<function, vec3<f32>>) {
    let d02 = uv0 - uv2;
    let d12 = uv1 - uv2;
    let dp02 = p0 - p2;
    let dp12 = p1 - p2;
    let det = d02.x * d12.y - d02.y * d12.x;
    let inv = 1.0 / det;
    if det == 0.0 || !is_finite3(vec3<f32>(inv)) {
        *dpdu = vec3<f32>(0.0);
        *dpdv = vec3<f32>(0.0);
        return;
    }
    *dpdu = (dp02 * d12.y - dp12 * d02.y) * inv;
    *dpdv = (dp12 * d02.x - dp02 * d12.x) * inv;
}

// `with_uv`: the material (or the light's emission) reads the texture coordinates and ∂p/∂u;
// without, they are skipped as the CPU skips them (a sphere's and a disc's cost an atan2).
fn surface(ray: Ray, hit: Hit, with_uv: bool) -> Surface {
    let base = prim_base(hit.prim);
    let kind = prim_kind(hit.prim);
    if kind == 0u {
        // Mesh::geometry: the barycentric point, the normal of (p1 − p0) × (p2 − p0); uv the
        // vertices' interpolated, else the barycentrics (b1, b2); the interpolated vertex normal
        // as the shading normal, the geometric one turned to its side.
        let v0 = prim_data[base];
        let v1 = prim_data[base + 1u];
        let v2 = prim_data[base + 2u];
        let b0 = 1.0 - hit.b.x - hit.b.y;
        let q0 = v0.xyz * b0;
        let q1 = v1.xyz * hit.b.x;
        let q2 = v2.xyz * hit.b.y;
        var ng = normalize(cross(v1.xyz - v0.xyz, v2.xyz - v0.xyz));
        var ns = ng;
        var uv = hit.b;
        var dpdu = v1.xyz - v0.xyz;
        var dpdv = v2.xyz - v0.xyz;
        let flags = info[4u + 4u * hit.prim + 3u];
        if flags != 0u {
            let w0 = prim_data[base + 3u];
            let w1 = prim_data[base + 4u];
            let w2 = prim_data[base + 5u];
            if with_uv && (flags & 1u) != 0u {
                let uv0 = vec2<f32>(v0.w, w0.w);
                let uv1 = vec2<f32>(v1.w, w1.w);
                let uv2 = vec2<f32>(v2.w, w2.w);
                uv = vec2<f32>(uv0.x * b0 + uv1.x * hit.b.x + uv2.x * hit.b.y, uv0.y * b0 + uv1.y * hit.b.x + uv2.y * hit.b.y);
                uv_derivatives(v0.xyz, v1.xyz, v2.xyz, uv0, uv1, uv2, &dpdu, &dpdv);
            }
            if (flags & 2u) != 0u {
                let n = w0.xyz * b0 + w1.xyz * hit.b.x + w2.xyz * hit.b.y;
                let len = length(n);
                if len > 0.0 && is_finite3(n) {
                    if dot(ng, n) < 0.0 { ng = -ng; }
                    ns = n / len;
                }
            }
        }
        return Surface(q0 + q1 + q2, (abs(q0) + abs(q1) + abs(q2)) * gamma(7.0), ng, ns, uv, dpdu, dpdv);
    }
    if kind == 1u {
        // Sphere::geometry: the hit projected onto the sphere; u = φ/2π, v = θ/π.
        let c = prim_data[base];
        let local = (ray.o + ray.d * hit.t) - c.xyz;
        let len = length(local);
        var l = vec3<f32>(0.0, c.w, 0.0);
        if len > 0.0 { l = local * (c.w / len); }
        let n = l / c.w;
        var g = Surface(c.xyz + l, (abs(l) + abs(c.xyz)) * gamma(5.0), n, n, vec2<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
        if with_uv {
            var phi = atan2_accurate(n.z, n.x);
            if phi < 0.0 { phi += 2.0 * PI; }
            g.uv = vec2<f32>(phi / (2.0 * PI), acos_accurate(n.y) / PI);
            // ∂p/∂φ = (−z, 0, x), ∂p/∂θ = (y cos φ, −ρ, y sin φ), scaled by 2π and π; zero at
            // the poles.
            let rho = sqrt(l.x * l.x + l.z * l.z);
            if rho > 0.0 {
                g.dpdu = vec3<f32>(-l.z, 0.0, l.x) * (2.0 * PI);
                g.dpdv = vec3<f32>(l.y * (l.x / rho), -rho, l.y * (l.z / rho)) * PI;
            }
        }
        return g;
    }
    if kind == 2u {
        // Quad::geometry at (s, t).
        let n = prim_data[base + 3u].xyz;
        let o = prim_data[base].xyz;
        let su = prim_data[base + 1u].xyz * hit.b.x;
        let tv = prim_data[base + 2u].xyz * hit.b.y;
        return Surface(o + su + tv, (abs(o) + abs(su) + abs(tv)) * gamma(3.0), n, n, hit.b, prim_data[base + 1u].xyz, prim_data[base + 2u].xyz);
    }
    // Disc::geometry: the hit projected onto the disc's plane; u = r/R, v = φ/2π in its frame.
    let c = prim_data[base];
    let n = prim_data[base + 1u].xyz;
    var q = (ray.o + ray.d * hit.t) - c.xyz;
    q -= n * dot(q, n);
    var g = Surface(c.xyz + q, (abs(c.xyz) + abs(q)) * gamma(5.0), n, n, vec2<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    if with_uv {
        var phi = atan2_accurate(dot(q, frame_t(n)), dot(q, frame_s(n)));
        if phi < 0.0 { phi += 2.0 * PI; }
        let r = length(q);
        g.uv = vec2<f32>(min(r / c.w, 1.0), phi / (2.0 * PI));
        // ∂p/∂u = R·q/|q|, ∂p/∂v = 2π·(n × q).
        if r > 0.0 { g.dpdu = q * (c.w / r); }
        g.dpdv = cross(n, q) * (2.0 * PI);
    }
    return g;
}

// Phong's f·cos θ_i split into the diffuse and specular terms (`Phong::eval_terms`), in world
// space: n the shading normal facing the viewer, wo toward the viewer, wi toward the light.
fn phong_terms(mat: Mat, n: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>, diffuse: ptr<function, vec3<f32>>, specular: ptr<function, vec3<f32>>) {
    let cos_i = dot(wi, n);
    let cos_o = dot(wo, n);
    if cos_i <= 0.0 || cos_o <= 0.0 {
        *diffuse = vec3<f32>(0.0);
        *specular = vec3<f32>(0.0);
        return;
    }
    *diffuse = mat.kd * (INV_PI * cos_i);
    let v_dot_r = 2.0 * cos_o * cos_i - dot(wo, wi);
    if v_dot_r > 0.0 && any(mat.ks != vec3<f32>(0.0)) {
        let lobe = pow(v_dot_r, mat.shininess);
        if mat.normalized {
            *specular = mat.ks * ((mat.shininess + 2.0) * 0.5 * INV_PI * lobe * cos_i);
        } else {
            *specular = mat.ks * (INV_PI * lobe);
        }
    } else {
        *specular = vec3<f32>(0.0);
    }
}

fn smoothstep_edge(e0: f32, e1: f32, x: f32) -> f32 {
    if e1 <= e0 {
        if x >= e0 { return 1.0; }
        return 0.0;
    }
    let t = clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// ---- the sampler's stream, light sampling (shared by local and path) ----

const SOBOL_DIMENSIONS: u32 = 12u;
const SHADOW_EPSILON: f32 = 1e-4;
const SAMPLE_KEY: vec2<u32> = vec2<u32>(0xd192ed03u, 0xd1b54a32u);

const STRATIFIED_DIMENSIONS: u32 = 12u;
const SOBOL: u32 = 0u;
const STRATIFIED: u32 = 1u;

// A camera sample's numbers (`Sampler`): its pixel's key, its own, its bit-reversed index, its
// index among the pixel's samples, the dimension drawn last.
struct Stream {
    pixel_key: vec2<u32>,
    key: vec2<u32>,
    reversed: u32,
    index: u32,
    dimension: u32,
}

// Sample `index`'s stream, with its position within the pixel drawn (`PixelSampler::sample`):
// Sobol, its first pair; stratified, jittered in the cell of the ⌈√spp⌉-wide grid a per-pixel
// shuffle gives it; independent, two uniform numbers.
fn stream(pixel_key: vec2<u32>, index: u32, position: ptr<function, vec2<f32>>) -> Stream {
    var s = Stream(pixel_key, mix64(pixel_key ^ mul64(vec2<u32>(index, 0u), SAMPLE_KEY)), reverseBits(index), index % params.size.z, 0u);
    if params.sampler.x == STRATIFIED {
        let nx = params.sampler.y;
        let cells = nx * params.sampler.z;
        let cell = shuffle(index % cells, cells, pixel_key.y ^ 0x2545f491u);
        let jx = uniform_number(&s);
        let jy = uniform_number(&s);
        *position = grid_point(cell, nx, params.inverse.yz, vec2<f32>(jx, jy));
    } else {
        *position = next_2d(&s);
    }
    return s;
}

// The point at offset u ∈ [0,1)² within cell `cell` of a grid nx cells wide whose cells measure
// `inv` (`Grid::point`).
fn grid_point(cell: u32, nx: u32, inv: vec2<f32>, u: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(below_one((f32(cell % nx) + u.x) * inv.x), below_one((f32(cell / nx) + u.y) * inv.y));
}

// A permutation of 0..n chosen by key (`shuffle`): a hash on the next power of two, walked
// until it lands below n.
fn shuffle(i0: u32, n: u32, key: u32) -> u32 {
    if n <= 1u {
        return 0u;
    }
    let bits = 32u - countLeadingZeros(n - 1u);
    let w = 0xffffffffu >> (32u - bits);
    let half = (bits + 1u) / 2u;
    var i = i0;
    loop {
        i = (((i ^ key) & w) * 0x2c1b3c6du) & w;
        i ^= i >> half;
        i = (((i ^ (key >> 11u)) & w) * 0x297a2d39u) & w;
        i ^= i >> half;
        i = (((i ^ (key >> 21u)) & w) * 0x1b873593u) & w;
        i ^= i >> half;
        if i < n {
            return i;
        }
    }
    return 0u;
}

// The order of the pixel's samples over the cells of the dimension just drawn
// (`Sampler::dimension_key`, first stream).
fn dimension_key(s: ptr<function, Stream>) -> u32 {
    let k = ((*s).pixel_key.x ^ ((*s).dimension * 0x9e3779b9u)) * 0x85ebca6bu;
    return k ^ (k >> 15u);
}

fn dimension_seed(key: vec2<u32>, dimension: u32) -> vec2<u32> {
    return mix64(key ^ mul64(vec2<u32>(dimension, 0u), GOLDEN));
}

// `Sampler::uniform`: the top 24 bits of a hash of (sample, dimension).
fn uniform_number(s: ptr<function, Stream>) -> f32 {
    (*s).dimension += 1u;
    return to_unit(dimension_seed((*s).key, (*s).dimension).y);
}

// `Sampler::next_1d`: Sobol's first dimensions; the stratified sampler's jittered in this
// sample's interval of the pixel's spp for its first dimensions; otherwise uniform.
fn next_1d(s: ptr<function, Stream>) -> f32 {
    if params.sampler.x == SOBOL && (*s).dimension < SOBOL_DIMENSIONS {
        (*s).dimension += 1u;
        return sobol_1d((*s).reversed, dimension_seed((*s).pixel_key, (*s).dimension));
    }
    let u = uniform_number(s);
    let count = params.size.z;
    if params.sampler.x != STRATIFIED || count == 1u || (*s).dimension > STRATIFIED_DIMENSIONS {
        return u;
    }
    let cell = shuffle((*s).index, count, dimension_key(s));
    return below_one((f32(cell) + u) * params.inverse.x);
}

// `Sampler::next_2d`: as `next_1d`, over the cells of the ⌈√spp⌉-wide grid.
fn next_2d(s: ptr<function, Stream>) -> vec2<f32> {
    if params.sampler.x == SOBOL && (*s).dimension < SOBOL_DIMENSIONS {
        (*s).dimension += 1u;
        return sobol_2d((*s).reversed, dimension_seed((*s).pixel_key, (*s).dimension));
    }
    let u = uniform_number(s);
    let v = uniform_number(s);
    let nx = params.sampler.y;
    let cells = nx * params.sampler.z;
    if params.sampler.x != STRATIFIED || cells == 1u || (*s).dimension > STRATIFIED_DIMENSIONS {
        return vec2<f32>(u, v);
    }
    let cell = shuffle((*s).index, cells, dimension_key(s));
    return grid_point(cell, nx, params.inverse.yz, vec2<f32>(u, v));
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

// atan2 and acos to a few ulps (Cephes' atanf): the shading language allows its own thousands of
// ulps (Vulkan: 4096), which would move texture coordinates and photometric angles by more
// than the CPU's rounding and differently on every device.
fn atan_unit(x: f32) -> f32 {
    // x ≥ 0: reduced to |t| ≤ tan(π/8), then the minimax polynomial.
    var offset = 0.0;
    var t = x;
    if x > 2.414213562373095 {
        offset = PI / 2.0;
        t = -1.0 / x;
    } else if x > 0.4142135623730950 {
        offset = PI / 4.0;
        t = (x - 1.0) / (x + 1.0);
    }
    let z = t * t;
    return offset + ((((8.05374449538e-2 * z - 1.38776856032e-1) * z + 1.99777106478e-1) * z - 3.33329491539e-1) * z * t + t);
}

fn atan2_accurate(y: f32, x: f32) -> f32 {
    if x == 0.0 {
        if y > 0.0 { return PI / 2.0; }
        if y < 0.0 { return -PI / 2.0; }
        return 0.0;
    }
    let a = atan_unit(abs(y / x));
    if x > 0.0 {
        return select(a, -a, y < 0.0);
    }
    return select(PI - a, a - PI, y < 0.0);
}

fn acos_accurate(x0: f32) -> f32 {
    let x = clamp(x0, -1.0, 1.0);
    // √(1 − x²) as √((1 − x)(1 + x)): exact factors near ±1.
    return atan2_accurate(sqrt((1.0 - x) * (1.0 + x)), x);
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
    return lights[LIGHT * light_count() + i].xy;
}

fn has_selection() -> bool {
    return params.seed.z != 0u;
}

fn area_entry(i: u32) -> vec4<f32> {
    return lights[(LIGHT + 1u) * light_count() + 1u + i];
}

// A point sampled uniformly on primitive p: position, normal; its area from the light's entry.
// The geometry of primitive p at a point on it, as a hit there gives it (`geometry`,
// `geometry_at`): from `point` for spheres and discs, from b for triangles (b1, b2) and quads
// (s, t).
fn geometry_on(p: u32, point: vec3<f32>, b: vec2<f32>, with_uv: bool) -> Surface {
    return surface(Ray(point, vec3<f32>(0.0)), Hit(0.0, p, b), with_uv);
}

// A point sampled uniformly on primitive p (`Shape::sample_area`), with its geometry.
fn sample_primitive(p: u32, u: vec2<f32>, with_uv: bool) -> Surface {
    let base = prim_base(p);
    let kind = prim_kind(p);
    if kind == 0u {
        // `square_to_triangle` (Heitz 2019's low-distortion map), as the CPU.
        var b0: f32;
        var b1: f32;
        if u.x < u.y {
            b0 = u.x / 2.0;
            b1 = u.y - b0;
        } else {
            b1 = u.y / 2.0;
            b0 = u.x - b1;
        }
        return geometry_on(p, vec3<f32>(0.0), vec2<f32>(b1, 1.0 - b0 - b1), with_uv);
    }
    if kind == 1u {
        let c = prim_data[base];
        return geometry_on(p, c.xyz + square_to_uniform_sphere(u) * c.w, vec2<f32>(0.0), with_uv);
    }
    if kind == 2u {
        return geometry_on(p, vec3<f32>(0.0), u, with_uv);
    }
    let c = prim_data[base];
    let n = prim_data[base + 1u].xyz;
    let d = square_to_disc_concentric(u);
    return geometry_on(p, c.xyz + frame_s(n) * (d.x * c.w) + frame_t(n) * (d.y * c.w), vec2<f32>(0.0), with_uv);
}

// The single sphere of area light l, if that is what it is (as the CPU, such a light is
// sampled by the cone it subtends rather than by area).
fn light_sphere(l: u32) -> u32 {
    let l2 = lights[LIGHT * l + 2u];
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
    return selection(l).y * d2 / (cos * lights[LIGHT * l + 2u].z);
}

// A point of area light l seen from `reference` (`AreaLight::sample`): one of its primitives
// by area and a point on it uniformly, or for a single sphere seen from outside a direction in
// the cone it subtends. `pdf` is per solid angle at `reference` (the light's selection apart).
struct AreaLightSample {
    p: vec3<f32>,
    n: vec3<f32>,
    p_err: vec3<f32>,
    uv: vec2<f32>,
    pdf: f32,
    ok: bool,
}

// The radiance area light l emits at texture coordinates uv: its constant, or its texture's.
fn area_emission(l: u32, uv: vec2<f32>) -> vec3<f32> {
    let id = lights[LIGHT * l + 2u].w;
    if id < 0.0 {
        return lights[LIGHT * l + 1u].xyz;
    }
    return texture_value(u32(id), uv);
}

fn sample_area_light(l: u32, reference: vec3<f32>, u_select: f32, u: vec2<f32>) -> AreaLightSample {
    let none = AreaLightSample(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), vec2<f32>(0.0), 0.0, false);
    let l1 = lights[LIGHT * l + 1u];
    let l2 = lights[LIGHT * l + 2u];
    let first = bitcast<u32>(l2.x);
    let n_prims = bitcast<u32>(l2.y);
    var k = first;
    for (var i = first; i < first + n_prims; i++) {
        k = i;
        if u_select < area_entry(i).y {
            break;
        }
    }
    // The point's uv only where the emission is textured.
    let with_uv = l2.w >= 0.0;
    var lp = sample_primitive(bitcast<u32>(area_entry(k).x), u, with_uv);
    var pdf = 0.0;
    let sphere = light_sphere(l);
    var cone = false;
    if sphere != EMPTY {
        let c = prim_data[prim_base(sphere)];
        if !inside_sphere(c, reference) {
            let cos_max = cone_cos_max(c, reference);
            let axis = normalize(c.xyz - reference);
            let cos_t = (1.0 - u.x) + u.x * cos_max;
            let sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
            let phi = 2.0 * PI * u.y;
            let w = frame_s(axis) * (sin_t * cos(phi)) + frame_t(axis) * (sin_t * sin(phi)) + axis * cos_t;
            // Where the direction meets the sphere (its near side), reprojected onto it.
            var t = intersect_sphere(Ray(reference, w), prim_base(sphere), 3.402823e38);
            if t < 0.0 {
                t = dot(w, c.xyz - reference);
            }
            lp = geometry_on(sphere, reference + w * t, vec2<f32>(0.0), with_uv);
            pdf = 1.0 / (2.0 * PI * (1.0 - cos_max));
            cone = true;
        }
    }
    let to = lp.p - reference;
    let d2 = dot(to, to);
    let cos = abs(dot(lp.ng, to)) / sqrt(d2);
    if !(cos > 0.0) {
        return none;
    }
    if !cone {
        // The point with pdf (1/area_k) · d²/cos, the primitive with area_k/area.
        pdf = d2 / (cos * l2.z);
    }
    if !(l1.w != 0.0 || dot(lp.ng, reference - lp.p) > 0.0) || !(pdf > 0.0) || pdf > 3.402823e38 {
        return none;
    }
    return AreaLightSample(lp.p, lp.ng, lp.p_err, lp.uv, pdf, true);
}

// Kensler's hashed permutation of i within [0, n) (sampler.rs `permute`).
fn permute(i0: u32, n: u32, p: u32) -> u32 {
    var w = n - 1u;
    w = w | (w >> 1u);
    w = w | (w >> 2u);
    w = w | (w >> 4u);
    w = w | (w >> 8u);
    w = w | (w >> 16u);
    var i = i0;
    loop {
        i = i ^ p;
        i = i * 0xe170893du;
        i = i ^ (p >> 16u);
        i = i ^ ((i & w) >> 4u);
        i = i ^ (p >> 8u);
        i = i * 0x0929eb3fu;
        i = i ^ (p >> 23u);
        i = i ^ ((i & w) >> 1u);
        i = i * (1u | (p >> 27u));
        i = i * 0x6935fa69u;
        i = i ^ ((i & w) >> 11u);
        i = i * 0x74dcb303u;
        i = i ^ ((i & w) >> 2u);
        i = i * 0x9e501cc3u;
        i = i ^ ((i & w) >> 2u);
        i = i * 0xc860a3dfu;
        i = i & w;
        i = i ^ (i >> 5u);
        if i < n {
            break;
        }
    }
    // (i + p) mod n without leaving 32 bits: i < n.
    return (i + p % n) % n;
}

fn below_one(x: f32) -> f32 {
    return min(x, 0.99999994);
}

// ---- one camera sample's layers besides its radiance (`RadianceSample`) ----

// The terms of TERM_NAMES, summing to the radiance.
var<private> terms: array<vec3<f32>, 5>;
// The denoiser's features (`Features`): the first non-delta surface's albedo and shading
// normal, the delta surfaces' albedos multiplied in on the way.
var<private> feature_albedo: vec3<f32>;
var<private> feature_normal: vec3<f32>;
var<private> feature_tint: vec3<f32>;
var<private> feature_done: bool;

fn keeps_aovs() -> bool {
    return params.strata.w != 0u;
}

// The camera path reached material m (resolved at the hit: `mat`) at uv with facing shading
// normal n (`Features::hit`).
fn feature_hit(m: u32, mat: Mat, uv: vec2<f32>, n: vec3<f32>) {
    if feature_done {
        return;
    }
    let a = materials[MATERIAL * m + 6u];
    var albedo = a.xyz;
    if materials[MATERIAL * m + 8u].y != 0.0 {
        // `Material::albedo` of the textured colours.
        if mat.kind == PHONG {
            albedo = clamp(mat.kd + mat.ks, vec3<f32>(0.0), vec3<f32>(1.0));
        } else if mat.kind == PBR {
            albedo = clamp(mat.kd, vec3<f32>(0.0), vec3<f32>(1.0));
        } else if mat.kind == MIRROR {
            albedo = clamp(mat.ks, vec3<f32>(0.0), vec3<f32>(1.0));
        } else if mat.kind == 0.0 {
            // An emitter: its emission.
            albedo = clamp(slot(m, 3u, materials[MATERIAL * m + 9u].x, uv), vec3<f32>(0.0), vec3<f32>(1.0));
        } else {
            albedo = clamp(mat.kt, vec3<f32>(0.0), vec3<f32>(1.0));
        }
    }
    if a.w != 0.0 {
        feature_tint *= albedo;
    } else {
        feature_albedo = feature_tint * albedo;
        feature_normal = n;
        feature_done = true;
    }
}

// The camera path escaped toward a sky of radiance `sky` (`Features::escape`).
fn feature_escape(sky: vec3<f32>) {
    if !feature_done {
        feature_albedo = feature_tint * clamp(sky, vec3<f32>(0.0), vec3<f32>(1.0));
        feature_done = true;
    }
}

// The weight of the sample being traced: its pixel filter's f/p (1, or ±c for a filter with
// negative lobes).
var<private> sample_weight: f32;

// A filter offset from the pixel's centre for u on one axis (`FilterTable::sample`) in x, and
// in y whether the filter is negative there (1) or not (0); the table's data from word t.
fn filter_offset(t: u32, u: f32) -> vec2<f32> {
    let n = textures[t];
    let s = sample_distribution(t + 4u, n, texture_word_f32(t + 3u), u);
    let i = u32(s.x);
    return vec2<f32>((2.0 * (f32(i) + s.z) / f32(n) - 1.0) * texture_word_f32(t + 1u), f32(textures[t + 4u + n + i]));
}

// Sample i of pixel (x, y): its stream (the film position drawn: the sampler's first pair
// through the pixel filter, whose weight goes to `sample_weight`), and its camera ray.
fn camera_sample(x: u32, y: u32, i: u32, st: ptr<function, Stream>) -> Ray {
    var f: vec2<f32>;
    *st = stream(pixel_key(x, y), i, &f);
    var px = f32(x) + f.x;
    var py = f32(y) + f.y;
    sample_weight = 1.0;
    if params.lens.z >= 0.0 {
        let t = data_start(u32(params.lens.z));
        let ox = filter_offset(t, f.x);
        let oy = filter_offset(t, f.y);
        px = f32(x) + 0.5 + ox.x;
        py = f32(y) + 0.5 + oy.x;
        sample_weight = select(1.0, -1.0, ox.y != oy.y) * texture_word_f32(t + 2u);
    }
    // A pinhole draws no lens sample, as on the CPU.
    var lens = vec2<f32>(0.5);
    if params.lens.x > 0.0 {
        lens = next_2d(st);
    }
    return generate_ray(vec2<f32>(px * (1.0 / f32(params.size.x)), py * (1.0 / f32(params.size.y))), lens);
}

// The AOV state of a new sample: no terms, no features yet.
fn begin_sample() {
    for (var k = 0u; k < 5u; k++) {
        terms[k] = vec3<f32>(0.0);
    }
    feature_albedo = vec3<f32>(0.0);
    feature_normal = vec3<f32>(0.0);
    feature_tint = vec3<f32>(1.0);
    feature_done = !keeps_aovs();
}

// A pixel's sums over the samples it has taken so far, in the film's fixed point: Σ w·v per
// layer (the image, then the seven AOV layers) and channel, the count of finite samples, Σ w.
struct PixelSums {
    layers: array<array<vec2<u32>, 3>, 8>,
    count: u32,
    weight: vec2<u32>,
}

fn no_sums() -> PixelSums {
    var s: PixelSums;
    for (var k = 0u; k < 8u; k++) {
        for (var c = 0u; c < 3u; c++) {
            s.layers[k][c] = vec2<u32>(0u);
        }
    }
    s.count = 0u;
    s.weight = vec2<u32>(0u);
    return s;
}

// The sum of two 64-bit two's-complement integers (low word first), wrapping.
fn add64(a: vec2<u32>, b: vec2<u32>) -> vec2<u32> {
    let lo = a.x + b.x;
    return vec2<u32>(lo, a.y + b.y + select(0u, 1u, lo < a.x));
}

// x rounded to the nearest integer, halves away from zero (film.rs's round_i64), as a 64-bit
// integer; |x| is held below 2⁶² (a sample of 2.7·10¹¹ units, far past any radiance). Exact in
// f32: below 2²³ adding ½ rounds nothing, above it x is an integer already, and its high and low
// words are its own bits.
fn fixed64(x: f32) -> vec2<u32> {
    var a = min(abs(x), 4.6e18);
    if a < 8388608.0 {
        a = trunc(a + 0.5);
    }
    let hi = floor(a / 4294967296.0);
    var v = vec2<u32>(u32(a - hi * 4294967296.0), u32(hi));
    if x < 0.0 {
        v = vec2<u32>(~v.x + 1u, ~v.y + select(0u, 1u, v.x == 0u));
    }
    return v;
}

// Adds colour c with scale k (the filter weight times 2²⁴) to layer `layer` of `sums`.
fn add_fixed(sums: ptr<function, PixelSums>, layer: u32, c: vec3<f32>, k: f32) {
    for (var i = 0u; i < 3u; i++) {
        (*sums).layers[layer][i] = add64((*sums).layers[layer][i], fixed64(c[i] * k));
    }
}

// The camera's response (Params' response rows): the film's value of linear sRGB radiance c.
fn film_value(c: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(params.response_x.xyz, c), dot(params.response_y.xyz, c), dot(params.response_z.xyz, c));
}

// Adds a sample of radiance l (its terms and features in the private AOV state) to `sums`, as
// the CPU's render loop adds it: dropped if not finite; the image and the terms through the
// camera's response; clamped if asked (the largest channel of the film's value at most the
// limit, the terms scaled with it, so that they still sum to the image); weighted by the filter.
fn add_sample(sums: ptr<function, PixelSums>, l: vec3<f32>) {
    let aovs = keeps_aovs();
    var finite = is_finite3(l);
    if aovs {
        for (var k = 0u; k < 5u; k++) {
            finite = finite && is_finite3(terms[k]);
        }
    }
    if !finite {
        return;
    }
    let v = film_value(l);
    var scale = 1.0;
    if params.seed.w != 0u {
        let m = max(v.x, max(v.y, v.z));
        if m > params.cam_up.w {
            scale = params.cam_up.w / m;
        }
    }
    let w = sample_weight;
    let k = w * 16777216.0;
    add_fixed(sums, 0u, v * scale, k);
    if aovs {
        for (var t = 0u; t < 5u; t++) {
            add_fixed(sums, 1u + t, film_value(terms[t]) * scale, k);
        }
        // The features are not radiance: neither converted nor clamped.
        add_fixed(sums, 6u, feature_albedo, k);
        add_fixed(sums, 7u, feature_normal, k);
    }
    (*sums).count++;
    (*sums).weight = add64((*sums).weight, fixed64(w * 4294967296.0));
}

// Adds a pixel's sums to the film (a render's sample indices come in several dispatches).
fn add_to_film(pixel: u32, sums: PixelSums) {
    let layers = select(1u, 8u, keeps_aovs());
    let b = (FILM_HEAD + 6u * layers) * pixel;
    film[b] += sums.count;
    let w = add64(vec2<u32>(film[b + 1u], film[b + 2u]), sums.weight);
    film[b + 1u] = w.x;
    film[b + 2u] = w.y;
    for (var k = 0u; k < layers; k++) {
        for (var c = 0u; c < 3u; c++) {
            let i = b + FILM_HEAD + 6u * k + 2u * c;
            let s = add64(vec2<u32>(film[i], film[i + 1u]), sums.layers[k][c]);
            film[i] = s.x;
            film[i + 1u] = s.y;
        }
    }
}

// The pixels of a dispatch, each of its samples in turn, as the CPU's render loop: the sample
// traced by the integrator's `radiance_of` (local.wgsl, whitted.wgsl or path.wgsl) and added
// with its layers to the pixel's sums.
@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let x = id.x;
    let y = params.rows.x + id.y;
    if x >= params.size.x || y >= params.rows.x + params.rows.y || y >= params.size.y {
        return;
    }
    var sums = no_sums();
    for (var i = params.samples.x; i < params.samples.x + params.samples.y; i++) {
        var st: Stream;
        let ray = camera_sample(x, y, i, &st);
        begin_sample();
        add_sample(&sums, radiance_of(ray, &st));
    }
    add_to_film(y * params.size.x + x, sums);
}

// Point (or spot) light i seen from p (`Point::arriving`, `intensity_at`): the unit direction
// to it in xyz and w = 1, with the intensity arriving in `intensity`; w = 0 at the light's own
// position.
fn point_light_arriving(i: u32, p: vec3<f32>, intensity: ptr<function, vec3<f32>>) -> vec4<f32> {
    let l0 = lights[LIGHT * i];
    let l1 = lights[LIGHT * i + 1u];
    let to = l0.xyz - p;
    let dist = length(to);
    if !(dist > 0.0) {
        return vec4<f32>(0.0);
    }
    let wi = to / dist;
    let l2 = lights[LIGHT * i + 2u];
    var angular = 1.0;
    if l2.w != 0.0 {
        let l3 = lights[LIGHT * i + 3u];
        let l4 = lights[LIGHT * i + 4u];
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
    let l5 = lights[LIGHT * i + 5u];
    if l5.w >= 0.0 {
        angular *= candela(u32(l5.w), l5.xyz, lights[LIGHT * i + 6u].xyz, -wi);
    }
    let polynomial = l2.x + l2.y * dist + l2.z * dist * dist;
    *intensity = l1.xyz * (angular * window / polynomial);
    return vec4<f32>(wi, 1.0);
}

// ---- materials: their kinds, reflection and refraction (path and whitted) ----

const PHONG: f32 = 1.0;
const MIRROR: f32 = 2.0;
const DIELECTRIC: f32 = 3.0;
const PBR: f32 = 4.0;
const CONDUCTOR: f32 = 5.0;
const MEASURED: f32 = 6.0;

fn average(c: vec3<f32>) -> f32 {
    return (c.x + c.y + c.z) / 3.0;
}

// A BSDF sample (`Material::sample`): direction, weight f·cos/pdf, pdf, whether a delta lobe.
struct BsdfSample {
    wi: vec3<f32>,
    weight: vec3<f32>,
    pdf: f32,
    delta: bool,
    ok: bool,
}

// Whether the material has terms the lights can light (`Material::has_local_terms`).
fn has_local_terms(mat: Mat) -> bool {
    return mat.kind == PHONG || mat.kind == PBR || (mat.kind == CONDUCTOR && mat.shininess > 0.0) || mat.kind == MEASURED;
}

// f·cos θ_i of the non-delta lobes split into the diffuse and specular terms
// (`Material::local_terms`), and the pdf with which the material samples wi; world space, n
// the facing shading normal, `entering` whether wo is outside.
fn local_terms(mat: Mat, n: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>, entering: bool, diffuse: ptr<function, vec3<f32>>, specular: ptr<function, vec3<f32>>) {
    if mat.kind == PHONG {
        phong_terms(mat, n, wo, wi, diffuse, specular);
    } else if has_local_terms(mat) {
        microfacet_eval(mat, n, wo, wi, entering, diffuse, specular);
    } else {
        *diffuse = vec3<f32>(0.0);
        *specular = vec3<f32>(0.0);
    }
}

fn reflect_about(wo: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return 2.0 * dot(wo, n) * n - wo;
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

// ---- textures (texture.rs, texture/image.rs) ----

fn texture_word_f32(i: u32) -> f32 {
    return bitcast<f32>(textures[i]);
}

fn texture_rgb(i: u32) -> vec3<f32> {
    return vec3<f32>(bitcast<f32>(textures[i]), bitcast<f32>(textures[i + 1u]), bitcast<f32>(textures[i + 2u]));
}

// The parity (0 or 1) of an integral f32, exact at any magnitude.
fn parity(x: f32) -> f32 {
    return x - 2.0 * floor(x * 0.5);
}

// A texel index mapped onto n texels (`ImageTexture::wrap_index`): modulo n, or clamped.
fn wrap_index(i: i32, n: u32, clamped: bool) -> u32 {
    if clamped {
        return u32(clamp(i, 0, i32(n) - 1));
    }
    let r = i % i32(n);
    return u32(select(r, r + i32(n), r < 0));
}

// A continuous texel coordinate kept where i32 arithmetic cannot overflow, NaN as 0 (`bounded`).
fn bounded(x: f32) -> f32 {
    if (bitcast<u32>(x) & 0x7fffffffu) > 0x7f800000u {
        return 0.0;
    }
    return clamp(x, -1.0e9, 1.0e9);
}

// Texture `id` at uv (`Texture::eval`): a checkerboard's even colour where ⌊u·su⌋ + ⌊v·sv⌋ is
// even, else its odd one; an image's texel the point falls in, or the bilinear blend of the four
// nearest texel centres.
fn texture_value(id: u32, uv: vec2<f32>) -> vec3<f32> {
    let h = 4u + 16u * id;
    let scale = vec2<f32>(texture_word_f32(h + 4u), texture_word_f32(h + 5u));
    if textures[h] == 1u {
        let even = parity(floor(uv.x * scale.x)) == parity(floor(uv.y * scale.y));
        return select(texture_rgb(h + 12u), texture_rgb(h + 8u), even);
    }
    let flags = textures[h + 1u];
    let clamped = (flags & 1u) != 0u;
    let w = textures[h + 2u];
    let ht = textures[h + 3u];
    let texels = textures[0] + textures[h + 6u];
    let x = bounded(uv.x * scale.x * f32(w));
    let y = bounded(uv.y * scale.y * f32(ht));
    if (flags & 2u) != 0u {
        let i = wrap_index(i32(floor(x)), w, clamped);
        let j = wrap_index(i32(floor(y)), ht, clamped);
        return texture_rgb(texels + 3u * (j * w + i));
    }
    let xc = x - 0.5;
    let yc = y - 0.5;
    let x0 = floor(xc);
    let y0 = floor(yc);
    let fx = xc - x0;
    let fy = yc - y0;
    let i0 = wrap_index(i32(x0), w, clamped);
    let i1 = wrap_index(i32(x0) + 1, w, clamped);
    let j0 = wrap_index(i32(y0), ht, clamped);
    let j1 = wrap_index(i32(y0) + 1, ht, clamped);
    let bottom = texture_rgb(texels + 3u * (j0 * w + i0)) * (1.0 - fx) + texture_rgb(texels + 3u * (j0 * w + i1)) * fx;
    let top = texture_rgb(texels + 3u * (j1 * w + i0)) * (1.0 - fx) + texture_rgb(texels + 3u * (j1 * w + i1)) * fx;
    return bottom * (1.0 - fy) + top * fy;
}

// The first word of the data (a photometric table, an environment map) whose header is `id`.
fn data_start(id: u32) -> u32 {
    return textures[0] + textures[4u + 16u * id + 6u];
}

// ---- photometric profiles (light/goniometric.rs) ----

// How many of the n sorted values from word `at` are ≤ x, at most n − 1 (`partition_point`,
// clamped): a binary search.
fn count_at_most(at: u32, n: u32, x: f32) -> u32 {
    var lo = 0u;
    var hi = n;
    while lo < hi {
        let mid = (lo + hi) / 2u;
        if texture_word_f32(at + mid) <= x { lo = mid + 1u; } else { hi = mid; }
    }
    return min(lo, n - 1u);
}

// Where x falls among the n sorted angles from word `at` (`locate`): the interval's first index
// and the fraction across it.
fn locate(at: u32, n: u32, x: f32) -> vec2<f32> {
    if n == 1u || x <= texture_word_f32(at) {
        return vec2<f32>(0.0);
    }
    let i = count_at_most(at, n, x);
    let a = texture_word_f32(at + i - 1u);
    let b = texture_word_f32(at + i);
    var f = 0.0;
    if b > a { f = clamp((x - a) / (b - a), 0.0, 1.0); }
    return vec2<f32>(f32(i - 1u), f);
}

// Row c of a profile's table at γ interval j with fraction fg.
fn candela_row(rows: u32, ng: u32, c: u32, j: u32, fg: f32) -> f32 {
    let r = rows + c * ng;
    if j + 1u < ng {
        return texture_word_f32(r + j) * (1.0 - fg) + texture_word_f32(r + j + 1u) * fg;
    }
    return texture_word_f32(r + j);
}

// The candela of the profile whose table's header is `table` toward unit w
// (`Profile::candela`), its frame the nadir and the C = 0° direction: bilinear in (C, γ), zero
// outside the measured γ range. The table: nc, ng, the C angles, the γ angles (degrees), then nc
// rows of ng candela values.
fn candela(table: u32, nadir: vec3<f32>, c0: vec3<f32>, w: vec3<f32>) -> f32 {
    let t = data_start(table);
    let nc = textures[t];
    let ng = textures[t + 1u];
    let cs = t + 2u;
    let gs = cs + nc;
    let rows = gs + ng;
    let c90 = cross(c0, nadir);
    let gamma = acos_accurate(dot(w, nadir)) * (180.0 / PI);
    var c = atan2_accurate(dot(w, c90), dot(w, c0)) * (180.0 / PI);
    c = c - 360.0 * floor(c / 360.0);
    if gamma < texture_word_f32(gs) || gamma > texture_word_f32(gs + ng - 1u) {
        return 0.0;
    }
    let jg = locate(gs, ng, gamma);
    let j = u32(jg.x);
    if nc == 1u {
        return candela_row(rows, ng, 0u, j, jg.y);
    }
    let ic = locate(cs, nc, c);
    let i = u32(ic.x);
    if i + 1u < nc {
        return candela_row(rows, ng, i, j, jg.y) * (1.0 - ic.y) + candela_row(rows, ng, i + 1u, j, jg.y) * ic.y;
    }
    return candela_row(rows, ng, i, j, jg.y);
}

// ---- the sky: a uniform background or an environment map (light/environment.rs) ----

fn has_environment() -> bool {
    return params.background.w >= 0.0;
}

// The map's first word.
fn environment_at() -> u32 {
    return data_start(u32(params.background.w));
}

// The map's texel toward unit d (`Environment::uv`, `texel`), as (x, y).
fn environment_texel(d: vec3<f32>) -> vec2<u32> {
    let e = environment_at();
    let w = textures[e];
    let h = textures[e + 1u];
    var phi = atan2_accurate(d.z, d.x) - texture_word_f32(e + 2u);
    phi = phi - 2.0 * PI * floor(phi / (2.0 * PI));
    let u = phi / (2.0 * PI);
    let v = acos_accurate(d.y) / PI;
    return vec2<u32>(min(u32(u * f32(w)), w - 1u), min(u32(v * f32(h)), h - 1u));
}

// Where row y's column distribution starts (its total, then its w running sums).
fn environment_column(y: u32) -> u32 {
    let e = environment_at();
    return e + 4u + textures[e + 1u] + y * (textures[e] + 1u);
}

fn environment_pixel(x: u32, y: u32) -> vec3<f32> {
    let e = environment_at();
    return texture_rgb(environment_column(textures[e + 1u]) + 3u * (y * textures[e] + x));
}

// The radiance of rays escaping in direction d (`Scene::escaped`).
fn sky(d: vec3<f32>) -> vec3<f32> {
    if !has_environment() {
        return params.background.xyz;
    }
    let t = environment_texel(normalize(d));
    return environment_pixel(t.x, t.y);
}

// Whether escaping rays carry light.
fn has_sky() -> bool {
    return has_environment() || any(params.background.xyz != vec3<f32>(0.0));
}

// A discrete distribution's item for u (`Distribution1d::sample`): its index, probability and
// the remapped u within it; n running sums from word `cdf`, summing to `total`.
fn sample_distribution(cdf: u32, n: u32, total: f32, u: f32) -> vec3<f32> {
    let goal = u * total;
    let i = count_at_most(cdf, n, goal);
    var start = 0.0;
    if i > 0u { start = texture_word_f32(cdf + i - 1u); }
    let w = texture_word_f32(cdf + i) - start;
    var remapped = 0.0;
    if w > 0.0 { remapped = clamp((goal - start) / w, 0.0, 1.0 - 5.96046448e-8); }
    return vec3<f32>(f32(i), w / total, remapped);
}

// The probability of item i of a distribution (`Distribution1d::probability`).
fn distribution_probability(cdf: u32, total: f32, i: u32) -> f32 {
    var start = 0.0;
    if i > 0u { start = texture_word_f32(cdf + i - 1u); }
    return (texture_word_f32(cdf + i) - start) / total;
}

// The pdf per solid angle with which `sample_sky` returns unit d (`Scene::sky_pdf`).
fn sky_pdf(d: vec3<f32>) -> f32 {
    if !has_environment() {
        return 1.0 / (4.0 * PI);
    }
    let e = environment_at();
    let w = textures[e];
    let h = textures[e + 1u];
    let t = environment_texel(d);
    let n = normalize(d);
    let sin_theta = sqrt(n.x * n.x + n.z * n.z);
    let column = environment_column(t.y);
    let column_total = texture_word_f32(column);
    if column_total == 0.0 || sin_theta <= 0.0 {
        return 0.0;
    }
    let p_uv = distribution_probability(e + 4u, texture_word_f32(e + 3u), t.y) * distribution_probability(column + 1u, column_total, t.x) * f32(w * h);
    return p_uv / (2.0 * PI * PI * sin_theta);
}

// A direction toward the sky for u, with its radiance in xyz of `radiance` and its pdf in w
// (`Scene::sample_sky`); pdf 0: none.
fn sample_sky(u: vec2<f32>, radiance: ptr<function, vec4<f32>>) -> vec3<f32> {
    if !has_environment() {
        *radiance = vec4<f32>(params.background.xyz, 1.0 / (4.0 * PI));
        return square_to_uniform_sphere(u);
    }
    let e = environment_at();
    let w = textures[e];
    let h = textures[e + 1u];
    let row = sample_distribution(e + 4u, h, texture_word_f32(e + 3u), u.x);
    let y = u32(row.x);
    let column = environment_column(y);
    let column_total = texture_word_f32(column);
    *radiance = vec4<f32>(0.0);
    if column_total == 0.0 {
        return vec3<f32>(0.0);
    }
    let col = sample_distribution(column + 1u, w, column_total, u.y);
    let x = u32(col.x);
    let uu = (f32(x) + col.z) / f32(w);
    let vv = (f32(y) + row.z) / f32(h);
    let theta = vv * PI;
    let phi = uu * 2.0 * PI + texture_word_f32(e + 2u);
    let sin_theta = sin(theta);
    if sin_theta <= 0.0 {
        return vec3<f32>(0.0);
    }
    *radiance = vec4<f32>(environment_pixel(x, y), row.y * col.y * f32(w * h) / (2.0 * PI * PI * sin_theta));
    return vec3<f32>(sin_theta * cos(phi), cos(theta), sin_theta * sin(phi));
}

// ---- direct lighting, shared by `local` and `whitted` (direct.rs) ----

// The diffuse and specular terms of the combined equation summed over the lights.
struct Direct {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
}

// Where a shadow ray ends (`ShadowTarget`): at infinity (a directional light), at a punctual
// light's position, or at a point sampled on a light's surface (pulled off it along its normal).
const TO_INFINITY: u32 = 0u;
const TO_POINT: u32 = 1u;
const TO_SURFACE: u32 = 2u;

// One light sample arriving from wi with `weight` (π·I or L_e/pdf) added to `total`
// (`add_light_sample`); with `shadows`, only if a shadow ray reaches the target.
fn add_light_sample(sp: ShadingPoint, wi: vec3<f32>, weight: vec3<f32>, target_kind: u32, end_p: vec3<f32>, end_n: vec3<f32>, end_err: vec3<f32>, shadows: bool, total: ptr<function, Direct>) {
    var diffuse: vec3<f32>;
    var specular: vec3<f32>;
    local_terms(sp.mat, sp.n, sp.wo, wi, dot(sp.wo, sp.g.ng) > 0.0, &diffuse, &specular);
    if all(diffuse == vec3<f32>(0.0)) && all(specular == vec3<f32>(0.0)) {
        return;
    }
    if shadows {
        // `shadow_ray`: off the surface outside its error bound, short of the light's end.
        let o = offset_ray_origin(sp.g.p, sp.g.p_err, sp.g.ng, wi);
        var blocked: bool;
        if target_kind == TO_INFINITY {
            blocked = occluded(Ray(o, wi), 3.402823e38);
        } else {
            var end = end_p;
            if target_kind == TO_SURFACE {
                end = offset_ray_origin(end_p, end_err, end_n, o - end_p);
            }
            blocked = occluded(Ray(o, end - o), 1.0 - SHADOW_EPSILON);
        }
        if blocked {
            return;
        }
    }
    (*total).diffuse += diffuse * weight;
    (*total).specular += specular * weight;
}

// The diffuse and specular radiance from all lights at sp (`direct_lighting`): punctual lights
// π·I_i·f·cos θ_i, area lights L_e·f·cos θ_i/pdf over `light_samples` stratified points; with
// `shadows`, each sample only where a shadow ray reaches it. Materials without local terms
// (mirrors, glass, emitters) get none and draw no numbers.
fn direct_lighting(sp: ShadingPoint, st: ptr<function, Stream>, shadows: bool) -> Direct {
    var total = Direct(vec3<f32>(0.0), vec3<f32>(0.0));
    if !has_local_terms(sp.mat) {
        return total;
    }
    let p = sp.g.p;
    for (var i = 0u; i < params.rows.w; i++) {
        let l0 = lights[LIGHT * i];
        if l0.w == 3.0 {
            // Ambient lights are in I_A.
            continue;
        }
        if l0.w == 2.0 {
            // An area light: `light_samples` points stratified over a grid in an order the
            // stream picks (`Sampler::strata`), each with a primitive chosen by its own number.
            let n_samples = params.strata.x;
            let nx = params.strata.y;
            let cells = nx * params.strata.z;
            let key24 = u32(next_1d(st) * 16777216.0);
            let strata_key = mix64(vec2<u32>(key24, 0u) ^ (*st).key).x;
            let inv = vec2<f32>(1.0 / f32(nx), 1.0 / f32(params.strata.z));
            for (var k = 0u; k < n_samples; k++) {
                let cell = permute(k % cells, cells, strata_key);
                let jx = uniform_number(st);
                let jy = uniform_number(st);
                let u = grid_point(cell, nx, inv, vec2<f32>(jx, jy));
                let u_select = next_1d(st);
                let s = sample_area_light(i, p, u_select, u);
                if !s.ok {
                    continue;
                }
                let wi = normalize(s.p - p);
                if !is_finite3(wi) {
                    continue;
                }
                add_light_sample(sp, wi, area_emission(i, s.uv) / (s.pdf * f32(n_samples)), TO_SURFACE, s.p, s.n, s.p_err, shadows, &total);
            }
            continue;
        }
        if l0.w == 0.0 {
            add_light_sample(sp, l0.xyz, lights[LIGHT * i + 1u].xyz * PI, TO_INFINITY, vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), shadows, &total);
            continue;
        }
        var intensity: vec3<f32>;
        let arriving = point_light_arriving(i, p, &intensity);
        if arriving.w != 0.0 {
            add_light_sample(sp, arriving.xyz, intensity * PI, TO_POINT, l0.xyz, vec3<f32>(0.0), vec3<f32>(0.0), shadows, &total);
        }
    }
    return total;
}
