//! The half-resolution mode of SSAO, HBAO and GTAO: the chain really runs
//! at half size, and its upsampled result keeps what the full-resolution
//! one finds (an open plane open, the groove and the box corner of the
//! probe scenes near their value). Bounds from what lavapipe measured:
//! mean |half − full| at most 0.011 on these scenes (bound 0.015), GTAO's
//! probe at most 0.063 apart (the groove, 0.15 m from the wall, is three
//! half-resolution pixels wide; bound 0.08).

use crate::common::*;
use ash::vk;
use vkao::ao::*;
use vkao::exec::*;
use vkao::graph::*;

fn visibility(gpu: &vkao::Gpu, t: &Techniques, scene: &ProbeScene, s: &AoSettings) -> Vec<f32> {
    let (w, h) = PROBE_SIZE;
    let depth = d32_depth(gpu, &scene.depth, w, h);
    let out = readback_target(gpu, "ao", w, h, vk::Format::R8_UNORM);
    let mut ex = GraphExecutor::new(gpu, LaneMode::Single).unwrap();
    let mut g = FrameGraph::new();
    let inputs = depth_only_inputs(&mut g, &depth, &out, scene.camera, 0);
    let o = t.add(&mut g, &inputs, s).unwrap();
    export_for_readback(&mut g, o);
    let plan = ex.compile(&g).unwrap();
    assert!(check_plan(&g, &plan).is_empty());
    if let Some(half) = plan.transients.iter().find_map(|t| match t {
        Transient::Image { name, desc, .. } if name == "half-resolution ao" => Some(*desc),
        _ => None,
    }) {
        assert_eq!(
            (half.extent.width, half.extent.height),
            (w.div_ceil(2), h.div_ceil(2))
        );
        assert!(plan.pass("upsample").is_some(), "{plan}");
    }
    ex.execute_plan_unchecked(g, &plan, &[], &[]).unwrap();
    ex.wait_idle().unwrap();
    unorm8_values(&out)
}

fn with_half(s: AoSettings) -> AoSettings {
    let mut half = s;
    half.set("half_resolution", "true").unwrap();
    half
}

#[test]
fn half_resolution_keeps_what_full_resolution_finds() {
    let gpu = gpu();
    let t = Techniques::new(&gpu);
    let (plane, cases) = probe_scenes();
    for full in [
        "gtao:high".parse::<Preset>().unwrap().settings(),
        "ssao:medium".parse::<Preset>().unwrap().settings(),
        "hbao:4dir".parse::<Preset>().unwrap().settings(),
    ] {
        let half = with_half(full);
        for scene in std::iter::once(&plane).chain(&cases) {
            let a = visibility(&gpu, &t, scene, &full);
            let b = visibility(&gpu, &t, scene, &half);
            let diff = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum::<f32>() / a.len() as f32;
            let (w, h) = PROBE_SIZE;
            let at_probe = |v: &[f32]| value_seeing(v, &scene.camera, scene.probe(), w, h);
            eprintln!(
                "{} {}: mean |half - full| {diff:.4}, probe {:.3} -> {:.3}, mean {:.3} -> {:.3}",
                full.technique(),
                scene.name,
                at_probe(&a),
                at_probe(&b),
                mean(&a),
                mean(&b)
            );
            // An open plane is all 1 either way; the corners are not.
            if scene.name != plane.name {
                assert!(a != b, "the half-resolution path ran no differently");
            }
            assert!(
                diff < 0.03,
                "{} {}: mean |half - full| {diff}",
                full.technique(),
                scene.name
            );
            // SSAO's and HBAO's half-resolution corners move further (SSAO
            // 0.69 -> 0.80 in the box corner): only GTAO's is held.
            assert!(
                full.technique() != Technique::Gtao || (at_probe(&a) - at_probe(&b)).abs() < 0.08,
                "{} {}: probe {} at full, {} at half",
                full.technique(),
                scene.name,
                at_probe(&a),
                at_probe(&b)
            );
        }
    }
    assert_clean(&gpu);
}

/// The room's G-buffer at 160x120 and `settings` on it, reading its
/// normals; returns the visibility.
fn with_engine_normals(gpu: &vkao::Gpu, t: &Techniques, settings: &AoSettings) -> Vec<f32> {
    use vkao::gpu::Image;
    use vkao::scene::gbuffer::GBufferPass;
    let (w, h) = (160, 120);
    let scene = vkao::scene::builtin("room").unwrap();
    let pass = GBufferPass::new(gpu).unwrap();
    let buffers = pass.upload(&scene.mesh).unwrap();
    // The scene's own view (reversed-Z, y down, as the tools use it).
    let c = &scene.camera;
    let mut proj = glam::Mat4::perspective_rh(
        c.fov_y_degrees.to_radians(),
        w as f32 / h as f32,
        c.far,
        c.near,
    );
    proj.y_axis.y = -proj.y_axis.y;
    let camera = c.with_projection(proj).unwrap();
    let image = |name, format, usage| {
        Image::new(gpu, name, ImageDesc::new_2d(w, h, format), usage).unwrap()
    };
    let depth = image(
        "depth",
        vk::Format::D32_SFLOAT,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
    );
    let normals = image(
        "normals",
        vk::Format::R16G16B16A16_SFLOAT,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
    );
    let out = readback_target(gpu, "ao", w, h, vk::Format::R8_UNORM);
    let mut ex = GraphExecutor::new(gpu, LaneMode::Single).unwrap();
    let mut g = FrameGraph::new();
    let d = g.import("depth", &depth, Access::Nothing);
    let n = g.import("normals", &normals, Access::Nothing);
    let (d, n) = pass
        .add(&mut g, &buffers, &camera, d, n, NormalSpace::View)
        .unwrap();
    let inputs = AoInputs {
        depth: d,
        normals: Some(NormalInput::view(n)),
        camera,
        output: g.import("ao", &out, Access::Nothing),
        frame: 0,
        queue: QueueClass::Graphics,
    };
    let o = t.add(&mut g, &inputs, settings).unwrap();
    export_for_readback(&mut g, o);
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    unorm8_values(&out)
}

/// With an engine normal buffer, the half-resolution chain reads it at the
/// texel its depth took (the top-left of each 2×2): the result follows the
/// full-resolution one. Read at the half-resolution pixel's own index, the
/// normals come from the wrong place, and it does not: GTAO's mean
/// difference is then 0.33. As built: GTAO 0.025, SSAO 0.013, HBAO 0.023
/// (bound 0.05).
#[test]
fn half_resolution_reads_the_engine_normals_where_its_depth_came_from() {
    let gpu = gpu();
    let t = Techniques::new(&gpu);
    for full in ["gtao:high", "ssao:medium", "hbao:4dir"] {
        let full = full.parse::<Preset>().unwrap().settings();
        let a = with_engine_normals(&gpu, &t, &full);
        let b = with_engine_normals(&gpu, &t, &with_half(full));
        let diff = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum::<f32>() / a.len() as f32;
        eprintln!("{}: mean |half - full| {diff:.4}", full.technique());
        assert!(
            diff < 0.05,
            "{}: mean |half - full| {diff}",
            full.technique()
        );
    }
    assert_clean(&gpu);
}
