//! Per-frame objects and the waits that make reusing them safe.

use super::{vkr, GraphExecutor};
use crate::error::{Error, Result};
use crate::exec::stats::FrameStats;
use ash::vk;
use std::any::Any;
use std::collections::HashMap;
use std::sync::Arc;

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub(super) struct ViewKey {
    pub(super) image: vk::Image,
    pub(super) view_type: vk::ImageViewType,
    pub(super) aspect: vk::ImageAspectFlags,
    pub(super) range: (u32, u32, u32, u32),
}

/// How long vkao waits for an engine to signal a frame it recorded before
/// it reports the frame as never submitted (a real frame takes far less).
const ENGINE_SIGNAL_TIMEOUT_NS: u64 = 20_000_000_000;

/// Per-frame objects reused every frames-in-flight frames.
pub(super) struct Slot {
    pub(super) command_pools: Vec<vk::CommandPool>,
    pub(super) command_buffers: Vec<Vec<vk::CommandBuffer>>,
    pub(super) used_buffers: Vec<usize>,
    pub(super) descriptor_pools: Vec<vk::DescriptorPool>,
    pub(super) descriptor_pool_in_use: usize,
    pub(super) query_pool: vk::QueryPool,
    pub(super) query_capacity: u32,
    /// (lane, timeline value) that marks this slot's frame as done.
    pub(super) done: Option<(usize, u64)>,
    /// Whether the engine, not vkao, submits (and signals) this frame.
    pub(super) engine_submits: bool,
    /// The frame that used the slot last.
    pub(super) frame_number: u64,
    /// The secondary command buffer `record` records into, allocated on
    /// first use and reset with the graphics lane's pool.
    pub(super) secondary: vk::CommandBuffer,
    pub(super) keep_alive: Vec<Arc<dyn Any + Send + Sync>>,
    pub(super) views: HashMap<ViewKey, vk::ImageView>,
    pub(super) pending: Option<FrameStats>,
    pub(super) timestamps_valid: Vec<bool>,
}

impl GraphExecutor {
    /// Waits, boundedly, for a frame the engine submits: a frame it never
    /// submits must come back as an error naming the fix, not a hang.
    pub(super) fn wait_engine_frame(&self, lane: usize, value: u64, frame: u64) -> Result<()> {
        match self.wait_value(lane, value, ENGINE_SIGNAL_TIMEOUT_NS) {
            Err(Error::Vulkan {
                result: vk::Result::TIMEOUT,
                ..
            }) => Err(Error::InvalidInput {
                what: "recorded frame",
                problem: format!(
                    "frame {frame} (recorded {} frames ago) was not signalled within {} s: it was not submitted, or it is still running; submit the command buffer it was recorded into with RecordedFrame::signal among its signal semaphores, or give it up with GraphExecutor::abandon",
                    self.frame.saturating_sub(frame + 1),
                    ENGINE_SIGNAL_TIMEOUT_NS / 1_000_000_000
                ),
            }),
            other => other,
        }
    }

    fn wait_value(&self, lane: usize, value: u64, timeout_ns: u64) -> Result<()> {
        let sems = [self.timelines[lane]];
        let vals = [value];
        let info = vk::SemaphoreWaitInfo::default()
            .semaphores(&sems)
            .values(&vals);
        unsafe { self.gpu.device().wait_semaphores(&info, timeout_ns) }
            .map_err(vkr("vkWaitSemaphores"))
    }

