//! vkao inside an engine it does not own.
//!
//! The "engine" below creates its own instance (with the validation layer
//! and synchronization validation when the layer is installed), device,
//! queue, gpu-allocator allocator, command pool, pipelines and semaphores.
//! Each frame it records its G-buffer pass (depth + view-space normals) in its
//! own command buffer and signals its own semaphore; vkao imports the depth
//! and normals in the layout and queue family the engine left them in, waits
//! on that semaphore, computes AO, leaves it in SHADER_READ_ONLY_OPTIMAL and
//! signals a second engine semaphore, which the engine's lighting pass waits
//! on. vkao destroys none of the engine's objects; the engine tears
//! everything down itself at the end and the layer reports nothing, leaks
//! included.
//!
//! `cargo run --release --example embed -- [--technique gtao:high] [--mode submit|record] [--frames 3] [--out lit.png]`

#[path = "../common/args.rs"]
mod args;
#[path = "../common/cli.rs"]
#[macro_use]
mod cli;
mod engine;

use ash::vk;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use vkao::ao::*;
use vkao::exec::*;
use vkao::graph::*;

use engine::*;

/// How vkao's work reaches the queue.
#[derive(Clone, Copy, PartialEq, Debug, clap::ValueEnum)]
enum Mode {
    /// vkao submits its own command buffers between the engine's two
    /// submissions, joined by the engine's timeline semaphore.
    Submit,
    /// vkao records into the engine's one command buffer, between its
    /// G-buffer and lighting passes; the engine submits it once.
    Record,
}

/// vkao inside an engine it does not own: the engine's own instance,
/// device, queue, allocator, G-buffer and lighting passes, vkao's AO
/// between them, under the validation layer; exits non-zero on any message.
#[derive(clap::Parser, Debug)]
#[command(after_help = args::table())]
struct Args {
    /// The AO between the engine's passes: technique:preset, or a technique
    /// alone for its default preset.
    #[arg(long, value_name = "TECHNIQUE[:PRESET]", default_value = "gtao", value_parser = args::one_preset)]
    technique: Preset,
    /// How vkao's work reaches the queue.
    #[arg(long, value_enum, value_name = "submit|record", default_value_t = Mode::Submit)]
    mode: Mode,
    /// Frames to run, 1 to 10000 (an engine demo, not a benchmark: a few
    /// frames show the hand-over).
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = args::frames)]
    frames: u32,
    /// Save the engine's lit picture of the last frame.
    #[arg(long, value_name = "FILE.png", value_parser = args::png_path)]
    out: Option<std::path::PathBuf>,
}

fn main() -> std::process::ExitCode {
    match args::parse::<Args>("embed") {
        Ok(args) => cli::exit("embed", run(&args)),
        Err(status) => status,
    }
}

fn run(args: &Args) -> Res<()> {
    // The picture's place, by the write rule, before the engine starts.
    if let Some(path) = &args.out {
        vkao::fs::check_output_file(path).map_err(|e| e.to_string())?;
    }
    let e = Engine::new()?;
    let result = frames(&e, args);
    // The engine tears down what it made, vkao's part having gone first.
    unsafe {
        let _ = e.device.device_wait_idle();
        e.device.destroy_command_pool(e.pool, None);
    }
    let allocator = Arc::try_unwrap(e.allocator).map_err(|_| "vkao kept the allocator")?;
    drop(allocator);
    unsafe {
        e.device.destroy_device(None);
        if let Some((d, m)) = &e.debug {
            d.destroy_debug_utils_messenger(*m, None);
        }
        e.instance.destroy_instance(None);
    }
    let _ = e.entry;
    result?;
    let messages = ENGINE_MESSAGES.load(Ordering::SeqCst);
    if messages > 0 {
        return Err(format!("{messages} validation messages (see above)"));
    }
    outln!(
        "validation: {}",
        if e.debug.is_some() {
            "clean (engine messenger, synchronization validation on)"
        } else {
            "layer not installed, not checked"
        }
    )
    .map_err(|e| e.to_string())
}

