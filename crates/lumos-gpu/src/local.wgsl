// lumos's `local` integrator (crates/lumos-core/src/integrator/local.rs) as a compute shader:
// one invocation per pixel, its samples in turn.

// The local illumination of the camera ray: I_E + K_A·I_A + Σ_i [diffuse + specular]·π·I_i.
fn radiance_of(ray: Ray, st: ptr<function, Stream>) -> vec3<f32> {
    let hit = closest_hit(ray);
    if hit.t < 0.0 {
        let l = sky(ray.d);
        feature_escape(l);
        terms[0] = l;
        return l;
    }
    let sp = shading_point(ray, hit);
    let emission = emitted(sp);
    let ambient = sp.mat.ka * params.ambient.xyz;
    let direct = direct_lighting(sp, st, false);
    terms[0] = emission;
    terms[1] = ambient;
    terms[2] = direct.diffuse;
    terms[3] = direct.specular;
    return emission + ambient + direct.diffuse + direct.specular;
}
