//! Whatever an engine hands vkao, it answers with an image in [0, 1] or a
//! clear `vkao::Error`: bad parameters and images, hostile depth content and
//! ragged sizes, for every technique, under validation and synchronization
//! validation.

mod common;

use ash::vk;
use common::*;
use vkao::ao::*;
use vkao::gpu::Image;
use vkao::graph::*;

/// The four techniques at their default presets, behind one call.
struct Techniques {
    ssao: Ssao,
    hbao: Hbao,
    gtao: Gtao,
    cacao: Cacao,
}

const NAMES: [&str; 4] = ["ssao", "hbao", "gtao", "cacao"];

impl Techniques {
    fn new(gpu: &vkao::Gpu) -> Self {
        Techniques {
            ssao: Ssao::new(gpu).unwrap(),
            hbao: Hbao::new(gpu).unwrap(),
            gtao: Gtao::new(gpu).unwrap(),
            cacao: Cacao::new(gpu).unwrap(),
        }
    }

    fn add(
        &self,
        name: &str,
        g: &mut FrameGraph<'_>,
        inputs: &AoInputs,
    ) -> vkao::Result<ImageHandle> {
        match name {
            "ssao" => self.ssao.add(g, inputs, &SsaoSettings::default()),
            "hbao" => self.hbao.add(g, inputs, &HbaoSettings::default()),
            "gtao" => self.gtao.add(g, inputs, &GtaoSettings::default()),
            "cacao" => self.cacao.add(g, inputs, &CacaoSettings::default()),
            other => unreachable!("no technique {other}"),
        }
    }
}

