//! Which Vulkan version's synchronization2 and dynamic rendering a device
//! has, the features vkao asks for, and the commands it records them with.

use super::*;

/// Whether a device's version has synchronization2 and dynamic rendering in
/// core (1.3); a 1.2 device offers them as VK_KHR_synchronization2 and
/// VK_KHR_dynamic_rendering (RenderDoc 1.24 presents every device so).
pub(super) fn effective_api(api_version: u32, limit: Option<u32>) -> u32 {
    limit.map_or(api_version, |l| api_version.min(l))
}

pub(super) fn is_core_1_3(api_version: u32) -> bool {
    vk::api_version_major(api_version) > 1
        || (vk::api_version_major(api_version) == 1 && vk::api_version_minor(api_version) >= 3)
}

/// The device extensions a 1.2 device needs for what 1.3 has in core.
pub(super) const KHR_FOR_1_2: [&std::ffi::CStr; 2] = [
    ash::khr::synchronization2::NAME,
    ash::khr::dynamic_rendering::NAME,
];

/// Core features plus the 1.2/1.3 features vkao requires: synchronization2,
/// timeline semaphores and dynamic rendering (for the G-buffer pass).
pub(super) fn query_features(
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
    pub(super) pipeline_barrier2: vk::PFN_vkCmdPipelineBarrier2,
    pub(super) write_timestamp2: vk::PFN_vkCmdWriteTimestamp2,
    pub(super) queue_submit2: vk::PFN_vkQueueSubmit2,
    /// `None` when dynamic rendering is not enabled: only the harness's
    /// G-buffer pass uses it, and it checks first.
    pub(super) rendering: Option<(vk::PFN_vkCmdBeginRendering, vk::PFN_vkCmdEndRendering)>,
    pub(super) khr: bool,
}

impl Sync2Commands {
    /// The KHR commands when the device has the extension enabled (the
    /// loader returns no entry point for an extension that is not), else
    /// the core ones on a 1.3 device whose loader hands them out.
    /// Dynamic rendering is looked up only when `dynamic_rendering` says
    /// the device has it on.
    pub(super) fn load(
        instance: &ash::Instance,
        device: &ash::Device,
        api_version: u32,
        dynamic_rendering: bool,
    ) -> Result<Self> {
        let has = |name: &std::ffi::CStr| {
            unsafe { instance.get_device_proc_addr(device.handle(), name.as_ptr()) }.is_some()
        };
        let core = is_core_1_3(api_version);
        let rendering = if !dynamic_rendering {
            None
        } else if has(c"vkCmdBeginRenderingKHR") {
            let d = ash::khr::dynamic_rendering::Device::new(instance, device);
            Some((d.fp().cmd_begin_rendering_khr, d.fp().cmd_end_rendering_khr))
        } else if core && has(c"vkCmdBeginRendering") {
            let f = device.fp_v1_3();
            Some((f.cmd_begin_rendering, f.cmd_end_rendering))
        } else {
            None
        };
        if has(c"vkCmdPipelineBarrier2KHR") {
            let s = ash::khr::synchronization2::Device::new(instance, device);
            return Ok(Self {
                pipeline_barrier2: s.fp().cmd_pipeline_barrier2_khr,
                write_timestamp2: s.fp().cmd_write_timestamp2_khr,
                queue_submit2: s.fp().queue_submit2_khr,
                rendering,
                khr: true,
            });
        }
        // A 1.3 GPU under a 1.2 instance has no core 1.3 commands either
        // (loaders return none there, or may): then the KHR extension is
        // the only way.
        if !core || !has(c"vkCmdPipelineBarrier2") {
            return Err(Error::NotEnabled {
                what: "VK_KHR_synchronization2 (a Vulkan 1.2 device or instance)".into(),
                fix: "enable VK_KHR_synchronization2 and its feature on the device, or create the instance for Vulkan 1.3".into(),
            });
        }
        let f = device.fp_v1_3();
        Ok(Self {
            pipeline_barrier2: f.cmd_pipeline_barrier2,
            write_timestamp2: f.cmd_write_timestamp2,
            queue_submit2: f.queue_submit2,
            rendering,
            khr: false,
        })
    }
}
