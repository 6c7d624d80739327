//! The deterministic sampler: every random number is a hash of (seed, pixel, sample index,
//! dimension), so an image never depends on which thread rendered which tile.
//!
//! Pixel positions are stratified (jittered) over a ⌈√spp⌉-wide grid whose cells are visited in
//! a per-pixel random permutation; every other dimension is an independent uniform number.

/// `x` clamped below 1 (a jittered cell coordinate that rounded up to 1), as one comparison.
#[inline(always)]
fn below_one(x: f32) -> f32 {
    const LAST: f32 = 1.0 - f32::EPSILON / 2.0;
    if x < LAST { x } else { LAST }
}

/// A counter-based random stream for one (pixel, sample) pair.
#[derive(Clone, Debug)]
pub struct Sampler {
    key: u64,
    dimension: u64,
}

/// SplitMix64's finaliser: a bijective 64-bit mixer with full avalanche.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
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
    (i + p) % n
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
        let [jx, jy] = sampler.next_2d();
        let (row, column) = (cell / self.nx, cell % self.nx);
        let fx = (column as f32 + jx) * self.inv_nx;
        let fy = (row as f32 + jy) * self.inv_ny;
        [below_one(fx), below_one(fy)]
    }
}

/// The samples of one pixel: the per-pixel hash and the stratification grid, computed once.
#[derive(Clone, Copy, Debug)]
pub struct PixelSampler {
    pixel_key: u64,
    grid: Grid,
    offset: u32,
    count: u32,
}

impl PixelSampler {
    /// The `count` samples of pixel `(x, y)` of a render with `seed`.
    pub fn new(seed: u64, x: u32, y: u32, count: u32) -> PixelSampler {
        let count = count.max(1);
        let pixel_key = mix64(mix64(seed ^ 0x9e37_79b9_7f4a_7c15) ^ (((y as u64) << 32) | x as u64));
        let grid = Grid::new(count);
        PixelSampler { pixel_key, grid, offset: ((pixel_key >> 32) % grid.cells as u64) as u32, count }
    }

    /// The stream of sample `index`, and its position within the pixel in [0,1)²: jittered in
    /// cell (index + offset) mod cells of a ⌈√spp⌉-wide grid, with a per-pixel random offset.
    /// Each sample's cell is uniform (unbiased for any spp) and a pixel's samples occupy
    /// distinct cells (stratified).
    #[inline]
    pub fn sample(&self, index: u32) -> (Sampler, [f32; 2]) {
        let key = mix64(self.pixel_key ^ (index as u64).wrapping_mul(0xd1b5_4a32_d192_ed03));
        let mut sampler = Sampler { key, dimension: 0 };
        let cells = self.grid.cells;
        let mut cell = index % cells + self.offset;
        if cell >= cells {
            cell -= cells;
        }
        let position = self.grid.jitter(cell, &mut sampler);
        (sampler, position)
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

    /// The next uniform number in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        self.dimension += 1;
        let bits = mix64(self.key ^ self.dimension.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        ((bits >> 40) as i32) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// The next pair of uniform numbers.
    #[inline]
    pub fn next_2d(&mut self) -> [f32; 2] {
        [self.next_1d(), self.next_1d()]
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
        for n in [1u32, 2, 7, 16, 100] {
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let j = permute(i, n, 12345) as usize;
                assert!(!seen[j]);
                seen[j] = true;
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
