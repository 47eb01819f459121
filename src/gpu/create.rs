//! Making a context: a headless instance and device of vkao's own, or one
//! wrapped around an engine's objects, and the checks both need.

use super::*;

impl Gpu {
    /// A headless context on the device `config` picks.
    pub fn new(config: &GpuConfig) -> Result<Self> {
        let validation = match config.validation {
            Some(v) => v,
            None => env_flag("VKAO_VALIDATION")?.unwrap_or(false),
        };
        // Where the device filter came from, so a refusal blames that.
        let (filter, filter_source) = match &config.device {
            Some(d) => (Some(d.clone()), "the device asked for"),
            None => (
                std::env::var("VKAO_DEVICE").ok(),
                "VKAO_DEVICE (unset it to pick the best device)",
            ),
        };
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
            filter.as_deref().map(|f| (f, filter_source)),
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
                    true,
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
        let checked = requirements::check_external(&ext)?;
        let sync2 = Sync2Commands::load(
            &ext.instance,
            &ext.device,
            checked.api_version,
            checked.dynamic_rendering,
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

    pub(super) fn finish(mut shared: Shared) -> Result<Self> {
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
    pub(super) fn create_device(
        entry: &ash::Entry,
        instance: &ash::Instance,
        filter: Option<(&str, &str)>,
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
        let chosen = choose_device(&candidates, filter.map(|(f, _)| f)).map_err(|reason| {
            let reason = match filter {
                Some((_, source)) => format!("{source}: {reason}"),
                None => reason,
            };
            Error::NoDevice { reason, seen }
        })?;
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
}

/// Keeps the first pipeline-cache problem for `pipeline_cache_problem`: a
/// cache that cannot be used costs only start-up time, so it must not fail
/// the caller, and the library prints nothing, so the caller decides how it
/// is told.
pub(super) fn report_cache_problem(s: &Shared, e: &Error) {
    if let Ok(mut first) = s.cache_problem.lock() {
        if first.is_none() {
            *first = Some(e.to_string());
        }
    }
}

pub(super) fn unusable_reason(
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
    if let Some(f) = STORAGE_FORMATS
        .iter()
        .find(|&&f| !requirements::supports_storage(instance, pd, f))
    {
        return Some(format!("cannot use {f:?} as a storage image"));
    }
    for e in extra {
        let want = e.to_string_lossy();
        if !exts.iter().any(|x| c_name(&x.extension_name) == want) {
            return Some(format!("lacks {want}"));
        }
    }
    None
}

pub(super) fn device_info(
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
