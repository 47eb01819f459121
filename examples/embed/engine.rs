//! The engine vkao is embedded in: its instance, device, queue, allocator,
//! images and buffers, and its own G-buffer and lighting pipelines, all
//! made and destroyed by the engine itself.

use crate::cli;
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme, Allocator};
use gpu_allocator::MemoryLocation;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use vkao::graph::{Access, ImageDesc, ImportedImage};

/// The engine's frame size.
pub(crate) const W: u32 = 640;
pub(crate) const H: u32 = 360;

pub(crate) type Res<T> = Result<T, String>;

pub(crate) fn vkerr(call: &'static str) -> impl Fn(vk::Result) -> String {
    move |r| format!("{call}: {r}")
}

/// Messages the engine's own messenger saw (the layer reports to it).
pub(crate) static ENGINE_MESSAGES: AtomicU32 = AtomicU32::new(0);

pub(crate) unsafe extern "system" fn engine_messenger(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _user: *mut std::ffi::c_void,
) -> vk::Bool32 {
    let loud = vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
        | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING;
    if severity.intersects(loud) {
        ENGINE_MESSAGES.fetch_add(1, Ordering::SeqCst);
        if let Some(d) = unsafe { data.as_ref() }.filter(|d| !d.p_message.is_null()) {
            let msg = unsafe { std::ffi::CStr::from_ptr(d.p_message) };
            // A panic here would unwind into the Vulkan loader.
            cli::complain("engine validation", msg.to_string_lossy());
        }
    }
    vk::FALSE
}

/// Everything the engine owns.
pub(crate) struct Engine {
    pub(crate) entry: ash::Entry,
    pub(crate) instance: ash::Instance,
    pub(crate) debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub(crate) physical: vk::PhysicalDevice,
    pub(crate) device: ash::Device,
    pub(crate) family: u32,
    pub(crate) queue: vk::Queue,
    pub(crate) allocator: Arc<Mutex<Allocator>>,
    /// What the device was created with, for vkao to check.
    pub(crate) enabled: vkao::gpu::EnabledFeatures,
    pub(crate) pool: vk::CommandPool,
    /// The engine's lock around its queue: its own submissions take it,
    /// and vkao takes it through `ExternalDevice::queue_lock`.
    pub(crate) queue_lock: Arc<Mutex<()>>,
}

