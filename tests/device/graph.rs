//! The frame graph on a real device (lavapipe in CI), under validation with
//! synchronization validation: lanes, barriers, frames in flight, leaks.

use crate::common::*;
use ash::vk;
use std::sync::Arc;
use vkao::ao::{Camera, Linearize};
use vkao::exec::*;
use vkao::exec::{ComputePipeline, SpecConstants};
use vkao::gpu::Image;
use vkao::graph::*;

const W: u32 = 96;
const H: u32 = 64;

struct Kernels {
    linearize: Linearize,
    affine: Arc<ComputePipeline>,
    combine: Arc<ComputePipeline>,
}

impl Kernels {
    fn new(gpu: &vkao::Gpu) -> Self {
        Kernels {
            linearize: Linearize::new(gpu).unwrap(),
            affine: ComputePipeline::new(gpu, "test_affine", &SpecConstants::new()).unwrap(),
            combine: ComputePipeline::new(gpu, "test_combine", &SpecConstants::new()).unwrap(),
        }
    }
}

fn push2(a: f32, b: f32) -> Vec<u8> {
    [a, b].iter().flat_map(|f| f.to_le_bytes()).collect()
}

fn affine(
    g: &mut FrameGraph<'_>,
    k: &Kernels,
    name: &str,
    queue: QueueClass,
    src: ImageHandle,
    scale: f32,
    bias: f32,
) -> ImageHandle {
    let desc = g.image_desc(src).unwrap();
    let dst = g.create_image(
        name,
        ImageDesc::new_2d(
            desc.extent.width,
            desc.extent.height,
            vk::Format::R32_SFLOAT,
        ),
    );
    let pipe = k.affine.clone();
    let mut p = g.add_pass(name, queue);
    p.read(src, Access::ComputeSampledRead);
    let dst = p.write(dst, Access::ComputeStorageWrite);
    p.record(move |ctx| {
        ctx.dispatch(
            &pipe,
            &[Binding::sampled(0, src), Binding::storage(1, dst)],
            &push2(scale, bias),
            pipe.groups_for(W, H, 1),
        )
    });
    dst
}

/// depth -> linearize (graphics) -> two branches, one per lane -> combine on
/// the async lane into the caller's image -> exported for a copy.
/// Result = (2·lin + 1) − (lin + 3) = lin − 2.
fn build<'a>(
    g: &mut FrameGraph<'a>,
    k: &'a Kernels,
    camera: &Camera,
    depth: &Image,
    out: &Image,
) -> ImageHandle {
    let d = g.import_image("depth", depth.import(Access::ComputeSampledRead));
    let lin = k
        .linearize
        .add(g, camera, d, vk::Format::R32_SFLOAT, QueueClass::Graphics)
        .unwrap();
    let a = affine(
        g,
        k,
        "scale on async",
        QueueClass::AsyncCompute,
        lin,
        2.0,
        1.0,
    );
    let b = affine(
        g,
        k,
        "offset on graphics",
        QueueClass::Graphics,
        lin,
        1.0,
        3.0,
    );
    let o = combine(
        g,
        k,
        "combine on async",
        QueueClass::AsyncCompute,
        a,
        b,
        out,
    );
    export_for_readback(g, o);
    o
}

/// A pass writing `a − b` into the caller's image `out`.
fn combine(
    g: &mut FrameGraph<'_>,
    k: &Kernels,
    name: &str,
    queue: QueueClass,
    a: ImageHandle,
    b: ImageHandle,
    out: &Image,
) -> ImageHandle {
    let o = g.import_image("result", out.import(Access::Nothing));
    let pipe = k.combine.clone();
    let mut p = g.add_pass(name, queue);
    p.read(a, Access::ComputeSampledRead)
        .read(b, Access::ComputeSampledRead);
    let o = p.write(o, Access::ComputeStorageWrite);
    p.record(move |ctx| {
        ctx.dispatch(
            &pipe,
            &[
                Binding::sampled(0, a),
                Binding::sampled(1, b),
                Binding::storage(2, o),
            ],
            &push2(1.0, -1.0),
            pipe.groups_for(W, H, 1),
        )
    });
    o
}

fn scene_depth(camera: &Camera, seed: u64) -> Vec<f32> {
    // Depths of points between 1 and 20 units away, never sky.
    random_f32(seed, (W * H) as usize, 1.0, 20.0)
        .into_iter()
        .map(|dist| {
            let c =
                camera.projection() * glam::Vec4::new(0.0, 0.0, camera.forward_sign() * dist, 1.0);
            c.z / c.w
        })
        .collect()
}

