//! A window to watch the AO move: `cargo run --release --example viewer`.
//!
//! Renders a scene's G-buffer, one AO technique and a lighting pass into a
//! window (winit + ash-window, a swapchain, present), all as one vkao frame
//! graph per frame: the swapchain image is imported after the acquire and
//! exported for present, the acquire and render-done semaphores are the
//! frame's external wait and signal.
//!
//! Mouse: drag to orbit, wheel to zoom. Keys: T technique, P preset,
//! B blur / denoise passes, M view (AO, composite, split), L lane mode,
//! Esc quit. The title shows the per-pass GPU times. With the `shaderc`
//! feature, edits to glsl/ are recompiled and swapped in between frames; a
//! compile error keeps the old pipeline and goes to the title and stderr.
//!
//! `--frames N --screenshot FILE.png` renders N frames, saves the last one
//! and exits (CI runs it under Xvfb); `--resize-at K:WxH` asks the window
//! for a new size at frame K; `--keys tpml` presses one key per frame.

#[path = "../common/args.rs"]
mod args;
#[path = "../common/cli.rs"]
#[macro_use]
mod cli;
#[path = "../common/setup.rs"]
#[allow(dead_code)] // shared with examples that read the depth back
mod setup;

mod knob;
use knob::SmoothingKnob;

use ash::vk;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use std::sync::Arc;
use vkao::ao::*;
use vkao::exec::*;
use vkao::exec::{PipelineSet, SpecConstants};
use vkao::gpu::Image;
use vkao::graph::*;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

type Res<T> = Result<T, String>;

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// A window showing a scene's G-buffer, one AO technique and a lighting
/// pass, one vkao frame graph per frame. Mouse: drag to orbit, wheel to
/// zoom. Keys: T technique, P preset, B blur / denoise passes, M view (AO,
/// composite, split), L lane mode, Esc quit.
#[derive(clap::Parser, Debug)]
#[command(after_help = args::table())]
struct Args {
    /// A built-in scene (room, spheres) or the path of an OBJ file.
    #[arg(long, value_name = "NAME|PATH.obj", default_value = "room")]
    scene: String,
    /// The window's size.
    #[arg(long, value_name = "WxH", default_value = "960x540", value_parser = args::size)]
    size: args::Size,
    /// The technique to start with, at the viewer's starting preset for it,
    /// or technique:preset to start at that preset.
    #[arg(long, value_name = "TECHNIQUE[:PRESET]", default_value = "gtao", value_parser = start)]
    technique: Start,
    /// Render N frames (1 to 1000000), save the last with --screenshot and
    /// exit.
    #[arg(long, value_name = "N", value_parser = frame_count)]
    frames: Option<u64>,
    /// Where --frames saves the last frame.
    #[arg(long, value_name = "FILE.png", value_parser = args::png_path)]
    screenshot: Option<std::path::PathBuf>,
    /// Ask the window for a new size at frame FRAME (0 to 1000000).
    #[arg(long, value_name = "FRAME:WxH", value_parser = resize_at)]
    resize_at: Option<(u64, args::Size)>,
    /// Keys pressed by script, one per frame (tests drive the switches so).
    #[arg(
        long,
        value_name = "tpbml...",
        default_value = "",
        hide_default_value = true
    )]
    keys: String,
}

/// About nine hours at 30 frames per second: any scripted run fits.
const MAX_FRAMES: u32 = 1_000_000;

/// `--technique`: the technique to start with and, where named, its preset.
#[derive(Debug, Clone, Copy)]
struct Start {
    technique: Technique,
    preset: Option<Preset>,
}

fn start(value: &str) -> Result<Start, String> {
    if value.contains(':') {
        let preset = args::one_preset(value)?;
        Ok(Start {
            technique: preset.technique(),
            preset: Some(preset),
        })
    } else {
        let technique = value.parse().map_err(|e: vkao::Error| e.to_string())?;
        Ok(Start {
            technique,
            preset: None,
        })
    }
}

/// `--frames`, 1 to [`MAX_FRAMES`].
fn frame_count(value: &str) -> Result<u64, String> {
    args::whole_in(value, 1..=MAX_FRAMES).map(u64::from)
}

