//! Image descriptions checked against the device before Vulkan sees them.
//!
//! Drivers trust `vkCreateImage`'s caller: lavapipe corrupts its heap on a
//! 16x16 image with 32 mips, and an unsupported format/usage pair only makes
//! the validation layer speak. So every image vkao creates, and every image
//! an engine imports, passes through here first.

use super::Gpu;
use crate::base::{ImageBounds, ImageDesc, ImageProblem};
use crate::error::{Error, Result};
use ash::vk;

/// The format feature each usage needs in optimal tiling.
const USAGE_FEATURES: [(vk::ImageUsageFlags, vk::FormatFeatureFlags, &str); 6] = [
    (
        vk::ImageUsageFlags::SAMPLED,
        vk::FormatFeatureFlags::SAMPLED_IMAGE,
        "SAMPLED",
    ),
    (
        vk::ImageUsageFlags::STORAGE,
        vk::FormatFeatureFlags::STORAGE_IMAGE,
        "STORAGE",
    ),
    (
        vk::ImageUsageFlags::COLOR_ATTACHMENT,
        vk::FormatFeatureFlags::COLOR_ATTACHMENT,
        "COLOR_ATTACHMENT",
    ),
    (
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT,
        "DEPTH_STENCIL_ATTACHMENT",
    ),
    (
        vk::ImageUsageFlags::TRANSFER_SRC,
        vk::FormatFeatureFlags::TRANSFER_SRC,
        "TRANSFER_SRC",
    ),
    (
        vk::ImageUsageFlags::TRANSFER_DST,
        vk::FormatFeatureFlags::TRANSFER_DST,
        "TRANSFER_DST",
    ),
];

/// The usage bits vkao checks and creates. Transient and input attachments
/// carry rules of their own (which other usages they combine with), and
/// video or fragment-density usages need extensions vkao does not enable.
const KNOWN_USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::SAMPLED.as_raw()
        | vk::ImageUsageFlags::STORAGE.as_raw()
        | vk::ImageUsageFlags::COLOR_ATTACHMENT.as_raw()
        | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT.as_raw()
        | vk::ImageUsageFlags::TRANSFER_SRC.as_raw()
        | vk::ImageUsageFlags::TRANSFER_DST.as_raw(),
);

/// Usages that make an image an attachment, bounded by the framebuffer
/// limits as well as the image limits.
const ATTACHMENT_USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::COLOR_ATTACHMENT.as_raw()
        | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT.as_raw(),
);

/// The image limits of a physical device.
pub(crate) fn device_image_bounds(limits: &vk::PhysicalDeviceLimits) -> ImageBounds {
    ImageBounds {
        dimension_2d: limits.max_image_dimension2_d,
        dimension_3d: limits.max_image_dimension3_d,
        array_layers: limits.max_image_array_layers,
    }
}

/// Sizes beyond this device's limits (the description itself is sound).
pub(crate) fn exceeds_bounds(desc: &ImageDesc, device: &ImageBounds) -> Option<ImageProblem> {
    if let Some((field, v, limit)) = desc.dimension_beyond(device) {
        let name = if desc.extent.depth > 1 {
            "maxImageDimension3D"
        } else {
            "maxImageDimension2D"
        };
        return Some(ImageProblem::new(
            field,
            v.to_string(),
            format!("the device's {name} is {limit}"),
            "render at a size within the limit (or split the image)",
        ));
    }
    if desc.array_layers > device.array_layers {
        return Some(ImageProblem::new(
            "array_layers",
            desc.array_layers.to_string(),
            format!(
                "the device's maxImageArrayLayers is {}",
                device.array_layers
            ),
            "use fewer layers",
        ));
    }
    None
}

impl Gpu {
    /// Whether this device can create an image of `desc` with `usage`
    /// (optimal tiling, one sample, exclusive or concurrent alike). Checks,
    /// without creating anything: the description's own consistency (mip
    /// chain, 3D layers, format), the device's maxImageDimension2D/3D and
    /// maxImageArrayLayers, the format's features for each usage bit, and
    /// `vkGetPhysicalDeviceImageFormatProperties` for this combination. The
    /// error names the field, its value, the limit and the fix.
    pub fn check_image(
        &self,
        name: &str,
        desc: &ImageDesc,
        usage: vk::ImageUsageFlags,
    ) -> Result<()> {
        self.refuse(name, self.image_problem(desc, usage))
    }

    /// Like [`check_image`](Self::check_image) for an image someone else made
    /// and describes to vkao (an import): only this device's size limits.
    /// Its format and usage were the creator's to check, and descriptions no
    /// device can have were refused when the graph was compiled.
    pub(crate) fn check_imported_image(&self, name: &str, desc: &ImageDesc) -> Result<()> {
        self.refuse(name, exceeds_bounds(desc, &self.info().image_limits))
    }

