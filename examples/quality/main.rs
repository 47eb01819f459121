//! The quality tool: ray-traced ground-truth AO for a scene (cached on
//! disk), every technique at every preset on the same G-buffer with the same
//! radius, scored against it (PSNR, mean absolute error, SSIM) beside the
//! score of the trivial answer (visibility 1), with an error heatmap each.
//!
//! cargo run --release --example quality -- [--scene NAME|PATH.obj] [--size WxH] [--spp N]
//!     [--radius R] [--eye x,y,z] [--target x,y,z] [--fov-y DEG] [--mesh-as-is]
//!     [--score FILE.png|FILE.exr] [--out DIR] [--falloff hard|quadratic] [--save-ao DIR]
//!     [--set TECHNIQUE.NAME=VALUE]... [--json]
//!
//! GTAO is calibrated to the falloff traced (`AoSettings::calibrate_for`);
//! `--set` overrides apply after that, to every preset of their technique.

#[path = "../common/cli.rs"]
#[macro_use]
mod cli;
#[path = "../common/setup.rs"]
mod setup;

use ash::vk;
use glam::Vec3;
use std::fmt::Write as _;
use std::io::Write as _;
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
use vkao::scene::ObjOptions;

struct Args {
    scene: String,
    width: u32,
    height: u32,
    spp: u32,
    radius: f32,
    eye: Option<Vec3>,
    target: Option<Vec3>,
    fov_y: Option<f32>,
    as_is: bool,
    score_file: Option<PathBuf>,
    out: PathBuf,
    json: bool,
    /// What an occluder at distance t counts within the radius.
    falloff: Falloff,
    /// Where each configuration's AO image goes (16-bit PNG), if anywhere.
    save_ao: Option<PathBuf>,
    /// `--set technique.name=value` overrides, applied to every preset of
    /// that technique, in the order given: for calibration sweeps.
    overrides: Vec<(Technique, String, String)>,
}

fn vec3(flag: &str, v: &str) -> Result<Vec3, String> {
    let p: Vec<f32> = v
        .split(',')
        .map(|s| s.trim().parse())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{flag} '{v}': expected x,y,z"))?;
    match p[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("{flag} '{v}': expected three finite numbers")),
    }
}

/// `gtao.radius_multiplier=1.0` into its technique, name and value; the
/// name and value are checked against the technique's settings here, so a
/// typo fails before any tracing starts.
fn setting_override(spec: &str) -> Result<(Technique, String, String), String> {
    let usage = || {
        format!("--set '{spec}': expected TECHNIQUE.NAME=VALUE, e.g. gtao.radius_multiplier=1.0")
    };
    let (lhs, value) = spec.split_once('=').ok_or_else(usage)?;
    let (technique, name) = lhs.split_once('.').ok_or_else(usage)?;
    let technique: Technique = technique
        .parse()
        .map_err(|e: vkao::Error| format!("--set '{spec}': {e}"))?;
    let mut probe = technique.default_preset().settings();
    probe
        .set(name, value)
        .and_then(|()| probe.validate())
        .map_err(|e| format!("--set '{spec}': {e}"))?;
    Ok((technique, name.into(), value.into()))
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        scene: "room".into(),
        width: 320,
        height: 180,
        spp: 64,
        radius: 0.5,
        eye: None,
        target: None,
        fov_y: None,
        as_is: false,
        score_file: None,
        out: "out/quality".into(),
        json: false,
        falloff: Falloff::Hard,
        save_ao: None,
        overrides: Vec::new(),
    };
    let mut it = cli::args()?.into_iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--scene" => a.scene = value()?,
            // At least one 8x8 SSIM window; at most 64 Mpixels of tracing.
            "--size" => (a.width, a.height) = cli::size("--size", &value()?, 8..=8192)?,
            "--spp" => a.spp = cli::whole("--spp", &value()?, 1..=65536)?,
            "--radius" => a.radius = value()?.parse().ok().filter(|r: &f32| r.is_finite() && *r > 0.0).ok_or("--radius needs a positive number")?,
            "--eye" => a.eye = Some(vec3("--eye", &value()?)?),
            "--target" => a.target = Some(vec3("--target", &value()?)?),
            "--fov-y" => a.fov_y = Some(value()?.parse().ok().filter(|f| (1.0..=170.0).contains(f)).ok_or("--fov-y needs degrees between 1 and 170")?),
            "--mesh-as-is" => a.as_is = true,
            "--score" => a.score_file = Some(value()?.into()),
            "--out" => a.out = value()?.into(),
            "--json" => a.json = true,
            "--falloff" => a.falloff = value()?.parse().map_err(|e: vkao::Error| e.to_string())?,
            "--save-ao" => a.save_ao = Some(value()?.into()),
            "--set" => a.overrides.push(setting_override(&value()?)?),
            "--help" | "-h" => return Err("usage: quality [--scene NAME|PATH.obj] [--size WxH] [--spp N] [--radius R] [--eye x,y,z] [--target x,y,z] [--fov-y DEG] [--mesh-as-is] [--score FILE] [--out DIR] [--falloff hard|quadratic] [--save-ao DIR] [--set TECHNIQUE.NAME=VALUE]... [--json]".into()),
            other => return Err(format!("unknown flag '{other}'; see --help")),
        }
    }
    Ok(a)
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

