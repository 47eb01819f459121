//! The main job: renders a scene's G-buffer on the graphics lane, runs the
//! AO techniques on the async-compute lane, writes each AO image and a
//! labelled contact sheet, and prints per-pass GPU times.
//!
//! cargo run --release --example headless -- --help

#[path = "../common/args.rs"]
mod args;
#[path = "../common/cli.rs"]
#[macro_use]
mod cli;
#[path = "../common/font.rs"]
mod font;
#[path = "../common/setup.rs"]
#[allow(dead_code)]
mod setup;
#[path = "../common/sheet.rs"]
mod sheet;

use ash::vk;
use glam::{Mat4, Vec3};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use vkao::ao::{AoInputs, AoSettings, Blur, Camera, NormalSpace, Preset, Technique, Techniques};
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::scene::gbuffer::GBufferPass;
use vkao::scene::Scene;

/// Renders a scene's G-buffer on the graphics lane, runs the selected AO
/// presets on the async-compute lane, writes each AO image and a labelled
/// contact sheet, and prints per-pass GPU times.
#[derive(clap::Parser, Debug)]
#[command(after_help = args::table())]
struct Args {
    /// What to run: all, a technique (every preset), or technique:preset,
    /// several joined by commas.
    #[arg(long, value_name = "SPEC", default_value = "all", value_parser = args::selection)]
    technique: args::Selection,
    /// SSAO's blur instead of each preset's own (SSAO only).
    #[arg(long, value_name = "none|bilateral|gaussian|kawase", value_parser = blur)]
    blur: Option<Blur>,
    /// temporal: every GTAO preset takes one slice a frame, accumulated
    /// over --frames; full: each preset's own mode (the default).
    #[arg(long, value_name = "full|temporal", value_parser = gtao_temporal)]
    gtao_mode: Option<bool>,
    /// Output size.
    #[arg(long, value_name = "WxH", default_value = "1280x720", value_parser = args::size)]
    size: args::Size,
    #[command(flatten)]
    scene: args::SceneArgs,
    #[command(flatten)]
    camera: args::CameraArgs,
    #[command(flatten)]
    lanes: args::LaneArgs,
    /// Frames per preset; the last one's timestamps are reported, after
    /// pipelines and transients are warm.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = args::frames)]
    frames: u32,
    /// The folder for the AO images and the contact sheet.
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
    /// Also write depth.exr, linear_depth.exr, normals.exr and camera.json
    /// (matrices, near/far, convention) into DIR.
    #[arg(long, value_name = "DIR")]
    dump_gbuffer: Option<PathBuf>,
    /// Print the results as one JSON object on stdout instead of a table.
    #[arg(long)]
    json: bool,
}

/// `--blur`, by the library's names.
fn blur(value: &str) -> Result<Blur, String> {
    value.parse().map_err(|e: vkao::Error| e.to_string())
}

/// `--gtao-mode full|temporal`: whether GTAO runs temporal.
fn gtao_temporal(value: &str) -> Result<bool, String> {
    match value {
        "full" => Ok(false),
        "temporal" => Ok(true),
        _ => Err("expected full or temporal".into()),
    }
}

/// Refuses flags that do not apply to the selection.
fn check(args: &Args) -> Result<(), String> {
    args.scene.check()?;
    if args.blur.is_some() {
        args.technique.only(Technique::Ssao, "--blur")?;
    }
    if args.gtao_mode.is_some() {
        args.technique.needs(Technique::Gtao, "--gtao-mode")?;
    }
    Ok(())
}

/// One preset to run, with the settings the flags changed and the files
/// its AO goes to.
struct Job {
    preset: Preset,
    settings: AoSettings,
    images: Vec<PathBuf>,
}

