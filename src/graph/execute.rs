//! Recording and submitting a compiled plan.
//!
//! Frames in flight: each frame uses one of `FRAMES_IN_FLIGHT` slots (command
//! pools, descriptor pools, timestamp queries, per-frame views). Before a slot
//! is reused the CPU waits for the frame that last used it, never for the
//! frame just submitted. Transients are reused across frames; that is safe
//! because every frame's first submission waits on the previous frame's last
//! one on the GPU, and first uses of transients chain to that wait.

use super::builder::{AccessDecl, FrameGraph};
use super::plan::{BarrierTarget, Plan, Transient};
use super::resource::{format_aspect, Origin, ResourceKind};
use super::{Access, BufferHandle, ImageDesc, ImageHandle, QueueClass, Subresources};
use crate::gpu::Gpu;
use crate::shader::reflect::DescriptorKind;
use crate::shader::ComputePipeline;
use crate::{Error, Result};
use ash::vk;
use gpu_allocator::vulkan::Allocation;
use std::any::Any;
use std::collections::HashMap;
use std::sync::Arc;

/// Frames the CPU may record ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;
/// Transients unused for this many frames are freed.
const RETIRE_AFTER_FRAMES: u64 = 8;

fn vkr(call: &'static str) -> impl Fn(vk::Result) -> Error {
    move |result| Error::Vulkan { call, result }
}

/// A semaphore the frame waits on before its first submission.
#[derive(Debug, Clone, Copy)]
pub struct ExternalWait {
    /// Binary or timeline semaphore.
    pub semaphore: vk::Semaphore,
    /// Timeline value (ignored for binary semaphores).
    pub value: u64,
    /// Stages that wait.
    pub stage: vk::PipelineStageFlags2,
}

/// A semaphore the frame signals after its last submission.
#[derive(Debug, Clone, Copy)]
pub struct ExternalSignal {
    /// Binary or timeline semaphore.
    pub semaphore: vk::Semaphore,
    /// Timeline value (ignored for binary semaphores).
    pub value: u64,
    /// Stages whose completion is signalled.
    pub stage: vk::PipelineStageFlags2,
}

/// GPU time of one pass.
#[derive(Debug, Clone, PartialEq)]
pub struct PassTiming {
    /// Pass name.
    pub name: String,
    /// Queue class it asked for.
    pub queue: QueueClass,
    /// Lane it ran on.
    pub lane: usize,
    /// Milliseconds between its begin and end timestamps (`None` when the
    /// queue has no timestamps).
    pub gpu_ms: Option<f64>,
}

/// What one frame cost.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameStats {
    /// Frame number (0-based, per executor).
    pub frame: u64,
    /// Per-pass GPU times in plan order.
    pub passes: Vec<PassTiming>,
    /// Bytes of device memory bound to the frame's transients.
    pub transient_bytes: u64,
    /// Number of queue submissions.
    pub submissions: usize,
}

impl FrameStats {
    /// Sum of pass times (missing timestamps count as zero).
    pub fn total_gpu_ms(&self) -> f64 {
        self.passes.iter().filter_map(|p| p.gpu_ms).sum()
    }
    /// Time of the pass called `name`.
    pub fn pass_ms(&self, name: &str) -> Option<f64> {
        self.passes
            .iter()
            .find(|p| p.name == name)
            .and_then(|p| p.gpu_ms)
    }
}

/// A resource bound to a shader binding of a dispatch.
#[derive(Debug, Clone, Copy)]
pub enum Binding {
    /// A sampled image (`sampler2D`, `texture2D`...).
    Sampled {
        /// Binding number in set 0.
        binding: u32,
        /// The image.
        image: ImageHandle,
        /// Mips / layers the view shows.
        range: Subresources,
        /// Sampler filter (nearest for texelFetch-style reads).
        filter: vk::Filter,
    },
    /// A storage image (`image2D`...).
    Storage {
        /// Binding number in set 0.
        binding: u32,
        /// The image.
        image: ImageHandle,
        /// Mips / layers the view shows (one mip).
        range: Subresources,
    },
    /// A storage buffer.
    StorageBuffer {
        /// Binding number in set 0.
        binding: u32,
        /// The buffer.
        buffer: BufferHandle,
    },
    /// A uniform buffer.
    UniformBuffer {
        /// Binding number in set 0.
        binding: u32,
        /// The buffer.
        buffer: BufferHandle,
    },
}

impl Binding {
    /// A whole image sampled with nearest filtering.
    pub fn sampled(binding: u32, image: ImageHandle) -> Self {
        Binding::Sampled {
            binding,
            image,
            range: Subresources::ALL,
            filter: vk::Filter::NEAREST,
        }
    }
    /// A whole image sampled with bilinear filtering.
    pub fn sampled_linear(binding: u32, image: ImageHandle) -> Self {
        Binding::Sampled {
            binding,
            image,
            range: Subresources::ALL,
            filter: vk::Filter::LINEAR,
        }
    }
    /// Some mips / layers sampled with nearest filtering.
    pub fn sampled_range(binding: u32, image: ImageHandle, range: Subresources) -> Self {
        Binding::Sampled {
            binding,
            image,
            range,
            filter: vk::Filter::NEAREST,
        }
    }
    /// Mip 0 of an image as a storage image.
    pub fn storage(binding: u32, image: ImageHandle) -> Self {
        Binding::Storage {
            binding,
            image,
            range: Subresources {
                mip_count: 1,
                ..Subresources::ALL
            },
        }
    }
    /// Some mip / layers as a storage image.
    pub fn storage_range(binding: u32, image: ImageHandle, range: Subresources) -> Self {
        Binding::Storage {
            binding,
            image,
            range,
        }
    }
    fn number(&self) -> u32 {
        match *self {
            Binding::Sampled { binding, .. }
            | Binding::Storage { binding, .. }
            | Binding::StorageBuffer { binding, .. }
            | Binding::UniformBuffer { binding, .. } => binding,
        }
    }
}

