//! GTAO on the device: the depth pyramid and the horizon pass against their
//! CPU twins for every preset, the denoised output, a flat plane, and the
//! bottom of a groove and a box corner against the ray-traced visible
//! fraction, in single and split lanes under validation.

use crate::common::*;
use ash::vk;
use glam::Vec3;
use vkao::ao::*;
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::reference::gtao as gtao_twin;
use vkao::reference::raytrace::Bvh;

struct Run {
    raw: Vec<[f32; 2]>,
    out: Vec<f32>,
}

#[allow(clippy::too_many_arguments)] // a test helper; each case varies a different one
fn run(
    gpu: &vkao::Gpu,
    gtao: &Gtao,
    hw: &[f32],
    camera: Camera,
    w: u32,
    h: u32,
    s: &GtaoSettings,
    mode: LaneMode,
) -> Run {
    let depth = d32_depth(gpu, hw, w, h);
    let out = readback_target(gpu, "ao", w, h, vk::Format::R8_UNORM);
    let raw_rb = Image::new(
        gpu,
        "raw",
        ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM),
        vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    let mut ex = GraphExecutor::new(gpu, mode).unwrap();
    let mut g = FrameGraph::new();
    let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
    let mips = g.create_image(
        "pyramid",
        ImageDesc::new_2d(w, h, vk::Format::R16_SFLOAT).with_mips(GTAO_MIPS),
    );
    let mips = gtao.add_prefilter(&mut g, &inputs, mips, s).unwrap();
    let raw = g.create_image("raw", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
    let (raw, _) = gtao.add_main(&mut g, &inputs, s, mips, raw, None).unwrap();
    copy_out(&mut g, raw, &raw_rb);
    ex.execute(g).unwrap();
    // The plain chain too, for its output.
    execute_chain(&mut ex, gpu, (&depth, &out), camera, |g, inputs| {
        gtao.add(g, inputs, s)
    });
    drop(ex);
    let raw = raw_rb
        .download(Access::TransferSrc)
        .unwrap()
        .chunks_exact(2)
        .map(|c| [c[0] as f32 / 255.0, c[1] as f32 / 255.0])
        .collect();
    let out = unorm8_values(&out);
    Run { raw, out }
}

fn mae(a: impl Iterator<Item = f32>, b: impl Iterator<Item = f32>) -> f32 {
    let v: Vec<f32> = a.zip(b).map(|(x, y)| (x - y).abs()).collect();
    v.iter().sum::<f32>() / v.len() as f32
}

#[test]
fn every_preset_matches_the_reference_in_both_lane_modes() {
    let gpu = gpu();
    let gtao = Gtao::new(&gpu).unwrap();
    let (w, h) = (91u32, 57u32);
    let camera = test_camera(w, h);
    let mut rows = Vec::new();
    for (i, quality) in GtaoQuality::ALL.into_iter().enumerate() {
        let (hw, _) = TestScene::new(60 + i as u64).render(&camera, w, h);
        let s = {
            let mut s = GtaoSettings::preset(quality);
            s.noise = if i % 2 == 0 {
                NoiseKind::InterleavedGradient
            } else {
                NoiseKind::Blue
            };
            s
        };
        let gpu_run = run(&gpu, &gtao, &hw, camera, w, h, &s, LaneMode::Split);
        let pyramid = gtao_twin::prefilter(
            &camera,
            &hw,
            w,
            h,
            GTAO_MIPS,
            s.effective_radius() * s.falloff_range,
        );
        let noise = gtao.noise_texture();
        let inputs = gtao_twin::GtaoInputs {
            camera: &camera,
            depth: &hw,
            pyramid: &pyramid,
            normals: None,
            noise: &noise,
            noise_offset: vkao::ao::noise_offset(0),
        };
        let raw = gtao_twin::gtao(&inputs, &s);
        let raw_mae = mae(gpu_run.raw.iter().map(|t| t[0]), raw.iter().map(|t| t[0]));
        let edges_differ = gpu_run
            .raw
            .iter()
            .zip(&raw)
            .filter(|(a, b)| a[1] != b[1])
            .count();
        // The denoiser on the GPU's own raw result, so this compares one node.
        let den = gtao_twin::denoise(&gpu_run.raw, w, h, s.denoise_blur_beta);
        let out_mae = mae(
            gpu_run.out.iter().copied(),
            den.iter()
                .map(|t| vkao::reference::ssao::unorm8(gtao_twin::finish(t[0], &s))),
        );
        rows.push(format!(
            "{quality:?}: raw {:.3}/255, denoised {:.3}/255, edges differ in {edges_differ}",
            raw_mae * 255.0,
            out_mae * 255.0
        ));
        assert!(
            raw_mae < 1.0 / 255.0,
            "{quality:?}: horizon pass mean abs error {} /255",
            raw_mae * 255.0
        );
        assert!(
            edges_differ * 100 <= 3 * raw.len(),
            "{quality:?}: packed edges differ in {edges_differ} texels"
        );
        assert!(
            out_mae < 0.5 / 255.0,
            "{quality:?}: denoise mean abs error {} /255",
            out_mae * 255.0
        );
        assert!(
            gpu_run.out.iter().any(|&v| v < 0.7),
            "{quality:?}: no occlusion"
        );
        let single = run(&gpu, &gtao, &hw, camera, w, h, &s, LaneMode::Single);
        assert_eq!(
            single.out, gpu_run.out,
            "{quality:?}: single and split lanes differ"
        );
    }
    eprintln!("{}", rows.join("\n"));
    assert_clean(&gpu);
}

#[test]
fn a_plane_is_unoccluded_and_a_groove_and_a_box_corner_match_the_ray_tracer() {
    let gpu = gpu();
    let gtao = Gtao::new(&gpu).unwrap();
    let (w, h) = PROBE_SIZE;
    // Raw visibility (no final power) with a radius large against the pixel footprint.
    let s = {
        let mut s = GtaoSettings::preset(GtaoQuality::Ultra);
        s.radius = 3.0;
        s.final_value_power = 1.0;
        s
    };
    let (plane, cases) = probe_scenes();
    let out = run(
        &gpu,
        &gtao,
        &plane.depth,
        plane.camera,
        w,
        h,
        &s,
        LaneMode::Split,
    )
    .out;
    assert!(mean(&out) > 0.98, "a plane: mean visibility {}", mean(&out));
    for case in cases {
        let r = run(
            &gpu,
            &gtao,
            &case.depth,
            case.camera,
            w,
            h,
            &s,
            LaneMode::Single,
        );
        // With the paper's estimator and XeGTAO's radius multiplier,
        // measured 0.592 against 0.562 at the groove and 0.318 against 0.317
        // in the box corner with ultra's 5 × 3 (0.322 at 9 × 3; before the
        // estimator change: 0.15 to 0.19 too light).
        case.assert_matches(&r.out, s.radius, "GTAO ultra", 0.05);
    }
    assert_clean(&gpu);
}

/// An open plane seen from head height at `elevation_degrees` below the
/// horizon (the centre of the view), 320x180, 60° field of view.
fn open_plane_view(bvh: &Bvh, elevation_degrees: f32) -> (Vec<f32>, Camera) {
    let (w, h) = (320u32, 180u32);
    let mut proj = glam::Mat4::perspective_rh(60f32.to_radians(), w as f32 / h as f32, 100.0, 0.1);
    proj.y_axis.y = -proj.y_axis.y;
    let e = elevation_degrees.to_radians();
    let eye = Vec3::new(0.0, 1.7, 0.0);
    let target = eye + Vec3::new(0.0, -e.sin(), -e.cos().max(1e-3));
    let up = if elevation_degrees > 89.0 {
        -Vec3::Z
    } else {
        Vec3::Y
    };
    let camera = Camera::from_projection(proj)
        .unwrap()
        .with_view(glam::Mat4::look_at_rh(eye, target, up))
        .unwrap();
    (raster_by_tracing(bvh, &camera, w, h), camera)
}

#[test]
fn an_open_plane_is_unoccluded_at_every_elevation_with_the_default_settings() {
    // The tracer's answer on an open plane is exactly 1 everywhere. GTAO
    // used to miss it two ways: slices uniform on screen rather than around
    // the view vector (off the image centre they bunch, so the mean over
    // slices came out 0.973 where the plane faces the camera and 1.024 at
    // 5°), and taps rounded to whole pixels, which leave the slice and on a
    // plane seen at an angle lie above its horizon. Through the final power
    // that was 0.942 (looking straight down) to 0.992, 0.992 at 10°. Now
    // 0.9946-0.9997 here: the farther taps read the texel under them, half
    // a pixel off in depth, and the 16-bit working depth rounds. The bound
    // sits below ultra at 10° (0.9946) and above the old estimator at every
    // elevation. Low (one slice a pixel) is left out: its per-pixel
    // estimate spreads widely at grazing angles and the clamp before the
    // final power still darkens it (0.974 at 10°).
    let gpu = gpu();
    let gtao = Gtao::new(&gpu).unwrap();
    let (w, h) = (320u32, 180u32);
    let floor = vkao::scene::Mesh::quad(Vec3::ZERO, Vec3::X, -Vec3::Z, 200.0);
    let bvh = Bvh::new(&floor);
    for quality in [GtaoQuality::Medium, GtaoQuality::High, GtaoQuality::Ultra] {
        let s = GtaoSettings::preset(quality);
        for elevation in [10.0, 30.0, 60.0, 89.5] {
            let (hw, camera) = open_plane_view(&bvh, elevation);
            let out = run(&gpu, &gtao, &hw, camera, w, h, &s, LaneMode::Single).out;
            let ground: Vec<f32> = out
                .iter()
                .zip(&hw)
                .filter(|(_, &d)| !camera.is_sky(d))
                .map(|(&v, _)| v)
                .collect();
            let mean = ground.iter().sum::<f32>() / ground.len() as f32;
            eprintln!("{quality:?} at {elevation}°: mean visibility {mean:.4}");
            assert!(
                mean >= 0.994,
                "{quality:?}: an open plane at {elevation}° has mean visibility {mean}, the tracer 1"
            );
        }
    }
    assert_clean(&gpu);
}

/// One temporal frame: hardware depth, camera, motion vectors (pixels, RG).
type Frame = (Vec<f32>, Camera, Option<Vec<f32>>);

/// Runs `frames` consecutive temporal frames (frame indices `first..`) with
/// one executor and node; returns the last output.
#[allow(clippy::too_many_arguments)] // a test helper
fn temporal(
    gpu: &vkao::Gpu,
    gtao: &Gtao,
    ex: &mut GraphExecutor,
    frames: &[Frame],
    first: u32,
    w: u32,
    h: u32,
    s: &GtaoSettings,
) -> Vec<f32> {
    let out = readback_target(gpu, "ao", w, h, vk::Format::R8_UNORM);
    let mut keep = Vec::new();
    for (i, (hw, camera, motion)) in frames.iter().enumerate() {
        let depth = d32_depth(gpu, hw, w, h);
        let mv = motion.as_ref().map(|m| {
            let img = Image::new(
                gpu,
                "motion",
                ImageDesc::new_2d(w, h, vk::Format::R32G32_SFLOAT),
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            )
            .unwrap();
            img.upload(&f32_bytes(m), Access::Nothing, Access::ComputeSampledRead)
                .unwrap();
            img
        });
        let mut g = FrameGraph::new();
        let d = g.import_image("depth", depth.import(Access::ComputeSampledRead));
        let o = g.import_image("ao", out.import(Access::Nothing));
        let m = mv
            .as_ref()
            .map(|img| g.import_image("motion", img.import(Access::ComputeSampledRead)));
        let inputs = AoInputs {
            depth: d,
            normals: None,
            camera: *camera,
            output: o,
            frame: first + i as u32,
            queue: QueueClass::AsyncCompute,
        };
        let o = gtao.add_temporal(&mut g, &inputs, s, m).unwrap();
        export_to_graphics(&mut g, o, gpu);
        ex.execute(g).unwrap();
        keep.push((depth, mv));
    }
    ex.wait_idle().unwrap();
    drop(keep);
    unorm8_values(&out)
}

#[test]
fn temporal_gtao_converges_to_full_directional_and_rejects_disoccluded_history() {
    let gpu = gpu();
    let (w, h) = (96u32, 64u32);
    let s = GtaoSettings::preset(GtaoQuality::Ultra);
    let (slices, _) = s.quality.slices_steps();
    let scene = TestScene::new(21);
    let camera = test_camera(w, h);
    let (hw, _) = scene.render(&camera, w, h);
    let full_node = Gtao::new(&gpu).unwrap();
    let full = run(&gpu, &full_node, &hw, camera, w, h, &s, LaneMode::Split).out;

    // A still camera: after one cycle of slices the running mean is the full result.
    let node = Gtao::new(&gpu).unwrap();
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
    let still: Vec<_> = (0..slices).map(|_| (hw.clone(), camera, None)).collect();
    let converged = temporal(&gpu, &node, &mut ex, &still, 0, w, h, &s);
    let e = mae(converged.iter().copied(), full.iter().copied());
    let first = temporal(
        &gpu,
        &Gtao::new(&gpu).unwrap(),
        &mut GraphExecutor::new(&gpu, LaneMode::Split).unwrap(),
        &still[..1],
        0,
        w,
        h,
        &s,
    );
    let e1 = mae(first.iter().copied(), full.iter().copied());
    eprintln!(
        "temporal vs full-directional: one frame {:.3}/255, after {slices} frames {:.3}/255",
        e1 * 255.0,
        e * 255.0
    );
    assert!(
        e < 0.5 / 255.0,
        "after {slices} frames the temporal result differs by {} /255",
        e * 255.0
    );
    assert!(
        e1 > 4.0 * e,
        "one slice should be far from converged ({e1} vs {e})"
    );

    // The camera moves sideways: pixels that saw a sphere last frame and see
    // the wall or floor now must not inherit the sphere's history.
    let view2 =
        glam::Mat4::look_at_rh(Vec3::new(1.7, 2.2, 4.5), Vec3::new(1.2, 0.4, -0.8), Vec3::Y);
    let camera2 = Camera::from_projection(camera.projection())
        .unwrap()
        .with_view(view2)
        .unwrap();
    let (hw2, _) = scene.render(&camera2, w, h);
    let lin1 = vkao::reference::linearize_depth(&camera, &hw, w, h);
    let lin2 = vkao::reference::linearize_depth(&camera2, &hw2, w, h);
    let mut motion = Vec::with_capacity((w * h * 2) as usize);
    let mut disoccluded = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let (nx, ny) = Camera::pixel_ndc(x, y, w, h);
            if lin2[i].is_infinite() {
                motion.extend([0.0, 0.0]);
                continue;
            }
            let world = camera2
                .view()
                .inverse()
                .transform_point3(camera2.view_from_ndc(nx, ny, camera2.forward_sign() * lin2[i]));
            let (px, py) = camera.project(camera.view().transform_point3(world));
            let (ox, oy) = (
                (px * 0.5 + 0.5) * w as f32 - 0.5,
                (py * 0.5 + 0.5) * h as f32 - 0.5,
            );
            motion.extend([x as f32 - ox, y as f32 - oy]);
            let (qx, qy) = (ox.round() as i64, oy.round() as i64);
            if qx >= 0 && qy >= 0 && qx < w as i64 && qy < h as i64 {
                let before = lin1[(qy as u32 * w + qx as u32) as usize];
                // Last frame saw something much nearer there: the surface was hidden.
                if before < lin2[i] * 0.8 {
                    disoccluded.push(i);
                }
            }
        }
    }
    assert!(
        disoccluded.len() > 20,
        "the move must uncover something ({} pixels)",
        disoccluded.len()
    );
    let mut frames = still.clone();
    frames.push((hw2.clone(), camera2, Some(motion)));
    let moved = temporal(
        &gpu,
        &Gtao::new(&gpu).unwrap(),
        &mut GraphExecutor::new(&gpu, LaneMode::Split).unwrap(),
        &frames,
        0,
        w,
        h,
        &s,
    );
    // The same frame with no history at all: what rejected pixels must show
    // (before the denoiser mixes in neighbours, which may keep history).
    let fresh = temporal(
        &gpu,
        &Gtao::new(&gpu).unwrap(),
        &mut GraphExecutor::new(&gpu, LaneMode::Split).unwrap(),
        &frames[slices as usize..],
        slices,
        w,
        h,
        &s,
    );
    let ghost = disoccluded
        .iter()
        .filter(|&&i| (moved[i] - fresh[i]).abs() > 0.25)
        .count();
    let mean_diff = disoccluded
        .iter()
        .map(|&i| (moved[i] - fresh[i]).abs())
        .sum::<f32>()
        / disoccluded.len() as f32;
    eprintln!("disoccluded pixels: {}, differing from no-history by more than 0.25: {ghost}, mean difference {:.2}/255", disoccluded.len(), mean_diff * 255.0);
    // Measured with the paper's estimator (one slice's estimate is stored
    // unclamped, so a frame without history is noisier): 13.4/255 and 2 of
    // 25 pixels beyond 0.25 with rejection (the denoiser mixes in neighbours
    // that keep their history), 67.6/255 and 11 with rejection switched off.
    assert!(
        ghost <= 3 && mean_diff < 30.0 / 255.0,
        "disoccluded pixels kept the old surface's history: mean difference {} /255",
        mean_diff * 255.0
    );
    assert_clean(&gpu);
}

