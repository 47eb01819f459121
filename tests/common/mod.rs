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

/// A storage image a test writes a result to and reads back.
pub fn readback_target(gpu: &Gpu, name: &str, w: u32, h: u32, format: vk::Format) -> Image {
    Image::new(
        gpu,
        name,
        ImageDesc::new_2d(w, h, format),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .expect("create readback target")
}

/// Leaves `image` in TRANSFER_SRC on the graphics family, where
/// `Image::download` reads it, whichever lane wrote it.
pub fn export_to_graphics(
    g: &mut vkao::graph::FrameGraph<'_>,
    image: vkao::graph::ImageHandle,
    gpu: &Gpu,
) {
    g.export_image(
        image,
        vkao::graph::ExportState {
            access: vkao::graph::Access::TransferSrc,
            queue_family: Some(gpu.graphics_queue().family),
        },
    );
}

/// Runs one frame of a whole chain, `add`, from `depth` into `out` on `ex`
/// and waits for it; `out` is left where `Image::download` reads it.
pub fn execute_chain(
    ex: &mut vkao::exec::GraphExecutor,
    gpu: &Gpu,
    (depth, out): (&Image, &Image),
    camera: vkao::ao::Camera,
    add: impl FnOnce(
        &mut vkao::graph::FrameGraph<'_>,
        &vkao::ao::AoInputs,
    ) -> vkao::Result<vkao::graph::ImageHandle>,
) {
    let mut g = vkao::graph::FrameGraph::new();
    let inputs = depth_only_inputs(&mut g, depth, out, camera, 0);
    let o = add(&mut g, &inputs).expect("add the chain");
    export_to_graphics(&mut g, o, gpu);
    ex.execute(g).expect("execute");
    ex.wait_idle().expect("wait");
}

/// An 8-bit image's texels as values in 0..=1, read back from TRANSFER_SRC.
pub fn unorm8_values(image: &Image) -> Vec<f32> {
    image
        .download(vkao::graph::Access::TransferSrc)
        .expect("download")
        .iter()
        .map(|&b| b as f32 / 255.0)
        .collect()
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
    readback_target(gpu, "ao", w, h, vk::Format::R16_SFLOAT)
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

/// Side of the probe scenes' images.
pub const PROBE_SIZE: (u32, u32) = (160, 120);

/// A view of a scene with a probe point whose ray-traced visibility a
/// technique's value at that pixel is held to.
pub struct ProbeScene {
    pub name: &'static str,
    pub camera: vkao::ao::Camera,
    /// Hardware depth, [`PROBE_SIZE`].
    pub depth: Vec<f32>,
    bvh: vkao::reference::raytrace::Bvh,
    probe: glam::Vec3,
}

impl ProbeScene {
    /// The point whose visibility the scene is about.
    pub fn probe(&self) -> glam::Vec3 {
        self.probe
    }

    /// Fails unless `out` (the technique's visibility, [`PROBE_SIZE`]) at
    /// the probe is within `tolerance` of the tracer with `radius`.
    pub fn assert_matches(&self, out: &[f32], radius: f32, technique: &str, tolerance: f32) {
        let (w, h) = PROBE_SIZE;
        let got = value_seeing(out, &self.camera, self.probe, w, h);
        // The tracer with the same radius: occluders fade towards it in both.
        let truth = traced_probe(&self.bvh, self.probe, radius);
        eprintln!("{}: {technique} {got:.3}, ray traced {truth:.3}", self.name);
        assert!(
            (got - truth).abs() < tolerance,
            "{}: {technique} {got} vs ray-traced {truth}",
            self.name
        );
    }
}

/// A 400 m floor seen from (0, 3, 4) (a technique should find it open:
/// mean visibility above 0.98), then the foot of a wall (a 90° groove, where
/// a point on the floor next to it sees half the sky) and a box corner.
pub fn probe_scenes() -> (ProbeScene, [ProbeScene; 2]) {
    use glam::Vec3;
    let (w, h) = PROBE_SIZE;
    let mut proj = glam::Mat4::perspective_rh(1.2, w as f32 / h as f32, 100.0, 0.05);
    proj.y_axis.y = -proj.y_axis.y;
    let big = 200.0;
    let floor = vkao::scene::Mesh::quad(Vec3::ZERO, Vec3::X, -Vec3::Z, big);
    let wall_x = vkao::scene::Mesh::quad(Vec3::new(0.0, big, 0.0), Vec3::Z, Vec3::Y, big); // x = 0
    let wall_z = vkao::scene::Mesh::quad(Vec3::new(0.0, big, 0.0), Vec3::X, Vec3::Y, big); // z = 0
    let scene = |name, parts: &[&vkao::scene::Mesh], eye: Vec3, probe| {
        let mut mesh = vkao::scene::Mesh::new();
        for p in parts {
            mesh.append(p);
        }
        let bvh = vkao::reference::raytrace::Bvh::new(&mesh);
        let camera = vkao::ao::Camera::from_projection(proj)
            .unwrap()
            .with_view(glam::Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y))
            .unwrap();
        ProbeScene {
            name,
            camera,
            depth: raster_by_tracing(&bvh, &camera, w, h),
            bvh,
            probe,
        }
    };
    (
        scene("plane", &[&floor], Vec3::new(0.0, 3.0, 4.0), Vec3::ZERO),
        [
            scene(
                "groove",
                &[&floor, &wall_x],
                Vec3::new(3.0, 2.5, 0.0),
                Vec3::new(0.15, 0.0, 0.0),
            ),
            scene(
                "box corner",
                &[&floor, &wall_x, &wall_z],
                Vec3::new(3.0, 2.5, 3.0),
                Vec3::new(0.15, 0.0, 0.15),
            ),
        ],
    )
}

/// Mean of a visibility image.
pub fn mean(values: &[f32]) -> f32 {
    values.iter().sum::<f32>() / values.len() as f32
}
