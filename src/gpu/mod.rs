//! The Vulkan context: instance, device, queues, allocator, validation
//! messenger, debug names and the pipeline cache. Created headless by vkao or
//! wrapped around an engine's own objects, which vkao then never destroys.

mod memory;
mod placed;
mod select;
mod validation;

pub(crate) use memory::create_buffer as create_buffer_raw;
pub(crate) use placed::{create_placed_images, PlacedImage};
mod create;
use create::report_cache_problem;
mod image_check;
mod sync2;

use sync2::*;
mod pipeline_cache;
mod requirements;
pub use memory::{one_shot, Buffer, Image};
pub use requirements::{
    device_requirements, DeviceRequirements, EnabledFeatures, FeatureRequirement, STORAGE_FORMATS,
};
pub use select::{choose as choose_device, Candidate};
pub use validation::{ValidationLog, ValidationReport};

use crate::base::QueueSetup;
use crate::error::{Error, Result};
use crate::shader::ShaderRegistry;
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{CStr, CString};
use std::mem::ManuallyDrop;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// How to create a headless [`Gpu`].
#[derive(Debug, Clone, Default)]
pub struct GpuConfig {
    /// Turn on VK_LAYER_KHRONOS_validation with synchronization validation.
    /// `None` reads `VKAO_VALIDATION` (`1`/`true` on, otherwise off).
    pub validation: Option<bool>,
    /// Part of the device name to pick (case-insensitive). `None` reads
    /// `VKAO_DEVICE`; unset picks a discrete GPU, else any GPU, else lavapipe.
    pub device: Option<String>,
    /// Where to keep the pipeline cache between runs. `None` reads
    /// `VKAO_PIPELINE_CACHE`; unset keeps it in memory only.
    pub pipeline_cache: Option<PathBuf>,
    /// Extra instance extensions (e.g. surface extensions for a window).
    pub instance_extensions: Vec<CString>,
    /// Extra device extensions (e.g. VK_KHR_swapchain).
    pub device_extensions: Vec<CString>,
    /// The highest Vulkan version vkao uses of the device, `None` for all it
    /// has. `Some(vk::API_VERSION_1_2)` records synchronization2 and dynamic
    /// rendering through VK_KHR_synchronization2 / VK_KHR_dynamic_rendering
    /// even on a 1.3 device: the path RenderDoc 1.24's devices take, so tests
    /// can run it under validation.
    pub api_version_limit: Option<u32>,
}

impl GpuConfig {
    /// Validation on, everything else from the environment: what tests use.
    pub fn validated() -> Self {
        Self {
            validation: Some(true),
            ..Self::default()
        }
    }
}

/// A queue vkao may submit to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Queue {
    /// Queue family index.
    pub family: u32,
    /// Index within the family.
    pub index: u32,
    /// The queue.
    pub queue: vk::Queue,
}

/// Facts about the chosen device that vkao and its callers use.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    /// `deviceName`.
    pub name: String,
    /// `deviceType`.
    pub device_type: vk::PhysicalDeviceType,
    /// `apiVersion`.
    pub api_version: u32,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period_ns: f32,
    /// Valid timestamp bits of the graphics family (0: no timestamps).
    pub graphics_timestamp_bits: u32,
    /// Valid timestamp bits of the compute family.
    pub compute_timestamp_bits: u32,
    /// Identifies pipeline-cache compatibility.
    pub pipeline_cache_uuid: [u8; vk::UUID_SIZE],
    /// PCI vendor id.
    pub vendor_id: u32,
    /// Device id.
    pub device_id: u32,
    /// maxImageDimension2D, maxImageDimension3D and maxImageArrayLayers.
    pub image_limits: crate::base::ImageBounds,
    /// maxFramebufferWidth and maxFramebufferHeight, which bound images
    /// with attachment usage.
    pub max_framebuffer: vk::Extent2D,
}

/// The engine's own lock around queue access, for [`ExternalDevice`]: vkao
/// calls it with each of its queue operations (submissions, waits for idle)
/// and the hook runs the operation once while holding the engine's lock,
/// so vkao's queue use never races the engine's (Vulkan requires queue
/// access to be externally synchronised).
///
/// Never call into vkao while holding the lock the hook takes: vkao calls
/// the hook from `GraphExecutor::execute`, from uploads and downloads
/// (`Image::upload`, the noise textures a technique makes the first time
/// `Techniques::add` adds it), from `Gpu::wait_idle` and when the last
/// clone of the `Gpu` is dropped, and a plain mutex would deadlock.
///
/// ```
/// # use std::sync::{Arc, Mutex};
/// let engine_queue = Arc::new(Mutex::new(()));
/// let lock = engine_queue.clone();
/// let hook: vkao::gpu::QueueLock = Arc::new(move |queue_call: &mut dyn FnMut()| {
///     let _held = lock.lock().unwrap_or_else(|p| p.into_inner());
///     queue_call();
/// });
/// # let _ = hook;
/// ```
pub type QueueLock = Arc<dyn Fn(&mut dyn FnMut()) + Send + Sync>;

