// The microfacet materials (crates/lumos-core/src/bsdf/pbr.rs, conductor.rs, microfacet.rs):
// `pbr` (the glTF metallic-roughness model with transmission) and `conductor` (smooth, or GGX
// rough with the exact conductor Fresnel), in the shading frame (+z the facing shading normal),
// as the CPU evaluates and samples them. src/lib.rs puts this file after common.wgsl.

const DIELECTRIC_F0: f32 = 0.04;
// A stand-in for +∞ where Λ diverges (grazing directions): G becomes 0 as on the CPU.
const HUGE: f32 = 1e30;

// ---- GGX (Trowbridge–Reitz), isotropic ----

fn ggx_d(alpha: f32, h: vec3<f32>) -> f32 {
    if h.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = (h.x * h.x + h.y * h.y) / a2 + h.z * h.z;
    return 1.0 / (PI * a2 * t * t);
}

fn ggx_lambda(alpha: f32, w: vec3<f32>) -> f32 {
    let z2 = w.z * w.z;
    if z2 == 0.0 {
        return HUGE;
    }
    let a2_tan2 = alpha * alpha * (w.x * w.x + w.y * w.y) / z2;
    return 0.5 * (sqrt(1.0 + a2_tan2) - 1.0);
}

fn ggx_g1(alpha: f32, w: vec3<f32>) -> f32 {
    return 1.0 / (1.0 + ggx_lambda(alpha, w));
}

fn ggx_g2(alpha: f32, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    return 1.0 / (1.0 + ggx_lambda(alpha, wo) + ggx_lambda(alpha, wi));
}

// The pdf of the visible normal h seen from wo (Heitz 2018).
fn ggx_visible_pdf(alpha: f32, wo: vec3<f32>, h: vec3<f32>) -> f32 {
    let c = dot(wo, h);
    if c <= 0.0 || wo.z <= 0.0 {
        return 0.0;
    }
    return ggx_g1(alpha, wo) * c * ggx_d(alpha, h) / wo.z;
}

// A visible normal sampled for wo (Heitz 2018, `Ggx::sample_visible`).
fn ggx_sample_visible(alpha: f32, wo: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
    let vh = normalize(vec3<f32>(alpha * wo.x, alpha * wo.y, wo.z));
    let len2 = vh.x * vh.x + vh.y * vh.y;
    var t1 = vec3<f32>(1.0, 0.0, 0.0);
    if len2 > 0.0 {
        t1 = vec3<f32>(-vh.y, vh.x, 0.0) / sqrt(len2);
    }
    let t2 = cross(vh, t1);
    let r = sqrt(u.x);
    let phi = 2.0 * PI * u.y;
    let p1 = r * cos(phi);
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * r * sin(phi);
    let nh = t1 * p1 + t2 * p2 + vh * sqrt(max(1.0 - p1 * p1 - p2 * p2, 0.0));
    return normalize(vec3<f32>(alpha * nh.x, alpha * nh.y, max(nh.z, 0.0)));
}

fn pow5(x: f32) -> f32 {
    let x2 = x * x;
    return x2 * x2 * x;
}

fn schlick(f0: vec3<f32>, cos: f32) -> vec3<f32> {
    return f0 + (vec3<f32>(1.0) - f0) * pow5(clamp(1.0 - cos, 0.0, 1.0));
}

fn mirror_z(w: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(-w.x, -w.y, w.z);
}

// ---- pbr ----

fn pbr_opaque(mat: Mat) -> f32 {
    return (1.0 - mat.metallic) * (1.0 - mat.transmission);
}

fn pbr_glass(mat: Mat) -> f32 {
    return (1.0 - mat.metallic) * mat.transmission;
}

