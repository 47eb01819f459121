//! The linearize node on the device against its CPU reference and against the
//! true distances, for every projection convention, depth format and output
//! format, under validation.

use crate::common::*;
use ash::vk;
use glam::{Mat4, Vec4};
use vkao::ao::{Camera, Linearize};
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;

const W: u32 = 67; // odd sizes: partial workgroups at the edges
const H: u32 = 45;

/// The shared conventions (y-flipped for Vulkan) at this test's own field
/// of view and depth range, plus a left-handed projection.
fn conventions() -> Vec<(&'static str, Mat4)> {
    let aspect = W as f32 / H as f32;
    let mut all = camera_conventions_with(1.1, aspect, (0.25, 60.0), (8.0, 5.0));
    all.push(("left-handed", Mat4::perspective_lh(1.1, aspect, 0.25, 60.0)));
    all
}

/// Encodes hardware depth for `format` and returns (bytes, depth as the GPU reads it).
fn encode(format: vk::Format, depth: &[f32]) -> (Vec<u8>, Vec<f32>) {
    match format {
        vk::Format::D32_SFLOAT | vk::Format::R32_SFLOAT => (f32_bytes(depth), depth.to_vec()),
        vk::Format::D24_UNORM_S8_UINT => {
            let max = ((1u32 << 24) - 1) as f32;
            let q: Vec<u32> = depth
                .iter()
                .map(|d| (d.clamp(0.0, 1.0) * max).round() as u32)
                .collect();
            (
                q.iter().flat_map(|v| v.to_le_bytes()).collect(),
                q.iter().map(|&v| v as f32 / max).collect(),
            )
        }
        vk::Format::D16_UNORM => {
            let q: Vec<u16> = depth
                .iter()
                .map(|d| (d.clamp(0.0, 1.0) * 65535.0).round() as u16)
                .collect();
            (
                q.iter().flat_map(|v| v.to_le_bytes()).collect(),
                q.iter().map(|&v| v as f32 / 65535.0).collect(),
            )
        }
        other => panic!("no encoder for {other:?}"),
    }
}

