//! Descriptions of images and buffers, and the checks every device agrees
//! on, shared by the graph (which plans with them) and the device layer
//! (which creates and imports them).

use super::Access;
use ash::vk;

/// Shape and format of an image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    /// Texel format.
    pub format: vk::Format,
    /// Size in texels; depth > 1 makes a 3D image.
    pub extent: vk::Extent3D,
    /// Number of mip levels.
    pub mip_levels: u32,
    /// Number of array layers.
    pub array_layers: u32,
}

impl ImageDesc {
    /// A single-mip, single-layer 2D image.
    pub fn new_2d(width: u32, height: u32, format: vk::Format) -> Self {
        Self {
            format,
            extent: vk::Extent3D {
                width,
                height,
                depth: 1,
            },
            mip_levels: 1,
            array_layers: 1,
        }
    }

    /// The same image with `mip_levels` mips.
    pub fn with_mips(mut self, mip_levels: u32) -> Self {
        self.mip_levels = mip_levels;
        self
    }

    /// The same image with `mip_levels` mips, or the full chain where the
    /// image is too small for that many (a 1x1 image has one mip).
    pub fn with_mips_up_to(self, mip_levels: u32) -> Self {
        self.with_mips(mip_levels.min(self.full_mip_chain()))
    }

    /// The same image with `array_layers` layers.
    pub fn with_layers(mut self, array_layers: u32) -> Self {
        self.array_layers = array_layers;
        self
    }

    /// Image type implied by the extent.
    pub fn image_type(&self) -> vk::ImageType {
        if self.extent.depth > 1 {
            vk::ImageType::TYPE_3D
        } else {
            vk::ImageType::TYPE_2D
        }
    }

    /// Extent of mip `level` (never zero in any dimension).
    pub fn mip_extent(&self, level: u32) -> vk::Extent3D {
        let shrink = |v: u32| (v >> level.min(31)).max(1);
        vk::Extent3D {
            width: shrink(self.extent.width),
            height: shrink(self.extent.height),
            depth: shrink(self.extent.depth),
        }
    }

    /// Number of subresources (mips × layers).
    pub fn subresource_count(&self) -> usize {
        self.mip_levels as usize * self.array_layers as usize
    }

    /// Aspect mask covering every aspect of the format, as barriers need it.
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        format_aspect(self.format)
    }

    /// Bytes of every mip and layer, where the format's texel size is
    /// known; the driver's own figure adds alignment, so this is a lower
    /// bound.
    pub fn texel_bytes(&self) -> Option<u64> {
        let texel = format_texel_size(self.format)? as u64;
        let texels: u64 = (0..self.mip_levels)
            .map(|l| {
                let e = self.mip_extent(l);
                e.width as u64 * e.height as u64 * e.depth as u64
            })
            .sum();
        texels
            .checked_mul(texel)?
            .checked_mul(self.array_layers as u64)
    }

    /// Mips in the full chain of this extent (a 1x1 image has one).
    pub fn full_mip_chain(&self) -> u32 {
        let e = self.extent;
        32 - e.width.max(e.height).max(e.depth).max(1).leading_zeros()
    }

    /// The first dimension beyond `bounds` (2D or 3D by the extent), with
    /// its value and the bound it broke.
    pub(crate) fn dimension_beyond(
        &self,
        bounds: &ImageBounds,
    ) -> Option<(&'static str, u32, u32)> {
        let e = self.extent;
        let limit = if e.depth > 1 {
            bounds.dimension_3d
        } else {
            bounds.dimension_2d
        };
        [
            ("extent.width", e.width),
            ("extent.height", e.height),
            ("extent.depth", e.depth),
        ]
        .into_iter()
        .find(|&(_, v)| v > limit)
        .map(|(field, v)| (field, v, limit))
    }

    /// What makes this description impossible on every Vulkan device, found
    /// without one: counts of zero, a mip chain longer than the extent has,
    /// a layered 3D image, no format, or sizes beyond [`UNIVERSAL_IMAGE_BOUNDS`].
    /// A description that passes may still exceed one device's limits; the
    /// device check (`Gpu::check_image`) catches those.
    pub fn impossibility(&self) -> Option<ImageProblem> {
        let e = self.extent;
        let b = UNIVERSAL_IMAGE_BOUNDS;
        let problem = ImageProblem::new;
        for (field, v) in [
            ("extent.width", e.width),
            ("extent.height", e.height),
            ("extent.depth", e.depth),
            ("mip_levels", self.mip_levels),
            ("array_layers", self.array_layers),
        ] {
            if v == 0 {
                return Some(problem(
                    field,
                    "0".into(),
                    "every count must be at least 1".into(),
                    "give the image a size of at least 1x1x1 with 1 mip and 1 layer",
                ));
            }
        }
        if self.format == vk::Format::UNDEFINED {
            return Some(problem(
                "format",
                "UNDEFINED".into(),
                "an image needs a texel format".into(),
                "name the format the image holds, e.g. R8_UNORM",
            ));
        }
        if let Some((field, v, limit)) = self.dimension_beyond(&b) {
            return Some(problem(
                field,
                v.to_string(),
                format!("no Vulkan device makes images larger than {limit} in that dimension"),
                "check the size the image was described with (a width or height read from the wrong place?)",
            ));
        }
        if self.mip_levels > self.full_mip_chain() {
            return Some(problem(
                "mip_levels",
                self.mip_levels.to_string(),
                format!(
                    "a {}x{}x{} image has at most {} mips (its full chain)",
                    e.width,
                    e.height,
                    e.depth,
                    self.full_mip_chain()
                ),
                "ask for fewer mips, or use ImageDesc::with_mips_up_to, which stops at the full chain",
            ));
        }
        if e.depth > 1 && self.array_layers > 1 {
            return Some(problem(
                "array_layers",
                self.array_layers.to_string(),
                format!("a 3D image (depth {}) has exactly 1 layer", e.depth),
                "use depth 1 for a layered 2D image, or 1 layer for a 3D image",
            ));
        }
        if self.array_layers > b.array_layers {
            return Some(problem(
                "array_layers",
                self.array_layers.to_string(),
                format!(
                    "no Vulkan device makes images with more than {} layers",
                    b.array_layers
                ),
                "check the layer count the image was described with",
            ));
        }
        None
    }
}