#[test]
fn multi_lane_graph_matches_reference_in_single_and_split_mode() {
    let gpu = gpu();
    let k = Kernels::new(&gpu);
    let camera = Camera::from_projection(glam::Mat4::perspective_rh(
        1.0,
        W as f32 / H as f32,
        0.5,
        40.0,
    ))
    .unwrap();
    for (round, mode) in [LaneMode::Single, LaneMode::Split, LaneMode::Auto]
        .into_iter()
        .enumerate()
    {
        let mut ex = GraphExecutor::new(&gpu, mode).unwrap();
        let out = r32f_output(&gpu, "result", W, H);
        // Several frames with changing inputs: frames in flight reuse slots
        // and transients while earlier frames may still run.
        let mut last = Vec::new();
        let mut depths = Vec::new();
        for frame in 0..4u64 {
            let values = scene_depth(&camera, 100 * round as u64 + frame);
            let depth = r32f_input(&gpu, "depth", W, H, &values);
            let mut g = FrameGraph::new();
            build(&mut g, &k, &camera, &depth, &out);
            if frame == 0 {
                let plan = ex.compile(&g).unwrap();
                let subs = plan.submissions.len();
                match mode {
                    LaneMode::Single => assert_eq!(subs, 1, "{plan}"),
                    _ if gpu.compute_queue().is_none() && mode == LaneMode::Auto => {
                        assert_eq!(subs, 1, "{plan}")
                    }
                    _ => assert!(
                        subs >= 4 && plan.submissions.iter().any(|s| !s.waits.is_empty()),
                        "{plan}"
                    ),
                }
                assert!(check_plan(&g, &plan).is_empty());
            }
            ex.execute(g).unwrap();
            depths.push(depth);
            last = values;
        }
        let stats = ex.wait_idle().unwrap().expect("stats of the last frame");
        assert_eq!(stats.frame, 3);
        assert_eq!(stats.passes.len(), 4);
        assert!(
            stats
                .passes
                .iter()
                .all(|p| p.gpu_ms.is_some_and(|t| t >= 0.0)),
            "{stats:?}"
        );
        assert!(stats.transient_bytes >= 3 * (W * H * 4) as u64, "{stats:?}");
        let got = bytes_f32(&out.download(Access::TransferSrc).unwrap());
        let lin = vkao::reference::linearize_depth(&camera, &last, W, H);
        for (i, (g, l)) in got.iter().zip(&lin).enumerate() {
            let want = l - 2.0;
            assert!(
                (g - want).abs() <= 1e-4 * want.abs().max(1.0),
                "{mode:?} texel {i}: got {g}, want {want}"
            );
        }
        drop(depths);
        assert_clean(&gpu);
    }
}

/// Four transients in a chain, two at a time alive: lin (passes 0-1) and b
/// (2-4) take turns in one region, a (1-2) and c (3-4) in the other. The
/// result depends on every one of them, so a region handed over too early
/// (or two images bound to bytes both still use) shows in the values, and
/// synchronization validation watches every barrier.
#[test]
fn transients_that_take_turns_in_memory_keep_their_values() {
    let gpu = gpu();
    let k = Kernels::new(&gpu);
    let camera = Camera::from_projection(glam::Mat4::perspective_rh(1.0, 1.5, 0.5, 40.0)).unwrap();
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
    let out = r32f_output(&gpu, "result", W, H);
    let image_bytes = (W * H * 4) as u64;
    for frame in 0..3u64 {
        let values = scene_depth(&camera, 40 + frame);
        let depth = r32f_input(&gpu, "depth", W, H, &values);
        let mut g = FrameGraph::new();
        let d = g.import_image("depth", depth.import(Access::ComputeSampledRead));
        let lin = k
            .linearize
            .add(
                &mut g,
                &camera,
                d,
                vk::Format::R32_SFLOAT,
                QueueClass::Graphics,
            )
            .unwrap();
        let a = affine(&mut g, &k, "a", QueueClass::Graphics, lin, 2.0, 1.0);
        let b = affine(&mut g, &k, "b", QueueClass::Graphics, a, 1.0, 3.0);
        let c = affine(&mut g, &k, "c", QueueClass::Graphics, b, 0.5, 0.0);
        let o = combine(&mut g, &k, "combine", QueueClass::Graphics, c, b, &out);
        export_for_readback(&mut g, o);
        let plan = ex.compile(&g).unwrap();
        assert!(check_plan(&g, &plan).is_empty());
        let turns: Vec<usize> = plan.memory.iter().map(|r| r.occupants.len()).collect();
        assert_eq!(turns, [2, 2], "{plan}");
        ex.execute_plan_unchecked(g, &plan, &[], &[]).unwrap();
        let stats = ex.wait_idle().unwrap().expect("stats");
        assert!(
            stats.transient_bytes >= 2 * image_bytes && stats.transient_bytes < 3 * image_bytes,
            "four images in two regions: {} bytes",
            stats.transient_bytes
        );
        // c - b = b/2 - b = -(2 lin + 4)/2.
        let got = bytes_f32(&out.download(Access::TransferSrc).unwrap());
        let lin = vkao::reference::linearize_depth(&camera, &values, W, H);
        for (i, (g, l)) in got.iter().zip(&lin).enumerate() {
            let want = -(l + 2.0);
            assert!(
                (g - want).abs() <= 1e-4 * want.abs().max(1.0),
                "frame {frame} texel {i}: got {g}, want {want}"
            );
        }
    }
    assert_clean(&gpu);
}

