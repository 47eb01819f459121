//! The benchmark: for every technique and preset, the median and spread of
//! per-pass GPU timestamps over N frames after warm-up, each frame's ratio
//! to the floor pass (one R32F fetch, one R8 store per pixel) run just
//! before it, and transient bytes per output pixel; optionally the change
//! against an earlier report and the time at twice the size.
//!
//! cargo run --release --example bench -- --help

#[path = "../common/args.rs"]
mod args;
#[path = "../common/cli.rs"]
#[macro_use]
mod cli;
mod compare;
#[path = "../common/progress.rs"]
mod progress;
#[path = "../common/setup.rs"]
mod setup;

use ash::vk;
use std::collections::BTreeMap;
use std::io::Write as _;
use std::process::ExitCode;
use vkao::ao::{AoInputs, NormalInput, Preset, Techniques};
use vkao::exec::*;
use vkao::gpu::Image;
use vkao::graph::*;
use vkao::shader::interface::floor::binding as floor_slots;

const WARM_UP: u32 = 2;

/// Per-pass GPU times of every technique and preset, as ratios to a floor
/// pass measured just before each frame, and transient bytes per pixel.
#[derive(clap::Parser, Debug)]
#[command(after_help = args::table())]
struct Args {
    /// Output size.
    #[arg(long, value_name = "WxH", default_value = "1920x1080", value_parser = args::size)]
    size: args::Size,
    /// Measured frames per preset, after two warm-up frames.
    #[arg(long, value_name = "N", default_value_t = 10, value_parser = args::frames)]
    frames: u32,
    /// Floor frames before each measured frame; the fastest is its floor.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = args::frames)]
    floor_frames: u32,
    #[command(flatten)]
    lanes: args::LaneArgs,
    /// A built-in scene (room, spheres) or the path of an OBJ file.
    #[arg(long, value_name = "NAME|PATH.obj", default_value = "room")]
    scene: String,
    /// What to measure: all, a technique (every preset), or
    /// technique:preset, several joined by commas.
    #[arg(long, value_name = "SPEC", default_value = "all", value_parser = args::selection)]
    technique: args::Selection,
    /// Also run each preset at twice the width and height, right after
    /// each measured frame, and report the time ratio.
    #[arg(long)]
    scaling: bool,
    /// An earlier `--json` report: print the change per preset and pass.
    #[arg(long, value_name = "BEFORE.json")]
    compare: Option<std::path::PathBuf>,
    /// Print the report as JSON on stdout instead of a table.
    #[arg(long)]
    json: bool,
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
    /// The median over frames of the frame's time over its own floor.
    ratio: f64,
    /// The median of the floors the frames were divided by.
    floor_ms: f64,
    samples: Vec<f64>,
    paired_floor: Vec<f64>,
    passes: Vec<(String, f64)>,
    bytes_per_pixel: f64,
    /// With --scaling: the median over frames of the time at twice the
    /// width and height over the time of the frame just before it.
    scaling_2x: Option<f64>,
}

fn rows_from(
    technique: &str,
    quality: &str,
    stats: &[FrameStats],
    paired_floor: &[f64],
    bytes: u64,
    pixels: f64,
) -> Row {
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
    let samples: Vec<f64> = stats.iter().map(|s| s.total_gpu_ms()).collect();
    let ratio = summary(
        samples
            .iter()
            .zip(paired_floor)
            .map(|(ms, floor)| ms / floor)
            .collect(),
    )
    .0;
    Row {
        technique: technique.into(),
        quality: quality.into(),
        total: summary(samples.clone()),
        ratio,
        floor_ms: summary(paired_floor.to_vec()).0,
        samples,
        paired_floor: paired_floor.to_vec(),
        passes,
        bytes_per_pixel: bytes as f64 / pixels,
        scaling_2x: None,
    }
}

/// Every floor frame of one run. Ratios divide by each frame's own paired
/// floor; the run-wide spread is reported beside them.
struct Floor {
    /// Every measured floor frame's time, in the order measured.
    samples: Vec<f64>,
}

/// The run-wide floor's spread, in milliseconds.
struct FloorSpread {
    min: f64,
    /// The index (n − 1) / 10 of the sorted samples: the floor's noise only
    /// ever adds time and is bimodal (about 8 and 14 ms on lavapipe), so
    /// its low tail holds still between runs while its median jumps; the
    /// 10th percentile rather than the minimum so that one odd sample
    /// cannot set it.
    p10: f64,
    p25: f64,
    median: f64,
    p75: f64,
    max: f64,
}