/// Every selected preset in the table's order, its settings and its file
/// names: `<technique>.png` for a technique's only selected preset, else
/// `<technique>_<preset>.png`, and `<technique>.png` for its default preset
/// as well.
fn jobs(args: &Args) -> vkao::Result<Vec<Job>> {
    let mut jobs = Vec::new();
    for technique in args.technique.techniques() {
        let chosen: Vec<Preset> = technique
            .presets()
            .filter(|p| args.technique.0.contains(p))
            .collect();
        for &preset in &chosen {
            let mut settings = preset.settings();
            if let Some(b) = args.blur {
                settings.set("blur", b.name())?;
            }
            if args.gtao_mode == Some(true) && settings.has("mode") {
                settings.set("mode", "temporal")?;
            }
            let images = if chosen.len() == 1 {
                vec![args.out.join(format!("{technique}.png"))]
            } else if preset == technique.default_preset() {
                vec![
                    args.out.join(format!("{technique}_{}.png", preset.name())),
                    args.out.join(format!("{technique}.png")),
                ]
            } else {
                vec![args.out.join(format!("{technique}_{}.png", preset.name()))]
            };
            jobs.push(Job {
                preset,
                settings,
                images,
            });
        }
    }
    Ok(jobs)
}

struct Run {
    technique: String,
    quality: String,
    stats: FrameStats,
    image: PathBuf,
    visibility: Vec<f32>,
}

fn save_gray(path: &Path, w: u32, h: u32, values: &[f32]) -> vkao::Result<()> {
    let px: Vec<u8> = values
        .iter()
        .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
        .collect();
    let img = image::GrayImage::from_raw(w, h, px).ok_or(vkao::Error::InvalidInput {
        what: "picture",
        problem: "size mismatch".into(),
    })?;
    cli::save_image(path, img)
}

fn srgb(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// Simple lighting from view-space normals: a key light and an ambient term
/// that AO darkens (the direct light keeps `direct_strength` of it).
fn shade(
    normals: &[[f32; 4]],
    visibility: Option<&[f32]>,
    w: u32,
    h: u32,
    direct_strength: f32,
) -> image::RgbImage {
    let light = Vec3::new(-0.4, 0.8, 0.45).normalize();
    let mut img = image::RgbImage::new(w, h);
    for (i, n) in normals.iter().enumerate() {
        let (x, y) = (i as u32 % w, i as u32 / w);
        let nv = Vec3::new(n[0], n[1], n[2]);
        let rgb = if nv.length_squared() < 0.5 {
            let t = y as f32 / h as f32;
            [
                srgb(0.35 + 0.25 * t),
                srgb(0.45 + 0.25 * t),
                srgb(0.65 + 0.2 * t),
            ]
        } else {
            let ao = visibility.map(|v| v[i]).unwrap_or(1.0);
            let direct = nv.dot(light).max(0.0) * 0.65 * (1.0 - direct_strength * (1.0 - ao));
            let ambient = 0.45 * ao;
            let c = 0.8 * (direct + ambient);
            [srgb(c), srgb(c * 0.97), srgb(c * 0.92)]
        };
        img.put_pixel(x, y, image::Rgb(rgb));
    }
    img
}

/// A labelled grid (examples/common/sheet.rs): the scene without AO and its
/// normals on top, then two rows per technique, its AO alone and the scene
/// lit with it, a column per preset, each tile named with its GPU time.
fn contact_sheet(
    path: &Path,
    normals: &[[f32; 4]],
    runs: &[Run],
    w: u32,
    h: u32,
) -> vkao::Result<()> {
    let picture = |values: &mut dyn Iterator<Item = [f32; 3]>| {
        let mut img = image::RgbImage::new(w, h);
        for (i, v) in values.enumerate() {
            img.put_pixel(
                i as u32 % w,
                i as u32 / w,
                image::Rgb(v.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)),
            );
        }
        img
    };
    let tile = |lines: Vec<String>, image| sheet::Tile { lines, image };
    let mut rows = vec![sheet::Row {
        title: "SCENE".into(),
        tiles: vec![
            tile(vec!["NO AO".into()], shade(normals, None, w, h, 0.0)),
            tile(
                vec!["NORMALS".into()],
                picture(
                    &mut normals
                        .iter()
                        .map(|n| [n[0] * 0.5 + 0.5, n[1] * 0.5 + 0.5, n[2] * 0.5 + 0.5]),
                ),
            ),
        ],
    }];
    let (mut aos, mut lits) = (Vec::new(), Vec::new());
    for r in runs {
        let lines = vec![
            r.quality.to_uppercase(),
            format!("{:.1} MS", r.stats.total_gpu_ms()),
        ];
        let name = r.technique.to_uppercase();
        aos.push((
            format!("{name} AO"),
            tile(
                lines.clone(),
                picture(&mut r.visibility.iter().map(|&v| [v, v, v])),
            ),
        ));
        lits.push((
            format!("{name} LIT"),
            tile(lines, shade(normals, Some(&r.visibility), w, h, 0.25)),
        ));
    }
    for (ao_row, lit_row) in sheet::rows_by(aos).into_iter().zip(sheet::rows_by(lits)) {
        rows.push(ao_row);
        rows.push(lit_row);
    }
    cli::save_image(path, sheet::grid(&rows, sheet::tile_width(w), None))
}

