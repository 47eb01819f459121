//! GTAO (Jimenez et al. 2016, after Intel's XeGTAO) as frame-graph nodes:
//! depth pyramid prefilter → horizon search per slice with the analytic
//! inner integral → edge-aware spatial denoise (1 to 3 passes).

mod settings;
mod temporal;
mod variants;

pub use settings::{GtaoMode, GtaoQuality, GtaoSettings};

use crate::ao::camera::{camera_push, linearize_push};
use crate::ao::inputs::{AoInputs, NormalSpace};
use crate::ao::shared::{HalfResolution, ImportanceMap};
use crate::ao::NoiseKind;
use crate::error::{Error, Result};
use crate::exec::{PipelineSet, SpecConstants};
use crate::gpu::Gpu;
use crate::graph::{Access, FrameGraph, ImageDesc, ImageHandle, Subresources};
use crate::shader::interface as iface;
use crate::shader::interface::OutputFormat;
use crate::shader::Module;
use ash::vk;

/// Depth pyramid levels (XeGTAO keeps five).
pub const GTAO_MIPS: u32 = 5;
// gtao.comp compares each step against MAX_LEVELS = 4 level thresholds.
const _: () = assert!(GTAO_MIPS - 1 <= 4, "raise MAX_LEVELS in glsl/gtao.comp");

/// The GTAO nodes, their pipelines and noise.
#[derive(Debug)]
pub struct Gtao {
    gpu: Gpu,
    pipelines: PipelineSet,
    noise: super::noise_texture::BlueNoiseImage,
    history: std::sync::Mutex<Option<History>>,
    importance: ImportanceMap,
    half: HalfResolution,
}

/// The temporal mode's two history images, written in turn, kept across
/// frames with the access each was last left in.
#[derive(Debug)]
pub(super) struct History {
    size: (u32, u32),
    images: [crate::gpu::Image; 2],
    last: [Access; 2],
    /// Index of the image the previous frame wrote.
    written: usize,
    frames: u64,
}

/// Relative change of view distance beyond which history is rejected.
pub const GTAO_DISOCCLUSION_TOLERANCE: f32 = 0.05;

impl Gtao {
    /// Builds the noise texture; pipelines are built on first use.
    pub fn new(gpu: &Gpu) -> Result<Self> {
        let noise = super::noise_texture::BlueNoiseImage::new(gpu, "vkao gtao blue noise", 0x67a0)?;
        Ok(Self {
            gpu: gpu.clone(),
            pipelines: PipelineSet::new(gpu),
            noise,
            history: std::sync::Mutex::new(None),
            importance: ImportanceMap::new(gpu)?,
            half: HalfResolution::new(gpu),
        })
    }

