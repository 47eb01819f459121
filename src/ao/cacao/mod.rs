//! AMD FidelityFX CACAO (after Intel ASSAO) as separate frame-graph nodes:
//! de-interleave → depth MIPs → SSAO per layer → importance map (A, B and
//! the load counter) → adaptive pass → edge-aware blur → apply. Each node is
//! its own named pass, and by default the chain runs on the async-compute lane.

mod settings;

pub(crate) use settings::ADAPTIVE_QUALITY_LIMIT;
pub use settings::{CacaoQuality, CacaoSettings, CacaoShape};

use crate::ao::camera::camera_push;
use crate::ao::inputs::{AoInputs, NormalSpace};
use crate::ao::shared::{half, Deinterleave, ImportanceMap};
use crate::error::{Error, Result};
use crate::exec::{PipelineSet, SpecConstants};
use crate::gpu::Gpu;
use crate::graph::{FrameGraph, ImageDesc, ImageHandle, QueueClass, Subresources};
use crate::shader::interface as iface;
use crate::shader::Module;
use ash::vk;

/// The transients of one CACAO evaluation, exposed so tests and tools can
/// inspect each node's output.
#[derive(Debug, Clone, Copy)]
pub struct CacaoImages {
    /// De-interleaved view distance (R16F, 4 layers, half resolution, MIPs).
    pub layers: ImageHandle,
    /// Occlusion + packed edges per layer after the SSAO (and adaptive) pass.
    pub ao: ImageHandle,
    /// Importance map after both blurs (highest preset only).
    pub importance: Option<ImageHandle>,
    /// Taps spent per texel / 32 (highest preset with `debug_taps`).
    pub taps: Option<ImageHandle>,
}

/// The CACAO nodes and their pipelines.
#[derive(Debug)]
pub struct Cacao {
    pipelines: PipelineSet,
    deinterleave: Deinterleave,
    importance: ImportanceMap,
}

impl Cacao {
    /// Prepares the pipeline set (pipelines are built on first use).
    pub fn new(gpu: &Gpu) -> Result<Self> {
        Ok(Self {
            pipelines: PipelineSet::new(gpu),
            deinterleave: Deinterleave::new(gpu)?,
            importance: ImportanceMap::new(gpu)?,
        })
    }

    /// The shared de-interleave node this chain uses.
    #[cfg(feature = "harness")]
    pub fn deinterleave(&self) -> &Deinterleave {
        &self.deinterleave
    }

    /// The shared importance-map node this chain uses.
    #[cfg(feature = "harness")]
    pub fn importance(&self) -> &ImportanceMap {
        &self.importance
    }

