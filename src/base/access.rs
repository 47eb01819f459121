//! The one access vocabulary of the frame graph. Each `Access` fixes the
//! sync2 stage and access masks, the image layout and the usage flag that a
//! resource needs for it, so barriers and transient usage are derived from
//! declarations and never written by hand.

use ash::vk;

/// How a pass (or the outside world) touches a resource.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Access {
    /// Not accessed: the state of a fresh transient. Its contents are undefined.
    Nothing,
    /// Compute shader reads the image through a sampler (texture / texelFetch).
    ComputeSampledRead,
    /// Compute shader reads a storage image or storage buffer.
    ComputeStorageRead,
    /// Compute shader writes a storage image or storage buffer without reading it.
    ComputeStorageWrite,
    /// Compute shader reads and writes a storage image or storage buffer.
    ComputeStorageReadWrite,
    /// Compute shader reads a uniform buffer.
    ComputeUniformRead,
    /// Vertex shader reads a uniform buffer.
    VertexUniformRead,
    /// Fragment shader samples the image.
    FragmentSampledRead,
    /// Fragment shader reads a uniform buffer.
    FragmentUniformRead,
    /// Vertex input reads the buffer as vertices.
    VertexBufferRead,
    /// Vertex input reads the buffer as indices.
    IndexBufferRead,
    /// Rendered to as a colour attachment.
    ColorAttachmentWrite,
    /// Depth test and write.
    DepthAttachmentWrite,
    /// Depth test without writes (read-only depth attachment).
    DepthAttachmentRead,
    /// Source of a copy or blit.
    TransferSrc,
    /// Destination of a copy, blit or clear.
    TransferDst,
    /// Host reads after the GPU wrote (readback buffers).
    HostRead,
    /// Host wrote before the GPU reads (upload buffers).
    HostWrite,
    /// Handed to the presentation engine. Its stage is ALL_COMMANDS (with
    /// no memory access) so the transition out of it chains with whatever
    /// stage the acquire semaphore's wait names.
    Present,
    /// Any stage may read or write; GENERAL layout. For imports whose last use
    /// is unknown: correct but synchronises everything.
    General,
}

/// The Vulkan meaning of an [`Access`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AccessInfo {
    /// Pipeline stages that perform the access.
    pub stage: vk::PipelineStageFlags2,
    /// Memory access types.
    pub access: vk::AccessFlags2,
    /// Image layout required (images only).
    pub layout: vk::ImageLayout,
    /// Image usage the image must have (empty when none is needed).
    pub image_usage: vk::ImageUsageFlags,
    /// Buffer usage the buffer must have (empty when none is needed).
    pub buffer_usage: vk::BufferUsageFlags,
    /// Whether the access writes.
    pub writes: bool,
    /// Whether the access reads.
    pub reads: bool,
    /// Whether images may use it.
    pub for_images: bool,
    /// Whether buffers may use it.
    pub for_buffers: bool,
}

impl Access {
    /// Every access, for tables and tests.
    pub const ALL: [Access; 20] = [
        Access::Nothing,
        Access::ComputeSampledRead,
        Access::ComputeStorageRead,
        Access::ComputeStorageWrite,
        Access::ComputeStorageReadWrite,
        Access::ComputeUniformRead,
        Access::VertexUniformRead,
        Access::FragmentSampledRead,
        Access::FragmentUniformRead,
        Access::VertexBufferRead,
        Access::IndexBufferRead,
        Access::ColorAttachmentWrite,
        Access::DepthAttachmentWrite,
        Access::DepthAttachmentRead,
        Access::TransferSrc,
        Access::TransferDst,
        Access::HostRead,
        Access::HostWrite,
        Access::Present,
        Access::General,
    ];

