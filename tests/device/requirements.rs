//! The door an engine comes in by: an engine device without something vkao
//! uses is refused by `Gpu::from_external` with the error naming it, before
//! vkao makes anything, and the validation layer has nothing to say; what
//! only one pass uses (dynamic rendering) is refused by that pass alone.

use crate::common::*;
use crate::embed::{
    destroy, engine_with, run_every_technique_clean, warnings_and_errors, wrap,
    wrap_with_debug_utils, Engine, EngineSpec,
};
use ash::vk;
use std::sync::atomic::{AtomicU32, Ordering};
use vkao::ao::{AoInputs, NormalInput, NormalSpace, Techniques};
use vkao::exec::*;
use vkao::graph::*;

unsafe extern "system" fn count_errors(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut std::ffi::c_void,
) -> vk::Bool32 {
    if severity.intersects(
        vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
            | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
    ) {
        // SAFETY: `user` is the counter `Messages` keeps alive.
        unsafe { &*(user as *const AtomicU32) }.fetch_add(1, Ordering::SeqCst);
        if let Some(msg) = unsafe { data.as_ref() }
            .filter(|d| !d.p_message.is_null())
            .map(|d| unsafe { std::ffi::CStr::from_ptr(d.p_message) })
        {
            eprintln!("engine messenger: {}", msg.to_string_lossy());
        }
    }
    vk::FALSE
}

/// The engine's own messenger on its instance, counting warnings and
/// errors from everything made on it, vkao's refusal included.
struct Messages {
    debug: ash::ext::debug_utils::Instance,
    messenger: vk::DebugUtilsMessengerEXT,
    count: Box<AtomicU32>,
}

impl Messages {
    fn on(e: &Engine) -> Self {
        let count = Box::new(AtomicU32::new(0));
        let debug = ash::ext::debug_utils::Instance::new(&e.entry, &e.instance);
        let info = warnings_and_errors(vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE)
            .pfn_user_callback(Some(count_errors))
            .user_data(&*count as *const AtomicU32 as *mut std::ffi::c_void);
        let messenger = unsafe { debug.create_debug_utils_messenger(&info, None) }.unwrap();
        Self {
            debug,
            messenger,
            count,
        }
    }

    /// Destroys the messenger and returns what it counted.
    fn finish(self) -> u32 {
        unsafe {
            self.debug
                .destroy_debug_utils_messenger(self.messenger, None)
        };
        self.count.load(Ordering::SeqCst)
    }
}

#[test]
fn an_engine_device_without_what_vkao_uses_is_refused_by_name() {
    let full = EngineSpec::FULL;
    let cases = [
        (
            EngineSpec {
                timeline_semaphore: false,
                ..full
            },
            "VkPhysicalDeviceVulkan12Features::timelineSemaphore",
        ),
        (
            EngineSpec {
                synchronization2: false,
                ..full
            },
            "VkPhysicalDeviceVulkan13Features::synchronization2",
        ),
        (
            EngineSpec {
                api: vk::API_VERSION_1_2,
                khr: false,
                ..full
            },
            "VK_KHR_synchronization2",
        ),
        (
            EngineSpec {
                api: vk::API_VERSION_1_2,
                synchronization2: false,
                ..full
            },
            "VkPhysicalDeviceSynchronization2Features::synchronization2",
        ),
        (
            EngineSpec {
                api: vk::API_VERSION_1_1,
                ..full
            },
            "Vulkan 1.2",
        ),
    ];
    for (spec, named) in cases {
        let e = engine_with(spec);
        let messages = Messages::on(&e);
        let err = wrap(&e).expect_err("a device without what vkao uses must be refused");
        assert!(
            matches!(err, vkao::Error::NotEnabled { .. }) && err.to_string().contains(named),
            "{spec:?}: {err}"
        );
        assert!(err.to_string().contains("EnabledFeatures"), "{err}");
        assert_eq!(messages.finish(), 0, "{spec:?}: the layer spoke");
        destroy(e);
    }
}

/// `debug_utils: true` on an instance without VK_EXT_debug_utils used to
/// abort the process inside ash's stub; now it is an error naming the
/// extension, and `false` on the same instance works. (No messenger can
/// count here: the instance has no debug utils.)
#[test]
fn debug_utils_claimed_on_an_instance_without_it_is_an_error() {
    let e = engine_with(EngineSpec {
        debug_utils: false,
        ..EngineSpec::FULL
    });
    let err = wrap(&e).expect_err("debug utils are not on this instance");
    assert!(
        matches!(err, vkao::Error::NotEnabled { .. })
            && err.to_string().contains("VK_EXT_debug_utils"),
        "{err}"
    );
    {
        let gpu = wrap_with_debug_utils(&e, false).unwrap();
        let ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
        drop(ex);
    }
    destroy(e);
}

