//! HBAO on the device: the horizon pass and the cross-bilateral blur
//! against their CPU twins for 4 and 8 directions, a plane, and the foot of
//! a wall and a box corner against the ray tracer, in both lane modes.

use crate::common::*;
use ash::vk;
use vkao::ao::*;
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::reference::normals::DepthView;

#[allow(clippy::too_many_arguments)] // a test helper; each case varies a different one
fn run(
    gpu: &vkao::Gpu,
    hbao: &Hbao,
    hw: &[f32],
    camera: Camera,
    w: u32,
    h: u32,
    s: &HbaoSettings,
    mode: LaneMode,
) -> (Vec<f32>, Vec<f32>) {
    let depth = d32_depth(gpu, hw, w, h);
    let out = readback_target(gpu, "ao", w, h, vk::Format::R8_UNORM);
    let raw_rb = Image::new(
        gpu,
        "raw",
        ImageDesc::new_2d(w, h, vkao::ao::HBAO_RAW_FORMAT),
        vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    let mut ex = GraphExecutor::new(gpu, mode).unwrap();
    let mut g = FrameGraph::new();
    let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
    let raw = g.create_image("raw", ImageDesc::new_2d(w, h, vkao::ao::HBAO_RAW_FORMAT));
    let raw = hbao.add_main(&mut g, &inputs, s, raw).unwrap();
    copy_out(&mut g, raw, &raw_rb);
    ex.execute(g).unwrap();
    execute_chain(&mut ex, gpu, (&depth, &out), camera, |g, inputs| {
        hbao.add(g, inputs, s)
    });
    drop(ex);
    // Occlusion is the first of each texel's two 16-bit floats.
    let raw = raw_rb
        .download(Access::TransferSrc)
        .unwrap()
        .chunks_exact(4)
        .map(|c| f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
        .collect();
    let out = unorm8_values(&out);
    (raw, out)
}

fn mae(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f32>() / a.len() as f32
}

#[test]
fn both_direction_counts_match_the_reference_in_both_lane_modes() {
    let gpu = gpu();
    let hbao = Hbao::new(&gpu).unwrap();
    let (w, h) = (93u32, 61u32);
    let camera = test_camera(w, h);
    for (i, q) in HbaoQuality::ALL.into_iter().enumerate() {
        let dirs = q.directions();
        let (hw, _) = TestScene::new(80 + i as u64).render(&camera, w, h);
        let s = HbaoSettings::preset(q);
        let (raw, out) = run(&gpu, &hbao, &hw, camera, w, h, &s, LaneMode::Split);
        let view = DepthView {
            camera: &camera,
            depth: &hw,
            width: w,
            height: h,
        };
        let ref_raw = vkao::reference::hbao::hbao(&view, None, &s);
        let raw_mae = mae(&raw, &ref_raw);
        // The blur fed the GPU's own raw AO isolates the blur node.
        let bx: Vec<f32> = vkao::reference::hbao::blur(&view, &raw, 0, s.blur_sharpness)
            .iter()
            .map(|&v| vkao::reference::ssao::unorm8(v))
            .collect();
        let vis: Vec<f32> = vkao::reference::hbao::blur(&view, &bx, 1, s.blur_sharpness)
            .iter()
            .map(|&v| vkao::reference::ssao::unorm8(1.0 - v))
            .collect();
        let out_mae = mae(&out, &vis);
        eprintln!(
            "{dirs} directions: raw {:.3}/255, blurred {:.3}/255",
            raw_mae * 255.0,
            out_mae * 255.0
        );
        assert!(
            raw_mae < 1.0 / 255.0,
            "{dirs} directions: horizon pass {} /255",
            raw_mae * 255.0
        );
        assert!(
            out_mae < 0.5 / 255.0,
            "{dirs} directions: blur {} /255",
            out_mae * 255.0
        );
        assert!(
            out.iter().any(|&v| v < 0.9),
            "{dirs} directions: no occlusion"
        );
        let (_, single) = run(&gpu, &hbao, &hw, camera, w, h, &s, LaneMode::Single);
        assert_eq!(
            single, out,
            "{dirs} directions: single and split lanes differ"
        );
    }
    assert_clean(&gpu);
}

#[test]
fn a_plane_is_unoccluded_and_a_groove_and_a_box_corner_match_the_ray_tracer() {
    let gpu = gpu();
    let hbao = Hbao::new(&gpu).unwrap();
    let (w, h) = PROBE_SIZE;
    // The default angle bias absorbs the plane's depth-quantisation noise.
    let plane_settings = {
        let mut s = HbaoSettings::preset(HbaoQuality::EightDirections);
        s.radius = 3.0;
        s.steps = 12;
        s
    };
    // No bias and a large radius at the probes: the plain horizon integral.
    let s = {
        let mut s = plane_settings;
        s.angle_bias = 0.0;
        s
    };
    let (plane, cases) = probe_scenes();
    let (_, out) = run(
        &gpu,
        &hbao,
        &plane.depth,
        plane.camera,
        w,
        h,
        &plane_settings,
        LaneMode::Split,
    );
    assert!(mean(&out) > 0.98, "a plane: mean visibility {}", mean(&out));
    for case in cases {
        let (_, out) = run(
            &gpu,
            &hbao,
            &case.depth,
            case.camera,
            w,
            h,
            &s,
            LaneMode::Single,
        );
        // Measured: 0.561 vs 0.562 at the wall's foot, 0.318 vs 0.317 in the corner.
        case.assert_matches(&out, s.radius, "HBAO 8 directions", 0.03);
    }
    assert_clean(&gpu);
}

#[test]
fn the_cache_aware_deinterleaved_variant_agrees_with_the_plain_one() {
    let gpu = gpu();
    let hbao = Hbao::new(&gpu).unwrap();
    let (w, h) = (160u32, 96u32);
    let camera = test_camera(w, h);
    let (hw, _) = TestScene::new(91).render(&camera, w, h);
    let s = {
        let mut s = HbaoSettings::preset(HbaoQuality::EightDirections);
        s.radius = 1.0;
        s
    };
    let (_, plain) = run(&gpu, &hbao, &hw, camera, w, h, &s, LaneMode::Single);
    let depth = d32_depth(&gpu, &hw, w, h);
    let out = readback_target(&gpu, "ao", w, h, vk::Format::R8_UNORM);
    for mode in [LaneMode::Single, LaneMode::Split] {
        let mut ex = GraphExecutor::new(&gpu, mode).unwrap();
        let mut g = FrameGraph::new();
        let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
        let layered = {
            let mut s = s;
            s.deinterleaved = true;
            s
        };
        let o = hbao.add(&mut g, &inputs, &layered).unwrap();
        export_for_readback(&mut g, o);
        let plan = ex.compile(&g).unwrap();
        assert!(
            plan.pass("cacao prepare depth").is_some() && plan.pass("cacao interleave").is_some(),
            "reuses CACAO's nodes:\n{plan}"
        );
        ex.execute(g).unwrap();
        ex.wait_idle().unwrap();
        let layered: Vec<f32> = unorm8_values(&out);
        let e = mae(&layered, &plain);
        eprintln!(
            "{mode:?}: de-interleaved vs plain mean abs difference {:.2}/255",
            e * 255.0
        );
        // Each layer samples every other pixel, so the two differ by sampling, not by method.
        // Measured 1.26/255.
        assert!(
            e < 2.0 / 255.0,
            "de-interleaved HBAO differs from plain by {} /255",
            e * 255.0
        );
        assert!(layered.iter().any(|&v| v < 0.9));
    }
    assert_clean(&gpu);
}
