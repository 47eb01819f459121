//! Transient images placed by the plan's memory regions: one allocation
//! for every region of a plan, each image bound at its region's offset.

use super::memory::{allocate_bound, create_unbound_image};
use super::Gpu;
use crate::base::ImageDesc;
use crate::error::{Error, Result};
use ash::vk;
use gpu_allocator::vulkan::Allocation;
use gpu_allocator::MemoryLocation;
use std::collections::BTreeMap;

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
    // One allocation for every region where the images share a memory
    // type; otherwise one for each image.
    let common = requirements
        .iter()
        .fold(!0u32, |bits, r| bits & r.memory_type_bits);
    let groups: Vec<Vec<usize>> = if common != 0 {
        vec![(0..images.len()).collect()]
    } else {
        (0..images.len()).map(|k| vec![k]).collect()
    };
    let mut allocations = Vec::with_capacity(groups.len());
    for group in &groups {
        match allocate_group(gpu, images, &created, &requirements, group) {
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
    Ok((created, allocations))
}

/// One allocation for the images `group` indexes: their regions back to
/// back, each as large and as aligned as its largest occupant, and each
/// image bound at its region's offset.
fn allocate_group(
    gpu: &Gpu,
    images: &[PlacedImage<'_>],
    created: &[vk::Image],
    requirements: &[vk::MemoryRequirements],
    group: &[usize],
) -> Result<Allocation> {
    // region -> (size, alignment), then region -> offset, in region order.
    let mut regions: BTreeMap<usize, (u64, u64)> = BTreeMap::new();
    for &k in group {
        let r = &requirements[k];
        let e = regions.entry(images[k].region).or_insert((0, 1));
        e.0 = e.0.max(r.size);
        e.1 = e.1.max(r.alignment.max(1));
    }
    let mut offsets: BTreeMap<usize, u64> = BTreeMap::new();
    let mut end = 0u64;
    for (&region, &(size, align)) in &regions {
        let offset = end.div_ceil(align) * align;
        offsets.insert(region, offset);
        end = offset + size;
    }
    let whole = vk::MemoryRequirements {
        size: end.max(1),
        alignment: regions.values().map(|&(_, a)| a).max().unwrap_or(1),
        memory_type_bits: group
            .iter()
            .fold(!0u32, |bits, &k| bits & requirements[k].memory_type_bits),
    };
    let name = match group {
        [k] => images[*k].name,
        _ => "vkao transient images",
    };
    let device = gpu.device();
    allocate_bound(gpu, name, whole, MemoryLocation::GpuOnly, false, |a| {
        for &k in group {
            let offset = a.offset() + offsets[&images[k].region];
            unsafe { device.bind_image_memory(created[k], a.memory(), offset) }.map_err(
                |result| Error::Vulkan {
                    call: "vkBindImageMemory",
                    result,
                },
            )?;
        }
        Ok(())
    })
}
