//! Inputs and plumbing of the conformance suite, shared with the device
//! tests: seeded inputs, the analytic test scene, its camera, uploads and
//! read-backs. Failures here panic: the suite runs each case under
//! `catch_unwind` and reports a panic as that case's problem.

use crate::gpu::{Gpu, Image};
use crate::graph::{Access, ImageDesc};
use ash::vk;

/// Half floats read back, for the suite and the device tests.
pub use crate::reference::f16_to_f32;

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

/// Little-endian bytes of `v`, for uploads.
pub fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

/// Floats from little-endian bytes, for read-backs.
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

/// A small analytic scene for device tests: a ground plane, a back wall and
/// spheres, some touching the floor and the wall (creases and contacts).
pub struct TestScene {
    /// Centre and radius of each sphere.
    pub spheres: Vec<(glam::Vec3, f32)>,
    /// Where the back wall stands (world z).
    pub wall_z: f32,
}

impl TestScene {
    /// The ground, the wall and four spheres placed from `seed`.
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
    pub fn render(
        &self,
        camera: &crate::ao::Camera,
        w: u32,
        h: u32,
    ) -> (Vec<f32>, Vec<glam::Vec3>) {
        let view = camera.view();
        let inv_view = view.inverse();
        let proj = camera.projection();
        let mut depth = Vec::with_capacity((w * h) as usize);
        let mut normals = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let (nx, ny) = crate::ao::Camera::pixel_ndc(x, y, w, h);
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
pub fn test_camera(w: u32, h: u32) -> crate::ao::Camera {
    let mut proj = glam::Mat4::perspective_rh(1.0, w as f32 / h as f32, 0.1, 60.0);
    proj.y_axis.y = -proj.y_axis.y;
    let view = glam::Mat4::look_at_rh(
        glam::Vec3::new(0.5, 2.2, 4.5),
        glam::Vec3::new(0.0, 0.4, -0.8),
        glam::Vec3::Y,
    );
    crate::ao::Camera::from_projection(proj)
        .unwrap()
        .with_view(view)
        .unwrap()
}

/// IEEE half bits of an f32, for RGBA16F uploads: the reference's own
/// conversion, so uploads round as the CPU twins do.
pub use crate::reference::cacao::f32_to_f16;

/// Copies an image (often a transient) into the caller's image, all layers
/// of mip 0, and exports it for readback.
pub fn copy_out(
    g: &mut crate::graph::FrameGraph<'_>,
    src: crate::graph::ImageHandle,
    dst: &Image,
) -> crate::graph::ImageHandle {
    use crate::graph::*;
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
pub fn export_for_readback(g: &mut crate::graph::FrameGraph<'_>, image: crate::graph::ImageHandle) {
    g.export_image(
        image,
        crate::graph::ExportState {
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

/// Imports the engine's `depth` (sampled) and `out` (contents discarded)
/// into `g` and names them as the inputs of an AO chain that rebuilds its
/// normals from depth, on the async-compute lane.
pub fn depth_only_inputs(
    g: &mut crate::graph::FrameGraph<'_>,
    depth: &Image,
    out: &Image,
    camera: crate::ao::Camera,
    frame: u32,
) -> crate::ao::AoInputs {
    crate::ao::AoInputs {
        depth: g.import_image("depth", depth.import(Access::ComputeSampledRead)),
        normals: None,
        camera,
        output: g.import_image("ao", out.import(Access::Nothing)),
        frame,
        queue: crate::graph::QueueClass::AsyncCompute,
    }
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

/// The camera conventions an engine may hand vkao, all y-flipped for
/// Vulkan: standard, reversed-Z and both with an infinite far plane, then
/// orthographic and reversed orthographic (a 6-wide view at unit aspect).
pub fn camera_conventions(aspect: f32) -> Vec<(&'static str, glam::Mat4)> {
    camera_conventions_with(1.0, aspect, (0.1, 60.0), (3.0, 3.0 / aspect))
}

/// [`camera_conventions`] with field of view `fov_y`, depth range
/// `(near, far)` and orthographic half extents `(half_w, half_h)`.
pub fn camera_conventions_with(
    fov_y: f32,
    aspect: f32,
    (near, far): (f32, f32),
    (hw, hh): (f32, f32),
) -> Vec<(&'static str, glam::Mat4)> {
    use glam::Mat4;
    let flip = |mut p: Mat4| {
        p.y_axis.y = -p.y_axis.y;
        p
    };
    vec![
        ("standard", Mat4::perspective_rh(fov_y, aspect, near, far)),
        ("reversed-z", Mat4::perspective_rh(fov_y, aspect, far, near)),
        (
            "infinite far",
            Mat4::perspective_infinite_rh(fov_y, aspect, near),
        ),
        (
            "reversed infinite",
            Mat4::perspective_infinite_reverse_rh(fov_y, aspect, near),
        ),
        (
            "orthographic",
            Mat4::orthographic_rh(-hw, hw, -hh, hh, near, far),
        ),
        (
            "reversed orthographic",
            Mat4::orthographic_rh(-hw, hw, -hh, hh, far, near),
        ),
    ]
    .into_iter()
    .map(|(name, p)| (name, flip(p)))
    .collect()
}
