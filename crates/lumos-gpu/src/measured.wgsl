// lumos GPU: measured BRDFs (bsdf/measured.rs): a MERL-style table over Rusinkiewicz's
// half/difference angles, looked up trilinearly, and sampled as the CPU samples it — a
// one-sample mixture of the cosine lobe (probability DEFENSIVE) and a tabulated distribution of
// the half vector per bin of θ_o. All in the shading frame (wo, wi local, z the normal).
//
// The data (texture table kind 5, from word `at` = the material's `table`): n_h, n_d, n_p, 0;
// the rows' edges 1 − cos θ_h (HALF_ROWS + 1) and cells' solid angles (HALF_ROWS); then per
// θ_o bin (MEASURED_BIN words) the rows' total (0: the cosine lobe alone) and running sums, and
// per row its columns' total (0: a row of no weight) and running sums; then the values, rgb per
// bin, indexed (i_h·n_d + i_d)·n_p + i_p.

const THETA_O_BINS: u32 = 32u;
const HALF_ROWS: u32 = 64u;
const HALF_COLUMNS: u32 = 32u;
const DEFENSIVE: f32 = 0.1;
const MEASURED_HEAD: u32 = 133u;
const MEASURED_BIN: u32 = 2177u;
const TWO_OVER_PI: f32 = 0.63661977236758134;

// (θ_h, θ_d, φ_d) of wo, wi (`half_difference`), w = 0 when wo + wi has no direction. Angles
// from atan2 of sine and cosine: acos loses the small θ_h of the specular peak.
fn half_difference(wo: vec3<f32>, wi: vec3<f32>) -> vec4<f32> {
    let s = wo + wi;
    let h = s / sqrt(dot(s, s));
    if !is_finite3(h) {
        return vec4<f32>(0.0);
    }
    let sin_h = sqrt(h.x * h.x + h.y * h.y);
    let theta_h = atan2_accurate(sin_h, h.z);
    var cos_p = 1.0;
    var sin_p = 0.0;
    if sin_h > 0.0 {
        cos_p = h.x / sin_h;
        sin_p = h.y / sin_h;
    }
    // d = R_y(−θ_h)·R_z(−φ_h)·wi: h turned onto the normal.
    let x1 = wi.x * cos_p + wi.y * sin_p;
    let y1 = wi.y * cos_p - wi.x * sin_p;
    let dx = x1 * h.z - wi.z * sin_h;
    let dz = x1 * sin_h + wi.z * h.z;
    return vec4<f32>(theta_h, atan2_accurate(sqrt(dx * dx + y1 * y1), dz), atan2_accurate(y1, dx), 1.0);
}

// The bin below x (clamped to the last) and the fraction past it, of a table axis of n bins.
fn measured_axis(x: f32, n: u32) -> vec3<f32> {
    let i = min(u32(x), n - 1u);
    return vec3<f32>(f32(i), f32(min(i + 1u, n - 1u)), x - f32(i));
}

// f at angles a (`MeasuredTable::lookup`): trilinear between bin centres, clamped in θ_h and
// θ_d, wrapping around in φ_d folded into [0, π).
fn measured_lookup(at: u32, a: vec3<f32>) -> vec3<f32> {
    let nh = textures[at];
    let nd = textures[at + 1u];
    let np = textures[at + 2u];
    let xh = clamp(sqrt(max(a.x * TWO_OVER_PI, 0.0)) * f32(nh) - 0.5, 0.0, f32(nh - 1u));
    let xd = clamp(a.y * TWO_OVER_PI * f32(nd) - 0.5, 0.0, f32(nd - 1u));
    var phi = a.z;
    if phi < 0.0 { phi += PI; }
    let xp = phi * (1.0 / PI) * f32(np) - 0.5;
    let h = measured_axis(xh, nh);
    let d = measured_axis(xd, nd);
    let p_floor = floor(xp);
    let p0 = u32(((i32(p_floor) % i32(np)) + i32(np)) % i32(np));
    let p1 = (p0 + 1u) % np;
    let tp = clamp(xp - p_floor, 0.0, 1.0);
    let values = at + MEASURED_HEAD + THETA_O_BINS * MEASURED_BIN;
    var acc = vec3<f32>(0.0);
    for (var k = 0u; k < 8u; k++) {
        let ih = select(u32(h.x), u32(h.y), (k & 4u) != 0u);
        let id = select(u32(d.x), u32(d.y), (k & 2u) != 0u);
        let ip = select(p0, p1, (k & 1u) != 0u);
        let w = select(1.0 - h.z, h.z, (k & 4u) != 0u) * select(1.0 - d.z, d.z, (k & 2u) != 0u) * select(1.0 - tp, tp, (k & 1u) != 0u);
        if w > 0.0 {
            acc += texture_rgb(values + 3u * ((ih * nd + id) * np + ip)) * w;
        }
    }
    return acc;
}

// f(wo, wi) in RGB (`Measured::brdf`); 0 unless both are above the surface.
fn measured_brdf(at: u32, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    if !(wo.z > 0.0 && wi.z > 0.0) {
        return vec3<f32>(0.0);
    }
    let a = half_difference(wo, wi);
    if a.w == 0.0 {
        return vec3<f32>(0.0);
    }
    return measured_lookup(at, a.xyz);
}

// The first word of θ_o bin `bin`'s distributions.
fn measured_bin(at: u32, bin: u32) -> u32 {
    return at + MEASURED_HEAD + bin * MEASURED_BIN;
}

