//! CACAO cases: every preset, half resolution and the de-interleave
//! round trip.

use super::*;

/// CACAO's CPU chain up to the layers' AO (before the blurs), with the
/// importance map and the taps spent when the preset is adaptive.
pub(super) struct CacaoReference {
    pub(super) layers: cacao_twin::Layers,
    pub(super) ao: cacao_twin::LayerAo,
    pub(super) importance: Option<Vec<f32>>,
    pub(super) taps: Option<Vec<f32>>,
}

pub(super) fn cacao_reference(
    inp: &Input,
    normals: Option<&Normals>,
    settings: &CacaoSettings,
) -> CacaoReference {
    let shape = settings.quality.shape();
    let stride = settings.stride();
    let mut layers = cacao_twin::prepare(&inp.camera, &inp.hw, W, H, shape.layer_step, stride);
    cacao_twin::mips(&mut layers, shape.mips, shape.layer_step);
    let ctx = cacao_twin::Context {
        camera: &inp.camera,
        depth: &inp.hw,
        size: (W, H),
        normals: normals.map(|n| n.buffer()),
        settings,
    };
    let base = ctx.ssao(&layers, shape);
    if !shape.adaptive {
        return CacaoReference {
            layers,
            ao: base,
            importance: None,
            taps: None,
        };
    }
    let (aw, ah) = (W.div_ceil(stride), H.div_ceil(stride));
    let (lw, lh) = (aw.div_ceil(2), ah.div_ceil(2));
    let imp = cacao_twin::importance(&base, lw, lh, aw, ah, shape.layer_step);
    let (ao, spent) = ctx.adaptive(&layers, &base, &imp, shape);
    CacaoReference {
        layers,
        ao,
        importance: Some(imp.blurred.clone()),
        taps: Some(
            (0..4)
                .flat_map(|l| {
                    spent[l]
                        .iter()
                        .map(|&t| t as f32 / 32.0)
                        .collect::<Vec<_>>()
                })
                .collect(),
        ),
    }
}

/// The blurs and the apply (and upsample) of the CPU chain.
pub(super) fn cacao_output(
    r: &CacaoReference,
    inp: &Input,
    settings: &CacaoSettings,
    format: vk::Format,
) -> Vec<f32> {
    let shape = settings.quality.shape();
    let stride = settings.stride();
    let (aw, ah) = (W.div_ceil(stride), H.div_ceil(stride));
    let (lw, lh) = (aw.div_ceil(2), ah.div_ceil(2));
    let mut ao = r.ao.clone();
    for _ in 0..settings.blur_pass_count {
        ao = cacao_twin::blur(&ao, lw, lh, settings.sharpness, shape.layer_step);
    }
    let vis = cacao_twin::apply(&ao, lw, aw, ah, shape.layer_step);
    if stride == 1 {
        return vis.iter().map(|&v| stored(format, v)).collect();
    }
    let half: Vec<f32> = vis.iter().map(|&v| unorm8(v)).collect();
    cacao_twin::upsample(&inp.camera, &inp.hw, W, H, &r.layers, &half)
        .iter()
        .map(|&v| stored(format, v))
        .collect()
}

