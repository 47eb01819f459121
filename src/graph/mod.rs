//! A small frame graph: declare resources and passes with their accesses,
//! `compile` to a device-free [`Plan`] (order, lanes, sync2 barriers,
//! semaphores, ownership transfers, transients), and check plans. Running a
//! plan is `exec`'s job; this module needs no device and knows
//! nothing of ambient occlusion.

mod bind;
mod builder;
mod check;
mod compile;
mod plan;
mod record;
mod resource;

pub use crate::base::{
    format_aspect, format_texel_size, is_depth_format, is_storage_format, Access, AccessInfo,
    BufferDesc, ExportState, ImageBounds, ImageDesc, ImageProblem, ImportedBuffer, ImportedImage,
    QueueClass, QueueSetup, Subresources, UNIVERSAL_IMAGE_BOUNDS,
};
pub(crate) use builder::AccessDecl;
pub use builder::{FrameGraph, PassBuilder, PassId};
pub use check::{check_plan, Finding, FindingKind};
pub use compile::LaneMode;
pub use plan::{
    Barrier, BarrierTarget, Lane, MemoryRegion, Occupant, Plan, PlannedPass, Submission, Transient,
    Wait,
};
pub use record::{Binding, ComputeShader, PassContext, RecordBackend};
pub use resource::{BufferHandle, ImageHandle};
pub(crate) use resource::{Origin, ResourceKind};