impl Engine {
    pub(crate) fn new() -> Res<Self> {
        let entry = unsafe { ash::Entry::load() }.map_err(|e| format!("no Vulkan loader: {e}"))?;
        let has_layer = unsafe { entry.enumerate_instance_layer_properties() }
            .unwrap_or_default()
            .iter()
            .any(|l| {
                l.layer_name_as_c_str()
                    .is_ok_and(|n| n == c"VK_LAYER_KHRONOS_validation")
            });
        let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
        let exts = [ash::ext::debug_utils::NAME.as_ptr()];
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let app = vk::ApplicationInfo::default()
            .application_name(c"embed example engine")
            .api_version(vk::API_VERSION_1_3);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_extension_names(&exts);
        if has_layer {
            info = info.enabled_layer_names(&layers).push_next(&mut features);
        }
        let instance =
            unsafe { entry.create_instance(&info, None) }.map_err(vkerr("vkCreateInstance"))?;
        let debug = has_layer.then(|| {
            let d = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                        | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::GENERAL,
                )
                .pfn_user_callback(Some(engine_messenger));
            let m = unsafe { d.create_debug_utils_messenger(&info, None) }
                .unwrap_or(vk::DebugUtilsMessengerEXT::null());
            (d, m)
        });
        let physical = *unsafe { instance.enumerate_physical_devices() }
            .map_err(vkerr("vkEnumeratePhysicalDevices"))?
            .first()
            .ok_or("no Vulkan device")?;
        let family = unsafe { instance.get_physical_device_queue_family_properties(physical) }
            .iter()
            .position(|f| {
                f.queue_flags
                    .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
            })
            .ok_or("no graphics+compute queue family")? as u32;
        let prio = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(family)
            .queue_priorities(&prio)];
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default().timeline_semaphore(true);
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
            .synchronization2(true)
            .dynamic_rendering(true);
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .push_next(&mut f12)
            .push_next(&mut f13);
        let device = unsafe { instance.create_device(physical, &info, None) }
            .map_err(vkerr("vkCreateDevice"))?;
        // SAFETY: `info` is the create info the device was just made with.
        let enabled = unsafe {
            vkao::gpu::EnabledFeatures::from_device_create_info(vk::API_VERSION_1_3, &info)
        };
        let queue = unsafe { device.get_device_queue(family, 0) };
        let allocator = Allocator::new(&gpu_allocator::vulkan::AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|e| format!("allocator: {e}"))?;
        let pool = unsafe {
            device.create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .queue_family_index(family)
                    .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                None,
            )
        }
        .map_err(vkerr("vkCreateCommandPool"))?;
        Ok(Engine {
            entry,
            instance,
            debug,
            physical,
            device,
            family,
            queue,
            allocator: Arc::new(Mutex::new(allocator)),
            enabled,
            pool,
            queue_lock: Arc::new(Mutex::new(())),
        })
    }

    pub(crate) fn image(
        &self,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> Res<EngineImage> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: W,
                height: H,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .usage(usage);
        let image =
            unsafe { self.device.create_image(&info, None) }.map_err(vkerr("vkCreateImage"))?;
        let req = unsafe { self.device.get_image_memory_requirements(image) };
        let memory = self.allocate(req, MemoryLocation::GpuOnly, false)?;
        unsafe {
            self.device
                .bind_image_memory(image, memory.memory(), memory.offset())
        }
        .map_err(vkerr("vkBindImageMemory"))?;
        let view = unsafe {
            self.device.create_image_view(
                &vk::ImageViewCreateInfo::default()
                    .image(image)
                    .view_type(vk::ImageViewType::TYPE_2D)
                    .format(format)
                    .subresource_range(subresource(aspect)),
                None,
            )
        }
        .map_err(vkerr("vkCreateImageView"))?;
        Ok(EngineImage {
            image,
            view,
            memory: Some(memory),
            format,
            usage,
        })
    }

    pub(crate) fn allocate(
        &self,
        requirements: vk::MemoryRequirements,
        location: MemoryLocation,
        linear: bool,
    ) -> Res<Allocation> {
        self.allocator
            .lock()
            .map_err(|_| "allocator lock poisoned".to_string())?
            .allocate(&AllocationCreateDesc {
                name: "engine",
                requirements,
                location,
                linear,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|e| format!("allocation: {e}"))
    }

    pub(crate) fn buffer(&self, bytes: &[u8], usage: vk::BufferUsageFlags) -> Res<EngineBuffer> {
        let buffer = unsafe {
            self.device.create_buffer(
                &vk::BufferCreateInfo::default()
                    .size(bytes.len().max(4) as u64)
                    .usage(usage),
                None,
            )
        }
        .map_err(vkerr("vkCreateBuffer"))?;
        let req = unsafe { self.device.get_buffer_memory_requirements(buffer) };
        let mut memory = self.allocate(req, MemoryLocation::CpuToGpu, true)?;
        unsafe {
            self.device
                .bind_buffer_memory(buffer, memory.memory(), memory.offset())
        }
        .map_err(vkerr("vkBindBufferMemory"))?;
        memory
            .mapped_slice_mut()
            .ok_or("engine buffer is not host-visible")?[..bytes.len()]
            .copy_from_slice(bytes);
        Ok(EngineBuffer {
            buffer,
            memory: Some(memory),
        })
    }

    pub(crate) fn shader(&self, module: &str) -> Res<vk::ShaderModule> {
        // The engine's shaders: two are vkao's G-buffer modules, reused as
        // bytes; the lighting module is the example's own.
        let bytes = vkao::shader::module(module).map_err(|e| e.to_string())?;
        let words: Vec<u32> = bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        unsafe {
            self.device
                .create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None)
        }
        .map_err(vkerr("vkCreateShaderModule"))
    }

    pub(crate) fn destroy_image(&self, img: &mut EngineImage) {
        unsafe {
            self.device.destroy_image_view(img.view, None);
            self.device.destroy_image(img.image, None);
        }
        if let (Some(m), Ok(mut a)) = (img.memory.take(), self.allocator.lock()) {
            let _ = a.free(m);
        }
    }

    pub(crate) fn destroy_buffer(&self, b: &mut EngineBuffer) {
        unsafe { self.device.destroy_buffer(b.buffer, None) };
        if let (Some(m), Ok(mut a)) = (b.memory.take(), self.allocator.lock()) {
            let _ = a.free(m);
        }
    }
}

