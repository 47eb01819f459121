use super::support::*;
use super::{Options, Report};
use crate::ao::*;
use crate::exec::*;
use crate::exec::{ComputePipeline, SpecConstants};
use crate::gpu::Image;
use crate::graph::*;
use crate::reference::cacao as rc;
use crate::reference::cacao::f16_round;
use crate::reference::gtao as rg;
use crate::reference::normals::{decode_normal, DepthView, NormalEncoding};
use crate::reference::ssao::{unorm8, NormalBuffer};
use crate::shader::ShaderUse;
use crate::Gpu;
use ash::vk;
use glam::Vec3;
use serde_json::json;
use std::cell::RefCell;
use std::fmt::Write as _;

/// Odd on purpose: ragged 2×2 de-interleave, 8×8 blocks and workgroups.
const W: u32 = 67;
const H: u32 = 45;
const UNIT: f32 = 1.0 / 255.0;

/// One image compared with its reference.
struct Comparison {
    compared: String,
    max: f32,
    mean: f32,
    /// Bound on the mean error.
    tol_mean: f32,
    bound: Bound,
    /// Share of texels whose error exceeds the outlier threshold (0 unless
    /// the bound is `Outliers`).
    outlier_share: f32,
    /// The modules the run that produced the compared image dispatched.
    modules: Vec<ShaderUse>,
}

/// What bounds the large errors of a comparison.
#[derive(Clone, Copy)]
enum Bound {
    /// Every texel's error.
    Max(f32),
    /// At most `share` of the texels may be off by more than `over`: where
    /// a CPU chain is run from scratch, a few texels at depth discontinuities
    /// take the other side of an edge test (the GPU stores R16F rounded
    /// towards zero, which Vulkan allows) and differ by far more.
    Outliers { over: f32, share: f32 },
    /// Only the mean: raster silhouettes, where the pixel centre's ray and
    /// the rasterised triangle legitimately disagree.
    MeanOnly,
}

impl Comparison {
    /// Per-texel errors `err(got, want)`; a non-finite error counts as infinite.
    fn new(
        compared: impl Into<String>,
        got: &[f32],
        want: &[f32],
        err: impl Fn(f32, f32) -> f32,
        tol_mean: f32,
        bound: Bound,
    ) -> Self {
        assert_eq!(got.len(), want.len(), "compared images differ in size");
        let errors: Vec<f32> = got
            .iter()
            .zip(want)
            .map(|(&g, &w)| {
                let e = err(g, w);
                if e.is_finite() {
                    e
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let n = errors.len().max(1) as f32;
        let outlier_share = match bound {
            Bound::Outliers { over, .. } => errors.iter().filter(|&&e| e > over).count() as f32 / n,
            _ => 0.0,
        };
        Comparison {
            compared: compared.into(),
            max: errors.iter().copied().fold(0.0, f32::max),
            mean: errors.iter().sum::<f32>() / n,
            tol_mean,
            bound,
            outlier_share,
            modules: LAST_RUN.with(|r| r.borrow().clone()),
        }
    }

    /// Absolute difference of visibility-like values.
    fn abs(
        compared: impl Into<String>,
        got: &[f32],
        want: &[f32],
        tol_mean: f32,
        bound: Bound,
    ) -> Self {
        Self::new(compared, got, want, abs_err, tol_mean, bound)
    }

    fn pass(&self) -> bool {
        self.mean <= self.tol_mean
            && match self.bound {
                Bound::Max(t) => self.max <= t,
                Bound::Outliers { share, .. } => self.outlier_share <= share,
                Bound::MeanOnly => true,
            }
    }

    fn bound_text(&self) -> String {
        match self.bound {
            Bound::Max(t) => format!("max ≤ {t:.3e}"),
            Bound::Outliers { over, share } => format!(
                "{:.2}% over {over:.3e} (≤ {:.2}%)",
                self.outlier_share * 100.0,
                share * 100.0
            ),
            Bound::MeanOnly => "max unbounded".into(),
        }
    }

    fn bound_json(&self) -> serde_json::Value {
        match self.bound {
            Bound::Max(t) => json!({"max": json_num(t)}),
            Bound::Outliers { over, share } => json!({
                "over": json_num(over),
                "allowed_share": json_num(share),
                "share": json_num(self.outlier_share),
            }),
            Bound::MeanOnly => serde_json::Value::Null,
        }
    }
}

/// One f16 ulp, relative: GPUs may round float-to-half either way.
const F16_ULP: f32 = 1.0 / 1024.0;

fn abs_err(a: f32, b: f32) -> f32 {
    if a == b {
        0.0
    } else {
        (a - b).abs()
    }
}

/// Relative difference of distances; equal infinities (sky) agree.
fn rel_err(a: f32, b: f32) -> f32 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs().max(1e-6)
    }
}

struct Case {
    name: &'static str,
    run: fn(&Gpu) -> Vec<Comparison>,
}

const CASES: &[Case] = &[
    Case {
        name: "linearize",
        run: linearize,
    },
    Case {
        name: "graph kernels and floor",
        run: kernels,
    },
    Case {
        name: "engine lighting (the examples')",
        run: engine_lighting,
    },
    Case {
        name: "gbuffer raster",
        run: gbuffer,
    },
    Case {
        name: "ssao",
        run: ssao,
    },
    Case {
        name: "hbao",
        run: hbao,
    },
    Case {
        name: "hbao deinterleaved",
        run: hbao_deinterleaved,
    },
    Case {
        name: "gtao",
        run: gtao,
    },
    Case {
        name: "gtao bent normals",
        run: gtao_bent,
    },
    Case {
        name: "gtao temporal",
        run: gtao_temporal,
    },
    Case {
        name: "gtao adaptive",
        run: gtao_adaptive,
    },
    Case {
        name: "cacao",
        run: cacao,
    },
    Case {
        name: "cacao half resolution",
        run: cacao_half,
    },
    Case {
        name: "cacao de-interleave round trip",
        run: cacao_round_trip,
    },
];

// ---------------------------------------------------------------- inputs

/// A seeded view of the test scene: hardware depth and view-space normals.
struct Input {
    camera: Camera,
    hw: Vec<f32>,
    view_normals: Vec<Vec3>,
    depth: Image,
}

fn input(gpu: &Gpu, seed: u64) -> Input {
    let camera = test_camera(W, H);
    let (hw, world) = TestScene::new(seed).render(&camera, W, H);
    let m = camera.normal_matrix();
    let view_normals = world
        .iter()
        .map(|n| {
            if n.length() > 0.0 {
                (m * *n).normalize()
            } else {
                *n
            }
        })
        .collect();
    let depth = d32_depth(gpu, &hw, W, H);
    Input {
        camera,
        hw,
        view_normals,
        depth,
    }
}

impl Input {
    fn view(&self) -> DepthView<'_> {
        DepthView {
            camera: &self.camera,
            depth: &self.hw,
            width: W,
            height: H,
        }
    }
}

/// HBAO's CPU horizon pass as the GPU stores it (16-bit float occlusion).
fn hbao_raw(inp: &Input, normals: Option<&Normals>, s: &HbaoSettings) -> Vec<f32> {
    let nb = normals.map(|n| n.buffer());
    crate::reference::hbao::hbao(&inp.view(), nb.as_ref(), s)
        .iter()
        .map(|&v| f16_round(v))
        .collect()
}

/// HBAO's CPU blur (x into R8, then y) of `raw`, visibility as `format`
/// stores it. The GPU's blur reads 16-bit view distances; the reference's
/// are exact, which the bounds absorb.
fn hbao_blurred(inp: &Input, raw: &[f32], s: &HbaoSettings, format: vk::Format) -> Vec<f32> {
    let view = inp.view();
    let bx: Vec<f32> = crate::reference::hbao::blur(&view, raw, 0, s.blur_sharpness)
        .iter()
        .map(|&v| unorm8(v))
        .collect();
    crate::reference::hbao::blur(&view, &bx, 1, s.blur_sharpness)
        .iter()
        .map(|&v| stored(format, 1.0 - v))
        .collect()
}