#[allow(clippy::too_many_arguments)] // one call site; a struct would only rename the list
fn dump_gbuffer(
    dir: &Path,
    camera: &Camera,
    eye: Vec3,
    target: Vec3,
    fov: f32,
    depth: &[f32],
    normals: &[[f32; 4]],
    w: u32,
    h: u32,
) -> vkao::Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| vkao::Error::Io {
        what: "creating the G-buffer folder",
        path: dir.to_owned(),
        source,
    })?;
    let exr = |name: &str, rgb: Vec<f32>| -> vkao::Result<()> {
        let path = dir.join(name);
        let img = image::Rgb32FImage::from_raw(w, h, rgb).ok_or(vkao::Error::InvalidInput {
            what: "EXR",
            problem: "size mismatch".into(),
        })?;
        cli::save_image(&path, img)
    };
    exr("depth.exr", depth.iter().flat_map(|&d| [d, d, d]).collect())?;
    let linear = vkao::reference::linearize_depth(camera, depth, w, h);
    exr(
        "linear_depth.exr",
        linear.iter().flat_map(|&d| [d, d, d]).collect(),
    )?;
    exr(
        "normals.exr",
        normals.iter().flat_map(|n| [n[0], n[1], n[2]]).collect(),
    )?;
    let m = |m: Mat4| m.to_cols_array().map(cli::json_f32);
    let json = json!({
        "width": w,
        "height": h,
        "view": m(camera.view()),
        "projection": m(camera.projection()),
        "matrix_layout": "column-major, clip = projection * view * world; Vulkan NDC (y down, depth 0..1)",
        "near": cli::json_f32(camera.near()),
        // JSON has no infinity: an infinite far plane is null.
        "far": cli::json_f32(camera.far()),
        "convention": match camera.convention() {
            vkao::ao::DepthConvention::Standard => "standard",
            vkao::ao::DepthConvention::ReversedZ => "reversed-z",
        },
        "fov_y_degrees": cli::json_f32(fov),
        "eye": eye.to_array().map(cli::json_f32),
        "target": target.to_array().map(cli::json_f32),
        "depth": "depth.exr: hardware depth; linear_depth.exr: distance along the view axis, inf for sky",
        "normals": "normals.exr: view-space normals, zero for sky",
    });
    let text = serde_json::to_string_pretty(&json).map_err(|e| vkao::Error::InvalidInput {
        what: "camera.json",
        problem: e.to_string(),
    })? + "\n";
    vkao::fs::write_bytes_atomically(&dir.join("camera.json"), text.as_bytes())
}

