//! Owen-scrambled, shuffled Sobol points in one and two dimensions (Burley 2020, "Practical
//! Hash-based Owen Scrambling"), the building block of the `sobol` sampler.
//!
//! The first two dimensions of the Sobol sequence form a (0, 2)-sequence in base 2: every
//! aligned block of 2^k consecutive points, from index m·2^k, is a (0, k, 2)-net — each
//! elementary interval of area 2^-k (2^a × 2^b equal cells, a + b = k) holds exactly one
//! point. Owen scrambling (a random permutation of each level of the binary subdivision,
//! chosen by hashing the digits above) keeps that property and makes every point uniform on
//! its own, so estimates stay unbiased; the same nested scramble applied to the *index*
//! shuffles the order of the points, so that different dimension pairs of one sample are
//! independent (padding) while any prefix of 2^k indices still maps to an aligned block, a
//! net. A one-dimensional number is the same construction on the first dimension (van der
//! Corput): 2^k consecutive samples take each of 2^k equal intervals once.
//!
//! Dimension 0 of Sobol is the bit reversal of the index; dimension 1 multiplies the index by
//! the Pascal matrix mod 2, here by four 256-entry tables (the map is linear over GF(2)).

/// Sobol dimension 1 of index `i`, bit by bit: column k of its generator matrix is row k of
/// Pascal's triangle mod 2, read from the most significant bit.
const fn sobol1_slow(mut i: u32) -> u32 {
    let (mut r, mut v) = (0u32, 1u32 << 31);
    while i != 0 {
        if i & 1 != 0 {
            r ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    r
}

/// `SOBOL1[b][x]` = Sobol dimension 1 of `x << 8b`, bit-reversed (the scramble works on
/// reversed values).
static SOBOL1: [[u32; 256]; 4] = {
    let mut t = [[0u32; 256]; 4];
    let mut b = 0;
    while b < 4 {
        let mut x = 0;
        while x < 256 {
            t[b][x] = sobol1_slow((x as u32) << (8 * b)).reverse_bits();
            x += 1;
        }
        b += 1;
    }
    t
};

/// Sobol dimension 1 of index `i`, bit-reversed (four table lookups).
#[inline(always)]
fn sobol1_reversed(i: u32) -> u32 {
    SOBOL1[0][(i & 255) as usize] ^ SOBOL1[1][((i >> 8) & 255) as usize] ^ SOBOL1[2][((i >> 16) & 255) as usize] ^ SOBOL1[3][(i >> 24) as usize]
}

/// A hashed permutation of the 32-bit integers in which bit k of the result depends only on
/// bits 0..=k of the input (Laine and Karras 2011, with the constants of Vegdahl's improved
/// hash): applied to bit-reversed values it is a nested uniform (Owen) scramble.
#[inline(always)]
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x
}

/// Owen scramble of a 32-bit fixed-point number in [0, 1) (the most significant bit first).
#[inline(always)]
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    laine_karras(x.reverse_bits(), seed).reverse_bits()
}

/// A 32-bit fixed-point number in [0, 1) as an `f32` below 1 (its top 24 bits).
#[inline(always)]
pub fn to_unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// The index of point `reversed_index.reverse_bits()` after the shuffle chosen by `seed`: a
/// nested uniform scramble of the index (taking the index bit-reversed, which the caller
/// computes once for all of a sample's dimensions, saves a reversal per number).
#[inline(always)]
fn shuffle(reversed_index: u32, seed: u32) -> u32 {
    laine_karras(reversed_index, seed).reverse_bits()
}

/// Point `index` of a one-dimensional shuffled, scrambled Sobol sequence (van der Corput),
/// chosen by `seed` (its low half shuffles, its high half scrambles); `reversed_index` is
/// `index.reverse_bits()`.
#[inline(always)]
pub fn sample_1d(reversed_index: u32, seed: u64) -> f32 {
    let j = shuffle(reversed_index, seed as u32);
    // Dimension 0 is j bit-reversed, and the scramble takes it reversed again: j itself.
    to_unit(laine_karras(j, (seed >> 32) as u32).reverse_bits())
}

/// Point `index` of a two-dimensional shuffled, scrambled Sobol sequence chosen by `seed`
/// and `seed_y` (the shuffle and the x scramble from `seed`, the y scramble from `seed_y`);
/// `reversed_index` is `index.reverse_bits()`.
#[inline(always)]
pub fn sample_2d(reversed_index: u32, seed: u64, seed_y: u32) -> [f32; 2] {
    let j = shuffle(reversed_index, seed as u32);
    let x = laine_karras(j, (seed >> 32) as u32).reverse_bits();
    let y = laine_karras(sobol1_reversed(j), seed_y).reverse_bits();
    [to_unit(x), to_unit(y)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tables_agree_with_the_matrix() {
        let mut x = 0x1234_5678u32;
        for _ in 0..10_000 {
            x = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
            assert_eq!(sobol1_reversed(x).reverse_bits(), sobol1_slow(x));
        }
        // The first points of dimension 1: 0, 1/2, 3/4, 1/4, 5/8, 1/8, 3/8, 7/8.
        let first: Vec<f64> = (0..8).map(|i| sobol1_slow(i) as f64 / 4294967296.0).collect();
        assert_eq!(first, [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875]);
    }

    /// Owen scrambling is a bijection that keeps the binary tree: numbers sharing their k
    /// leading bits still share k leading bits.
    #[test]
    fn scrambling_keeps_prefixes() {
        for seed in [0u32, 1, 0xdead_beef] {
            let mut seen = std::collections::HashSet::new();
            for i in 0..4096u32 {
                assert!(seen.insert(owen_scramble(i << 20, seed)));
                // i << 20 and (i << 20) | 0xfffff share their 12 leading bits.
                assert_eq!(owen_scramble(i << 20, seed) >> 20, owen_scramble((i << 20) | 0xf_ffff, seed) >> 20);
            }
        }
    }

    /// 2^k consecutive points from an index m·2^k, shuffled and scrambled, form a (0, k, 2)-net:
    /// each of the 2^a × 2^b cells, a + b = k, holds exactly one.
    #[test]
    fn aligned_blocks_are_nets() {
        for (seed, seed_y) in [(0u64, 0u32), (0x0123_4567_89ab_cdef, 0x5555_aaaa), (u64::MAX, 7)] {
            for k in 0..=10u32 {
                let n = 1u32 << k;
                for m in [0u32, 1, 5] {
                    let points: Vec<[f32; 2]> = (m * n..(m + 1) * n).map(|i| sample_2d(i.reverse_bits(), seed, seed_y)).collect();
                    for a in 0..=k {
                        let (nx, ny) = (1usize << a, 1usize << (k - a));
                        let mut cells = vec![0u8; nx * ny];
                        for p in &points {
                            cells[(p[1] * ny as f32) as usize * nx + (p[0] * nx as f32) as usize] += 1;
                        }
                        assert!(cells.iter().all(|&c| c == 1), "k {k}, block {m}, {nx}×{ny} cells");
                    }
                    let mut intervals = vec![0u8; n as usize];
                    for i in m * n..(m + 1) * n {
                        intervals[(sample_1d(i.reverse_bits(), seed) * n as f32) as usize] += 1;
                    }
                    assert!(intervals.iter().all(|&c| c == 1), "1D, k {k}, block {m}");
                }
            }
        }
    }
}
