//! What vkao uses of a device, stated once: checked before anything is
//! made on an engine's objects, listed by [`DeviceRequirements`] for the
//! engine to enable, and read back from the engine's own create info.

use super::*;

/// Formats vkao's own passes write as storage images (transients and
/// outputs): each needs STORAGE_IMAGE and SAMPLED_IMAGE with optimal
/// tiling. R8, R8G8, R16F and R16G16F are not among Vulkan's required
/// storage formats, hence the check. (The shaders declare the
/// StorageImageExtendedFormats capability, which every Vulkan device
/// accepts; the `shaderStorageImageExtendedFormats` feature only promises
/// format support, which this list checks directly.)
pub const STORAGE_FORMATS: [vk::Format; 7] = [
    vk::Format::R8_UNORM,
    vk::Format::R8G8_UNORM,
    vk::Format::R8G8B8A8_UNORM,
    vk::Format::R16_SFLOAT,
    vk::Format::R16G16_SFLOAT,
    vk::Format::R32_SFLOAT,
    vk::Format::R16G16B16A16_SFLOAT,
];

/// One device feature vkao needs, by the Vulkan struct and field that
/// enable it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeatureRequirement {
    /// The struct to chain into `VkDeviceCreateInfo` (on a Vulkan 1.2
    /// device the extension struct named in `below_1_3`).
    pub structure: &'static str,
    /// Its field.
    pub field: &'static str,
    /// On a Vulkan 1.2 device: the extension struct and the extension
    /// that carry the feature instead.
    pub below_1_3: Option<(&'static str, &'static CStr)>,
    /// Whether every vkao context needs it (`false`: only the harness's
    /// G-buffer pass, which an engine never runs).
    pub always: bool,
    /// What vkao uses it for.
    pub used_for: &'static str,
}

/// Everything vkao uses of an instance and device.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceRequirements {
    /// The lowest Vulkan version (`VkApplicationInfo::apiVersion` and the
    /// device's): 1.2, with synchronization2 through its KHR extension
    /// below 1.3.
    pub api_version: u32,
    /// The device features, each of which must be enabled.
    pub features: Vec<FeatureRequirement>,
    /// Formats each of which must support storage and sampled use with
    /// optimal tiling.
    pub storage_formats: Vec<vk::Format>,
    /// The instance extension [`ExternalDevice::debug_utils`] stands for.
    pub debug_utils: &'static CStr,
}

/// What vkao needs of a device.
pub fn device_requirements() -> DeviceRequirements {
    DeviceRequirements {
        api_version: vk::API_VERSION_1_2,
        features: FEATURES.to_vec(),
        storage_formats: STORAGE_FORMATS.to_vec(),
        debug_utils: ash::ext::debug_utils::NAME,
    }
}

const FEATURES: [FeatureRequirement; 3] = [
    FeatureRequirement {
        structure: "VkPhysicalDeviceVulkan12Features",
        field: "timelineSemaphore",
        below_1_3: None,
        always: true,
        used_for: "frame pacing and the hand-over between lanes",
    },
    FeatureRequirement {
        structure: "VkPhysicalDeviceVulkan13Features",
        field: "synchronization2",
        below_1_3: Some((
            "VkPhysicalDeviceSynchronization2Features",
            ash::khr::synchronization2::NAME,
        )),
        always: true,
        used_for: "every barrier, timestamp and submission",
    },
    FeatureRequirement {
        structure: "VkPhysicalDeviceVulkan13Features",
        field: "dynamicRendering",
        below_1_3: Some((
            "VkPhysicalDeviceDynamicRenderingFeatures",
            ash::khr::dynamic_rendering::NAME,
        )),
        always: false,
        used_for: "the harness's G-buffer pass (tests and tools) only",
    },
];

/// What an engine enabled when it created its instance and device, for
/// [`ExternalDevice`]. Vulkan has no query for the features and extensions
/// a device was created with, so vkao checks this declaration against
/// [`device_requirements`] before making anything and refuses with an
/// error naming what is missing. Fill it with the values given to
/// `vkCreateInstance` and `vkCreateDevice`, or read it from the device's
/// create info with [`EnabledFeatures::from_device_create_info`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EnabledFeatures {
    /// The instance's `VkApplicationInfo::apiVersion` (0 means 1.0).
    pub instance_api_version: u32,
    /// `timelineSemaphore` (Vulkan 1.2 features or the timeline-semaphore
    /// struct).
    pub timeline_semaphore: bool,
    /// `synchronization2` (Vulkan 1.3 features or the KHR struct).
    pub synchronization2: bool,
    /// `dynamicRendering` (Vulkan 1.3 features or the KHR struct).
    pub dynamic_rendering: bool,
    /// The device extensions enabled.
    pub device_extensions: Vec<CString>,
}