impl Floor {
    fn spread(&self) -> FloorSpread {
        let mut v = self.samples.clone();
        v.sort_by(|a, b| a.total_cmp(b));
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        FloorSpread {
            min: v[0],
            p10: v[(v.len() - 1) / 10],
            p25: at(0.25),
            median: summary(v.clone()).0,
            p75: at(0.75),
            max: v[v.len() - 1],
        }
    }
}

/// One size's measurement: every chosen preset with the floor interleaved.
struct Run {
    width: u32,
    height: u32,
    floor: Floor,
    rows: Vec<Row>,
}

/// What a frame at one size needs: the camera, the G-buffer it reads and
/// the image it writes.
struct Target {
    camera: vkao::ao::Camera,
    gb: setup::GBuffer,
    out: Image,
}

impl Target {
    fn new(gpu: &vkao::Gpu, scene: &vkao::scene::Scene, (w, h): (u32, u32)) -> vkao::Result<Self> {
        let (camera, ..) = setup::engine_camera(scene, None, None, None, w, h)?;
        let gb = setup::GBuffer::render(gpu, scene, &camera, w, h)?;
        let out = Image::new(
            gpu,
            "ao",
            ImageDesc::new_2d(w, h, vk::Format::R8_UNORM),
            vk::ImageUsageFlags::STORAGE,
        )?;
        Ok(Self { camera, gb, out })
    }

    fn inputs(&self, g: &mut FrameGraph<'_>) -> AoInputs {
        let d = g.import_image(
            "scene depth",
            self.gb.depth.import(Access::ComputeSampledRead),
        );
        let n = g.import_image(
            "scene normals",
            self.gb.normals.import(Access::ComputeSampledRead),
        );
        let o = g.import_image("ao", self.out.import(Access::Nothing));
        AoInputs {
            depth: d,
            normals: Some(NormalInput::view(n)),
            camera: self.camera,
            output: o,
            frame: 0,
            queue: QueueClass::AsyncCompute,
        }
    }
}