/// Engine normals as RGBA16F view-space texels: the image and what the
/// shader reads back from it.
struct Normals {
    image: Image,
    texels: Vec<[f32; 4]>,
}

impl Normals {
    fn new(gpu: &Gpu, inp: &Input) -> Self {
        let mut bytes = Vec::new();
        let mut texels = Vec::new();
        for n in &inp.view_normals {
            let h = [n.x, n.y, n.z, 0.0].map(f32_to_f16);
            bytes.extend(h.iter().flat_map(|v| v.to_le_bytes()));
            texels.push(h.map(f16_to_f32));
        }
        let image = Image::new(
            gpu,
            "normals",
            ImageDesc::new_2d(W, H, vk::Format::R16G16B16A16_SFLOAT),
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        )
        .unwrap();
        image
            .upload(&bytes, Access::Nothing, Access::ComputeSampledRead)
            .unwrap();
        Normals { image, texels }
    }

    fn buffer(&self) -> NormalBuffer<'_> {
        NormalBuffer {
            texels: &self.texels,
            encoding: NormalEncoding::Raw,
            world_to_view: None,
        }
    }
}

/// The AO inputs of a graph: depth, optional engine normals, the output.
fn ao_inputs(
    g: &mut FrameGraph<'_>,
    inp: &Input,
    normals: Option<&Normals>,
    out: &Image,
    frame: u32,
) -> AoInputs {
    let mut i = depth_only_inputs(g, &inp.depth, out, inp.camera, frame);
    i.normals = normals.map(|n| NormalInput {
        image: g.import_image("normals", n.image.import(Access::ComputeSampledRead)),
        space: NormalSpace::View,
    });
    i
}

/// The three output formats, each selecting its own store variant.
const OUTPUT_FORMATS: [vk::Format; 3] = [
    vk::Format::R8_UNORM,
    vk::Format::R16_SFLOAT,
    vk::Format::R8G8B8A8_UNORM,
];