#[derive(Clone, Copy)]
enum Physical {
    Image { image: vk::Image, desc: ImageDesc },
    Buffer { buffer: vk::Buffer },
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct ViewKey {
    image: vk::Image,
    view_type: vk::ImageViewType,
    aspect: vk::ImageAspectFlags,
    range: (u32, u32, u32, u32),
}

/// Per-frame objects reused every `FRAMES_IN_FLIGHT` frames.
struct Slot {
    command_pools: Vec<vk::CommandPool>,
    command_buffers: Vec<Vec<vk::CommandBuffer>>,
    used_buffers: Vec<usize>,
    descriptor_pools: Vec<vk::DescriptorPool>,
    descriptor_pool_in_use: usize,
    query_pool: vk::QueryPool,
    query_capacity: u32,
    /// (lane, timeline value) that marks this slot's frame as done.
    done: Option<(usize, u64)>,
    keep_alive: Vec<Arc<dyn Any + Send + Sync>>,
    views: HashMap<ViewKey, vk::ImageView>,
    pending: Option<FrameStats>,
    timestamps_valid: Vec<bool>,
}

#[derive(Clone, PartialEq, Eq, Hash)]
enum PoolKey {
    Image(ImageDesc, vk::ImageUsageFlags, Vec<u32>),
    Buffer(u64, vk::BufferUsageFlags, Vec<u32>),
}

struct PoolEntry {
    key: PoolKey,
    physical: Physical,
    allocation: Option<Allocation>,
    last_used: u64,
}

/// Records and submits compiled frame graphs, frame after frame.
pub struct GraphExecutor {
    gpu: Gpu,
    mode: super::LaneMode,
    slots: Vec<Slot>,
    frame: u64,
    timelines: Vec<vk::Semaphore>,
    values: Vec<u64>,
    previous_exit: Option<(usize, u64)>,
    pool: Vec<PoolEntry>,
    samplers: [vk::Sampler; 2],
    latest: Option<FrameStats>,
}

impl std::fmt::Debug for GraphExecutor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraphExecutor")
            .field("mode", &self.mode)
            .field("frame", &self.frame)
            .field("pooled", &self.pool.len())
            .finish()
    }
}

impl GraphExecutor {
    /// An executor submitting in lane `mode`.
    pub fn new(gpu: &Gpu, mode: super::LaneMode) -> Result<Self> {
        let mut ex = Self {
            gpu: gpu.clone(),
            mode,
            slots: Vec::new(),
            frame: 0,
            timelines: Vec::new(),
            values: vec![0; 2],
            previous_exit: None,
            pool: Vec::new(),
            samplers: [vk::Sampler::null(); 2],
            latest: None,
        };
        let device = gpu.device();
        for (i, filter) in [vk::Filter::NEAREST, vk::Filter::LINEAR]
            .into_iter()
            .enumerate()
        {
            let info = vk::SamplerCreateInfo::default()
                .mag_filter(filter)
                .min_filter(filter)
                .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
                .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .max_lod(vk::LOD_CLAMP_NONE);
            ex.samplers[i] =
                unsafe { device.create_sampler(&info, None) }.map_err(vkr("vkCreateSampler"))?;
            gpu.set_name(
                ex.samplers[i],
                if i == 0 {
                    "vkao nearest clamp"
                } else {
                    "vkao linear clamp"
                },
            );
        }
        for lane in 0..2 {
            let mut ty = vk::SemaphoreTypeCreateInfo::default()
                .semaphore_type(vk::SemaphoreType::TIMELINE)
                .initial_value(0);
            let info = vk::SemaphoreCreateInfo::default().push_next(&mut ty);
            let s = unsafe { device.create_semaphore(&info, None) }
                .map_err(vkr("vkCreateSemaphore"))?;
            gpu.set_name(s, &format!("vkao lane {lane} timeline"));
            ex.timelines.push(s);
        }
        let families = [
            gpu.graphics_queue().family,
            gpu.compute_queue()
                .map(|q| q.family)
                .unwrap_or(gpu.graphics_queue().family),
        ];
        for si in 0..FRAMES_IN_FLIGHT {
            let mut slot = Slot {
                command_pools: Vec::new(),
                command_buffers: vec![Vec::new(); 2],
                used_buffers: vec![0; 2],
                descriptor_pools: Vec::new(),
                descriptor_pool_in_use: 0,
                query_pool: vk::QueryPool::null(),
                query_capacity: 0,
                done: None,
                keep_alive: Vec::new(),
                views: HashMap::new(),
                pending: None,
                timestamps_valid: Vec::new(),
            };
            for (lane, &family) in families.iter().enumerate() {
                let info = vk::CommandPoolCreateInfo::default().queue_family_index(family);
                let p = unsafe { device.create_command_pool(&info, None) };
                match p {
                    Ok(p) => {
                        gpu.set_name(p, &format!("vkao frame slot {si} lane {lane} commands"));
                        slot.command_pools.push(p);
                    }
                    Err(e) => {
                        ex.slots.push(slot);
                        return Err(Error::Vulkan {
                            call: "vkCreateCommandPool",
                            result: e,
                        });
                    }
                }
            }
            ex.slots.push(slot);
        }
        Ok(ex)
    }