    /// The whole chain; returns the output's new version.
    pub fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &CacaoSettings,
    ) -> Result<ImageHandle> {
        let (out, _) = self.add_inspectable(graph, inputs, settings, false)?;
        Ok(out)
    }

    /// The whole chain, also returning the intermediate images (and, with
    /// `debug_taps` at the highest preset, the taps spent per texel).
    pub(crate) fn add_inspectable(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &CacaoSettings,
        debug_taps: bool,
    ) -> Result<(ImageHandle, CacaoImages)> {
        settings.validate()?;
        let checked = inputs.check(graph)?;
        let apply_module = crate::ao::output_variant(Module::CacaoApplyR8, checked.output_format)?;
        let (w, h) = (checked.width, checked.height);
        let shape = settings.quality.shape();
        let stride = settings.stride();
        // The resolution the AO is computed at, and its layers' size.
        let (aw, ah) = (w.div_ceil(stride), h.div_ceil(stride));
        let (hw, hh) = (half(aw), half(ah));
        let queue = inputs.queue;
        let layers = graph.create_image(
            "cacao layers",
            ImageDesc::new_2d(hw, hh, vk::Format::R16_SFLOAT)
                .with_layers(4)
                .with_mips_up_to(shape.mips),
        );
        let layers = self.deinterleave.add_prepare_strided(
            graph,
            inputs,
            layers,
            shape.layer_step,
            stride,
            queue,
        )?;
        let layers = self.add_mips(graph, layers, shape, queue)?;
        let ao_a = graph.create_image(
            "cacao ao a",
            ImageDesc::new_2d(hw, hh, vk::Format::R8G8_UNORM).with_layers(4),
        );
        let ao_b = graph.create_image(
            "cacao ao b",
            ImageDesc::new_2d(hw, hh, vk::Format::R8G8_UNORM).with_layers(4),
        );
        let (mut ao, mut spare) = (self.add_ssao(graph, inputs, settings, layers, ao_a)?, ao_b);
        let mut importance = None;
        let mut taps = None;
        if shape.adaptive {
            let imp =
                self.importance
                    .add_importance(graph, ao, shape.layer_step, (aw, ah), queue)?;
            importance = Some(imp.0);
            let taps_img = debug_taps.then(|| {
                graph.create_image(
                    "cacao taps",
                    ImageDesc::new_2d(hw, hh, vk::Format::R8_UNORM).with_layers(4),
                )
            });
            let (adaptive, t) =
                self.add_adaptive(graph, inputs, settings, layers, ao, imp, spare, taps_img)?;
            taps = t;
            spare = ao;
            ao = adaptive;
        }
        for i in 0..settings.blur_pass_count {
            let blurred = self.add_blur(graph, settings, (ao, spare), queue, i)?;
            spare = ao;
            ao = blurred;
        }
        let out = if stride == 1 {
            self.add_apply(
                graph,
                (ao, inputs.output),
                apply_module,
                shape.layer_step,
                queue,
            )?
        } else {
            let half_vis = graph.create_image(
                "cacao half-resolution ao",
                ImageDesc::new_2d(aw, ah, vk::Format::R8_UNORM),
            );
            let half_vis = self.add_apply(
                graph,
                (ao, half_vis),
                Module::CacaoApplyR8,
                shape.layer_step,
                queue,
            )?;
            let module = crate::ao::output_variant(Module::CacaoUpsampleR8, checked.output_format)?;
            self.add_upsample(graph, inputs, (half_vis, layers), module)?
        };
        Ok((
            out,
            CacaoImages {
                layers,
                ao,
                importance,
                taps,
            },
        ))
    }

    /// Depth MIP nodes, one pass per level.
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_mips(
        &self,
        graph: &mut FrameGraph<'_>,
        mut layers: ImageHandle,
        shape: CacaoShape,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let desc = graph.input_desc(layers, "layers")?;
        for m in 1..desc.mip_levels {
            let pipe = self
                .pipelines
                .get(Module::CacaoMip, &SpecConstants::new())?;
            let e = desc.mip_extent(m);
            let push = iface::cacao_mip::Push {
                layer_step: shape.layer_step as i32,
            };
            let count = 4u32.div_ceil(shape.layer_step);
            let groups = pipe.groups_for(e.width, e.height, 1);
            let mut p = graph.add_pass(&format!("cacao depth mip {m}"), queue);
            // Every layer of the two mips (see the interleave module).
            p.sampled_range(
                iface::cacao_mip::binding::SRC,
                layers,
                Subresources::mip(m - 1),
            );
            layers = p.storage_range(iface::cacao_mip::binding::DST, layers, Subresources::mip(m));
            p.dispatch(&pipe, &push, [groups[0], groups[1], count]);
        }
        Ok(layers)
    }

    /// Push constants of every cacao_ssao.comp variant (base and adaptive
    /// have the same layout).
    fn ssao_push(inputs: &AoInputs, s: &CacaoSettings, w: u32, h: u32) -> iface::cacao_ssao::Push {
        camera_push!(iface::cacao_ssao::Push, &inputs.camera, {
            inv_full_width: 1.0 / w as f32,
            inv_full_height: 1.0 / h as f32,
            radius: s.radius,
            horizon_angle_threshold: s.horizon_angle_threshold,
            shadow_multiplier: s.shadow_strength(),
            shadow_power: s.shadow_power,
            shadow_clamp: s.shadow_clamp,
            fade_out_from: s.fade_out_from,
            fade_out_to: s.fade_out_to,
            detail_shadow_strength: s.detail_shadow_strength,
            adaptive_limit: s.adaptive_quality_limit,
        })
    }

    /// Specialization of every cacao_ssao.comp variant (same ids in each).
    fn ssao_spec(inputs: &AoInputs, s: &CacaoSettings, normal_mode: i32) -> SpecConstants {
        let shape = s.quality.shape();
        SpecConstants::new()
            .i32(iface::cacao_ssao::spec::TAP_PAIRS, shape.tap_pairs as i32)
            .i32(iface::cacao_ssao::spec::DISC_PAIRS, shape.disc_pairs as i32)
            .i32(iface::cacao_ssao::spec::NORMAL_MODE, normal_mode)
            .i32(iface::cacao_ssao::spec::MIPS, shape.mips as i32)
            .i32(iface::cacao_ssao::spec::LAYER_STEP, shape.layer_step as i32)
            .bool(
                iface::cacao_ssao::spec::WORLD_NORMALS,
                inputs
                    .normals
                    .is_some_and(|n| n.space == NormalSpace::World),
            )
            .bool(
                iface::cacao_ssao::spec::ORTHOGRAPHIC,
                inputs.camera.is_orthographic(),
            )
            .i32(iface::cacao_ssao::spec::STRIDE, s.stride() as i32)
    }

    /// Base SSAO node over every computed layer.
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_ssao(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &CacaoSettings,
        layers: ImageHandle,
        ao: ImageHandle,
    ) -> Result<ImageHandle> {
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let shape = settings.quality.shape();
        let normal_mode = checked.normal_mode(settings.normal_quality);
        let module = if inputs.normals.is_some() {
            Module::CacaoSsaoNormals
        } else {
            Module::CacaoSsao
        };
        let stride = settings.stride();
        let pipe = self
            .pipelines
            .get(module, &Self::ssao_spec(inputs, settings, normal_mode))?;
        let push = Self::ssao_push(inputs, settings, w, h);
        let count = 4u32.div_ceil(shape.layer_step);
        let groups = pipe.groups_for(half(w.div_ceil(stride)), half(h.div_ceil(stride)), 1);
        // Every layer, whatever `layer_step` (see the interleave module).
        let mut p = graph.add_pass("cacao ssao", inputs.queue);
        p.sampled(iface::cacao_ssao::binding::LAYERS, layers)
            .sampled(iface::cacao_ssao::binding::DEPTH_TEX, inputs.depth);
        if let Some(n) = inputs.normals {
            p.sampled(iface::cacao_ssao::binding::NORMAL_TEX, n.image);
        }
        let ao = p.storage_range(iface::cacao_ssao::binding::AO_OUT, ao, Subresources::ALL);
        p.dispatch(&pipe, &push, [groups[0], groups[1], count]);
        Ok(ao)
    }

    /// Adaptive node: writes the refined occlusion into `out`.
    #[allow(clippy::too_many_arguments)]
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_adaptive(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &CacaoSettings,
        layers: ImageHandle,
        base: ImageHandle,
        importance: (ImageHandle, crate::graph::BufferHandle),
        out: ImageHandle,
        taps: Option<ImageHandle>,
    ) -> Result<(ImageHandle, Option<ImageHandle>)> {
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let shape = settings.quality.shape();
        let normal_mode = checked.normal_mode(settings.normal_quality);
        let module = match (inputs.normals.is_some(), taps.is_some()) {
            (false, false) => Module::CacaoAdaptive,
            (true, false) => Module::CacaoAdaptiveNormals,
            (false, true) => Module::CacaoAdaptiveDebug,
            (true, true) => {
                return Err(Error::InvalidInput {
                    what: "CACAO debug taps",
                    problem: "the taps view is available with normals rebuilt from depth only"
                        .into(),
                })
            }
        };
        let stride = settings.stride();
        let pipe = self
            .pipelines
            .get(module, &Self::ssao_spec(inputs, settings, normal_mode))?;
        let push = Self::ssao_push(inputs, settings, w, h);
        let (imp, counter) = importance;
        let count = 4u32.div_ceil(shape.layer_step);
        let groups = pipe.groups_for(half(w.div_ceil(stride)), half(h.div_ceil(stride)), 1);
        // The three variants share cacao_adaptive's slots; the optional ones
        // come from the variants that have them. Every layer, whatever
        // `layer_step` (see the interleave module).
        let mut p = graph.add_pass("cacao adaptive", inputs.queue);
        p.sampled(iface::cacao_ssao::binding::LAYERS, layers)
            .sampled(iface::cacao_ssao::binding::BASE_AO, base)
            .sampled(iface::cacao_ssao::binding::DEPTH_TEX, inputs.depth)
            .sampled(iface::cacao_ssao::binding::IMPORTANCE_TEX, imp)
            .storage_buffer_read(iface::cacao_ssao::binding::LOAD_COUNTER, counter);
        if let Some(n) = inputs.normals {
            p.sampled(iface::cacao_ssao::binding::NORMAL_TEX, n.image);
        }
        let out = p.storage_range(iface::cacao_ssao::binding::AO_OUT, out, Subresources::ALL);
        let taps = taps
            .map(|t| p.storage_range(iface::cacao_ssao::binding::TAPS_OUT, t, Subresources::ALL));
        p.dispatch(&pipe, &push, [groups[0], groups[1], count]);
        Ok((out, taps))
    }

    /// One edge-aware blur pass (number `index`) over every layer
    /// `settings`' preset computes.
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_blur(
        &self,
        graph: &mut FrameGraph<'_>,
        settings: &CacaoSettings,
        (src, dst): (ImageHandle, ImageHandle),
        queue: QueueClass,
        index: u32,
    ) -> Result<ImageHandle> {
        let d = graph.input_desc(src, "AO layers")?;
        let (sharpness, layer_step) = (settings.sharpness, settings.quality.shape().layer_step);
        let pipe = self.pipelines.get(
            Module::CacaoBlur,
            &SpecConstants::new().i32(iface::cacao_blur::spec::LAYER_STEP, layer_step as i32),
        )?;
        let push = iface::cacao_blur::Push { sharpness };
        let count = 4u32.div_ceil(layer_step);
        let groups = pipe.groups_for(d.extent.width, d.extent.height, 1);
        // Every layer, whatever `layer_step` (see the interleave module).
        let mut p = graph.add_pass(&format!("cacao blur {}", index + 1), queue);
        p.sampled(iface::cacao_blur::binding::SRC, src);
        let dst = p.storage_range(iface::cacao_blur::binding::DST, dst, Subresources::ALL);
        p.dispatch(&pipe, &push, [groups[0], groups[1], count]);
        Ok(dst)
    }

    /// Apply node: re-interleave the layers every `layer_step`-th of which
    /// is computed into `output`, whose size it takes.
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_apply(
        &self,
        graph: &mut FrameGraph<'_>,
        (ao, output): (ImageHandle, ImageHandle),
        module: Module,
        layer_step: u32,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let full = graph.input_desc(output, "output")?.extent;
        // Every output variant of cacao_apply.comp has cacao_apply_r8's
        // interface.
        let pipe = self.pipelines.get(
            module,
            &SpecConstants::new().i32(iface::cacao_apply::spec::LAYER_STEP, layer_step as i32),
        )?;
        // Every layer, whatever `layer_step` (see the interleave module).
        let mut p = graph.add_pass("cacao apply", queue);
        p.sampled(iface::cacao_apply::binding::AO, ao);
        let out = p.storage(iface::cacao_apply::binding::DST, output);
        p.dispatch(&pipe, &[], pipe.groups_for(full.width, full.height, 1));
        Ok(out)
    }

    /// Upsample node of the half-resolution mode: bilateral 5×5 from the
    /// half-resolution visibility to the full-resolution output.
    pub(crate) fn add_upsample(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        (half_vis, layers): (ImageHandle, ImageHandle),
        module: Module,
    ) -> Result<ImageHandle> {
        let full = graph.input_desc(inputs.output, "output")?.extent;
        let pipe = self.pipelines.get(module, &SpecConstants::new())?;
        let cam = inputs.camera;
        // Every output variant of cacao_upsample.comp has
        // cacao_upsample_r8's interface.
        let push = iface::cacao_upsample::Push {
            camera_zw: cam.shader_coefficients()[2],
            sky_depth: cam.sky_depth(),
            forward: cam.forward_sign(),
        };
        let mut p = graph.add_pass("cacao upsample", inputs.queue);
        p.sampled(iface::cacao_upsample::binding::HALF_VIS, half_vis)
            .sampled_range(
                iface::cacao_upsample::binding::LAYERS,
                layers,
                Subresources::mip(0),
            )
            .sampled(iface::cacao_upsample::binding::DEPTH_TEX, inputs.depth);
        let out = p.storage(iface::cacao_upsample::binding::DST, inputs.output);
        p.dispatch(&pipe, &push, pipe.groups_for(full.width, full.height, 1));
        Ok(out)
    }
}