#[test]
fn linear_depth_matches_reference_for_every_convention_and_format() {
    let gpu = gpu();
    let node = Linearize::new(&gpu).unwrap();
    let formats = [
        vk::Format::D32_SFLOAT,
        vk::Format::D24_UNORM_S8_UINT,
        vk::Format::D16_UNORM,
        vk::Format::R32_SFLOAT,
    ];
    let n = (W * H) as usize;
    for (ci, (name, proj)) in conventions().into_iter().enumerate() {
        let camera = Camera::from_projection(proj).unwrap();
        let dists = random_f32(ci as u64 + 1, n, 0.5, 50.0);
        // Every 13th pixel is sky (cleared depth).
        let hw: Vec<f32> = dists
            .iter()
            .enumerate()
            .map(|(i, &dist)| {
                if i % 13 == 0 {
                    return camera.sky_depth();
                }
                let (nx, ny) = Camera::pixel_ndc(i as u32 % W, i as u32 / W, W, H);
                // A point on the pixel's ray at `dist` along the view axis.
                let ray = camera.view_position(nx, ny, 0.5);
                let p = ray * (dist / (camera.forward_sign() * ray.z));
                let p = if camera.is_orthographic() {
                    glam::Vec3::new(ray.x, ray.y, camera.forward_sign() * dist)
                } else {
                    p
                };
                let c = proj * Vec4::new(p.x, p.y, p.z, 1.0);
                c.z / c.w
            })
            .collect();
        for &format in &formats {
            let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
            let depth = Image::new(&gpu, "depth", ImageDesc::new_2d(W, H, format), usage).unwrap();
            let (bytes, seen) = encode(format, &hw);
            depth
                .upload(&bytes, Access::Nothing, Access::ComputeSampledRead)
                .unwrap();
            let reference = vkao::reference::linearize_depth(&camera, &seen, W, H);
            for out_format in [vk::Format::R32_SFLOAT, vk::Format::R16_SFLOAT] {
                let out = Image::new(
                    &gpu,
                    "linear",
                    ImageDesc::new_2d(W, H, out_format),
                    vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
                )
                .unwrap();
                let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
                let mut g = FrameGraph::new();
                let d = g.import_image("depth", depth.import(Access::ComputeSampledRead));
                let lin = node
                    .add(&mut g, &camera, d, out_format, QueueClass::Graphics)
                    .unwrap();
                let o = g.import_image("out", out.import(Access::Nothing));
                // Copy the transient into the caller's image.
                let mut p = g.add_pass("copy out", QueueClass::Graphics);
                p.read(lin, Access::TransferSrc);
                let o = p.write(o, Access::TransferDst);
                p.record(move |ctx| {
                    let (src, dst) = (ctx.image(lin)?, ctx.image(o)?);
                    let layers = vk::ImageSubresourceLayers {
                        aspect_mask: vk::ImageAspectFlags::COLOR,
                        mip_level: 0,
                        base_array_layer: 0,
                        layer_count: 1,
                    };
                    let region = vk::ImageCopy {
                        src_subresource: layers,
                        dst_subresource: layers,
                        extent: vk::Extent3D {
                            width: W,
                            height: H,
                            depth: 1,
                        },
                        ..Default::default()
                    };
                    unsafe {
                        ctx.device().cmd_copy_image(
                            ctx.command_buffer(),
                            src,
                            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                            dst,
                            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                            &[region],
                        )
                    };
                    Ok(())
                });
                export_for_readback(&mut g, o);
                ex.execute(g).unwrap();
                ex.wait_idle().unwrap();
                let raw = out.download(Access::TransferSrc).unwrap();
                let got: Vec<f32> = if out_format == vk::Format::R32_SFLOAT {
                    bytes_f32(&raw)
                } else {
                    raw.chunks_exact(2)
                        .map(|c| vkao::reference::f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
                        .collect()
                };
                let tol = if out_format == vk::Format::R32_SFLOAT {
                    2e-5
                } else {
                    1e-3
                };
                let mut worst = 0.0f32;
                for i in 0..n {
                    let (g, r) = (got[i], reference[i]);
                    if r.is_infinite() {
                        assert!(g.is_infinite() && g > 0.0, "{name} {format:?}->{out_format:?} texel {i}: sky must be +inf, got {g}");
                        continue;
                    }
                    let rel = (g - r).abs() / r.abs().max(1e-3);
                    worst = worst.max(rel);
                    assert!(
                        rel <= tol,
                        "{name} {format:?}->{out_format:?} texel {i}: got {g}, reference {r}"
                    );
                    // Against the true distance where the format has the precision for it.
                    if matches!(format, vk::Format::D32_SFLOAT | vk::Format::R32_SFLOAT)
                        && out_format == vk::Format::R32_SFLOAT
                    {
                        let truth = dists[i];
                        assert!(
                            (g - truth).abs() <= 2e-3 * truth,
                            "{name} texel {i}: got {g}, true distance {truth}"
                        );
                    }
                }
                drop(ex);
                assert!(worst <= tol);
            }
        }
    }
    assert_clean(&gpu);
}

#[test]
fn unsupported_formats_are_clear_errors() {
    let gpu = gpu();
    let node = Linearize::new(&gpu).unwrap();
    let camera = Camera::from_projection(Mat4::perspective_rh(1.0, 1.0, 0.1, 10.0)).unwrap();
    let mut g = FrameGraph::new();
    let img = Image::new(
        &gpu,
        "colour",
        ImageDesc::new_2d(8, 8, vk::Format::R8G8B8A8_UNORM),
        vk::ImageUsageFlags::SAMPLED,
    )
    .unwrap();
    let d = g.import_image("colour", img.import(Access::ComputeSampledRead));
    let err = node
        .add(
            &mut g,
            &camera,
            d,
            vk::Format::R32_SFLOAT,
            QueueClass::Graphics,
        )
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("R8G8B8A8_UNORM") && err.contains("D32_SFLOAT"),
        "{err}"
    );
    let depth = Image::new(
        &gpu,
        "depth",
        ImageDesc::new_2d(8, 8, vk::Format::D32_SFLOAT),
        vk::ImageUsageFlags::SAMPLED,
    )
    .unwrap();
    let d = g.import_image("depth", depth.import(Access::ComputeSampledRead));
    let err = node
        .add(
            &mut g,
            &camera,
            d,
            vk::Format::R8_UNORM,
            QueueClass::Graphics,
        )
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("R8_UNORM") && err.contains("R16_SFLOAT"),
        "{err}"
    );
    assert_clean(&gpu);
}
