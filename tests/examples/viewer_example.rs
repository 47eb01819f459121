//! The viewer as CI can run it: under Xvfb on lavapipe with validation and
//! synchronization validation on, driven by scripted keys through every
//! technique, preset, blur, view and lane mode, with a window resize in the
//! middle; it must exit 0 with zero messages (leaks included) and save a
//! picture of the new size that is not one flat colour.

use crate::common;

use std::process::Command;

#[test]
fn the_viewer_switches_everything_and_survives_a_resize_under_validation() {
    let have_xvfb = Command::new("xvfb-run").arg("--help").output().is_ok();
    assert!(
        have_xvfb,
        "this test needs a virtual X server: apt-get install xvfb xauth"
    );
    let exe = common::example_binary("viewer");
    let shot = std::env::temp_dir().join(format!("vkao-viewer-{}.png", std::process::id()));
    // One key per frame: each technique in each lane mode, presets, blurs
    // and the three views on the way.
    let keys = "tptbtmtl".repeat(3) + "mm";
    let frames = keys.len() + 2;
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24"])
        .arg(&exe)
        .args([
            "--size",
            "320x180",
            "--resize-at",
            "9:256x160",
            "--keys",
            &keys,
        ])
        .args(["--frames", &frames.to_string(), "--screenshot"])
        .arg(&shot)
        .env("VKAO_VALIDATION", "1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "viewer failed:\nstdout:\n{stdout}\nstderr:\n{stderr}"
    );
    assert!(
        stdout.contains("validation: clean"),
        "validation did not run:\n{stdout}"
    );
    assert!(
        stdout.contains("resized to 256x160"),
        "the resize did not reach the swapchain:\n{stdout}"
    );
    assert!(
        stdout.contains("title: vkao viewer") && stdout.contains(" ms"),
        "no per-pass times in the title:\n{stdout}"
    );
    let img = image::open(&shot).unwrap().to_rgba8();
    assert_eq!(
        img.dimensions(),
        (256, 160),
        "the screenshot has the old size"
    );
    let reds: Vec<u8> = img.pixels().map(|p| p[0]).collect();
    let (lo, hi) = (*reds.iter().min().unwrap(), *reds.iter().max().unwrap());
    assert!(hi - lo > 40, "the picture is flat ({lo}..{hi})");
    let _ = std::fs::remove_file(&shot);
}

/// The command line is checked before any window opens (no X server
/// needed): help goes to stdout with status 0, a refused flag is one line
/// on stderr with status 2, and a screenshot needs a frame count.
#[test]
fn the_viewer_checks_its_command_line_before_it_opens_a_window() {
    let exe = common::example_binary("viewer");
    let help = Command::new(&exe).arg("--help").output().unwrap();
    let text = String::from_utf8_lossy(&help.stdout);
    assert_eq!(help.status.code(), Some(0), "{text}");
    assert!(
        text.contains("--resize-at") && text.contains("gtao:"),
        "{text}"
    );
    let shot = std::env::temp_dir().join(format!("vkao-viewer-refused-{}.png", std::process::id()));
    let shot_arg = shot.to_string_lossy().into_owned();
    for (args, needle) in [
        (vec!["--frames", "1000001"], "1 to 1000000"),
        (vec!["--resize-at", "9"], "FRAME:WxH"),
        (vec!["--technique", "hbao:x"], "not a preset of hbao"),
        (
            vec!["--screenshot", shot_arg.as_str()],
            "--screenshot needs --frames",
        ),
    ] {
        common::assert_refused(&exe, "viewer", &args, needle);
    }
    assert!(
        !shot.exists(),
        "a refused command line wrote {}",
        shot.display()
    );
}
