//! The tools against hostile inputs and outputs: links and special files
//! in an output folder, special files as inputs, degenerate scores and
//! sizes, reports that are not reports, and the exit codes and one-line
//! messages each refusal must give. Each case once did harm (a device node
//! replaced, a hang, an abort, a perfect score for NaN); README
//! "Robustness" lists them.

use crate::common;

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// The cheapest run of a tool: one 16x16 frame of SSAO low.
const ONE_SMALL_FRAME: [&str; 6] = [
    "--size",
    "16x16",
    "--frames",
    "1",
    "--technique",
    "ssao:low",
];

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vkao-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn fifo(path: &Path) {
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
}

/// Runs `cmd`, killing it after `limit`: a tool that hangs on an input
/// fails the test instead of the suite. Output is collected on a thread,
/// so a full pipe cannot stall the child.
fn within(cmd: &mut Command, limit: Duration) -> Output {
    let child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(child.wait_with_output());
    });
    match receive.recv_timeout(limit) {
        Ok(output) => output.unwrap(),
        Err(_) => {
            unsafe { libc::kill(pid, libc::SIGKILL) };
            panic!("{cmd:?} still ran after {limit:?}");
        }
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A link in `--out` where a picture goes is refused before anything is
/// rendered, and neither the link nor what it names changes: a link to a
/// special file (once replaced by a PNG, which as root replaced
/// /dev/null) and a link to a file outside the folder.
#[test]
fn links_in_the_output_folder_are_refused_and_left_alone() {
    let headless = common::example_binary("headless");
    let dir = scratch("links");
    let out = dir.join("out");
    std::fs::create_dir(&out).unwrap();
    fifo(&dir.join("device"));
    std::fs::write(dir.join("victim.txt"), b"keep me").unwrap();
    for (link, target) in [
        ("ssao.png", "../device"),
        ("contact_sheet.png", "../victim.txt"),
    ] {
        let path = out.join(link);
        std::os::unix::fs::symlink(target, &path).unwrap();
        let mut cmd = Command::new(&headless);
        cmd.args(ONE_SMALL_FRAME).arg("--out").arg(&out);
        let o = within(&mut cmd, Duration::from_secs(120));
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(
            e.contains(&path.display().to_string()) && e.contains("symbolic link"),
            "{e}"
        );
        assert!(std::fs::symlink_metadata(&path)
            .unwrap()
            .file_type()
            .is_symlink());
        std::fs::remove_file(&path).unwrap();
    }
    assert!(std::fs::symlink_metadata(dir.join("device"))
        .unwrap()
        .file_type()
        .is_fifo());
    assert_eq!(std::fs::read(dir.join("victim.txt")).unwrap(), b"keep me");
    assert!(
        std::fs::read_dir(&out).unwrap().next().is_none(),
        "nothing was written"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A FIFO as `--scene`, `--compare` or `--score` hung until killed, and
/// /dev/zero as `--scene` or `--compare` read until memory ran out: each is
/// refused at once, naming the path.
#[test]
fn special_files_as_inputs_are_refused_at_once() {
    let dir = scratch("inputs");
    let pipe = dir.join("scene.obj");
    fifo(&pipe);
    // Through a link with the name a scene needs.
    let zero = dir.join("zero.obj");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let cases: [(&str, Vec<String>, PathBuf); 5] = [
        ("headless", vec!["--scene".into()], pipe.clone()),
        ("headless", vec!["--scene".into()], zero.clone()),
        (
            "bench",
            vec!["--size".into(), "16x16".into(), "--compare".into()],
            pipe.clone(),
        ),
        (
            "bench",
            vec!["--size".into(), "16x16".into(), "--compare".into()],
            "/dev/zero".into(),
        ),
        (
            "quality",
            vec![
                "--size".into(),
                "16x16".into(),
                "--spp".into(),
                "1".into(),
                "--score".into(),
            ],
            pipe.clone(),
        ),
    ];
    for (tool, args, input) in cases {
        let mut cmd = Command::new(common::example_binary(tool));
        cmd.args(&args).arg(&input);
        if tool == "bench" {
            cmd.args(["--technique", "ssao:low", "--frames", "1"]);
        } else {
            cmd.arg("--out").arg(dir.join(format!("out-{tool}")));
        }
        let o = within(&mut cmd, Duration::from_secs(60));
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{tool} {input:?}: {e}");
        assert!(
            e.contains(&input.display().to_string()) && e.contains("not a regular file"),
            "{tool} {input:?}: {e}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `--out` that cannot be written is found before the work: with 4096
/// samples at 1920x1080 the trace would take hours, so finishing at once
/// shows nothing was traced.
#[test]
fn an_unwritable_out_is_found_before_the_work() {
    let dir = scratch("unwritable");
    std::fs::write(dir.join("file"), b"").unwrap();
    let out = dir.join("file").join("out");
    let mut cmd = Command::new(common::example_binary("quality"));
    cmd.args(["--size", "1920x1080", "--spp", "4096", "--out"])
        .arg(&out);
    let o = within(&mut cmd, Duration::from_secs(60));
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("output folder") && e.contains(&out.display().to_string()),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Every score equal (a radius too small to occlude anything) once made
/// the plot's tick step 1e-9 dB and its ticks filled memory: now the run
/// finishes and the plot is a small file.
#[test]
fn quality_with_every_score_equal_plots_a_small_svg() {
    let dir = scratch("flat");
    let mut cmd = Command::new(common::example_binary("quality"));
    cmd.args([
        "--radius", "0.00001", "--size", "32x18", "--spp", "1", "--out",
    ])
    .arg(&dir);
    let o = within(&mut cmd, Duration::from_secs(300));
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::metadata(dir.join("quality_vs_cost.svg"))
        .unwrap()
        .len();
    assert!(svg < 200_000, "the plot is {svg} bytes");
    std::fs::remove_dir_all(&dir).ok();
}

/// Sizes inside the documented range whose aspect is extreme: the sheet
/// stays bounded (1x16384 once asked for 32 GB) and tall enough for its
/// labels (320x4 drew them over each other).
#[test]
fn contact_sheets_stay_bounded_whatever_the_aspect() {
    let headless = common::example_binary("headless");
    for size in ["1x16384", "320x4"] {
        let out = scratch(&format!("sheet-{size}"));
        let mut cmd = Command::new(&headless);
        cmd.args([
            "--size",
            size,
            "--frames",
            "1",
            "--technique",
            "ssao:low",
            "--out",
        ])
        .arg(&out);
        let o = within(&mut cmd, Duration::from_secs(300));
        assert!(o.status.success(), "{size}: {}", stderr(&o));
        let (w, h) = image::image_dimensions(out.join("contact_sheet.png")).unwrap();
        assert!(w <= 2048 && h <= 2048, "{size}: a {w}x{h} sheet");
        assert!(h >= 18, "{size}: a {w}x{h} sheet has no room for a label");
        std::fs::remove_dir_all(&out).ok();
    }
}

/// `--score` reads a grey image, or vkao's RGBA convention (colour 0, the
/// visibility in alpha), by one rule; a colour image is refused, and so is
/// a NaN pixel (which once scored a perfect 99 dB).
#[test]
fn score_reads_grey_or_alpha_and_refuses_colour_and_nan() {
    let dir = scratch("score");
    let quality = common::example_binary("quality");
    let (w, h) = (32u32, 18u32);
    let grey: Vec<u8> = (0..w * h).map(|i| (i * 7 % 256) as u8).collect();
    image::GrayImage::from_raw(w, h, grey.clone())
        .unwrap()
        .save(dir.join("grey.png"))
        .unwrap();
    let alpha: Vec<u8> = grey.iter().flat_map(|&v| [0, 0, 0, v]).collect();
    image::RgbaImage::from_raw(w, h, alpha)
        .unwrap()
        .save(dir.join("alpha.png"))
        .unwrap();
    let colour: Vec<u8> = grey.iter().flat_map(|&v| [v, 255 - v, 0]).collect();
    image::RgbImage::from_raw(w, h, colour)
        .unwrap()
        .save(dir.join("colour.png"))
        .unwrap();
    let mut nan = vec![0.5f32; (w * h * 3) as usize];
    nan[3 * 40..3 * 41].fill(f32::NAN);
    image::Rgb32FImage::from_raw(w, h, nan)
        .unwrap()
        .save(dir.join("nan.exr"))
        .unwrap();
    let score = |file: &str| {
        let mut cmd = Command::new(&quality);
        cmd.args(["--size", "32x18", "--spp", "1", "--json"])
            .arg("--out")
            .arg(dir.join("out"))
            .arg("--score")
            .arg(dir.join(file));
        within(&mut cmd, Duration::from_secs(300))
    };
    let psnr = |o: &Output| -> f64 {
        assert!(o.status.success(), "{}", stderr(o));
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let row = doc["results"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["technique"] == "external")
            .cloned()
            .unwrap_or_else(|| panic!("no row for the scored image: {doc}"));
        row["psnr_db"].as_f64().unwrap()
    };
    let (g, a) = (psnr(&score("grey.png")), psnr(&score("alpha.png")));
    assert_eq!(g, a, "the alpha convention reads the same visibility");
    for (file, says) in [
        ("colour.png", "red, green and blue differ"),
        ("nan.exr", "pixel (8, 1)"),
    ] {
        let o = score(file);
        let e = stderr(&o);
        assert!(!o.status.success() && e.contains(says), "{file}: {e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A report that is not one `bench --json` wrote is refused naming the
/// field: it once compared as "0x0" with every row new, printed +inf% for
/// a zero ratio and took the first of two equal rows.
#[test]
fn bench_compare_refuses_what_is_not_a_bench_report() {
    let bench = common::example_binary("bench");
    let dir = scratch("compare");
    let row = |ratio: &str| {
        format!(
            r#"{{"technique":"ssao","quality":"low","median_ms":1.0,"ratio_to_floor":{ratio}}}"#
        )
    };
    // A report measured at 64x36 with a floor of `floor` ms and these rows.
    let report = |floor: &str, rows: &[String]| {
        format!(
            r#"{{"floor_ms":{floor},"size":[64,36],"results":[{}]}}"#,
            rows.join(",")
        )
    };
    let cases = [
        (report("1", &[]), "results"),
        (
            format!(r#"{{"floor_ms":1,"results":[{}]}}"#, row("2")),
            "size",
        ),
        (report("1", &[row("0")]), "results[0].ratio_to_floor"),
        (report("1", &[row("-1")]), "results[0].ratio_to_floor"),
        (report("1e-300", &[row("2")]), "floor_ms"),
        (
            report("1", &[row("2"), row("3")]),
            "results[1] repeats ssao low",
        ),
    ];
    for (i, (text, says)) in cases.iter().enumerate() {
        let path = dir.join(format!("report{i}.json"));
        std::fs::write(&path, text).unwrap();
        let mut cmd = Command::new(&bench);
        cmd.args(ONE_SMALL_FRAME).arg("--compare").arg(&path);
        let o = within(&mut cmd, Duration::from_secs(60));
        let e = stderr(&o);
        assert!(!o.status.success() && e.contains(says), "{text}: {e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Wrong command lines are usage errors (status 2, one line naming the
/// flag), found before any work.
#[test]
fn wrong_command_lines_are_one_line_usage_errors_before_any_work() {
    let refused = |tool: &str, args: &[&str], needle: &str| {
        common::assert_refused(&common::example_binary(tool), tool, args, needle)
    };
    refused("headless", &["--scene", "bogus"], "--scene \"bogus\"");
    refused("headless", &["--scene", "room\nnext"], "room\\nnext");
    let e = refused("headless", &["--technique", "gtao\n:high"], "--technique");
    assert!(e.contains("gtao\\n"), "{e}");
    refused("embed", &["--out", "lit.txt"], ".png");
    refused("embed", &["--out", "lit"], ".png");
    refused(
        "viewer",
        &["--frames", "1", "--screenshot", "shot.jpg"],
        ".png",
    );
    refused("bench", &["--size", "9000x1", "--scaling"], "--scaling");
}

/// Failures after the command line name what the user gave: the camera
/// flags, the device asked for (not an environment variable that is not
/// set), a validation setting that is neither yes nor no; and a full
/// stdout fails the conformance runner as it fails every tool.
#[test]
fn failures_name_what_the_user_gave() {
    let headless = common::example_binary("headless");
    let run = |cmd: &mut Command| within(cmd, Duration::from_secs(120));
    let o = run(Command::new(&headless)
        .args(ONE_SMALL_FRAME)
        .args(["--eye", "1e38,1e38,1e38"]));
    assert!(
        !o.status.success() && stderr(&o).contains("--eye"),
        "{}",
        stderr(&o)
    );
    for value in ["y", "2", "enable"] {
        let o = run(Command::new(&headless)
            .args(ONE_SMALL_FRAME)
            .env("VKAO_VALIDATION", value));
        let e = stderr(&o);
        assert!(
            !o.status.success() && e.contains("VKAO_VALIDATION"),
            "{value}: {e}"
        );
    }
    let runner = PathBuf::from(env!("CARGO_BIN_EXE_vkao-conformance"));
    let dir = scratch("runner");
    let o = run(Command::new(&runner)
        .args(["--device", "nonexistent", "--out"])
        .arg(&dir)
        .env_remove("VKAO_DEVICE"));
    let e = stderr(&o);
    assert!(
        !o.status.success() && e.contains("'nonexistent'") && !e.contains("VKAO_DEVICE"),
        "{e}"
    );
    let full = std::fs::File::options()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = Command::new(&runner)
        .args(["--filter", "ssao", "--out"])
        .arg(&dir)
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("standard output"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).ok();
}
