//! HBAO (Bavoil & Sainz 2008) with its cross-bilateral blur.

mod settings;

pub use settings::{HbaoQuality, HbaoSettings};

use crate::ao::camera::camera_push;
use crate::ao::inputs::{AoInputs, CheckedInputs, NormalSpace};
use crate::ao::shared::{Deinterleave, HalfResolution};
use crate::error::Result;
use crate::exec::{ComputePipeline, PipelineSet, SpecConstants};
use crate::gpu::Gpu;
use crate::graph::{FrameGraph, ImageDesc, ImageHandle, Subresources};
use crate::shader::interface as iface;
use crate::shader::interface::OutputFormat;
use crate::shader::Module;
use ash::vk;
use std::sync::Arc;

/// The HBAO nodes and their pipelines.
#[derive(Debug)]
pub struct Hbao {
    pipelines: PipelineSet,
    deinterleave: Deinterleave,
    half: HalfResolution,
}

/// What the horizon pass writes: occlusion and the pixel's view distance,
/// so that the blur reads every tap's distance ready-made instead of a
/// depth texel and a division (half of the blur's time on lavapipe).
pub const HBAO_RAW_FORMAT: vk::Format = vk::Format::R16G16_SFLOAT;

/// What the blur starts from.
enum Raw {
    /// [`HBAO_RAW_FORMAT`] texels of the full-resolution horizon pass.
    WithDistance(ImageHandle),
    /// R8 occlusion (the layered pass's, re-interleaved) and the
    /// de-interleaved view distances it was computed from.
    Layered {
        occlusion: ImageHandle,
        layers: ImageHandle,
    },
}

impl Hbao {
    /// Pipelines are built on first use.
    pub fn new(gpu: &Gpu) -> Result<Self> {
        Ok(Self {
            pipelines: PipelineSet::new(gpu),
            deinterleave: Deinterleave::new(gpu)?,
            half: HalfResolution::new(gpu),
        })
    }