fn output_image(gpu: &Gpu, w: u32, h: u32, format: vk::Format) -> Image {
    Image::new(
        gpu,
        "ao",
        ImageDesc::new_2d(w, h, format),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap()
}

/// What a store of `v` into `format` keeps.
fn stored(format: vk::Format, v: f32) -> f32 {
    if format == vk::Format::R16_SFLOAT {
        rc::f16_round(v)
    } else {
        unorm8(v)
    }
}

/// Channel `channel` of every texel of a readback, as floats.
fn channel(bytes: &[u8], format: vk::Format, channel: usize) -> Vec<f32> {
    match format {
        vk::Format::R8_UNORM | vk::Format::R8G8_UNORM | vk::Format::R8G8B8A8_UNORM => {
            let n = match format {
                vk::Format::R8_UNORM => 1,
                vk::Format::R8G8_UNORM => 2,
                _ => 4,
            };
            bytes
                .chunks_exact(n)
                .map(|c| c[channel] as f32 / 255.0)
                .collect()
        }
        vk::Format::R16_SFLOAT => bytes
            .chunks_exact(2)
            .map(|c| f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
            .collect(),
        vk::Format::R16G16_SFLOAT => bytes
            .chunks_exact(4)
            .map(|c| f16_to_f32(u16::from_le_bytes([c[channel * 2], c[channel * 2 + 1]])))
            .collect(),
        vk::Format::R16G16B16A16_SFLOAT => bytes
            .chunks_exact(8)
            .map(|c| f16_to_f32(u16::from_le_bytes([c[channel * 2], c[channel * 2 + 1]])))
            .collect(),
        vk::Format::R32_SFLOAT | vk::Format::D32_SFLOAT => bytes_f32(bytes),
        other => panic!("no decoder for {other:?}"),
    }
}

/// The visibility an AO output image holds (alpha for RGBA8).
fn visibility(out: &Image) -> Vec<f32> {
    let format = out.desc().format;
    let c = if format == vk::Format::R8G8B8A8_UNORM {
        3
    } else {
        0
    };
    channel(&out.download(Access::TransferSrc).unwrap(), format, c)
}

/// A readback image for (mip 0 of) `handle`, filled by a copy in `g`.
fn grab(gpu: &Gpu, g: &mut FrameGraph<'_>, handle: ImageHandle) -> Image {
    let d = g
        .image_desc(handle)
        .expect("grab: not an image of this graph");
    let img = Image::new(
        gpu,
        "readback",
        ImageDesc::new_2d(d.extent.width, d.extent.height, d.format).with_layers(d.array_layers),
        vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    copy_out(g, handle, &img);
    img
}

thread_local! {
    /// What the latest run dispatched; each comparison made after a run is
    /// attributed to exactly these modules.
    static LAST_RUN: RefCell<Vec<ShaderUse>> = const { RefCell::new(Vec::new()) };
}

/// Records, as the latest run, what was dispatched since `before` (a
/// snapshot of `Gpu::shader_uses`).
fn end_run(gpu: &Gpu, before: &[ShaderUse]) {
    let used = gpu
        .shaders()
        .uses()
        .into_iter()
        .filter(|u| {
            !before.iter().any(|b| {
                b.module == u.module && b.specialization == u.specialization && b.count == u.count
            })
        })
        .collect();
    LAST_RUN.with(|r| *r.borrow_mut() = used);
}

fn execute(gpu: &Gpu, g: FrameGraph<'_>) {
    let before = gpu.shaders().uses();
    let mut ex = GraphExecutor::new(gpu, LaneMode::Auto).unwrap();
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    end_run(gpu, &before);
}

fn format_name(f: vk::Format) -> &'static str {
    match f {
        vk::Format::R8_UNORM => "r8",
        vk::Format::R16_SFLOAT => "r16f",
        vk::Format::R8G8B8A8_UNORM => "rgba8 alpha",
        _ => "other",
    }
}

fn normals_name(n: bool) -> &'static str {
    if n {
        "engine normals"
    } else {
        "normals from depth"
    }
}

// ---------------------------------------------------------------- cases

fn linearize(gpu: &Gpu) -> Vec<Comparison> {
    let inp = input(gpu, 1);
    let lin = Linearize::new(gpu).unwrap();
    let want = crate::reference::linearize_depth(&inp.camera, &inp.hw, W, H);
    [vk::Format::R32_SFLOAT, vk::Format::R16_SFLOAT]
        .into_iter()
        .map(|f| {
            let mut g = FrameGraph::new();
            let d = g.import_image("depth", inp.depth.import(Access::ComputeSampledRead));
            let l = lin
                .add(&mut g, &inp.camera, d, f, QueueClass::Graphics)
                .unwrap();
            let img = grab(gpu, &mut g, l);
            execute(gpu, g);
            let got = channel(&img.download(Access::TransferSrc).unwrap(), f, 0);
            // R16F keeps 11 significant bits, rounded either way.
            let (tol_mean, tol_max) = if f == vk::Format::R16_SFLOAT {
                (F16_ULP / 2.0, F16_ULP)
            } else {
                (1e-6, 1e-5)
            };
            Comparison::new(
                format!("linear depth, {f:?}, relative"),
                &got,
                &want,
                rel_err,
                tol_mean,
                Bound::Max(tol_max),
            )
        })
        .collect()
}

/// One dispatch of `module` over W×H: `sources` sampled at bindings 0..n,
/// the R32F or R8 result stored at binding n.
fn one_pass(
    gpu: &Gpu,
    module: &str,
    spec: &SpecConstants,
    sources: &[&Image],
    out_format: vk::Format,
    push: Vec<u8>,
) -> Vec<f32> {
    let pipe = ComputePipeline::new(gpu, module, spec).unwrap();
    let out = output_image(gpu, W, H, out_format);
    let mut g = FrameGraph::new();
    let srcs: Vec<ImageHandle> = sources
        .iter()
        .map(|s| g.import_image("source", s.import(Access::ComputeSampledRead)))
        .collect();
    let o = g.import_image("result", out.import(Access::Nothing));
    let mut p = g.add_pass(module, QueueClass::Graphics);
    for s in &srcs {
        p.read(*s, Access::ComputeSampledRead);
    }
    let o = p.write(o, Access::ComputeStorageWrite);
    p.record(move |ctx| {
        let mut b: Vec<Binding> = srcs
            .iter()
            .enumerate()
            .map(|(i, s)| Binding::sampled(i as u32, *s))
            .collect();
        b.push(Binding::storage(srcs.len() as u32, o));
        ctx.dispatch(&pipe, &b, &push, pipe.groups_for(W, H, 1))
    });
    export_for_readback(&mut g, o);
    execute(gpu, g);
    channel(&out.download(Access::TransferSrc).unwrap(), out_format, 0)
}

fn floats(v: &[f32]) -> Vec<u8> {
    f32_bytes(v)
}

fn kernels(gpu: &Gpu) -> Vec<Comparison> {
    let a = random_f32(11, (W * H) as usize, -4.0, 4.0);
    let b = random_f32(12, (W * H) as usize, -4.0, 4.0);
    let ia = r32f_input(gpu, "a", W, H, &a);
    let ib = r32f_input(gpu, "b", W, H, &b);
    let affine = one_pass(
        gpu,
        "test_affine",
        &SpecConstants::new(),
        &[&ia],
        vk::Format::R32_SFLOAT,
        floats(&[2.5, -1.0]),
    );
    let want_affine: Vec<f32> = a.iter().map(|v| 2.5 * v - 1.0).collect();
    let mut rows = vec![Comparison::abs(
        "2.5·a − 1",
        &affine,
        &want_affine,
        1e-6,
        Bound::Max(1e-5),
    )];
    let combine = one_pass(
        gpu,
        "test_combine",
        &SpecConstants::new().f32(0, 0.75),
        &[&ia, &ib],
        vk::Format::R32_SFLOAT,
        floats(&[0.5, -2.0]),
    );
    let want_combine: Vec<f32> = a
        .iter()
        .zip(&b)
        .map(|(x, y)| 0.5 * x - 2.0 * y + 0.75)
        .collect();
    rows.push(Comparison::abs(
        "0.5·a − 2·b + EXTRA (spec constant 0.75)",
        &combine,
        &want_combine,
        1e-6,
        Bound::Max(1e-5),
    ));
    let depth = random_f32(13, (W * H) as usize, 0.0, 3.0);
    let idepth = r32f_input(gpu, "depth", W, H, &depth);
    let floor = one_pass(
        gpu,
        "floor",
        &SpecConstants::new(),
        &[&idepth],
        vk::Format::R8_UNORM,
        Vec::new(),
    );
    let want_floor: Vec<f32> = depth.iter().map(|d| unorm8(d.fract())).collect();
    rows.push(Comparison::abs(
        "fract(depth) as R8",
        &floor,
        &want_floor,
        0.01 * UNIT,
        Bound::Max(UNIT),
    ));
    rows
}

fn engine_lighting(gpu: &Gpu) -> Vec<Comparison> {
    let inp = input(gpu, 5);
    let normals = Normals::new(gpu, &inp);
    let ao_values: Vec<u8> = random_f32(6, (W * H) as usize, 0.0, 1.0)
        .iter()
        .map(|v| (v * 255.0).round() as u8)
        .collect();
    let ao = Image::new(
        gpu,
        "ao",
        ImageDesc::new_2d(W, H, vk::Format::R8_UNORM),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
    )
    .unwrap();
    ao.upload(&ao_values, Access::Nothing, Access::ComputeSampledRead)
        .unwrap();
    let (to_light, albedo, ambient, sky) = (
        Vec3::new(0.3, 0.8, 0.5),
        Vec3::new(0.9, 0.7, 0.5),
        0.6,
        Vec3::new(0.2, 0.3, 0.4),
    );
    // The left third shows the AO alone.
    let split = (W / 3) as f32;
    let push = floats(&[
        to_light.x, to_light.y, to_light.z, split, albedo.x, albedo.y, albedo.z, ambient, sky.x,
        sky.y, sky.z, 0.0,
    ]);
    let got = one_pass(
        gpu,
        "engine_lighting",
        &SpecConstants::new(),
        &[&normals.image, &ao],
        vk::Format::R8G8B8A8_UNORM,
        push,
    );
    let want: Vec<f32> = normals
        .texels
        .iter()
        .zip(&ao_values)
        .enumerate()
        .map(|(i, (t, &a))| {
            let n = Vec3::new(t[0], t[1], t[2]);
            if n.length_squared() < 1e-6 {
                return unorm8(sky.x);
            }
            let a = a as f32 / 255.0;
            if ((i as u32 % W) as f32) < split {
                return unorm8(a);
            }
            let direct = n.normalize().dot(to_light.normalize()).max(0.0);
            unorm8(albedo.x * (ambient * a + (1.0 - ambient) * direct))
        })
        .collect();
    vec![Comparison::abs(
        "lit red channel, AO alone left of the split",
        &got,
        &want,
        0.1 * UNIT,
        Bound::Max(UNIT),
    )]
}

fn gbuffer(gpu: &Gpu) -> Vec<Comparison> {
    use crate::reference::raytrace::Bvh;
    use crate::scene::gbuffer::GBufferPass;
    let (w, h) = (W, H);
    let pass = GBufferPass::new(gpu).unwrap();
    let scene = crate::scene::builtin("room").unwrap();
    let buffers = pass.upload(&scene.mesh).unwrap();
    let mut proj = glam::Mat4::perspective_rh(1.0, w as f32 / h as f32, 0.1, 100.0);
    proj.y_axis.y = -proj.y_axis.y;
    let view = glam::Mat4::look_at_rh(scene.camera.eye, scene.camera.target, Vec3::Y);
    let camera = Camera::from_projection(proj)
        .unwrap()
        .with_view(view)
        .unwrap();
    let depth = Image::new(
        gpu,
        "depth",
        ImageDesc::new_2d(w, h, vk::Format::D32_SFLOAT),
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    let normals = Image::new(
        gpu,
        "normals",
        ImageDesc::new_2d(w, h, vk::Format::R16G16B16A16_SFLOAT),
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    let mut g = FrameGraph::new();
    let d = g.import_image("depth", depth.import(Access::Nothing));
    let n = g.import_image("normals", normals.import(Access::Nothing));
    let (d, n) = pass
        .add(&mut g, &buffers, &camera, d, n, NormalSpace::World)
        .unwrap();
    export_for_readback(&mut g, d);
    export_for_readback(&mut g, n);
    execute(gpu, g);
    let hw = bytes_f32(&depth.download(Access::TransferSrc).unwrap());
    let bytes = normals.download(Access::TransferSrc).unwrap();
    let texels: Vec<[f32; 4]> = bytes
        .chunks_exact(8)
        .map(|c| [0, 2, 4, 6].map(|o| f16_to_f32(u16::from_le_bytes([c[o], c[o + 1]]))))
        .collect();

    // The reference: primary rays through each pixel centre.
    let bvh = Bvh::new(&scene.mesh);
    let inv_view = camera.view().inverse();
    let eye = inv_view.transform_point3(Vec3::ZERO);
    let (mut got_z, mut want_z, mut normal_err) = (Vec::new(), Vec::new(), Vec::new());
    for y in 0..h {
        for x in 0..w {
            let (nx, ny) = Camera::pixel_ndc(x, y, w, h);
            let dir_view = camera.view_from_ndc(nx, ny, camera.forward_sign());
            let dir = inv_view.transform_vector3(dir_view).normalize();
            let i = (y * w + x) as usize;
            let z = camera.linear_depth(nx, ny, hw[i]);
            match bvh.hit(eye, dir, 1e-4, f32::INFINITY) {
                Some((t, normal)) => {
                    got_z.push(z);
                    // dir_view has unit view-axis length, so the hit's view depth is t / |dir_view|.
                    want_z.push(t / dir_view.length());
                    // The pass turns normals towards the camera; so does this.
                    let toward_eye = if normal.dot(dir) > 0.0 {
                        -normal
                    } else {
                        normal
                    };
                    let n = decode_normal(NormalEncoding::Raw, texels[i]);
                    normal_err.push(1.0 - n.dot(toward_eye));
                }
                None => {
                    got_z.push(if camera.is_sky(hw[i]) { 0.0 } else { 1.0 });
                    want_z.push(0.0);
                    normal_err.push(0.0);
                }
            }
        }
    }
    let zeros = vec![0.0; normal_err.len()];
    vec![
        Comparison::new(
            "view depth vs primary rays, relative",
            &got_z,
            &want_z,
            rel_err,
            0.01,
            Bound::MeanOnly,
        ),
        Comparison::new(
            "world normal vs the primary-ray hit normal facing the eye, 1 − cos",
            &normal_err,
            &zeros,
            abs_err,
            0.01,
            Bound::MeanOnly,
        ),
    ]
}

fn ssao(gpu: &Gpu) -> Vec<Comparison> {
    let cases = [
        (Blur::None, vk::Format::R8_UNORM, false),
        (Blur::Gaussian, vk::Format::R16_SFLOAT, true),
        (Blur::Bilateral, vk::Format::R8G8B8A8_UNORM, false),
        (Blur::Kawase, vk::Format::R8_UNORM, true),
    ];
    let ssao = Ssao::new(gpu).unwrap();
    cases
        .into_iter()
        .enumerate()
        .map(|(i, (blur, format, given))| {
            let inp = input(gpu, 20 + i as u64);
            let normals = given.then(|| Normals::new(gpu, &inp));
            let out = output_image(gpu, W, H, format);
            let settings = {
                let mut s = SsaoSettings::preset(SsaoQuality::Medium);
                s.blur = blur;
                s
            };
            let frame = i as u32 * 3;
            let mut g = FrameGraph::new();
            let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, frame);
            let o = ssao.add(&mut g, &inputs, &settings).unwrap();
            export_for_readback(&mut g, o);
            execute(gpu, g);
            let got = visibility(&out);

            let noise = ssao.noise_texture();
            let reference = crate::reference::ssao::SsaoInputs {
                view: inp.view(),
                normals: normals.as_ref().map(|n| n.buffer()),
                noise: &noise,
                noise_offset: Ssao::noise_offset(frame),
            };
            let packed = crate::reference::ssao::quantize_rgba8(&crate::reference::ssao::ssao(
                &reference, &settings,
            ));
            let want: Vec<f32> = crate::reference::blur::blur_chain(
                &crate::reference::blur::Packed {
                    width: W,
                    height: H,
                    texels: packed,
                },
                blur,
            )
            .iter()
            .map(|&v| stored(format, v))
            .collect();
            Comparison::abs(
                format!(
                    "visibility, {blur:?} blur, {}, {}",
                    format_name(format),
                    normals_name(given)
                ),
                &got,
                &want,
                UNIT,
                Bound::Max(8.0 * UNIT),
            )
        })
        .collect()
}

fn hbao(gpu: &Gpu) -> Vec<Comparison> {
    let hbao = Hbao::new(gpu).unwrap();
    let mut rows = Vec::new();
    for (i, format) in OUTPUT_FORMATS.into_iter().enumerate() {
        let given = i == 1;
        let q = if i == 2 {
            HbaoQuality::EightDirections
        } else {
            HbaoQuality::FourDirections
        };
        let inp = input(gpu, 30 + i as u64);
        let normals = given.then(|| Normals::new(gpu, &inp));
        let out = output_image(gpu, W, H, format);
        let s = HbaoSettings::preset(q);
        let mut g = FrameGraph::new();
        let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
        let raw = g.create_image("raw", ImageDesc::new_2d(W, H, crate::ao::HBAO_RAW_FORMAT));
        let raw = hbao.add_main(&mut g, &inputs, &s, raw).unwrap();
        let raw_rb = grab(gpu, &mut g, raw);
        let o = hbao.add(&mut g, &inputs, &s).unwrap();
        export_for_readback(&mut g, o);
        execute(gpu, g);
        let raw = channel(
            &raw_rb.download(Access::TransferSrc).unwrap(),
            crate::ao::HBAO_RAW_FORMAT,
            0,
        );
        let want_raw = hbao_raw(&inp, normals.as_ref(), &s);
        let what = format!("{} directions, {}", q.directions(), normals_name(given));
        rows.push(Comparison::abs(
            format!("occlusion before the blur, {what}"),
            &raw,
            &want_raw,
            UNIT,
            Bound::Max(12.0 * UNIT),
        ));
        // The blur fed the GPU's own raw occlusion isolates the blur nodes.
        let want = hbao_blurred(&inp, &raw, &s, format);
        rows.push(Comparison::abs(
            format!("blurred visibility, {what}, {}", format_name(format)),
            &visibility(&out),
            &want,
            0.5 * UNIT,
            Bound::Max(2.0 * UNIT),
        ));
    }
    rows
}

fn hbao_deinterleaved(gpu: &Gpu) -> Vec<Comparison> {
    let hbao = Hbao::new(gpu).unwrap();
    // Every output format, so that each of the layered blur's output
    // variants is compared; engine normals on every other one.
    OUTPUT_FORMATS
        .into_iter()
        .enumerate()
        .map(|(i, format)| {
            let given = i % 2 == 1;
            let inp = input(gpu, 35 + i as u64);
            let normals = given.then(|| Normals::new(gpu, &inp));
            let out = output_image(gpu, W, H, format);
            let s = HbaoSettings::preset(HbaoQuality::FourDirections);
            let mut g = FrameGraph::new();
            let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
            let o = hbao.add_deinterleaved(&mut g, &inputs, &s).unwrap();
            export_for_readback(&mut g, o);
            execute(gpu, g);
            let raw = hbao_raw(&inp, normals.as_ref(), &s);
            let want = hbao_blurred(&inp, &raw, &s, format);
            // Each layer marches a 2×-coarser grid, so it is close to the
            // full-resolution reference, not equal to it.
            Comparison::abs(
                format!(
                    "visibility vs the full-resolution reference, {}, {}",
                    normals_name(given),
                    format_name(format)
                ),
                &visibility(&out),
                &want,
                3.0 * UNIT,
                Bound::Outliers {
                    over: 16.0 * UNIT,
                    share: 0.03,
                },
            )
        })
        .collect()
}

/// GTAO's CPU chain: pyramid, horizons (visibility, edges) as RG8 stores them.
fn gtao_reference(
    gtao: &Gtao,
    inp: &Input,
    normals: Option<&Normals>,
    s: &GtaoSettings,
    frame: u32,
) -> (rg::Pyramid, Vec<[f32; 2]>) {
    gtao_reference_with(gtao, inp, normals, s, frame, rg::gtao)
}

/// [`gtao_reference`] with the twin's main pass given: `rg::gtao_unstored`
/// for what the shader holds before its RG8 store.
fn gtao_reference_with(
    gtao: &Gtao,
    inp: &Input,
    normals: Option<&Normals>,
    s: &GtaoSettings,
    frame: u32,
    main_pass: fn(&rg::GtaoInputs<'_>, &GtaoSettings) -> Vec<[f32; 2]>,
) -> (rg::Pyramid, Vec<[f32; 2]>) {
    let pyramid = rg::prefilter(
        &inp.camera,
        &inp.hw,
        W,
        H,
        GTAO_MIPS,
        s.effective_radius() * s.falloff_range,
    );
    let noise = gtao.noise_texture();
    let raw = main_pass(
        &rg::GtaoInputs {
            camera: &inp.camera,
            depth: &inp.hw,
            pyramid: &pyramid,
            normals: normals.map(|n| n.buffer()),
            noise: &noise,
            noise_offset: Gtao::noise_offset(frame),
        },
        s,
    );
    (pyramid, raw)
}

/// The denoiser's passes on the CPU; the passes before the last store RG8.
fn gtao_denoised(raw: &[[f32; 2]], s: &GtaoSettings, format: vk::Format) -> Vec<f32> {
    let mut d = raw.to_vec();
    for i in 0..s.denoise_passes {
        d = rg::denoise(&d, W, H, s.denoise_blur_beta);
        if i + 1 < s.denoise_passes {
            for t in &mut d {
                t[0] = unorm8(t[0]);
            }
        }
    }
    d.iter()
        .map(|t| stored(format, rg::finish(t[0], s)))
        .collect()
}

fn rg8(bytes: &[u8]) -> Vec<[f32; 2]> {
    bytes
        .chunks_exact(2)
        .map(|c| [c[0] as f32 / 255.0, c[1] as f32 / 255.0])
        .collect()
}

fn gtao(gpu: &Gpu) -> Vec<Comparison> {
    let gtao = Gtao::new(gpu).unwrap();
    let cases = [
        (GtaoQuality::Low, vk::Format::R8_UNORM, false, 1),
        (GtaoQuality::Medium, vk::Format::R16_SFLOAT, true, 2),
        (GtaoQuality::High, vk::Format::R8G8B8A8_UNORM, false, 1),
        (GtaoQuality::Ultra, vk::Format::R8_UNORM, true, 3),
    ];
    let mut rows = Vec::new();
    for (i, (quality, format, given, passes)) in cases.into_iter().enumerate() {
        let inp = input(gpu, 40 + i as u64);
        let normals = given.then(|| Normals::new(gpu, &inp));
        let out = output_image(gpu, W, H, format);
        let s = {
            let mut s = GtaoSettings::preset(quality);
            s.denoise_passes = passes;
            s.noise = if i % 2 == 0 {
                NoiseKind::InterleavedGradient
            } else {
                NoiseKind::Blue
            };
            s
        };
        let mut g = FrameGraph::new();
        let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
        let mips = g.create_image(
            "pyramid",
            ImageDesc::new_2d(W, H, vk::Format::R16_SFLOAT).with_mips_up_to(GTAO_MIPS),
        );
        let mips = gtao.add_prefilter(&mut g, &inputs, mips, &s).unwrap();
        let mips_rb = grab(gpu, &mut g, mips);
        let raw = g.create_image("raw", ImageDesc::new_2d(W, H, vk::Format::R8G8_UNORM));
        let raw = gtao.add_main(&mut g, &inputs, &s, mips, raw).unwrap();
        let raw_rb = grab(gpu, &mut g, raw);
        let o = gtao.add(&mut g, &inputs, &s).unwrap();
        export_for_readback(&mut g, o);
        execute(gpu, g);
        let (pyramid, want_raw) = gtao_reference(&gtao, &inp, normals.as_ref(), &s, 0);
        let what = format!("{quality:?}, {}", normals_name(given));
        rows.push(Comparison::new(
            "view distance, pyramid level 0, relative",
            &channel(
                &mips_rb.download(Access::TransferSrc).unwrap(),
                vk::Format::R16_SFLOAT,
                0,
            ),
            &pyramid.levels[0],
            rel_err,
            F16_ULP / 2.0,
            Bound::Max(F16_ULP),
        ));
        let raw = rg8(&raw_rb.download(Access::TransferSrc).unwrap());
        let v = |r: &[[f32; 2]]| r.iter().map(|t| t[0]).collect::<Vec<f32>>();
        rows.push(Comparison::abs(
            format!("visibility before the denoiser, {what}"),
            &v(&raw),
            &v(&want_raw),
            UNIT,
            // One slice's estimate is stored unclamped now, so a texel whose
            // horizon search lands on another step on the GPU (measured:
            // one texel of the one-slice preset, 17/255) is no longer
            // hidden by the clamp and the final power.
            Bound::Max(24.0 * UNIT),
        ));
        // The denoiser fed the GPU's own horizons isolates the denoise nodes.
        rows.push(Comparison::abs(
            format!(
                "denoised visibility ({passes} passes), {what}, {}",
                format_name(format)
            ),
            &visibility(&out),
            &gtao_denoised(&raw, &s, format),
            0.5 * UNIT,
            Bound::Max(2.0 * UNIT),
        ));
    }
    rows
}

fn gtao_bent(gpu: &Gpu) -> Vec<Comparison> {
    let gtao = Gtao::new(gpu).unwrap();
    [false, true]
        .into_iter()
        .map(|given| {
            let inp = input(gpu, 45 + given as u64);
            let normals = given.then(|| Normals::new(gpu, &inp));
            let out = output_image(gpu, W, H, vk::Format::R8_UNORM);
            let bent = output_image(gpu, W, H, vk::Format::R8G8B8A8_UNORM);
            let s = GtaoSettings::preset(GtaoQuality::High);
            let mut g = FrameGraph::new();
            let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
            let b = g.import_image("bent", bent.import(Access::Nothing));
            let (o, b) = gtao.add_with_bent_normals(&mut g, &inputs, &s, b).unwrap();
            export_for_readback(&mut g, o);
            export_for_readback(&mut g, b);
            execute(gpu, g);
            // The alpha is the pixel's visibility as shown: clamped and
            // raised to the final power from the value the shader holds,
            // not the 8-bit one it stores (the twin's raw value is halved);
            // powering the stored value put the mean 0.9/255 off at 2.2.
            let (_, want) =
                gtao_reference_with(&gtao, &inp, normals.as_ref(), &s, 0, rg::gtao_unstored);
            let want: Vec<f32> = want.iter().map(|t| unorm8(rg::finish(t[0], &s))).collect();
            Comparison::abs(
                format!(
                    "visibility in the bent-normal image's alpha, {}",
                    normals_name(given)
                ),
                &visibility(&bent),
                &want,
                // Measured 0.07/255 mean and 3/255 at most: a quarter of a
                // step and twice the worst texel.
                0.25 * UNIT,
                Bound::Max(6.0 * UNIT),
            )
        })
        .collect()
}

fn gtao_temporal(gpu: &Gpu) -> Vec<Comparison> {
    let gtao = Gtao::new(gpu).unwrap();
    let s = GtaoSettings::preset(GtaoQuality::High);
    let (slices, _) = s.quality.slices_steps();
    [false, true]
        .into_iter()
        .map(|given| {
            let inp = input(gpu, 47 + given as u64);
            let normals = given.then(|| Normals::new(gpu, &inp));
            // A still camera: zero motion, which the motion variant must honour.
            let motion = given.then(|| {
                let img = Image::new(
                    gpu,
                    "motion",
                    ImageDesc::new_2d(W, H, vk::Format::R32G32_SFLOAT),
                    vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                )
                .unwrap();
                img.upload(
                    &vec![0u8; (W * H * 8) as usize],
                    Access::Nothing,
                    Access::ComputeSampledRead,
                )
                .unwrap();
                img
            });
            let out = output_image(gpu, W, H, vk::Format::R8_UNORM);
            let before = gpu.shaders().uses();
            let mut ex = GraphExecutor::new(gpu, LaneMode::Auto).unwrap();
            // One full cycle of slices: the running mean then holds every
            // slice direction once. (A frame more starts the window's moving
            // average, whose step moves the mean by a slice's difference
            // from it over the window: with one slice's estimate unclamped
            // up to 2 that is no longer within the bound.)
            for frame in 0..slices {
                let mut g = FrameGraph::new();
                let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, frame);
                let m = motion
                    .as_ref()
                    .map(|img| g.import_image("motion", img.import(Access::ComputeSampledRead)));
                let o = gtao.add_temporal(&mut g, &inputs, &s, m).unwrap();
                export_for_readback(&mut g, o);
                ex.execute(g).unwrap();
            }
            ex.wait_idle().unwrap();
            drop(ex);
            end_run(gpu, &before);
            let (_, raw) = gtao_reference(&gtao, &inp, normals.as_ref(), &s, 0);
            let want = gtao_denoised(&raw, &s, vk::Format::R8_UNORM);
            // The temporal mode estimates full-directional GTAO from one
            // slice per frame with that frame's noise, so texels whose slices
            // disagree strongly (silhouettes) stay apart; the mean is the
            // conformance check.
            Comparison::abs(
                format!(
                    "visibility after {} frames vs full-directional, {}",
                    slices,
                    if given {
                        "engine normals, zero motion vectors"
                    } else {
                        "normals from depth, no motion vectors"
                    }
                ),
                &visibility(&out),
                &want,
                // Each frame's slice takes that frame's noise, the reference
                // frame 0's: with the paper's estimator one slice's value
                // varies with its angle on tilted surfaces (the weighted
                // form cancelled that), so the means differ by that
                // sampling; measured 4.1/255 with engine normals, 7.1% of
                // texels over 16/255 since slices are uniform around the
                // view vector (5.2% before).
                6.0 * UNIT,
                Bound::Outliers {
                    over: 16.0 * UNIT,
                    share: 0.08,
                },
            )
        })
        .collect()
}

fn gtao_adaptive(gpu: &Gpu) -> Vec<Comparison> {
    let gtao = Gtao::new(gpu).unwrap();
    let inp = input(gpu, 49);
    let out = output_image(gpu, W, H, vk::Format::R8_UNORM);
    let s = GtaoSettings::preset(GtaoQuality::Ultra);
    let mut g = FrameGraph::new();
    let inputs = ao_inputs(&mut g, &inp, None, &out, 0);
    let o = gtao.add_adaptive(&mut g, &inputs, &s).unwrap();
    export_for_readback(&mut g, o);
    execute(gpu, g);
    let (_, raw) = gtao_reference(&gtao, &inp, None, &s, 0);
    let want = gtao_denoised(&raw, &s, vk::Format::R8_UNORM);
    // Fewer slices in unimportant blocks: close to ultra, not equal.
    vec![Comparison::abs(
        "visibility vs the ultra reference",
        &visibility(&out),
        &want,
        2.0 * UNIT,
        Bound::Outliers {
            over: 16.0 * UNIT,
            share: 0.01,
        },
    )]
}

/// CACAO's CPU chain up to the layers' AO (before the blurs), with the
/// importance map and the taps spent when the preset is adaptive.
struct CacaoReference {
    layers: rc::Layers,
    ao: rc::LayerAo,
    importance: Option<Vec<f32>>,
    taps: Option<Vec<f32>>,
}

fn cacao_reference(
    inp: &Input,
    normals: Option<&Normals>,
    settings: &CacaoSettings,
) -> CacaoReference {
    let shape = settings.quality.shape();
    let stride = settings.stride();
    let mut layers = rc::prepare(&inp.camera, &inp.hw, W, H, shape.layer_step, stride);
    rc::mips(&mut layers, shape.mips, shape.layer_step);
    let ctx = rc::Context {
        camera: &inp.camera,
        depth: &inp.hw,
        size: (W, H),
        normals: normals.map(|n| n.buffer()),
        settings,
    };
    let base = ctx.ssao(&layers, shape);
    if !shape.adaptive {
        return CacaoReference {
            layers,
            ao: base,
            importance: None,
            taps: None,
        };
    }
    let (aw, ah) = (W.div_ceil(stride), H.div_ceil(stride));
    let (lw, lh) = (aw.div_ceil(2), ah.div_ceil(2));
    let imp = rc::importance(&base, lw, lh, aw, ah, shape.layer_step);
    let (ao, spent) = ctx.adaptive(&layers, &base, &imp, shape);
    CacaoReference {
        layers,
        ao,
        importance: Some(imp.blurred.clone()),
        taps: Some(
            (0..4)
                .flat_map(|l| {
                    spent[l]
                        .iter()
                        .map(|&t| t as f32 / 32.0)
                        .collect::<Vec<_>>()
                })
                .collect(),
        ),
    }
}

/// The blurs and the apply (and upsample) of the CPU chain.
fn cacao_output(
    r: &CacaoReference,
    inp: &Input,
    settings: &CacaoSettings,
    format: vk::Format,
) -> Vec<f32> {
    let shape = settings.quality.shape();
    let stride = settings.stride();
    let (aw, ah) = (W.div_ceil(stride), H.div_ceil(stride));
    let (lw, lh) = (aw.div_ceil(2), ah.div_ceil(2));
    let mut ao = r.ao.clone();
    for _ in 0..settings.blur_pass_count {
        ao = rc::blur(&ao, lw, lh, settings.sharpness, shape.layer_step);
    }
    let vis = rc::apply(&ao, lw, aw, ah, shape.layer_step);
    if stride == 1 {
        return vis.iter().map(|&v| stored(format, v)).collect();
    }
    let half: Vec<f32> = vis.iter().map(|&v| unorm8(v)).collect();
    rc::upsample(&inp.camera, &inp.hw, W, H, &r.layers, &half)
        .iter()
        .map(|&v| stored(format, v))
        .collect()
}

#[allow(clippy::too_many_arguments)] // each case varies a different one
fn run_cacao(
    gpu: &Gpu,
    cacao: &Cacao,
    seed: u64,
    quality: CacaoQuality,
    format: vk::Format,
    given: bool,
    half_resolution: bool,
    debug_taps: bool,
) -> Vec<Comparison> {
    let inp = input(gpu, seed);
    let normals = given.then(|| Normals::new(gpu, &inp));
    let out = output_image(gpu, W, H, format);
    let settings = {
        let mut s = CacaoSettings::preset(quality);
        s.radius = 0.9;
        s.half_resolution = half_resolution;
        s
    };
    let mut g = FrameGraph::new();
    let inputs = ao_inputs(&mut g, &inp, normals.as_ref(), &out, 0);
    let (o, images) = cacao
        .add_inspectable(&mut g, &inputs, &settings, debug_taps)
        .unwrap();
    let layers_rb = grab(gpu, &mut g, images.layers);
    let imp_rb = images.importance.map(|i| grab(gpu, &mut g, i));
    let taps_rb = images.taps.map(|t| grab(gpu, &mut g, t));
    export_for_readback(&mut g, o);
    execute(gpu, g);
    let r = cacao_reference(&inp, normals.as_ref(), &settings);
    let what = format!(
        "{quality:?}{}, {}",
        if half_resolution {
            " half resolution"
        } else {
            ""
        },
        normals_name(given)
    );
    let mut rows = Vec::new();
    let layers = channel(
        &layers_rb.download(Access::TransferSrc).unwrap(),
        vk::Format::R16_SFLOAT,
        0,
    );
    let computed = rc::computed_layers(settings.quality.shape().layer_step);
    let n = layers.len() / 4;
    let pick = |v: &[f32]| -> Vec<f32> {
        computed
            .iter()
            .flat_map(|&l| v[l * n..(l + 1) * n].to_vec())
            .collect()
    };
    let want_layers: Vec<f32> = (0..4).flat_map(|l| r.layers.mips[0][l].clone()).collect();
    rows.push(Comparison::new(
        format!("de-interleaved view distance, computed layers, {what}"),
        &pick(&layers),
        &pick(&want_layers),
        rel_err,
        F16_ULP / 2.0,
        Bound::Max(F16_ULP),
    ));
    if let (Some(rb), Some(want)) = (imp_rb, r.importance.as_ref()) {
        rows.push(Comparison::abs(
            format!("importance map after both blurs, {what}"),
            &channel(
                &rb.download(Access::TransferSrc).unwrap(),
                vk::Format::R8_UNORM,
                0,
            ),
            want,
            UNIT,
            Bound::Max(8.0 * UNIT),
        ));
    }
    if let (Some(rb), Some(want)) = (taps_rb, r.taps.as_ref()) {
        let got = channel(
            &rb.download(Access::TransferSrc).unwrap(),
            vk::Format::R8_UNORM,
            0,
        );
        let got: Vec<f32> = got.iter().map(|v| (v * 32.0).round() / 32.0).collect();
        rows.push(Comparison::abs(
            format!("tap pairs spent / 32, {what}"),
            &got,
            want,
            0.01,
            Bound::Max(1.0 / 32.0),
        ));
    }
    rows.push(Comparison::abs(
        format!("visibility, {what}, {}", format_name(format)),
        &visibility(&out),
        &cacao_output(&r, &inp, &settings, format),
        1.5 * UNIT,
        Bound::Outliers {
            over: 8.0 * UNIT,
            share: 0.005,
        },
    ));
    rows
}

fn cacao(gpu: &Gpu) -> Vec<Comparison> {
    let cacao = Cacao::new(gpu).unwrap();
    let cases = [
        (CacaoQuality::Lowest, vk::Format::R8_UNORM, false, false),
        (CacaoQuality::Low, vk::Format::R16_SFLOAT, true, false),
        (
            CacaoQuality::Medium,
            vk::Format::R8G8B8A8_UNORM,
            false,
            false,
        ),
        (CacaoQuality::High, vk::Format::R8_UNORM, true, false),
        (CacaoQuality::Highest, vk::Format::R8_UNORM, false, false),
        (CacaoQuality::Highest, vk::Format::R16_SFLOAT, true, false),
        (
            CacaoQuality::Highest,
            vk::Format::R8G8B8A8_UNORM,
            false,
            true,
        ),
    ];
    cases
        .into_iter()
        .enumerate()
        .flat_map(|(i, (q, f, given, taps))| {
            run_cacao(gpu, &cacao, 50 + i as u64, q, f, given, false, taps)
        })
        .collect()
}

fn cacao_half(gpu: &Gpu) -> Vec<Comparison> {
    let cacao = Cacao::new(gpu).unwrap();
    let cases = [
        (CacaoQuality::Low, vk::Format::R8_UNORM),
        (CacaoQuality::High, vk::Format::R16_SFLOAT),
        (CacaoQuality::Medium, vk::Format::R8G8B8A8_UNORM),
    ];
    cases
        .into_iter()
        .enumerate()
        .flat_map(|(i, (q, f))| run_cacao(gpu, &cacao, 60 + i as u64, q, f, false, true, false))
        .collect()
}

fn cacao_round_trip(gpu: &Gpu) -> Vec<Comparison> {
    let cacao = Cacao::new(gpu).unwrap();
    let inp = input(gpu, 70);
    let back = output_image(gpu, W, H, vk::Format::R16_SFLOAT);
    let mut g = FrameGraph::new();
    let inputs = ao_inputs(&mut g, &inp, None, &back, 0);
    let layers = g.create_image(
        "layers",
        ImageDesc::new_2d(W.div_ceil(2), H.div_ceil(2), vk::Format::R16_SFLOAT).with_layers(4),
    );
    let layers = cacao
        .deinterleave()
        .add_prepare(&mut g, &inputs, layers, 1, QueueClass::AsyncCompute)
        .unwrap();
    let o = cacao
        .deinterleave()
        .add_interleave(&mut g, layers, inputs.output, QueueClass::AsyncCompute)
        .unwrap();
    export_for_readback(&mut g, o);
    execute(gpu, g);
    let want: Vec<f32> = crate::reference::linearize_depth(&inp.camera, &inp.hw, W, H)
        .iter()
        .map(|&z| rc::f16_round(z))
        .collect();
    vec![Comparison::new(
        "re-interleaved view distance vs R16F linear depth, relative",
        &visibility(&back),
        &want,
        rel_err,
        F16_ULP / 2.0,
        Bound::Max(F16_ULP),
    )]
}

// ---------------------------------------------------------------- report

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "panicked".into())
}