fn run(args: Args) -> vkao::Result<()> {
    // Everything the command line decides is checked before the first
    // file is written: the settings, the scene and the camera.
    let jobs = jobs(&args)?;
    let scene = args.scene.load()?;
    let gpu = vkao::Gpu::new(&vkao::GpuConfig::default())?;
    cli::warn_about_cache("headless", &gpu);
    let (w, h) = args.size.pair();
    let c = &args.camera;
    let (camera, eye, target, fov) = setup::engine_camera(&scene, c.eye, c.target, c.fov_y, w, h)?;
    // Then every output place, by the write rule (inputs first, so a
    // wrong one leaves no folder behind): an unwritable folder or a
    // link where a picture goes is refused before anything is rendered.
    let mut names: Vec<String> = jobs
        .iter()
        .flat_map(|j| j.images.iter())
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    names.extend(["contact_sheet.png", "camera.json"].map(String::from));
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    vkao::fs::prepare_output_folder(&args.out, &names)?;
    if let Some(dir) = &args.dump_gbuffer {
        vkao::fs::prepare_output_folder(dir, &["depth.exr", "linear_depth.exr", "normals.exr"])?;
    }

    let gbuffer = GBufferPass::new(&gpu)?;
    let buffers = gbuffer.upload(&scene.mesh)?;
    let techniques = Techniques::new(&gpu);
    let depth = Image::new(
        &gpu,
        "scene depth",
        ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT),
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
            | vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::TRANSFER_SRC,
    )?;
    let normals = Image::new(
        &gpu,
        "scene normals",
        ImageDesc::new_2d(w, h, vk::Format::R16G16B16A16_SFLOAT),
        vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::TRANSFER_SRC,
    )?;
    let ao = Image::new(
        &gpu,
        "ambient occlusion",
        ImageDesc::new_2d(w, h, vk::Format::R8_UNORM),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )?;
    std::fs::create_dir_all(&args.out).map_err(|source| vkao::Error::Io {
        what: "creating the output folder",
        path: args.out.clone(),
        source,
    })?;

    let mut executor = GraphExecutor::new(&gpu, args.lanes.lanes)?;
    let mut runs = Vec::new();
    let mut gbuffer_stats = None;
    for job in jobs {
        let Job {
            preset,
            settings,
            images,
        } = job;
        // Several frames: the last one's timestamps are reported, after
        // pipelines and transients are warm.
        for frame in 0..args.frames {
            let mut g = FrameGraph::new();
            let d = g.import_image("scene depth", depth.import(Access::Nothing));
            let n = g.import_image("scene normals", normals.import(Access::Nothing));
            let (d, n) = gbuffer.add(&mut g, &buffers, &camera, d, n, NormalSpace::View)?;
            let o = g.import_image("ambient occlusion", ao.import(Access::Nothing));
            let inputs = AoInputs {
                depth: d,
                normals: Some(vkao::ao::NormalInput::view(n)),
                camera,
                output: o,
                frame,
                queue: QueueClass::AsyncCompute,
            };
            let o = techniques.add(&mut g, &inputs, &settings)?;
            let graphics = Some(gpu.graphics_queue().family);
            g.export_image(
                o,
                ExportState {
                    access: Access::TransferSrc,
                    queue_family: graphics,
                },
            );
            g.export_image(
                d,
                ExportState {
                    access: Access::TransferSrc,
                    queue_family: graphics,
                },
            );
            g.export_image(
                n,
                ExportState {
                    access: Access::TransferSrc,
                    queue_family: graphics,
                },
            );
            executor.execute(g)?;
        }
        let mut stats = executor.wait_idle()?.unwrap_or_default();
        let (g_passes, ao_passes): (Vec<_>, Vec<_>) =
            stats.passes.drain(..).partition(|p| p.name == "gbuffer");
        gbuffer_stats = g_passes.into_iter().next().or(gbuffer_stats);
        stats.passes = ao_passes;
        let visibility: Vec<f32> = ao
            .download(Access::TransferSrc)?
            .iter()
            .map(|&b| b as f32 / 255.0)
            .collect();
        for image in &images {
            save_gray(image, w, h, &visibility)?;
        }
        runs.push(Run {
            technique: preset.technique().name().into(),
            quality: preset.name().into(),
            image: images[0].clone(),
            stats,
            visibility,
        });
    }
    drop(executor);
    let depth_values: Vec<f32> = depth
        .download(Access::TransferSrc)?
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let normal_bytes = normals.download(Access::TransferSrc)?;
    let normal_values: Vec<[f32; 4]> = normal_bytes
        .chunks_exact(8)
        .map(|c| {
            [0, 2, 4, 6].map(|o| vkao::reference::f16_to_f32(u16::from_le_bytes([c[o], c[o + 1]])))
        })
        .collect();
    let sheet = args.out.join("contact_sheet.png");
    contact_sheet(&sheet, &normal_values, &runs, w, h)?;
    if let Some(dir) = &args.dump_gbuffer {
        dump_gbuffer(
            dir,
            &camera,
            eye,
            target,
            fov,
            &depth_values,
            &normal_values,
            w,
            h,
        )?;
    }
    let report = gpu.validation_log().report();
    print_results(
        &args,
        &gpu,
        &scene,
        &runs,
        gbuffer_stats.as_ref(),
        &sheet,
        &report,
    )?;
    if !report.is_clean() {
        cli::complain("headless", format_args!("validation messages:\n{report}"));
        return Err(vkao::Error::InvalidInput {
            what: "run",
            problem: format!(
                "the validation layer reported {} error(s) and {} warning(s)",
                report.errors, report.warnings
            ),
        });
    }
    Ok(())
}

