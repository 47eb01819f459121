//! Shared set-up of the device tests: every test runs on the selected device
//! (lavapipe in CI) with validation and synchronization validation on, and
//! fails on any message.
#![allow(dead_code)]

use ash::vk;
use vkao::gpu::Image;
use vkao::graph::{Access, ImageDesc};
use vkao::{Gpu, GpuConfig};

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

/// Deterministic pseudo-random floats in [lo, hi): xorshift, seeded per test.
pub fn random_f32(seed: u64, n: usize, lo: f32, hi: f32) -> Vec<f32> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            lo + (hi - lo) * ((s >> 40) as f32 / (1u64 << 24) as f32)
        })
        .collect()
}

pub fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

pub fn bytes_f32(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// An R32F image holding `values`, left in ComputeSampledRead.
pub fn r32f_input(gpu: &Gpu, name: &str, w: u32, h: u32, values: &[f32]) -> Image {
    let img = Image::new(
        gpu,
        name,
        ImageDesc::new_2d(w, h, vk::Format::R32_SFLOAT),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
    )
    .expect("create input");
    img.upload(
        &f32_bytes(values),
        Access::Nothing,
        Access::ComputeSampledRead,
    )
    .expect("upload input");
    img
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

/// A small analytic scene for device tests: a ground plane, a back wall and
/// spheres, some touching the floor and the wall (creases and contacts).
pub struct TestScene {
    pub spheres: Vec<(glam::Vec3, f32)>,
    pub wall_z: f32,
}

impl TestScene {
    pub fn new(seed: u64) -> Self {
        let r = random_f32(seed, 12, 0.0, 1.0);
        let spheres = (0..4)
            .map(|i| {
                let radius = 0.3 + 0.5 * r[i * 3];
                let x = -2.0 + 4.0 * r[i * 3 + 1];
                let z = -1.5 + 2.5 * r[i * 3 + 2];
                (glam::Vec3::new(x, radius, z), radius)
            })
            .collect();
        TestScene {
            spheres,
            wall_z: -2.0,
        }
    }

    /// Nearest hit along a ray: (distance, world normal).
    pub fn hit(&self, eye: glam::Vec3, dir: glam::Vec3) -> Option<(f32, glam::Vec3)> {
        let mut best: Option<(f32, glam::Vec3)> = None;
        let mut consider = |t: f32, n: glam::Vec3| {
            if t > 1e-4 && best.is_none_or(|(b, _)| t < b) {
                best = Some((t, n));
            }
        };
        if dir.y.abs() > 1e-8 {
            consider(-eye.y / dir.y, glam::Vec3::Y);
        }
        if dir.z.abs() > 1e-8 {
            consider((self.wall_z - eye.z) / dir.z, glam::Vec3::Z);
        }
        for &(c, r) in &self.spheres {
            let oc = eye - c;
            let b = oc.dot(dir);
            let disc = b * b - (oc.length_squared() - r * r);
            if disc >= 0.0 {
                let t = -b - disc.sqrt();
                consider(t, (eye + dir * t - c) / r);
            }
        }
        best
    }

    /// Hardware depth and world normals seen through `camera` (with its
    /// view matrix set), row-major.
    pub fn render(&self, camera: &vkao::ao::Camera, w: u32, h: u32) -> (Vec<f32>, Vec<glam::Vec3>) {
        let view = camera.view();
        let inv_view = view.inverse();
        let proj = camera.projection();
        let mut depth = Vec::with_capacity((w * h) as usize);
        let mut normals = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let (nx, ny) = vkao::ao::Camera::pixel_ndc(x, y, w, h);
                let near = inv_view.transform_point3(camera.view_position(nx, ny, 0.25));
                let (eye, dir) = if camera.is_orthographic() {
                    // Parallel rays from the near plane (what the projection can see).
                    let dir = inv_view
                        .transform_vector3(glam::Vec3::new(0.0, 0.0, camera.forward_sign()))
                        .normalize();
                    let start = camera.view_from_ndc(nx, ny, camera.forward_sign() * camera.near());
                    (inv_view.transform_point3(start), dir)
                } else {
                    let eye = inv_view.transform_point3(glam::Vec3::ZERO);
                    (eye, (near - eye).normalize())
                };
                match self.hit(eye, dir) {
                    Some((t, n)) => {
                        let p = eye + dir * t;
                        let clip = proj * view * p.extend(1.0);
                        depth.push(clip.z / clip.w);
                        normals.push(n);
                    }
                    None => {
                        depth.push(camera.sky_depth());
                        normals.push(glam::Vec3::ZERO);
                    }
                }
            }
        }
        (depth, normals)
    }
}

