//! Half-resolution evaluation, as HDRP ships its AO by default and URP's
//! "Downsample" offers it: the input depth point-sampled to half size, any
//! technique's whole chain run there, and a depth-aware upsample to the
//! caller's output. The engine's normal buffer is full resolution, so the
//! chain rebuilds normals from the half-resolution depth (as GTAO's
//! adaptive mode does from full-resolution depth).
//!
//! CACAO keeps its own half-resolution path: it works in de-interleaved
//! layers already, and its upsample reads their view distances.

use crate::ao::inputs::AoInputs;
use crate::error::Result;
use crate::exec::{PipelineSet, SpecConstants};
use crate::gpu::Gpu;
use crate::graph::{FrameGraph, ImageDesc, ImageHandle};
use crate::shader::interface as iface;
use crate::shader::Module;
use ash::vk;

/// The two passes around a half-resolution chain and their pipelines.
#[derive(Debug)]
pub struct HalfResolution {
    pipelines: PipelineSet,
}

impl HalfResolution {
    /// Pipelines are built on first use.
    pub fn new(gpu: &Gpu) -> Self {
        Self {
            pipelines: PipelineSet::new(gpu),
        }
    }

    /// Runs `chain` on half-size inputs (half-resolution depth, the same
    /// normals, an R8 visibility image as output) and upsamples what it
    /// wrote to `inputs.output`; returns the output's new version.
    pub(crate) fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        chain: impl FnOnce(&mut FrameGraph<'_>, &AoInputs) -> Result<ImageHandle>,
    ) -> Result<ImageHandle> {
        // add_depth checks the inputs; the chain's output takes its size.
        let half_depth = self.add_depth(graph, inputs)?;
        let half = graph
            .input_desc(half_depth, "half-resolution depth")?
            .extent;
        let half_vis = graph.create_image(
            "half-resolution ao",
            ImageDesc::new_2d(half.width, half.height, vk::Format::R8_UNORM),
        );
        let half_inputs = AoInputs {
            depth: half_depth,
            output: half_vis,
            ..*inputs
        };
        let half_vis = chain(graph, &half_inputs)?;
        self.add_upsample(graph, inputs, half_vis, half_depth)
    }

    /// The input depth point-sampled to half size (R32F hardware depth).
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_depth(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
    ) -> Result<ImageHandle> {
        let checked = inputs.check(graph)?;
        let (hw, hh) = (checked.width.div_ceil(2), checked.height.div_ceil(2));
        let pipe = self
            .pipelines
            .get(Module::HalfDepth, &SpecConstants::new())?;
        let half_depth = graph.create_image(
            "half-resolution depth",
            ImageDesc::new_2d(hw, hh, vk::Format::R32_SFLOAT),
        );
        let mut p = graph.add_pass("half-resolution depth", inputs.queue);
        p.sampled(iface::half_depth::binding::DEPTH_TEX, inputs.depth);
        let half_depth = p.storage(iface::half_depth::binding::DST, half_depth);
        p.dispatch(&pipe, &[], pipe.groups_for(hw, hh, 1));
        Ok(half_depth)
    }

    /// The depth-aware upsample of `half_vis` (visibility at the texels
    /// whose depth `half_depth` holds) to `inputs.output`.
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_upsample(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        half_vis: ImageHandle,
        half_depth: ImageHandle,
    ) -> Result<ImageHandle> {
        let checked = inputs.check(graph)?;
        let module = crate::ao::output_variant(Module::UpsampleR8, checked.output_format)?;
        let pipe = self.pipelines.get(module, &SpecConstants::new())?;
        let cam = inputs.camera;
        // Every output variant of upsample.comp has upsample_r8's interface.
        let push = iface::upsample::Push {
            camera_zw: cam.shader_coefficients()[2],
            sky_depth: cam.sky_depth(),
            forward: cam.forward_sign(),
        };
        let mut p = graph.add_pass("upsample", inputs.queue);
        p.sampled(iface::upsample::binding::HALF_VIS, half_vis)
            .sampled(iface::upsample::binding::HALF_DEPTH, half_depth)
            .sampled(iface::upsample::binding::DEPTH_TEX, inputs.depth);
        let out = p.storage(iface::upsample::binding::DST, inputs.output);
        p.dispatch(
            &pipe,
            &push,
            pipe.groups_for(checked.width, checked.height, 1),
        );
        Ok(out)
    }
}
