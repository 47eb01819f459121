//! Snapshots of what a restructuring must not change: the text of every
//! plan the techniques compile (per preset and queue setup, device-free
//! beyond the nodes' pipelines) and a fingerprint of every image they
//! produce on this device. The conformance suite keeps its own snapshot of
//! every comparison's errors. `VKAO_UPDATE_SNAPSHOTS=1` records them.

use crate::common::*;
use ash::vk;
use std::fmt::Write as _;
use vkao::ao::*;
use vkao::exec::*;
use vkao::graph::*;

const W: u32 = 67;
const H: u32 = 45;

/// The library's configurations plus the variants that have their own
/// entry points (temporal, adaptive and bent-normal GTAO, half-resolution
/// CACAO).
fn configurations(t: &Techniques) -> Vec<(String, Box<AddTechnique<'_>>)> {
    let mut configs = every_configuration(t);
    let high = GtaoSettings::preset(GtaoQuality::High);
    let mut temporal = high;
    temporal.mode = GtaoMode::Temporal;
    configs.push((
        "gtao High temporal".into(),
        Box::new(move |g, i| t.add(g, i, &AoSettings::Gtao(temporal))),
    ));
    let mut adaptive = high;
    adaptive.mode = GtaoMode::Adaptive;
    configs.push((
        "gtao High adaptive".into(),
        Box::new(move |g, i| t.add(g, i, &AoSettings::Gtao(adaptive))),
    ));
    let gtao = t.gtao().unwrap();
    configs.push((
        "gtao High bent normals".into(),
        Box::new(move |g, i| {
            let bent = g.create_image(
                "bent normals",
                ImageDesc::new_2d(W, H, vk::Format::R8G8B8A8_UNORM),
            );
            Ok(gtao.add_with_bent_normals(g, i, &high, bent)?.0)
        }),
    ));
    let mut half = CacaoSettings::preset(CacaoQuality::High);
    half.half_resolution = true;
    configs.push((
        "cacao High half resolution".into(),
        Box::new(move |g, i| t.add(g, i, &AoSettings::Cacao(half))),
    ));
    for preset in ["ssao:medium-half", "hbao:4dir-half", "gtao:high-half"] {
        let settings = preset.parse::<Preset>().unwrap().settings();
        configs.push((preset.into(), Box::new(move |g, i| t.add(g, i, &settings))));
    }
    configs
}

fn imported(desc: ImageDesc, usage: vk::ImageUsageFlags, current: Access) -> ImportedImage {
    ImportedImage {
        image: vk::Image::null(),
        desc,
        usage,
        current,
        queue_family: 0,
    }
}

#[test]
fn every_plan_matches_its_snapshot() {
    let gpu = gpu();
    let t = Techniques::new(&gpu);
    let one = QueueSetup {
        graphics_family: 0,
        compute_family: None,
    };
    let two = QueueSetup {
        graphics_family: 0,
        compute_family: Some(1),
    };
    let setups = [
        ("one family, single lane", one, LaneMode::Single),
        ("one family, split lanes", one, LaneMode::Split),
        ("two families, auto", two, LaneMode::Auto),
    ];
    let mut text = String::new();
    for (name, add) in configurations(&t) {
        for (setup, queues, mode) in setups {
            let mut g = FrameGraph::new();
            let depth = g.import_image(
                "depth",
                imported(
                    ImageDesc::new_2d(W, H, vk::Format::D32_SFLOAT),
                    vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                    Access::ComputeSampledRead,
                ),
            );
            let output = g.import_image(
                "ao",
                imported(
                    ImageDesc::new_2d(W, H, vk::Format::R16_SFLOAT),
                    vk::ImageUsageFlags::STORAGE
                        | vk::ImageUsageFlags::SAMPLED
                        | vk::ImageUsageFlags::TRANSFER_SRC,
                    Access::Nothing,
                ),
            );
            let inputs = AoInputs {
                depth,
                normals: None,
                camera: test_camera(W, H),
                output,
                frame: 0,
                queue: QueueClass::AsyncCompute,
            };
            let o = add(&mut g, &inputs).unwrap();
            export_for_readback(&mut g, o);
            let plan = g.compile(&queues, mode).unwrap();
            let problems = check_plan(&g, &plan);
            assert!(problems.is_empty(), "{name}, {setup}: {problems:?}");
            let _ = writeln!(text, "== {name} / {setup}\n{plan}");
        }
    }
    assert_snapshot("plans.txt", &text);
}

#[test]
fn every_image_matches_its_snapshot_on_this_device() {
    let gpu = gpu();
    let t = Techniques::new(&gpu);
    let camera = test_camera(W, H);
    let (hw, _) = TestScene::new(5).render(&camera, W, H);
    let depth = d32_depth(&gpu, &hw, W, H);
    let out = r16f_output(&gpu, W, H);
    let mut text = format!("device: {}\n", gpu.info().name);
    for (name, add) in configurations(&t) {
        let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
        let mut g = FrameGraph::new();
        let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
        let o = add(&mut g, &inputs).unwrap();
        export_for_readback(&mut g, o);
        ex.execute(g).unwrap();
        ex.wait_idle().unwrap();
        let bytes = out.download(Access::TransferSrc).unwrap();
        let _ = writeln!(text, "{name}: {:016x}", fnv1a(&bytes));
    }
    assert_clean(&gpu);
    assert_snapshot(&format!("images-{}.txt", device_slug(&gpu)), &text);
}
