//! Image quality scores against a reference, over the pixels a mask keeps:
//! mean absolute error, PSNR and SSIM (8×8 windows).

/// Scores of one image against a reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scores {
    /// Mean absolute error.
    pub mae: f64,
    /// Peak signal-to-noise ratio in dB for a peak of 1 (capped at 99 for identical images).
    pub psnr_db: f64,
    /// Mean structural similarity over 8×8 windows whose pixels are all
    /// kept; `None` when no window is (too few pixels kept to say).
    pub ssim: Option<f64>,
    /// Pixels scored.
    pub pixels: usize,
}

/// Scores `image` against `reference` (row-major `width`×`height`), using
/// only pixels where `keep` is true. A pixel that is not a finite number
/// in either counts as the largest error a visibility can have (1), so
/// NaN can never earn a perfect score.
pub fn score(image: &[f32], reference: &[f32], keep: &[bool], width: u32, height: u32) -> Scores {
    let (mut abs, mut sq, mut n) = (0.0f64, 0.0f64, 0usize);
    for i in 0..image.len().min(reference.len()) {
        if keep.get(i).copied().unwrap_or(false) {
            let d = f64::from(image[i]) - f64::from(reference[i]);
            let d = if d.is_finite() { d } else { 1.0 };
            abs += d.abs();
            sq += d * d;
            n += 1;
        }
    }
    let (mae, mse) = if n > 0 {
        (abs / n as f64, sq / n as f64)
    } else {
        (0.0, 0.0)
    };
    let psnr_db = if mse > 0.0 {
        (10.0 * (1.0 / mse).log10()).min(99.0)
    } else {
        99.0
    };
    Scores {
        mae,
        psnr_db,
        ssim: ssim(image, reference, keep, width, height),
        pixels: n,
    }
}

