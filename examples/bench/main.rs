//! The benchmark: for every technique and preset, the median and spread of
//! per-pass GPU timestamps over N frames after warm-up, the floor pass (one
//! R32F fetch, one R8 store per pixel) measured in the same run, each
//! technique's ratio to it, and transient bytes per output pixel.
//!
//! cargo run --release --example bench -- [--size WxH] [--frames N (1 to 10000)] [--lanes auto|single|split]
//!     [--scene NAME|PATH.obj] [--technique NAME|all] [--json]

#[path = "../common/cli.rs"]
#[macro_use]
mod cli;
#[path = "../common/setup.rs"]
mod setup;

use ash::vk;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::process::ExitCode;
use vkao::ao::{AoInputs, NormalInput, NormalSpace, Preset, Technique, Techniques};
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;

const WARM_UP: u32 = 2;
/// Hours of lavapipe time at 1080p; far from wrapping `WARM_UP + frames`.
const MAX_FRAMES: u32 = 10_000;

struct Args {
    width: u32,
    height: u32,
    frames: u32,
    lanes: LaneMode,
    scene: String,
    technique: String,
    json: bool,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        width: 1920,
        height: 1080,
        frames: 10,
        lanes: LaneMode::Auto,
        scene: "room".into(),
        technique: "all".into(),
        json: false,
    };
    let mut it = cli::args()?.into_iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--size" => (a.width, a.height) = cli::size("--size", &value()?, 1..=16384)?,
            "--frames" => a.frames = cli::whole("--frames", &value()?, 1..=MAX_FRAMES)?,
            "--lanes" => a.lanes = value()?.parse().map_err(|e: vkao::Error| e.to_string())?,
            "--scene" => a.scene = value()?,
            "--technique" => {
                a.technique = value()?;
                if a.technique != "all" {
                    a.technique
                        .parse::<Technique>()
                        .map_err(|e| format!("{e} (or all)"))?;
                }
            }
            "--json" => a.json = true,
            "--help" | "-h" => return Err("usage: bench [--size WxH] [--frames N (1 to 10000)] [--lanes auto|single|split] [--scene NAME|PATH.obj] [--technique ssao|hbao|gtao|cacao|all] [--json]".into()),
            other => return Err(format!("unknown flag '{other}'; see --help")),
        }
    }
    Ok(a)
}

/// Median and (min, max) of samples.
fn summary(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        return (0.0, 0.0, 0.0);
    }
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (median, v[0], v[n - 1])
}

struct Row {
    technique: String,
    quality: String,
    total: (f64, f64, f64),
    passes: Vec<(String, f64)>,
    bytes_per_pixel: f64,
}