// The half vector of a refraction from wo to wi with relative index eta, turned up (`w` 0 where
// there is none: cos θ_oh must be positive and cos θ_ih negative).
fn refraction_half_vector(wo: vec3<f32>, wi: vec3<f32>, eta: f32) -> vec4<f32> {
    let h0 = wi * eta + wo;
    if dot(h0, h0) <= 0.0 {
        return vec4<f32>(0.0);
    }
    var h = normalize(h0);
    if h.z < 0.0 { h = -h; }
    if dot(wo, h) > 0.0 && dot(wi, h) < 0.0 && is_finite3(h) {
        return vec4<f32>(h, 1.0);
    }
    return vec4<f32>(0.0);
}

// The lobe probabilities (diffuse, specular, glass) for wo (`PbrPoint::lobes`).
fn pbr_lobes(mat: Mat, wo: vec3<f32>) -> vec3<f32> {
    let c = clamp(wo.z, 0.0, 1.0);
    let opaque = pbr_opaque(mat);
    let diffuse = opaque * average(mat.kd);
    var specular = mat.metallic * average(schlick(mat.kd, c)) + opaque * average(schlick(vec3<f32>(DIELECTRIC_F0), c));
    if mat.metallic + opaque > 0.0 {
        specular = max(specular, 1e-3);
    }
    let glass = pbr_glass(mat);
    let total = diffuse + specular + glass;
    if !(total > 0.0) {
        return vec3<f32>(0.0);
    }
    return vec3<f32>(diffuse, specular, glass) / total;
}

// f·|cos θ_i| split into the diffuse and the rest (`PbrPoint::eval_terms`), and the pdf of
// sampling wi with `lobes` (`PbrPoint::eval_pdf`); eta the relative index from wo's side.
fn pbr_eval(mat: Mat, eta: f32, lobes: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>, diffuse: ptr<function, vec3<f32>>, specular: ptr<function, vec3<f32>>) -> f32 {
    *diffuse = vec3<f32>(0.0);
    *specular = vec3<f32>(0.0);
    if wo.z <= 0.0 || wi.z == 0.0 {
        return 0.0;
    }
    let alpha = mat.shininess;
    let glass = pbr_glass(mat);
    if wi.z > 0.0 {
        *diffuse = mat.kd * (pbr_opaque(mat) * INV_PI * wi.z);
        var pdf = lobes.x * max(wi.z, 0.0) * INV_PI;
        let h = normalize(wo + wi);
        if !is_finite3(h) {
            return pdf;
        }
        let cos_oh = dot(wo, h);
        var reflectance = 0.0;
        if glass > 0.0 || lobes.z > 0.0 {
            reflectance = fresnel_dielectric(cos_oh, eta);
        }
        var fresnel = schlick(mat.kd, cos_oh) * mat.metallic + schlick(vec3<f32>(DIELECTRIC_F0), cos_oh) * pbr_opaque(mat);
        if glass > 0.0 {
            fresnel += vec3<f32>(glass * reflectance);
        }
        *specular = fresnel * (ggx_d(alpha, h) * ggx_g2(alpha, wo, wi) / (4.0 * wo.z));
        if lobes.y + lobes.z > 0.0 {
            var chosen = lobes.y;
            if lobes.z > 0.0 { chosen += lobes.z * reflectance; }
            pdf += chosen * ggx_visible_pdf(alpha, wo, h) / (4.0 * cos_oh);
        }
        return pdf;
    }
    if glass <= 0.0 && lobes.z <= 0.0 {
        return 0.0;
    }
    let hv = refraction_half_vector(wo, wi, eta);
    if hv.w == 0.0 {
        return 0.0;
    }
    let h = hv.xyz;
    let cos_oh = dot(wo, h);
    let cos_ih = dot(wi, h);
    let transmitted = 1.0 - fresnel_dielectric(cos_oh, eta);
    let root = cos_ih + cos_oh / eta;
    let denom = root * root;
    if glass > 0.0 {
        let ft = ggx_d(alpha, h) * ggx_g2(alpha, wo, wi) * transmitted * (-cos_ih) * cos_oh / (denom * wo.z * eta * eta);
        *specular = mat.kd * (glass * ft);
    }
    if lobes.z <= 0.0 {
        return 0.0;
    }
    return lobes.z * transmitted * ggx_visible_pdf(alpha, wo, h) * (-cos_ih / denom);
}

