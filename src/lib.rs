//! # vkao
//!
//! Screen-space ambient occlusion on raw Vulkan, as nodes of a small frame
//! graph with explicit sync2 barriers and async-compute lanes.
//!
//! * [`gpu`]: the Vulkan context, created headless or wrapped around an
//!   engine's own device, with validation counting.
//! * [`graph`]: declare passes and resources, compile to a device-free
//!   [`graph::Plan`], execute with per-pass timestamps.
//! * [`shader`]: the embedded SPIR-V, its reflection, compute pipelines.
//! * [`ao`]: the AO nodes and their inputs.
//! * `reference` (feature `harness`): CPU versions of the same math, the
//!   ray-traced ground truth and the metrics, for tests and tools.
//! * `scene` (feature `harness`): test scenes, OBJ loading, the G-buffer pass.
//! * [`fs`]: file writes that either complete or leave the old file.
//!
//! ```no_run
//! use vkao::{ao, graph::*, gpu::*};
//! # fn main() -> vkao::Result<()> {
//! let gpu = Gpu::new(&GpuConfig::default())?;
//! let camera = ao::Camera::from_projection(glam::Mat4::perspective_rh(1.0, 16.0 / 9.0, 0.1, 100.0))?;
//! let depth = Image::new(&gpu, "depth", ImageDesc::new_2d(256, 144, ash::vk::Format::D32_SFLOAT),
//!     ash::vk::ImageUsageFlags::SAMPLED | ash::vk::ImageUsageFlags::TRANSFER_DST)?;
//! let linearize = ao::Linearize::new(&gpu)?;
//! let mut executor = GraphExecutor::new(&gpu, LaneMode::Auto)?;
//! let mut graph = FrameGraph::new();
//! let d = graph.import_image("depth", depth.import(Access::DepthAttachmentWrite));
//! let _linear = linearize.add(&mut graph, &camera, d, ash::vk::Format::R32_SFLOAT, QueueClass::Graphics)?;
//! executor.execute(graph)?;
//! # Ok(()) }
//! ```

#![warn(missing_docs)]

pub mod ao;
pub mod base;
mod error;
pub mod exec;
pub mod fs;
pub mod gpu;
pub mod graph;
#[cfg(feature = "harness")]
pub mod reference;
#[cfg(feature = "harness")]
pub mod scene;
pub mod shader;

pub use error::{Error, GraphError, Result};
pub use gpu::{Gpu, GpuConfig};
