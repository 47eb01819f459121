//! What a pass's record function sees. The graph stores record functions
//! without knowing who runs them: the executor implements
//! [`RecordBackend`] and hands each function a [`PassContext`] over it.

use super::{BufferHandle, ImageHandle};
use crate::base::{ImageDesc, Subresources};
use crate::error::Result;
use crate::shader::reflect::Reflection;
use ash::vk;
use std::any::Any;
use std::sync::Arc;

/// A resource bound to a shader binding of a dispatch.
#[derive(Debug, Clone, Copy)]
pub enum Binding {
    /// A sampled image (`sampler2D`, `texture2D`...).
    Sampled {
        /// Binding number in set 0.
        binding: u32,
        /// The image.
        image: ImageHandle,
        /// Mips / layers the view shows.
        range: Subresources,
        /// Sampler filter (nearest for texelFetch-style reads).
        filter: vk::Filter,
    },
    /// A storage image (`image2D`...).
    Storage {
        /// Binding number in set 0.
        binding: u32,
        /// The image.
        image: ImageHandle,
        /// Mips / layers the view shows (one mip).
        range: Subresources,
    },
    /// A storage buffer.
    StorageBuffer {
        /// Binding number in set 0.
        binding: u32,
        /// The buffer.
        buffer: BufferHandle,
    },
    /// A uniform buffer.
    UniformBuffer {
        /// Binding number in set 0.
        binding: u32,
        /// The buffer.
        buffer: BufferHandle,
    },
}

impl Binding {
    /// A whole image sampled with nearest filtering.
    pub fn sampled(binding: u32, image: ImageHandle) -> Self {
        Binding::Sampled {
            binding,
            image,
            range: Subresources::ALL,
            filter: vk::Filter::NEAREST,
        }
    }
    /// A whole image sampled with bilinear filtering.
    pub fn sampled_linear(binding: u32, image: ImageHandle) -> Self {
        Binding::Sampled {
            binding,
            image,
            range: Subresources::ALL,
            filter: vk::Filter::LINEAR,
        }
    }
    /// Some mips / layers sampled with nearest filtering.
    pub fn sampled_range(binding: u32, image: ImageHandle, range: Subresources) -> Self {
        Binding::Sampled {
            binding,
            image,
            range,
            filter: vk::Filter::NEAREST,
        }
    }
    /// Mip 0 of an image as a storage image.
    pub fn storage(binding: u32, image: ImageHandle) -> Self {
        Binding::Storage {
            binding,
            image,
            range: Subresources {
                mip_count: 1,
                ..Subresources::ALL
            },
        }
    }
    /// Some mip / layers as a storage image.
    pub fn storage_range(binding: u32, image: ImageHandle, range: Subresources) -> Self {
        Binding::Storage {
            binding,
            image,
            range,
        }
    }
    /// Its binding number in set 0.
    pub fn number(&self) -> u32 {
        match *self {
            Binding::Sampled { binding, .. }
            | Binding::Storage { binding, .. }
            | Binding::StorageBuffer { binding, .. }
            | Binding::UniformBuffer { binding, .. } => binding,
        }
    }
}

/// A compute pipeline as a pass dispatches it: the Vulkan objects and the
/// reflection the bindings are checked against.
pub trait ComputeShader: Send + Sync {
    /// Module name (a file stem in spirv/, or a caller's own).
    fn name(&self) -> &str;
    /// Specialization constants as `id=value` pairs.
    fn specialization(&self) -> &str;
    /// What the module declares.
    fn reflection(&self) -> &Reflection;
    /// The pipeline.
    fn pipeline(&self) -> vk::Pipeline;
    /// Its layout.
    fn layout(&self) -> vk::PipelineLayout;
    /// Its descriptor-set layouts (set 0 first).
    fn set_layouts(&self) -> &[vk::DescriptorSetLayout];
}

