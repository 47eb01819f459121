//! One frame: bind the plan's resources to Vulkan objects, record each
//! submission with its barriers, timestamps and labels, then either submit
//! on the lanes' timelines or leave the commands in the engine's own
//! command buffer for the engine to submit.

use super::context::ExecContext;
use super::pool::Physical;
use super::stats::{ExternalSignal, ExternalWait, FrameStats, PassTiming, SubmissionSync};
use super::{vkr, GraphExecutor};
use crate::error::{Error, Result};
use crate::graph::{FrameGraph, Origin, PassContext, Plan, ResourceKind, Submission, Transient};
use ash::vk;

/// What one frame has bound and measures while it records.
struct Frame {
    slot: usize,
    physical: Vec<Option<Physical>>,
    stats: FrameStats,
    timestamps_valid: Vec<bool>,
}

/// A frame recorded into the engine's command buffer by
/// [`GraphExecutor::record`]. The engine must make the submission that
/// carries that command buffer signal [`RecordedFrame::signal`]: vkao waits
/// on it before it reuses the frame's descriptor pools, views and
/// transients. A frame the engine will not submit goes back through
/// [`GraphExecutor::abandon`].
#[must_use = "the submission carrying the commands must signal `signal`, or vkao cannot reuse the frame's objects"]
#[derive(Debug, Clone, Copy)]
pub struct RecordedFrame {
    /// The timeline semaphore and value the engine's submission signals
    /// (stage ALL_COMMANDS).
    pub signal: ExternalSignal,
}

impl RecordedFrame {
    /// `signal` as a `vkQueueSubmit2` signal entry.
    pub fn signal_info(&self) -> vk::SemaphoreSubmitInfo<'static> {
        vk::SemaphoreSubmitInfo::default()
            .semaphore(self.signal.semaphore)
            .value(self.signal.value)
            .stage_mask(self.signal.stage)
    }
}

impl GraphExecutor {
    /// Compiles `graph` and records it into `cmd`, a primary command buffer
    /// of the graphics queue family that the engine has begun and will end
    /// and submit itself, after its own passes and before those that read
    /// vkao's outputs. The plan must have one lane and one submission: make
    /// the executor with [`LaneMode::Single`](crate::graph::LaneMode::Single)
    /// (or use a device without a separate compute queue). The engine's
    /// submission must signal the returned [`RecordedFrame::signal`] and go
    /// to the queue vkao's graphics lane uses, so the frames keep their
    /// order. The plan is recorded into a secondary command buffer of
    /// vkao's and executed from `cmd` (`vkCmdExecuteCommands`) only once
    /// all of it recorded: on an error `cmd` holds nothing of vkao's.
    pub fn record(
        &mut self,
        graph: FrameGraph<'_>,
        cmd: vk::CommandBuffer,
    ) -> Result<RecordedFrame> {
        let plan = self.compile(&graph)?;
        self.record_plan_unchecked(graph, &plan, cmd)
    }

    /// [`GraphExecutor::record`] for a plan compiled from `graph` (trusted,
    /// as in [`GraphExecutor::execute_plan_unchecked`]).
    pub fn record_plan_unchecked(
        &mut self,
        mut graph: FrameGraph<'_>,
        plan: &Plan,
        cmd: vk::CommandBuffer,
    ) -> Result<RecordedFrame> {
        if plan.lanes.len() != 1 || plan.submissions.len() > 1 {
            return Err(Error::InvalidInput {
                what: "plan to record",
                problem: format!(
                    "it has {} lanes and {} submissions, joined by vkao's own semaphores, but an engine's command buffer holds one; make the executor with LaneMode::Single, or let vkao submit with execute",
                    plan.lanes.len(),
                    plan.submissions.len()
                ),
            });
        }
        if cmd == vk::CommandBuffer::null() {
            return Err(Error::InvalidInput {
                what: "command buffer",
                problem: "it is null; pass a primary command buffer the engine has begun".into(),
            });
        }
        let mut frame = self.begin_frame(&mut graph, plan)?;
        // The plan goes into a secondary command buffer of vkao's first: a
        // pass that fails leaves the engine's buffer untouched, and only a
        // whole frame is ever executed from it.
        let secondary = self.secondary_command_buffer(frame.slot)?;
        let device = self.gpu.device().clone();
        let inheritance = vk::CommandBufferInheritanceInfo::default();
        unsafe {
            device.begin_command_buffer(
                secondary,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT)
                    .inheritance_info(&inheritance),
            )
        }
        .map_err(vkr("vkBeginCommandBuffer"))?;
        self.gpu
            .set_name(secondary, &format!("vkao frame {} recorded", self.frame));
        // The previous frame's work on this queue comes earlier in
        // submission order; this makes it happen before, so transients
        // reused from it and per-frame objects are not overwritten early
        // (vkao cannot add a semaphore wait to the engine's submission).
        let all = vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            .src_access_mask(vk::AccessFlags2::MEMORY_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            .dst_access_mask(vk::AccessFlags2::MEMORY_READ | vk::AccessFlags2::MEMORY_WRITE);
        let dep = vk::DependencyInfo::default().memory_barriers(std::slice::from_ref(&all));
        unsafe { self.gpu.cmd_pipeline_barrier2(secondary, &dep) };
        if let Some(sub) = plan.submissions.first() {
            if let Err(e) = self.record_submission(&mut frame, &mut graph, plan, sub, secondary) {
                let _ = unsafe { device.end_command_buffer(secondary) };
                return Err(e);
            }
        }
        unsafe { device.end_command_buffer(secondary) }.map_err(vkr("vkEndCommandBuffer"))?;
        unsafe { device.cmd_execute_commands(cmd, &[secondary]) };
        self.values[0] += 1;
        let value = self.values[0];
        self.finish_frame(frame, Some((0, value)), true);
        Ok(RecordedFrame {
            signal: ExternalSignal {
                semaphore: self.timelines[0],
                value,
                stage: vk::PipelineStageFlags2::ALL_COMMANDS,
            },
        })
    }

