//! HBAO on the device: the horizon pass and the cross-bilateral blur
//! against their CPU twins for 4 and 8 directions, a plane, and the foot of
//! a wall and a box corner against the ray tracer, in both lane modes.

use crate::common::*;
use ash::vk;
use glam::Vec3;
use vkao::ao::*;
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::reference::normals::DepthView;
use vkao::reference::raytrace::Bvh;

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
    let out = Image::new(
        gpu,
        "ao",
        ImageDesc::new_2d(w, h, vk::Format::R8_UNORM),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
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
    let mut g = FrameGraph::new();
    let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
    let o = hbao.add(&mut g, &inputs, s).unwrap();
    g.export_image(
        o,
        ExportState {
            access: Access::TransferSrc,
            queue_family: Some(gpu.graphics_queue().family),
        },
    );
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    drop(ex);
    // Occlusion is the first of each texel's two 16-bit floats.
    let raw = raw_rb
        .download(Access::TransferSrc)
        .unwrap()
        .chunks_exact(4)
        .map(|c| f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
        .collect();
    let out = out
        .download(Access::TransferSrc)
        .unwrap()
        .iter()
        .map(|&b| b as f32 / 255.0)
        .collect();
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
    let (w, h) = (160u32, 120u32);
    let mut proj = glam::Mat4::perspective_rh(1.2, w as f32 / h as f32, 100.0, 0.05);
    proj.y_axis.y = -proj.y_axis.y;
    let big = 200.0;
    let floor = quad(Vec3::ZERO, Vec3::X, -Vec3::Z, big);
    let wall_x = quad(Vec3::new(0.0, big, 0.0), Vec3::Z, Vec3::Y, big);
    let wall_z = quad(Vec3::new(0.0, big, 0.0), Vec3::X, Vec3::Y, big);
    // No bias and a large radius: the plain horizon integral.
    let s = {
        let mut s = HbaoSettings::preset(HbaoQuality::EightDirections);
        s.radius = 3.0;
        s.angle_bias = 0.0;
        s.steps = 12;
        s
    };
    let mut m = vkao::scene::Mesh::new();
    m.append(&floor);
    let cam = Camera::from_projection(proj)
        .unwrap()
        .with_view(glam::Mat4::look_at_rh(
            Vec3::new(0.0, 3.0, 4.0),
            Vec3::ZERO,
            Vec3::Y,
        ))
        .unwrap();
    // The default angle bias absorbs the plane's depth-quantisation noise.
    let plane_settings = {
        let mut s = HbaoSettings::preset(HbaoQuality::EightDirections);
        s.radius = 3.0;
        s.steps = 12;
        s
    };
    let (_, out) = run(
        &gpu,
        &hbao,
        &raster_by_tracing(&Bvh::new(&m), &cam, w, h),
        cam,
        w,
        h,
        &plane_settings,
        LaneMode::Split,
    );
    let mean = out.iter().sum::<f32>() / out.len() as f32;
    assert!(mean > 0.98, "a plane: mean visibility {mean}");
    let cases: [(&str, Vec<&vkao::scene::Mesh>, Vec3, Vec3); 2] = [
        (
            "groove",
            vec![&floor, &wall_x],
            Vec3::new(3.0, 2.5, 0.0),
            Vec3::new(0.15, 0.0, 0.0),
        ),
        (
            "box corner",
            vec![&floor, &wall_x, &wall_z],
            Vec3::new(3.0, 2.5, 3.0),
            Vec3::new(0.15, 0.0, 0.15),
        ),
    ];
    for (name, parts, eye, probe) in cases {
        let mut m = vkao::scene::Mesh::new();
        for p in parts {
            m.append(p);
        }
        let bvh = Bvh::new(&m);
        let camera = Camera::from_projection(proj)
            .unwrap()
            .with_view(glam::Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y))
            .unwrap();
        let (_, out) = run(
            &gpu,
            &hbao,
            &raster_by_tracing(&bvh, &camera, w, h),
            camera,
            w,
            h,
            &s,
            LaneMode::Single,
        );
        let got = value_seeing(&out, &camera, probe, w, h);
        let truth = traced_probe(&bvh, probe, s.radius);
        eprintln!("{name}: HBAO 8 directions {got:.3}, ray traced {truth:.3}");
        // Measured: 0.561 vs 0.562 at the wall's foot, 0.318 vs 0.317 in the corner.
        assert!(
            (got - truth).abs() < 0.03,
            "{name}: HBAO {got} vs ray-traced {truth}"
        );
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
    let out = Image::new(
        &gpu,
        "ao",
        ImageDesc::new_2d(w, h, vk::Format::R8_UNORM),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    for mode in [LaneMode::Single, LaneMode::Split] {
        let mut ex = GraphExecutor::new(&gpu, mode).unwrap();
        let mut g = FrameGraph::new();
        let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
        let o = hbao.add_deinterleaved(&mut g, &inputs, &s).unwrap();
        export_for_readback(&mut g, o);
        let plan = ex.compile(&g).unwrap();
        assert!(
            plan.pass("cacao prepare depth").is_some() && plan.pass("cacao interleave").is_some(),
            "reuses CACAO's nodes:\n{plan}"
        );
        ex.execute(g).unwrap();
        ex.wait_idle().unwrap();
        let layered: Vec<f32> = out
            .download(Access::TransferSrc)
            .unwrap()
            .iter()
            .map(|&b| b as f32 / 255.0)
            .collect();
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
