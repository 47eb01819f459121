//! Per-pixel noise for the AO kernels: a blue-noise mask generated here by
//! void-and-cluster, interleaved gradient noise, and Hilbert-curve R2.
//!
//! Everything is pure CPU and deterministic, so the textures the crate uploads
//! are reproducible from a seed rather than being a blob of unknown origin, and
//! the analytic noises have exact CPU twins for the reference implementations.

/// Standard deviation of the void-and-cluster energy filter, in pixels.
/// Ulichney's 1.5 balances locality (small sigma) against isotropy.
const SIGMA: f64 = 1.5;

/// The energy kernel is dropped where it falls below this fraction of its peak:
/// the tail changes no cluster/void decision and would only slow the updates.
const KERNEL_CUTOFF: f64 = 1e-4;

/// Smallest mask edge [`BlueNoise::generate`] produces.
const MIN_SIZE: u32 = 4;
/// Largest mask edge [`BlueNoise::generate`] produces.
const MAX_SIZE: u32 = 128;

/// Largest grid edge [`hilbert_index`] accepts, so every index fits a `u32`.
const MAX_HILBERT_SIZE: u32 = 1 << 16;

/// A tileable blue-noise rank mask made by void-and-cluster (Ulichney 1993):
/// `size`×`size` values, each rank 0..size²-1 appearing once, normalised to [0, 1).
///
/// `values` is row-major (`values[y * size + x]`) and holds `rank / size²`,
/// which is exact in `f32` for every supported size.
#[derive(Debug, Clone, PartialEq)]
pub struct BlueNoise {
    /// Edge length in texels, a power of two in 4..=128.
    pub size: u32,
    /// `size * size` ranks divided by `size²`, row-major.
    pub values: Vec<f32>,
}

impl BlueNoise {
    /// Deterministic for a given (size, seed).
    ///
    /// `size` is rounded up to the next power of two, then clamped to 4..=128
    /// (so 0..=4 gives 4, 5 gives 8, anything above 128 gives 128); the
    /// resulting edge is stored in [`BlueNoise::size`]. Powers of two keep the
    /// toroidal wrap a mask and let shaders tile with `& (size - 1)`; the upper
    /// bound keeps the O(size⁴) ranking under a second (64×64 takes ~30 ms in
    /// release).
    pub fn generate(size: u32, seed: u64) -> BlueNoise {
        let size = size.clamp(1, MAX_SIZE).next_power_of_two().max(MIN_SIZE);
        let n = size as usize;
        let count = n * n;
        let kernel = toroidal_kernel(n);
        let mut rng = SplitMix64::new(seed);

        // Prototype binary pattern: ~10% minority pixels, a density at which the
        // relaxation below converges quickly to a well-spread pattern.
        let initial = (count / 10).max(1);
        let mut order: Vec<usize> = (0..count).collect();
        for i in 0..initial {
            let j = i + rng.below(count - i);
            order.swap(i, j);
        }
        let mut proto = Field::new(n, &kernel);
        for &p in &order[..initial] {
            proto.toggle(p);
        }
        proto.relax();

        let mut rank = vec![0u32; count];

        // Phase 1: peeling the tightest clusters off the prototype ranks its
        // points so that every prefix of them is itself well spread.
        let mut phase1 = proto.clone();
        for r in (0..initial).rev() {
            let c = phase1.tightest_cluster();
            phase1.toggle(c);
            rank[c] = r as u32;
        }

        // Phases 2 and 3: fill the largest void until every pixel is ranked.
        // Phase 3 is specified as "tightest cluster of the zeros on the
        // inverted pattern"; with a toroidal kernel the zeros' energy is the
        // constant kernel sum minus the ones' energy, so that pick is exactly
        // the ones' largest void and one loop serves both phases.
        let mut field = proto;
        for r in initial..count {
            let v = field.largest_void();
            field.toggle(v);
            rank[v] = r as u32;
        }

        let scale = 1.0 / count as f32;
        BlueNoise {
            size,
            values: rank.iter().map(|&r| r as f32 * scale).collect(),
        }
    }

