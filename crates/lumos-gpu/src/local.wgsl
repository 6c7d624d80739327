// lumos's `local` integrator (crates/lumos-core/src/integrator/local.rs) as a compute shader:
// one invocation per pixel, its samples in turn.

// The local illumination of the camera ray: I_E + K_A·I_A + Σ_i [diffuse + specular]·π·I_i.
fn radiance_of(ray: Ray, st: ptr<function, Stream>) -> vec3<f32> {
    let hit = closest_hit(ray);
    if hit.t < 0.0 {
        feature_escape(params.background.xyz);
        terms[0] = params.background.xyz;
        return params.background.xyz;
    }
    let sp = shading_point(ray, hit);
    let m = sp.m;
    let g = sp.g;
    let wo = sp.wo;
    let n = sp.n;
    let mat_a = materials[7u * m];
    let emission = emitted(sp);
    let ambient = mat_a.xyz * params.ambient.xyz;
    terms[0] = emission;
    terms[1] = ambient;
    if mat_a.w != 1.0 {
        // No local terms: mirrors, glass, emitters.
        return emission + ambient;
    }
    var total_diffuse = vec3<f32>(0.0);
    var total_specular = vec3<f32>(0.0);
    for (var i = 0u; i < params.rows.w; i++) {
        let l0 = lights[5u * i];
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
            let inv_nx = 1.0 / f32(nx);
            let inv_ny = 1.0 / f32(params.strata.z);
            let emission = lights[5u * i + 1u].xyz;
            for (var k = 0u; k < n_samples; k++) {
                let cell = permute(k % cells, cells, strata_key);
                let jx = uniform_number(st);
                let jy = uniform_number(st);
                let u = vec2<f32>(below_one((f32(cell % nx) + jx) * inv_nx), below_one((f32(cell / nx) + jy) * inv_ny));
                let u_select = next_1d(st);
                let s = sample_area_light(i, g.p, u_select, u);
                if !s.ok {
                    continue;
                }
                let wi = normalize(s.p - g.p);
                if !is_finite3(wi) {
                    continue;
                }
                let weight = emission / (s.pdf * f32(n_samples));
                var diffuse: vec3<f32>;
                var specular: vec3<f32>;
                phong_terms(m, n, wo, wi, &diffuse, &specular);
                total_diffuse += diffuse * weight;
                total_specular += specular * weight;
            }
            continue;
        }
        let l1 = lights[5u * i + 1u];
        var wi = l0.xyz;
        var weight = l1.xyz * PI;
        if l0.w != 0.0 {
            var intensity: vec3<f32>;
            let arriving = point_light_arriving(i, g.p, &intensity);
            if arriving.w == 0.0 {
                continue;
            }
            wi = arriving.xyz;
            weight = intensity * PI;
        }
        var diffuse: vec3<f32>;
        var specular: vec3<f32>;
        phong_terms(m, n, wo, wi, &diffuse, &specular);
        total_diffuse += diffuse * weight;
        total_specular += specular * weight;
    }
    terms[2] = total_diffuse;
    terms[3] = total_specular;
    return emission + ambient + total_diffuse + total_specular;
}
