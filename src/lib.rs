//! # vkao
//!
//! Screen-space ambient occlusion on raw Vulkan, as nodes of a small frame
//! graph with explicit sync2 barriers and async-compute lanes.
//!
//! The layers, each using only those before it:
//!
//! * `base` (named through [`graph`]): device-free descriptions: the access
//!   table, image and buffer descriptions, the queue picture plans are
//!   compiled against.
//! * [`shader`]: device-free SPIR-V: the embedded modules, their reflection
//!   and generated interfaces, the registry of replacements and use counts.
//! * [`graph`]: declare passes and resources, compile to a device-free
//!   [`graph::Plan`], check plans.
//! * [`gpu`]: the Vulkan context, created headless or wrapped around an
//!   engine's own device, with validation counting.
//! * [`exec`]: pipelines and the executor: frame slots, transients,
//!   recording (into vkao's command buffers or the engine's), submission.
//! * [`ao`]: the techniques: one table ([`ao::Techniques`],
//!   [`ao::AoSettings`], [`ao::Preset`]), their nodes and inputs.
//! * `reference` and `scene` (feature `harness`): CPU twins, ray-traced
//!   ground truth, metrics, test scenes and the G-buffer pass, for tests
//!   and tools; engines do not get them.
//! * `fs` (public with feature `cli`): the one rule for reading and the one
//!   for writing the files a user names, which the tools follow.
//!
//! ```no_run
//! use vkao::ash::vk;
//! use vkao::{ao, exec::*, graph::*, gpu::*};
//! # fn main() -> vkao::Result<()> {
//! let gpu = Gpu::new(&GpuConfig::default())?;
//! let (w, h) = (256, 144);
//! let camera = ao::Camera::from_projection(vkao::glam::Mat4::perspective_rh(1.0, 16.0 / 9.0, 0.1, 100.0))?;
//! let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
//! let depth = Image::new(&gpu, "depth", ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT), usage)?;
//! let ao_usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED;
//! let ao_image = Image::new(&gpu, "ao", ImageDesc::new_2d(w, h, vk::Format::R8_UNORM), ao_usage)?;
//! let techniques = ao::Techniques::new(&gpu);
//! let settings: ao::AoSettings = "gtao:high".parse()?;
//! let mut executor = GraphExecutor::new(&gpu, LaneMode::Auto)?;
//! let mut graph = FrameGraph::new();
//! let inputs = ao::AoInputs {
//!     // As an upload (`Image::upload(.., next: Access::TransferDst)`) left it.
//!     depth: graph.import_image("depth", depth.import(Access::TransferDst)),
//!     normals: None,
//!     camera,
//!     output: graph.import_image("ao", ao_image.import(Access::Nothing)),
//!     frame: 0,
//!     queue: QueueClass::AsyncCompute,
//! };
//! let _ao = techniques.add(&mut graph, &inputs, &settings)?;
//! executor.execute(graph)?;
//! # Ok(()) }
//! ```

#![warn(missing_docs)]

pub mod ao;
// Its items are `graph`'s to name (one path per item): `vkao::graph::Access`,
// `vkao::graph::ImageDesc`, ...
mod base;
#[cfg(feature = "cli")]
pub mod cli;
#[cfg(feature = "harness")]
pub mod conformance;
mod error;
pub mod exec;
// The tools' read and write rules: public for them (feature `cli`), the
// library's own otherwise; an engine writes its files itself.
#[cfg(feature = "cli")]
pub mod fs;
#[cfg(not(feature = "cli"))]
mod fs;
pub mod gpu;
pub mod graph;
#[cfg(feature = "harness")]
pub mod reference;
#[cfg(feature = "harness")]
pub mod scene;
pub mod shader;

/// The Vulkan bindings vkao's API speaks, re-exported so engines name the
/// same version.
pub use ash;
pub use error::{Error, GraphError, Result};
/// The math types cameras are given in.
pub use glam;
pub use gpu::{Gpu, GpuConfig};
/// The allocator type [`gpu::ExternalDevice`] takes.
pub use gpu_allocator;

/// The README's Rust blocks, compiled as doc tests so the manual cannot
/// drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