    /// Waits for the slot's previous frame, collects its timings and frees
    /// its per-frame objects.
    pub(super) fn retire_slot(&mut self, si: usize) -> Result<()> {
        if let Some((lane, value)) = self.slots[si].done {
            if self.slots[si].engine_submits {
                self.wait_engine_frame(lane, value, self.slots[si].frame_number)?;
            } else {
                self.wait_value(lane, value, u64::MAX)?;
            }
            self.slots[si].done = None;
        }
        let device = self.gpu.device().clone();
        let period = self.gpu.info().timestamp_period_ns as f64;
        let slot = &mut self.slots[si];
        if let Some(mut stats) = slot.pending.take() {
            let n = stats.passes.len() as u32 * 2;
            if n > 0 {
                let mut ticks = vec![0u64; n as usize];
                let ok = unsafe {
                    device.get_query_pool_results(
                        slot.query_pool,
                        0,
                        &mut ticks,
                        vk::QueryResultFlags::TYPE_64,
                    )
                }
                .is_ok();
                for (i, p) in stats.passes.iter_mut().enumerate() {
                    let valid = ok && slot.timestamps_valid.get(i).copied().unwrap_or(false);
                    p.gpu_ms = valid.then(|| {
                        ticks[2 * i + 1].saturating_sub(ticks[2 * i]) as f64 * period / 1e6
                    });
                }
            }
            self.latest = Some(stats);
        }
        for (lane, pool) in slot.command_pools.iter().enumerate() {
            unsafe { device.reset_command_pool(*pool, vk::CommandPoolResetFlags::empty()) }
                .map_err(vkr("vkResetCommandPool"))?;
            slot.used_buffers[lane] = 0;
        }
        for &p in &slot.descriptor_pools {
            unsafe { device.reset_descriptor_pool(p, vk::DescriptorPoolResetFlags::empty()) }
                .map_err(vkr("vkResetDescriptorPool"))?;
        }
        slot.descriptor_pool_in_use = 0;
        for (_, v) in slot.views.drain() {
            unsafe { device.destroy_image_view(v, None) };
        }
        slot.keep_alive.clear();
        Ok(())
    }

    pub(super) fn command_buffer(&mut self, si: usize, lane: usize) -> Result<vk::CommandBuffer> {
        let slot = &mut self.slots[si];
        let used = slot.used_buffers[lane];
        if used == slot.command_buffers[lane].len() {
            let info = vk::CommandBufferAllocateInfo::default()
                .command_pool(slot.command_pools[lane])
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            let cb = unsafe { self.gpu.device().allocate_command_buffers(&info) }
                .map_err(vkr("vkAllocateCommandBuffers"))?[0];

            slot.command_buffers[lane].push(cb);
        }
        slot.used_buffers[lane] += 1;
        Ok(slot.command_buffers[lane][used])
    }

    /// The slot's secondary command buffer for `record`: the plan goes
    /// there first, so a failure leaves the engine's buffer untouched.
    pub(super) fn secondary_command_buffer(&mut self, si: usize) -> Result<vk::CommandBuffer> {
        let slot = &mut self.slots[si];
        if slot.secondary == vk::CommandBuffer::null() {
            let info = vk::CommandBufferAllocateInfo::default()
                .command_pool(slot.command_pools[0])
                .level(vk::CommandBufferLevel::SECONDARY)
                .command_buffer_count(1);
            slot.secondary = unsafe { self.gpu.device().allocate_command_buffers(&info) }
                .map_err(vkr("vkAllocateCommandBuffers"))?[0];
        }
        Ok(slot.secondary)
    }

    pub(super) fn ensure_queries(&mut self, si: usize, count: u32) -> Result<()> {
        let slot = &mut self.slots[si];
        if slot.query_capacity >= count {
            return Ok(());
        }
        let device = self.gpu.device();
        if slot.query_pool != vk::QueryPool::null() {
            unsafe { device.destroy_query_pool(slot.query_pool, None) };
            slot.query_pool = vk::QueryPool::null();
            slot.query_capacity = 0;
        }
        let cap = count.next_power_of_two().max(16);
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(cap);
        slot.query_pool =
            unsafe { device.create_query_pool(&info, None) }.map_err(vkr("vkCreateQueryPool"))?;
        slot.query_capacity = cap;
        self.gpu
            .set_name(slot.query_pool, &format!("vkao frame slot {si} timestamps"));
        Ok(())
    }
}
