//! The tools on a disk that fills up: every output is written whole or not
//! at all, and the run fails naming the file it could not write. The limit
//! on file size (`ulimit -f`, SIGXFSZ ignored so writes fail with EFBIG)
//! stands in for a full filesystem; unlike permission bits it also stops
//! root, who runs CI.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vkao-writes-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `exe args...` with files limited to `blocks` × 512 bytes. Stdout and
/// stderr are pipes, which the limit does not touch.
fn limited(blocks: u32, exe: &Path) -> Command {
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg(format!("trap '' XFSZ; ulimit -f {blocks}; exec \"$@\""))
        .arg("sh")
        .arg(exe);
    c
}

fn files(dir: &Path) -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                e.metadata().unwrap().len(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn headless_on_a_full_disk_fails_naming_the_file_and_leaves_no_partial_file() {
    let headless = common::example_binary("headless");
    let out = scratch("full");
    let o = limited(0, &headless)
        .args(["--size", "64x40", "--technique", "ssao:low"])
        .args(["--frames", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    let first = out.join("ssao.png");
    assert!(
        stderr.contains(&format!("writing '{}'", first.display())),
        "the error must name the file: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(
        files(&out),
        [],
        "neither an empty PNG nor a temporary file may remain"
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_disk_filling_up_part_way_keeps_the_files_written_and_names_the_first_that_failed() {
    let headless = common::example_binary("headless");
    let out = scratch("part");
    let dump = out.join("gbuffer");
    // 64 KiB a file: the AO pictures fit (the contact sheet, its tiles at
    // least 160 pixels wide, about 30 KiB), the 120 KiB float EXRs do not.
    let o = limited(128, &headless)
        .args(["--size", "128x80", "--technique", "ssao:low"])
        .args(["--frames", "1", "--out"])
        .arg(&out)
        .arg("--dump-gbuffer")
        .arg(&dump)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    let exr = dump.join("depth.exr");
    assert!(
        stderr.contains(&format!("writing '{}'", exr.display())),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(
        files(&dump),
        [],
        "no truncated depth.exr, no temporary file"
    );
    for f in ["ssao.png", "contact_sheet.png"] {
        let img = image::open(out.join(f));
        assert!(img.is_ok(), "{f} must be complete: {img:?}");
    }
    std::fs::remove_dir_all(&out).ok();
}
