//! SSAO as Unity URP computes it: hemisphere samples around the normal,
//! URP's obscurance estimator, falloff and contrast, then one of the shared
//! blurs. All settings live in [`SsaoSettings`] with their defaults.

mod settings;

pub use settings::{SsaoQuality, SsaoSettings};

use crate::ao::camera::camera_push;
use crate::ao::inputs::{AoInputs, NormalSpace};
use crate::ao::shared::{add_blur, HalfResolution};
use crate::ao::NoiseKind;
use crate::error::Result;
use crate::exec::{PipelineSet, SpecConstants};
use crate::gpu::Gpu;
use crate::graph::{Access, FrameGraph, ImageDesc, ImageHandle};
use crate::shader::interface as iface;
use crate::shader::Module;
use ash::vk;

/// The SSAO node: its pipelines and its blue-noise texture.
#[derive(Debug)]
pub struct Ssao {
    gpu: Gpu,
    pipelines: PipelineSet,
    noise: super::noise_texture::BlueNoiseImage,
    half: HalfResolution,
}

impl Ssao {
    /// Generates the blue noise and uploads it.
    pub fn new(gpu: &Gpu) -> Result<Self> {
        let noise = super::noise_texture::BlueNoiseImage::new(gpu, "vkao ssao blue noise", 0x5a0)?;
        Ok(Self {
            gpu: gpu.clone(),
            pipelines: PipelineSet::new(gpu),
            noise,
            half: HalfResolution::new(gpu),
        })
    }

    /// Adds SSAO and its blur; returns the output's new version.
    pub fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        settings: &SsaoSettings,
    ) -> Result<ImageHandle> {
        settings.validate()?;
        if settings.half_resolution {
            let full = SsaoSettings {
                half_resolution: false,
                ..*settings
            };
            return self.half.add(graph, inputs, |g, i| self.add(g, i, &full));
        }
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let cam = &inputs.camera;
        let module = if inputs.normals.is_some() {
            Module::SsaoNormals
        } else {
            Module::Ssao
        };
        let normal_mode = checked.normal_mode(settings.normal_quality);
        let world = inputs
            .normals
            .is_some_and(|n| n.space == NormalSpace::World);
        let spec = SpecConstants::new()
            .i32(iface::ssao::spec::SAMPLE_COUNT, settings.samples as i32)
            .i32(iface::ssao::spec::NORMAL_MODE, normal_mode)
            .bool(
                iface::ssao::spec::BLUE_NOISE,
                settings.noise == NoiseKind::Blue,
            )
            .bool(iface::ssao::spec::WORLD_NORMALS, world)
            .bool(iface::ssao::spec::ORTHOGRAPHIC, cam.is_orthographic());
        let pipe = self.pipelines.get(module, &spec)?;

        let (ox, oy) = crate::ao::noise_offset(inputs.frame);
        let push = camera_push!(iface::ssao::Push, cam, {
            inv_width: 1.0 / w as f32,
            inv_height: 1.0 / h as f32,
            radius: settings.radius,
            intensity: settings.intensity,
            falloff_distance: settings.falloff_distance,
            noise_offset: [ox as i32, oy as i32],
            contrast: settings.contrast,
        });

        let noise = graph.import_shared(
            "ssao blue noise",
            &self.noise.image,
            Access::ComputeSampledRead,
        );
        let raw = graph.create_image(
            "ssao raw",
            ImageDesc::new_2d(w, h, vk::Format::R8G8B8A8_UNORM),
        );
        let mut p = graph.add_pass("ssao", inputs.queue);
        p.sampled(iface::ssao::binding::DEPTH_TEX, inputs.depth)
            .sampled(iface::ssao::binding::NOISE_TEX, noise);
        if let Some(n) = inputs.normals {
            p.sampled(iface::ssao::binding::NORMAL_TEX, n.image);
        }
        let raw = p.storage(iface::ssao::binding::AO_OUT, raw);
        p.dispatch(&pipe, &push, pipe.groups_for(w, h, 1));
        let _ = &self.gpu;
        add_blur(
            graph,
            &self.pipelines,
            settings.blur,
            raw,
            inputs.output,
            checked.output_format,
            inputs.queue,
        )
    }
}

/// What the CPU twins need to reproduce this node's output.
#[cfg(feature = "harness")]
impl Ssao {
    /// The noise as the shader reads it.
    pub fn noise_texture(&self) -> crate::ao::NoiseTexture {
        self.noise.texture()
    }
}
