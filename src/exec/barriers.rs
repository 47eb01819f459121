//! A plan's barriers as one `vkCmdPipelineBarrier2`.

use super::pool::Physical;
use crate::base::format_aspect;
use crate::gpu::Gpu;
use crate::graph::{Barrier, BarrierTarget};
use ash::vk;

pub(super) fn record_barriers(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    barriers: &[Barrier],
    physical: &[Option<Physical>],
) {
    if barriers.is_empty() {
        return;
    }
    let mut images = Vec::new();
    let mut buffers = Vec::new();
    for b in barriers {
        match (
            b.target,
            physical.get(b.resource as usize).copied().flatten(),
        ) {
            (
                BarrierTarget::Image {
                    range,
                    old_layout,
                    new_layout,
                },
                Some(Physical::Image { image, desc }),
            ) => images.push(
                vk::ImageMemoryBarrier2::default()
                    .src_stage_mask(b.src_stage)
                    .src_access_mask(b.src_access)
                    .dst_stage_mask(b.dst_stage)
                    .dst_access_mask(b.dst_access)
                    .old_layout(old_layout)
                    .new_layout(new_layout)
                    .src_queue_family_index(b.src_family)
                    .dst_queue_family_index(b.dst_family)
                    .image(image)
                    .subresource_range(vk::ImageSubresourceRange {
                        aspect_mask: format_aspect(desc.format),
                        base_mip_level: range.base_mip,
                        level_count: range.mip_count,
                        base_array_layer: range.base_layer,
                        layer_count: range.layer_count,
                    }),
            ),
            (BarrierTarget::Buffer, Some(Physical::Buffer { buffer, .. })) => buffers.push(
                vk::BufferMemoryBarrier2::default()
                    .src_stage_mask(b.src_stage)
                    .src_access_mask(b.src_access)
                    .dst_stage_mask(b.dst_stage)
                    .dst_access_mask(b.dst_access)
                    .src_queue_family_index(b.src_family)
                    .dst_queue_family_index(b.dst_family)
                    .buffer(buffer)
                    .offset(0)
                    .size(vk::WHOLE_SIZE),
            ),
            _ => {}
        }
    }
    let dep = vk::DependencyInfo::default()
        .image_memory_barriers(&images)
        .buffer_memory_barriers(&buffers);
    unsafe { gpu.cmd_pipeline_barrier2(cmd, &dep) };
}
