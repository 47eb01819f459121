//! The main job: renders a scene's G-buffer on the graphics lane, runs the
//! AO techniques on the async-compute lane, writes each AO image and a
//! labelled contact sheet, and prints per-pass GPU times.
//!
//! cargo run --release --example headless -- --help

#[path = "../common/cli.rs"]
#[macro_use]
mod cli;
#[path = "../common/font.rs"]
mod font;
#[path = "../common/setup.rs"]
#[allow(dead_code)]
mod setup;

use ash::vk;
use glam::{Mat4, Vec3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use vkao::ao::{AoInputs, Blur, Camera, NormalSpace, Preset, Technique, Techniques};
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::scene::gbuffer::GBufferPass;
use vkao::scene::{ObjOptions, Scene};

const USAGE: &str = "usage: headless [--technique NAME|all] [--quality NAME|all] [--blur none|bilateral|gaussian|kawase]
                [--size WxH] [--scene room|spheres|PATH.obj] [--mesh-as-is] [--out DIR]
                [--lanes auto|single|split] [--eye x,y,z] [--target x,y,z] [--fov-y DEG]
                [--dump-gbuffer DIR] [--frames N (1 to 10000)] [--gtao-mode full|temporal] [--json]";

/// The usage text with the library's technique table.
fn usage() -> String {
    let techniques: Vec<String> = Technique::ALL
        .iter()
        .map(|t| {
            let presets: Vec<&str> = t.presets().map(|p| p.name()).collect();
            format!("{t} ({})", presets.join(", "))
        })
        .collect();
    format!(
        "{USAGE}\ntechniques and qualities: {}",
        techniques.join(", ")
    )
}

/// Far more than any measurement needs, and far from wrapping a u32.
const MAX_FRAMES: u32 = 10_000;

struct Args {
    techniques: Vec<Technique>,
    quality: Option<String>,
    blur: Option<Blur>,
    width: u32,
    height: u32,
    scene: String,
    as_is: bool,
    out: PathBuf,
    lanes: LaneMode,
    eye: Option<Vec3>,
    target: Option<Vec3>,
    fov_y: Option<f32>,
    dump: Option<PathBuf>,
    frames: u32,
    json: bool,
    /// GTAO temporal mode (one slice per frame, accumulated over --frames).
    gtao_temporal: bool,
}

fn vec3(flag: &str, v: &str) -> Result<Vec3, String> {
    let parts: Vec<f32> = v
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{flag} '{v}': expected x,y,z numbers"))?;
    match parts[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("{flag} '{v}': expected three finite numbers x,y,z")),
    }
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        techniques: Technique::ALL.to_vec(),
        quality: None,
        blur: None,
        width: 1280,
        height: 720,
        scene: "room".into(),
        as_is: false,
        out: "out".into(),
        lanes: LaneMode::Auto,
        eye: None,
        target: None,
        fov_y: None,
        dump: None,
        frames: 3,
        json: false,
        gtao_temporal: false,
    };
    let mut it = cli::args()?.into_iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .ok_or_else(|| format!("{flag} needs a value; see --help"))
        };
        match flag.as_str() {
            "--technique" => {
                let v = value()?;
                a.techniques = if v == "all" {
                    Technique::ALL.to_vec()
                } else {
                    vec![v
                        .parse()
                        .map_err(|e: vkao::Error| format!("{e} (or all)"))?]
                }
            }
            "--quality" => a.quality = Some(value()?),
            "--blur" => a.blur = Some(value()?.parse().map_err(|e: vkao::Error| e.to_string())?),
            "--size" => (a.width, a.height) = cli::size("--size", &value()?, 1..=16384)?,
            "--scene" => a.scene = value()?,
            "--mesh-as-is" => a.as_is = true,
            "--out" => a.out = value()?.into(),
            "--lanes" => a.lanes = value()?.parse().map_err(|e: vkao::Error| e.to_string())?,
            "--eye" => a.eye = Some(vec3("--eye", &value()?)?),
            "--target" => a.target = Some(vec3("--target", &value()?)?),
            "--fov-y" => {
                let v = value()?;
                let f: f32 = v
                    .parse()
                    .map_err(|_| format!("--fov-y '{v}': not a number"))?;
                if !(1.0..=170.0).contains(&f) {
                    return Err(format!("--fov-y '{v}': must be between 1 and 170 degrees"));
                }
                a.fov_y = Some(f);
            }
            "--dump-gbuffer" => a.dump = Some(value()?.into()),
            "--frames" => a.frames = cli::whole("--frames", &value()?, 1..=MAX_FRAMES)?,
            "--json" => a.json = true,
            "--gtao-mode" => {
                a.gtao_temporal = match value()?.as_str() {
                    "full" => false,
                    "temporal" => true,
                    other => {
                        return Err(format!("--gtao-mode '{other}': expected full or temporal"))
                    }
                }
            }
            "--help" | "-h" => return Err(usage()),
            other => return Err(format!("unknown flag '{other}'; see --help")),
        }
    }
    Ok(a)
}

