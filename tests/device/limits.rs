//! Boundaries of what vkao accepts: the device's image limits, exactly at
//! and one past each, and every float setting of every technique against
//! NaN and infinities.

use crate::common::*;
use ash::vk;
use vkao::ao::*;
use vkao::gpu::Image;
use vkao::graph::*;

/// The device's own limits that `Gpu::check_image` enforces, at their
/// boundaries: the limit itself is accepted (and the full mip chain is
/// created with no validation message), one past it is refused naming the
/// field and creates nothing.
#[test]
fn device_limits_are_accepted_at_the_limit_and_refused_one_past_it() {
    let gpu = gpu();
    let limits = gpu.info().image_limits;
    let fb = gpu.info().max_framebuffer;
    let sampled = vk::ImageUsageFlags::SAMPLED;
    let attachment = vk::ImageUsageFlags::COLOR_ATTACHMENT;
    let r8 = |w, h| ImageDesc::new_2d(w, h, vk::Format::R8_UNORM);
    let cases = [
        (
            r8(limits.dimension_2d, 1),
            r8(limits.dimension_2d + 1, 1),
            sampled,
            "extent.width",
        ),
        (
            r8(1, limits.dimension_2d),
            r8(1, limits.dimension_2d + 1),
            sampled,
            "extent.height",
        ),
        (
            r8(1, 1).with_layers(limits.array_layers),
            r8(1, 1).with_layers(limits.array_layers + 1),
            sampled,
            "array_layers",
        ),
        (
            r8(fb.width, 1),
            r8(fb.width + 1, 1),
            attachment,
            "extent.width",
        ),
        (
            r8(16, 16).with_mips(5),
            r8(16, 16).with_mips(6),
            sampled,
            "mip_levels",
        ),
    ];
    for (at_limit, past, usage, field) in cases {
        gpu.check_image("at the limit", &at_limit, usage)
            .unwrap_or_else(|e| panic!("{at_limit:?} with {usage:?}: {e}"));
        match gpu.check_image("one past", &past, usage) {
            Err(vkao::Error::UnsupportedImage { problem, .. }) => {
                assert_eq!(problem.field, field, "{past:?}: {problem:?}")
            }
            other => panic!("{past:?} with {usage:?}: {other:?}"),
        }
    }
    let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::STORAGE;
    let chain = Image::new(&gpu, "full chain", r8(16, 16).with_mips(5), usage);
    assert!(chain.is_ok(), "{:?}", chain.err());
    assert!(Image::new(&gpu, "one mip past", r8(16, 16).with_mips(6), usage).is_err());
    drop(chain);
    assert_clean(&gpu);
}

/// Every float setting of every technique refuses NaN and both infinities,
/// naming the setting (its field name with spaces for underscores).
#[test]
fn every_float_setting_refuses_nan_and_infinities() {
    type Field<S> = (&'static str, fn(&mut S, f32));
    let ssao: &[Field<SsaoSettings>] = &[
        ("radius", |s, v| s.radius = v),
        ("intensity", |s, v| s.intensity = v),
        ("falloff distance", |s, v| s.falloff_distance = v),
        ("contrast", |s, v| s.contrast = v),
        ("direct lighting strength", |s, v| {
            s.direct_lighting_strength = v
        }),
    ];
    let hbao: &[Field<HbaoSettings>] = &[
        ("radius", |s, v| s.radius = v),
        ("angle bias", |s, v| s.angle_bias = v),
        ("strength", |s, v| s.strength = v),
        ("blur sharpness", |s, v| s.blur_sharpness = v),
    ];
    let gtao: &[Field<GtaoSettings>] = &[
        ("radius", |s, v| s.radius = v),
        ("radius multiplier", |s, v| s.radius_multiplier = v),
        ("falloff range", |s, v| s.falloff_range = v),
        ("sample distribution power", |s, v| {
            s.sample_distribution_power = v
        }),
        ("thin occluder compensation", |s, v| {
            s.thin_occluder_compensation = v
        }),
        ("final value power", |s, v| s.final_value_power = v),
        ("depth mip sampling offset", |s, v| {
            s.depth_mip_sampling_offset = v
        }),
        ("denoise blur beta", |s, v| s.denoise_blur_beta = v),
        ("multi-bounce albedo", |s, v| {
            s.multi_bounce_albedo = Some(v)
        }),
    ];
    let cacao: &[Field<CacaoSettings>] = &[
        ("radius", |s, v| s.radius = v),
        ("shadow multiplier", |s, v| s.shadow_multiplier = v),
        ("shadow power", |s, v| s.shadow_power = v),
        ("shadow clamp", |s, v| s.shadow_clamp = v),
        ("horizon angle threshold", |s, v| {
            s.horizon_angle_threshold = v
        }),
        ("fade out", |s, v| s.fade_out_from = v),
        ("fade out", |s, v| s.fade_out_to = v),
        ("adaptive quality limit", |s, v| {
            s.adaptive_quality_limit = v
        }),
        ("sharpness", |s, v| s.sharpness = v),
        ("detail shadow strength", |s, v| {
            s.detail_shadow_strength = v
        }),
    ];
    let mut failures = Vec::new();
    fn check<S: Default>(
        fields: &[Field<S>],
        validate: fn(&S) -> vkao::Result<()>,
        technique: &str,
        failures: &mut Vec<String>,
    ) {
        for (name, set) in fields {
            for value in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
                let mut s = S::default();
                set(&mut s, value);
                match validate(&s) {
                    Ok(()) => failures.push(format!("{technique} {name} = {value}: accepted")),
                    Err(e) if !e.to_string().to_lowercase().contains(name) => failures.push(
                        format!("{technique} {name} = {value}: '{e}' names another setting"),
                    ),
                    Err(_) => {}
                }
            }
        }
    }
    check(ssao, SsaoSettings::validate, "SSAO", &mut failures);
    check(hbao, HbaoSettings::validate, "HBAO", &mut failures);
    check(gtao, GtaoSettings::validate, "GTAO", &mut failures);
    check(cacao, CacaoSettings::validate, "CACAO", &mut failures);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