/// Sizes no Vulkan device exceeds, so a description beyond them is refused
/// before any device is asked. They also bound the per-subresource state the
/// plan compiler keeps (at most 17 mips x 16384 layers per image).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageBounds {
    /// Largest width or height of a 1D/2D image.
    pub dimension_2d: u32,
    /// Largest width, height or depth of a 3D image.
    pub dimension_3d: u32,
    /// Most array layers.
    pub array_layers: u32,
}

/// Twice the largest limits devices report today (maxImageDimension2D 32768,
/// maxImageDimension3D 16384, maxImageArrayLayers 8192), so no real image is
/// refused here while a garbage description is.
pub const UNIVERSAL_IMAGE_BOUNDS: ImageBounds = ImageBounds {
    dimension_2d: 65536,
    dimension_3d: 32768,
    array_layers: 16384,
};

/// Why an image description cannot be made: the field, its value, the limit
/// it broke and what to do instead.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImageProblem {
    /// The `ImageDesc` field (or `usage`, `format`) at fault.
    pub field: &'static str,
    /// Its value.
    pub value: String,
    /// The limit it broke, with whose limit it is.
    pub limit: String,
    /// What to do instead.
    pub fix: String,
}

impl ImageProblem {
    pub(crate) fn new(field: &'static str, value: String, limit: String, fix: &str) -> Self {
        Self {
            field,
            value,
            limit,
            fix: fix.to_owned(),
        }
    }
}

impl std::fmt::Display for ImageProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} is {}, but {}; {}",
            self.field, self.value, self.limit, self.fix
        )
    }
}

