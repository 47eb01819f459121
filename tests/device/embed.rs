//! Embedding: an "engine" creates its own instance, device, queue and
//! allocator; vkao wraps them, runs a frame with specialised pipelines, and
//! destroys none of them. The engine then destroys its objects itself and
//! the validation layer reports nothing, leaks included.

use crate::common::*;
use ash::vk;
use std::sync::{Arc, Mutex};
use vkao::exec::*;
use vkao::exec::{ComputePipeline, SpecConstants};
use vkao::gpu::{EnabledFeatures, ExternalDevice, Queue};
use vkao::graph::*;

/// Errors the engine's own messenger saw (leaks at device destruction come here).
static ENGINE_ERRORS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

unsafe extern "system" fn engine_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _user: *mut std::ffi::c_void,
) -> vk::Bool32 {
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        ENGINE_ERRORS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        if let Some(msg) = unsafe { data.as_ref() }
            .filter(|d| !d.p_message.is_null())
            .map(|d| unsafe { std::ffi::CStr::from_ptr(d.p_message) })
        {
            eprintln!("engine messenger: {}", msg.to_string_lossy());
        }
    }
    vk::FALSE
}

/// An engine's messenger for warnings and errors from the validation
/// layer and `also`.
pub(crate) fn warnings_and_errors(
    also: vk::DebugUtilsMessageTypeFlagsEXT,
) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
        )
        .message_type(vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION | also)
}

pub(crate) struct Engine {
    pub(crate) entry: ash::Entry,
    pub(crate) instance: ash::Instance,
    pub(crate) physical: vk::PhysicalDevice,
    pub(crate) device: ash::Device,
    pub(crate) family: u32,
    pub(crate) allocator: Arc<Mutex<gpu_allocator::vulkan::Allocator>>,
    /// Read back from the device's own create info, as an engine would.
    pub(crate) enabled: EnabledFeatures,
}

fn engine() -> Engine {
    engine_at(vk::API_VERSION_1_3, true)
}

/// An engine whose instance asks for `api`; on 1.2, `khr` enables
/// VK_KHR_synchronization2 and VK_KHR_dynamic_rendering with their features.
fn engine_at(api: u32, khr: bool) -> Engine {
    engine_with(EngineSpec {
        api,
        khr,
        ..EngineSpec::FULL
    })
}

/// What an engine turns on; each `false` leaves one thing vkao uses off.
#[derive(Debug, Clone, Copy)]
pub(crate) struct EngineSpec {
    pub(crate) api: u32,
    /// On a 1.2 instance: VK_KHR_synchronization2 and
    /// VK_KHR_dynamic_rendering with their features.
    pub(crate) khr: bool,
    pub(crate) debug_utils: bool,
    pub(crate) timeline_semaphore: bool,
    pub(crate) synchronization2: bool,
    pub(crate) dynamic_rendering: bool,
}

impl EngineSpec {
    pub(crate) const FULL: Self = Self {
        api: vk::API_VERSION_1_3,
        khr: true,
        debug_utils: true,
        timeline_semaphore: true,
        synchronization2: true,
        dynamic_rendering: true,
    };
}

