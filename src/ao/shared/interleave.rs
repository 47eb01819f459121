//! De-interleaving: hardware depth split into four quarter-size layers (one
//! per 2×2 pixel phase) so each layer's taps hit the cache, and the inverse
//! that writes layered AO back to full resolution. CACAO and de-interleaved
//! HBAO share it.
//!
//! Layered passes declare every layer, even when the lowest preset computes
//! only layers 0 and 3: the descriptor's view spans all four, and Vulkan
//! requires the whole view to be in the declared layout. Layers 1 and 2
//! keep their contents (only their layout changes).

use crate::ao::camera::linearize_push;
use crate::ao::inputs::AoInputs;
use crate::error::Result;
use crate::exec::{PipelineSet, SpecConstants};
use crate::gpu::Gpu;
use crate::graph::{FrameGraph, ImageHandle, QueueClass, Subresources};
use crate::shader::interface as iface;
use crate::shader::Module;

/// Half of `v`, rounded up: a layer's size.
pub(crate) fn half(v: u32) -> u32 {
    v.div_ceil(2)
}

/// The de-interleave and re-interleave passes and their pipelines.
#[derive(Debug)]
pub struct Deinterleave {
    pipelines: PipelineSet,
}

impl Deinterleave {
    /// Prepares the pipeline set (pipelines are built on first use).
    pub fn new(gpu: &Gpu) -> Result<Self> {
        Ok(Self {
            pipelines: PipelineSet::new(gpu),
        })
    }

    /// De-interleave node: hardware depth into `layers` (R16F, 4 layers,
    /// half size). `layer_step` 3 writes only layers 0 and 3.
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_prepare(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        layers: ImageHandle,
        layer_step: u32,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        self.add_prepare_strided(graph, inputs, layers, layer_step, 1, queue)
    }

    /// De-interleave of every `stride`-th pixel (2: the half-resolution mode).
    pub(crate) fn add_prepare_strided(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        layers: ImageHandle,
        layer_step: u32,
        stride: u32,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let d = graph.input_desc(inputs.depth, "depth image")?;
        let (w, h) = (d.extent.width, d.extent.height);
        let pipe = self
            .pipelines
            .get(Module::CacaoPrepare, &SpecConstants::new())?;
        let push = linearize_push!(iface::cacao_prepare::Push, &inputs.camera, (w, h), {
            layer_step: layer_step as i32,
            stride: stride as i32,
        });
        let count = 4u32.div_ceil(layer_step);
        let groups = pipe.groups_for(half(w.div_ceil(stride)), half(h.div_ceil(stride)), 1);
        let mut p = graph.add_pass("cacao prepare depth", queue);
        p.sampled(iface::cacao_prepare::binding::DEPTH_IN, inputs.depth);
        // Every layer's mip 0, even when `layer_step` 3 writes only layers
        // 0 and 3 (see the module's documentation).
        let layers = p.storage_range(
            iface::cacao_prepare::binding::LAYERS_OUT,
            layers,
            Subresources::mip(0),
        );
        p.dispatch(&pipe, &push, [groups[0], groups[1], count]);
        Ok(layers)
    }

    /// Re-interleaves a layered R16F image into `output` (R16F, full size)
    /// without filtering: the exact inverse of the de-interleave.
    #[cfg(feature = "harness")]
    pub fn add_interleave(
        &self,
        graph: &mut FrameGraph<'_>,
        layers: ImageHandle,
        output: ImageHandle,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        self.add_interleave_module(graph, layers, output, Module::CacaoInterleave, queue)
    }

    /// Re-interleave with `module`: `cacao_interleave` (R16F) or
    /// `cacao_interleave_r8` (R8 layers, e.g. HBAO's cache-aware variant).
    pub(crate) fn add_interleave_module(
        &self,
        graph: &mut FrameGraph<'_>,
        layers: ImageHandle,
        output: ImageHandle,
        module: Module,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let d = graph.input_desc(output, "output")?;
        let pipe = self.pipelines.get(module, &SpecConstants::new())?;
        // Both variants of cacao_interleave.comp have the same slots.
        let mut p = graph.add_pass("cacao interleave", queue);
        p.sampled_range(
            iface::cacao_interleave::binding::LAYERS_IN,
            layers,
            Subresources::mip(0),
        );
        let out = p.storage(iface::cacao_interleave::binding::FULL_OUT, output);
        p.dispatch(
            &pipe,
            &[],
            pipe.groups_for(d.extent.width, d.extent.height, 1),
        );
        Ok(out)
    }
}
