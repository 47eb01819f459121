//! SSAO and the blurs on the device against the CPU reference, for every
//! normal source and every blur, under validation and synchronization
//! validation.

use crate::common::*;
use ash::vk;
use glam::Vec3;
use vkao::ao::*;
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::reference::normals::{oct_encode, DepthView};
use vkao::reference::ssao::{quantize_rgba8, NormalBuffer};

const W: u32 = 96;
const H: u32 = 64;

/// An engine normal buffer: format, encoded bytes, and texels as the GPU reads them.
fn encode_normals(format: vk::Format, normals: &[Vec3]) -> (Vec<u8>, Vec<[f32; 4]>) {
    let mut bytes = Vec::new();
    let mut texels = Vec::new();
    for n in normals {
        match format {
            vk::Format::R16G16B16A16_SFLOAT => {
                let h = [n.x, n.y, n.z, 0.0].map(f32_to_f16);
                bytes.extend(h.iter().flat_map(|v| v.to_le_bytes()));
                texels.push(h.map(f16_to_f32));
            }
            vk::Format::A2B10G10R10_UNORM_PACK32 => {
                let q = [n.x, n.y, n.z]
                    .map(|v| ((v * 0.5 + 0.5).clamp(0.0, 1.0) * 1023.0).round() as u32);
                bytes.extend((q[0] | (q[1] << 10) | (q[2] << 20) | (3 << 30)).to_le_bytes());
                texels.push([
                    q[0] as f32 / 1023.0,
                    q[1] as f32 / 1023.0,
                    q[2] as f32 / 1023.0,
                    1.0,
                ]);
            }
            vk::Format::R16G16_SNORM => {
                let (a, b) = if n.length() > 0.0 {
                    oct_encode(*n)
                } else {
                    (0.0, 0.0)
                };
                let q = [a, b].map(|v| (v.clamp(-1.0, 1.0) * 32767.0).round() as i16);
                bytes.extend(q.iter().flat_map(|v| v.to_le_bytes()));
                texels.push([
                    (q[0] as f32 / 32767.0).max(-1.0),
                    (q[1] as f32 / 32767.0).max(-1.0),
                    0.0,
                    1.0,
                ]);
            }
            vk::Format::R16G16_UNORM => {
                let (a, b) = if n.length() > 0.0 {
                    oct_encode(*n)
                } else {
                    (0.0, 0.0)
                };
                let q = [a, b].map(|v| ((v * 0.5 + 0.5).clamp(0.0, 1.0) * 65535.0).round() as u16);
                bytes.extend(q.iter().flat_map(|v| v.to_le_bytes()));
                texels.push([q[0] as f32 / 65535.0, q[1] as f32 / 65535.0, 0.0, 1.0]);
            }
            other => panic!("no encoder for {other:?}"),
        }
    }
    (bytes, texels)
}

#[derive(Clone, Copy, Debug)]
enum Source {
    Rebuilt(NormalQuality),
    Given(vk::Format, NormalSpace),
}

