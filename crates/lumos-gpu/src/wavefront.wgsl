// lumos GPU: `path` as a wavefront (issue #21; src/lib.rs `PathKernel::Wavefront`): the same
// estimator as path.wgsl's megakernel, its bounce() and connect() cut into kernels over queues
// of paths, so that the paths of a warp trace together and then shade one kind of material
// together:
//
//   generate    a path per (pixel, sample index) of the dispatch: its camera ray, queued;
//   then per bounce
//   extend      the closest hit of every queued path, counted by the kind of what it hit;
//   sort_setup  each kind's first place in the sorted queue;
//   sort        the queue ordered by kind (miss, emitter, phong, mirror, …);
//   shade       bounce() of each path in that order: its light (emission, sky), its shadow ray
//               (queued), its next ray (the path queued again) or its end;
//   connect     the shadow rays: their light added to their paths unless blocked;
//   next        the paths queued again become the queue;
//   and at the end
//   accumulate  each pixel's samples added to the film, in sample order.
//
// A path draws its numbers in the megakernel's order and adds its light in the same order, so
// the two give the same image (up to the compilers' rounding). The order within a kind depends
// on the atomics; nothing a path computes depends on it.

// The paths' state, field by field (field f of path j at word f·capacity + j, so that a warp's
// loads of one field are contiguous), then the queues.
@group(0) @binding(9) var<storage, read_write> wave: array<u32>;
// The queues' lengths and the sort's counts.
@group(0) @binding(10) var<storage, read_write> counters: array<atomic<u32>>;

// Fields of a path's state (words).
const W_RAY: u32 = 0u;        // origin, direction (6)
const W_BETA: u32 = 6u;       // throughput (3)
const W_L: u32 = 9u;          // radiance (3)
const W_PIXEL_KEY: u32 = 12u; // the pixel's key (2)
const W_SAMPLE: u32 = 14u;    // the sample index
const W_KEY: u32 = 15u;       // the stream's key (2)
const W_DIMENSION: u32 = 17u; // the stream's last dimension
const W_DEPTH: u32 = 18u;
const W_FLAGS: u32 = 19u;     // 1: has a previous scattering, 2: it was delta, 4: features done
const W_PDF: u32 = 20u;       // the previous scattering's pdf
const W_PREVIOUS: u32 = 21u;  // its point (3)
const W_HIT: u32 = 24u;       // t, primitive, b1, b2 (4)
const W_TERMS: u32 = 28u;     // the emission and indirect terms (6)
const W_FEATURES: u32 = 34u;  // albedo, normal, tint (9)
const W_SHADOW: u32 = 43u;    // origin, direction, t_max, value (10)
const W_KIND: u32 = 53u;      // what the ray hit: 0 nothing, 1 + the material's kind
const W_WEIGHT: u32 = 54u;    // the sample's filter weight
// The queues after the fields (capacity words each): two of paths (this bounce's and the
// next's, swapped by parity), the sorted one, the shadow rays'.
const Q_PATHS: u32 = 55u;
const Q_SORTED: u32 = 57u;
const Q_SHADOW: u32 = 58u;
// Words of state per path (src/lib.rs sizes the buffer by it).
const WAVE_WORDS: u32 = 59u;

// Counters.
const C_QUEUED: u32 = 0u;   // paths in this bounce's queue
const C_NEXT: u32 = 1u;     // paths queued for the next bounce
const C_SHADOW: u32 = 2u;   // shadow rays queued
const C_PARITY: u32 = 3u;   // which of the two path queues is this bounce's
const C_KINDS: u32 = 4u;    // paths per kind (8)
const C_PLACES: u32 = 12u;  // the next free place per kind in the sorted queue (8)
const KINDS: u32 = 8u;

fn at(field: u32, j: u32) -> u32 {
    return field * params.wave.x + j;
}

fn load_f(field: u32, j: u32) -> f32 {
    return bitcast<f32>(wave[at(field, j)]);
}

fn store_f(field: u32, j: u32, v: f32) {
    wave[at(field, j)] = bitcast<u32>(v);
}

fn load3(field: u32, j: u32) -> vec3<f32> {
    return vec3<f32>(load_f(field, j), load_f(field + 1u, j), load_f(field + 2u, j));
}