/// An engine's own Vulkan objects, for [`Gpu::from_external`].
pub struct ExternalDevice {
    /// The loader entry.
    pub entry: ash::Entry,
    /// The instance.
    pub instance: ash::Instance,
    /// The physical device.
    pub physical_device: vk::PhysicalDevice,
    /// The device, created with what [`device_requirements`] lists
    /// enabled (`enabled` says what was).
    pub device: ash::Device,
    /// What the instance and device were created with: Vulkan cannot be
    /// asked, so [`Gpu::from_external`] checks this declaration and
    /// refuses a device without what vkao uses, naming the feature.
    pub enabled: EnabledFeatures,
    /// The graphics queue vkao submits graphics-lane work to.
    pub graphics: Queue,
    /// A distinct compute queue for the async lane, if the engine has one.
    pub compute: Option<Queue>,
    /// The engine's allocator; vkao allocates its transients from it.
    pub allocator: Arc<Mutex<Allocator>>,
    /// Whether the instance has VK_EXT_debug_utils enabled (for names,
    /// labels and vkao's own message counter). `true` on an instance
    /// without it is refused with [`Error::NotEnabled`].
    pub debug_utils: bool,
    /// The engine's queue lock, when the engine submits to the same queues
    /// from other threads; `None` when only vkao's own lock is needed (the
    /// engine then takes [`Gpu::lock_queues`] for its queue calls).
    pub queue_lock: Option<QueueLock>,
}

struct Shared {
    entry: ash::Entry,
    instance: ash::Instance,
    physical: vk::PhysicalDevice,
    device: ash::Device,
    graphics: Queue,
    compute: Option<Queue>,
    allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
    debug_instance: Option<ash::ext::debug_utils::Instance>,
    debug_device: Option<ash::ext::debug_utils::Device>,
    messenger: vk::DebugUtilsMessengerEXT,
    log: ValidationLog,
    validation: bool,
    owned: bool,
    info: DeviceInfo,
    pipeline_cache: vk::PipelineCache,
    pipeline_cache_path: Option<PathBuf>,
    /// The first pipeline-cache problem, kept for `pipeline_cache_problem`
    /// (vkao prints nothing).
    cache_problem: Mutex<Option<String>>,
    queue_lock: Mutex<()>,
    engine_queue_lock: Option<QueueLock>,
    sync2: Sync2Commands,
    shaders: ShaderRegistry,
}

/// The Vulkan context. Cheap to clone; the device lives until the last clone
/// (and every object vkao made from it) is gone.
#[derive(Clone)]
pub struct Gpu(Arc<Shared>);

impl std::fmt::Debug for Gpu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gpu")
            .field("device", &self.0.info.name)
            .field("validation", &self.0.validation)
            .finish()
    }
}

fn vkr(call: &'static str) -> impl Fn(vk::Result) -> Error {
    move |result| Error::Vulkan { call, result }
}

/// The loader found no driver: say so, and how to get or pick one, instead
/// of the bare Vulkan result.
fn no_driver(detail: &str) -> Error {
    let chosen = ["VK_DRIVER_FILES", "VK_ICD_FILENAMES"]
        .iter()
        .find_map(|v| {
            std::env::var(v).ok().map(|val| {
                format!("; {v} is set to '{val}', check that it names an installed driver manifest")
            })
        })
        .unwrap_or_default();
    Error::NoDriver {
        detail: format!("{detail}{chosen}"),
    }
}

/// A yes/no environment variable: unset is `None`; a value that is
/// neither yes nor no is refused rather than read as no (`y` and `2` once
/// turned validation off without a word).
fn env_flag(name: &'static str) -> Result<Option<bool>> {
    let Ok(v) = std::env::var(name) else {
        return Ok(None);
    };
    match v.trim().to_lowercase().as_str() {
        "1" | "true" | "on" | "yes" => Ok(Some(true)),
        "0" | "false" | "off" | "no" | "" => Ok(Some(false)),
        _ => Err(Error::InvalidInput {
            what: name,
            problem: format!("{v:?} is neither 1/true/on/yes nor 0/false/off/no"),
        }),
    }
}

