//! One answer to "what does vkao need from an engine": for depth, normals
//! and output, the formats accepted, the usage needed, how vkao uses each
//! and the state it leaves each in; and the device's features, extensions
//! and formats ([`crate::gpu::device_requirements`]). The README's table
//! "What vkao needs from your engine" is this, and a test holds the two
//! equal and holds this to what every technique's plan really does.

#[allow(unused_imports)] // named by the docs
use super::inputs::{normal_encoding, output_format};
use super::DEPTH_INPUT_FORMATS;
use crate::base::Access;
use crate::gpu::{device_requirements, DeviceRequirements};
use ash::vk;

/// Normal-buffer formats vkao reads ([`normal_encoding`] says how each
/// encodes normals).
pub const NORMAL_INPUT_FORMATS: [vk::Format; 7] = [
    vk::Format::R16G16B16A16_SFLOAT,
    vk::Format::R32G32B32A32_SFLOAT,
    vk::Format::A2B10G10R10_UNORM_PACK32,
    vk::Format::A2R10G10B10_UNORM_PACK32,
    vk::Format::R8G8B8A8_UNORM,
    vk::Format::R16G16_SNORM,
    vk::Format::R16G16_UNORM,
];

/// Output formats vkao writes ([`output_format`] says where the
/// visibility goes in each).
pub const OUTPUT_FORMATS: [vk::Format; 3] = [
    vk::Format::R8_UNORM,
    vk::Format::R16_SFLOAT,
    vk::Format::R8G8B8A8_UNORM,
];

/// What vkao needs of one of the engine's images.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImageRequirement {
    /// Which image: "depth", "normals" or "output".
    pub image: &'static str,
    /// Whether the engine may leave it out (normals are rebuilt from depth).
    pub optional: bool,
    /// The formats accepted.
    pub formats: Vec<vk::Format>,
    /// The usage flags the image must have been created with, for vkao's
    /// own accesses (the import's claimed `current` state and any export
    /// need their own: `Access::info().image_usage`).
    pub usage: vk::ImageUsageFlags,
    /// How vkao's passes access it.
    pub accessed_as: Access,
    /// The state it is in after the frame unless the graph exports it
    /// (`FrameGraph::export_image`) in another: vkao's last access.
    pub left_in: Access,
}

/// Everything vkao needs from an engine.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Requirements {
    /// The instance and device.
    pub device: DeviceRequirements,
    /// The depth buffer (hardware depth or an R32_SFLOAT copy).
    pub depth: ImageRequirement,
    /// The normal buffer, when the engine gives one.
    pub normals: ImageRequirement,
    /// The image the AO is written to.
    pub output: ImageRequirement,
}

impl Requirements {
    /// The three images, in the order the README's table lists them.
    pub fn images(&self) -> [&ImageRequirement; 3] {
        [&self.depth, &self.normals, &self.output]
    }
}

/// What vkao needs from an engine; the same for every technique and
/// preset (the test `requirements_are_what_every_plan_does` holds each
/// technique's plans to it).
pub fn requirements() -> Requirements {
    let read = |image, optional, formats: &[vk::Format]| ImageRequirement {
        image,
        optional,
        formats: formats.to_vec(),
        usage: Access::ComputeSampledRead.info().image_usage,
        accessed_as: Access::ComputeSampledRead,
        left_in: Access::ComputeSampledRead,
    };
    Requirements {
        device: device_requirements(),
        depth: read("depth", false, &DEPTH_INPUT_FORMATS),
        normals: read("normals", true, &NORMAL_INPUT_FORMATS),
        output: ImageRequirement {
            image: "output",
            optional: false,
            formats: OUTPUT_FORMATS.to_vec(),
            usage: Access::ComputeStorageWrite.info().image_usage,
            accessed_as: Access::ComputeStorageWrite,
            left_in: Access::ComputeStorageWrite,
        },
    }
}
