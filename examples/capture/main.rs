//! Captures exactly one AO frame in RenderDoc through its in-application API.
//!
//! Start it under RenderDoc:
//!
//! ```text
//! cargo build --release --example capture
//! renderdoccmd capture -w -c /tmp/vkao target/release/examples/capture --technique gtao:high
//! ```
//!
//! It renders the scene's G-buffer and two warm-up frames outside the capture,
//! then brackets one AO frame with StartFrameCapture / EndFrameCapture on the
//! instance's dispatch pointer, and prints where RenderDoc wrote the file. In
//! the capture every pass is a debug-label region named as in the plan, and
//! every image, pipeline and command buffer vkao made carries its name. The
//! pass names, in plan order, are also written beside the capture
//! (`<capture>.passes.txt`) so a script can check the action tree against them.

#[path = "../common/args.rs"]
mod args;
#[path = "../common/cli.rs"]
#[macro_use]
mod cli;
#[path = "../common/setup.rs"]
#[allow(dead_code)] // shared with examples that read the depth back
mod setup;

use ash::vk::Handle;
use std::process::ExitCode;
use vkao::ao::*;
use vkao::exec::*;
use vkao::graph::*;

/// Captures exactly one AO frame in RenderDoc through its in-application
/// API. Run it under RenderDoc: renderdoccmd capture -w -c /tmp/vkao
/// <this program> [options].
#[derive(clap::Parser, Debug)]
#[command(after_help = args::table())]
struct Args {
    /// The preset to capture: technique:preset, or a technique alone for
    /// its default preset.
    #[arg(long, value_name = "TECHNIQUE[:PRESET]", default_value = "gtao", value_parser = args::one_preset)]
    technique: Preset,
    /// A built-in scene (room, spheres).
    #[arg(long, value_name = "NAME", default_value = "room", value_parser = builtin_scene)]
    scene: String,
    /// Output size.
    #[arg(long, value_name = "WxH", default_value = "640x360", value_parser = args::size)]
    size: args::Size,
}

/// `--scene`: the capture renders built-in scenes only.
fn builtin_scene(value: &str) -> Result<String, String> {
    if vkao::scene::BUILTIN.contains(&value) {
        Ok(value.to_owned())
    } else {
        Err(format!(
            "expected a built-in scene: {}",
            vkao::scene::BUILTIN.join(", ")
        ))
    }
}

/// One AO frame on the G-buffer into `out`, left readable by shaders.
fn ao_frame<'a>(
    g: &mut FrameGraph<'a>,
    gbuffer: &'a setup::GBuffer,
    out: &'a vkao::gpu::Image,
    camera: Camera,
    techniques: &Techniques,
    settings: &AoSettings,
) -> vkao::Result<()> {
    let inputs = AoInputs {
        depth: g.import("scene depth", &gbuffer.depth, Access::ComputeSampledRead),
        normals: Some(NormalInput {
            image: g.import(
                "scene normals",
                &gbuffer.normals,
                Access::ComputeSampledRead,
            ),
            space: NormalSpace::View,
        }),
        camera,
        output: g.import("ao", out, Access::Nothing),
        frame: 0,
        queue: QueueClass::AsyncCompute,
    };
    let o = techniques.add(g, &inputs, settings)?;
    g.export_image(
        o,
        ExportState {
            access: Access::ComputeSampledRead,
            queue_family: None,
        },
    );
    Ok(())
}

fn run(a: &Args) -> Result<(), String> {
    let e = |e: vkao::Error| e.to_string();
    // Attach before any Vulkan call, so a missing RenderDoc costs nothing.
    let mut rd: renderdoc::RenderDoc<renderdoc::V141> = renderdoc::RenderDoc::new().map_err(|err| {
        format!("RenderDoc is not attached ({err}); start this program under it: renderdoccmd capture -w -c /tmp/vkao <program> [options]")
    })?;
    let gpu = vkao::Gpu::new(&vkao::GpuConfig::default()).map_err(e)?;
    let (w, h) = a.size.pair();
    let scene = vkao::scene::builtin(&a.scene).map_err(e)?;
    let (camera, ..) = setup::engine_camera(&scene, None, None, None, w, h).map_err(e)?;
    let gbuffer = setup::GBuffer::render(&gpu, &scene, &camera, w, h).map_err(e)?;
    let out = vkao::gpu::Image::new(
        &gpu,
        "ao",
        ImageDesc::new_2d(w, h, ash::vk::Format::R8_UNORM),
        ash::vk::ImageUsageFlags::STORAGE | ash::vk::ImageUsageFlags::SAMPLED,
    )
    .map_err(e)?;
    let settings = a.technique.settings();
    let techniques = Techniques::new(&gpu);
    let mut ex = GraphExecutor::new(&gpu, LaneMode::Auto).map_err(e)?;
    // Warm-up, one frame per frame slot: pipelines, transients, command
    // buffers and descriptor pools exist before the captured frame, so the
    // capture holds only the AO passes.
    for _ in 0..2 {
        let mut g = FrameGraph::new();
        ao_frame(&mut g, &gbuffer, &out, camera, &techniques, &settings).map_err(e)?;
        ex.execute(g).map_err(e)?;
    }
    ex.wait_idle().map_err(e)?;

    let mut g = FrameGraph::new();
    ao_frame(&mut g, &gbuffer, &out, camera, &techniques, &settings).map_err(e)?;
    let plan = ex.compile(&g).map_err(e)?;
    let order: Vec<&str> = plan
        .submissions
        .iter()
        .flat_map(|s| s.passes.iter().map(|&p| plan.passes[p].name.as_str()))
        .collect();
    // RenderDoc's device pointer for Vulkan is the instance's dispatch table.
    let instance = gpu.instance().handle().as_raw() as *const *const std::ffi::c_void;
    let device_pointer = unsafe { *instance };
    let captures_before = rd.get_num_captures();
    rd.start_frame_capture(device_pointer, std::ptr::null());
    let result = ex.execute(g).and_then(|_| ex.wait_idle().map(|_| ()));
    rd.end_frame_capture(device_pointer, std::ptr::null());
    result.map_err(e)?;
    let (path, _) = (rd.get_num_captures() > captures_before)
        .then(|| rd.get_capture(rd.get_num_captures() - 1))
        .flatten()
        .ok_or("RenderDoc wrote no capture (is another capture in progress?)")?;
    let passes = path.with_extension("passes.txt");
    vkao::fs::write_bytes_atomically(&passes, (order.join("\n") + "\n").as_bytes()).map_err(e)?;
    outln!(
        "captured one {} frame ({} passes: {}) to {}",
        a.technique,
        order.len(),
        order.join(", "),
        path.display()
    )
    .map_err(e)?;
    outln!("pass order written to {}", passes.display()).map_err(e)
}

fn main() -> ExitCode {
    match args::parse::<Args>("capture") {
        Ok(args) => cli::exit("capture", run(&args)),
        Err(status) => status,
    }
}