fn store3(field: u32, j: u32, v: vec3<f32>) {
    store_f(field, j, v.x);
    store_f(field + 1u, j, v.y);
    store_f(field + 2u, j, v.z);
}

fn queue(q: u32, k: u32) -> u32 {
    return at(q, k);
}

// This bounce's queue of paths (parity 0: the first).
fn queued(k: u32) -> u32 {
    return wave[queue(Q_PATHS + atomicLoad(&counters[C_PARITY]), k)];
}

fn load_path(j: u32) -> PathState {
    let flags = wave[at(W_FLAGS, j)];
    return PathState(Ray(load3(W_RAY, j), load3(W_RAY + 3u, j)), load3(W_BETA, j), load3(W_L, j), (flags & 1u) != 0u, (flags & 2u) != 0u, load_f(W_PDF, j), load3(W_PREVIOUS, j), wave[at(W_DEPTH, j)]);
}

fn store_path(j: u32, ps: PathState) {
    store3(W_RAY, j, ps.ray.o);
    store3(W_RAY + 3u, j, ps.ray.d);
    store3(W_BETA, j, ps.beta);
    store3(W_L, j, ps.radiance);
    store_f(W_PDF, j, ps.previous_pdf);
    store3(W_PREVIOUS, j, ps.previous_p);
    wave[at(W_DEPTH, j)] = ps.depth;
    wave[at(W_FLAGS, j)] = select(0u, 1u, ps.has_previous) | select(0u, 2u, ps.previous_delta) | select(0u, 4u, feature_done);
}

// The AOV state of path j into the private variables path.wgsl and common.wgsl use, and back.
fn load_aovs(j: u32) {
    terms[0] = load3(W_TERMS, j);
    terms[4] = load3(W_TERMS + 3u, j);
    feature_albedo = load3(W_FEATURES, j);
    feature_normal = load3(W_FEATURES + 3u, j);
    feature_tint = load3(W_FEATURES + 6u, j);
    feature_done = (wave[at(W_FLAGS, j)] & 4u) != 0u;
}

fn store_aovs(j: u32) {
    store3(W_TERMS, j, terms[0]);
    store3(W_TERMS + 3u, j, terms[4]);
    store3(W_FEATURES, j, feature_albedo);
    store3(W_FEATURES + 3u, j, feature_normal);
    store3(W_FEATURES + 6u, j, feature_tint);
}

// The stream of path j, where its last bounce left it.
fn load_stream(j: u32) -> Stream {
    let i = wave[at(W_SAMPLE, j)];
    let key = vec2<u32>(wave[at(W_PIXEL_KEY, j)], wave[at(W_PIXEL_KEY + 1u, j)]);
    return Stream(key, vec2<u32>(wave[at(W_KEY, j)], wave[at(W_KEY + 1u, j)]), reverseBits(i), i % params.size.z, wave[at(W_DIMENSION, j)]);
}

// Path j of the dispatch: pixel j mod its pixels of the band, sample index first + j div them.
@compute @workgroup_size(64, 1, 1)
fn generate(@builtin(global_invocation_id) id: vec3<u32>) {
    let j = id.x;
    if j >= params.wave.y {
        return;
    }
    let p = j % params.wave.z;
    let x = p % params.size.x;
    let y = params.rows.x + p / params.size.x;
    let i = params.samples.x + j / params.wave.z;
    var st: Stream;
    let ray = camera_sample(x, y, i, &st);
    begin_sample();
    wave[at(W_PIXEL_KEY, j)] = st.pixel_key.x;
    wave[at(W_PIXEL_KEY + 1u, j)] = st.pixel_key.y;
    wave[at(W_SAMPLE, j)] = i;
    wave[at(W_KEY, j)] = st.key.x;
    wave[at(W_KEY + 1u, j)] = st.key.y;
    wave[at(W_DIMENSION, j)] = st.dimension;
    store_f(W_WEIGHT, j, sample_weight);
    store_path(j, start_path(ray));
    store_aovs(j);
    wave[queue(Q_PATHS, j)] = j;
}

