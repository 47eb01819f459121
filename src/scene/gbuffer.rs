//! The G-buffer raster pass: the engine-like producer of AO inputs. It
//! draws a scene mesh on the graphics lane into depth and normal images,
//! with the normal encoding and space an engine would choose.

use super::Mesh;
use crate::ao::{normal_encoding, Camera, NormalSpace};
use crate::error::{Error, Result};
use crate::exec::SpecConstants;
use crate::gpu::Buffer;
use crate::gpu::Gpu;
use crate::graph::{Access, FrameGraph, ImageHandle, QueueClass};
use crate::shader::reflect;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

fn vkr(call: &'static str) -> impl Fn(vk::Result) -> Error {
    move |result| Error::Vulkan { call, result }
}

/// A mesh uploaded for drawing.
#[derive(Debug)]
pub struct SceneBuffers {
    vertices: Buffer,
    indices: Buffer,
    index_count: u32,
}

impl SceneBuffers {
    /// Number of indices drawn.
    pub fn index_count(&self) -> u32 {
        self.index_count
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct Variant {
    depth: vk::Format,
    normals: vk::Format,
    reversed: bool,
    world: bool,
    ortho: bool,
    forward_negative: bool,
}

/// Pipelines of the G-buffer pass, built per target format and convention.
pub struct GBufferPass {
    gpu: Gpu,
    layout: vk::PipelineLayout,
    /// Keyed by the variant and the generations of the two modules, so a
    /// module replaced on the device (hot reload) gets new pipelines.
    pipelines: Mutex<HashMap<(Variant, u64, u64), Arc<PipelineHandle>>>,
    /// Keys the device would not build, with why: tried once, not every frame.
    failed: Mutex<HashMap<(Variant, u64, u64), String>>,
}

impl std::fmt::Debug for GBufferPass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GBufferPass").finish_non_exhaustive()
    }
}

/// A graphics pipeline destroyed when the last frame using it is done.
struct PipelineHandle {
    gpu: Gpu,
    pipeline: vk::Pipeline,
    /// The fragment module's specialization, for `Gpu::shader_uses`.
    specialization: String,
}

impl Drop for PipelineHandle {
    fn drop(&mut self) {
        unsafe { self.gpu.device().destroy_pipeline(self.pipeline, None) };
    }
}

fn shader_module(gpu: &Gpu, name: &str) -> Result<vk::ShaderModule> {
    let (_, bytes) = gpu.shaders().module_spirv(name)?;
    let words = reflect::words(&bytes).map_err(|e| Error::Shader {
        module: name.to_owned(),
        problem: e.to_string(),
    })?;
    let m = unsafe {
        gpu.device()
            .create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None)
    }
    .map_err(vkr("vkCreateShaderModule"))?;
    gpu.set_name(m, name);
    Ok(m)
}

/// Push constants: projection and view (both stages read the same block).
fn push_bytes(camera: &Camera) -> Vec<u8> {
    crate::shader::interface::gbuffer_vert::Push {
        projection: camera.projection().to_cols_array_2d(),
        view: camera.view().to_cols_array_2d(),
    }
    .as_bytes()
    .to_vec()
}

