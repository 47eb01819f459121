//! The `vkao-conformance` binary as a driver team would run it: help and
//! usage errors by the examples' convention, a filtered run that writes
//! both reports into a folder with odd characters in its name, and JSON
//! that parses.

#![cfg(feature = "runner")]

use std::process::Command;

fn runner() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vkao-conformance"))
}

#[test]
fn the_runner_prints_help_and_refuses_bad_flags_in_one_line() {
    let o = runner().arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{help}");
    for flag in ["--device ", "--out ", "--filter ", "--quiet", "--help"] {
        assert!(help.contains(flag), "--help lacks {flag}:\n{help}");
    }
    for (args, names) in [
        (&["--bogus"][..], "--bogus"),
        (&["--filter", "no_such_module"][..], "no_such_module"),
    ] {
        let o = runner().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(
            stderr.starts_with("vkao-conformance: ") && stderr.contains(names),
            "{args:?}: {stderr}"
        );
    }
}

#[test]
fn a_filtered_run_writes_both_reports_and_its_json_parses() {
    let dir = std::env::temp_dir()
        .join(format!("vkao-runner-{}", std::process::id()))
        .join("odd \"name\\\u{1}");
    let o = runner()
        .args(["--filter", "gtao_denoise", "--quiet", "--out"])
        .arg(&dir)
        .env("VKAO_DEVICE", "llvmpipe")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(stdout.lines().count(), 1, "--quiet: {stdout}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    let modules = report["modules"].as_array().unwrap();
    assert!(!modules.is_empty());
    for m in modules {
        let name = m["module"].as_str().unwrap();
        assert!(
            name.contains("gtao_denoise"),
            "{name} is not what was asked for"
        );
        assert_eq!(m["pass"], true, "{m}");
        assert!(!m["comparisons"].as_array().unwrap().is_empty(), "{m}");
    }
    assert_eq!(report["modules_total"], modules.len());
    assert_eq!(report["modules_passed"], modules.len());
    let junit = std::fs::read_to_string(dir.join("junit.xml")).unwrap();
    assert!(
        junit.starts_with("<?xml") && junit.contains("gtao_denoise_r8"),
        "{junit}"
    );
    std::fs::remove_dir_all(dir.parent().unwrap()).ok();
}
