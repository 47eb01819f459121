//! The transient pool: a plan's transient images, bound to memory as its
//! placement says (images whose lifetimes do not overlap at the same
//! bytes), and its buffers, kept across frames for every plan of the same
//! shape and freed after a few unused frames or at once by
//! [`GraphExecutor::trim`].

use super::{GraphExecutor, RETIRE_AFTER_FRAMES};
use crate::base::ImageDesc;
use crate::error::Result;
use crate::graph::{Plan, Transient};
use ash::vk;
use gpu_allocator::vulkan::Allocation;

#[derive(Clone, Copy)]
pub(super) enum Physical {
    Image { image: vk::Image, desc: ImageDesc },
    Buffer { buffer: vk::Buffer },
}

/// One transient image of a plan's placement: its shape and its region.
#[derive(Clone, PartialEq, Eq, Hash)]
pub(super) struct PlacedKey {
    desc: ImageDesc,
    usage: vk::ImageUsageFlags,
    families: Vec<u32>,
    region: usize,
}

/// What a pool entry can stand in for: a plan's transient images placed
/// in their regions (reused only by a plan with the same placement), or
/// one buffer.
#[derive(Clone, PartialEq, Eq, Hash)]
pub(super) enum PoolKey {
    Images(Vec<PlacedKey>),
    Buffer(u64, vk::BufferUsageFlags, Vec<u32>),
}

pub(super) struct PoolEntry {
    pub(super) key: PoolKey,
    /// One per image of the key, or the buffer.
    pub(super) physical: Vec<Physical>,
    pub(super) allocations: Vec<Allocation>,
    pub(super) last_used: u64,
}

impl PoolEntry {
    pub(super) fn bytes(&self) -> u64 {
        self.allocations.iter().map(Allocation::size).sum()
    }
}

impl GraphExecutor {
    /// An unclaimed entry for `key`, marked claimed and used this frame.
    fn reuse(&mut self, key: &PoolKey, claimed: &mut [bool]) -> Option<usize> {
        let i = self
            .pool
            .iter()
            .enumerate()
            .position(|(i, e)| &e.key == key && !claimed.get(i).copied().unwrap_or(false))?;
        claimed[i] = true;
        self.pool[i].last_used = self.frame;
        Some(i)
    }

    fn keep(&mut self, entry: PoolEntry, claimed: &mut Vec<bool>) -> usize {
        self.pool.push(entry);
        claimed.push(true);
        self.pool.len() - 1
    }

    /// The plan's transient images, in `plan.transients` order, bound to
    /// the memory its placement gives them; `None` when it has none.
    pub(super) fn claim_images(
        &mut self,
        plan: &Plan,
        claimed: &mut Vec<bool>,
    ) -> Result<Option<usize>> {
        let images: Vec<(&str, PlacedKey)> = plan
            .transients
            .iter()
            .filter_map(|t| match t {
                Transient::Image {
                    resource,
                    name,
                    desc,
                    usage,
                    concurrent_families,
                } => Some((
                    name.as_str(),
                    PlacedKey {
                        desc: *desc,
                        usage: *usage,
                        families: concurrent_families.clone(),
                        // An image the plan left unplaced gets a region of its own.
                        region: plan
                            .region_of(*resource)
                            .unwrap_or(plan.memory.len() + *resource as usize),
                    },
                )),
                Transient::Buffer { .. } => None,
            })
            .collect();
        if images.is_empty() {
            return Ok(None);
        }
        let key = PoolKey::Images(images.iter().map(|(_, k)| k.clone()).collect());
        if let Some(i) = self.reuse(&key, claimed) {
            return Ok(Some(i));
        }
        let names: Vec<String> = images
            .iter()
            .map(|(n, _)| format!("vkao transient '{n}'"))
            .collect();
        let placed: Vec<crate::gpu::PlacedImage<'_>> = images
            .iter()
            .zip(&names)
            .map(|((_, k), name)| crate::gpu::PlacedImage {
                name,
                desc: k.desc,
                usage: k.usage,
                concurrent_families: &k.families,
                region: k.region,
            })
            .collect();
        let (made, allocations) = crate::gpu::create_placed_images(&self.gpu, &placed)?;
        let physical = made
            .into_iter()
            .zip(&images)
            .map(|(image, (_, k))| Physical::Image {
                image,
                desc: k.desc,
            })
            .collect();
        let entry = PoolEntry {
            key,
            physical,
            allocations,
            last_used: self.frame,
        };
        Ok(Some(self.keep(entry, claimed)))
    }

    pub(super) fn claim_buffer(
        &mut self,
        t: &Transient,
        claimed: &mut Vec<bool>,
    ) -> Result<Option<(usize, Physical)>> {
        let Transient::Buffer {
            name,
            size,
            usage,
            concurrent_families,
            ..
        } = t
        else {
            return Ok(None);
        };
        let key = PoolKey::Buffer(*size, *usage, concurrent_families.clone());
        if let Some(i) = self.reuse(&key, claimed) {
            return Ok(Some((i, self.pool[i].physical[0])));
        }
        let (buffer, allocation) = crate::gpu::create_buffer_raw(
            &self.gpu,
            &format!("vkao transient '{name}'"),
            *size,
            *usage,
            gpu_allocator::MemoryLocation::GpuOnly,
            concurrent_families,
        )?;
        let physical = Physical::Buffer { buffer };
        let entry = PoolEntry {
            key,
            physical: vec![physical],
            allocations: vec![allocation],
            last_used: self.frame,
        };
        Ok(Some((self.keep(entry, claimed), physical)))
    }

    pub(super) fn destroy_entry(&self, e: PoolEntry) {
        let d = self.gpu.device();
        for p in &e.physical {
            match *p {
                Physical::Image { image, .. } => unsafe { d.destroy_image(image, None) },
                Physical::Buffer { buffer, .. } => unsafe { d.destroy_buffer(buffer, None) },
            }
        }
        if let Ok(mut alloc) = self.gpu.lock_allocator() {
            for a in e.allocations {
                let _ = alloc.free(a);
            }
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
            freed += e.bytes();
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
