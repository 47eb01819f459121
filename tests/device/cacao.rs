//! CACAO on the device: de-interleave / re-interleave exactness, each node
//! against the CPU reference, the adaptive pass's budget, every preset in
//! single and split lanes under validation, and the async chain's plan on a
//! two-family device.

use crate::common::*;
use ash::vk;
use vkao::ao::*;
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::reference::cacao as cacao_twin;

fn readback(gpu: &vkao::Gpu, name: &str, desc: ImageDesc) -> Image {
    Image::new(
        gpu,
        name,
        desc,
        vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap()
}

fn f16s(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(2)
        .map(|c| vkao::reference::f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
        .collect()
}

/// A validated device and CACAO on it.
fn validated_cacao() -> (vkao::Gpu, Cacao) {
    let gpu = gpu();
    let cacao = Cacao::new(&gpu).unwrap();
    (gpu, cacao)
}

#[test]
fn deinterleave_and_reinterleave_are_exact_inverses_and_lowest_touches_half() {
    let (gpu, cacao) = validated_cacao();
    let linearize = Linearize::new(&gpu).unwrap();
    for (w, h) in [(64u32, 48u32), (67, 45), (1, 1), (3, 5), (17, 9)] {
        let camera = test_camera(w, h);
        let (hw, _) = TestScene::new(w as u64).render(&camera, w, h);
        let depth = d32_depth(&gpu, &hw, w, h);
        let back = readback_target(&gpu, "interleaved", w, h, vk::Format::R16_SFLOAT);
        let linear = readback(
            &gpu,
            "linear",
            ImageDesc::new_2d(w, h, vk::Format::R16_SFLOAT),
        );
        let (lw, lh) = (w.div_ceil(2), h.div_ceil(2));
        // An imported layers image pre-filled with a sentinel shows which layers a pass wrote.
        let layers = Image::new(
            &gpu,
            "layers",
            ImageDesc::new_2d(lw, lh, vk::Format::R16_SFLOAT).with_layers(4),
            vk::ImageUsageFlags::STORAGE
                | vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::TRANSFER_SRC,
        )
        .unwrap();
        let sentinel: Vec<u8> = std::iter::repeat_n(
            cacao_twin::f32_to_f16(-123.0).to_le_bytes(),
            (lw * lh * 4) as usize,
        )
        .flatten()
        .collect();
        for step in [1u32, 3] {
            layers
                .upload(&sentinel, Access::Nothing, Access::TransferSrc)
                .unwrap();
            let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
            let mut g = FrameGraph::new();
            let d = g.import_image("depth", depth.import(Access::ComputeSampledRead));
            let dummy = g.import_image("out", back.import(Access::Nothing));
            let inputs = AoInputs {
                depth: d,
                normals: None,
                camera,
                output: dummy,
                frame: 0,
                queue: QueueClass::AsyncCompute,
            };
            let l = g.import_image("layers", layers.import(Access::TransferSrc));
            let l = cacao
                .deinterleave()
                .add_prepare(&mut g, &inputs, l, step, QueueClass::AsyncCompute)
                .unwrap();
            export_for_readback(&mut g, l);
            if step == 1 {
                let b = cacao
                    .deinterleave()
                    .add_interleave(&mut g, l, dummy, QueueClass::AsyncCompute)
                    .unwrap();
                export_for_readback(&mut g, b);
                let lp_graph_lin = linearize
                    .add(
                        &mut g,
                        &camera,
                        d,
                        vk::Format::R16_SFLOAT,
                        QueueClass::Graphics,
                    )
                    .unwrap();
                copy_out(&mut g, lp_graph_lin, &linear);
            }
            ex.execute(g).unwrap();
            ex.wait_idle().unwrap();
            drop(ex);
            let got = f16s(&layers.download(Access::TransferSrc).unwrap());
            let reference = cacao_twin::prepare(&camera, &hw, w, h, step, 1);
            for l in 0..4usize {
                let plane = &got[l * (lw * lh) as usize..(l + 1) * (lw * lh) as usize];
                let computed = cacao_twin::computed_layers(step).contains(&l);
                for (i, v) in plane.iter().enumerate() {
                    if computed {
                        let want = reference.mips[0][l][i];
                        assert!(
                            v.to_bits() == want.to_bits() || (v - want).abs() <= want.abs() * 1e-3,
                            "{w}x{h} step {step} layer {l} texel {i}: {v} vs {want}"
                        );
                    } else {
                        assert_eq!(*v, -123.0, "{w}x{h}: the lowest preset wrote layer {l}");
                    }
                }
            }
            if step == 1 {
                let a = back.download(Access::TransferSrc).unwrap();
                let b = linear.download(Access::TransferSrc).unwrap();
                assert_eq!(
                    a, b,
                    "{w}x{h}: re-interleaved layers differ from the full-resolution linear depth"
                );
            }
        }
    }
    assert_clean(&gpu);
}

struct ChainOutputs {
    visibility: Vec<f32>,
    base: Option<Vec<u8>>,
    adaptive_importance: Option<Vec<u8>>,
    /// The adaptive node's own output (before the blurs).
    adaptive: Option<Vec<u8>>,
    taps: Option<Vec<u8>>,
}

/// Runs the whole chain; with `inspect`, also reads back the base AO layers
/// (before the adaptive pass and the blurs), the importance map and the taps.
/// The device, the technique and the input of one chain run.
struct Chain<'a> {
    gpu: &'a vkao::Gpu,
    cacao: &'a Cacao,
    depth: &'a [f32],
    camera: Camera,
    size: (u32, u32),
}

impl<'a> Chain<'a> {
    fn new(
        gpu: &'a vkao::Gpu,
        cacao: &'a Cacao,
        depth: &'a [f32],
        camera: Camera,
        size: (u32, u32),
    ) -> Self {
        Self {
            gpu,
            cacao,
            depth,
            camera,
            size,
        }
    }
}

fn run_chain(
    chain: &Chain<'_>,
    settings: &CacaoSettings,
    mode: LaneMode,
    inspect: bool,
) -> ChainOutputs {
    let Chain {
        gpu,
        cacao,
        depth: hw,
        camera,
        size: (w, h),
    } = *chain;
    let depth = d32_depth(gpu, hw, w, h);
    let out = readback_target(gpu, "ao", w, h, vk::Format::R8_UNORM);
    let (lw, lh) = (w.div_ceil(2), h.div_ceil(2));
    let base_rb = readback(
        gpu,
        "base",
        ImageDesc::new_2d(lw, lh, vk::Format::R8G8_UNORM).with_layers(4),
    );
    let imp_rb = readback(
        gpu,
        "importance",
        ImageDesc::new_2d(w.div_ceil(8), h.div_ceil(8), vk::Format::R8_UNORM),
    );
    let taps_rb = readback(
        gpu,
        "taps",
        ImageDesc::new_2d(lw, lh, vk::Format::R8_UNORM).with_layers(4),
    );
    let adaptive_rb = readback(
        gpu,
        "adaptive",
        ImageDesc::new_2d(lw, lh, vk::Format::R8G8_UNORM).with_layers(4),
    );
    let mut ex = GraphExecutor::new(gpu, mode).unwrap();
    let mut g = FrameGraph::new();
    let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
    let shape = settings.quality.shape();
    let mut got_base = false;
    let o = if inspect {
        // The nodes one by one, copying out what the test inspects.
        let layers = g.create_image(
            "cacao layers",
            ImageDesc::new_2d(lw, lh, vk::Format::R16_SFLOAT)
                .with_layers(4)
                .with_mips(shape.mips),
        );
        let layers = cacao
            .deinterleave()
            .add_prepare(
                &mut g,
                &inputs,
                layers,
                shape.layer_step,
                QueueClass::AsyncCompute,
            )
            .unwrap();
        let layers = cacao
            .add_mips(&mut g, layers, shape, QueueClass::AsyncCompute)
            .unwrap();
        let a = g.create_image(
            "ao a",
            ImageDesc::new_2d(lw, lh, vk::Format::R8G8_UNORM).with_layers(4),
        );
        let b = g.create_image(
            "ao b",
            ImageDesc::new_2d(lw, lh, vk::Format::R8G8_UNORM).with_layers(4),
        );
        let base = cacao
            .add_ssao(&mut g, &inputs, settings, layers, a)
            .unwrap();
        copy_out(&mut g, base, &base_rb);
        got_base = true;
        let mut ao = base;
        let mut spare = b;
        if shape.adaptive {
            let imp = cacao
                .importance()
                .add_importance(
                    &mut g,
                    base,
                    shape.layer_step,
                    (w, h),
                    QueueClass::AsyncCompute,
                )
                .unwrap();
            copy_out(&mut g, imp.0, &imp_rb);
            let t = g.create_image(
                "taps",
                ImageDesc::new_2d(lw, lh, vk::Format::R8_UNORM).with_layers(4),
            );
            let (adaptive, t) = cacao
                .add_adaptive(&mut g, &inputs, settings, layers, base, imp, b, Some(t))
                .unwrap();
            copy_out(&mut g, t.unwrap(), &taps_rb);
            copy_out(&mut g, adaptive, &adaptive_rb);
            spare = base;
            ao = adaptive;
        }
        for i in 0..settings.blur_pass_count {
            let blurred = cacao
                .add_blur(&mut g, settings, (ao, spare), QueueClass::AsyncCompute, i)
                .unwrap();
            spare = ao;
            ao = blurred;
        }
        cacao
            .add_apply(
                &mut g,
                (ao, inputs.output),
                vkao::shader::Module::CacaoApplyR8,
                shape.layer_step,
                QueueClass::AsyncCompute,
            )
            .unwrap()
    } else {
        cacao.add(&mut g, &inputs, settings).unwrap()
    };
    export_to_graphics(&mut g, o, gpu);
    if mode == LaneMode::Split {
        let plan = ex.compile(&g).unwrap();
        assert!(check_plan(&g, &plan).is_empty());
    }
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    drop(ex);
    let visibility = unorm8_values(&out);
    ChainOutputs {
        visibility,
        base: got_base.then(|| base_rb.download(Access::TransferSrc).unwrap()),
        adaptive_importance: (inspect && shape.adaptive)
            .then(|| imp_rb.download(Access::TransferSrc).unwrap()),
        adaptive: (inspect && shape.adaptive)
            .then(|| adaptive_rb.download(Access::TransferSrc).unwrap()),
        taps: (inspect && shape.adaptive).then(|| taps_rb.download(Access::TransferSrc).unwrap()),
    }
}

/// GPU RG8 layers as the reference's (occ, edges) pairs.
fn layer_ao(bytes: &[u8], lw: u32, lh: u32) -> cacao_twin::LayerAo {
    let n = (lw * lh) as usize;
    std::array::from_fn(|l| {
        bytes[l * n * 2..(l + 1) * n * 2]
            .chunks_exact(2)
            .map(|c| [c[0] as f32 / 255.0, c[1] as f32 / 255.0])
            .collect()
    })
}

/// The CPU twin of a depth-only chain: its prepared and mipped depth
/// layers (`stride` 2 for half resolution) and its context.
fn twin<'a>(
    camera: &'a Camera,
    hw: &'a [f32],
    (w, h): (u32, u32),
    settings: &'a CacaoSettings,
    stride: u32,
) -> (cacao_twin::Layers, cacao_twin::Context<'a>) {
    let shape = settings.quality.shape();
    let mut layers = cacao_twin::prepare(camera, hw, w, h, shape.layer_step, stride);
    cacao_twin::mips(&mut layers, shape.mips, shape.layer_step);
    let context = cacao_twin::Context {
        camera,
        depth: hw,
        size: (w, h),
        normals: None,
        settings,
    };
    (layers, context)
}

