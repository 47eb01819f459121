//! The quality tool and the benchmark as users run them: JSON in the
//! documented shape, the trivial baseline beside every score, an outside
//! image scored on equal terms, the floor ratio, and every technique within
//! the 8 bytes per pixel transient budget.

use crate::common;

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

/// The quality tool's JSON at 64x40 with 16 samples, its files under `out`;
/// fails the test if the tool fails.
fn quality_json(out: &std::path::Path, extra: &[&str]) -> String {
    let o = Command::new(example("quality"))
        .args(["--size", "64x40", "--spp", "16", "--json", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn quality_scores_every_technique_against_ground_truth_and_scores_outside_images() {
    let out = std::env::temp_dir().join(format!("vkao-quality-{}", std::process::id()));
    let run = |extra: &[&str]| quality_json(&out, extra);
    let json = run(&[]);
    for key in ["\"scene\": \"room\"", "\"spp\": 16", "\"masked_pixels\""] {
        assert!(json.contains(key), "{key} missing in {json}");
    }
    let doc: serde_json::Value = serde_json::from_str(&json).expect("quality --json is JSON");
    assert_eq!(doc["size"], serde_json::json!([64, 40]), "{json}");
    let psnr = number(&json, "psnr_db");
    let baseline = number(&json, "baseline_psnr_db");
    // Every preset of the library's table, temporal GTAO after one cycle
    // through its slices.
    assert_eq!(
        psnr.len(),
        vkao::ao::Preset::ALL.len(),
        "every preset: {json}"
    );
    assert_eq!(baseline.len(), psnr.len());
    assert!(
        psnr.iter()
            .chain(&baseline)
            .all(|v| v.is_finite() && *v > 0.0),
        "{json}"
    );
    assert!(number(&json, "ssim")
        .iter()
        .all(|v| (0.0..=1.0).contains(v)));
    assert!(out.join("ground_truth.png").exists());
    // One error sheet: a row per technique, a tile per preset, and the
    // legend; the plot has a point (with its hover title) per preset.
    let sheet = image::open(out.join("error_sheet.png")).unwrap();
    let most_presets = vkao::ao::Technique::ALL
        .iter()
        .map(|t| t.presets().count() as u32)
        .max()
        .unwrap();
    assert!(
        sheet.width() >= most_presets * 160,
        "{}x{}",
        sheet.width(),
        sheet.height()
    );
    assert!(
        sheet.height() >= 4 * 100,
        "{}x{}",
        sheet.width(),
        sheet.height()
    );
    let plot = std::fs::read_to_string(out.join("quality_vs_cost.svg")).unwrap();
    assert!(plot.starts_with("<svg") && plot.trim_end().ends_with("</svg>"));
    assert_eq!(
        plot.matches("<title>").count(),
        vkao::ao::Preset::ALL.len(),
        "{plot}"
    );
    assert_eq!(
        doc["error_sheet"].as_str(),
        out.join("error_sheet.png").to_str()
    );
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

/// The hard-cutoff ground truth (XeGTAO's definition, the default) scores on
/// its own cache, darker than the quadratic one, and GTAO is calibrated to
/// the one traced; `--save-ao` writes each configuration's AO as a 16-bit
/// PNG that `--score` reads back to the same PSNR as the configuration's own
/// row.
#[test]
fn quality_offers_both_falloffs_and_saves_every_configurations_ao() {
    let out = std::env::temp_dir().join(format!("vkao-quality-falloff-{}", std::process::id()));
    let saved = out.join("ao");
    let run = |extra: &[&str]| quality_json(&out, extra);
    let quadratic = run(&["--falloff", "quadratic"]);
    let hard = run(&["--save-ao", saved.to_str().unwrap()]);
    assert!(
        quadratic.contains("\"falloff\": \"quadratic\""),
        "{quadratic}"
    );
    assert!(hard.contains("\"falloff\": \"hard\""), "{hard}");
    use vkao::ao::{Falloff, GtaoSettings};
    for (json, falloff) in [(&quadratic, Falloff::Quadratic), (&hard, Falloff::Hard)] {
        let power = number(json, "gtao_final_value_power");
        let calibrated = f64::from(GtaoSettings::calibrated_final_power(falloff));
        assert!(
            power.len() == 1 && (power[0] - calibrated).abs() < 1e-6,
            "{json}"
        );
    }
    assert_ne!(
        GtaoSettings::calibrated_final_power(Falloff::Quadratic),
        GtaoSettings::calibrated_final_power(Falloff::Hard)
    );
    // Every hit within R counts fully: the trivial answer is further off.
    let (bq, bh) = (
        number(&quadratic, "baseline_psnr_db")[0],
        number(&hard, "baseline_psnr_db")[0],
    );
    assert!(
        bh < bq,
        "hard {bh} dB vs quadratic {bq} dB for visibility 1"
    );
    let psnr = number(&hard, "psnr_db");
    let files: Vec<_> = std::fs::read_dir(&saved).unwrap().collect();
    assert_eq!(
        files.len(),
        psnr.len(),
        "one AO image per scored configuration"
    );
    let gtao = saved.join("gtao_high.png");
    let img = image::open(&gtao).unwrap();
    assert_eq!(img.color(), image::ColorType::L16);
    let again = run(&["--score", gtao.to_str().unwrap()]);
    let doc: serde_json::Value = serde_json::from_str(&hard).expect("quality --json is JSON");
    let own = doc["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["technique"] == "gtao" && r["quality"] == "high")
        .and_then(|r| r["psnr_db"].as_f64())
        .unwrap();
    let external = *number(&again, "psnr_db").last().unwrap();
    assert!(
        (own - external).abs() < 1e-3,
        "saved {external} dB vs own row {own} dB"
    );
    let o = Command::new(example("quality"))
        .args(["--falloff", "soft"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("hard, quadratic"));
    std::fs::remove_dir_all(&out).ok();
}

/// `--set` changes one technique's setting in every one of its presets and
/// nothing else; a name or value the technique does not take fails before
/// anything is traced, naming it.
#[test]
fn quality_set_overrides_one_techniques_setting_and_rejects_unknown_ones() {
    let out = scratch("quality-set");
    let run = |extra: &[&str]| {
        Command::new(example("quality"))
            .args(["--size", "48x32", "--spp", "8", "--json", "--out"])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    // (technique, quality, PSNR) of every configuration.
    let rows = |o: &std::process::Output| -> Vec<(String, String, f64)> {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        json["results"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                (
                    r["technique"].as_str().unwrap().to_owned(),
                    r["quality"].as_str().unwrap().to_owned(),
                    r["psnr_db"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    let plain = rows(&run(&[]));
    let set = run(&["--set", "gtao.radius_multiplier=0.5"]);
    let doc: serde_json::Value = serde_json::from_slice(&set.stdout).unwrap();
    assert_eq!(
        doc["overrides"],
        serde_json::json!(["gtao.radius_multiplier=0.5"])
    );
    let changed = rows(&set);
    assert_eq!(plain.len(), changed.len());
    for ((technique, quality, a), (.., b)) in plain.iter().zip(&changed) {
        let name = format!("{technique} {quality}");
        if technique == "gtao" {
            assert!(
                (a - b).abs() > 1e-3,
                "{name}: {a} dB unchanged by half the radius multiplier"
            );
        } else {
            assert_eq!(a, b, "{name} changed by a GTAO setting");
        }
    }
    for (bad, named) in [
        ("gtao.nonsense=1", "nonsense"),
        ("gtao.radius_multiplier=-1", "radius"),
        ("bogus.radius=1", "bogus"),
        ("gtao-radius", "TECHNIQUE.NAME=VALUE"),
    ] {
        let o = run(&["--set", bad]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains(named), "{bad}: {err}");
    }
    std::fs::remove_dir_all(&out).ok();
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
    let doc: serde_json::Value = serde_json::from_str(&json).expect("bench --json is JSON");
    let results = doc["results"].as_array().unwrap();
    assert_eq!(results.len(), vkao::ao::Preset::ALL.len(), "{json}");
    for r in results {
        let f = |key: &str| r[key].as_f64().unwrap_or_else(|| panic!("{key} in {r}"));
        let list = |key: &str| -> Vec<f64> {
            r[key]
                .as_array()
                .unwrap_or_else(|| panic!("{key} in {r}"))
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        assert!(
            f("ratio_to_floor") > 1.0,
            "every technique costs more than the floor: {r}"
        );
        let bytes = f("bytes_per_pixel");
        assert!(bytes > 0.0 && bytes <= 8.0, "transient budget: {r}");
        // The ratio is what the report says it is: the median over frames
        // of each frame over the floor measured just before it.
        let (samples, floors) = (list("samples_ms"), list("paired_floor_ms"));
        assert_eq!(samples.len(), 2, "{r}");
        assert_eq!(floors.len(), 2, "{r}");
        let mut ratios: Vec<f64> = samples.iter().zip(&floors).map(|(s, f)| s / f).collect();
        ratios.sort_by(f64::total_cmp);
        let median = 0.5 * (ratios[0] + ratios[1]);
        assert!((f("ratio_to_floor") - median).abs() < 1e-9 * median, "{r}");
        for p in r["passes"].as_array().unwrap() {
            let ms = p["median_ms"].as_f64().unwrap();
            let ratio = p["ratio_to_floor"].as_f64().unwrap();
            assert!(
                (ratio - ms / f("floor_ms")).abs() < 1e-9 * ratio.max(1.0),
                "{p}"
            );
        }
    }
    let validation = &doc["validation"];
    assert_eq!(validation["enabled"], true, "{json}");
    assert_eq!(validation["errors"], 0, "{json}");
    assert_eq!(validation["warnings"], 0, "{json}");
    // The floor's spread is reported and the run's floor lies within it.
    let floor = &doc["floor"];
    let at = |key: &str| {
        floor[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} in {floor}"))
    };
    assert!(
        at("min_ms") <= at("p10_ms") && at("p10_ms") <= at("max_ms"),
        "{floor}"
    );
    assert_eq!(doc["floor_ms"].as_f64(), Some(at("p10_ms")));
    // Three floor frames before each of two frames of every preset.
    assert_eq!(
        at("samples") as usize,
        2 * 3 * vkao::ao::Preset::ALL.len(),
        "{floor}"
    );
}

/// `--compare` reads an earlier report and prints, per preset and per pass,
/// the ratio before and after; `--scaling` reports each preset's time at
/// twice the width and height; a report that is not one is refused.
#[test]
fn bench_compares_with_an_earlier_report_and_checks_scaling() {
    let dir = scratch("bench-compare");
    let before = dir.join("before.json");
    let run = |extra: &[&str]| {
        Command::new(example("bench"))
            .args(["--size", "64x36", "--frames", "1", "--technique", "ssao"])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&["--json", "--scaling"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json = String::from_utf8_lossy(&o.stdout).into_owned();
    let doc: serde_json::Value = serde_json::from_str(&json).expect("bench --json is JSON");
    let scaling: Vec<f64> = doc["results"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|r| r["scaling_2x"].as_f64())
        .collect();
    assert_eq!(
        scaling.len(),
        vkao::ao::Technique::Ssao.presets().count(),
        "one per SSAO preset: {json}"
    );
    assert!(scaling.iter().all(|x| *x > 0.0), "{json}");
    std::fs::write(&before, &json).unwrap();
    let o = run(&["--compare", before.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for line in [
        "ssao     low",
        "ssao     medium",
        "ssao     high",
        "blur kawase",
    ] {
        assert!(text.contains(line), "{line} missing in\n{text}");
    }
    assert!(text.contains('%'), "{text}");
    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\"results\": []}").unwrap();
    let o = run(&["--compare", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("floor_ms"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A pyramid on the loader's ground plane, its apex at `apex`: moving the
/// apex inside the base keeps the triangle count and the bounds.
fn pyramid_obj(path: &std::path::Path, apex: [f32; 3]) {
    let [x, y, z] = apex;
    std::fs::write(
        path,
        format!(
            "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv {x} {y} {z}\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n"
        ),
    )
    .unwrap();
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vkao-tools-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn quality_traces_again_when_the_mesh_changes_inside_the_same_bounds() {
    let dir = scratch("stale");
    let obj = dir.join("pyramid.obj");
    let out = dir.join("out");
    pyramid_obj(&obj, [0.0, 1.0, 0.0]);
    let first = quality_json(&out, &["--scene", obj.to_str().unwrap()]);
    assert!(first.contains("\"traced\": true"), "{first}");
    let again = quality_json(&out, &["--scene", obj.to_str().unwrap()]);
    assert!(
        again.contains("\"traced\": false"),
        "the same mesh reuses its ground truth: {again}"
    );
    // The file edited in place: same path, triangle count and bounds.
    pyramid_obj(&obj, [0.6, 1.0, 0.5]);
    let edited = quality_json(&out, &["--scene", obj.to_str().unwrap()]);
    assert!(
        edited.contains("\"traced\": true"),
        "an edited mesh must be traced again: {edited}"
    );
    // And the ground truth it scored against is the edited mesh's own.
    let fresh = dir.join("fresh");
    quality_json(&fresh, &["--scene", obj.to_str().unwrap()]);
    let gt = |d: &std::path::Path| image::open(d.join("ground_truth.png")).unwrap().to_luma8();
    assert!(
        gt(&out) == gt(&fresh),
        "the ground truth after the edit differs from a fresh trace of the edited mesh"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn quality_refuses_to_score_when_no_pixel_can_be_scored() {
    let dir = scratch("sky");
    let obj = dir.join("pyramid.obj");
    pyramid_obj(&obj, [0.0, 1.0, 0.0]);
    // Looking straight up from above the scene: every pixel is sky.
    let o = Command::new(example("quality"))
        .args(["--size", "32x24", "--spp", "4", "--json", "--scene"])
        .arg(&obj)
        .args(["--eye", "0,3,0", "--target", "0,10,0", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("no pixel could be scored")
            && stderr.contains("sky")
            && stderr.contains("--eye/--target"),
        "{stderr}"
    );
    assert!(
        !stdout.contains("psnr_db"),
        "no scores may be printed: {stdout}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn counts_outside_their_range_are_usage_errors_naming_the_range() {
    let cases: [(&str, &[&str], &str); 7] = [
        ("bench", &["--frames", "4294967295"], "1 to 10000"),
        ("bench", &["--frames", "99999999999"], "1 to 10000"),
        ("bench", &["--size", "4294967296x10"], "1 to 16384"),
        ("headless", &["--frames", "4294967295"], "1 to 10000"),
        ("headless", &["--size", "99999999999x10"], "1 to 16384"),
        ("quality", &["--spp", "4294967295"], "1 to 65536"),
        ("quality", &["--size", "99999999999x10"], "8 to 8192"),
    ];
    for (tool, args, range) in cases {
        let o = Command::new(example(tool)).args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{tool} {args:?}: {stderr}");
        assert!(
            stderr.contains(args[0]) && stderr.contains(range),
            "{tool} {args:?}: {stderr}"
        );
        assert!(o.stdout.is_empty(), "{tool} {args:?} printed results");
    }
}

#[test]
fn a_non_utf8_argument_is_a_usage_error_naming_it() {
    use std::os::unix::ffi::OsStrExt;
    let bad = std::ffi::OsStr::from_bytes(b"ro\xffom.obj");
    // clap's tools: --scene is text (a name or a path), refused in one line.
    for tool in ["quality", "bench", "headless"] {
        let o = Command::new(example(tool))
            .arg("--scene")
            .arg(bad)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{tool}: {stderr}");
        assert!(
            stderr.starts_with(&format!("{tool}: "))
                && stderr.contains("UTF-8")
                && stderr.trim_end().ends_with("see --help")
                && stderr.lines().count() == 1,
            "{tool}: {stderr}"
        );
        assert!(o.stdout.is_empty(), "{tool}: {stderr}");
    }
    // A path that is not UTF-8 is still a path: the file is looked for
    // (and here not found), before anything is written.
    let dir = scratch("non-utf8-path");
    let out = dir.join(std::ffi::OsStr::from_bytes(b"o\xffut"));
    let o = Command::new(example("quality"))
        .args(["--size", "16x16", "--spp", "1", "--out"])
        .arg(&out)
        .arg("--score")
        .arg(dir.join(std::ffi::OsStr::from_bytes(b"a\xffo.png")))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("reading the image to score") && stderr.contains("a\u{FFFD}o.png"),
        "{stderr}"
    );
    assert!(!out.exists(), "nothing may be written: {stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Small, quick runs of each tool that print results, writing under `dir`,
/// with the pictures each run must leave there.
fn quick_runs(dir: &std::path::Path) -> Vec<(&'static str, Command, Vec<PathBuf>)> {
    let mut headless = Command::new(example("headless"));
    headless
        .args(["--size", "32x24", "--technique", "ssao:low"])
        .args(["--frames", "1", "--out"])
        .arg(dir.join("headless"));
    let mut bench = Command::new(example("bench"));
    bench.args(["--size", "32x24", "--technique", "ssao", "--frames", "1"]);
    let mut quality = Command::new(example("quality"));
    quality
        .args(["--size", "16x16", "--spp", "1", "--out"])
        .arg(dir.join("quality"));
    // Embed prints its frame summary before it saves the picture.
    let mut embed = Command::new(example("embed"));
    embed
        .args(["--technique", "ssao", "--frames", "1", "--out"])
        .arg(dir.join("embed.png"));
    vec![
        (
            "headless",
            headless,
            vec![
                dir.join("headless/ssao.png"),
                dir.join("headless/contact_sheet.png"),
            ],
        ),
        ("bench", bench, vec![]),
        (
            "quality",
            quality,
            vec![
                dir.join("quality/ground_truth.png"),
                dir.join("quality/error_sheet.png"),
            ],
        ),
        ("embed", embed, vec![dir.join("embed.png")]),
    ]
}

#[test]
fn a_full_stdout_is_an_error_not_a_panic() {
    let dir = scratch("full");
    for (tool, mut cmd, _) in quick_runs(&dir) {
        let o = cmd
            .stdout(std::fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{tool}: {stderr}");
        assert!(
            stderr.contains("standard output") && stderr.contains("No space left"),
            "{tool}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{tool}: {stderr}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `cmd` with a stdout its reader closed before the first line, as
/// `tool | head -0` does.
fn with_stdout_closed(cmd: &mut Command) -> std::process::Output {
    let mut child = cmd
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Every tool renders before its first line, so this is closed by then.
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

#[test]
fn a_stdout_closed_by_its_reader_ends_the_run_quietly() {
    // `tool | head -1`: the reader leaves, but the run still owes its files
    // and its checks, and its status reports those (see common/cli.rs).
    let dir = scratch("closed");
    for (tool, mut cmd, outputs) in quick_runs(&dir) {
        // Validation on: the check comes after the results are printed.
        let o = with_stdout_closed(cmd.env("VKAO_VALIDATION", "1"));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{tool}: {stderr}");
        assert!(!stderr.contains("panicked"), "{tool}: {stderr}");
        assert!(!stderr.contains("Broken pipe"), "{tool}: {stderr}");
        for f in outputs {
            let img = image::open(&f);
            assert!(
                img.is_ok(),
                "{tool}: {} must be complete: {img:?}",
                f.display()
            );
        }
    }
    // A failure after the first line still fails the run: the picture's
    // place is fine when checked, but no file may grow past 0 bytes
    // (`ulimit -f 0`, SIGXFSZ ignored), so the write at the end fails.
    let missing = dir.join("embed.png");
    let o = with_stdout_closed(
        Command::new("sh")
            .args(["-c", "trap '' XFSZ; ulimit -f 0; exec \"$@\"", "sh"])
            .arg(example("embed"))
            .args(["--technique", "ssao", "--frames", "1", "--out"])
            .arg(&missing),
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("writing '{}'", missing.display())),
        "the error must name the file: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}