    /// Quantised to u8 (value*256 floored, max 255) for an R8/RG8 texture.
    ///
    /// With `size` ≥ 16 every byte value occurs equally often, so the texture
    /// stays a uniform distribution after quantisation.
    pub fn to_u8(&self) -> Vec<u8> {
        self.values.iter().map(|&v| quantise(v)).collect()
    }
}

/// Two independent masks interleaved as RG8 texels (seeds seed and seed+1), for two random numbers per pixel.
///
/// `size` is normalised as in [`BlueNoise::generate`]; the result holds
/// `2 * size²` bytes, R then G per texel, row-major. `seed + 1` wraps at
/// `u64::MAX`.
pub fn blue_noise_rg8(size: u32, seed: u64) -> Vec<u8> {
    let r = BlueNoise::generate(size, seed);
    let g = BlueNoise::generate(size, seed.wrapping_add(1));
    r.values
        .iter()
        .zip(&g.values)
        .flat_map(|(&a, &b)| [quantise(a), quantise(b)])
        .collect()
}

/// Interleaved gradient noise (Jimenez 2014) at pixel (x, y), in [0, 1): fract(52.9829189 * fract(0.06711056*x + 0.00583715*y)), evaluated in f32 exactly as GLSL does (note for the GLSL twin: same constants, same order of operations).
///
/// `fract(t)` is `t - floor(t)` as in GLSL. The two products and the sum are
/// separately rounded (Rust never fuses them); a GLSL compiler may contract
/// them into an FMA, so the twin should mark the expression `precise` where
/// bit-exact agreement matters. The result is in [0, 1) for `x, y ≥ 0`
/// (pixel coordinates or pixel centres); for negative inputs the inner `fract`
/// can round up to 1.0 in `f32`, as it does on the GPU.
// Jimenez's constant is kept digit for digit as the GLSL twin spells it; both
// compilers round it to the same f32 (52.982918).
#[allow(clippy::excessive_precision)]
pub fn interleaved_gradient_noise(x: f32, y: f32) -> f32 {
    let inner = 0.067_110_56_f32 * x + 0.005_837_15_f32 * y;
    fract(52.982_918_9_f32 * fract(inner))
}

/// The R2 low-discrepancy sequence (Roberts 2018) point n, in [0,1)^2, used to offset noise per frame.
///
/// Defined with Roberts' 0.5 offset, `r2(n) = fract(0.5 + n·(1/g, 1/g²))`
/// with `g` the plastic number, so `r2(0) == [0.5, 0.5]`. It is evaluated in
/// 0.32 fixed point with wrapping `u32` arithmetic, which keeps full precision
/// for every `n` (an `f32` product loses the fraction past n ≈ 2²⁴) and is
/// reproduced bit-exactly in GLSL by
/// `vec2((uvec2(2147483648u) + n * uvec2(3242174889u, 2447445414u)) >> 8u) / 16777216.0`.
/// Only the top 24 bits are converted, so the float is exact and below 1.
pub fn r2(n: u32) -> [f32; 2] {
    // round(2³² / g) and round(2³² / g²), g = 1.324717957244746...
    const A1: u32 = 3_242_174_889;
    const A2: u32 = 2_447_445_414;
    const HALF: u32 = 1 << 31;
    let unit = |a: u32| (HALF.wrapping_add(n.wrapping_mul(a)) >> 8) as f32 / (1u32 << 24) as f32;
    [unit(A1), unit(A2)]
}

