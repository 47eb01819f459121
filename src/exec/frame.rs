//! One frame: bind the plan's resources to Vulkan objects, record each
//! submission with its barriers, timestamps and labels, and submit on the
//! lanes' timelines.

use super::context::ExecContext;
use super::pool::Physical;
use super::stats::{ExternalSignal, ExternalWait, FrameStats, PassTiming};
use super::FRAMES_IN_FLIGHT;
use super::{vkr, GraphExecutor};
use crate::graph::{FrameGraph, Origin, PassContext, Plan, ResourceKind};
use crate::{Error, Result};
use ash::vk;

impl GraphExecutor {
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
                super::barriers::record_barriers(&gpu, cmd, &pp.barriers, &physical);
                let accesses = graph.passes[pp.decl].accesses.clone();
                if let Some(f) = graph.passes[pp.decl].record.take() {
                    let slot = &mut self.slots[si];
                    let mut backend = ExecContext {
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
                    if let Err(e) = f(&mut PassContext::new(&mut backend)) {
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
            super::barriers::record_barriers(&gpu, cmd, &sub.end_barriers, &physical);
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
