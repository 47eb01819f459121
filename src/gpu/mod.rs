//! The Vulkan context: instance, device, queues, allocator, validation
//! messenger, debug names and the pipeline cache. Created headless by vkao or
//! wrapped around an engine's own objects, which vkao then never destroys.

mod memory;
mod select;
mod validation;

pub(crate) use memory::{create_buffer as create_buffer_raw, create_image as create_image_raw};
mod image_check;
mod pipeline_cache;
pub use memory::{one_shot, Buffer, Image};
pub use select::{choose as choose_device, Candidate};
pub use validation::{ValidationLog, ValidationReport};

use crate::base::QueueSetup;
use crate::shader::ShaderRegistry;
use crate::{Error, Result};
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
    /// The device; it must have synchronization2, dynamic rendering and
    /// timeline semaphores on (as Vulkan 1.3 features, or on a 1.2 device
    /// or instance through VK_KHR_synchronization2 and
    /// VK_KHR_dynamic_rendering).
    pub device: ash::Device,
    /// The graphics queue vkao submits graphics-lane work to.
    pub graphics: Queue,
    /// A distinct compute queue for the async lane, if the engine has one.
    pub compute: Option<Queue>,
    /// The engine's allocator; vkao allocates its transients from it.
    pub allocator: Arc<Mutex<Allocator>>,
    /// Whether the instance has VK_EXT_debug_utils enabled (for names,
    /// labels and vkao's own message counter).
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
    /// The first pipeline-cache problem, reported once on stderr and kept
    /// for `pipeline_cache_problem`.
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

fn env_flag(name: &str) -> Option<bool> {
    std::env::var(name).ok().map(|v| {
        matches!(
            v.trim().to_lowercase().as_str(),
            "1" | "true" | "on" | "yes"
        )
    })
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

/// Whether a device's version has synchronization2 and dynamic rendering in
/// core (1.3); a 1.2 device offers them as VK_KHR_synchronization2 and
/// VK_KHR_dynamic_rendering (RenderDoc 1.24 presents every device so).
fn effective_api(api_version: u32, limit: Option<u32>) -> u32 {
    limit.map_or(api_version, |l| api_version.min(l))
}

fn is_core_1_3(api_version: u32) -> bool {
    vk::api_version_major(api_version) > 1
        || (vk::api_version_major(api_version) == 1 && vk::api_version_minor(api_version) >= 3)
}

/// The device extensions a 1.2 device needs for what 1.3 has in core.
const KHR_FOR_1_2: [&std::ffi::CStr; 2] = [
    ash::khr::synchronization2::NAME,
    ash::khr::dynamic_rendering::NAME,
];

/// Core features plus the 1.2/1.3 features vkao requires: synchronization2,
/// timeline semaphores and dynamic rendering (for the G-buffer pass).
fn query_features(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    api: u32,
) -> (vk::PhysicalDeviceFeatures, bool, bool) {
    let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut s2 = vk::PhysicalDeviceSynchronization2Features::default();
    let mut dr = vk::PhysicalDeviceDynamicRenderingFeatures::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f12);
    f2 = if is_core_1_3(api) {
        f2.push_next(&mut f13)
    } else {
        f2.push_next(&mut s2).push_next(&mut dr)
    };
    unsafe { instance.get_physical_device_features2(pd, &mut f2) };
    let core = f2.features;
    let sync2_and_rendering = if is_core_1_3(api) {
        f13.synchronization2 == vk::TRUE && f13.dynamic_rendering == vk::TRUE
    } else {
        s2.synchronization2 == vk::TRUE && dr.dynamic_rendering == vk::TRUE
    };
    (
        core,
        sync2_and_rendering,
        f12.timeline_semaphore == vk::TRUE,
    )
}

