//! The quality tool and the benchmark as users run them: JSON in the
//! documented shape, the trivial baseline beside every score, an outside
//! image scored on equal terms, the floor ratio, and every technique within
//! the 8 bytes per pixel transient budget.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn example(name: &str) -> PathBuf {
    common::example_binary(name)
}

fn number(json: &str, key: &str) -> Vec<f64> {
    json.match_indices(&format!("\"{key}\": "))
        .map(|(i, m)| {
            json[i + m.len()..]
                .split([',', '}', ']'])
                .next()
                .unwrap()
                .trim()
                .parse::<f64>()
                .unwrap_or(f64::NAN)
        })
        .collect()
}

#[test]
fn quality_scores_every_technique_against_ground_truth_and_scores_outside_images() {
    let out = std::env::temp_dir().join(format!("vkao-quality-{}", std::process::id()));
    let run = |extra: &[&str]| {
        let o = Command::new(example("quality"))
            .args(["--size", "64x40", "--spp", "16", "--json", "--out"])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let json = run(&[]);
    for key in [
        "\"scene\": \"room\"",
        "\"size\": [64, 40]",
        "\"spp\": 16",
        "\"masked_pixels\"",
    ] {
        assert!(json.contains(key), "{key} missing in {json}");
    }
    let psnr = number(&json, "psnr_db");
    let baseline = number(&json, "baseline_psnr_db");
    assert_eq!(
        psnr.len(),
        15,
        "3 SSAO + 2 HBAO + 5 GTAO (with adaptive) + 5 CACAO presets: {json}"
    );
    assert_eq!(baseline.len(), 15);
    assert!(
        psnr.iter()
            .chain(&baseline)
            .all(|v| v.is_finite() && *v > 0.0),
        "{json}"
    );
    assert!(number(&json, "ssim")
        .iter()
        .all(|v| (0.0..=1.0).contains(v)));
    assert!(out.join("ground_truth.png").exists() && out.join("error_ssao_medium.png").exists());
    // The ground truth scored as an outside image: only 8-bit rounding separates them.
    let gt = std::env::temp_dir().join(format!("vkao-gt-{}.png", std::process::id()));
    std::fs::copy(out.join("ground_truth.png"), &gt).unwrap();
    let json = run(&["--score", gt.to_str().unwrap()]);
    assert!(json.contains("\"technique\": \"external\""), "{json}");
    let external = *number(&json, "psnr_db").last().unwrap();
    assert!(
        external > 45.0,
        "ground truth scored against itself: {external} dB"
    );
    // A picture of another size is a clear error.
    let o = Command::new(example("quality"))
        .args(["--size", "64x48", "--spp", "4", "--out"])
        .arg(&out)
        .args(["--score", gt.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("64x40"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_file(&gt).ok();
}

#[test]
fn bench_reports_ratios_to_the_floor_and_stays_within_8_bytes_per_pixel() {
    let o = Command::new(example("bench"))
        .args([
            "--size", "320x180", "--frames", "2", "--json", "--lanes", "split",
        ])
        .env("VKAO_VALIDATION", "1")
        .output()
        .unwrap();
    let json = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{}\n{json}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(number(&json, "floor_ms")[0] > 0.0, "{json}");
    let ratios = number(&json, "ratio_to_floor");
    assert_eq!(ratios.len(), 16, "{json}");
    assert!(
        ratios.iter().all(|r| *r > 1.0),
        "every technique costs more than the floor: {ratios:?}"
    );
    let bytes = number(&json, "bytes_per_pixel");
    assert!(
        bytes.iter().all(|b| *b > 0.0 && *b <= 8.0),
        "transient budget: {bytes:?}"
    );
    assert!(
        json.contains("\"validation\": {\"enabled\": true, \"errors\": 0, \"warnings\": 0}"),
        "{json}"
    );
}