@compute @workgroup_size(64, 1, 1)
fn extend(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= atomicLoad(&counters[C_QUEUED]) {
        return;
    }
    let j = queued(id.x);
    let hit = closest_hit(Ray(load3(W_RAY, j), load3(W_RAY + 3u, j)));
    store_f(W_HIT, j, hit.t);
    wave[at(W_HIT + 1u, j)] = hit.prim;
    store_f(W_HIT + 2u, j, hit.b.x);
    store_f(W_HIT + 3u, j, hit.b.y);
    var kind = 0u;
    if hit.t >= 0.0 {
        kind = 1u + u32(materials[MATERIAL * prim_material(hit.prim)].w);
    }
    wave[at(W_KIND, j)] = kind;
    atomicAdd(&counters[C_KINDS + kind], 1u);
}

// One invocation: each kind's first place in the sorted queue; the queues this bounce fills
// emptied.
@compute @workgroup_size(1, 1, 1)
fn sort_setup() {
    var place = 0u;
    for (var k = 0u; k < KINDS; k++) {
        atomicStore(&counters[C_PLACES + k], place);
        place += atomicExchange(&counters[C_KINDS + k], 0u);
    }
    atomicStore(&counters[C_NEXT], 0u);
    atomicStore(&counters[C_SHADOW], 0u);
}

@compute @workgroup_size(64, 1, 1)
fn sort(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= atomicLoad(&counters[C_QUEUED]) {
        return;
    }
    let j = queued(id.x);
    let place = atomicAdd(&counters[C_PLACES + wave[at(W_KIND, j)]], 1u);
    wave[queue(Q_SORTED, place)] = j;
}

@compute @workgroup_size(64, 1, 1)
fn shade(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= atomicLoad(&counters[C_QUEUED]) {
        return;
    }
    let j = wave[queue(Q_SORTED, id.x)];
    var ps = load_path(j);
    var st = load_stream(j);
    load_aovs(j);
    let hit = Hit(load_f(W_HIT, j), wave[at(W_HIT + 1u, j)], vec2<f32>(load_f(W_HIT + 2u, j), load_f(W_HIT + 3u, j)));
    let b = bounce(&ps, hit, &st);
    wave[at(W_DIMENSION, j)] = st.dimension;
    store_path(j, ps);
    store_aovs(j);
    if b.shadow.ok {
        store3(W_SHADOW, j, b.shadow.o);
        store3(W_SHADOW + 3u, j, b.shadow.d);
        store_f(W_SHADOW + 6u, j, b.shadow.t_max);
        store3(W_SHADOW + 7u, j, b.shadow.value);
        wave[queue(Q_SHADOW, atomicAdd(&counters[C_SHADOW], 1u))] = j;
    }
    if b.goes_on {
        let next = Q_PATHS + 1u - atomicLoad(&counters[C_PARITY]);
        wave[queue(next, atomicAdd(&counters[C_NEXT], 1u))] = j;
    }
}

@compute @workgroup_size(64, 1, 1)
fn connect_shadows(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= atomicLoad(&counters[C_SHADOW]) {
        return;
    }
    let j = wave[queue(Q_SHADOW, id.x)];
    var ps = load_path(j);
    load_aovs(j);
    connect(&ps, LightSample(load3(W_SHADOW, j), load3(W_SHADOW + 3u, j), load_f(W_SHADOW + 6u, j), load3(W_SHADOW + 7u, j), true));
    store3(W_L, j, ps.radiance);
    store3(W_TERMS + 3u, j, terms[4]);
}

// One invocation: the paths queued again are the next bounce's queue.
@compute @workgroup_size(1, 1, 1)
fn next() {
    atomicStore(&counters[C_QUEUED], atomicLoad(&counters[C_NEXT]));
    atomicStore(&counters[C_PARITY], 1u - atomicLoad(&counters[C_PARITY]));
}

// A pixel of the band: its paths' radiance added in sample order, as the megakernel adds them.
@compute @workgroup_size(64, 1, 1)
fn accumulate(@builtin(global_invocation_id) id: vec3<u32>) {
    let p = id.x;
    if p >= params.wave.z {
        return;
    }
    var sums = no_sums();
    for (var j = p; j < params.wave.y; j += params.wave.z) {
        for (var k = 1u; k < 4u; k++) {
            terms[k] = vec3<f32>(0.0);
        }
        load_aovs(j);
        sample_weight = load_f(W_WEIGHT, j);
        add_sample(&sums, load3(W_L, j));
    }
    add_to_film(params.rows.x * params.size.x + p, sums);
}
