//! The examples' cameras as a user sets them: an eye placed inside a large
//! scene (whose default planes frame it from afar) and the default camera of
//! a tiny mesh kept as it is, through the headless and quality examples.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vkao-cameras-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An axis-aligned box as OBJ lines, its vertices numbered from `base + 1`.
fn box_lines(lo: [f64; 3], hi: [f64; 3], base: usize) -> String {
    let mut s = String::new();
    for i in 0..8 {
        let c = |axis: usize| {
            if i >> axis & 1 == 0 {
                lo[axis]
            } else {
                hi[axis]
            }
        };
        s += &format!("v {:e} {:e} {:e}\n", c(0), c(1), c(2));
    }
    // Outward counter-clockwise quads of the cube with corner i = xyz bits.
    for f in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        let f = f.map(|i| (i + base).to_string());
        s += &format!("f {}\n", f.join(" "));
    }
    s
}

/// A 400×400 ground at y = 0 with boxes about the origin, one 3 tall so an
/// eye at y = 2.2 is inside the scene's bounds.
fn large_ground_obj() -> String {
    let mut s = String::from("v -200 0 -200\nv 200 0 -200\nv 200 0 200\nv -200 0 200\nf 1 4 3 2\n");
    for (k, (x, z, h)) in [
        (-1.5, 0.0, 1.0),
        (0.0, 0.0, 1.0),
        (1.5, 0.0, 1.0),
        (0.0, 3.0, 3.0),
    ]
    .into_iter()
    .enumerate()
    {
        s += &box_lines([x - 0.5, 0.0, z - 0.5], [x + 0.5, h, z + 0.5], 4 + 8 * k);
    }
    s
}

fn run(example: &str, args: &[&str]) -> String {
    let o = Command::new(common::example_binary(example))
        .args(args)
        .env("VKAO_VALIDATION", "1")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{example} {args:?}: exit {:?}\n{stdout}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

/// Hardware depth from the headless example's G-buffer dump.
fn depth(dump: &Path) -> Vec<f32> {
    image::open(dump.join("depth.exr"))
        .unwrap()
        .into_rgb32f()
        .pixels()
        .map(|p| p.0[0])
        .collect()
}

fn number(json: &str, key: &str) -> f64 {
    let at = json
        .find(&format!("\"{key}\": "))
        .unwrap_or_else(|| panic!("{key} in {json}"))
        + key.len()
        + 4;
    json[at..]
        .split([',', '}'])
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

#[test]
fn an_eye_inside_a_large_scene_sees_it() {
    let out = out_dir("large");
    let obj = out.join("ground.obj");
    std::fs::write(&obj, large_ground_obj()).unwrap();
    let obj = obj.to_str().unwrap();
    let (dump, images) = (out.join("gbuffer"), out.join("ao"));
    let (w, h) = (96usize, 64usize);
    let camera = [
        "--scene",
        obj,
        "--mesh-as-is",
        "--eye",
        "0,2.2,-4",
        "--target",
        "0,0.5,0",
        "--size",
        "96x64",
    ];
    let stdout = run(
        "headless",
        &[
            &camera[..],
            &[
                "--technique",
                "ssao",
                "--json",
                "--out",
                images.to_str().unwrap(),
                "--dump-gbuffer",
                dump.to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    let report: serde_json::Value = serde_json::from_str(&stdout).expect("headless --json is JSON");
    assert_eq!(
        report["validation"],
        serde_json::json!({"enabled": true, "errors": 0, "warnings": 0}),
        "{stdout}"
    );
    let depth = depth(&dump);
    let sky = depth.iter().filter(|&&d| d <= 0.0).count();
    assert!(
        sky < w * h / 2,
        "{sky} of {} pixels are sky: the ground and boxes are clipped away",
        w * h
    );
    // Occlusion where the boxes meet the ground and each other.
    let ao = image::open(images.join("ssao.png")).unwrap().to_luma8();
    let dark = ao.pixels().filter(|p| p.0[0] < 200).count();
    assert!(dark > 30, "{dark} occluded pixels: the boxes do not show");
    let json = std::fs::read_to_string(dump.join("camera.json")).unwrap();
    // Not the default planes', which frame the whole ground from afar.
    assert!(number(&json, "near") < 1.0, "{json}");

    // The quality tool masks sky and silhouettes; most of the view is ground.
    let json = run(
        "quality",
        &[
            &camera[..],
            &[
                "--spp",
                "4",
                "--json",
                "--out",
                out.join("quality").to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    let masked = number(&json, "masked_pixels") as usize;
    assert!(masked < w * h / 2, "{masked} of {} pixels masked", w * h);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_tiny_mesh_kept_as_is_renders_from_its_default_camera() {
    let out = out_dir("tiny");
    let obj = out.join("tiny.obj");
    // 1e-10 across: the default eye stands about 2e-10 from its target.
    std::fs::write(&obj, box_lines([0.0; 3], [1e-10; 3], 0)).unwrap();
    let dump = out.join("gbuffer");
    run(
        "headless",
        &[
            "--scene",
            obj.to_str().unwrap(),
            "--mesh-as-is",
            "--technique",
            "ssao",
            "--size",
            "64x48",
            "--out",
            out.join("ao").to_str().unwrap(),
            "--dump-gbuffer",
            dump.to_str().unwrap(),
        ],
    );
    let depth = depth(&dump);
    let covered = depth.iter().filter(|&&d| d > 0.0 && d <= 1.0).count();
    // Framed with a 10% margin, the box fills a good part of the view.
    assert!(
        covered > depth.len() / 10,
        "the box covers {covered} of {} pixels",
        depth.len()
    );

    // An error blames only the flags given: here --eye, on the default target.
    let o = Command::new(common::example_binary("headless"))
        .args(["--scene", obj.to_str().unwrap(), "--mesh-as-is"])
        .args(["--eye", "5e-11,5e-11,5e-11", "--out"])
        .arg(out.join("bad"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "an eye on the target must fail");
    assert!(
        stderr.contains("--eye")
            && stderr.contains("default target")
            && !stderr.contains("same point"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&out).ok();
}
