//! The suite's inputs: the seeded test scene, engine normals, output
//! images and read-back, and the plumbing every case shares.

use super::*;

/// A seeded view of the test scene: hardware depth and view-space normals.
pub(super) struct Input {
    pub(super) camera: Camera,
    pub(super) hw: Vec<f32>,
    pub(super) view_normals: Vec<Vec3>,
    pub(super) depth: Image,
}

pub(super) fn input(gpu: &Gpu, seed: u64) -> Input {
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
    pub(super) fn view(&self) -> DepthView<'_> {
        DepthView {
            camera: &self.camera,
            depth: &self.hw,
            width: W,
            height: H,
        }
    }
}

/// Engine normals as RGBA16F view-space texels: the image and what the
/// shader reads back from it.
pub(super) struct Normals {
    pub(super) image: Image,
    pub(super) texels: Vec<[f32; 4]>,
}

impl Normals {
    pub(super) fn new(gpu: &Gpu, inp: &Input) -> Self {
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

    pub(super) fn buffer(&self) -> NormalBuffer<'_> {
        NormalBuffer {
            texels: &self.texels,
            encoding: NormalEncoding::Raw,
            world_to_view: None,
        }
    }
}

/// The AO inputs of a graph: depth, optional engine normals, the output.
pub(super) fn ao_inputs(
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

// The output formats the cases run (each selecting its own store variant)
// are `ao::OUTPUT_FORMATS`, the ones engines may give.

pub(super) fn output_image(gpu: &Gpu, w: u32, h: u32, format: vk::Format) -> Image {
    Image::new(
        gpu,
        "ao",
        ImageDesc::new_2d(w, h, format),
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )
    .unwrap()
}

/// What a store of `v` into `format` keeps.
pub(super) fn stored(format: vk::Format, v: f32) -> f32 {
    if format == vk::Format::R16_SFLOAT {
        cacao_twin::f16_round(v)
    } else {
        unorm8(v)
    }
}

/// Channel `channel` of every texel of a readback, as floats.
pub(super) fn channel(bytes: &[u8], format: vk::Format, channel: usize) -> Vec<f32> {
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
pub(super) fn visibility(out: &Image) -> Vec<f32> {
    let format = out.desc().format;
    let c = if format == vk::Format::R8G8B8A8_UNORM {
        3
    } else {
        0
    };
    channel(&out.download(Access::TransferSrc).unwrap(), format, c)
}

/// A readback image for (mip 0 of) `handle`, filled by a copy in `g`.
pub(super) fn grab(gpu: &Gpu, g: &mut FrameGraph<'_>, handle: ImageHandle) -> Image {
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
    pub(super) static LAST_RUN: RefCell<Vec<ShaderUse>> = const { RefCell::new(Vec::new()) };
}

/// Records, as the latest run, what was dispatched since `before` (a
/// snapshot of `Gpu::shader_uses`).
pub(super) fn end_run(gpu: &Gpu, before: &[ShaderUse]) {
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

pub(super) fn execute(gpu: &Gpu, g: FrameGraph<'_>) {
    let before = gpu.shaders().uses();
    let mut ex = GraphExecutor::new(gpu, LaneMode::Auto).unwrap();
    ex.execute(g).unwrap();
    ex.wait_idle().unwrap();
    end_run(gpu, &before);
}

pub(super) fn format_name(f: vk::Format) -> &'static str {
    match f {
        vk::Format::R8_UNORM => "r8",
        vk::Format::R16_SFLOAT => "r16f",
        vk::Format::R8G8B8A8_UNORM => "rgba8 alpha",
        _ => "other",
    }
}

pub(super) fn normals_name(n: bool) -> &'static str {
    if n {
        "engine normals"
    } else {
        "normals from depth"
    }
}