    /// The lane mode plans are compiled with.
    pub fn mode(&self) -> super::LaneMode {
        self.mode
    }

    /// Changes the lane mode from the next frame on.
    pub fn set_mode(&mut self, mode: super::LaneMode) {
        self.mode = mode;
    }

    /// Compiles `graph` for this executor's device and mode.
    pub fn compile(&self, graph: &FrameGraph<'_>) -> Result<Plan> {
        graph.compile(&self.gpu.queue_setup(), self.mode)
    }

    /// Compiles and runs one frame.
    pub fn execute(&mut self, graph: FrameGraph<'_>) -> Result<()> {
        self.execute_with(graph, &[], &[])
    }

    /// Compiles and runs one frame that waits on and signals the caller's
    /// semaphores.
    pub fn execute_with(
        &mut self,
        graph: FrameGraph<'_>,
        waits: &[ExternalWait],
        signals: &[ExternalSignal],
    ) -> Result<()> {
        let plan = self.compile(&graph)?;
        self.execute_plan_unchecked(graph, &plan, waits, signals)
    }

    /// The newest frame statistics collected (frames finish asynchronously;
    /// this is the last frame whose slot was reused, or the one `wait_idle`
    /// collected).
    pub fn latest_stats(&self) -> Option<&FrameStats> {
        self.latest.as_ref()
    }

    /// Waits for every submitted frame and returns the last frame's stats.
    pub fn wait_idle(&mut self) -> Result<Option<FrameStats>> {
        let order: Vec<usize> = (0..FRAMES_IN_FLIGHT)
            .map(|i| (self.frame as usize + i) % FRAMES_IN_FLIGHT)
            .collect();
        for si in order {
            self.retire_slot(si)?;
        }
        Ok(self.latest.clone())
    }

    /// Bytes of device memory the transient pool holds right now.
    pub fn pooled_bytes(&self) -> u64 {
        self.pool
            .iter()
            .filter_map(|e| e.allocation.as_ref())
            .map(|a| a.size())
            .sum()
    }

    fn wait_value(&self, lane: usize, value: u64) -> Result<()> {
        let sems = [self.timelines[lane]];
        let vals = [value];
        let info = vk::SemaphoreWaitInfo::default()
            .semaphores(&sems)
            .values(&vals);
        unsafe { self.gpu.device().wait_semaphores(&info, u64::MAX) }
            .map_err(vkr("vkWaitSemaphores"))
    }

