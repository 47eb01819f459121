//! CACAO's importance map: where the base AO varies, how much more work a
//! pixel deserves, and a load counter that scales it to a budget. CACAO's
//! adaptive pass and adaptive GTAO share it.

use super::interleave::read_layers;
use crate::exec::{PipelineSet, SpecConstants};
use crate::graph::{
    Access, Binding, BufferDesc, FrameGraph, ImageDesc, ImageHandle, QueueClass, Subresources,
};
use crate::shader::Module;
use crate::{Gpu, Result};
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
    pub fn add_importance(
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
    pub fn add_importance_sized(
        &self,
        graph: &mut FrameGraph<'_>,
        ao: ImageHandle,
        layer_step: u32,
        (iw, ih): (u32, u32),
        queue: QueueClass,
    ) -> Result<(ImageHandle, crate::graph::BufferHandle)> {
        let map = self.pipelines.get(
            Module::CacaoImportance,
            &SpecConstants::new().i32(0, layer_step as i32),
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
        read_layers(
            &mut p,
            ao,
            layer_step,
            Subresources::ALL,
            Access::ComputeSampledRead,
        );
        let imp = p.write(imp, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &map,
                &[Binding::sampled(0, ao), Binding::storage(1, imp)],
                &[],
                map.groups_for(iw, ih, 1),
            )
        });

        let mut p = graph.add_pass("cacao importance blur a", queue);
        p.read(imp, Access::ComputeSampledRead);
        let imp_a = p.write(imp_a, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &blur_a,
                &[Binding::sampled(0, imp), Binding::storage(1, imp_a)],
                &[],
                blur_a.groups_for(iw, ih, 1),
            )
        });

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
        p.read(imp_a, Access::ComputeSampledRead);
        let imp_b = p.write(imp, Access::ComputeStorageWrite);
        let counter = p.write_buffer(counter, Access::ComputeStorageReadWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &blur_b,
                &[
                    Binding::sampled(0, imp_a),
                    Binding::storage(1, imp_b),
                    Binding::StorageBuffer {
                        binding: 2,
                        buffer: counter,
                    },
                ],
                &[],
                blur_b.groups_for(iw, ih, 1),
            )
        });
        Ok((imp_b, counter))
    }
}
