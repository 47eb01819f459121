//! The quality tool: ray-traced ground-truth AO for a scene (cached on
//! disk), every technique at every preset on the same G-buffer with the same
//! radius, scored against it (PSNR, mean absolute error, SSIM) beside the
//! score of the trivial answer (visibility 1), with a signed-error sheet of
//! every preset and a quality-against-cost plot.
//!
//! cargo run --release --example quality -- [--scene NAME|PATH.obj] [--mesh-as-is] [--size WxH]
//!     [--spp N] [--radius R] [--eye X,Y,Z] [--target X,Y,Z] [--fov-y DEGREES]
//!     [--score FILE.png|FILE.exr] [--out DIR] [--falloff hard|quadratic] [--save-ao DIR]
//!     [--set TECHNIQUE.NAME=VALUE]... [--json]
//!
//! GTAO is calibrated to the falloff traced (`AoSettings::calibrate_for`);
//! `--set` overrides apply after that, to every preset of their technique.

#[path = "../common/args.rs"]
mod args;
#[path = "../common/cli.rs"]
#[macro_use]
mod cli;
#[path = "../common/font.rs"]
mod font;
mod plot;
#[path = "../common/progress.rs"]
mod progress;
#[path = "../common/setup.rs"]
mod setup;
#[path = "../common/sheet.rs"]
mod sheet;

use ash::vk;
use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use vkao::ao::*;
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::reference::metrics::{score, Scores};
use vkao::reference::raytrace::{
    trace_image_with_progress, Bvh, Falloff, TraceSettings, TracedPixel,
};

/// Ray-traced ground-truth AO for a scene (cached on disk), and every
/// technique at every preset on the same G-buffer with the same radius,
/// scored against it (PSNR, mean absolute error, SSIM) beside the score of
/// the trivial answer (visibility 1), with a signed-error sheet of every
/// preset and a quality-against-cost plot.
#[derive(clap::Parser, Debug)]
#[command(after_help = args::table())]
struct Args {
    #[command(flatten)]
    scene: args::SceneArgs,
    /// Image size, each side from 8 (one SSIM window) to 8192 (64 Mpixels
    /// of tracing).
    #[arg(long, value_name = "WxH", default_value = "320x180", value_parser = traced_size)]
    size: args::Size,
    /// Ground-truth rays per pixel.
    #[arg(long, value_name = "N", default_value_t = 64, value_parser = spp)]
    spp: u32,
    /// AO radius in world units, for the tracer and every technique.
    #[arg(long, value_name = "R", default_value_t = 0.5, value_parser = radius, allow_hyphen_values = true)]
    radius: f32,
    #[command(flatten)]
    camera: args::CameraArgs,
    /// An AO image made by another implementation (PNG or EXR, same size
    /// and camera; see headless --dump-gbuffer) to score beside the presets.
    #[arg(long, value_name = "FILE.png|FILE.exr")]
    score: Option<PathBuf>,
    /// Where the ground truth, the error sheet, the plot and the
    /// ground-truth cache go.
    #[arg(long, value_name = "DIR", default_value = "out/quality")]
    out: PathBuf,
    /// What an occluder within the radius counts: hard (every hit fully)
    /// or quadratic (1 - (t/R)^2). GTAO is calibrated to the one traced.
    #[arg(long, value_name = "hard|quadratic", default_value = "hard", value_parser = falloff)]
    falloff: Falloff,
    /// Also write each configuration's AO as a 16-bit grey PNG into DIR,
    /// the form --score reads back.
    #[arg(long, value_name = "DIR")]
    save_ao: Option<PathBuf>,
    /// Change one setting of every preset of one technique, after the
    /// calibration (repeatable, applied in order), e.g.
    /// gtao.radius_multiplier=1.2.
    #[arg(long = "set", value_name = "TECHNIQUE.NAME=VALUE", value_parser = setting_override)]
    overrides: Vec<Override>,
    /// Print the report as JSON on stdout instead of a table.
    #[arg(long)]
    json: bool,
}

/// Image sides the tool traces: at least one 8x8 SSIM window, at most 64
/// Mpixels of tracing.
const TRACED_SIDE: RangeInclusive<u32> = 8..=8192;

/// `--size WxH`, each side within [`TRACED_SIDE`].
fn traced_size(value: &str) -> Result<args::Size, String> {
    args::size_within(value, TRACED_SIDE)
}

