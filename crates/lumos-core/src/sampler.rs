//! The deterministic sampler: every random number is a hash of (seed, pixel, sample index,
//! dimension), so an image never depends on which thread rendered which tile.
//!
//! Pixel positions are stratified (jittered) over a ⌈√spp⌉-wide grid whose cells are visited in
//! a per-pixel random order (a prefix of a pixel's samples is spread over the pixel too). Indices
//! past spp take the strata again, with new jitter: still unbiased, so a finished render can be
//! given more samples. Every other dimension is stratified across the pixel's samples
//! too, each on its own ("padded" stratification, as pbrt's stratified sampler): the k-th pair
//! of numbers a sample draws is jittered in a cell of the same ⌈√spp⌉-wide grid, the k-th
//! single number in one of spp equal intervals, each sample of the pixel taking a different
//! cell in an order hashed from (pixel, k). So the first light sample, the first scattering
//! direction and so on of a pixel's samples cover their squares evenly (soft shadows and
//! direct light converge faster), while every number is still uniform on its own and the
//! numbers of different dimensions independent: the estimate stays unbiased. A stream made for
//! one sample (`count` 1) draws independent numbers. A sample has a second stream
//! ([`Sampler::second_stream`], bdpt's light subpath), stratified the same way on its own.
//!
//! That is the `stratified` sampler. The default, `sobol` ([`SamplerKind`], `render.sampler`),
//! draws the pixel position and the numbers of a path's first two bounces from Owen-scrambled,
//! shuffled Sobol points ([`crate::sobol`]; Burley 2020): each 1D number and each pair is its
//! own (0, 2)-sequence over the pixel's samples, scrambled and its order shuffled by a hash of
//! (seed, pixel, stream, dimension). The first 2^k samples of a pixel then form a net in every
//! pair (one point in each elementary interval of area 2^-k, not only in each cell of a square
//! grid), for any spp and any prefix of the samples; the numbers past the twelfth are
//! independent. `independent` draws plain uniform numbers everywhere (Mitsuba's `independent`
//! sampler), for comparisons. All three are pure functions of (seed, pixel, sample index,
//! dimension).

use crate::sobol;

/// `x` clamped below 1 (a jittered cell coordinate that rounded up to 1), as one comparison.
#[inline(always)]
fn below_one(x: f32) -> f32 {
    const LAST: f32 = 1.0 - f32::EPSILON / 2.0;
    if x < LAST { x } else { LAST }
}

/// Numbers past this many of a sample's stream are not stratified. The first ones (the pixel
/// position, a thin lens's sample, then a path's first bounce and the start of its second:
/// light, light point, lobe, direction) are where it pays; deeper, a shuffle per number cost
/// more than it saved (all dimensions: +2% time on the Cornell box for 0.5% lower RMSE).
const STRATIFIED_DIMENSIONS: u64 = 12;

/// Numbers past this many of a sample's stream are drawn independently by the `sobol` sampler
/// too: the pixel position and the first two bounces of a path (five numbers each). Sobol
/// points in all dimensions measured no lower error on the Cornell box (RMSE 0.00375 against
/// 0.00376 at 256 spp) for 6 % more instructions; below twelve the error grows (eight: 0.00381).
const SOBOL_DIMENSIONS: u64 = 12;

/// Where a sample's second stream ([`Sampler::second_stream`]) starts in the dimension count:
/// the low 32 bits count within a stream, the high ones name it.
const SECOND_STREAM: u64 = 1 << 32;

/// How a sample's numbers are drawn (`render.sampler`; the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SamplerKind {
    /// Owen-scrambled, shuffled Sobol points for the first 12 draws of a stream (the default).
    #[default]
    Sobol,
    /// Jittered strata: the pixel position and the first dimensions over ⌈√spp⌉-wide grids.
    Stratified,
    /// Independent uniform numbers.
    Independent,
}