/// The name of a SPIR-V module's first entry point and its stage.
fn entry_point(bytes: &[u8]) -> (String, &'static str) {
    let Ok(words) = crate::shader::reflect::words(bytes) else {
        return ("?".into(), "?");
    };
    let mut i = 5;
    while i < words.len() {
        let (op, len) = (words[i] & 0xffff, (words[i] >> 16) as usize);
        if len == 0 {
            break;
        }
        if op == 15 && i + 3 < words.len() {
            let stage = match words[i + 1] {
                0 => "vertex",
                4 => "fragment",
                5 => "compute",
                _ => "other",
            };
            let name: Vec<u8> = words[i + 3..i + len]
                .iter()
                .flat_map(|w| w.to_le_bytes())
                .take_while(|&b| b != 0)
                .collect();
            return (String::from_utf8_lossy(&name).into_owned(), stage);
        }
        i += len;
    }
    ("?".into(), "?")
}

/// JSON has no NaN or infinity: an error that is not finite is null.
fn json_num(v: f32) -> Option<f32> {
    v.is_finite().then_some(v)
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

struct CaseResult {
    name: &'static str,
    /// Everything the case dispatched.
    used: Vec<ShaderUse>,
    comparisons: Vec<Comparison>,
    /// A panic or validation messages: what went wrong besides the numbers.
    problem: Option<String>,
}

impl CaseResult {
    fn pass(&self) -> bool {
        self.problem.is_none()
            && !self.comparisons.is_empty()
            && self.comparisons.iter().all(Comparison::pass)
    }
}

fn run_case(gpu: &Gpu, case: &Case) -> CaseResult {
    LAST_RUN.with(|r| r.borrow_mut().clear());
    let before = gpu.shaders().uses();
    // Counts, not the kept messages: the log keeps only the first few hundred.
    let loud = |r: &crate::gpu::ValidationReport| r.errors + r.warnings;
    let start = gpu.validation_log().report();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (case.run)(gpu)));
    end_run(gpu, &before);
    let mut problems = Vec::new();
    let comparisons = match outcome {
        Ok(c) => c,
        Err(p) => {
            problems.push(format!("panicked: {}", panic_text(p)));
            Vec::new()
        }
    };
    let report = gpu.validation_log().report();
    if loud(&report) > loud(&start) {
        problems.push(format!(
            "{} validation errors or warnings:\n{}",
            loud(&report) - loud(&start),
            report
                .messages
                .get(start.messages.len()..)
                .unwrap_or_default()
                .join("\n")
        ));
    }
    CaseResult {
        name: case.name,
        used: LAST_RUN.with(|r| r.borrow().clone()),
        comparisons,
        problem: (!problems.is_empty()).then(|| problems.join("; ")),
    }
}