/// The engine's instance (validation and synchronization validation on;
/// VK_EXT_debug_utils as `spec` says) and device (what `spec` turns on,
/// chained the way the Vulkan version allows).
pub(crate) fn engine_with(spec: EngineSpec) -> Engine {
    let api = spec.api;
    let entry = unsafe { ash::Entry::load() }.unwrap();
    let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
    let exts: Vec<*const std::ffi::c_char> = if spec.debug_utils {
        vec![ash::ext::debug_utils::NAME.as_ptr()]
    } else {
        Vec::new()
    };
    let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
    let app = vk::ApplicationInfo::default().api_version(api);
    let info = vk::InstanceCreateInfo::default()
        .application_info(&app)
        .enabled_layer_names(&layers)
        .enabled_extension_names(&exts)
        .push_next(&mut features);
    let instance = unsafe { entry.create_instance(&info, None) }.unwrap();
    let physical = unsafe { instance.enumerate_physical_devices() }.unwrap()[0];
    let family = unsafe { instance.get_physical_device_queue_family_properties(physical) }
        .iter()
        .position(|f| {
            f.queue_flags
                .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
        })
        .unwrap() as u32;
    let prio = [1.0];
    let queues = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(family)
        .queue_priorities(&prio)];
    let mut f12 =
        vk::PhysicalDeviceVulkan12Features::default().timeline_semaphore(spec.timeline_semaphore);
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
        .synchronization2(spec.synchronization2)
        .dynamic_rendering(spec.dynamic_rendering);
    let mut s2 = vk::PhysicalDeviceSynchronization2Features::default()
        .synchronization2(spec.synchronization2);
    let mut dr = vk::PhysicalDeviceDynamicRenderingFeatures::default()
        .dynamic_rendering(spec.dynamic_rendering);
    let khr_exts = [
        ash::khr::synchronization2::NAME.as_ptr(),
        ash::khr::dynamic_rendering::NAME.as_ptr(),
    ];
    let mut info = vk::DeviceCreateInfo::default().queue_create_infos(&queues);
    if api >= vk::API_VERSION_1_2 {
        info = info.push_next(&mut f12);
    }
    if api >= vk::API_VERSION_1_3 {
        info = info.push_next(&mut f13);
    } else if api >= vk::API_VERSION_1_2 && spec.khr {
        info = info
            .enabled_extension_names(&khr_exts)
            .push_next(&mut s2)
            .push_next(&mut dr);
    }
    let device = unsafe { instance.create_device(physical, &info, None) }.unwrap();
    // SAFETY: `info` is the create info the device was just made with.
    let enabled = unsafe { EnabledFeatures::from_device_create_info(api, &info) };
    let allocator =
        gpu_allocator::vulkan::Allocator::new(&gpu_allocator::vulkan::AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            // The engine's own block sizes, smaller than the default:
            // vkao allocates from whatever blocks the engine chose.
            allocation_sizes: gpu_allocator::AllocationSizes::new(16 << 20, 4 << 20),
        })
        .unwrap();
    Engine {
        entry,
        instance,
        physical,
        device,
        family,
        allocator: Arc::new(Mutex::new(allocator)),
        enabled,
    }
}

#[test]
fn vkao_runs_on_an_engines_device_and_owns_none_of_it() {
    let e = engine();
    let debug = ash::ext::debug_utils::Instance::new(&e.entry, &e.instance);
    let info = warnings_and_errors(vk::DebugUtilsMessageTypeFlagsEXT::GENERAL)
        .pfn_user_callback(Some(engine_callback));
    let messenger = unsafe { debug.create_debug_utils_messenger(&info, None) }.unwrap();
    let log;
    {
        let gpu = wrap(&e).unwrap();
        log = gpu.validation_log();
        let (w, h) = (40, 24);
        let a = r32f_input(&gpu, "a", w, h, &random_f32(1, (w * h) as usize, -1.0, 1.0));
        let b = r32f_input(&gpu, "b", w, h, &random_f32(2, (w * h) as usize, -1.0, 1.0));
        let out = r32f_output(&gpu, "out", w, h);
        // EXTRA (constant 0) is specialised to 5: the output must show it.
        let combine =
            ComputePipeline::new(&gpu, "test_combine", &SpecConstants::new().f32(0, 5.0)).unwrap();
        let wrong = ComputePipeline::new(&gpu, "test_combine", &SpecConstants::new().u32(7, 1))
            .unwrap_err()
            .to_string();
        assert!(wrong.contains("no specialization constant 7"), "{wrong}");
        let mut ex = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
        let mut g = FrameGraph::new();
        let (ha, hb) = (
            g.import_image("a", a.import(Access::ComputeSampledRead)),
            g.import_image("b", b.import(Access::ComputeSampledRead)),
        );
        let ho = g.import_image("out", out.import(Access::Nothing));
        let mut p = g.add_pass("combine", QueueClass::AsyncCompute);
        p.read(ha, Access::ComputeSampledRead)
            .read(hb, Access::ComputeSampledRead);
        let ho = p.write(ho, Access::ComputeStorageWrite);
        let pipe = combine.clone();
        p.record(move |ctx| {
            let push: Vec<u8> = [2.0f32, -1.0]
                .iter()
                .flat_map(|f| f.to_le_bytes())
                .collect();
            ctx.dispatch(
                &pipe,
                &[
                    Binding::sampled(0, ha),
                    Binding::sampled(1, hb),
                    Binding::storage(2, ho),
                ],
                &push,
                pipe.groups_for(w, h, 1),
            )
        });
        g.export_image(
            ho,
            ExportState {
                access: Access::TransferSrc,
                queue_family: Some(e.family),
            },
        );
        ex.execute(g).unwrap();
        ex.wait_idle().unwrap();
        let got = bytes_f32(&out.download(Access::TransferSrc).unwrap());
        let (va, vb) = (
            random_f32(1, (w * h) as usize, -1.0, 1.0),
            random_f32(2, (w * h) as usize, -1.0, 1.0),
        );
        for i in 0..got.len() {
            let want = 2.0 * va[i] - vb[i] + 5.0;
            assert!(
                (got[i] - want).abs() < 1e-5,
                "texel {i}: {} vs {want}",
                got[i]
            );
        }
        drop((ex, a, b, out, combine));
        assert!(log.report().is_clean(), "{}", log.report());
    }
    // vkao is gone; the engine's objects are intact and the engine destroys them.
    unsafe { e.device.device_wait_idle() }.unwrap();
    let Ok(allocator) = Arc::try_unwrap(e.allocator) else {
        panic!("vkao must not keep the engine's allocator")
    };
    let allocator = allocator.into_inner().unwrap();
    drop(allocator);
    unsafe { e.device.destroy_device(None) };
    // Anything vkao created and forgot would be reported as a leak here.
    assert_eq!(ENGINE_ERRORS.load(std::sync::atomic::Ordering::SeqCst), 0);
    unsafe {
        debug.destroy_debug_utils_messenger(messenger, None);
        e.instance.destroy_instance(None);
    }
    assert!(log.report().is_clean(), "{}", log.report());
}