/// Dynamic rendering is used by the harness's G-buffer pass only: an
/// engine without it runs every technique clean, and the G-buffer pass
/// alone is refused, naming the feature.
#[test]
fn dynamic_rendering_is_needed_by_the_gbuffer_pass_alone() {
    let e = engine_with(EngineSpec {
        dynamic_rendering: false,
        ..EngineSpec::FULL
    });
    let messages = Messages::on(&e);
    {
        let gpu = wrap(&e).unwrap();
        assert!(!gpu.has_dynamic_rendering());
        let err = vkao::scene::gbuffer::GBufferPass::new(&gpu).expect_err("no dynamic rendering");
        assert!(
            matches!(err, vkao::Error::NotEnabled { .. })
                && err.to_string().contains("dynamicRendering"),
            "{err}"
        );
        run_every_technique_clean(gpu);
    }
    assert_eq!(messages.finish(), 0, "the layer spoke");
    destroy(e);
}

/// Where each resource of `plan` ends: the new layout of the last barrier
/// on it, in the order the plan records them.
fn final_layouts(plan: &Plan) -> std::collections::HashMap<u32, vk::ImageLayout> {
    let mut last = std::collections::HashMap::new();
    for s in &plan.submissions {
        let barriers = s
            .passes
            .iter()
            .flat_map(|&p| plan.passes[p].barriers.iter())
            .chain(s.end_barriers.iter());
        for b in barriers {
            if let BarrierTarget::Image { new_layout, .. } = b.target {
                last.insert(b.resource, new_layout);
            }
        }
    }
    last
}

/// `requirements()` is what the techniques do: for every technique,
/// preset and variant, with and without normals, imports made with exactly
/// the usage it lists compile, each ends the frame in its `left_in` layout,
/// and taking that usage away is refused.
#[test]
fn requirements_are_what_every_plan_does() {
    let gpu = gpu();
    let req = vkao::ao::requirements();
    let t = Techniques::new(&gpu);
    let (w, h) = (64, 36);
    let family = gpu.graphics_queue().family;
    let import = |r: &vkao::ao::ImageRequirement, usage: vk::ImageUsageFlags| ImportedImage {
        image: vk::Image::null(),
        desc: ImageDesc::new_2d(w, h, r.formats[0]),
        usage,
        // The inputs as the engine's last pass left them (here: as vkao
        // reads them); the output's contents may be discarded.
        current: if r.image == "output" {
            Access::Nothing
        } else {
            r.accessed_as
        },
        queue_family: family,
    };
    for (name, add) in every_configuration(&t) {
        for with_normals in [false, true] {
            for (weakened, image) in [
                (None, ""),
                (Some(0), "depth"),
                (Some(1), "normals"),
                (Some(2), "output"),
            ] {
                if image == "normals" && !with_normals {
                    continue;
                }
                let usage = |i: usize| {
                    let u = req.images()[i].usage;
                    if weakened == Some(i) {
                        vk::ImageUsageFlags::TRANSFER_SRC
                    } else {
                        u
                    }
                };
                let mut g = FrameGraph::new();
                let depth = g.import_image("depth", import(&req.depth, usage(0)));
                let normals = with_normals.then(|| NormalInput {
                    image: g.import_image("normals", import(&req.normals, usage(1))),
                    space: NormalSpace::View,
                });
                let output = g.import_image("output", import(&req.output, usage(2)));
                let inputs = AoInputs {
                    depth,
                    normals,
                    camera: test_camera(w, h),
                    output,
                    frame: 0,
                    queue: QueueClass::AsyncCompute,
                };
                let plan = add(&mut g, &inputs)
                    .and_then(|_| g.compile(&gpu.queue_setup(), LaneMode::Auto));
                if let Some(i) = weakened {
                    assert!(
                        plan.is_err(),
                        "{name}: {image} without {:?} was accepted",
                        req.images()[i].usage
                    );
                    continue;
                }
                let plan = plan.unwrap_or_else(|e| panic!("{name}: {e}"));
                let layouts = final_layouts(&plan);
                for r in req.images() {
                    let Some(index) = plan.resource_names.iter().position(|n| n == r.image) else {
                        continue;
                    };
                    // No barrier on it: it stays as the import claimed.
                    let claimed = import(r, r.usage).current.info().layout;
                    assert_eq!(
                        layouts.get(&(index as u32)).copied().unwrap_or(claimed),
                        r.left_in.info().layout,
                        "{name}: {} does not end in {:?}",
                        r.image,
                        r.left_in
                    );
                }
            }
        }
    }
}