/// Hilbert-curve index of (x, y) in a size×size grid (size a power of two), for Hilbert–R2 noise: r2(hilbert_index(x,y,size)) gives a per-pixel blue-ish value.
///
/// `size` is rounded up to a power of two and clamped to 1..=65536 so the
/// index fits a `u32`; `x` and `y` wrap modulo `size`, so the pattern tiles.
/// The curve starts at (0, 0) and ends at (size - 1, 0); consecutive indices
/// are 4-neighbours, which is what makes the R2 values of nearby pixels differ
/// by well-spread amounts.
pub fn hilbert_index(x: u32, y: u32, size: u32) -> u32 {
    let n = size.clamp(1, MAX_HILBERT_SIZE).next_power_of_two();
    let (mut x, mut y) = (x & (n - 1), y & (n - 1));
    // Every step adds a non-negative amount and the total is below n², so the
    // 65536 cap is exactly what keeps the sum from overflowing.
    let mut d = 0u32;
    let mut s = n / 2;
    while s > 0 {
        let rx = u32::from(x & s != 0);
        let ry = u32::from(y & s != 0);
        d += s * s * ((3 * rx) ^ ry);
        // Rotate the quadrant so the sub-curve enters and leaves where its
        // neighbours expect; bits above `s` are never read again.
        if ry == 0 {
            if rx == 1 {
                x = n - 1 - x;
                y = n - 1 - y;
            }
            std::mem::swap(&mut x, &mut y);
        }
        s /= 2;
    }
    d
}

/// GLSL `fract`: `t - floor(t)`.
fn fract(t: f32) -> f32 {
    t - t.floor()
}

/// value·256 floored, capped at 255 so 1.0 cannot wrap to 0.
fn quantise(v: f32) -> u8 {
    (v * 256.0).floor().clamp(0.0, 255.0) as u8
}

/// One non-zero tap of the energy kernel: offset (already wrapped into
/// 0..size) and weight.
#[derive(Debug, Clone, Copy)]
struct Tap {
    dx: usize,
    dy: usize,
    weight: f64,
}

/// The truncated Gaussian folded onto the size×size torus. Folding (summing
/// offsets that wrap onto the same texel) keeps small masks exact: on a 4×4
/// or 8×8 torus the kernel would otherwise count a point's own images wrongly.
fn toroidal_kernel(n: usize) -> Vec<Tap> {
    let two_sigma2 = 2.0 * SIGMA * SIGMA;
    let r2_max = -two_sigma2 * KERNEL_CUTOFF.ln();
    let reach = r2_max.sqrt() as i64;
    let mut folded = vec![0.0f64; n * n];
    for oy in -reach..=reach {
        for ox in -reach..=reach {
            let d2 = (ox * ox + oy * oy) as f64;
            if d2 > r2_max {
                continue;
            }
            let dx = ox.rem_euclid(n as i64) as usize;
            let dy = oy.rem_euclid(n as i64) as usize;
            folded[dy * n + dx] += (-d2 / two_sigma2).exp();
        }
    }
    folded
        .iter()
        .enumerate()
        .filter(|(_, &w)| w > 0.0)
        .map(|(i, &weight)| Tap {
            dx: i % n,
            dy: i / n,
            weight,
        })
        .collect()
}

/// A binary pattern and its energy field (the pattern convolved with the
/// kernel), kept in step incrementally: each toggle costs one kernel's worth of
/// adds instead of a full re-convolution, which is what keeps 64×64 fast.
#[derive(Debug, Clone)]
struct Field<'k> {
    n: usize,
    kernel: &'k [Tap],
    set: Vec<bool>,
    energy: Vec<f64>,
    ones: usize,
}

impl<'k> Field<'k> {
    fn new(n: usize, kernel: &'k [Tap]) -> Self {
        Self {
            n,
            kernel,
            set: vec![false; n * n],
            energy: vec![0.0; n * n],
            ones: 0,
        }
    }