/// The ground truth from the cache at `path` if it is there, else traced and
/// cached; the flag says whether it was traced.
fn load_or_trace(
    path: &Path,
    trace: impl FnOnce() -> Vec<TracedPixel>,
    count: usize,
) -> vkao::Result<(Vec<TracedPixel>, bool)> {
    const MAGIC: &[u8; 8] = b"VKAOGT1\n";
    if let Ok(bytes) = std::fs::read(path) {
        if bytes.len() == 8 + count * 8 && &bytes[..8] == MAGIC {
            let f =
                |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
            let px = (0..count)
                .map(|i| TracedPixel {
                    visibility: f(8 + i * 8),
                    depth: f(12 + i * 8),
                })
                .collect();
            return Ok((px, false));
        }
    }
    let px = trace();
    let mut bytes = MAGIC.to_vec();
    for p in &px {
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
    vkao::fs::write_bytes_atomically(path, &bytes)?;
    Ok((px, true))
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

fn heatmap(
    path: &Path,
    ao: &[f32],
    truth: &[f32],
    keep: &[bool],
    w: u32,
    h: u32,
) -> vkao::Result<()> {
    let mut img = image::RgbImage::new(w, h);
    for i in 0..ao.len() {
        let rgb = if !keep[i] {
            [20, 30, 90]
        } else {
            // |error| 0 → black, 0.25 → red, 0.5 → yellow, ≥ 0.75 → white.
            let e = ((ao[i] - truth[i]).abs() / 0.25).min(3.0);
            let c = |v: f32| (v.clamp(0.0, 1.0) * 255.0) as u8;
            [c(e), c(e - 1.0), c(e - 2.0)]
        };
        img.put_pixel(i as u32 % w, i as u32 / w, image::Rgb(rgb));
    }
    cli::save_image(path, img)
}

struct Result1 {
    technique: String,
    quality: String,
    scores: Scores,
    baseline: Scores,
    gpu_ms: Option<f64>,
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
    cli::warn_about_cache("quality", &gpu);
    let (w, h) = (args.width, args.height);
    let (camera, eye, target, fov) =
        setup::engine_camera(&scene, args.eye, args.target, args.fov_y, w, h)?;
    // Read the image to score before writing anything: it may live in --out.
    let external = match &args.score_file {
        None => None,
        Some(file) => {
            let img = image::open(file).map_err(|e| vkao::Error::Io {
                what: "reading the image to score",
                path: file.clone(),
                source: std::io::Error::other(e.to_string()),
            })?;
            if (img.width(), img.height()) != (w, h) {
                return Err(vkao::Error::InvalidInput { what: "--score image", problem: format!("it is {}x{}, the ground truth is {w}x{h}; render it at --size {w}x{h} with the same camera (see the headless example's --dump-gbuffer)", img.width(), img.height()) });
            }
            Some((
                file.display().to_string(),
                img.into_rgb32f()
                    .pixels()
                    .map(|p| p.0[0])
                    .collect::<Vec<f32>>(),
            ))
        }
    };
    let gb = setup::GBuffer::render(&gpu, &scene, &camera, w, h)?;
    let depth = gb.depth_values()?;

    let settings = TraceSettings {
        samples: args.spp,
        radius: args.radius,
        seed: 1,
        threads: 0,
        falloff: args.falloff,
    };
    let show_progress = !args.json;
    let progress = |done: usize, rows: usize| {
        if show_progress && (done % 8 == 0 || done == rows) {
            let filled = done * 40 / rows;
            // `eprint!` would panic on a closed stderr; progress nobody
            // sees is no reason to lose the trace.
            let _ = write!(
                std::io::stderr(),
                "\rground truth [{}{}] {:3}%{}",
                "#".repeat(filled),
                " ".repeat(40 - filled),
                done * 100 / rows,
                if done == rows { "\n" } else { "" }
            );
        }
    };
    let cache = args.out.join("cache").join(format!(
        "gt-{:016x}.bin",
        cache_key(&scene.mesh, &camera, (w, h), &settings)
    ));
    let (truth, traced) = load_or_trace(
        &cache,
        || trace_image_with_progress(&Bvh::new(&scene.mesh), &camera, w, h, &settings, &progress),
        (w * h) as usize,
    )?;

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
    let gtao_final_power = GtaoSettings::calibrated_final_power(args.falloff);
    let overrides: Vec<String> = args
        .overrides
        .iter()
        .map(|(t, name, value)| format!("{}.{name}={value}", t.name()))
        .collect();
    for preset in Preset::ALL {
        let (technique, quality) = (preset.technique().name(), preset.name());
        let mut settings = preset.settings();
        settings.set_radius(args.radius);
        settings.calibrate_for(args.falloff);
        for (_, name, value) in args.overrides.iter().filter(|o| o.0 == preset.technique()) {
            settings.set(name, value)?;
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
                normals: Some(NormalInput {
                    image: n,
                    space: NormalSpace::View,
                }),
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
        heatmap(
            &args.out.join(format!("error_{technique}_{quality}.png")),
            &ao,
            &gt,
            &keep,
            w,
            h,
        )?;
        results.push(Result1 {
            technique: technique.into(),
            quality: quality.into(),
            scores: score(&ao, &gt, &keep, w, h),
            baseline,
            gpu_ms: Some(stats.total_gpu_ms()),
        });
    }
    if let Some((name, ao)) = &external {
        heatmap(&args.out.join("error_external.png"), ao, &gt, &keep, w, h)?;
        results.push(Result1 {
            technique: "external".into(),
            quality: name.clone(),
            scores: score(ao, &gt, &keep, w, h),
            baseline,
            gpu_ms: None,
        });
    }
    drop(executor);

    if args.json {
        let mut s = format!("{{\"scene\": {:?}, \"size\": [{w}, {h}], \"spp\": {}, \"radius\": {}, \"falloff\": \"{}\", \"gtao_final_value_power\": {gtao_final_power:?}, \"overrides\": {overrides:?}, \"masked_pixels\": {masked}, \"ground_truth\": {{\"cache\": {:?}, \"traced\": {traced}}}, \"results\": [", scene.name, args.spp, args.radius, args.falloff.name(), cache.display().to_string());
        for (i, r) in results.iter().enumerate() {
            let _ = write!(
                s,
                "{}{{\"technique\": {:?}, \"quality\": {:?}, \"psnr_db\": {:.3}, \"mae\": {:.5}, \"ssim\": {:.4}, \"gpu_ms\": {}, \"baseline_psnr_db\": {:.3}, \"baseline_mae\": {:.5}}}",
                if i > 0 { ", " } else { "" },
                r.technique,
                r.quality,
                r.scores.psnr_db,
                r.scores.mae,
                r.scores.ssim,
                r.gpu_ms.map(|t| format!("{t:.3}")).unwrap_or_else(|| "null".into()),
                r.baseline.psnr_db,
                r.baseline.mae
            );
        }
        s.push_str("]}");
        outln!("{s}")?;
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
            "trivial answer (visibility 1): PSNR {:.2} dB, MAE {:.4}, SSIM {:.3}",
            baseline.psnr_db,
            baseline.mae,
            baseline.ssim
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
                "{:<9} {:<10} {:>9.2} {:>8.4} {:>7.3} {:>10.2} {:>9}",
                r.technique,
                r.quality,
                r.scores.psnr_db,
                r.scores.mae,
                r.scores.ssim,
                r.scores.psnr_db - r.baseline.psnr_db,
                r.gpu_ms
                    .map(|t| format!("{t:.2}"))
                    .unwrap_or_else(|| "-".into())
            )?;
        }
        outln!(
            "ground truth: {}   heatmaps: {}/error_*.png",
            gt_png.display(),
            args.out.display()
        )?;
    }
    Ok(())
}

fn main() -> ExitCode {
    match parse() {
        Ok(args) => cli::exit("quality", run(args)),
        Err(e) => cli::usage_error("quality", e),
    }
}