// ---- conductor ----

fn complex_mul(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

fn complex_div(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    let d = b.x * b.x + b.y * b.y;
    return vec2<f32>((a.x * b.x + a.y * b.y) / d, (a.y * b.x - a.x * b.y) / d);
}

fn complex_norm(a: vec2<f32>) -> f32 {
    return a.x * a.x + a.y * a.y;
}

fn complex_sqrt(a: vec2<f32>) -> vec2<f32> {
    let m = sqrt(complex_norm(a));
    let re = sqrt(max(0.5 * (m + a.x), 0.0));
    let im = sqrt(max(0.5 * (m - a.x), 0.0));
    return vec2<f32>(re, select(im, -im, a.y < 0.0));
}

// The unpolarised Fresnel reflectance of a conductor of index eta + i·k (`fresnel_conductor`).
fn fresnel_conductor(cos_i0: f32, eta: f32, k: f32) -> f32 {
    let cos_i = clamp(cos_i0, 0.0, 1.0);
    let n = vec2<f32>(eta, k);
    let sin2_t = complex_div(vec2<f32>(1.0 - cos_i * cos_i, 0.0), complex_mul(n, n));
    let cos_t = complex_sqrt(vec2<f32>(1.0, 0.0) - sin2_t);
    let ci = vec2<f32>(cos_i, 0.0);
    let nci = complex_mul(n, ci);
    let r_parl = complex_div(nci - cos_t, nci + cos_t);
    let ncos_t = complex_mul(n, cos_t);
    let r_perp = complex_div(ci - ncos_t, ci + ncos_t);
    return 0.5 * (complex_norm(r_parl) + complex_norm(r_perp));
}

// Per channel: the conductor's η in K_D's slot, k in K_S's.
fn conductor_fresnel(mat: Mat, cos: f32) -> vec3<f32> {
    return vec3<f32>(fresnel_conductor(cos, mat.kd.x, mat.ks.x), fresnel_conductor(cos, mat.kd.y, mat.ks.y), fresnel_conductor(cos, mat.kd.z, mat.ks.z));
}

// A rough conductor's f·cos θ_i, and its pdf (`Conductor::eval`, `pdf`).
fn conductor_eval(mat: Mat, wo: vec3<f32>, wi: vec3<f32>, f: ptr<function, vec3<f32>>) -> f32 {
    *f = vec3<f32>(0.0);
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    let h = normalize(wo + wi);
    if !is_finite3(h) {
        return 0.0;
    }
    let alpha = mat.shininess;
    *f = conductor_fresnel(mat, dot(wo, h)) * (ggx_d(alpha, h) * ggx_g2(alpha, wo, wi) / (4.0 * wo.z));
    return ggx_visible_pdf(alpha, wo, h) / (4.0 * dot(wo, h));
}

// ---- both, in the shading frame of n ----

fn to_local(n: vec3<f32>, w: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(w, frame_s(n)), dot(w, frame_t(n)), dot(w, n));
}

fn to_world(n: vec3<f32>, l: vec3<f32>) -> vec3<f32> {
    return frame_s(n) * l.x + frame_t(n) * l.y + n * l.z;
}