fn spp(value: &str) -> Result<u32, String> {
    args::whole_in(value, 1..=65536)
}

fn radius(value: &str) -> Result<f32, String> {
    value
        .trim()
        .parse::<f32>()
        .ok()
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or_else(|| "needs a positive number".into())
}

fn falloff(value: &str) -> Result<Falloff, String> {
    value.parse().map_err(|e: vkao::Error| e.to_string())
}

/// One `--set technique.name=value`.
#[derive(Debug, Clone)]
struct Override {
    technique: Technique,
    name: String,
    value: String,
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}={}", self.technique.name(), self.name, self.value)
    }
}

/// `gtao.radius_multiplier=1.0` into its technique, name and value; the
/// name and value are checked against the technique's settings here, so a
/// typo fails before any tracing starts.
fn setting_override(spec: &str) -> Result<Override, String> {
    let usage = || "expected TECHNIQUE.NAME=VALUE, e.g. gtao.radius_multiplier=1.0".to_owned();
    let (lhs, value) = spec.split_once('=').ok_or_else(usage)?;
    let (technique, name) = lhs.split_once('.').ok_or_else(usage)?;
    let technique: Technique = technique.parse().map_err(|e: vkao::Error| e.to_string())?;
    let mut probe = technique.default_preset().settings();
    probe
        .set(name, value)
        .and_then(|()| probe.validate())
        .map_err(|e| e.to_string())?;
    Ok(Override {
        technique,
        name: name.into(),
        value: value.into(),
    })
}

/// Bump when `trace_image` changes what it computes, so ground truth cached
/// by an older tracer is traced again rather than scored against.
const TRACER_VERSION: u32 = 1;

/// FNV-1a 64, for the ground-truth cache key: written out because std's
/// hashers may change between Rust releases, which would orphan the cache.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }
    fn f32s(&mut self, v: &[f32]) {
        for f in v {
            self.u32(f.to_bits());
        }
    }
}

/// Everything the traced ground truth depends on: the triangles themselves
/// (every corner's position, as bits, so an edited OBJ with the same count
/// and bounds is traced again), the camera, the size and the tracer's
/// settings and version. Not the scene's path: a moved file is still valid.
fn cache_key(
    mesh: &vkao::scene::Mesh,
    camera: &Camera,
    (w, h): (u32, u32),
    s: &TraceSettings,
) -> u64 {
    let mut f = Fnv::new();
    f.bytes(b"vkao ground truth");
    f.u32(TRACER_VERSION);
    f.u32(mesh.indices.len() as u32);
    for &i in &mesh.indices {
        // An index past the end fails validation when the scene loads.
        f.f32s(mesh.positions.get(i as usize).map_or(&[f32::NAN; 3], |p| p));
    }
    f.f32s(&camera.projection().to_cols_array());
    f.f32s(&camera.view().to_cols_array());
    for v in [w, h, s.samples] {
        f.u32(v);
    }
    f.bytes(&s.seed.to_le_bytes());
    f.f32s(&[s.radius]);
    // Only the newer definition adds to the key, so quadratic ground truth
    // cached before it existed stays valid.
    if s.falloff != Falloff::Quadratic {
        f.bytes(s.falloff.name().as_bytes());
    }
    f.0
}

const MAGIC: &[u8; 8] = b"VKAOGT1\n";

/// The ground truth from the cache at `path` if it is there, else traced;
/// the flag says whether it was traced (and so is to be [`store`]d once the
/// run is known to be able to score it).
fn load_or_trace(
    path: &Path,
    trace: impl FnOnce() -> Vec<TracedPixel>,
    count: usize,
) -> (Vec<TracedPixel>, bool) {
    let expected = 8 + count as u64 * 8;
    if let Ok(bytes) = vkao::fs::read_input(path, "reading the ground-truth cache", expected) {
        if bytes.len() as u64 == expected && &bytes[..8] == MAGIC {
            let f =
                |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
            let px: Vec<TracedPixel> = (0..count)
                .map(|i| TracedPixel {
                    visibility: f(8 + i * 8),
                    depth: f(12 + i * 8),
                })
                .collect();
            // A damaged cache (one NaN once made every score equal) is
            // traced again, not trusted. Depth may be infinite (sky).
            if px
                .iter()
                .all(|p| (0.0..=1.0).contains(&p.visibility) && !p.depth.is_nan())
            {
                return (px, false);
            }
        }
    }
    (trace(), true)
}