fn r16f_output(gpu: &vkao::Gpu, w: u32, h: u32) -> Image {
    Image::new(
        gpu,
        "ao",
        ImageDesc::new_2d(w, h, vk::Format::R16_SFLOAT),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap()
}

/// Runs one technique on `hw` (hardware depth, row-major) with depth-rebuilt
/// normals into an R16F image, so NaN or out-of-range values would survive
/// to the readback instead of being clamped by a UNORM store.
fn run(gpu: &vkao::Gpu, t: &Techniques, name: &str, hw: &[f32], (w, h): (u32, u32)) -> Vec<f32> {
    let depth = d32_depth(gpu, hw, w, h);
    let out = r16f_output(gpu, w, h);
    let mut ex = GraphExecutor::new(gpu, LaneMode::Split).unwrap();
    let mut g = FrameGraph::new();
    let inputs = AoInputs {
        depth: g.import_image("depth", depth.import(Access::ComputeSampledRead)),
        normals: None,
        camera: test_camera(w, h),
        output: g.import_image("ao", out.import(Access::Nothing)),
        frame: 3,
        queue: QueueClass::AsyncCompute,
    };
    let o = t.add(name, &mut g, &inputs).unwrap();
    g.export_image(
        o,
        ExportState {
            access: Access::TransferSrc,
            queue_family: None,
        },
    );
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    out.download(Access::TransferSrc)
        .unwrap()
        .chunks_exact(2)
        .map(|c| vkao::reference::f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
        .collect()
}

fn assert_visibility(got: &[f32], what: &str) {
    for (i, v) in got.iter().enumerate() {
        assert!(
            v.is_finite() && (0.0..=1.0).contains(v),
            "{what}: texel {i} is {v}, not a visibility in [0, 1]"
        );
    }
}

#[test]
fn hostile_depth_gives_finite_visibility_for_every_technique() {
    let gpu = gpu();
    let t = Techniques::new(&gpu);
    let (w, h) = (48, 32);
    let n = (w * h) as usize;
    let camera = test_camera(w, h);
    let scene = TestScene::new(7).render(&camera, w, h).0;
    let mut poisoned = scene.clone();
    for (i, d) in poisoned.iter_mut().enumerate() {
        match i % 7 {
            0 => *d = f32::NAN,
            3 => *d = f32::INFINITY,
            5 => *d = f32::NEG_INFINITY,
            _ => {}
        }
    }
    // The depth value just in front of the near plane, whichever way the
    // convention runs.
    let near_plane = if camera.sky_depth() == 0.0 { 1.0 } else { 0.0 };
    let checker: Vec<f32> = (0..n)
        .map(|i| {
            let (x, y) = (i as u32 % w, i as u32 / w);
            if (x + y) % 2 == 0 {
                near_plane
            } else {
                camera.sky_depth()
            }
        })
        .collect();
    let cases: [(&str, Vec<f32>); 4] = [
        ("NaN and infinity texels", poisoned),
        ("all sky", vec![camera.sky_depth(); n]),
        ("all near", vec![near_plane; n]),
        ("near/far checkerboard", checker),
    ];
    for name in NAMES {
        for (case, hw) in &cases {
            let got = run(&gpu, &t, name, hw, (w, h));
            assert_visibility(&got, &format!("{name}, {case}"));
            if *case == "all sky" {
                assert!(
                    got.iter().all(|&v| v > 0.99),
                    "{name}: sky must be unoccluded"
                );
            }
        }
    }
    assert_clean(&gpu);
}

#[test]
fn ragged_sizes_run_clean_for_every_technique() {
    let gpu = gpu();
    let t = Techniques::new(&gpu);
    for (w, h) in [(1, 1), (2, 2), (3, 5), (17, 9), (1919, 1079)] {
        let camera = test_camera(w, h);
        let hw = TestScene::new(11).render(&camera, w, h).0;
        for name in NAMES {
            let got = run(&gpu, &t, name, &hw, (w, h));
            assert_eq!(got.len(), (w * h) as usize);
            assert_visibility(&got, &format!("{name} at {w}x{h}"));
            if w > 1000 {
                // The scene has contact creases: a technique that wrote
                // nothing, or only its clear value, would show no occlusion
                // (at a few pixels the radius covers less than a texel).
                let min = got.iter().copied().fold(1.0, f32::min);
                assert!(min < 0.8, "{name} at {w}x{h}: no occlusion (min {min})");
            }
        }
        assert_clean(&gpu);
    }
}

/// The message of an error, which must name the parameter at fault.
fn message<T: std::fmt::Debug>(r: vkao::Result<T>) -> String {
    r.expect_err("bad input must be refused").to_string()
}

#[test]
fn bad_parameters_are_refused_with_their_name_and_the_accepted_range() {
    let cases: Vec<(String, &[&str])> = vec![
        (
            message(
                SsaoSettings {
                    radius: -1.0,
                    ..Default::default()
                }
                .validate(),
            ),
            &["SSAO radius", "-1", "above zero"],
        ),
        (
            message(
                SsaoSettings {
                    radius: f32::NAN,
                    ..Default::default()
                }
                .validate(),
            ),
            &["SSAO radius", "NaN"],
        ),
        (
            message(
                SsaoSettings {
                    samples: 0,
                    ..Default::default()
                }
                .validate(),
            ),
            &["SSAO samples", "1..=32"],
        ),
        (
            message(
                HbaoSettings {
                    radius: f32::NAN,
                    ..Default::default()
                }
                .validate(),
            ),
            &["HBAO radius"],
        ),
        (
            message(
                HbaoSettings {
                    steps: 0,
                    ..Default::default()
                }
                .validate(),
            ),
            &["HBAO steps"],
        ),
        (
            message(
                GtaoSettings {
                    radius: -0.5,
                    ..Default::default()
                }
                .validate(),
            ),
            &["GTAO", "radius"],
        ),
        (
            message(
                CacaoSettings {
                    radius: f32::INFINITY,
                    ..Default::default()
                }
                .validate(),
            ),
            &["CACAO", "radius"],
        ),
        (
            message("ultra-max".parse::<SsaoQuality>()),
            &["ultra-max", "low"],
        ),
        (
            message("ultra-max".parse::<GtaoQuality>()),
            &["ultra-max", "high"],
        ),
        (
            message("ultra-max".parse::<CacaoQuality>()),
            &["ultra-max", "highest"],
        ),
        (message("sharpest".parse::<Blur>()), &["sharpest"]),
        (
            message(Camera::from_projection(glam::Mat4::ZERO)),
            &["projection"],
        ),
        (
            message(Camera::from_projection(glam::Mat4::from_cols_array(
                &[f32::NAN; 16],
            ))),
            &["projection"],
        ),
    ];
    for (msg, wanted) in cases {
        for w in wanted {
            assert!(msg.contains(w), "'{msg}' should mention '{w}'");
        }
    }
}

#[test]
fn bad_images_are_refused_before_anything_is_recorded() {
    let gpu = gpu();
    let t = Techniques::new(&gpu);
    let (w, h) = (16, 8);
    let camera = test_camera(w, h);
    let depth = d32_depth(&gpu, &vec![0.5; (w * h) as usize], w, h);
    let colour_depth = r16f_output(&gpu, w, h);
    let rgba8 = |name: &str, w, h, usage| {
        Image::new(
            &gpu,
            name,
            ImageDesc::new_2d(w, h, vk::Format::R8G8B8A8_UNORM),
            usage,
        )
        .unwrap()
    };
    let sampled = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
    let small_normals = rgba8("small normals", w / 2, h, sampled);
    let unsampled_normals = rgba8("unsampled normals", w, h, vk::ImageUsageFlags::STORAGE);
    let bc_normals = Image::new(
        &gpu,
        "r32 normals",
        ImageDesc::new_2d(w, h, vk::Format::R32_UINT),
        vk::ImageUsageFlags::SAMPLED,
    )
    .unwrap();
    let out = r16f_output(&gpu, w, h);
    let wrong_size_out = r16f_output(&gpu, w + 1, h);
    let wrong_format_out = r32f_output(&gpu, "r32f out", w, h);
    let zero = Image::new(
        &gpu,
        "zero",
        ImageDesc::new_2d(0, h, vk::Format::R16_SFLOAT),
        vk::ImageUsageFlags::STORAGE,
    );
    let zero = message(zero);
    assert!(
        zero.contains("'zero'") && zero.contains("at least 1"),
        "{zero}"
    );

    // (depth, normals, output, words the error must carry)
    let cases: [(&Image, Option<&Image>, &Image, &[&str]); 6] = [
        (
            &colour_depth,
            None,
            &out,
            &["depth image", "R16_SFLOAT", "D32_SFLOAT"],
        ),
        (
            &depth,
            Some(&small_normals),
            &out,
            &["normal image", "8x8", "16x8", "same size"],
        ),
        (
            &depth,
            Some(&bc_normals),
            &out,
            &["normal image", "R32_UINT"],
        ),
        (&depth, None, &wrong_size_out, &["output image", "17x8"]),
        (
            &depth,
            None,
            &wrong_format_out,
            &["output image", "R32_SFLOAT", "R8_UNORM"],
        ),
        (&depth, Some(&unsampled_normals), &out, &["usage"]),
    ];
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
    for name in NAMES {
        for (d, n, o, words) in &cases {
            let mut g = FrameGraph::new();
            let inputs = AoInputs {
                depth: g.import_image("depth", d.import(Access::ComputeSampledRead)),
                normals: n.map(|n| NormalInput {
                    image: g.import_image("normals", n.import(Access::ComputeSampledRead)),
                    space: NormalSpace::World,
                }),
                camera,
                output: g.import_image("ao", o.import(Access::Nothing)),
                frame: 0,
                queue: QueueClass::AsyncCompute,
            };
            // Some problems show at declaration, the usage flags at compile.
            let msg = match t.add(name, &mut g, &inputs) {
                Err(e) => e.to_string(),
                Ok(_) => ex
                    .execute(g)
                    .map(|_| panic!("{name}: accepted a case that needs {words:?}"))
                    .unwrap_err()
                    .to_string(),
            };
            for word in *words {
                assert!(
                    msg.contains(word),
                    "{name}: '{msg}' should mention '{word}'"
                );
            }
        }
    }

    // A handle from another graph.
    let mut other = FrameGraph::new();
    let foreign = other.import_image("depth", depth.import(Access::ComputeSampledRead));
    for name in NAMES {
        let mut g = FrameGraph::new();
        let inputs = AoInputs {
            depth: foreign,
            normals: None,
            camera,
            output: g.import_image("ao", out.import(Access::Nothing)),
            frame: 0,
            queue: QueueClass::AsyncCompute,
        };
        let msg = match t.add(name, &mut g, &inputs) {
            Err(e) => e.to_string(),
            Ok(_) => ex
                .execute(g)
                .map(|_| panic!("{name}: accepted a depth handle from another graph"))
                .unwrap_err()
                .to_string(),
        };
        assert!(
            msg.contains("another frame graph")
                || msg.contains("does not name an image of this frame graph"),
            "{name}: {msg}"
        );
    }
    assert_clean(&gpu);
}