/// All aspects of a format.
pub fn format_aspect(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D16_UNORM | vk::Format::D32_SFLOAT | vk::Format::X8_D24_UNORM_PACK32 => {
            vk::ImageAspectFlags::DEPTH
        }
        vk::Format::D16_UNORM_S8_UINT
        | vk::Format::D24_UNORM_S8_UINT
        | vk::Format::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        vk::Format::S8_UINT => vk::ImageAspectFlags::STENCIL,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Whether a format is a depth (or depth-stencil) format.
pub fn is_depth_format(format: vk::Format) -> bool {
    format_aspect(format).contains(vk::ImageAspectFlags::DEPTH)
}

/// Formats vkao accepts as storage images. Vulkan requires storage support for
/// these on every implementation that has `shaderStorageImageExtendedFormats`
/// (all desktop drivers and lavapipe); depth, sRGB and packed formats are out.
pub fn is_storage_format(format: vk::Format) -> bool {
    use vk::Format as F;
    matches!(
        format,
        F::R8_UNORM
            | F::R8_SNORM
            | F::R8_UINT
            | F::R8G8_UNORM
            | F::R8G8B8A8_UNORM
            | F::R8G8B8A8_SNORM
            | F::R8G8B8A8_UINT
            | F::R16_SFLOAT
            | F::R16_UNORM
            | F::R16_UINT
            | F::R16G16_SFLOAT
            | F::R16G16_UNORM
            | F::R16G16B16A16_SFLOAT
            | F::R16G16B16A16_UNORM
            | F::R32_SFLOAT
            | F::R32_UINT
            | F::R32_SINT
            | F::R32G32_SFLOAT
            | F::R32G32_UINT
            | F::R32G32B32A32_SFLOAT
            | F::R32G32B32A32_UINT
            | F::A2B10G10R10_UNORM_PACK32
            | F::B10G11R11_UFLOAT_PACK32
    )
}

/// Bytes per texel of the formats vkao creates (memory estimates and uploads).
pub fn format_texel_size(format: vk::Format) -> Option<u32> {
    use vk::Format as F;
    Some(match format {
        F::R8_UNORM | F::R8_SNORM | F::R8_UINT | F::S8_UINT => 1,
        F::R8G8_UNORM | F::R16_SFLOAT | F::R16_UNORM | F::R16_UINT | F::D16_UNORM => 2,
        F::R8G8B8A8_UNORM
        | F::R8G8B8A8_SNORM
        | F::R8G8B8A8_UINT
        | F::B8G8R8A8_UNORM
        | F::B8G8R8A8_SRGB
        | F::R8G8B8A8_SRGB
        | F::R16G16_SFLOAT
        | F::R16G16_UNORM
        | F::R16G16_SNORM
        | F::R32_SFLOAT
        | F::R32_UINT
        | F::R32_SINT
        | F::A2B10G10R10_UNORM_PACK32
        | F::B10G11R11_UFLOAT_PACK32
        | F::D32_SFLOAT
        | F::D24_UNORM_S8_UINT
        | F::X8_D24_UNORM_PACK32 => 4,
        F::R16G16B16A16_SFLOAT | F::R16G16B16A16_UNORM | F::R32G32_SFLOAT | F::R32G32_UINT => 8,
        F::R32G32B32A32_SFLOAT | F::R32G32B32A32_UINT => 16,
        _ => return None,
    })
}

/// Size of a buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BufferDesc {
    /// Size in bytes.
    pub size: u64,
}

/// A range of mips and layers of an image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Subresources {
    /// First mip.
    pub base_mip: u32,
    /// Number of mips; `u32::MAX` means all remaining.
    pub mip_count: u32,
    /// First layer.
    pub base_layer: u32,
    /// Number of layers; `u32::MAX` means all remaining.
    pub layer_count: u32,
}

impl Subresources {
    /// Every mip and layer.
    pub const ALL: Subresources = Subresources {
        base_mip: 0,
        mip_count: u32::MAX,
        base_layer: 0,
        layer_count: u32::MAX,
    };

    /// One mip, all layers.
    pub fn mip(level: u32) -> Self {
        Self {
            base_mip: level,
            mip_count: 1,
            ..Self::ALL
        }
    }

    /// One layer, all mips.
    pub fn layer(layer: u32) -> Self {
        Self {
            base_layer: layer,
            layer_count: 1,
            ..Self::ALL
        }
    }

    /// Resolves `u32::MAX` counts against an image; `None` if out of range.
    pub fn resolve(self, desc: &ImageDesc) -> Option<(u32, u32, u32, u32)> {
        let mip_end = if self.mip_count == u32::MAX {
            desc.mip_levels
        } else {
            self.base_mip.checked_add(self.mip_count)?
        };
        let layer_end = if self.layer_count == u32::MAX {
            desc.array_layers
        } else {
            self.base_layer.checked_add(self.layer_count)?
        };
        (self.base_mip < mip_end
            && mip_end <= desc.mip_levels
            && self.base_layer < layer_end
            && layer_end <= desc.array_layers)
            .then_some((self.base_mip, mip_end, self.base_layer, layer_end))
    }
}

/// An image owned by the caller that the graph reads or writes.
#[derive(Debug, Clone, Copy)]
pub struct ImportedImage {
    /// The image.
    pub image: vk::Image,
    /// Its shape and format.
    pub desc: ImageDesc,
    /// Usage flags it was created with; accesses it lacks are compile errors.
    pub usage: vk::ImageUsageFlags,
    /// How it was last accessed before this frame (its layout follows). Use
    /// `Access::Nothing` only for an image whose contents may be discarded.
    pub current: Access,
    /// Queue family that owns it now (`vk::QUEUE_FAMILY_IGNORED` for
    /// CONCURRENT images).
    pub queue_family: u32,
}

/// A buffer owned by the caller that the graph reads or writes.
#[derive(Debug, Clone, Copy)]
pub struct ImportedBuffer {
    /// The buffer.
    pub buffer: vk::Buffer,
    /// Its size.
    pub desc: BufferDesc,
    /// Usage flags it was created with.
    pub usage: vk::BufferUsageFlags,
    /// How it was last accessed before this frame.
    pub current: Access,
    /// Queue family that owns it now.
    pub queue_family: u32,
}

/// The state an exported resource must be left in after the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExportState {
    /// The access the caller's next use will make.
    pub access: Access,
    /// The queue family that will use it next; `None` keeps whichever lane
    /// used it last.
    pub queue_family: Option<u32>,
}
