//! CACAO's importance map: where the base AO varies, how much more work a
//! pixel deserves, and a load counter that scales it to a budget. CACAO's
//! adaptive pass and adaptive GTAO share it.

use crate::error::Result;
use crate::exec::{PipelineSet, SpecConstants};
use crate::gpu::Gpu;
use crate::graph::{Access, BufferDesc, FrameGraph, ImageDesc, ImageHandle, QueueClass};
use crate::shader::interface as iface;
use crate::shader::Module;
use ash::vk;

/// The importance-map passes and their pipelines.
#[derive(Debug)]
pub struct ImportanceMap {
    pipelines: PipelineSet,
}

impl ImportanceMap {
    /// Prepares the pipeline set (pipelines are built on first use).
    pub fn new(gpu: &Gpu) -> Result<Self> {
        Ok(Self {
            pipelines: PipelineSet::new(gpu),
        })
    }

    /// Importance map node and its two blurs; returns (importance, load counter).
    #[cfg_attr(feature = "harness", visibility::make(pub))]
    pub(crate) fn add_importance(
        &self,
        graph: &mut FrameGraph<'_>,
        ao: ImageHandle,
        layer_step: u32,
        full: (u32, u32),
        queue: QueueClass,
    ) -> Result<(ImageHandle, crate::graph::BufferHandle)> {
        self.add_importance_sized(
            graph,
            ao,
            layer_step,
            (full.0.div_ceil(8), full.1.div_ceil(8)),
            queue,
        )
    }

    /// The importance nodes for a map of `(iw, ih)` texels, each covering
    /// 4×4 texels of every computed layer of `ao` (a one-layer image works:
    /// GTAO's adaptive preset uses 4×4 pixel blocks of its base pass).
    pub(crate) fn add_importance_sized(
        &self,
        graph: &mut FrameGraph<'_>,
        ao: ImageHandle,
        layer_step: u32,
        (iw, ih): (u32, u32),
        queue: QueueClass,
    ) -> Result<(ImageHandle, crate::graph::BufferHandle)> {
        let map = self.pipelines.get(
            Module::CacaoImportance,
            &SpecConstants::new().i32(iface::cacao_importance::spec::LAYER_STEP, layer_step as i32),
        )?;
        let blur_a = self
            .pipelines
            .get(Module::CacaoImportanceA, &SpecConstants::new())?;
        let blur_b = self
            .pipelines
            .get(Module::CacaoImportanceB, &SpecConstants::new())?;
        let imp = graph.create_image(
            "cacao importance",
            ImageDesc::new_2d(iw, ih, vk::Format::R8_UNORM),
        );
        let imp_a = graph.create_image(
            "cacao importance a",
            ImageDesc::new_2d(iw, ih, vk::Format::R8_UNORM),
        );
        let counter = graph.create_buffer("cacao load counter", BufferDesc { size: 4 });

        let mut p = graph.add_pass("cacao importance map", queue);
        // Every layer of `ao` (see the interleave module).
        p.sampled(iface::cacao_importance::binding::AO, ao);
        let imp = p.storage(iface::cacao_importance::binding::IMPORTANCE_OUT, imp);
        p.dispatch(&map, &[], map.groups_for(iw, ih, 1));

        let mut p = graph.add_pass("cacao importance blur a", queue);
        p.sampled(iface::cacao_importance_blur::binding::SRC, imp);
        let imp_a = p.storage(iface::cacao_importance_blur::binding::DST, imp_a);
        p.dispatch(&blur_a, &[], blur_a.groups_for(iw, ih, 1));

        let mut p = graph.add_pass("cacao load counter reset", queue);
        let counter = p.write_buffer(counter, Access::TransferDst);
        p.record(move |ctx| {
            let b = ctx.buffer(counter)?;
            unsafe {
                ctx.device()
                    .cmd_fill_buffer(ctx.command_buffer(), b, 0, 4, 0)
            };
            Ok(())
        });

        let mut p = graph.add_pass("cacao importance blur b", queue);
        p.sampled(iface::cacao_importance_blur::binding::SRC, imp_a);
        let imp_b = p.storage(iface::cacao_importance_blur::binding::DST, imp);
        let counter =
            p.storage_buffer(iface::cacao_importance_blur::binding::LOAD_COUNTER, counter);
        p.dispatch(&blur_b, &[], blur_b.groups_for(iw, ih, 1));
        Ok((imp_b, counter))
    }
}
