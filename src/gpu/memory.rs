//! Images and buffers with their memory, destroyed on drop, plus one-shot
//! upload and readback for tests, tools and set-up code.

use super::Gpu;
use crate::base::{Access, BufferDesc, ImageDesc, ImportedBuffer, ImportedImage};
use crate::error::{Error, Result};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// Allocates memory for `requirements` and binds it with `bind`; on failure
/// the memory is freed again, so the caller only destroys its own object.
pub(super) fn allocate_bound(
    gpu: &Gpu,
    name: &str,
    requirements: vk::MemoryRequirements,
    location: MemoryLocation,
    linear: bool,
    bind: impl FnOnce(&Allocation) -> Result<()>,
) -> Result<Allocation> {
    let allocation = gpu
        .lock_allocator()?
        .allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })
        .map_err(|source| Error::Allocation {
            what: name.to_owned(),
            source,
        })?;
    if let Err(e) = bind(&allocation) {
        if let Ok(mut a) = gpu.lock_allocator() {
            let _ = a.free(allocation);
        }
        return Err(e);
    }
    gpu.name_memory(unsafe { allocation.memory() });
    Ok(allocation)
}

/// What differs between giving memory to an image and to a buffer.
trait WithMemory: vk::Handle + Copy {
    const BIND_CALL: &'static str;
    fn requirements(self, device: &ash::Device) -> vk::MemoryRequirements;
    /// # Safety
    /// `self` is a live object of `device` without memory.
    unsafe fn bind(self, device: &ash::Device, a: &Allocation) -> ash::prelude::VkResult<()>;
    /// # Safety
    /// `self` is a live object of `device` no command uses.
    unsafe fn destroy(self, device: &ash::Device);
}

impl WithMemory for vk::Image {
    const BIND_CALL: &'static str = "vkBindImageMemory";
    fn requirements(self, device: &ash::Device) -> vk::MemoryRequirements {
        unsafe { device.get_image_memory_requirements(self) }
    }
    unsafe fn bind(self, device: &ash::Device, a: &Allocation) -> ash::prelude::VkResult<()> {
        device.bind_image_memory(self, a.memory(), a.offset())
    }
    unsafe fn destroy(self, device: &ash::Device) {
        device.destroy_image(self, None)
    }
}

impl WithMemory for vk::Buffer {
    const BIND_CALL: &'static str = "vkBindBufferMemory";
    fn requirements(self, device: &ash::Device) -> vk::MemoryRequirements {
        unsafe { device.get_buffer_memory_requirements(self) }
    }
    unsafe fn bind(self, device: &ash::Device, a: &Allocation) -> ash::prelude::VkResult<()> {
        device.bind_buffer_memory(self, a.memory(), a.offset())
    }
    unsafe fn destroy(self, device: &ash::Device) {
        device.destroy_buffer(self, None)
    }
}

/// Gives a fresh `object` its own memory at `location` and its debug name;
/// on failure the object is destroyed, so nothing leaks.
fn with_memory<T: WithMemory>(
    gpu: &Gpu,
    name: &str,
    object: T,
    location: MemoryLocation,
    linear: bool,
) -> Result<(T, Allocation)> {
    let device = gpu.device();
    let requirements = object.requirements(device);
    let bound = allocate_bound(gpu, name, requirements, location, linear, |a| {
        unsafe { object.bind(device, a) }.map_err(|result| Error::Vulkan {
            call: T::BIND_CALL,
            result,
        })
    });
    match bound {
        Ok(allocation) => {
            gpu.set_name(object, name);
            Ok((object, allocation))
        }
        Err(e) => {
            unsafe { object.destroy(device) };
            Err(e)
        }
    }
}

/// Sharing mode and family list for an object used by `families`: one
/// family (or none) is exclusive ownership.
fn sharing(families: &[u32]) -> (vk::SharingMode, &[u32]) {
    if families.len() > 1 {
        (vk::SharingMode::CONCURRENT, families)
    } else {
        (vk::SharingMode::EXCLUSIVE, &[])
    }
}