impl GBufferPass {
    /// Loads the shaders and the pipeline layout.
    pub fn new(gpu: &Gpu) -> Result<Self> {
        if !gpu.has_dynamic_rendering() {
            return Err(Error::NotEnabled {
                what: "dynamicRendering (VkPhysicalDeviceVulkan13Features, or VK_KHR_dynamic_rendering)".into(),
                fix: "the G-buffer pass draws with dynamic rendering; enable it on the device and declare it in EnabledFeatures".into(),
            });
        }
        let range = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
            offset: 0,
            size: crate::shader::interface::gbuffer_vert::Push::SIZE as u32,
        }];
        let layout = unsafe {
            gpu.device().create_pipeline_layout(
                &vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&range),
                None,
            )
        }
        .map_err(vkr("vkCreatePipelineLayout"))?;
        gpu.set_name(layout, "gbuffer layout");
        let pass = Self {
            gpu: gpu.clone(),
            layout,
            pipelines: Mutex::new(HashMap::new()),
            failed: Mutex::new(HashMap::new()),
        };
        // Both modules must be there; they are loaded when a pipeline is built.
        gpu.shaders().module_spirv("gbuffer_vert")?;
        gpu.shaders().module_spirv("gbuffer_frag")?;
        Ok(pass)
    }

    /// Uploads a mesh (host-visible buffers: set-up, not per frame).
    pub fn upload(&self, mesh: &Mesh) -> Result<SceneBuffers> {
        mesh.validate()?;
        let mut vertex_bytes = Vec::with_capacity(mesh.positions.len() * 24);
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            for f in p.iter().chain(n.iter()) {
                vertex_bytes.extend_from_slice(&f.to_le_bytes());
            }
        }
        let index_bytes: Vec<u8> = mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let mut vertices = Buffer::new(
            &self.gpu,
            "scene vertices",
            vertex_bytes.len() as u64,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        vertices.write(0, &vertex_bytes)?;
        let mut indices = Buffer::new(
            &self.gpu,
            "scene indices",
            index_bytes.len() as u64,
            vk::BufferUsageFlags::INDEX_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        indices.write(0, &index_bytes)?;
        Ok(SceneBuffers {
            vertices,
            indices,
            index_count: mesh.indices.len() as u32,
        })
    }

    fn pipeline(&self, v: Variant) -> Result<Arc<PipelineHandle>> {
        let mut map = self
            .pipelines
            .lock()
            .map_err(|_| Error::Poisoned("gbuffer pipelines"))?;
        let key = (
            v,
            self.gpu.shaders().module_generation("gbuffer_vert"),
            self.gpu.shaders().module_generation("gbuffer_frag"),
        );
        if let Some(p) = map.get(&key) {
            return Ok(p.clone());
        }
        // A replacement the device will not build: the last good pipeline of
        // this variant goes on, if there is one.
        let last_good = |map: &HashMap<(Variant, u64, u64), Arc<PipelineHandle>>| {
            map.iter().find(|(k, _)| k.0 == v).map(|(_, p)| p.clone())
        };
        let mut failed = self
            .failed
            .lock()
            .map_err(|_| Error::Poisoned("gbuffer pipelines"))?;
        if let Some(why) = failed.get(&key) {
            return last_good(&map).ok_or_else(|| Error::Shader {
                module: "gbuffer_vert/gbuffer_frag".into(),
                problem: why.clone(),
            });
        }
        match self.build(v) {
            Ok(handle) => {
                map.retain(|k, _| k.0 != v || (k.1, k.2) == (key.1, key.2));
                map.insert(key, handle.clone());
                Ok(handle)
            }
            Err(e) => {
                failed.insert(key, e.to_string());
                last_good(&map).ok_or(e)
            }
        }
    }

    fn build(&self, v: Variant) -> Result<Arc<PipelineHandle>> {
        let vert = shader_module(&self.gpu, "gbuffer_vert")?;
        let frag = match shader_module(&self.gpu, "gbuffer_frag") {
            Ok(f) => f,
            Err(e) => {
                unsafe { self.gpu.device().destroy_shader_module(vert, None) };
                return Err(e);
            }
        };
        let built = self.build_with(v, vert, frag);
        unsafe {
            self.gpu.device().destroy_shader_module(vert, None);
            self.gpu.device().destroy_shader_module(frag, None);
        }
        built
    }

    fn build_with(
        &self,
        v: Variant,
        vert: vk::ShaderModule,
        frag: vk::ShaderModule,
    ) -> Result<Arc<PipelineHandle>> {
        let encoding = normal_encoding(v.normals)
            .map(|e| e.shader_mode())
            .unwrap_or(0);
        use crate::shader::interface::gbuffer_frag::spec;
        let (entries, spec_data) = SpecConstants::new()
            .i32(spec::ENCODING, encoding)
            .bool(spec::WORLD_SPACE, v.world)
            .bool(spec::ORTHOGRAPHIC, v.ortho)
            .f32(spec::FORWARD, if v.forward_negative { -1.0 } else { 1.0 })
            .map_entries_and_data();
        let spec = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&spec_data);
        let stages = shader_stages(vert, frag, &spec);
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: 24,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attributes = [
            vk::VertexInputAttributeDescription {
                location: 0,
                binding: 0,
                format: vk::Format::R32G32B32_SFLOAT,
                offset: 0,
            },
            vk::VertexInputAttributeDescription {
                location: 1,
                binding: 0,
                format: vk::Format::R32G32B32_SFLOAT,
                offset: 12,
            },
        ];
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        // No culling: rooms are seen from inside and meshes come with any winding.
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(true)
            .depth_compare_op(if v.reversed {
                vk::CompareOp::GREATER
            } else {
                vk::CompareOp::LESS
            });
        let blend_attachment = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachment);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let color_formats = [v.normals];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(v.depth);
        let has_stencil =
            crate::graph::format_aspect(v.depth).contains(vk::ImageAspectFlags::STENCIL);
        if has_stencil {
            rendering = rendering.stencil_attachment_format(v.depth);
        }
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(self.layout)
            .push_next(&mut rendering);
        let pipeline = unsafe {
            self.gpu
                .device()
                .create_graphics_pipelines(self.gpu.pipeline_cache(), &[info], None)
        }
        .map_err(|(_, r)| Error::Vulkan {
            call: "vkCreateGraphicsPipelines",
            result: r,
        })?[0];
        self.gpu.set_name(pipeline, "gbuffer");
        Ok(Arc::new(PipelineHandle {
            gpu: self.gpu.clone(),
            pipeline,
            specialization: format!(
                "0={encoding},1={},2={},3={}",
                v.world,
                v.ortho,
                if v.forward_negative { -1.0 } else { 1.0 }
            ),
        }))
    }

    /// Adds the pass: clears and draws `buffers` into `depth` (a depth
    /// format) and `normals` (RGBA16F raw, RGB10A2 / RGBA8 unorm, or
    /// octahedral RG16) in `space`. Returns the new versions.
    pub fn add<'a>(
        &self,
        graph: &mut FrameGraph<'a>,
        buffers: &'a SceneBuffers,
        camera: &Camera,
        depth: ImageHandle,
        normals: ImageHandle,
        space: NormalSpace,
    ) -> Result<(ImageHandle, ImageHandle)> {
        let dd = graph.input_desc(depth, "depth image")?;
        let nd = graph.input_desc(normals, "normal image")?;
        if !crate::graph::is_depth_format(dd.format) {
            return Err(Error::InvalidInput {
                what: "depth image",
                problem: format!("{:?} is not a depth format", dd.format),
            });
        }
        if normal_encoding(nd.format).is_none() {
            return Err(Error::InvalidInput { what: "normal image", problem: format!("{:?} is not a normal format; use R16G16B16A16_SFLOAT, A2B10G10R10_UNORM_PACK32, R8G8B8A8_UNORM or R16G16_UNORM/SNORM", nd.format) });
        }
        if (dd.extent.width, dd.extent.height) != (nd.extent.width, nd.extent.height) {
            return Err(Error::InvalidInput {
                what: "normal image",
                problem: "depth and normals must be the same size".into(),
            });
        }
        let variant = Variant {
            depth: dd.format,
            normals: nd.format,
            reversed: camera.convention() == crate::ao::DepthConvention::ReversedZ,
            world: space == NormalSpace::World,
            ortho: camera.is_orthographic(),
            forward_negative: camera.forward_sign() < 0.0,
        };
        let pipeline = self.pipeline(variant)?;
        let layout = self.layout;
        let push = push_bytes(camera);
        let clear_depth = camera.sky_depth();
        let (w, h) = (dd.extent.width, dd.extent.height);
        let vb = graph.import_buffer("scene vertices", buffers.vertices.import(Access::HostWrite));
        let ib = graph.import_buffer("scene indices", buffers.indices.import(Access::HostWrite));
        let index_count = buffers.index_count;
        let mut p = graph.add_pass("gbuffer", QueueClass::Graphics);
        p.read_buffer(vb, Access::VertexBufferRead)
            .read_buffer(ib, Access::IndexBufferRead);
        let depth = p.write(depth, Access::DepthAttachmentWrite);
        let normals = p.write(normals, Access::ColorAttachmentWrite);
        let gpu = self.gpu.clone();
        p.record(move |ctx| {
            let depth_view = ctx.image_view(
                depth,
                crate::graph::Subresources::ALL,
                vk::ImageViewType::TYPE_2D,
            )?;
            let normal_view = ctx.image_view(
                normals,
                crate::graph::Subresources::ALL,
                vk::ImageViewType::TYPE_2D,
            )?;
            let (vbuf, ibuf) = (ctx.buffer(vb)?, ctx.buffer(ib)?);
            let cmd = ctx.command_buffer();
            let d = ctx.device();
            let color = [vk::RenderingAttachmentInfo::default()
                .image_view(normal_view)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue {
                    color: vk::ClearColorValue { float32: [0.0; 4] },
                })];
            let depth_att = vk::RenderingAttachmentInfo::default()
                .image_view(depth_view)
                .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: clear_depth,
                        stencil: 0,
                    },
                });
            let area = vk::Rect2D {
                offset: vk::Offset2D::default(),
                extent: vk::Extent2D {
                    width: w,
                    height: h,
                },
            };
            let mut info = vk::RenderingInfo::default()
                .render_area(area)
                .layer_count(1)
                .color_attachments(&color)
                .depth_attachment(&depth_att);
            if variant_has_stencil(variant.depth) {
                info = info.stencil_attachment(&depth_att);
            }
            unsafe {
                gpu.cmd_begin_rendering(cmd, &info);
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.pipeline);
                d.cmd_set_viewport(
                    cmd,
                    0,
                    &[vk::Viewport {
                        x: 0.0,
                        y: 0.0,
                        width: w as f32,
                        height: h as f32,
                        min_depth: 0.0,
                        max_depth: 1.0,
                    }],
                );
                d.cmd_set_scissor(cmd, 0, &[area]);
                d.cmd_push_constants(
                    cmd,
                    layout,
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    &push,
                );
                d.cmd_bind_vertex_buffers(cmd, 0, &[vbuf], &[0]);
                d.cmd_bind_index_buffer(cmd, ibuf, 0, vk::IndexType::UINT32);
                d.cmd_draw_indexed(cmd, index_count, 1, 0, 0, 0);
                gpu.cmd_end_rendering(cmd);
            }
            ctx.count_shader_use("gbuffer_vert", "");
            ctx.count_shader_use("gbuffer_frag", &pipeline.specialization);
            ctx.keep_alive(pipeline.clone());
            Ok(())
        });
        Ok((depth, normals))
    }
}

fn variant_has_stencil(depth: vk::Format) -> bool {
    crate::graph::format_aspect(depth).contains(vk::ImageAspectFlags::STENCIL)
}

impl Drop for GBufferPass {
    fn drop(&mut self) {
        let d = self.gpu.device();
        unsafe { d.destroy_pipeline_layout(self.layout, None) };
    }
}

/// The pipeline stages of gbuffer_vert and gbuffer_frag (entry points
/// `main`), the fragment stage specialised by `fragment_spec` (the ids of
/// `shader::interface::gbuffer_frag::spec`): what an engine drawing its
/// own G-buffer with these shaders hands `vkCreateGraphicsPipelines`.
pub fn shader_stages<'a>(
    vert: vk::ShaderModule,
    frag: vk::ShaderModule,
    fragment_spec: &'a vk::SpecializationInfo<'a>,
) -> [vk::PipelineShaderStageCreateInfo<'a>; 2] {
    [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert)
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag)
            .name(c"main")
            .specialization_info(fragment_spec),
    ]
}
