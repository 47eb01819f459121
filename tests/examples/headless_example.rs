//! The main job as a user runs it: the headless example under validation
//! (synchronization validation on) in single and split lane modes, and its
//! one-line errors on bad input.

use crate::common;

use std::path::PathBuf;
use std::process::Command;

/// The example binary, built once per test binary.
fn headless() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| common::example_binary("headless"))
        .clone()
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vkao-headless-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn headless_runs_clean_under_validation_in_single_and_split_mode() {
    for lanes in ["single", "split"] {
        let out = out_dir(lanes);
        let dump = out.join("gbuffer");
        let o = Command::new(headless())
            .args([
                "--size", "160x96", "--lanes", lanes, "--json", "--frames", "2", "--scene", "room",
            ])
            .arg("--out")
            .arg(&out)
            .arg("--dump-gbuffer")
            .arg(&dump)
            .env("VKAO_VALIDATION", "1")
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{lanes}: exit {:?}\n{stdout}\n{}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
        let report: serde_json::Value =
            serde_json::from_str(&stdout).expect("headless --json is one JSON document");
        assert_eq!(
            report["validation"],
            serde_json::json!({"enabled": true, "errors": 0, "warnings": 0}),
            "{lanes}: {stdout}"
        );
        assert_eq!(report["lanes"], lanes, "{stdout}");
        assert_eq!(report["size"], serde_json::json!([160, 96]), "{stdout}");
        let ran: Vec<(&str, &str)> = report["techniques"]
            .as_array()
            .expect("techniques is an array")
            .iter()
            .map(|r| {
                (
                    r["name"].as_str().unwrap_or_default(),
                    r["quality"].as_str().unwrap_or_default(),
                )
            })
            .collect();
        let runs = [
            ("ssao", "low"),
            ("ssao", "medium"),
            ("ssao", "high"),
            ("hbao", "4dir"),
            ("hbao", "8dir"),
            ("gtao", "low"),
            ("gtao", "ultra"),
            ("cacao", "lowest"),
            ("cacao", "low"),
            ("cacao", "medium"),
            ("cacao", "high"),
            ("cacao", "highest"),
        ];
        for run in runs {
            assert!(ran.contains(&run), "{run:?} did not run: {stdout}");
        }
        for f in [
            "ssao.png",
            "ssao_low.png",
            "ssao_medium.png",
            "ssao_high.png",
            "hbao.png",
            "hbao_4dir.png",
            "gtao.png",
            "gtao_ultra.png",
            "cacao.png",
            "cacao_lowest.png",
            "cacao_highest.png",
            "contact_sheet.png",
        ] {
            let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
            assert!(len > 100, "{lanes}: {f} has {len} bytes");
        }
        for f in [
            "depth.exr",
            "linear_depth.exr",
            "normals.exr",
            "camera.json",
        ] {
            assert!(dump.join(f).exists(), "{lanes}: {f} missing");
        }
        let camera = std::fs::read_to_string(dump.join("camera.json")).unwrap();
        assert!(
            camera.contains("\"convention\": \"reversed-z\"")
                && camera.contains("\"projection\": ["),
            "{camera}"
        );
        let ao = image::open(out.join("ssao.png")).unwrap().to_luma8();
        // Creases at least 15% occluded (the tuned defaults are soft, like the ground truth).
        let dark = ao.pixels().filter(|p| p.0[0] < 217).count();
        assert!(
            dark > 50,
            "{lanes}: the room must show occlusion ({dark} dark pixels)"
        );
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn bad_input_is_one_line_and_a_failing_exit() {
    let bad_obj = std::env::temp_dir().join(format!("vkao-bad-{}.obj", std::process::id()));
    std::fs::write(&bad_obj, "v 0 0 0\nv 1 0 0\nf 1 2 99\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--technique".into(), "nope".into()],
            "is not one of ssao, hbao, gtao, cacao",
        ),
        (vec!["--size".into(), "0x10".into()], "--size"),
        (
            vec!["--scene".into(), "/no/such/file.obj".into()],
            "file.obj",
        ),
        (vec!["--scene".into(), bad_obj.display().to_string()], "bad"),
        (
            vec!["--technique".into(), "ssao:ultra".into()],
            "is not a preset of ssao",
        ),
        (vec!["--lanes".into(), "sideways".into()], "lane mode"),
        // Flags that do not apply to the selection are refused, not ignored.
        (
            vec!["--blur".into(), "kawase".into()],
            "--blur applies to ssao only",
        ),
        (
            vec![
                "--technique".into(),
                "ssao".into(),
                "--gtao-mode".into(),
                "temporal".into(),
            ],
            "--gtao-mode applies to gtao",
        ),
    ];
    let out = out_dir("bad");
    for (args, needle) in cases {
        let o = Command::new(headless())
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} must fail");
        // Every refusal comes before the first write.
        assert!(!out.exists(), "{args:?} created {}", out.display());
        assert_eq!(
            stderr.trim().lines().count(),
            1,
            "{args:?}: one line expected, got:\n{stderr}"
        );
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    std::fs::remove_file(&bad_obj).ok();
}

#[test]
fn json_paths_round_trip_even_with_quotes_and_control_characters() {
    let out = out_dir("json\u{1}\"q\\");
    let o = Command::new(headless())
        .args([
            "--technique",
            "ssao:low",
            "--size",
            "32x24",
            "--frames",
            "1",
        ])
        .arg("--json")
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "exit {:?}\n{stdout}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    let report: serde_json::Value = serde_json::from_str(&stdout).expect("valid JSON");
    let sheet = out.join("contact_sheet.png");
    assert_eq!(report["contact_sheet"], sheet.to_str().unwrap(), "{stdout}");
    let image = out.join("ssao.png");
    assert_eq!(
        report["techniques"][0]["image"],
        image.to_str().unwrap(),
        "{stdout}"
    );
    assert!(image.exists() && sheet.exists());
    std::fs::remove_dir_all(&out).ok();
}
