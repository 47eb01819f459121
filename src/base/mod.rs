//! The device-free core every other layer builds on: the access table,
//! image and buffer descriptions, and the queue picture a plan is compiled
//! against. Nothing here touches Vulkan objects.

mod access;
mod queue;
mod resource;

pub use access::{Access, AccessInfo, COMPUTE_QUEUE_STAGES};
pub use queue::{QueueClass, QueueSetup};
pub use resource::{
    format_aspect, format_texel_size, is_depth_format, is_storage_format, BufferDesc, ExportState,
    ImageBounds, ImageDesc, ImageProblem, ImportedBuffer, ImportedImage, Subresources,
    UNIVERSAL_IMAGE_BOUNDS,
};