/// Runs `frames` frames of `build` after warm-up and collects per-pass times.
fn measure(
    executor: &mut GraphExecutor,
    frames: u32,
    mut build: impl FnMut(&mut FrameGraph<'_>) -> vkao::Result<()>,
) -> vkao::Result<(Vec<FrameStats>, u64)> {
    let mut stats = Vec::new();
    let mut bytes = 0;
    for frame in 0..WARM_UP + frames {
        let mut g = FrameGraph::new();
        build(&mut g)?;
        executor.execute(g)?;
        // Waiting each frame keeps frames from overlapping, so a pass's
        // timestamps measure it alone.
        if let Some(s) = executor.wait_idle()? {
            bytes = s.transient_bytes;
            if frame >= WARM_UP {
                stats.push(s);
            }
        }
    }
    Ok((stats, bytes))
}

fn rows_from(technique: &str, quality: &str, stats: &[FrameStats], bytes: u64, pixels: f64) -> Row {
    let mut per_pass: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut order = Vec::new();
    for s in stats {
        for p in &s.passes {
            if !per_pass.contains_key(&p.name) {
                order.push(p.name.clone());
            }
            per_pass
                .entry(p.name.clone())
                .or_default()
                .push(p.gpu_ms.unwrap_or(0.0));
        }
    }
    let passes = order
        .iter()
        .map(|n| (n.clone(), summary(per_pass[n].clone()).0))
        .collect();
    Row {
        technique: technique.into(),
        quality: quality.into(),
        total: summary(stats.iter().map(|s| s.total_gpu_ms()).collect()),
        passes,
        bytes_per_pixel: bytes as f64 / pixels,
    }
}

fn run(args: Args) -> vkao::Result<()> {
    let gpu = vkao::Gpu::new(&vkao::GpuConfig::default())?;
    cli::warn_about_cache("bench", &gpu);
    let (w, h) = (args.width, args.height);
    let scene = vkao::scene::load(&args.scene, Default::default())?;
    let (camera, ..) = setup::engine_camera(&scene, None, None, None, w, h)?;
    let gb = setup::GBuffer::render(&gpu, &scene, &camera, w, h)?;
    let out = Image::new(
        &gpu,
        "ao",
        ImageDesc::new_2d(w, h, vk::Format::R8_UNORM),
        vk::ImageUsageFlags::STORAGE,
    )?;
    let mut executor = GraphExecutor::new(&gpu, args.lanes)?;
    let pixels = w as f64 * h as f64;

    // The floor: an R32F copy of the depth, fetched once per pixel.
    let depth_r32 = Image::new(
        &gpu,
        "floor depth",
        ImageDesc::new_2d(w, h, vk::Format::R32_SFLOAT),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
    )?;
    let values: Vec<u8> = gb
        .depth_values()?
        .iter()
        .flat_map(|d| d.to_le_bytes())
        .collect();
    depth_r32.upload(&values, Access::Nothing, Access::ComputeSampledRead)?;
    let floor = ComputePipeline::new(&gpu, "floor", &SpecConstants::new())?;
    let (floor_stats, _) = measure(&mut executor, args.frames, |g| {
        let d = g.import_image("floor depth", depth_r32.import(Access::ComputeSampledRead));
        let o = g.import_image("ao", out.import(Access::Nothing));
        let pipe = floor.clone();
        let mut p = g.add_pass("floor", QueueClass::Graphics);
        p.read(d, Access::ComputeSampledRead);
        let o = p.write(o, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            ctx.dispatch(
                &pipe,
                &[Binding::sampled(0, d), Binding::storage(1, o)],
                &[],
                pipe.groups_for(w, h, 1),
            )
        });
        Ok(())
    })?;
    let floor_ms = summary(floor_stats.iter().map(|s| s.total_gpu_ms()).collect());

    let techniques = Techniques::new(&gpu);
    let mut rows = Vec::new();
    let inputs = |g: &mut FrameGraph<'_>| {
        let d = g.import_image("scene depth", gb.depth.import(Access::ComputeSampledRead));
        let n = g.import_image(
            "scene normals",
            gb.normals.import(Access::ComputeSampledRead),
        );
        let o = g.import_image("ao", out.import(Access::Nothing));
        AoInputs {
            depth: d,
            normals: Some(NormalInput {
                image: n,
                space: NormalSpace::View,
            }),
            camera,
            output: o,
            frame: 0,
            queue: QueueClass::AsyncCompute,
        }
    };
    let chosen = Preset::ALL
        .iter()
        .filter(|p| args.technique == "all" || args.technique == p.technique().name());
    for preset in chosen {
        let settings = preset.settings();
        let (stats, bytes) = measure(&mut executor, args.frames, |g| {
            let i = inputs(g);
            techniques.add(g, &i, &settings).map(|_| ())
        })?;
        rows.push(rows_from(
            preset.technique().name(),
            preset.name(),
            &stats,
            bytes,
            pixels,
        ));
    }
    drop(executor);

    let report = gpu.validation_log().report();
    if args.json {
        let mut s = format!("{{\"device\": {:?}, \"size\": [{w}, {h}], \"lanes\": \"{}\", \"frames\": {}, \"floor_ms\": {:.4}, \"results\": [", gpu.info().name, format!("{:?}", args.lanes).to_lowercase(), args.frames, floor_ms.0);
        for (i, r) in rows.iter().enumerate() {
            let passes: Vec<String> = r
                .passes
                .iter()
                .map(|(n, ms)| format!("{{\"name\": {n:?}, \"median_ms\": {ms:.4}}}"))
                .collect();
            let _ = write!(s, "{}{{\"technique\": {:?}, \"quality\": {:?}, \"median_ms\": {:.4}, \"min_ms\": {:.4}, \"max_ms\": {:.4}, \"ratio_to_floor\": {:.2}, \"bytes_per_pixel\": {:.3}, \"passes\": [{}]}}", if i > 0 { ", " } else { "" }, r.technique, r.quality, r.total.0, r.total.1, r.total.2, r.total.0 / floor_ms.0, r.bytes_per_pixel, passes.join(", "));
        }
        let _ = write!(
            s,
            "], \"validation\": {{\"enabled\": {}, \"errors\": {}, \"warnings\": {}}}}}",
            gpu.validation_enabled(),
            report.errors,
            report.warnings
        );
        outln!("{s}")?;
    } else {
        outln!(
            "device: {}   size: {w}x{h}   lanes: {:?}   frames: {} (+{WARM_UP} warm-up)",
            gpu.info().name,
            args.lanes,
            args.frames
        )?;
        outln!(
            "floor pass: median {:.3} ms (min {:.3}, max {:.3})",
            floor_ms.0,
            floor_ms.1,
            floor_ms.2
        )?;
        outln!(
            "{:<8} {:<8} {:>10} {:>18} {:>9} {:>8}",
            "tech",
            "quality",
            "median ms",
            "min..max ms",
            "× floor",
            "B/pixel"
        )?;
        for r in &rows {
            outln!(
                "{:<8} {:<8} {:>10.3} {:>18} {:>9.1} {:>8.2}",
                r.technique,
                r.quality,
                r.total.0,
                format!("{:.2}..{:.2}", r.total.1, r.total.2),
                r.total.0 / floor_ms.0,
                r.bytes_per_pixel
            )?;
            for (n, ms) in &r.passes {
                outln!("{:<8} {:<8}   {:<28} {:>8.3} ms", "", "", n, ms)?;
            }
        }
    }
    if !report.is_clean() {
        cli::complain("bench", format_args!("validation messages:\n{report}"));
        return Err(vkao::Error::InvalidInput {
            what: "run",
            problem: "the validation layer reported problems".into(),
        });
    }
    Ok(())
}

fn main() -> ExitCode {
    match parse() {
        Ok(args) => cli::exit("bench", run(args)),
        Err(e) => cli::usage_error("bench", e),
    }
}