#[test]
fn multi_bounce_brightens_as_the_fit_says_and_bent_normals_lean_away_from_occluders() {
    let gpu = gpu();
    let gtao = Gtao::new(&gpu).unwrap();
    let (w, h) = (160u32, 120u32);
    let mut proj = glam::Mat4::perspective_rh(1.2, w as f32 / h as f32, 100.0, 0.05);
    proj.y_axis.y = -proj.y_axis.y;
    let big = 200.0;
    let mut m = vkao::scene::Mesh::new();
    m.append(&vkao::scene::Mesh::quad(Vec3::ZERO, Vec3::X, -Vec3::Z, big));
    m.append(&vkao::scene::Mesh::quad(
        Vec3::new(0.0, big, 0.0),
        Vec3::Z,
        Vec3::Y,
        big,
    )); // wall x = 0
    let bvh = Bvh::new(&m);
    let camera = Camera::from_projection(proj)
        .unwrap()
        .with_view(glam::Mat4::look_at_rh(
            Vec3::new(3.0, 2.5, 0.0),
            Vec3::ZERO,
            Vec3::Y,
        ))
        .unwrap();
    let hw = raster_by_tracing(&bvh, &camera, w, h);
    let s = {
        let mut s = GtaoSettings::preset(GtaoQuality::High);
        s.radius = 3.0;
        s
    };
    let plain = run(&gpu, &gtao, &hw, camera, w, h, &s, LaneMode::Single).out;

    let depth = d32_depth(&gpu, &hw, w, h);
    let out = readback_target(&gpu, "ao", w, h, vk::Format::R8_UNORM);
    let bent = readback_target(&gpu, "bent", w, h, vk::Format::R8G8B8A8_UNORM);
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
    let mut g = FrameGraph::new();
    let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
    let b = g.import_image("bent", bent.import(Access::Nothing));
    let bounce = {
        let mut s = s;
        s.multi_bounce_albedo = Some(0.8);
        s
    };
    let (o, b) = gtao
        .add_with_bent_normals(&mut g, &inputs, &bounce, b)
        .unwrap();
    export_for_readback(&mut g, o);
    export_for_readback(&mut g, b);
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    drop(ex);
    let bounced: Vec<f32> = unorm8_values(&out);
    let fit = |v: f32, rho: f32| {
        ((v * (2.0404 * rho - 0.3324) + (-4.7951 * rho + 0.6417)) * v + (2.7552 * rho + 0.6903)) * v
    };
    let mut worst = 0.0f32;
    for (p, bo) in plain.iter().zip(&bounced) {
        worst = worst.max((bo - p.max(fit(*p, 0.8))).abs());
    }
    // Rounding of the plain output to 8 bits before the fit is the only difference.
    assert!(
        worst <= 3.0 / 255.0,
        "multi-bounce differs from the fit by {worst}"
    );
    assert!(
        bounced.iter().sum::<f32>() > plain.iter().sum::<f32>() + 1.0,
        "multi-bounce must brighten"
    );

    let texels = bent.download(Access::TransferSrc).unwrap();
    let inv = camera.view().inverse();
    let bent_at = |x: u32, y: u32| {
        let t = &texels[((y * w + x) * 4) as usize..][..4];
        let v = Vec3::new(t[0] as f32, t[1] as f32, t[2] as f32) / 255.0 * 2.0 - 1.0;
        inv.transform_vector3(v).normalize()
    };
    let pixel_of = |p: Vec3| {
        let (nx, ny) = camera.project(camera.view().transform_point3(p));
        (
            ((nx * 0.5 + 0.5) * w as f32) as u32,
            ((ny * 0.5 + 0.5) * h as f32) as u32,
        )
    };
    // Open floor far from the wall: bent normal is the floor normal.
    let (fx, fy) = pixel_of(Vec3::new(2.0, 0.0, 0.6));
    let open = bent_at(fx, fy);
    assert!(open.dot(Vec3::Y) > 0.95, "open floor bent normal {open}");
    // Next to the wall: it leans away from the wall (towards +x).
    let (cx, cy) = pixel_of(Vec3::new(0.15, 0.0, 0.0));
    let crease = bent_at(cx, cy);
    assert!(
        crease.x > 0.2 && crease.y > 0.5,
        "bent normal at the wall's foot {crease}"
    );
    assert_clean(&gpu);
}

