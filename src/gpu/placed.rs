//! Transient images placed by the plan's memory regions: one allocation
//! for every region of a plan, each image bound at its region's offset.

use super::memory::{allocate_bound, create_unbound_image};
use super::Gpu;
use crate::base::ImageDesc;
use crate::error::{Error, Result};
use ash::vk;
use gpu_allocator::vulkan::Allocation;
use gpu_allocator::MemoryLocation;

/// One image of [`create_placed_images`].
pub(crate) struct PlacedImage<'a> {
    pub(crate) name: &'a str,
    pub(crate) desc: ImageDesc,
    pub(crate) usage: vk::ImageUsageFlags,
    pub(crate) concurrent_families: &'a [u32],
    /// The memory region it takes turns in; images of one region alias.
    pub(crate) region: usize,
}

/// Creates images that share memory by region: one allocation holds every
/// region back to back, each as large and as aligned as its largest
/// occupant needs, and every image is bound at its region's offset. Where
/// the images have no memory type in common, each gets memory of its own
/// (sharing is then only lost, never wrong). On failure nothing is left.
pub(crate) fn create_placed_images(
    gpu: &Gpu,
    images: &[PlacedImage<'_>],
) -> Result<(Vec<vk::Image>, Vec<Allocation>)> {
    let device = gpu.device();
    let mut created: Vec<vk::Image> = Vec::with_capacity(images.len());
    let destroy = |created: &[vk::Image]| {
        for &i in created {
            unsafe { device.destroy_image(i, None) };
        }
    };
    for im in images {
        match create_unbound_image(gpu, im.name, &im.desc, im.usage, im.concurrent_families) {
            Ok(i) => created.push(i),
            Err(e) => {
                destroy(&created);
                return Err(e);
            }
        }
    }
    let requirements: Vec<vk::MemoryRequirements> = created
        .iter()
        .map(|&i| unsafe { device.get_image_memory_requirements(i) })
        .collect();
    let common = requirements
        .iter()
        .fold(!0u32, |bits, r| bits & r.memory_type_bits);
    if common == 0 {
        let mut allocations = Vec::with_capacity(images.len());
        for (k, im) in images.iter().enumerate() {
            let image = created[k];
            let bound = allocate_bound(
                gpu,
                im.name,
                requirements[k],
                MemoryLocation::GpuOnly,
                false,
                |a| {
                    unsafe { device.bind_image_memory(image, a.memory(), a.offset()) }.map_err(
                        |result| Error::Vulkan {
                            call: "vkBindImageMemory",
                            result,
                        },
                    )
                },
            );
            match bound {
                Ok(a) => allocations.push(a),
                Err(e) => {
                    if let Ok(mut alloc) = gpu.lock_allocator() {
                        for a in allocations {
                            let _ = alloc.free(a);
                        }
                    }
                    destroy(&created);
                    return Err(e);
                }
            }
        }
        for (im, &image) in images.iter().zip(&created) {
            gpu.set_name(image, im.name);
        }
        return Ok((created, allocations));
    }
    let regions = images.iter().map(|i| i.region + 1).max().unwrap_or(0);
    let mut size = vec![0u64; regions];
    let mut align = vec![1u64; regions];
    for (im, r) in images.iter().zip(&requirements) {
        size[im.region] = size[im.region].max(r.size);
        align[im.region] = align[im.region].max(r.alignment.max(1));
    }
    let mut offsets = vec![0u64; regions];
    let mut end = 0u64;
    for k in 0..regions {
        offsets[k] = end.div_ceil(align[k]) * align[k];
        end = offsets[k] + size[k];
    }
    let whole = vk::MemoryRequirements {
        size: end.max(1),
        alignment: align.iter().copied().max().unwrap_or(1),
        memory_type_bits: common,
    };
    let bound = allocate_bound(
        gpu,
        "vkao transient images",
        whole,
        MemoryLocation::GpuOnly,
        false,
        |a| {
            for (im, &image) in images.iter().zip(&created) {
                unsafe {
                    device.bind_image_memory(image, a.memory(), a.offset() + offsets[im.region])
                }
                .map_err(|result| Error::Vulkan {
                    call: "vkBindImageMemory",
                    result,
                })?;
            }
            Ok(())
        },
    );
    match bound {
        Ok(a) => {
            for (im, &image) in images.iter().zip(&created) {
                gpu.set_name(image, im.name);
            }
            Ok((created, vec![a]))
        }
        Err(e) => {
            destroy(&created);
            Err(e)
        }
    }
}