fn mae(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f32>() / a.len() as f32
}

#[test]
fn every_node_matches_the_reference_and_every_preset_runs_clean_in_both_lane_modes() {
    let (gpu, cacao) = validated_cacao();
    let (w, h) = (83u32, 61u32); // odd: ragged 2×2 and 8×8 blocks
    let (lw, lh) = (w.div_ceil(2), h.div_ceil(2));
    let mut rows = Vec::new();
    for (qi, quality) in CacaoQuality::ALL.into_iter().enumerate() {
        let camera = test_camera(w, h);
        let (hw, _) = TestScene::new(40 + qi as u64).render(&camera, w, h);
        let settings = {
            let mut s = CacaoSettings::preset(quality);
            s.radius = 0.9;
            s
        };
        let shape = quality.shape();
        let gpu_out = run_chain(
            &Chain::new(&gpu, &cacao, &hw, camera, (w, h)),
            &settings,
            LaneMode::Split,
            true,
        );
        // The CPU twin, node by node; where a node's GPU output is available,
        // the next node is fed the GPU's own data, so each comparison isolates one node.
        let (layers, ctx) = twin(&camera, &hw, (w, h), &settings, 1);
        let ref_base = ctx.ssao(&layers, shape);
        let gpu_base = layer_ao(gpu_out.base.as_ref().unwrap(), lw, lh);
        let computed = cacao_twin::computed_layers(shape.layer_step);
        let occ = |a: &cacao_twin::LayerAo| {
            computed
                .iter()
                .flat_map(|&l| a[l].iter().map(|t| t[0]))
                .collect::<Vec<f32>>()
        };
        // Edges are quantised to two bits per side; float rounding flips a
        // few texels that sit on a boundary (about 1% here).
        let edges_equal = computed.iter().all(|&l| {
            ref_base[l]
                .iter()
                .zip(&gpu_base[l])
                .filter(|(a, b)| a[1] != b[1])
                .count()
                * 100
                <= 3 * ref_base[l].len()
        });
        let base_mae = mae(&occ(&ref_base), &occ(&gpu_base));
        assert!(
            base_mae < 1.0 / 255.0,
            "{quality:?}: base AO mean abs error {} /255",
            base_mae * 255.0
        );
        assert!(
            edges_equal,
            "{quality:?}: packed edges differ in more than 3% of texels"
        );
        let mut after = gpu_base.clone();
        if shape.adaptive {
            let gpu_imp: Vec<f32> = gpu_out
                .adaptive_importance
                .as_ref()
                .unwrap()
                .iter()
                .map(|&b| b as f32 / 255.0)
                .collect();
            let ref_imp = cacao_twin::importance(&gpu_base, lw, lh, w, h, shape.layer_step);
            assert_eq!(gpu_imp, ref_imp.blurred, "{quality:?}: importance map (after blurs) differs from the reference on the GPU's own base AO");
            let (ref_adaptive, spent) = ctx.adaptive(&layers, &gpu_base, &ref_imp, shape);
            let taps: Vec<u32> = gpu_out
                .taps
                .as_ref()
                .unwrap()
                .iter()
                .map(|&b| (b as f32 / 255.0 * 32.0).round() as u32)
                .collect();
            let spent_flat: Vec<u32> = (0..4).flat_map(|l| spent[l].clone()).collect();
            let taps_differ = taps.iter().zip(&spent_flat).filter(|(a, b)| a != b).count();
            assert!(
                taps_differ * 100 <= taps.len(),
                "{quality:?}: taps spent differ in {taps_differ} texels"
            );
            // The adaptive node's own output, against the twin fed the
            // GPU's base and importance; the blurs then get the GPU's own.
            let gpu_adaptive = layer_ao(gpu_out.adaptive.as_ref().unwrap(), lw, lh);
            let adaptive_mae = mae(&occ(&ref_adaptive), &occ(&gpu_adaptive));
            let moved = mae(&occ(&gpu_base), &occ(&gpu_adaptive));
            rows.push(format!(
                "{quality:?}: adaptive {:.3}/255 (it moved the base by {:.3}/255)",
                adaptive_mae * 255.0,
                moved * 255.0
            ));
            // Measured 0.033/255; the pass moves the base by 2.1/255, so a
            // pass that returned its base unchanged fails this by 8×.
            assert!(
                adaptive_mae < 0.25 / 255.0,
                "{quality:?}: adaptive AO mean abs error {} /255",
                adaptive_mae * 255.0
            );
            after = gpu_adaptive;
        }
        let mut blurred = after;
        for _ in 0..settings.blur_pass_count {
            blurred = cacao_twin::blur(&blurred, lw, lh, settings.sharpness, shape.layer_step);
        }
        let want: Vec<f32> = cacao_twin::apply(&blurred, lw, w, h, shape.layer_step)
            .iter()
            .map(|&v| vkao::reference::ssao::unorm8(v))
            .collect();
        let out_mae = mae(&gpu_out.visibility, &want);
        rows.push(format!(
            "{quality:?}: base {:.3}/255, output {:.3}/255",
            base_mae * 255.0,
            out_mae * 255.0
        ));
        assert!(
            out_mae < 1.5 / 255.0,
            "{quality:?}: output mean abs error {} /255",
            out_mae * 255.0
        );
        assert!(
            gpu_out.visibility.iter().any(|&v| v < 0.8),
            "{quality:?}: no occlusion anywhere"
        );
        // The plain chain in single-lane mode agrees with the node-by-node run.
        let single = run_chain(
            &Chain::new(&gpu, &cacao, &hw, camera, (w, h)),
            &settings,
            LaneMode::Single,
            false,
        );
        assert_eq!(
            single.visibility, gpu_out.visibility,
            "{quality:?}: single and split lanes differ"
        );
    }
    eprintln!("{}", rows.join("\n"));
    assert_clean(&gpu);
}