fn ms(v: Option<f64>) -> String {
    v.map(|t| format!("{t:.4}"))
        .unwrap_or_else(|| "null".into())
}

fn print_results(
    args: &Args,
    gpu: &vkao::Gpu,
    scene: &Scene,
    runs: &[Run],
    gbuffer: Option<&PassTiming>,
    sheet: &Path,
    report: &vkao::gpu::ValidationReport,
) -> vkao::Result<()> {
    let (w, h) = args.size.pair();
    if args.json {
        let techniques: Vec<serde_json::Value> = runs
            .iter()
            .map(|r| {
                let passes: Vec<serde_json::Value> = r
                    .stats
                    .passes
                    .iter()
                    .map(|p| {
                        json!({
                            "name": p.name,
                            "queue": if p.queue == QueueClass::Graphics {
                                "graphics"
                            } else {
                                "async_compute"
                            },
                            "gpu_ms": p.gpu_ms,
                        })
                    })
                    .collect();
                json!({
                    "name": r.technique,
                    "quality": r.quality,
                    "gpu_ms": r.stats.total_gpu_ms(),
                    "passes": passes,
                    "transient_bytes": r.stats.transient_bytes,
                    "image": r.image.to_string_lossy(),
                })
            })
            .collect();
        let doc = json!({
            "device": gpu.info().name,
            "size": [w, h],
            "lanes": format!("{:?}", args.lanes.lanes).to_lowercase(),
            "scene": scene.name,
            "gbuffer_ms": gbuffer.and_then(|g| g.gpu_ms),
            "techniques": techniques,
            "contact_sheet": sheet.to_string_lossy(),
            "validation": {
                "enabled": gpu.validation_enabled(),
                "errors": report.errors,
                "warnings": report.warnings,
            },
        });
        // One line, as bench prints its report.
        return outln!("{doc}");
    }
    outln!(
        "device: {}   scene: {}   size: {w}x{h}   lanes: {:?}   frames: {}",
        gpu.info().name,
        scene.name,
        args.lanes.lanes,
        args.frames
    )?;
    if let Some(g) = gbuffer {
        outln!("gbuffer (graphics): {} ms", ms(g.gpu_ms))?;
    }
    outln!(
        "{:<10} {:<8} {:<24} {:<14} {:>9}",
        "technique",
        "quality",
        "pass",
        "queue",
        "GPU ms"
    )?;
    for r in runs {
        for p in &r.stats.passes {
            outln!(
                "{:<10} {:<8} {:<24} {:<14} {:>9}",
                r.technique,
                r.quality,
                p.name,
                format!("{:?}", p.queue),
                ms(p.gpu_ms)
            )?;
        }
        outln!(
            "{:<10} {:<8} {:<24} {:<14} {:>9.4}   transient {:.2} B/pixel -> {}",
            r.technique,
            r.quality,
            "total",
            "",
            r.stats.total_gpu_ms(),
            r.stats.transient_bytes as f64 / (w as f64 * h as f64),
            r.image.display()
        )?;
    }
    outln!("contact sheet: {}", sheet.display())?;
    if gpu.validation_enabled() {
        outln!(
            "validation: {} error(s), {} warning(s)",
            report.errors,
            report.warnings
        )
    } else {
        outln!("validation: off (set VKAO_VALIDATION=1 to count messages)")
    }
}

fn main() -> ExitCode {
    match args::parse::<Args>("headless") {
        Ok(args) => match check(&args) {
            Ok(()) => cli::exit("headless", run(args)),
            Err(problem) => args::usage_error("headless", problem),
        },
        Err(status) => status,
    }
}