/// Creates an image without memory.
pub(super) fn create_unbound_image(
    gpu: &Gpu,
    name: &str,
    desc: &ImageDesc,
    usage: vk::ImageUsageFlags,
    concurrent_families: &[u32],
) -> Result<vk::Image> {
    gpu.check_image(name, desc, usage)?;
    let (sharing_mode, families) = sharing(concurrent_families);
    let info = vk::ImageCreateInfo::default()
        .image_type(desc.image_type())
        .format(desc.format)
        .extent(desc.extent)
        .mip_levels(desc.mip_levels)
        .array_layers(desc.array_layers)
        .samples(vk::SampleCountFlags::TYPE_1)
        .tiling(vk::ImageTiling::OPTIMAL)
        .usage(usage)
        .sharing_mode(sharing_mode)
        .queue_family_indices(families)
        .initial_layout(vk::ImageLayout::UNDEFINED);
    unsafe { gpu.device().create_image(&info, None) }.map_err(|result| Error::Vulkan {
        call: "vkCreateImage",
        result,
    })
}

/// Creates an image and binds device memory to it.
pub(crate) fn create_image(
    gpu: &Gpu,
    name: &str,
    desc: &ImageDesc,
    usage: vk::ImageUsageFlags,
    concurrent_families: &[u32],
) -> Result<(vk::Image, Allocation)> {
    let image = create_unbound_image(gpu, name, desc, usage, concurrent_families)?;
    with_memory(gpu, name, image, MemoryLocation::GpuOnly, false)
}

/// Creates a buffer with memory at `location`.
pub(crate) fn create_buffer(
    gpu: &Gpu,
    name: &str,
    size: u64,
    usage: vk::BufferUsageFlags,
    location: MemoryLocation,
    concurrent_families: &[u32],
) -> Result<(vk::Buffer, Allocation)> {
    let (sharing_mode, families) = sharing(concurrent_families);
    let info = vk::BufferCreateInfo::default()
        .size(size.max(1))
        .usage(usage)
        .sharing_mode(sharing_mode)
        .queue_family_indices(families);
    let buffer =
        unsafe { gpu.device().create_buffer(&info, None) }.map_err(|result| Error::Vulkan {
            call: "vkCreateBuffer",
            result,
        })?;
    with_memory(gpu, name, buffer, location, true)
}

/// A device-local image owned by the caller (through vkao's allocator).
///
/// Its memory is shared with the frames that import it through
/// `FrameGraph::import`: dropping the
/// `Image` while such a frame is still on the GPU frees nothing until that
/// frame is done.
pub struct Image {
    memory: Arc<ImageMemory>,
    desc: ImageDesc,
    usage: vk::ImageUsageFlags,
}

/// The Vulkan image and its memory, destroyed when the last user is gone.
struct ImageMemory {
    gpu: Gpu,
    image: vk::Image,
    allocation: Option<Allocation>,
}

impl Drop for ImageMemory {
    fn drop(&mut self) {
        unsafe { self.gpu.device().destroy_image(self.image, None) };
        if let (Some(a), Ok(mut alloc)) = (self.allocation.take(), self.gpu.lock_allocator()) {
            let _ = alloc.free(a);
        }
    }
}

impl std::fmt::Debug for Image {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Image")
            .field("desc", &self.desc)
            .field("usage", &self.usage)
            .finish()
    }
}

impl Image {
    /// A new image; its contents start undefined.
    pub fn new(gpu: &Gpu, name: &str, desc: ImageDesc, usage: vk::ImageUsageFlags) -> Result<Self> {
        let (image, allocation) = create_image(gpu, name, &desc, usage, &[])?;
        Ok(Self {
            memory: Arc::new(ImageMemory {
                gpu: gpu.clone(),
                image,
                allocation: Some(allocation),
            }),
            desc,
            usage,
        })
    }
    /// The Vulkan image.
    pub fn raw(&self) -> vk::Image {
        self.memory.image
    }
    /// Its shape.
    pub fn desc(&self) -> ImageDesc {
        self.desc
    }
    /// Its usage flags.
    pub fn usage(&self) -> vk::ImageUsageFlags {
        self.usage
    }
    /// A share of the image's memory that keeps it alive (a frame in
    /// flight holds one).
    pub(crate) fn keep_alive(&self) -> Arc<dyn std::any::Any + Send + Sync> {
        self.memory.clone()
    }
    /// The import record for a frame graph, given its current state.
    pub fn import(&self, current: Access) -> ImportedImage {
        ImportedImage {
            image: self.memory.image,
            desc: self.desc,
            usage: self.usage,
            current,
            queue_family: self.memory.gpu.graphics_queue().family,
        }
    }