#[test]
fn the_adaptive_preset_runs_clean_and_lands_between_low_and_ultra() {
    let gpu = gpu();
    let gtao = Gtao::new(&gpu).unwrap();
    let (w, h) = (128u32, 80u32);
    let camera = test_camera(w, h);
    let (hw, _) = TestScene::new(33).render(&camera, w, h);
    let ultra = run(
        &gpu,
        &gtao,
        &hw,
        camera,
        w,
        h,
        &GtaoSettings::preset(GtaoQuality::Ultra),
        LaneMode::Single,
    )
    .out;
    let low = run(
        &gpu,
        &gtao,
        &hw,
        camera,
        w,
        h,
        &GtaoSettings::preset(GtaoQuality::Low),
        LaneMode::Single,
    )
    .out;
    let depth = d32_depth(&gpu, &hw, w, h);
    let out = readback_target(&gpu, "ao", w, h, vk::Format::R8_UNORM);
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
    let mut g = FrameGraph::new();
    let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
    let adaptive_ultra = {
        let mut s = GtaoSettings::preset(GtaoQuality::Ultra);
        s.mode = GtaoMode::Adaptive;
        s
    };
    let o = gtao.add(&mut g, &inputs, &adaptive_ultra).unwrap();
    export_for_readback(&mut g, o);
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    drop(ex);
    let adaptive: Vec<f32> = unorm8_values(&out);
    let (e_adaptive, e_low) = (
        mae(adaptive.iter().copied(), ultra.iter().copied()),
        mae(low.iter().copied(), ultra.iter().copied()),
    );
    eprintln!(
        "against ultra: adaptive {:.2}/255, low {:.2}/255",
        e_adaptive * 255.0,
        e_low * 255.0
    );
    assert!(
        e_adaptive < e_low,
        "adaptive ({e_adaptive}) must be closer to ultra than its one-slice base ({e_low})"
    );
    assert_clean(&gpu);
}