/// Reads a C string array field.
fn c_name(raw: &[std::ffi::c_char]) -> String {
    let bytes: Vec<u8> = raw
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

impl Gpu {
    /// Whether synchronization2 and dynamic rendering are recorded through
    /// their KHR extensions (a Vulkan 1.2 device, or `api_version_limit`)
    /// rather than the 1.3 core.
    pub fn uses_khr_sync2(&self) -> bool {
        self.0.sync2.khr
    }

    /// vkCmdPipelineBarrier2 (or its KHR twin on a 1.2 device).
    ///
    /// # Safety
    /// As the Vulkan command: `cmd` is recording and `dep` is valid.
    pub unsafe fn cmd_pipeline_barrier2(&self, cmd: vk::CommandBuffer, dep: &vk::DependencyInfo) {
        (self.0.sync2.pipeline_barrier2)(cmd, dep)
    }
    /// vkCmdWriteTimestamp2 (or its KHR twin).
    ///
    /// # Safety
    /// As the Vulkan command.
    pub unsafe fn cmd_write_timestamp2(
        &self,
        cmd: vk::CommandBuffer,
        stage: vk::PipelineStageFlags2,
        pool: vk::QueryPool,
        query: u32,
    ) {
        (self.0.sync2.write_timestamp2)(cmd, stage, pool, query)
    }
    /// Whether the device has dynamic rendering on, which only the
    /// harness's G-buffer pass uses.
    pub fn has_dynamic_rendering(&self) -> bool {
        self.0.sync2.rendering.is_some()
    }
    /// vkCmdBeginRendering (or its KHR twin); records nothing on a device
    /// without dynamic rendering (check [`Gpu::has_dynamic_rendering`]).
    ///
    /// # Safety
    /// As the Vulkan command.
    pub unsafe fn cmd_begin_rendering(&self, cmd: vk::CommandBuffer, info: &vk::RenderingInfo) {
        if let Some((begin, _)) = self.0.sync2.rendering {
            begin(cmd, info)
        }
    }
    /// vkCmdEndRendering (or its KHR twin); as `cmd_begin_rendering`.
    ///
    /// # Safety
    /// As the Vulkan command.
    pub unsafe fn cmd_end_rendering(&self, cmd: vk::CommandBuffer) {
        if let Some((_, end)) = self.0.sync2.rendering {
            end(cmd)
        }
    }

    /// The loader entry.
    pub fn entry(&self) -> &ash::Entry {
        &self.0.entry
    }
    /// The instance.
    pub fn instance(&self) -> &ash::Instance {
        &self.0.instance
    }
    /// The physical device.
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.0.physical
    }
    /// The device.
    pub fn device(&self) -> &ash::Device {
        &self.0.device
    }
    /// The graphics queue.
    pub fn graphics_queue(&self) -> Queue {
        self.0.graphics
    }
    /// The async-compute queue, if the device has a distinct one.
    pub fn compute_queue(&self) -> Option<Queue> {
        self.0.compute
    }
    /// The allocator vkao allocates from.
    pub fn allocator(&self) -> &Arc<Mutex<Allocator>> {
        &self.0.allocator
    }
    /// Locks the allocator.
    pub fn lock_allocator(&self) -> Result<MutexGuard<'_, Allocator>> {
        self.0
            .allocator
            .lock()
            .map_err(|_| Error::Poisoned("allocator"))
    }
    /// Facts about the device.
    pub fn info(&self) -> &DeviceInfo {
        &self.0.info
    }
    /// Whether validation messages are being counted.
    pub fn validation_enabled(&self) -> bool {
        self.0.validation
    }
    /// The message log (keep a clone to read it after the `Gpu` is gone).
    pub fn validation_log(&self) -> ValidationLog {
        self.0.log.clone()
    }
    /// The device's shader modules: embedded SPIR-V, hot replacements and
    /// how often each was dispatched.
    pub fn shaders(&self) -> &ShaderRegistry {
        &self.0.shaders
    }

    /// The debug-utils device functions, when the instance has the extension.
    pub fn debug_utils(&self) -> Option<&ash::ext::debug_utils::Device> {
        self.0.debug_device.as_ref()
    }
    /// The pipeline cache every vkao pipeline is created through.
    pub fn pipeline_cache(&self) -> vk::PipelineCache {
        self.0.pipeline_cache
    }

    /// The queue picture the frame-graph compiler needs.
    pub fn queue_setup(&self) -> QueueSetup {
        QueueSetup {
            graphics_family: self.0.graphics.family,
            compute_family: self.0.compute.map(|q| q.family),
        }
    }

    /// Names a Vulkan object for debuggers and validation messages.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(d) = &self.0.debug_device else {
            return;
        };
        let Ok(name) = CString::new(name.replace('\0', " ")) else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // Naming is best effort: a failure must not fail the caller.
        let _ = unsafe { d.set_debug_utils_object_name(&info) };
    }

    /// Names a device-memory block of the allocator, when vkao owns the
    /// allocator (an engine's blocks are the engine's to name).
    pub(crate) fn name_memory(&self, memory: vk::DeviceMemory) {
        if self.0.owned {
            self.set_name(memory, "vkao memory block (gpu-allocator)");
        }
    }

    /// Holds vkao's queue lock: for the caller's own queue calls on queues
    /// it shares with vkao (vkQueuePresentKHR, say), which Vulkan requires
    /// to be externally synchronised with vkao's submissions. An engine that
    /// gave [`ExternalDevice::queue_lock`] uses its own lock instead.
    pub fn lock_queues(&self) -> Result<MutexGuard<'_, ()>> {
        self.0
            .queue_lock
            .lock()
            .map_err(|_| Error::Poisoned("queue"))
    }

    /// Runs one queue operation under vkao's queue lock and, inside it, the
    /// engine's hook.
    fn with_queues<T>(&self, call: impl FnOnce() -> T) -> Result<T> {
        let _guard = self.lock_queues()?;
        let Some(hook) = &self.0.engine_queue_lock else {
            return Ok(call());
        };
        let mut call = Some(call);
        let mut out = None;
        hook(&mut || {
            if let Some(c) = call.take() {
                out = Some(c());
            }
        });
        out.ok_or_else(|| Error::InvalidInput {
            what: "queue lock hook",
            problem: "it returned without running vkao's queue call; run the closure it is given once, while holding the engine's lock".into(),
        })
    }

    /// Submits to `queue` under the queue locks (Vulkan requires external
    /// synchronisation of queue access).
    pub fn submit(
        &self,
        queue: vk::Queue,
        submits: &[vk::SubmitInfo2<'_>],
        fence: vk::Fence,
    ) -> Result<()> {
        self.with_queues(|| unsafe {
            (self.0.sync2.queue_submit2)(queue, submits.len() as u32, submits.as_ptr(), fence)
        })?
        .result()
        .map_err(vkr("vkQueueSubmit2"))
    }

    /// Waits until the device is idle (under the queue locks: it touches
    /// every queue).
    pub fn wait_idle(&self) -> Result<()> {
        self.with_queues(|| unsafe { self.0.device.device_wait_idle() })?
            .map_err(vkr("vkDeviceWaitIdle"))
    }

    /// Writes the pipeline cache to the configured path now (it is also
    /// written when the context is dropped). Refuses a path where something
    /// other than one of this device's caches stands.
    pub fn save_pipeline_cache(&self) -> Result<()> {
        save_cache(&self.0)
    }

    /// The first problem with the pipeline cache file (unusable path, a
    /// file that is not this device's cache, a failed write); `None` while
    /// the cache works. vkao prints nothing: show it as the application does.
    pub fn pipeline_cache_problem(&self) -> Option<String> {
        self.0.cache_problem.lock().ok().and_then(|p| p.clone())
    }
}

