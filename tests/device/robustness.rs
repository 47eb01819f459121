//! Whatever an engine hands vkao, it answers with an image in [0, 1] or a
//! clear `vkao::Error`: bad parameters and images, hostile depth content and
//! ragged sizes, for every technique, under validation and synchronization
//! validation.

use crate::common::*;
use ash::vk;
use vkao::ao::*;
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;

/// Runs one technique on `hw` (hardware depth, row-major) with depth-rebuilt
/// normals into an R16F image, so NaN or out-of-range values would survive
/// to the readback instead of being clamped by a UNORM store.
fn run(
    gpu: &vkao::Gpu,
    t: &Techniques,
    name: vkao::ao::Technique,
    hw: &[f32],
    (w, h): (u32, u32),
) -> Vec<f32> {
    run_with(
        gpu,
        hw,
        (w, h),
        test_camera(w, h),
        LaneMode::Split,
        &|g, inputs| t.add(g, inputs, &name.default_settings()),
    )
}

fn run_with(
    gpu: &vkao::Gpu,
    hw: &[f32],
    (w, h): (u32, u32),
    camera: Camera,
    lanes: LaneMode,
    add: &AddTechnique<'_>,
) -> Vec<f32> {
    let depth = d32_depth(gpu, hw, w, h);
    let out = r16f_output(gpu, w, h);
    let mut ex = GraphExecutor::new(gpu, lanes).unwrap();
    let mut g = FrameGraph::new();
    let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 3);
    let o = add(&mut g, &inputs).unwrap();
    export_for_readback(&mut g, o);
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

/// A validated device and the technique table on it.
fn validated_techniques() -> (vkao::Gpu, Techniques) {
    let gpu = gpu();
    let techniques = Techniques::new(&gpu);
    (gpu, techniques)
}