pub(crate) struct EngineImage {
    pub(crate) image: vk::Image,
    pub(crate) view: vk::ImageView,
    pub(crate) memory: Option<Allocation>,
    pub(crate) format: vk::Format,
    pub(crate) usage: vk::ImageUsageFlags,
}

impl EngineImage {
    /// The import record for vkao: the image as the engine left it.
    pub(crate) fn for_vkao(&self, current: Access, family: u32) -> ImportedImage {
        ImportedImage {
            image: self.image,
            desc: ImageDesc::new_2d(W, H, self.format),
            usage: self.usage,
            current,
            queue_family: family,
        }
    }
}

pub(crate) struct EngineBuffer {
    pub(crate) buffer: vk::Buffer,
    pub(crate) memory: Option<Allocation>,
}

pub(crate) fn subresource(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// One image barrier of the engine's own command buffers.
#[allow(clippy::too_many_arguments)] // the barrier's fields, named at each call
pub(crate) fn barrier(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    (src_stage, src_access, old): (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
    (dst_stage, dst_access, new): (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
) {
    let b = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(subresource(aspect))];
    unsafe {
        device.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&b),
        )
    };
}

/// The engine's G-buffer pipeline (dynamic rendering, no descriptors).
pub(crate) struct GBufferPipeline {
    pub(crate) layout: vk::PipelineLayout,
    pub(crate) pipeline: vk::Pipeline,
}

pub(crate) fn gbuffer_pipeline(e: &Engine) -> Res<GBufferPipeline> {
    let range = [vk::PushConstantRange {
        stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
        offset: 0,
        size: vkao::shader::interface::gbuffer_vert::Push::SIZE as u32,
    }];
    let layout = unsafe {
        e.device.create_pipeline_layout(
            &vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&range),
            None,
        )
    }
    .map_err(vkerr("vkCreatePipelineLayout"))?;
    let (vs, fs) = (e.shader("gbuffer_vert")?, e.shader("gbuffer_frag")?);
    // Raw view-space normals, perspective, reversed-Z (forward is −z).
    use vkao::shader::interface::gbuffer_frag::spec;
    let (entries, spec_data) = vkao::exec::SpecConstants::new()
        .i32(spec::ENCODING, 0)
        .bool(spec::WORLD_SPACE, false)
        .bool(spec::ORTHOGRAPHIC, false)
        .f32(spec::FORWARD, -1.0)
        .map_entries_and_data();
    let spec = vk::SpecializationInfo::default()
        .map_entries(&entries)
        .data(&spec_data);
    let stages = vkao::scene::gbuffer::shader_stages(vs, fs, &spec);
    // Positions and normals in streams of their own (bindings 0 and 1),
    // each vertex shader location fed by the binding of its number.
    let bindings = [0, 1].map(|binding| vk::VertexInputBindingDescription {
        binding,
        stride: 12,
        input_rate: vk::VertexInputRate::VERTEX,
    });
    let attributes = [0, 1].map(|stream| vk::VertexInputAttributeDescription {
        location: stream,
        binding: stream,
        format: vk::Format::R32G32B32_SFLOAT,
        offset: 0,
    });
    let vertex = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes);
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewports = [vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: W as f32,
        height: H as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    }];
    let scissors = [vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: vk::Extent2D {
            width: W,
            height: H,
        },
    }];
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewports(&viewports)
        .scissors(&scissors);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .cull_mode(vk::CullModeFlags::NONE)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(vk::CompareOp::GREATER);
    let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA)];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
    let color_formats = [vk::Format::R16G16B16A16_SFLOAT];
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(&color_formats)
        .depth_attachment_format(vk::Format::D32_SFLOAT);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .layout(layout)
        .push_next(&mut rendering);
    let pipeline = unsafe {
        e.device
            .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
    }
    .map_err(|(_, r)| format!("vkCreateGraphicsPipelines: {r}"))?[0];
    unsafe {
        e.device.destroy_shader_module(vs, None);
        e.device.destroy_shader_module(fs, None);
    }
    Ok(GBufferPipeline { layout, pipeline })
}

