//! The one error type of the crate. Every variant names what was wrong and how
//! to fix it, because the caller usually cannot see vkao's internals.

use ash::vk;

/// Result alias used by every public function.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in vkao.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The Vulkan loader could not be opened.
    #[error("could not load the Vulkan loader ({0}); install libvulkan1 and a driver such as mesa-vulkan-drivers")]
    Loader(String),

    /// A Vulkan call failed.
    #[error("{call} failed with {result:?}")]
    Vulkan {
        /// The entry point that failed.
        call: &'static str,
        /// What it returned.
        result: vk::Result,
    },

    /// The Vulkan loader is there but no driver is.
    #[error("no Vulkan driver was found ({detail}); install one (Debian: apt-get install mesa-vulkan-drivers gives the lavapipe CPU driver) or select an installed one with VK_ICD_FILENAMES=/usr/share/vulkan/icd.d/NAME.json")]
    NoDriver {
        /// What the loader answered.
        detail: String,
    },

    /// Validation was asked for but the layer is not installed.
    #[error("validation was requested but VK_LAYER_KHRONOS_validation is not installed; install vulkan-validationlayers or turn validation off (VKAO_VALIDATION=0)")]
    ValidationLayerMissing,

    /// No physical device satisfies the requirements.
    #[error("no usable Vulkan device: {reason}; devices seen: [{seen}]")]
    NoDevice {
        /// Why each candidate was rejected or what the filter asked for.
        reason: String,
        /// Names of the devices the loader reported.
        seen: String,
    },

    /// The device lacks a feature vkao needs.
    #[error("device '{device}' lacks {feature}, which vkao needs (gpu::device_requirements lists all it uses); pick another device")]
    MissingFeature {
        /// Device name.
        device: String,
        /// The feature that is missing.
        feature: &'static str,
    },

    /// An engine's instance or device was created without something vkao
    /// uses (see `gpu::device_requirements`); nothing was made on it.
    #[error(
        "the engine's instance or device does not have {what} enabled, which vkao uses; {fix}"
    )]
    NotEnabled {
        /// The feature (struct and field), extension or version.
        what: String,
        /// How to enable it.
        fix: String,
    },

    /// An image description the device cannot make; it was refused before
    /// any Vulkan object was created.
    #[error("image '{image}' on '{device}': {problem}")]
    UnsupportedImage {
        /// The image's name.
        image: String,
        /// The device's name.
        device: String,
        /// The field at fault, its value, the device's limit and the fix.
        problem: Box<crate::base::ImageProblem>,
    },

    /// gpu-allocator could not satisfy an allocation.
    #[error("memory allocation for '{what}' failed: {source}")]
    Allocation {
        /// Which resource was being allocated.
        what: String,
        /// The allocator's own error.
        #[source]
        source: gpu_allocator::AllocationError,
    },

    /// A lock around shared state was poisoned by a panic elsewhere.
    #[error("the {0} lock was poisoned by a panic on another thread")]
    Poisoned(&'static str),

    /// A frame-graph declaration is invalid; `compile` reports these.
    #[error("frame graph: {0}")]
    Graph(#[from] GraphError),

    /// SPIR-V could not be parsed or does not match what the caller binds.
    #[error("shader '{module}': {problem}")]
    Shader {
        /// Module name.
        module: String,
        /// What is wrong.
        problem: String,
    },

    /// An input value is outside what the API accepts.
    #[error("invalid {what}: {problem}")]
    InvalidInput {
        /// The parameter at fault.
        what: &'static str,
        /// What is wrong and what would be accepted.
        problem: String,
    },

    /// An I/O error while reading or writing a file vkao manages.
    #[error("{what} '{path}': {source}")]
    Io {
        /// What vkao was doing.
        what: &'static str,
        /// The file concerned.
        path: std::path::PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
}

/// Errors found while compiling a frame graph. They are detected without a
/// device, so a broken graph never reaches the GPU.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum GraphError {
    /// A handle made by another `FrameGraph` was used here.
    #[error("pass '{pass}' uses resource #{index} from another frame graph; handles are only valid in the graph that created them")]
    ForeignHandle {
        /// The pass that used it ("" for graph-level calls).
        pass: String,
        /// Index of the resource in its own graph.
        index: u32,
    },
    /// A handle index that does not exist in this graph.
    #[error("pass '{pass}' uses unknown resource #{index}")]
    UnknownHandle {
        /// The pass that used it.
        pass: String,
        /// The bad index.
        index: u32,
    },
    /// A read of a transient that nothing has written.
    #[error("pass '{pass}' reads '{resource}', which no earlier pass writes; add the pass that produces it or import the resource")]
    ReadBeforeWrite {
        /// The reading pass.
        pass: String,
        /// The resource.
        resource: String,
    },
    /// A handle version that a later write has superseded.
    #[error("pass '{pass}' uses '{resource}' version {used}, but version {current} exists; use the handle returned by the last write")]
    StaleHandle {
        /// The pass.
        pass: String,
        /// The resource.
        resource: String,
        /// The version passed in.
        used: u32,
        /// The newest version.
        current: u32,
    },
    /// Explicit ordering created a cycle.
    #[error("passes form a cycle: {0}; remove one of the `after` constraints")]
    Cycle(String),
    /// A resource was declared with a zero-sized extent.
    #[error("resource '{resource}' has zero extent {width}x{height}x{depth}; every dimension must be at least 1")]
    ZeroExtent {
        /// The resource.
        resource: String,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// Depth.
        depth: u32,
    },
    /// An image description no Vulkan device can make (a mip chain longer
    /// than the extent allows, a layered 3D image, no format, sizes beyond
    /// [`UNIVERSAL_IMAGE_BOUNDS`](crate::base::UNIVERSAL_IMAGE_BOUNDS)).
    #[error("image '{resource}': {problem}")]
    ImpossibleImage {
        /// The resource.
        resource: String,
        /// The field at fault, its value, the limit and the fix.
        problem: Box<crate::base::ImageProblem>,
    },
    /// A resource's format cannot serve the declared access.
    #[error("pass '{pass}' uses '{resource}' ({format:?}) as {access:?}, which that format cannot do; {fix}")]
    FormatUsage {
        /// The pass.
        pass: String,
        /// The resource.
        resource: String,
        /// Its format.
        format: vk::Format,
        /// The access.
        access: crate::base::Access,
        /// What to do about it.
        fix: &'static str,
    },
    /// An import claims its last use before the frame was an access the
    /// resource was not created for.
    #[error("imported '{resource}' claims its last use before this frame was {access:?}, which needs {missing} that it was not created with; claim the access it really had (Access::Nothing when its contents may be discarded) or create it with what is missing (see Access::info())")]
    ImportedStateUnsupported {
        /// The resource.
        resource: String,
        /// The claimed access.
        access: crate::base::Access,
        /// What the resource lacks: a usage flag, a depth format, the kind.
        missing: String,
    },
    /// An access that makes no sense for the resource kind.
    #[error("pass '{pass}' declares {access:?} on '{resource}': {problem}")]
    BadAccess {
        /// The pass.
        pass: String,
        /// The resource.
        resource: String,
        /// The access.
        access: crate::base::Access,
        /// What is wrong.
        problem: &'static str,
    },
    /// A subresource range outside the image.
    #[error("pass '{pass}' names mips {base_mip}..{end_mip} / layers {base_layer}..{end_layer} of '{resource}', which has {mips} mips and {layers} layers")]
    SubresourceOutOfRange {
        /// The pass.
        pass: String,
        /// The resource.
        resource: String,
        /// First mip.
        base_mip: u32,
        /// One past the last mip.
        end_mip: u32,
        /// First layer.
        base_layer: u32,
        /// One past the last layer.
        end_layer: u32,
        /// Mips in the image.
        mips: u32,
        /// Layers in the image.
        layers: u32,
    },
    /// A pass lane that the device cannot run.
    #[error("an imported resource '{resource}' names queue family {family}, which is neither the graphics ({graphics}) nor the async-compute family")]
    UnknownQueueFamily {
        /// The resource.
        resource: String,
        /// The family it names.
        family: u32,
        /// The graphics family.
        graphics: u32,
    },
    /// An import claims a graphics-pipeline access on the compute-only family.
    #[error("an imported resource '{resource}' claims its last use was {access:?} on queue family {family}, which is the compute-only family; name the family that used it (the graphics family) in the import")]
    GraphicsAccessOnComputeFamily {
        /// The resource.
        resource: String,
        /// The access it claims.
        access: crate::base::Access,
        /// The compute family it names.
        family: u32,
    },
    /// A pass was given commands twice (`record` or `dispatch`).
    #[error("pass '{pass}' was given its commands twice (record or dispatch); a pass records once: split the work into two passes")]
    RecordedTwice {
        /// The pass.
        pass: String,
    },
    /// A dispatch's bindings disagree with its module's reflection, or with
    /// what the pass declared.
    #[error("pass '{pass}' dispatches '{module}': {problem}")]
    Binding {
        /// The pass.
        pass: String,
        /// The module it dispatches.
        module: String,
        /// What disagrees, and the fix.
        problem: String,
    },
}
