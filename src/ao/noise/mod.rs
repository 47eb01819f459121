//! Per-pixel noise for the AO kernels: a blue-noise mask generated here by
//! void-and-cluster, interleaved gradient noise, and the R2 sequence that
//! moves the mask from frame to frame.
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

/// Smallest mask edge `BlueNoise::generate` produces.
const MIN_SIZE: u32 = 4;
/// Largest mask edge `BlueNoise::generate` produces.
const MAX_SIZE: u32 = 128;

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
    #[cfg(test)]
    pub fn to_u8(&self) -> Vec<u8> {
        self.values.iter().map(|&v| quantise(v)).collect()
    }
}

/// Two independent masks interleaved as RG8 texels (seeds seed and seed+1), for two random numbers per pixel.
///
/// `size` is normalised as in `BlueNoise::generate`; the result holds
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
// The shaders' twin, read by the harness's CPU references.
#[cfg_attr(not(feature = "harness"), allow(dead_code))]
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
mod tests;