fn save_cache(s: &Shared) -> Result<()> {
    let Some(path) = &s.pipeline_cache_path else {
        return Ok(());
    };
    let data = unsafe { s.device.get_pipeline_cache_data(s.pipeline_cache) }
        .map_err(vkr("vkGetPipelineCacheData"))?;
    pipeline_cache::save(path, &data, &s.info)
}

impl Drop for Shared {
    fn drop(&mut self) {
        // An engine that shares its queues with other threads keeps them
        // locked for this wait too: it touches every queue.
        let device = self.device.clone();
        match &self.engine_queue_lock {
            Some(hook) => hook(&mut || {
                let _ = unsafe { device.device_wait_idle() };
            }),
            None => {
                let _ = unsafe { device.device_wait_idle() };
            }
        }
        unsafe {
            if self.pipeline_cache != vk::PipelineCache::null() {
                if let Err(e) = save_cache(self) {
                    report_cache_problem(self, &e);
                }
                self.device
                    .destroy_pipeline_cache(self.pipeline_cache, None);
            }
            let allocator = ManuallyDrop::take(&mut self.allocator);
            if self.owned {
                // The allocator frees its memory blocks on drop, which must
                // happen before the device goes. A clone kept elsewhere is
                // leaked on purpose: the validation leak report then says so.
                match Arc::try_unwrap(allocator) {
                    Ok(a) => drop(a),
                    Err(shared) => std::mem::forget(shared),
                }
                self.device.destroy_device(None);
            }
            if let Some(d) = &self.debug_instance {
                if self.messenger != vk::DebugUtilsMessengerEXT::null() {
                    d.destroy_debug_utils_messenger(self.messenger, None);
                }
            }
            if self.owned {
                self.instance.destroy_instance(None);
            }
        }
    }
}