/// `--resize-at FRAME:WxH`, FRAME from 0 to [`MAX_FRAMES`].
fn resize_at(value: &str) -> Result<(u64, args::Size), String> {
    let (k, s) = value
        .split_once(':')
        .ok_or("expected FRAME:WxH, e.g. 9:256x160")?;
    let k = args::whole_in(k, 0..=MAX_FRAMES).map_err(|e| format!("FRAME {e}"))?;
    Ok((k.into(), args::size(s)?))
}

const VIEWS: [&str; 3] = ["composite", "ao", "split"];
const LANES: [LaneMode; 3] = [LaneMode::Auto, LaneMode::Single, LaneMode::Split];

/// What the keys choose: per technique (in the library's table order) the
/// preset and the settings it became after the blur key.
struct Choice {
    technique: usize,
    preset: [usize; 4],
    settings: [AoSettings; 4],
    view: usize,
    lanes: usize,
}

impl Choice {
    /// Each technique's starting preset and smoothing step.
    fn new(technique: usize, preset: [usize; 4], blur: [usize; 4]) -> Self {
        let settings = std::array::from_fn(|t| {
            let mut s = Self::presets(t)[preset[t]].settings();
            s.set_blur_step(blur[t]);
            s
        });
        Self {
            technique,
            preset,
            settings,
            view: 0,
            lanes: 0,
        }
    }
    fn presets(t: usize) -> Vec<Preset> {
        Technique::ALL[t].presets().collect()
    }
    fn next_preset(&mut self) {
        let t = self.technique;
        let presets = Self::presets(t);
        self.preset[t] = (self.preset[t] + 1) % presets.len();
        let step = self.settings[t].blur_step();
        self.settings[t] = presets[self.preset[t]].settings();
        self.settings[t].set_blur_step(step);
    }
    fn next_blur(&mut self) {
        let s = &mut self.settings[self.technique];
        s.set_blur_step(s.blur_step() + 1);
    }
}

/// The viewer's own images, sized to the window.
struct Targets {
    depth: Image,
    normals: Image,
    ao: Image,
    display: Image,
}

impl Targets {
    fn new(gpu: &vkao::Gpu, (w, h): (u32, u32)) -> vkao::Result<Self> {
        let sampled = vk::ImageUsageFlags::SAMPLED;
        Ok(Targets {
            depth: Image::new(
                gpu,
                "viewer depth",
                ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT),
                sampled | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            )?,
            normals: Image::new(
                gpu,
                "viewer normals",
                ImageDesc::new_2d(w, h, vk::Format::R16G16B16A16_SFLOAT),
                sampled | vk::ImageUsageFlags::COLOR_ATTACHMENT,
            )?,
            ao: Image::new(
                gpu,
                "viewer ao",
                ImageDesc::new_2d(w, h, vk::Format::R8_UNORM),
                sampled | vk::ImageUsageFlags::STORAGE,
            )?,
            display: Image::new(
                gpu,
                "viewer display",
                ImageDesc::new_2d(w, h, vk::Format::R8G8B8A8_UNORM),
                vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
            )?,
        })
    }
}

struct Swapchain {
    handle: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    format: vk::Format,
    extent: (u32, u32),
    /// Signalled by the frame that draws into image i, waited on by its present.
    render_done: Vec<vk::Semaphore>,
}

/// Orbit camera around the scene's target.
struct Orbit {
    target: glam::Vec3,
    yaw: f32,
    pitch: f32,
    distance: f32,
}

struct Viewer {
    window: Arc<Window>,
    args: Args,
    gpu: vkao::Gpu,
    surface_fn: ash::khr::surface::Instance,
    swapchain_fn: ash::khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    swapchain: Option<Swapchain>,
    /// Three, so an acquire never reuses a semaphore a frame in flight still
    /// waits on (the executor keeps two frames in flight).
    acquire: [vk::Semaphore; 3],
    executor: Option<GraphExecutor>,
    scene: vkao::scene::Scene,
    gbuffer: vkao::scene::gbuffer::GBufferPass,
    buffers: vkao::scene::gbuffer::SceneBuffers,
    techniques: Techniques,
    lighting: PipelineSet,
    targets: Option<Targets>,
    choice: Choice,
    orbit: Orbit,
    drag: Option<(f64, f64)>,
    cursor: (f64, f64),
    frame: u64,
    resize_pending: bool,
    scripted_up_to: Option<u64>,
    status: String,
    #[cfg(feature = "shaderc")]
    reload: Option<vkao::shader::HotReload>,
}

