// lumos's `whitted` integrator (crates/lumos-core/src/integrator/whitted.rs) as a compute
// shader: at each hit the local equation with shadow rays, then perfect reflection and
// refraction. The CPU recurses depth first; here the same tree is walked with an explicit stack
// (the second branch pushed first, so that the first is traced first and the sampler's numbers
// are drawn in the CPU's order). A node at depth d leaves at most one sibling pending per level
// above it, so the stack never holds more than max_depth + 1 branches: `check` refuses a
// max_depth the stack cannot hold.

// Branches whose weight on the pixel falls below this are not traced (`MIN_WEIGHT`).
const MIN_WEIGHT: f32 = 1e-4;
const STACK: u32 = 32u;

struct Branch {
    o: vec3<f32>,
    d: vec3<f32>,
    weight: vec3<f32>,
    depth: u32,
}

var<private> stack: array<Branch, STACK>;
var<private> top: u32;

// Pushes the branch from surface point g in direction dir with `weight`, unless its weight is
// negligible or its direction not finite. (A full stack cannot happen: `check` bounds max_depth
// by it; the test only keeps the write inside the array.)
fn push(g: Surface, dir: vec3<f32>, weight: vec3<f32>, depth: u32) {
    if max(weight.x, max(weight.y, weight.z)) < MIN_WEIGHT || !is_finite3(dir) || top >= STACK {
        return;
    }
    stack[top] = Branch(offset_ray_origin(g.p, g.p_err, g.ng, dir), dir, weight, depth);
    top++;
}

fn radiance_of(camera: Ray, st: ptr<function, Stream>) -> vec3<f32> {
    var radiance = vec3<f32>(0.0);
    stack[0] = Branch(camera.o, camera.d, vec3<f32>(1.0), 0u);
    top = 1u;
    while top > 0u {
        top--;
        let b = stack[top];
        let ray = Ray(b.o, b.d);
        let hit = closest_hit(ray);
        if hit.t < 0.0 {
            let l = sky(b.d);
            feature_escape(l);
            terms[select(4u, 0u, b.depth == 0u)] += b.weight * l;
            radiance += b.weight * l;
            continue;
        }
        let sp = shading_point(ray, hit);
        let emission = emitted(sp);
        let ambient = sp.mat.ka * params.ambient.xyz;
        let direct = direct_lighting(sp, st, true);
        if b.depth == 0u {
            terms[0] += emission;
            terms[1] += ambient;
            terms[2] += direct.diffuse;
            terms[3] += direct.specular;
        } else {
            terms[4] += b.weight * (emission + ambient + direct.diffuse + direct.specular);
        }
        radiance += b.weight * (emission + ambient + direct.diffuse + direct.specular);
        if b.depth >= params.rows.z {
            continue;
        }
        let n = sp.n;
        let wo = sp.wo;
        let reflected = reflect_about(wo, n);
        let entering = dot(wo, sp.g.ng) > 0.0;
        let next = b.depth + 1u;
        let kind = sp.mat.kind;
        if kind == PHONG {
            // kr·L(reflected) + kt·L(refracted with `ior`, no Fresnel); under total internal
            // reflection the kt share is reflected.
            let kr = sp.mat.kr;
            let kt = sp.mat.kt;
            if any(kt != vec3<f32>(0.0)) {
                let eta = select(1.0 / sp.mat.ior, sp.mat.ior, entering);
                let t = refract(wo, n, eta);
                push(sp.g, select(reflected, t.xyz, t.w != 0.0), b.weight * kt, next);
            }
            if any(kr != vec3<f32>(0.0)) {
                push(sp.g, reflected, b.weight * kr, next);
            }
        } else if kind == CONDUCTOR && sp.mat.shininess == 0.0 {
            // A smooth conductor: a mirror with the conductor's Fresnel reflectance.
            push(sp.g, reflected, b.weight * conductor_fresnel(sp.mat, max(dot(wo, n), 0.0)), next);
        } else if kind == MIRROR {
            push(sp.g, reflected, b.weight * sp.mat.ks, next);
        } else if kind == DIELECTRIC {
            // F·L(reflected) + (1 − F)·tint·L(refracted)·(η_wo/η_t)²; TIR reflects everything.
            let eta = select(1.0 / sp.mat.ior, sp.mat.ior, entering);
            let f = fresnel_dielectric(max(dot(wo, n), 0.0), eta);
            if f < 1.0 {
                let t = refract(wo, n, eta);
                if t.w != 0.0 {
                    push(sp.g, t.xyz, b.weight * sp.mat.kt * ((1.0 - f) / (eta * eta)), next);
                }
            }
            push(sp.g, reflected, b.weight * f, next);
        }
    }
    return radiance;
}