    /// The denoise passes, the last writing the output.
    fn add_denoise(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
        raw: ImageHandle,
        output: OutputFormat,
        (w, h): (u32, u32),
    ) -> Result<ImageHandle> {
        let spare = graph.create_image(
            "gtao denoised",
            ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM),
        );
        let out_module = crate::ao::output_variant(Module::GtaoDenoise, output)?;
        let (mut src, mut dst) = (raw, spare);
        for pass in 0..settings.denoise_passes {
            let last = pass + 1 == settings.denoise_passes;
            let (module, target) = if last {
                (out_module, inputs.output)
            } else {
                (Module::GtaoDenoise, dst)
            };
            let pipe = self.pipelines.get(module, &SpecConstants::new())?;
            // Every output variant of gtao_denoise.comp has its interface.
            let push = iface::gtao_denoise::Push {
                blur_beta: settings.denoise_blur_beta,
                albedo: settings.multi_bounce_albedo.unwrap_or(-1.0),
                final_value_power: settings.final_value_power,
            };
            let mut p = graph.add_pass(&format!("gtao denoise {}", pass + 1), inputs.queue);
            p.sampled(iface::gtao_denoise::binding::SRC, src);
            let out = p.storage(iface::gtao_denoise::binding::DST, target);
            p.dispatch(&pipe, &push, pipe.groups_for(w, h, 1));
            if last {
                return Ok(out);
            }
            dst = src;
            src = out;
        }
        no_denoise_pass()
    }

    /// The whole chain in `settings.mode`; returns the output's new
    /// version. The adaptive mode rebuilds normals from depth (its module
    /// has no normal-buffer variant), so it ignores `inputs.normals`; the
    /// temporal mode assumes a still camera (use [`Gtao::add_temporal`]
    /// with motion vectors otherwise).
    pub fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
    ) -> Result<ImageHandle> {
        settings.validate()?;
        if settings.half_resolution {
            let full = GtaoSettings {
                half_resolution: false,
                ..*settings
            };
            return self.half.add(graph, inputs, |g, i| self.add(g, i, &full));
        }
        match settings.mode {
            GtaoMode::Spatial => {}
            GtaoMode::Adaptive => {
                let depth_only = AoInputs {
                    normals: None,
                    ..*inputs
                };
                return self.add_adaptive(graph, &depth_only, settings);
            }
            GtaoMode::Temporal => return self.add_temporal(graph, inputs, settings, None),
        }
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let mips = pyramid(graph, w, h);
        let mips = self.add_prefilter(graph, inputs, mips, settings)?;
        let raw = graph.create_image("gtao ao", ImageDesc::new_2d(w, h, vk::Format::R8G8_UNORM));
        let (raw, _) = self.add_main(graph, inputs, settings, mips, raw, None)?;
        self.add_denoise(graph, inputs, settings, raw, checked.output_format, (w, h))
    }

    /// Depth pyramid node(s): level 0 from hardware depth, then each level.
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_prefilter(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        mut mips: ImageHandle,
        settings: &GtaoSettings,
    ) -> Result<ImageHandle> {
        let desc = graph.input_desc(mips, "depth pyramid")?;
        let (w, h) = (desc.extent.width, desc.extent.height);
        let push = linearize_push!(iface::gtao_prefilter::Push, &inputs.camera, (w, h), {
            falloff: settings.effective_radius() * settings.falloff_range,
        });
        for level in 0..desc.mip_levels {
            let first = level == 0;
            let pipe = self.pipelines.get(
                Module::GtaoPrefilter,
                &SpecConstants::new().bool(iface::gtao_prefilter::spec::FIRST_LEVEL, first),
            )?;
            let e = desc.mip_extent(level);
            let mut p = graph.add_pass(&format!("gtao depth mip {level}"), inputs.queue);
            if first {
                p.sampled(iface::gtao_prefilter::binding::SRC, inputs.depth);
            } else {
                p.sampled_range(
                    iface::gtao_prefilter::binding::SRC,
                    mips,
                    Subresources::mip(level - 1),
                );
            }
            mips = p.storage_range(
                iface::gtao_prefilter::binding::DST,
                mips,
                Subresources::mip(level),
            );
            p.dispatch(
                &pipe,
                push.as_bytes(),
                pipe.groups_for(e.width, e.height, 1),
            );
        }
        Ok(mips)
    }

    /// The horizon-search node, writing bent normals too when given an
    /// image for them.
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_main(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &GtaoSettings,
        mips: ImageHandle,
        out: ImageHandle,
        bent: Option<ImageHandle>,
    ) -> Result<(ImageHandle, Option<ImageHandle>)> {
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let (slices, steps) = settings.quality.slices_steps();
        let normal_mode = checked.normal_mode(settings.normal_quality);
        let module = match (inputs.normals.is_some(), bent.is_some()) {
            (false, false) => Module::Gtao,
            (true, false) => Module::GtaoNormals,
            (false, true) => Module::GtaoBent,
            (true, true) => Module::GtaoBentNormals,
        };
        let spec = main_spec(inputs, settings, slices as i32, steps, normal_mode);
        let pipe = self.pipelines.get(module, &spec)?;
        let push = main_push(inputs, settings, 0, 1);
        let noise = graph.import_shared(
            "gtao blue noise",
            &self.noise.image,
            Access::ComputeSampledRead,
        );
        // The four variants share gtao's slots; the optional ones come from
        // the variants that have them.
        let mut p = graph.add_pass("gtao", inputs.queue);
        p.sampled(iface::gtao::binding::DEPTH_MIPS, mips)
            .sampled(iface::gtao::binding::DEPTH_TEX, inputs.depth)
            .sampled(iface::gtao::binding::NOISE_TEX, noise);
        if let Some(n) = inputs.normals {
            p.sampled(iface::gtao::binding::NORMAL_TEX, n.image);
        }
        let out = p.storage(iface::gtao::binding::AO_OUT, out);
        let bent = bent.map(|b| p.storage(iface::gtao::binding::BENT_OUT, b));
        p.dispatch(&pipe, &push, pipe.groups_for(w, h, 1));
        Ok((out, bent))
    }
}

