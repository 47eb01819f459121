//! HBAO (Bavoil & Sainz 2008) with its cross-bilateral blur.

mod settings;

pub use settings::{HbaoQuality, HbaoSettings};

use crate::ao::inputs::{AoInputs, NormalSpace};
use crate::ao::shared::Deinterleave;
use crate::exec::{PipelineSet, SpecConstants};
use crate::graph::{Access, Binding, FrameGraph, ImageDesc, ImageHandle};
use crate::shader::interface::OutputFormat;
use crate::shader::Module;
use crate::{Gpu, Result};
use ash::vk;

/// The HBAO nodes and their pipelines.
#[derive(Debug)]
pub struct Hbao {
    pipelines: PipelineSet,
    deinterleave: Deinterleave,
}

impl Hbao {
    /// Pipelines are built on first use.
    pub fn new(gpu: &Gpu) -> Result<Self> {
        Ok(Self {
            pipelines: PipelineSet::new(gpu),
            deinterleave: Deinterleave::new(gpu)?,
        })
    }

    /// HBAO and its blur; returns the output's new version.
    pub fn add(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        s: &HbaoSettings,
    ) -> Result<ImageHandle> {
        s.validate()?;
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let raw = graph.create_image("hbao ao", ImageDesc::new_2d(w, h, vk::Format::R8_UNORM));
        let raw = self.add_main(graph, inputs, s, raw)?;
        self.add_blur(graph, inputs, s, raw, checked.output_format, (w, h))
    }

