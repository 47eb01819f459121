//! The main job, headless: renders a procedural depth buffer (spheres on a
//! plane, ray cast on the CPU), runs vkao's frame graph on it on the
//! graphics and async-compute lanes, writes the linear depth as a PNG and
//! prints the plan and the per-pass GPU times.
//!
//! cargo run --release --example headless -- [--size WxH] [--lanes auto|single|split]
//!     [--out DIR] [--json] [--plan]

use ash::vk;
use glam::{Mat4, Vec3, Vec4};
use std::process::ExitCode;
use vkao::ao::{Camera, Linearize};
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::shader::{ComputePipeline, SpecConstants};

struct Args {
    width: u32,
    height: u32,
    lanes: LaneMode,
    out: std::path::PathBuf,
    json: bool,
    plan: bool,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        width: 1280,
        height: 720,
        lanes: LaneMode::Auto,
        out: "out".into(),
        json: false,
        plan: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--size" => {
                let v = value()?;
                let (w, h) = v.split_once('x').ok_or_else(|| format!("--size '{v}': expected WxH, e.g. 1280x720"))?;
                a.width = w.parse().map_err(|_| format!("--size '{v}': width is not a number"))?;
                a.height = h.parse().map_err(|_| format!("--size '{v}': height is not a number"))?;
                if a.width == 0 || a.height == 0 {
                    return Err(format!("--size '{v}': both sides must be at least 1"));
                }
            }
            "--lanes" => a.lanes = value()?.parse().map_err(|e: vkao::Error| e.to_string())?,
            "--out" => a.out = value()?.into(),
            "--json" => a.json = true,
            "--plan" => a.plan = true,
            "--help" | "-h" => return Err("usage: headless [--size WxH] [--lanes auto|single|split] [--out DIR] [--json] [--plan]".into()),
            other => return Err(format!("unknown flag '{other}'; try --help")),
        }
    }
    Ok(a)
}

/// Hardware depth of spheres on a ground plane, seen by `proj` · `view`.
fn ray_cast_depth(view: Mat4, proj: Mat4, w: u32, h: u32, camera: &Camera) -> Vec<f32> {
    let spheres = [
        (Vec3::new(0.0, 1.0, 0.0), 1.0f32),
        (Vec3::new(2.2, 0.6, 0.8), 0.6),
        (Vec3::new(-2.0, 0.8, -1.0), 0.8),
        (Vec3::new(-0.6, 0.35, 2.0), 0.35),
    ];
    let inv_view = view.inverse();
    let eye = inv_view.transform_point3(Vec3::ZERO);
    let mut depth = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (nx, ny) = Camera::pixel_ndc(x, y, w, h);
            let dir =
                (inv_view.transform_point3(camera.view_position(nx, ny, 0.5)) - eye).normalize();
            let mut t_hit = f32::INFINITY;
            if dir.y < -1e-6 {
                t_hit = -eye.y / dir.y;
            }
            for (c, r) in spheres {
                let oc = eye - c;
                let b = oc.dot(dir);
                let disc = b * b - (oc.length_squared() - r * r);
                if disc >= 0.0 {
                    let t = -b - disc.sqrt();
                    if t > 0.0 && t < t_hit {
                        t_hit = t;
                    }
                }
            }
            depth.push(if t_hit.is_finite() {
                let p = eye + dir * t_hit;
                let clip = proj * view * Vec4::new(p.x, p.y, p.z, 1.0);
                clip.z / clip.w
            } else {
                camera.sky_depth()
            });
        }
    }
    depth
}

