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
