//! The transient pool: images and buffers kept across frames and handed to
//! every plan transient of the same shape, freed after a few unused frames
//! or at once by [`GraphExecutor::trim`].

use super::{GraphExecutor, RETIRE_AFTER_FRAMES};
use crate::base::ImageDesc;
use crate::error::Result;
use crate::graph::Transient;
use ash::vk;
use gpu_allocator::vulkan::Allocation;

#[derive(Clone, Copy)]
pub(super) enum Physical {
    Image { image: vk::Image, desc: ImageDesc },
    Buffer { buffer: vk::Buffer },
}

#[derive(Clone, PartialEq, Eq, Hash)]
pub(super) enum PoolKey {
    Image(ImageDesc, vk::ImageUsageFlags, Vec<u32>),
    Buffer(u64, vk::BufferUsageFlags, Vec<u32>),
}

pub(super) struct PoolEntry {
    pub(super) key: PoolKey,
    pub(super) physical: Physical,
    pub(super) allocation: Option<Allocation>,
    pub(super) last_used: u64,
}

impl GraphExecutor {
    pub(super) fn claim(
        &mut self,
        t: &Transient,
        claimed: &mut Vec<bool>,
    ) -> Result<(usize, Physical)> {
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

    pub(super) fn destroy_entry(&self, mut e: PoolEntry) {
        let d = self.gpu.device();
        match e.physical {
            Physical::Image { image, .. } => unsafe { d.destroy_image(image, None) },
            Physical::Buffer { buffer, .. } => unsafe { d.destroy_buffer(buffer, None) },
        }
        if let (Some(a), Ok(mut alloc)) = (e.allocation.take(), self.gpu.lock_allocator()) {
            let _ = alloc.free(a);
        }
    }

    /// Frees every pooled transient the last frame did not use, and returns
    /// the bytes given back.
    ///
    /// The pool keeps each image and buffer a frame used for the frames
    /// after it, so a graph that changes shape now and then reuses them;
    /// one unused for 8 frames is freed on its own. After a resize, or
    /// when a technique is switched off, the old sizes will not come back:
    /// call this once the first frame at the new size has executed, and
    /// their memory returns now. Waits for the frames before the last
    /// (those that may still use what it frees), not for the last one; a
    /// frame recorded into an engine's command buffer must have been
    /// submitted by then.
    pub fn trim(&mut self) -> Result<u64> {
        let Some(last) = self.frame.checked_sub(1) else {
            return Ok(0);
        };
        let slots = self.slots.len() as u64;
        for back in 1..slots {
            if let Some(f) = last.checked_sub(back) {
                self.retire_slot((f % slots) as usize)?;
            }
        }
        let (unused, keep): (Vec<PoolEntry>, Vec<PoolEntry>) = std::mem::take(&mut self.pool)
            .into_iter()
            .partition(|e| e.last_used < last);
        self.pool = keep;
        let mut freed = 0;
        for e in unused {
            freed += e.allocation.as_ref().map_or(0, |a| a.size());
            self.destroy_entry(e);
        }
        Ok(freed)
    }

    /// Frees transients no frame has used for a while. The slot wait before
    /// this frame guarantees frames up to `frame - FRAMES_IN_FLIGHT` are done.
    pub(super) fn retire_unused(&mut self) {
        let frame = self.frame;
        let (old, keep): (Vec<PoolEntry>, Vec<PoolEntry>) = std::mem::take(&mut self.pool)
            .into_iter()
            .partition(|e| frame.saturating_sub(e.last_used) >= RETIRE_AFTER_FRAMES);
        self.pool = keep;
        for e in old {
            self.destroy_entry(e);
        }
    }
}