/// One module's line in the report.
struct ModuleRow<'a> {
    module: &'static str,
    entry: String,
    stage: &'static str,
    defines: String,
    specializations: Vec<String>,
    /// The comparisons of runs that dispatched the module.
    checks: Vec<(&'a CaseResult, &'a Comparison)>,
    /// Cases that dispatched it and then panicked or drew validation messages.
    broken: Vec<&'a CaseResult>,
}

impl ModuleRow<'_> {
    fn pass(&self) -> bool {
        !self.checks.is_empty()
            && self.broken.is_empty()
            && self.checks.iter().all(|(_, c)| c.pass())
    }
    fn worst(&self, f: impl Fn(&Comparison) -> f32) -> f32 {
        self.checks.iter().map(|(_, c)| f(c)).fold(0.0, f32::max)
    }
}

fn module_rows(results: &[CaseResult]) -> Vec<ModuleRow<'_>> {
    let manifest = crate::shader::manifest(crate::shader::MANIFEST);
    crate::shader::module_names()
        .map(|module| {
            let (entry, stage) = entry_point(crate::shader::module(module).unwrap());
            let defines = manifest
                .iter()
                .find(|e| e.name == module)
                .map(|e| {
                    e.defines
                        .iter()
                        .map(|(k, v)| format!("{k}={v}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                })
                .unwrap_or_default();
            let mut specializations: Vec<String> = results
                .iter()
                .flat_map(|r| r.used.iter())
                .filter(|u| u.module == module)
                .map(|u| u.specialization.clone())
                .collect();
            specializations.sort();
            specializations.dedup();
            let ran = |uses: &[ShaderUse]| uses.iter().any(|u| u.module == module);
            ModuleRow {
                module,
                entry,
                stage,
                defines,
                specializations,
                checks: results
                    .iter()
                    .flat_map(|r| r.comparisons.iter().map(move |c| (r, c)))
                    .filter(|(_, c)| ran(&c.modules))
                    .collect(),
                broken: results
                    .iter()
                    .filter(|r| r.problem.is_some() && ran(&r.used))
                    .collect(),
            }
        })
        .collect()
}

fn summary(gpu: &Gpu, results: &[CaseResult], rows: &[ModuleRow]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "conformance on {} ({} modules, {} cases)",
        gpu.info().name,
        rows.len(),
        results.len()
    );
    for r in results {
        let _ = writeln!(
            out,
            "\n[{}] {}",
            if r.pass() { "pass" } else { "FAIL" },
            r.name
        );
        for c in &r.comparisons {
            let _ = writeln!(
                out,
                "  {} {:<70} max {:>10.3e} mean {:>10.3e} (≤ {:.3e}), {}",
                if c.pass() { "ok  " } else { "FAIL" },
                c.compared,
                c.max,
                c.mean,
                c.tol_mean,
                c.bound_text()
            );
        }
        if let Some(p) = &r.problem {
            let _ = writeln!(out, "  {p}");
        }
    }
    out.push('\n');
    for m in rows {
        let _ = writeln!(
            out,
            "{:<24} {:<4} {:>2} comparisons  max {:>10.3e}  mean {:>10.3e}{}",
            m.module,
            if m.pass() { "pass" } else { "FAIL" },
            m.checks.len(),
            m.worst(|c| c.max),
            m.worst(|c| c.mean),
            if m.checks.is_empty() {
                "  NOT RUN by any case"
            } else {
                ""
            }
        );
    }
    out
}

fn comparison_json(case: &str, k: &Comparison) -> serde_json::Value {
    json!({
        "case": case,
        "compared": k.compared,
        "max_error": json_num(k.max),
        "mean_error": json_num(k.mean),
        "tolerance_mean": json_num(k.tol_mean),
        "bound": k.bound_json(),
        "pass": k.pass(),
    })
}

fn report_json(gpu: &Gpu, results: &[CaseResult], rows: &[ModuleRow]) -> String {
    let info = gpu.info();
    let cases: Vec<serde_json::Value> = results
        .iter()
        .map(|r| {
            let mut modules: Vec<&str> = r.used.iter().map(|u| u.module.as_str()).collect();
            modules.dedup();
            json!({
                "case": r.name,
                "pass": r.pass(),
                "problem": r.problem,
                "comparisons": r.comparisons.len(),
                "modules": modules,
            })
        })
        .collect();
    let modules: Vec<serde_json::Value> = rows
        .iter()
        .map(|m| {
            json!({
                "module": m.module,
                "entry_point": m.entry,
                "stage": m.stage,
                "defines": m.defines,
                "specializations": m.specializations,
                "max_error": json_num(m.worst(|c| c.max)),
                "mean_error": json_num(m.worst(|c| c.mean)),
                "pass": m.pass(),
                "problems": m
                    .broken
                    .iter()
                    .map(|r| format!("{}: {}", r.name, r.problem.as_deref().unwrap_or("")))
                    .collect::<Vec<_>>(),
                "comparisons": m
                    .checks
                    .iter()
                    .map(|(r, c)| comparison_json(r.name, c))
                    .collect::<Vec<_>>(),
            })
        })
        .collect();
    let report = json!({
        "device": info.name,
        "api_version": format!(
            "{}.{}.{}",
            vk::api_version_major(info.api_version),
            vk::api_version_minor(info.api_version),
            vk::api_version_patch(info.api_version)
        ),
        "modules_total": rows.len(),
        "modules_passed": rows.iter().filter(|m| m.pass()).count(),
        "cases": cases,
        "modules": modules,
    });
    // Serialising a Value cannot fail.
    let mut text = serde_json::to_string_pretty(&report).unwrap_or_default();
    text.push('\n');
    text
}

fn report_junit(gpu: &Gpu, results: &[CaseResult], rows: &[ModuleRow]) -> String {
    let mut junit = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"vkao SPIR-V conformance on {}\" tests=\"{}\" failures=\"{}\">\n",
        xml(&gpu.info().name),
        rows.len() + results.len(),
        rows.iter().filter(|m| !m.pass()).count() + results.iter().filter(|r| !r.pass()).count()
    );
    for m in rows {
        let _ = writeln!(
            junit,
            "  <testcase classname=\"{}\" name=\"{} entry '{}' defines '{}' specializations [{}]\">",
            xml(m.module),
            m.stage,
            xml(&m.entry),
            xml(&m.defines),
            xml(&m.specializations.join("; "))
        );
        if !m.pass() {
            let mut why: Vec<String> = m
                .broken
                .iter()
                .map(|r| format!("{}: {}", r.name, r.problem.as_deref().unwrap_or("")))
                .collect();
            why.extend(
                m.checks
                    .iter()
                    .filter(|(_, c)| !c.pass())
                    .map(|(r, c)| format!("{}: {} over tolerance", r.name, c.compared)),
            );
            if m.checks.is_empty() {
                why.push("no case dispatched this module".into());
            }
            let _ = writeln!(junit, "    <failure message=\"{}\"/>", xml(&why.join("; ")));
        }
        let out: Vec<String> = m
            .checks
            .iter()
            .map(|(r, c)| {
                format!(
                    "{}: {}: max {:e} mean {:e}, {} ({})",
                    r.name,
                    c.compared,
                    c.max,
                    c.mean,
                    c.bound_text(),
                    if c.pass() { "pass" } else { "FAIL" }
                )
            })
            .collect();
        let _ = writeln!(
            junit,
            "    <system-out>{}</system-out>\n  </testcase>",
            xml(&out.join("\n"))
        );
    }
    // Every case is a test case too, so a failure no module row shows is
    // still in the report.
    for r in results {
        let _ = writeln!(
            junit,
            "  <testcase classname=\"case\" name=\"{}\">",
            xml(r.name)
        );
        if !r.pass() {
            let _ = writeln!(
                junit,
                "    <failure message=\"{}\"/>",
                xml(r
                    .problem
                    .as_deref()
                    .unwrap_or("a comparison is over its bound, or it compared nothing"))
            );
        }
        let _ = writeln!(junit, "  </testcase>");
    }
    junit.push_str("</testsuite>\n");
    junit
}

/// The suite must be able to fail: a module fed the wrong constants is
/// compared with the right answer and has to be caught.
fn self_check(gpu: &Gpu) {
    let a = random_f32(3, (W * H) as usize, -1.0, 1.0);
    let ia = r32f_input(gpu, "a", W, H, &a);
    let got = one_pass(
        gpu,
        "test_affine",
        &SpecConstants::new(),
        &[&ia],
        vk::Format::R32_SFLOAT,
        floats(&[2.5 + 1e-3, -1.0]),
    );
    let want: Vec<f32> = a.iter().map(|v| 2.5 * v - 1.0).collect();
    let c = Comparison::abs("self-check", &got, &want, 1e-6, Bound::Max(1e-5));
    assert!(
        !c.pass(),
        "the comparison accepted a result 1e-3 off: the suite could not fail"
    );
}

/// Runs every case on `gpu` and builds the reports; see the module docs.
pub fn run(gpu: &Gpu, options: &Options) -> crate::Result<Report> {
    let refused = |problem: String| crate::Error::InvalidInput {
        what: "conformance run",
        problem,
    };
    if !gpu.validation_enabled() {
        return Err(refused(
            "the device was made without validation, and the suite counts validation messages as failures (make it with GpuConfig::validated())".into(),
        ));
    }
    options.check()?;
    let filter = options.filter.as_deref().unwrap_or("");
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self_check(gpu)))
        .map_err(|p| refused(panic_text(p)))?;
    let results: Vec<CaseResult> = CASES
        .iter()
        .map(|c| run_case(gpu, c))
        .filter(|r| filter.is_empty() || r.used.iter().any(|u| u.module.contains(filter)))
        .collect();
    let mut rows = module_rows(&results);
    rows.retain(|m| m.module.contains(filter));
    // Every comparison's errors, exactly: a restructuring that changes no
    // algorithm must reproduce them to the bit on the same device.
    let mut snapshot = format!("device: {}\n", gpu.info().name);
    for m in &rows {
        for (r, c) in &m.checks {
            let _ = writeln!(
                snapshot,
                "{} [{}] {}: {} max {:?} mean {:?}",
                m.module,
                m.specializations.join(" "),
                r.name,
                c.compared,
                c.max,
                c.mean
            );
        }
    }
    Ok(Report {
        device: gpu.info().name.clone(),
        summary: summary(gpu, &results, &rows),
        json: report_json(gpu, &results, &rows),
        junit: report_junit(gpu, &results, &rows),
        snapshot,
        modules_total: rows.len(),
        modules_passed: rows.iter().filter(|m| m.pass()).count(),
        cases_failed: results.iter().filter(|r| !r.pass()).count(),
    })
}