/// The embedding example as a user runs it: an engine with its own device,
/// G-buffer and lighting passes, and vkao in between, for every technique
/// in both modes: submitting on the engine's semaphores, and recorded into
/// the engine's one command buffer. It exits non-zero on any validation
/// message (synchronization validation on) and must say it checked; the
/// two modes give the same picture, bit for bit.
#[test]
fn the_embedding_example_runs_every_technique_clean_in_both_modes() {
    let exe = example_binary("embed");
    for technique in NAMES {
        let mut pictures = Vec::new();
        for mode in ["submit", "record"] {
            let out = std::env::temp_dir().join(format!(
                "vkao-embed-{technique}-{mode}-{}.png",
                std::process::id()
            ));
            let o = std::process::Command::new(&exe)
                .args(["--technique", technique.name(), "--mode", mode])
                .args(["--frames", "3", "--out"])
                .arg(&out)
                .output()
                .unwrap();
            let stdout = String::from_utf8_lossy(&o.stdout);
            assert!(
                o.status.success() && stdout.contains("validation: clean"),
                "{technique} {mode}:\n{stdout}\n{}",
                String::from_utf8_lossy(&o.stderr)
            );
            // The engine's lit picture shows the AO: not one flat colour.
            let img = image::open(&out).unwrap().to_rgba8();
            let reds: Vec<u8> = img.pixels().map(|p| p[0]).collect();
            let (lo, hi) = (*reds.iter().min().unwrap(), *reds.iter().max().unwrap());
            assert!(
                hi - lo > 40,
                "{technique} {mode}: lit picture is flat ({lo}..{hi})"
            );
            pictures.push(img.into_raw());
            let _ = std::fs::remove_file(&out);
        }
        assert!(
            pictures[0] == pictures[1],
            "{technique}: recording into the engine's command buffer changed the picture"
        );
    }
}