// The first word (the total) of row r's column distribution in the bin from word `b`.
fn measured_columns(b: u32, r: u32) -> u32 {
    return b + 1u + HALF_ROWS + r * (1u + HALF_COLUMNS);
}

// θ_o's bin of wo (`outgoing_bin`).
fn outgoing_bin(wo: vec3<f32>) -> u32 {
    let theta_o = atan2_accurate(sqrt(wo.x * wo.x + wo.y * wo.y), wo.z);
    return min(u32(theta_o * TWO_OVER_PI * f32(THETA_O_BINS)), THETA_O_BINS - 1u);
}

// The pdf of the tabulated lobe returning wi (`Measured::half_pdf`): p(h)/(4 wo·h).
fn measured_half_pdf(at: u32, b: u32, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    let s = wo + wi;
    let h = s / sqrt(dot(s, s));
    let cos_oh = dot(wo, h);
    if !is_finite3(h) || !(cos_oh > 0.0) {
        return 0.0;
    }
    let theta_h = atan2_accurate(sqrt(h.x * h.x + h.y * h.y), h.z);
    let r = min(u32(sqrt(max(theta_h * TWO_OVER_PI, 0.0)) * f32(HALF_ROWS)), HALF_ROWS - 1u);
    let columns = measured_columns(b, r);
    let column_total = texture_word_f32(columns);
    if column_total == 0.0 {
        return 0.0;
    }
    var dphi = atan2_accurate(h.y, h.x) - atan2_accurate(wo.y, wo.x);
    if dphi > PI {
        dphi -= 2.0 * PI;
    } else if dphi < -PI {
        dphi += 2.0 * PI;
    }
    let c = min(u32(abs(dphi) * (1.0 / PI) * f32(HALF_COLUMNS)), HALF_COLUMNS - 1u);
    // Each sign of φ_h − φ_o has half the cell's probability.
    let cell = texture_word_f32(at + 4u + HALF_ROWS + 1u + r);
    let p_h = distribution_probability(b + 1u, texture_word_f32(b), r) * distribution_probability(columns + 1u, column_total, c) / (2.0 * cell);
    return p_h / (4.0 * cos_oh);
}

// The pdf per solid angle with which `sample_measured` returns wi (`Measured::pdf`).
fn measured_pdf(at: u32, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    if !(wo.z > 0.0 && wi.z > 0.0) {
        return 0.0;
    }
    return measured_pdf_in(at, measured_bin(at, outgoing_bin(wo)), wo, wi);
}

// `measured_pdf` of directions above the surface, wo's θ_o bin's distributions from word b.
fn measured_pdf_in(at: u32, b: u32, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    let cosine = wi.z * INV_PI;
    if texture_word_f32(b) == 0.0 {
        return cosine;
    }
    return DEFENSIVE * cosine + (1.0 - DEFENSIVE) * measured_half_pdf(at, b, wo, wi);
}

// A direction for wo (wo.z > 0; `Measured::sample`): the cosine lobe when u_lobe < DEFENSIVE
// (or where the bin has no tabulated lobe), else a tabulated half vector — its row, then its
// side and column, uniform in solid angle within the cell — and the reflection about it. The
// pdf is `measured_pdf` of the direction; the sample is in world space about n.
fn sample_measured(at: u32, n: vec3<f32>, wo: vec3<f32>, u_lobe: f32, u: vec2<f32>) -> BsdfSample {
    let none = BsdfSample(vec3<f32>(0.0), vec3<f32>(0.0), 0.0, false, false);
    let b = measured_bin(at, outgoing_bin(wo));
    var wi: vec3<f32>;
    let rows_total = texture_word_f32(b);
    if rows_total > 0.0 && u_lobe >= DEFENSIVE {
        let row = sample_distribution(b + 1u, HALF_ROWS, rows_total, u.x);
        let r = u32(row.x);
        let columns = measured_columns(b, r);
        let column_total = texture_word_f32(columns);
        if column_total == 0.0 {
            return none;
        }
        let e0 = texture_word_f32(at + 4u + r);
        let e1 = texture_word_f32(at + 5u + r);
        let s = e0 + row.z * (e1 - e0);
        let cos_h = 1.0 - s;
        let sin_h = sqrt(max(s * (2.0 - s), 0.0));
        var sign = 1.0;
        var u1 = 2.0 * u.y;
        if u.y >= 0.5 {
            sign = -1.0;
            u1 = 2.0 * u.y - 1.0;
        }
        let col = sample_distribution(columns + 1u, HALF_COLUMNS, column_total, min(u1, 1.0 - MACHINE_EPSILON));
        let phi = atan2_accurate(wo.y, wo.x) + sign * (col.x + col.z) * (PI / f32(HALF_COLUMNS));
        let h = vec3<f32>(sin_h * cos(phi), sin_h * sin(phi), cos_h);
        wi = h * (2.0 * dot(wo, h)) - wo;
    } else {
        let d = square_to_disc_concentric(u);
        wi = vec3<f32>(d.x, d.y, sqrt(max(1.0 - d.x * d.x - d.y * d.y, 0.0)));
    }
    if !(wi.z > 0.0) || !is_finite3(wi) {
        return none;
    }
    return glossy(to_world(n, wi), measured_pdf_in(at, b, wo, wi), measured_brdf(at, wo, wi) * wi.z);
}
