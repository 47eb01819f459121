//! Every example's command line follows one convention (examples/common/
//! args.rs): `--help` on stdout with status 0 and every flag in it, a usage
//! error as one line on stderr naming the flag with status 2 and nothing
//! written, flags that do not apply refused, and JSON that parses whatever
//! characters its paths hold.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

/// Each tool and the flags its help must list.
const TOOLS: [(&str, &[&str]); 6] = [
    (
        "bench",
        &[
            "--size",
            "--frames",
            "--floor-frames",
            "--lanes",
            "--scene",
            "--technique",
            "--scaling",
            "--compare",
            "--json",
            "--help",
        ],
    ),
    ("headless", HEADLESS_FLAGS),
    ("quality", QUALITY_FLAGS),
    ("capture", CAPTURE_FLAGS),
    ("viewer", VIEWER_FLAGS),
    ("embed", EMBED_FLAGS),
];

const HEADLESS_FLAGS: &[&str] = &[
    "--technique",
    "--blur",
    "--gtao-mode",
    "--size",
    "--scene",
    "--mesh-as-is",
    "--eye",
    "--target",
    "--fov-y",
    "--lanes",
    "--frames",
    "--out",
    "--dump-gbuffer",
    "--json",
    "--help",
];
const QUALITY_FLAGS: &[&str] = &[
    "--scene",
    "--mesh-as-is",
    "--size",
    "--spp",
    "--radius",
    "--eye",
    "--target",
    "--fov-y",
    "--score",
    "--out",
    "--falloff",
    "--save-ao",
    "--set",
    "--json",
    "--help",
];
const CAPTURE_FLAGS: &[&str] = &["--technique", "--scene", "--size", "--help"];
const VIEWER_FLAGS: &[&str] = &[
    "--scene",
    "--size",
    "--technique",
    "--frames",
    "--screenshot",
    "--resize-at",
    "--keys",
    "--help",
];
const EMBED_FLAGS: &[&str] = &["--technique", "--mode", "--frames", "--out", "--help"];

/// An empty folder to run a tool in, so anything it writes shows.
fn empty_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vkao-cli-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn help_goes_to_stdout_with_status_0_and_lists_every_flag() {
    for (tool, flags) in TOOLS {
        for help in ["--help", "-h"] {
            let o = Command::new(common::example_binary(tool))
                .arg(help)
                .output()
                .unwrap();
            let stdout = String::from_utf8_lossy(&o.stdout);
            assert_eq!(o.status.code(), Some(0), "{tool} {help}: {stdout}");
            assert!(o.stderr.is_empty(), "{tool} {help} wrote to stderr");
            assert!(stdout.contains("Usage: "), "{tool} {help}: {stdout}");
            for flag in flags {
                assert!(
                    stdout.contains(&format!("{flag} ")) || stdout.contains(&format!("{flag}\n")),
                    "{tool} {help} does not list {flag}:\n{stdout}"
                );
            }
        }
    }
}

#[test]
fn a_bad_flag_is_one_line_naming_it_with_status_2_and_nothing_written() {
    for (tool, _) in TOOLS {
        let dir = empty_dir(tool);
        for args in [
            &["--no-such-flag"][..],
            &["--size", "640by480"][..],
            &["--technique", "nosuch"][..],
        ] {
            let o = Command::new(common::example_binary(tool))
                .args(args)
                .current_dir(&dir)
                .output()
                .unwrap();
            // A tool without the flag refuses it as unknown; one with it,
            // its value: either way the line names the flag.
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{tool} {args:?}: {stderr}");
            assert_eq!(stderr.lines().count(), 1, "{tool} {args:?}: {stderr}");
            assert!(
                stderr.starts_with(&format!("{tool}: "))
                    && stderr.contains(args[0])
                    && stderr.trim_end().ends_with("see --help"),
                "{tool} {args:?}: {stderr}"
            );
            assert!(o.stdout.is_empty(), "{tool} {args:?} printed results");
            assert!(
                entries(&dir).is_empty(),
                "{tool} {args:?} wrote {:?}",
                entries(&dir)
            );
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn bench_json_parses_and_carries_a_scene_path_with_odd_characters() {
    let dir = empty_dir("bench-json");
    // A quote, a backslash, a control character and a non-ASCII letter.
    let odd = dir.join("odd \"dir\\\u{1} é");
    std::fs::create_dir_all(&odd).unwrap();
    let obj = odd.join("pyramid.obj");
    std::fs::write(
        &obj,
        "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv 0 1 0\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\nf 1 3 2\nf 1 4 3\n",
    )
    .unwrap();
    let o = Command::new(common::example_binary("bench"))
        .args([
            "--size",
            "32x32",
            "--frames",
            "1",
            "--technique",
            "ssao:low",
            "--json",
            "--scene",
        ])
        .arg(&obj)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("bench --json parses");
    assert_eq!(doc["scene"].as_str(), obj.to_str(), "{doc}");
    assert_eq!(doc["results"].as_array().map(Vec::len), Some(1), "{doc}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn quality_json_parses_and_carries_an_output_folder_with_odd_characters() {
    let dir = empty_dir("quality-json");
    let out = dir.join("odd \"dir\\\u{1} é");
    let o = Command::new(common::example_binary("quality"))
        .args(["--size", "16x16", "--spp", "1", "--json", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("quality --json parses");
    let sheet = out.join("error_sheet.png");
    assert_eq!(doc["error_sheet"].as_str(), sheet.to_str(), "{doc}");
    assert!(sheet.exists() && out.join("quality_vs_cost.svg").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mesh_as_is_with_a_built_in_scene_is_refused_before_anything_is_written() {
    let dir = empty_dir("as-is");
    for tool in ["headless", "quality"] {
        let o = Command::new(common::example_binary(tool))
            .args(["--scene", "room", "--mesh-as-is", "--out"])
            .arg(dir.join(tool))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{tool}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{tool}: {stderr}");
        assert!(
            stderr.contains("--mesh-as-is") && stderr.contains("'room'"),
            "{tool}: {stderr}"
        );
        assert!(entries(&dir).is_empty(), "{tool} wrote {:?}", entries(&dir));
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_flag_is_never_taken_as_the_value_of_the_flag_before_it() {
    // `--out --json` used to make a folder named "--json".
    let dir = empty_dir("flag-as-value");
    for tool in ["headless", "quality"] {
        let o = Command::new(common::example_binary(tool))
            .args(["--out", "--json"])
            .current_dir(&dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{tool}: {stderr}");
        assert!(stderr.contains("--out"), "{tool}: {stderr}");
        assert!(entries(&dir).is_empty(), "{tool} wrote {:?}", entries(&dir));
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(feature = "shaderc")]
#[test]
fn vkao_shaders_prints_help_instead_of_regenerating() {
    let o = Command::new(env!("CARGO_BIN_EXE_vkao-shaders"))
        .arg("--help")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains("Usage: vkao-shaders") && !stdout.contains("module(s)"),
        "{stdout}"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_vkao-shaders"))
        .arg("--bogus")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
}