    /// Waits for the slot's previous frame, collects its timings and frees
    /// its per-frame objects.
    fn retire_slot(&mut self, si: usize) -> Result<()> {
        if let Some((lane, value)) = self.slots[si].done.take() {
            self.wait_value(lane, value)?;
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

    fn claim(&mut self, t: &Transient, claimed: &mut Vec<bool>) -> Result<(usize, Physical)> {
        let key = match t {
            Transient::Image {
                desc,
                usage,
                concurrent_families,
                ..
            } => PoolKey::Image(*desc, *usage, concurrent_families.clone()),
            Transient::Buffer {
                size,
                usage,
                concurrent_families,
                ..
            } => PoolKey::Buffer(*size, *usage, concurrent_families.clone()),
        };
        if let Some(i) = self
            .pool
            .iter()
            .enumerate()
            .position(|(i, e)| e.key == key && !claimed.get(i).copied().unwrap_or(false))
        {
            claimed[i] = true;
            self.pool[i].last_used = self.frame;
            return Ok((i, self.pool[i].physical));
        }
        let (physical, allocation) = match t {
            Transient::Image {
                name,
                desc,
                usage,
                concurrent_families,
                ..
            } => {
                let (image, a) = crate::gpu::create_image_raw(
                    &self.gpu,
                    &format!("vkao transient '{name}'"),
                    desc,
                    *usage,
                    concurrent_families,
                )?;
                (Physical::Image { image, desc: *desc }, a)
            }
            Transient::Buffer {
                name,
                size,
                usage,
                concurrent_families,
                ..
            } => {
                let (buffer, a) = crate::gpu::create_buffer_raw(
                    &self.gpu,
                    &format!("vkao transient '{name}'"),
                    *size,
                    *usage,
                    gpu_allocator::MemoryLocation::GpuOnly,
                    concurrent_families,
                )?;
                (Physical::Buffer { buffer }, a)
            }
        };
        self.pool.push(PoolEntry {
            key,
            physical,
            allocation: Some(allocation),
            last_used: self.frame,
        });
        claimed.push(true);
        Ok((self.pool.len() - 1, physical))
    }

    fn destroy_entry(&self, mut e: PoolEntry) {
        let d = self.gpu.device();
        match e.physical {
            Physical::Image { image, .. } => unsafe { d.destroy_image(image, None) },
            Physical::Buffer { buffer, .. } => unsafe { d.destroy_buffer(buffer, None) },
        }
        if let (Some(a), Ok(mut alloc)) = (e.allocation.take(), self.gpu.lock_allocator()) {
            let _ = alloc.free(a);
        }
    }

    /// Frees transients no frame has used for a while. The slot wait before
    /// this frame guarantees frames up to `frame - FRAMES_IN_FLIGHT` are done.
    fn retire_unused(&mut self) {
        let frame = self.frame;
        let (old, keep): (Vec<PoolEntry>, Vec<PoolEntry>) = std::mem::take(&mut self.pool)
            .into_iter()
            .partition(|e| frame.saturating_sub(e.last_used) >= RETIRE_AFTER_FRAMES);
        self.pool = keep;
        for e in old {
            self.destroy_entry(e);
        }
    }

    fn command_buffer(&mut self, si: usize, lane: usize) -> Result<vk::CommandBuffer> {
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

    fn ensure_queries(&mut self, si: usize, count: u32) -> Result<()> {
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

    /// Runs `plan` (compiled from `graph`) as this frame. The plan is trusted:
    /// tests use this to run plans changed on purpose. Prefer `execute`.
    pub fn execute_plan_unchecked(
        &mut self,
        mut graph: FrameGraph<'_>,
        plan: &Plan,
        waits: &[ExternalWait],
        signals: &[ExternalSignal],
    ) -> Result<()> {
        if plan.graph_id != graph.id {
            return Err(Error::InvalidInput { what: "plan", problem: "it was compiled from another frame graph; compile this graph and execute that plan".into() });
        }
        // An import describes an image vkao did not make: a size beyond the
        // device's limits means the description is wrong, and views or
        // barriers built from it would be too.
        for r in &graph.resources {
            if let (Origin::ImportedImage(_), ResourceKind::Image(desc)) = (&r.origin, &r.kind) {
                self.gpu.check_imported_image(&r.name, desc)?;
            }
        }
        let si = (self.frame % FRAMES_IN_FLIGHT as u64) as usize;
        self.retire_slot(si)?;
        self.retire_unused();
        self.slots[si].keep_alive.append(&mut graph.keep_alive);

        // Bind every resource index to a Vulkan object.
        let mut physical: Vec<Option<Physical>> = vec![None; graph.resources.len()];
        let mut transient_bytes = 0;
        let mut claimed = vec![false; self.pool.len()];
        for t in &plan.transients {
            let (entry, p) = self.claim(t, &mut claimed)?;
            transient_bytes += self.pool[entry]
                .allocation
                .as_ref()
                .map(|a| a.size())
                .unwrap_or(0);
            physical[t.resource() as usize] = Some(p);
        }
        for (i, r) in graph.resources.iter().enumerate() {
            match (&r.origin, &r.kind) {
                (Origin::ImportedImage(im), ResourceKind::Image(desc)) => {
                    physical[i] = Some(Physical::Image {
                        image: im.image,
                        desc: *desc,
                    })
                }
                (Origin::ImportedBuffer(b), ResourceKind::Buffer(_)) => {
                    physical[i] = Some(Physical::Buffer { buffer: b.buffer })
                }
                _ => {}
            }
        }

        self.ensure_queries(si, (plan.passes.len() as u32 * 2).max(2))?;
        let info = self.gpu.info().clone();
        let mut stats = FrameStats {
            frame: self.frame,
            passes: Vec::new(),
            transient_bytes,
            submissions: plan.submissions.len(),
        };
        let mut timestamps_valid = Vec::new();
        for p in &plan.passes {
            let queue = graph.passes[p.decl].queue;
            stats.passes.push(PassTiming {
                name: p.name.clone(),
                queue,
                lane: p.lane,
                gpu_ms: None,
            });
            let lane_family = plan.lanes[p.lane].family;
            let bits = if lane_family == self.gpu.graphics_queue().family {
                info.graphics_timestamp_bits
            } else {
                info.compute_timestamp_bits
            };
            timestamps_valid.push(bits > 0);
        }

        // Record.
        let mut recorded: Vec<Option<vk::CommandBuffer>> =
            Vec::with_capacity(plan.submissions.len());
        for sub in &plan.submissions {
            if sub.passes.is_empty() && sub.end_barriers.is_empty() {
                recorded.push(None);
                continue;
            }
            let cmd = self.command_buffer(si, sub.lane)?;
            let device = self.gpu.device().clone();
            let gpu = self.gpu.clone();
            unsafe {
                device.begin_command_buffer(
                    cmd,
                    &vk::CommandBufferBeginInfo::default()
                        .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
            }
            .map_err(vkr("vkBeginCommandBuffer"))?;
            // Named at each begin: capture tools forget what a command
            // buffer held, name included, when it is begun again.
            gpu.set_name(
                cmd,
                &format!(
                    "vkao frame {} lane {} submission {}",
                    self.frame,
                    sub.lane,
                    recorded.len()
                ),
            );
            for &pi in &sub.passes {
                let pp = &plan.passes[pi];
                self.begin_label(cmd, &pp.name);
                let query_pool = self.slots[si].query_pool;
                let q = pi as u32 * 2;
                if timestamps_valid[pi] {
                    unsafe {
                        device.cmd_reset_query_pool(cmd, query_pool, q, 2);
                        gpu.cmd_write_timestamp2(
                            cmd,
                            vk::PipelineStageFlags2::TOP_OF_PIPE,
                            query_pool,
                            q,
                        );
                    }
                }
                record_barriers(&gpu, cmd, &pp.barriers, &physical);
                let accesses = graph.passes[pp.decl].accesses.clone();
                if let Some(f) = graph.passes[pp.decl].record.take() {
                    let slot = &mut self.slots[si];
                    let mut ctx = PassContext {
                        gpu: &self.gpu,
                        cmd,
                        pass: &pp.name,
                        graph_id: graph.id,
                        accesses: &accesses,
                        physical: &physical,
                        views: &mut slot.views,
                        descriptor_pools: &mut slot.descriptor_pools,
                        descriptor_pool_in_use: &mut slot.descriptor_pool_in_use,
                        keep_alive: &mut slot.keep_alive,
                        samplers: self.samplers,
                    };
                    if let Err(e) = f(&mut ctx) {
                        let _ = unsafe { device.end_command_buffer(cmd) };
                        return Err(e);
                    }
                }
                if timestamps_valid[pi] {
                    unsafe {
                        gpu.cmd_write_timestamp2(
                            cmd,
                            vk::PipelineStageFlags2::BOTTOM_OF_PIPE,
                            query_pool,
                            q + 1,
                        )
                    };
                }
                self.end_label(cmd);
            }
            record_barriers(&gpu, cmd, &sub.end_barriers, &physical);
            unsafe { device.end_command_buffer(cmd) }.map_err(vkr("vkEndCommandBuffer"))?;
            recorded.push(Some(cmd));
        }

        // Submit in plan order; each submission signals its lane's timeline.
        let mut assigned: Vec<(usize, u64)> = Vec::with_capacity(plan.submissions.len());
        for (i, sub) in plan.submissions.iter().enumerate() {
            self.values[sub.lane] += 1;
            let value = self.values[sub.lane];
            assigned.push((sub.lane, value));
            let mut wait_infos: Vec<vk::SemaphoreSubmitInfo> = sub
                .waits
                .iter()
                .map(|w| {
                    let (lane, v) = assigned[w.submission];
                    vk::SemaphoreSubmitInfo::default()
                        .semaphore(self.timelines[lane])
                        .value(v)
                        .stage_mask(w.stage)
                })
                .collect();
            if i == 0 {
                if let Some((lane, v)) = self.previous_exit {
                    wait_infos.push(
                        vk::SemaphoreSubmitInfo::default()
                            .semaphore(self.timelines[lane])
                            .value(v)
                            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS),
                    );
                }
                wait_infos.extend(waits.iter().map(|w| {
                    vk::SemaphoreSubmitInfo::default()
                        .semaphore(w.semaphore)
                        .value(w.value)
                        .stage_mask(w.stage)
                }));
            }
            let mut signal_infos = vec![vk::SemaphoreSubmitInfo::default()
                .semaphore(self.timelines[sub.lane])
                .value(value)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
            if i + 1 == plan.submissions.len() {
                signal_infos.extend(signals.iter().map(|s| {
                    vk::SemaphoreSubmitInfo::default()
                        .semaphore(s.semaphore)
                        .value(s.value)
                        .stage_mask(s.stage)
                }));
            }
            let cmd_infos: Vec<vk::CommandBufferSubmitInfo> = recorded[i]
                .iter()
                .map(|&c| vk::CommandBufferSubmitInfo::default().command_buffer(c))
                .collect();
            let submit = vk::SubmitInfo2::default()
                .wait_semaphore_infos(&wait_infos)
                .command_buffer_infos(&cmd_infos)
                .signal_semaphore_infos(&signal_infos);
            let queue = match (sub.lane, self.gpu.compute_queue()) {
                (1, Some(q)) if !plan.lanes[1].same_queue_as_graphics => q.queue,
                _ => self.gpu.graphics_queue().queue,
            };
            if let Err(e) = self
                .gpu
                .submit(queue, std::slice::from_ref(&submit), vk::Fence::null())
            {
                // What was submitted before may still run, on either lane:
                // wait for all of it before the slot's pools and memory
                // shares can be reused (a failure path, not a frame cost).
                let _ = self.gpu.wait_idle();
                self.slots[si].done = None;
                return Err(e);
            }
        }

        let exit = assigned.last().copied();
        self.slots[si].done = exit;
        self.slots[si].pending = Some(stats);
        self.slots[si].timestamps_valid = timestamps_valid;
        self.previous_exit = exit.or(self.previous_exit);
        self.frame += 1;
        Ok(())
    }

    fn begin_label(&self, cmd: vk::CommandBuffer, name: &str) {
        if let Some(d) = self.gpu.debug_utils() {
            let Ok(c) = std::ffi::CString::new(name.replace('\0', " ")) else {
                return;
            };
            let label = vk::DebugUtilsLabelEXT::default()
                .label_name(&c)
                .color([0.2, 0.6, 0.9, 1.0]);
            unsafe { d.cmd_begin_debug_utils_label(cmd, &label) };
        }
    }

    fn end_label(&self, cmd: vk::CommandBuffer) {
        if let Some(d) = self.gpu.debug_utils() {
            unsafe { d.cmd_end_debug_utils_label(cmd) };
        }
    }
}

impl Drop for GraphExecutor {
    fn drop(&mut self) {
        for si in 0..self.slots.len() {
            let _ = self.retire_slot(si);
        }
        let device = self.gpu.device().clone();
        for e in std::mem::take(&mut self.pool) {
            self.destroy_entry(e);
        }
        unsafe {
            for slot in &self.slots {
                for &p in &slot.command_pools {
                    device.destroy_command_pool(p, None);
                }
                for &p in &slot.descriptor_pools {
                    device.destroy_descriptor_pool(p, None);
                }
                if slot.query_pool != vk::QueryPool::null() {
                    device.destroy_query_pool(slot.query_pool, None);
                }
            }
            for &s in &self.timelines {
                device.destroy_semaphore(s, None);
            }
            for &s in &self.samplers {
                if s != vk::Sampler::null() {
                    device.destroy_sampler(s, None);
                }
            }
        }
    }
}

fn record_barriers(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    barriers: &[super::Barrier],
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
                    base_mip,
                    mip_count,
                    base_layer,
                    layer_count,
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
                        base_mip_level: base_mip,
                        level_count: mip_count,
                        base_array_layer: base_layer,
                        layer_count,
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

/// What a pass's record function gets: the command buffer and the Vulkan
/// objects behind the handles it declared.
pub struct PassContext<'r> {
    gpu: &'r Gpu,
    cmd: vk::CommandBuffer,
    pass: &'r str,
    graph_id: u64,
    accesses: &'r [AccessDecl],
    physical: &'r [Option<Physical>],
    views: &'r mut HashMap<ViewKey, vk::ImageView>,
    descriptor_pools: &'r mut Vec<vk::DescriptorPool>,
    descriptor_pool_in_use: &'r mut usize,
    keep_alive: &'r mut Vec<Arc<dyn Any + Send + Sync>>,
    samplers: [vk::Sampler; 2],
}

impl PassContext<'_> {
    /// The context.
    pub fn gpu(&self) -> &Gpu {
        self.gpu
    }
    /// The device.
    pub fn device(&self) -> &ash::Device {
        self.gpu.device()
    }
    /// The command buffer to record into.
    pub fn command_buffer(&self) -> vk::CommandBuffer {
        self.cmd
    }
    /// The pass's name.
    pub fn pass_name(&self) -> &str {
        self.pass
    }

    fn err(&self, problem: String) -> Error {
        Error::InvalidInput {
            what: "pass recording",
            problem: format!("pass '{}': {problem}", self.pass),
        }
    }

    fn declared(&self, graph: u64, index: u32) -> Result<Vec<&AccessDecl>> {
        if graph != self.graph_id {
            return Err(self.err(format!("resource #{index} comes from another frame graph")));
        }
        let d: Vec<&AccessDecl> = self
            .accesses
            .iter()
            .filter(|a| a.resource == index)
            .collect();
        if d.is_empty() {
            return Err(self.err(format!("resource #{index} is used but the pass did not declare it; declare it with read()/write()")));
        }
        Ok(d)
    }

    /// The image behind a declared handle.
    pub fn image(&self, h: ImageHandle) -> Result<vk::Image> {
        self.declared(h.graph, h.index)?;
        match self.physical.get(h.index as usize).copied().flatten() {
            Some(Physical::Image { image, .. }) => Ok(image),
            _ => Err(self.err(format!("resource #{} is not an image", h.index))),
        }
    }

    /// The shape of a declared image.
    pub fn image_desc(&self, h: ImageHandle) -> Result<ImageDesc> {
        self.declared(h.graph, h.index)?;
        match self.physical.get(h.index as usize).copied().flatten() {
            Some(Physical::Image { desc, .. }) => Ok(desc),
            _ => Err(self.err(format!("resource #{} is not an image", h.index))),
        }
    }

    /// The buffer behind a declared handle.
    pub fn buffer(&self, h: BufferHandle) -> Result<vk::Buffer> {
        self.declared(h.graph, h.index)?;
        match self.physical.get(h.index as usize).copied().flatten() {
            Some(Physical::Buffer { buffer, .. }) => Ok(buffer),
            _ => Err(self.err(format!("resource #{} is not a buffer", h.index))),
        }
    }

    /// Keeps `obj` alive until the GPU has finished this frame.
    pub fn keep_alive(&mut self, obj: Arc<dyn Any + Send + Sync>) {
        self.keep_alive.push(obj);
    }

    /// A view of part of a declared image (created once per frame and
    /// destroyed when the frame is done). Depth formats get a depth view.
    pub fn image_view(
        &mut self,
        h: ImageHandle,
        range: Subresources,
        view_type: vk::ImageViewType,
    ) -> Result<vk::ImageView> {
        let desc = self.image_desc(h)?;
        let image = self.image(h)?;
        let (m0, m1, l0, l1) = range.resolve(&desc).ok_or_else(|| {
            self.err(format!(
                "view range {range:?} is outside the image ({} mips, {} layers)",
                desc.mip_levels, desc.array_layers
            ))
        })?;
        let full = format_aspect(desc.format);
        let aspect = if full.contains(vk::ImageAspectFlags::DEPTH) {
            vk::ImageAspectFlags::DEPTH
        } else {
            full
        };
        let key = ViewKey {
            image,
            view_type,
            aspect,
            range: (m0, m1 - m0, l0, l1 - l0),
        };
        if let Some(&v) = self.views.get(&key) {
            return Ok(v);
        }
        let info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(view_type)
            .format(desc.format)
            .subresource_range(vk::ImageSubresourceRange {
                aspect_mask: aspect,
                base_mip_level: m0,
                level_count: m1 - m0,
                base_array_layer: l0,
                layer_count: l1 - l0,
            });
        let v = unsafe { self.gpu.device().create_image_view(&info, None) }
            .map_err(vkr("vkCreateImageView"))?;
        self.gpu.set_name(
            v,
            &format!("{} view (mips {m0}..{m1}, layers {l0}..{l1})", self.pass),
        );
        self.views.insert(key, v);
        Ok(v)
    }

    fn descriptor_set(&mut self, layout: vk::DescriptorSetLayout) -> Result<vk::DescriptorSet> {
        loop {
            if *self.descriptor_pool_in_use == self.descriptor_pools.len() {
                let sizes = [
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                        descriptor_count: 1024,
                    },
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::SAMPLED_IMAGE,
                        descriptor_count: 256,
                    },
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::SAMPLER,
                        descriptor_count: 64,
                    },
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::STORAGE_IMAGE,
                        descriptor_count: 1024,
                    },
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::STORAGE_BUFFER,
                        descriptor_count: 256,
                    },
                    vk::DescriptorPoolSize {
                        ty: vk::DescriptorType::UNIFORM_BUFFER,
                        descriptor_count: 256,
                    },
                ];
                let info = vk::DescriptorPoolCreateInfo::default()
                    .max_sets(512)
                    .pool_sizes(&sizes);
                let p = unsafe { self.gpu.device().create_descriptor_pool(&info, None) }
                    .map_err(vkr("vkCreateDescriptorPool"))?;
                self.gpu.set_name(p, "vkao frame descriptors");
                self.descriptor_pools.push(p);
            }
            let pool = self.descriptor_pools[*self.descriptor_pool_in_use];
            let layouts = [layout];
            let info = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(pool)
                .set_layouts(&layouts);
            match unsafe { self.gpu.device().allocate_descriptor_sets(&info) } {
                Ok(s) => {
                    self.gpu
                        .set_name(s[0], &format!("{} descriptors", self.pass));
                    return Ok(s[0]);
                }
                Err(vk::Result::ERROR_OUT_OF_POOL_MEMORY | vk::Result::ERROR_FRAGMENTED_POOL) => {
                    *self.descriptor_pool_in_use += 1
                }
                Err(result) => {
                    return Err(Error::Vulkan {
                        call: "vkAllocateDescriptorSets",
                        result,
                    })
                }
            }
        }
    }

    /// Binds `bindings` to set 0 of `pipeline` (checked against its
    /// reflection and against this pass's declared accesses), pushes
    /// `push_constants` and dispatches `groups` workgroups.
    pub fn dispatch(
        &mut self,
        pipeline: &Arc<ComputePipeline>,
        bindings: &[Binding],
        push_constants: &[u8],
        groups: [u32; 3],
    ) -> Result<()> {
        let refl = pipeline.reflection();
        if refl.bindings.iter().any(|b| b.set != 0) {
            return Err(self.err(format!(
                "module '{}' uses descriptor sets other than 0; vkao binds set 0 only",
                pipeline.name()
            )));
        }
        if push_constants.len() as u32 != refl.push_constant_size {
            return Err(self.err(format!(
                "module '{}' takes {} bytes of push constants, {} given",
                pipeline.name(),
                refl.push_constant_size,
                push_constants.len()
            )));
        }
        for b in bindings {
            if !refl.bindings.iter().any(|r| r.binding == b.number()) {
                return Err(self.err(format!(
                    "module '{}' has no binding {}",
                    pipeline.name(),
                    b.number()
                )));
            }
        }
        let set = if refl.bindings.is_empty() {
            None
        } else {
            Some(self.descriptor_set(pipeline.set_layouts()[0])?)
        };
        let mut image_infos: Vec<vk::DescriptorImageInfo> = Vec::new();
        let mut buffer_infos: Vec<vk::DescriptorBufferInfo> = Vec::new();
        // (binding, type, index into image_infos or buffer_infos, is_image)
        let mut writes: Vec<(u32, vk::DescriptorType, usize, bool)> = Vec::new();
        for r in &refl.bindings {
            let Some(b) = bindings.iter().find(|b| b.number() == r.binding) else {
                return Err(self.err(format!(
                    "module '{}' binding {} ('{}') was not given a resource",
                    pipeline.name(),
                    r.binding,
                    r.name
                )));
            };
            let mismatch = |what: &str| {
                self.err(format!(
                    "module '{}' binding {} ('{}') is a {:?}, but {what} was given",
                    pipeline.name(),
                    r.binding,
                    r.name,
                    r.kind
                ))
            };
            let view_type = |arrayed: bool, dim: Option<u32>| match (dim, arrayed) {
                (Some(2), _) => vk::ImageViewType::TYPE_3D,
                (_, true) => vk::ImageViewType::TYPE_2D_ARRAY,
                _ => vk::ImageViewType::TYPE_2D,
            };
            match (*b, r.kind) {
                (
                    Binding::Sampled {
                        image,
                        range,
                        filter,
                        ..
                    },
                    DescriptorKind::CombinedImageSampler | DescriptorKind::SampledImage,
                ) => {
                    let access = self
                        .declared(image.graph, image.index)?
                        .iter()
                        .find(|a| !a.access.writes())
                        .map(|a| a.access);
                    let Some(access) = access.filter(|a| {
                        matches!(a, Access::ComputeSampledRead | Access::FragmentSampledRead)
                    }) else {
                        return Err(self.err(format!("binding {} samples resource #{}, which the pass did not declare with ComputeSampledRead", r.binding, image.index)));
                    };
                    let view = self.image_view(image, range, view_type(r.arrayed, r.dim))?;
                    let sampler = if filter == vk::Filter::LINEAR {
                        self.samplers[1]
                    } else {
                        self.samplers[0]
                    };
                    image_infos.push(vk::DescriptorImageInfo {
                        sampler,
                        image_view: view,
                        image_layout: access.info().layout,
                    });
                    writes.push((r.binding, r.kind.vk_type(), image_infos.len() - 1, true));
                }
                (Binding::Storage { image, range, .. }, DescriptorKind::StorageImage) => {
                    let desc = self.image_desc(image)?;
                    if let Some(f) = r.storage_format {
                        if f != desc.format {
                            return Err(self.err(format!(
                                "module '{}' binding {} declares {f:?} but the image is {:?}",
                                pipeline.name(),
                                r.binding,
                                desc.format
                            )));
                        }
                    }
                    let ok = self.declared(image.graph, image.index)?.iter().any(|a| {
                        a.access.info().layout == vk::ImageLayout::GENERAL
                            && a.access.needs_storage()
                    });
                    if !ok {
                        return Err(self.err(format!("binding {} uses resource #{} as a storage image, which the pass did not declare with a ComputeStorage* access", r.binding, image.index)));
                    }
                    let view = self.image_view(image, range, view_type(r.arrayed, r.dim))?;
                    image_infos.push(vk::DescriptorImageInfo {
                        sampler: vk::Sampler::null(),
                        image_view: view,
                        image_layout: vk::ImageLayout::GENERAL,
                    });
                    writes.push((r.binding, r.kind.vk_type(), image_infos.len() - 1, true));
                }
                (Binding::StorageBuffer { buffer, .. }, DescriptorKind::StorageBuffer)
                | (Binding::UniformBuffer { buffer, .. }, DescriptorKind::UniformBuffer) => {
                    let raw = self.buffer(buffer)?;
                    buffer_infos.push(vk::DescriptorBufferInfo {
                        buffer: raw,
                        offset: 0,
                        range: vk::WHOLE_SIZE,
                    });
                    writes.push((r.binding, r.kind.vk_type(), buffer_infos.len() - 1, false));
                }
                (Binding::Sampled { .. }, _) => return Err(mismatch("a sampled image")),
                (Binding::Storage { .. }, _) => return Err(mismatch("a storage image")),
                (Binding::StorageBuffer { .. }, _) => return Err(mismatch("a storage buffer")),
                (Binding::UniformBuffer { .. }, _) => return Err(mismatch("a uniform buffer")),
            }
        }
        let device = self.gpu.device();
        if let Some(set) = set {
            let vk_writes: Vec<vk::WriteDescriptorSet> = writes
                .iter()
                .map(|&(binding, ty, i, is_image)| {
                    let w = vk::WriteDescriptorSet::default()
                        .dst_set(set)
                        .dst_binding(binding)
                        .descriptor_type(ty);
                    if is_image {
                        w.image_info(std::slice::from_ref(&image_infos[i]))
                    } else {
                        w.buffer_info(std::slice::from_ref(&buffer_infos[i]))
                    }
                })
                .collect();
            unsafe { device.update_descriptor_sets(&vk_writes, &[]) };
        }
        unsafe {
            device.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw());
            if let Some(set) = set {
                device.cmd_bind_descriptor_sets(
                    self.cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    pipeline.layout(),
                    0,
                    &[set],
                    &[],
                );
            }
            if !push_constants.is_empty() {
                device.cmd_push_constants(
                    self.cmd,
                    pipeline.layout(),
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    push_constants,
                );
            }
            device.cmd_dispatch(self.cmd, groups[0], groups[1], groups[2]);
        }
        self.gpu
            .count_shader_use(pipeline.name(), pipeline.specialization());
        self.keep_alive.push(pipeline.clone());
        Ok(())
    }
}