#[test]
fn dropping_a_barrier_is_caught_by_synchronization_validation() {
    let gpu = gpu();
    let k = Kernels::new(&gpu);
    let camera = Camera::from_projection(glam::Mat4::perspective_rh(1.0, 1.5, 0.5, 40.0)).unwrap();
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
    let depth = r32f_input(&gpu, "depth", W, H, &scene_depth(&camera, 7));
    let out = r32f_output(&gpu, "result", W, H);
    let mut g = FrameGraph::new();
    build(&mut g, &k, &camera, &depth, &out);
    let mut plan = ex.compile(&g).unwrap();
    // The combine pass reads two images written just before it: without its
    // barriers the reads race the writes.
    let combine = plan
        .passes
        .iter()
        .position(|p| p.name == "combine on async")
        .unwrap();
    assert!(!plan.passes[combine].barriers.is_empty());
    plan.passes[combine].barriers.clear();
    assert!(
        !check_plan(&g, &plan).is_empty(),
        "the plan checker must see the missing barrier too"
    );
    ex.execute_plan_unchecked(g, &plan, &[], &[]).unwrap();
    ex.wait_idle().unwrap();
    let report = gpu.validation_log().report();
    assert!(
        report.count_prefix("SYNC-HAZARD") > 0,
        "expected a sync hazard, got:\n{report}"
    );
}

#[test]
fn destroying_everything_leaves_no_live_objects() {
    let log;
    {
        let gpu = gpu();
        log = gpu.validation_log();
        let k = Kernels::new(&gpu);
        let camera =
            Camera::from_projection(glam::Mat4::perspective_infinite_reverse_rh(1.0, 1.5, 0.5))
                .unwrap();
        // Declared before the executor so they outlive it: the engine's
        // images must outlive the frames that use them.
        let depth = r32f_input(&gpu, "depth", W, H, &scene_depth(&camera, 9));
        let out = r32f_output(&gpu, "result", W, H);
        let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
        for _ in 0..3 {
            let mut g = FrameGraph::new();
            build(&mut g, &k, &camera, &depth, &out);
            ex.execute(g).unwrap();
        }
        // Dropped without waiting: the executor must wait for its own frames.
    }
    let report = log.report();
    assert!(report.is_clean(), "after destroying the context:\n{report}");
}

#[test]
fn a_leaked_object_shows_in_the_leak_report() {
    // The leak check above is only meaningful if a real leak is reported.
    let log;
    {
        let gpu = gpu();
        log = gpu.validation_log();
        let info = vk::SamplerCreateInfo::default();
        let _leaked = unsafe { gpu.device().create_sampler(&info, None) }.unwrap();
    }
    let report = log.report();
    assert!(
        report.errors > 0 && report.messages.iter().any(|m| m.contains("VkSampler")),
        "expected a leak report, got:\n{report}"
    );
}