impl EnabledFeatures {
    /// Reads what `info` enables: the feature structs chained to it
    /// (Vulkan 1.2 and 1.3 features, the timeline-semaphore, synchronization2 and
    /// dynamic-rendering structs) and its extension names.
    ///
    /// # Safety
    /// `info` must be valid for `vkCreateDevice`: its `pNext` chain,
    /// `pEnabledFeatures` and extension names point at live, well-formed
    /// Vulkan structures and strings.
    pub unsafe fn from_device_create_info(
        instance_api_version: u32,
        info: &vk::DeviceCreateInfo<'_>,
    ) -> Self {
        let mut enabled = Self {
            instance_api_version,
            ..Self::default()
        };
        let on = |b: vk::Bool32| b == vk::TRUE;
        // SAFETY (all dereferences below): the caller's promise about `info`.
        if !info.pp_enabled_extension_names.is_null() {
            let names = unsafe {
                std::slice::from_raw_parts(
                    info.pp_enabled_extension_names,
                    info.enabled_extension_count as usize,
                )
            };
            enabled.device_extensions = names
                .iter()
                .filter(|p| !p.is_null())
                .map(|&p| unsafe { CStr::from_ptr(p) }.to_owned())
                .collect();
        }
        let mut next = info.p_next as *const vk::BaseInStructure<'_>;
        while let Some(s) = unsafe { next.as_ref() } {
            let p = next as *const std::ffi::c_void;
            match s.s_type {
                vk::StructureType::PHYSICAL_DEVICE_VULKAN_1_2_FEATURES => {
                    let f = unsafe { &*(p as *const vk::PhysicalDeviceVulkan12Features<'_>) };
                    enabled.timeline_semaphore |= on(f.timeline_semaphore);
                }
                vk::StructureType::PHYSICAL_DEVICE_TIMELINE_SEMAPHORE_FEATURES => {
                    let f =
                        unsafe { &*(p as *const vk::PhysicalDeviceTimelineSemaphoreFeatures<'_>) };
                    enabled.timeline_semaphore |= on(f.timeline_semaphore);
                }
                vk::StructureType::PHYSICAL_DEVICE_VULKAN_1_3_FEATURES => {
                    let f = unsafe { &*(p as *const vk::PhysicalDeviceVulkan13Features<'_>) };
                    enabled.synchronization2 |= on(f.synchronization2);
                    enabled.dynamic_rendering |= on(f.dynamic_rendering);
                }
                vk::StructureType::PHYSICAL_DEVICE_SYNCHRONIZATION_2_FEATURES => {
                    let f =
                        unsafe { &*(p as *const vk::PhysicalDeviceSynchronization2Features<'_>) };
                    enabled.synchronization2 |= on(f.synchronization2);
                }
                vk::StructureType::PHYSICAL_DEVICE_DYNAMIC_RENDERING_FEATURES => {
                    let f =
                        unsafe { &*(p as *const vk::PhysicalDeviceDynamicRenderingFeatures<'_>) };
                    enabled.dynamic_rendering |= on(f.dynamic_rendering);
                }
                _ => {}
            }
            next = s.p_next;
        }
        enabled
    }

    fn has_extension(&self, name: &CStr) -> bool {
        self.device_extensions.iter().any(|e| e.as_c_str() == name)
    }
}

/// What a checked engine device offers beyond the requirements.
pub(super) struct Checked {
    /// The version vkao may use: the instance's and the device's lower.
    pub api_version: u32,
    pub dynamic_rendering: bool,
}

fn not_enabled(what: String, fix: String) -> Error {
    Error::NotEnabled { what, fix }
}

/// Checks an engine's declaration (and the device itself, for formats)
/// against [`device_requirements`], in the order a reader would fix them.
pub(super) fn check_external(ext: &ExternalDevice) -> Result<Checked> {
    let props = unsafe {
        ext.instance
            .get_physical_device_properties(ext.physical_device)
    };
    let declared = &ext.enabled;
    let instance_api = declared.instance_api_version.max(vk::API_VERSION_1_0);
    let api = instance_api.min(props.api_version);
    let version = |v: u32| format!("{}.{}", vk::api_version_major(v), vk::api_version_minor(v));
    if api < vk::API_VERSION_1_2 {
        return Err(not_enabled(
            format!("Vulkan 1.2 (the instance asks for {}, the device offers {})", version(instance_api), version(props.api_version)),
            "create the instance with VkApplicationInfo::apiVersion = VK_API_VERSION_1_3 (or 1.2) on a device that offers it, and say so in EnabledFeatures::instance_api_version".into(),
        ));
    }
    let core_1_3 = is_core_1_3(api);
    let feature_state = |f: &FeatureRequirement| match f.field {
        "timelineSemaphore" => declared.timeline_semaphore,
        "synchronization2" => declared.synchronization2,
        _ => declared.dynamic_rendering,
    };
    let mut dynamic_rendering = false;
    for f in &FEATURES {
        let (structure, extension) = match f.below_1_3 {
            Some((s, e)) if !core_1_3 => (s, Some(e)),
            _ => (f.structure, None),
        };
        let extension_ok = extension.is_none_or(|e| declared.has_extension(e));
        let ok = feature_state(f) && extension_ok;
        if f.field == "dynamicRendering" {
            dynamic_rendering = ok;
            continue;
        }
        if ok {
            continue;
        }
        let what = match extension {
            Some(e) if !extension_ok => format!(
                "{} (Vulkan {} device without the extension)",
                e.to_string_lossy(),
                version(api)
            ),
            _ => format!("{structure}::{}", f.field),
        };
        let fix = match extension {
            Some(e) => format!("enable {} and set {structure}::{} = VK_TRUE in the chain of VkDeviceCreateInfo (or create the instance for Vulkan 1.3 and use {}), and declare both in EnabledFeatures; vkao uses it for {}", e.to_string_lossy(), f.field, f.structure, f.used_for),
            None => format!("set {structure}::{} = VK_TRUE when creating the device and declare it in EnabledFeatures; vkao uses it for {}", f.field, f.used_for),
        };
        return Err(not_enabled(what, fix));
    }
    for format in STORAGE_FORMATS {
        if !supports_storage(&ext.instance, ext.physical_device, format) {
            return Err(Error::MissingFeature {
                device: c_name(&props.device_name),
                feature: "storage and sampled use of the r8, rg8, rgba8, r16f, rg16f, r32f and rgba16f formats with optimal tiling",
            });
        }
    }
    if ext.debug_utils && !debug_utils_loaded(&ext.entry, &ext.instance) {
        return Err(not_enabled(
            "VK_EXT_debug_utils on the instance".into(),
            "enable VK_EXT_debug_utils when creating the instance, or set ExternalDevice::debug_utils = false (vkao then names nothing and counts no validation messages)".into(),
        ));
    }
    Ok(Checked {
        api_version: api,
        dynamic_rendering,
    })
}

/// Whether `format` is one vkao's passes can write and read back.
pub(super) fn supports_storage(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    format: vk::Format,
) -> bool {
    let props = unsafe { instance.get_physical_device_format_properties(pd, format) };
    props
        .optimal_tiling_features
        .contains(vk::FormatFeatureFlags::STORAGE_IMAGE | vk::FormatFeatureFlags::SAMPLED_IMAGE)
}

/// Whether the instance hands out VK_EXT_debug_utils' entry points, which
/// it does only when the extension is enabled. ash's loader would
/// otherwise put a stub in their place that panics inside an
/// `extern "system"` function, which aborts the process.
pub(super) fn debug_utils_loaded(entry: &ash::Entry, instance: &ash::Instance) -> bool {
    [
        c"vkCreateDebugUtilsMessengerEXT",
        c"vkDestroyDebugUtilsMessengerEXT",
        c"vkSetDebugUtilsObjectNameEXT",
        c"vkCmdBeginDebugUtilsLabelEXT",
        c"vkCmdEndDebugUtilsLabelEXT",
    ]
    .iter()
    .all(|name| unsafe { entry.get_instance_proc_addr(instance.handle(), name.as_ptr()) }.is_some())
}
