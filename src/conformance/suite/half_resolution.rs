//! The half-resolution evaluation's two passes on their own: the depth
//! point-sampled to half size, and the depth-aware upsample of a known
//! visibility pattern into every output format.

use super::*;
use crate::reference::half_resolution as half_twin;

pub(super) fn half_resolution(gpu: &Gpu) -> Vec<Comparison> {
    let half = HalfResolution::new(gpu);
    let (hw, hh) = (W.div_ceil(2), H.div_ceil(2));
    let mut rows = Vec::new();
    for (i, format) in OUTPUT_FORMATS.into_iter().enumerate() {
        let inp = input(gpu, 80 + i as u64);
        let out = output_image(gpu, W, H, format);
        // Visibility in UNORM8 steps that varies across every 2×2 block,
        // so a wrong texel, weight or corner order shows.
        let pattern: Vec<u8> = (0..hw * hh)
            .map(|k| ((k * 37 + 11 * (k / hw)) % 251) as u8)
            .collect();
        let vis_image = Image::new(
            gpu,
            "half visibility",
            ImageDesc::new_2d(hw, hh, vk::Format::R8_UNORM),
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        )
        .expect("create input");
        vis_image
            .upload(&pattern, Access::Nothing, Access::ComputeSampledRead)
            .expect("upload input");
        let mut g = FrameGraph::new();
        let inputs = ao_inputs(&mut g, &inp, None, &out, 0);
        let half_depth = half.add_depth(&mut g, &inputs).unwrap();
        let depth_rb = grab(gpu, &mut g, half_depth);
        let vis = g.import_image(
            "half visibility",
            vis_image.import(Access::ComputeSampledRead),
        );
        let o = half.add_upsample(&mut g, &inputs, vis, half_depth).unwrap();
        export_for_readback(&mut g, o);
        execute(gpu, g);

        let want_depth = half_twin::half_depth(&inp.hw, W, H);
        let got_depth = bytes_f32(&depth_rb.download(Access::TransferSrc).unwrap());
        rows.push(Comparison::abs(
            "half-resolution depth (point-sampled)",
            &got_depth,
            &want_depth,
            0.0,
            Bound::Max(0.0),
        ));
        let half_vis: Vec<f32> = pattern.iter().map(|&b| b as f32 / 255.0).collect();
        let want: Vec<f32> =
            half_twin::upsample(&inp.camera, &inp.hw, (W, H), &want_depth, &half_vis)
                .iter()
                .map(|&v| stored(format, v))
                .collect();
        rows.push(Comparison::abs(
            format!("upsampled visibility, {}", format_name(format)),
            &visibility(&out),
            &want,
            // lavapipe matches the twin exactly in R8 and within R16F's
            // rounding (0.5/255); one UNORM8 step is the slack.
            0.25 * UNIT,
            Bound::Max(UNIT),
        ));
    }
    rows
}