#[allow(clippy::too_many_arguments)] // each case varies a different one
pub(super) fn run_cacao(
    gpu: &Gpu,
    cacao: &Cacao,
    seed: u64,
    quality: CacaoQuality,
    format: vk::Format,
    given: bool,
    half_resolution: bool,
    debug_taps: bool,
) -> Vec<Comparison> {
    let inp = input(gpu, seed);
    let normals = given.then(|| Normals::new(gpu, &inp));
    let out = output_image(gpu, W, H, format);
    let settings = {
        let mut s = CacaoSettings::preset(quality);
        s.radius = 0.9;
        s.half_resolution = half_resolution;
        s
    };
    let mut g = FrameGraph::new();
    let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
    let (o, images) = cacao
        .add_inspectable(&mut g, &inputs, &settings, debug_taps)
        .unwrap();
    let layers_rb = grab(gpu, &mut g, images.layers);
    let imp_rb = images.importance.map(|i| grab(gpu, &mut g, i));
    let taps_rb = images.taps.map(|t| grab(gpu, &mut g, t));
    export_for_readback(&mut g, o);
    execute(gpu, g);
    let r = cacao_reference(&inp, normals.as_ref(), &settings);
    let what = format!(
        "{quality:?}{}, {}",
        if half_resolution {
            " half resolution"
        } else {
            ""
        },
        normals_name(given)
    );
    let mut rows = Vec::new();
    let layers = channel(
        &layers_rb.download(Access::TransferSrc).unwrap(),
        vk::Format::R16_SFLOAT,
        0,
    );
    let computed = cacao_twin::computed_layers(settings.quality.shape().layer_step);
    let n = layers.len() / 4;
    let pick = |v: &[f32]| -> Vec<f32> {
        computed
            .iter()
            .flat_map(|&l| v[l * n..(l + 1) * n].to_vec())
            .collect()
    };
    let want_layers: Vec<f32> = (0..4).flat_map(|l| r.layers.mips[0][l].clone()).collect();
    rows.push(Comparison::new(
        format!("de-interleaved view distance, computed layers, {what}"),
        &pick(&layers),
        &pick(&want_layers),
        rel_err,
        F16_ULP / 2.0,
        Bound::Max(F16_ULP),
    ));
    if let (Some(rb), Some(want)) = (imp_rb, r.importance.as_ref()) {
        rows.push(Comparison::abs(
            format!("importance map after both blurs, {what}"),
            &channel(
                &rb.download(Access::TransferSrc).unwrap(),
                vk::Format::R8_UNORM,
                0,
            ),
            want,
            UNIT,
            Bound::Max(8.0 * UNIT),
        ));
    }
    if let (Some(rb), Some(want)) = (taps_rb, r.taps.as_ref()) {
        let got = channel(
            &rb.download(Access::TransferSrc).unwrap(),
            vk::Format::R8_UNORM,
            0,
        );
        let got: Vec<f32> = got.iter().map(|v| (v * 32.0).round() / 32.0).collect();
        rows.push(Comparison::abs(
            format!("tap pairs spent / 32, {what}"),
            &got,
            want,
            0.01,
            Bound::Max(1.0 / 32.0),
        ));
    }
    rows.push(Comparison::abs(
        format!("visibility, {what}, {}", format_name(format)),
        &visibility(&out),
        &cacao_output(&r, &inp, &settings, format),
        1.5 * UNIT,
        Bound::Outliers {
            over: 8.0 * UNIT,
            share: 0.005,
        },
    ));
    rows
}

pub(super) fn cacao(gpu: &Gpu) -> Vec<Comparison> {
    let cacao = Cacao::new(gpu).unwrap();
    let cases = [
        (CacaoQuality::Lowest, vk::Format::R8_UNORM, false, false),
        (CacaoQuality::Low, vk::Format::R16_SFLOAT, true, false),
        (
            CacaoQuality::Medium,
            vk::Format::R8G8B8A8_UNORM,
            false,
            false,
        ),
        (CacaoQuality::High, vk::Format::R8_UNORM, true, false),
        (CacaoQuality::Highest, vk::Format::R8_UNORM, false, false),
        (CacaoQuality::Highest, vk::Format::R16_SFLOAT, true, false),
        (
            CacaoQuality::Highest,
            vk::Format::R8G8B8A8_UNORM,
            false,
            true,
        ),
    ];
    cases
        .into_iter()
        .enumerate()
        .flat_map(|(i, (q, f, given, taps))| {
            run_cacao(gpu, &cacao, 50 + i as u64, q, f, given, false, taps)
        })
        .collect()
}

pub(super) fn cacao_half(gpu: &Gpu) -> Vec<Comparison> {
    let cacao = Cacao::new(gpu).unwrap();
    let cases = [
        (CacaoQuality::Low, vk::Format::R8_UNORM),
        (CacaoQuality::High, vk::Format::R16_SFLOAT),
        (CacaoQuality::Medium, vk::Format::R8G8B8A8_UNORM),
    ];
    cases
        .into_iter()
        .enumerate()
        .flat_map(|(i, (q, f))| run_cacao(gpu, &cacao, 60 + i as u64, q, f, false, true, false))
        .collect()
}

pub(super) fn cacao_round_trip(gpu: &Gpu) -> Vec<Comparison> {
    let cacao = Cacao::new(gpu).unwrap();
    let inp = input(gpu, 70);
    let back = output_image(gpu, W, H, vk::Format::R16_SFLOAT);
    let mut g = FrameGraph::new();
    let inputs = ao_inputs(&mut g, &inp, None, &back, 0);
    let layers = g.create_image(
        "layers",
        ImageDesc::new_2d(W.div_ceil(2), H.div_ceil(2), vk::Format::R16_SFLOAT).with_layers(4),
    );
    let layers = cacao
        .deinterleave()
        .add_prepare(&mut g, &inputs, layers, 1, QueueClass::AsyncCompute)
        .unwrap();
    let o = cacao
        .deinterleave()
        .add_interleave(&mut g, layers, inputs.output, QueueClass::AsyncCompute)
        .unwrap();
    export_for_readback(&mut g, o);
    execute(gpu, g);
    let want: Vec<f32> = crate::reference::linearize_depth(&inp.camera, &inp.hw, W, H)
        .iter()
        .map(|&z| cacao_twin::f16_round(z))
        .collect();
    vec![Comparison::new(
        "re-interleaved view distance vs R16F linear depth, relative",
        &visibility(&back),
        &want,
        rel_err,
        F16_ULP / 2.0,
        Bound::Max(F16_ULP),
    )]
}