impl Viewer {
    fn new(window: Arc<Window>, args: Args) -> Res<Self> {
        let display = window.display_handle().map_err(err)?.as_raw();
        let instance_extensions = ash_window::enumerate_required_extensions(display)
            .map_err(err)?
            .iter()
            .map(|&p| unsafe { std::ffi::CStr::from_ptr(p) }.to_owned())
            .collect();
        let gpu = vkao::Gpu::new(&vkao::GpuConfig {
            instance_extensions,
            device_extensions: vec![ash::khr::swapchain::NAME.to_owned()],
            ..Default::default()
        })
        .map_err(err)?;
        let surface = unsafe {
            ash_window::create_surface(
                gpu.entry(),
                gpu.instance(),
                display,
                window.window_handle().map_err(err)?.as_raw(),
                None,
            )
        }
        .map_err(err)?;
        let surface_fn = ash::khr::surface::Instance::new(gpu.entry(), gpu.instance());
        let family = gpu.graphics_queue().family;
        let presentable = unsafe {
            surface_fn.get_physical_device_surface_support(gpu.physical_device(), family, surface)
        }
        .map_err(err)?;
        if !presentable {
            return Err(format!(
                "{}'s graphics queue family cannot present to this window",
                gpu.info().name
            ));
        }
        let swapchain_fn = ash::khr::swapchain::Device::new(gpu.instance(), gpu.device());
        let mut acquire = [vk::Semaphore::null(); 3];
        for (i, s) in acquire.iter_mut().enumerate() {
            *s = unsafe {
                gpu.device()
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .map_err(err)?;
            gpu.set_name(*s, &format!("viewer acquire {i}"));
        }
        let scene = vkao::scene::load(&args.scene, Default::default()).map_err(err)?;
        let gbuffer = vkao::scene::gbuffer::GBufferPass::new(&gpu).map_err(err)?;
        let buffers = gbuffer.upload(&scene.mesh).map_err(err)?;
        let offset = scene.camera.eye - scene.camera.target;
        let orbit = Orbit {
            target: scene.camera.target,
            yaw: offset.x.atan2(offset.z),
            pitch: (offset.y / offset.length()).asin(),
            distance: offset.length(),
        };
        let technique = Technique::ALL
            .iter()
            .position(|&t| t == args.technique.technique)
            .ok_or("the technique is not in the library's table")?;
        // The preset each technique starts at, unless --technique named one.
        let mut preset = [1, 0, 2, 3];
        if let Some(p) = args.technique.preset {
            preset[technique] = Choice::presets(technique)
                .iter()
                .position(|&q| q == p)
                .ok_or("the preset is not in the library's table")?;
        }
        Ok(Viewer {
            techniques: Techniques::new(&gpu),
            lighting: PipelineSet::new(&gpu),
            executor: Some(GraphExecutor::new(&gpu, LaneMode::Auto).map_err(err)?),
            #[cfg(feature = "shaderc")]
            reload: vkao::shader::HotReload::new(vkao::shader::compile::crate_dirs().0).ok(),
            window,
            args,
            gpu,
            surface_fn,
            swapchain_fn,
            surface,
            swapchain: None,
            acquire,
            scene,
            gbuffer,
            buffers,
            targets: None,
            choice: Choice::new(technique, preset, [1, 0, 0, 2]),
            orbit,
            drag: None,
            cursor: (0.0, 0.0),
            frame: 0,
            resize_pending: true,
            scripted_up_to: None,
            status: String::new(),
        })
    }

    /// (Re)creates the swapchain and the images sized to it. Waits for the
    /// frames in flight first, so nothing still uses what is replaced.
    fn recreate(&mut self) -> Res<bool> {
        if let Some(ex) = self.executor.as_mut() {
            ex.wait_idle().map_err(err)?;
        }
        // Presents may still wait on the render-done semaphores replaced below.
        self.gpu.wait_idle().map_err(err)?;
        let size = self.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return Ok(false); // minimised
        }
        let pd = self.gpu.physical_device();
        let caps = unsafe {
            self.surface_fn
                .get_physical_device_surface_capabilities(pd, self.surface)
        }
        .map_err(err)?;
        let formats = unsafe {
            self.surface_fn
                .get_physical_device_surface_formats(pd, self.surface)
        }
        .map_err(err)?;
        let format = formats
            .iter()
            .find(|f| f.format == vk::Format::B8G8R8A8_UNORM)
            .or(formats.first())
            .copied()
            .ok_or("the surface offers no format")?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: size
                    .width
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: size
                    .height
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if !caps
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::TRANSFER_DST)
        {
            return Err("the surface's images cannot be blit targets".into());
        }
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let old = self.swapchain.take();
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::TRANSFER_DST)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .old_swapchain(old.as_ref().map(|s| s.handle).unwrap_or_default());
        let handle = unsafe { self.swapchain_fn.create_swapchain(&info, None) }.map_err(err)?;
        if let Some(old) = old {
            self.destroy_swapchain(old);
        }
        let images = unsafe { self.swapchain_fn.get_swapchain_images(handle) }.map_err(err)?;
        let mut render_done = Vec::new();
        for i in 0..images.len() {
            let s = unsafe {
                self.gpu
                    .device()
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .map_err(err)?;
            self.gpu.set_name(s, &format!("viewer render done {i}"));
            render_done.push(s);
        }
        let extent = (extent.width, extent.height);
        self.swapchain = Some(Swapchain {
            handle,
            images,
            format: format.format,
            extent,
            render_done,
        });
        // The graph's transients follow the new size on their own; the
        // viewer's own images are replaced here.
        self.targets = Some(Targets::new(&self.gpu, extent).map_err(err)?);
        if self.frame > 0 {
            outln!("resized to {}x{}", extent.0, extent.1).map_err(err)?;
        }
        Ok(true)
    }

    fn destroy_swapchain(&self, s: Swapchain) {
        unsafe {
            for sem in s.render_done {
                self.gpu.device().destroy_semaphore(sem, None);
            }
            self.swapchain_fn.destroy_swapchain(s.handle, None);
        }
    }

    fn camera(&self, (w, h): (u32, u32)) -> Res<Camera> {
        let o = &self.orbit;
        let eye = o.target
            + o.distance
                * glam::Vec3::new(
                    o.pitch.cos() * o.yaw.sin(),
                    o.pitch.sin(),
                    o.pitch.cos() * o.yaw.cos(),
                );
        setup::engine_camera(&self.scene, Some(eye), Some(o.target), None, w, h)
            .map(|(c, ..)| c)
            .map_err(err)
    }

    fn add_technique(
        &self,
        g: &mut FrameGraph<'_>,
        inputs: &AoInputs,
    ) -> vkao::Result<ImageHandle> {
        let c = &self.choice;
        self.techniques.add(g, inputs, &c.settings[c.technique])
    }

    /// Draws one frame; returns true when the run is over (--frames).
    fn draw(&mut self) -> Res<bool> {
        #[cfg(feature = "shaderc")]
        self.hot_reload()?;
        // Scripted input, once per frame number (a frame that has to retry
        // after an out-of-date swapchain does not press its key twice).
        if self.scripted_up_to != Some(self.frame) {
            self.scripted_up_to = Some(self.frame);
            if let Some(c) = self.args.keys.chars().nth(self.frame as usize) {
                self.key(&Key::Character(c.to_string().into()));
            }
            if let Some((k, size)) = self.args.resize_at {
                if self.frame == k {
                    let (w, h) = size.pair();
                    let _ = self.window.request_inner_size(PhysicalSize::new(w, h));
                }
            }
        }
        if self.resize_pending || self.swapchain.is_none() {
            if !self.recreate()? {
                return Ok(false);
            }
            self.resize_pending = false;
        }
        let sem = self.acquire[(self.frame % 3) as usize];
        let sc = self.swapchain.as_ref().ok_or("no swapchain")?;
        let index = match unsafe {
            self.swapchain_fn
                .acquire_next_image(sc.handle, u64::MAX, sem, vk::Fence::null())
        } {
            Ok((i, _suboptimal)) => i,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.resize_pending = true;
                return Ok(false);
            }
            Err(e) => return Err(format!("vkAcquireNextImageKHR: {e}")),
        };
        let (w, h) = sc.extent;
        let camera = self.camera((w, h))?;
        let targets = self.targets.as_ref().ok_or("no targets")?;
        let family = self.gpu.graphics_queue().family;
        let mut g = FrameGraph::new();
        let d = g.import("depth", &targets.depth, Access::Nothing);
        let n = g.import("normals", &targets.normals, Access::Nothing);
        let (d, n) = self
            .gbuffer
            .add(&mut g, &self.buffers, &camera, d, n, NormalSpace::View)
            .map_err(err)?;
        let inputs = AoInputs {
            depth: d,
            normals: Some(NormalInput::view(n)),
            camera,
            output: g.import("ao", &targets.ao, Access::Nothing),
            frame: self.frame as u32,
            queue: QueueClass::AsyncCompute,
        };
        let ao = self.add_technique(&mut g, &inputs).map_err(err)?;

        // Lighting into the display image.
        let lighting = self
            .lighting
            .get(vkao::shader::Module::EngineLighting, &SpecConstants::new())
            .map_err(err)?;
        let split = match VIEWS[self.choice.view] {
            "ao" => w as f32,
            "split" => (w / 2) as f32,
            _ => 0.0,
        };
        let to_light = camera
            .view()
            .transform_vector3(glam::Vec3::new(0.4, 1.0, 0.3))
            .normalize();
        let push = vkao::shader::interface::engine_lighting::Push {
            to_light: to_light.to_array(),
            split_column: split,
            albedo: [0.9, 0.85, 0.8],
            ambient: 0.7,
            sky: [0.55, 0.65, 0.8],
        };
        let display = g.import("display", &targets.display, Access::Nothing);
        let mut p = g.add_pass("viewer lighting", QueueClass::Graphics);
        p.read(n, Access::ComputeSampledRead)
            .read(ao, Access::ComputeSampledRead);
        let display = p.write(display, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &lighting,
                &[
                    Binding::sampled(0, n),
                    Binding::sampled(1, ao),
                    Binding::storage(2, display),
                ],
                push.as_bytes(),
                lighting.groups_for(w, h, 1),
            )
        });

        // Blit to the swapchain image, then present.
        let target = g.import_image(
            "swapchain image",
            ImportedImage {
                image: sc.images[index as usize],
                desc: ImageDesc::new_2d(w, h, sc.format),
                usage: vk::ImageUsageFlags::TRANSFER_DST,
                current: Access::Nothing,
                queue_family: family,
            },
        );
        let mut p = g.add_pass("viewer blit to swapchain", QueueClass::Graphics);
        p.read(display, Access::TransferSrc);
        let target = p.write(target, Access::TransferDst);
        p.record(move |ctx| {
            let (s, t) = (ctx.image(display)?, ctx.image(target)?);
            let layers = vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            };
            let corner = vk::Offset3D {
                x: w as i32,
                y: h as i32,
                z: 1,
            };
            let region = vk::ImageBlit {
                src_subresource: layers,
                src_offsets: [vk::Offset3D::default(), corner],
                dst_subresource: layers,
                dst_offsets: [vk::Offset3D::default(), corner],
            };
            unsafe {
                ctx.device().cmd_blit_image(
                    ctx.command_buffer(),
                    s,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    t,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &[region],
                    vk::Filter::NEAREST,
                )
            };
            Ok(())
        });
        g.export_image(
            target,
            ExportState {
                access: Access::Present,
                queue_family: Some(family),
            },
        );
        g.export_image(
            display,
            ExportState {
                access: Access::TransferSrc,
                queue_family: Some(family),
            },
        );
        let render_done = sc.render_done[index as usize];
        let ex = self.executor.as_mut().ok_or("no executor")?;
        ex.execute_with(
            g,
            &[ExternalWait {
                semaphore: sem,
                value: 0,
                stage: vk::PipelineStageFlags2::ALL_COMMANDS,
            }],
            &[ExternalSignal {
                semaphore: render_done,
                value: 0,
                stage: vk::PipelineStageFlags2::ALL_COMMANDS,
            }],
        )
        .map_err(err)?;
        let waits = [render_done];
        let swapchains = [sc.handle];
        let indices = [index];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        let presented = {
            let _queues = self.gpu.lock_queues().map_err(err)?;
            unsafe {
                self.swapchain_fn
                    .queue_present(self.gpu.graphics_queue().queue, &present)
            }
        };
        match presented {
            Ok(false) => {}
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.resize_pending = true,
            Err(e) => return Err(format!("vkQueuePresentKHR: {e}")),
        }
        self.frame += 1;
        if self.frame % 4 == 0 || self.frame == 1 {
            self.update_title();
        }
        if self.args.frames.is_some_and(|n| self.frame >= n) {
            self.finish()?;
            return Ok(true);
        }
        Ok(false)
    }

    fn update_title(&self) {
        self.window.set_title(&self.title());
    }

    fn title(&self) -> String {
        let c = &self.choice;
        let t = c.technique;
        let times = self
            .executor
            .as_ref()
            .and_then(|e| e.latest_stats())
            .map(|s| {
                let passes: Vec<String> = s
                    .passes
                    .iter()
                    .filter(|p| !p.name.starts_with("viewer") && !p.name.starts_with("gbuffer"))
                    .filter_map(|p| p.gpu_ms.map(|ms| format!("{} {ms:.1}", p.name)))
                    .collect();
                format!("{} | total {:.1} ms", passes.join(", "), s.total_gpu_ms())
            })
            .unwrap_or_default();
        format!(
            "vkao viewer — {} {} ({}) · {} · lanes {:?} · {}{}",
            Technique::ALL[t],
            Choice::presets(t)[c.preset[t]].name(),
            c.settings[t].blur_description(),
            VIEWS[c.view],
            LANES[c.lanes],
            times,
            if self.status.is_empty() {
                String::new()
            } else {
                format!(" · {}", self.status)
            }
        )
    }

    #[cfg(feature = "shaderc")]
    fn hot_reload(&mut self) -> Res<()> {
        if self.frame % 15 != 0 {
            return Ok(());
        }
        let Some(r) = self.reload.as_mut() else {
            return Ok(());
        };
        match r.poll(self.gpu.shaders()) {
            Ok(events) => {
                for e in events {
                    match e.result {
                        Ok(()) => {
                            outln!("reloaded {}", e.module).map_err(err)?;
                            self.status.clear();
                        }
                        Err(msg) => {
                            cli::complain("viewer", msg);
                            self.status =
                                format!("{} failed to compile, kept the old one", e.module);
                        }
                    }
                }
            }
            Err(e) => cli::complain("viewer", format_args!("hot reload: {e}")),
        }
        Ok(())
    }

    /// Waits for the GPU and saves the last frame, if asked to.
    fn finish(&mut self) -> Res<()> {
        let ex = self.executor.as_mut().ok_or("no executor")?;
        ex.wait_idle().map_err(err)?;
        outln!("title: {}", self.title()).map_err(err)?;
        if let (Some(path), Some(t)) = (&self.args.screenshot, &self.targets) {
            let d = t.display.desc();
            let rgba = t.display.download(Access::TransferSrc).map_err(err)?;
            let shot = image::RgbaImage::from_raw(d.extent.width, d.extent.height, rgba)
                .ok_or("screenshot size")?;
            cli::save_image(path, shot).map_err(err)?;
            outln!(
                "saved frame {} ({}x{}) to {}",
                self.frame,
                d.extent.width,
                d.extent.height,
                path.display()
            )
            .map_err(err)?;
        }
        Ok(())
    }

    fn key(&mut self, key: &Key) -> bool {
        let c = &mut self.choice;
        let t = c.technique;
        match key {
            Key::Named(NamedKey::Escape) => return true,
            Key::Character(s) => match s.to_lowercase().as_str() {
                "t" => c.technique = (t + 1) % Technique::ALL.len(),
                "p" => c.next_preset(),
                "b" => c.next_blur(),
                "m" => c.view = (c.view + 1) % VIEWS.len(),
                "l" => {
                    c.lanes = (c.lanes + 1) % LANES.len();
                    if let Some(ex) = self.executor.as_mut() {
                        let _ = ex.wait_idle();
                        ex.set_mode(LANES[self.choice.lanes]);
                    }
                }
                _ => return false,
            },
            _ => return false,
        }
        self.update_title();
        false
    }

    fn teardown(mut self) -> vkao::gpu::ValidationLog {
        if let Some(mut ex) = self.executor.take() {
            let _ = ex.wait_idle();
        }
        let _ = self.gpu.wait_idle();
        if let Some(s) = self.swapchain.take() {
            self.destroy_swapchain(s);
        }
        unsafe {
            for s in self.acquire {
                self.gpu.device().destroy_semaphore(s, None);
            }
            self.surface_fn.destroy_surface(self.surface, None);
        }
        let log = self.gpu.validation_log();
        drop(self);
        log
    }
}

