//! The G-buffer raster pass: depth and normals written the way engines
//! write them, consistent with each other, for every normal format and
//! space, under validation.

use crate::common::*;
use ash::vk;
use vkao::ao::{normal_encoding, NormalSpace};
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::reference::normals::{decode_normal, reconstruct_normals, DepthView, NormalQuality};
use vkao::scene::gbuffer::GBufferPass;

const W: u32 = 120;
const H: u32 = 80;

fn texels(format: vk::Format, bytes: &[u8]) -> Vec<[f32; 4]> {
    match format {
        vk::Format::R16G16B16A16_SFLOAT => bytes
            .chunks_exact(8)
            .map(|c| [0, 2, 4, 6].map(|o| f16_to_f32(u16::from_le_bytes([c[o], c[o + 1]]))))
            .collect(),
        vk::Format::A2B10G10R10_UNORM_PACK32 => bytes
            .chunks_exact(4)
            .map(|c| {
                let v = u32::from_le_bytes([c[0], c[1], c[2], c[3]]);
                [
                    (v & 1023) as f32 / 1023.0,
                    ((v >> 10) & 1023) as f32 / 1023.0,
                    ((v >> 20) & 1023) as f32 / 1023.0,
                    1.0,
                ]
            })
            .collect(),
        vk::Format::R16G16_SNORM => bytes
            .chunks_exact(4)
            .map(|c| {
                [
                    i16::from_le_bytes([c[0], c[1]]) as f32 / 32767.0,
                    i16::from_le_bytes([c[2], c[3]]) as f32 / 32767.0,
                    0.0,
                    1.0,
                ]
            })
            .collect(),
        vk::Format::R16G16_UNORM => bytes
            .chunks_exact(4)
            .map(|c| {
                [
                    u16::from_le_bytes([c[0], c[1]]) as f32 / 65535.0,
                    u16::from_le_bytes([c[2], c[3]]) as f32 / 65535.0,
                    0.0,
                    1.0,
                ]
            })
            .collect(),
        other => panic!("{other:?}"),
    }
}

#[test]
fn gbuffer_normals_agree_with_its_depth_for_every_format() {
    let gpu = gpu();
    let pass = GBufferPass::new(&gpu).unwrap();
    let scene = vkao::scene::builtin("room").unwrap();
    let buffers = pass.upload(&scene.mesh).unwrap();
    let mut proj = glam::Mat4::perspective_rh(1.0, W as f32 / H as f32, 100.0, 0.1);
    proj.y_axis.y = -proj.y_axis.y;
    let camera = scene.camera.with_projection(proj).unwrap();
    let cases = [
        (
            vk::Format::D32_SFLOAT,
            vk::Format::R16G16B16A16_SFLOAT,
            NormalSpace::View,
        ),
        (
            vk::Format::D24_UNORM_S8_UINT,
            vk::Format::A2B10G10R10_UNORM_PACK32,
            NormalSpace::World,
        ),
        (
            vk::Format::D32_SFLOAT,
            vk::Format::R16G16_SNORM,
            NormalSpace::View,
        ),
        (
            vk::Format::D16_UNORM,
            vk::Format::R16G16_UNORM,
            NormalSpace::World,
        ),
    ];
    for (depth_format, normal_format, space) in cases {
        let depth = Image::new(
            &gpu,
            "depth",
            ImageDesc::new_2d(W, H, depth_format),
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        )
        .unwrap();
        let normals = Image::new(
            &gpu,
            "normals",
            ImageDesc::new_2d(W, H, normal_format),
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        )
        .unwrap();
        let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
        let mut g = FrameGraph::new();
        let d = g.import_image("depth", depth.import(Access::Nothing));
        let n = g.import_image("normals", normals.import(Access::Nothing));
        let (d, n) = pass.add(&mut g, &buffers, &camera, d, n, space).unwrap();
        export_for_readback(&mut g, d);
        export_for_readback(&mut g, n);
        ex.execute(g).unwrap();
        ex.wait_idle().unwrap();
        drop(ex);
        let raw = depth.download(Access::TransferSrc).unwrap();
        let hw: Vec<f32> = match depth_format {
            vk::Format::D32_SFLOAT => bytes_f32(&raw),
            vk::Format::D24_UNORM_S8_UINT => raw
                .chunks_exact(4)
                .map(|c| {
                    (u32::from_le_bytes([c[0], c[1], c[2], c[3]]) & 0xff_ffff) as f32 / 16_777_215.0
                })
                .collect(),
            _ => raw
                .chunks_exact(2)
                .map(|c| u16::from_le_bytes([c[0], c[1]]) as f32 / 65535.0)
                .collect(),
        };
        // The room is closed: every pixel sees a surface.
        assert!(
            hw.iter().all(|&d| !camera.is_sky(d)),
            "{depth_format:?}: sky inside a closed room"
        );
        let got = texels(
            normal_format,
            &normals.download(Access::TransferSrc).unwrap(),
        );
        let enc = normal_encoding(normal_format).unwrap();
        let dv = DepthView {
            camera: &camera,
            depth: &hw,
            width: W,
            height: H,
        };
        let rebuilt = reconstruct_normals(&dv, NormalQuality::High);
        let m = camera.normal_matrix();
        let mut agree = 0;
        for i in 0..(W * H) as usize {
            let mut nv = decode_normal(enc, got[i]);
            if space == NormalSpace::World {
                nv = (m * nv).normalize();
            }
            let r = rebuilt[i].unwrap();
            if nv.dot(r) > 5f32.to_radians().cos() {
                agree += 1;
            }
        }
        let share = agree as f32 / (W * H) as f32;
        // Disagreement is confined to silhouettes and creases (about 5% here).
        assert!(share > 0.9, "{depth_format:?} {normal_format:?} {space:?}: only {:.1}% of normals within 5° of the depth's", share * 100.0);
    }
    assert_clean(&gpu);
}