#[test]
fn bad_bindings_and_foreign_plans_are_errors() {
    let gpu = gpu();
    let k = Kernels::new(&gpu);
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
    let input = r32f_input(&gpu, "in", W, H, &vec![1.0; (W * H) as usize]);
    let mut g = FrameGraph::new();
    let src = g.import_image("in", input.import(Access::ComputeSampledRead));
    let dst = g.create_image("dst", ImageDesc::new_2d(W, H, vk::Format::R32_SFLOAT));
    let pipe = k.affine.clone();
    let mut p = g.add_pass("wrong binding kind", QueueClass::Graphics);
    p.read(src, Access::ComputeSampledRead);
    let dst = p.write(dst, Access::ComputeStorageWrite);
    // Binding 0 is a sampler, given a storage image: must be an error.
    p.record(move |ctx| {
        ctx.dispatch(
            &pipe,
            &[Binding::storage(0, dst), Binding::storage(1, dst)],
            &push2(1.0, 0.0),
            [1, 1, 1],
        )
    });
    let err = ex.execute(g).unwrap_err().to_string();
    assert!(
        err.contains("binding 0") && err.contains("storage image"),
        "{err}"
    );

    let mut g1 = FrameGraph::new();
    let a = g1.import_image("in", input.import(Access::ComputeSampledRead));
    g1.add_pass("reader", QueueClass::Graphics)
        .read(a, Access::ComputeSampledRead);
    let plan = ex.compile(&g1).unwrap();
    let g2 = FrameGraph::new();
    let err = ex
        .execute_plan_unchecked(g2, &plan, &[], &[])
        .unwrap_err()
        .to_string();
    assert!(err.contains("another frame graph"), "{err}");
    ex.wait_idle().unwrap();
    drop(ex);
    assert_clean(&gpu);
}

#[test]
fn the_cpu_waits_only_when_a_frame_slot_comes_round_again() {
    let gpu = gpu();
    let k = Kernels::new(&gpu);
    let camera = Camera::from_projection(glam::Mat4::perspective_rh(1.0, 1.5, 0.5, 40.0)).unwrap();
    let depth = r32f_input(&gpu, "depth", W, H, &scene_depth(&camera, 11));
    let out = r32f_output(&gpu, "result", W, H);
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
    let frame = |ex: &mut GraphExecutor| {
        let mut g = FrameGraph::new();
        build(&mut g, &k, &camera, &depth, &out);
        ex.execute(g).unwrap();
    };
    // Two frames fit in flight: neither execute waited for the GPU, so no
    // statistics have been collected yet.
    frame(&mut ex);
    frame(&mut ex);
    assert!(ex.latest_stats().is_none());
    // The third reuses frame 0's slot and so collects frame 0.
    frame(&mut ex);
    assert_eq!(ex.latest_stats().map(|s| s.frame), Some(0));
    frame(&mut ex);
    assert_eq!(ex.latest_stats().map(|s| s.frame), Some(1));
    // Transients were reused, not re-allocated each frame.
    let pooled = ex.pooled_bytes();
    frame(&mut ex);
    assert_eq!(ex.pooled_bytes(), pooled);
    assert_eq!(ex.wait_idle().unwrap().map(|s| s.frame), Some(4));
    drop(ex);
    assert_clean(&gpu);
}