/// The loop over denoise passes returns from its last pass; ending
/// without one means the pass count was 0, which settings validation
/// refuses, so this is said instead of panicking.
fn no_denoise_pass() -> Result<ImageHandle> {
    Err(Error::InvalidInput {
        what: "GTAO denoise passes",
        problem: "at least one pass is needed".into(),
    })
}

/// Specialization of glsl/gtao.comp (every variant has gtao's ids, and
/// the normal-input ones WORLD_NORMALS).
fn main_spec(
    inputs: &AoInputs,
    settings: &GtaoSettings,
    slices: i32,
    steps: u32,
    normal_mode: i32,
) -> SpecConstants {
    SpecConstants::new()
        .i32(iface::gtao::spec::SLICES, slices)
        .i32(iface::gtao::spec::STEPS, steps as i32)
        .i32(iface::gtao::spec::NORMAL_MODE, normal_mode)
        .bool(
            iface::gtao::spec::WORLD_NORMALS,
            inputs
                .normals
                .is_some_and(|n| n.space == NormalSpace::World),
        )
        .bool(
            iface::gtao::spec::ORTHOGRAPHIC,
            inputs.camera.is_orthographic(),
        )
        .bool(
            iface::gtao::spec::BLUE_NOISE,
            settings.noise == NoiseKind::Blue,
        )
}

/// The depth pyramid image: five levels, fewer for tiny images.
fn pyramid(graph: &mut FrameGraph<'_>, w: u32, h: u32) -> ImageHandle {
    graph.create_image(
        "gtao depth pyramid",
        ImageDesc::new_2d(w, h, vk::Format::R16_SFLOAT).with_mips_up_to(GTAO_MIPS),
    )
}

/// The adaptive variant's importance threshold, CACAO's own.
const GTAO_ADAPTIVE_LIMIT: f32 = crate::ao::cacao::ADAPTIVE_QUALITY_LIMIT;

/// Push constants of glsl/gtao.comp (the same layout in every variant).
/// `slice_index` / `cycle`: the temporal mode's slice of this frame and the
/// number of slices it cycles through (0 / 1 for full-directional). The
/// output size is not among them: the shader reads it off the depth texture.
pub(crate) fn main_push(
    inputs: &AoInputs,
    s: &GtaoSettings,
    slice_index: u32,
    cycle: u32,
) -> iface::gtao::Push {
    let (ox, oy) = crate::ao::noise_offset(inputs.frame);
    camera_push!(iface::gtao::Push, &inputs.camera, {
        radius: s.effective_radius(),
        falloff_range: s.falloff_range,
        sample_distribution_power: s.sample_distribution_power,
        thin_occluder_compensation: s.thin_occluder_compensation,
        final_value_power: s.final_value_power,
        depth_mip_sampling_offset: s.depth_mip_sampling_offset,
        slices_per_cycle: cycle,
        noise_offset: [ox as i32, oy as i32],
        slice_index: slice_index,
        adaptive_limit: GTAO_ADAPTIVE_LIMIT,
    })
}

/// What the CPU twins need to reproduce this node's output.
#[cfg(feature = "harness")]
impl Gtao {
    /// The noise as the shader reads it.
    pub fn noise_texture(&self) -> crate::ao::NoiseTexture {
        self.noise.texture()
    }
}