fn run_case(
    gpu: &vkao::Gpu,
    ssao: &Ssao,
    scene: &TestScene,
    source: Source,
    blur: Blur,
    noise: NoiseKind,
    frame: u32,
) -> (f32, f32, f32) {
    let camera = test_camera(W, H);
    let (hw, world_normals) = scene.render(&camera, W, H);
    let depth = d32_depth(gpu, &hw, W, H);
    let out = readback_target(gpu, "ao", W, H, vk::Format::R8_UNORM);
    let settings = {
        let mut s = SsaoSettings::preset(SsaoQuality::Medium);
        s.blur = blur;
        s.noise = noise;
        s.normal_quality = if let Source::Rebuilt(q) = source {
            q
        } else {
            NormalQuality::Medium
        };
        s
    };
    let normal_image;
    let mut given = None;
    if let Source::Given(format, space) = source {
        let m = camera.normal_matrix();
        let normals: Vec<Vec3> = world_normals
            .iter()
            .map(|n| {
                if space == NormalSpace::View && n.length() > 0.0 {
                    (m * *n).normalize()
                } else {
                    *n
                }
            })
            .collect();
        let (bytes, texels) = encode_normals(format, &normals);
        normal_image = Image::new(
            gpu,
            "normals",
            ImageDesc::new_2d(W, H, format),
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        )
        .unwrap();
        normal_image
            .upload(&bytes, Access::Nothing, Access::ComputeSampledRead)
            .unwrap();
        given = Some((
            normal_image,
            texels,
            normal_encoding(format).unwrap(),
            space,
        ));
    }
    let mut ex = GraphExecutor::new(gpu, LaneMode::Split).unwrap();
    let mut g = FrameGraph::new();
    let d = g.import_image("depth", depth.import(Access::ComputeSampledRead));
    let o = g.import_image("ao", out.import(Access::Nothing));
    let normals = given.as_ref().map(|(img, _, _, space)| NormalInput {
        image: g.import_image("normals", img.import(Access::ComputeSampledRead)),
        space: *space,
    });
    let inputs = AoInputs {
        depth: d,
        normals,
        camera,
        output: o,
        frame,
        queue: QueueClass::AsyncCompute,
    };
    let o = ssao.add(&mut g, &inputs, &settings).unwrap();
    export_for_readback(&mut g, o);
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    let got: Vec<f32> = unorm8_values(&out);

    let view = DepthView {
        camera: &camera,
        depth: &hw,
        width: W,
        height: H,
    };
    let noise_tex = ssao.noise_texture();
    let nb = given.as_ref().map(|(_, texels, enc, space)| NormalBuffer {
        texels,
        encoding: *enc,
        world_to_view: (*space == NormalSpace::World).then(|| camera.normal_matrix()),
    });
    let inputs = vkao::reference::ssao::SsaoInputs {
        view,
        normals: nb,
        noise: &noise_tex,
        noise_offset: vkao::ao::noise_offset(frame),
    };
    let packed = quantize_rgba8(&vkao::reference::ssao::ssao(&inputs, &settings));
    let want = vkao::reference::blur::blur_chain(
        &vkao::reference::blur::Packed {
            width: W,
            height: H,
            texels: packed,
        },
        blur,
    );
    let want: Vec<f32> = want
        .iter()
        .map(|&v| vkao::reference::ssao::unorm8(v))
        .collect();
    let mae = got
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .sum::<f32>()
        / got.len() as f32;
    let max = got
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    let min_vis = got.iter().copied().fold(1.0, f32::min);
    (mae, max, min_vis)
}

#[test]
fn ssao_matches_reference_for_every_normal_source_and_blur() {
    let gpu = gpu();
    let ssao = Ssao::new(&gpu).unwrap();
    let sources = [
        Source::Rebuilt(NormalQuality::Low),
        Source::Rebuilt(NormalQuality::Medium),
        Source::Rebuilt(NormalQuality::High),
        Source::Given(vk::Format::R16G16B16A16_SFLOAT, NormalSpace::View),
        Source::Given(vk::Format::A2B10G10R10_UNORM_PACK32, NormalSpace::World),
        Source::Given(vk::Format::R16G16_SNORM, NormalSpace::View),
        Source::Given(vk::Format::R16G16_UNORM, NormalSpace::World),
    ];
    let mut report = Vec::new();
    for (i, source) in sources.into_iter().enumerate() {
        for (j, blur) in Blur::ALL.into_iter().enumerate() {
            // Fresh inputs each case: another scene, noise and frame.
            let scene = TestScene::new((i * 4 + j) as u64 + 1);
            let noise = if (i + j) % 2 == 0 {
                NoiseKind::Blue
            } else {
                NoiseKind::InterleavedGradient
            };
            let (mae, max, min_vis) =
                run_case(&gpu, &ssao, &scene, source, blur, noise, (i * 7 + j) as u32);
            report.push(format!(
                "{source:?} {blur:?} {noise:?}: mae {:.5} max {:.4}",
                mae * 255.0,
                max * 255.0
            ));
            // Raw SSAO equals its twin bit for bit; each blur's bilinear taps
            // round a little differently on the GPU: measured at most
            // 0.061/255 mean (Kawase) and 2/255 at one texel. The bounds sit
            // at 2.5× the worst mean and one unorm step more than the worst
            // texel, so one changed filter weight does not fit under them.
            let (mean_bound, max_bound) = if blur == Blur::None {
                (0.0, 0.0)
            } else {
                (0.15 / 255.0, 3.0 / 255.0)
            };
            assert!(
                mae <= mean_bound && max <= max_bound,
                "{source:?} {blur:?}: mean abs error {} /255, max {} /255",
                mae * 255.0,
                max * 255.0
            );
            assert!(
                min_vis < 0.9,
                "{source:?} {blur:?}: no occlusion anywhere (min visibility {min_vis})"
            );
        }
    }
    eprintln!("{}", report.join("\n"));
    assert_clean(&gpu);
}