#[test]
fn hostile_depth_gives_finite_visibility_for_every_technique() {
    let (gpu, t) = validated_techniques();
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
    let (gpu, t) = validated_techniques();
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

/// Why `name` with its defaults refuses `inputs` in `g`, or `None` if it
/// runs: some problems show at declaration, the usage flags at compile.
fn refusal(
    t: &Techniques,
    ex: &mut GraphExecutor,
    mut g: FrameGraph<'_>,
    inputs: &AoInputs,
    name: vkao::ao::Technique,
) -> Option<String> {
    match t.add(&mut g, inputs, &name.default_settings()) {
        Err(e) => Some(e.to_string()),
        Ok(_) => ex.execute(g).err().map(|e| e.to_string()),
    }
}

/// The message `validate` gives default settings changed by `change`.
fn refused<S: Default>(
    change: impl FnOnce(&mut S),
    validate: fn(&S) -> vkao::Result<()>,
) -> String {
    let mut settings = S::default();
    change(&mut settings);
    message(validate(&settings))
}

#[test]
fn bad_parameters_are_refused_with_their_name_and_the_accepted_range() {
    let cases: Vec<(String, &[&str])> = vec![
        (
            refused(
                |s: &mut SsaoSettings| s.radius = -1.0,
                SsaoSettings::validate,
            ),
            &["SSAO radius", "-1", "above zero"],
        ),
        (
            refused(
                |s: &mut SsaoSettings| s.radius = f32::NAN,
                SsaoSettings::validate,
            ),
            &["SSAO radius", "NaN"],
        ),
        (
            refused(|s: &mut SsaoSettings| s.samples = 0, SsaoSettings::validate),
            &["SSAO samples", "1..=32"],
        ),
        (
            refused(
                |s: &mut HbaoSettings| s.radius = f32::NAN,
                HbaoSettings::validate,
            ),
            &["HBAO radius"],
        ),
        (
            refused(|s: &mut HbaoSettings| s.steps = 0, HbaoSettings::validate),
            &["HBAO steps"],
        ),
        (
            refused(
                |s: &mut GtaoSettings| s.radius = -0.5,
                GtaoSettings::validate,
            ),
            &["GTAO", "radius"],
        ),
        (
            refused(
                |s: &mut CacaoSettings| s.radius = f32::INFINITY,
                CacaoSettings::validate,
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
    let (gpu, t) = validated_techniques();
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
            let msg = refusal(&t, &mut ex, g, &inputs, name)
                .unwrap_or_else(|| panic!("{name}: accepted a case that needs {words:?}"));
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
        let msg = refusal(&t, &mut ex, g, &inputs, name)
            .unwrap_or_else(|| panic!("{name}: accepted a depth handle from another graph"));
        assert!(
            msg.contains("another frame graph")
                || msg.contains("does not name an image of this frame graph"),
            "{name}: {msg}"
        );
    }
    assert_clean(&gpu);
}

#[test]
fn every_technique_preset_blur_lane_mode_and_camera_runs_clean_and_lanes_agree() {
    let (gpu, t) = validated_techniques();
    let (w, h) = (48, 32);
    let view = test_camera(w, h).view();
    let configs = every_configuration(&t);
    let scene = TestScene::new(5);
    let mut runs = 0;
    for (cam_name, proj) in camera_conventions(w as f32 / h as f32) {
        let camera = Camera::from_projection(proj)
            .unwrap()
            .with_view(view)
            .unwrap();
        let (hw, _) = scene.render(&camera, w, h);
        for (name, add) in &configs {
            let mut by_lanes = Vec::new();
            for lanes in [LaneMode::Single, LaneMode::Auto, LaneMode::Split] {
                let got = run_with(&gpu, &hw, (w, h), camera, lanes, add.as_ref());
                assert_visibility(&got, &format!("{name}, {cam_name}, {lanes:?}"));
                by_lanes.push(got);
                runs += 1;
            }
            let min = by_lanes[0].iter().copied().fold(1.0, f32::min);
            assert!(
                min < 0.999,
                "{name}, {cam_name}: no occlusion (min visibility {min})"
            );
            // Lanes change where passes run, never what they compute.
            assert!(
                by_lanes.windows(2).all(|p| p[0] == p[1]),
                "{name}, {cam_name}: lane modes disagree"
            );
        }
        assert_clean(&gpu);
    }
    assert_eq!(runs, configs.len() * 6 * 3);
}

/// vkao cannot read an image's layout back, so a wrong `current` claim is
/// not an `Error`; the README says the validation layer reports it. This
/// keeps that sentence true: the layer must name the layout mismatch.
#[test]
fn a_wrong_import_layout_is_reported_by_the_validation_layer() {
    let (gpu, t) = validated_techniques();
    let (w, h) = (16, 8);
    // Uploaded and left in SHADER_READ_ONLY_OPTIMAL ...
    let depth = d32_depth(&gpu, &vec![0.5; (w * h) as usize], w, h);
    let out = r16f_output(&gpu, w, h);
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
    let mut g = FrameGraph::new();
    let inputs = AoInputs {
        // ... but declared as last written by a transfer (TRANSFER_DST_OPTIMAL).
        depth: g.import_image("depth", depth.import(Access::TransferDst)),
        normals: None,
        camera: test_camera(w, h),
        output: g.import_image("ao", out.import(Access::Nothing)),
        frame: 0,
        queue: QueueClass::AsyncCompute,
    };
    t.add(
        &mut g,
        &inputs,
        &vkao::ao::Technique::Ssao.default_settings(),
    )
    .unwrap();
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    let report = gpu.validation_log().report();
    assert!(
        report.errors > 0
            && report
                .messages
                .iter()
                .any(|m| m.contains("TRANSFER_DST_OPTIMAL")
                    && m.contains("SHADER_READ_ONLY_OPTIMAL")),
        "expected a layout mismatch, got:\n{report}"
    );
}

/// Runs every technique on images imported with `import` and drops them
/// right after `execute`, while the frame may still be on the GPU; returns
/// the allocator's bytes before the images were made and after `wait_idle`.
fn drop_images_during_frames(gpu: &vkao::Gpu, by_reference: bool) -> (u64, u64) {
    let t = Techniques::new(gpu);
    let mut ex = GraphExecutor::new(gpu, LaneMode::Split).unwrap();
    let allocated = || {
        gpu.lock_allocator()
            .unwrap()
            .generate_report()
            .total_allocated_bytes
    };
    let (w, h) = (64, 48);
    let camera = test_camera(w, h);
    let (hw, _) = TestScene::new(3).render(&camera, w, h);
    // Warm the pool and pipelines first, so only the images differ below.
    {
        let depth = d32_depth(gpu, &hw, w, h);
        let out = r16f_output(gpu, w, h);
        for name in NAMES {
            let mut g = FrameGraph::new();
            let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
            t.add(&mut g, &inputs, &name.default_settings()).unwrap();
            ex.execute(g).unwrap();
        }
        ex.wait_idle().unwrap();
    }
    let before = allocated();
    for name in NAMES {
        let depth = d32_depth(gpu, &hw, w, h);
        let out = r16f_output(gpu, w, h);
        let mut g = FrameGraph::new();
        let (d, o) = if by_reference {
            (
                g.import("depth", &depth, Access::ComputeSampledRead),
                g.import("ao", &out, Access::Nothing),
            )
        } else {
            (
                g.import_image("depth", depth.import(Access::ComputeSampledRead)),
                g.import_image("ao", out.import(Access::Nothing)),
            )
        };
        let inputs = AoInputs {
            depth: d,
            normals: None,
            camera,
            output: o,
            frame: 0,
            queue: QueueClass::AsyncCompute,
        };
        t.add(&mut g, &inputs, &name.default_settings()).unwrap();
        ex.execute(g).unwrap();
        // The frame was submitted, not finished.
        drop(depth);
        drop(out);
    }
    ex.wait_idle().unwrap();
    (before, allocated())
}

/// A frame cannot outlive what it reads: `FrameGraph::import` borrows a
/// vkao image until the graph is executed (dropping it earlier does not
/// compile; see its doctest), and the frame holds its memory until the GPU
/// is done, so dropping the image right after `execute` is safe and frees
/// the memory once the frame retires.
#[test]
fn images_dropped_while_their_frame_runs_stay_alive_until_it_is_done() {
    let gpu = gpu();
    let (before, after) = drop_images_during_frames(&gpu, true);
    assert_clean(&gpu);
    assert_eq!(
        before, after,
        "the dropped images' memory was not freed after the frames retired"
    );
}

/// The same with raw-handle imports, which vkao cannot keep alive: the
/// validation layer must catch the destroyed-while-in-use image, so the
/// test above would fail without the frame's share of the memory.
#[test]
fn raw_imports_dropped_while_their_frame_runs_are_caught_by_the_validation_layer() {
    let gpu = gpu();
    drop_images_during_frames(&gpu, false);
    let report = gpu.validation_log().report();
    assert!(
        report
            .messages
            .iter()
            .any(|m| m.contains("vkDestroyImage") && m.contains("in use")),
        "expected a destroyed-while-in-use report, got:\n{report}"
    );
}

/// The G-buffer pass and every technique on `gpu`, into R16F images.
fn gbuffer_and_techniques(gpu: &vkao::Gpu) -> Vec<Vec<u8>> {
    use vkao::scene::gbuffer::GBufferPass;
    let (w, h) = (64, 40);
    let scene = vkao::scene::builtin("room").unwrap();
    let pass = GBufferPass::new(gpu).unwrap();
    let buffers = pass.upload(&scene.mesh).unwrap();
    let camera = test_camera(w, h);
    let depth = Image::new(
        gpu,
        "depth",
        ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT),
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
    )
    .unwrap();
    let normals = Image::new(
        gpu,
        "normals",
        ImageDesc::new_2d(w, h, vk::Format::R16G16B16A16_SFLOAT),
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
    )
    .unwrap();
    let t = Techniques::new(gpu);
    let mut ex = GraphExecutor::new(gpu, LaneMode::Split).unwrap();
    let outs: Vec<Image> = NAMES.iter().map(|_| r16f_output(gpu, w, h)).collect();
    let mut g = FrameGraph::new();
    let d = g.import("depth", &depth, Access::Nothing);
    let n = g.import("normals", &normals, Access::Nothing);
    let (d, _) = pass
        .add(&mut g, &buffers, &camera, d, n, vkao::ao::NormalSpace::View)
        .unwrap();
    for (name, out) in NAMES.iter().zip(&outs) {
        let inputs = AoInputs {
            depth: d,
            normals: None,
            camera,
            output: g.import("ao", out, Access::Nothing),
            frame: 0,
            queue: QueueClass::AsyncCompute,
        };
        let o = t.add(&mut g, &inputs, &name.default_settings()).unwrap();
        export_for_readback(&mut g, o);
    }
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    outs.iter()
        .map(|o| o.download(Access::TransferSrc).unwrap())
        .collect()
}

/// RenderDoc 1.24 presents devices as Vulkan 1.2, where vkao records
/// synchronization2 and dynamic rendering through their KHR extensions.
/// Forced onto lavapipe with `api_version_limit`, that path must run clean
/// under validation and give the very images the 1.3 path gives.
#[test]
fn the_vulkan_1_2_khr_path_runs_clean_and_matches_the_core_path() {
    let core = gpu();
    assert!(!core.uses_khr_sync2(), "lavapipe is a 1.3 device");
    let core_images = gbuffer_and_techniques(&core);
    assert_clean(&core);
    let khr = vkao::Gpu::new(&vkao::GpuConfig {
        api_version_limit: Some(vk::API_VERSION_1_2),
        ..vkao::GpuConfig::validated()
    })
    .unwrap();
    assert!(
        khr.uses_khr_sync2(),
        "the limit did not select the KHR path"
    );
    let khr_images = gbuffer_and_techniques(&khr);
    assert_clean(&khr);
    for ((name, a), b) in NAMES.iter().zip(&core_images).zip(&khr_images) {
        assert_eq!(a, b, "{name}: the KHR path gives another image");
    }
    // With the limit below 1.2 no device qualifies, and the error says why.
    let e = vkao::Gpu::new(&vkao::GpuConfig {
        api_version_limit: Some(vk::API_VERSION_1_1),
        ..vkao::GpuConfig::validated()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("supports only Vulkan 1.1"), "{e}");
}

/// The description's outcome: made (its name) or refused (the field the
/// error names). Validation must stay silent either way.
fn try_image(gpu: &vkao::Gpu, desc: ImageDesc, usage: vk::ImageUsageFlags) -> Result<(), String> {
    match Image::new(gpu, "probe", desc, usage) {
        Ok(_) => Ok(()),
        Err(vkao::Error::UnsupportedImage {
            image,
            device,
            problem,
        }) => {
            assert_eq!(image, "probe");
            assert_eq!(device, gpu.info().name);
            assert!(
                !problem.limit.is_empty() && !problem.fix.is_empty(),
                "{problem}"
            );
            Err(problem.field.to_owned())
        }
        Err(other) => panic!("{desc:?} {usage:?}: expected UnsupportedImage, got {other}"),
    }
}

#[test]
fn image_descriptions_beyond_the_device_are_refused_before_vulkan_sees_them() {
    let gpu = gpu();
    let limits = gpu.info().image_limits;
    let r8 = vk::Format::R8_UNORM;
    let s = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::STORAGE;
    let volume = |depth| ImageDesc {
        extent: vk::Extent3D {
            width: 8,
            height: 8,
            depth,
        },
        ..ImageDesc::new_2d(8, 8, r8)
    };
    // Each of these reached vkCreateImage: the first corrupted lavapipe's
    // heap (malloc(): invalid next size), the rest returned Ok and only the
    // validation layer objected.
    let cases = [
        (ImageDesc::new_2d(16, 16, r8).with_mips(32), s, "mip_levels"),
        (
            ImageDesc::new_2d(limits.dimension_2d + 1, 16, r8),
            s,
            "extent.width",
        ),
        (
            ImageDesc::new_2d(16, 16, r8).with_layers(100_000),
            s,
            "array_layers",
        ),
        (volume(limits.dimension_3d + 1), s, "extent.depth"),
        (
            ImageDesc::new_2d(16, 16, vk::Format::R8G8B8_UNORM),
            vk::ImageUsageFlags::STORAGE,
            "usage",
        ),
        (
            ImageDesc::new_2d(16, 16, vk::Format::D32_SFLOAT),
            vk::ImageUsageFlags::STORAGE,
            "usage",
        ),
        (
            ImageDesc::new_2d(16, 16, r8),
            vk::ImageUsageFlags::empty(),
            "usage",
        ),
        (
            ImageDesc::new_2d(16, 16, vk::Format::UNDEFINED),
            s,
            "format",
        ),
        (volume(4).with_layers(2), s, "array_layers"),
        (
            ImageDesc::new_2d(16, 16, r8),
            vk::ImageUsageFlags::TRANSIENT_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            "usage",
        ),
    ];
    for (desc, usage, field) in cases {
        assert_eq!(
            try_image(&gpu, desc, usage),
            Err(field.to_owned()),
            "{desc:?} {usage:?}"
        );
    }
    // The limits themselves are fine.
    let edge = ImageDesc::new_2d(limits.dimension_2d, 1, r8).with_mips_up_to(32);
    assert_eq!(try_image(&gpu, edge, s), Ok(()));
    assert_eq!(try_image(&gpu, volume(4).with_mips(3), s), Ok(()));
    assert_clean(&gpu);

    // An import claiming a size no device has never compiles a plan.
    let out = r16f_output(&gpu, 8, 8);
    let mut claimed = out.import(Access::Nothing);
    claimed.desc.extent = vk::Extent3D {
        width: u32::MAX,
        height: u32::MAX,
        depth: 1,
    };
    let mut g = FrameGraph::new();
    let h = g.import_image("claimed", claimed);
    let _ = g
        .add_pass("w", QueueClass::Graphics)
        .write(h, Access::ComputeStorageWrite);
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
    let e = message(ex.execute(g));
    assert!(e.contains("claimed") && e.contains("extent.width"), "{e}");
    // One within every device's reach but beyond this one's is refused at
    // execute, before anything is recorded.
    let mut claimed = out.import(Access::Nothing);
    claimed.desc.extent.width = limits.dimension_2d * 2;
    let mut g = FrameGraph::new();
    let h = g.import_image("claimed", claimed);
    let _ = g
        .add_pass("w", QueueClass::Graphics)
        .write(h, Access::ComputeStorageWrite);
    let e = message(ex.execute(g));
    assert!(e.contains("maxImageDimension2D"), "{e}");
    ex.wait_idle().unwrap();
    assert_clean(&gpu);
}

#[test]
fn random_image_and_transient_descriptions_are_made_clean_or_refused_by_name() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestRunner};
    let gpu = gpu();
    let formats = [
        vk::Format::UNDEFINED,
        vk::Format::R8_UNORM,
        vk::Format::R8G8B8_UNORM,
        vk::Format::R16_SFLOAT,
        vk::Format::R32_SFLOAT,
        vk::Format::R8G8B8A8_SRGB,
        vk::Format::D32_SFLOAT,
        vk::Format::D24_UNORM_S8_UINT,
        vk::Format::BC1_RGB_UNORM_BLOCK,
        vk::Format::R64G64B64A64_SFLOAT,
    ];
    let usages = [
        vk::ImageUsageFlags::SAMPLED,
        vk::ImageUsageFlags::STORAGE,
        vk::ImageUsageFlags::COLOR_ATTACHMENT,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        vk::ImageUsageFlags::TRANSFER_SRC,
        vk::ImageUsageFlags::TRANSFER_DST,
        vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
        vk::ImageUsageFlags::INPUT_ATTACHMENT,
    ];
    // Sizes cluster around the interesting edges: 0, 1, small, the device's
    // limits and far beyond them. Each field is weighted towards a valid
    // value so that about one draw in ten can be made: with even odds the
    // made count was about 5% of the draws and fell below the bound below in
    // roughly one run of twenty.
    let dim = prop_oneof![
        16 => 1u32..40,
        1 => Just(0u32),
        1 => Just(4096),
        1 => Just(4097),
        1 => Just(16384),
        1 => Just(16385),
        1 => Just(u32::MAX),
    ];
    let strategy = (
        0..formats.len(),
        dim.clone(),
        dim,
        prop_oneof![12 => Just(1u32), 1 => 0u32..6, 1 => Just(4097)],
        prop_oneof![8 => Just(1u32), 2 => 0u32..8, 1 => Just(32), 1 => Just(u32::MAX)],
        prop_oneof![8 => Just(1u32), 2 => 0u32..4, 1 => Just(2049), 1 => Just(100_000), 1 => Just(u32::MAX)],
        // The attachment kinds vkao does not create are rarer, so most
        // draws can be made.
        (
            proptest::collection::vec(proptest::bool::weighted(0.3), usages.len() - 2),
            proptest::collection::vec(proptest::bool::weighted(0.05), 2),
        )
            .prop_map(|(mut common, rare)| {
                common.extend(rare);
                common
            }),
    );
    // A fixed seed: a failure reproduces on the next run, and the counts
    // asserted at the end cannot drift between CI runs.
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 300,
            failure_persistence: None,
            ..Config::default()
        },
        proptest::test_runner::TestRng::deterministic_rng(
            proptest::test_runner::RngAlgorithm::ChaCha,
        ),
    );
    let made = std::cell::Cell::new(0);
    let refused = std::cell::Cell::new(0);
    let transients_run = std::cell::Cell::new(0);
    runner
        .run(&strategy, |(f, w, h, d, mips, layers, bits)| {
            let desc = ImageDesc {
                format: formats[f],
                extent: vk::Extent3D {
                    width: w,
                    height: h,
                    depth: d,
                },
                mip_levels: mips,
                array_layers: layers,
            };
            let usage = usages
                .iter()
                .zip(&bits)
                .filter(|(_, &on)| on)
                .fold(vk::ImageUsageFlags::empty(), |u, (&b, _)| u | b);
            match try_image(&gpu, desc, usage) {
                Ok(()) => made.set(made.get() + 1),
                Err(_) => refused.set(refused.get() + 1),
            }
            // The same description as a transient: its usage comes from the
            // accesses, so it is a sampled storage image here.
            let mut g = FrameGraph::new();
            let t = g.create_image("transient", desc);
            let t = g
                .add_pass("w", QueueClass::Graphics)
                .write(t, Access::ComputeStorageWrite);
            g.add_pass("r", QueueClass::Graphics)
                .read(t, Access::ComputeSampledRead);
            let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
            match ex.execute(g) {
                Ok(()) => transients_run.set(transients_run.get() + 1),
                Err(vkao::Error::Graph(_)) => {}
                Err(vkao::Error::UnsupportedImage { problem, .. }) => {
                    prop_assert!(!problem.fix.is_empty());
                }
                Err(other) => prop_assert!(false, "{desc:?}: unexpected {other}"),
            }
            ex.wait_idle().unwrap();
            let report = gpu.validation_log().report();
            prop_assert!(report.is_clean(), "{desc:?} {usage:?}:\n{report}");
            Ok(())
        })
        .unwrap();
    // Both outcomes were exercised, so the property is not vacuous.
    let (made, refused) = (made.get(), refused.get());
    assert!(made > 10 && refused > 10, "made {made}, refused {refused}");
    assert!(
        transients_run.get() > 10,
        "{} transients ran",
        transients_run.get()
    );
}

#[test]
fn no_vulkan_driver_is_said_as_such_with_how_to_get_one() {
    // What a machine without mesa-vulkan-drivers (or with a stale
    // VK_ICD_FILENAMES) looks like to the loader.
    let out = std::process::Command::new(example_binary("headless"))
        .args([
            "--out",
            &std::env::temp_dir()
                .join("vkao-no-driver")
                .display()
                .to_string(),
        ])
        .env("VK_ICD_FILENAMES", "/nonexistent/vkao_icd.json")
        .env_remove("VK_DRIVER_FILES")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("no Vulkan driver was found")
            && err.contains("mesa-vulkan-drivers")
            && err.contains("VK_ICD_FILENAMES is set to '/nonexistent/vkao_icd.json'"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