/// `record` puts a plan into a command buffer the caller owns: the same
/// result as `execute`, refused with a clear error when the plan needs two
/// lanes, and the caller's submission signals the frame vkao waits on.
#[test]
fn record_goes_into_the_callers_command_buffer() {
    let gpu = gpu();
    let log = gpu.validation_log();
    let (w, h) = (37u32, 23u32);
    let Combine { combine, a, b, out } = Combine::new(&gpu, (w, h), 1, "recorded out");
    let frame = |g: &mut FrameGraph<'_>| {
        let ia = g.import_image("a", a.import(Access::ComputeSampledRead));
        let ib = g.import_image("b", b.import(Access::ComputeSampledRead));
        let o = g.import_image("out", out.import(Access::Nothing));
        let mut p = g.add_pass("combine", QueueClass::AsyncCompute);
        p.read(ia, Access::ComputeSampledRead)
            .read(ib, Access::ComputeSampledRead);
        let o = p.write(o, Access::ComputeStorageWrite);
        let pipe = combine.clone();
        p.record(move |ctx| {
            let bind = [
                Binding::sampled(0, ia),
                Binding::sampled(1, ib),
                Binding::storage(2, o),
            ];
            let push = COMBINE_PUSH.as_bytes();
            ctx.dispatch(&pipe, &bind, push, pipe.groups_for(w, h, 1))
        });
        export_to_graphics(g, o, &gpu);
    };

    let mut split = GraphExecutor::new(&gpu, LaneMode::Split).unwrap();
    let mut g = FrameGraph::new();
    frame(&mut g);
    let e = split
        .record(g, vk::CommandBuffer::null())
        .unwrap_err()
        .to_string();
    assert!(e.contains("LaneMode::Single"), "{e}");
    drop(split);

    let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
    let executed = executed_once(&mut ex, &frame, &out);

    // The caller's own pool and command buffer, on vkao's graphics queue.
    let d = gpu.device();
    let (pool, cmds) = caller_command_buffers(&gpu, 1);
    let cmd = cmds[0];
    // Three frames, more than the executor's slots, so reusing a slot
    // waits on the signal the caller's submission gave.
    for _ in 0..3 {
        let mut g = FrameGraph::new();
        frame(&mut g);
        let recorded = record_into(&gpu, &mut ex, cmd, g, true);
        // The caller's command buffer is reused: wait for this frame.
        let (sems, values) = ([recorded.signal.semaphore], [recorded.signal.value]);
        let wait = vk::SemaphoreWaitInfo::default()
            .semaphores(&sems)
            .values(&values);
        unsafe { d.wait_semaphores(&wait, u64::MAX) }.unwrap();
    }
    ex.wait_idle().unwrap();
    assert_eq!(out.download(Access::TransferSrc).unwrap(), executed);
    assert_eq!(ex.latest_stats().map(|s| s.passes.len()), Some(1));
    drop(ex);
    unsafe { d.destroy_command_pool(pool, None) };
    assert!(log.report().is_clean(), "{}", log.report());
}

/// A caller's own command pool and `n` primary command buffers, on vkao's
/// graphics queue family (each may be begun again).
/// test_combine's weights: out = 2a - b.
const COMBINE_PUSH: vkao::shader::interface::test_combine::Push =
    vkao::shader::interface::test_combine::Push { wa: 2.0, wb: -1.0 };

/// test_combine and its two random R32F inputs (seeds `seed` and
/// `seed + 1`) and output.
struct Combine {
    combine: std::sync::Arc<ComputePipeline>,
    a: vkao::gpu::Image,
    b: vkao::gpu::Image,
    out: vkao::gpu::Image,
}

impl Combine {
    fn new(gpu: &vkao::Gpu, (w, h): (u32, u32), seed: u64, out: &str) -> Self {
        let n = (w * h) as usize;
        Self {
            combine: ComputePipeline::new(gpu, "test_combine", &SpecConstants::new()).unwrap(),
            a: r32f_input(gpu, "a", w, h, &random_f32(seed, n, -1.0, 1.0)),
            b: r32f_input(gpu, "b", w, h, &random_f32(seed + 1, n, -1.0, 1.0)),
            out: r32f_output(gpu, out, w, h),
        }
    }
}

/// What one executed frame built by `frame` leaves in `out`: the answer
/// the recorded frames are held to.
fn executed_once(
    ex: &mut GraphExecutor,
    frame: &dyn Fn(&mut FrameGraph<'_>),
    out: &vkao::gpu::Image,
) -> Vec<u8> {
    let mut g = FrameGraph::new();
    frame(&mut g);
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    out.download(Access::TransferSrc).unwrap()
}

fn caller_command_buffers(gpu: &vkao::Gpu, n: u32) -> (vk::CommandPool, Vec<vk::CommandBuffer>) {
    let d = gpu.device();
    let pool = unsafe {
        d.create_command_pool(
            &vk::CommandPoolCreateInfo::default()
                .queue_family_index(gpu.graphics_queue().family)
                .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
            None,
        )
    }
    .unwrap();
    let cmds = unsafe {
        d.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(n),
        )
    }
    .unwrap();
    (pool, cmds)
}