/// The engine's lighting pass: a compute pipeline and its descriptor set.
pub(crate) struct LightingPipeline {
    pub(crate) set_layout: vk::DescriptorSetLayout,
    pub(crate) layout: vk::PipelineLayout,
    pub(crate) pipeline: vk::Pipeline,
    pub(crate) pool: vk::DescriptorPool,
    pub(crate) set: vk::DescriptorSet,
    pub(crate) sampler: vk::Sampler,
}

pub(crate) fn lighting_pipeline(
    e: &Engine,
    normals: &EngineImage,
    ao: &EngineImage,
    lit: &EngineImage,
) -> Res<LightingPipeline> {
    let d = &e.device;
    let binding = |b: u32, ty: vk::DescriptorType| {
        vk::DescriptorSetLayoutBinding::default()
            .binding(b)
            .descriptor_type(ty)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
    };
    let bindings = [
        binding(0, vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
        binding(1, vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
        binding(2, vk::DescriptorType::STORAGE_IMAGE),
    ];
    let set_layout = unsafe {
        d.create_descriptor_set_layout(
            &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
            None,
        )
    }
    .map_err(vkerr("vkCreateDescriptorSetLayout"))?;
    let range = [vk::PushConstantRange {
        stage_flags: vk::ShaderStageFlags::COMPUTE,
        offset: 0,
        size: vkao::shader::interface::engine_lighting::Push::SIZE as u32,
    }];
    let set_layouts = [set_layout];
    let layout = unsafe {
        d.create_pipeline_layout(
            &vk::PipelineLayoutCreateInfo::default()
                .set_layouts(&set_layouts)
                .push_constant_ranges(&range),
            None,
        )
    }
    .map_err(vkerr("vkCreatePipelineLayout"))?;
    let module = e.shader("engine_lighting")?;
    let stage = vk::PipelineShaderStageCreateInfo::default()
        .stage(vk::ShaderStageFlags::COMPUTE)
        .module(module)
        .name(c"main");
    let pipeline = unsafe {
        d.create_compute_pipelines(
            vk::PipelineCache::null(),
            &[vk::ComputePipelineCreateInfo::default()
                .stage(stage)
                .layout(layout)],
            None,
        )
    }
    .map_err(|(_, r)| format!("vkCreateComputePipelines: {r}"))?[0];
    unsafe { d.destroy_shader_module(module, None) };
    let sizes = [
        vk::DescriptorPoolSize {
            ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            descriptor_count: 2,
        },
        vk::DescriptorPoolSize {
            ty: vk::DescriptorType::STORAGE_IMAGE,
            descriptor_count: 1,
        },
    ];
    let pool = unsafe {
        d.create_descriptor_pool(
            &vk::DescriptorPoolCreateInfo::default()
                .max_sets(1)
                .pool_sizes(&sizes),
            None,
        )
    }
    .map_err(vkerr("vkCreateDescriptorPool"))?;
    let set = unsafe {
        d.allocate_descriptor_sets(
            &vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(pool)
                .set_layouts(&set_layouts),
        )
    }
    .map_err(vkerr("vkAllocateDescriptorSets"))?[0];
    let sampler = unsafe {
        d.create_sampler(
            &vk::SamplerCreateInfo::default()
                .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE),
            None,
        )
    }
    .map_err(vkerr("vkCreateSampler"))?;
    let read = |img: &EngineImage| {
        [vk::DescriptorImageInfo {
            sampler,
            image_view: img.view,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }]
    };
    let (n, a) = (read(normals), read(ao));
    let l = [vk::DescriptorImageInfo {
        sampler: vk::Sampler::null(),
        image_view: lit.view,
        image_layout: vk::ImageLayout::GENERAL,
    }];
    pub(crate) fn write<'a>(
        set: vk::DescriptorSet,
        b: u32,
        ty: vk::DescriptorType,
        info: &'a [vk::DescriptorImageInfo],
    ) -> vk::WriteDescriptorSet<'a> {
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(b)
            .descriptor_type(ty)
            .image_info(info)
    }
    unsafe {
        d.update_descriptor_sets(
            &[
                write(set, 0, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, &n),
                write(set, 1, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, &a),
                write(set, 2, vk::DescriptorType::STORAGE_IMAGE, &l),
            ],
            &[],
        )
    };
    Ok(LightingPipeline {
        set_layout,
        layout,
        pipeline,
        pool,
        set,
        sampler,
    })
}