    /// HBAO and its blur, de-interleaved when `s.deinterleaved` asks;
    /// returns the output's new version.
    pub fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        s: &HbaoSettings,
    ) -> Result<ImageHandle> {
        s.validate()?;
        if s.half_resolution {
            let full = HbaoSettings {
                half_resolution: false,
                ..*s
            };
            return self.half.add(graph, inputs, |g, i| self.add(g, i, &full));
        }
        let checked = inputs.check(graph)?;
        if s.deinterleaved {
            return self.add_deinterleaved(graph, inputs, s, checked);
        }
        let (w, h) = (checked.width, checked.height);
        let raw = graph.create_image("hbao ao", ImageDesc::new_2d(w, h, HBAO_RAW_FORMAT));
        let raw = self.add_main(graph, inputs, s, raw)?;
        self.add_blur(
            graph,
            inputs,
            s,
            Raw::WithDistance(raw),
            checked.output_format,
            (w, h),
        )
    }

    /// The cache-aware variant (what `deinterleaved` selects): the shared
    /// de-interleave node, HBAO inside each half-resolution layer, the
    /// re-interleave, then the same blur.
    fn add_deinterleaved(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        s: &HbaoSettings,
        checked: CheckedInputs,
    ) -> Result<ImageHandle> {
        let (w, h) = (checked.width, checked.height);
        let (lw, lh) = (w.div_ceil(2), h.div_ceil(2));
        let layers = graph.create_image(
            "hbao layers",
            ImageDesc::new_2d(lw, lh, vk::Format::R16_SFLOAT).with_layers(4),
        );
        let layers = self
            .deinterleave
            .add_prepare(graph, inputs, layers, 1, inputs.queue)?;
        let ao_layers = graph.create_image(
            "hbao ao layers",
            ImageDesc::new_2d(lw, lh, vk::Format::R8_UNORM).with_layers(4),
        );
        let (pipe, push) = self.horizon(inputs, &checked, s, true)?;
        let mut p = graph.add_pass("hbao layered", inputs.queue);
        p.sampled(iface::hbao::binding::LAYERS, layers)
            .sampled(iface::hbao::binding::DEPTH_TEX, inputs.depth);
        if let Some(n) = inputs.normals {
            p.sampled(iface::hbao::binding::NORMAL_TEX, n.image);
        }
        let ao_layers = p.storage_range(iface::hbao::binding::AO_OUT, ao_layers, Subresources::ALL);
        let g = pipe.groups_for(lw, lh, 1);
        p.dispatch(&pipe, &push, [g[0], g[1], 4]);
        let raw = graph.create_image("hbao ao", ImageDesc::new_2d(w, h, vk::Format::R8_UNORM));
        let raw = self.deinterleave.add_interleave_module(
            graph,
            ao_layers,
            raw,
            Module::CacaoInterleaveR8,
            inputs.queue,
        )?;
        let raw = Raw::Layered {
            occlusion: raw,
            layers,
        };
        self.add_blur(graph, inputs, s, raw, checked.output_format, (w, h))
    }

    /// The cross-bilateral blur from `raw` to the output: along x into R8
    /// occlusion, then along y into the output, every tap's view distance
    /// read ready-made (from `raw` itself or from the de-interleaved layers).
    fn add_blur(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        s: &HbaoSettings,
        raw: Raw,
        output: OutputFormat,
        (w, h): (u32, u32),
    ) -> Result<ImageHandle> {
        // Every variant of hbao_blur.comp has hbao_blur's push block.
        let push = iface::hbao_blur::Push {
            sharpness: s.blur_sharpness,
        };
        let blur_pass = |g: &mut FrameGraph<'_>,
                         name: &str,
                         module: Module,
                         axis: i32,
                         src: ImageHandle,
                         distance: Option<(u32, ImageHandle)>,
                         dst: ImageHandle|
         -> Result<ImageHandle> {
            let pipe = self.pipelines.get(
                module,
                &SpecConstants::new().i32(iface::hbao_blur::spec::AXIS, axis),
            )?;
            let mut p = g.add_pass(name, inputs.queue);
            p.sampled(iface::hbao_blur::binding::AO_IN, src);
            if let Some((slot, image)) = distance {
                p.sampled(slot, image);
            }
            let out = p.storage(iface::hbao_blur::binding::DST, dst);
            p.dispatch(&pipe, &push, pipe.groups_for(w, h, 1));
            Ok(out)
        };
        let tmp = graph.create_image("hbao blur x", ImageDesc::new_2d(w, h, vk::Format::R8_UNORM));
        // The x blur's module and distances (none: they are in its input),
        // and the y blur's module and distances.
        let (first, src, x_distance, last, y_distance) = match raw {
            Raw::WithDistance(raw) => (
                Module::HbaoBlur,
                raw,
                None,
                crate::ao::output_variant(Module::HbaoBlurR8, output)?,
                (iface::hbao_blur::binding::DISTANCE_IN, raw),
            ),
            Raw::Layered { occlusion, layers } => {
                let distance = (iface::hbao_blur::binding::DISTANCE_IN, layers);
                let last = crate::ao::output_variant(Module::HbaoBlurLayers, output)?;
                (
                    Module::HbaoBlurLayers,
                    occlusion,
                    Some(distance),
                    last,
                    distance,
                )
            }
        };
        let tmp = blur_pass(graph, "hbao blur x", first, 0, src, x_distance, tmp)?;
        blur_pass(
            graph,
            "hbao blur y",
            last,
            1,
            tmp,
            Some(y_distance),
            inputs.output,
        )
    }

    /// Specialization of every hbao.comp variant (same ids in each).
    fn spec(inputs: &AoInputs, s: &HbaoSettings, normal_mode: i32) -> SpecConstants {
        SpecConstants::new()
            .i32(iface::hbao::spec::DIRECTIONS, s.directions as i32)
            .i32(iface::hbao::spec::STEPS, s.steps as i32)
            .i32(iface::hbao::spec::NORMAL_MODE, normal_mode)
            .bool(
                iface::hbao::spec::WORLD_NORMALS,
                inputs
                    .normals
                    .is_some_and(|n| n.space == NormalSpace::World),
            )
            .bool(
                iface::hbao::spec::ORTHOGRAPHIC,
                inputs.camera.is_orthographic(),
            )
    }

    /// The horizon pass's pipeline (the de-interleaved variant when
    /// `layered`) and push constants.
    fn horizon(
        &self,
        inputs: &AoInputs,
        checked: &CheckedInputs,
        s: &HbaoSettings,
        layered: bool,
    ) -> Result<(Arc<ComputePipeline>, iface::hbao::Push)> {
        let module = match (layered, inputs.normals.is_some()) {
            (false, false) => Module::Hbao,
            (false, true) => Module::HbaoNormals,
            (true, false) => Module::HbaoLayered,
            (true, true) => Module::HbaoLayeredNormals,
        };
        let normal_mode = checked.normal_mode(s.normal_quality);
        let pipe = self
            .pipelines
            .get(module, &Self::spec(inputs, s, normal_mode))?;
        Ok((pipe, Self::push(inputs, s, checked.width, checked.height)))
    }

    /// Push constants of every hbao.comp variant (same layout in each).
    fn push(inputs: &AoInputs, s: &HbaoSettings, w: u32, h: u32) -> iface::hbao::Push {
        camera_push!(iface::hbao::Push, &inputs.camera, {
            inv_width: 1.0 / w as f32,
            inv_height: 1.0 / h as f32,
            radius: s.radius,
            angle_bias: s.angle_bias,
            strength: s.strength,
        })
    }

    /// The horizon pass: occlusion and view distance into `out`
    /// ([`HBAO_RAW_FORMAT`]: red occlusion, green the pixel's view distance,
    /// infinite for sky), what the blur reads.
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_main(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        s: &HbaoSettings,
        out: ImageHandle,
    ) -> Result<ImageHandle> {
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let (pipe, push) = self.horizon(inputs, &checked, s, false)?;
        let mut p = graph.add_pass("hbao", inputs.queue);
        p.sampled(iface::hbao::binding::DEPTH_TEX, inputs.depth);
        if let Some(n) = inputs.normals {
            p.sampled(iface::hbao::binding::NORMAL_TEX, n.image);
        }
        let out = p.storage(iface::hbao::binding::AO_OUT, out);
        p.dispatch(&pipe, &push, pipe.groups_for(w, h, 1));
        Ok(out)
    }
}