/// The synchronization2 and dynamic-rendering commands vkao records: from
/// the core on a 1.3 device, from the KHR extensions on a 1.2 one.
#[derive(Clone, Copy)]
pub(crate) struct Sync2Commands {
    pipeline_barrier2: vk::PFN_vkCmdPipelineBarrier2,
    write_timestamp2: vk::PFN_vkCmdWriteTimestamp2,
    queue_submit2: vk::PFN_vkQueueSubmit2,
    begin_rendering: vk::PFN_vkCmdBeginRendering,
    end_rendering: vk::PFN_vkCmdEndRendering,
    khr: bool,
}

impl Sync2Commands {
    /// The KHR commands when the device has both extensions enabled (the
    /// loader returns no entry point for an extension that is not), else the
    /// core ones on a 1.3 device whose loader hands them out.
    fn load(instance: &ash::Instance, device: &ash::Device, api_version: u32) -> Result<Self> {
        let has = |name: &std::ffi::CStr| {
            unsafe { instance.get_device_proc_addr(device.handle(), name.as_ptr()) }.is_some()
        };
        if has(c"vkCmdPipelineBarrier2KHR") && has(c"vkCmdBeginRenderingKHR") {
            let s = ash::khr::synchronization2::Device::new(instance, device);
            let d = ash::khr::dynamic_rendering::Device::new(instance, device);
            return Ok(Self {
                pipeline_barrier2: s.fp().cmd_pipeline_barrier2_khr,
                write_timestamp2: s.fp().cmd_write_timestamp2_khr,
                queue_submit2: s.fp().queue_submit2_khr,
                begin_rendering: d.fp().cmd_begin_rendering_khr,
                end_rendering: d.fp().cmd_end_rendering_khr,
                khr: true,
            });
        }
        // A 1.3 GPU under a 1.2 instance has no core 1.3 commands either
        // (loaders return none there, or may): then the KHR extensions are
        // the only way.
        if !is_core_1_3(api_version)
            || !has(c"vkCmdPipelineBarrier2")
            || !has(c"vkCmdBeginRendering")
        {
            return Err(Error::NoDevice {
                reason: "the device (or its instance) is Vulkan 1.2 without VK_KHR_synchronization2 and VK_KHR_dynamic_rendering enabled; enable both extensions (and their features) on it, or ask for Vulkan 1.3".into(),
                seen: String::new(),
            });
        }
        let f = device.fp_v1_3();
        Ok(Self {
            pipeline_barrier2: f.cmd_pipeline_barrier2,
            write_timestamp2: f.cmd_write_timestamp2,
            queue_submit2: f.queue_submit2,
            begin_rendering: f.cmd_begin_rendering,
            end_rendering: f.cmd_end_rendering,
            khr: false,
        })
    }
}

