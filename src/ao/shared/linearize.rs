//! The linearize node: hardware depth (D32, D24S8, D16 or an R32F copy) to
//! view-space distance along the view axis, R32F or R16F. Sky gets +∞.

use crate::ao::camera::linearize_push;
use crate::ao::Camera;
use crate::error::{Error, Result};
use crate::exec::{PipelineSet, SpecConstants};
use crate::gpu::Gpu;
use crate::graph::{FrameGraph, ImageDesc, ImageHandle, QueueClass};
use crate::shader::interface as iface;
use crate::shader::Module;
use ash::vk;
use std::sync::Arc;

/// Formats the node reads depth from.
pub const DEPTH_INPUT_FORMATS: [vk::Format; 4] = [
    vk::Format::D32_SFLOAT,
    vk::Format::D24_UNORM_S8_UINT,
    vk::Format::D16_UNORM,
    vk::Format::R32_SFLOAT,
];

/// Pipelines of the linearize node, shared by every frame (and rebuilt
/// when a module is replaced on the device, as hot reload does).
#[derive(Debug, Clone)]
pub struct Linearize {
    pipelines: Arc<PipelineSet>,
}

impl Linearize {
    /// Builds the R32F and R16F variants.
    pub fn new(gpu: &Gpu) -> Result<Self> {
        let pipelines = PipelineSet::new(gpu);
        for module in [Module::LinearizeR32f, Module::LinearizeR16f] {
            pipelines.get(module, &SpecConstants::new())?;
        }
        Ok(Self {
            pipelines: Arc::new(pipelines),
        })
    }

    /// Adds the pass to `graph`; returns the linear-depth image (a transient
    /// of `format`, R32_SFLOAT or R16_SFLOAT, the size of `depth`).
    pub fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        camera: &Camera,
        depth: ImageHandle,
        format: vk::Format,
        queue: QueueClass,
    ) -> Result<ImageHandle> {
        let pipeline = match format {
            vk::Format::R32_SFLOAT => self
                .pipelines
                .get(Module::LinearizeR32f, &SpecConstants::new())?,
            vk::Format::R16_SFLOAT => self
                .pipelines
                .get(Module::LinearizeR16f, &SpecConstants::new())?,
            other => {
                return Err(Error::InvalidInput {
                    what: "linear depth format",
                    problem: format!("{other:?} is not supported; use R32_SFLOAT or R16_SFLOAT"),
                })
            }
        };
        let desc = graph.input_desc(depth, "depth handle")?;
        if !DEPTH_INPUT_FORMATS.contains(&desc.format) {
            return Err(Error::InvalidInput { what: "depth format", problem: format!("{:?} cannot be linearized; give D32_SFLOAT, D24_UNORM_S8_UINT, D16_UNORM or an R32_SFLOAT copy", desc.format) });
        }
        let (w, h) = (desc.extent.width, desc.extent.height);
        let out = graph.create_image("linear depth", ImageDesc::new_2d(w, h, format));
        let push = linearize_push!(iface::linearize::Push, camera, (w.max(1), h.max(1)), {});
        let mut pass = graph.add_pass("linearize depth", queue);
        pass.sampled(iface::linearize::binding::DEPTH_IN, depth);
        let out = pass.storage(iface::linearize::binding::LINEAR_OUT, out);
        pass.dispatch(&pipeline, &push, pipeline.groups_for(w, h, 1));
        Ok(out)
    }
}