fn run(args: Args) -> vkao::Result<()> {
    let gpu = vkao::Gpu::new(&vkao::GpuConfig::default())?;
    let (w, h) = (args.width, args.height);
    let mut proj = Mat4::perspective_infinite_reverse_rh(1.0, w as f32 / h as f32, 0.1);
    // glam builds OpenGL-style clip space (y up); Vulkan's y points down.
    proj.y_axis.y = -proj.y_axis.y;
    let view = Mat4::look_at_rh(Vec3::new(0.0, 2.5, 6.5), Vec3::new(0.0, 0.6, 0.0), Vec3::Y);
    let camera = Camera::from_projection(proj)?;
    let hw_depth = ray_cast_depth(view, proj, w, h, &camera);

    let depth = Image::new(
        &gpu,
        "scene depth",
        ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
    )?;
    let bytes: Vec<u8> = hw_depth.iter().flat_map(|d| d.to_le_bytes()).collect();
    depth.upload(&bytes, Access::Nothing, Access::ComputeSampledRead)?;
    let result = Image::new(
        &gpu,
        "visualised depth",
        ImageDesc::new_2d(w, h, vk::Format::R32_SFLOAT),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )?;

    let linearize = Linearize::new(&gpu)?;
    let affine = ComputePipeline::new(&gpu, "test_affine", &SpecConstants::new())?;
    let mut executor = GraphExecutor::new(&gpu, args.lanes)?;
    let frames = 3;
    let mut plan_text = String::new();
    for frame in 0..frames {
        let mut g = FrameGraph::new();
        let d = g.import_image("scene depth", depth.import(Access::ComputeSampledRead));
        let lin = linearize.add(
            &mut g,
            &camera,
            d,
            vk::Format::R32_SFLOAT,
            QueueClass::Graphics,
        )?;
        // On the async lane: map distance to brightness, 1 near, 0 at 12 units.
        let out = g.import_image("visualised depth", result.import(Access::Nothing));
        let pipe = affine.clone();
        let mut p = g.add_pass("visualise depth", QueueClass::AsyncCompute);
        p.read(lin, Access::ComputeSampledRead);
        let out = p.write(out, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            let push: Vec<u8> = [-1.0f32 / 12.0, 1.0]
                .iter()
                .flat_map(|f| f.to_le_bytes())
                .collect();
            ctx.dispatch(
                &pipe,
                &[Binding::sampled(0, lin), Binding::storage(1, out)],
                &push,
                pipe.groups_for(w, h, 1),
            )
        });
        g.export_image(
            out,
            ExportState {
                access: Access::TransferSrc,
                queue_family: Some(gpu.graphics_queue().family),
            },
        );
        if frame == 0 {
            plan_text = executor.compile(&g)?.to_string();
        }
        executor.execute(g)?;
    }
    let stats = executor.wait_idle()?.unwrap_or_default();
    let linear = result.download(Access::TransferSrc)?;
    let pixels: Vec<u8> = linear
        .chunks_exact(4)
        .map(|c| {
            (f32::from_le_bytes([c[0], c[1], c[2], c[3]]).clamp(0.0, 1.0) * 255.0).round() as u8
        })
        .collect();
    std::fs::create_dir_all(&args.out).map_err(|source| vkao::Error::Io {
        what: "creating the output folder",
        path: args.out.clone(),
        source,
    })?;
    let png = args.out.join("linear_depth.png");
    image::GrayImage::from_raw(w, h, pixels)
        .ok_or(vkao::Error::InvalidInput {
            what: "image",
            problem: "size mismatch".into(),
        })?
        .save(&png)
        .map_err(|e| vkao::Error::Io {
            what: "writing",
            path: png.clone(),
            source: std::io::Error::other(e),
        })?;
    let report = gpu.validation_log().report();

    if args.json {
        let passes: Vec<String> = stats
            .passes
            .iter()
            .map(|p| {
                format!(
                    "{{\"name\": {:?}, \"queue\": \"{:?}\", \"gpu_ms\": {}}}",
                    p.name,
                    p.queue,
                    p.gpu_ms
                        .map(|t| format!("{t:.4}"))
                        .unwrap_or_else(|| "null".into())
                )
            })
            .collect();
        println!(
            "{{\"device\": {:?}, \"size\": [{w}, {h}], \"lanes\": \"{:?}\", \"passes\": [{}], \"transient_bytes\": {}, \"image\": {:?}, \"validation\": {{\"enabled\": {}, \"errors\": {}, \"warnings\": {}}}}}",
            gpu.info().name,
            args.lanes,
            passes.join(", "),
            stats.transient_bytes,
            png.display().to_string(),
            gpu.validation_enabled(),
            report.errors,
            report.warnings
        );
    } else {
        println!(
            "device: {}  size: {w}x{h}  lanes: {:?}  frames: {frames}",
            gpu.info().name,
            args.lanes
        );
        if args.plan {
            print!("{plan_text}");
        }
        println!("{:<24} {:<14} {:>10}", "pass", "queue", "GPU ms");
        for p in &stats.passes {
            println!(
                "{:<24} {:<14} {:>10}",
                p.name,
                format!("{:?} (lane {})", p.queue, p.lane),
                p.gpu_ms
                    .map(|t| format!("{t:.3}"))
                    .unwrap_or_else(|| "-".into())
            );
        }
        println!(
            "transient memory: {} bytes ({:.2} per pixel)",
            stats.transient_bytes,
            stats.transient_bytes as f64 / (w as f64 * h as f64)
        );
        println!("wrote {}", png.display());
        if gpu.validation_enabled() {
            println!(
                "validation: {} error(s), {} warning(s)",
                report.errors, report.warnings
            );
        } else {
            println!("validation: off (set VKAO_VALIDATION=1 to count messages)");
        }
    }
    if !report.is_clean() {
        eprint!("{report}");
        return Err(vkao::Error::InvalidInput {
            what: "run",
            problem: "the validation layer reported problems".into(),
        });
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("headless: {e}");
            return ExitCode::FAILURE;
        }
    };
    match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("headless: {e}");
            ExitCode::FAILURE
        }
    }
}
