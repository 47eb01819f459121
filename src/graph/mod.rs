//! A small frame graph: declare resources and passes with their accesses,
//! `compile` to a device-free [`Plan`] (order, lanes, sync2 barriers,
//! semaphores, ownership transfers, transients), then execute the plan.
//!
//! This module knows nothing of ambient occlusion.

mod access;
mod builder;
mod check;
mod compile;
mod execute;
mod plan;
mod resource;

pub use access::{Access, AccessInfo};
pub use builder::{FrameGraph, PassBuilder, PassId};
pub use check::check_plan;
pub use compile::{LaneMode, QueueClass, QueueSetup};
pub use execute::{
    Binding, ExternalSignal, ExternalWait, FrameStats, GraphExecutor, PassContext, PassTiming,
};
pub use plan::{Barrier, BarrierTarget, Lane, Plan, PlannedPass, Submission, Transient, Wait};
pub use resource::{
    format_aspect, format_texel_size, is_depth_format, is_storage_format, BufferDesc, BufferHandle,
    ExportState, ImageBounds, ImageDesc, ImageHandle, ImageProblem, ImportedBuffer, ImportedImage,
    Subresources, UNIVERSAL_IMAGE_BOUNDS,
};
