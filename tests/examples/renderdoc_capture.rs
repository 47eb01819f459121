//! RenderDoc reads a vkao frame like its plan: the capture example, started
//! under `renderdoccmd capture` on lavapipe, captures exactly one AO frame
//! through the in-application API; RenderDoc's Python module then replays
//! the capture headless (tests/examples/renderdoc_actions.py) and finds every pass of
//! the technique as a debug-label region, in plan order, holding its
//! dispatches, and no object vkao made without a name.
//!
//! Needs Debian's renderdoccmd and python3-renderdoc (.ci/run installs them).

use crate::common;

use std::path::Path;
use std::process::Command;

/// Debian's RenderDoc module is built for the system interpreter.
const PYTHON: &str = "/usr/bin/python3";

fn require_renderdoc() {
    let have_cmd = Command::new("renderdoccmd").arg("version").output().is_ok();
    let have_module = Command::new(PYTHON)
        .args(["-c", "import renderdoc"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(
        have_cmd && have_module,
        "this test needs RenderDoc: apt-get install renderdoccmd python3-renderdoc \
         (renderdoccmd found: {have_cmd}, {PYTHON} imports renderdoc: {have_module})"
    );
}

fn capture(technique: &str, dir: &Path) -> (std::path::PathBuf, std::path::PathBuf, String) {
    std::fs::create_dir_all(dir).unwrap();
    let exe = common::example_binary("capture");
    let template = dir.join(technique);
    let o = Command::new("renderdoccmd")
        .args(["capture", "-w", "-c"])
        .arg(&template)
        .arg(&exe)
        .args(["--technique", technique, "--size", "320x180"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        o.status.success() && stdout.contains("captured one"),
        "{technique}: capture failed\nstdout:\n{stdout}\nstderr:\n{stderr}"
    );
    let rdc = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.extension().is_some_and(|x| x == "rdc")
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with(technique))
        })
        .unwrap_or_else(|| panic!("{technique}: no .rdc in {}\n{stdout}", dir.display()));
    assert!(
        stdout.contains(&rdc.display().to_string()),
        "{technique}: the example did not say where the capture went:\n{stdout}"
    );
    let passes = rdc.with_extension("passes.txt");
    assert!(passes.exists(), "{} is missing", passes.display());
    (rdc, passes, stdout)
}

/// Replays `rdc` with the checker against `passes`. The checker always says
/// why it fails; a replay that ends without a word (seen in 2 of 20 full
/// runs: RenderDoc's replay of a lavapipe capture dying in the Python
/// module) is run again, up to three times, each retry logged, so a CI run
/// fails on a capture that does not read like the plan and not on that.
fn replay(rdc: &Path, passes: &Path) -> std::process::Output {
    let run = || {
        Command::new(PYTHON)
            .arg(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/tests/examples/renderdoc_actions.py"
            ))
            .arg(rdc)
            .arg(passes)
            .output()
            .unwrap()
    };
    let mut o = run();
    for attempt in 2..=3 {
        if o.status.success() || !o.stdout.is_empty() || !o.stderr.is_empty() {
            break;
        }
        eprintln!(
            "renderdoc replay of {} ended with {:?} and no output; replaying again (attempt {attempt} of 3)",
            rdc.display(),
            o.status
        );
        // Time for a capture file still being written, should that be it.
        std::thread::sleep(std::time::Duration::from_millis(500));
        o = run();
    }
    o
}

#[test]
fn every_pass_is_a_label_region_in_plan_order_for_every_technique() {
    require_renderdoc();
    let dir = std::env::temp_dir().join(format!("vkao-renderdoc-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for technique in common::NAMES {
        let (rdc, passes, _) = capture(technique.name(), &dir);
        let listed = std::fs::read_to_string(&passes).unwrap();
        assert!(
            listed.lines().count() >= 2,
            "{technique}: implausible pass list:\n{listed}"
        );
        let o = replay(&rdc, &passes);
        assert!(
            o.status.success(),
            "{technique}: the capture does not read like the plan:\n{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // The checker can fail: the same capture against the plan order
    // reversed, and against a pass the frame never ran.
    let (rdc, passes, _) = capture("gtao", &dir.join("negative"));
    let listed = std::fs::read_to_string(&passes).unwrap();
    let reversed: Vec<&str> = listed.lines().rev().collect();
    for (what, list) in [
        ("reversed", reversed.join("\n")),
        ("extra pass", format!("{listed}gtao pass that never ran\n")),
    ] {
        let bad = dir.join("negative").join("bad.passes.txt");
        std::fs::write(&bad, list).unwrap();
        let o = replay(&rdc, &bad);
        // Refused by the checker itself, which says why; not a crash.
        assert!(
            !o.status.success()
                && String::from_utf8_lossy(&o.stderr).contains("renderdoc_actions:"),
            "the checker accepted a {what} pass list: {:?}\n{}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_renderdoc_the_example_says_how_to_start_it() {
    let o = Command::new(common::example_binary("capture"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "it must fail without RenderDoc");
    assert!(
        stderr.contains("renderdoccmd capture") && stderr.lines().count() == 1,
        "expected one line naming renderdoccmd, got:\n{stderr}"
    );
}

/// The command line is checked before RenderDoc is looked for: help goes
/// to stdout with status 0, and a refused flag (the old `--quality`, now
/// part of `--technique technique:preset`) is one line with status 2.
#[test]
fn the_capture_checks_its_command_line_first() {
    let exe = common::example_binary("capture");
    let help = Command::new(&exe).arg("--help").output().unwrap();
    let text = String::from_utf8_lossy(&help.stdout);
    assert_eq!(help.status.code(), Some(0), "{text}");
    assert!(
        text.contains("TECHNIQUE[:PRESET]") && text.contains("renderdoccmd"),
        "{text}"
    );
    for (args, needle) in [
        (&["--quality", "high"][..], "--quality"),
        (&["--technique", "gtao:nope"][..], "not a preset of gtao"),
        (&["--scene", "bunny.obj"][..], "built-in scene"),
    ] {
        common::assert_refused(&exe, "capture", args, needle);
    }
}