    fn refuse(&self, name: &str, problem: Option<ImageProblem>) -> Result<()> {
        problem.map_or(Ok(()), |problem| {
            Err(Error::UnsupportedImage {
                image: name.to_owned(),
                device: self.info().name.clone(),
                problem: Box::new(problem),
            })
        })
    }

    fn image_problem(&self, desc: &ImageDesc, usage: vk::ImageUsageFlags) -> Option<ImageProblem> {
        if let Some(p) = desc.impossibility() {
            return Some(p);
        }
        if usage.is_empty() {
            return Some(ImageProblem::new(
                "usage",
                "empty".into(),
                "Vulkan images need at least one usage".into(),
                "give the usages the image serves (e.g. SAMPLED | STORAGE)",
            ));
        }
        if !KNOWN_USAGE.contains(usage) {
            return Some(ImageProblem::new(
                "usage",
                format!("{usage:?}"),
                "vkao only creates images with sampled, storage, colour or depth attachment and transfer usages"
                    .into(),
                "create images with other usages through your own allocator and import them",
            ));
        }
        if let Some(p) = exceeds_bounds(desc, &self.info().image_limits) {
            return Some(p);
        }
        let fb = self.info().max_framebuffer;
        if usage.intersects(ATTACHMENT_USAGE) {
            for (field, v, max, name) in [
                (
                    "extent.width",
                    desc.extent.width,
                    fb.width,
                    "maxFramebufferWidth",
                ),
                (
                    "extent.height",
                    desc.extent.height,
                    fb.height,
                    "maxFramebufferHeight",
                ),
            ] {
                if v > max {
                    return Some(ImageProblem::new(
                        field,
                        v.to_string(),
                        format!("an attachment is bounded by the device's {name}, {max}"),
                        "render at a size within the limit, or drop the attachment usage",
                    ));
                }
            }
        }
        let instance = self.instance();
        let pd = self.physical_device();
        let features = unsafe { instance.get_physical_device_format_properties(pd, desc.format) }
            .optimal_tiling_features;
        for (bit, feature, bit_name) in USAGE_FEATURES {
            if usage.contains(bit) && !features.contains(feature) {
                return Some(ImageProblem::new(
                    "usage",
                    format!("{bit_name} on {:?}", desc.format),
                    format!(
                        "the device does not support {feature:?} for {:?} in optimal tiling",
                        desc.format
                    ),
                    "pick a format the device supports for that usage (vkao's storage formats are listed by graph::is_storage_format)",
                ));
            }
        }
        let props = unsafe {
            instance.get_physical_device_image_format_properties(
                pd,
                desc.format,
                desc.image_type(),
                vk::ImageTiling::OPTIMAL,
                usage,
                vk::ImageCreateFlags::empty(),
            )
        };
        let props = match props {
            Ok(p) => p,
            Err(result) => {
                return Some(ImageProblem::new(
                    "format",
                    format!(
                        "{:?} as a {:?} image with {usage:?}",
                        desc.format,
                        desc.image_type()
                    ),
                    format!("vkGetPhysicalDeviceImageFormatProperties answers {result:?}"),
                    "pick another format, image type or usage",
                ))
            }
        };
        let e = desc.extent;
        let m = props.max_extent;
        for (field, v, max) in [
            ("extent.width", e.width, m.width),
            ("extent.height", e.height, m.height),
            ("extent.depth", e.depth, m.depth),
        ] {
            if v > max {
                return Some(ImageProblem::new(
                    field,
                    v.to_string(),
                    format!(
                        "{:?} images with this usage reach at most {max}",
                        desc.format
                    ),
                    "use a smaller size or another format",
                ));
            }
        }
        if desc.mip_levels > props.max_mip_levels {
            return Some(ImageProblem::new(
                "mip_levels",
                desc.mip_levels.to_string(),
                format!(
                    "{:?} images with this usage have at most {} mips",
                    desc.format, props.max_mip_levels
                ),
                "ask for fewer mips",
            ));
        }
        if desc.array_layers > props.max_array_layers {
            return Some(ImageProblem::new(
                "array_layers",
                desc.array_layers.to_string(),
                format!(
                    "{:?} images with this usage have at most {} layers",
                    desc.format, props.max_array_layers
                ),
                "use fewer layers",
            ));
        }
        if let Some(bytes) = desc.texel_bytes() {
            if bytes > props.max_resource_size {
                return Some(ImageProblem::new(
                    "extent",
                    format!(
                        "{}x{}x{} ({bytes} bytes with its mips and layers)",
                        e.width, e.height, e.depth
                    ),
                    format!(
                        "the device's largest {:?} image is {} bytes",
                        desc.format, props.max_resource_size
                    ),
                    "use a smaller size, fewer layers or a narrower format",
                ));
            }
        }
        None
    }
}