fn frames(e: &Engine, args: &Args) -> Res<()> {
    let d = &e.device;
    let scene = vkao::scene::builtin("room").map_err(|e| e.to_string())?;
    let mut depth = e.image(
        vk::Format::D32_SFLOAT,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
        vk::ImageAspectFlags::DEPTH,
    )?;
    let mut normals = e.image(
        vk::Format::R16G16B16A16_SFLOAT,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
        vk::ImageAspectFlags::COLOR,
    )?;
    let mut ao = e.image(
        vk::Format::R8_UNORM,
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED,
        vk::ImageAspectFlags::COLOR,
    )?;
    let mut lit = e.image(
        vk::Format::R8G8B8A8_UNORM,
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
        vk::ImageAspectFlags::COLOR,
    )?;
    let as_bytes =
        |v: &[[f32; 3]]| -> Vec<u8> { v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect() };
    let mut positions = e.buffer(
        &as_bytes(&scene.mesh.positions),
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;
    let mut vertex_normals = e.buffer(
        &as_bytes(&scene.mesh.normals),
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;
    let index_bytes: Vec<u8> = scene
        .mesh
        .indices
        .iter()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let mut indices = e.buffer(&index_bytes, vk::BufferUsageFlags::INDEX_BUFFER)?;
    let mut readback = e.buffer(
        &vec![0u8; (W * H * 4) as usize],
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    let gb = gbuffer_pipeline(e)?;
    let light = lighting_pipeline(e, &normals, &ao, &lit)?;

    // The engine's camera: reversed-Z perspective, y down.
    let view = scene.camera.view();
    let mut proj = glam::Mat4::perspective_rh(
        scene.camera.fov_y_degrees.to_radians(),
        W as f32 / H as f32,
        scene.camera.far,
        scene.camera.near,
    );
    proj.y_axis.y = -proj.y_axis.y;
    let camera = Camera::from_projection(proj)
        .and_then(|c| c.with_view(view))
        .map_err(|e| e.to_string())?;
    let push = vkao::shader::interface::gbuffer_vert::Push {
        projection: proj.to_cols_array_2d(),
        view: view.to_cols_array_2d(),
    };

    // The engine's semaphores: G-buffer → vkao → lighting, one timeline.
    let mut timeline_info = vk::SemaphoreTypeCreateInfo::default()
        .semaphore_type(vk::SemaphoreType::TIMELINE)
        .initial_value(0);
    let timeline = unsafe {
        d.create_semaphore(
            &vk::SemaphoreCreateInfo::default().push_next(&mut timeline_info),
            None,
        )
    }
    .map_err(vkerr("vkCreateSemaphore"))?;
    let cmds = unsafe {
        d.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default()
                .command_pool(e.pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(2),
        )
    }
    .map_err(vkerr("vkAllocateCommandBuffers"))?;
    let (gbuffer_cmd, lighting_cmd) = (cmds[0], cmds[1]);

    let result = (|| -> Res<()> {
        let gpu = vkao::Gpu::from_external(vkao::gpu::ExternalDevice {
            entry: e.entry.clone(),
            instance: e.instance.clone(),
            physical_device: e.physical,
            device: e.device.clone(),
            graphics: vkao::gpu::Queue {
                family: e.family,
                index: 0,
                queue: e.queue,
            },
            compute: None,
            allocator: e.allocator.clone(),
            enabled: e.enabled.clone(),
            debug_utils: true,
            queue_lock: Some({
                let lock = e.queue_lock.clone();
                Arc::new(move |queue_call: &mut dyn FnMut()| {
                    // A poisoned lock still serialises: the guard is all
                    // that matters here.
                    let _held = lock.lock().unwrap_or_else(|p| p.into_inner());
                    queue_call();
                })
            }),
        })
        .map_err(|e| e.to_string())?;
        let techniques = Techniques::new(&gpu);
        let settings = args.technique.settings();
        // Recording into one command buffer needs a one-lane plan.
        let lanes = match args.mode {
            Mode::Submit => LaneMode::Auto,
            Mode::Record => LaneMode::Single,
        };
        let mut executor = GraphExecutor::new(&gpu, lanes).map_err(|e| e.to_string())?;
        let wait_value = |frame: u64, step: u64| frame * 3 + step;
        let mut first = true;
        for frame in 0..args.frames as u64 {
            // --- the engine: G-buffer ---
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            unsafe {
                // The previous frame's lighting is done (its timeline value).
                d.wait_semaphores(
                    &vk::SemaphoreWaitInfo::default()
                        .semaphores(&[timeline])
                        .values(&[wait_value(frame, 0)]),
                    u64::MAX,
                )
                .map_err(vkerr("vkWaitSemaphores"))?;
                d.begin_command_buffer(gbuffer_cmd, &begin)
                    .map_err(vkerr("vkBeginCommandBuffer"))?;
            }
            // Last frame's vkao and lighting passes read these; the queue's
            // submission order plus this barrier orders the overwrite.
            let prior = if first {
                vk::PipelineStageFlags2::NONE
            } else {
                vk::PipelineStageFlags2::COMPUTE_SHADER
            };
            barrier(
                d,
                gbuffer_cmd,
                depth.image,
                vk::ImageAspectFlags::DEPTH,
                (prior, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
                        | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                    vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
                    // The layout `Access::DepthAttachmentWrite` names, which the
                    // import below tells vkao: layout tracking across
                    // secondary command buffers (record mode) matches names.
                    vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                ),
            );
            barrier(
                d,
                gbuffer_cmd,
                normals.image,
                vk::ImageAspectFlags::COLOR,
                (prior, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                ),
            );
            let color = [vk::RenderingAttachmentInfo::default()
                .image_view(normals.view)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue::default())];
            let depth_att = vk::RenderingAttachmentInfo::default()
                .image_view(depth.view)
                .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                // Reversed-Z: the far plane is 0.
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 0.0,
                        stencil: 0,
                    },
                });
            let rendering = vk::RenderingInfo::default()
                .render_area(vk::Rect2D {
                    offset: vk::Offset2D::default(),
                    extent: vk::Extent2D {
                        width: W,
                        height: H,
                    },
                })
                .layer_count(1)
                .color_attachments(&color)
                .depth_attachment(&depth_att);
            unsafe {
                d.cmd_begin_rendering(gbuffer_cmd, &rendering);
                d.cmd_bind_pipeline(gbuffer_cmd, vk::PipelineBindPoint::GRAPHICS, gb.pipeline);
                d.cmd_push_constants(
                    gbuffer_cmd,
                    gb.layout,
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    push.as_bytes(),
                );
                d.cmd_bind_vertex_buffers(
                    gbuffer_cmd,
                    0,
                    &[positions.buffer, vertex_normals.buffer],
                    &[0, 0],
                );
                d.cmd_bind_index_buffer(gbuffer_cmd, indices.buffer, 0, vk::IndexType::UINT32);
                d.cmd_draw_indexed(gbuffer_cmd, scene.mesh.indices.len() as u32, 1, 0, 0, 0);
                d.cmd_end_rendering(gbuffer_cmd);
            }
            if args.mode == Mode::Submit {
                unsafe { d.end_command_buffer(gbuffer_cmd) }
                    .map_err(vkerr("vkEndCommandBuffer"))?;
                submit(e, gbuffer_cmd, timeline, None, wait_value(frame, 1), &[])?;
            }

            // --- vkao: AO between the engine's passes ---
            let mut g = FrameGraph::new();
            let inputs = AoInputs {
                // As the engine left them: attachments, on its queue family.
                depth: g.import_image(
                    "engine depth",
                    depth.for_vkao(Access::DepthAttachmentWrite, e.family),
                ),
                normals: Some(NormalInput {
                    image: g.import_image(
                        "engine normals",
                        normals.for_vkao(Access::ColorAttachmentWrite, e.family),
                    ),
                    space: NormalSpace::View,
                }),
                camera,
                output: g.import_image("engine ao", ao.for_vkao(Access::Nothing, e.family)),
                frame: frame as u32,
                queue: QueueClass::AsyncCompute,
            };
            let o = techniques
                .add(&mut g, &inputs, &settings)
                .map_err(|e| e.to_string())?;
            let sampled = ExportState {
                access: Access::ComputeSampledRead,
                queue_family: Some(e.family),
            };
            // Everything back as the lighting pass reads it.
            g.export_image(o, sampled);
            if let Some(n) = inputs.normals {
                g.export_image(n.image, sampled);
            }
            g.export_image(inputs.depth, sampled);
            let recorded = match args.mode {
                Mode::Submit => {
                    executor
                        .execute_with(
                            g,
                            &[ExternalWait {
                                semaphore: timeline,
                                value: wait_value(frame, 1),
                                stage: vk::PipelineStageFlags2::ALL_COMMANDS,
                            }],
                            &[ExternalSignal {
                                semaphore: timeline,
                                value: wait_value(frame, 2),
                                stage: vk::PipelineStageFlags2::ALL_COMMANDS,
                            }],
                        )
                        .map_err(|e| e.to_string())?;
                    None
                }
                Mode::Record => Some(executor.record(g, gbuffer_cmd).map_err(|e| e.to_string())?),
            };

            // --- the engine: lighting, reading vkao's AO ---
            let lighting_cmd = match args.mode {
                Mode::Submit => {
                    unsafe { d.begin_command_buffer(lighting_cmd, &begin) }
                        .map_err(vkerr("vkBeginCommandBuffer"))?;
                    lighting_cmd
                }
                // The same command buffer: G-buffer, vkao, lighting.
                Mode::Record => gbuffer_cmd,
            };
            let last = frame + 1 == args.frames as u64;
            barrier(
                d,
                lighting_cmd,
                lit.image,
                vk::ImageAspectFlags::COLOR,
                (prior, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags2::COMPUTE_SHADER,
                    vk::AccessFlags2::SHADER_STORAGE_WRITE,
                    vk::ImageLayout::GENERAL,
                ),
            );
            let to_light = view
                .transform_vector3(glam::Vec3::new(0.4, 1.0, 0.3))
                .normalize();
            let params = vkao::shader::interface::engine_lighting::Push {
                to_light: to_light.to_array(),
                split_column: 0.0,
                albedo: [0.9, 0.85, 0.8],
                ambient: 0.7,
                sky: [0.55, 0.65, 0.8],
            };
            unsafe {
                d.cmd_bind_pipeline(lighting_cmd, vk::PipelineBindPoint::COMPUTE, light.pipeline);
                d.cmd_bind_descriptor_sets(
                    lighting_cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    light.layout,
                    0,
                    &[light.set],
                    &[],
                );
                d.cmd_push_constants(
                    lighting_cmd,
                    light.layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    params.as_bytes(),
                );
                d.cmd_dispatch(lighting_cmd, W.div_ceil(8), H.div_ceil(8), 1);
            }
            // The last frame's picture goes to the host.
            if last {
                barrier(
                    d,
                    lighting_cmd,
                    lit.image,
                    vk::ImageAspectFlags::COLOR,
                    (
                        vk::PipelineStageFlags2::COMPUTE_SHADER,
                        vk::AccessFlags2::SHADER_STORAGE_WRITE,
                        vk::ImageLayout::GENERAL,
                    ),
                    (
                        vk::PipelineStageFlags2::COPY,
                        vk::AccessFlags2::TRANSFER_READ,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    ),
                );
                let region = vk::BufferImageCopy {
                    image_subresource: vk::ImageSubresourceLayers {
                        aspect_mask: vk::ImageAspectFlags::COLOR,
                        mip_level: 0,
                        base_array_layer: 0,
                        layer_count: 1,
                    },
                    image_extent: vk::Extent3D {
                        width: W,
                        height: H,
                        depth: 1,
                    },
                    ..Default::default()
                };
                unsafe {
                    d.cmd_copy_image_to_buffer(
                        lighting_cmd,
                        lit.image,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                        readback.buffer,
                        &[region],
                    );
                }
            }
            unsafe {
                d.end_command_buffer(lighting_cmd)
                    .map_err(vkerr("vkEndCommandBuffer"))?;
            }
            match recorded {
                None => submit(
                    e,
                    lighting_cmd,
                    timeline,
                    Some(wait_value(frame, 2)),
                    wait_value(frame + 1, 0),
                    &[],
                )?,
                // One submission for the whole frame; it also signals the
                // value vkao waits on before reusing the frame's objects.
                Some(r) => submit(
                    e,
                    lighting_cmd,
                    timeline,
                    None,
                    wait_value(frame + 1, 0),
                    &[r.signal_info()],
                )?,
            }
            first = false;
        }
        unsafe {
            d.wait_semaphores(
                &vk::SemaphoreWaitInfo::default()
                    .semaphores(&[timeline])
                    .values(&[wait_value(args.frames as u64, 0)]),
                u64::MAX,
            )
            .map_err(vkerr("vkWaitSemaphores"))?;
        }
        executor.wait_idle().map_err(|e| e.to_string())?;
        let stats = executor.latest_stats().cloned();
        drop(executor);
        drop(techniques);
        let log = gpu.validation_log();
        drop(gpu);
        let rgba = readback
            .memory
            .as_ref()
            .and_then(|m| m.mapped_slice())
            .ok_or("readback buffer is not host-visible")?
            .to_vec();
        let mean = rgba.chunks_exact(4).map(|p| p[0] as f64).sum::<f64>() / (W * H) as f64;
        outln!(
            "engine frame ({}): G-buffer (engine) → {} (vkao, {} passes) → lighting (engine); {} frames; mean lit red {:.1}/255; vkao saw {} messages",
            match args.mode {
                Mode::Submit => "vkao submits between the engine's submissions",
                Mode::Record => "one engine command buffer, one submission",
            },
            args.technique,
            stats.map(|s| s.passes.len()).unwrap_or(0),
            args.frames,
            mean,
            log.report().messages.len()
        )
        .map_err(|e| e.to_string())?;
        if let Some(path) = &args.out {
            let picture = image::RgbaImage::from_raw(W, H, rgba).ok_or("readback size")?;
            cli::save_image(path, picture).map_err(|e| e.to_string())?;
            outln!("wrote {}", path.display()).map_err(|e| e.to_string())?;
        }
        Ok(())
    })();

    unsafe {
        let _ = d.device_wait_idle();
        d.destroy_semaphore(timeline, None);
        d.free_command_buffers(e.pool, &cmds);
        d.destroy_pipeline(gb.pipeline, None);
        d.destroy_pipeline_layout(gb.layout, None);
        d.destroy_pipeline(light.pipeline, None);
        d.destroy_pipeline_layout(light.layout, None);
        d.destroy_descriptor_pool(light.pool, None);
        d.destroy_descriptor_set_layout(light.set_layout, None);
        d.destroy_sampler(light.sampler, None);
    }
    for img in [&mut depth, &mut normals, &mut ao, &mut lit] {
        e.destroy_image(img);
    }
    for b in [
        &mut positions,
        &mut vertex_normals,
        &mut indices,
        &mut readback,
    ] {
        e.destroy_buffer(b);
    }
    result
}

/// Submits an engine command buffer under the engine's queue lock: waits
/// on the timeline at `wait` (if any), signals `signal` and `also`.
fn submit(
    e: &Engine,
    cmd: vk::CommandBuffer,
    timeline: vk::Semaphore,
    wait: Option<u64>,
    signal: u64,
    also: &[vk::SemaphoreSubmitInfo<'_>],
) -> Res<()> {
    let cmd_info = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
    let waits: Vec<vk::SemaphoreSubmitInfo> = wait
        .map(|v| {
            vk::SemaphoreSubmitInfo::default()
                .semaphore(timeline)
                .value(v)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
        })
        .into_iter()
        .collect();
    let mut signals = vec![vk::SemaphoreSubmitInfo::default()
        .semaphore(timeline)
        .value(signal)
        .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
    signals.extend_from_slice(also);
    let info = [vk::SubmitInfo2::default()
        .command_buffer_infos(&cmd_info)
        .wait_semaphore_infos(&waits)
        .signal_semaphore_infos(&signals)];
    let _held = e.queue_lock.lock().unwrap_or_else(|p| p.into_inner());
    unsafe { e.device.queue_submit2(e.queue, &info, vk::Fence::null()) }
        .map_err(vkerr("vkQueueSubmit2"))
}