    /// Gives up a frame whose command buffer the engine will not submit
    /// (it failed, or the frame was dropped): signals its value from the
    /// host so vkao stops waiting for it. Call it only for a command buffer
    /// that is never submitted.
    pub fn abandon(&mut self, frame: RecordedFrame) -> Result<()> {
        let device = self.gpu.device();
        let now = unsafe { device.get_semaphore_counter_value(frame.signal.semaphore) }
            .map_err(vkr("vkGetSemaphoreCounterValue"))?;
        if now >= frame.signal.value {
            return Ok(());
        }
        let info = vk::SemaphoreSignalInfo::default()
            .semaphore(frame.signal.semaphore)
            .value(frame.signal.value);
        unsafe { device.signal_semaphore(&info) }.map_err(vkr("vkSignalSemaphore"))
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
        // This frame's first submission waits on the previous frame's last
        // one on the GPU; when the engine submits that one, make sure it
        // did, or the queue would wait forever.
        if let (true, Some((lane, value))) = (self.previous_exit_recorded, self.previous_exit) {
            self.wait_engine_frame(lane, value, self.frame.saturating_sub(1))?;
        }
        let mut frame = self.begin_frame(&mut graph, plan)?;
        let si = frame.slot;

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
            self.gpu.set_name(
                cmd,
                &format!(
                    "vkao frame {} lane {} submission {}",
                    self.frame,
                    sub.lane,
                    recorded.len()
                ),
            );
            if let Err(e) = self.record_submission(&mut frame, &mut graph, plan, sub, cmd) {
                let _ = unsafe { device.end_command_buffer(cmd) };
                return Err(e);
            }
            unsafe { device.end_command_buffer(cmd) }.map_err(vkr("vkEndCommandBuffer"))?;
            recorded.push(Some(cmd));
        }