    /// Copies `data` (tightly packed texels of mip 0, all layers) into the
    /// image, which is in `current` and is left in `next`. Waits for the GPU.
    pub fn upload(&self, data: &[u8], current: Access, next: Access) -> Result<()> {
        let region_size = self.mip0_bytes()?;
        if data.len() as u64 != region_size {
            return Err(Error::InvalidInput {
                what: "upload data",
                problem: format!(
                    "{} bytes given, the image's mip 0 holds {region_size}",
                    data.len()
                ),
            });
        }
        let mut staging = Buffer::new(
            &self.memory.gpu,
            "vkao upload staging",
            region_size,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        staging.write(0, data)?;
        one_shot(&self.memory.gpu, |cmd| {
            self.transition(cmd, current, Access::TransferDst);
            let region = self.copy_region();
            unsafe {
                self.memory.gpu.device().cmd_copy_buffer_to_image(
                    cmd,
                    staging.raw(),
                    self.memory.image,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &[region],
                )
            };
            self.transition(cmd, Access::TransferDst, next);
        })
    }

    /// Reads mip 0 (all layers) back; the image is in `current` and stays in
    /// it. Waits for the GPU.
    pub fn download(&self, current: Access) -> Result<Vec<u8>> {
        let size = self.mip0_bytes()?;
        let staging = Buffer::new(
            &self.memory.gpu,
            "vkao readback staging",
            size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        one_shot(&self.memory.gpu, |cmd| {
            self.transition(cmd, current, Access::TransferSrc);
            let region = self.copy_region();
            unsafe {
                self.memory.gpu.device().cmd_copy_image_to_buffer(
                    cmd,
                    self.memory.image,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    staging.raw(),
                    &[region],
                )
            };
            // Make the copy visible to the host read below.
            let b = vk::BufferMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(staging.raw())
                .size(vk::WHOLE_SIZE);
            let dep =
                vk::DependencyInfo::default().buffer_memory_barriers(std::slice::from_ref(&b));
            unsafe { self.memory.gpu.cmd_pipeline_barrier2(cmd, &dep) };
            self.transition(cmd, Access::TransferSrc, current);
        })?;
        Ok(staging.read()?.to_vec())
    }

    fn mip0_bytes(&self) -> Result<u64> {
        let texel = crate::base::format_texel_size(self.desc.format).ok_or_else(|| {
            Error::InvalidInput {
                what: "image format",
                problem: format!(
                    "{:?} has no known texel size for upload or readback",
                    self.desc.format
                ),
            }
        })?;
        let e = self.desc.extent;
        Ok(texel as u64
            * e.width as u64
            * e.height as u64
            * e.depth as u64
            * self.desc.array_layers as u64)
    }

    fn copy_region(&self) -> vk::BufferImageCopy {
        // Copies address one aspect; for depth-stencil that is depth.
        let aspect = if self.desc.aspect().contains(vk::ImageAspectFlags::DEPTH) {
            vk::ImageAspectFlags::DEPTH
        } else {
            self.desc.aspect()
        };
        vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: aspect,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: self.desc.array_layers,
            })
            .image_extent(self.desc.extent)
    }

    fn transition(&self, cmd: vk::CommandBuffer, from: Access, to: Access) {
        let (a, b) = (from.info(), to.info());
        let barrier = vk::ImageMemoryBarrier2::default()
            .src_stage_mask(a.stage | vk::PipelineStageFlags2::ALL_COMMANDS)
            .src_access_mask(if a.writes {
                a.access
            } else {
                vk::AccessFlags2::NONE
            })
            .dst_stage_mask(b.stage | vk::PipelineStageFlags2::ALL_COMMANDS)
            .dst_access_mask(b.access)
            .old_layout(a.layout)
            .new_layout(b.layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(self.memory.image)
            .subresource_range(vk::ImageSubresourceRange {
                aspect_mask: self.desc.aspect(),
                base_mip_level: 0,
                level_count: vk::REMAINING_MIP_LEVELS,
                base_array_layer: 0,
                layer_count: vk::REMAINING_ARRAY_LAYERS,
            });
        let dep =
            vk::DependencyInfo::default().image_memory_barriers(std::slice::from_ref(&barrier));
        unsafe { self.memory.gpu.cmd_pipeline_barrier2(cmd, &dep) };
    }
}

/// A buffer owned by the caller.
pub struct Buffer {
    gpu: Gpu,
    buffer: vk::Buffer,
    size: u64,
    usage: vk::BufferUsageFlags,
    allocation: Option<Allocation>,
}

impl std::fmt::Debug for Buffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Buffer")
            .field("size", &self.size)
            .field("usage", &self.usage)
            .finish()
    }
}