/// Caches traced ground truth at `path`, for [`load_or_trace`].
fn store(path: &Path, px: &[TracedPixel]) -> vkao::Result<()> {
    let mut bytes = MAGIC.to_vec();
    for p in px {
        bytes.extend_from_slice(&p.visibility.to_le_bytes());
        bytes.extend_from_slice(&p.depth.to_le_bytes());
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| vkao::Error::Io {
            what: "creating the cache folder",
            path: dir.to_owned(),
            source,
        })?;
    }
    vkao::fs::write_bytes_atomically(path, &bytes)
}

/// The largest `--score` image read: a 16-bit RGBA PNG of 8192x8192
/// is 512 MiB before compression.
const MAX_SCORE_BYTES: u64 = 1 << 30;

/// The visibility in a `--score` image, by one stated rule: a grey image
/// (with or without alpha) gives its grey; a colour image whose red, green
/// and blue are equal at every pixel gives that grey; an RGBA image whose
/// colour is 0 everywhere (vkao's own RGBA8 output, the visibility in
/// alpha) gives its alpha. Anything else is refused, and so is a pixel
/// that is not a finite number (an EXR can hold NaN, which once scored
/// 99 dB).
fn visibility_of(img: image::DynamicImage) -> Result<Vec<f32>, String> {
    let colour = img.color();
    let rgba = img.into_rgba32f();
    let w = rgba.width() as usize;
    if let Some((i, p)) = rgba
        .pixels()
        .enumerate()
        .find(|(_, p)| p.0.iter().any(|c| !c.is_finite()))
    {
        return Err(format!(
            "pixel ({}, {}) is {:?}, not a visibility; give finite values in [0, 1]",
            i % w,
            i / w,
            p.0
        ));
    }
    let values: Vec<f32> = if !colour.has_color() {
        rgba.pixels().map(|p| p.0[0]).collect()
    } else if rgba.pixels().all(|p| p.0[0] == p.0[1] && p.0[1] == p.0[2]) {
        if colour.has_alpha() && rgba.pixels().all(|p| p.0[0] == 0.0) {
            rgba.pixels().map(|p| p.0[3]).collect()
        } else {
            rgba.pixels().map(|p| p.0[0]).collect()
        }
    } else {
        return Err(format!("it is a {colour:?} image whose red, green and blue differ, so it holds no one visibility; give a grey image (the visibility as grey, as --out writes), or RGBA with colour 0 and the visibility in alpha"));
    };
    Ok(values)
}

/// SSIM to three places, or "n/a" when no 8x8 window was whole (too few
/// pixels scored to say).
fn ssim_text(ssim: Option<f64>) -> String {
    ssim.map_or_else(|| "n/a".to_owned(), |v| format!("{v:.3}"))
}

/// One configuration's AO as a 16-bit grey PNG (visibility 1 = 65535), the
/// form `--score` reads back, to compare other libraries' results with.
fn save_ao(path: &Path, ao: &[f32], w: u32, h: u32) -> vkao::Result<()> {
    let pixels: Vec<u16> = ao
        .iter()
        .map(|v| (v.clamp(0.0, 1.0) * 65535.0).round() as u16)
        .collect();
    let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(w, h, pixels).ok_or_else(
        || vkao::Error::InvalidInput {
            what: "AO image",
            problem: format!("{} values for {w}x{h}", ao.len()),
        },
    )?;
    cli::save_image(path, img)
}

/// `ao`'s signed error against the truth as a tile of the error sheet.
fn error_tile(ao: &[f32], truth: &[f32], keep: &[bool], w: u32, lines: Vec<String>) -> sheet::Tile {
    let mut image = image::RgbImage::new(w, (ao.len() as u32).div_ceil(w.max(1)));
    for i in 0..ao.len() {
        let rgb = if keep[i] {
            sheet::signed_error(ao[i] - truth[i], ERROR_FULL)
        } else {
            sheet::MASKED
        };
        image.put_pixel(i as u32 % w, i as u32 / w, rgb);
    }
    sheet::Tile { lines, image }
}

/// The error at which the sheet's colours saturate.
const ERROR_FULL: f32 = 0.25;

struct Result1 {
    technique: String,
    quality: String,
    scores: Scores,
    baseline: Scores,
    gpu_ms: Option<f64>,
}