        // Submit in plan order; each submission signals its lane's timeline.
        let mut assigned: Vec<(usize, u64)> = Vec::with_capacity(plan.submissions.len());
        for (i, sub) in plan.submissions.iter().enumerate() {
            self.values[sub.lane] += 1;
            let value = self.values[sub.lane];
            assigned.push((sub.lane, value));
            // The timelines it waits for: the submissions of this frame it
            // depends on and, for the first, the frame before's last. The
            // frame's statistics record exactly this list.
            let mut timeline_waits: Vec<(usize, u64, vk::PipelineStageFlags2)> = sub
                .waits
                .iter()
                .map(|w| {
                    let (lane, v) = assigned[w.submission];
                    (lane, v, w.stage)
                })
                .collect();
            if i == 0 {
                if let Some((lane, v)) = self.previous_exit {
                    timeline_waits.push((lane, v, vk::PipelineStageFlags2::ALL_COMMANDS));
                }
            }
            let mut wait_infos: Vec<vk::SemaphoreSubmitInfo> = timeline_waits
                .iter()
                .map(|&(lane, v, stage)| {
                    vk::SemaphoreSubmitInfo::default()
                        .semaphore(self.timelines[lane])
                        .value(v)
                        .stage_mask(stage)
                })
                .collect();
            if i == 0 {
                wait_infos.extend(waits.iter().map(|w| {
                    vk::SemaphoreSubmitInfo::default()
                        .semaphore(w.semaphore)
                        .value(w.value)
                        .stage_mask(w.stage)
                }));
            }
            let last = i + 1 == plan.submissions.len();
            frame.stats.submitted.push(SubmissionSync {
                lane: sub.lane,
                waits: timeline_waits.iter().map(|&(l, v, _)| (l, v)).collect(),
                signal: value,
                external_waits: if i == 0 { waits.len() } else { 0 },
                external_signals: if last { signals.len() } else { 0 },
            });
            let mut signal_infos = vec![vk::SemaphoreSubmitInfo::default()
                .semaphore(self.timelines[sub.lane])
                .value(value)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
            if last {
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
        self.finish_frame(frame, assigned.last().copied(), false);
        Ok(())
    }

    /// Checks the graph against the plan, takes this frame's slot (waiting
    /// for the frame that used it last) and binds every resource.
    fn begin_frame(&mut self, graph: &mut FrameGraph<'_>, plan: &Plan) -> Result<Frame> {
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
        let si = (self.frame % self.slots.len() as u64) as usize;
        self.retire_slot(si)?;
        self.retire_unused();
        self.slots[si].keep_alive.append(&mut graph.keep_alive);

        // Bind every resource index to a Vulkan object.
        let mut physical: Vec<Option<Physical>> = vec![None; graph.resources.len()];
        let mut transient_bytes = 0;
        let mut claimed = vec![false; self.pool.len()];
        if let Some(entry) = self.claim_images(plan, &mut claimed)? {
            transient_bytes += self.pool[entry].bytes();
            let images = plan
                .transients
                .iter()
                .filter(|t| matches!(t, Transient::Image { .. }));
            for (t, p) in images.zip(&self.pool[entry].physical) {
                physical[t.resource() as usize] = Some(*p);
            }
        }
        for t in &plan.transients {
            if let Some((entry, p)) = self.claim_buffer(t, &mut claimed)? {
                transient_bytes += self.pool[entry].bytes();
                physical[t.resource() as usize] = Some(p);
            }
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
            submitted: Vec::with_capacity(plan.submissions.len()),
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
        Ok(Frame {
            slot: si,
            physical,
            stats,
            timestamps_valid,
        })
    }

    /// Records one submission's passes (barriers, timestamps, labels and the
    /// passes' own commands) and its end barriers into `cmd`.
    fn record_submission(
        &mut self,
        frame: &mut Frame,
        graph: &mut FrameGraph<'_>,
        plan: &Plan,
        sub: &Submission,
        cmd: vk::CommandBuffer,
    ) -> Result<()> {
        let si = frame.slot;
        let device = self.gpu.device().clone();
        let gpu = self.gpu.clone();
        for &pi in &sub.passes {
            let pp = &plan.passes[pi];
            self.begin_label(cmd, &pp.name);
            let query_pool = self.slots[si].query_pool;
            let q = pi as u32 * 2;
            if frame.timestamps_valid[pi] {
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
            super::barriers::record_barriers(&gpu, cmd, &pp.barriers, &frame.physical);
            let accesses = graph.passes[pp.decl].accesses.clone();
            if let Some(f) = graph.passes[pp.decl].record.take() {
                let slot = &mut self.slots[si];
                let mut backend = ExecContext {
                    gpu: &self.gpu,
                    cmd,
                    pass: &pp.name,
                    graph_id: graph.id,
                    accesses: &accesses,
                    physical: &frame.physical,
                    views: &mut slot.views,
                    descriptor_pools: &mut slot.descriptor_pools,
                    descriptor_pool_in_use: &mut slot.descriptor_pool_in_use,
                    keep_alive: &mut slot.keep_alive,
                    samplers: self.samplers,
                };
                f(&mut PassContext::new(&mut backend))?;
            }
            if frame.timestamps_valid[pi] {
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
        super::barriers::record_barriers(&gpu, cmd, &sub.end_barriers, &frame.physical);
        Ok(())
    }

    /// Marks the slot as in use until `exit` (lane, timeline value) and
    /// moves on to the next frame.
    fn finish_frame(&mut self, frame: Frame, exit: Option<(usize, u64)>, engine_submits: bool) {
        let si = frame.slot;
        self.slots[si].done = exit;
        self.slots[si].engine_submits = engine_submits;
        self.slots[si].frame_number = self.frame;
        if exit.is_some() {
            self.previous_exit_recorded = engine_submits;
        }
        self.slots[si].pending = Some(frame.stats);
        self.slots[si].timestamps_valid = frame.timestamps_valid;
        self.previous_exit = exit.or(self.previous_exit);
        self.frame += 1;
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