impl Buffer {
    /// A new buffer in `location` (host-visible locations are mapped).
    pub fn new(
        gpu: &Gpu,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Self> {
        if size == 0 {
            return Err(Error::InvalidInput {
                what: "buffer size",
                problem: format!("'{name}' has size 0; give at least one byte"),
            });
        }
        let (buffer, allocation) = create_buffer(gpu, name, size, usage, location, &[])?;
        Ok(Self {
            gpu: gpu.clone(),
            buffer,
            size,
            usage,
            allocation: Some(allocation),
        })
    }
    /// The Vulkan buffer.
    pub fn raw(&self) -> vk::Buffer {
        self.buffer
    }
    /// Size in bytes.
    pub fn size(&self) -> u64 {
        self.size
    }
    /// The import record for a frame graph.
    pub fn import(&self, current: Access) -> ImportedBuffer {
        ImportedBuffer {
            buffer: self.buffer,
            desc: BufferDesc { size: self.size },
            usage: self.usage,
            current,
            queue_family: self.gpu.graphics_queue().family,
        }
    }
    /// Writes bytes at `offset` of a host-visible buffer.
    pub fn write(&mut self, offset: u64, data: &[u8]) -> Result<()> {
        let size = self.size;
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or(Error::InvalidInput {
                what: "buffer",
                problem: "it is not host-visible; create it with MemoryLocation::CpuToGpu".into(),
            })?;
        let end = offset
            .checked_add(data.len() as u64)
            .filter(|&e| e <= size)
            .ok_or_else(|| Error::InvalidInput {
                what: "buffer write",
                problem: format!(
                    "{} bytes at {offset} overrun the {size}-byte buffer",
                    data.len()
                ),
            })?;
        slice[offset as usize..end as usize].copy_from_slice(data);
        Ok(())
    }
    /// The contents of a host-visible buffer.
    pub fn read(&self) -> Result<&[u8]> {
        let size = self.size as usize;
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..size.min(s.len())])
            .ok_or(Error::InvalidInput {
                what: "buffer",
                problem: "it is not host-visible; create it with MemoryLocation::GpuToCpu".into(),
            })
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        unsafe { self.gpu.device().destroy_buffer(self.buffer, None) };
        if let (Some(a), Ok(mut alloc)) = (self.allocation.take(), self.gpu.lock_allocator()) {
            let _ = alloc.free(a);
        }
    }
}

/// Records `f` into a fresh command buffer on the graphics queue, submits it
/// and waits. For set-up and tests, never for per-frame work.
pub fn one_shot(gpu: &Gpu, f: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
    let device = gpu.device();
    let q = gpu.graphics_queue();
    let pool_info = vk::CommandPoolCreateInfo::default()
        .queue_family_index(q.family)
        .flags(vk::CommandPoolCreateFlags::TRANSIENT);
    let pool = unsafe { device.create_command_pool(&pool_info, None) }.map_err(|result| {
        Error::Vulkan {
            call: "vkCreateCommandPool",
            result,
        }
    })?;
    gpu.set_name(pool, "vkao one-shot command pool");
    let result = (|| {
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        let cmd =
            unsafe { device.allocate_command_buffers(&alloc) }.map_err(|result| Error::Vulkan {
                call: "vkAllocateCommandBuffers",
                result,
            })?[0];
        gpu.set_name(cmd, "vkao one-shot command buffer");
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        unsafe { device.begin_command_buffer(cmd, &begin) }.map_err(|result| Error::Vulkan {
            call: "vkBeginCommandBuffer",
            result,
        })?;
        f(cmd);
        unsafe { device.end_command_buffer(cmd) }.map_err(|result| Error::Vulkan {
            call: "vkEndCommandBuffer",
            result,
        })?;
        let fence = unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }.map_err(
            |result| Error::Vulkan {
                call: "vkCreateFence",
                result,
            },
        )?;
        gpu.set_name(fence, "vkao one-shot fence");
        let cmd_info = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmd_info)];
        let r = gpu.submit(q.queue, &submit, fence).and_then(|_| {
            unsafe { device.wait_for_fences(&[fence], true, u64::MAX) }.map_err(|result| {
                Error::Vulkan {
                    call: "vkWaitForFences",
                    result,
                }
            })
        });
        unsafe { device.destroy_fence(fence, None) };
        r
    })();
    unsafe { device.destroy_command_pool(pool, None) };
    result
}
