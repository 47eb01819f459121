//! The executor's side of a pass's recording: declared handles resolved to
//! Vulkan objects, per-frame views, descriptor sets, checked dispatches.

use super::pool::Physical;
use super::slot::ViewKey;
use super::vkr;
use crate::base::{format_aspect, Access, ImageDesc, Subresources};
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::graph::{AccessDecl, Binding, BufferHandle, ComputeShader, ImageHandle, RecordBackend};
use crate::shader::reflect::DescriptorKind;
use ash::vk;
use std::any::Any;
use std::collections::HashMap;
use std::sync::Arc;

/// One pass's view of the frame while it records.
pub(super) struct ExecContext<'r> {
    pub(super) gpu: &'r Gpu,
    pub(super) cmd: vk::CommandBuffer,
    pub(super) pass: &'r str,
    pub(super) graph_id: u64,
    pub(super) accesses: &'r [AccessDecl],
    pub(super) physical: &'r [Option<Physical>],
    pub(super) views: &'r mut HashMap<ViewKey, vk::ImageView>,
    pub(super) descriptor_pools: &'r mut Vec<vk::DescriptorPool>,
    pub(super) descriptor_pool_in_use: &'r mut usize,
    pub(super) keep_alive: &'r mut Vec<Arc<dyn Any + Send + Sync>>,
    pub(super) samplers: [vk::Sampler; 2],
}

impl RecordBackend for ExecContext<'_> {
    fn device(&self) -> &ash::Device {
        self.gpu.device()
    }
    fn command_buffer(&self) -> vk::CommandBuffer {
        self.cmd
    }
    fn pass_name(&self) -> &str {
        self.pass
    }
    /// The image behind a declared handle.
    fn image(&self, h: ImageHandle) -> Result<vk::Image> {
        self.declared(h.graph, h.index)?;
        match self.physical.get(h.index as usize).copied().flatten() {
            Some(Physical::Image { image, .. }) => Ok(image),
            _ => Err(self.err(format!("resource #{} is not an image", h.index))),
        }
    }
    /// The shape of a declared image.
    fn image_desc(&self, h: ImageHandle) -> Result<ImageDesc> {
        self.declared(h.graph, h.index)?;
        match self.physical.get(h.index as usize).copied().flatten() {
            Some(Physical::Image { desc, .. }) => Ok(desc),
            _ => Err(self.err(format!("resource #{} is not an image", h.index))),
        }
    }
    /// The buffer behind a declared handle.
    fn buffer(&self, h: BufferHandle) -> Result<vk::Buffer> {
        self.declared(h.graph, h.index)?;
        match self.physical.get(h.index as usize).copied().flatten() {
            Some(Physical::Buffer { buffer, .. }) => Ok(buffer),
            _ => Err(self.err(format!("resource #{} is not a buffer", h.index))),
        }
    }
    fn keep_alive(&mut self, obj: Arc<dyn Any + Send + Sync>) {
        self.keep_alive.push(obj);
    }
    /// A view of part of a declared image (created once per frame and
    /// destroyed when the frame is done). Depth formats get a depth view.
    fn image_view(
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
    /// Binds `bindings` to set 0 of `pipeline` (checked against its
    /// reflection and against this pass's declared accesses), pushes
    /// `push_constants` and dispatches `groups` workgroups.
    fn dispatch(
        &mut self,
        pipeline: &dyn ComputeShader,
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
            device.cmd_bind_pipeline(
                self.cmd,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.pipeline(),
            );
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
            .shaders()
            .count_use(pipeline.name(), pipeline.specialization());
        Ok(())
    }
    fn count_shader_use(&mut self, module: &str, specialization: &str) {
        self.gpu.shaders().count_use(module, specialization);
    }
}

impl ExecContext<'_> {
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
}