/// Every chosen preset at `size` with the floor interleaved, and with
/// `--scaling` every frame followed by the same preset at twice the width
/// and height.
fn measure(
    gpu: &vkao::Gpu,
    args: &Args,
    scene: &vkao::scene::Scene,
    (w, h): (u32, u32),
) -> vkao::Result<Run> {
    let main = Target::new(gpu, scene, (w, h))?;
    let scaled = if args.scaling {
        Some(Target::new(gpu, scene, (w * 2, h * 2))?)
    } else {
        None
    };
    let mut executor = GraphExecutor::new(gpu, args.lanes.lanes)?;
    let pixels = w as f64 * h as f64;

    // The floor: an R32F copy of the depth, fetched once per pixel.
    let depth_r32 = Image::new(
        gpu,
        "floor depth",
        ImageDesc::new_2d(w, h, vk::Format::R32_SFLOAT),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
    )?;
    let values: Vec<u8> = main
        .gb
        .depth_values()?
        .iter()
        .flat_map(|d| d.to_le_bytes())
        .collect();
    depth_r32.upload(&values, Access::Nothing, Access::ComputeSampledRead)?;
    let floor_pipe = ComputePipeline::new(gpu, "floor", &SpecConstants::new())?;
    let mut floor = Floor {
        samples: Vec::new(),
    };
    // A block of floor frames right before every preset frame; the block's
    // fastest frame is that frame's floor (the floor's noise only adds time).
    let mut floor_block = |executor: &mut GraphExecutor, keep: bool| -> vkao::Result<f64> {
        let mut block = Vec::new();
        for _ in 0..args.floor_frames {
            let mut g = FrameGraph::new();
            let d = g.import_image("floor depth", depth_r32.import(Access::ComputeSampledRead));
            let o = g.import_image("ao", main.out.import(Access::Nothing));
            let mut p = g.add_pass("floor", QueueClass::Graphics);
            p.sampled(floor_slots::DEPTH_IN, d);
            let _ = p.storage(floor_slots::FLOOR_OUT, o);
            p.dispatch(&floor_pipe, &[], floor_pipe.groups_for(w, h, 1));
            executor.execute(g)?;
            if let Some(stats) = executor.wait_idle()? {
                block.push(stats.total_gpu_ms());
            }
        }
        if keep {
            floor.samples.extend(&block);
        }
        Ok(block.iter().copied().fold(f64::INFINITY, f64::min))
    };

    let techniques = Techniques::new(gpu);
    // One frame of `s` at `target`; waiting for it keeps frames from
    // overlapping, so a pass's timestamps measure it alone.
    let frame = |executor: &mut GraphExecutor,
                 target: &Target,
                 s: &vkao::ao::AoSettings|
     -> vkao::Result<Option<FrameStats>> {
        let mut g = FrameGraph::new();
        let i = target.inputs(&mut g);
        techniques.add(&mut g, &i, s)?;
        executor.execute(g)?;
        executor.wait_idle()
    };
    let chosen: Vec<&Preset> = Preset::ALL
        .iter()
        .filter(|p| args.technique.0.contains(p))
        .collect();
    let settings: Vec<_> = chosen.iter().map(|p| p.settings()).collect();
    // Round robin: each round runs one frame of every preset, each right
    // after its own floor frames (and, for the scaling check, right before
    // the same preset at twice the size). The machine's speed drifts over
    // seconds (lavapipe shares the CPU with whatever else runs), so only
    // what is measured side by side compares.
    let mut per_preset: Vec<Vec<FrameStats>> = vec![Vec::new(); chosen.len()];
    let mut paired: Vec<Vec<f64>> = vec![Vec::new(); chosen.len()];
    let mut scale_ratios: Vec<Vec<f64>> = vec![Vec::new(); chosen.len()];
    let mut bytes = vec![0u64; chosen.len()];
    let progress = progress::bar(
        "bench",
        u64::from(WARM_UP + args.frames) * settings.len() as u64,
        "frames",
    );
    for round in 0..WARM_UP + args.frames {
        let measured = round >= WARM_UP;
        for (k, s) in settings.iter().enumerate() {
            progress.set_message(format!("{}:{}", chosen[k].technique(), chosen[k].name()));
            progress.inc(1);
            let floor_ms = floor_block(&mut executor, measured)?;
            let Some(stats) = frame(&mut executor, &main, s)? else {
                continue;
            };
            bytes[k] = stats.transient_bytes;
            if let Some(big) = &scaled {
                if let Some(big_stats) = frame(&mut executor, big, s)? {
                    if measured {
                        scale_ratios[k].push(big_stats.total_gpu_ms() / stats.total_gpu_ms());
                    }
                }
            }
            if measured {
                per_preset[k].push(stats);
                paired[k].push(floor_ms);
            }
        }
    }
    progress.finish_and_clear();
    let mut rows = Vec::new();
    for (k, preset) in chosen.iter().enumerate() {
        let mut row = rows_from(
            preset.technique().name(),
            preset.name(),
            &per_preset[k],
            &paired[k],
            bytes[k],
            pixels,
        );
        if !scale_ratios[k].is_empty() {
            row.scaling_2x = Some(summary(scale_ratios[k].clone()).0);
        }
        rows.push(row);
    }
    drop(executor);
    Ok(Run {
        width: w,
        height: h,
        floor,
        rows,
    })
}

/// How `× floor` is computed, as the table and the JSON state it.
const RATIO_FIGURE: &str = "each ratio is the median over frames of the frame's time over the fastest of the floor frames run just before it";

/// Within this of 4× the time for 4× the pixels counts as linear.
const SCALING_TOLERANCE: f64 = 0.4;