    fn toggle(&mut self, p: usize) {
        let on = !self.set[p];
        self.set[p] = on;
        let sign = if on { 1.0 } else { -1.0 };
        if on {
            self.ones += 1;
        } else {
            self.ones -= 1;
        }
        let mask = self.n - 1;
        let (px, py) = (p % self.n, p / self.n);
        // The kernel is symmetric, so adding at +offset equals the filter's
        // contribution of `p` at every texel.
        for t in self.kernel {
            let q = ((py + t.dy) & mask) * self.n + ((px + t.dx) & mask);
            self.energy[q] += sign * t.weight;
        }
    }

    /// The set pixel with the highest energy (first in scan order on ties, so
    /// the result only depends on the seed).
    fn tightest_cluster(&self) -> usize {
        self.extreme(true, |e, best| e > best)
    }

    /// The unset pixel with the lowest energy.
    fn largest_void(&self) -> usize {
        self.extreme(false, |e, best| e < best)
    }

    fn extreme(&self, among: bool, better: impl Fn(f64, f64) -> bool) -> usize {
        let mut best = None::<(usize, f64)>;
        for (i, (&s, &e)) in self.set.iter().zip(&self.energy).enumerate() {
            if s == among && best.is_none_or(|(_, b)| better(e, b)) {
                best = Some((i, e));
            }
        }
        // Callers keep at least one pixel of each kind; 0 is a harmless
        // fallback that keeps this total.
        best.map_or(0, |(i, _)| i)
    }

    /// Move the tightest cluster into the largest void until the void found
    /// is the pixel just vacated, i.e. the pattern is stable.
    fn relax(&mut self) {
        // A single point can be neither clustered nor moved meaningfully, and
        // a full pattern has no void.
        if self.ones < 2 || self.ones == self.set.len() {
            return;
        }
        // Measured: stable after ~0.4 moves per point (about 160 for 64×64).
        // The cap only guarantees termination should float ties ever make two
        // positions trade places forever.
        let cap = 4 * self.set.len();
        for _ in 0..cap {
            let c = self.tightest_cluster();
            self.toggle(c);
            let v = self.largest_void();
            self.toggle(v);
            if v == c {
                break;
            }
        }
    }
}