/// Records `graph` into the caller's `cmd` as an engine would: begins it,
/// lets vkao record, ends it and, with `submit`, submits it on vkao's
/// graphics queue with the frame's signal.
fn record_into(
    gpu: &vkao::Gpu,
    ex: &mut GraphExecutor,
    cmd: vk::CommandBuffer,
    graph: FrameGraph<'_>,
    submit: bool,
) -> RecordedFrame {
    let d = gpu.device();
    unsafe {
        d.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
            .unwrap()
    };
    let recorded = ex.record(graph, cmd).unwrap();
    unsafe { d.end_command_buffer(cmd).unwrap() };
    if submit {
        let cmd_infos = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let signals = [recorded.signal_info()];
        let info = vk::SubmitInfo2::default()
            .command_buffer_infos(&cmd_infos)
            .signal_semaphore_infos(&signals);
        gpu.submit(gpu.graphics_queue().queue, &[info], vk::Fence::null())
            .unwrap();
    }
    recorded
}

/// Every technique's default preset, one frame each, on `gpu` (an engine's
/// device wrapped by vkao); then the device is dropped and vkao's own
/// validation log must be clean.
pub(crate) fn run_every_technique_clean(gpu: vkao::Gpu) {
    let (w, h) = (32, 24);
    let camera = test_camera(w, h);
    let (hw, _) = TestScene::new(4).render(&camera, w, h);
    let depth = d32_depth(&gpu, &hw, w, h);
    let out = r16f_output(&gpu, w, h);
    let t = Techniques::new(&gpu);
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
    for name in NAMES {
        let mut g = FrameGraph::new();
        let inputs = depth_only_inputs(&mut g, &depth, &out, camera, 0);
        let o = t.add(&mut g, &inputs, &name.default_settings()).unwrap();
        export_for_readback(&mut g, o);
        ex.execute(g).unwrap();
    }
    ex.wait_idle().unwrap();
    drop((ex, t, depth, out));
    let log = gpu.validation_log();
    drop(gpu);
    assert!(log.report().is_clean(), "{}", log.report());
}

pub(crate) fn wrap(e: &Engine) -> vkao::Result<vkao::Gpu> {
    wrap_with_debug_utils(e, true)
}

pub(crate) fn wrap_with_debug_utils(e: &Engine, debug_utils: bool) -> vkao::Result<vkao::Gpu> {
    vkao::Gpu::from_external(ExternalDevice {
        entry: e.entry.clone(),
        instance: e.instance.clone(),
        physical_device: e.physical,
        device: e.device.clone(),
        graphics: Queue {
            family: e.family,
            index: 0,
            queue: unsafe { e.device.get_device_queue(e.family, 0) },
        },
        compute: None,
        allocator: e.allocator.clone(),
        enabled: e.enabled.clone(),
        debug_utils,
        queue_lock: None,
    })
}

pub(crate) fn destroy(e: Engine) {
    unsafe { e.device.device_wait_idle() }.unwrap();
    let Ok(allocator) = Arc::try_unwrap(e.allocator) else {
        panic!("vkao must not keep the engine's allocator")
    };
    drop(allocator);
    unsafe {
        e.device.destroy_device(None);
        e.instance.destroy_instance(None);
    }
}

/// An engine whose instance asks for Vulkan 1.2 (on a 1.3 GPU) gets the
/// KHR commands it enabled, whatever the loader does with core 1.3 names;
/// without those extensions vkao refuses the device with the fix named.
#[test]
fn an_engines_vulkan_1_2_instance_gets_the_khr_commands_or_a_clear_refusal() {
    let e = engine_at(vk::API_VERSION_1_2, true);
    {
        let gpu = wrap(&e).unwrap();
        assert!(
            gpu.uses_khr_sync2(),
            "a 1.2 instance must not get core 1.3 commands"
        );
        run_every_technique_clean(gpu);
    }
    destroy(e);

    let e = engine_at(vk::API_VERSION_1_2, false);
    let err = wrap(&e).unwrap_err();
    assert!(
        matches!(err, vkao::Error::NotEnabled { .. })
            && err.to_string().contains("enable VK_KHR_synchronization2"),
        "{err}"
    );
    destroy(e);
}

