//! Running compiled plans: frame slots, the transient pool, timestamp
//! queries, command recording with the plan's barriers, submission on the
//! lanes' timelines, and the descriptors and views passes bind.
//!
//! Frames in flight: each frame uses one of the executor's slots (command
//! pools, descriptor pools, timestamp queries, per-frame views). Before a slot
//! is reused the CPU waits for the frame that last used it, never for the
//! frame just submitted. Transients are reused across frames; that is safe
//! because every frame's first submission waits on the previous frame's last
//! one on the GPU, and first uses of transients chain to that wait.

mod barriers;
mod context;
mod frame;
mod import;
mod pipeline;
mod pool;
mod slot;
mod stats;

pub use frame::RecordedFrame;
pub use pipeline::{ComputePipeline, PipelineSet, SpecConstants};
pub use stats::{ExternalSignal, ExternalWait, FrameStats, PassTiming, SubmissionSync};

use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::graph::{FrameGraph, LaneMode, Plan};
use ash::vk;
use pool::PoolEntry;
use slot::Slot;
use std::collections::HashMap;

/// Frames the CPU may record ahead of the GPU by default.
pub const FRAMES_IN_FLIGHT: usize = 2;
/// The frames in flight an executor accepts.
pub const FRAMES_IN_FLIGHT_RANGE: std::ops::RangeInclusive<usize> = 2..=3;
/// Transients unused for this many frames are freed.
const RETIRE_AFTER_FRAMES: u64 = 8;

fn vkr(call: &'static str) -> impl Fn(vk::Result) -> Error {
    move |result| Error::Vulkan { call, result }
}

/// Records and submits compiled frame graphs, frame after frame, or
/// records them into an engine's command buffer ([`GraphExecutor::record`]).
pub struct GraphExecutor {
    gpu: Gpu,
    mode: LaneMode,
    slots: Vec<Slot>,
    frame: u64,
    timelines: Vec<vk::Semaphore>,
    values: Vec<u64>,
    previous_exit: Option<(usize, u64)>,
    /// Whether `previous_exit` is signalled by an engine's submission.
    previous_exit_recorded: bool,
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
    /// An executor submitting in lane `mode`, with [`FRAMES_IN_FLIGHT`]
    /// frames in flight.
    pub fn new(gpu: &Gpu, mode: LaneMode) -> Result<Self> {
        Self::with_frames_in_flight(gpu, mode, FRAMES_IN_FLIGHT)
    }

    /// An executor that lets the CPU record up to `frames` frames (2 or 3)
    /// ahead of the GPU: three hides more CPU time behind GPU work and
    /// holds one more set of per-frame descriptors, views and queries.
    pub fn with_frames_in_flight(gpu: &Gpu, mode: LaneMode, frames: usize) -> Result<Self> {
        if !FRAMES_IN_FLIGHT_RANGE.contains(&frames) {
            return Err(Error::InvalidInput {
                what: "frames in flight",
                problem: format!("{frames} is not 2 or 3"),
            });
        }
        let mut ex = Self {
            gpu: gpu.clone(),
            mode,
            slots: Vec::new(),
            frame: 0,
            timelines: Vec::new(),
            values: vec![0; 2],
            previous_exit: None,
            previous_exit_recorded: false,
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
        for si in 0..frames {
            let mut slot = Slot {
                command_pools: Vec::new(),
                command_buffers: vec![Vec::new(); 2],
                used_buffers: vec![0; 2],
                descriptor_pools: Vec::new(),
                descriptor_pool_in_use: 0,
                query_pool: vk::QueryPool::null(),
                query_capacity: 0,
                done: None,
                engine_submits: false,
                frame_number: 0,
                secondary: vk::CommandBuffer::null(),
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

    /// Frames the CPU may record ahead of the GPU.
    pub fn frames_in_flight(&self) -> usize {
        self.slots.len()
    }

    /// The lane mode plans are compiled with.
    pub fn mode(&self) -> LaneMode {
        self.mode
    }

    /// Changes the lane mode from the next frame on.
    pub fn set_mode(&mut self, mode: LaneMode) {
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
        let slots = self.slots.len();
        let order: Vec<usize> = (0..slots)
            .map(|i| (self.frame as usize + i) % slots)
            .collect();
        for si in order {
            self.retire_slot(si)?;
        }
        Ok(self.latest.clone())
    }

    /// Bytes of device memory the transient pool holds right now.
    pub fn pooled_bytes(&self) -> u64 {
        self.pool.iter().map(|e| e.bytes()).sum()
    }
}

impl Drop for GraphExecutor {
    fn drop(&mut self) {
        // Whatever was submitted finishes here; a recorded frame whose
        // value is still unreached then was never submitted, and nothing
        // of its slot is in use.
        let _ = self.gpu.wait_idle();
        for si in 0..self.slots.len() {
            if let (true, Some((lane, value))) =
                (self.slots[si].engine_submits, self.slots[si].done)
            {
                let reached = unsafe {
                    self.gpu
                        .device()
                        .get_semaphore_counter_value(self.timelines[lane])
                }
                .is_ok_and(|v| v >= value);
                if !reached {
                    self.slots[si].done = None;
                }
            }
            let _ = self.retire_slot(si);
        }
        let device = self.gpu.device().clone();
        for e in std::mem::take(&mut self.pool) {
            self.destroy_entry(e);
        }
        unsafe {
            for slot in &mut self.slots {
                for (_, v) in slot.views.drain() {
                    device.destroy_image_view(v, None);
                }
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
