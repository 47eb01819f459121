//! vkao inside an engine it does not own.
//!
//! The "engine" below creates its own instance (with the validation layer
//! and synchronization validation when the layer is installed), device,
//! queue, gpu-allocator allocator, command pool, pipelines and semaphores.
//! Each frame it records its G-buffer pass (depth + view-space normals) in its
//! own command buffer and signals its own semaphore; vkao imports the depth
//! and normals in the layout and queue family the engine left them in, waits
//! on that semaphore, computes AO, leaves it in SHADER_READ_ONLY_OPTIMAL and
//! signals a second engine semaphore, which the engine's lighting pass waits
//! on. vkao destroys none of the engine's objects; the engine tears
//! everything down itself at the end and the layer reports nothing, leaks
//! included.
//!
//! `cargo run --release --example embed -- [--technique gtao:high] [--mode submit|record] [--frames 3] [--out lit.png]`

#[path = "../common/args.rs"]
mod args;
#[path = "../common/cli.rs"]
#[macro_use]
mod cli;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme, Allocator};
use gpu_allocator::MemoryLocation;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use vkao::ao::*;
use vkao::exec::*;
use vkao::graph::*;

const W: u32 = 640;
const H: u32 = 360;

type Res<T> = Result<T, String>;

fn vkerr(call: &'static str) -> impl Fn(vk::Result) -> String {
    move |r| format!("{call}: {r}")
}

/// Messages the engine's own messenger saw (the layer reports to it).
static ENGINE_MESSAGES: AtomicU32 = AtomicU32::new(0);