#[test]
fn the_adaptive_pass_spends_taps_where_importance_is_high_and_beats_high_against_32_taps() {
    let (gpu, cacao) = validated_cacao();
    let (w, h) = (128u32, 96u32);
    let (lw, lh) = (w.div_ceil(2), h.div_ceil(2));
    let camera = test_camera(w, h);
    // Spheres on a floor: creases and contacts (high importance) next to open floor (flat).
    let (hw, _) = TestScene::new(3).render(&camera, w, h);
    let highest = {
        let mut s = CacaoSettings::preset(CacaoQuality::Highest);
        s.radius = 0.9;
        s
    };
    let high = {
        let mut s = CacaoSettings::preset(CacaoQuality::High);
        s.radius = 0.9;
        s
    };
    let out = run_chain(
        &Chain::new(&gpu, &cacao, &hw, camera, (w, h)),
        &highest,
        LaneMode::Split,
        true,
    );
    let imp: Vec<f32> = out
        .adaptive_importance
        .as_ref()
        .unwrap()
        .iter()
        .map(|&b| b as f32 / 255.0)
        .collect();
    let taps: Vec<f32> = out
        .taps
        .as_ref()
        .unwrap()
        .iter()
        .map(|&b| b as f32 / 255.0 * 32.0)
        .collect();
    let (iw, max_imp) = (w.div_ceil(8), imp.iter().copied().fold(0.0, f32::max));
    let (mut hi, mut lo) = (Vec::new(), Vec::new());
    for l in 0..4usize {
        for qy in 0..lh {
            for qx in 0..lw {
                let (px, py) = (
                    (qx * 2 + (l as u32 & 1)).min(w - 1),
                    (qy * 2 + (l as u32 >> 1)).min(h - 1),
                );
                let v = imp[((py >> 3) * iw + (px >> 3)) as usize];
                let t = taps[(l as u32 * lw * lh + qy * lw + qx) as usize];
                if v >= 0.5 * max_imp {
                    hi.push(t);
                } else if v == 0.0 {
                    lo.push(t);
                }
            }
        }
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
    assert!(
        !hi.is_empty() && !lo.is_empty(),
        "the scene needs both busy and flat blocks ({} / {})",
        hi.len(),
        lo.len()
    );
    eprintln!(
        "taps: {:.1} in important blocks, {:.1} in flat ones",
        mean(&hi),
        mean(&lo)
    );
    assert!(
        mean(&hi) > mean(&lo) + 8.0,
        "important blocks {} taps, flat {}",
        mean(&hi),
        mean(&lo)
    );

    // Error of the AO layers (before blurs) against 32 tap pairs everywhere
    // over the disc both presets sample.
    let shape = CacaoQuality::High.shape();
    assert_eq!(shape.disc_pairs, CacaoQuality::Highest.shape().disc_pairs);
    let mut layers = cacao_twin::prepare(&camera, &hw, w, h, 1, 1);
    cacao_twin::mips(&mut layers, shape.mips, 1);
    let ctx = cacao_twin::Context {
        camera: &camera,
        depth: &hw,
        size: (w, h),
        normals: None,
        settings: &high,
    };
    let dense = CacaoShape {
        tap_pairs: 32,
        ..shape
    };
    let truth = ctx.ssao(&layers, dense);
    let occ = |a: &cacao_twin::LayerAo| {
        (0..4)
            .flat_map(|l| a[l].iter().map(|t| t[0]).collect::<Vec<_>>())
            .collect::<Vec<f32>>()
    };
    let high_base = layer_ao(
        run_chain(
            &Chain::new(&gpu, &cacao, &hw, camera, (w, h)),
            &high,
            LaneMode::Single,
            true,
        )
        .base
        .as_ref()
        .unwrap(),
        lw,
        lh,
    );
    let base = layer_ao(out.base.as_ref().unwrap(), lw, lh);
    let ref_imp = cacao_twin::importance(&base, lw, lh, w, h, 1);
    let ctx_highest = cacao_twin::Context {
        settings: &highest,
        ..ctx
    };
    let (adaptive, _) =
        ctx_highest.adaptive(&layers, &base, &ref_imp, CacaoQuality::Highest.shape());
    let (e_high, e_highest) = (
        mae(&occ(&high_base), &occ(&truth)),
        mae(&occ(&adaptive), &occ(&truth)),
    );
    eprintln!(
        "error against 32 taps everywhere over the same disc: high {:.4}, highest {:.4}",
        e_high, e_highest
    );
    assert!(
        e_highest < e_high,
        "highest {e_highest} must beat high {e_high}"
    );
    assert_clean(&gpu);
}

#[test]
fn on_two_families_the_async_chain_transfers_ownership_and_waits_on_semaphores() {
    let (gpu, cacao) = validated_cacao();
    let (w, h) = (32u32, 24u32);
    let depth = Image::new(
        &gpu,
        "depth",
        ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
    )
    .unwrap();
    let out = Image::new(
        &gpu,
        "ao",
        ImageDesc::new_2d(w, h, vk::Format::R8_UNORM),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED,
    )
    .unwrap();
    for quality in CacaoQuality::ALL {
        let mut g = FrameGraph::new();
        let mut di = depth.import(Access::DepthAttachmentWrite);
        di.queue_family = 0;
        let d = g.import_image("depth", di);
        let mut oi = out.import(Access::Nothing);
        oi.queue_family = 0;
        let o = g.import_image("ao", oi);
        let inputs = AoInputs {
            depth: d,
            normals: None,
            camera: test_camera(w, h),
            output: o,
            frame: 0,
            queue: QueueClass::AsyncCompute,
        };
        let o = cacao
            .add(&mut g, &inputs, &CacaoSettings::preset(quality))
            .unwrap();
        g.export_image(
            o,
            ExportState {
                access: Access::FragmentSampledRead,
                queue_family: Some(0),
            },
        );
        g.export_image(
            d,
            ExportState {
                access: Access::DepthAttachmentRead,
                queue_family: Some(0),
            },
        );
        let plan = g
            .compile(
                &QueueSetup {
                    graphics_family: 0,
                    compute_family: Some(1),
                },
                LaneMode::Auto,
            )
            .unwrap();
        assert!(
            check_plan(&g, &plan).is_empty(),
            "{quality:?}: {:?}",
            check_plan(&g, &plan)
        );
        let text = plan.to_string();
        // Depth goes to the compute family and comes back; the AO comes back for the graphics pass.
        let releases: Vec<_> = plan
            .all_barriers()
            .filter(|b| b.is_ownership_transfer())
            .collect();
        assert!(
            releases
                .iter()
                .any(|b| b.resource == d.index() && b.src_family == 0 && b.dst_family == 1),
            "{quality:?}: no depth transfer to compute\n{text}"
        );
        assert!(
            releases
                .iter()
                .any(|b| b.resource == o.index() && b.src_family == 1 && b.dst_family == 0),
            "{quality:?}: no AO transfer back to graphics\n{text}"
        );
        assert!(
            plan.passes
                .iter()
                .filter(|p| p.name.starts_with("cacao"))
                .all(|p| p.lane == 1),
            "{quality:?}: a CACAO pass left the async lane\n{text}"
        );
        assert!(
            plan.submissions
                .iter()
                .filter(|s| s.lane == 1)
                .all(|s| !s.waits.is_empty()),
            "{quality:?}: async submissions must wait\n{text}"
        );
        assert!(
            text.contains("family 0 -> 1") && text.contains("family 1 -> 0"),
            "{text}"
        );
    }
}

#[test]
fn half_resolution_mode_matches_the_reference_upsample() {
    let (gpu, cacao) = validated_cacao();
    let (w, h) = (101u32, 67u32);
    let camera = test_camera(w, h);
    let (hw, _) = TestScene::new(77).render(&camera, w, h);
    for quality in [CacaoQuality::Low, CacaoQuality::High] {
        let settings = {
            let mut s = CacaoSettings::preset(quality);
            s.radius = 0.9;
            s.half_resolution = true;
            s
        };
        let shape = quality.shape();
        let got = run_chain(
            &Chain::new(&gpu, &cacao, &hw, camera, (w, h)),
            &settings,
            LaneMode::Split,
            false,
        )
        .visibility;
        let (aw, ah) = (w.div_ceil(2), h.div_ceil(2));
        let (lw, lh) = (aw.div_ceil(2), ah.div_ceil(2));
        let (layers, ctx) = twin(&camera, &hw, (w, h), &settings, 2);
        let mut ao = ctx.ssao(&layers, shape);
        for _ in 0..settings.blur_pass_count {
            ao = cacao_twin::blur(&ao, lw, lh, settings.sharpness, shape.layer_step);
        }
        let half_vis: Vec<f32> = cacao_twin::apply(&ao, lw, aw, ah, shape.layer_step)
            .iter()
            .map(|&v| vkao::reference::ssao::unorm8(v))
            .collect();
        let want: Vec<f32> = cacao_twin::upsample(&camera, &hw, w, h, &layers, &half_vis)
            .iter()
            .map(|&v| vkao::reference::ssao::unorm8(v))
            .collect();
        let e = mae(&got, &want);
        eprintln!(
            "{quality:?} half resolution: mean abs error {:.3}/255",
            e * 255.0
        );
        assert!(
            e < 1.5 / 255.0,
            "{quality:?}: half-resolution output differs from the reference by {} /255",
            e * 255.0
        );
        assert!(got.iter().any(|&v| v < 0.8), "{quality:?}: no occlusion");
    }
    assert_clean(&gpu);
}