// f·|cos θ_i| (split as `Material::local_terms`) and the sampling pdf of wi, for the
// microfacet kinds and measured BRDFs; n the facing shading normal, `entering` whether wo is outside.
fn microfacet_eval(mat: Mat, n: vec3<f32>, wo_world: vec3<f32>, wi_world: vec3<f32>, entering: bool, diffuse: ptr<function, vec3<f32>>, specular: ptr<function, vec3<f32>>) -> f32 {
    let wo = to_local(n, wo_world);
    let wi = to_local(n, wi_world);
    if mat.kind == MEASURED {
        // A measurement does not split into terms: all of it counts as `diffuse`.
        *diffuse = measured_brdf(mat.table, wo, wi) * wi.z;
        *specular = vec3<f32>(0.0);
        return measured_pdf(mat.table, wo, wi);
    }
    if mat.kind == PBR {
        let eta = select(1.0 / mat.ior, mat.ior, entering);
        return pbr_eval(mat, eta, pbr_lobes(mat, wo), wo, wi, diffuse, specular);
    }
    *diffuse = vec3<f32>(0.0);
    return conductor_eval(mat, wo, wi, specular);
}

// A direction sampled for wo from the microfacet kinds or a measured BRDF (`Material::sample`).
fn sample_microfacet(mat: Mat, n: vec3<f32>, wo_world: vec3<f32>, entering: bool, u_lobe: f32, u: vec2<f32>) -> BsdfSample {
    let none = BsdfSample(vec3<f32>(0.0), vec3<f32>(0.0), 0.0, false, false);
    let wo = to_local(n, wo_world);
    if wo.z <= 0.0 {
        return none;
    }
    if mat.kind == MEASURED {
        return sample_measured(mat.table, n, wo, u_lobe, u);
    }
    let alpha = mat.shininess;
    if mat.kind == CONDUCTOR {
        if alpha == 0.0 {
            // Smooth: a mirror with the conductor's Fresnel reflectance.
            return BsdfSample(to_world(n, mirror_z(wo)), conductor_fresnel(mat, wo.z), 1.0, true, true);
        }
        let h = ggx_sample_visible(alpha, wo, u);
        let wi = 2.0 * dot(wo, h) * h - wo;
        if wi.z <= 0.0 || !is_finite3(wi) {
            return none;
        }
        var f: vec3<f32>;
        let pdf = conductor_eval(mat, wo, wi, &f);
        return glossy(to_world(n, wi), pdf, f);
    }
    let eta = select(1.0 / mat.ior, mat.ior, entering);
    let lobes = pbr_lobes(mat, wo);
    var wi: vec3<f32>;
    if u_lobe < lobes.x {
        let d = square_to_disc_concentric(u);
        wi = vec3<f32>(d.x, d.y, sqrt(max(1.0 - d.x * d.x - d.y * d.y, 0.0)));
    } else {
        let h = ggx_sample_visible(alpha, wo, u);
        let cos_oh = dot(wo, h);
        let reflected = 2.0 * cos_oh * h - wo;
        let x = (u_lobe - lobes.x - lobes.y) / max(lobes.z, 1.17549435e-38);
        if u_lobe < lobes.x + lobes.y || x < fresnel_dielectric(cos_oh, eta) {
            if reflected.z <= 0.0 {
                return none;
            }
            wi = reflected;
        } else {
            let t = refract(wo, h, eta);
            if t.w == 0.0 || t.z >= 0.0 {
                return none;
            }
            wi = t.xyz;
        }
    }
    if wi.z == 0.0 || !is_finite3(wi) {
        return none;
    }
    var diffuse: vec3<f32>;
    var specular: vec3<f32>;
    let pdf = pbr_eval(mat, eta, lobes, wo, wi, &diffuse, &specular);
    return glossy(to_world(n, wi), pdf, diffuse + specular);
}

// A non-delta sample (`BsdfSample::glossy`): none unless the pdf is positive and finite and f/pdf
// finite.
fn glossy(wi: vec3<f32>, pdf: f32, f: vec3<f32>) -> BsdfSample {
    let none = BsdfSample(vec3<f32>(0.0), vec3<f32>(0.0), 0.0, false, false);
    if !(pdf > 0.0) || !is_finite3(vec3<f32>(pdf)) {
        return none;
    }
    let weight = f / pdf;
    if !is_finite3(weight) {
        return none;
    }
    return BsdfSample(wi, weight, pdf, false, true);
}