fn ssim(a: &[f32], b: &[f32], keep: &[bool], width: u32, height: u32) -> Option<f64> {
    const C1: f64 = 0.01 * 0.01;
    const C2: f64 = 0.03 * 0.03;
    let (w, h) = (width as usize, height as usize);
    let (mut total, mut windows) = (0.0f64, 0usize);
    let mut y = 0;
    while y + 8 <= h {
        let mut x = 0;
        while x + 8 <= w {
            let idx = |dx: usize, dy: usize| (y + dy) * w + x + dx;
            if (0..64).all(|k| keep.get(idx(k % 8, k / 8)).copied().unwrap_or(false)) {
                let (mut ma, mut mb) = (0.0, 0.0);
                for k in 0..64 {
                    ma += f64::from(a[idx(k % 8, k / 8)]);
                    mb += f64::from(b[idx(k % 8, k / 8)]);
                }
                ma /= 64.0;
                mb /= 64.0;
                let (mut va, mut vb, mut cov) = (0.0, 0.0, 0.0);
                for k in 0..64 {
                    let (da, db) = (
                        f64::from(a[idx(k % 8, k / 8)]) - ma,
                        f64::from(b[idx(k % 8, k / 8)]) - mb,
                    );
                    va += da * da;
                    vb += db * db;
                    cov += da * db;
                }
                va /= 63.0;
                vb /= 63.0;
                cov /= 63.0;
                let similarity = ((2.0 * ma * mb + C1) * (2.0 * cov + C2))
                    / ((ma * ma + mb * mb + C1) * (va + vb + C2));
                // A window holding a non-finite pixel is as unlike as can be.
                total += if similarity.is_finite() {
                    similarity
                } else {
                    0.0
                };
                windows += 1;
            }
            x += 4;
        }
        y += 4;
    }
    (windows > 0).then(|| total / windows as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_score_perfectly_and_errors_lower_the_scores() {
        let (w, h) = (32u32, 24u32);
        let r: Vec<f32> = (0..w * h)
            .map(|i| ((i % 7) as f32 / 7.0 + (i / w) as f32 / h as f32) * 0.5)
            .collect();
        let keep = vec![true; r.len()];
        let same = score(&r, &r, &keep, w, h);
        assert_eq!((same.mae, same.psnr_db), (0.0, 99.0));
        assert!((same.ssim.unwrap() - 1.0).abs() < 1e-12);
        let off: Vec<f32> = r.iter().map(|v| v + 0.1).collect();
        let s = score(&off, &r, &keep, w, h);
        assert!(
            (s.mae - 0.1).abs() < 1e-6 && (s.psnr_db - 20.0).abs() < 1e-3,
            "{s:?}"
        );
        let flat = vec![0.5f32; r.len()];
        assert!(score(&flat, &r, &keep, w, h).ssim.unwrap() < 0.5);
        // Masked pixels do not count.
        let mut bad = r.clone();
        bad[5] = 10.0;
        let mut keep2 = keep.clone();
        keep2[5] = false;
        assert_eq!(score(&bad, &r, &keep2, w, h).mae, 0.0);
        assert_eq!(score(&bad, &r, &keep2, w, h).pixels, r.len() - 1);
        assert_eq!(score(&bad, &r, &keep2, w, h).psnr_db, 99.0);
    }

    /// A masked pixel moves no score: every kept pixel is 0.1 off, so the
    /// MSE is 0.01 and the PSNR exactly 20 dB whatever the masked pixel
    /// holds; keeping it lowers both.
    #[test]
    fn masked_pixels_count_in_no_score() {
        let (w, h) = (16u32, 16u32);
        let reference = vec![0.5f32; (w * h) as usize];
        let mut image = vec![0.6f32; (w * h) as usize];
        image[0] = 10.0;
        let mut keep = vec![true; (w * h) as usize];
        keep[0] = false;
        let masked = score(&image, &reference, &keep, w, h);
        assert_eq!(masked.pixels, (w * h) as usize - 1);
        assert!((masked.mae - 0.1).abs() < 1e-6, "{masked:?}");
        assert!((masked.psnr_db - 20.0).abs() < 1e-4, "{masked:?}");
        image[0] = 0.6;
        let same = score(&image, &reference, &keep, w, h);
        assert_eq!(masked, same, "the masked pixel's value moved a score");
        image[0] = 10.0;
        let kept = score(&image, &reference, &vec![true; (w * h) as usize], w, h);
        assert!(kept.psnr_db < 19.0 && kept.mae > 0.1, "{kept:?}");
    }

    /// NaN or infinity in the image cannot earn a perfect score: each such
    /// pixel is an error of 1, and its windows count as dissimilar.
    #[test]
    fn non_finite_pixels_score_as_the_worst_error() {
        let (w, h) = (16u32, 16u32);
        let r = vec![0.5f32; (w * h) as usize];
        let keep = vec![true; r.len()];
        let mut one = r.clone();
        one[3] = f32::NAN;
        let s = score(&one, &r, &keep, w, h);
        assert!((s.mae - 1.0 / r.len() as f64).abs() < 1e-12, "{s:?}");
        assert!(
            (s.psnr_db - 10.0 * (r.len() as f64).log10()).abs() < 1e-9,
            "{s:?}"
        );
        assert!(s.ssim.unwrap() < 1.0, "{s:?}");
        let all = vec![f32::INFINITY; r.len()];
        let s = score(&all, &r, &keep, w, h);
        assert_eq!((s.mae, s.psnr_db, s.ssim), (1.0, 0.0, Some(0.0)));
    }

    /// Fewer kept pixels than one 8x8 window: SSIM cannot be said.
    #[test]
    fn ssim_is_none_when_no_window_is_whole() {
        let (w, h) = (16u32, 16u32);
        let r = vec![0.5f32; (w * h) as usize];
        let keep: Vec<bool> = (0..r.len()).map(|i| i % 3 == 0).collect();
        let s = score(&r, &r, &keep, w, h);
        assert_eq!(s.ssim, None);
        assert_eq!(s.psnr_db, 99.0);
        assert_eq!(score(&r, &r, &[true; 7 * 7], 7, 7).ssim, None);
    }
}