struct App {
    args: Option<Args>,
    viewer: Option<Viewer>,
    error: Option<String>,
    log: Option<vkao::gpu::ValidationLog>,
    validation: bool,
}

impl App {
    fn stop(&mut self, el: &ActiveEventLoop, error: Option<String>) {
        if error.is_some() {
            self.error = error;
        }
        if let Some(v) = self.viewer.take() {
            self.validation = v.gpu.validation_enabled();
            self.log = Some(v.teardown());
        }
        el.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        let Some(args) = self.args.take() else {
            return;
        };
        let attrs = Window::default_attributes()
            .with_title("vkao viewer")
            .with_inner_size(PhysicalSize::new(args.size.width, args.size.height));
        let made = el
            .create_window(attrs)
            .map_err(err)
            .and_then(|w| Viewer::new(Arc::new(w), args));
        match made {
            Ok(v) => {
                v.window.request_redraw();
                self.viewer = Some(v);
            }
            Err(e) => self.stop(el, Some(e)),
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(v) = self.viewer.as_mut() else {
            return;
        };
        match event {
            WindowEvent::CloseRequested => self.stop(el, None),
            WindowEvent::Resized(_) => v.resize_pending = true,
            WindowEvent::RedrawRequested => match v.draw() {
                Ok(true) => self.stop(el, None),
                Ok(false) => v.window.request_redraw(),
                Err(e) => self.stop(el, Some(e)),
            },
            WindowEvent::KeyboardInput { event, .. }
                if event.state == ElementState::Pressed && v.key(&event.logical_key) =>
            {
                self.stop(el, None)
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                v.drag = (state == ElementState::Pressed).then_some(v.cursor);
            }
            WindowEvent::CursorMoved { position, .. } => {
                v.cursor = (position.x, position.y);
                if let Some((x, y)) = v.drag {
                    v.orbit.yaw -= ((position.x - x) * 0.01) as f32;
                    v.orbit.pitch =
                        (v.orbit.pitch + ((position.y - y) * 0.01) as f32).clamp(-1.4, 1.4);
                    v.drag = Some((position.x, position.y));
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                v.orbit.distance = (v.orbit.distance * 0.9f32.powf(lines)).max(0.05);
            }
            _ => {}
        }
    }
}

fn main() -> std::process::ExitCode {
    let args = match args::parse::<Args>("viewer") {
        Ok(a) => a,
        Err(status) => return status,
    };
    if args.screenshot.is_some() && args.frames.is_none() {
        return args::usage_error("viewer", "--screenshot needs --frames N");
    }
    // The screenshot's place, by the write rule, before the first frame.
    if let Some(Err(e)) = args.screenshot.as_deref().map(vkao::fs::check_output_file) {
        return cli::exit("viewer", Err(e));
    }
    let mut app = App {
        args: Some(args),
        viewer: None,
        error: None,
        log: None,
        validation: false,
    };
    let run = EventLoop::new()
        .map_err(|e| format!("no window system ({e}); on a headless machine run it under xvfb-run"))
        .and_then(|el| el.run_app(&mut app).map_err(err));
    if let Err(e) = run {
        app.error.get_or_insert(e);
    }
    let result = match (app.error, app.log) {
        (Some(e), _) => Err(e),
        (None, Some(log)) if app.validation => {
            let report = log.report();
            if report.is_clean() {
                outln!("validation: clean (synchronization validation on)").map_err(err)
            } else {
                Err(format!("validation messages:\n{report}"))
            }
        }
        (None, _) => Ok(()),
    };
    cli::exit("viewer", result)
}