/// The presets to run for a technique: one, or all of the table's.
fn presets(technique: Technique, requested: Option<&str>) -> Result<Vec<Preset>, String> {
    match requested {
        None | Some("all") => Ok(technique.presets().collect()),
        Some(q) => format!("{technique}:{q}")
            .parse::<Preset>()
            .map(|p| vec![p])
            .map_err(|_| {
                format!(
                    "'{q}' is not a quality of {technique}; it has {}",
                    technique
                        .presets()
                        .map(|p| p.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }),
    }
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

fn half(img: &image::RgbImage) -> image::RgbImage {
    image::imageops::resize(
        img,
        (img.width() / 2).max(1),
        (img.height() / 2).max(1),
        image::imageops::FilterType::Triangle,
    )
}

/// Row 1: the scene shaded without AO, then with each run's AO. Row 2: the
/// view-space normals, then each run's AO alone.
fn contact_sheet(
    path: &Path,
    normals: &[[f32; 4]],
    runs: &[Run],
    w: u32,
    h: u32,
) -> vkao::Result<()> {
    let gray = |values: &mut dyn Iterator<Item = [f32; 3]>| {
        let mut img = image::RgbImage::new(w, h);
        for (i, v) in values.enumerate() {
            img.put_pixel(
                i as u32 % w,
                i as u32 / w,
                image::Rgb(v.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)),
            );
        }
        half(&img)
    };
    let mut top: Vec<(String, image::RgbImage)> =
        vec![("NO AO".into(), half(&shade(normals, None, w, h, 0.0)))];
    let mut bottom: Vec<(String, image::RgbImage)> = vec![(
        "NORMALS".into(),
        gray(
            &mut normals
                .iter()
                .map(|n| [n[0] * 0.5 + 0.5, n[1] * 0.5 + 0.5, n[2] * 0.5 + 0.5]),
        ),
    )];
    for r in runs {
        top.push((
            format!("{} {}", r.technique, r.quality),
            half(&shade(normals, Some(&r.visibility), w, h, 0.25)),
        ));
        bottom.push((
            format!("{} {} AO", r.technique, r.quality),
            gray(&mut r.visibility.iter().map(|&v| [v, v, v])),
        ));
    }
    let (tw, th) = (top[0].1.width(), top[0].1.height());
    let mut sheet = image::RgbImage::new(top.len() as u32 * tw, 2 * th);
    let scale = (tw / 200).clamp(1, 4);
    for (row, tiles) in [top, bottom].iter().enumerate() {
        for (i, (name, tile)) in tiles.iter().enumerate() {
            let (x, y) = (i as u32 * tw, row as u32 * th);
            image::imageops::replace(&mut sheet, tile, x as i64, y as i64);
            font::label(&mut sheet, x + 4, y + 4, scale, name);
        }
    }
    cli::save_image(path, sheet)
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
    let m = |m: Mat4| {
        format!(
            "[{}]",
            m.to_cols_array()
                .iter()
                .map(|v| format!("{v}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let json = format!(
        "{{\n  \"width\": {w}, \"height\": {h},\n  \"view\": {},\n  \"projection\": {},\n  \"matrix_layout\": \"column-major, clip = projection * view * world; Vulkan NDC (y down, depth 0..1)\",\n  \"near\": {}, \"far\": {},\n  \"convention\": \"{}\",\n  \"fov_y_degrees\": {fov},\n  \"eye\": [{}, {}, {}], \"target\": [{}, {}, {}],\n  \"depth\": \"depth.exr: hardware depth; linear_depth.exr: distance along the view axis, inf for sky\",\n  \"normals\": \"normals.exr: view-space normals, zero for sky\"\n}}\n",
        m(camera.view()),
        m(camera.projection()),
        camera.near(),
        if camera.far().is_finite() { format!("{}", camera.far()) } else { "null".into() },
        match camera.convention() {
            vkao::ao::DepthConvention::Standard => "standard",
            vkao::ao::DepthConvention::ReversedZ => "reversed-z",
        },
        eye.x, eye.y, eye.z, target.x, target.y, target.z
    );
    vkao::fs::write_bytes_atomically(&dir.join("camera.json"), json.as_bytes())
}

fn run(args: Args) -> vkao::Result<()> {
    let scene = vkao::scene::load(
        &args.scene,
        ObjOptions {
            as_is: args.as_is,
            ..Default::default()
        },
    )?;
    let gpu = vkao::Gpu::new(&vkao::GpuConfig::default())?;
    cli::warn_about_cache("headless", &gpu);
    let (w, h) = (args.width, args.height);
    let (camera, eye, target, fov) =
        setup::engine_camera(&scene, args.eye, args.target, args.fov_y, w, h)?;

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

    let mut executor = GraphExecutor::new(&gpu, args.lanes)?;
    let mut runs = Vec::new();
    let mut gbuffer_stats = None;
    for technique in &args.techniques {
        let technique = *technique;
        let qs = presets(technique, args.quality.as_deref()).map_err(|problem| {
            vkao::Error::InvalidInput {
                what: "quality",
                problem,
            }
        })?;
        for preset in &qs {
            let quality = preset.name();
            let mut settings = preset.settings();
            if let Some(b) = args.blur.filter(|_| settings.has("blur")) {
                settings.set("blur", b.name())?;
            }
            if args.gtao_temporal && settings.has("mode") {
                settings.set("mode", "temporal")?;
            }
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
                    normals: Some(vkao::ao::NormalInput {
                        image: n,
                        space: NormalSpace::View,
                    }),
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
            let name = if qs.len() > 1 {
                format!("{technique}_{quality}.png")
            } else {
                format!("{technique}.png")
            };
            let image = args.out.join(name);
            save_gray(&image, w, h, &visibility)?;
            if qs.len() > 1 && *preset == technique.default_preset() {
                save_gray(
                    &args.out.join(format!("{technique}.png")),
                    w,
                    h,
                    &visibility,
                )?;
            }
            runs.push(Run {
                technique: technique.name().into(),
                quality: quality.into(),
                stats,
                image,
                visibility,
            });
        }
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
    if let Some(dir) = &args.dump {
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
    let (w, h) = (args.width, args.height);
    if args.json {
        let mut s = format!("{{\"device\": {:?}, \"size\": [{w}, {h}], \"lanes\": \"{}\", \"scene\": {:?}, \"gbuffer_ms\": {}, \"techniques\": [", gpu.info().name, format!("{:?}", args.lanes).to_lowercase(), scene.name, ms(gbuffer.and_then(|g| g.gpu_ms)));
        for (i, r) in runs.iter().enumerate() {
            let passes: Vec<String> = r
                .stats
                .passes
                .iter()
                .map(|p| {
                    format!(
                        "{{\"name\": {:?}, \"queue\": \"{}\", \"gpu_ms\": {}}}",
                        p.name,
                        if p.queue == QueueClass::Graphics {
                            "graphics"
                        } else {
                            "async_compute"
                        },
                        ms(p.gpu_ms)
                    )
                })
                .collect();
            let _ = write!(s, "{}{{\"name\": {:?}, \"quality\": {:?}, \"gpu_ms\": {:.4}, \"passes\": [{}], \"transient_bytes\": {}, \"image\": {:?}}}", if i > 0 { ", " } else { "" }, r.technique, r.quality, r.stats.total_gpu_ms(), passes.join(", "), r.stats.transient_bytes, r.image.display().to_string());
        }
        let _ = write!(s, "], \"contact_sheet\": {:?}, \"validation\": {{\"enabled\": {}, \"errors\": {}, \"warnings\": {}}}}}", sheet.display().to_string(), gpu.validation_enabled(), report.errors, report.warnings);
        return outln!("{s}");
    }
    outln!(
        "device: {}   scene: {}   size: {w}x{h}   lanes: {:?}   frames: {}",
        gpu.info().name,
        scene.name,
        args.lanes,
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
    match parse() {
        Ok(args) => cli::exit("headless", run(args)),
        Err(e) => cli::usage_error("headless", e),
    }
}
