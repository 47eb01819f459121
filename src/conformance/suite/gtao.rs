//! GTAO cases: the main pass, bent normals, the temporal and adaptive
//! modes, and the denoiser.

use super::*;

/// GTAO's CPU chain: pyramid, horizons (visibility, edges) as RG8 stores them.
pub(super) fn gtao_reference(
    gtao: &Gtao,
    inp: &Input,
    normals: Option<&Normals>,
    s: &GtaoSettings,
    frame: u32,
) -> (gtao_twin::Pyramid, Vec<[f32; 2]>) {
    gtao_reference_with(gtao, inp, normals, s, frame, gtao_twin::gtao)
}

/// [`gtao_reference`] with the twin's main pass given: `gtao_twin::gtao_unstored`
/// for what the shader holds before its RG8 store.
pub(super) fn gtao_reference_with(
    gtao: &Gtao,
    inp: &Input,
    normals: Option<&Normals>,
    s: &GtaoSettings,
    frame: u32,
    main_pass: fn(&gtao_twin::GtaoInputs<'_>, &GtaoSettings) -> Vec<[f32; 2]>,
) -> (gtao_twin::Pyramid, Vec<[f32; 2]>) {
    let pyramid = gtao_twin::prefilter(
        &inp.camera,
        &inp.hw,
        W,
        H,
        GTAO_MIPS,
        s.effective_radius() * s.falloff_range,
    );
    let noise = gtao.noise_texture();
    let raw = main_pass(
        &gtao_twin::GtaoInputs {
            camera: &inp.camera,
            depth: &inp.hw,
            pyramid: &pyramid,
            normals: normals.map(|n| n.buffer()),
            noise: &noise,
            noise_offset: crate::ao::noise_offset(frame),
        },
        s,
    );
    (pyramid, raw)
}

/// The denoiser's passes on the CPU; the passes before the last store RG8.
pub(super) fn gtao_denoised(raw: &[[f32; 2]], s: &GtaoSettings, format: vk::Format) -> Vec<f32> {
    let mut d = raw.to_vec();
    for i in 0..s.denoise_passes {
        d = gtao_twin::denoise(&d, W, H, s.denoise_blur_beta);
        if i + 1 < s.denoise_passes {
            for t in &mut d {
                t[0] = unorm8(t[0]);
            }
        }
    }
    d.iter()
        .map(|t| stored(format, gtao_twin::finish(t[0], s)))
        .collect()
}

pub(super) fn rg8(bytes: &[u8]) -> Vec<[f32; 2]> {
    bytes
        .chunks_exact(2)
        .map(|c| [c[0] as f32 / 255.0, c[1] as f32 / 255.0])
        .collect()
}

pub(super) fn gtao(gpu: &Gpu) -> Vec<Comparison> {
    let gtao = Gtao::new(gpu).unwrap();
    let cases = [
        (GtaoQuality::Low, vk::Format::R8_UNORM, false, 1),
        (GtaoQuality::Medium, vk::Format::R16_SFLOAT, true, 2),
        (GtaoQuality::High, vk::Format::R8G8B8A8_UNORM, false, 1),
        (GtaoQuality::Ultra, vk::Format::R8_UNORM, true, 3),
    ];
    let mut rows = Vec::new();
    for (i, (quality, format, given, passes)) in cases.into_iter().enumerate() {
        let inp = input(gpu, 40 + i as u64);
        let normals = given.then(|| Normals::new(gpu, &inp));
        let out = output_image(gpu, W, H, format);
        let s = {
            let mut s = GtaoSettings::preset(quality);
            s.denoise_passes = passes;
            s.noise = if i % 2 == 0 {
                NoiseKind::InterleavedGradient
            } else {
                NoiseKind::Blue
            };
            s
        };
        let mut g = FrameGraph::new();
        let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
        let mips = g.create_image(
            "pyramid",
            ImageDesc::new_2d(W, H, vk::Format::R16_SFLOAT).with_mips_up_to(GTAO_MIPS),
        );
        let mips = gtao.add_prefilter(&mut g, &inputs, mips, &s).unwrap();
        let mips_rb = grab(gpu, &mut g, mips);
        let raw = g.create_image("raw", ImageDesc::new_2d(W, H, vk::Format::R8G8_UNORM));
        let (raw, _) = gtao.add_main(&mut g, &inputs, &s, mips, raw, None).unwrap();
        let raw_rb = grab(gpu, &mut g, raw);
        let o = gtao.add(&mut g, &inputs, &s).unwrap();
        export_for_readback(&mut g, o);
        execute(gpu, g);
        let (pyramid, want_raw) = gtao_reference(&gtao, &inp, normals.as_ref(), &s, 0);
        let what = format!("{quality:?}, {}", normals_name(given));
        rows.push(Comparison::new(
            "view distance, pyramid level 0, relative",
            &channel(
                &mips_rb.download(Access::TransferSrc).unwrap(),
                vk::Format::R16_SFLOAT,
                0,
            ),
            &pyramid.levels[0],
            rel_err,
            F16_ULP / 2.0,
            Bound::Max(F16_ULP),
        ));
        let raw = rg8(&raw_rb.download(Access::TransferSrc).unwrap());
        let v = |r: &[[f32; 2]]| r.iter().map(|t| t[0]).collect::<Vec<f32>>();
        rows.push(Comparison::abs(
            format!("visibility before the denoiser, {what}"),
            &v(&raw),
            &v(&want_raw),
            UNIT,
            // One slice's estimate is stored unclamped now, so a texel whose
            // horizon search lands on another step on the GPU (measured:
            // one texel of the one-slice preset, 17/255) is no longer
            // hidden by the clamp and the final power.
            Bound::Max(24.0 * UNIT),
        ));
        // The denoiser fed the GPU's own horizons isolates the denoise nodes.
        rows.push(Comparison::abs(
            format!(
                "denoised visibility ({passes} passes), {what}, {}",
                format_name(format)
            ),
            &visibility(&out),
            &gtao_denoised(&raw, &s, format),
            0.5 * UNIT,
            Bound::Max(2.0 * UNIT),
        ));
    }
    rows
}

pub(super) fn gtao_bent(gpu: &Gpu) -> Vec<Comparison> {
    let gtao = Gtao::new(gpu).unwrap();
    [false, true]
        .into_iter()
        .map(|given| {
            let inp = input(gpu, 45 + given as u64);
            let normals = given.then(|| Normals::new(gpu, &inp));
            let out = output_image(gpu, W, H, vk::Format::R8_UNORM);
            let bent = output_image(gpu, W, H, vk::Format::R8G8B8A8_UNORM);
            let s = GtaoSettings::preset(GtaoQuality::High);
            let mut g = FrameGraph::new();
            let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
            let b = g.import_image("bent", bent.import(Access::Nothing));
            let (o, b) = gtao.add_with_bent_normals(&mut g, &inputs, &s, b).unwrap();
            export_for_readback(&mut g, o);
            export_for_readback(&mut g, b);
            execute(gpu, g);
            // The alpha is the pixel's visibility as shown: clamped and
            // raised to the final power from the value the shader holds,
            // not the 8-bit one it stores (the twin's raw value is halved);
            // powering the stored value put the mean 0.9/255 off at 2.2.
            let (_, want) = gtao_reference_with(
                &gtao,
                &inp,
                normals.as_ref(),
                &s,
                0,
                gtao_twin::gtao_unstored,
            );
            let want: Vec<f32> = want
                .iter()
                .map(|t| unorm8(gtao_twin::finish(t[0], &s)))
                .collect();
            Comparison::abs(
                format!(
                    "visibility in the bent-normal image's alpha, {}",
                    normals_name(given)
                ),
                &visibility(&bent),
                &want,
                // Measured 0.07/255 mean and 3/255 at most: a quarter of a
                // step and twice the worst texel.
                0.25 * UNIT,
                Bound::Max(6.0 * UNIT),
            )
        })
        .collect()
}

pub(super) fn gtao_temporal(gpu: &Gpu) -> Vec<Comparison> {
    let gtao = Gtao::new(gpu).unwrap();
    let s = GtaoSettings::preset(GtaoQuality::High);
    let (slices, _) = s.quality.slices_steps();
    [false, true]
        .into_iter()
        .map(|given| {
            let inp = input(gpu, 47 + given as u64);
            let normals = given.then(|| Normals::new(gpu, &inp));
            // A still camera: zero motion, which the motion variant must honour.
            let motion = given.then(|| {
                let img = Image::new(
                    gpu,
                    "motion",
                    ImageDesc::new_2d(W, H, vk::Format::R32G32_SFLOAT),
                    vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                )
                .unwrap();
                img.upload(
                    &vec![0u8; (W * H * 8) as usize],
                    Access::Nothing,
                    Access::ComputeSampledRead,
                )
                .unwrap();
                img
            });
            let out = output_image(gpu, W, H, vk::Format::R8_UNORM);
            let before = gpu.shaders().uses();
            let mut ex = GraphExecutor::new(gpu, LaneMode::Auto).unwrap();
            // One full cycle of slices: the running mean then holds every
            // slice direction once. (A frame more starts the window's moving
            // average, whose step moves the mean by a slice's difference
            // from it over the window: with one slice's estimate unclamped
            // up to 2 that is no longer within the bound.)
            for frame in 0..slices {
                let mut g = FrameGraph::new();
                let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, frame);
                let m = motion
                    .as_ref()
                    .map(|img| g.import_image("motion", img.import(Access::ComputeSampledRead)));
                let o = gtao.add_temporal(&mut g, &inputs, &s, m).unwrap();
                export_for_readback(&mut g, o);
                ex.execute(g).unwrap();
            }
            ex.wait_idle().unwrap();
            drop(ex);
            end_run(gpu, &before);
            let (_, raw) = gtao_reference(&gtao, &inp, normals.as_ref(), &s, 0);
            let want = gtao_denoised(&raw, &s, vk::Format::R8_UNORM);
            // The temporal mode estimates full-directional GTAO from one
            // slice per frame with that frame's noise, so texels whose slices
            // disagree strongly (silhouettes) stay apart; the mean is the
            // conformance check.
            Comparison::abs(
                format!(
                    "visibility after {} frames vs full-directional, {}",
                    slices,
                    if given {
                        "engine normals, zero motion vectors"
                    } else {
                        "normals from depth, no motion vectors"
                    }
                ),
                &visibility(&out),
                &want,
                // Each frame's slice takes that frame's noise, the reference
                // frame 0's: with the paper's estimator one slice's value
                // varies with its angle on tilted surfaces (the weighted
                // form cancelled that), so the means differ by that
                // sampling; measured 4.1/255 with engine normals, 7.1% of
                // texels over 16/255 since slices are uniform around the
                // view vector (5.2% before).
                6.0 * UNIT,
                Bound::Outliers {
                    over: 16.0 * UNIT,
                    share: 0.08,
                },
            )
        })
        .collect()
}

pub(super) fn gtao_adaptive(gpu: &Gpu) -> Vec<Comparison> {
    let gtao = Gtao::new(gpu).unwrap();
    let inp = input(gpu, 49);
    let out = output_image(gpu, W, H, vk::Format::R8_UNORM);
    let s = GtaoSettings {
        mode: GtaoMode::Adaptive,
        ..GtaoSettings::preset(GtaoQuality::Ultra)
    };
    let mut g = FrameGraph::new();
    let inputs = ao_inputs(&mut g, &inp, None, &out, 0);
    let o = gtao.add(&mut g, &inputs, &s).unwrap();
    export_for_readback(&mut g, o);
    execute(gpu, g);
    let (_, raw) = gtao_reference(&gtao, &inp, None, &s, 0);
    let want = gtao_denoised(&raw, &s, vk::Format::R8_UNORM);
    // Fewer slices in unimportant blocks: close to ultra, not equal.
    vec![Comparison::abs(
        "visibility vs the ultra reference",
        &visibility(&out),
        &want,
        2.0 * UNIT,
        Bound::Outliers {
            over: 16.0 * UNIT,
            share: 0.01,
        },
    )]
}