/// The README's table, rendered from `requirements()`.
fn requirements_table(req: &vkao::ao::Requirements) -> String {
    let names = |formats: &[vk::Format]| {
        formats
            .iter()
            .map(|f| format!("`{f:?}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut t = String::from(
        "| image | formats | usage it needs | vkao uses it as | left in (unless exported) |\n|---|---|---|---|---|\n",
    );
    for r in req.images() {
        t += &format!(
            "| {}{} | {} | `{:?}` | `{:?}` | `{:?}` (`{:?}`) |\n",
            r.image,
            if r.optional { " (optional)" } else { "" },
            names(&r.formats),
            r.usage,
            r.accessed_as,
            r.left_in,
            r.left_in.info().layout,
        );
    }
    let d = &req.device;
    t += "\n| of the device | required | what vkao uses it for |\n|---|---|---|\n";
    t += &format!(
        "| Vulkan {}.{} or later (instance and device) | always | |\n",
        vk::api_version_major(d.api_version),
        vk::api_version_minor(d.api_version)
    );
    for f in &d.features {
        let below = f
            .below_1_3
            .map(|(s, e)| {
                format!(
                    " (below 1.3: `{s}::{}` and `{}`)",
                    f.field,
                    e.to_string_lossy()
                )
            })
            .unwrap_or_default();
        t += &format!(
            "| `{}::{}`{below} | {} | {} |\n",
            f.structure,
            f.field,
            if f.always { "always" } else { "harness only" },
            f.used_for
        );
    }
    t += &format!(
        "| `STORAGE_IMAGE` and `SAMPLED_IMAGE` (optimal tiling) on {} | always | the images the passes write |\n",
        names(&d.storage_formats)
    );
    t += &format!(
        "| `{}` on the instance | when `ExternalDevice::debug_utils` | names, labels, counting validation messages |\n",
        d.debug_utils.to_string_lossy()
    );
    t
}

#[test]
fn the_readme_table_is_the_requirements_api() {
    let readme = include_str!("../../README.md");
    let table = requirements_table(&vkao::ao::requirements());
    assert!(
        readme.contains(&table),
        "README.md's table under \"What vkao needs from your engine\" must be, verbatim:\n\n{table}"
    );
}

/// World-space normals need the view matrix that brings them into view
/// space: without one the inputs are refused by every technique, naming
/// `Camera::with_view`; with one they are accepted.
#[test]
fn world_space_normals_without_a_view_matrix_are_refused() {
    let gpu = gpu();
    let t = Techniques::new(&gpu);
    let (w, h) = (32, 24);
    let family = gpu.graphics_queue().family;
    let image = |format, usage| ImportedImage {
        image: vk::Image::null(),
        desc: ImageDesc::new_2d(w, h, format),
        usage,
        current: Access::ComputeSampledRead,
        queue_family: family,
    };
    for name in NAMES {
        for camera in [
            test_camera(w, h),
            test_camera(w, h).with_view(glam::Mat4::IDENTITY).unwrap(),
        ] {
            let mut g = FrameGraph::new();
            let inputs = AoInputs {
                depth: g.import_image(
                    "depth",
                    image(vk::Format::D32_SFLOAT, vk::ImageUsageFlags::SAMPLED),
                ),
                normals: Some(NormalInput {
                    image: g.import_image(
                        "normals",
                        image(
                            vk::Format::R16G16B16A16_SFLOAT,
                            vk::ImageUsageFlags::SAMPLED,
                        ),
                    ),
                    space: NormalSpace::World,
                }),
                camera,
                output: g.import_image(
                    "ao",
                    ImportedImage {
                        current: Access::Nothing,
                        ..image(vk::Format::R8_UNORM, vk::ImageUsageFlags::STORAGE)
                    },
                ),
                frame: 0,
                queue: QueueClass::AsyncCompute,
            };
            let added = t.add(&mut g, &inputs, &name.default_settings());
            if camera.has_view() {
                added.unwrap_or_else(|e| panic!("{name:?}: {e}"));
            } else {
                let e = added.expect_err("world normals without a view were accepted");
                assert!(e.to_string().contains("Camera::with_view"), "{name:?}: {e}");
            }
        }
    }
}