/// SplitMix64 (Steele et al. 2014): tiny, seedable with any u64 including 0,
/// and good enough to place the initial points.
#[derive(Debug, Clone)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn new(seed: u64) -> Self {
        Self(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in 0..bound via the high half of a 128-bit product, which
    /// avoids the bias of `% bound`.
    fn below(&mut self, bound: usize) -> usize {
        ((u128::from(self.next_u64()) * bound as u128) >> 64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ranks(noise: &BlueNoise) -> Vec<usize> {
        let count = (noise.size * noise.size) as f32;
        noise.values.iter().map(|&v| (v * count) as usize).collect()
    }

    /// The same values in a seeded random order: white noise with an
    /// identical histogram, so only the spatial arrangement differs.
    fn shuffled(values: &[f32], seed: u64) -> Vec<f32> {
        let mut out = values.to_vec();
        let mut rng = SplitMix64::new(seed);
        for i in (1..out.len()).rev() {
            let j = rng.below(i + 1);
            out.swap(i, j);
        }
        out
    }

    /// Mean power at 0 < |f| ≤ 2 over mean power at |f| ≥ 3/4 of Nyquist,
    /// from a direct 2D DFT of the mean-free values.
    fn low_high_power_ratio(values: &[f32], n: usize) -> f64 {
        let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len() as f64;
        let tau = std::f64::consts::TAU;
        let (mut low, mut low_n, mut high, mut high_n) = (0.0, 0, 0.0, 0);
        for v in 0..n {
            for u in 0..n {
                let (mut re, mut im) = (0.0, 0.0);
                for y in 0..n {
                    for x in 0..n {
                        let a = -tau * ((u * x + v * y) % n) as f64 / n as f64;
                        let s = f64::from(values[y * n + x]) - mean;
                        re += s * a.cos();
                        im += s * a.sin();
                    }
                }
                let fu = if u < n / 2 {
                    u as f64
                } else {
                    u as f64 - n as f64
                };
                let fv = if v < n / 2 {
                    v as f64
                } else {
                    v as f64 - n as f64
                };
                let f = fu.hypot(fv);
                let power = re * re + im * im;
                if f > 0.0 && f <= 2.0 {
                    low += power;
                    low_n += 1;
                } else if f >= 0.75 * (n / 2) as f64 {
                    high += power;
                    high_n += 1;
                }
            }
        }
        (low / f64::from(low_n)) / (high / f64::from(high_n))
    }

    /// Toroidal Euclidean distance from each set pixel to its nearest other
    /// set pixel.
    fn nearest_neighbour_distances(set: &[bool], n: usize) -> Vec<f64> {
        let points: Vec<(i64, i64)> = (0..n * n)
            .filter(|&i| set[i])
            .map(|i| ((i % n) as i64, (i / n) as i64))
            .collect();
        let wrap = |d: i64| {
            let d = d.rem_euclid(n as i64);
            d.min(n as i64 - d)
        };
        points
            .iter()
            .enumerate()
            .map(|(i, &(ax, ay))| {
                points
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, &(bx, by))| {
                        let (dx, dy) = (wrap(ax - bx), wrap(ay - by));
                        ((dx * dx + dy * dy) as f64).sqrt()
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }

    fn threshold(values: &[f32], level: f32) -> Vec<bool> {
        values.iter().map(|&v| v < level).collect()
    }

    /// Largest distance from any pixel to the nearest set pixel (toroidal):
    /// the radius of the largest empty disc, i.e. the biggest void.
    fn largest_void_radius(set: &[bool], n: usize) -> f64 {
        let points: Vec<(usize, usize)> = (0..n * n)
            .filter(|&i| set[i])
            .map(|i| (i % n, i / n))
            .collect();
        let wrap = |a: usize, b: usize| {
            let d = a.abs_diff(b);
            d.min(n - d)
        };
        (0..n * n)
            .map(|i| {
                let (x, y) = (i % n, i / n);
                points
                    .iter()
                    .map(|&(px, py)| {
                        let (dx, dy) = (wrap(x, px), wrap(y, py));
                        ((dx * dx + dy * dy) as f64).sqrt()
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }

    /// 2×2 blocks (toroidal) whose four pixels agree: clumps of either phase.
    fn uniform_blocks(set: &[bool], n: usize) -> usize {
        (0..n * n)
            .filter(|&i| {
                let (x, y) = (i % n, i / n);
                let (x1, y1) = ((x + 1) % n, (y + 1) % n);
                let a = set[i];
                set[y * n + x1] == a && set[y1 * n + x] == a && set[y1 * n + x1] == a
            })
            .count()
    }

    #[test]
    fn every_rank_appears_once() {
        for size in [16u32, 32, 64] {
            let noise = BlueNoise::generate(size, 7);
            assert_eq!(noise.size, size);
            assert_eq!(noise.values.len(), (size * size) as usize);
            let mut r = ranks(&noise);
            r.sort_unstable();
            assert!(
                r.iter().enumerate().all(|(i, &x)| i == x),
                "size {size}: not a permutation"
            );
            assert!(noise.values.iter().all(|&v| (0.0..1.0).contains(&v)));
        }
    }

    #[test]
    fn small_masks_are_permutations_too() {
        for size in [4u32, 8] {
            let mut r = ranks(&BlueNoise::generate(size, 3));
            r.sort_unstable();
            assert!(r.iter().enumerate().all(|(i, &x)| i == x), "size {size}");
        }
    }

    #[test]
    fn size_is_rounded_up_then_clamped() {
        let cases = [(0, 4), (1, 4), (4, 4), (5, 8), (17, 32), (128, 128)];
        for (asked, got) in cases {
            assert_eq!(BlueNoise::generate(asked, 1).size, got, "asked {asked}");
        }
    }

    #[test]
    fn oversized_requests_are_clamped_to_128() {
        let noise = BlueNoise::generate(1000, 1);
        assert_eq!(noise.size, 128);
        assert_eq!(noise.values.len(), 128 * 128);
    }

    #[test]
    fn deterministic_per_seed_and_seeds_differ() {
        let a = BlueNoise::generate(32, 42);
        let b = BlueNoise::generate(32, 42);
        let c = BlueNoise::generate(32, 43);
        assert_eq!(a, b);
        assert_ne!(a.values, c.values);
        assert_ne!(a.values, BlueNoise::generate(32, 0).values);
    }

    #[test]
    fn spectrum_is_blue_and_the_check_is_live() {
        // Measured: ~1e-4 for the masks, 0.5..1.3 for these shuffles. The low
        // ring has only six independent bins, so for white noise the ratio is
        // roughly Gamma(6)/6 around 1 and an unlucky shuffle lands below 1/4
        // about once in 200 (shuffle seed 3 does); the seeds are fixed, so
        // the test is deterministic.
        for seed in [1u64, 2, 3] {
            let noise = BlueNoise::generate(32, seed);
            let blue = low_high_power_ratio(&noise.values, 32);
            assert!(blue < 0.25, "seed {seed}: low/high power {blue}");
            let white = low_high_power_ratio(&shuffled(&noise.values, 100 + seed), 32);
            assert!(
                white >= 0.25,
                "seed {seed}: white noise passed with {white}"
            );
        }
    }

    #[test]
    fn half_threshold_is_more_uniform_than_white_noise() {
        // At 50% void-and-cluster gives a maze in which nearly every pixel
        // touches one of its own phase, so the minimum distance (1 for any
        // pattern) cannot tell it from white noise. What is uniform is the
        // distance from every pixel to the nearest pixel of each phase: no
        // void or clump wider than a diagonal step.
        let n = 32;
        let noise = BlueNoise::generate(n as u32, 5);
        let white = shuffled(&noise.values, 5);
        for (name, values) in [("blue", &noise.values), ("white", &white)] {
            let set = threshold(values, 0.5);
            let unset: Vec<bool> = set.iter().map(|&s| !s).collect();
            let void = largest_void_radius(&set, n).max(largest_void_radius(&unset, n));
            let blocks = uniform_blocks(&set, n);
            if name == "blue" {
                assert!(void <= std::f64::consts::SQRT_2, "blue void {void}");
                // A white 50% pattern has n²/8 = 128 uniform blocks on average.
                assert!(blocks < 32, "blue uniform 2x2 blocks {blocks}");
            } else {
                assert!(void >= 2.0, "white void {void}");
                assert!(blocks >= 64, "white uniform 2x2 blocks {blocks}");
            }
        }
    }

    #[test]
    fn sparse_threshold_has_larger_minimum_distance() {
        let n = 32;
        let noise = BlueNoise::generate(n as u32, 9);
        let white = shuffled(&noise.values, 9);
        let min = |d: Vec<f64>| d.into_iter().fold(f64::INFINITY, f64::min);
        let blue_min = min(nearest_neighbour_distances(
            &threshold(&noise.values, 0.1),
            n,
        ));
        let white_min = min(nearest_neighbour_distances(&threshold(&white, 0.1), n));
        assert!(blue_min >= 2.0, "blue min distance {blue_min}");
        assert!(blue_min > white_min, "{blue_min} vs {white_min}");
    }

    #[test]
    fn to_u8_is_uniform() {
        let bytes = BlueNoise::generate(16, 1).to_u8();
        let mut sorted = bytes.clone();
        sorted.sort_unstable();
        assert!(sorted.iter().enumerate().all(|(i, &b)| i == usize::from(b)));
        let mut counts = [0u32; 256];
        for b in BlueNoise::generate(32, 1).to_u8() {
            counts[usize::from(b)] += 1;
        }
        assert!(counts.iter().all(|&c| c == 4));
        assert_eq!(quantise(0.999_999_9), 255);
        assert_eq!(quantise(1.0), 255);
    }

    #[test]
    fn rg8_interleaves_seed_and_seed_plus_one() {
        let rg = blue_noise_rg8(16, 10);
        let r = BlueNoise::generate(16, 10).to_u8();
        let g = BlueNoise::generate(16, 11).to_u8();
        assert_eq!(rg.len(), 2 * 16 * 16);
        assert!(rg
            .chunks_exact(2)
            .zip(r.iter().zip(&g))
            .all(|(t, (&a, &b))| t == [a, b]));
        assert_ne!(r, g);
    }

    #[test]
    fn ign_matches_hand_computed_values() {
        // Expected: f32 emulation (each product and the sum rounded to f32),
        // and the f64 formula for a looser sanity check.
        let cases = [
            ((0.0, 0.0), 0.0_f32, 0.0_f64),
            ((1.0, 0.0), 0.555_713_4, 0.555_713_357_8),
            ((0.0, 1.0), 0.309_269_22, 0.309_269_245_1),
            ((1.0, 1.0), 0.864_982_6, 0.864_982_602_9),
            ((0.5, 0.5), 0.932_491_3, 0.932_491_301_4),
            ((10.0, 3.0), 0.484_939_58, 0.484_941_313_3),
        ];
        for ((x, y), exact, reference) in cases {
            let v = interleaved_gradient_noise(x, y);
            assert_eq!(v, exact, "({x}, {y})");
            assert!((f64::from(v) - reference).abs() < 1e-4, "({x}, {y})");
        }
    }

    #[test]
    fn ign_is_in_unit_interval() {
        for y in 0..256 {
            for x in 0..256 {
                for (fx, fy) in [(x as f32, y as f32), (x as f32 + 0.5, y as f32 + 0.5)] {
                    let v = interleaved_gradient_noise(fx, fy);
                    assert!((0.0..1.0).contains(&v), "({fx}, {fy}) -> {v}");
                }
            }
        }
    }

    #[test]
    fn r2_first_values() {
        assert_eq!(r2(0), [0.5, 0.5]);
        let alpha = [1.0 / 1.324_717_957_244_746, 1.0 / 1.754_877_666_246_693];
        for n in 1..100u32 {
            let p = r2(n);
            for k in 0..2 {
                let expected = (0.5 + alpha[k] * f64::from(n)).fract();
                assert!((f64::from(p[k]) - expected).abs() < 1e-6, "n {n}");
                assert!((0.0..1.0).contains(&p[k]));
            }
        }
        let last = r2(u32::MAX);
        assert!(last.iter().all(|v| (0.0..1.0).contains(v)));
    }

    #[test]
    fn hilbert_is_a_bijection_with_neighbouring_steps() {
        let n = 8u32;
        let mut at = vec![None; (n * n) as usize];
        for y in 0..n {
            for x in 0..n {
                let d = hilbert_index(x, y, n) as usize;
                assert!(at[d].is_none(), "index {d} twice");
                at[d] = Some((x, y));
            }
        }
        let path: Vec<(u32, u32)> = at.into_iter().flatten().collect();
        assert_eq!(path.len(), (n * n) as usize);
        assert_eq!(path[0], (0, 0));
        assert_eq!(path[path.len() - 1], (n - 1, 0));
        for w in path.windows(2) {
            let dist = w[0].0.abs_diff(w[1].0) + w[0].1.abs_diff(w[1].1);
            assert_eq!(dist, 1, "{:?} -> {:?}", w[0], w[1]);
        }
    }

    #[test]
    fn hilbert_wraps_and_fits_u32() {
        assert_eq!(hilbert_index(9, 10, 8), hilbert_index(1, 2, 8));
        assert_eq!(hilbert_index(3, 2, 6), hilbert_index(3, 2, 8));
        let max = hilbert_index(u32::MAX, 0, u32::MAX);
        assert_eq!(max, u32::MAX);
    }
}
