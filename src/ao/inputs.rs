//! What every AO technique reads and writes: depth, normals (given or
//! rebuilt), the camera, and the output image with its channel.

use super::Camera;
use super::NormalEncoding;
use crate::error::{Error, Result};
use crate::graph::{FrameGraph, ImageDesc, ImageHandle, QueueClass};
use crate::shader::interface::OutputFormat;
use crate::shader::Module;
use ash::vk;

/// The space an engine's normals are in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NormalSpace {
    /// View space (the space the projection maps to clip space).
    View,
    /// World space; the camera's view matrix brings them into view space,
    /// so [`Camera::with_view`] must have given one (the inputs are refused
    /// otherwise).
    World,
}

/// An engine's normal buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NormalInput {
    /// The image (RGBA16F, RGB10A2, RGBA8, or octahedral RG16 UNORM/SNORM).
    pub image: ImageHandle,
    /// Its space.
    pub space: NormalSpace,
}

impl NormalInput {
    /// View-space normals in `image`.
    pub fn view(image: ImageHandle) -> Self {
        Self {
            image,
            space: NormalSpace::View,
        }
    }

    /// World-space normals in `image`; the camera needs `Camera::with_view`.
    pub fn world(image: ImageHandle) -> Self {
        Self {
            image,
            space: NormalSpace::World,
        }
    }
}

/// Formats accepted for normal input, and how each encodes normals.
pub fn normal_encoding(format: vk::Format) -> Option<NormalEncoding> {
    Some(match format {
        vk::Format::R16G16B16A16_SFLOAT | vk::Format::R32G32B32A32_SFLOAT => NormalEncoding::Raw,
        vk::Format::A2B10G10R10_UNORM_PACK32
        | vk::Format::A2R10G10B10_UNORM_PACK32
        | vk::Format::R8G8B8A8_UNORM => NormalEncoding::Unorm,
        vk::Format::R16G16_SNORM => NormalEncoding::OctahedralSnorm,
        vk::Format::R16G16_UNORM => NormalEncoding::OctahedralUnorm,
        _ => return None,
    })
}

/// Where the visibility goes: R8 / R16F red, or RGBA8 alpha ("after
/// opaque", RGB = 0 so the engine can blend it onto its colour). Each
/// technique's last pass is the module variant for it.
pub fn output_format(format: vk::Format) -> Option<OutputFormat> {
    match format {
        vk::Format::R8_UNORM => Some(OutputFormat::R8),
        vk::Format::R16_SFLOAT => Some(OutputFormat::R16f),
        vk::Format::R8G8B8A8_UNORM => Some(OutputFormat::Alpha),
        _ => None,
    }
}

/// The variant of `base`'s family that writes `output`.
pub(crate) fn output_variant(base: Module, output: OutputFormat) -> Result<Module> {
    base.with_output(output).ok_or_else(|| Error::Shader {
        module: base.name().to_owned(),
        problem: format!("glsl/modules.txt lists no {output:?} output variant of it"),
    })
}

/// The inputs of one AO evaluation.
#[derive(Debug, Clone, Copy)]
pub struct AoInputs {
    /// Hardware depth (D32_SFLOAT, D24_UNORM_S8_UINT, D16_UNORM or R32_SFLOAT).
    pub depth: ImageHandle,
    /// Engine normals, or `None` to rebuild them from depth.
    pub normals: Option<NormalInput>,
    /// The camera (with its view matrix when normals are in world space).
    pub camera: Camera,
    /// The image the visibility is written to (imported; R8_UNORM,
    /// R16_SFLOAT or R8G8B8A8_UNORM for alpha).
    pub output: ImageHandle,
    /// Frame number, rotating noise over time.
    pub frame: u32,
    /// The lane the AO passes run on.
    pub queue: QueueClass,
}

/// The checked shape of the inputs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CheckedInputs {
    pub width: u32,
    pub height: u32,
    pub normal_encoding: Option<NormalEncoding>,
    pub output_format: OutputFormat,
}

impl CheckedInputs {
    /// The shaders' NORMAL_MODE: the engine buffer's encoding when normals
    /// are given, else the quality they are rebuilt from depth with.
    pub fn normal_mode(&self, rebuilt: super::NormalQuality) -> i32 {
        self.normal_encoding
            .map(|e| e.shader_mode())
            .unwrap_or(rebuilt.shader_mode())
    }
}

fn desc(graph: &FrameGraph<'_>, h: ImageHandle, what: &'static str) -> Result<ImageDesc> {
    graph.image_desc(h).ok_or_else(|| Error::InvalidInput {
        what,
        problem: "the handle does not name an image of this frame graph".into(),
    })
}

impl AoInputs {
    /// Checks formats and sizes against what the passes can read and write.
    pub(crate) fn check(&self, graph: &FrameGraph<'_>) -> Result<CheckedInputs> {
        let d = desc(graph, self.depth, "depth image")?;
        if !super::DEPTH_INPUT_FORMATS.contains(&d.format) {
            return Err(Error::InvalidInput { what: "depth image", problem: format!("{:?} is not supported; give D32_SFLOAT, D24_UNORM_S8_UINT, D16_UNORM or an R32_SFLOAT copy", d.format) });
        }
        let (width, height) = (d.extent.width, d.extent.height);
        let normal_encoding = match self.normals {
            None => None,
            Some(n) => {
                let nd = desc(graph, n.image, "normal image")?;
                let enc = normal_encoding(nd.format).ok_or_else(|| Error::InvalidInput {
                    what: "normal image",
                    problem: format!("{:?} is not a normal format vkao reads; use R16G16B16A16_SFLOAT, A2B10G10R10_UNORM_PACK32, R8G8B8A8_UNORM or octahedral R16G16_UNORM/SNORM", nd.format),
                })?;
                // Twice the depth's size (rounded up) is the half-resolution
                // evaluation's full-resolution buffer, read at every other texel.
                let (nw, nh) = (nd.extent.width, nd.extent.height);
                if (nw, nh) != (width, height)
                    && (nw.div_ceil(2), nh.div_ceil(2)) != (width, height)
                {
                    return Err(Error::InvalidInput { what: "normal image", problem: format!("it is {nw}x{nh} but the depth is {width}x{height}; give both at the same size") });
                }
                if n.space == NormalSpace::World && !self.camera.has_view() {
                    return Err(Error::InvalidInput { what: "normal image", problem: "its normals are in world space, but the camera has no view matrix to bring them into view space; give it with Camera::with_view(world_to_view), or declare NormalSpace::View for view-space normals".into() });
                }
                Some(enc)
            }
        };
        let od = desc(graph, self.output, "output image")?;
        let output_format = output_format(od.format).ok_or_else(|| Error::InvalidInput { what: "output image", problem: format!("{:?} cannot receive AO; use R8_UNORM, R16_SFLOAT or R8G8B8A8_UNORM (visibility in alpha)", od.format) })?;
        if (od.extent.width, od.extent.height) != (width, height) {
            return Err(Error::InvalidInput { what: "output image", problem: format!("it is {}x{} but the depth is {width}x{height}; vkao writes AO at the depth's size", od.extent.width, od.extent.height) });
        }
        Ok(CheckedInputs {
            width,
            height,
            normal_encoding,
            output_format,
        })
    }
}