unsafe extern "system" fn engine_messenger(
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
struct Engine {
    entry: ash::Entry,
    instance: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    physical: vk::PhysicalDevice,
    device: ash::Device,
    family: u32,
    queue: vk::Queue,
    allocator: Arc<Mutex<Allocator>>,
    /// What the device was created with, for vkao to check.
    enabled: vkao::gpu::EnabledFeatures,
    pool: vk::CommandPool,
    /// The engine's lock around its queue: its own submissions take it,
    /// and vkao takes it through `ExternalDevice::queue_lock`.
    queue_lock: Arc<Mutex<()>>,
}

impl Engine {
    fn new() -> Res<Self> {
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

    fn image(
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

    fn allocate(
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

    fn buffer(&self, bytes: &[u8], usage: vk::BufferUsageFlags) -> Res<EngineBuffer> {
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

    fn shader(&self, module: &str) -> Res<vk::ShaderModule> {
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

    fn destroy_image(&self, img: &mut EngineImage) {
        unsafe {
            self.device.destroy_image_view(img.view, None);
            self.device.destroy_image(img.image, None);
        }
        if let (Some(m), Ok(mut a)) = (img.memory.take(), self.allocator.lock()) {
            let _ = a.free(m);
        }
    }

    fn destroy_buffer(&self, b: &mut EngineBuffer) {
        unsafe { self.device.destroy_buffer(b.buffer, None) };
        if let (Some(m), Ok(mut a)) = (b.memory.take(), self.allocator.lock()) {
            let _ = a.free(m);
        }
    }
}

struct EngineImage {
    image: vk::Image,
    view: vk::ImageView,
    memory: Option<Allocation>,
    format: vk::Format,
    usage: vk::ImageUsageFlags,
}

impl EngineImage {
    /// The import record for vkao: the image as the engine left it.
    fn for_vkao(&self, current: Access, family: u32) -> ImportedImage {
        ImportedImage {
            image: self.image,
            desc: ImageDesc::new_2d(W, H, self.format),
            usage: self.usage,
            current,
            queue_family: family,
        }
    }
}

struct EngineBuffer {
    buffer: vk::Buffer,
    memory: Option<Allocation>,
}

fn subresource(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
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
fn barrier(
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
struct GBufferPipeline {
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

fn gbuffer_pipeline(e: &Engine) -> Res<GBufferPipeline> {
    let range = [vk::PushConstantRange {
        stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
        offset: 0,
        size: 128,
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
    let spec_data: Vec<u8> = [0u32, 0, 0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .chain((-1.0f32).to_le_bytes())
        .collect();
    let entries: Vec<vk::SpecializationMapEntry> = (0..4)
        .map(|i| vk::SpecializationMapEntry {
            constant_id: i,
            offset: i * 4,
            size: 4,
        })
        .collect();
    let spec = vk::SpecializationInfo::default()
        .map_entries(&entries)
        .data(&spec_data);
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vs)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(fs)
            .name(c"main")
            .specialization_info(&spec),
    ];
    let bindings = [
        vk::VertexInputBindingDescription {
            binding: 0,
            stride: 12,
            input_rate: vk::VertexInputRate::VERTEX,
        },
        vk::VertexInputBindingDescription {
            binding: 1,
            stride: 12,
            input_rate: vk::VertexInputRate::VERTEX,
        },
    ];
    let attributes = [
        vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 0,
        },
        vk::VertexInputAttributeDescription {
            location: 1,
            binding: 1,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 0,
        },
    ];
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
struct LightingPipeline {
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    sampler: vk::Sampler,
}

fn lighting_pipeline(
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
        size: 48,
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
    fn write<'a>(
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

/// How vkao's work reaches the queue.
#[derive(Clone, Copy, PartialEq, Debug, clap::ValueEnum)]
enum Mode {
    /// vkao submits its own command buffers between the engine's two
    /// submissions, joined by the engine's timeline semaphore.
    Submit,
    /// vkao records into the engine's one command buffer, between its
    /// G-buffer and lighting passes; the engine submits it once.
    Record,
}

/// vkao inside an engine it does not own: the engine's own instance,
/// device, queue, allocator, G-buffer and lighting passes, vkao's AO
/// between them, under the validation layer; exits non-zero on any message.
#[derive(clap::Parser, Debug)]
#[command(after_help = args::table())]
struct Args {
    /// The AO between the engine's passes: technique:preset, or a technique
    /// alone for its default preset.
    #[arg(long, value_name = "TECHNIQUE[:PRESET]", default_value = "gtao", value_parser = args::one_preset)]
    technique: Preset,
    /// How vkao's work reaches the queue.
    #[arg(long, value_enum, value_name = "submit|record", default_value_t = Mode::Submit)]
    mode: Mode,
    /// Frames to run, 1 to 10000 (an engine demo, not a benchmark: a few
    /// frames show the hand-over).
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = args::frames)]
    frames: u32,
    /// Save the engine's lit picture of the last frame.
    #[arg(long, value_name = "FILE.png", value_parser = args::png_path)]
    out: Option<std::path::PathBuf>,
}

fn main() -> std::process::ExitCode {
    match args::parse::<Args>("embed") {
        Ok(args) => cli::exit("embed", run(&args)),
        Err(status) => status,
    }
}

fn run(args: &Args) -> Res<()> {
    // The picture's place, by the write rule, before the engine starts.
    if let Some(path) = &args.out {
        vkao::fs::check_output_file(path).map_err(|e| e.to_string())?;
    }
    let e = Engine::new()?;
    let result = frames(&e, args);
    // The engine tears down what it made, vkao's part having gone first.
    unsafe {
        let _ = e.device.device_wait_idle();
        e.device.destroy_command_pool(e.pool, None);
    }
    let allocator = Arc::try_unwrap(e.allocator).map_err(|_| "vkao kept the allocator")?;
    drop(allocator);
    unsafe {
        e.device.destroy_device(None);
        if let Some((d, m)) = &e.debug {
            d.destroy_debug_utils_messenger(*m, None);
        }
        e.instance.destroy_instance(None);
    }
    let _ = e.entry;
    result?;
    let messages = ENGINE_MESSAGES.load(Ordering::SeqCst);
    if messages > 0 {
        return Err(format!("{messages} validation messages (see above)"));
    }
    outln!(
        "validation: {}",
        if e.debug.is_some() {
            "clean (engine messenger, synchronization validation on)"
        } else {
            "layer not installed, not checked"
        }
    )
    .map_err(|e| e.to_string())
}

fn frames(e: &Engine, args: &Args) -> Res<()> {
    let d = &e.device;
    let scene = vkao::scene::builtin("room").map_err(|e| e.to_string())?;
    let mut depth = e.image(
        vk::Format::D32_SFLOAT,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
        vk::ImageAspectFlags::DEPTH,
    )?;
    let mut normals = e.image(
        vk::Format::R16G16B16A16_SFLOAT,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
        vk::ImageAspectFlags::COLOR,
    )?;
    let mut ao = e.image(
        vk::Format::R8_UNORM,
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED,
        vk::ImageAspectFlags::COLOR,
    )?;
    let mut lit = e.image(
        vk::Format::R8G8B8A8_UNORM,
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
        vk::ImageAspectFlags::COLOR,
    )?;
    let as_bytes =
        |v: &[[f32; 3]]| -> Vec<u8> { v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect() };
    let mut positions = e.buffer(
        &as_bytes(&scene.mesh.positions),
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;
    let mut vertex_normals = e.buffer(
        &as_bytes(&scene.mesh.normals),
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;
    let index_bytes: Vec<u8> = scene
        .mesh
        .indices
        .iter()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let mut indices = e.buffer(&index_bytes, vk::BufferUsageFlags::INDEX_BUFFER)?;
    let mut readback = e.buffer(
        &vec![0u8; (W * H * 4) as usize],
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    let gb = gbuffer_pipeline(e)?;
    let light = lighting_pipeline(e, &normals, &ao, &lit)?;

    // The engine's camera: reversed-Z perspective, y down.
    let view = glam::Mat4::look_at_rh(scene.camera.eye, scene.camera.target, glam::Vec3::Y);
    let mut proj = glam::Mat4::perspective_rh(
        scene.camera.fov_y_degrees.to_radians(),
        W as f32 / H as f32,
        scene.camera.far,
        scene.camera.near,
    );
    proj.y_axis.y = -proj.y_axis.y;
    let camera = Camera::from_projection(proj)
        .and_then(|c| c.with_view(view))
        .map_err(|e| e.to_string())?;
    let push: Vec<u8> = proj
        .to_cols_array()
        .iter()
        .chain(view.to_cols_array().iter())
        .flat_map(|f| f.to_le_bytes())
        .collect();

    // The engine's semaphores: G-buffer → vkao → lighting, one timeline.
    let mut timeline_info = vk::SemaphoreTypeCreateInfo::default()
        .semaphore_type(vk::SemaphoreType::TIMELINE)
        .initial_value(0);
    let timeline = unsafe {
        d.create_semaphore(
            &vk::SemaphoreCreateInfo::default().push_next(&mut timeline_info),
            None,
        )
    }
    .map_err(vkerr("vkCreateSemaphore"))?;
    let cmds = unsafe {
        d.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default()
                .command_pool(e.pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(2),
        )
    }
    .map_err(vkerr("vkAllocateCommandBuffers"))?;
    let (gbuffer_cmd, lighting_cmd) = (cmds[0], cmds[1]);

    let result = (|| -> Res<()> {
        let gpu = vkao::Gpu::from_external(vkao::gpu::ExternalDevice {
            entry: e.entry.clone(),
            instance: e.instance.clone(),
            physical_device: e.physical,
            device: e.device.clone(),
            graphics: vkao::gpu::Queue {
                family: e.family,
                index: 0,
                queue: e.queue,
            },
            compute: None,
            allocator: e.allocator.clone(),
            enabled: e.enabled.clone(),
            debug_utils: true,
            queue_lock: Some({
                let lock = e.queue_lock.clone();
                Arc::new(move |queue_call: &mut dyn FnMut()| {
                    // A poisoned lock still serialises: the guard is all
                    // that matters here.
                    let _held = lock.lock().unwrap_or_else(|p| p.into_inner());
                    queue_call();
                })
            }),
        })
        .map_err(|e| e.to_string())?;
        let techniques = Techniques::new(&gpu);
        let settings = args.technique.settings();
        // Recording into one command buffer needs a one-lane plan.
        let lanes = match args.mode {
            Mode::Submit => LaneMode::Auto,
            Mode::Record => LaneMode::Single,
        };
        let mut executor = GraphExecutor::new(&gpu, lanes).map_err(|e| e.to_string())?;
        let wait_value = |frame: u64, step: u64| frame * 3 + step;
        let mut first = true;
        for frame in 0..args.frames as u64 {
            // --- the engine: G-buffer ---
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            unsafe {
                // The previous frame's lighting is done (its timeline value).
                d.wait_semaphores(
                    &vk::SemaphoreWaitInfo::default()
                        .semaphores(&[timeline])
                        .values(&[wait_value(frame, 0)]),
                    u64::MAX,
                )
                .map_err(vkerr("vkWaitSemaphores"))?;
                d.begin_command_buffer(gbuffer_cmd, &begin)
                    .map_err(vkerr("vkBeginCommandBuffer"))?;
            }
            // Last frame's vkao and lighting passes read these; the queue's
            // submission order plus this barrier orders the overwrite.
            let prior = if first {
                vk::PipelineStageFlags2::NONE
            } else {
                vk::PipelineStageFlags2::COMPUTE_SHADER
            };
            barrier(
                d,
                gbuffer_cmd,
                depth.image,
                vk::ImageAspectFlags::DEPTH,
                (prior, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                        | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                    vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
                    // The layout `Access::DepthAttachmentWrite` names, which the
                    // import below tells vkao: layout tracking across
                    // secondary command buffers (record mode) matches names.
                    vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                ),
            );
            barrier(
                d,
                gbuffer_cmd,
                normals.image,
                vk::ImageAspectFlags::COLOR,
                (prior, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                ),
            );
            let color = [vk::RenderingAttachmentInfo::default()
                .image_view(normals.view)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue::default())];
            let depth_att = vk::RenderingAttachmentInfo::default()
                .image_view(depth.view)
                .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                // Reversed-Z: the far plane is 0.
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 0.0,
                        stencil: 0,
                    },
                });
            let rendering = vk::RenderingInfo::default()
                .render_area(vk::Rect2D {
                    offset: vk::Offset2D::default(),
                    extent: vk::Extent2D {
                        width: W,
                        height: H,
                    },
                })
                .layer_count(1)
                .color_attachments(&color)
                .depth_attachment(&depth_att);
            unsafe {
                d.cmd_begin_rendering(gbuffer_cmd, &rendering);
                d.cmd_bind_pipeline(gbuffer_cmd, vk::PipelineBindPoint::GRAPHICS, gb.pipeline);
                d.cmd_push_constants(
                    gbuffer_cmd,
                    gb.layout,
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    &push,
                );
                d.cmd_bind_vertex_buffers(
                    gbuffer_cmd,
                    0,
                    &[positions.buffer, vertex_normals.buffer],
                    &[0, 0],
                );
                d.cmd_bind_index_buffer(gbuffer_cmd, indices.buffer, 0, vk::IndexType::UINT32);
                d.cmd_draw_indexed(gbuffer_cmd, scene.mesh.indices.len() as u32, 1, 0, 0, 0);
                d.cmd_end_rendering(gbuffer_cmd);
            }
            if args.mode == Mode::Submit {
                unsafe { d.end_command_buffer(gbuffer_cmd) }
                    .map_err(vkerr("vkEndCommandBuffer"))?;
                submit(e, gbuffer_cmd, timeline, None, wait_value(frame, 1), &[])?;
            }

            // --- vkao: AO between the engine's passes ---
            let mut g = FrameGraph::new();
            let inputs = AoInputs {
                // As the engine left them: attachments, on its queue family.
                depth: g.import_image(
                    "engine depth",
                    depth.for_vkao(Access::DepthAttachmentWrite, e.family),
                ),
                normals: Some(NormalInput {
                    image: g.import_image(
                        "engine normals",
                        normals.for_vkao(Access::ColorAttachmentWrite, e.family),
                    ),
                    space: NormalSpace::View,
                }),
                camera,
                output: g.import_image("engine ao", ao.for_vkao(Access::Nothing, e.family)),
                frame: frame as u32,
                queue: QueueClass::AsyncCompute,
            };
            let o = techniques
                .add(&mut g, &inputs, &settings)
                .map_err(|e| e.to_string())?;
            let sampled = ExportState {
                access: Access::ComputeSampledRead,
                queue_family: Some(e.family),
            };
            // Everything back as the lighting pass reads it.
            g.export_image(o, sampled);
            if let Some(n) = inputs.normals {
                g.export_image(n.image, sampled);
            }
            g.export_image(inputs.depth, sampled);
            let recorded = match args.mode {
                Mode::Submit => {
                    executor
                        .execute_with(
                            g,
                            &[ExternalWait {
                                semaphore: timeline,
                                value: wait_value(frame, 1),
                                stage: vk::PipelineStageFlags2::ALL_COMMANDS,
                            }],
                            &[ExternalSignal {
                                semaphore: timeline,
                                value: wait_value(frame, 2),
                                stage: vk::PipelineStageFlags2::ALL_COMMANDS,
                            }],
                        )
                        .map_err(|e| e.to_string())?;
                    None
                }
                Mode::Record => Some(executor.record(g, gbuffer_cmd).map_err(|e| e.to_string())?),
            };

            // --- the engine: lighting, reading vkao's AO ---
            let lighting_cmd = match args.mode {
                Mode::Submit => {
                    unsafe { d.begin_command_buffer(lighting_cmd, &begin) }
                        .map_err(vkerr("vkBeginCommandBuffer"))?;
                    lighting_cmd
                }
                // The same command buffer: G-buffer, vkao, lighting.
                Mode::Record => gbuffer_cmd,
            };
            let last = frame + 1 == args.frames as u64;
            barrier(
                d,
                lighting_cmd,
                lit.image,
                vk::ImageAspectFlags::COLOR,
                (prior, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags2::COMPUTE_SHADER,
                    vk::AccessFlags2::SHADER_STORAGE_WRITE,
                    vk::ImageLayout::GENERAL,
                ),
            );
            let to_light = view
                .transform_vector3(glam::Vec3::new(0.4, 1.0, 0.3))
                .normalize();
            let params: Vec<u8> = [
                to_light.x, to_light.y, to_light.z, 0.0, 0.9, 0.85, 0.8, 0.7, 0.55, 0.65, 0.8, 0.0,
            ]
            .iter()
            .flat_map(|f| f.to_le_bytes())
            .collect();
            unsafe {
                d.cmd_bind_pipeline(lighting_cmd, vk::PipelineBindPoint::COMPUTE, light.pipeline);
                d.cmd_bind_descriptor_sets(
                    lighting_cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    light.layout,
                    0,
                    &[light.set],
                    &[],
                );
                d.cmd_push_constants(
                    lighting_cmd,
                    light.layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    &params,
                );
                d.cmd_dispatch(lighting_cmd, W.div_ceil(8), H.div_ceil(8), 1);
            }
            // The last frame's picture goes to the host.
            if last {
                barrier(
                    d,
                    lighting_cmd,
                    lit.image,
                    vk::ImageAspectFlags::COLOR,
                    (
                        vk::PipelineStageFlags2::COMPUTE_SHADER,
                        vk::AccessFlags2::SHADER_STORAGE_WRITE,
                        vk::ImageLayout::GENERAL,
                    ),
                    (
                        vk::PipelineStageFlags2::COPY,
                        vk::AccessFlags2::TRANSFER_READ,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    ),
                );
                let region = vk::BufferImageCopy {
                    image_subresource: vk::ImageSubresourceLayers {
                        aspect_mask: vk::ImageAspectFlags::COLOR,
                        mip_level: 0,
                        base_array_layer: 0,
                        layer_count: 1,
                    },
                    image_extent: vk::Extent3D {
                        width: W,
                        height: H,
                        depth: 1,
                    },
                    ..Default::default()
                };
                unsafe {
                    d.cmd_copy_image_to_buffer(
                        lighting_cmd,
                        lit.image,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                        readback.buffer,
                        &[region],
                    );
                }
            }
            unsafe {
                d.end_command_buffer(lighting_cmd)
                    .map_err(vkerr("vkEndCommandBuffer"))?;
            }
            match recorded {
                None => submit(
                    e,
                    lighting_cmd,
                    timeline,
                    Some(wait_value(frame, 2)),
                    wait_value(frame + 1, 0),
                    &[],
                )?,
                // One submission for the whole frame; it also signals the
                // value vkao waits on before reusing the frame's objects.
                Some(r) => submit(
                    e,
                    lighting_cmd,
                    timeline,
                    None,
                    wait_value(frame + 1, 0),
                    &[r.signal_info()],
                )?,
            }
            first = false;
        }
        unsafe {
            d.wait_semaphores(
                &vk::SemaphoreWaitInfo::default()
                    .semaphores(&[timeline])
                    .values(&[wait_value(args.frames as u64, 0)]),
                u64::MAX,
            )
            .map_err(vkerr("vkWaitSemaphores"))?;
        }
        executor.wait_idle().map_err(|e| e.to_string())?;
        let stats = executor.latest_stats().cloned();
        drop(executor);
        drop(techniques);
        let log = gpu.validation_log();
        drop(gpu);
        let rgba = readback
            .memory
            .as_ref()
            .and_then(|m| m.mapped_slice())
            .ok_or("readback buffer is not host-visible")?
            .to_vec();
        let mean = rgba.chunks_exact(4).map(|p| p[0] as f64).sum::<f64>() / (W * H) as f64;
        outln!(
            "engine frame ({}): G-buffer (engine) → {} (vkao, {} passes) → lighting (engine); {} frames; mean lit red {:.1}/255; vkao saw {} messages",
            match args.mode {
                Mode::Submit => "vkao submits between the engine's submissions",
                Mode::Record => "one engine command buffer, one submission",
            },
            args.technique,
            stats.map(|s| s.passes.len()).unwrap_or(0),
            args.frames,
            mean,
            log.report().messages.len()
        )
        .map_err(|e| e.to_string())?;
        if let Some(path) = &args.out {
            let picture = image::RgbaImage::from_raw(W, H, rgba).ok_or("readback size")?;
            cli::save_image(path, picture).map_err(|e| e.to_string())?;
            outln!("wrote {}", path.display()).map_err(|e| e.to_string())?;
        }
        Ok(())
    })();

    unsafe {
        let _ = d.device_wait_idle();
        d.destroy_semaphore(timeline, None);
        d.free_command_buffers(e.pool, &cmds);
        d.destroy_pipeline(gb.pipeline, None);
        d.destroy_pipeline_layout(gb.layout, None);
        d.destroy_pipeline(light.pipeline, None);
        d.destroy_pipeline_layout(light.layout, None);
        d.destroy_descriptor_pool(light.pool, None);
        d.destroy_descriptor_set_layout(light.set_layout, None);
        d.destroy_sampler(light.sampler, None);
    }
    for img in [&mut depth, &mut normals, &mut ao, &mut lit] {
        e.destroy_image(img);
    }
    for b in [
        &mut positions,
        &mut vertex_normals,
        &mut indices,
        &mut readback,
    ] {
        e.destroy_buffer(b);
    }
    result
}

/// Submits an engine command buffer under the engine's queue lock: waits
/// on the timeline at `wait` (if any), signals `signal` and `also`.
fn submit(
    e: &Engine,
    cmd: vk::CommandBuffer,
    timeline: vk::Semaphore,
    wait: Option<u64>,
    signal: u64,
    also: &[vk::SemaphoreSubmitInfo<'_>],
) -> Res<()> {
    let cmd_info = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
    let waits: Vec<vk::SemaphoreSubmitInfo> = wait
        .map(|v| {
            vk::SemaphoreSubmitInfo::default()
                .semaphore(timeline)
                .value(v)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
        })
        .into_iter()
        .collect();
    let mut signals = vec![vk::SemaphoreSubmitInfo::default()
        .semaphore(timeline)
        .value(signal)
        .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
    signals.extend_from_slice(also);
    let info = [vk::SubmitInfo2::default()
        .command_buffer_infos(&cmd_info)
        .wait_semaphore_infos(&waits)
        .signal_semaphore_infos(&signals)];
    let _held = e.queue_lock.lock().unwrap_or_else(|p| p.into_inner());
    unsafe { e.device.queue_submit2(e.queue, &info, vk::Fence::null()) }
        .map_err(vkerr("vkQueueSubmit2"))
}