impl Gpu {
    /// A headless context on the device `config` picks.
    pub fn new(config: &GpuConfig) -> Result<Self> {
        let validation = config
            .validation
            .or_else(|| env_flag("VKAO_VALIDATION"))
            .unwrap_or(false);
        let filter = config
            .device
            .clone()
            .or_else(|| std::env::var("VKAO_DEVICE").ok());
        let cache_path = config
            .pipeline_cache
            .clone()
            .or_else(|| std::env::var_os("VKAO_PIPELINE_CACHE").map(PathBuf::from));

        // SAFETY: loading the system loader; failure is reported, not UB.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::Loader(e.to_string()))?;
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .map_err(vkr("vkEnumerateInstanceLayerProperties"))?;
        if validation
            && !layers
                .iter()
                .any(|l| c_name(&l.layer_name) == "VK_LAYER_KHRONOS_validation")
        {
            return Err(Error::ValidationLayerMissing);
        }
        let available_ext = unsafe { entry.enumerate_instance_extension_properties(None) }
            .map_err(vkr("vkEnumerateInstanceExtensionProperties"))?;
        let has_debug_utils = available_ext
            .iter()
            .any(|e| c_name(&e.extension_name) == "VK_EXT_debug_utils");

        let mut ext_ptrs: Vec<*const std::ffi::c_char> = config
            .instance_extensions
            .iter()
            .map(|e| e.as_ptr())
            .collect();
        if has_debug_utils {
            ext_ptrs.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        let layer_ptrs: Vec<*const std::ffi::c_char> = if validation {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            Vec::new()
        };
        let app = vk::ApplicationInfo::default()
            .application_name(c"vkao")
            .engine_name(c"vkao")
            // With a limit, the instance asks for that version too, so the
            // validation layer holds the device to that version's rules.
            .api_version(effective_api(vk::API_VERSION_1_3, config.api_version_limit));
        let log = ValidationLog::default();
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(validation::severities())
            .message_type(validation::message_types())
            .pfn_user_callback(Some(validation::callback))
            .user_data(log.as_user_data());
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_extension_names(&ext_ptrs)
            .enabled_layer_names(&layer_ptrs);
        if has_debug_utils {
            // Chained so messages during instance creation are counted too.
            info = info.push_next(&mut messenger_info);
        }
        if validation {
            info = info.push_next(&mut features);
        }
        let instance = unsafe { entry.create_instance(&info, None) }.map_err(|result| {
            if result == vk::Result::ERROR_INCOMPATIBLE_DRIVER {
                no_driver("vkCreateInstance answered ERROR_INCOMPATIBLE_DRIVER")
            } else {
                Error::Vulkan {
                    call: "vkCreateInstance",
                    result,
                }
            }
        })?;
        let debug_instance =
            has_debug_utils.then(|| ash::ext::debug_utils::Instance::new(&entry, &instance));
        let messenger = match &debug_instance {
            Some(d) => match unsafe { d.create_debug_utils_messenger(&messenger_info, None) } {
                Ok(m) => m,
                Err(e) => {
                    unsafe { instance.destroy_instance(None) };
                    return Err(Error::Vulkan {
                        call: "vkCreateDebugUtilsMessengerEXT",
                        result: e,
                    });
                }
            },
            None => vk::DebugUtilsMessengerEXT::null(),
        };
        let destroy_instance = |instance: &ash::Instance| unsafe {
            if let Some(d) = &debug_instance {
                d.destroy_debug_utils_messenger(messenger, None);
            }
            instance.destroy_instance(None);
        };
        match Self::create_device(
            &entry,
            &instance,
            filter.as_deref(),
            &config.device_extensions,
            config.api_version_limit,
        ) {
            Ok((physical, device, graphics, compute)) => {
                let sync2 = match Sync2Commands::load(
                    &instance,
                    &device,
                    effective_api(
                        unsafe { instance.get_physical_device_properties(physical) }.api_version,
                        config.api_version_limit,
                    ),
                ) {
                    Ok(s) => s,
                    Err(e) => {
                        unsafe { device.destroy_device(None) };
                        destroy_instance(&instance);
                        return Err(e);
                    }
                };
                let allocator = Allocator::new(&AllocatorCreateDesc {
                    instance: instance.clone(),
                    device: device.clone(),
                    physical_device: physical,
                    debug_settings: Default::default(),
                    buffer_device_address: false,
                    allocation_sizes: Default::default(),
                });
                let allocator = match allocator {
                    Ok(a) => a,
                    Err(source) => {
                        unsafe { device.destroy_device(None) };
                        destroy_instance(&instance);
                        return Err(Error::Allocation {
                            what: "allocator".into(),
                            source,
                        });
                    }
                };
                let debug_device =
                    has_debug_utils.then(|| ash::ext::debug_utils::Device::new(&instance, &device));
                Self::finish(Shared {
                    info: device_info(&instance, physical, graphics, compute),
                    entry,
                    instance,
                    physical,
                    device,
                    graphics,
                    compute,
                    allocator: ManuallyDrop::new(Arc::new(Mutex::new(allocator))),
                    debug_instance,
                    debug_device,
                    messenger,
                    log,
                    validation,
                    owned: true,
                    pipeline_cache: vk::PipelineCache::null(),
                    pipeline_cache_path: cache_path,
                    cache_problem: Mutex::new(None),
                    queue_lock: Mutex::new(()),
                    engine_queue_lock: None,
                    sync2,
                    shaders: ShaderRegistry::default(),
                })
            }
            Err(e) => {
                destroy_instance(&instance);
                Err(e)
            }
        }
    }

    /// Wraps an engine's objects. vkao destroys none of them; it adds its own
    /// messenger (when debug utils is on) to count validation messages, and
    /// its own pipeline cache. Drop every vkao object before destroying the
    /// device or instance.
    pub fn from_external(ext: ExternalDevice) -> Result<Self> {
        // Before anything is made on the engine's instance, so a refusal
        // leaves nothing behind.
        let sync2 = Sync2Commands::load(
            &ext.instance,
            &ext.device,
            unsafe {
                ext.instance
                    .get_physical_device_properties(ext.physical_device)
            }
            .api_version,
        )?;
        let log = ValidationLog::default();
        let debug_instance = ext
            .debug_utils
            .then(|| ash::ext::debug_utils::Instance::new(&ext.entry, &ext.instance));
        let messenger = match &debug_instance {
            Some(d) => {
                let info = vk::DebugUtilsMessengerCreateInfoEXT::default()
                    .message_severity(validation::severities())
                    .message_type(validation::message_types())
                    .pfn_user_callback(Some(validation::callback))
                    .user_data(log.as_user_data());
                unsafe { d.create_debug_utils_messenger(&info, None) }
                    .map_err(vkr("vkCreateDebugUtilsMessengerEXT"))?
            }
            None => vk::DebugUtilsMessengerEXT::null(),
        };
        let debug_device = ext
            .debug_utils
            .then(|| ash::ext::debug_utils::Device::new(&ext.instance, &ext.device));
        Self::finish(Shared {
            info: device_info(
                &ext.instance,
                ext.physical_device,
                ext.graphics,
                ext.compute,
            ),
            entry: ext.entry,
            instance: ext.instance,
            physical: ext.physical_device,
            device: ext.device,
            graphics: ext.graphics,
            compute: ext.compute,
            allocator: ManuallyDrop::new(ext.allocator),
            debug_instance,
            debug_device,
            messenger,
            log,
            validation: ext.debug_utils,
            owned: false,
            pipeline_cache: vk::PipelineCache::null(),
            pipeline_cache_path: None,
            cache_problem: Mutex::new(None),
            queue_lock: Mutex::new(()),
            engine_queue_lock: ext.queue_lock,
            sync2,
            shaders: ShaderRegistry::default(),
        })
    }

    fn finish(mut shared: Shared) -> Result<Self> {
        let found = shared
            .pipeline_cache_path
            .as_ref()
            .map(|p| (p, pipeline_cache::inspect(p, &shared.info)));
        let initial = match &found {
            Some((_, file)) => file.initial_data().to_vec(),
            None => Vec::new(),
        };
        if let Some((path, pipeline_cache::CacheFile::Foreign(why))) = &found {
            report_cache_problem(&shared, &pipeline_cache::refused(path, why));
        }
        let info = vk::PipelineCacheCreateInfo::default().initial_data(&initial);
        // The Shared drop cleans up whatever was made so far if this fails.
        shared.pipeline_cache = unsafe { shared.device.create_pipeline_cache(&info, None) }
            .map_err(vkr("vkCreatePipelineCache"))?;
        let gpu = Gpu(Arc::new(shared));
        gpu.set_name(gpu.0.pipeline_cache, "vkao pipeline cache");
        // An engine names its own device objects; vkao names the ones it made,
        // so a capture of a vkao-owned device reads without numbers.
        if gpu.0.owned {
            gpu.set_name(gpu.0.device.handle(), "vkao device");
            gpu.set_name(gpu.0.graphics.queue, "vkao graphics queue");
            if let Some(c) = gpu.0.compute.filter(|c| c.queue != gpu.0.graphics.queue) {
                gpu.set_name(c.queue, "vkao compute queue");
            }
        }
        Ok(gpu)
    }

    #[allow(clippy::type_complexity)]
    fn create_device(
        entry: &ash::Entry,
        instance: &ash::Instance,
        filter: Option<&str>,
        extra_extensions: &[CString],
        api_limit: Option<u32>,
    ) -> Result<(vk::PhysicalDevice, ash::Device, Queue, Option<Queue>)> {
        let _ = entry;
        let physicals = unsafe { instance.enumerate_physical_devices() }
            .map_err(vkr("vkEnumeratePhysicalDevices"))?;
        if physicals.is_empty() {
            return Err(no_driver("the loader lists no physical device"));
        }
        let mut candidates = Vec::new();
        for &pd in &physicals {
            let props = unsafe { instance.get_physical_device_properties(pd) };
            candidates.push(Candidate {
                name: c_name(&props.device_name),
                device_type: props.device_type,
                unusable: unusable_reason(instance, pd, &props, extra_extensions, api_limit),
            });
        }
        let seen = candidates
            .iter()
            .map(|c| c.name.clone())
            .collect::<Vec<_>>()
            .join(", ");
        let chosen = choose_device(&candidates, filter)
            .map_err(|reason| Error::NoDevice { reason, seen })?;
        let pd = physicals[chosen];

        let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
        let graphics_family = families
            .iter()
            .position(|f| {
                f.queue_flags
                    .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
            })
            .ok_or_else(|| Error::MissingFeature {
                device: candidates[chosen].name.clone(),
                feature: "a graphics+compute queue family",
            })? as u32;
        // A dedicated compute family is the real async path; a second queue
        // of the graphics family still overlaps work.
        let compute = families
            .iter()
            .position(|f| {
                f.queue_flags.contains(vk::QueueFlags::COMPUTE)
                    && !f.queue_flags.contains(vk::QueueFlags::GRAPHICS)
            })
            .map(|f| (f as u32, 0u32))
            .or_else(|| {
                (families[graphics_family as usize].queue_count >= 2)
                    .then_some((graphics_family, 1))
            });

        let priorities = [1.0f32, 1.0];
        let mut queue_infos = vec![vk::DeviceQueueCreateInfo::default()
            .queue_family_index(graphics_family)
            .queue_priorities(if compute.is_some_and(|c| c.0 == graphics_family) {
                &priorities[..2]
            } else {
                &priorities[..1]
            })];
        if let Some((cf, _)) = compute.filter(|c| c.0 != graphics_family) {
            queue_infos.push(
                vk::DeviceQueueCreateInfo::default()
                    .queue_family_index(cf)
                    .queue_priorities(&priorities[..1]),
            );
        }

        let api = effective_api(
            unsafe { instance.get_physical_device_properties(pd) }.api_version,
            api_limit,
        );
        let (supported, _, _) = query_features(instance, pd, api);
        let base = vk::PhysicalDeviceFeatures::default()
            .shader_storage_image_extended_formats(
                supported.shader_storage_image_extended_formats == vk::TRUE,
            )
            .shader_storage_image_write_without_format(
                supported.shader_storage_image_write_without_format == vk::TRUE,
            )
            .fragment_stores_and_atomics(supported.fragment_stores_and_atomics == vk::TRUE);
        let core_1_3 = is_core_1_3(api);
        let mut e12 = vk::PhysicalDeviceVulkan12Features::default().timeline_semaphore(true);
        let mut e13 = vk::PhysicalDeviceVulkan13Features::default()
            .synchronization2(true)
            .dynamic_rendering(true);
        let mut s2 = vk::PhysicalDeviceSynchronization2Features::default().synchronization2(true);
        let mut dr = vk::PhysicalDeviceDynamicRenderingFeatures::default().dynamic_rendering(true);
        let mut ext_ptrs: Vec<*const std::ffi::c_char> =
            extra_extensions.iter().map(|e| e.as_ptr()).collect();
        if !core_1_3 {
            ext_ptrs.extend(KHR_FOR_1_2.iter().map(|e| e.as_ptr()));
        }
        let mut info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_infos)
            .enabled_features(&base)
            .enabled_extension_names(&ext_ptrs)
            .push_next(&mut e12);
        info = if core_1_3 {
            info.push_next(&mut e13)
        } else {
            info.push_next(&mut s2).push_next(&mut dr)
        };
        let device =
            unsafe { instance.create_device(pd, &info, None) }.map_err(vkr("vkCreateDevice"))?;
        let graphics = Queue {
            family: graphics_family,
            index: 0,
            queue: unsafe { device.get_device_queue(graphics_family, 0) },
        };
        let compute = compute.map(|(family, index)| Queue {
            family,
            index,
            queue: unsafe { device.get_device_queue(family, index) },
        });
        Ok((pd, device, graphics, compute))
    }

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
    /// vkCmdBeginRendering (or its KHR twin).
    ///
    /// # Safety
    /// As the Vulkan command.
    pub unsafe fn cmd_begin_rendering(&self, cmd: vk::CommandBuffer, info: &vk::RenderingInfo) {
        (self.0.sync2.begin_rendering)(cmd, info)
    }
    /// vkCmdEndRendering (or its KHR twin).
    ///
    /// # Safety
    /// As the Vulkan command.
    pub unsafe fn cmd_end_rendering(&self, cmd: vk::CommandBuffer) {
        (self.0.sync2.end_rendering)(cmd)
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

/// Keeps the first pipeline-cache problem for `pipeline_cache_problem`: a
/// cache that cannot be used costs only start-up time, so it must not fail
/// the caller, and the library prints nothing, so the caller decides how it
/// is told.
fn report_cache_problem(s: &Shared, e: &Error) {
    if let Ok(mut first) = s.cache_problem.lock() {
        if first.is_none() {
            *first = Some(e.to_string());
        }
    }
}

fn unusable_reason(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    props: &vk::PhysicalDeviceProperties,
    extra: &[CString],
    api_limit: Option<u32>,
) -> Option<String> {
    let api = effective_api(props.api_version, api_limit);
    let version = (vk::api_version_major(api), vk::api_version_minor(api));
    if version < (1, 2) {
        return Some(format!("supports only Vulkan {}.{}", version.0, version.1));
    }
    let exts = unsafe { instance.enumerate_device_extension_properties(pd) }.unwrap_or_default();
    if !is_core_1_3(api) {
        for e in KHR_FOR_1_2 {
            let want = e.to_string_lossy();
            if !exts.iter().any(|x| c_name(&x.extension_name) == want) {
                return Some(format!("is Vulkan 1.2 without {want}"));
            }
        }
    }
    let (_, sync2, timeline) = query_features(instance, pd, api);
    if !sync2 {
        return Some("lacks synchronization2 or dynamic rendering".into());
    }
    if !timeline {
        return Some("lacks timeline semaphores".into());
    }
    for e in extra {
        let want = e.to_string_lossy();
        if !exts.iter().any(|x| c_name(&x.extension_name) == want) {
            return Some(format!("lacks {want}"));
        }
    }
    None
}

fn device_info(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    graphics: Queue,
    compute: Option<Queue>,
) -> DeviceInfo {
    let props = unsafe { instance.get_physical_device_properties(pd) };
    let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
    let bits = |f: u32| {
        families
            .get(f as usize)
            .map(|p| p.timestamp_valid_bits)
            .unwrap_or(0)
    };
    DeviceInfo {
        name: c_name(&props.device_name),
        device_type: props.device_type,
        api_version: props.api_version,
        timestamp_period_ns: props.limits.timestamp_period,
        graphics_timestamp_bits: bits(graphics.family),
        compute_timestamp_bits: compute.map(|c| bits(c.family)).unwrap_or(0),
        pipeline_cache_uuid: props.pipeline_cache_uuid,
        vendor_id: props.vendor_id,
        device_id: props.device_id,
        image_limits: image_check::device_image_bounds(&props.limits),
        max_framebuffer: vk::Extent2D {
            width: props.limits.max_framebuffer_width,
            height: props.limits.max_framebuffer_height,
        },
    }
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