fn run(args: Args) -> vkao::Result<()> {
    let scene = args.scene.load()?;
    let gpu = vkao::Gpu::new(&vkao::GpuConfig::default())?;
    cli::warn_about_cache("quality", &gpu);
    let (w, h) = args.size.pair();
    let cam = &args.camera;
    let (camera, eye, target, fov) =
        setup::engine_camera(&scene, cam.eye, cam.target, cam.fov_y, w, h)?;
    // Read the image to score before writing anything: it may live in --out.
    let external = match &args.score {
        None => None,
        Some(file) => {
            let bytes = vkao::fs::read_input(file, "reading the image to score", MAX_SCORE_BYTES)?;
            let img = image::load_from_memory(&bytes).map_err(|e| vkao::Error::Io {
                what: "reading the image to score",
                path: file.clone(),
                source: std::io::Error::other(e.to_string()),
            })?;
            if (img.width(), img.height()) != (w, h) {
                return Err(vkao::Error::InvalidInput { what: "--score image", problem: format!("it is {}x{}, the ground truth is {w}x{h}; render it at --size {w}x{h} with the same camera (see the headless example's --dump-gbuffer)", img.width(), img.height()) });
            }
            let visibility = visibility_of(img).map_err(|problem| vkao::Error::InvalidInput {
                what: "--score image",
                problem,
            })?;
            Some((file.display().to_string(), visibility))
        }
    };
    // Every output place, by the write rule, once the inputs are read and
    // before any work: an unwritable --out was once found only after the
    // ground truth had been traced.
    vkao::fs::prepare_output_folder(
        &args.out,
        &["ground_truth.png", "error_sheet.png", "quality_vs_cost.svg"],
    )?;
    vkao::fs::prepare_output_folder(&args.out.join("cache"), &[])?;
    if let Some(dir) = &args.save_ao {
        vkao::fs::prepare_output_folder(dir, &[])?;
    }
    let gb = setup::GBuffer::render(&gpu, &scene, &camera, w, h)?;
    let depth = gb.depth_values()?;

    let settings = TraceSettings {
        samples: args.spp,
        radius: args.radius,
        seed: 1,
        threads: 0,
        falloff: args.falloff,
    };
    let tracing = progress::bar("ground truth", u64::from(h), "rows");
    let progress = |done: usize, _rows: usize| tracing.set_position(done as u64);
    let cache = args.out.join("cache").join(format!(
        "gt-{:016x}.bin",
        cache_key(&scene.mesh, &camera, (w, h), &settings)
    ));
    let (truth, traced) = load_or_trace(
        &cache,
        || trace_image_with_progress(&Bvh::new(&scene.mesh), &camera, w, h, &settings, &progress),
        (w * h) as usize,
    );
    tracing.finish_and_clear();

    // Silhouettes, where the raster and the tracer see different surfaces, are not scored.
    let linear = vkao::reference::linearize_depth(&camera, &depth, w, h);
    let keep: Vec<bool> = truth
        .iter()
        .zip(&linear)
        .map(|(t, l)| t.depth.is_finite() && l.is_finite() && (t.depth - l).abs() <= 0.01 * l)
        .collect();
    let masked = keep.iter().filter(|k| !**k).count();
    let gt: Vec<f32> = truth.iter().map(|t| t.visibility).collect();
    let ones = vec![1.0f32; gt.len()];
    let baseline = score(&ones, &gt, &keep, w, h);
    // With nothing to compare, every score would be a perfect 99 dB.
    if baseline.pixels == 0 {
        return Err(vkao::Error::InvalidInput {
            what: "camera",
            problem: format!(
                "no pixel could be scored: all {w}x{h} pixels are sky or masked silhouettes from eye {eye} looking at {target} (fov {fov} degrees); aim --eye/--target at the scene or widen --fov-y"
            ),
        });
    }
    if traced {
        store(&cache, &truth)?;
    }
    for dir in std::iter::once(&args.out).chain(&args.save_ao) {
        std::fs::create_dir_all(dir).map_err(|source| vkao::Error::Io {
            what: "creating the output folder",
            path: dir.clone(),
            source,
        })?;
    }
    let gt_png = args.out.join("ground_truth.png");
    cli::save_image(
        &gt_png,
        image::GrayImage::from_raw(
            w,
            h,
            gt.iter()
                .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
                .collect(),
        )
        .ok_or(vkao::Error::InvalidInput {
            what: "image",
            problem: "size".into(),
        })?,
    )?;

    let out = Image::new(
        &gpu,
        "ao",
        ImageDesc::new_2d(w, h, vk::Format::R8_UNORM),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )?;
    let techniques = Techniques::new(&gpu);
    let mut executor = GraphExecutor::new(&gpu, LaneMode::Auto)?;
    let mut results = Vec::new();
    let mut tiles: Vec<(String, sheet::Tile)> = Vec::new();
    let gtao_final_power = GtaoSettings::calibrated_final_power(args.falloff);
    let overrides: Vec<String> = args.overrides.iter().map(Override::to_string).collect();
    let scoring = progress::bar("scoring", Preset::ALL.len() as u64, "presets");
    for preset in Preset::ALL {
        let (technique, quality) = (preset.technique().name(), preset.name());
        scoring.set_message(format!("{technique}:{quality}"));
        scoring.inc(1);
        let mut settings = preset.settings();
        settings.set_radius(args.radius);
        settings.calibrate_for(args.falloff);
        for o in args
            .overrides
            .iter()
            .filter(|o| o.technique == preset.technique())
        {
            settings.set(&o.name, &o.value)?;
        }
        // Temporal GTAO is scored after exactly one cycle through its
        // slices (its history starts over on the first), when it holds
        // the mean of all of them; the others run twice so the second
        // frame finds its pipelines and resources made.
        let frames = match &settings {
            AoSettings::Gtao(s) if s.mode == GtaoMode::Temporal => s.quality.slices_steps().0,
            _ => 2,
        };
        for frame in 0..frames {
            let mut g = FrameGraph::new();
            let d = g.import_image("scene depth", gb.depth.import(Access::ComputeSampledRead));
            let n = g.import_image(
                "scene normals",
                gb.normals.import(Access::ComputeSampledRead),
            );
            let o = g.import_image("ao", out.import(Access::Nothing));
            let inputs = AoInputs {
                depth: d,
                normals: Some(NormalInput::view(n)),
                camera,
                output: o,
                frame: if settings.is_temporal() { frame } else { 0 },
                queue: QueueClass::AsyncCompute,
            };
            let o = techniques.add(&mut g, &inputs, &settings)?;
            g.export_image(
                o,
                ExportState {
                    access: Access::TransferSrc,
                    queue_family: Some(gpu.graphics_queue().family),
                },
            );
            executor.execute(g)?;
        }
        let stats = executor.wait_idle()?.unwrap_or_default();
        let ao: Vec<f32> = out
            .download(Access::TransferSrc)?
            .iter()
            .map(|&b| b as f32 / 255.0)
            .collect();
        if let Some(dir) = &args.save_ao {
            save_ao(&dir.join(format!("{technique}_{quality}.png")), &ao, w, h)?;
        }
        let scores = score(&ao, &gt, &keep, w, h);
        tiles.push((
            technique.to_uppercase(),
            error_tile(
                &ao,
                &gt,
                &keep,
                w,
                vec![quality.to_uppercase(), format!("{:.2} DB", scores.psnr_db)],
            ),
        ));
        results.push(Result1 {
            technique: technique.into(),
            quality: quality.into(),
            scores,
            baseline,
            gpu_ms: Some(stats.total_gpu_ms()),
        });
    }
    if let Some((name, ao)) = &external {
        let scores = score(ao, &gt, &keep, w, h);
        tiles.push((
            "EXTERNAL".into(),
            error_tile(
                ao,
                &gt,
                &keep,
                w,
                vec![name.to_uppercase(), format!("{:.2} DB", scores.psnr_db)],
            ),
        ));
        results.push(Result1 {
            technique: "external".into(),
            quality: name.clone(),
            scores,
            baseline,
            gpu_ms: None,
        });
    }
    scoring.finish_and_clear();
    drop(executor);
    let tile_w = sheet::tile_width(w);
    let rows = sheet::rows_by(tiles);
    let legend = sheet::error_legend(ERROR_FULL, tile_w * 2);
    let error_sheet = args.out.join("error_sheet.png");
    cli::save_image(&error_sheet, sheet::grid(&rows, tile_w, Some(&legend)))?;
    let points: Vec<plot::Point> = results
        .iter()
        .filter_map(|r| {
            r.gpu_ms.map(|gpu_ms| plot::Point {
                technique: r.technique.clone(),
                preset: r.quality.clone(),
                gpu_ms,
                psnr_db: r.scores.psnr_db,
            })
        })
        .collect();
    let plot_path = args.out.join("quality_vs_cost.svg");
    let title = format!(
        "{}: quality against cost at {w}x{h} ({} spp ground truth, {} falloff)",
        scene.name,
        args.spp,
        args.falloff.name()
    );
    vkao::fs::write_bytes_atomically(
        &plot_path,
        plot::svg(&title, &points, baseline.psnr_db).as_bytes(),
    )?;

    if args.json {
        let results: Vec<serde_json::Value> = results
            .iter()
            .map(|r| {
                serde_json::json!({
                    "technique": r.technique,
                    "quality": r.quality,
                    "psnr_db": fixed(r.scores.psnr_db, 3),
                    "mae": fixed(r.scores.mae, 5),
                    "ssim": r.scores.ssim.map(|v| fixed(v, 4)),
                    "gpu_ms": r.gpu_ms.map(|t| fixed(t, 3)),
                    "baseline_psnr_db": fixed(r.baseline.psnr_db, 3),
                    "baseline_mae": fixed(r.baseline.mae, 5),
                })
            })
            .collect();
        let doc = serde_json::json!({
            "scene": scene.name,
            "size": [w, h],
            "spp": args.spp,
            "radius": cli::json_f32(args.radius),
            "falloff": args.falloff.name(),
            "gtao_final_value_power": cli::json_f32(gtao_final_power),
            "overrides": overrides,
            "masked_pixels": masked,
            "ground_truth": {
                "cache": cache.display().to_string(),
                "traced": traced,
            },
            "error_sheet": error_sheet.display().to_string(),
            "quality_vs_cost": plot_path.display().to_string(),
            "results": results,
        });
        // Serialising a `Value` cannot fail: its keys are strings.
        let text = serde_json::to_string_pretty(&doc).unwrap_or_default();
        outln!("{text}")?;
    } else {
        outln!("scene: {}   size: {w}x{h}   spp: {}   radius: {} ({} falloff)   scored pixels: {} (masked silhouettes/sky: {masked})", scene.name, args.spp, args.radius, args.falloff.name(), baseline.pixels)?;
        outln!(
            "gtao calibrated for the {} falloff: final value power {gtao_final_power}{}",
            args.falloff.name(),
            if overrides.is_empty() {
                String::new()
            } else {
                format!("; then --set {}", overrides.join(" "))
            }
        )?;
        outln!(
            "ground truth: {} {}",
            if traced { "traced into" } else { "read from" },
            cache.display()
        )?;
        outln!(
            "trivial answer (visibility 1): PSNR {:.2} dB, MAE {:.4}, SSIM {}",
            baseline.psnr_db,
            baseline.mae,
            ssim_text(baseline.ssim)
        )?;
        outln!(
            "{:<9} {:<10} {:>9} {:>8} {:>7} {:>10} {:>9}",
            "technique",
            "quality",
            "PSNR dB",
            "MAE",
            "SSIM",
            "gain dB",
            "GPU ms"
        )?;
        for r in &results {
            outln!(
                "{:<9} {:<10} {:>9.2} {:>8.4} {:>7} {:>10.2} {:>9}",
                r.technique,
                r.quality,
                r.scores.psnr_db,
                r.scores.mae,
                ssim_text(r.scores.ssim),
                r.scores.psnr_db - r.baseline.psnr_db,
                r.gpu_ms
                    .map(|t| format!("{t:.2}"))
                    .unwrap_or_else(|| "-".into())
            )?;
        }
        outln!(
            "ground truth: {}   error sheet: {}   quality against cost: {}",
            gt_png.display(),
            error_sheet.display(),
            plot_path.display()
        )?;
    }
    Ok(())
}

/// `v` rounded to `decimals` places, as the report has always given it.
fn fixed(v: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    (v * scale).round() / scale
}

fn main() -> ExitCode {
    match args::parse::<Args>("quality") {
        Ok(args) => match args.scene.check() {
            Err(problem) => args::usage_error("quality", problem),
            Ok(()) => cli::exit("quality", run(args)),
        },
        Err(status) => status,
    }
}