    /// The stage, access, layout and usage of this access.
    pub fn info(self) -> AccessInfo {
        use vk::AccessFlags2 as A;
        use vk::BufferUsageFlags as B;
        use vk::ImageLayout as L;
        use vk::ImageUsageFlags as U;
        use vk::PipelineStageFlags2 as S;
        #[rustfmt::skip]
        let (stage, access, layout, image_usage, buffer_usage, writes, reads, imgs, bufs) =
            match self {
                Access::Nothing => (S::NONE, A::NONE, L::UNDEFINED, U::empty(), B::empty(), false, false, true, true),
                Access::ComputeSampledRead => (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL, U::SAMPLED, B::empty(), false, true, true, false),
                Access::ComputeStorageRead => (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ, L::GENERAL, U::STORAGE, B::STORAGE_BUFFER, false, true, true, true),
                Access::ComputeStorageWrite => (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL, U::STORAGE, B::STORAGE_BUFFER, true, false, true, true),
                Access::ComputeStorageReadWrite => (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE, L::GENERAL, U::STORAGE, B::STORAGE_BUFFER, true, true, true, true),
                Access::ComputeUniformRead => (S::COMPUTE_SHADER, A::UNIFORM_READ, L::UNDEFINED, U::empty(), B::UNIFORM_BUFFER, false, true, false, true),
                Access::VertexUniformRead => (S::VERTEX_SHADER, A::UNIFORM_READ, L::UNDEFINED, U::empty(), B::UNIFORM_BUFFER, false, true, false, true),
                Access::FragmentSampledRead => (S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL, U::SAMPLED, B::empty(), false, true, true, false),
                Access::FragmentUniformRead => (S::FRAGMENT_SHADER, A::UNIFORM_READ, L::UNDEFINED, U::empty(), B::UNIFORM_BUFFER, false, true, false, true),
                Access::VertexBufferRead => (S::VERTEX_ATTRIBUTE_INPUT, A::VERTEX_ATTRIBUTE_READ, L::UNDEFINED, U::empty(), B::VERTEX_BUFFER, false, true, false, true),
                Access::IndexBufferRead => (S::INDEX_INPUT, A::INDEX_READ, L::UNDEFINED, U::empty(), B::INDEX_BUFFER, false, true, false, true),
                Access::ColorAttachmentWrite => (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE, L::COLOR_ATTACHMENT_OPTIMAL, U::COLOR_ATTACHMENT, B::empty(), true, true, true, false),
                Access::DepthAttachmentWrite => (S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS, A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE, L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL, U::DEPTH_STENCIL_ATTACHMENT, B::empty(), true, true, true, false),
                Access::DepthAttachmentRead => (S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS, A::DEPTH_STENCIL_ATTACHMENT_READ, L::DEPTH_STENCIL_READ_ONLY_OPTIMAL, U::DEPTH_STENCIL_ATTACHMENT, B::empty(), false, true, true, false),
                Access::TransferSrc => (S::COPY | S::BLIT | S::CLEAR, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL, U::TRANSFER_SRC, B::TRANSFER_SRC, false, true, true, true),
                Access::TransferDst => (S::COPY | S::BLIT | S::CLEAR, A::TRANSFER_WRITE, L::TRANSFER_DST_OPTIMAL, U::TRANSFER_DST, B::TRANSFER_DST, true, false, true, true),
                Access::HostRead => (S::HOST, A::HOST_READ, L::GENERAL, U::empty(), B::empty(), false, true, true, true),
                Access::HostWrite => (S::HOST, A::HOST_WRITE, L::GENERAL, U::empty(), B::empty(), true, false, true, true),
                Access::Present => (S::ALL_COMMANDS, A::NONE, L::PRESENT_SRC_KHR, U::empty(), B::empty(), false, true, true, false),
                Access::General => (S::ALL_COMMANDS, A::MEMORY_READ | A::MEMORY_WRITE, L::GENERAL, U::empty(), B::empty(), true, true, true, true),
            };
        AccessInfo {
            stage,
            access,
            layout,
            image_usage,
            buffer_usage,
            writes,
            reads,
            for_images: imgs,
            for_buffers: bufs,
        }
    }

    /// Whether this access writes (a write creates a new version of a handle).
    pub fn writes(self) -> bool {
        self.info().writes
    }

    /// Whether the access needs a storage-capable format.
    pub fn needs_storage(self) -> bool {
        self.info()
            .image_usage
            .contains(vk::ImageUsageFlags::STORAGE)
    }

    /// The queue class whose pipeline runs this access, used to reject e.g.
    /// colour attachments on the async-compute lane.
    pub fn needs_graphics_queue(self) -> bool {
        let s = self.info().stage;
        s.intersects(
            vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT
                | vk::PipelineStageFlags2::INDEX_INPUT
                | vk::PipelineStageFlags2::VERTEX_SHADER
                | vk::PipelineStageFlags2::FRAGMENT_SHADER
                | vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS
                | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        )
    }
}

/// Stages a compute-only queue family supports in barriers and waits (the
/// synchronization2 table of supported stages, less those of extensions
/// vkao does not enable).
pub const COMPUTE_QUEUE_STAGES: vk::PipelineStageFlags2 = vk::PipelineStageFlags2::from_raw(
    vk::PipelineStageFlags2::TOP_OF_PIPE.as_raw()
        | vk::PipelineStageFlags2::BOTTOM_OF_PIPE.as_raw()
        | vk::PipelineStageFlags2::ALL_COMMANDS.as_raw()
        | vk::PipelineStageFlags2::DRAW_INDIRECT.as_raw()
        | vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()
        | vk::PipelineStageFlags2::ALL_TRANSFER.as_raw()
        | vk::PipelineStageFlags2::COPY.as_raw()
        | vk::PipelineStageFlags2::BLIT.as_raw()
        | vk::PipelineStageFlags2::RESOLVE.as_raw()
        | vk::PipelineStageFlags2::CLEAR.as_raw()
        | vk::PipelineStageFlags2::HOST.as_raw(),
);
