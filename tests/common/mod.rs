//! Shared set-up of the device tests: every test runs on the selected device
//! (lavapipe in CI) with validation and synchronization validation on, and
//! fails on any message.
#![allow(dead_code)]

use ash::vk;
use vkao::gpu::Image;
use vkao::graph::ImageDesc;
use vkao::{Gpu, GpuConfig};

/// The suite's inputs and plumbing, which the device tests use too.
#[allow(unused_imports)] // not every test binary uses all of it
pub use vkao::conformance::support::*;

/// A validated context; panics (the test fails) if none can be made.
pub fn gpu() -> Gpu {
    match Gpu::new(&GpuConfig::validated()) {
        Ok(g) => g,
        Err(e) => panic!("device tests need Vulkan with VK_LAYER_KHRONOS_validation (lavapipe: mesa-vulkan-drivers, vulkan-validationlayers): {e}"),
    }
}

/// Fails the test if validation said anything.
pub fn assert_clean(gpu: &Gpu) {
    let r = gpu.validation_log().report();
    assert!(r.is_clean(), "validation messages:\n{r}");
}

/// An R32F storage image to receive a result and be read back.
pub fn r32f_output(gpu: &Gpu, name: &str, w: u32, h: u32) -> Image {
    Image::new(
        gpu,
        name,
        ImageDesc::new_2d(w, h, vk::Format::R32_SFLOAT),
        vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::SAMPLED,
    )
    .expect("create output")
}

/// A square of side 2·half centred at `c` spanned by unit axes `u`, `v`.
pub fn quad(c: glam::Vec3, u: glam::Vec3, v: glam::Vec3, half: f32) -> vkao::scene::Mesh {
    let n = u.cross(v).normalize();
    let p = [
        c - u * half - v * half,
        c + u * half - v * half,
        c + u * half + v * half,
        c - u * half + v * half,
    ];
    vkao::scene::Mesh {
        positions: p.iter().map(|x| x.to_array()).collect(),
        normals: vec![n.to_array(); 4],
        indices: vec![0, 1, 2, 0, 2, 3],
    }
}

/// Hardware depth of a mesh scene through `camera`, from the tracer's primary hits.
pub fn raster_by_tracing(
    bvh: &vkao::reference::raytrace::Bvh,
    camera: &vkao::ao::Camera,
    w: u32,
    h: u32,
) -> Vec<f32> {
    let s = vkao::reference::raytrace::TraceSettings {
        samples: 1,
        radius: 1.0,
        seed: 0,
        threads: 0,
        falloff: vkao::ao::Falloff::Quadratic,
    };
    vkao::reference::raytrace::trace_image(bvh, camera, w, h, &s)
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if p.depth.is_infinite() {
                return camera.sky_depth();
            }
            let (nx, ny) = vkao::ao::Camera::pixel_ndc(i as u32 % w, i as u32 / w, w, h);
            let v = camera.view_from_ndc(nx, ny, camera.forward_sign() * p.depth);
            let c = camera.projection() * v.extend(1.0);
            c.z / c.w
        })
        .collect()
}

pub use vkao::ao::Techniques;

/// Every technique; tests that run each at its default preset iterate it.
pub const NAMES: [vkao::ao::Technique; 4] = vkao::ao::Technique::ALL;

/// An R16F storage image for AO, so NaN or out-of-range values survive to
/// the readback instead of being clamped by a UNORM store.
pub fn r16f_output(gpu: &vkao::Gpu, w: u32, h: u32) -> Image {
    Image::new(
        gpu,
        "ao",
        ImageDesc::new_2d(w, h, vk::Format::R16_SFLOAT),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap()
}

/// The value of a `w`-wide image at the pixel that sees world point `p`.
pub fn value_seeing(out: &[f32], camera: &vkao::ao::Camera, p: glam::Vec3, w: u32, h: u32) -> f32 {
    let (nx, ny) = camera.project(camera.view().transform_point3(p));
    let (x, y) = (
        ((nx * 0.5 + 0.5) * w as f32) as u32,
        ((ny * 0.5 + 0.5) * h as f32) as u32,
    );
    out[(y * w + x) as usize]
}

/// Ray-traced visibility of an upward-facing probe point within `radius`
/// (20 000 samples, fixed seed), the ground truth of the probe tests.
pub fn traced_probe(bvh: &vkao::reference::raytrace::Bvh, probe: glam::Vec3, radius: f32) -> f32 {
    vkao::reference::raytrace::visibility(
        bvh,
        probe,
        glam::Vec3::Y,
        &vkao::reference::raytrace::TraceSettings {
            samples: 20_000,
            radius,
            seed: 9,
            threads: 1,
            falloff: vkao::ao::Falloff::Quadratic,
        },
        1,
    )
}

/// The binary of example `name`, built now so a test never runs a stale one
/// (a plain `cargo test --test X` does not rebuild examples), with the
/// profile and features this test binary was built with.
pub fn example_binary(name: &str) -> std::path::PathBuf {
    let exe = std::env::current_exe().unwrap();
    let release = exe
        .parent()
        .and_then(|deps| deps.parent())
        .is_some_and(|profile| profile.ends_with("release"));
    let mut cmd = std::process::Command::new(env!("CARGO"));
    cmd.args(["build", "--example", name])
        .arg("--manifest-path")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml"));
    if release {
        cmd.arg("--release");
    }
    if cfg!(feature = "shaderc") {
        cmd.args(["--features", "shaderc"]);
    }
    let status = cmd.status().unwrap();
    assert!(status.success(), "building the {name} example failed");
    let path = exe
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("examples")
        .join(name);
    assert!(path.exists(), "{} is missing", path.display());
    path
}

/// A way to add one AO configuration to a graph.
pub type AddTechnique<'t> = dyn Fn(
        &mut vkao::graph::FrameGraph<'_>,
        &vkao::ao::AoInputs,
    ) -> vkao::Result<vkao::graph::ImageHandle>
    + 't;

