//! SSAO and HBAO cases, plain and de-interleaved.

use super::*;

pub(super) fn ssao(gpu: &Gpu) -> Vec<Comparison> {
    let cases = [
        (Blur::None, vk::Format::R8_UNORM, false),
        (Blur::Gaussian, vk::Format::R16_SFLOAT, true),
        (Blur::Bilateral, vk::Format::R8G8B8A8_UNORM, false),
        (Blur::Kawase, vk::Format::R8_UNORM, true),
    ];
    let ssao = Ssao::new(gpu).unwrap();
    cases
        .into_iter()
        .enumerate()
        .map(|(i, (blur, format, given))| {
            let inp = input(gpu, 20 + i as u64);
            let normals = given.then(|| Normals::new(gpu, &inp));
            let out = output_image(gpu, W, H, format);
            let settings = {
                let mut s = SsaoSettings::preset(SsaoQuality::Medium);
                s.blur = blur;
                s
            };
            let frame = i as u32 * 3;
            let mut g = FrameGraph::new();
            let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, frame);
            let o = ssao.add(&mut g, &inputs, &settings).unwrap();
            export_for_readback(&mut g, o);
            execute(gpu, g);
            let got = visibility(&out);

            let noise = ssao.noise_texture();
            let reference = crate::reference::ssao::SsaoInputs {
                view: inp.view(),
                normals: normals.as_ref().map(|n| n.buffer()),
                noise: &noise,
                noise_offset: crate::ao::noise_offset(frame),
            };
            let packed = crate::reference::ssao::quantize_rgba8(&crate::reference::ssao::ssao(
                &reference, &settings,
            ));
            let want: Vec<f32> = crate::reference::blur::blur_chain(
                &crate::reference::blur::Packed {
                    width: W,
                    height: H,
                    texels: packed,
                },
                blur,
            )
            .iter()
            .map(|&v| stored(format, v))
            .collect();
            Comparison::abs(
                format!(
                    "visibility, {blur:?} blur, {}, {}",
                    format_name(format),
                    normals_name(given)
                ),
                &got,
                &want,
                UNIT,
                Bound::Max(8.0 * UNIT),
            )
        })
        .collect()
}

pub(super) fn hbao(gpu: &Gpu) -> Vec<Comparison> {
    let hbao = Hbao::new(gpu).unwrap();
    let mut rows = Vec::new();
    for (i, format) in OUTPUT_FORMATS.into_iter().enumerate() {
        let given = i == 1;
        let q = if i == 2 {
            HbaoQuality::EightDirections
        } else {
            HbaoQuality::FourDirections
        };
        let inp = input(gpu, 30 + i as u64);
        let normals = given.then(|| Normals::new(gpu, &inp));
        let out = output_image(gpu, W, H, format);
        let s = HbaoSettings::preset(q);
        let mut g = FrameGraph::new();
        let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
        let raw = g.create_image("raw", ImageDesc::new_2d(W, H, crate::ao::HBAO_RAW_FORMAT));
        let raw = hbao.add_main(&mut g, &inputs, &s, raw).unwrap();
        let raw_rb = grab(gpu, &mut g, raw);
        let o = hbao.add(&mut g, &inputs, &s).unwrap();
        export_for_readback(&mut g, o);
        execute(gpu, g);
        let raw = channel(
            &raw_rb.download(Access::TransferSrc).unwrap(),
            crate::ao::HBAO_RAW_FORMAT,
            0,
        );
        let want_raw = hbao_raw(&inp, normals.as_ref(), &s);
        let what = format!("{} directions, {}", q.directions(), normals_name(given));
        rows.push(Comparison::abs(
            format!("occlusion before the blur, {what}"),
            &raw,
            &want_raw,
            UNIT,
            Bound::Max(12.0 * UNIT),
        ));
        // The blur fed the GPU's own raw occlusion isolates the blur nodes.
        let want = hbao_blurred(&inp, &raw, &s, format);
        rows.push(Comparison::abs(
            format!("blurred visibility, {what}, {}", format_name(format)),
            &visibility(&out),
            &want,
            0.5 * UNIT,
            Bound::Max(2.0 * UNIT),
        ));
    }
    rows
}

pub(super) fn hbao_deinterleaved(gpu: &Gpu) -> Vec<Comparison> {
    let hbao = Hbao::new(gpu).unwrap();
    // Every output format, so that each of the layered blur's output
    // variants is compared; engine normals on every other one.
    OUTPUT_FORMATS
        .into_iter()
        .enumerate()
        .map(|(i, format)| {
            let given = i % 2 == 1;
            let inp = input(gpu, 35 + i as u64);
            let normals = given.then(|| Normals::new(gpu, &inp));
            let out = output_image(gpu, W, H, format);
            let s = HbaoSettings {
                deinterleaved: true,
                ..HbaoSettings::preset(HbaoQuality::FourDirections)
            };
            let mut g = FrameGraph::new();
            let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
            let o = hbao.add(&mut g, &inputs, &s).unwrap();
            export_for_readback(&mut g, o);
            execute(gpu, g);
            let raw = hbao_raw(&inp, normals.as_ref(), &s);
            let want = hbao_blurred(&inp, &raw, &s, format);
            // Each layer marches a 2×-coarser grid, so it is close to the
            // full-resolution reference, not equal to it.
            Comparison::abs(
                format!(
                    "visibility vs the full-resolution reference, {}, {}",
                    normals_name(given),
                    format_name(format)
                ),
                &visibility(&out),
                &want,
                3.0 * UNIT,
                Bound::Outliers {
                    over: 16.0 * UNIT,
                    share: 0.03,
                },
            )
        })
        .collect()
}

/// HBAO's CPU horizon pass as the GPU stores it (16-bit float occlusion).
pub(super) fn hbao_raw(inp: &Input, normals: Option<&Normals>, s: &HbaoSettings) -> Vec<f32> {
    let nb = normals.map(|n| n.buffer());
    crate::reference::hbao::hbao(&inp.view(), nb.as_ref(), s)
        .iter()
        .map(|&v| f16_round(v))
        .collect()
}

/// HBAO's CPU blur (x into R8, then y) of `raw`, visibility as `format`
/// stores it. The GPU's blur reads 16-bit view distances; the reference's
/// are exact, which the bounds absorb.
pub(super) fn hbao_blurred(
    inp: &Input,
    raw: &[f32],
    s: &HbaoSettings,
    format: vk::Format,
) -> Vec<f32> {
    let view = inp.view();
    let bx: Vec<f32> = crate::reference::hbao::blur(&view, raw, 0, s.blur_sharpness)
        .iter()
        .map(|&v| unorm8(v))
        .collect();
    crate::reference::hbao::blur(&view, &bx, 1, s.blur_sharpness)
        .iter()
        .map(|&v| stored(format, 1.0 - v))
        .collect()
}