/// Frames recorded back to back without a CPU wait between them, through a
/// transient two passes share; then an `execute` and a `record` again on the
/// same executor; then a recorded frame given up with `abandon`, after which
/// the next frame runs instead of waiting forever. Every frame gives the
/// image `execute` gives, and synchronization validation sees no hazard
/// (the transient and the output are rewritten every frame).
#[test]
fn recorded_frames_chain_through_transients_and_mix_with_execute() {
    let gpu = gpu();
    let log = gpu.validation_log();
    let (w, h) = (29u32, 17u32);
    let Combine { combine, a, b, out } = Combine::new(&gpu, (w, h), 3, "chained out");
    let push = COMBINE_PUSH.as_bytes().to_vec();
    let frame = |g: &mut FrameGraph<'_>| {
        let ia = g.import_image("a", a.import(Access::ComputeSampledRead));
        let ib = g.import_image("b", b.import(Access::ComputeSampledRead));
        let t = g.create_image("between", ImageDesc::new_2d(w, h, vk::Format::R32_SFLOAT));
        let o = g.import_image("out", out.import(Access::Nothing));
        let mut step = |name: &str, x: ImageHandle, dst: ImageHandle| {
            let mut p = g.add_pass(name, QueueClass::Graphics);
            p.read(x, Access::ComputeSampledRead)
                .read(ib, Access::ComputeSampledRead);
            let dst = p.write(dst, Access::ComputeStorageWrite);
            let (pipe, push) = (combine.clone(), push.clone());
            p.record(move |ctx| {
                let bind = [
                    Binding::sampled(0, x),
                    Binding::sampled(1, ib),
                    Binding::storage(2, dst),
                ];
                ctx.dispatch(&pipe, &bind, &push, pipe.groups_for(w, h, 1))
            });
            dst
        };
        let t = step("first", ia, t);
        let o = step("second", t, o);
        export_to_graphics(g, o, &gpu);
    };
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Single).unwrap();
    let executed = executed_once(&mut ex, &frame, &out);

    let d = gpu.device();
    let (pool, cmds) = caller_command_buffers(&gpu, 7);
    let record = |ex: &mut GraphExecutor, cmd: vk::CommandBuffer, submit: bool| {
        let mut g = FrameGraph::new();
        frame(&mut g);
        record_into(&gpu, ex, cmd, g, submit)
    };
    // Four frames in a row: more than the executor's two slots, no waits.
    for &cmd in &cmds[..4] {
        let _ = record(&mut ex, cmd, true);
    }
    let mut g = FrameGraph::new();
    frame(&mut g);
    ex.execute(g).unwrap();
    let _ = record(&mut ex, cmds[4], true);
    ex.wait_idle().unwrap();
    assert_eq!(out.download(Access::TransferSrc).unwrap(), executed);

    // A frame the engine drops: given up, the next frame neither waits
    // forever nor runs into its objects.
    let dropped = record(&mut ex, cmds[5], false);
    ex.abandon(dropped).unwrap();
    let _ = record(&mut ex, cmds[6], true);
    let mut g = FrameGraph::new();
    frame(&mut g);
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    assert_eq!(out.download(Access::TransferSrc).unwrap(), executed);
    drop(ex);
    unsafe { d.destroy_command_pool(pool, None) };
    assert!(log.report().is_clean(), "{}", log.report());
}

/// The embedding example's command line: help to stdout with status 0
/// (it used to call `--help` an unknown option), and a refused value one
/// line with status 2 before the engine starts or `--out` is written.
#[test]
fn the_embedding_example_checks_its_command_line_first() {
    let exe = example_binary("embed");
    let help = std::process::Command::new(&exe)
        .arg("--help")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&help.stdout);
    assert_eq!(help.status.code(), Some(0), "{text}");
    assert!(text.contains("submit") && text.contains("record"), "{text}");
    let out = std::env::temp_dir().join(format!("vkao-embed-refused-{}.png", std::process::id()));
    for (flag, value, needle) in [
        ("--mode", "both", "submit|record"),
        ("--frames", "10001", "1 to 10000"),
        ("--technique", "ssao:ultra", "not a preset of ssao"),
    ] {
        let args = [
            std::ffi::OsStr::new(flag),
            value.as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ];
        assert_refused(&exe, "embed", &args, needle);
        assert!(
            !out.exists(),
            "a refused command line wrote {}",
            out.display()
        );
    }
}