/// Every technique, preset and variant the library offers (SSAO presets ×
/// blurs, HBAO plain and de-interleaved, GTAO presets, CACAO presets), each
/// with a name, for tests that must cover them all. The names predate the
/// technique table and key the snapshots, so they stay as they are.
pub fn every_configuration(t: &Techniques) -> Vec<(String, Box<AddTechnique<'_>>)> {
    use vkao::ao::*;
    let mut settings: Vec<(String, AoSettings)> = Vec::new();
    for q in SsaoQuality::ALL {
        for blur in Blur::ALL {
            let mut s = SsaoSettings::preset(q);
            s.blur = blur;
            settings.push((format!("ssao {q:?} {blur:?}"), AoSettings::Ssao(s)));
        }
    }
    for q in HbaoQuality::ALL {
        let dirs = q.directions();
        let mut s = HbaoSettings::preset(q);
        settings.push((format!("hbao {dirs}"), AoSettings::Hbao(s)));
        s.deinterleaved = true;
        settings.push((format!("hbao {dirs} de-interleaved"), AoSettings::Hbao(s)));
    }
    for q in GtaoQuality::ALL {
        settings.push((
            format!("gtao {q:?}"),
            AoSettings::Gtao(GtaoSettings::preset(q)),
        ));
    }
    for q in CacaoQuality::ALL {
        settings.push((
            format!("cacao {q:?}"),
            AoSettings::Cacao(CacaoSettings::preset(q)),
        ));
    }
    settings
        .into_iter()
        .map(|(name, s)| {
            let add: Box<AddTechnique<'_>> = Box::new(move |g, i| t.add(g, i, &s));
            (name, add)
        })
        .collect()
}

/// FNV-1a 64 of `bytes`: a stable fingerprint for snapshot files (std's
/// hasher may change between Rust releases).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Compares `actual` with the snapshot `tests/snapshots/NAME`, or records
/// it there when `VKAO_UPDATE_SNAPSHOTS=1`. Snapshots pin what a change must
/// not alter (plans, images, conformance errors); record them on the commit
/// before the change, then run the change against them.
pub fn assert_snapshot(name: &str, actual: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/snapshots")
        .join(name);
    if std::env::var("VKAO_UPDATE_SNAPSHOTS").as_deref() == Ok("1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, actual).unwrap();
        eprintln!("recorded snapshot {}", path.display());
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "no snapshot {} ({e}); record it with VKAO_UPDATE_SNAPSHOTS=1 on a commit whose results are known good",
            path.display()
        )
    });
    if expected != actual {
        let first = expected
            .lines()
            .zip(actual.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| expected.lines().count().min(actual.lines().count()));
        panic!(
            "{} differs from the snapshot at line {}:\n  snapshot: {:?}\n  now:      {:?}\n({} vs {} lines; VKAO_UPDATE_SNAPSHOTS=1 re-records it if the change is meant)",
            path.display(),
            first + 1,
            expected.lines().nth(first),
            actual.lines().nth(first),
            expected.lines().count(),
            actual.lines().count()
        );
    }
}

/// Runs `exe` with `args` and asserts the examples' usage-error convention:
/// status 2, nothing on stdout, and one line on stderr that starts with
/// `tool: ` and contains `needle`. Returns that line.
pub fn assert_refused<S: AsRef<std::ffi::OsStr>>(
    exe: &std::path::Path,
    tool: &str,
    args: &[S],
    needle: &str,
) -> String {
    let o = std::process::Command::new(exe).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let shown: Vec<_> = args.iter().map(|a| a.as_ref().to_string_lossy()).collect();
    assert_eq!(o.status.code(), Some(2), "{tool} {shown:?}: {stderr}");
    assert!(
        stderr.starts_with(&format!("{tool}: "))
            && stderr.contains(needle)
            && stderr.lines().count() == 1,
        "{tool} {shown:?}: expected one line naming '{needle}', got {stderr}"
    );
    assert!(o.stdout.is_empty(), "{tool} {shown:?} printed results");
    stderr
}