/// What an executor provides while a pass records; [`PassContext`] is the
/// face passes see.
pub trait RecordBackend {
    /// The device.
    fn device(&self) -> &ash::Device;
    /// The command buffer to record into.
    fn command_buffer(&self) -> vk::CommandBuffer;
    /// The pass's name.
    fn pass_name(&self) -> &str;
    /// The image behind a declared handle.
    fn image(&self, h: ImageHandle) -> Result<vk::Image>;
    /// The shape of a declared image.
    fn image_desc(&self, h: ImageHandle) -> Result<ImageDesc>;
    /// The buffer behind a declared handle.
    fn buffer(&self, h: BufferHandle) -> Result<vk::Buffer>;
    /// Keeps `obj` alive until the GPU has finished this frame.
    fn keep_alive(&mut self, obj: Arc<dyn Any + Send + Sync>);
    /// A view of part of a declared image.
    fn image_view(
        &mut self,
        h: ImageHandle,
        range: Subresources,
        view_type: vk::ImageViewType,
    ) -> Result<vk::ImageView>;
    /// Binds, pushes and dispatches (see [`PassContext::dispatch`]).
    fn dispatch(
        &mut self,
        pipeline: &dyn ComputeShader,
        bindings: &[Binding],
        push_constants: &[u8],
        groups: [u32; 3],
    ) -> Result<()>;
    /// Counts one recorded use of a module (draws the pass recorded itself).
    fn count_shader_use(&mut self, module: &str, specialization: &str);
}

/// What a pass's record function gets: the command buffer and the Vulkan
/// objects behind the handles it declared.
pub struct PassContext<'r> {
    backend: &'r mut dyn RecordBackend,
}

impl<'r> PassContext<'r> {
    /// Wraps an executor's backend.
    pub fn new(backend: &'r mut dyn RecordBackend) -> Self {
        Self { backend }
    }
    /// The device.
    pub fn device(&self) -> &ash::Device {
        self.backend.device()
    }
    /// The command buffer to record into.
    pub fn command_buffer(&self) -> vk::CommandBuffer {
        self.backend.command_buffer()
    }
    /// The pass's name.
    pub fn pass_name(&self) -> &str {
        self.backend.pass_name()
    }
    /// The image behind a declared handle.
    pub fn image(&self, h: ImageHandle) -> Result<vk::Image> {
        self.backend.image(h)
    }
    /// The shape of a declared image.
    pub fn image_desc(&self, h: ImageHandle) -> Result<ImageDesc> {
        self.backend.image_desc(h)
    }
    /// The buffer behind a declared handle.
    pub fn buffer(&self, h: BufferHandle) -> Result<vk::Buffer> {
        self.backend.buffer(h)
    }
    /// Keeps `obj` alive until the GPU has finished this frame.
    pub fn keep_alive(&mut self, obj: Arc<dyn Any + Send + Sync>) {
        self.backend.keep_alive(obj)
    }
    /// A view of part of a declared image (created once per frame and
    /// destroyed when the frame is done). Depth formats get a depth view.
    pub fn image_view(
        &mut self,
        h: ImageHandle,
        range: Subresources,
        view_type: vk::ImageViewType,
    ) -> Result<vk::ImageView> {
        self.backend.image_view(h, range, view_type)
    }
    /// Binds `bindings` to set 0 of `pipeline` (checked against its
    /// reflection and against this pass's declared accesses), pushes
    /// `push_constants` and dispatches `groups` workgroups. The pipeline is
    /// kept alive until the frame is done.
    pub fn dispatch<P: ComputeShader + 'static>(
        &mut self,
        pipeline: &Arc<P>,
        bindings: &[Binding],
        push_constants: &[u8],
        groups: [u32; 3],
    ) -> Result<()> {
        self.backend
            .dispatch(pipeline.as_ref(), bindings, push_constants, groups)?;
        self.backend.keep_alive(pipeline.clone());
        Ok(())
    }
    /// Counts one recorded use of `module` in the device's shader-use
    /// table, for passes that record their own draws.
    pub fn count_shader_use(&mut self, module: &str, specialization: &str) {
        self.backend.count_shader_use(module, specialization)
    }
}