    /// The cache-aware variant (what `deinterleaved` selects): the shared
    /// de-interleave node, HBAO inside each half-resolution layer, the
    /// re-interleave, then the same blur.
    pub fn add_deinterleaved(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        s: &HbaoSettings,
    ) -> Result<ImageHandle> {
        s.validate()?;
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let (lw, lh) = (w.div_ceil(2), h.div_ceil(2));
        let layers = graph.create_image(
            "hbao layers",
            ImageDesc::new_2d(lw, lh, vk::Format::R16_SFLOAT).with_layers(4),
        );
        let layers = self
            .deinterleave
            .add_prepare(graph, inputs, layers, 1, inputs.queue)?;
        let ao_layers = graph.create_image(
            "hbao ao layers",
            ImageDesc::new_2d(lw, lh, vk::Format::R8_UNORM).with_layers(4),
        );
        let normal_mode = checked
            .normal_encoding
            .map(|e| e.shader_mode())
            .unwrap_or(s.normal_quality.shader_mode());
        let module = if inputs.normals.is_some() {
            Module::HbaoLayeredNormals
        } else {
            Module::HbaoLayered
        };
        let pipe = self
            .pipelines
            .get(module, &Self::spec(inputs, s, normal_mode))?;
        let push = Self::push(inputs, s, w, h);
        let (depth, normals) = (inputs.depth, inputs.normals.map(|n| n.image));
        let mut p = graph.add_pass("hbao layered", inputs.queue);
        p.read(layers, Access::ComputeSampledRead)
            .read(depth, Access::ComputeSampledRead);
        if let Some(n) = normals {
            p.read(n, Access::ComputeSampledRead);
        }
        let ao_layers = p.write(ao_layers, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            let mut b = vec![
                Binding::sampled(0, depth),
                Binding::sampled(1, layers),
                Binding::storage_range(3, ao_layers, crate::graph::Subresources::ALL),
            ];
            if let Some(n) = normals {
                b.push(Binding::sampled(2, n));
            }
            let g = pipe.groups_for(lw, lh, 1);
            ctx.dispatch(&pipe, &b, &push, [g[0], g[1], 4])
        });
        let raw = graph.create_image("hbao ao", ImageDesc::new_2d(w, h, vk::Format::R8_UNORM));
        let raw = self.deinterleave.add_interleave_module(
            graph,
            ao_layers,
            raw,
            Module::CacaoInterleaveR8,
            inputs.queue,
        )?;
        self.add_blur(graph, inputs, s, raw, checked.output_format, (w, h))
    }

    /// The cross-bilateral blur from occlusion `raw` to the output.
    fn add_blur(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        s: &HbaoSettings,
        raw: ImageHandle,
        output: OutputFormat,
        (w, h): (u32, u32),
    ) -> Result<ImageHandle> {
        let last = crate::ao::output_variant(Module::HbaoBlur, output)?;
        let cam = inputs.camera;
        let pzw = cam.shader_coefficients()[2];
        let sharpness = s.blur_sharpness;
        let push: Vec<u8> = pzw
            .iter()
            .chain([cam.sky_depth(), cam.forward_sign(), sharpness].iter())
            .flat_map(|f| f.to_le_bytes())
            .collect();
        let depth = inputs.depth;
        let blur_pass = |g: &mut FrameGraph<'_>,
                         name: &str,
                         module: Module,
                         axis: i32,
                         src: ImageHandle,
                         dst: ImageHandle|
         -> Result<ImageHandle> {
            let pipe = self
                .pipelines
                .get(module, &SpecConstants::new().i32(0, axis))?;
            let mut push = push.clone();
            push.resize(pipe.reflection().push_constant_size as usize, 0);
            let mut p = g.add_pass(name, inputs.queue);
            p.read(src, Access::ComputeSampledRead)
                .read(depth, Access::ComputeSampledRead);
            let out = p.write(dst, Access::ComputeStorageWrite);
            p.record(move |ctx| {
                ctx.dispatch(
                    &pipe,
                    &[
                        Binding::sampled(0, src),
                        Binding::sampled(1, depth),
                        Binding::storage(2, out),
                    ],
                    &push,
                    pipe.groups_for(w, h, 1),
                )
            });
            Ok(out)
        };
        let tmp = graph.create_image("hbao blur x", ImageDesc::new_2d(w, h, vk::Format::R8_UNORM));
        let tmp = blur_pass(graph, "hbao blur x", Module::HbaoBlur, 0, raw, tmp)?;
        blur_pass(graph, "hbao blur y", last, 1, tmp, inputs.output)
    }

    fn spec(inputs: &AoInputs, s: &HbaoSettings, normal_mode: i32) -> SpecConstants {
        SpecConstants::new()
            .i32(0, s.directions as i32)
            .i32(1, s.steps as i32)
            .i32(2, normal_mode)
            .bool(
                3,
                inputs
                    .normals
                    .is_some_and(|n| n.space == NormalSpace::World),
            )
            .bool(4, inputs.camera.is_orthographic())
    }

    fn push(inputs: &AoInputs, s: &HbaoSettings, w: u32, h: u32) -> Vec<u8> {
        let cam = &inputs.camera;
        let [px, py, pzw] = cam.shader_coefficients();
        let m = cam.normal_matrix().transpose();
        let v: Vec<f32> = [
            [px[0], px[1], px[2], 1.0 / w as f32],
            [py[0], py[1], py[2], 1.0 / h as f32],
            pzw,
            [m.x_axis.x, m.x_axis.y, m.x_axis.z, s.radius],
            [m.y_axis.x, m.y_axis.y, m.y_axis.z, s.angle_bias],
            [m.z_axis.x, m.z_axis.y, m.z_axis.z, s.strength],
            [0.0, cam.sky_depth(), cam.forward_sign(), 0.0],
        ]
        .concat();
        v.iter().flat_map(|f| f.to_le_bytes()).collect()
    }

    /// The horizon pass: occlusion into `out` (R8).
    pub fn add_main(
        &self,
        graph: &mut FrameGraph<'_>,
        inputs: &AoInputs,
        s: &HbaoSettings,
        out: ImageHandle,
    ) -> Result<ImageHandle> {
        let checked = inputs.check(graph)?;
        let (w, h) = (checked.width, checked.height);
        let normal_mode = checked
            .normal_encoding
            .map(|e| e.shader_mode())
            .unwrap_or(s.normal_quality.shader_mode());
        let module = if inputs.normals.is_some() {
            Module::HbaoNormals
        } else {
            Module::Hbao
        };
        let pipe = self
            .pipelines
            .get(module, &Self::spec(inputs, s, normal_mode))?;
        let push = Self::push(inputs, s, w, h);
        let (depth, normals) = (inputs.depth, inputs.normals.map(|n| n.image));
        let mut p = graph.add_pass("hbao", inputs.queue);
        p.read(depth, Access::ComputeSampledRead);
        if let Some(n) = normals {
            p.read(n, Access::ComputeSampledRead);
        }
        let out = p.write(out, Access::ComputeStorageWrite);
        p.record(move |ctx| {
            let mut b = vec![Binding::sampled(0, depth), Binding::storage(3, out)];
            if let Some(n) = normals {
                b.push(Binding::sampled(2, n));
            }
            ctx.dispatch(&pipe, &b, &push, pipe.groups_for(w, h, 1))
        });
        Ok(out)
    }
}