/// A Vulkan-style (y down) perspective looking at the test scene.
pub fn test_camera(w: u32, h: u32) -> vkao::ao::Camera {
    let mut proj = glam::Mat4::perspective_rh(1.0, w as f32 / h as f32, 0.1, 60.0);
    proj.y_axis.y = -proj.y_axis.y;
    let view = glam::Mat4::look_at_rh(
        glam::Vec3::new(0.5, 2.2, 4.5),
        glam::Vec3::new(0.0, 0.4, -0.8),
        glam::Vec3::Y,
    );
    vkao::ao::Camera::from_projection(proj)
        .unwrap()
        .with_view(view)
        .unwrap()
}

/// IEEE half from f32 (round to nearest even), for RGBA16F uploads.
pub fn f32_to_f16(v: f32) -> u16 {
    let b = v.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32 - 127 + 15;
    let man = b & 0x7f_ffff;
    if exp <= 0 {
        if exp < -10 {
            return sign;
        }
        let m = (man | 0x80_0000) >> (1 - exp);
        return sign | ((m + 0x1000) >> 13) as u16;
    }
    if exp >= 31 {
        return sign | 0x7c00;
    }
    let h = ((exp as u32) << 10) | (man >> 13);
    let round = man & 0x1fff;
    let h = if round > 0x1000 || (round == 0x1000 && (h & 1) == 1) {
        h + 1
    } else {
        h
    };
    sign | h as u16
}

#[allow(unused_imports)] // not every test binary reads half floats
pub use vkao::reference::f16_to_f32;

/// Copies an image (often a transient) into the caller's image, all layers
/// of mip 0, and exports it for readback.
pub fn copy_out(
    g: &mut vkao::graph::FrameGraph<'_>,
    src: vkao::graph::ImageHandle,
    dst: &Image,
) -> vkao::graph::ImageHandle {
    use vkao::graph::*;
    let d = dst.desc();
    let o = g.import_image("readback", dst.import(Access::Nothing));
    let mut p = g.add_pass("copy out", QueueClass::Graphics);
    p.read_range(src, Access::TransferSrc, Subresources::mip(0));
    let o = p.write(o, Access::TransferDst);
    p.record(move |ctx| {
        let (s, t) = (ctx.image(src)?, ctx.image(o)?);
        let layers = vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: d.array_layers,
        };
        let region = vk::ImageCopy {
            src_subresource: layers,
            dst_subresource: layers,
            extent: d.extent,
            ..Default::default()
        };
        unsafe {
            ctx.device().cmd_copy_image(
                ctx.command_buffer(),
                s,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                t,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
        Ok(())
    });
    export_for_readback(g, o);
    o
}

/// Leaves `image` in TRANSFER_SRC on the family that last used it, where
/// `Image::download` reads it.
pub fn export_for_readback(g: &mut vkao::graph::FrameGraph<'_>, image: vkao::graph::ImageHandle) {
    g.export_image(
        image,
        vkao::graph::ExportState {
            access: Access::TransferSrc,
            queue_family: None,
        },
    );
}

/// A D32_SFLOAT depth image holding `hw` (row-major), left in ComputeSampledRead.
pub fn d32_depth(gpu: &Gpu, hw: &[f32], w: u32, h: u32) -> Image {
    let img = Image::new(
        gpu,
        "depth",
        ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
    )
    .expect("create depth");
    img.upload(&f32_bytes(hw), Access::Nothing, Access::ComputeSampledRead)
        .expect("upload depth");
    img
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

/// Imports the engine's `depth` (sampled) and `out` (contents discarded)
/// into `g` and names them as the inputs of an AO chain that rebuilds its
/// normals from depth, on the async-compute lane.
pub fn depth_only_inputs(
    g: &mut vkao::graph::FrameGraph<'_>,
    depth: &Image,
    out: &Image,
    camera: vkao::ao::Camera,
    frame: u32,
) -> vkao::ao::AoInputs {
    vkao::ao::AoInputs {
        depth: g.import_image("depth", depth.import(Access::ComputeSampledRead)),
        normals: None,
        camera,
        output: g.import_image("ao", out.import(Access::Nothing)),
        frame,
        queue: vkao::graph::QueueClass::AsyncCompute,
    }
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

/// The whole device name (driver and compiler versions included, which
/// change floating-point results) as a file-name part: results that depend
/// on the device are kept per device.
pub fn device_slug(gpu: &Gpu) -> String {
    gpu.info()
        .name
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .collect::<Vec<_>>()
        .join("-")
        .to_lowercase()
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