#[test]
fn the_pipeline_cache_is_persisted_and_reloaded() {
    let dir = std::env::temp_dir().join(format!("vkao-cache-{}", std::process::id()));
    let path = dir.join("pipelines.bin");
    let config = vkao::GpuConfig {
        validation: Some(true),
        pipeline_cache: Some(path.clone()),
        ..Default::default()
    };
    {
        let gpu = vkao::Gpu::new(&config).unwrap();
        let _k = Kernels::new(&gpu);
        assert_clean(&gpu);
    }
    let first = std::fs::read(&path).expect("cache written on drop");
    // At least Vulkan's 32-byte header naming this device (lavapipe keeps
    // only the header; its compiled code lives in Mesa's own disk cache).
    assert!(first.len() >= 32, "cache holds {} bytes", first.len());
    let vendor = u32::from_le_bytes([first[8], first[9], first[10], first[11]]);
    let probe = vkao::Gpu::new(&vkao::GpuConfig {
        validation: Some(false),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(vendor, probe.info().vendor_id);
    assert_eq!(&first[16..32], &probe.info().pipeline_cache_uuid[..]);
    drop(probe);
    {
        let gpu = vkao::Gpu::new(&config).unwrap();
        let _k = Kernels::new(&gpu);
        assert_clean(&gpu);
    }
    // A corrupt cache file is ignored, not fed to the driver.
    std::fs::write(&path, b"not a pipeline cache").unwrap();
    {
        let gpu = vkao::Gpu::new(&config).unwrap();
        let _k = Kernels::new(&gpu);
        assert_clean(&gpu);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_pipeline_cache_path_that_is_not_a_cache_is_neither_read_nor_overwritten() {
    let dir = std::env::temp_dir().join(format!("vkao-cache-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let open = |path: &std::path::Path| {
        vkao::Gpu::new(&vkao::GpuConfig {
            validation: Some(true),
            pipeline_cache: Some(path.to_owned()),
            ..Default::default()
        })
        .unwrap()
    };
    // Each used to cost something: /dev/full was read until the process
    // was killed for memory, a FIFO hung start-up, a user's file was
    // replaced by a 32-byte cache, a folder failed silently beside a stray
    // NAME.tmp.
    let fifo = dir.join("fifo");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let folder = dir.join("folder");
    std::fs::create_dir_all(&folder).unwrap();
    let notes = dir.join("notes.txt");
    std::fs::write(&notes, b"someone's notes, longer than a cache header is").unwrap();
    // A real cache of another device: the same header with another vendor.
    let other = dir.join("other-device.bin");
    let ours = dir.join("ours.bin");
    drop(open(&ours));
    let fresh = std::fs::read(&ours).unwrap();
    let mut data = fresh.clone();
    data[8] ^= 0xff;
    std::fs::write(&other, &data).unwrap();
    let cases: [(&std::path::Path, &str); 5] = [
        (std::path::Path::new("/dev/full"), "character device"),
        (&fifo, "FIFO"),
        (&folder, "folder"),
        (&notes, "not a Vulkan pipeline cache"),
        (&other, "not a Vulkan pipeline cache"),
    ];
    for (path, why) in cases {
        // Only regular files are read back here: /dev/full never ends.
        let contents = |p: &std::path::Path| p.is_file().then(|| std::fs::read(p).unwrap());
        let before = contents(path);
        let gpu = open(path);
        let _k = Kernels::new(&gpu);
        let problem = gpu.pipeline_cache_problem().unwrap_or_default();
        assert!(
            problem.contains(&path.display().to_string()) && problem.contains(why),
            "{}: {problem}",
            path.display()
        );
        let saved = gpu.save_pipeline_cache().unwrap_err().to_string();
        assert!(saved.contains(why), "{saved}");
        assert_clean(&gpu);
        drop(gpu);
        assert_eq!(contents(path), before);
    }
    // This device's cache from another driver build (another UUID) is
    // vkao's own, out of date: replaced, not kept forever.
    let mut stale = fresh.clone();
    stale[16] ^= 0xff;
    std::fs::write(&ours, &stale).unwrap();
    let gpu = open(&ours);
    assert_eq!(gpu.pipeline_cache_problem(), None);
    gpu.save_pipeline_cache().unwrap();
    drop(gpu);
    assert_eq!(&std::fs::read(&ours).unwrap()[..32], &fresh[..32]);
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    // Nothing but the files made above is left: no temporary beside any of them.
    let mut left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        [
            "fifo",
            "folder",
            "notes.txt",
            "other-device.bin",
            "ours.bin"
        ]
    );
    assert_eq!(std::fs::read_dir(&folder).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn vkao_device_picks_by_name_and_explains_a_miss() {
    let config = vkao::GpuConfig {
        validation: Some(false),
        device: Some("no-such-device-xyz".into()),
        ..Default::default()
    };
    let err = vkao::Gpu::new(&config).unwrap_err().to_string();
    assert!(
        err.contains("no-such-device-xyz") && err.contains("devices seen"),
        "{err}"
    );
    let any = vkao::Gpu::new(&vkao::GpuConfig {
        validation: Some(false),
        ..Default::default()
    })
    .unwrap();
    let part: String = any.info().name.chars().take(6).collect();
    let named = vkao::Gpu::new(&vkao::GpuConfig {
        validation: Some(false),
        device: Some(part.to_uppercase()),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(named.info().name, any.info().name);
}

/// After a resize the old size's transients stay pooled (for 8 frames);
/// `trim` gives back exactly what the last frame did not use, without
/// waiting for that frame, and the next frame at the new size allocates
/// nothing.
#[test]
fn trim_gives_back_what_the_last_frame_did_not_use() {
    let gpu = gpu();
    let t = vkao::ao::Techniques::new(&gpu);
    let settings: vkao::ao::AoSettings = "gtao:high".parse().unwrap();
    let mut keep = Vec::new();
    let mut frame = |ex: &mut GraphExecutor, w: u32, h: u32| {
        let camera = test_camera(w, h);
        let (hw, _) = TestScene::new(4).render(&camera, w, h);
        let depth = d32_depth(&gpu, &hw, w, h);
        let out = r16f_output(&gpu, w, h);
        let mut g = FrameGraph::new();
        let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
        t.add(&mut g, &inputs, &settings).unwrap();
        ex.execute(g).unwrap();
        keep.push((depth, out));
    };
    // What a frame at the small size alone keeps pooled.
    let mut fresh = GraphExecutor::new(&gpu, LaneMode::Auto).unwrap();
    frame(&mut fresh, 200, 120);
    let small_alone = fresh.pooled_bytes();
    fresh.wait_idle().unwrap();
    drop(fresh);

    let mut ex = GraphExecutor::new(&gpu, LaneMode::Auto).unwrap();
    assert_eq!(ex.trim().unwrap(), 0, "nothing to trim before any frame");
    frame(&mut ex, 320, 180);
    frame(&mut ex, 320, 180);
    let large = ex.pooled_bytes();
    frame(&mut ex, 200, 120);
    let both = ex.pooled_bytes();
    assert!(both > large, "the resize allocated: {large} -> {both}");
    let freed = ex.trim().unwrap();
    assert_eq!(
        ex.pooled_bytes(),
        small_alone,
        "trim kept more than the last frame uses"
    );
    assert_eq!(freed, both - small_alone);
    frame(&mut ex, 200, 120);
    assert_eq!(
        ex.pooled_bytes(),
        small_alone,
        "trim freed what the last frame uses"
    );
    ex.wait_idle().unwrap();
    drop(ex);
    drop(keep);
    assert_clean(&gpu);
}

/// What is submitted, not what one queue happens to serialise: each frame's
/// first submission waits for the frame before's last, and every submission
/// waits for the submissions the plan says it depends on. (A frame that
/// skipped the first wait ran clean on lavapipe's single queue.)
#[test]
fn every_frame_waits_for_the_one_before_and_each_submission_for_its_inputs() {
    let gpu = gpu();
    let t = vkao::ao::Techniques::new(&gpu);
    let (w, h) = (64u32, 48u32);
    let camera = test_camera(w, h);
    let (hw, _) = TestScene::new(3).render(&camera, w, h);
    let depth = d32_depth(&gpu, &hw, w, h);
    let out = readback_target(&gpu, "ao", w, h, vk::Format::R8_UNORM);
    let settings: vkao::ao::AoSettings = "cacao:high".parse().unwrap();
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
    let mut frames = Vec::new();
    let mut plan = None;
    for frame in 0..3 {
        let mut g = FrameGraph::new();
        let inputs = depth_only_inputs(&mut g, &depth, &out, camera, frame);
        let o = t.add(&mut g, &inputs, &settings).unwrap();
        export_to_graphics(&mut g, o, &gpu);
        plan = Some(ex.compile(&g).unwrap());
        ex.execute(g).unwrap();
        frames.push(ex.wait_idle().unwrap().expect("stats of the frame"));
    }
    let plan = plan.unwrap();
    assert!(plan.submissions.len() >= 2, "a chain on two lanes:\n{plan}");
    for (n, stats) in frames.iter().enumerate() {
        assert_eq!(stats.submitted.len(), plan.submissions.len());
        for (i, (sub, done)) in plan.submissions.iter().zip(&stats.submitted).enumerate() {
            assert_eq!(done.lane, sub.lane, "frame {n} submission {i}");
            for w in &sub.waits {
                let dep = &stats.submitted[w.submission];
                assert!(
                    done.waits.contains(&(dep.lane, dep.signal)),
                    "frame {n}: submission {i} does not wait for submission {}: {done:?}",
                    w.submission
                );
            }
        }
    }
    for pair in frames.windows(2) {
        let exit = pair[0].submitted.last().unwrap();
        assert!(
            pair[1].submitted[0]
                .waits
                .contains(&(exit.lane, exit.signal)),
            "frame {} does not wait for frame {}'s last submission: {:?}",
            pair[1].frame,
            pair[0].frame,
            pair[1].submitted[0]
        );
    }
    assert_clean(&gpu);
}