fn run(args: Args) -> vkao::Result<()> {
    let before = args.compare.as_deref().map(compare::load).transpose()?;
    let gpu = vkao::Gpu::new(&vkao::GpuConfig::default())?;
    cli::warn_about_cache("bench", &gpu);
    let scene = vkao::scene::load(&args.scene, Default::default())?;
    // Twice each side: 4K from 1080p, after every measured frame.
    let main = measure(&gpu, &args, &scene, args.size.pair())?;

    let report = gpu.validation_log().report();
    let FloorSpread {
        min: fmin,
        p10: floor_ms,
        p25: q1,
        median: fmedian,
        p75: q3,
        max: fmax,
    } = main.floor.spread();
    let (w, h) = (main.width, main.height);
    if args.json {
        let results: Vec<serde_json::Value> = main
            .rows
            .iter()
            .map(|r| {
                let mut row = serde_json::json!({
                    "technique": r.technique,
                    "quality": r.quality,
                    "median_ms": r.total.0,
                    "min_ms": r.total.1,
                    "max_ms": r.total.2,
                    "ratio_to_floor": r.ratio,
                    "floor_ms": r.floor_ms,
                    "bytes_per_pixel": r.bytes_per_pixel,
                    "samples_ms": r.samples,
                    "paired_floor_ms": r.paired_floor,
                    "passes": r.passes.iter().map(|(n, ms)| serde_json::json!({
                        "name": n,
                        "median_ms": ms,
                        "ratio_to_floor": ms / r.floor_ms,
                    })).collect::<Vec<_>>(),
                });
                if let Some(x) = r.scaling_2x {
                    row["scaling_2x"] = x.into();
                }
                row
            })
            .collect();
        let doc = serde_json::json!({
            "device": gpu.info().name,
            "size": [w, h],
            "scene": args.scene,
            "lanes": format!("{:?}", args.lanes.lanes).to_lowercase(),
            "frames": args.frames,
            "floor_ms": floor_ms,
            "floor": {
                "figure": RATIO_FIGURE,
                "p10_ms": floor_ms,
                "median_ms": fmedian,
                "min_ms": fmin,
                "p25_ms": q1,
                "p75_ms": q3,
                "max_ms": fmax,
                "samples": main.floor.samples.len(),
                "per_preset_frame": args.floor_frames,
            },
            "results": results,
            "validation": {
                "enabled": gpu.validation_enabled(),
                "errors": report.errors,
                "warnings": report.warnings,
            },
        });
        outln!("{doc}")?;
    } else {
        outln!(
            "device: {}   size: {w}x{h}   lanes: {:?}   frames: {} (+{WARM_UP} warm-up)",
            gpu.info().name,
            args.lanes.lanes,
            args.frames
        )?;
        outln!(
            "floor pass: {} frames, {} before every preset frame (min {fmin:.3}, 10th percentile {floor_ms:.3}, quartiles {q1:.3}..{q3:.3}, median {fmedian:.3}, max {fmax:.3} ms); {RATIO_FIGURE}",
            main.floor.samples.len(),
            args.floor_frames,
        )?;
        outln!(
            "{:<8} {:<8} {:>10} {:>18} {:>9} {:>8}{}",
            "tech",
            "quality",
            "median ms",
            "min..max ms",
            "× floor",
            "B/pixel",
            if args.scaling { "  2x/1x time" } else { "" }
        )?;
        for r in &main.rows {
            outln!(
                "{:<8} {:<8} {:>10.3} {:>18} {:>9.1} {:>8.2}{}",
                r.technique,
                r.quality,
                r.total.0,
                format!("{:.2}..{:.2}", r.total.1, r.total.2),
                r.ratio,
                r.bytes_per_pixel,
                r.scaling_2x
                    .map(|x| format!(
                        "  {x:>6.2}{}",
                        if (x - 4.0).abs() > SCALING_TOLERANCE {
                            " (not linear)"
                        } else {
                            ""
                        }
                    ))
                    .unwrap_or_default()
            )?;
            for (n, ms) in &r.passes {
                outln!("{:<8} {:<8}   {:<28} {:>8.3} ms", "", "", n, ms)?;
            }
        }
        if args.scaling {
            outln!(
                "scaling: {}x{} vs {w}x{h}, every frame followed by the same preset at twice the size; 4× the pixels should take 4.0 ± {SCALING_TOLERANCE} × the time",
                w * 2,
                h * 2,
            )?;
        }
    }
    if let Some(before) = &before {
        // With --json the comparison goes to stderr, so stdout stays one
        // JSON document that the next --compare can read.
        let text = compare::format(before, &compare::Report::from_run(&main));
        if args.json {
            // Nowhere left to report a stderr that cannot be written.
            let _ = write!(std::io::stderr(), "{text}");
        } else {
            outln!(
                "\ncompared with {}:",
                args.compare
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default()
            )?;
            outln!("{}", text.trim_end())?;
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

/// Refuses what the command line asks for but cannot be measured, before
/// any frame: a --scene that is no scene, a --scaling size past the sides
/// images may have.
fn check(args: &Args) -> Result<(), String> {
    args::SceneArgs {
        scene: args.scene.clone(),
        mesh_as_is: false,
    }
    .check()?;
    let (w, h) = args.size.pair();
    let (w2, h2) = (u64::from(w) * 2, u64::from(h) * 2);
    let most = u64::from(*args::SIDE.end());
    if args.scaling && (w2 > most || h2 > most) {
        return Err(format!(
            "--scaling runs each preset at twice --size {w}x{h}, {w2}x{h2}, and a side may be at most {most}; give a --size of at most {}x{} with --scaling",
            most / 2,
            most / 2
        ));
    }
    Ok(())
}

fn main() -> ExitCode {
    match args::parse::<Args>("bench") {
        Ok(args) => match check(&args) {
            Err(problem) => args::usage_error("bench", problem),
            Ok(()) => cli::exit("bench", run(args)),
        },
        Err(status) => status,
    }
}