impl SamplerKind {
    /// The names of `render.sampler`, in the order of the variants.
    pub const NAMES: [&'static str; 3] = ["sobol", "stratified", "independent"];

    /// The sampler of name `name` (one of [`SamplerKind::NAMES`]; Python's `sampler=`).
    pub fn from_name(name: &str) -> Option<SamplerKind> {
        match name {
            "sobol" => Some(SamplerKind::Sobol),
            "stratified" => Some(SamplerKind::Stratified),
            "independent" => Some(SamplerKind::Independent),
            _ => None,
        }
    }

    /// Its name in `render.sampler`.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// A counter-based random stream for one (pixel, sample) pair.
#[derive(Clone, Debug)]
pub struct Sampler {
    kind: SamplerKind,
    /// The sample's index bit-reversed (Sobol: the point of each dimension's sequence).
    reversed_sample: u32,
    /// Hash of (pixel, sample): the jitter within a cell.
    key: u64,
    /// Hash of the pixel: the order in which its samples take the cells of a dimension.
    pixel_key: u64,
    dimension: u64,
    /// This sample's index among the pixel's `count`.
    index: u32,
    count: u32,
    inv_count: f32,
    /// The ⌈√count⌉-wide grid of the 2D dimensions.
    grid: Grid,
}

/// SplitMix64's finaliser: a bijective 64-bit mixer with full avalanche.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The hash of dimension `dimension` of the stream keyed `key` (a sample's, or a pixel's for
/// the Sobol scrambles).
#[inline(always)]
fn dimension_hash(key: u64, dimension: u64) -> u64 {
    mix64(key ^ dimension.wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

/// The top 24 bits of `bits` as a number in [0, 1).
#[inline(always)]
fn unit_24(bits: u64) -> f32 {
    ((bits >> 40) as i32) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// Kensler's hashed permutation of `i` within `[0, n)` (Kensler 2013, "Correlated multi-jittered sampling").
fn permute(mut i: u32, n: u32, p: u32) -> u32 {
    let mut w = n - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | (p >> 27));
        i = i.wrapping_mul(0x6935fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dcb303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e501cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860a3df);
        i &= w;
        i ^= i >> 5;
        if i < n {
            break;
        }
    }
    // In 64 bits: i + p can pass 2³², and a sum wrapped there would not be a rotation of
    // [0, n) unless n divides 2³² (two indices could share a cell).
    ((u64::from(i) + u64::from(p)) % u64::from(n)) as u32
}

/// A random permutation of `[0, n)` chosen by `key`, cheaper than [`permute`] (three rounds
/// of bijections of the k-bit integers, 2^k ≥ n: xor with the key, multiplication by an odd
/// constant, xor with a right shift; values ≥ n walk on through the cycle). Each index lands
/// on a distinct value, which is all that stratification needs; the rounds decorrelate the
/// orders of different keys.
#[inline(always)]
fn shuffle(mut i: u32, n: u32, key: u32) -> u32 {
    if n <= 1 {
        return 0;
    }
    let bits = 32 - (n - 1).leading_zeros();
    let w = u32::MAX >> (32 - bits);
    let half = bits.div_ceil(2);
    loop {
        i = ((i ^ key) & w).wrapping_mul(0x2c1b_3c6d) & w;
        i ^= i >> half;
        i = ((i ^ (key >> 11)) & w).wrapping_mul(0x297a_2d39) & w;
        i ^= i >> half;
        i = ((i ^ (key >> 21)) & w).wrapping_mul(0x1b87_3593) & w;
        i ^= i >> half;
        if i < n {
            return i;
        }
    }
}

/// The ⌈√n⌉-wide grid of cells that stratifies n 2D samples over the unit square.
#[derive(Clone, Copy, Debug)]
struct Grid {
    nx: u32,
    cells: u32,
    inv_nx: f32,
    inv_ny: f32,
}

impl Grid {
    fn new(n: u32) -> Grid {
        let nx = (n as f64).sqrt().ceil() as u32;
        let ny = n.div_ceil(nx);
        Grid { nx, cells: nx * ny, inv_nx: 1.0 / nx as f32, inv_ny: 1.0 / ny as f32 }
    }

    /// A point of cell `cell` (< cells), jittered by the next two numbers of `sampler`.
    #[inline(always)]
    fn jitter(&self, cell: u32, sampler: &mut Sampler) -> [f32; 2] {
        self.point(cell, [sampler.uniform(), sampler.uniform()])
    }

    /// The point at offset `u` ∈ [0,1)² within cell `cell` (< cells).
    #[inline(always)]
    fn point(&self, cell: u32, u: [f32; 2]) -> [f32; 2] {
        let (row, column) = (cell / self.nx, cell % self.nx);
        [below_one((column as f32 + u[0]) * self.inv_nx), below_one((row as f32 + u[1]) * self.inv_ny)]
    }
}

/// The samples of one pixel: the per-pixel hash and the stratification grid, computed once.
#[derive(Clone, Copy, Debug)]
pub struct PixelSampler {
    kind: SamplerKind,
    pixel_key: u64,
    grid: Grid,
    cell_key: u32,
    count: u32,
    inv_count: f32,
    /// `sobol`: the shuffle and scrambles of the pixel position (dimension 1), the same for
    /// all of the pixel's samples.
    position_seeds: (u64, u32),
}

impl PixelSampler {
    /// The `count` samples of pixel `(x, y)` of a render with `seed`, by the stratified sampler.
    pub fn new(seed: u64, x: u32, y: u32, count: u32) -> PixelSampler {
        PixelSampler::with(SamplerKind::Stratified, seed, x, y, count)
    }

    /// The `count` samples of pixel `(x, y)` of a render with `seed`, by sampler `kind`.
    pub fn with(kind: SamplerKind, seed: u64, x: u32, y: u32, count: u32) -> PixelSampler {
        let count = count.max(1);
        let pixel_key = mix64(mix64(seed ^ 0x9e37_79b9_7f4a_7c15) ^ (((y as u64) << 32) | x as u64));
        let grid = Grid::new(count);
        let seed = dimension_hash(pixel_key, 1);
        PixelSampler { kind, pixel_key, grid, cell_key: (pixel_key >> 32) as u32 ^ 0x2545_f491, count, inv_count: 1.0 / count as f32, position_seeds: (seed, mix64(seed) as u32) }
    }

    /// The stream of sample `index`, and its position within the pixel in [0,1)²: jittered in
    /// the cell of a ⌈√spp⌉-wide grid that a per-pixel random permutation gives `index` (mod
    /// the cells). Each sample's cell is uniform (unbiased for any spp), a pixel's samples
    /// occupy distinct cells (stratified), and the first k of them are k cells drawn without
    /// replacement: a render stopped early (`--time`, `--target-rmse`) is as well spread as a
    /// random one, not confined to a band of the pixel. (Sobol: the first pair of the sample's
    /// numbers; independent: two uniform numbers.)
    #[inline]
    pub fn sample(&self, index: u32) -> (Sampler, [f32; 2]) {
        let mut sampler = self.stream(index, index.reverse_bits());
        if self.kind == SamplerKind::Sobol {
            // `next_2d`, its seeds computed once for the pixel.
            sampler.dimension = 1;
            let position = sobol::sample_2d(sampler.reversed_sample, self.position_seeds.0, self.position_seeds.1);
            return (sampler, position);
        }
        if self.kind != SamplerKind::Stratified {
            let position = sampler.next_2d();
            return (sampler, position);
        }
        let cells = self.grid.cells;
        let cell = shuffle(index % cells, cells, self.cell_key);
        let position = self.grid.jitter(cell, &mut sampler);
        (sampler, position)
    }

    /// The stream of sample `index` (`reversed` its bit reversal) before its first number.
    #[inline(always)]
    fn stream(&self, index: u32, reversed: u32) -> Sampler {
        let key = mix64(self.pixel_key ^ (index as u64).wrapping_mul(0xd1b5_4a32_d192_ed03));
        // The index's remainder (an integer division) only past the pixel's count.
        let index_mod = if index < self.count { index } else { index % self.count };
        Sampler { kind: self.kind, reversed_sample: reversed, key, pixel_key: self.pixel_key, dimension: 0, index: index_mod, count: self.count, inv_count: self.inv_count, grid: self.grid }
    }

    /// [`PixelSampler::sample`] of sample `indices[k]` of pixel `pixels[k]` for each lane `k`,
    /// pixels of the `sobol` sampler (the others draw one by one, `sample`), the positions as
    /// rows of x and y: the points of all lanes in one loop that vectorises (the same numbers).
    #[inline(always)]
    pub fn sample_lanes(pixels: &[PixelSampler; LANES], indices: &[u32; LANES]) -> ([Sampler; LANES], [[f32; LANES]; 2]) {
        debug_assert!(pixels.iter().all(|p| p.kind == SamplerKind::Sobol), "sample_lanes draws Sobol positions");
        let mut position = [[0.0; LANES]; 2];
        let reversed = indices.map(u32::reverse_bits);
        let seeds: [(u64, u32); LANES] = std::array::from_fn(|k| pixels[k].position_seeds);
        for k in 0..LANES {
            [position[0][k], position[1][k]] = sobol::sample_2d(reversed[k], seeds[k].0, seeds[k].1);
        }
        // As `sample`: the position was the stream's first draw.
        let streams = std::array::from_fn(|k| Sampler { dimension: 1, ..pixels[k].stream(indices[k], reversed[k]) });
        (streams, position)
    }

    /// Samples per pixel.
    pub fn count(&self) -> u32 {
        self.count
    }
}

impl Sampler {
    /// A stream of sample `index` in pixel `(x, y)` (the pixel position drawn, as a render does).
    pub fn new(seed: u64, x: u32, y: u32, index: u32, count: u32) -> Sampler {
        PixelSampler::new(seed, x, y, count).sample(index).0
    }

    /// The next number of this sample's own stream, uniform in [0, 1) (not stratified).
    #[inline(always)]
    fn uniform(&mut self) -> f32 {
        self.dimension += 1;
        unit_24(dimension_hash(self.key, self.dimension))
    }

    /// The dimension just drawn, counted within its stream.
    #[inline(always)]
    fn stream_dimension(&self) -> u64 {
        self.dimension & (SECOND_STREAM - 1)
    }

    /// A second stream of the same sample, apart from this one's dimensions and with its own
    /// first [`STRATIFIED_DIMENSIONS`] stratified across the pixel's samples: for a second
    /// random walk (bdpt's light subpath), whose numbers would otherwise start wherever the
    /// first walk ended, past the stratified ones. Its numbers are independent of this stream's.
    pub fn second_stream(&self) -> Sampler {
        Sampler { dimension: SECOND_STREAM, ..self.clone() }
    }

    /// The shuffle and scrambles of the Sobol dimension just drawn: a hash of (seed, pixel,
    /// stream, dimension).
    #[inline(always)]
    fn sobol_seed(&self) -> u64 {
        dimension_hash(self.pixel_key, self.dimension)
    }

    /// The order of the pixel's samples over the cells of the dimension just drawn.
    #[inline(always)]
    fn dimension_key(&self) -> u32 {
        // The stream's number enters too, so that the same dimension of two streams takes its
        // cells in unrelated orders (0 for the first stream: its keys are the plain ones).
        let d = self.dimension as u32 ^ ((self.dimension >> 32) as u32).wrapping_mul(0x68e3_1da4);
        let k = (self.pixel_key as u32 ^ d.wrapping_mul(0x9e37_79b9)).wrapping_mul(0x85eb_ca6b);
        k ^ k >> 15
    }

    /// The next uniform number in [0, 1): jittered in this sample's interval of the pixel's
    /// `count` (see the module documentation).
    #[inline(always)]
    pub fn next_1d(&mut self) -> f32 {
        if self.kind == SamplerKind::Sobol && self.stream_dimension() < SOBOL_DIMENSIONS {
            // Inlined: the hash chains of consecutive draws then overlap.
            self.dimension += 1;
            return sobol::sample_1d(self.reversed_sample, self.sobol_seed());
        }
        self.next_1d_strata()
    }

    /// [`Sampler::next_1d`] of the stratified and independent samplers.
    #[inline(never)]
    fn next_1d_strata(&mut self) -> f32 {
        let u = self.uniform();
        if self.kind != SamplerKind::Stratified {
            return u;
        }
        if self.count == 1 || self.stream_dimension() > STRATIFIED_DIMENSIONS {
            return u;
        }
        let cell = shuffle(self.index, self.count, self.dimension_key());
        below_one((cell as f32 + u) * self.inv_count)
    }

    /// The primary sample of the camera sample's wavelengths (spectral mode): stratified over the
    /// pixel's samples like the first dimensions, but drawn from its own hash, apart from the
    /// dimension sequence, so that RGB and spectral renders draw the same numbers for the rest.
    #[inline]
    pub fn wavelength_sample(&self) -> f32 {
        const DOMAIN: u64 = 0x5bd1_e995_7f4a_7c15;
        if self.kind == SamplerKind::Sobol {
            return sobol::sample_1d(self.reversed_sample, mix64(self.pixel_key ^ DOMAIN));
        }
        let bits = mix64(self.key ^ DOMAIN);
        let u = ((bits >> 40) as i32) as f32 * (1.0 / (1u64 << 24) as f32);
        if self.count == 1 {
            return u;
        }
        let k = ((self.pixel_key >> 17) as u32 ^ 0x6c8e_9cf5).wrapping_mul(0x85eb_ca6b);
        let cell = shuffle(self.index, self.count, k ^ k >> 15);
        below_one((cell as f32 + u) * self.inv_count)
    }

    /// The next pair of uniform numbers: jittered in this sample's cell of the pixel's grid.
    #[inline(always)]
    pub fn next_2d(&mut self) -> [f32; 2] {
        if self.kind == SamplerKind::Sobol && self.stream_dimension() < SOBOL_DIMENSIONS {
            self.dimension += 1;
            let seed = self.sobol_seed();
            return sobol::sample_2d(self.reversed_sample, seed, mix64(seed) as u32);
        }
        self.next_2d_strata()
    }

    /// [`Sampler::next_2d`] of the stratified and independent samplers.
    #[inline(never)]
    fn next_2d_strata(&mut self) -> [f32; 2] {
        let u = [self.uniform(), self.uniform()];
        if self.kind != SamplerKind::Stratified {
            return u;
        }
        let cells = self.grid.cells;
        if cells == 1 || self.stream_dimension() > STRATIFIED_DIMENSIONS {
            return u;
        }
        // index < count ≤ cells.
        self.grid.point(shuffle(self.index, cells, self.dimension_key()), u)
    }
}

/// The streams of [`LANES`] samples drawn in lockstep, for the packet path tracer
/// ([`crate::integrator::PathPacket`]): each lane's numbers are those its own [`Sampler`] would
/// draw, bit for bit. Under `sobol` the scrambles and shuffle of a dimension depend on the pixel
/// and the dimension only, so where the lanes are samples of one pixel one hash serves them all
/// (else each lane hashes its own), and the per-sample part (the scrambled point of the lane's
/// index) runs over the lanes at once. The other samplers, and `sobol` past its first
/// dimensions, draw lane by lane.
#[derive(Clone, Debug)]
pub struct SamplerLanes {
    lanes: [Sampler; LANES],
    reversed: [u32; LANES],
    /// The lanes' hashes of (pixel, sample).
    keys: [u64; LANES],
    /// The lanes are samples of one pixel.
    one_pixel: bool,
}

/// Lanes of a packet: eight, an AVX register of floats.
pub const LANES: usize = 8;

/// Whether the CPU has AVX2 (detected once): the lane loops then run in functions compiled
/// for it.
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2() -> bool {
    static AVX2: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVX2.get_or_init(|| is_x86_feature_detected!("avx2"))
}

impl SamplerLanes {
    /// The streams `lanes` (of one render's samples, each having drawn as many numbers).
    pub fn new(lanes: [Sampler; LANES]) -> SamplerLanes {
        debug_assert!(lanes.iter().all(|s| s.dimension == lanes[0].dimension && s.kind == lanes[0].kind));
        let one_pixel = lanes.iter().all(|s| s.pixel_key == lanes[0].pixel_key);
        SamplerLanes { reversed: std::array::from_fn(|i| lanes[i].reversed_sample), keys: std::array::from_fn(|i| lanes[i].key), lanes, one_pixel }
    }

    /// [`Sampler::uniform`] of every lane (the lanes' dimensions are equal), in one loop over
    /// the lanes that vectorises.
    #[inline(always)]
    fn independent(&mut self) -> [f32; LANES] {
        self.lanes.iter_mut().for_each(|s| s.dimension += 1);
        let d = self.lanes[0].dimension;
        let mut u = [0.0; LANES];
        for (u, &key) in u.iter_mut().zip(&self.keys) {
            *u = unit_24(dimension_hash(key, d));
        }
        u
    }

    /// The Sobol hash of the dimension just drawn, of each lane.
    #[inline(always)]
    fn sobol_seeds(&self) -> [u64; LANES] {
        if self.one_pixel {
            [self.lanes[0].sobol_seed(); LANES]
        } else {
            std::array::from_fn(|i| self.lanes[i].sobol_seed())
        }
    }

    /// Whether the next draw is one of the shared-hash Sobol dimensions.
    #[inline(always)]
    fn sobol_now(&self) -> bool {
        let first = &self.lanes[0];
        first.kind == SamplerKind::Sobol && first.stream_dimension() < SOBOL_DIMENSIONS
    }

    /// [`Sampler::next_1d`] of every lane; a lane not `alive` gets 0 where drawing costs.
    #[inline(always)]
    pub fn next_1d(&mut self, alive: &[bool; LANES]) -> [f32; LANES] {
        if self.sobol_now() {
            self.lanes.iter_mut().for_each(|s| s.dimension += 1);
            let seeds = self.sobol_seeds();
            let mut u = [0.0; LANES];
            for ((u, &r), &seed) in u.iter_mut().zip(&self.reversed).zip(&seeds) {
                *u = sobol::sample_1d(r, seed);
            }
            return u;
        }
        if self.lanes[0].kind != SamplerKind::Stratified {
            return self.independent();
        }
        let mut u = [0.0; LANES];
        for ((u, s), &live) in u.iter_mut().zip(&mut self.lanes).zip(alive) {
            if live {
                *u = s.next_1d_strata();
            } else {
                s.dimension += 1;
            }
        }
        u
    }

    /// [`Sampler::next_2d`] of every lane, as the lanes' first and second numbers; a lane not
    /// `alive` gets 0 where drawing costs.
    #[inline(always)]
    pub fn next_2d(&mut self, alive: &[bool; LANES]) -> [[f32; LANES]; 2] {
        if self.sobol_now() {
            self.lanes.iter_mut().for_each(|s| s.dimension += 1);
            let seeds = self.sobol_seeds();
            let seeds_y: [u32; LANES] = if self.one_pixel { [mix64(seeds[0]) as u32; LANES] } else { std::array::from_fn(|i| mix64(seeds[i]) as u32) };
            let (mut x, mut y) = ([0.0; LANES], [0.0; LANES]);
            for i in 0..LANES {
                [x[i], y[i]] = sobol::sample_2d(self.reversed[i], seeds[i], seeds_y[i]);
            }
            return [x, y];
        }
        if self.lanes[0].kind != SamplerKind::Stratified {
            return [self.independent(), self.independent()];
        }
        let mut u = [[0.0; LANES]; 2];
        for (i, s) in self.lanes.iter_mut().enumerate() {
            if alive[i] {
                [u[0][i], u[1][i]] = s.next_2d_strata();
            } else {
                s.dimension += 2;
            }
        }
        u
    }
}

/// `n` 2D samples stratified over the unit square: a ⌈√n⌉-wide grid whose cells are drawn
/// without replacement in a random order, each jittered. Unbiased for any `n`.
#[derive(Clone, Copy, Debug)]
pub struct Strata {
    grid: Grid,
    key: u32,
}

impl Strata {
    /// Sample `k` (< n) of the set, drawing its jitter from `sampler`.
    #[inline]
    pub fn get(&self, k: u32, sampler: &mut Sampler) -> [f32; 2] {
        let cells = self.grid.cells;
        self.grid.jitter(permute(k % cells, cells, self.key), sampler)
    }
}

impl Sampler {
    /// A set of `n` stratified 2D samples (one dimension of this stream picks the cell order).
    pub fn strata(&mut self, n: u32) -> Strata {
        let key = (self.next_1d() * (1u64 << 24) as f32) as u32;
        Strata { grid: Grid::new(n.max(1)), key: mix64(key as u64 ^ self.key) as u32 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutation_is_a_bijection() {
        // Keys near 2³² too: the final rotation must not wrap there (n = 7 and 100 do not
        // divide 2³²).
        for key in [12345u32, u32::MAX, u32::MAX - 3, 0x8000_0000] {
            for n in [1u32, 2, 7, 16, 100] {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let j = permute(i, n, key) as usize;
                    assert!(!seen[j], "n {n}, key {key:#x}: {j} twice");
                    seen[j] = true;
                }
            }
        }
    }

    #[test]
    fn shuffle_is_a_bijection() {
        for n in [1u32, 2, 3, 7, 16, 64, 100, 1000, 1024] {
            for key in [0u32, 1, 0xdead_beef, u32::MAX] {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let j = shuffle(i, n, key) as usize;
                    assert!(!seen[j], "n {n}, key {key}: {i} -> {j} twice");
                    seen[j] = true;
                }
            }
        }
    }

    #[test]
    fn strata_are_each_hit_once() {
        // 16 samples on a 4×4 grid: every stratum exactly once.
        let mut hits = [0; 16];
        let pixel = PixelSampler::new(7, 3, 5, 16);
        for i in 0..16 {
            let [x, y] = pixel.sample(i).1;
            hits[(y * 4.0) as usize * 4 + (x * 4.0) as usize] += 1;
        }
        assert!(hits.iter().all(|&h| h == 1), "{hits:?}");
    }

    #[test]
    fn strata_cover_distinct_cells() {
        // 9 light samples on a 3×3 grid: every cell once, whatever the draw.
        let mut s = Sampler::new(4, 1, 1, 0, 1);
        let strata = s.strata(9);
        let mut hits = [0; 9];
        for k in 0..9 {
            let [x, y] = strata.get(k, &mut s);
            hits[(y * 3.0) as usize * 3 + (x * 3.0) as usize] += 1;
        }
        assert!(hits.iter().all(|&h| h == 1), "{hits:?}");
    }

    /// Past the pixel position, the k-th pair and the k-th single number of a pixel's 16
    /// samples take the 16 cells of a 4×4 grid and the 16 intervals of [0, 1), each once.
    #[test]
    fn later_dimensions_are_stratified_across_a_pixels_samples() {
        let pixel = PixelSampler::new(3, 10, 20, 16);
        let mut cells = [[0; 16]; 3];
        let mut intervals = [[0; 16]; 3];
        for i in 0..16 {
            let mut s = pixel.sample(i).0;
            for k in 0..3 {
                let u = s.next_1d();
                intervals[k][(u * 16.0) as usize] += 1;
                let [x, y] = s.next_2d();
                cells[k][(y * 4.0) as usize * 4 + (x * 4.0) as usize] += 1;
            }
        }
        assert!(cells.iter().chain(&intervals).all(|c| c.iter().all(|&h| h == 1)), "{cells:?} {intervals:?}");
    }

    /// A second stream is stratified on its own (its first numbers cover their intervals and
    /// cells across a pixel's samples, as the first stream's do) ...
    #[test]
    fn a_second_stream_is_stratified_on_its_own() {
        let pixel = PixelSampler::new(3, 10, 20, 16);
        let (mut intervals, mut cells) = ([0; 16], [0; 16]);
        for i in 0..16 {
            let mut s = pixel.sample(i).0.second_stream();
            intervals[(s.next_1d() * 16.0) as usize] += 1;
            let [x, y] = s.next_2d();
            cells[(y * 4.0) as usize * 4 + (x * 4.0) as usize] += 1;
        }
        assert!(intervals.iter().chain(&cells).all(|&h| h == 1), "{intervals:?} {cells:?}");
    }

    /// ... and independent of the first: the same dimension of both streams takes its cells in
    /// unrelated orders. Over 32 768 pixels, sample 5 of 16 puts (the interval of its first
    /// number in the first stream, that in the second) uniformly on 16×16 bins (the same order
    /// would put every sample on the diagonal). Chi-square with 255 degrees of freedom: the
    /// 99.9% quantile is 330.5 (fixed seeds: deterministic).
    #[test]
    fn a_second_stream_is_independent_of_the_first() {
        let n = 32_768;
        let mut h = [0u32; 256];
        for p in 0..n {
            let mut first = PixelSampler::new(9, p % 256, p / 256, 16).sample(5).0;
            let mut second = first.second_stream();
            h[(first.next_1d() * 16.0) as usize * 16 + (second.next_1d() * 16.0) as usize] += 1;
        }
        let expected = n as f64 / 256.0;
        let chi2: f64 = h.iter().map(|&c| (c as f64 - expected).powi(2) / expected).sum();
        assert!(chi2 < 330.5, "chi-square {chi2} over 255 degrees of freedom");
    }

    /// Each sample's numbers are uniform and the dimensions independent (what keeps the
    /// estimate unbiased): over 32 768 pixels, sample 5 of 16 puts (its first single number,
    /// its first pair's x) and (its second pair) uniformly on 8×8 bins. Chi-square with 63
    /// degrees of freedom: the 99.9% quantile is 103.4, so a correct sampler fails with
    /// probability 10⁻³ per histogram (the seeds are fixed: the test is deterministic).
    #[test]
    fn stratified_numbers_are_uniform_and_independent() {
        let n = 32_768;
        let (mut a, mut b) = ([0u32; 64], [0u32; 64]);
        for p in 0..n {
            let mut s = PixelSampler::new(9, p % 256, p / 256, 16).sample(5).0;
            let u = s.next_1d();
            let [x, _] = s.next_2d();
            let [x2, y2] = s.next_2d();
            a[(u * 8.0) as usize * 8 + (x * 8.0) as usize] += 1;
            b[(y2 * 8.0) as usize * 8 + (x2 * 8.0) as usize] += 1;
        }
        let expected = n as f64 / 64.0;
        for h in [a, b] {
            let chi2: f64 = h.iter().map(|&c| (c as f64 - expected).powi(2) / expected).sum();
            assert!(chi2 < 103.4, "chi-square {chi2} over 63 degrees of freedom");
        }
    }

    /// The `sobol` sampler: a pixel's 2^k samples put their positions, and each of the first
    /// pairs of numbers, one in every elementary interval of area 2^-k (2^a × 2^(k−a) cells for
    /// every a), and each of the first single numbers one in each of 2^k intervals; so do the
    /// first 2^j samples of a 2^k-sample pixel (any power-of-two prefix), and the second stream.
    #[test]
    fn sobol_pixel_samples_are_nets() {
        fn is_net(points: &[[f32; 2]]) -> bool {
            let k = points.len().trailing_zeros();
            (0..=k).all(|a| {
                let (nx, ny) = (1usize << a, 1usize << (k - a));
                let mut cells = vec![0u8; nx * ny];
                points.iter().for_each(|p| cells[(p[1] * ny as f32) as usize * nx + (p[0] * nx as f32) as usize] += 1);
                cells.iter().all(|&c| c == 1)
            })
        }
        for (k, prefix) in [(0u32, 0u32), (2, 2), (4, 4), (6, 3), (8, 8), (10, 5)] {
            let (spp, n) = (1u32 << k, 1u32 << prefix);
            for (x, y) in [(0u32, 0u32), (17, 3), (255, 1023)] {
                let pixel = PixelSampler::with(SamplerKind::Sobol, 42, x, y, spp);
                // [position, pair 1, pair 2, second stream's pair 1], singles 1..3.
                let mut pairs = vec![Vec::new(); 4];
                let mut singles = vec![vec![0u32; n as usize]; 3];
                for i in 0..n {
                    let (mut s, position) = pixel.sample(i);
                    let mut second = s.second_stream();
                    pairs[0].push(position);
                    for d in 0..2 {
                        singles[d][(s.next_1d() * n as f32) as usize] += 1;
                        pairs[d + 1].push(s.next_2d());
                    }
                    singles[2][(second.next_1d() * n as f32) as usize] += 1;
                    pairs[3].push(second.next_2d());
                }
                assert!(pairs.iter().all(|p| is_net(p)), "{spp} spp, first {n}, pixel ({x}, {y})");
                assert!(singles.iter().all(|h| h.iter().all(|&c| c == 1)), "{spp} spp, first {n}, pixel ({x}, {y})");
            }
        }
    }

    /// Chi-square over 32 768 pixels (sample 5 of 16 in each) on 8×8 bins, 63 degrees of
    /// freedom, 99.9 % quantile 103.4 (so a correct sampler fails one histogram in a thousand;
    /// the seeds are fixed, the test deterministic), for `kind`: (the first single number, the
    /// first pair's x), the second pair, (the pixel position's x, the third single number), and
    /// the same single number of the first and second streams — each number uniform, different
    /// dimensions and streams independent.
    fn chi_square_uniform_and_independent(kind: SamplerKind) {
        let n = 32_768u32;
        let mut h = [[0u32; 64]; 4];
        let bin = |u: f32, v: f32| (u * 8.0) as usize * 8 + (v * 8.0) as usize;
        for p in 0..n {
            let (mut s, position) = PixelSampler::with(kind, 9, p % 256, p / 256, 16).sample(5);
            let mut second = s.second_stream();
            let u = s.next_1d();
            let [x, _] = s.next_2d();
            let [x2, y2] = s.next_2d();
            let u3 = s.next_1d();
            h[0][bin(u, x)] += 1;
            h[1][bin(y2, x2)] += 1;
            h[2][bin(position[0], u3)] += 1;
            h[3][bin(u, second.next_1d())] += 1;
        }
        let expected = n as f64 / 64.0;
        for (i, h) in h.iter().enumerate() {
            let chi2: f64 = h.iter().map(|&c| (c as f64 - expected).powi(2) / expected).sum();
            assert!(chi2 < 103.4, "{kind:?}, histogram {i}: chi-square {chi2} over 63 degrees of freedom");
        }
    }

    #[test]
    fn sobol_numbers_are_uniform_and_independent() {
        chi_square_uniform_and_independent(SamplerKind::Sobol);
        chi_square_uniform_and_independent(SamplerKind::Independent);
    }

    /// Past the Sobol dimensions (and for indices past spp) the numbers stay uniform: chi-square
    /// of the 14th number of sample 20 of 16 over 16 bins (15 degrees of freedom: 99.9 %
    /// quantile 37.7).
    #[test]
    fn deep_sobol_numbers_and_extra_indices_are_uniform() {
        let n = 32_768u32;
        let mut h = [0u32; 16];
        for p in 0..n {
            let mut s = PixelSampler::with(SamplerKind::Sobol, 3, p % 256, p / 256, 16).sample(20).0;
            for _ in 0..13 {
                s.next_1d();
            }
            h[(s.next_1d() * 16.0) as usize] += 1;
        }
        let expected = n as f64 / 16.0;
        let chi2: f64 = h.iter().map(|&c| (c as f64 - expected).powi(2) / expected).sum();
        assert!(chi2 < 37.7, "chi-square {chi2} over 15 degrees of freedom");
    }

    #[test]
    fn uniform_numbers_have_the_right_mean() {
        // Mean of 100k U(0,1): standard error 0.00091; 5σ bound.
        let mut s = Sampler::new(1, 0, 0, 0, 1);
        let n = 100_000;
        let mean: f64 = (0..n).map(|_| s.next_1d() as f64).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 5.0 * (1.0f64 / 12.0 / n as f64).sqrt());
        assert_eq!(Sampler::new(1, 2, 3, 4, 8).next_1d(), Sampler::new(1, 2, 3, 4, 8).next_1d());
    }
}

